//! Writes `reports/analytic-normals.md`: the scene pipeline's normal maps against exact
//! normals of closed-form surfaces (`scene::analytic`).
//!
//!     cargo run --release -p scene --example analytic_report -- reports/analytic-normals.md
//!
//! Deterministic: the same text on every run and thread count. About 10 s on 2 cores.

use glam::DVec3;
use hwmodel::config::{self, Filter, Resolved};
use hwmodel::units::Unit;
use scene::analytic::{self, angle_deg, Angles, Case};
use scene::format::{self, MapKind, Scene, Space};
use scene::height::HeightField;
use scene::maps::{self, Maps};
use scene::render;
use scene::surface::Geometry;
use std::fmt::Write;
use std::path::{Path, PathBuf};

const FILTERS: [Filter; 3] = [Filter::Nearest, Filter::Bilinear, Filter::Trilinear];
const SIZES: [u32; 4] = [64, 128, 256, 512];
const IMAGE: u32 = 192;
const RENDER_MAP: u32 = 128;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn load(name: &str) -> Resolved {
    config::load(&root().join(format!("configs/{name}.toml")))
        .unwrap_or_else(|e| panic!("configs/{name}.toml: {e}"))
}

fn with_filter(c: &Resolved, f: Filter) -> Resolved {
    let mut c = c.clone();
    c.texture.filter = f;
    c
}

fn scene_of(case: &Case, space: Space, kind: MapKind, m: u32) -> Scene {
    let mut s = format::parse(&case.text, &format!("{}.toml", case.name)).expect("case parses");
    let b = s.bump.as_mut().expect("bumped");
    b.space = space;
    b.map = kind;
    b.map_size = m;
    s
}

fn build(s: &Scene, h: &HeightField) -> Maps {
    maps::build(
        &Geometry::new(&s.surface),
        h,
        s.bump.as_ref().expect("bumped"),
        1.0,
    )
}

fn order(sizes: &[u32], errs: &[f64]) -> f64 {
    let x: Vec<f64> = sizes.iter().map(|&m| (m as f64).ln()).collect();
    let y: Vec<f64> = errs.iter().map(|e| e.ln()).collect();
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    -sxy / sxx
}

fn filter_name(f: Filter) -> &'static str {
    match f {
        Filter::Nearest => "nearest",
        Filter::Bilinear => "bilinear",
        Filter::Trilinear => "trilinear (LOD 1.5)",
    }
}

fn space_name(s: Space) -> &'static str {
    match s {
        Space::Tangent => "tangent",
        Space::Object => "object",
    }
}

fn texel_error(s: &Scene, h: &HeightField, mp: &Maps) -> f64 {
    let b = s.bump.as_ref().expect("bumped");
    let m = mp.size;
    (0..m * m)
        .map(|k| {
            let (u, v) = (
                ((k % m) as f64 + 0.5) / m as f64,
                ((k / m) as f64 + 0.5) / m as f64,
            );
            let t = analytic::truth(&s.surface, h, b, u, v).expect("analytic");
            angle_deg(DVec3::from(mp.normal[0].texels[k]), t.in_space(b.space))
        })
        .fold(0.0, f64::max)
}

fn convergence(o: &mut String, cases: &[Case]) {
    let base = load("default");
    writeln!(
        o,
        "## Map and filter error against map size\n\n\
         The f64 path (map, mip chain, `maps::fetch`, the reference's filter and normalization)\n\
         at 4,096 fixed points of each surface's window, against the truth in the map's space.\n\
         Nearest and bilinear read level 0 (LOD -1); trilinear reads levels 1 and 2 at a fixed\n\
         LOD of 1.5, so its texels stay 2 and 4 map texels wide as the map grows. Mean angle in\n\
         degrees at map sizes {}, and the order: the negated least-squares slope of\n\
         log(mean error) against log(map size) over the three largest sizes. The texel row is\n\
         the largest error of the level-0 texels at their own centres (central differences of\n\
         the height field). `tests/analytic.rs` asserts these orders: nearest 0.95 to 1.05,\n\
         bilinear 1.9 to 2.1, trilinear 1.8 to 2.1, texels 1.9 to 2.1.\n",
        SIZES.map(|m| m.to_string()).join(", ")
    )
    .unwrap();
    writeln!(
        o,
        "| surface | space | reading | {} | order |\n|---|---|---|{}---:|",
        SIZES.map(|m| m.to_string()).join(" | "),
        "---:|".repeat(SIZES.len())
    )
    .unwrap();
    let h = HeightField::Waves;
    for case in cases {
        let pts = analytic::sample_points(4096, case.window[0], case.window[1]);
        for space in [Space::Tangent, Space::Object] {
            let mut rows: Vec<(String, Vec<f64>)> = vec![("texel max".into(), Vec::new())];
            for f in FILTERS {
                rows.push((filter_name(f).into(), Vec::new()));
            }
            for &m in &SIZES {
                let s = scene_of(case, space, MapKind::General, m);
                let mp = build(&s, &h);
                let b = s.bump.as_ref().expect("bumped");
                rows[0].1.push(texel_error(&s, &h, &mp));
                for (k, f) in FILTERS.iter().enumerate() {
                    let lod = if *f == Filter::Trilinear { 1.5 } else { -1.0 };
                    let c = with_filter(&base, *f);
                    let e = analytic::map_error(&c, &mp, &s.surface, &h, b, lod, &pts)
                        .expect("analytic");
                    rows[k + 1].1.push(e.mean());
                }
            }
            for (name, errs) in rows {
                let p = order(&SIZES[1..], &errs[1..]);
                writeln!(
                    o,
                    "| {} | {} | {name} | {} | {p:.2} |",
                    case.name,
                    space_name(space),
                    errs.iter()
                        .map(|e| format!("{e:.2e}"))
                        .collect::<Vec<_>>()
                        .join(" | ")
                )
                .unwrap();
            }
        }
    }
    // The shipped dimples field has a jump in its second derivative at each rim: the
    // central differences and bilinear interpolation lose their second order there.
    let plane = &cases[0];
    let pts = analytic::sample_points(4096, plane.window[0], plane.window[1]);
    let mut errs = vec![Vec::new(); 2];
    for &m in &SIZES {
        let s = scene_of(plane, Space::Tangent, MapKind::General, m);
        let h = HeightField::Dimples;
        let mp = build(&s, &h);
        let b = s.bump.as_ref().expect("bumped");
        for (k, f) in [Filter::Nearest, Filter::Bilinear].iter().enumerate() {
            let c = with_filter(&base, *f);
            errs[k].push(
                analytic::map_error(&c, &mp, &s.surface, &h, b, -1.0, &pts)
                    .expect("analytic")
                    .mean(),
            );
        }
    }
    writeln!(
        o,
        "\nFor comparison, the shipped `dimples` field on the square plane (C¹: its second\n\
         derivative jumps at each dimple's rim, so the rims cost the bilinear filter its second\n\
         order there):\n\n\
         | field | reading | {} | order |\n|---|---|{}---:|",
        SIZES.map(|m| m.to_string()).join(" | "),
        "---:|".repeat(SIZES.len())
    )
    .unwrap();
    for (k, f) in [Filter::Nearest, Filter::Bilinear].iter().enumerate() {
        writeln!(
            o,
            "| dimples | {} | {} | {:.2} |",
            filter_name(*f),
            errs[k]
                .iter()
                .map(|e| format!("{e:.2e}"))
                .collect::<Vec<_>>()
                .join(" | "),
            order(&SIZES[1..], &errs[k][1..])
        )
        .unwrap();
    }
    writeln!(o).unwrap();
}

fn departures(o: &mut String, cases: &[Case]) {
    let m = 256usize;
    writeln!(
        o,
        "## Eq. 11 against eq. 9\n\n\
         Eq. 11 assumes a square patch: |Pu| = |Pv| = s and Pu ⊥ Pv, with s the mean\n\
         sqrt|Pu × Pv| over the map. Its texel is (-hu/s, -hv/s, 1); the truth, for the\n\
         orthogonal parameterizations here, is (-hu/|Pu|, -hv/|Pv|, 1). So the assumption\n\
         predicts a departure of ∠((-hu/|Pu|, -hv/|Pv|, 1), (-hu/s, -hv/s, 1)) at each point,\n\
         about |(hu (1/s - 1/|Pu|), hv (1/s - 1/|Pv|))| radians for small slopes. Per texel of\n\
         a {m}² map (inside each window), degrees: predicted from the closed forms, its\n\
         first-order form, and measured between the two maps `maps::build` makes. The test\n\
         asserts measured and predicted agree per texel to within the maps' own errors at\n\
         their texel centres (the last column).\n\n\
         | surface | s | \\|Pu\\| / s | \\|Pv\\| / s | predicted mean / max | first order mean / max | measured mean / max | max \\|measured - predicted\\| | maps' own error |\n\
         |---|---:|---|---|---:|---:|---:|---:|---:|"
    )
    .unwrap();
    let h = HeightField::Waves;
    for case in cases {
        let s9 = scene_of(case, Space::Tangent, MapKind::General, m as u32);
        let s11 = scene_of(case, Space::Tangent, MapKind::Square, m as u32);
        let (m9, m11) = (build(&s9, &h), build(&s11, &h));
        let b = s9.bump.as_ref().expect("bumped");
        let scale = analytic::square_scale(&s9.surface, m).expect("analytic");
        let (mut pred, mut first, mut meas, mut diff, mut own) = (
            Angles::default(),
            Angles::default(),
            Angles::default(),
            0f64,
            0f64,
        );
        let (mut pu, mut pv) = ([f64::MAX, 0.0], [f64::MAX, 0.0]);
        for k in 0..m * m {
            let (u, v) = (
                ((k % m) as f64 + 0.5) / m as f64,
                ((k / m) as f64 + 0.5) / m as f64,
            );
            if v < case.window[1][0] || v > case.window[1][1] {
                continue;
            }
            let f = analytic::exact_frame(&s9.surface, u, v).expect("analytic");
            let (a, c) = (f.pu.length() / scale, f.pv.length() / scale);
            pu = [pu[0].min(a), pu[1].max(a)];
            pv = [pv[0].min(c), pv[1].max(c)];
            let p = analytic::eq11_departure(&s9.surface, &h, b, scale, u, v).expect("analytic");
            let t9 = DVec3::from(m9.normal[0].texels[k]);
            let t11 = DVec3::from(m11.normal[0].texels[k]);
            let x = angle_deg(t9, t11);
            let truth = analytic::truth(&s9.surface, &h, b, u, v).expect("analytic");
            let [hu, hv] = analytic::height_gradient(&h, b, u, v).expect("analytic");
            own = own
                .max(angle_deg(t9, truth.tangent))
                .max(angle_deg(t11, DVec3::new(-hu / scale, -hv / scale, 1.0)));
            pred.add(p);
            first.add(
                analytic::eq11_departure_first_order(&s9.surface, &h, b, scale, u, v)
                    .expect("analytic"),
            );
            meas.add(x);
            diff = diff.max((x - p).abs());
        }
        let range = |r: [f64; 2]| {
            if (r[1] - r[0]).abs() < 5e-4 {
                format!("{:.3}", r[0])
            } else {
                format!("{:.3} to {:.3}", r[0], r[1])
            }
        };
        writeln!(
            o,
            "| {} | {scale:.4} | {} | {} | {:.3} / {:.3} | {:.3} / {:.3} | {:.3} / {:.3} | {diff:.4} | {own:.4} |",
            case.name,
            range(pu),
            range(pv),
            pred.mean(),
            pred.max,
            first.mean(),
            first.max,
            meas.mean(),
            meas.max
        )
        .unwrap();
    }
    writeln!(o).unwrap();
}

struct Row {
    lod_max: f64,
    map: Angles,
    datapath: Angles,
    total: Angles,
    diffuse: Angles,
}

fn split(p: &render::Prepared, case: &Case, unit: Unit) -> Row {
    let h = HeightField::Waves;
    let px = analytic::pixels(p, &h, unit, 0).expect("analytic");
    let w = case.window;
    let inside = |q: &&analytic::Pixel| {
        q.uv[0] >= w[0][0] && q.uv[0] <= w[0][1] && q.uv[1] >= w[1][0] && q.uv[1] <= w[1][1]
    };
    let sel: Vec<&analytic::Pixel> = px.iter().filter(inside).collect();
    Row {
        lod_max: sel.iter().map(|q| q.lod).fold(f64::MIN, f64::max),
        map: sel.iter().map(|q| q.map_deg()).collect(),
        datapath: sel.iter().map(|q| q.datapath_deg()).collect(),
        total: sel.iter().map(|q| q.total_deg()).collect(),
        diffuse: sel
            .iter()
            .map(|q| (q.diffuse_reference - q.diffuse_exact).abs())
            .collect(),
    }
}

fn renders(o: &mut String) {
    let cases = &analytic::cases(IMAGE);
    let base = load("default");
    let hash = base.hash();
    writeln!(
        o,
        "## Renders: the error split\n\n\
         Each surface rendered at {IMAGE} × {IMAGE} with a {RENDER_MAP}² map under\n\
         config `default` (hash {hash}), every covered pixel inside the window. Per pixel, with\n\
         the truth at the pixel's (u, v): **map + filter** is the f64 path (exact inputs, reference filter and\n\
         normalization) against the truth; **datapath** the bit-true unit (inputs quantized to\n\
         their formats) against the f64 path; **total** the bit-true unit against the truth.\n\
         Angles in degrees, mean / max. **diffuse** is |N·L| of the f64 path against the\n\
         truth's with the exact light direction (mean / max), which also carries the geometry\n\
         stage's interpolation of L in tangent space. The render's LOD decides the mip level\n\
         (the pixel footprint), so here the map error does not shrink with the map as it does\n\
         above: it is bounded by what the footprint averages. `classic` is compared in world\n\
         space; its map column also carries the interpolated vertex normal and Pu, Pv.\n\n\
         | surface | map | filter | unit | pixels | map + filter | datapath | total | diffuse |\n\
         |---|---|---|---|---:|---:|---:|---:|---:|"
    )
    .unwrap();
    let h = HeightField::Waves;
    // (surface, space) -> (largest LOD, largest map error) of the nearest renders.
    let mut silhouette: Vec<(&str, Space, f64, f64)> = Vec::new();
    for case in cases {
        for (kind, space, label) in [
            (MapKind::General, Space::Tangent, "eq. 9 tangent"),
            (MapKind::General, Space::Object, "eq. 9 object"),
            (MapKind::Square, Space::Tangent, "eq. 11 tangent"),
        ] {
            for f in FILTERS {
                let c = with_filter(&base, f);
                let s = scene_of(case, space, kind, RENDER_MAP);
                let p = render::prepare_with_height(&s, &c, h.clone()).expect("prepares");
                let units: &[Unit] = if kind == MapKind::General && space == Space::Tangent {
                    &[Unit::Proposed, Unit::Classic]
                } else {
                    &[Unit::Proposed]
                };
                for &unit in units {
                    let r = split(&p, case, unit);
                    if kind == MapKind::General && f == Filter::Nearest && unit == Unit::Proposed {
                        silhouette.push((case.name, space, r.lod_max, r.map.max));
                    }
                    let fl = match f {
                        Filter::Trilinear => "trilinear",
                        _ => filter_name(f),
                    };
                    writeln!(
                        o,
                        "| {} | {label} | {fl} | {unit} | {} | {:.3} / {:.3} | {:.3} / {:.3} | {:.3} / {:.3} | {:.4} / {:.3} |",
                        case.name,
                        r.map.n,
                        r.map.mean(),
                        r.map.max,
                        r.datapath.mean(),
                        r.datapath.max,
                        r.total.mean(),
                        r.total.max,
                        r.diffuse.mean(),
                        r.diffuse.max
                    )
                    .unwrap();
                }
            }
        }
    }
    let cfgs = ["minimal", "default", "wide"].map(load);
    let hashes: Vec<String> = cfgs
        .iter()
        .map(|c| format!("config `{}`, hash {}", c.name, c.hash()))
        .collect();
    writeln!(
        o,
        "\nThe datapath column across the shipped configs (eq. 9, tangent space, bilinear,\n\
         `proposed`; {}), mean / max degrees:\n\n\
         | surface | minimal | default | wide |\n|---|---:|---:|---:|",
        hashes.join("; ")
    )
    .unwrap();
    for case in cases {
        let mut line = format!("| {}", case.name);
        for c in &cfgs {
            let c = with_filter(c, Filter::Bilinear);
            let s = scene_of(case, Space::Tangent, MapKind::General, RENDER_MAP);
            let p = render::prepare_with_height(&s, &c, h.clone()).expect("prepares");
            let r = split(&p, case, Unit::Proposed);
            line += &format!(" | {:.3} / {:.3}", r.datapath.mean(), r.datapath.max);
        }
        writeln!(o, "{line} |").unwrap();
    }
    let fact = |name: &str, space: Space| {
        silhouette
            .iter()
            .find(|x| x.0 == name && x.1 == space)
            .map(|x| (x.2, x.3))
            .expect("rendered")
    };
    let (st, so, tt, to) = (
        fact("sphere", Space::Tangent),
        fact("sphere", Space::Object),
        fact("torus", Space::Tangent),
        fact("torus", Space::Object),
    );
    writeln!(
        o,
        "\n## Notes\n\n\
         * The maxima on the sphere and the torus come from silhouette pixels, where the LOD\n\
         reaches {:.1} (sphere) and {:.1} (torus): the mip level there averages many bump\n\
         periods. In tangent space that average is close to (0, 0, 1), so the error is about\n\
         the bump's own tilt (nearest: {:.1}° on the sphere, {:.1}° on the torus), which is\n\
         what mip-mapping is for. An object-space map stores world normals, so its coarse\n\
         levels average the normals of different parts of a curved surface and point\n\
         elsewhere: {:.1}° on the sphere and {:.1}° on the torus. With fewer pixels per texel\n\
         the LOD rises further and so does this error; where a coarse texel's normals nearly\n\
         cancel, the bit-true unit normalizes a vector of a few LSBs and its direction is\n\
         arbitrary.\n\
         * Eq. 11's error does not shrink with the map. It is the square-patch assumption's\n\
         price and depends only on how far |Pu| and |Pv| are from s: on the 4 × 1 strip and\n\
         patch 7° on average, where the eq. 9 map's bilinear error at 128² is under 0.07°.\n\
         * The sphere's polar caps (|v - 1/2| > 0.3) are left out: Pu vanishes at the poles,\n\
         so the field's u-derivative is not smooth on the surface there, and no map size\n\
         resolves it.",
        st.0.max(so.0),
        tt.0.max(to.0),
        st.1,
        tt.1,
        so.1,
        to.1
    )
    .unwrap();
}

fn main() {
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("reports/analytic-normals.md"));
    let cases = analytic::cases(16);
    let mut o = String::new();
    writeln!(
        o,
        "# Normal maps against exact normals\n\n\
         Regenerate with `cargo run --release -p scene --example analytic_report --\n\
         reports/analytic-normals.md` (about 10 s on 2 cores once built). The tests that assert these\n\
         figures are `crates/scene/tests/analytic.rs`.\n\n\
         The f64 reference and the bit-true units read the same maps, so comparing them says\n\
         nothing about the maps. Here the maps are compared with mathematics instead. Each\n\
         surface below has a closed-form parameterization, differentiated by hand, and carries\n\
         the smooth field F(s, t) = (1 + sin 2πs · sin 2πt)/2, whose gradient is also closed\n\
         form. The truth at (u, v) is Blinn's perturbed normal (paper eq. 4), written\n\
         Pu × Pv + hu (N × Pv) + hv (Pu × N) with h = k·F, normalized. In tangent space its\n\
         coordinates on T = Pu/|Pu|, B = N × T and N are used. This is the normal that eq. 9,\n\
         eq. 11 and the classic unit all approximate; the displaced surface's own normal\n\
         differs from it by the h·Nu terms Blinn drops, which no unit models. No map, finite\n\
         difference or tessellation enters the truth.\n\n\
         | surface | what | k | repeat | window (u; v) |\n|---|---|---:|---|---|"
    )
    .unwrap();
    for c in &cases {
        let s = format::parse(&c.text, "c.toml").expect("case parses");
        let b = s.bump.as_ref().expect("bumped");
        writeln!(
            o,
            "| {} | {} | {} | {} × {} | {}–{}; {}–{} |",
            c.name,
            c.what.replace('|', "\\|"),
            b.k,
            b.repeat[0],
            b.repeat[1],
            c.window[0][0],
            c.window[0][1],
            c.window[1][0],
            c.window[1][1]
        )
        .unwrap();
    }
    writeln!(
        o,
        "\nThe vertex processor's central-difference frames agree with the closed forms to\n\
         1e-10 (relative), and `maps::eq9` equals eq. 4 in the tangent frame to 1e-12 for\n\
         random non-orthogonal Pu, Pv, where T·Pv ≠ 0 (every shipped surface has T·Pv = 0).\n"
    )
    .unwrap();
    convergence(&mut o, &cases);
    departures(&mut o, &cases);
    renders(&mut o);
    hwmodel::outfile::write_atomic(Path::new(&out), o.as_bytes())
        .unwrap_or_else(|e| panic!("writing {}: {e}", out.display()));
    println!("{}", out.display());
}
