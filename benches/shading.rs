//! Pixels per second of the bit-true `proposed` unit against an f32 glam shader of the same
//! mathematics, on the same fragments (default config). Criterion reports both; the ratio
//! is printed by `bumpmux bench`, which measures both in one interleaved run.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hwmodel::{config, float_shader, vectors, Unit};
use std::hint::black_box;

fn shading(c: &mut Criterion) {
    let cfg = config::load(std::path::Path::new("configs/default.toml")).expect("default config");
    let mut model = vectors::Model::new(&cfg, Unit::Proposed);
    let frags = vectors::random_chunk(&model, 1, 0, 1024);
    let floats: Vec<_> = frags
        .iter()
        .map(|r| float_shader::prepare(&cfg, Unit::Proposed, r))
        .collect();
    let mut g = c.benchmark_group("proposed_default");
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
    g.finish();
}

criterion_group!(benches, shading);
criterion_main!(benches);
