//! `bumpmux area`: cells, GE, transistors and depth per unit and per block, from Yosys,
//! beside the analytic model; the headline proposed − phong against classic − phong;
//! optionally gate-level re-verification, and the committed report with its charts.

pub use crate::edit::width_variant;
use anyhow::{bail, Context, Result};
use eda::area::{self, UnitArea};
use eda::flow::UnitRtl;
use eda::gates::{self, GateCheck};
use eda::sim::Simulator;
use hwmodel::{config, Resolved, Unit};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(serde::Serialize, serde::Deserialize, Clone, Debug)]
pub struct Headline {
    /// proposed − phong with the texture filter shared with colour texturing (the paper's
    /// assumption), and counted in full.
    pub proposed_minus_phong_shared: f64,
    pub proposed_minus_phong_full: f64,
    pub classic_minus_phong_shared: f64,
    pub classic_minus_phong_full: f64,
    pub normal_mux_ge: f64,
}

impl Headline {
    pub fn ratio_shared(&self) -> Option<f64> {
        (self.proposed_minus_phong_shared.abs() > 0.0)
            .then(|| self.classic_minus_phong_shared / self.proposed_minus_phong_shared)
    }
    pub fn ratio_full(&self) -> Option<f64> {
        (self.proposed_minus_phong_full.abs() > 0.0)
            .then(|| self.classic_minus_phong_full / self.proposed_minus_phong_full)
    }
}

fn headline(units: &[UnitArea]) -> Option<Headline> {
    let get = |u: Unit| units.iter().find(|a| a.unit == u);
    let (ph, pr, cl) = (get(Unit::Phong)?, get(Unit::Proposed)?, get(Unit::Classic)?);
    let tf = |a: &UnitArea| a.kind_ge("texture_filter");
    Some(Headline {
        proposed_minus_phong_full: pr.area_ge - ph.area_ge,
        proposed_minus_phong_shared: pr.area_ge - tf(pr) - ph.area_ge,
        classic_minus_phong_full: cl.area_ge - ph.area_ge,
        classic_minus_phong_shared: cl.area_ge - tf(cl) - ph.area_ge,
        normal_mux_ge: pr.kind_ge("normal_mux"),
    })
}

/// One config's synthesis: the built units and their areas.
pub struct AreaRun {
    pub cfg: Resolved,
    pub built: Vec<UnitRtl>,
    pub areas: Vec<UnitArea>,
    pub head: Option<Headline>,
    /// The headline in the paper's architecture (`texel = "filtered"`), for a `raw`
    /// config: phong's row beside proposed and classic synthesized again in that form.
    pub filtered_head: Option<Headline>,
    pub yosys: String,
    /// The cell library it was mapped to.
    pub liberty: eda::liberty::Liberty,
    /// The delay model's fit registers were first placed by.
    pub calibration: rtlgen::delay::Calibration,
    /// Timing closure, per unit in `built` order.
    pub closure: Vec<Closure>,
    pub seconds: f64,
}

impl AreaRun {
    /// What the energy runs read of it.
    pub fn mapped(&self) -> crate::energy::Mapped<'_> {
        crate::energy::Mapped {
            cfg: &self.cfg,
            built: &self.built,
            areas: &self.areas,
            liberty: &self.liberty,
        }
    }
}

/// How a unit's clock target was closed: each placement's guard band and OpenSTA's stage
/// delay for it, the last one the placement kept.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct Closure {
    pub unit: Option<Unit>,
    /// (guard band, OpenSTA stage delay ps, WNS ps) per placement tried.
    pub tries: Vec<(f64, f64, f64)>,
}

impl Closure {
    /// Placements after the first.
    pub fn iterations(&self) -> usize {
        self.tries.len().saturating_sub(1)
    }
}

/// Placements timing closure tries before it gives up on a target.
pub const MAX_PLACEMENTS: usize = 5;

/// Halvings of the band's step timing closure tries when a placement fails.
const BISECTIONS: usize = 6;

/// Synthesize and sign off every unit, closing each clock target: while OpenSTA finds a
/// unit's target missed (WNS < 0), its registers are placed again for a budget shrunk by
/// the measured overshoot (a wider guard band; doubled again each time a placement leaves
/// the stage delay where it was) and it is synthesized again, until the
/// target is met, no wider band places (an op that one stage cannot hold: the step is
/// halved towards the last band first), or
/// [`MAX_PLACEMENTS`] placements are spent. The last placement is kept either way, and a
/// miss is reported by the caller.
pub fn synthesize(
    setup: &crate::Setup,
    cfg: &Resolved,
    units: &[Unit],
    work: &Path,
) -> Result<AreaRun> {
    let t = std::time::Instant::now();
    let cal = setup.calibration_for(cfg)?;
    let lib = setup.liberty.clone();
    let mut built = units
        .iter()
        .map(|&u| eda::flow::build_with(cfg, u, &cal))
        .collect::<Result<Vec<_>, _>>()?;
    let refs: Vec<&UnitRtl> = built.iter().collect();
    let mut areas = area::units_area(&refs, &lib, work)?;
    let mut closure: Vec<Closure> = units
        .iter()
        .map(|&u| Closure {
            unit: Some(u),
            tries: Vec::new(),
        })
        .collect();
    let mut guard = vec![cal.guard; units.len()];
    // Placements in a row whose stage delay did not move: the path at fault is one the
    // delay model underestimates by more than the overshoot, so each such stall doubles
    // the extra shrink (1%, 2%, 4%, ...).
    let mut stalls = vec![0i32; units.len()];
    for k in 0..units.len() {
        let so = &areas[k].sign_off;
        closure[k].tries.push((guard[k], so.stage_ps, so.wns_ps));
    }
    if let Some(clock) = cfg.pipeline_clock_ps.map(f64::from) {
        for round in 1..MAX_PLACEMENTS {
            let missed: Vec<usize> = (0..units.len())
                .filter(|&k| !areas[k].sign_off.met())
                .collect();
            if missed.is_empty() {
                break;
            }
            let mut retry = Vec::new();
            for &k in &missed {
                // Shrink the budget by the overshoot, and a little more, so that the next
                // placement aims under the clock by what this one missed it by.
                let over = areas[k].sign_off.stage_ps / clock;
                let extra = 0.01 * 2f64.powi(stalls[k]);
                let mut want = 1.0 - (1.0 - guard[k]) / (over * (1.0 + extra));
                // A miss on the last stage: the model's own figure for it is known, so the
                // budget becomes the clock over the model's error there, the most logic the
                // model may put in that stage and still meet (the overshoot alone leaves a
                // path the model underestimates where it was, placement after placement,
                // since a smaller budget moves logic into the last stage).
                let so = &areas[k].sign_off;
                if let Some(p) = so.worst().filter(|(g, _)| *g == "register to output") {
                    let model =
                        rtlgen::pipeline::output_arrival_ps(&built[k].net, &built[k].rtl.schedule);
                    if model > 0.0 && p.1.arrival_ps > model {
                        let err = p.1.arrival_ps / model;
                        want = want.max(1.0 - 1.0 / (err * (1.0 + extra)));
                    }
                }
                // An op no stage of that budget holds: bisect towards the last band for the
                // tightest budget that still places, and keep the last placement if none does.
                let (lo, mut g) = (guard[k], want);
                for _ in 0..BISECTIONS {
                    match eda::flow::build_with(cfg, units[k], &cal.with_guard(g)) {
                        Ok(u) => {
                            guard[k] = g;
                            built[k] = u;
                            retry.push(k);
                            break;
                        }
                        Err(_) => {
                            let mid = (lo + g) / 2.0;
                            if mid - lo < 0.002 {
                                break;
                            }
                            g = mid;
                        }
                    }
                }
            }
            if retry.is_empty() {
                break;
            }
            let refs: Vec<&UnitRtl> = retry.iter().map(|&k| &built[k]).collect();
            let again = area::units_area(&refs, &lib, &work.join(format!("closure{round}")))?;
            for (&k, a) in retry.iter().zip(again) {
                if a.sign_off.stage_ps == areas[k].sign_off.stage_ps {
                    stalls[k] += 1;
                }
                closure[k]
                    .tries
                    .push((guard[k], a.sign_off.stage_ps, a.sign_off.wns_ps));
                areas[k] = a;
            }
        }
    }
    let yosys = eda::tools::find(eda::tools::Tool::Yosys)?.version;
    Ok(AreaRun {
        cfg: cfg.clone(),
        head: headline(&areas),
        filtered_head: None,
        built,
        areas,
        yosys,
        liberty: lib,
        calibration: cal,
        closure,
        seconds: t.elapsed().as_secs_f64(),
    })
}

fn ratio(r: Option<f64>) -> String {
    r.map(|r| format!("{r:.1}x"))
        .unwrap_or_else(|| "n/a".into())
}

/// The per-unit tables and the headline. The synthesis time is not quoted (it goes to
/// stderr): the same config gives a byte-identical report, printed or written.
fn markdown(run: &AreaRun) -> String {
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
fn timing_markdown(a: &UnitArea, cal: &rtlgen::delay::Calibration) -> String {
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
fn excluded_summary(lib: &eda::liberty::Liberty) -> String {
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

fn csv(run: &AreaRun) -> String {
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

fn json(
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

/// Vectors through every unit's gate-level netlist, in each simulator (seed 1).
pub fn gate_level(run: &AreaRun, sims: &[(Simulator, u64)], work: &Path) -> Result<Vec<GateCheck>> {
    Ok(gates::verify_gate_level(
        &run.liberty,
        &run.cfg,
        &run.built,
        &run.areas,
        sims,
        1,
        work,
    )?)
}

fn gate_markdown(checks: &[GateCheck]) -> String {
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

/// How far the stitched per-block timing may lie from flattened synthesis.
pub const FLAT_AGREEMENT: f64 = 0.10;

/// One unit's stitched critical path against the flattened unit's ABC `stime`.
#[derive(serde::Serialize, Clone, Debug)]
pub struct FlatCheck {
    pub unit: Unit,
    pub stitched_ps: f64,
    pub stitched_cells: u64,
    pub flat_ps: f64,
    pub flat_ge: f64,
}

impl FlatCheck {
    pub fn ratio(&self) -> f64 {
        self.stitched_ps / self.flat_ps.max(1e-9)
    }
    pub fn agrees(&self) -> bool {
        (self.ratio() - 1.0).abs() <= FLAT_AGREEMENT
    }
}

/// Synthesize every unit of a run whole and flattened, two at a time.
pub fn flat_checks(run: &AreaRun, work: &Path) -> Result<Vec<FlatCheck>> {
    let lib = &run.liberty;
    let results: Vec<Result<FlatCheck>> = std::thread::scope(|s| {
        let handles: Vec<_> = run
            .built
            .iter()
            .zip(&run.areas)
            .map(|(u, a)| {
                let lib = &lib;
                s.spawn(move || -> Result<FlatCheck> {
                    let c = area::flat_synthesis(u, lib, &work.join(format!("flat_{}", a.unit)))?;
                    Ok(FlatCheck {
                        unit: a.unit,
                        stitched_ps: a.timing.critical.delay_ps,
                        stitched_cells: a.timing.critical.cells,
                        flat_ps: c.delay_ps,
                        flat_ge: c.area_ge,
                    })
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("flat synthesis thread"))
            .collect()
    });
    results.into_iter().collect()
}

fn flat_markdown(checks: &[FlatCheck]) -> String {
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

/// The headline of `run`'s raw-form config in the paper's architecture: proposed and
/// classic synthesized again with `texel = "filtered"` (phong has no texel path, so its
/// row serves both forms). `None` for a filtered config or one without all three units.
pub fn filtered_headline(
    setup: &crate::Setup,
    run: &AreaRun,
    work: &Path,
) -> Result<Option<Headline>> {
    let cfg = &run.cfg;
    let all = [Unit::Phong, Unit::Proposed, Unit::Classic];
    if !cfg.texture.form.is_raw() || !all.iter().all(|&u| run.areas.iter().any(|a| a.unit == u)) {
        return Ok(None);
    }
    let mut f = cfg.clone();
    f.texture.form = config::TexelForm::Filtered;
    let again = synthesize(
        setup,
        &f,
        &[Unit::Proposed, Unit::Classic],
        &work.join("filtered"),
    )?;
    let mut areas: Vec<UnitArea> = run
        .areas
        .iter()
        .filter(|a| a.unit == Unit::Phong)
        .cloned()
        .collect();
    areas.extend(again.areas);
    Ok(headline(&areas))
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
            c.first_mismatch.clone().unwrap_or_default(),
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
        bail!(b);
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
