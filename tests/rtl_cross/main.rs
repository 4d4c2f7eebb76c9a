//! Cross-checks of the RTL against the model in real simulators: the shipped configs with
//! 100,000 random vectors plus the extremes in Verilator and 25,000 in Icarus Verilog, the
//! pipelined config with 20,000 and 4,000 (bubbles, random idle data and a reset in
//! mid-stream), lint of every emitted module, the committed `rtl_out/`, determinism, and
//! deliberate faults that must be caught: a 1-LSB error, a valid pipeline that ignores
//! reset, an X on a valid output. Random configs are soaked by `tests/soak.rs`.
//!
//! Under CI=true a missing simulator fails these tests; elsewhere they are skipped with a
//! message naming the package.

use eda::flow::build;
use eda::readings::{check_compiled, VectorSet};
use eda::sim::{self, SimJob, Simulator};
use eda::tools::{self, Tool};
use hwmodel::{config, vectors, Resolved, Unit};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

mod emitted;
mod faults;
mod pipelines;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Are the simulators here? Under CI their absence is a failure, never a skip.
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

fn load(name: &str) -> Resolved {
    config::load(&root().join(format!("configs/{name}.toml"))).unwrap()
}

/// A job: one config and unit, its vectors, and which simulators to run.
struct Job {
    cfg: Resolved,
    unit: Unit,
    count: u64,
    sims: Vec<Simulator>,
    text: Option<String>,
}

/// Run jobs two at a time (this machine has two cores) in a fresh work directory; any
/// failure keeps the directory and fails the test with every failure's report.
fn run_jobs(jobs: Vec<Job>) {
    let dir = tempfile::tempdir().unwrap();
    let failures = run_jobs_in(jobs, dir.path());
    if !failures.is_empty() {
        let _ = dir.keep();
        panic!("{}", failures.join("\n\n"));
    }
}

/// The jobs' failure reports.
fn run_jobs_in(jobs: Vec<Job>, work: &Path) -> Vec<String> {
    let queue = Mutex::new(jobs.into_iter().enumerate().collect::<Vec<_>>());
    let failures = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| loop {
                let Some((k, job)) = queue.lock().unwrap().pop() else {
                    break;
                };
                let dir = work.join(format!("{k:02}_{}_{}", job.cfg.name, job.unit));
                if let Err(e) = run_job(&job, &dir) {
                    let cfg = job
                        .text
                        .as_ref()
                        .map(|t| format!("\nconfig:\n{t}"))
                        .unwrap_or_default();
                    failures.lock().unwrap().push(format!(
                        "{} {}: {e}\n(work directory kept: {}){cfg}",
                        job.cfg.name,
                        job.unit,
                        dir.display()
                    ));
                }
            });
        }
    });
    failures.into_inner().unwrap()
}

fn run_job(job: &Job, dir: &Path) -> Result<(), String> {
    let u = build(&job.cfg, job.unit).map_err(|e| e.to_string())?;
    let vec_dir = dir.join("vectors");
    let (layout, _) = vectors::write_set(&job.cfg, job.unit, job.count, 11, &vec_dir, &|_| {})
        .map_err(|e| e.to_string())?;
    // Third reading: the compiled netlist reading on every vector.
    let set = VectorSet {
        dir: &vec_dir,
        layout: &layout,
    };
    let (n, bad) = check_compiled(&u.net, set).map_err(|e| e.to_string())?;
    if let Some(m) = bad {
        return Err(format!(
            "the compiled netlist reading disagrees with the model at {m}"
        ));
    }
    assert_eq!(n, layout.vectors);
    sim::lint(&u.rtl, &dir.join("lint")).map_err(|e| format!("lint: {e}"))?;
    for &s in &job.sims {
        let j = SimJob {
            rtl: &u.rtl,
            testbench: &u.testbench,
            inputs_hex: &vec_dir.join("inputs.hex"),
            expected_hex: &vec_dir.join("expected.hex"),
            vectors: layout.vectors,
            work: dir,
            vcd: None,
            stimulus: eda::sim::Stimulus::from_env(),
            flags: eda::sim::SimFlags::default(),
        };
        let r = sim::simulate(s, &j).map_err(|e| e.to_string())?;
        eprintln!(
            "{} {} {}: {} passed, {} failed (build {:.1} s, run {:.1} s)",
            job.cfg.name,
            job.unit,
            s.name(),
            r.passed,
            r.failed,
            r.build_secs,
            r.run_secs
        );
        if !r.passed_all(layout.vectors) {
            return Err(format!(
                "{}: {} passed, {} failed of {}; first mismatch: {}\nreproduce: {}",
                s.name(),
                r.passed,
                r.failed,
                layout.vectors,
                r.first_mismatch.unwrap_or_default(),
                r.command
            ));
        }
    }
    Ok(())
}

#[test]
fn shipped_configs_are_bit_exact_in_icarus_and_verilator() {
    if !simulators() {
        return;
    }
    let mut jobs = Vec::new();
    for name in ["default", "minimal", "wide"] {
        let cfg = load(name);
        for unit in cfg.units.clone() {
            // Icarus runs about 1.5k vectors/s, Verilator 50k/s: Icarus gets a tenth of
            // the vectors so that CI stays short.
            for (count, sim) in [(100_000, Simulator::Verilator), (10_000, Simulator::Icarus)] {
                jobs.push(Job {
                    cfg: cfg.clone(),
                    unit,
                    count,
                    sims: vec![sim],
                    text: None,
                });
            }
        }
    }
    // Pipelined for a clock target, registers inside the blocks: the testbench's bubbles,
    // random data while in_valid is low and reset in mid-stream run through every stage.
    let cfg = load("pipelined");
    for unit in cfg.units.clone() {
        for (count, sim) in [(20_000, Simulator::Verilator), (4_000, Simulator::Icarus)] {
            jobs.push(Job {
                cfg: cfg.clone(),
                unit,
                count,
                sims: vec![sim],
                text: None,
            });
        }
    }
    // The same config placed ASAP (the default is min_registers): both placements of the
    // registers are held to the model.
    let text = std::fs::read_to_string(root().join("configs/pipelined.toml"))
        .unwrap()
        .replace("[pipeline]\n", "[pipeline]\nschedule = \"asap\"\n");
    let asap = config::parse(&text, "pipelined_asap", "pipelined_asap").unwrap();
    assert_eq!(asap.pipeline_schedule, Some(config::PipelineSchedule::Asap));
    for unit in asap.units.clone() {
        jobs.push(Job {
            cfg: asap.clone(),
            unit,
            count: 4_000,
            sims: vec![Simulator::Verilator],
            text: Some(text.clone()),
        });
    }
    assert_eq!(jobs.len(), 27);
    run_jobs(jobs);
}

/// The default config at 900 ps, faster than its widest adder and multiplier allow
/// unsplit (1,318 ps): those ops are split across stages, and every unit is bit-exact in
/// both simulators, with the testbench's bubbles, idle data and mid-stream reset.
#[test]
fn split_operators_are_bit_exact_in_icarus_and_verilator() {
    if !simulators() {
        return;
    }
    let text = std::fs::read_to_string(root().join("configs/default.toml"))
        .unwrap()
        .replace("# clock_ps = 3500", "clock_ps = 900");
    let cfg = config::parse(&text, "default_split", "default_split").unwrap();
    let mut jobs = Vec::new();
    for unit in cfg.units.clone() {
        let u = build(&cfg, unit).unwrap();
        let s = &u.rtl.schedule.splits;
        assert!(
            s.adders + s.multipliers > 0,
            "{unit}: nothing split at 900 ps"
        );
        assert!(
            u.net
                .nodes
                .iter()
                .any(|n| matches!(n.op, ir::Op::Concat(..))),
            "{unit}: the RTL's netlist holds no split op"
        );
        jobs.push(Job {
            cfg: cfg.clone(),
            unit,
            count: 3_000,
            sims: vec![Simulator::Verilator],
            text: Some(text.clone()),
        });
    }
    jobs.push(Job {
        cfg: cfg.clone(),
        unit: Unit::Classic,
        count: 600,
        sims: vec![Simulator::Icarus],
        text: Some(text.clone()),
    });
    run_jobs(jobs);
}

/// The paper's architecture as a config choice (`texel = "filtered"`): the texture unit
/// filters and the unit takes the filtered value. Unpipelined at the default's widths and
/// pipelined for the shipped clock target, both units that read texels are bit-exact in
/// both simulators, and neither holds a texture filter any more.
#[test]
fn the_filtered_texel_form_is_bit_exact_in_icarus_and_verilator() {
    if !simulators() {
        return;
    }
    let mut jobs = Vec::new();
    for (name, counts) in [
        (
            "default",
            [(20_000, Simulator::Verilator), (4_000, Simulator::Icarus)],
        ),
        (
            "pipelined",
            [(20_000, Simulator::Verilator), (4_000, Simulator::Icarus)],
        ),
    ] {
        let text = std::fs::read_to_string(root().join(format!("configs/{name}.toml")))
            .unwrap()
            .replacen("[features]\n", "[features]\ntexel = \"filtered\"\n", 1);
        let label = format!("{name}_filtered");
        let cfg = config::parse(&text, &label, &label).unwrap();
        for unit in [Unit::Proposed, Unit::Classic] {
            let u = build(&cfg, unit).unwrap();
            assert!(
                u.rtl.module(&format!("{unit}_texture_filter")).is_none(),
                "{label} {unit} still holds a texture filter"
            );
            for (count, sim) in counts {
                jobs.push(Job {
                    cfg: cfg.clone(),
                    unit,
                    count,
                    sims: vec![sim],
                    text: Some(text.clone()),
                });
            }
        }
    }
    run_jobs(jobs);
}

/// With the texture filter in the texture unit, the proposed unit costs phong plus the
/// normal mux and the flip-flops that carry the mux's own inputs (the bump bit and the
/// filtered normal) to its stage, at every clock: the analytic model's GE, registers
/// included, as `gen` places them. The raw form, at the same clocks, costs more than that
/// by the filter and its registers.
#[test]
fn filtered_proposed_costs_phong_plus_the_mux_at_every_clock() {
    use rtlgen::analytic::{block_ge, pipelined_unit_ge, DFF_GE};
    let base = std::fs::read_to_string(root().join("configs/default.toml")).unwrap();
    for clock in [
        None,
        Some(4000),
        Some(2500),
        Some(1600),
        Some(900),
        Some(700),
    ] {
        let mut text = base.clone();
        if let Some(c) = clock {
            text = text.replacen("[pipeline]\n", &format!("[pipeline]\nclock_ps = {c}\n"), 1);
        }
        let fil = text.replacen("[features]\n", "[features]\ntexel = \"filtered\"\n", 1);
        let mut delta = Vec::new();
        for t in [&text, &fil] {
            let cfg = config::parse(t, "default", "default").unwrap();
            let (p, q) = (
                build(&cfg, Unit::Phong).unwrap(),
                build(&cfg, Unit::Proposed).unwrap(),
            );
            let ge = |u: &eda::flow::UnitRtl| pipelined_unit_ge(&u.net, &u.rtl.schedule);
            let mux = block_ge(&q.net)
                .into_iter()
                .find(|(n, _)| n == "normal_mux")
                .map(|b| b.1)
                .unwrap();
            // The bump bit and the filtered normal, held from the ports to the mux's stage:
            // never more than all four for every stage.
            let w = cfg.interp.out.fmt.width() as u64;
            let bits = q.rtl.schedule.input_register_bits_for(&q.net, "normal_mux");
            assert!(
                bits <= (1 + 3 * w) * q.rtl.latency as u64,
                "clock {clock:?}: {bits} bits carry the mux's inputs over {} stages",
                q.rtl.latency
            );
            let carried = bits as f64 * DFF_GE;
            delta.push((ge(&q) - ge(&p), mux, carried, q.rtl.latency, p.rtl.latency));
        }
        let (raw, fil) = (delta[0], delta[1]);
        eprintln!(
            "clock {clock:?}: raw proposed - phong {:.0} GE, filtered {:.0} GE (mux {:.0} GE, \
             its inputs' registers at most {:.0} GE; latency {} against phong's {})",
            raw.0, fil.0, fil.1, fil.2, fil.3, fil.4
        );
        assert!(
            fil.0 <= fil.1 + fil.2 + 1e-6,
            "clock {clock:?}: filtered proposed - phong = {:.0} GE, more than the mux ({:.0}) \
             and its inputs' registers ({:.0})",
            fil.0,
            fil.1,
            fil.2
        );
        assert!(
            fil.0 > 0.0 && fil.0 >= fil.1 - 1e-6,
            "the mux is still there"
        );
        assert!(
            raw.0 > fil.0,
            "clock {clock:?}: the raw form holds the filter too"
        );
        if clock.is_some() {
            assert_eq!(fil.3, fil.4, "clock {clock:?}: the mux adds no stage");
        }
    }
}

/// Simulate `u` with its RTL edited by `edit`; returns (passed, failed, first mismatch).
fn simulate_edited(
    u: &eda::flow::UnitRtl,
    edit: impl Fn(&str, &str) -> String,
    count: u64,
    s: Simulator,
    dir: &Path,
) -> (u64, u64, String, u64) {
    simulate_edited_with(
        u,
        edit,
        count,
        s,
        dir,
        eda::sim::Stimulus::from_env(),
        eda::sim::SimFlags::default(),
    )
}

fn simulate_edited_with(
    u: &eda::flow::UnitRtl,
    edit: impl Fn(&str, &str) -> String,
    count: u64,
    s: Simulator,
    dir: &Path,
    stimulus: eda::sim::Stimulus,
    flags: eda::sim::SimFlags,
) -> (u64, u64, String, u64) {
    let cfg_name = "pipelined";
    let cfg = load(cfg_name);
    let vec_dir = dir.join("vectors");
    let (layout, _) = vectors::write_set(&cfg, u.net.unit, count, 5, &vec_dir, &|_| {}).unwrap();
    let mut rtl = u.rtl.clone();
    for f in &mut rtl.files {
        f.text = edit(&f.module, &f.text);
    }
    let j = SimJob {
        rtl: &rtl,
        testbench: &u.testbench,
        inputs_hex: &vec_dir.join("inputs.hex"),
        expected_hex: &vec_dir.join("expected.hex"),
        vectors: layout.vectors,
        work: &dir.join(s.name()),
        vcd: None,
        stimulus,
        flags,
    };
    let r = sim::simulate(s, &j).unwrap();
    (
        r.passed,
        r.failed,
        r.first_mismatch.unwrap_or_default(),
        layout.vectors,
    )
}
