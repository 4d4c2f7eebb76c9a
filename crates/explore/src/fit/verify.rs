//! The fitted config's RTL on the scenes' fragments, in Verilator.

use super::*;

/// Run up to `o.rtl_vectors` of the scenes' fragments through the fitted config's RTL
/// in Verilator; the number that agreed with the model (all of them, or an error).
pub(super) fn rtl_on_fragments(
    o: &FitOpts,
    cfg: &Resolved,
    unit: Unit,
    staged: &[scene::render::Staged],
) -> Result<u64> {
    let mut rtl_vectors = 0;
    if o.rtl_vectors > 0 {
        let mut frags = Vec::new();
        for s in staged {
            let prep = s.prepare(cfg)?;
            frags.extend(prep.vectors(unit));
        }
        frags.truncate(o.rtl_vectors as usize);
        let u = eda::flow::build_with(cfg, unit, &o.setup.calibration_for(cfg)?)?;
        let vec_dir = o.work.join("vectors");
        let (layout, _) = hwmodel::vectors::write_vectors(
            cfg,
            unit,
            hwmodel::vectors::Stream::Given(&frags),
            &vec_dir,
            &|_| {},
        )?;
        use eda::readings::{check_readings, Reading, VectorSet};
        let set = VectorSet {
            dir: &vec_dir,
            layout: &layout,
        };
        let verilator = Reading::Rtl(eda::sim::Simulator::Verilator);
        let c = check_readings(&u.subject(cfg, o.work), set, &[verilator], 1)?.remove(0);
        let r = c.sim.as_ref().expect("a simulator reading keeps its run");
        if !c.passed() {
            bail!(
                "the fitted RTL disagrees with the model in Verilator: {} of {} failed; first: {}\nreproduce: {}",
                r.failed,
                layout.vectors,
                c.first.as_ref().map_or_else(|| "none".into(), |m| m.to_string()),
                r.command
            );
        }
        rtl_vectors = c.agreed;
    }

    Ok(rtl_vectors)
}
