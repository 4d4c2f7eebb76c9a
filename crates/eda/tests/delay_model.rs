//! The delay model against Yosys and ABC on `lib/bumpmux_ge.lib`: a sample of the ops of
//! `docs/delay-model.md`, each synthesized alone, and two chains of ops, must stay within
//! the bands that page records. A constant that drifts from what ABC measures fails here.
//!
//! Under CI=true a missing Yosys fails this test; elsewhere it is skipped.

use eda::tools::{self, Tool};
use rtlgen::delay;

fn yosys_here() -> bool {
    if let Err(e) = tools::find(Tool::Yosys) {
        if std::env::var("CI").is_ok_and(|v| v == "true") {
            panic!("CI=true and yosys is missing: {e}");
        }
        eprintln!("SKIPPED (not under CI): {e}");
        return false;
    }
    true
}

#[test]
fn delay_model_stays_calibrated() {
    if !yosys_here() {
        return;
    }
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let cfg = hwmodel::config::load(&root.join("configs/minimal.toml")).unwrap();
    // Every third op case: adders, comparators, muxes, counters, multipliers of every
    // shape, requantizations of every mode, shifters and ROMs all appear.
    let cases: Vec<delay::Case> = delay::calibration_cases()
        .into_iter()
        .enumerate()
        .filter(|(k, _)| k % 3 == 0)
        .map(|(_, c)| c)
        .collect();
    assert!(cases.len() >= 20);
    let work = tempfile::tempdir().unwrap();
    let lib = eda::liberty::built_in().unwrap();
    let ops = eda::calibrate::measure(&cases, &cfg, &lib, &work.path().join("ops")).unwrap();
    let mut bad = Vec::new();
    for m in &ops {
        eprintln!(
            "{}: model {:.0} ps, ABC {:.0} ps ({:.2})",
            m.name,
            m.model_ps,
            m.abc_ps,
            m.ratio()
        );
        // docs/delay-model.md: each op alone within 25% (the requantizations' rounding
        // modes are the widest spread).
        if !(0.75..=1.25).contains(&m.ratio()) {
            bad.push(format!(
                "{}: model {:.0} ps, ABC {:.0} ps",
                m.name, m.model_ps, m.abc_ps
            ));
        }
    }
    let chains: Vec<delay::Case> = delay::chain_cases()
        .into_iter()
        .filter(|c| c.name.starts_with("u16.14") || c.name.starts_with("cross"))
        .collect();
    assert_eq!(chains.len(), 2);
    for m in eda::calibrate::measure(&chains, &cfg, &lib, &work.path().join("chains")).unwrap() {
        eprintln!(
            "{}: model {:.0} ps, ABC {:.0} ps ({:.2})",
            m.name,
            m.model_ps,
            m.abc_ps,
            m.ratio()
        );
        if !(0.85..=1.15).contains(&m.ratio()) {
            bad.push(format!(
                "{}: model {:.0} ps, ABC {:.0} ps",
                m.name, m.model_ps, m.abc_ps
            ));
        }
    }
    assert!(
        bad.is_empty(),
        "the delay model drifted from ABC:\n  {}",
        bad.join("\n  ")
    );
}
