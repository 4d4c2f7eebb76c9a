//! Energy per fragment for `bumpmux area --power`: a stream of fragments (a scene's scan
//! line, or random vectors) through each unit's gate-level netlist, priced by
//! `eda::power`, and the page's table.

use crate::error::Result;
use eda::gates;
use hwmodel::Unit;
use std::fmt::Write as _;
use std::path::Path;

/// What the energy runs read of a synthesized area run (`crate::area::AreaRun::mapped`):
/// the config, each unit's RTL and mapped blocks, and the library.
pub struct Mapped<'a> {
    pub cfg: &'a hwmodel::Resolved,
    pub built: &'a [eda::flow::UnitRtl],
    pub areas: &'a [eda::area::UnitArea],
    pub liberty: &'a eda::liberty::Liberty,
}

/// The energy per fragment of a unit's blocks of one kind (fJ), when it has any.
pub(crate) fn kind_energy(
    areas: &[eda::area::UnitArea],
    unit: Unit,
    p: &eda::power::Power,
    kind: &str,
) -> Option<f64> {
    let a = areas.iter().find(|a| a.unit == unit)?;
    let blocks: Vec<_> = a.blocks.iter().filter(|b| b.kind == kind).collect();
    (!blocks.is_empty()).then(|| {
        blocks
            .iter()
            .map(|b| p.by_block.get(&b.instance).copied().unwrap_or(0.0))
            .sum()
    })
}

/// The `count` fragments around the middle of a scene's raster: a scan line through its
/// centre, in order, so that consecutive fragments are neighbours as a rasterizer sends
/// them (a scene's first rows are often a border or a mortar line). Cycled when the
/// scene has fewer.
fn middle_of_raster<T: Clone>(frags: &[T], count: usize) -> Vec<T> {
    let n = frags.len();
    let start = (n / 2).saturating_sub(count / 2);
    (0..count).map(|k| frags[(start + k) % n].clone()).collect()
}

/// Energy per fragment of every unit of a run: `count` fragments (a scene's, else random
/// vectors) through its gate-level netlist at its clock target, or at OpenSTA's stage
/// delay when it has none.
pub fn power(
    run: &Mapped,
    count: u64,
    scene: Option<&Path>,
    setup: &crate::Setup,
    work: &Path,
) -> Result<Vec<(Unit, eda::power::Power)>> {
    let stimulus = |unit: Unit, count: u64| -> Result<Vec<Vec<i128>>> {
        match scene {
            Some(sc) => {
                let frags = crate::scene_vectors(sc, run.cfg, unit, setup.limits)?;
                crate::error::ensure!(
                    !frags.is_empty(),
                    "{}: the scene has no fragments",
                    sc.display()
                );
                Ok(middle_of_raster(&frags, count as usize))
            }
            None => Ok(Vec::new()),
        }
    };
    power_of(run, count, &stimulus, work)
}

/// [`power`] with the fragments of each unit given by `stimulus` (none: `count` random
/// vectors).
pub fn power_of(
    run: &Mapped,
    count: u64,
    stimulus: &dyn Fn(Unit, u64) -> Result<Vec<Vec<i128>>>,
    work: &Path,
) -> Result<Vec<(Unit, eda::power::Power)>> {
    let used = eda::cell_models::cells_used(
        run.areas
            .iter()
            .flat_map(|a| a.blocks.iter().map(|b| b.cost.netlist.text())),
        run.liberty,
    );
    let cells = eda::cell_models::cell_models(run.liberty, &used)?;
    let mut out = Vec::new();
    for (u, a) in run.built.iter().zip(run.areas) {
        let dir = work.join(format!("power_{}", a.unit));
        let vec_dir = dir.join("vectors");
        let count = count.max(64 + a.latency as u64);
        let frags = stimulus(a.unit, count)?;
        let (vectors, skip) = match frags.is_empty() {
            false => {
                let (layout, _) = hwmodel::vectors::write_vectors(
                    run.cfg,
                    a.unit,
                    hwmodel::vectors::Stream::Given(&frags),
                    &vec_dir,
                    &|_| {},
                )?;
                (layout.vectors, layout.extremes)
            }
            true => {
                let (layout, _) = hwmodel::vectors::write_vectors(
                    run.cfg,
                    a.unit,
                    hwmodel::vectors::Stream::Random { count, seed: 7 },
                    &vec_dir,
                    &|_| {},
                )?;
                (layout.vectors, layout.extremes)
            }
        };
        let rtl = gates::gate_level_rtl(&u.rtl, a, &cells)?;
        let clock = a.clock_ps.map(f64::from).unwrap_or(a.sign_off.stage_ps);
        let p = eda::power::measure(
            &rtl,
            &u.testbench,
            &gates::block_netlists(a)?,
            run.liberty,
            &vec_dir,
            vectors,
            skip,
            clock,
            &dir,
        )?;
        out.push((a.unit, p));
    }
    Ok(out)
}

/// The power table: per unit, energy per fragment by kind, power at the clock, and what
/// the normal mux and the classic perturbation take.
pub fn power_markdown(run: &Mapped, rows: &[(Unit, eda::power::Power)], source: &str) -> String {
    let mut o = format!(
        "## Energy per fragment\n\n{source} through each unit's gate-level netlist in Icarus, one a\n\
         clock; every net's edges counted from the VCD (zero-delay: no glitches). Switching is\n\
         ½·C·V² per edge over the pins each net drives, internal the cells' `internal_power`\n\
         tables at the net's load and its driver's output slew, leakage the cells' over one clock ({} V).\n\n\
         | unit | clock ps | fragments | internal fJ | switching fJ | leakage fJ | **energy pJ / fragment** | of it, clock | power µW | normal mux | classic perturb |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
        run.liberty.voltage
    );
    for (u, p) in rows {
        let kind_share = |kind: &str| match kind_energy(run.areas, *u, p, kind) {
            Some(e) => format!("{:.2}%", 100.0 * e / p.energy_fj()),
            None => "–".into(),
        };
        let _ = writeln!(
            o,
            "| {u} | {:.0} | {} | {:.0} | {:.0} | {:.1} | **{:.2}** | {:.0}% | {:.0} | {} | {} |",
            p.clock_ps,
            p.cycles,
            p.internal_fj,
            p.switching_fj,
            p.leakage_fj,
            p.energy_fj() / 1000.0,
            100.0 * p.clock_fj / p.energy_fj().max(1e-12),
            p.microwatts(p.energy_fj()),
            kind_share("normal_mux"),
            kind_share("classic_perturb"),
        );
    }
    o
}

#[cfg(test)]
mod tests {
    use super::middle_of_raster;

    #[test]
    fn the_power_stream_is_a_run_around_the_middle_of_the_raster() {
        let frags: Vec<u32> = (0..100).collect();
        assert_eq!(middle_of_raster(&frags, 4), vec![48, 49, 50, 51]);
        assert_eq!(middle_of_raster(&frags, 100), frags);
        // Fewer fragments than asked for: the whole scene, then again from its first.
        assert_eq!(middle_of_raster(&frags[..3], 5), vec![0, 1, 2, 0, 1]);
        assert_eq!(middle_of_raster(&frags[..1], 2), vec![0, 0]);
    }
}
