//! The delay model against OpenSTA on `lib/bumpmux_ge.lib`, through the calibration that
//! ships with the binary: a sample of the op cases of `docs/delay-model.md` and every
//! chain, each synthesized alone, must stay within the bands that page records. A
//! constant that drifts from what the library's timing gives fails here, and so does a
//! shipped calibration that no longer belongs to the built-in library.
//!
//! Under CI=true a missing Yosys or OpenSTA fails this test; elsewhere it is skipped.

use eda::tools::{self, Tool};
use rtlgen::delay::{self, Calibration};

fn tools_here() -> bool {
    for t in [Tool::Yosys, Tool::Sta] {
        if let Err(e) = tools::find(t) {
            if std::env::var("CI").is_ok_and(|v| v == "true") {
                panic!("CI=true and a tool is missing: {e}");
            }
            eprintln!("SKIPPED (not under CI): {e}");
            return false;
        }
    }
    true
}

#[test]
fn the_shipped_calibration_is_the_built_in_librarys() {
    let lib = eda::liberty::built_in().unwrap();
    let cal = Calibration::built_in();
    assert_eq!(
        cal.library_hash,
        eda::calibrate::mapping_hash(&lib),
        "lib/bumpmux_ge.lib changed: refit with `bumpmux calibrate --save \
         crates/rtlgen/calibration/bumpmux_ge.json`"
    );
    assert!(cal.clk_to_q_ps > 0.0 && cal.setup_ps >= 0.0);
    assert!((0.0..0.5).contains(&cal.guard));
}

#[test]
fn delay_model_stays_calibrated() {
    if !tools_here() {
        return;
    }
    // Every third op case: adders, comparators, muxes, counters, multipliers of every
    // shape, requantizations of every mode, shifters and ROMs all appear.
    let mut cases: Vec<delay::Case> = delay::calibration_cases()
        .into_iter()
        .enumerate()
        .filter(|(k, _)| k % 3 == 0)
        .map(|(_, c)| c)
        .collect();
    assert!(cases.len() >= 20);
    let n_ops = cases.len();
    cases.extend(delay::chain_cases());
    let work = tempfile::tempdir().unwrap();
    let lib = eda::liberty::built_in().unwrap();
    let cal = Calibration::built_in();
    let timed = eda::calibrate::measure(&cases, &cal, &lib, work.path(), &|_, _| {}).unwrap();
    let mut bad = Vec::new();
    for (k, m) in timed.iter().enumerate() {
        eprintln!(
            "{}: model {:.0} ps, OpenSTA {:.0} ps ({:.2})",
            m.name,
            m.model_ps,
            m.timed_ps,
            m.ratio()
        );
        // docs/delay-model.md: each op alone within 25% (the requantizations' rounding
        // modes are the widest spread), each chain within 20%.
        let band = if k < n_ops { 0.75..=1.25 } else { 0.8..=1.2 };
        if !band.contains(&m.ratio()) {
            bad.push(format!(
                "{}: model {:.0} ps, OpenSTA {:.0} ps",
                m.name, m.model_ps, m.timed_ps
            ));
        }
    }
    assert!(
        bad.is_empty(),
        "the delay model drifted from OpenSTA:\n  {}",
        bad.join("\n  ")
    );
}
