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
    pub note: String,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
    v[v.len() / 2]
}

pub fn run(
    cfg: &Resolved,
    unit: Unit,
    fragments: usize,
    rounds: usize,
    sims: Option<u64>,
) -> Result<Vec<Reading>> {
    let mut model = vectors::Model::new(cfg, unit);
    let frags: Vec<Vec<i128>> = (0..fragments.div_ceil(vectors::CHUNK))
        .flat_map(|c| vectors::random_chunk(&model, 1, c as u64, vectors::CHUNK))
        .take(fragments)
        .collect();
    let floats: Vec<_> = frags
        .iter()
        .map(|r| float_shader::prepare(cfg, unit, r))
        .collect();
    let net = rtlgen::ir::Netlist::build(cfg, unit)?;
    let mut interp = rtlgen::interp::Interpreter::new(&net);
    let (mut t_float, mut t_model, mut t_interp) = (Vec::new(), Vec::new(), Vec::new());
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
        let t = Instant::now();
        for batch in frags.chunks(256) {
            black_box(interp.eval(black_box(batch)));
        }
        t_interp.push(frags.len() as f64 / t.elapsed().as_secs_f64());
    }
    let mut r = vec![
        Reading {
            name: "f32 glam shader",
            per_sec: median(t_float),
            note: "baseline".into(),
        },
        Reading {
            name: "bit-true model",
            per_sec: median(t_model),
            note: "hwmodel Eval".into(),
        },
        Reading {
            name: "IR interpreter",
            per_sec: median(t_interp),
            note: "rtlgen, batches of 256".into(),
        },
    ];
    if let Some(n) = sims {
        let work = tempfile_dir()?;
        let u = rtlgen::flow::build(cfg, unit)?;
        let vec_dir = work.join("vectors");
        let (layout, _) = vectors::write_set(cfg, unit, n, 1, &vec_dir, &|_| {})?;
        for s in [
            rtlgen::sim::Simulator::Verilator,
            rtlgen::sim::Simulator::Icarus,
        ] {
            let job = rtlgen::sim::SimJob {
                rtl: &u.rtl,
                testbench: &u.testbench,
                inputs_hex: &vec_dir.join("inputs.hex"),
                expected_hex: &vec_dir.join("expected.hex"),
                vectors: layout.vectors,
                work: &work,
                vcd: None,
            };
            let res = rtlgen::sim::simulate(s, &job)?;
            anyhow::ensure!(res.failed == 0, "{} disagrees with the model", s.name());
            r.push(Reading {
                name: if s == rtlgen::sim::Simulator::Verilator {
                    "Verilator"
                } else {
                    "Icarus Verilog"
                },
                per_sec: layout.vectors as f64 / res.run_secs,
                note: format!(
                    "{} vectors; run {:.1} s, build {:.1} s",
                    layout.vectors, res.run_secs, res.build_secs
                ),
            });
        }
        let _ = std::fs::remove_dir_all(&work);
    }
    Ok(r)
}

fn tempfile_dir() -> Result<std::path::PathBuf> {
    let d = std::env::temp_dir().join(format!("bumpmux-bench-{}", std::process::id()));
    std::fs::create_dir_all(&d)?;
    Ok(d)
}

pub fn print(cfg: &Resolved, unit: Unit, readings: &[Reading]) {
    let base = readings[0].per_sec;
    let mut s = format!(
        "{} {unit}: fragments per second, one thread (in-process readings: median of interleaved rounds)\n",
        cfg.name
    );
    for r in readings {
        s += &format!(
            "  {:<18} {:>12.0} /s   ratio {:>8.4}   {}\n",
            r.name,
            r.per_sec,
            r.per_sec / base,
            r.note
        );
    }
    crate::print_out(&s);
}
