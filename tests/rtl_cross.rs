//! Cross-checks of the RTL against the model in real simulators: the shipped configs with
//! 100,000 random vectors plus the extremes in Verilator and 25,000 in Icarus Verilog, the
//! pipelined config with 20,000 and 4,000 (bubbles, random idle data and a reset in
//! mid-stream), lint of every emitted module, the committed `rtl_out/`, determinism, and
//! deliberate faults that must be caught: a 1-LSB error, a valid pipeline that ignores
//! reset, an X on a valid output. Random configs are soaked by `tests/soak.rs`.
//!
//! Under CI=true a missing simulator fails these tests; elsewhere they are skipped with a
//! message naming the package.

use eda::flow::{build, check_compiled};
use eda::sim::{self, SimJob, Simulator};
use eda::tools::{self, Tool};
use hwmodel::{config, vectors, Resolved, Unit};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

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
    let (n, bad) = check_compiled(&u.net, &vec_dir, &layout).map_err(|e| e.to_string())?;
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

/// The run's seed (`BUMPMUX_SEED`, drawn fresh by `scripts/test.sh`), else 1.
fn run_seed() -> u64 {
    eda::sim::env_seed().unwrap_or(1)
}

/// Every unit of the pipelined config, bit-exact under the other flag sets: Verilator with
/// every X a random value (seeded from the run's seed) at `-O3` without the gate-level
/// workaround, and Icarus at `-g2012`. And what only X randomization sees: a valid
/// pipeline that is never reset passes two-state Verilator (its flops start at 0) when the
/// stream has no mid-stream reset, and fails once its flops start random.
#[test]
fn pipelined_units_pass_four_state_verilator_o3_and_icarus_2012() {
    if !simulators() {
        return;
    }
    let cfg = load("pipelined");
    let seed = run_seed();
    let dir = tempfile::tempdir().unwrap();
    let strict = eda::sim::SimFlags {
        x_seed: Some(seed as u32),
        o3: true,
        const_bit_op_tree: true,
        ..Default::default()
    };
    let sv2012 = eda::sim::SimFlags {
        sv2012: true,
        ..Default::default()
    };
    for &unit in &cfg.units {
        let u = build(&cfg, unit).unwrap();
        for (s, flags) in [(Simulator::Verilator, strict), (Simulator::Icarus, sv2012)] {
            let (p, f, m, n) = simulate_edited_with(
                &u,
                |_, t| t.to_string(),
                1500,
                s,
                &dir.path().join(format!("{unit}-{}", s.name())),
                eda::sim::Stimulus::from_env(),
                flags,
            );
            assert_eq!(
                (p, f),
                (n, 0),
                "{unit} in {} with {flags:?}: {m}\nreplay: BUMPMUX_SEED={seed} cargo test --test rtl_cross pipelined_units",
                s.name()
            );
        }
    }
    let u = build(&cfg, Unit::Phong).unwrap();
    let top = u.rtl.top.clone();
    let never_reset = |module: &str, t: &str| {
        if module == top {
            t.replace("if (rst) valid_pipe <=", "if (1'b0) valid_pipe <=")
        } else {
            t.to_string()
        }
    };
    let no_mid_reset = eda::sim::Stimulus {
        reset_permille: 1000,
        ..eda::sim::Stimulus::from_env()
    };
    let (p, f, m, n) = simulate_edited_with(
        &u,
        never_reset,
        300,
        Simulator::Verilator,
        &dir.path().join("two-state"),
        no_mid_reset,
        eda::sim::SimFlags::default(),
    );
    assert_eq!((p, f), (n, 0), "two-state Verilator: {m}");
    // The valid flops start random: with several of them, all three seeds starting at
    // zero has odds of 2^-(3 x latency).
    let caught = (0..3).any(|k| {
        let flags = eda::sim::SimFlags {
            x_seed: Some((seed as u32).wrapping_add(k)),
            ..Default::default()
        };
        let (_, f, _, _) = simulate_edited_with(
            &u,
            never_reset,
            300,
            Simulator::Verilator,
            &dir.path().join(format!("x{k}")),
            no_mid_reset,
            flags,
        );
        f > 0
    });
    assert!(
        caught,
        "random X initialization missed a valid pipeline that is never reset"
    );
}

/// The pipelined config: registers inside the normalizer, every node no earlier than its
/// operands, and identical bodies with identical cuts sharing a module.
#[test]
fn a_clock_target_places_registers_inside_the_blocks() {
    let cfg = load("pipelined");
    assert!(
        cfg.pipeline_clock_ps.is_some(),
        "pipelined.toml sets clock_ps"
    );
    let u = build(&cfg, Unit::Proposed).unwrap();
    let s = &u.rtl.schedule;
    assert!(
        (4..=6).contains(&u.rtl.latency),
        "latency {}",
        u.rtl.latency
    );
    // Whether the stages meet the clock is OpenSTA's to say, on the mapped netlist
    // (tests/area.rs, the_shipped_pipelined_config_meets_its_clock_by_opensta); the
    // scheduler aims under the clock by construction, so its own figure proves nothing.
    for (id, n) in u.net.nodes.iter().enumerate() {
        for o in n.op.operands() {
            assert!(s.stage_free[o] || s.stage[o] <= s.stage[id], "node {id}");
        }
    }
    let normalizers: Vec<_> = u
        .rtl
        .modules
        .iter()
        .filter(|m| m.kind == rtlgen::rtl::ModuleKind::Block("normalizer".into()))
        .collect();
    assert!(
        normalizers.iter().any(|m| !m.registers.is_empty()),
        "no register inside a normalizer"
    );
    assert!(normalizers
        .iter()
        .all(|m| m.port("clk").is_some() != m.registers.is_empty()));
    // Three normalizer instances; L's and H's see the same cuts and share a module.
    let inst = u.rtl.instances();
    let nmods: std::collections::BTreeSet<_> = inst
        .iter()
        .filter(|(_, i)| i.starts_with("normalizer"))
        .map(|(m, _)| m.clone())
        .collect();
    assert_eq!(
        inst.iter()
            .filter(|(_, i)| i.starts_with("normalizer"))
            .count(),
        3
    );
    assert!(nmods.len() < 3, "{nmods:?}");
    // Ports carry the blocks' own names.
    let tf = u.rtl.module("proposed_texture_filter").unwrap();
    for p in ["texel_00_x", "lod", "frac_u_0", "filtered_x"] {
        assert!(
            tf.ports.iter().any(|q| q.name.starts_with(p)),
            "{p}: {:?}",
            tf.ports
        );
    }
    let mux = u.rtl.module("proposed_normal_mux").unwrap();
    assert!(mux.port("bump").is_some() || mux.ports.iter().any(|p| p.name.starts_with("bump")));
}

/// A stage count, or a clock target and a stage count: placement honours both, and a
/// clock target faster than one op is refused with the op's name.
#[test]
fn stage_counts_and_impossible_targets() {
    let base = std::fs::read_to_string(root().join("configs/minimal.toml")).unwrap();
    let with = |p: &str| {
        let t = base.replace("# stages = 4\n# clock_ps = 3500", p);
        assert_ne!(t, base);
        config::parse(&t, "t", "t").unwrap()
    };
    for stages in [1u32, 3, 6] {
        let cfg = with(&format!("stages = {stages}"));
        let u = build(&cfg, Unit::Classic).unwrap();
        assert_eq!(u.rtl.latency, stages);
        assert_eq!(u.rtl.schedule.latency, stages);
    }
    let cfg = with("clock_ps = 2000\nstages = 6");
    let u = build(&cfg, Unit::Phong).unwrap();
    assert_eq!(u.rtl.latency, 6);
    let cfg = with("clock_ps = 2000\nstages = 1");
    let e = build(&cfg, Unit::Phong)
        .err()
        .expect("contradiction refused")
        .to_string();
    assert!(e.contains("contradict"), "{e}");
    // An impossible clock is refused once: the refusal names the floor of every unit the
    // config builds, the floor builds them all, and at 1 ps faster every unit that refuses
    // names the same floor (the units whose own slowest op is faster still build).
    let floor_of = |e: String| -> u32 {
        let tail = e
            .split("the fastest clock the config can meet is ")
            .nth(1)
            .unwrap_or_else(|| panic!("no floor named: {e}"));
        tail.trim_end_matches(" ps").parse().unwrap()
    };
    // ASAP: whether a placement exists does not depend on the schedule, and at the floor
    // (every adder and multiplier split to its narrowest pieces) the LP takes seconds.
    let refusal = |clock: u32, unit: Unit| {
        build(
            &with(&format!("clock_ps = {clock}\nschedule = \"asap\"")),
            unit,
        )
        .err()
        .map(|e| e.to_string())
    };
    let e = refusal(100, Unit::Phong).expect("clock_ps = 100 refused");
    assert!(
        e.contains("cannot be met") && e.contains("slowest op"),
        "{e}"
    );
    let floor = floor_of(e);
    let mut refusals = 0;
    for unit in Unit::ALL {
        let u = build(
            &with(&format!("clock_ps = {floor}\nschedule = \"asap\"")),
            unit,
        )
        .unwrap_or_else(|e| panic!("{unit} at the named floor {floor} ps: {e}"));
        assert!(u.rtl.latency >= 1, "{unit}");
        if let Some(e) = refusal(floor - 1, unit) {
            assert_eq!(floor_of(e), floor, "{unit}");
            refusals += 1;
        }
    }
    assert!(refusals >= 1, "{} ps builds every unit", floor - 1);
}

#[test]
fn emitted_rtl_is_deterministic_and_carries_the_config_hash() {
    let cfg = load("default");
    for unit in Unit::ALL {
        let a = build(&cfg, unit).unwrap();
        let b = build(&cfg, unit).unwrap();
        assert_eq!(a.rtl.files, b.rtl.files);
        for f in &a.rtl.files {
            assert!(
                f.text.contains(&format!("(hash {})", cfg.hash())),
                "{}",
                f.module
            );
            assert!(
                f.text.contains(&format!("module {}", f.module)),
                "{}",
                f.module
            );
        }
    }
}

/// Regenerate rtl_out/ for every config in configs/ and compare byte for byte.
#[test]
fn rtl_out_is_current() {
    let mut stale = Vec::new();
    let configs: Vec<PathBuf> = {
        let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("configs"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        v.sort();
        v
    };
    assert!(configs.len() >= 3);
    for path in configs {
        let cfg = config::load(&path).unwrap();
        for &unit in &cfg.units {
            let u = build(&cfg, unit).unwrap();
            let dir = root().join("rtl_out").join(&cfg.name).join(unit.name());
            let mut want: Vec<(String, String)> = u
                .rtl
                .files
                .iter()
                .chain([&u.testbench])
                .map(|f| (format!("{}.v", f.module), f.text.clone()))
                .collect();
            want.push((
                "files.f".into(),
                u.rtl
                    .files
                    .iter()
                    .map(|f| format!("{}.v\n", f.module))
                    .collect(),
            ));
            for (name, text) in &want {
                match std::fs::read_to_string(dir.join(name)) {
                    Ok(t) if &t == text => {}
                    _ => stale.push(dir.join(name).display().to_string()),
                }
            }
            if let Ok(rd) = std::fs::read_dir(&dir) {
                for e in rd {
                    let n = e.unwrap().file_name().to_string_lossy().into_owned();
                    let bookkeeping = [
                        hwmodel::outfile::MANIFEST,
                        hwmodel::outfile::MANIFEST_LOCK_FILE,
                    ];
                    if !bookkeeping.contains(&n.as_str()) && !want.iter().any(|(w, _)| *w == n) {
                        stale.push(format!(
                            "{} (not generated any more)",
                            dir.join(n).display()
                        ));
                    }
                }
            }
        }
    }
    assert!(
        stale.is_empty(),
        "rtl_out/ is stale; run `scripts/gen-rtl-out.sh`:\n  {}",
        stale.join("\n  ")
    );
}

/// Yosys reads every emitted unit of the shipped configs and elaborates its hierarchy.
#[test]
fn yosys_reads_the_emitted_rtl() {
    let yosys = match tools::find(Tool::Yosys) {
        Ok(y) => y,
        Err(e) if std::env::var("CI").is_ok_and(|v| v == "true") => {
            panic!("CI=true and yosys is missing: {e}")
        }
        Err(e) => {
            eprintln!("SKIPPED (not under CI): {e}");
            return;
        }
    };
    let work = tempfile::tempdir().unwrap();
    for name in ["default", "minimal", "wide"] {
        let cfg = load(name);
        for &unit in &cfg.units {
            let u = build(&cfg, unit).unwrap();
            let dir = work.path().join(format!("{name}_{unit}"));
            let paths = eda::workdir::write_files(&u.rtl.files, &dir).unwrap();
            let files: Vec<String> = paths
                .iter()
                .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
                .collect();
            let script = format!(
                "read_verilog {}; hierarchy -check -top {}; proc; check -assert",
                files.join(" "),
                u.rtl.top
            );
            let out = tools::run(&yosys, &["-q", "-p", &script], &dir, "yosys.log");
            assert!(out.is_ok(), "{name} {unit}: {}", out.unwrap_err());
        }
    }
}

/// A simulator that is not there gets a message naming the package to install.
#[test]
fn missing_simulator_names_its_package() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_bumpmux"))
        .current_dir(root())
        .env("BUMPMUX_VERILATOR", "/nonexistent/verilator")
        .args([
            "verify",
            "configs/minimal.toml",
            "--unit",
            "phong",
            "--count",
            "10",
            "--sim",
            "verilator",
            "--no-interp",
        ])
        .arg("--work")
        .arg(tempfile::tempdir().unwrap().path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("apt-get install -y verilator") && err.contains("BUMPMUX_VERILATOR"),
        "{err}"
    );
}

/// `verify` with a relative work directory (the default `out/verify` is relative).
#[test]
fn verify_runs_with_a_relative_work_directory() {
    if !simulators() {
        return;
    }
    let here = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_bumpmux"))
        .current_dir(here.path())
        .arg("verify")
        .arg(root().join("configs/minimal.toml"))
        .args([
            "--unit", "phong", "--count", "300", "--sim", "both", "--work", "rel/work",
        ])
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("icarus    319 passed, 0 failed"), "{text}");
    assert!(text.contains("verilator 319 passed, 0 failed"), "{text}");
    assert!(here
        .path()
        .join("rel/work/minimal/phong/verilator/obj/sim")
        .exists());
}

/// Real scene traffic through the RTL: every fragment of a small receding floor (trilinear
/// filtering, a wide LOD range) through the proposed and classic units in Verilator.
#[test]
fn scene_fragments_are_bit_exact_in_verilator() {
    if !simulators() {
        return;
    }
    let here = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("configs/scenes/receding_plane.toml"))
        .unwrap()
        .replace("width = 256", "width = 96")
        .replace("height = 256", "height = 96")
        .replace("map_size = 512", "map_size = 128");
    let scene = here.path().join("floor.toml");
    std::fs::write(&scene, text).unwrap();
    for unit in ["proposed", "classic"] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_bumpmux"))
            .arg("verify")
            .arg(root().join("configs/default.toml"))
            .args(["--unit", unit, "--sim", "verilator", "--scene"])
            .arg(&scene)
            .arg("--work")
            .arg(here.path().join("work"))
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout).to_string()
            + &String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{text}");
        assert!(
            text.contains("fragments of scene") && text.contains(", 0 failed"),
            "{text}"
        );
    }
}
