//! Properties of the scene pipeline that can fail: crack-free rasterization, eq. 11 equal
//! to eq. 9 exactly where the paper says it is (a plane) and different where it is not,
//! convergence of the bit-true image to the reference as widths grow, determinism, and
//! clear errors for bad height maps and scene keys, and a frame reference reused across
//! configs that equals a fresh render.

use hwmodel::{config, Resolved, Unit};
use scene::format::{self, MapKind};
use scene::render;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn cfg(name: &str) -> Resolved {
    config::load(&root().join(format!("configs/{name}.toml"))).unwrap()
}

const PLANE: &str = r#"
[image]
width = 100
height = 100
[camera]
projection = "orthographic"
eye = [0.0, 0.0, 3.0]
target = [0.0, 0.0, 0.0]
height = 2.5
[surface]
kind = "plane"
size = [2.0, 2.0]
tessellation = [7, 5]
[material]
ka = [0.1, 0.1, 0.1]
kd = [0.7, 0.7, 0.7]
ks = [0.2, 0.2, 0.2]
exponent = 8
[light]
kind = "directional"
direction = [0.3, 0.4, 0.8]
[bump]
height = "bricks"
k = 0.03
map_size = 64
"#;

#[test]
fn plane_raster_has_no_cracks_and_no_overlaps() {
    let s = format::parse(PLANE, "plane.toml").unwrap();
    let c = cfg("default");
    let p = render::prepare(&s, &c).unwrap();
    // The 2 x 2 plane in a 2.5-high view of 100 pixels covers exactly 80 x 80 pixels.
    let covered = p.raster.samples.iter().filter(|x| x.is_some()).count();
    assert_eq!(covered, 80 * 80, "the fill rule left cracks or overlaps");
}

#[test]
fn eq11_equals_eq9_on_a_plane_and_differs_on_a_non_square_patch() {
    let c = cfg("default");
    let maps = |text: &str, kind: MapKind| {
        let mut s = format::parse(text, "s.toml").unwrap();
        s.bump.as_mut().unwrap().map = kind;
        let p = render::prepare(&s, &c).unwrap();
        p.maps.unwrap().normal[0].texels.clone()
    };
    let diff = |a: &[[f64; 3]], b: &[[f64; 3]]| {
        a.iter()
            .zip(b)
            .flat_map(|(x, y)| (0..3).map(move |k| (x[k] - y[k]).abs()))
            .fold(0.0, f64::max)
    };
    let d = diff(
        &maps(PLANE, MapKind::General),
        &maps(PLANE, MapKind::Square),
    );
    assert!(
        d < 1e-6,
        "on a plane |Pu| = |Pv|, so eq. 11 must equal eq. 9; max diff {d}"
    );
    let patch = std::fs::read_to_string(root().join("configs/scenes/patch_eq9.toml")).unwrap();
    let d = diff(
        &maps(&patch, MapKind::General),
        &maps(&patch, MapKind::Square),
    );
    assert!(
        d > 0.05,
        "on the 4 x 1 patch eq. 9 and eq. 11 should differ; max diff {d}"
    );
}

const SPHERE: &str = r#"
[image]
width = 72
height = 72
[camera]
projection = "perspective"
eye = [0.0, -3.4, 0.6]
target = [0.0, 0.0, 0.0]
up = [0.0, 0.0, 1.0]
[surface]
kind = "sphere"
tessellation = [32, 16]
[material]
ka = [0.05, 0.06, 0.08]
kd = [0.35, 0.55, 0.80]
ks = [0.40, 0.40, 0.40]
exponent = 8
[light]
kind = "directional"
direction = [-0.6, -0.7, 0.6]
[bump]
height = "noise"
k = 0.004
repeat = [4.0, 2.0]
map_size = 64
seed = 7
"#;

fn psnr(c: &Resolved, unit: Unit) -> f64 {
    let s = format::parse(SPHERE, "sphere.toml").unwrap();
    let p = render::prepare(&s, c).unwrap();
    let (sh, _) = render::shade(&p, unit, 0, &|_| {});
    render::metrics(unit, &[sh], c.combine.out.fmt.max_raw() as f64).psnr_db
}

/// Wider formats bring the bit-true image closer to the f64 reference, which is the same
/// code run on exact inputs with no quantization.
#[test]
fn psnr_rises_as_widths_grow() {
    for unit in [Unit::Proposed, Unit::Classic] {
        let p: Vec<f64> = ["minimal", "default", "wide"]
            .iter()
            .map(|n| psnr(&cfg(n), unit))
            .collect();
        eprintln!(
            "{unit}: PSNR minimal {:.2}, default {:.2}, wide {:.2} dB",
            p[0], p[1], p[2]
        );
        assert!(
            p[0] < p[1] && p[1] < p[2],
            "{unit}: PSNR does not rise with width: {p:?}"
        );
        assert!(
            p[2] > 45.0,
            "{unit}: the wide config should be within 45 dB of the reference"
        );
    }
}

#[test]
fn renders_are_deterministic() {
    let s = format::parse(SPHERE, "sphere.toml").unwrap();
    let c = cfg("default");
    let p = render::prepare(&s, &c).unwrap();
    let a = render::shade(&p, Unit::Proposed, 0, &|_| {}).0;
    let b = render::shade(&p, Unit::Proposed, 0, &|_| {}).0;
    assert_eq!(a.codes, b.codes);
    assert_eq!(a.reference, b.reference);
    let p2 = render::prepare(&s, &c).unwrap();
    let c2 = render::shade(&p2, Unit::Proposed, 0, &|_| {}).0;
    assert_eq!(
        a.codes, c2.codes,
        "a second preparation rendered differently"
    );
}

fn png_scene(path: &str) -> String {
    PLANE.replace(
        "height = \"bricks\"",
        &format!("height = \"png\"\npath = \"{path}\""),
    )
}

#[test]
fn a_missing_or_colour_height_map_is_a_clear_error() {
    let c = cfg("default");
    let dir = tempfile::tempdir().unwrap();
    let mut s = format::parse(&png_scene("nowhere.png"), "s.toml").unwrap();
    s.dir = dir.path().to_path_buf();
    let e = render::prepare(&s, &c)
        .err()
        .expect("a missing map must fail")
        .to_string();
    assert!(
        e.contains("nowhere.png") && e.contains("no such file"),
        "{e}"
    );

    image::RgbImage::from_pixel(8, 8, image::Rgb([10, 200, 30]))
        .save(dir.path().join("colour.png"))
        .unwrap();
    let mut s = format::parse(&png_scene("colour.png"), "s.toml").unwrap();
    s.dir = dir.path().to_path_buf();
    let e = render::prepare(&s, &c)
        .err()
        .expect("a colour map must fail")
        .to_string();
    assert!(
        e.contains("colour.png") && e.contains("not greyscale"),
        "{e}"
    );

    std::fs::write(dir.path().join("junk.png"), b"this is not a png").unwrap();
    let mut s = format::parse(&png_scene("junk.png"), "s.toml").unwrap();
    s.dir = dir.path().to_path_buf();
    let e = render::prepare(&s, &c)
        .err()
        .expect("junk must fail")
        .to_string();
    assert!(e.contains("junk.png"), "{e}");

    image::GrayImage::from_fn(16, 16, |x, y| image::Luma([((x * 13 + y * 7) % 256) as u8]))
        .save(dir.path().join("grey.png"))
        .unwrap();
    let mut s = format::parse(&png_scene("grey.png"), "s.toml").unwrap();
    s.dir = dir.path().to_path_buf();
    render::prepare(&s, &c).expect("a greyscale PNG height map renders");
}

#[test]
fn bad_scene_keys_name_the_key_and_line() {
    let e = format::parse(&PLANE.replace("width = 100", "widht = 100"), "s.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("widht") && e.contains("line"), "{e}");
    let e = format::parse(
        &PLANE.replace("size = [2.0, 2.0]", "size = [0.0, 2.0]"),
        "s.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("surface.size") && e.contains("s.toml:"), "{e}");
    let e = format::parse(&PLANE.replace("map_size = 64", "map_size = 100"), "s.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("bump.map_size") && e.contains("power of two"),
        "{e}"
    );
}

#[test]
fn every_shipped_scene_loads_and_rasterizes() {
    let c = cfg("default");
    let dir = root().join("configs/scenes");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let s = scene::load(&p).unwrap();
            let prep = render::prepare(&s, &c).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            let covered = prep.raster.samples.iter().filter(|x| x.is_some()).count();
            assert!(
                covered > 1000,
                "{}: only {covered} pixels covered",
                p.display()
            );
            n += 1;
        }
    }
    assert!(n >= 9, "expected the nine shipped scenes, found {n}");
}

/// On an unrotated plane the tangent frame is the object frame (T = x, B = y, N = z), so
/// the object-space variant must store the same map and render the same image.
#[test]
fn object_space_equals_tangent_space_on_an_axis_aligned_plane() {
    let c = cfg("default");
    let run = |space: &str| {
        let text = PLANE.replace(
            "map_size = 64",
            &format!("map_size = 64\nspace = \"{space}\""),
        );
        let s = format::parse(&text, "s.toml").unwrap();
        let p = render::prepare(&s, &c).unwrap();
        let texels = p.maps.as_ref().unwrap().normal[0].texels.clone();
        let (sh, _) = render::shade(&p, Unit::Proposed, 0, &|_| {});
        (texels, sh.codes)
    };
    let (ta, ca) = run("tangent");
    let (tb, cb) = run("object");
    let d = ta
        .iter()
        .zip(&tb)
        .flat_map(|(x, y)| (0..3).map(move |k| (x[k] - y[k]).abs()))
        .fold(0.0, f64::max);
    assert!(d < 1e-9, "maps differ by {d}");
    let differing = ca.iter().zip(&cb).filter(|(a, b)| a != b).count();
    assert_eq!(
        differing, 0,
        "{differing} pixels differ between the two spaces"
    );
}

/// A staged scene (what `fit` builds once and renders under every trial's config) shades
/// exactly as a scene prepared afresh, under configs whose gradient ranges differ, in
/// either order: the maps kept for one range are never handed to another.
#[test]
fn a_staged_scene_renders_as_a_fresh_one_under_each_config() {
    let sc = format::load(&root().join("configs/scenes/brick_wall.toml")).unwrap();
    let (a, b) = (cfg("default"), cfg("wide"));
    let range = |c: &Resolved| c.classic.as_ref().unwrap().gradient.max_value();
    assert_ne!(
        range(&a),
        range(&b),
        "the two configs must build different maps"
    );
    let frame = |p: &render::Prepared, unit| {
        let s = render::shade(p, unit, 0, &|_| {}).0;
        (s.codes, s.reference)
    };
    let staged = render::Staged::new(&sc).unwrap();
    for c in [&a, &b, &a, &b] {
        for unit in [Unit::Classic, Unit::Proposed] {
            let fresh = render::prepare(&sc, c).unwrap();
            let reused = staged.prepare(c).unwrap();
            assert!(
                frame(&fresh, unit) == frame(&reused, unit),
                "{unit} under {}: the staged scene renders differently",
                c.name
            );
        }
    }
}

/// `Staged::metrics` computes each frame's f64 reference once for every config that
/// agrees on what it reads, and reuses it: over configs that differ only in widths (a
/// reuse), in the output quantizer, filter and specular method (no reuse) and back, its
/// figures equal a render from scratch, for the proposed and the classic unit.
#[test]
fn a_reused_reference_gives_the_figures_of_a_fresh_render() {
    let s = format::parse(PLANE, "plane.toml").unwrap();
    let staged = render::Staged::new(&s).unwrap();
    let text = std::fs::read_to_string(root().join("configs/default.toml")).unwrap();
    let narrow = "coef = { width = 8, frac = 8 }";
    assert!(text.contains(narrow));
    let narrowed = text.replace(narrow, "coef = { width = 5, frac = 5 }");
    let narrowed = config::parse(&narrowed, "narrowed", "narrowed").unwrap();
    let configs = [
        cfg("default"),
        narrowed,
        cfg("wide"),
        cfg("minimal"),
        cfg("default"),
    ];
    for unit in [Unit::Proposed, Unit::Classic] {
        let mut figures = Vec::new();
        for c in &configs {
            let p = staged.prepare(c).unwrap();
            let reused = staged.metrics(&p, unit, &render::BitTrue::new(c, unit));
            let fresh = render::scene_metrics(&render::prepare(&s, c).unwrap(), unit);
            assert_eq!(reused, fresh, "{} {unit}", c.name);
            figures.push(fresh.psnr_db);
        }
        // The narrowed config shades differently from the default, so a reuse that kept
        // the default's bit-true codes would have failed above.
        assert_ne!(figures[0], figures[1], "{unit}: {figures:?}");
        assert_eq!(figures[0], figures[4], "{unit}: {figures:?}");
    }
    // One reference per unit for default and its narrowing, one each for wide and minimal.
    assert_eq!(staged.references_kept(), 6);
}
