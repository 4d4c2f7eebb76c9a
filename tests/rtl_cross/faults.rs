//! Deliberate faults the testbench must catch: a 1-LSB error, a lost reset, an X on a
//! valid output.

use super::*;

#[test]
fn testbench_catches_a_one_lsb_error() {
    if !simulators() {
        return;
    }
    let cfg = load("minimal");
    let u = build(&cfg, Unit::Proposed).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let vec_dir = dir.path().join("vectors");
    let (layout, _) = vectors::write_set(&cfg, Unit::Proposed, 200, 3, &vec_dir, &|_| {}).unwrap();
    // Flip the LSB of vector 45's expected blue code.
    let exp = vec_dir.join("expected.hex");
    let text = std::fs::read_to_string(&exp).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let last = lines[45].pop().unwrap();
    let flipped = char::from_digit(last.to_digit(16).unwrap() ^ 1, 16).unwrap();
    lines[45].push(flipped);
    std::fs::write(&exp, lines.join("\n") + "\n").unwrap();
    for s in [Simulator::Icarus, Simulator::Verilator] {
        let j = SimJob {
            rtl: &u.rtl,
            testbench: &u.testbench,
            inputs_hex: &vec_dir.join("inputs.hex"),
            expected_hex: &exp,
            vectors: layout.vectors,
            work: dir.path(),
            vcd: None,
            stimulus: eda::sim::Stimulus::from_env(),
            flags: eda::sim::SimFlags::default(),
        };
        let r = sim::simulate(s, &j).unwrap();
        assert_eq!(
            (r.passed, r.failed),
            (layout.vectors - 1, 1),
            "{}",
            s.name()
        );
        let m = r.first_mismatch.expect("mismatch line");
        assert!(m.starts_with("MISMATCH vector 45 "), "{m}");
    }
    // The waveform window around the failure (what `verify --vcd` dumps).
    let vcd_dir = dir.path().join("vcd");
    let j = SimJob {
        rtl: &u.rtl,
        testbench: &u.testbench,
        inputs_hex: &vec_dir.join("inputs.hex"),
        expected_hex: &exp,
        vectors: layout.vectors,
        work: &vcd_dir,
        vcd: Some((40, 60)),
        stimulus: eda::sim::Stimulus::from_env(),
        flags: eda::sim::SimFlags::default(),
    };
    sim::simulate(Simulator::Icarus, &j).unwrap();
    let wave = std::fs::read_to_string(vcd_dir.join("icarus/wave.vcd")).unwrap();
    assert!(
        wave.contains("$enddefinitions") && wave.contains("#"),
        "wave.vcd has no samples"
    );
}

#[test]
fn testbench_catches_a_lost_reset_and_an_x_on_a_valid_output() {
    if !simulators() {
        return;
    }
    let cfg = load("pipelined");
    let u = build(&cfg, Unit::Phong).unwrap();
    assert!(u.rtl.latency >= 2, "latency {}", u.rtl.latency);
    let top = u.rtl.top.clone();
    let dir = tempfile::tempdir().unwrap();
    for s in [Simulator::Icarus, Simulator::Verilator] {
        // The unmodified unit passes with bubbles, random idle data and a mid-stream reset.
        let (p, f, m, n) =
            simulate_edited(&u, |_, t| t.to_string(), 300, s, &dir.path().join("ok"));
        assert_eq!((p, f), (n, 0), "{}: {m}", s.name());
        // A valid pipeline that ignores reset: the vectors in flight come out twice.
        let no_reset = |module: &str, t: &str| {
            if module == top {
                t.replace("if (rst) valid_pipe <=", "if (1'b0) valid_pipe <=")
            } else {
                t.to_string()
            }
        };
        let (_, f, m, _) = simulate_edited(&u, no_reset, 300, s, &dir.path().join("rst"));
        assert!(f > 0, "{}: a valid pipeline without reset passed", s.name());
        assert!(m.starts_with("MISMATCH"), "{m}");
        // An X forced onto one output bit: Icarus is four-state (Verilator has no X).
        if s != Simulator::Icarus {
            continue;
        }
        let x_bit = |module: &str, t: &str| {
            if module == top {
                t.replacen("    assign r = ", "    assign r = 8'b0000000x ^ ", 1)
            } else {
                t.to_string()
            }
        };
        let (_, f, m, _) = simulate_edited(&u, x_bit, 100, s, &dir.path().join("x"));
        assert!(f > 0, "{}: an X on a valid output passed", s.name());
        assert!(m.contains("X on a valid output"), "{}: {m}", s.name());
    }
}
