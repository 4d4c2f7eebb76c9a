//! `bumpmux tradeoff-report`: assembles `reports/tradeoff.md` from the runs that
//! `scripts/gen-reports.sh tradeoff` makes:
//! - a Yosys sweep of the width series W for the proposed and classic units on one scene
//!   (`sweep/points.json`), drawn as Pareto charts and read at matched error;
//! - `bumpmux fit --json` on every shipped scene, and the classic unit fitted to the same
//!   bound on one scene, both synthesized (`bumpmux area --format json`);
//! - the speed-versus-fidelity table (`bumpmux bench --scene`).
//!
//! Everything but the fidelity table's timings is a function of the configs and scenes,
//! so the page changes only when they do.

use crate::area::AreaReport;
use crate::error::{bail, Context, Result};
use crate::fit::FitResult;
use crate::sweep::{ParetoChart, Point};
use hwmodel::Unit;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub struct TradeoffInputs<'a> {
    pub sweep: &'a Path,
    /// `<scene>.json` from `fit --json`, one per shipped scene, plus `<scene>-classic.json`.
    pub fits: &'a Path,
    /// `bumpmux area --format json` of the fitted proposed and classic configs; without
    /// them the comparison uses the fits' analytic GE.
    pub area_proposed: Option<&'a Path>,
    pub area_classic: Option<&'a Path>,
    pub fidelity: &'a Path,
    pub out: &'a Path,
    pub charts: &'a dyn crate::Charts,
}

fn read(p: &Path) -> Result<String> {
    std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))
}

fn fit_result(p: &Path) -> Result<FitResult> {
    serde_json::from_str(&read(p)?)
        .with_context(|| format!("{} is not `bumpmux fit --json` output", p.display()))
}

/// One unit's Yosys figures (GE, depth, delay) from an `area --format json` file, or the
/// fit's analytic GE without depth when there is none.
fn synthesized(p: Option<&Path>, unit: Unit, fit: &FitResult) -> Result<(f64, u64, f64)> {
    let Some(p) = p else {
        return Ok((fit.ge, 0, f64::NAN));
    };
    let r = AreaReport::read(p)?;
    let u = r
        .units
        .iter()
        .find(|u| u.unit == unit)
        .with_context(|| format!("{} has no {unit} unit", p.display()))?;
    Ok((u.area_ge, u.depth, u.delay_ps))
}

/// The cheapest point of `unit` whose error on the sweep's scene is within `lsb`.
fn cheapest<'a>(pts: &'a [Point], unit: &str, lsb: u64) -> Option<(&'a Point, f64, u64)> {
    pts.iter()
        .flat_map(|p| p.units.iter().map(move |u| (p, u)))
        .filter(|(_, u)| u.unit == unit && u.scenes.first().is_some_and(|s| s.max_lsb <= lsb))
        .map(|(p, u)| (p, u.ge, u.depth))
        .min_by(|a, b| a.1.partial_cmp(&b.1).expect("finite GE"))
}

fn setting(p: &Point) -> String {
    p.settings
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect::<Vec<_>>()
        .join(" ")
}

pub fn write(i: &TradeoffInputs) -> Result<()> {
    let pts: Vec<Point> = serde_json::from_str(&read(i.sweep)?)
        .with_context(|| format!("parsing {}", i.sweep.display()))?;
    let scene = pts
        .iter()
        .flat_map(|p| &p.units)
        .find_map(|u| u.scenes.first().map(|s| s.scene.clone()))
        .context("the sweep measured no scene")?;
    let mut fits: Vec<(String, FitResult)> = Vec::new();
    let mut entries: Vec<PathBuf> = std::fs::read_dir(i.fits)
        .with_context(|| format!("reading {}", i.fits.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    entries.sort();
    for p in entries {
        let stem = p
            .file_stem()
            .unwrap_or_default()
            .to_string_lossy()
            .to_string();
        fits.push((stem, fit_result(&p)?));
    }
    if fits.is_empty() {
        bail!("no fit results in {}", i.fits.display());
    }
    let dir = i.out.parent().unwrap_or(Path::new("."));
    let stem = i
        .out
        .file_stem()
        .unwrap_or_default()
        .to_string_lossy()
        .to_string();
    let w = |name: &str, bytes: &[u8]| {
        let p = dir.join(name);
        hwmodel::outfile::write_atomic(&p, bytes)
            .with_context(|| format!("writing {}", p.display()))
    };

    let mut o = String::from(
        "# bumpmux accuracy-versus-cost report\n\n\
         Regenerate with `scripts/gen-reports.sh tradeoff` (about 25 minutes on 2 cores). It\n\
         runs a Yosys sweep, `bumpmux fit` on every shipped scene, the classic unit fitted to\n\
         the same bound, their synthesis, and the speed-versus-fidelity benchmark; then\n\
         `bumpmux tradeoff-report` assembles this page. Areas are gate equivalents (NAND2 = 1)\n\
         in `lib/bumpmux_ge.lib`; errors are against the f64 reference in 8-bit output LSBs.\n\n",
    );

    // 1. Equal error, fitted.
    let classic_fit = fits.iter().find(|(n, _)| n.ends_with("-classic"));
    writeln!(o, "## Proposed against classic at equal error\n")?;
    if let Some((cname, c)) = classic_fit {
        let base = cname.trim_end_matches("-classic");
        let p = fits
            .iter()
            .find(|(n, _)| n == base)
            .with_context(|| format!("no proposed fit for {base}"))?;
        let (pge, pdepth, pdelay) = synthesized(i.area_proposed, Unit::Proposed, &p.1)?;
        let (cge, cdepth, cdelay) = synthesized(i.area_classic, Unit::Classic, c)?;
        let source = if i.area_proposed.is_some() && i.area_classic.is_some() {
            "Yosys"
        } else {
            "analytic (no synthesis given)"
        };
        writeln!(
            o,
            "Both units fitted by `bumpmux fit --max-lsb 1` to the `{base}` scene, so both are the\n\
             smallest config the search finds within 1 LSB of the f64 reference on every frame.\n"
        )?;
        writeln!(
            o,
            "| unit | fitted config | config hash | max LSB | PSNR dB | {source} GE | depth (cells) | delay ps | analytic GE |\n\
             |---|---|---|---:|---:|---:|---:|---:|---:|"
        )?;
        for (v, ge, depth, delay) in [(&p.1, pge, pdepth, pdelay), (c, cge, cdepth, cdelay)] {
            writeln!(
                o,
                "| {} | `{}` | `{}` | {} | {:.2} | {:.0} | {} | {:.0} | {:.0} |",
                v.unit, v.config, v.config_hash, v.max_lsb, v.psnr, ge, depth, delay, v.ge,
            )?;
        }
        writeln!(
            o,
            "\n**At equal error the classic unit is {:.2}x the proposed unit's area** ({:.0} GE \
             against {:.0} GE, {:+.0} GE; {source}), with {} against {} cells on the deepest \
             block.\n",
            cge / pge,
            cge,
            pge,
            cge - pge,
            cdepth,
            pdepth
        )?;
    } else {
        writeln!(o, "(no classic fit was given)\n")?;
    }

    // 2. The sweep at matched error.
    writeln!(o, "## The width series at matched error\n")?;
    writeln!(
        o,
        "`bumpmux sweep --vary vector.width=...` scales the interpolated and normalized vector \
         formats and the classic cross and perturbed formats together (W = 14 is \
         `configs/texel8.toml`). Area and depth are Yosys's. For each bound on the scene \
         `{scene}`'s max error, the cheapest point of each unit that meets it:\n"
    )?;
    writeln!(
        o,
        "| max LSB on {scene} | proposed | GE | depth | classic | GE | depth | classic / proposed |\n\
         |---:|---|---:|---:|---|---:|---:|---:|"
    )?;
    let mut levels: Vec<u64> = pts
        .iter()
        .flat_map(|p| &p.units)
        .filter_map(|u| u.scenes.first().map(|s| s.max_lsb))
        .collect();
    levels.sort();
    levels.dedup();
    for l in levels {
        let (Some(p), Some(c)) = (cheapest(&pts, "proposed", l), cheapest(&pts, "classic", l))
        else {
            continue;
        };
        writeln!(
            o,
            "| {l} | {} | {:.0} | {} | {} | {:.0} | {} | {:.2} |",
            setting(p.0),
            p.1,
            p.2,
            setting(c.0),
            c.1,
            c.2,
            c.1 / p.1
        )?;
    }
    writeln!(o)?;
    for (name, by_depth) in [("pareto-ge", false), ("pareto-delay", true)] {
        let chart = ParetoChart::new(&pts, by_depth)?.titled(if by_depth {
            "width series: vector mean error vs clock period"
        } else {
            "width series: vector mean error vs area"
        });
        let file = format!("{stem}-{name}");
        if let Some((svg, png)) = i.charts.pareto(&chart)? {
            w(&format!("{file}.svg"), svg.as_bytes())?;
            w(&format!("{file}.png"), &png)?;
        }
        writeln!(o, "![{name}]({file}.svg)\n")?;
    }
    writeln!(
        o,
        "Each point, with its error over {} random vectors plus the extremes and on the scene:\n",
        pts.iter()
            .flat_map(|p| &p.units)
            .map(|u| u.vectors)
            .max()
            .unwrap_or(0)
    )?;
    writeln!(
        o,
        "| settings | unit | Yosys GE | depth | latency | vector max LSB | vector mean LSB | exact % | {scene} PSNR dB | {scene} max LSB | max angle ° |\n\
         |---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    )?;
    for p in &pts {
        if let Some(why) = &p.invalid {
            writeln!(o, "| {} | refused: {why} |||||||||| ", setting(p))?;
            continue;
        }
        for u in &p.units {
            let s = u.scenes.first();
            writeln!(
                o,
                "| {} | {} | {:.0} | {} | {} | {} | {:.4} | {:.2} | {} | {} | {} |",
                setting(p),
                u.unit,
                u.ge,
                u.depth,
                u.latency,
                u.max_lsb,
                u.mean_lsb,
                u.exact_pct,
                s.map_or("-".into(), |s| format!("{:.2}", s.psnr_db)),
                s.map_or("-".into(), |s| s.max_lsb.to_string()),
                s.map_or("-".into(), |s| format!("{:.3}", s.max_angle_deg)),
            )?;
        }
    }

    // 3. Fit per shipped scene.
    writeln!(o, "\n## `bumpmux fit` on every shipped scene\n")?;
    writeln!(
        o,
        "`bumpmux fit --scene configs/scenes/S.toml --max-lsb 1` from `configs/wide.toml`. GE is \
         the analytic model's, against the same unit of `configs/default.toml`. Each fitted \
         config was re-rendered, and its RTL run in Verilator on the scene's fragments.\n"
    )?;
    writeln!(
        o,
        "| scene | unit | fitted GE | max LSB | PSNR dB | default GE | default max LSB | default PSNR dB | saved GE | saved % | trials | RTL vectors | integer bits pruned | smallest \\|v\\|² |\n\
         |---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    )?;
    for (name, v) in fits.iter().filter(|(n, _)| !n.ends_with("-classic")) {
        let (ge, d) = (v.ge, v.default_ge);
        let pruned = v
            .narrowed
            .iter()
            .filter(|(k, _)| k.ends_with("#int"))
            .count();
        let sumsq = v
            .labelled
            .iter()
            .find(|x| x.label == "sumsq")
            .map_or("-".into(), |x| format!("{:.4}", x.lo));
        writeln!(
            o,
            "| [{name}]({stem}/fit-{name}.toml) | {} | {ge:.0} | {} | {:.2} | {d:.0} | {} | {} | {:.0} | {:.1} | {} | {} | {pruned} | {sumsq} |",
            v.unit,
            v.max_lsb,
            v.psnr,
            v.default_max_lsb.map_or("-".into(), |x| x.to_string()),
            v.default_psnr.map_or("-".into(), |x| format!("{x:.2}")),
            d - ge,
            100.0 * (d - ge) / d,
            v.trials,
            v.rtl_vectors,
        )?;
    }
    writeln!(
        o,
        "\nA negative saving means `configs/default.toml` misses the bound on that scene (its \
         max LSB column), so the fit had to be wider than the default to meet it.\n\n\
         \"Integer bits pruned\" counts formats that lost an integer bit because the scene's \
         measured range never used it. \"Smallest |v|²\" is the least squared length a \
         normalizer saw, the bound on how far its range reduction must reach. Each fitted \
         config's comments say why each width stopped where it did; `fit` prints the full \
         range table.\n"
    )?;

    // 4. Speed and fidelity.
    writeln!(o, "## Which reading to run: speed against fidelity\n")?;
    o += &read(i.fidelity)?;
    writeln!(
        o,
        "\nThe fragments-per-second column is timed on the machine that ran the report and \
         varies between runs; the ratios to the f32 shader, measured in the same run, are the \
         figures to compare.\n"
    )?;
    w(
        &i.out.file_name().unwrap_or_default().to_string_lossy(),
        o.as_bytes(),
    )?;
    Ok(())
}
