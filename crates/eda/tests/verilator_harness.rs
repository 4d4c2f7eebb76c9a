//! The Verilator C++ harness against the Verilog testbench it replaces in Verilator:
//! identical verdicts and first-mismatch lines on corrupted vector sets (combinational
//! and pipelined units, default and non-default stimulus options, a timeout), ports wider
//! than 64 bits, the build cache, and clear errors for short vector files.
//!
//! Under CI=true a missing simulator fails these tests; elsewhere they are skipped.

use eda::flow::{build, UnitRtl};
use eda::sim::{self, SimJob, SimResult, Simulator};
use eda::tools::{self, Tool};
use eda::Error;
use hwmodel::vectors::{self, Layout, PortLayout};
use hwmodel::{config, Resolved, Unit};
use rtlgen::testbench;
use rtlgen::testbench::Testbench;
use rtlgen::verilog::{Rtl, RtlFile};
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Are the simulators here? Under CI their absence is a failure, never a skip. Also
/// points the build cache at a directory of this test process, so that cache hits and
/// misses are its own and the user's cache is left alone. The directory is under Cargo's
/// scratch folder for tests (`target/tmp`), not the system's temporary folder, where
/// every run left one behind.
fn simulators() -> bool {
    static CACHE: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    CACHE.get_or_init(|| {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("harness-cache-{}", std::process::id()));
        std::env::set_var("BUMPMUX_CACHE_DIR", &dir);
        dir
    });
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

fn load(name: &str) -> Resolved {
    config::load(&root().join(format!("configs/{name}.toml"))).unwrap()
}

/// Flip the low bit of the last hex digit of each listed line.
fn corrupt(path: &Path, lines_to_flip: &[usize]) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for &k in lines_to_flip {
        let last = lines[k].pop().unwrap();
        lines[k].push(char::from_digit(last.to_digit(16).unwrap() ^ 1, 16).unwrap());
    }
    std::fs::write(path, lines.join("\n") + "\n").unwrap();
}

fn run(s: Simulator, rtl: &Rtl, tb: &Testbench, vec_dir: &Path, n: u64, work: &Path) -> SimResult {
    sim::simulate(
        s,
        &SimJob {
            rtl,
            testbench: tb,
            inputs_hex: &vec_dir.join("inputs.hex"),
            expected_hex: &vec_dir.join("expected.hex"),
            vectors: n,
            work,
            vcd: None,
            stimulus: sim::Stimulus::default(),
            flags: sim::SimFlags::default(),
        },
    )
    .unwrap()
}

/// The lines both benches print that carry the verdict.
fn verdict_lines(text: &str) -> Vec<String> {
    text.lines()
        .filter(|l| l.starts_with("MISMATCH") || l.starts_with("TIMEOUT") || l.ends_with(" failed"))
        .map(str::to_string)
        .collect()
}

/// Rerun both compiled benches of `work` with extra plusargs; returns their verdict lines.
fn rerun_both(work: &Path, vec_dir: &Path, n: u64, extra: &[&str]) -> (Vec<String>, Vec<String>) {
    let vec = format!("+VEC={}", vec_dir.join("inputs.hex").display());
    let exp = format!("+EXP={}", vec_dir.join("expected.hex").display());
    let vvp = tools::find(Tool::Vvp).unwrap();
    let icarus = Command::new(&vvp.path)
        .args(["-n", "sim.vvp", &vec, &exp])
        .args(extra)
        .current_dir(work.join("icarus"))
        .output()
        .unwrap();
    let harness = Command::new(work.join("verilator/obj/sim"))
        .args([vec.as_str(), exp.as_str(), &format!("+N={n}")])
        .args(extra)
        .output()
        .unwrap();
    assert!(harness.status.success(), "{harness:?}");
    (
        verdict_lines(&String::from_utf8_lossy(&icarus.stdout)),
        verdict_lines(&String::from_utf8_lossy(&harness.stdout)),
    )
}

/// Both benches on one unit with corrupted expected outputs: the same counts and the same
/// first mismatch line (vector, cycle, inputs, expected, got), under the default stimulus
/// and under other seeds, bubble rates and reset points. Corrupted: an early vector, the
/// two on either side of the mid-stream reset (N/2) and the last.
fn benches_agree(u: &UnitRtl, cfg: &Resolved, count: u64) {
    let work = tempfile::tempdir().unwrap();
    let vec_dir = work.path().join("vectors");
    let (layout, _) = vectors::write_set(cfg, u.net.unit, count, 17, &vec_dir, &|_| {}).unwrap();
    let n = layout.vectors;
    let half = n as usize / 2;
    let flips = [45, half - 1, half, n as usize - 1];
    corrupt(&vec_dir.join("expected.hex"), &flips);
    let icarus = run(
        Simulator::Icarus,
        &u.rtl,
        &u.testbench,
        &vec_dir,
        n,
        work.path(),
    );
    let harness = run(
        Simulator::Verilator,
        &u.rtl,
        &u.testbench,
        &vec_dir,
        n,
        work.path(),
    );
    let first = format!("MISMATCH vector {} ", flips.iter().min().unwrap());
    for r in [&icarus, &harness] {
        assert_eq!(
            (r.passed, r.failed),
            (n - flips.len() as u64, flips.len() as u64),
            "{}: {:?}",
            r.sim.name(),
            r.first_mismatch
        );
        let m = r.first_mismatch.as_deref().unwrap_or_default();
        assert!(m.starts_with(&first), "{}: {m}", r.sim.name());
    }
    assert_eq!(icarus.first_mismatch, harness.first_mismatch);
    for extra in [
        &["+SEED=7", "+BUBBLE=100", "+RESET_AT=3"][..],
        &["+SEED=123456789", "+BUBBLE=0", "+RESET_AT=-1"],
        // Several resets, back to back and spread out: both benches drop and resend alike.
        &[
            "+SEED=99",
            "+BUBBLE=40",
            "+RESET_AT=10",
            "+RESETS=4",
            "+RESET_GAP=0",
        ],
        &["+SEED=5", "+RESET_AT=0", "+RESETS=3", "+RESET_GAP=200"],
        &["+BUBBLE=-1"], // every cycle a bubble, as Verilog compares unsigned: a timeout
    ] {
        let (a, b) = rerun_both(work.path(), &vec_dir, n, extra);
        eprintln!("{} {extra:?}: {b:?}", u.rtl.top);
        assert!(
            a.last().is_some_and(|l| l.ends_with(" failed")),
            "{extra:?}: {a:?}"
        );
        assert_eq!(a, b, "{extra:?}");
    }
}

#[test]
fn harness_and_testbench_agree_on_a_corrupted_set_of_a_pipelined_unit() {
    if !simulators() {
        return;
    }
    let cfg = load("pipelined");
    let u = build(&cfg, Unit::Phong).unwrap();
    assert!(u.rtl.latency >= 2, "latency {}", u.rtl.latency);
    benches_agree(&u, &cfg, 1200);
}

#[test]
fn harness_and_testbench_agree_on_a_corrupted_set_of_a_combinational_unit() {
    if !simulators() {
        return;
    }
    let cfg = load("minimal");
    let u = build(&cfg, Unit::Proposed).unwrap();
    assert_eq!(u.rtl.latency, 0);
    benches_agree(&u, &cfg, 1500);
}

/// A hand-written unit with ports of 100, 64, 70 and a few bits (VlWide, QData, CData
/// in Verilator), one register stage.
fn wide_unit() -> (Rtl, Testbench, Layout) {
    let text = "module wideports (
    input  wire clk,
    input  wire rst,
    input  wire in_valid,
    input  wire [99:0] a,
    input  wire [4:0] b,
    input  wire [63:0] c,
    output wire out_valid,
    output wire [69:0] x,
    output wire [2:0] y
);
    reg v;
    reg [69:0] xr;
    reg [2:0] yr;
    always @(posedge clk) begin
        if (rst) v <= 1'b0; else v <= in_valid;
        xr <= a[99:30] ^ {b, c, 1'b1};
        yr <= a[2:0] + b[2:0];
    end
    assign out_valid = v;
    assign x = xr;
    assign y = yr;
endmodule
";
    let port = |name: &str, width, lsb| PortLayout {
        name: name.into(),
        width,
        signed: false,
        frac: 0,
        lsb,
    };
    let layout = Layout {
        unit: "wideports".into(),
        config: "hand-written".into(),
        config_hash: "0".into(),
        seed: 0,
        vectors: 0,
        extremes: 0,
        input_bits: 169,
        output_bits: 73,
        inputs: vec![port("a", 100, 69), port("b", 5, 64), port("c", 64, 0)],
        outputs: vec![port("x", 70, 3), port("y", 3, 0)],
        extreme_labels: Vec::new(),
    };
    let mut rtl = build(&load("minimal"), Unit::Phong).unwrap().rtl;
    rtl.top = "wideports".into();
    rtl.latency = 1;
    rtl.files = vec![RtlFile {
        module: "wideports".into(),
        text: text.into(),
    }];
    let tb = testbench::emit(&layout, 1, "wideports");
    (rtl, tb, layout)
}

#[test]
fn ports_wider_than_64_bits_are_driven_and_read_whole() {
    if !simulators() {
        return;
    }
    let (rtl, tb, _) = wide_unit();
    let work = tempfile::tempdir().unwrap();
    let vec_dir = work.path().join("vectors");
    std::fs::create_dir_all(&vec_dir).unwrap();
    let n = 400;
    let mut state = 0x9e3779b97f4a7c15u64;
    let mut next = move || {
        state ^= state << 7;
        state ^= state >> 9;
        state
    };
    let (mut ins, mut exps) = (String::new(), String::new());
    for _ in 0..n {
        let a = ((next() as u128) << 64 | next() as u128) & ((1u128 << 100) - 1);
        let b = (next() & 31) as u128;
        let c = next() as u128;
        let x = ((a >> 30) ^ (b << 65 | c << 1 | 1)) & ((1u128 << 70) - 1);
        let y = (a + b) & 7;
        vectors::pack_hex(
            [(a as i128, 100), (b as i128, 5), (c as i128, 64)],
            169,
            &mut ins,
        );
        vectors::pack_hex([(x as i128, 70), (y as i128, 3)], 73, &mut exps);
        ins.push('\n');
        exps.push('\n');
    }
    std::fs::write(vec_dir.join("inputs.hex"), ins).unwrap();
    std::fs::write(vec_dir.join("expected.hex"), exps).unwrap();
    for s in [Simulator::Icarus, Simulator::Verilator] {
        let r = run(s, &rtl, &tb, &vec_dir, n, work.path());
        assert_eq!(
            (r.passed, r.failed),
            (n, 0),
            "{}: {:?}",
            s.name(),
            r.first_mismatch
        );
    }
    // A wrong top bit of x (bit 72 of the line, in the third word of a VlWide<3>).
    let exp = vec_dir.join("expected.hex");
    let text = std::fs::read_to_string(&exp).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let d = lines[77].remove(0).to_digit(16).unwrap() ^ 1;
    lines[77].insert(0, char::from_digit(d, 16).unwrap());
    std::fs::write(&exp, lines.join("\n") + "\n").unwrap();
    let icarus = run(Simulator::Icarus, &rtl, &tb, &vec_dir, n, work.path());
    let harness = run(Simulator::Verilator, &rtl, &tb, &vec_dir, n, work.path());
    assert_eq!((harness.passed, harness.failed), (n - 1, 1));
    assert!(
        harness
            .first_mismatch
            .as_deref()
            .is_some_and(|m| m.starts_with("MISMATCH vector 77 ")),
        "{:?}",
        harness.first_mismatch
    );
    assert_eq!(icarus.first_mismatch, harness.first_mismatch);
}

#[test]
fn a_second_run_of_the_same_rtl_reuses_the_build() {
    if !simulators() {
        return;
    }
    let cfg = load("minimal");
    let mut u = build(&cfg, Unit::Phong).unwrap();
    // A comment no other run has: this run's first build cannot be in the cache.
    let nonce = format!(
        "// cache test {} {:?}\n",
        std::process::id(),
        std::time::SystemTime::now()
    );
    u.rtl.files[0].text.push_str(&nonce);
    let work = tempfile::tempdir().unwrap();
    let vec_dir = work.path().join("vectors");
    let (layout, _) = vectors::write_set(&cfg, Unit::Phong, 300, 2, &vec_dir, &|_| {}).unwrap();
    let n = layout.vectors;
    let go = |w: &str| {
        run(
            Simulator::Verilator,
            &u.rtl,
            &u.testbench,
            &vec_dir,
            n,
            &work.path().join(w),
        )
    };
    let first = go("one");
    assert!(!first.cached, "a new RTL text came from the cache");
    let second = go("two");
    assert!(second.cached, "the same RTL was built again");
    assert!(
        second.build_secs < 1.0 && second.build_secs < first.build_secs,
        "cached build {:.2} s, first {:.2} s",
        second.build_secs,
        first.build_secs
    );
    for r in [&first, &second] {
        assert_eq!((r.passed, r.failed), (n, 0));
    }
    // The command a user pastes reruns the same simulation.
    let out = Command::new("sh")
        .args(["-c", &second.command])
        .output()
        .unwrap();
    assert!(
        String::from_utf8_lossy(&out.stdout).contains(&format!("{n} passed, 0 failed")),
        "{}: {out:?}",
        second.command
    );
    // Another count reuses the build too: the count is a run-time argument.
    let third = run(
        Simulator::Verilator,
        &u.rtl,
        &u.testbench,
        &vec_dir,
        n - 100,
        &work.path().join("three"),
    );
    assert!(third.cached);
    assert_eq!((third.passed, third.failed), (n - 100, 0));
}

#[test]
fn a_vector_file_shorter_than_the_count_is_refused_by_name() {
    if !simulators() {
        return;
    }
    let cfg = load("minimal");
    let u = build(&cfg, Unit::Phong).unwrap();
    let work = tempfile::tempdir().unwrap();
    let vec_dir = work.path().join("vectors");
    let (layout, _) = vectors::write_set(&cfg, Unit::Phong, 20, 2, &vec_dir, &|_| {}).unwrap();
    let err = sim::simulate(
        Simulator::Verilator,
        &SimJob {
            rtl: &u.rtl,
            testbench: &u.testbench,
            inputs_hex: &vec_dir.join("inputs.hex"),
            expected_hex: &vec_dir.join("expected.hex"),
            vectors: layout.vectors + 5,
            work: work.path(),
            vcd: None,
            stimulus: sim::Stimulus::default(),
            flags: sim::SimFlags::default(),
        },
    )
    .unwrap_err();
    let Error::ToolFailed { tail, .. } = &err else {
        panic!("{err}");
    };
    let want = format!(
        "inputs.hex` holds {} vectors, fewer than +N={}",
        layout.vectors,
        layout.vectors + 5
    );
    assert!(tail.contains(&want), "{tail}");
    // A character that is no hex digit names its line.
    let inputs = vec_dir.join("inputs.hex");
    let text = std::fs::read_to_string(&inputs).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    lines[3].replace_range(0..1, "x");
    std::fs::write(&inputs, lines.join("\n") + "\n").unwrap();
    let err = run_err(&u, &vec_dir, layout.vectors, work.path());
    assert!(
        err.contains("inputs.hex line 4: `x` is not a hex digit"),
        "{err}"
    );
}

fn run_err(u: &UnitRtl, vec_dir: &Path, n: u64, work: &Path) -> String {
    sim::simulate(
        Simulator::Verilator,
        &SimJob {
            rtl: &u.rtl,
            testbench: &u.testbench,
            inputs_hex: &vec_dir.join("inputs.hex"),
            expected_hex: &vec_dir.join("expected.hex"),
            vectors: n,
            work,
            vcd: None,
            stimulus: sim::Stimulus::default(),
            flags: sim::SimFlags::default(),
        },
    )
    .unwrap_err()
    .to_string()
}
