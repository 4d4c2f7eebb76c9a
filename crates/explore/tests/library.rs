//! Exploration called as a library, with no `bumpmux` binary: a sweep and a fit take
//! their options as values and return typed results.

use explore::{fit, sweep, Setup};
use hwmodel::{config::Limits, Unit};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The shipped brick wall at 48×48, one frame: small enough for a test.
fn small_wall(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(root().join("configs/scenes/brick_wall.toml"))
        .unwrap()
        .replace("width = 256", "width = 48")
        .replace("height = 256", "height = 48")
        .replace("frames = 4", "frames = 1");
    let p = dir.join("wall.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_sweep_over_lut_bits_buys_accuracy_with_area() {
    let dir = tempfile::tempdir().unwrap();
    let setup = Setup::new(Limits::default(), None, &[]).unwrap();
    let base = root().join("configs/default.toml");
    let o = sweep::SweepOpts {
        base: &base,
        axes: sweep::parse_axes(&["rsqrt.lut_bits=4|8".into()]).unwrap(),
        scenes: vec![],
        units: vec![Unit::Phong],
        vectors: 2000,
        analytic: true,
        jobs: 1,
        shard: (0, 1),
        out: dir.path(),
        setup: &setup,
    };
    let pts = sweep::run(&o).unwrap();
    assert_eq!(pts.len(), 2);
    let (narrow, wide) = (&pts[0].units[0], &pts[1].units[0]);
    assert_eq!(pts[0].settings[0].1, "4");
    assert!(wide.ge > narrow.ge, "{} vs {} GE", wide.ge, narrow.ge);
    assert!(wide.mean_lsb <= narrow.mean_lsb);
    // The table the CLI prints is made from the same points.
    assert!(sweep::table(&pts).contains("normalizer.lut_bits=8"));
}

#[test]
fn a_fit_meets_its_bound_and_is_smaller_than_its_base() {
    let dir = tempfile::tempdir().unwrap();
    let setup = Setup::new(Limits::default(), None, &[]).unwrap();
    let scene = small_wall(dir.path());
    let base = PathBuf::from("wide");
    let out = dir.path().join("fitted.toml");
    let o = fit::FitOpts {
        scenes: std::slice::from_ref(&scene),
        base: &base,
        max_lsb: 1,
        min_psnr: None,
        output_bits: 8,
        out: &out,
        rtl_vectors: 0,
        work: dir.path(),
        unit: None,
        clock_ps: None,
        setup: &setup,
    };
    let r = fit::run(&o).unwrap();
    assert_eq!(r.unit, Unit::Proposed, "the scene bump-maps");
    assert!(r.max_lsb <= 1);
    let wide =
        hwmodel::config::parse(hwmodel::config::built_in("wide").unwrap(), "w", "w").unwrap();
    let wide_ge = explore::unit_ge(&wide, Unit::Proposed).unwrap();
    assert!(r.ge < wide_ge, "fitted {} GE, base {wide_ge} GE", r.ge);
    // The written config is the fitted one, and parses back to the hash reported.
    let back = hwmodel::config::load(&out).unwrap();
    assert_eq!(back.hash(), r.config_hash);
}
