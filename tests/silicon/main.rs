//! Real cell libraries: NLDM tables read, timed by OpenSTA, and reported in the library's
//! own units. The always-on tests use an NLDM library made here from the built-in one
//! (tables whose delays grow with input slew and output load), so they need no
//! third-party file. The foundry tests read SkyWater sky130 hd from `$BUMPMUX_PDK_DIR`;
//! without it they say that they skip, and under `CI=true` they fail.

use eda::tools::{self, Tool};
use std::path::{Path, PathBuf};
use std::process::Command;

mod cell_models;

fn tools_here() -> bool {
    for t in [Tool::Yosys, Tool::Sta] {
        if let Err(e) = tools::find(t) {
            if std::env::var("CI").is_ok_and(|v| v == "true") {
                panic!("CI=true and a tool is missing: {e}");
            }
            eprintln!("SKIPPED (not under CI): {e}");
            return false;
        }
    }
    true
}

/// The sky130 hd typical-corner library, if `$BUMPMUX_PDK_DIR` holds it.
fn sky130() -> Option<PathBuf> {
    let dir = std::env::var_os("BUMPMUX_PDK_DIR").filter(|d| !d.is_empty());
    let found = dir.as_ref().and_then(|d| {
        ["sky130hd_tt.lib.gz", "sky130hd_tt.lib"]
            .iter()
            .map(|f| Path::new(d).join(f))
            .find(|p| p.is_file())
    });
    if found.is_none() {
        let why = format!(
            "no sky130hd_tt.lib(.gz) in BUMPMUX_PDK_DIR ({:?})",
            dir.unwrap_or_default()
        );
        if std::env::var("CI").is_ok_and(|v| v == "true") {
            panic!("CI=true and {why}");
        }
        eprintln!("SKIPPED (not under CI): {why}");
    }
    found
}

/// The delay a scalar value `v` becomes at (slew, load) in the NLDM copy.
fn nldm_value(v: f64, slew: f64, load: f64) -> f64 {
    v * (1.0 + 0.5 * slew / 0.1) + 2.0 * load
}

const SLEWS: [f64; 3] = [0.005, 0.05, 0.2];
const LOADS: [f64; 3] = [0.0005, 0.004, 0.02];

/// The built-in library with every scalar delay and transition made a 3×3 table over
/// input slew and output load (ns, pF), and every area in µm².
fn nldm_library(dir: &Path) -> PathBuf {
    let t = eda::liberty::BUILT_IN_TEXT.replace("library (bumpmux_ge)", "library (nldm45)");
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let template = format!(
        "  lu_table_template (del_3x3) {{\n    variable_1 : input_net_transition;\n    variable_2 : total_output_net_capacitance;\n    index_1 (\"{}\");\n    index_2 (\"{}\");\n  }}\n",
        list(&SLEWS),
        list(&LOADS)
    );
    let mut out = String::new();
    let mut in_constraint = false;
    for line in t.lines() {
        let trimmed = line.trim();
        if trimmed.starts_with("cell (INV)") {
            out += &template;
        }
        if trimmed.starts_with("timing_type : setup_rising")
            || trimmed.starts_with("timing_type : hold_rising")
        {
            in_constraint = true;
        }
        if trimmed == "}" {
            in_constraint = false;
        }
        let table = [
            "cell_rise",
            "cell_fall",
            "rise_transition",
            "fall_transition",
        ]
        .iter()
        .find(|k| trimmed.starts_with(&format!("{k} (scalar)")));
        match (table, in_constraint) {
            (Some(k), false) => {
                let v: f64 = trimmed
                    .split('"')
                    .nth(1)
                    .and_then(|v| v.parse().ok())
                    .unwrap();
                let rows: Vec<String> = SLEWS
                    .iter()
                    .map(|&s| {
                        let r: Vec<f64> = LOADS.iter().map(|&l| nldm_value(v, s, l)).collect();
                        format!("\"{}\"", list(&r))
                    })
                    .collect();
                out += &format!(
                    "        {k} (del_3x3) {{ index_1 (\"{}\"); index_2 (\"{}\"); values ({}); }}\n",
                    list(&SLEWS),
                    list(&LOADS),
                    rows.join(", ")
                );
            }
            _ => match trimmed
                .strip_prefix("area : ")
                .and_then(|a| a.strip_suffix(';'))
            {
                Some(a) => {
                    out += &format!("    area : {:.4};\n", a.parse::<f64>().unwrap() * 0.798)
                }
                None => out += &format!("{line}\n"),
            },
        }
    }
    let p = dir.join("nldm45.lib");
    std::fs::write(&p, out).unwrap();
    p
}

fn area(config: &Path, lib: Option<&Path>, work: &Path, extra: &[&str]) -> std::process::Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_bumpmux"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"))
        .arg("area")
        .arg(config)
        .args(["--format", "json", "--work"])
        .arg(work)
        .args(extra)
        .env_remove("BUMPMUX_LIBERTY");
    if let Some(l) = lib {
        c.arg("--liberty").arg(l);
    }
    c.output().unwrap()
}

fn json(out: &std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn the_nldm_reader_reads_tables_at_their_indices() {
    let dir = tempfile::tempdir().unwrap();
    let lib = eda::liberty::read(&nldm_library(dir.path()), &[]).unwrap();
    assert_eq!(lib.time_unit_ps, 1000.0);
    assert!((lib.nand2_area - 0.798).abs() < 1e-9, "{}", lib.nand2_area);
    let nand = lib.cell("NAND2").unwrap();
    let arc = &nand.outputs[0].arcs[0];
    let rise = arc.cell_rise.as_ref().unwrap();
    assert_eq!(rise.index_1, SLEWS);
    assert_eq!(rise.index_2, LOADS);
    let scalar = eda::liberty::built_in().unwrap();
    let v = scalar.cell("NAND2").unwrap().outputs[0].arcs[0].delay(0.0, 0.0);
    for &s in &SLEWS {
        for &l in &LOADS {
            let got = arc.delay(s, l);
            assert!(
                (got - nldm_value(v, s, l)).abs() < 1e-9,
                "({s}, {l}): {got}"
            );
        }
    }
    // Between indices the table is bilinear, and linear in each variable here.
    let mid = arc.delay(0.0275, 0.00225);
    assert!((mid - nldm_value(v, 0.0275, 0.00225)).abs() < 1e-9, "{mid}");
    let dff = lib.cell("DFF").unwrap();
    assert!(dff.input("D").unwrap().setup.is_some());
}

/// OpenSTA sees the tables: loads and slews lengthen the same netlist's paths, and
/// on the scalar library it agrees with the stitched estimate within 5%.
#[test]
fn opensta_times_the_nldm_library_slower_than_the_scalar_one() {
    if !tools_here() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let lib = nldm_library(dir.path());
    let cfg = Path::new("configs/minimal.toml");
    let units = ["--units", "phong"];
    let scalar = json(&area(cfg, None, &dir.path().join("s"), &units));
    let nldm = json(&area(cfg, Some(&lib), &dir.path().join("n"), &units));
    let arrival = |j: &serde_json::Value| {
        j["units"][0]["sign_off"]["in_to_out"]["arrival_ps"]
            .as_f64()
            .unwrap()
    };
    let (a_s, a_n) = (arrival(&scalar), arrival(&nldm));
    assert!(a_s > 1000.0, "scalar arrival {a_s} ps");
    assert!(a_n > 1.1 * a_s, "NLDM {a_n} ps against scalar {a_s} ps");
    let estimate = scalar["units"][0]["timing"]["in_to_out"]["delay_ps"]
        .as_f64()
        .unwrap();
    assert!(
        (estimate / a_s - 1.0).abs() < 0.05,
        "stitched {estimate} ps, OpenSTA {a_s} ps"
    );
    assert_eq!(nldm["units"][0]["sign_off"]["version"], "2.0.17");
}

/// A calibration claiming the library is 2.5 times faster than it is: placement puts the
/// slowest op alone in a stage that OpenSTA finds far over the clock, and timing closure
/// cannot split it.
fn lying_calibration(lib: &eda::liberty::Liberty) -> rtlgen::delay::Calibration {
    let mut scale = rtlgen::delay::Scales::ONE;
    for c in rtlgen::delay::CLASSES {
        scale.set(c, 0.4);
    }
    rtlgen::delay::Calibration {
        library: lib.name.clone(),
        library_hash: eda::calibrate::mapping_hash(lib),
        scale,
        clk_to_q_ps: 10.0,
        setup_ps: 0.0,
        guard: 0.05,
    }
}

/// A clock target OpenSTA cannot pass, even after timing closure, is a non-zero exit that
/// names the stage's path.
#[test]
fn a_missed_clock_target_fails_and_names_its_path() {
    if !tools_here() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let lib_path = nldm_library(dir.path());
    let lib = eda::liberty::read(&lib_path, &[]).unwrap();
    let cal = lying_calibration(&lib);
    let cal_file = dir.path().join("lying.json");
    std::fs::write(&cal_file, serde_json::to_string(&cal).unwrap()).unwrap();
    let base = hwmodel::config::load(Path::new("configs/minimal.toml")).unwrap();
    // Just above the slowest op with none split: few stages, a short synthesis.
    let clock = 1.1 * explore::clocks::floors(&base, &cal).unwrap()[0].0;
    let text = std::fs::read_to_string("configs/minimal.toml")
        .unwrap()
        .replace(
            "[pipeline]\n",
            &format!("[pipeline]\nclock_ps = {}\n", clock.ceil()),
        );
    let cfg = dir.path().join("fast.toml");
    std::fs::write(&cfg, text).unwrap();
    let cal_arg = cal_file.display().to_string();
    let out = area(
        &cfg,
        Some(&lib_path),
        &dir.path().join("w"),
        // Two placements are enough to show closure giving up: each one is a synthesis.
        &[
            "--units",
            "phong",
            "--calibration",
            &cal_arg,
            "--placements",
            "2",
        ],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("OpenSTA misses") && err.contains("WNS") && err.contains("->"),
        "{err}"
    );
    // The report is still written, with both placements tried and the target missed.
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let tries = j["closure"][0]["tries"].as_array().unwrap();
    assert_eq!(tries.len(), 2, "{}", j["closure"]);
    assert!(
        tries.iter().all(|t| t[2].as_f64().unwrap() < 0.0),
        "{tries:?}"
    );
}

/// Unpipelined, `area` on a foundry library fits nothing, but gives the model's delay
/// column in the library's ps when a fit is at hand (`--calibration`, or the cache), and
/// says so; with none, the column is in the built-in library's ps and the page says that.
#[test]
fn the_model_delay_column_is_in_the_library_s_ps_when_a_fit_is_at_hand() {
    if !tools_here() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let lib_path = nldm_library(dir.path());
    let lib = eda::liberty::read(&lib_path, &[]).unwrap();
    let cal_file = dir.path().join("lying.json");
    std::fs::write(
        &cal_file,
        serde_json::to_string(&lying_calibration(&lib)).unwrap(),
    )
    .unwrap();
    // An empty cache: no fit of this library is in it.
    let cache = dir.path().join("cache");
    let page = |extra: &[&std::ffi::OsStr]| {
        let out = Command::new(env!("CARGO_BIN_EXE_bumpmux"))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(["area", "configs/minimal.toml", "--units", "phong", "--work"])
            .arg(dir.path().join("w"))
            .arg("--liberty")
            .arg(&lib_path)
            .args(extra)
            .env("BUMPMUX_CACHE_DIR", &cache)
            .env_remove("BUMPMUX_LIBERTY")
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        // The model ps of the first block row (the last column).
        let model_ps: f64 = text
            .lines()
            .find(|l| l.starts_with("| interpolator |"))
            .and_then(|l| l.trim_end_matches('|').rsplit('|').next())
            .and_then(|c| c.trim().parse().ok())
            .unwrap_or_else(|| panic!("no interpolator row with a model ps:\n{text}"));
        (text, model_ps)
    };
    let (without, built_in_ps) = page(&[]);
    assert!(
        without.contains("in the built-in library's ps, since no fit to this library is cached"),
        "{without}"
    );
    let (with, fitted_ps) = page(&["--calibration".as_ref(), cal_file.as_os_str()]);
    assert!(with.contains("fitted to this library"), "{with}");
    // The pinned fit scales every op class by 0.4.
    assert!(
        (fitted_ps / built_in_ps - 0.4).abs() < 0.01,
        "model ps {fitted_ps} with the fit, {built_in_ps} without"
    );
    assert!(
        !cache.join("calibration").exists(),
        "an unpipelined run fitted and cached a calibration"
    );
}

/// The delay model fitted to the NLDM copy: its ops are slower there than in the
/// scalar library they were measured on, its flip-flop's clock-to-Q longer; the fit
/// belongs to that library only, and a pinned fit is what places registers.
#[test]
fn a_calibration_fits_the_nldm_library_and_belongs_to_it() {
    if !tools_here() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let lib_path = nldm_library(dir.path());
    let lib = eda::liberty::read(&lib_path, &[]).unwrap();
    let pick = |cases: Vec<rtlgen::delay::Case>, names: &[&str]| -> Vec<rtlgen::delay::Case> {
        let v: Vec<_> = cases
            .into_iter()
            .filter(|c| names.contains(&c.name.as_str()))
            .collect();
        assert_eq!(v.len(), names.len());
        v
    };
    let ops = pick(
        rtlgen::delay::calibration_cases(),
        &["add s16+s16", "mul s8*s8", "select 16", "lut 6 -> 12"],
    );
    let chains = pick(rtlgen::delay::chain_cases(), &["lerp u8.8 by u6.6"]);
    let fit =
        eda::calibrate::fit_with(&lib, ops, chains, &dir.path().join("fit"), &|_, _| {}).unwrap();
    let cal = &fit.calibration;
    let built_in = rtlgen::delay::Calibration::built_in();
    for c in ["add", "mul", "select", "lut"] {
        let k = cal.scale.get(c);
        assert!((1.02..3.0).contains(&k), "{c}: scale {k}");
    }
    // Classes without a case keep the model's own constants.
    assert_eq!(cal.scale.get("shift"), 1.0);
    assert!(cal.clk_to_q_ps > built_in.clk_to_q_ps, "{cal:?}");
    assert!((0.05..=0.2).contains(&cal.guard), "{cal:?}");
    let file = dir.path().join("nldm.json");
    eda::calibrate::save(&fit, &file).unwrap();
    assert_eq!(&eda::calibrate::read(&file, &lib).unwrap(), cal);
    let wrong = eda::calibrate::read(&file, &eda::liberty::built_in().unwrap())
        .unwrap_err()
        .to_string();
    assert!(
        wrong.contains("not for") && wrong.contains("bumpmux calibrate"),
        "{wrong}"
    );
    // Pinned, it places registers for a clock in the library's ps, with no fit of its own.
    let text = std::fs::read_to_string("configs/minimal.toml")
        .unwrap()
        .replace("[pipeline]\n", "[pipeline]\nclock_ps = 2500\n");
    let cfg = dir.path().join("p.toml");
    std::fs::write(&cfg, text).unwrap();
    let gen = |lib: Option<&Path>, cal: Option<&Path>| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_bumpmux"));
        c.arg("gen")
            .arg(&cfg)
            .args(["--unit", "phong", "--out"])
            .arg(dir.path().join("g"));
        if let Some(l) = lib {
            c.arg("--liberty").arg(l);
        }
        if let Some(f) = cal {
            c.arg("--calibration").arg(f);
        }
        let out = c.env_remove("BUMPMUX_LIBERTY").output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).to_string()
    };
    let unpipelined = |s: &str| -> f64 {
        s.split("unpipelined path ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let on_nldm = gen(Some(&lib_path), Some(&file));
    let on_built_in = gen(None, None);
    assert!(on_nldm.contains("of nldm45"), "{on_nldm}");
    assert!(
        unpipelined(&on_nldm) > 1.05 * unpipelined(&on_built_in),
        "{on_nldm}\n{on_built_in}"
    );
}

/// sky130 end to end: mapped without its isolation, tap, fill, clock and delay cells,
/// reported in µm², timed by OpenSTA, and the mapped netlist simulated at gate level
/// with cell models from its Liberty functions.
#[test]
fn sky130_maps_reports_in_um2_and_simulates_at_gate_level() {
    if !tools_here() {
        return;
    }
    let Some(lib) = sky130() else { return };
    let dir = tempfile::tempdir().unwrap();
    let work = dir.path().join("w");
    let out = area(
        Path::new("configs/minimal.toml"),
        Some(&lib),
        &work,
        &["--units", "phong", "--gate-level", "300"],
    );
    let j = json(&out);
    let u = &j["units"][0];
    let ge = u["area_ge"].as_f64().unwrap();
    assert!(ge > 5000.0, "{ge} GE");
    // No excluded cell is in any mapped netlist.
    let excluded: Vec<String> = j["excluded"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["cell"].as_str().unwrap().to_string())
        .collect();
    assert!(
        excluded.iter().any(|c| c.contains("lpflow_isobufsrc")),
        "{excluded:?}"
    );
    assert!(
        excluded.iter().any(|c| c.contains("clkbuf")),
        "{excluded:?}"
    );
    let mut mapped = 0;
    let mut files = vec![work.clone()];
    while let Some(d) = files.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                files.push(p);
            } else if p.file_name().is_some_and(|f| f == "mapped.v") {
                let netlist = std::fs::read_to_string(&p).unwrap();
                mapped += netlist.matches("sky130_fd_sc_hd__").count();
                for c in &excluded {
                    assert!(
                        !netlist.contains(&format!("{c} ")),
                        "{} maps to excluded {c}",
                        p.display()
                    );
                }
            }
        }
    }
    assert!(
        mapped > 1000,
        "{mapped} sky130 cells in the mapped netlists"
    );
    // OpenSTA's path in the library's ns, reported in ps: tens of nanoseconds unpipelined.
    let so = &u["sign_off"];
    let arrival = so["in_to_out"]["arrival_ps"].as_f64().unwrap();
    assert!((5_000.0..200_000.0).contains(&arrival), "{arrival} ps");
    // Gate level: both simulators passed every vector (the command fails otherwise).
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("gate-level in verilator: 3") && err.contains(" 0 failed"),
        "{err}"
    );
}

/// Simulate `netlist` (cells of `lib`, one input `a`, one output `y`) in Icarus with a
/// random bit on `a` each `period_ps` for `cycles` periods, and price its edges.
fn chain_energy(
    netlist: &str,
    lib: &eda::liberty::Liberty,
    period_ps: u64,
    cycles: u64,
    dir: &Path,
) -> eda::power::Power {
    let used = eda::cell_models::cells_used([netlist], lib);
    let cells = eda::cell_models::cell_models(lib, &used).unwrap();
    std::fs::write(dir.join("chain.v"), netlist).unwrap();
    std::fs::write(dir.join("cells.v"), &cells.text).unwrap();
    let tb = format!(
        "`timescale 1ps/1ps\nmodule tb;\n  reg a;\n  wire y;\n  integer k;\n  chain dut(.a(a), .y(y));\n  initial begin\n    $dumpfile(\"wave.vcd\");\n    a = 0;\n    #{h};\n    $dumpvars(0, dut);\n    for (k = 0; k < {cycles}; k = k + 1) begin\n      #{period_ps} a = $random;\n    end\n    $finish;\n  end\nendmodule\n",
        h = period_ps / 2
    );
    std::fs::write(dir.join("tb.v"), tb).unwrap();
    let ok = Command::new("iverilog")
        .current_dir(dir)
        .args(["-o", "sim.vvp", "-s", "tb", "tb.v", "chain.v", "cells.v"])
        .status()
        .unwrap()
        .success();
    assert!(ok, "iverilog failed in {}", dir.display());
    assert!(Command::new("vvp")
        .current_dir(dir)
        .args(["-n", "sim.vvp"])
        .status()
        .unwrap()
        .success());
    let design = eda::power::Design::flat(netlist, &["y"], lib);
    eda::power::price(
        &dir.join("wave.vcd"),
        &design,
        lib,
        cycles,
        period_ps as f64,
    )
    .unwrap()
}

/// Energy from simulated edges against OpenSTA where its propagation is exact: a chain of
/// ten sky130 inverters, its input toggling half the clocks (OpenSTA: activity 0.5).
#[test]
fn power_of_an_inverter_chain_agrees_with_opensta() {
    if !tools_here() {
        return;
    }
    let Some(path) = sky130() else { return };
    let lib = eda::liberty::read(&path, &[]).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let inv = "sky130_fd_sc_hd__inv_1";
    let mut n = String::from("module chain(a, y);\n  input a;\n  output y;\n");
    for k in 0..9 {
        n += &format!("  wire n{k};\n");
    }
    for k in 0..10 {
        let i = if k == 0 {
            "a".to_string()
        } else {
            format!("n{}", k - 1)
        };
        let o = if k == 9 {
            "y".to_string()
        } else {
            format!("n{k}")
        };
        n += &format!("  {inv} u{k} (.A({i}), .Y({o}));\n");
    }
    n += "endmodule\n";
    let ours = chain_energy(&n, &lib, 10_000, 4000, dir.path());
    let sta = eda::sta::report_power(
        &[("chain".into(), n.clone())],
        "chain",
        &lib,
        10_000.0,
        0.5,
        &dir.path().join("sta"),
    )
    .unwrap();
    let (i, s) = (
        ours.microwatts(ours.internal_fj),
        ours.microwatts(ours.switching_fj),
    );
    // The stimulus's own activity: OpenSTA assumes exactly 0.5.
    let edges_per_cycle = ours.toggles as f64 / ours.cycles as f64 / 11.0;
    let norm = 0.5 / edges_per_cycle;
    // By hand: each of the 11 nets has the input's edges; ten drive one inverter input
    // each, the last a fan-out-of-four load. ½·C·V² per edge; fJ per 10 ns is 0.1 µW.
    let c = lib.cell(inv).unwrap().input("A").unwrap().capacitance * lib.cap_unit_ff;
    let load = 10.0 * c + lib.fo4_load() * lib.cap_unit_ff;
    let by_hand = 0.5 * load * lib.voltage * lib.voltage * edges_per_cycle / 10.0;
    eprintln!(
        "inverter chain, {edges_per_cycle:.3} edges a cycle: internal {i:.3} µW, switching {s:.3} µW \
         (by hand {by_hand:.3}); OpenSTA at 0.5: internal {:.3} µW, switching {:.3} µW",
        sta.internal_w * 1e6,
        sta.switching_w * 1e6
    );
    assert!(
        (0.45..0.55).contains(&edges_per_cycle),
        "{edges_per_cycle} edges a cycle"
    );
    assert!(
        (s / by_hand - 1.0).abs() < 0.02,
        "switching {s:.3} µW against ½·C·V²·edges·f by hand, {by_hand:.3} µW"
    );
    let sta_s = sta.switching_w * 1e6;
    assert!(
        (s * norm / sta_s - 1.0).abs() < 0.10,
        "switching {:.3} µW at activity 0.5 against OpenSTA's {sta_s:.3} µW",
        s * norm
    );
    // OpenSTA 2.0.17 charges rise_power + fall_power on every transition (one sky130
    // inverter at one table point gives exactly their sum); the Liberty tables are each
    // edge's own energy, which is what is counted here, so its figure is twice ours.
    let sta_i = sta.internal_w * 1e6 / 2.0;
    assert!(
        (i * norm / sta_i - 1.0).abs() < 0.10,
        "internal {:.3} µW at activity 0.5 against half OpenSTA's, {sta_i:.3} µW",
        i * norm
    );
}

/// Energy with only the clock switching, against OpenSTA with no input activity: minimal
/// phong pipelined on sky130 (the calibration pinned to the one in docs/), every fragment
/// the same.
#[test]
fn clock_only_power_agrees_with_opensta() {
    if !tools_here() {
        return;
    }
    let Some(path) = sky130() else { return };
    let dir = tempfile::tempdir().unwrap();
    let setup = explore::Setup::new(hwmodel::config::Limits::default(), Some(&path), &[])
        .unwrap()
        .with_calibration_file(Some(Path::new(
            "docs/calibration/sky130_fd_sc_hd__tt_025C_1v80.json",
        )));
    let text = std::fs::read_to_string("configs/minimal.toml")
        .unwrap()
        .replace("[pipeline]\n", "[pipeline]\nclock_ps = 20000\n");
    let cfg_path = dir.path().join("p.toml");
    std::fs::write(&cfg_path, text).unwrap();
    let cfg = explore::load(&cfg_path, &setup).unwrap();
    let unit = hwmodel::Unit::Phong;
    let run = explore::area::synthesize(&setup, &cfg, &[unit], &dir.path().join("w")).unwrap();
    let a = &run.areas[0];
    assert!(
        a.latency >= 1 && a.register_bits > 0,
        "{} stages",
        a.latency
    );
    let inputs =
        hwmodel::vectors::Layout::new(&hwmodel::vectors::Model::new(&cfg, unit), 0, 0, vec![])
            .inputs
            .len();
    let same = |_: hwmodel::Unit, n: u64| Ok(vec![vec![0i128; inputs]; n as usize]);
    let ours = explore::energy::power_of(&run.mapped(), 200, &same, &dir.path().join("p")).unwrap();
    let p = &ours[0].1;
    let mut files = vec![(run.built[0].rtl.top.clone(), a.sign_off.top_netlist.clone())];
    files.extend(eda::gates::block_netlists(a).unwrap());
    let sta = eda::sta::report_power(
        &files,
        &run.built[0].rtl.top,
        &run.liberty,
        20_000.0,
        0.0,
        &dir.path().join("sta"),
    )
    .unwrap();
    let (i, s) = (p.microwatts(p.internal_fj), p.microwatts(p.switching_fj));
    eprintln!(
        "clock only, {} register bits: internal {i:.2} µW, switching {s:.2} µW, clock {:.0}% of it; OpenSTA internal {:.2} µW, switching {:.2} µW",
        a.register_bits + a.block_register_bits,
        100.0 * p.clock_fj / p.energy_fj(),
        sta.internal_w * 1e6,
        sta.switching_w * 1e6
    );
    // Nothing but the clock net and the flip-flops' clock pins switches.
    assert!(
        p.clock_fj > 0.99 * (p.internal_fj + p.switching_fj),
        "{p:?}"
    );
    // OpenSTA 2.0.17 charges rise_power + fall_power on every edge (see the inverter
    // chain), so its internal figure is twice the tables' per-edge energy; and it counts no
    // switching on an ideal clock net, which is counted here (its pins' capacitance).
    let sta_i = sta.internal_w * 1e6 / 2.0;
    assert!(
        (i / sta_i - 1.0).abs() < 0.10,
        "internal {i:.2} µW against half OpenSTA's, {sta_i:.2} µW"
    );
    assert_eq!(sta.switching_w, 0.0);
    assert!(s > 0.0);
}
