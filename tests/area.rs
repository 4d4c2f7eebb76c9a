//! Yosys area of the minimal config: the normal mux is exactly three W-bit 2:1 muxes of the
//! library's MUX2, and per-block synthesis makes proposed − phong (texture filter shared)
//! exactly the normal mux, while classic − phong is dominated by the perturbation.

use hwmodel::{config, Unit};
use rtlgen::area;
use rtlgen::tools::{self, Tool};

#[test]
fn headline_differences_are_the_blocks_that_differ() {
    if let Err(e) = tools::find(Tool::Yosys) {
        if std::env::var("CI").is_ok_and(|v| v == "true") {
            panic!("CI=true and yosys is missing: {e}");
        }
        eprintln!("SKIPPED (not under CI): {e}");
        return;
    }
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let cfg = config::load(&root.join("configs/minimal.toml")).unwrap();
    let built: Vec<_> = Unit::ALL
        .iter()
        .map(|&u| (u, rtlgen::flow::build(&cfg, u).unwrap()))
        .collect();
    let rtls: Vec<_> = built.iter().map(|(u, b)| (*u, &b.rtl)).collect();
    let work = tempfile::tempdir().unwrap();
    let a = area::units_area(&rtls, &rtlgen::synth::default_liberty(), work.path()).unwrap();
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
