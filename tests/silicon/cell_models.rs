//! The cell models that gate-level simulation reads, held to their Liberty functions.

use super::*;

/// Every combinational cell's model (its Liberty functions as gate primitives) gives what
/// the function's own Verilog operators give, on every input word over 0, 1, X and Z, in
/// Icarus: the built-in library, its NLDM copy and, with `$BUMPMUX_PDK_DIR`, all of
/// sky130 hd.
#[test]
fn cell_models_give_their_functions_in_four_states() {
    if !tools_here() {
        return;
    }
    let icarus = |t: Tool| match tools::find(t) {
        Ok(f) => f.path,
        Err(e) => panic!("{e}"),
    };
    let (iverilog, vvp) = (icarus(Tool::Iverilog), icarus(Tool::Vvp));
    let dir = tempfile::tempdir().unwrap();
    let mut libs = vec![
        eda::liberty::built_in().unwrap(),
        eda::liberty::read(&nldm_library(dir.path()), &[]).unwrap(),
    ];
    libs.extend(sky130().map(|p| eda::liberty::read(&p, &[]).unwrap()));
    for (k, lib) in libs.iter().enumerate() {
        let comb: Vec<&eda::liberty::Cell> = lib
            .cells
            .iter()
            .filter(|c| c.ff.is_none() && !c.other_state && !c.outputs.is_empty())
            .filter(|c| c.outputs.iter().all(|o| o.function.is_some()))
            .collect();
        assert!(comb.len() >= 10, "{}: {} cells", lib.name, comb.len());
        let used = comb.iter().map(|c| c.name.clone()).collect();
        let models = eda::cell_models::cell_models(lib, &used).unwrap();
        assert!(
            ["    and (", "    or (", "    not ("]
                .iter()
                .all(|g| models.text.contains(g)),
            "{}: primitives, not assigns",
            lib.name
        );
        // The reference: one continuous assign of each function, in a module of its own.
        let mut v = String::new();
        let mut tb = String::from("module tb;\n  integer bad = 0;\n");
        for (i, c) in comb.iter().enumerate() {
            let ins: Vec<&str> = c.inputs.iter().map(|p| p.name.as_str()).collect();
            v += &format!(
                "module ref_{i}({});\n",
                ins.iter()
                    .map(|p| format!("input wire {p}"))
                    .chain(c.outputs.iter().map(|o| format!("output wire {}", o.name)))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            for o in &c.outputs {
                let f = eda::liberty::to_verilog(o.function.as_ref().unwrap());
                v += &format!("  assign {} = {f};\n", o.name);
            }
            v += "endmodule\n";
            let n = ins.len();
            let m = c.outputs.len();
            tb += &format!(
                "  reg [{}:0] i{i};\n  wire [{}:0] g{i}, r{i};\n",
                n.max(1) - 1,
                m - 1
            );
            let conn = |side: &str| {
                ins.iter()
                    .enumerate()
                    .map(|(b, p)| format!(".{p}(i{i}[{b}])"))
                    .chain(
                        c.outputs
                            .iter()
                            .enumerate()
                            .map(|(b, o)| format!(".{}({side}{i}[{b}])", o.name)),
                    )
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            tb += &format!(
                "  {} m{i}({});\n  ref_{i} e{i}({});\n",
                c.name,
                conn("g"),
                conn("r")
            );
        }
        tb += "  integer n, d, b, t;\n  initial begin\n";
        for (i, c) in comb.iter().enumerate() {
            let n = c.inputs.len();
            // Every word over {0, 1, X, Z}: 4^n of them.
            tb += &format!(
                "    for (n = 0; n < {}; n = n + 1) begin\n      t = n;\n      for (b = 0; b < {n}; b = b + 1) begin\n        d = t % 4; t = t / 4;\n        i{i}[b] = d == 3 ? 1'bz : d == 2 ? 1'bx : d;\n      end\n      #1;\n      if (g{i} !== r{i}) begin\n        bad = bad + 1;\n        $display(\"MISMATCH {} inputs %b: model %b, function %b\", i{i}, g{i}, r{i});\n      end\n    end\n",
                4usize.pow(n as u32),
                c.name
            );
        }
        tb += &format!(
            "    $display(\"%0d mismatches over {} cells\", bad);\n    $finish;\n  end\nendmodule\n",
            comb.len()
        );
        let d = dir.path().join(format!("lib{k}"));
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("cells.v"), &models.text).unwrap();
        std::fs::write(d.join("ref.v"), v).unwrap();
        std::fs::write(d.join("tb.v"), tb).unwrap();
        let run = |cmd: &Path, args: &[&str]| {
            let out = Command::new(cmd)
                .current_dir(&d)
                .args(args)
                .output()
                .unwrap();
            let text = String::from_utf8_lossy(&out.stdout).to_string()
                + &String::from_utf8_lossy(&out.stderr);
            assert!(
                out.status.success(),
                "{} on {}: {text}",
                cmd.display(),
                lib.name
            );
            text
        };
        run(
            &iverilog,
            &[
                "-g2005", "-o", "sim.vvp", "-s", "tb", "tb.v", "cells.v", "ref.v",
            ],
        );
        let text = run(&vvp, &["-n", "sim.vvp"]);
        let verdict = format!("0 mismatches over {} cells", comb.len());
        assert!(
            !text.contains("MISMATCH") && text.lines().any(|l| l.trim() == verdict),
            "{}:\n{text}",
            lib.name
        );
    }
}
