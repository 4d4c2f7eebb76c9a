//! `bumpmux sweep`: the accuracy-versus-cost trade over a grid of configs, and
//! `bumpmux sweep-merge`, which joins the slices of a sharded sweep.
//!
//! Each point of the grid is the base config with some keys set. For every unit it
//! measures area and depth (Yosys, or the analytic model with `--analytic`), pipeline
//! latency, vector-level error against the f64 reference, image-level error on each scene,
//! and model throughput as a ratio against the f32 shader on the same fragments. Results
//! are cached per point under `OUT/cache/`, keyed by a hash of everything that determines
//! them, so an interrupted sweep resumes where it stopped.

use crate::error::{bail, Context, Result};
use hwmodel::{config, float_shader, vectors, Resolved, Unit};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One swept key and the values it takes.
#[derive(Debug, Clone)]
pub struct Axis {
    pub key: String,
    pub values: Vec<String>,
}

/// Short names for the keys a designer sweeps most. `vector.width` is the width series'
/// W (see `bumpmux area --series`): it scales every vector format around the normalizers.
const ALIASES: &[(&str, &str)] = &[
    ("rsqrt.lut_bits", "normalizer.lut_bits"),
    ("rsqrt.newton", "normalizer.newton_steps"),
    ("rsqrt.method", "normalizer.method"),
    ("rsqrt.width", "normalizer.rsqrt.width"),
    ("dot.width", "dot.format.width"),
];

/// Parse `KEY=RANGE[,KEY=RANGE...]`; RANGE is `a..b` (inclusive), `a..b:step`, `x|y|z`
/// or one value.
pub fn parse_axes(specs: &[String]) -> Result<Vec<Axis>> {
    let mut out: Vec<Axis> = Vec::new();
    for spec in specs.iter().flat_map(|s| s.split(',')) {
        let spec = spec.trim();
        if spec.is_empty() {
            continue;
        }
        let (key, range) = spec.split_once('=').with_context(|| {
            format!("--vary `{spec}`: expected KEY=RANGE, e.g. normalizer.lut_bits=4..10")
        })?;
        let key = key.trim();
        let key = ALIASES
            .iter()
            .find(|(a, _)| *a == key)
            .map(|(_, k)| k.to_string())
            .unwrap_or_else(|| key.to_string());
        let range = range.trim();
        let values: Vec<String> = if let Some((a, rest)) = range.split_once("..") {
            let (b, step) = rest.split_once(':').unwrap_or((rest, "1"));
            let int = |s: &str, what: &str| -> Result<i64> {
                s.trim().parse().with_context(|| {
                    format!("--vary `{spec}`: the range's {what} `{s}` is not an integer")
                })
            };
            let (a, b, step) = (int(a, "start")?, int(b, "end")?, int(step, "step")?);
            if step <= 0 || b < a {
                bail!(
                    "--vary `{spec}`: a range runs upwards, a..b with a <= b and a positive step"
                );
            }
            if (b - a) / step > 10_000 {
                bail!("--vary `{spec}`: more than 10000 values");
            }
            (a..=b)
                .step_by(step as usize)
                .map(|v| v.to_string())
                .collect()
        } else {
            range.split('|').map(|v| v.trim().to_string()).collect()
        };
        if values.iter().any(String::is_empty) {
            bail!("--vary `{spec}`: an empty value");
        }
        if out.iter().any(|a| a.key == key) {
            bail!("--vary: `{key}` is given twice");
        }
        out.push(Axis { key, values });
    }
    if out.is_empty() {
        bail!("--vary: no axis given");
    }
    Ok(out)
}

pub use crate::edit::{point_text, VECTOR_FRAC, VECTOR_WIDTH};

/// Every combination, the first axis slowest.
pub fn grid(axes: &[Axis]) -> Vec<Vec<(String, String)>> {
    let mut pts: Vec<Vec<(String, String)>> = vec![Vec::new()];
    for a in axes {
        pts = pts
            .into_iter()
            .flat_map(|p| {
                a.values.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push((a.key.clone(), v.clone()));
                    q
                })
            })
            .collect();
    }
    pts
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct SceneError {
    pub scene: String,
    pub psnr_db: f64,
    pub max_lsb: u64,
    pub mean_angle_deg: f64,
    pub max_angle_deg: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct UnitPoint {
    pub unit: String,
    /// Gate equivalents, and the cells on the unit's critical path, from `area_source`.
    pub ge: f64,
    pub depth: u64,
    /// The clock the unit runs at (ps): its critical path across the hierarchy, or its
    /// achieved stage delay when pipelined, clock-to-Q included; from Yosys's netlists,
    /// or the delay model with `--analytic`.
    #[serde(default)]
    pub delay_ps: f64,
    pub area_source: String,
    pub analytic_ge: f64,
    pub latency: u32,
    pub vectors: u64,
    pub max_lsb: u64,
    pub mean_lsb: f64,
    pub exact_pct: f64,
    pub scenes: Vec<SceneError>,
    /// Model fragments per second divided by the f32 shader's, on the same fragments.
    pub model_vs_f32: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Point {
    pub index: usize,
    pub settings: Vec<(String, String)>,
    pub config_hash: String,
    /// Why the point's config is refused, if it is.
    pub invalid: Option<String>,
    pub units: Vec<UnitPoint>,
}

pub struct SweepOpts<'a> {
    pub base: &'a Path,
    pub axes: Vec<Axis>,
    pub scenes: Vec<PathBuf>,
    pub units: Vec<Unit>,
    pub vectors: u64,
    pub analytic: bool,
    pub jobs: usize,
    pub shard: (usize, usize),
    pub out: &'a Path,
    pub setup: &'a crate::Setup,
}

fn hex(d: &[u8]) -> String {
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// Throughput of the model against the f32 shader on the same fragments (3 rounds,
/// interleaved, median ratio).
fn model_ratio(cfg: &Resolved, unit: Unit) -> f64 {
    let mut model = vectors::Model::new(cfg, unit);
    let frags = vectors::random_chunk(&model, 7, 0, 2000);
    let floats: Vec<_> = frags
        .iter()
        .map(|r| float_shader::prepare(cfg, unit, r))
        .collect();
    let mut ratios = Vec::new();
    for _ in 0..3 {
        let t = Instant::now();
        for f in &floats {
            std::hint::black_box(float_shader::shade(std::hint::black_box(f)));
        }
        let tf = t.elapsed().as_secs_f64();
        let t = Instant::now();
        for r in &frags {
            std::hint::black_box(model.eval(std::hint::black_box(r)));
        }
        let tm = t.elapsed().as_secs_f64();
        ratios.push(tf / tm.max(1e-12));
    }
    ratios.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
    ratios[1]
}

fn measure(o: &SweepOpts, cfg: &Resolved, work: &Path) -> Result<Vec<UnitPoint>> {
    let units: Vec<Unit> = if o.units.is_empty() {
        cfg.units.clone()
    } else {
        o.units.iter().copied().filter(|u| cfg.has(*u)).collect()
    };
    let cal = o.setup.calibration_for(cfg)?;
    let built: Vec<eda::flow::UnitRtl> = units
        .iter()
        .map(|&u| eda::flow::build_with(cfg, u, &cal))
        .collect::<Result<_, _>>()?;
    let areas = if o.analytic {
        None
    } else {
        let refs: Vec<&eda::flow::UnitRtl> = built.iter().collect();
        Some(eda::area::units_area(
            &refs,
            &o.setup.liberty,
            &work.join("synth"),
        )?)
    };
    let scenes: Vec<scene::Scene> = o
        .scenes
        .iter()
        .map(|p| o.setup.scene(p))
        .collect::<Result<_, _>>()?;
    let mut out = Vec::new();
    for (k, (&unit, u)) in units.iter().zip(&built).enumerate() {
        let analytic: f64 = rtlgen::analytic::pipelined_unit_ge(&u.net, &u.rtl.schedule);
        let (ge, depth, delay_ps, source) = match &areas {
            Some(a) => (a[k].area_ge, a[k].depth, a[k].sign_off.stage_ps, "yosys"),
            None => (analytic, 0, u.rtl.schedule.stage_delay_ps, "analytic"),
        };
        // Vector-level error: the extremes plus random vectors against the f64 reference.
        let stats = eda::flow::error_stats(cfg, unit, o.vectors, 1, 61)?;
        let mut scene_errs = Vec::new();
        for s in &scenes {
            let prep = scene::render::prepare(s, cfg)
                .with_context(|| format!("preparing scene {}", s.path))?;
            let m = scene::render::scene_metrics(&prep, unit);
            scene_errs.push(SceneError {
                scene: s.name.clone(),
                psnr_db: m.psnr_db,
                max_lsb: m.max_abs_lsb,
                mean_angle_deg: m.mean_angle_deg,
                max_angle_deg: m.max_angle_deg,
            });
        }
        out.push(UnitPoint {
            unit: unit.name().to_string(),
            ge,
            depth,
            delay_ps,
            area_source: source.to_string(),
            analytic_ge: analytic,
            latency: u.rtl.latency,
            vectors: stats.vectors,
            max_lsb: stats.max_err_lsb,
            mean_lsb: stats.channels.iter().map(|c| c.mean_err_lsb).sum::<f64>() / 3.0,
            exact_pct: stats.exact_pct,
            scenes: scene_errs,
            model_vs_f32: model_ratio(cfg, unit),
        });
    }
    Ok(out)
}

/// The cache key of a point: its config, and everything else its figures depend on.
fn cache_key(o: &SweepOpts, text: &str) -> Result<String> {
    let mut h = Sha256::new();
    h.update(text.as_bytes());
    h.update(format!(
        "|units {:?}|vectors {}|analytic {}|v{}",
        o.units,
        o.vectors,
        o.analytic,
        env!("CARGO_PKG_VERSION")
    ));
    for s in &o.scenes {
        h.update(std::fs::read(s).with_context(|| format!("reading {}", s.display()))?);
    }
    Ok(hex(&h.finalize())[..20].to_string())
}

pub fn run(o: &SweepOpts) -> Result<Vec<Point>> {
    let src = config::read_source(o.base)?;
    o.setup.parse(&src.text, &src.shown, "base")?;
    let base = src.text;
    let all = grid(&o.axes);
    let (i, n) = o.shard;
    let mine: Vec<(usize, Vec<(String, String)>)> = all
        .into_iter()
        .enumerate()
        .filter(|(k, _)| k % n == i)
        .collect();
    let cache = o.out.join("cache");
    std::fs::create_dir_all(&cache).with_context(|| format!("creating {}", cache.display()))?;
    let pb = indicatif::ProgressBar::new(mine.len() as u64);
    pb.set_style(
        indicatif::ProgressStyle::with_template(
            "sweep [{bar:40}] {pos}/{len} points ({elapsed}, eta {eta}) {msg}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(o.jobs.max(1))
        .build()
        .context("starting the worker threads")?;
    let results: Vec<Result<Point>> = pool.install(|| {
        mine.par_iter()
            .map(|(index, settings)| {
                let r = (|| -> Result<Point> {
                    let text = point_text(&base, settings)?;
                    let key = cache_key(o, &text)?;
                    let cached = cache.join(format!("{key}.json"));
                    if let Ok(t) = std::fs::read_to_string(&cached) {
                        if let Ok(mut p) = serde_json::from_str::<Point>(&t) {
                            p.index = *index;
                            pb.set_message("(cached)");
                            return Ok(p);
                        }
                    }
                    let name = format!("sweep{index:04}");
                    let mut p = Point {
                        index: *index,
                        settings: settings.clone(),
                        config_hash: String::new(),
                        invalid: None,
                        units: Vec::new(),
                    };
                    match o.setup.parse(&text, &name, &name) {
                        Err(e) => p.invalid = Some(e.to_string()),
                        Ok(cfg) => {
                            p.config_hash = cfg.hash();
                            let work = o.out.join("work").join(&key);
                            p.units = measure(o, &cfg, &work)?;
                            let _ = std::fs::remove_dir_all(&work);
                        }
                    }
                    let json = serde_json::to_string_pretty(&p)? + "\n";
                    hwmodel::outfile::write_atomic(&cached, json.as_bytes())
                        .with_context(|| format!("writing {}", cached.display()))?;
                    Ok(p)
                })();
                pb.inc(1);
                r.with_context(|| format!("sweep point {index} ({settings:?})"))
            })
            .collect()
    });
    pb.finish_and_clear();
    let mut pts = results.into_iter().collect::<Result<Vec<_>>>()?;
    pts.sort_by_key(|p| p.index);
    if !pts.is_empty() && pts.iter().all(|p| p.invalid.is_some()) {
        bail!(
            "every point of the sweep is refused by validation; the first: {}",
            pts[0].invalid.as_deref().unwrap_or("")
        );
    }
    Ok(pts)
}

/// `--shard i/n`, 0-based.
pub fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let (i, n) = s
        .split_once('/')
        .with_context(|| format!("--shard `{s}`: expected i/n, e.g. 0/4"))?;
    let (i, n): (usize, usize) = (
        i.trim()
            .parse()
            .with_context(|| format!("--shard `{s}`: `{i}` is not a number"))?,
        n.trim()
            .parse()
            .with_context(|| format!("--shard `{s}`: `{n}` is not a number"))?,
    );
    if n == 0 || i >= n {
        bail!("--shard `{s}`: needs 0 <= i < n");
    }
    Ok((i, n))
}

/// Points on the lower-left front of (cost, error): none cheaper with no more error.
pub fn pareto(points: &[(f64, f64)]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..points.len()).collect();
    idx.sort_by(|&a, &b| {
        points[a]
            .0
            .partial_cmp(&points[b].0)
            .expect("finite")
            .then(points[a].1.partial_cmp(&points[b].1).expect("finite"))
    });
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for k in idx {
        if points[k].1 < best {
            best = points[k].1;
            front.push(k);
        }
    }
    front
}

pub fn csv(pts: &[Point]) -> String {
    let keys: Vec<String> = pts
        .first()
        .map(|p| p.settings.iter().map(|(k, _)| k.clone()).collect())
        .unwrap_or_default();
    let scenes: Vec<String> = pts
        .iter()
        .flat_map(|p| p.units.iter())
        .next()
        .map(|u| u.scenes.iter().map(|s| s.scene.clone()).collect())
        .unwrap_or_default();
    let mut o = String::from("index,");
    for k in &keys {
        let _ = write!(o, "{k},");
    }
    o += "config_hash,unit,ge,depth,delay_ps,area_source,analytic_ge,latency,vectors,max_lsb,mean_lsb,exact_pct,model_vs_f32";
    for s in &scenes {
        let _ = write!(o, ",{s}_psnr_db,{s}_max_lsb,{s}_max_angle_deg");
    }
    o += ",invalid\n";
    for p in pts {
        let head = {
            let mut h = format!("{},", p.index);
            for (_, v) in &p.settings {
                let _ = write!(h, "{v},");
            }
            h
        };
        if let Some(e) = &p.invalid {
            let _ = writeln!(
                o,
                "{head},,,,,,,,,,,,{}\"{}\"",
                ",,,".repeat(scenes.len()),
                e.replace('"', "'").replace('\n', " ")
            );
            continue;
        }
        for u in &p.units {
            let _ = write!(
                o,
                "{head}{},{},{:.1},{},{:.0},{},{:.1},{},{},{},{:.4},{:.2},{:.4}",
                p.config_hash,
                u.unit,
                u.ge,
                u.depth,
                u.delay_ps,
                u.area_source,
                u.analytic_ge,
                u.latency,
                u.vectors,
                u.max_lsb,
                u.mean_lsb,
                u.exact_pct,
                u.model_vs_f32
            );
            for s in &u.scenes {
                let _ = write!(o, ",{:.2},{},{:.3}", s.psnr_db, s.max_lsb, s.max_angle_deg);
            }
            o += ",\n";
        }
    }
    o
}

/// Error (mean LSB against the f64 reference) against cost (GE or depth) per unit, with
/// each unit's Pareto front drawn as a line.
pub struct ParetoChart {
    pub series: Vec<(String, Vec<(f64, f64)>)>,
    pub by_depth: bool,
    pub title: String,
}

impl ParetoChart {
    pub fn new(pts: &[Point], by_depth: bool) -> Result<ParetoChart> {
        let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
        for p in pts {
            for u in &p.units {
                let x = if by_depth { u.delay_ps } else { u.ge };
                let y = u.mean_lsb.max(1e-4);
                match series.iter_mut().find(|(n, _)| *n == u.unit) {
                    Some((_, v)) => v.push((x, y)),
                    None => series.push((u.unit.clone(), vec![(x, y)])),
                }
            }
        }
        if series.iter().all(|(_, v)| v.is_empty()) {
            bail!("no valid point to plot");
        }
        let title = if by_depth {
            "mean error vs clock period, Pareto front per unit"
        } else {
            "mean error vs area, Pareto front per unit"
        };
        Ok(ParetoChart {
            series,
            by_depth,
            title: title.into(),
        })
    }
}

impl ParetoChart {
    pub fn titled(mut self, title: &str) -> Self {
        self.title = title.into();
        self
    }
}

/// Write the joined results: points.json, points.csv, and pareto-ge and pareto-delay as
/// SVG and PNG.
pub fn write_results(pts: &[Point], out: &Path, draw: &dyn crate::Charts) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let w = |name: &str, bytes: &[u8]| {
        let p = out.join(name);
        hwmodel::outfile::write_atomic(&p, bytes)
            .with_context(|| format!("writing {}", p.display()))
    };
    w(
        "points.json",
        (serde_json::to_string_pretty(pts)? + "\n").as_bytes(),
    )?;
    w("points.csv", csv(pts).as_bytes())?;
    if pts.iter().any(|p| !p.units.is_empty()) {
        let mut charts = vec![("pareto-ge", ParetoChart::new(pts, false)?)];
        if pts.iter().flat_map(|p| &p.units).any(|u| u.delay_ps > 0.0) {
            charts.push(("pareto-delay", ParetoChart::new(pts, true)?));
        }
        for (name, c) in charts {
            if let Some((svg, png)) = draw.pareto(&c)? {
                w(&format!("{name}.svg"), svg.as_bytes())?;
                w(&format!("{name}.png"), &png)?;
            }
        }
    }
    Ok(())
}

/// A shard's slice, for `sweep-merge`.
pub fn write_shard(pts: &[Point], shard: (usize, usize), out: &Path) -> Result<PathBuf> {
    let p = out.join(format!("shard-{}-of-{}.json", shard.0, shard.1));
    hwmodel::outfile::write_atomic(&p, (serde_json::to_string_pretty(pts)? + "\n").as_bytes())
        .with_context(|| format!("writing {}", p.display()))?;
    Ok(p)
}

/// Join shard files (or directories holding them) into one result set.
pub fn merge(inputs: &[PathBuf]) -> Result<Vec<Point>> {
    let mut files = Vec::new();
    for i in inputs {
        if i.is_dir() {
            let mut v: Vec<PathBuf> = std::fs::read_dir(i)
                .with_context(|| format!("reading {}", i.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.file_name()
                        .is_some_and(|n| n.to_string_lossy().starts_with("shard-"))
                })
                .collect();
            v.sort();
            files.extend(v);
        } else {
            files.push(i.clone());
        }
    }
    if files.is_empty() {
        bail!("sweep-merge: no shard-*.json files found in {inputs:?}");
    }
    let mut pts: Vec<Point> = Vec::new();
    for f in &files {
        let t = std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?;
        let v: Vec<Point> = serde_json::from_str(&t)
            .with_context(|| format!("{} is not a sweep shard", f.display()))?;
        pts.extend(v);
    }
    pts.sort_by_key(|p| p.index);
    for w in pts.windows(2) {
        if w[0].index == w[1].index {
            bail!("sweep-merge: point {} appears in two shards", w[0].index);
        }
    }
    Ok(pts)
}

/// The points as a Markdown table.
pub fn table(pts: &[Point]) -> String {
    let mut o = String::from("| point | settings | unit | GE | depth | clock ps | latency | max LSB | mean LSB | exact % |\n|---:|---|---|---:|---:|---:|---:|---:|---:|---:|\n");
    for p in pts {
        let set: Vec<String> = p.settings.iter().map(|(k, v)| format!("{k}={v}")).collect();
        if let Some(e) = &p.invalid {
            let first = e.lines().next().unwrap_or("");
            let _ = writeln!(
                o,
                "| {} | {} | refused | {first} | | | | | | |",
                p.index,
                set.join(" ")
            );
            continue;
        }
        for u in &p.units {
            let _ = writeln!(
                o,
                "| {} | {} | {} | {:.0} | {} | {:.0} | {} | {} | {:.4} | {:.2} |",
                p.index,
                set.join(" "),
                u.unit,
                u.ge,
                u.depth,
                u.delay_ps,
                u.latency,
                u.max_lsb,
                u.mean_lsb,
                u.exact_pct
            );
        }
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(pairs: &[(&str, &str)]) -> Vec<(String, String)> {
        pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect()
    }

    fn base(name: &str) -> String {
        std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../..")
                .join(name),
        )
        .unwrap()
    }

    #[test]
    fn vector_frac_names_the_width_series() {
        let b = base("configs/default.toml");
        let by_frac = point_text(&b, &set(&[("vector.frac", "10")])).unwrap();
        let by_width = point_text(&b, &set(&[("vector.width", "12")])).unwrap();
        assert_eq!(by_frac, by_width);
        let both = set(&[("vector.frac", "10"), ("vector.width", "12")]);
        assert!(point_text(&b, &both).is_err());
    }

    /// `specular.method=squaring|logexp` gives valid points from a base of either method.
    #[test]
    fn switching_the_specular_method_brings_its_keys() {
        let limits = hwmodel::config::Limits::default();
        for name in [
            "configs/default.toml",
            "configs/wide.toml",
            "configs/minimal.toml",
        ] {
            let b = base(name);
            for m in ["squaring", "logexp"] {
                let t = point_text(&b, &set(&[("specular.method", m)])).unwrap();
                let cfg = hwmodel::config::parse_with(&t, name, "point", limits)
                    .unwrap_or_else(|e| panic!("{name} with {m}: {e}\n{t}"));
                let s = cfg.specular.expect("specular enabled");
                assert_eq!(format!("{:?}", s.method).to_lowercase(), m);
            }
        }
        // A key the point sets itself is kept, so validation can refuse it.
        let b = base("configs/default.toml");
        let t = point_text(
            &b,
            &set(&[("specular.method", "squaring"), ("specular.lut_bits", "5")]),
        )
        .unwrap();
        assert!(t.contains("lut_bits = 5"), "{t}");
    }
}
