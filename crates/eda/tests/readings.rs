//! One comparison of readings: on a vector set with one expected line corrupted, the
//! model, the compiled reading and the RTL in Icarus and in Verilator each report the same
//! typed mismatch (the vector, its inputs by port, the corrupted expectation and the true
//! outputs), and agree on every vector of the clean set.
//!
//! Under CI=true a missing simulator fails this test; elsewhere it is skipped.

use eda::flow::build;
use eda::readings::{check_readings, Reading, Subject, VectorSet};
use eda::sim::{SimFlags, Simulator, Stimulus};
use eda::tools::{self, Tool};
use hwmodel::{config, Unit};
use std::path::PathBuf;

fn simulators() -> bool {
    for t in [Tool::Iverilog, Tool::Vvp, Tool::Verilator] {
        if let Err(e) = tools::find(t) {
            if std::env::var("CI").is_ok_and(|v| v == "true") {
                panic!("CI=true and a simulator is missing: {e}");
            }
            eprintln!("SKIPPED (not under CI): {e}");
            return false;
        }
    }
    true
}

#[test]
fn every_reading_names_the_same_corrupted_vector() {
    if !simulators() {
        return;
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let cfg = config::load(&root.join("configs/minimal.toml")).unwrap();
    let unit = Unit::Proposed;
    let u = build(&cfg, unit).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("vectors");
    let (layout, _) = hwmodel::vectors::write_set(&cfg, unit, 200, 5, &dir, &|_| {}).unwrap();
    let subject = Subject {
        cfg: &cfg,
        unit,
        net: &u.net,
        rtl: &u.rtl,
        gate_rtl: None,
        testbench: &u.testbench,
        work: &tmp.path().join("sim"),
        stimulus: Stimulus::default(),
        flags: SimFlags::default(),
    };
    let set = VectorSet {
        dir: &dir,
        layout: &layout,
    };
    let all = [
        Reading::Model,
        Reading::Compiled,
        Reading::Rtl(Simulator::Icarus),
        Reading::Rtl(Simulator::Verilator),
    ];
    for c in check_readings(&subject, set, &all, 1).unwrap() {
        assert!(c.passed(), "{}: {:?}", c.reading, c.first);
        assert_eq!((c.agreed, c.compared), (layout.vectors, layout.vectors));
    }

    // Flip the last hex digit of one expected line, after the extremes set.
    let k = layout.extremes as usize + 17;
    let path = dir.join("expected.hex");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let clean = lines[k].clone();
    let last = lines[k].pop().unwrap().to_digit(16).unwrap();
    lines[k].push(char::from_digit(last ^ 1, 16).unwrap());
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();

    let fmts = eda::readings::port_formats(&layout.outputs);
    let decode = |line: &str| hwmodel::vectors::unpack_hex(line, &fmts).unwrap();
    let ifmts = eda::readings::port_formats(&layout.inputs);
    let inputs_line = std::fs::read_to_string(dir.join("inputs.hex")).unwrap();
    let inputs = hwmodel::vectors::unpack_hex(inputs_line.lines().nth(k).unwrap(), &ifmts).unwrap();
    for c in check_readings(&subject, set, &all, 1).unwrap() {
        assert!(!c.passed(), "{} missed the corrupted vector", c.reading);
        let m = c
            .first
            .unwrap_or_else(|| panic!("{}: no mismatch", c.reading));
        assert_eq!(m.reading, c.reading);
        assert_eq!(m.vector, k as u64, "{m}");
        let names = |ports: &[hwmodel::vectors::PortLayout]| -> Vec<String> {
            ports.iter().map(|p| p.name.clone()).collect()
        };
        assert_eq!(
            m.inputs.iter().map(|p| p.0.clone()).collect::<Vec<_>>(),
            names(&layout.inputs)
        );
        assert_eq!(
            m.inputs.iter().map(|p| p.1).collect::<Vec<_>>(),
            inputs,
            "{m}"
        );
        assert_eq!(
            m.expected.iter().map(|p| p.1).collect::<Vec<_>>(),
            decode(&lines[k]),
            "{m}"
        );
        assert_eq!(
            m.actual.iter().map(|p| p.1).collect::<Vec<_>>(),
            decode(&clean),
            "{m}"
        );
        assert!(m.to_string().contains(&format!("vector {k}")), "{m}");
    }

    // A gate-level reading needs the mapped netlist.
    let e = check_readings(&subject, set, &[Reading::GateLevel(Simulator::Icarus)], 1).unwrap_err();
    assert!(matches!(e, eda::Error::NoGateLevel { .. }), "{e}");
}
