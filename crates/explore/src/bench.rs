//! `bumpmux bench`: throughput of the model's readings on the same fragments, measured in
//! one run with the readings interleaved round by round, and quoted as ratios against the
//! f32 float shader (the baseline), because these machines are noisy.

use crate::error::Result;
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
    let net = ir::Netlist::build(cfg, unit)?;
    let mut interp = ir::compiled::Compiled::new(&net);
    let mut flat = Vec::new();
    // Prepared once, like the float shader's inputs: codes in columns.
    let cols = interp.columns_of(&frags);
    let (mut t_float, mut t_model, mut t_interp) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..rounds.max(1) {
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
        interp.run_columns(black_box(&cols), &mut flat);
        black_box(&flat);
        t_interp.push(frags.len() as f64 / t.elapsed().as_secs_f64());
    }
    // The compiled reading must be the model, on every fragment timed.
    for (k, raws) in frags.iter().enumerate() {
        let want = model.eval(raws);
        crate::error::ensure!(
            flat[3 * k..3 * k + 3] == want,
            "internal error: the compiled netlist reading disagrees with the model on inputs {raws:?}: model {want:?}, compiled {:?}",
            &flat[3 * k..3 * k + 3]
        );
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
            name: "compiled netlist",
            per_sec: median(t_interp),
            note: compiled_note(&interp),
        },
    ];
    if let Some(n) = sims {
        let work = tempfile_dir()?;
        let u = eda::flow::build(cfg, unit)?;
        let vec_dir = work.join("vectors");
        let (layout, _) = vectors::write_set(cfg, unit, n, 1, &vec_dir, &|_| {})?;
        for s in [eda::sim::Simulator::Verilator, eda::sim::Simulator::Icarus] {
            let c = rtl_reading(&u, cfg, s, &vec_dir, &layout, &work)?;
            let res = c.sim.as_ref().expect("a simulator reading keeps its run");
            crate::error::ensure!(
                c.passed(),
                "{} disagrees with the model: {} of {} vectors passed; first mismatch: {}",
                s.name(),
                res.passed,
                layout.vectors,
                c.first
                    .as_ref()
                    .map_or_else(|| "none".into(), |m| m.to_string())
            );
            r.push(Reading {
                name: if s == eda::sim::Simulator::Verilator {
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

/// What a compiled-reading row says about the program it timed.
fn compiled_note(c: &ir::compiled::Compiled) -> String {
    let (instructions, wide) = c.size();
    format!(
        "rtlgen compiled reading: {instructions} instructions ({wide} on i128 lanes), batches of {}, {}",
        ir::compiled::LANES,
        hwmodel::simd::name()
    )
}

fn tempfile_dir() -> Result<std::path::PathBuf> {
    let d = std::env::temp_dir().join(format!("bumpmux-bench-{}", std::process::id()));
    std::fs::create_dir_all(&d)?;
    Ok(d)
}

/// The readings as a table.
pub fn table(cfg: &Resolved, unit: Unit, readings: &[Reading]) -> String {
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
    s
}

/// One row of the speed-versus-fidelity table.
pub struct Fidelity {
    pub name: &'static str,
    pub per_sec: f64,
    /// Fragments checked against the bit-true model, and how many differ and by how much.
    pub checked: u64,
    pub differ: u64,
    pub max_lsb: Option<u64>,
    pub note: String,
}

/// Every reading of the unit on a scene's fragments (the same input codes for all):
/// fragments per second, and error against the bit-true result. In-process readings run
/// interleaved, `rounds` times; the simulators run the first `sim_count` fragments.
pub fn fidelity(
    cfg: &Resolved,
    unit: Unit,
    frags: &[Vec<i128>],
    rounds: usize,
    sim_count: Option<u64>,
) -> Result<Vec<Fidelity>> {
    use hwmodel::reference;
    let mut model = vectors::Model::new(cfg, unit);
    let truth: Vec<[i128; 3]> = frags.iter().map(|r| model.eval(r)).collect();
    let floats: Vec<_> = frags
        .iter()
        .map(|r| float_shader::prepare(cfg, unit, r))
        .collect();
    let net = ir::Netlist::build(cfg, unit)?;
    let mut interp = ir::compiled::Compiled::new(&net);
    let mut flat = Vec::new();
    let cols = interp.columns_of(frags);
    let mut t: [Vec<f64>; 4] = Default::default();
    let n = frags.len() as f64;
    for _ in 0..rounds.max(1) {
        let s = Instant::now();
        for f in &floats {
            black_box(float_shader::shade(black_box(f)));
        }
        t[0].push(n / s.elapsed().as_secs_f64());
        let s = Instant::now();
        for r in frags {
            black_box(reference::output_codes(
                cfg,
                &reference::shade(cfg, unit, black_box(r)),
            ));
        }
        t[1].push(n / s.elapsed().as_secs_f64());
        let s = Instant::now();
        for r in frags {
            black_box(model.eval(black_box(r)));
        }
        t[2].push(n / s.elapsed().as_secs_f64());
        let s = Instant::now();
        interp.run_columns(black_box(&cols), &mut flat);
        black_box(&flat);
        t[3].push(n / s.elapsed().as_secs_f64());
    }
    let compare = |codes: &mut dyn Iterator<Item = [i128; 3]>| {
        let (mut differ, mut max) = (0u64, 0u64);
        for (c, w) in codes.zip(&truth) {
            let e = (0..3)
                .map(|k| (c[k] - w[k]).unsigned_abs() as u64)
                .max()
                .unwrap_or(0);
            differ += (e > 0) as u64;
            max = max.max(e);
        }
        (differ, max)
    };
    let (f32_d, f32_m) = compare(&mut floats.iter().map(|f| {
        let c = float_shader::shade(f);
        [c[0] as i128, c[1] as i128, c[2] as i128]
    }));
    let (f64_d, f64_m) = compare(
        &mut frags
            .iter()
            .map(|r| reference::output_codes(cfg, &reference::shade(cfg, unit, r))),
    );
    // `flat` holds the last timed round's outputs.
    let interp_out: Vec<[i128; 3]> = flat.chunks(3).map(|v| [v[0], v[1], v[2]]).collect();
    let (ir_d, ir_m) = compare(&mut interp_out.into_iter());
    let nf = frags.len() as u64;
    let mut rows = vec![
        Fidelity {
            name: "f32 float shader",
            per_sec: median(t[0].clone()),
            checked: nf,
            differ: f32_d,
            max_lsb: Some(f32_m),
            note: "glam Vec3, same input codes; the speed baseline".into(),
        },
        Fidelity {
            name: "f64 reference",
            per_sec: median(t[1].clone()),
            checked: nf,
            differ: f64_d,
            max_lsb: Some(f64_m),
            note: "exact mathematics on the same input codes".into(),
        },
        Fidelity {
            name: "bit-true model",
            per_sec: median(t[2].clone()),
            checked: nf,
            differ: 0,
            max_lsb: Some(0),
            note: "hwmodel Eval: the hardware result, by definition".into(),
        },
        Fidelity {
            name: "compiled netlist",
            per_sec: median(t[3].clone()),
            checked: nf,
            differ: ir_d,
            max_lsb: Some(ir_m),
            note: compiled_note(&interp),
        },
    ];
    if let Some(count) = sim_count {
        let work = tempfile_dir()?;
        let u = eda::flow::build(cfg, unit)?;
        let vec_dir = work.join("vectors");
        let take = (count as usize).min(frags.len());
        let (layout, _) = vectors::write_vectors(
            cfg,
            unit,
            vectors::Stream::Given(&frags[..take]),
            &vec_dir,
            &|_| {},
        )?;
        for s in [eda::sim::Simulator::Verilator, eda::sim::Simulator::Icarus] {
            let c = rtl_reading(&u, cfg, s, &vec_dir, &layout, &work)?;
            let res = c.sim.as_ref().expect("a simulator reading keeps its run");
            rows.push(Fidelity {
                name: if s == eda::sim::Simulator::Verilator {
                    "Verilator"
                } else {
                    "Icarus Verilog"
                },
                per_sec: layout.vectors as f64 / res.run_secs,
                checked: layout.vectors,
                differ: res.not_passed(layout.vectors),
                max_lsb: None,
                note: format!(
                    "emitted RTL; the first {take} fragments plus the extremes; build {:.1} s not counted",
                    res.build_secs
                ),
            });
        }
        let _ = std::fs::remove_dir_all(&work);
    }
    Ok(rows)
}

pub fn fidelity_markdown(cfg: &Resolved, unit: Unit, scene: &str, rows: &[Fidelity]) -> String {
    let base = rows[0].per_sec;
    let mut s = format!(
        "Speed and fidelity of every reading of the {unit} unit on `{scene}` (config `{}`, hash {}), one thread.\n\
         Error is against the bit-true model's output codes on the same input codes.\n\n\
         | reading | fragments/s | ratio to f32 | fragments checked | differ | max LSB | note |\n\
         |---|---:|---:|---:|---:|---:|---|\n",
        cfg.name,
        cfg.hash()
    );
    for r in rows {
        s += &format!(
            "| {} | {:.0} | {:.4} | {} | {} | {} | {} |\n",
            r.name,
            r.per_sec,
            r.per_sec / base,
            r.checked,
            r.differ,
            r.max_lsb
                .map(|m| m.to_string())
                .unwrap_or_else(|| "-".into()),
            r.note
        );
    }
    s
}

/// One simulator's reading of the unit's RTL on a vector set, through
/// [`eda::readings::check_readings`].
fn rtl_reading(
    u: &eda::flow::UnitRtl,
    cfg: &Resolved,
    s: eda::sim::Simulator,
    dir: &std::path::Path,
    layout: &vectors::Layout,
    work: &std::path::Path,
) -> Result<eda::readings::Checked> {
    let set = eda::readings::VectorSet { dir, layout };
    let rtl = eda::readings::Reading::Rtl(s);
    Ok(eda::readings::check_readings(&u.subject(cfg, work), set, &[rtl], 1)?.remove(0))
}
