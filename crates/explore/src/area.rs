//! `bumpmux area`: cells, GE, transistors and depth per unit and per block, from Yosys,
//! beside the analytic model; the headline proposed − phong against classic − phong;
//! optionally gate-level re-verification, and the committed report with its charts. The
//! runs are made in [`crate::synthesis`] and written by [`crate::area_report`].

pub use crate::area_report::AreaReport;
use crate::area_report::{csv, flat_markdown, gate_markdown, json, markdown, ratio};
use crate::error::{bail, Context, Result};
pub use crate::synthesis::*;
use eda::gates::GateCheck;
use eda::sim::Simulator;
use hwmodel::{config, Resolved, Unit};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub struct AreaOpts<'a> {
    pub format: &'a str,
    pub work: &'a Path,
    /// Vectors through the gate-level netlists: (Icarus, Verilator) random counts.
    pub gate_level: Option<(u64, u64)>,
    /// Write the report (markdown + charts) here instead of printing.
    pub report: Option<PathBuf>,
    pub series: Vec<i64>,
    /// The config file, for the width series.
    pub config_path: &'a Path,
    /// Cross-check the stitched timing against flattened synthesis.
    pub flat_check: bool,
    /// Energy per fragment from this many fragments through the gate-level netlists: a
    /// scene's (`power_scene`), else random vectors.
    pub power: Option<u64>,
    pub power_scene: Option<&'a Path>,
    pub setup: &'a crate::Setup,
    /// Draws the report's charts.
    pub charts: &'a dyn crate::Charts,
    /// Where the table goes when there is no `report` file (the CLI's stdout).
    pub print: &'a dyn Fn(&str),
}
pub fn run(cfg: &Resolved, units: &[Unit], o: &AreaOpts) -> Result<()> {
    let mut run = synthesize(o.setup, cfg, units, o.work)?;
    run.filtered_head = filtered_headline(o.setup, &run, o.work)?;
    eprintln!(
        "synthesized {} unit(s) in {:.1} s",
        units.len(),
        run.seconds
    );
    let checks = match o.gate_level {
        Some((icarus, verilator)) => {
            let sims: Vec<(Simulator, u64)> = [
                (Simulator::Icarus, icarus),
                (Simulator::Verilator, verilator),
            ]
            .into_iter()
            .filter(|s| s.1 > 0)
            .collect();
            Some(gate_level(&run, &sims, o.work)?)
        }
        None => None,
    };
    let flat = if o.flat_check {
        Some(flat_checks(&run, o.work)?)
    } else {
        None
    };
    let power_rows = match o.power {
        Some(n) => Some(crate::energy::power(
            &run.mapped(),
            n,
            o.power_scene,
            o.setup,
            o.work,
        )?),
        None => None,
    };
    let power_source = match o.power_scene {
        Some(s) => format!("Fragments of `{}`", s.display()),
        None => "Random vectors".into(),
    };
    let mut bad = checks.iter().flatten().find(|c| c.failed > 0).map(|c| {
        format!(
            "gate-level {} in {}: {} of {} vectors mismatched; first: {}\n  reproduce: {}",
            c.unit,
            c.sim.name(),
            c.failed,
            c.vectors,
            c.first_mismatch
                .as_ref()
                .map_or_else(|| "none".into(), |m| m.to_string()),
            c.command
        )
    });
    match &o.report {
        None => {
            let mut text = match o.format {
                "json" => json(&run, power_rows.as_deref(), &power_source)?,
                "csv" => csv(&run),
                _ => markdown(&run),
            };
            if let (Some(c), "md") = (&checks, o.format) {
                text += "\n";
                text += &gate_markdown(c);
            }
            if let (Some(f), "md") = (&flat, o.format) {
                text += "\n";
                text += &flat_markdown(f);
            }
            if let (Some(p), "md") = (&power_rows, o.format) {
                text += "\n";
                text += &crate::energy::power_markdown(&run.mapped(), p, &power_source);
            }
            (o.print)(&text);
        }
        Some(path) => write_report(&run, checks.as_deref(), path, o)?,
    }
    if let Some(f) = flat.iter().flatten().find(|f| !f.agrees()) {
        bad.get_or_insert(format!(
            "{}: the stitched critical path ({:.0} ps) and flattened synthesis ({:.0} ps) differ by more than {:.0}%",
            f.unit,
            f.stitched_ps,
            f.flat_ps,
            FLAT_AGREEMENT * 100.0
        ));
    }
    // A clock target that OpenSTA finds missed (WNS < 0): named with its worst path.
    if let Some((a, t)) = run
        .areas
        .iter()
        .find_map(|a| a.misses_clock().map(|t| (a, t)))
    {
        let so = &a.sign_off;
        let path = so
            .worst()
            .map(|(g, p)| {
                format!(
                    "; worst path ({g}): `{}` -> `{}`, arrival {:.0} ps, slack {:.0} ps",
                    p.startpoint, p.endpoint, p.arrival_ps, p.slack_ps
                )
            })
            .unwrap_or_default();
        bad.get_or_insert(format!(
            "{}: OpenSTA misses the pipeline.clock_ps target of {} ps: a stage needs {t:.0} ps (WNS {:.0} ps, TNS {:.0} ps){path}",
            a.unit,
            a.clock_ps.unwrap_or(0),
            so.wns_ps,
            so.tns_ps
        ));
    }
    if let Some(b) = bad {
        bail!("{b}");
    }
    Ok(())
}

fn write_report(
    run: &AreaRun,
    checks: Option<&[GateCheck]>,
    path: &Path,
    o: &AreaOpts,
) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "area".into());
    let blocks_svg = format!("{stem}-blocks.svg");
    let series_svg = format!("{stem}-width.svg");
    let write_svg = |name: &str, svg: Option<String>| -> Result<()> {
        if let Some(svg) = svg {
            let p = dir.join(name);
            hwmodel::outfile::write_atomic(&p, svg.as_bytes())
                .with_context(|| format!("writing {}", p.display()))?;
        }
        Ok(())
    };
    write_svg(&blocks_svg, o.charts.area_blocks(run)?)?;
    let base_text = config::read_source(o.config_path)?.text;
    let mut series = Vec::new();
    for &w in &o.series {
        let text = width_variant(&base_text, w)?;
        let name = format!("{}-w{w}", run.cfg.name);
        let cfg = config::parse(
            &text,
            &format!("{} (vector width {w})", o.config_path.display()),
            &name,
        )
        .with_context(|| format!("the width-{w} variant of {}", o.config_path.display()))?;
        let units: Vec<Unit> = run.areas.iter().map(|a| a.unit).collect();
        let r = synthesize(o.setup, &cfg, &units, &o.work.join(format!("w{w}")))?;
        eprintln!("width {w}: synthesized in {:.1} s", r.seconds);
        series.push((w, r));
    }
    if !series.is_empty() {
        write_svg(&series_svg, o.charts.area_series(&series)?)?;
    }
    let mut md = String::new();
    let _ = writeln!(
        md,
        "<!-- Generated by {} from config `{}` (hash {}). Regenerate with:\n     bumpmux area --config {} --report {} -->\n",
        rtlgen::naming::GENERATOR,
        run.cfg.name,
        run.cfg.hash(),
        o.config_path.display(),
        path.display()
    );
    md += &markdown(run);
    if let Some(h) = &run.head {
        let holds = h.proposed_minus_phong_shared <= h.normal_mux_ge * 1.0001
            && h.classic_minus_phong_shared > 10.0 * h.proposed_minus_phong_shared;
        let _ = writeln!(
            md,
            "\n**The paper's claim** (bump mapping costs one multiplexer on top of Phong): {}. With the texture\n\
             filter shared with colour texturing, proposed − phong is {:.1} GE, exactly the normal mux, against\n\
             {:.1} GE for classic − phong ({} the cost). Counting the normal-map filter in full, the proposed\n\
             unit still costs {} less than the classic one over Phong.",
            if holds { "holds at these widths" } else { "does not hold at these widths" },
            h.proposed_minus_phong_shared,
            h.classic_minus_phong_shared,
            ratio(h.ratio_shared()),
            ratio(h.ratio_full()),
        );
    }
    let _ = writeln!(md, "\n![GE per block]({blocks_svg})\n");
    if !series.is_empty() {
        let _ = writeln!(
            md,
            "## Width series\n\nVector width W sets the interpolated and normalized vector formats (sW.W-2), the filtered texel\n\
             (sW-2.W-4), the rsqrt (uW+2.W), the dot products (W+1 bits, W fraction) and the classic unit's cross\n\
             products and perturbed normal; everything else is as in `{}`. W = 14 is configs/texel8.toml's proportions.\n\n\
             | W | phong GE | proposed GE | classic GE | proposed − phong (shared) | classic − phong (shared) | ratio |\n\
             |---:|---:|---:|---:|---:|---:|---:|",
            o.config_path.display()
        );
        for (w, r) in &series {
            let g = |u: Unit| {
                r.areas
                    .iter()
                    .find(|a| a.unit == u)
                    .map(|a| format!("{:.0}", a.area_ge))
                    .unwrap_or_else(|| "-".into())
            };
            let (p, c, q) = r
                .head
                .as_ref()
                .map(|h| {
                    (
                        format!("{:.1}", h.proposed_minus_phong_shared),
                        format!("{:.0}", h.classic_minus_phong_shared),
                        ratio(h.ratio_shared()),
                    )
                })
                .unwrap_or_default();
            let _ = writeln!(
                md,
                "| {w} | {} | {} | {} | {p} | {c} | {q} |",
                g(Unit::Phong),
                g(Unit::Proposed),
                g(Unit::Classic)
            );
        }
        let _ = writeln!(md, "\n![Unit area against vector width]({series_svg})\n");
    }
    if let Some(c) = checks {
        md += &gate_markdown(c);
    }
    let _ = writeln!(
        md,
        "\n## Notes\n\n- Depth is per block: the unit's figure is its deepest block, not the path summed across\n  \
         the combinational blocks of an unpipelined unit.\n\
         - The analytic model ignores logic optimization; `tests/area.rs` holds it within a factor of {} of\n  \
         Yosys for every block at this config.",
        rtlgen::analytic::AGREEMENT_FACTOR
    );
    hwmodel::outfile::write_atomic(path, md.as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    eprintln!(
        "wrote {}, {blocks_svg} and {series_svg} in {}",
        path.display(),
        dir.display()
    );
    Ok(())
}
