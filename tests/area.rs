//! Yosys area of the minimal config: the normal mux is exactly three W-bit 2:1 muxes of the
//! library's MUX2, and per-block synthesis makes proposed − phong (texture filter shared)
//! exactly the normal mux, while classic − phong is dominated by the perturbation.

use hwmodel::{config, Unit};
use rtlgen::area;
use rtlgen::tools::{self, Tool};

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

/// Every unit of a shipped config, synthesized block by block.
fn synthesize(name: &str) -> (hwmodel::Resolved, Vec<area::UnitArea>) {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let cfg = config::load(&root.join(format!("configs/{name}.toml"))).unwrap();
    let built: Vec<_> = Unit::ALL
        .iter()
        .map(|&u| rtlgen::flow::build(&cfg, u).unwrap())
        .collect();
    let refs: Vec<_> = built.iter().collect();
    let work = tempfile::tempdir().unwrap();
    let a = area::units_area(&refs, &rtlgen::synth::default_liberty(), work.path()).unwrap();
    (cfg, a)
}

#[test]
fn headline_differences_are_the_blocks_that_differ() {
    if !yosys_here() {
        return;
    }
    let (cfg, a) = synthesize("minimal");
    let (ph, pr, cl) = (&a[0], &a[1], &a[2]);
    let w = cfg.interp.out.fmt.width() as f64;
    let mux2 = 1.862 / 0.798;
    let mux = pr.kind_ge("normal_mux");
    assert!(
        (mux - 3.0 * w * mux2).abs() < 0.01,
        "normal mux {mux} GE, want 3 x {w} MUX2"
    );
    let shared = pr.area_ge - pr.kind_ge("texture_filter") - ph.area_ge;
    assert!(
        (shared - mux).abs() < 1e-6,
        "proposed - phong (shared filter) = {shared}, mux = {mux}"
    );
    let classic = cl.area_ge - cl.kind_ge("texture_filter") - ph.area_ge;
    assert!(classic > 50.0 * mux, "classic - phong = {classic} GE");
    assert!(
        cl.kind_ge("classic_perturb") > 0.5 * classic,
        "perturbation should dominate classic - phong"
    );
    for u in &a {
        assert!(
            u.transistors > 0 && u.cells > 0 && u.depth > 0,
            "{:?}",
            u.unit
        );
    }
}

/// The analytic model (`rtlgen::analytic`) and Yosys agree within the documented factor for
/// every block of every unit at the default config; a model that drifts fails here.
#[test]
fn analytic_model_tracks_yosys_at_default() {
    if !yosys_here() {
        return;
    }
    let (_, a) = synthesize("default");
    let k = rtlgen::analytic::AGREEMENT_FACTOR;
    let mut worst = (1.0f64, String::new());
    for u in &a {
        for b in &u.blocks {
            let r = b.cost.area_ge / b.analytic_ge;
            eprintln!(
                "{} {}: yosys {:.0} GE, model {:.0} GE, ratio {r:.2}",
                u.unit, b.instance, b.cost.area_ge, b.analytic_ge
            );
            assert!(
                r <= k && r >= 1.0 / k,
                "{} {}: Yosys {:.1} GE against the analytic {:.1} GE (ratio {r:.2}, allowed 1/{k}..{k})",
                u.unit,
                b.instance,
                b.cost.area_ge,
                b.analytic_ge
            );
            if (r.ln()).abs() > worst.0.ln().abs() {
                worst = (r, format!("{} {}", u.unit, b.instance));
            }
        }
    }
    eprintln!("worst ratio {:.2} at {}", worst.0, worst.1);
}
