//! Pixels per second of the bit-true `proposed` unit against an f32 glam shader of the same
//! mathematics, on the same fragments (default and wide configs): the model (`Eval`, the
//! definition) and the compiled netlist reading. Criterion reports each; the ratios are
//! printed by `bumpmux bench`, which measures all of them in one interleaved run.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hwmodel::{config, float_shader, vectors, Unit};
use std::hint::black_box;

fn shading(c: &mut Criterion) {
    for name in ["default", "wide"] {
        group(c, name);
    }
}

fn group(c: &mut Criterion, name: &str) {
    let path = format!("configs/{name}.toml");
    let cfg = config::load(std::path::Path::new(&path)).expect("shipped config");
    let mut model = vectors::Model::new(&cfg, Unit::Proposed);
    let frags = vectors::random_chunk(&model, 1, 0, 1024);
    let floats: Vec<_> = frags
        .iter()
        .map(|r| float_shader::prepare(&cfg, Unit::Proposed, r))
        .collect();
    let net = ir::Netlist::build(&cfg, Unit::Proposed).expect("shipped config traces");
    let mut compiled = ir::compiled::Compiled::new(&net);
    let mut out = Vec::new();
    let cols = compiled.columns_of(&frags);
    let mut g = c.benchmark_group(format!("proposed_{name}"));
    g.throughput(Throughput::Elements(frags.len() as u64));
    g.bench_function("f32_glam", |b| {
        b.iter(|| {
            for f in &floats {
                black_box(float_shader::shade(black_box(f)));
            }
        })
    });
    g.bench_function("bit_true", |b| {
        b.iter(|| {
            for r in &frags {
                black_box(model.eval(black_box(r)));
            }
        })
    });
    g.bench_function("compiled", |b| {
        b.iter(|| {
            compiled.run_columns(black_box(&cols), &mut out);
            black_box(&out);
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    // Criterion's plots need a system font, which a build machine may lack.
    config = Criterion::default().without_plots();
    targets = shading
}
criterion_main!(benches);
