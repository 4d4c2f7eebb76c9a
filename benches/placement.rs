//! Register placement at a fast clock: ASAP (the baseline, one pass over the netlist), the
//! min-register LP over the pruned clock pairs (what `schedule = "min_registers"` solves),
//! and the same LP over every pair `timing_pairs` finds, in one run. The default config's
//! phong unit at 700 ps on the built-in library, split for that clock. Read the LP rows
//! as ratios to the ASAP row: these machines are noisy, the ratios much less so.

use criterion::{criterion_group, criterion_main, Criterion};
use hwmodel::{config, Unit};
use rtlgen::delay::Calibration;
use rtlgen::{min_registers, pipeline};
use std::hint::black_box;

const CLOCK_PS: u32 = 700;

fn at_clock(schedule: &str) -> hwmodel::Resolved {
    let text = config::built_in("default")
        .expect("shipped config")
        .replace(
            "[pipeline]\n",
            &format!("[pipeline]\nclock_ps = {CLOCK_PS}\nschedule = \"{schedule}\"\n"),
        );
    config::parse(&text, "default", "default").expect("shipped config at a clock")
}

fn placement(c: &mut Criterion) {
    let cal = Calibration::built_in();
    let asap = at_clock("asap");
    let net = ir::Netlist::build(&asap, Unit::Phong).expect("shipped config traces");
    let (split, sched) = pipeline::schedule(&asap, &net, &cal).expect("the clock is met");
    let free: Vec<bool> = sched.stage_free.clone();
    let users = pipeline::users(&split);
    let all =
        min_registers::timing_pairs(&split, &free, &users, cal.budget_ps(CLOCK_PS as f64), &cal);
    let kept = min_registers::prune(&users, &all);
    let mut g = c.benchmark_group(format!("placement_default_phong_{CLOCK_PS}ps"));
    g.sample_size(10);
    g.bench_function("asap", |b| {
        b.iter(|| black_box(pipeline::schedule(&asap, black_box(&net), &cal).unwrap()))
    });
    g.bench_function("lp_pruned_pairs", |b| {
        b.iter(|| {
            let pairs = min_registers::prune(&users, &all);
            black_box(min_registers::solve(&split, &free, sched.latency, &pairs).unwrap())
        })
    });
    g.bench_function("lp_every_pair", |b| {
        b.iter(|| black_box(min_registers::solve(&split, &free, sched.latency, &all).unwrap()))
    });
    g.finish();
    eprintln!(
        "{} clock pairs, {} kept after pruning",
        all.len(),
        kept.len()
    );
}

criterion_group! {
    name = benches;
    // Criterion's plots need a system font, which a build machine may lack.
    config = Criterion::default().without_plots();
    targets = placement
}
criterion_main!(benches);
