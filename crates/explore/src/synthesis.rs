//! Synthesis runs for the area report and the clock series: every unit synthesized and
//! signed off by OpenSTA, each clock target closed by placing the registers again; the
//! headline in both texel forms; gate-level re-verification and the flattened timing check.

pub use crate::edit::width_variant;
use crate::error::Result;
use eda::area::{self, UnitArea};
use eda::flow::UnitRtl;
use eda::gates::{self, GateCheck};
use eda::sim::Simulator;
use hwmodel::{config, Resolved, Unit};
use std::path::Path;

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

/// Placements timing closure tries before it gives up on a target, unless the setup says
/// otherwise ([`crate::Setup::placements`]).
pub const MAX_PLACEMENTS: usize = 5;

/// Halvings of the band's step timing closure tries when a placement fails.
const BISECTIONS: usize = 6;

/// Synthesize and sign off every unit, closing each clock target: while OpenSTA finds a
/// unit's target missed (WNS < 0), its registers are placed again for a budget shrunk by
/// the measured overshoot (a wider guard band; doubled again each time a placement leaves
/// the stage delay where it was) and it is synthesized again, until the
/// target is met, no wider band places (an op that one stage cannot hold: the step is
/// halved towards the last band first), or
/// the setup's placements (default [`MAX_PLACEMENTS`]) are spent. The last placement is kept either way, and a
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
        for round in 1..setup.placements {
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

/// The units of `units` with a texel path (proposed, classic) synthesized again in the
/// paper's architecture, `texel = "filtered"`: the same widths, the filter in the texture
/// unit. `None` for a config already filtered, or when no unit asked for has a texel path
/// (phong has none, so its synthesis serves both forms).
pub fn synthesize_filtered(
    setup: &crate::Setup,
    cfg: &Resolved,
    units: &[Unit],
    work: &Path,
) -> Result<Option<AreaRun>> {
    let texel_units: Vec<Unit> = units
        .iter()
        .copied()
        .filter(|&u| u != Unit::Phong)
        .collect();
    if !cfg.texture.form.is_raw() || texel_units.is_empty() {
        return Ok(None);
    }
    let mut f = cfg.clone();
    f.texture.form = config::TexelForm::Filtered;
    synthesize(setup, &f, &texel_units, work).map(Some)
}

/// The headline of `run`'s raw-form config in the paper's architecture: phong's row
/// beside proposed and classic from [`synthesize_filtered`]. `None` for a filtered config
/// or one without all three units.
pub fn filtered_headline(
    setup: &crate::Setup,
    run: &AreaRun,
    work: &Path,
) -> Result<Option<Headline>> {
    let all = [Unit::Phong, Unit::Proposed, Unit::Classic];
    if !all.iter().all(|&u| run.areas.iter().any(|a| a.unit == u)) {
        return Ok(None);
    }
    let Some(again) = synthesize_filtered(setup, &run.cfg, &all, &work.join("filtered"))? else {
        return Ok(None);
    };
    let mut areas: Vec<UnitArea> = run
        .areas
        .iter()
        .filter(|a| a.unit == Unit::Phong)
        .cloned()
        .collect();
    areas.extend(again.areas);
    Ok(headline(&areas))
}
