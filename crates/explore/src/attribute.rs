//! `bumpmux attribute`: which width to buy next. Each format in the config is widened
//! alone (width and fraction bits both, so its range stays) and the scene re-rendered; the
//! drop in the image's mean squared error against the f64 reference is that node's share
//! of the error. Table sizes and Newton steps are tried the same way.

use crate::error::{Context, Result};
use hwmodel::{config, Unit};
use std::fmt::Write as _;
use std::path::Path;

/// One knob of the config and how to widen it.
struct Knob {
    key: String,
    /// Settings that widen it, for `sweep::point_text`.
    set: Vec<(String, String)>,
    what: String,
}

/// The knobs of [`config::KNOBS`] a config's text has, for `unit`, in the list's order. The
/// colour output's width is not a knob: it is the unit the error is measured in.
fn knobs(text: &str, unit: Unit, widen: i64) -> Result<Vec<Knob>> {
    let doc: crate::edit::ConfigDoc = text.parse().context("parsing the config")?;
    let mut out = Vec::new();
    for k in config::KNOBS.iter().filter(|k| k.applies(unit)) {
        if doc.item(k.key).is_none() {
            continue;
        }
        let full = k.key.to_string();
        match k.kind {
            config::KnobKind::Count { widen: step, .. } => {
                let Some(n) = doc.integer(k.key) else {
                    continue;
                };
                let step = step.unwrap_or(widen);
                out.push(Knob {
                    key: full.clone(),
                    set: vec![(full, (n + step).to_string())],
                    what: format!("{n} -> {}", n + step),
                });
            }
            _ => {
                let Some((w, fr)) = doc.format(k.key) else {
                    continue;
                };
                out.push(Knob {
                    key: full.clone(),
                    set: vec![
                        (format!("{full}.width"), (w + widen).to_string()),
                        (format!("{full}.frac"), (fr + widen).to_string()),
                    ],
                    what: format!("{w}.{fr} -> {}.{}", w + widen, fr + widen),
                });
            }
        }
    }
    Ok(out)
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct Row {
    pub unit: String,
    pub node: String,
    pub change: String,
    pub mse: f64,
    pub psnr_db: f64,
    pub max_lsb: u64,
    /// Fraction of the base config's MSE that widening this node alone removes.
    pub share: f64,
    /// Analytic GE added by the change.
    pub added_ge: f64,
    /// Refused by validation, with the reason.
    pub refused: Option<String>,
}

/// Image error of one config on a scene: (MSE in LSB², PSNR, max LSB), all frames.
fn scene_error(
    cfg: &hwmodel::Resolved,
    sc: &scene::render::Staged,
    unit: Unit,
) -> Result<(f64, f64, u64)> {
    let prep = sc
        .prepare(cfg)
        .with_context(|| format!("preparing {}", sc.scene().path))?;
    let peak = cfg.combine.out.fmt.max_raw() as f64;
    let m = scene::render::scene_metrics(&prep, unit);
    // metrics() reports 999 dB for an exact image.
    let mse = if m.psnr_db >= 999.0 {
        0.0
    } else {
        peak * peak / 10f64.powf(m.psnr_db / 10.0)
    };
    Ok((mse, m.psnr_db, m.max_abs_lsb))
}

pub fn run(
    setup: &crate::Setup,
    config_path: &Path,
    scene_path: &Path,
    units: &[Unit],
    widen: i64,
) -> Result<Vec<Row>> {
    let src = config::read_source(config_path)?;
    let limits = setup.limits;
    let base = setup.parse(&src.text, &src.shown, "base")?;
    let text = src.text;
    let sc = setup.scene(scene_path)?;
    // The surface, height field and raster, built once for every widened config.
    let sc = scene::render::Staged::new(&sc).with_context(|| format!("preparing {}", sc.path))?;
    let units: Vec<Unit> = if units.is_empty() {
        base.units.clone()
    } else {
        units.to_vec()
    };
    let per_unit: Vec<Vec<Knob>> = units
        .iter()
        .map(|&u| knobs(&text, u, widen))
        .collect::<Result<_>>()?;
    let pb = indicatif::ProgressBar::new(per_unit.iter().map(Vec::len).sum::<usize>() as u64);
    if !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        pb.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    pb.set_style(
        indicatif::ProgressStyle::with_template("attribute [{bar:40}] {pos}/{len} ({eta})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    let mut rows = Vec::new();
    for (&unit, mine_knobs) in units.iter().zip(&per_unit) {
        if !base.has(unit) {
            crate::error::bail!(
                "the {unit} unit is not enabled in {}",
                config_path.display()
            );
        }
        let (base_mse, base_psnr, base_max) = scene_error(&base, &sc, unit)?;
        let base_ge = crate::unit_ge(&base, unit)?;
        rows.push(Row {
            unit: unit.name().into(),
            node: "(base config)".into(),
            change: String::new(),
            mse: base_mse,
            psnr_db: base_psnr,
            max_lsb: base_max,
            share: 0.0,
            added_ge: 0.0,
            refused: None,
        });
        use rayon::prelude::*;
        let mut mine: Vec<Row> = mine_knobs
            .par_iter()
            .map(|k| -> Result<Row> {
                let t = crate::sweep::point_text(&text, &k.set)?;
                let mut row = Row {
                    unit: unit.name().into(),
                    node: k.key.clone(),
                    change: k.what.clone(),
                    mse: base_mse,
                    psnr_db: base_psnr,
                    max_lsb: base_max,
                    share: 0.0,
                    added_ge: 0.0,
                    refused: None,
                };
                match config::parse_with(&t, &k.key, "variant", limits) {
                    Err(e) => row.refused = Some(e.to_string().lines().next().unwrap_or("").into()),
                    Ok(cfg) if cfg.has(unit) => {
                        let (mse, psnr, max) = scene_error(&cfg, &sc, unit)?;
                        row.mse = mse;
                        row.psnr_db = psnr;
                        row.max_lsb = max;
                        row.share = if base_mse > 0.0 {
                            (base_mse - mse) / base_mse
                        } else {
                            0.0
                        };
                        row.added_ge = crate::unit_ge(&cfg, unit)? - base_ge;
                    }
                    Ok(_) => {}
                }
                pb.inc(1);
                Ok(row)
            })
            .collect::<Result<_>>()?;
        mine.sort_by(|a, b| b.share.partial_cmp(&a.share).expect("finite"));
        rows.extend(mine);
    }
    pb.finish_and_clear();
    Ok(rows)
}

pub fn markdown(rows: &[Row], widen: i64, scene: &str) -> String {
    let mut o = format!(
        "Error attribution on `{scene}`: each node widened alone (formats by {widen} bits of width and\n\
         fraction, tables by 2 address bits, one more Newton step). `share` is the fraction of the\n\
         base config's image MSE (against the f64 reference) that the change removes; a negative\n\
         share means the change made the image worse.\n\n\
         | unit | node | change | image MSE (LSB²) | PSNR dB | max LSB | share of error | added GE | GE per 1% |\n\
         |---|---|---|---:|---:|---:|---:|---:|---:|\n"
    );
    for r in rows {
        if let Some(why) = &r.refused {
            let _ = writeln!(
                o,
                "| {} | {} | {} | refused: {} | | | | | |",
                r.unit,
                r.node,
                r.change,
                why.replace('|', "\\|")
            );
            continue;
        }
        let per = if r.share > 0.001 {
            format!("{:.0}", r.added_ge / (100.0 * r.share))
        } else {
            "-".into()
        };
        let _ = writeln!(
            o,
            "| {} | {} | {} | {:.4} | {:.2} | {} | {:.1}% | {:.0} | {per} |",
            r.unit,
            r.node,
            r.change,
            r.mse,
            r.psnr_db,
            r.max_lsb,
            100.0 * r.share,
            r.added_ge
        );
    }
    o
}
