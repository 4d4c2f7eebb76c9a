//! The area report's text: `bumpmux area`'s markdown, CSV and JSON, and the gate-level
//! and flattened-timing sections. The runs they read are made in [`crate::synthesis`].

use crate::error::{Context, Result};
use crate::synthesis::{AreaRun, Closure, FlatCheck, Headline};
use eda::area::{self, UnitArea};
use eda::gates::GateCheck;
use hwmodel::Unit;
use std::fmt::Write as _;
use std::path::Path;

pub(crate) fn ratio(r: Option<f64>) -> String {
    r.map(|r| format!("{r:.1}x"))
        .unwrap_or_else(|| "n/a".into())
}

/// The per-unit tables and the headline. The synthesis time is not quoted (it goes to
/// stderr): the same config gives a byte-identical report, printed or written.
pub(crate) fn markdown(run: &AreaRun) -> String {
    let (cfg, areas) = (&run.cfg, &run.areas);
    let mut o = String::new();
    let _ = writeln!(o, "# Area of config `{}` (hash {})\n", cfg.name, cfg.hash());
    let _ = writeln!(
        o,
        "Synthesized per block with {} to `{}` ({}). **From Yosys:** cells, GE, depth (`ltp -noff`, cells on the longest path)\n\
         and delay (ABC `stime`, from the library's scalar delays); transistors from `stat -tech cmos` on\n\
         generic gates (flip-flops not counted). **From the analytic model** (`rtlgen::analytic`, formulas in\n\
         its comments): the `model GE` column, and the pipeline registers at {:.2} GE a bit.\n",
        run.yosys,
        run.liberty.label(),
        if run.liberty.built_in {
            "NanGate-45 relative areas in NAND2 gate\n\
             equivalents, GE".to_string()
        } else {
            format!(
                "areas in µm² and in gate equivalents of its {} µm² NAND2; {} of its {} cells kept out of mapping{}",
                run.liberty.nand2_area,
                run.liberty.excluded.len(),
                run.liberty.cells.len(),
                excluded_summary(&run.liberty)
            )
        },
        area::DFF_GE
    );
    let fitted = run.liberty.built_in
        || run.calibration.library_hash == eda::calibrate::mapping_hash(&run.liberty);
    let _ = writeln!(
        o,
        "{}\n",
        if fitted {
            "**From the delay model** (`rtlgen::delay`, fitted to this library): the `model ps` column."
                .to_string()
        } else {
            format!(
                "**From the delay model** (`rtlgen::delay`): the `model ps` column, in the built-in \
                 library's ps, since no fit to this library is cached (`bumpmux --liberty {} calibrate` makes one).",
                run.liberty.label()
            )
        }
    );
    for a in areas {
        let _ = writeln!(
            o,
            "## {}\n\n| block | module | cells | GE | model GE | transistors | depth | delay ps | OpenSTA ps | model ps |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|",
            a.unit
        );
        for b in &a.blocks {
            let c = &b.cost;
            let _ = writeln!(
                o,
                "| {} | {} | {} | {:.1} | {:.0} | {} | {} | {:.0} | {} | {:.0} |",
                b.instance,
                c.module,
                c.cells,
                c.area_ge,
                b.analytic_ge,
                c.transistors,
                c.depth,
                c.delay_ps,
                b.sta_delay_ps
                    .map(|d| format!("{d:.0}"))
                    .unwrap_or_else(|| "–".into()),
                b.model_delay_ps
            );
        }
        if a.register_bits > 0 {
            let _ = writeln!(
                o,
                "| top-level registers ({} bits, at the DFF's area) | | {} | {:.1} | {:.0} | | | | | |",
                a.register_bits, a.register_bits, a.register_ge, a.register_ge
            );
        }
        let _ = writeln!(
            o,
            "| **total** | | **{}** | **{:.1}** | {:.0} | **{}** | {} (critical path) | {:.0} | | {:.0} |\n",
            a.cells,
            a.area_ge,
            a.analytic_ge,
            a.transistors,
            a.depth,
            a.delay_ps,
            a.model_unpipelined_ps
                .max(a.model_stage_ps - run.calibration.clk_to_q_ps)
        );
        if !run.liberty.built_in {
            let _ = writeln!(
                o,
                "Area in the library's unit: **{:.0} µm²** ({:.1} GE of {} µm²).\n",
                a.area_ge * run.liberty.nand2_area,
                a.area_ge,
                run.liberty.nand2_area
            );
        }
        o += &timing_markdown(a, &run.calibration);
        if let Some(c) = run.closure.iter().find(|c| c.unit == Some(a.unit)) {
            if c.iterations() > 0 {
                let tries: Vec<String> = c
                    .tries
                    .iter()
                    .map(|(g, st, w)| {
                        format!("guard {:.1}%: stage {st:.0} ps, WNS {w:.0} ps", g * 100.0)
                    })
                    .collect();
                let _ = writeln!(
                    o,
                    "Timing closure placed the registers {} times: {}.\n",
                    c.tries.len(),
                    tries.join("; ")
                );
            }
        }
    }
    if let Some(h) = &run.head {
        if cfg.texture.form == hwmodel::config::TexelForm::Filtered {
            // The paper's architecture itself: no filter in any unit, so one column.
            let _ = writeln!(
                o,
                "## Headline\n\nThe texture unit filters the normal map and the gradient map \
                 (`texel = \"filtered\"`, the paper's architecture): no unit holds a texture \
                 filter.\n\n| difference | GE |\n|---|---:|\n\
                 | proposed − phong | {:.1} GE |\n| classic − phong | {:.1} GE |\n\
                 | (classic − phong) / (proposed − phong) | {} |\n\n\
                 The normal mux alone: {:.1} GE (3 × {} MUX2).",
                h.proposed_minus_phong_full,
                h.classic_minus_phong_full,
                ratio(h.ratio_full()),
                h.normal_mux_ge,
                cfg.interp.out.fmt.width()
            );
            return o;
        }
        let _ = writeln!(o, "## Headline\n\n| difference | texture filter shared (paper) | texture filter in full |\n|---|---:|---:|");
        let _ = writeln!(
            o,
            "| proposed − phong | {:.1} GE | {:.1} GE |",
            h.proposed_minus_phong_shared, h.proposed_minus_phong_full
        );
        let _ = writeln!(
            o,
            "| classic − phong | {:.1} GE | {:.1} GE |",
            h.classic_minus_phong_shared, h.classic_minus_phong_full
        );
        let _ = writeln!(
            o,
            "| (classic − phong) / (proposed − phong) | {} | {} |\n",
            ratio(h.ratio_shared()),
            ratio(h.ratio_full())
        );
        let _ = writeln!(
            o,
            "The normal mux alone: {:.1} GE (3 × {} MUX2).",
            h.normal_mux_ge,
            cfg.interp.out.fmt.width()
        );
        if let Some(f) = &run.filtered_head {
            let _ = writeln!(
                o,
                "\nIn the paper's architecture (the same widths with `texel = \"filtered\"`: the \
                 texture unit filters, and the units take the filtered value), proposed − phong is \
                 {:.1} GE, classic − phong {:.1} GE, a ratio of {}. The normal mux block there is \
                 {:.1} GE.",
                f.proposed_minus_phong_full,
                f.classic_minus_phong_full,
                ratio(f.ratio_full()),
                f.normal_mux_ge
            );
        }
    }
    o
}

/// A unit's timing: OpenSTA's worst path of each kind and its verdict at the clock
/// target, the stitched estimate beside it, and the delay model's prediction.
pub(crate) fn timing_markdown(a: &UnitArea, cal: &rtlgen::delay::Calibration) -> String {
    let t = &a.timing;
    let so = &a.sign_off;
    let mut o = format!(
        "Sign-off timing by OpenSTA ({}) of the mapped unit (ps; clock-to-Q and setup from the\n\
         library, the library's nominal slew on the inputs, four NAND2 inputs of load on the\n\
         outputs), beside the stitched estimate (the mapped netlists' arcs at nominal slew and\n\
         load, logic only):\n\n\
         | path | from | to | arrival ps | slack ps | cells | estimate ps |\n|---|---|---|---:|---:|---:|---:|\n",
        so.version
    );
    for (what, p, e) in [
        ("input to register", &so.in_to_reg, t.in_to_reg),
        ("register to register", &so.reg_to_reg, t.reg_to_reg),
        ("register to output", &so.reg_to_out, t.reg_to_out),
        ("input to output", &so.in_to_out, t.in_to_out),
    ] {
        if let Some(p) = p {
            let slack = if so.constrained {
                format!("{:.0}", p.slack_ps)
            } else {
                "–".into()
            };
            let _ = writeln!(
                o,
                "| {what} | `{}` | `{}` | {:.0} | {slack} | {} | {:.0} |",
                p.startpoint, p.endpoint, p.arrival_ps, p.cells, e.delay_ps
            );
        }
    }
    let target = match a.clock_ps {
        Some(c) => {
            let verdict = if so.met() {
                "**met** (WNS ≥ 0)".to_string()
            } else {
                let worst = so
                    .worst()
                    .map(|(g, p)| format!(", worst {g} path `{}` → `{}`", p.startpoint, p.endpoint))
                    .unwrap_or_default();
                format!(
                    "**missed**: WNS {:.0} ps, TNS {:.0} ps{worst}",
                    so.wns_ps, so.tns_ps
                )
            };
            format!(" Against the target of {c} ps: {verdict}.")
        }
        None => String::new(),
    };
    let _ = writeln!(
        o,
        "\nLatency {} cycle(s), {} register bits ({} in the blocks). Stage delay {:.0} ps by \
         OpenSTA (estimate {:.0} ps with {:.0} ps clock-to-Q; the delay model predicted {:.0} ps).{target} \
         Throughput {:.1} M fragments/s at the stage delay.\n",
        a.latency,
        a.register_bits + a.block_register_bits,
        a.block_register_bits,
        so.stage_ps,
        t.stage_ps,
        cal.clk_to_q_ps,
        a.model_stage_ps,
        a.fragments_per_second() / 1e6
    );
    o
}

/// The excluded cells, grouped by reason: `reason (n: first, second, ...)`.
pub(crate) fn excluded_summary(lib: &eda::liberty::Liberty) -> String {
    let mut by: std::collections::BTreeMap<&str, Vec<&str>> = std::collections::BTreeMap::new();
    for e in &lib.excluded {
        by.entry(e.reason.as_str())
            .or_default()
            .push(e.cell.as_str());
    }
    if by.is_empty() {
        return String::new();
    }
    let parts: Vec<String> = by
        .iter()
        .map(|(r, cells)| {
            let more = if cells.len() > 3 { ", …" } else { "" };
            format!(
                "{r}: {} ({}{more})",
                cells.len(),
                cells[..cells.len().min(3)].join(", ")
            )
        })
        .collect();
    format!(": {}", parts.join("; "))
}

pub(crate) fn csv(run: &AreaRun) -> String {
    let mut o = String::from(
        "unit,instance,kind,module,cells,area_ge,analytic_ge,transistors,flip_flops,depth,delay_ps\n",
    );
    for a in &run.areas {
        for b in &a.blocks {
            let c = &b.cost;
            let _ = writeln!(
                o,
                "{},{},{},{},{},{:.2},{:.2},{},{},{},{:.0}",
                a.unit,
                b.instance,
                b.kind,
                c.module,
                c.cells,
                c.area_ge,
                b.analytic_ge,
                c.transistors,
                c.flip_flops,
                c.depth,
                c.delay_ps
            );
        }
        let _ = writeln!(
            o,
            "{},registers,registers,,{},{:.2},{:.2},,{},,",
            a.unit, a.register_bits, a.register_ge, a.register_ge, a.register_bits
        );
    }
    o
}

/// `bumpmux area --format json`: what the tradeoff report reads back.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct AreaReport {
    pub config: String,
    pub config_hash: String,
    pub yosys: String,
    pub library: String,
    /// The unit of the library's areas (`GE` for the built-in one, `µm²` otherwise) and
    /// its smallest NAND2 in that unit: `area_ge × nand2_area` is the area in it.
    #[serde(default)]
    pub area_unit: String,
    #[serde(default)]
    pub nand2_area: f64,
    /// Cells kept out of mapping, and why.
    #[serde(default)]
    pub excluded: Vec<eda::liberty::Excluded>,
    pub units: Vec<UnitArea>,
    pub headline: Option<Headline>,
    #[serde(default)]
    pub filtered_headline: Option<Headline>,
    /// Timing closure per unit (placements tried).
    #[serde(default)]
    pub closure: Vec<Closure>,
    /// Energy per fragment per unit (`--power`), and what stream it was measured on.
    #[serde(default)]
    pub power: Vec<(Unit, eda::power::Power)>,
    #[serde(default)]
    pub power_stream: String,
    /// The normal mux's and the classic perturbation's share of their unit's energy.
    #[serde(default)]
    pub power_shares: Vec<(Unit, String, f64)>,
}

impl AreaReport {
    pub fn of(run: &AreaRun) -> AreaReport {
        AreaReport {
            config: run.cfg.name.clone(),
            config_hash: run.cfg.hash(),
            yosys: run.yosys.clone(),
            library: run.liberty.label(),
            area_unit: run.liberty.area_unit().to_string(),
            nand2_area: run.liberty.nand2_area,
            excluded: run.liberty.excluded.clone(),
            units: run.areas.clone(),
            headline: run.head.clone(),
            filtered_headline: run.filtered_head.clone(),
            closure: run.closure.clone(),
            power: Vec::new(),
            power_stream: String::new(),
            power_shares: Vec::new(),
        }
    }
    /// Read a file `area --format json` wrote.
    pub fn read(p: &Path) -> Result<AreaReport> {
        let text =
            std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
        serde_json::from_str(&text)
            .with_context(|| format!("{} is not `bumpmux area --format json` output", p.display()))
    }
}

pub(crate) fn json(
    run: &AreaRun,
    power: Option<&[(Unit, eda::power::Power)]>,
    stream: &str,
) -> Result<String> {
    let mut r = AreaReport::of(run);
    if let Some(p) = power {
        r.power = p.to_vec();
        r.power_stream = stream.to_string();
        for (u, pw) in p {
            for kind in ["normal_mux", "classic_perturb"] {
                if let Some(e) = crate::energy::kind_energy(&run.areas, *u, pw, kind) {
                    r.power_shares
                        .push((*u, kind.to_string(), e / pw.energy_fj()));
                }
            }
        }
    }
    Ok(serde_json::to_string_pretty(&r)? + "\n")
}

pub(crate) fn gate_markdown(checks: &[GateCheck]) -> String {
    let mut o = String::from(
        "## Gate-level re-verification\n\nEach block's mapped netlist (`write_verilog -noattr`) replaces its RTL; the top module with its\n\
         wiring stays RTL. The cells are simulated from `bumpmux_cells.v`, generated from the Liberty\n\
         `function` strings. The vectors are the model's: the extremes set plus random fragments.\n\n\
         | unit | simulator | vectors | mismatches |\n|---|---|---:|---:|\n",
    );
    for c in checks {
        let _ = writeln!(
            o,
            "| {} | {} | {} | {} |",
            c.unit,
            c.sim.name(),
            c.vectors,
            c.failed
        );
    }
    o
}

pub(crate) fn flat_markdown(checks: &[FlatCheck]) -> String {
    let mut o = String::from(
        "## Stitched timing against flattened synthesis\n\nEach unit synthesized whole, flattened, with the same ABC script; its `stime` critical path\n\
         beside the per-block netlists stitched through the hierarchy.\n\n\
         | unit | stitched ps | cells | flattened ps | ratio | flattened GE |\n|---|---:|---:|---:|---:|---:|\n",
    );
    for c in checks {
        let _ = writeln!(
            o,
            "| {} | {:.0} | {} | {:.0} | {:.3} | {:.0} |",
            c.unit,
            c.stitched_ps,
            c.stitched_cells,
            c.flat_ps,
            c.ratio(),
            c.flat_ge
        );
    }
    o
}
