//! `bumpmux bench`: throughput of the model's readings on the same fragments, measured in
//! one run with the readings interleaved round by round, and quoted as ratios against the
//! f32 float shader (the baseline), because these machines are noisy.

use anyhow::Result;
use hwmodel::{float_shader, vectors, Resolved, Unit};
use std::hint::black_box;
use std::time::Instant;

pub struct Reading {
    pub name: &'static str,
    pub per_sec: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
    v[v.len() / 2]
}

pub fn run(cfg: &Resolved, unit: Unit, fragments: usize, rounds: usize) -> Result<Vec<Reading>> {
    let mut model = vectors::Model::new(cfg, unit);
    let frags: Vec<Vec<i128>> = (0..fragments.div_ceil(vectors::CHUNK))
        .flat_map(|c| vectors::random_chunk(&model, 1, c as u64, vectors::CHUNK))
        .take(fragments)
        .collect();
    let floats: Vec<_> = frags
        .iter()
        .map(|r| float_shader::prepare(cfg, unit, r))
        .collect();
    let (mut t_float, mut t_model) = (Vec::new(), Vec::new());
    for _ in 0..rounds {
        let t = Instant::now();
        for f in &floats {
            black_box(float_shader::shade(black_box(f)));
        }
        t_float.push(frags.len() as f64 / t.elapsed().as_secs_f64());
        let t = Instant::now();
        for r in &frags {
            black_box(model.eval(black_box(r)));
        }
        t_model.push(frags.len() as f64 / t.elapsed().as_secs_f64());
    }
    Ok(vec![
        Reading {
            name: "f32 glam shader",
            per_sec: median(t_float),
        },
        Reading {
            name: "bit-true model",
            per_sec: median(t_model),
        },
    ])
}

pub fn print(cfg: &Resolved, unit: Unit, readings: &[Reading]) {
    let base = readings[0].per_sec;
    let mut s = format!(
        "{} {unit}: fragments per second, one thread, median of interleaved rounds\n",
        cfg.name
    );
    for r in readings {
        s += &format!(
            "  {:<20} {:>12.0} /s   ratio {:.4}\n",
            r.name,
            r.per_sec,
            r.per_sec / base
        );
    }
    crate::print_out(&s);
}
