//! `bumpmux gen` and `bumpmux verify`.

use anyhow::Result;
use eda::flow::{build_with, write_unit};
use eda::readings::{check_readings, Reading, VectorSet};
use eda::sim::{self, SimJob, Simulator};
use hwmodel::vectors;
use hwmodel::{Resolved, Unit};
use std::path::Path;
use std::time::Instant;

pub fn cmd_gen(
    cfg: &Resolved,
    units: &[Unit],
    out: &Path,
    cal: &rtlgen::delay::Calibration,
) -> Result<()> {
    let mut report = String::new();
    for &unit in units {
        let u = build_with(cfg, unit, cal)?;
        let dir = out.join(unit.name());
        write_unit(&u, &dir)?;
        let s = &u.rtl.schedule;
        let target = match s.clock_ps {
            Some(c) => format!(" (target {c} ps of {})", cal.library),
            None => String::new(),
        };
        let placement = if s.latency == 0 {
            String::new()
        } else {
            let mut p = format!(
                "\n  schedule {}: {} register bits placed, ASAP {} at the same latency",
                s.kind.name(),
                s.register_bits(&u.net),
                s.asap_register_bits
            );
            if let Some(why) = &s.fallback {
                p += &format!(" (min_registers was asked for; ASAP kept: {why})");
            }
            if s.splits.any() {
                p += &format!(
                    "\n  split across stages for the clock: {} adder(s) and {} multiplier(s)",
                    s.splits.adders, s.splits.multipliers
                );
            }
            p
        };
        report += &format!(
            "{} {unit}: {} modules, latency {} cycle(s), {} register bits, {} nodes -> {}\n  \
             delay model: stage {:.0} ps{target}, unpipelined path {:.0} ps{placement}\n",
            cfg.name,
            u.rtl.files.len(),
            u.rtl.latency,
            u.rtl.register_bits(),
            u.net.nodes.len(),
            dir.display(),
            s.stage_delay_ps,
            s.unpipelined_ps,
        );
    }
    crate::print_out(&report);
    Ok(())
}

/// One vector in this many is re-evaluated by the model after a compiled-reading write.
pub const MODEL_SAMPLE_EVERY: u64 = 61;

pub struct VerifyOptions<'a> {
    pub count: u64,
    pub seed: u64,
    pub sims: &'a [Simulator],
    pub work: &'a Path,
    pub vcd: bool,
    pub interp: bool,
    /// Scene traffic instead of random vectors (after the extremes set).
    pub scene: Option<&'a Path>,
    pub setup: &'a explore::Setup,
}

pub fn cmd_verify(cfg: &Resolved, unit: Unit, o: &VerifyOptions) -> Result<bool> {
    let t_all = Instant::now();
    let u = build_with(cfg, unit, &o.setup.calibration_for(cfg)?)?;
    let vec_dir = o.work.join("vectors");
    let t = Instant::now();
    let scene_rows = match o.scene {
        Some(p) => Some(explore::scene_vectors(p, cfg, unit, o.setup.limits)?),
        None => None,
    };
    let stream = match &scene_rows {
        Some(rows) => vectors::Stream::Given(rows),
        None => vectors::Stream::Random {
            count: o.count,
            seed: o.seed,
        },
    };
    let pb = explore::progress(o.count, "vectors");
    let (layout, summary) =
        eda::flow::write_vectors(cfg, unit, stream, &vec_dir, &|n| pb.set_position(n))?;
    pb.finish_and_clear();
    let mut out = format!(
        "{} {unit}: {} vectors ({} extremes + {}) in {:.1} s; latency {} cycle(s)\n",
        cfg.name,
        layout.vectors,
        layout.extremes,
        match o.scene {
            Some(p) => format!(
                "{} fragments of scene {}",
                layout.vectors - layout.extremes,
                p.display()
            ),
            None => format!("{} random, seed {}", o.count, o.seed),
        },
        t.elapsed().as_secs_f64(),
        u.rtl.latency
    );
    out += &format!(
        "  model vs f64 reference: max {} LSB, {:.2}% exact\n",
        summary.all.max_err_lsb, summary.all.exact_pct
    );
    let subject = u.subject(cfg, o.work);
    let set = VectorSet {
        dir: &vec_dir,
        layout: &layout,
    };
    let mut ok = true;
    if o.interp {
        // The expected outputs came from the compiled netlist reading; the model (the
        // definition) must agree with them on a sample.
        let t = Instant::now();
        let every = MODEL_SAMPLE_EVERY;
        let model = check_readings(&subject, set, &[Reading::Model], every)?.remove(0);
        let n = model.agreed;
        match model.first {
            None => {
                out += &format!(
                "  model vs compiled reading: {n} sampled vectors (1 in {every}) agree ({:.1} s)\n",
                t.elapsed().as_secs_f64()
            )
            }
            Some(m) => {
                ok = false;
                out += &format!("  model vs compiled reading: MISMATCH at {m}\n");
            }
        }
    }
    let t = Instant::now();
    sim::lint(&u.rtl, &o.work.join("lint"))?;
    out += &format!(
        "  verilator --lint-only -Wall: clean ({:.1} s)\n",
        t.elapsed().as_secs_f64()
    );
    crate::print_out(&out);
    out.clear();
    for &s in o.sims {
        let checked = check_readings(&subject, set, &[Reading::Rtl(s)], 1)?.remove(0);
        let r = checked
            .sim
            .as_ref()
            .expect("a simulator reading keeps its run");
        let job = SimJob {
            rtl: &u.rtl,
            testbench: &u.testbench,
            inputs_hex: &vec_dir.join("inputs.hex"),
            expected_hex: &vec_dir.join("expected.hex"),
            vectors: layout.vectors,
            work: o.work,
            vcd: None,
            stimulus: subject.stimulus,
            flags: subject.flags,
        };
        let pass = checked.passed();
        ok &= pass;
        out += &format!(
            "  {:<9} {} passed, {} failed  (build {:.1} s, run {:.1} s; {})\n",
            s.name(),
            r.passed,
            r.failed,
            r.build_secs,
            r.run_secs,
            r.version
        );
        if let Some(line) = &r.first_mismatch {
            out += "  first mismatch:\n";
            out += &format!("  {line}\n");
            if let Some(m) = &checked.first {
                out += &format!("  {m}\n");
            }
            out += &format!("  reproduce: {}\n", r.command);
            if o.vcd {
                // "MISMATCH vector V cycle C: ..." names the cycle the output was seen.
                let cycle: u64 = line
                    .split_whitespace()
                    .skip_while(|w| *w != "cycle")
                    .nth(1)
                    .and_then(|x| x.trim_end_matches(':').parse().ok())
                    .unwrap_or(0);
                let job = SimJob {
                    vcd: Some((cycle.saturating_sub(16), cycle + 16)),
                    work: &o.work.join("vcd"),
                    ..job
                };
                if sim::simulate(Simulator::Icarus, &job).is_ok() {
                    out += &format!(
                        "  waveform around the first failure: {}\n",
                        o.work.join("vcd/icarus/wave.vcd").display()
                    );
                }
            }
        }
        crate::print_out(&out);
        out.clear();
    }
    crate::print_out(&format!(
        "{}: {} in {:.1} s (work directory {})\n",
        unit,
        if ok { "PASS" } else { "FAIL" },
        t_all.elapsed().as_secs_f64(),
        o.work.display()
    ));
    Ok(ok)
}
