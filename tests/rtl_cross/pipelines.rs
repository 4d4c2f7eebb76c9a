//! Pipelined units: four-state Verilator at -O3 and Icarus -g2012, registers inside the
//! blocks, stage counts and refused targets.

use super::*;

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
