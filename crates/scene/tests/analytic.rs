//! The scene pipeline against exact mathematics (`scene::analytic`): surfaces whose P, Pu,
//! Pv and height field have closed forms, so the perturbed normal at every (u, v) is known
//! without a map. Everything else in the scene tests compares readings of the same maps;
//! these tests are the maps' oracle.
//!
//! * the vertex processor's numerically differentiated frames against the closed forms;
//! * eq. 9 against Blinn's eq. 4 for arbitrary (non-orthogonal) Pu, Pv;
//! * the f64 path (map, mip chain, fetch, reference filter) converging to the truth as
//!   `map_size` grows, at the order each filter has: nearest 1, bilinear and trilinear 2,
//!   and the texels themselves (central differences) 2;
//! * eq. 11 departing from eq. 9 by exactly what its |Pu| = |Pv| = s assumption predicts;
//! * renders: the f64 path within a footprint bound of the truth, the bit-true unit
//!   within a format-derived bound of the f64 path, and the geometry stage's tangent-space
//!   light vector within its interpolation bound of the exact one.

#[path = "../../hwmodel/tests/derived/mod.rs"]
mod derived;

use glam::DVec3;
use hwmodel::config::{self, Filter, Resolved};
use hwmodel::units::Unit;
use scene::analytic::{self, angle_deg, Angles, Case};
use scene::format::{self, MapKind, Scene, Space};
use scene::height::HeightField;
use scene::maps::{self, Maps};
use scene::render;
use scene::surface::Geometry;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn default_cfg() -> Resolved {
    config::load(&root().join("configs/default.toml")).unwrap()
}

fn with_filter(c: &Resolved, filter: Filter) -> Resolved {
    let mut c = c.clone();
    c.texture.filter = filter;
    c
}

fn scene_of(case: &Case, space: Space, kind: MapKind, map_size: u32) -> Scene {
    let mut s = format::parse(&case.text, &format!("{}.toml", case.name)).unwrap();
    let b = s.bump.as_mut().unwrap();
    b.space = space;
    b.map = kind;
    b.map_size = map_size;
    s
}

fn build(s: &Scene) -> Maps {
    maps::build(
        &Geometry::new(&s.surface),
        &HeightField::Waves,
        s.bump.as_ref().unwrap(),
        1.0,
    )
}

fn texel_centre(m: usize, k: usize) -> (f64, f64) {
    (
        ((k % m) as f64 + 0.5) / m as f64,
        ((k / m) as f64 + 0.5) / m as f64,
    )
}

/// The largest angle between a map's level-0 texels and the truth at their centres.
fn texel_error(s: &Scene, mp: &Maps) -> f64 {
    let b = s.bump.as_ref().unwrap();
    let m = mp.size;
    (0..m * m)
        .map(|k| {
            let (u, v) = texel_centre(m, k);
            let t = analytic::truth(&s.surface, &HeightField::Waves, b, u, v).unwrap();
            angle_deg(DVec3::from(mp.normal[0].texels[k]), t.in_space(b.space))
        })
        .fold(0.0, f64::max)
}

/// SplitMix64: a deterministic stream of f64 in [0, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

#[test]
fn exact_frames_match_the_vertex_processor() {
    let mut rotated = analytic::cases(16);
    for c in analytic::cases(16) {
        let mut c = c.clone();
        c.text = c
            .text
            .replace("[surface]\n", "[surface]\nrotate_deg = [35.0, -50.0]\n");
        rotated.push(c);
    }
    let mut worst: f64 = 0.0;
    for case in &rotated {
        let s = format::parse(&case.text, "s.toml").unwrap();
        let g = Geometry::new(&s.surface);
        for i in 0..=24 {
            for j in 0..=24 {
                let (u, v) = (i as f64 / 24.0, 0.02 + 0.96 * j as f64 / 24.0);
                let f = g.frame(u, v);
                let e = analytic::exact_frame(&s.surface, u, v).unwrap();
                // Central differences with step 1e-6: truncation h²|P'''|/6 and rounding
                // eps|P|/h are both about 1e-10 relative here.
                let rel = |a: DVec3, b: DVec3| (a - b).length() / b.length();
                for (what, a, b) in [
                    ("P", f.p, e.p),
                    ("Pu", f.pu, e.pu),
                    ("Pv", f.pv, e.pv),
                    ("N", f.n, e.n),
                    ("T", f.t, e.t),
                    ("B", f.b, e.b),
                ] {
                    let d = if what == "P" {
                        (a - b).length()
                    } else {
                        rel(a, b)
                    };
                    worst = worst.max(d);
                    assert!(
                        d < 1e-7,
                        "{} at ({u}, {v}): {what} = {a} vs closed form {b}",
                        case.name
                    );
                }
            }
        }
    }
    eprintln!("frames: worst relative difference {worst:.1e}");
}

/// Eq. 9 is Blinn's eq. 4 written in the tangent frame. For random Pu, Pv at any angle
/// and length (not only the orthogonal parameterizations of the shipped surfaces, where
/// T·Pv = 0 hides half of the formula) and random Fu, Fv, eq. 9 must equal
/// Pu × Pv + Fu (N × Pv) + Fv (Pu × N) projected on T, B, N.
#[test]
fn eq9_is_blinns_normal_in_tangent_coordinates() {
    let mut rng = Rng(16);
    for _ in 0..20_000 {
        let dir = |r: &mut Rng| {
            DVec3::new(r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-1.0, 1.0)).normalize()
        };
        let pu = dir(&mut rng) * rng.range(0.05, 20.0);
        let mut pv = dir(&mut rng) * rng.range(0.05, 20.0);
        while pu.normalize().cross(pv.normalize()).length() < 0.2 {
            pv = dir(&mut rng) * rng.range(0.05, 20.0);
        }
        let (fu, fv) = (rng.range(-5.0, 5.0), rng.range(-5.0, 5.0));
        let n = pu.cross(pv).normalize();
        let t = pu.normalize();
        let b = n.cross(t);
        let w = pu.cross(pv) + fu * n.cross(pv) + fv * pu.cross(n);
        let want = DVec3::new(w.dot(t), w.dot(b), w.dot(n));
        let got = maps::eq9(fu, fv, pu, pv, t, b);
        assert!(
            (got - want).length() <= 1e-12 * want.length(),
            "Pu {pu} Pv {pv} Fu {fu} Fv {fv}: eq. 9 {got} vs eq. 4 in TBN {want}"
        );
    }
    // Eq. 11 is eq. 9 on a square patch (|Pu| = |Pv| = s, Pu ⊥ Pv), up to the scale s².
    for _ in 0..1000 {
        let s = rng.range(0.1, 10.0);
        let (fu, fv) = (rng.range(-5.0, 5.0), rng.range(-5.0, 5.0));
        let (pu, pv) = (DVec3::X * s, DVec3::Y * s);
        let a = maps::eq9(fu, fv, pu, pv, DVec3::X, DVec3::Y) / (s * s);
        let c = maps::eq11(fu, fv, s);
        assert!((a - c).length() < 1e-12 * c.length(), "{a} vs {c}");
    }
}

fn sci(xs: &[f64]) -> String {
    xs.iter()
        .map(|x| format!("{x:.2e}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Least-squares slope of log(error) against log(map size), negated: the order.
fn order(sizes: &[u32], errs: &[f64]) -> f64 {
    let x: Vec<f64> = sizes.iter().map(|&m| (m as f64).ln()).collect();
    let y: Vec<f64> = errs.iter().map(|e| e.ln()).collect();
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    -sxy / sxx
}

/// The map's error against the truth falls as the map grows, at each filter's order.
/// With texel spacing d = 1/map_size and a smooth normal: nearest returns the texel
/// whose centre is within d/2 of the fragment (error ~ |∇n| d, order 1); bilinear
/// interpolates between centres (error ~ d²/8 |∇²n|, order 2); trilinear at a fixed LOD
/// of 1.5 blends levels 1 and 2, each a 2x2 (4x4) box average (error ~ (2^L d)²/24
/// |∇²n|) interpolated bilinearly: order 2 as well. The texels are central differences
/// of the height field with step d, so they are exact to order 2; that is asserted too.
/// Measured orders over sizes 128, 256, 512 (all five surfaces, both spaces): nearest
/// 0.99 to 1.02, bilinear 1.99 to 2.01, trilinear 1.89 to 1.99 (it approaches 2 from
/// below: the coarse levels are not yet asymptotic at 128), texels 2.00.
#[test]
fn map_error_falls_at_the_order_of_each_filter() {
    let base = default_cfg();
    let sizes = [128u32, 256, 512];
    let filters = [
        (Filter::Nearest, -1.0, 0.95, 1.05),
        (Filter::Bilinear, -1.0, 1.9, 2.1),
        (Filter::Trilinear, 1.5, 1.8, 2.1),
    ];
    for case in analytic::cases(16) {
        let pts = analytic::sample_points(1024, case.window[0], case.window[1]);
        for space in [Space::Tangent, Space::Object] {
            let mut errs = vec![Vec::new(); filters.len()];
            let mut texel = Vec::new();
            for &m in &sizes {
                let s = scene_of(&case, space, MapKind::General, m);
                let mp = build(&s);
                let b = s.bump.as_ref().unwrap();
                texel.push(texel_error(&s, &mp));
                for (k, &(filter, lod, _, _)) in filters.iter().enumerate() {
                    let c = with_filter(&base, filter);
                    let e =
                        analytic::map_error(&c, &mp, &s.surface, &HeightField::Waves, b, lod, &pts)
                            .unwrap();
                    errs[k].push(e.mean());
                }
            }
            let p = order(&sizes, &texel);
            eprintln!(
                "{} {space:?}: texel max {} order {p:.3}",
                case.name,
                sci(&texel)
            );
            assert!(
                (1.9..=2.1).contains(&p),
                "{} {space:?}: texel-centre error {texel:?} falls at order {p:.3}, not 2 (central differences)",
                case.name
            );
            for (k, &(filter, _, lo, hi)) in filters.iter().enumerate() {
                let p = order(&sizes, &errs[k]);
                eprintln!(
                    "{} {space:?} {filter:?}: mean {} order {p:.3}",
                    case.name,
                    sci(&errs[k])
                );
                assert!(
                    (lo..=hi).contains(&p),
                    "{} {space:?} {filter:?}: mean error {:?} at sizes {sizes:?} falls at order {p:.3}, outside {lo}..={hi}",
                    case.name,
                    errs[k]
                );
            }
        }
    }
}

/// Eq. 11 assumes |Pu| = |Pv| = s and Pu ⊥ Pv, with s the mean sqrt|Pu × Pv|. Where the
/// surface is not a square patch it differs from eq. 9 by the angle between the truth and
/// (-hu/s, -hv/s, 1) ([`analytic::eq11_departure`]), which the test computes from the
/// closed forms. Measured and predicted must agree per texel to within the two maps' own
/// errors (triangle inequality: |∠(t9, t11) - ∠(truth, e11)| <= ∠(t9, truth) +
/// ∠(t11, e11)), and those errors are small (central differences at 128 texels), so the
/// agreement is tight. Measured at 128: the square plane 0; strip and patch 7.0° mean,
/// 12.4° max; sphere (|v - 1/2| < 0.3) 5.3° / 25°; torus 3.6° / 8.9°.
#[test]
fn eq11_departs_from_eq9_as_the_square_patch_assumption_predicts() {
    let m = 256usize;
    for case in analytic::cases(16) {
        let s9 = scene_of(&case, Space::Tangent, MapKind::General, m as u32);
        let s11 = scene_of(&case, Space::Tangent, MapKind::Square, m as u32);
        let (m9, m11) = (build(&s9), build(&s11));
        let b = s9.bump.as_ref().unwrap();
        let scale = analytic::square_scale(&s9.surface, m).unwrap();
        assert!(
            (m11.square_scale - scale).abs() <= 1e-8 * scale,
            "{}: eq. 11's scale {} vs the mean sqrt|Pu × Pv| {scale}",
            case.name,
            m11.square_scale
        );
        let (mut meas, mut pred, mut own) = (Angles::default(), Angles::default(), 0f64);
        for k in 0..m * m {
            let (u, v) = texel_centre(m, k);
            if v < case.window[1][0] || v > case.window[1][1] {
                continue;
            }
            let h = &HeightField::Waves;
            let (t9, t11) = (
                DVec3::from(m9.normal[0].texels[k]),
                DVec3::from(m11.normal[0].texels[k]),
            );
            let truth = analytic::truth(&s9.surface, h, b, u, v).unwrap();
            let [hu, hv] = analytic::height_gradient(h, b, u, v).unwrap();
            let e11 = DVec3::new(-hu / scale, -hv / scale, 1.0);
            let (e9, e11) = (angle_deg(t9, truth.tangent), angle_deg(t11, e11));
            own = own.max(e9).max(e11);
            let (a, p) = (
                angle_deg(t9, t11),
                analytic::eq11_departure(&s9.surface, h, b, scale, u, v).unwrap(),
            );
            assert!(
                (a - p).abs() <= e9 + e11 + 1e-9,
                "{} texel ({u:.3}, {v:.3}): eq. 9 and eq. 11 differ by {a:.4}°, the assumption predicts {p:.4}° (the maps' own errors {e9:.2e}° and {e11:.2e}°)",
                case.name
            );
            meas.add(a);
            pred.add(p);
        }
        eprintln!(
            "{}: departure measured {:.3}° mean / {:.3}° max, predicted {:.3}° / {:.3}°, maps' own error <= {own:.3}°",
            case.name,
            meas.mean(),
            meas.max,
            pred.mean(),
            pred.max
        );
        assert!(
            own < 0.15,
            "{}: the maps err by up to {own}° at their texel centres",
            case.name
        );
        if case.name == "plane" {
            assert!(
                pred.max < 1e-9 && meas.max < 1e-6,
                "a square plane: eq. 11 must equal eq. 9 ({meas:?})"
            );
        } else {
            assert!(
                pred.mean() > 2.0 && meas.mean() > 2.0 && own * 20.0 < pred.mean(),
                "{}: a non-square surface must show eq. 11's error ({meas:?})",
                case.name
            );
        }
    }
}

/// The mip level a filter reads at `lod`, by the specification of each filter (nearest
/// and bilinear: the nearest level; trilinear: the finer of two and the next), and the
/// farthest distance in (u, v) from the fragment to the centre of any level-0 texel that
/// contributes: a level-L texel of width w = 2^L/m averages level-0 texels within
/// sqrt(2)(w - d)/2 of its centre; nearest reads the texel whose centre is within
/// sqrt(2) w/2, bilinear the four whose centres are within sqrt(2) w.
fn footprint(filter: Filter, lod: f64, m: usize) -> f64 {
    let top = m.trailing_zeros() as f64;
    let level = match filter {
        Filter::Nearest | Filter::Bilinear => lod.round().clamp(0.0, top),
        Filter::Trilinear => (lod.floor().clamp(0.0, top) + 1.0).min(top),
    };
    let w = level.exp2() / m as f64;
    let s2 = std::f64::consts::SQRT_2;
    match filter {
        Filter::Nearest => s2 * w,
        _ => 1.5 * s2 * w,
    }
}

/// The largest angular rate of the truth over the window, radians per unit of (u, v):
/// max sqrt(|∂n/∂u|² + |∂n/∂v|²) on a 256² grid, times 1.1 for what the grid misses
/// (the fastest field has 16 grid points per period, where a sampled maximum of a
/// smooth periodic function falls short by under 1 - cos(π/16) = 2 %).
fn max_rate(s: &Scene, window: [[f64; 2]; 2]) -> f64 {
    let b = s.bump.as_ref().unwrap();
    let h = &HeightField::Waves;
    let n = |u: f64, v: f64| {
        analytic::truth(&s.surface, h, b, u, v)
            .unwrap()
            .in_space(b.space)
    };
    let e = 1e-6;
    let mut g: f64 = 0.0;
    for i in 0..256 {
        for j in 0..256 {
            let u = window[0][0] + (window[0][1] - window[0][0]) * (i as f64 + 0.5) / 256.0;
            let v = window[1][0] + (window[1][1] - window[1][0]) * (j as f64 + 0.5) / 256.0;
            let du = (n(u + e, v) - n(u - e, v)) / (2.0 * e);
            let dv = (n(u, v + e) - n(u, v - e)) / (2.0 * e);
            g = g.max((du.length_squared() + dv.length_squared()).sqrt());
        }
    }
    1.1 * g
}

/// The largest second derivative of the exact tangent-space light vector, per component:
/// (|∂²/∂u²|, |∂²/∂u∂v|, |∂²/∂v²|), each times 1.25 for the 128² grid.
fn light_curvature(s: &Scene, window: [[f64; 2]; 2], l: DVec3) -> [f64; 3] {
    let lt = |u: f64, v: f64| {
        let f = analytic::exact_frame(&s.surface, u, v).unwrap();
        DVec3::new(l.dot(f.t), l.dot(f.b), l.dot(f.n))
    };
    let e = 1e-4;
    let mut m = [0.0f64; 3];
    for i in 0..128 {
        for j in 0..128 {
            let u = window[0][0] + (window[0][1] - window[0][0]) * (i as f64 + 0.5) / 128.0;
            let v = window[1][0] + (window[1][1] - window[1][0]) * (j as f64 + 0.5) / 128.0;
            let c = lt(u, v);
            let uu = (lt(u + e, v) - 2.0 * c + lt(u - e, v)) / (e * e);
            let vv = (lt(u, v + e) - 2.0 * c + lt(u, v - e)) / (e * e);
            let uv = (lt(u + e, v + e) - lt(u + e, v - e) - lt(u - e, v + e) + lt(u - e, v - e))
                / (4.0 * e * e);
            m[0] = m[0].max(uu.abs().max_element());
            m[1] = m[1].max(uv.abs().max_element());
            m[2] = m[2].max(vv.abs().max_element());
        }
    }
    m.map(|x| 1.25 * x)
}

/// The datapath bound of one pixel: the bit-true unit reads the fragment's texels and
/// fractions quantized (Model::quantize rounds to nearest and saturates), filters them
/// with its own roundings and normalizes. Against the f64 path on the exact inputs:
/// * texels: half an LSB, plus what saturation cuts off (a component of 1.0 does not fit
///   s8.7);
/// * fractions: at most one blend LSB (rounding, or saturation just below 1), which moves
///   each of the 2 (bilinear) or 3 (trilinear) lerps by one LSB times the spread of its
///   operands, no more than the spread S of the fetched texels;
/// * the filter's roundings and the normalizer (derived/mod.rs).
///
/// So the filtered vector is within δ = e_t + k·Δf·(S + 2 e_t) + e_f of the exact blend
/// per component, and |n_bit - n_f64| <= sqrt(3) E_norm + 2 sqrt(3) δ / |blend| =: D;
/// the angle is at most asin(D).
fn datapath_bound_deg(c: &Resolved, px: &analytic::Pixel) -> Option<f64> {
    let f = px.inputs.normal_map.as_ref()?;
    let t = &c.texture;
    let tf = t.texel;
    let half = 0.5 * tf.lsb();
    let texels = f.levels.iter().flat_map(|l| l.texels.iter());
    let (mut e_t, mut lo, mut hi) = (0.0f64, [f64::MAX; 3], [f64::MIN; 3]);
    for tx in texels {
        for k in 0..3 {
            let cut = (tx[k] - tx[k].clamp(tf.min_value(), tf.max_value())).abs();
            e_t = e_t.max(half + cut);
            lo[k] = lo[k].min(tx[k]);
            hi[k] = hi[k].max(tx[k]);
        }
    }
    let spread = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max) + 2.0 * e_t;
    let k = match t.filter {
        Filter::Nearest => 0.0,
        Filter::Bilinear => 2.0,
        Filter::Trilinear => 3.0,
    };
    let df = t.blend.lsb();
    let e_f = derived::filter_bound(t.filter, tf, t.filtered, c.interp.out);
    let delta = e_t + k * df * spread + e_f;
    let len = DVec3::from_array(derived::blend(f, t.filter)).length();
    let s3 = 3f64.sqrt();
    let d =
        s3 * derived::normalizer_bound(&c.normalizer) + derived::direction_bound(s3 * delta, len);
    (d < 1.0).then(|| d.asin().to_degrees())
}

/// Renders of every analytic surface, every filter, both spaces (eq. 9 maps, default
/// config, the `proposed` unit), pixel by pixel:
/// * the f64 path is within ε0 + G·R of the truth, where ε0 is the map's largest error
///   at its texel centres, G the truth's largest angular rate and R the filter's
///   footprint at the pixel's LOD ([`footprint`]): the filter returns a normalized convex
///   combination of texels, each within ε0 + G·R of the truth at the pixel, and a convex
///   combination of directions inside a cone (of half-angle under 90°) stays inside it;
/// * the bit-true unit is within [`datapath_bound_deg`] of the f64 path;
/// * (tangent space) the geometry stage's interpolated light vector, normalized, is within
///   2·sqrt(3)·E of the exact tangent-space light, E the linear-interpolation error over
///   a quad of size du × dv: (|L_uu| du² + 2|L_uv| du dv + |L_vv| dv²)/2 per component
///   (Taylor at the pixel, weighted by the barycentric weights).
///
/// Pixels whose footprint crosses the window's edge (the sphere's polar caps, the patch's
/// non-periodic ends in object space) or whose footprint bound exceeds 60° (silhouettes,
/// where high mip levels average normals of distant parts of the surface) are left out.
#[test]
fn renders_are_within_derived_bounds_of_the_truth() {
    let base = default_cfg();
    let m = 128usize;
    for case in analytic::cases(128) {
        for space in [Space::Tangent, Space::Object] {
            let s = scene_of(&case, space, MapKind::General, m as u32);
            let g = max_rate(&s, case.window);
            let mp = build(&s);
            let eps0 = texel_error(&s, &mp);
            let light = DVec3::from(s.light.direction).normalize();
            let curv = light_curvature(&s, case.window, light);
            let [nu, nv] = s.surface.tessellation;
            let (du, dv) = (1.0 / nu as f64, 1.0 / nv as f64);
            let lin = 0.5 * (curv[0] * du * du + 2.0 * curv[1] * du * dv + curv[2] * dv * dv);
            let l_bound = 2.0 * 3f64.sqrt() * lin;
            for filter in [Filter::Nearest, Filter::Bilinear, Filter::Trilinear] {
                let c = with_filter(&base, filter);
                let p = render::prepare_with_height(&s, &c, HeightField::Waves).unwrap();
                let px = analytic::pixels(&p, &HeightField::Waves, Unit::Proposed, 0).unwrap();
                let (mut n, mut worst_map, mut worst_dp, mut worst_l) = (0, 0.0f64, 0.0f64, 0.0f64);
                // Pixels left out, by reason: outside the window (the footprint crosses
                // its edge), a footprint bound too wide to mean anything, and a datapath
                // bound that reaches 1 (no angle to assert).
                let (mut outside, mut wide, mut no_dp) = (0usize, 0usize, 0usize);
                for q in &px {
                    let r = footprint(filter, q.lod, m);
                    let w = case.window;
                    let inside = |x: f64, [a, b]: [f64; 2]| {
                        (a == 0.0 && b == 1.0) || (x - r >= a && x + r <= b)
                    };
                    let bound = eps0 + (g * r).to_degrees();
                    if !inside(q.uv[0], w[0]) || !inside(q.uv[1], w[1]) {
                        outside += 1;
                        continue;
                    }
                    if bound > 60.0 {
                        wide += 1;
                        continue;
                    }
                    n += 1;
                    let e = q.map_deg();
                    worst_map = worst_map.max(e / bound);
                    assert!(
                        e <= bound,
                        "{} {space:?} {filter:?}: pixel {} at uv {:?}, lod {:.2}: f64 path {e:.3}° from the truth, over the footprint bound {bound:.3}°",
                        case.name,
                        q.index,
                        q.uv,
                        q.lod
                    );
                    let db = datapath_bound_deg(&c, q);
                    if db.is_none() {
                        no_dp += 1;
                    }
                    if let Some(db) = db {
                        let e = q.datapath_deg();
                        worst_dp = worst_dp.max(e / db);
                        assert!(
                            e <= db,
                            "{} {space:?} {filter:?}: pixel {}: bit-true {e:.4}° from the f64 path, over the derived {db:.4}°",
                            case.name,
                            q.index
                        );
                    }
                    if space == Space::Tangent {
                        let ins = &q.inputs;
                        let l = ins.l.map(DVec3::from_array);
                        let li =
                            (l[0] + ins.w1 * (l[1] - l[0]) + ins.w2 * (l[2] - l[0])).normalize();
                        let f = analytic::exact_frame(&s.surface, q.uv[0], q.uv[1]).unwrap();
                        let exact = DVec3::new(light.dot(f.t), light.dot(f.b), light.dot(f.n));
                        let e = (li - exact).length();
                        worst_l = worst_l.max(e / l_bound.max(1e-300));
                        assert!(
                            e <= l_bound + 1e-12,
                            "{} {filter:?}: pixel {}: tangent-space L {li} vs exact {exact}: {e:e} > interpolation bound {l_bound:e}",
                            case.name,
                            q.index
                        );
                    }
                }
                assert_eq!(n + outside + wide, px.len());
                // Every checked pixel had a datapath bound, and the footprint bound is
                // too wide on at most an eighth of the window (measured: at most 839 of
                // 7,784, the torus with trilinear filtering, where LOD spreads the
                // footprint over the tube's curvature; none on the plane, strip, patch).
                assert_eq!(
                    no_dp, 0,
                    "{} {space:?} {filter:?}: {no_dp} pixels without a datapath bound",
                    case.name
                );
                assert!(
                    wide * 8 <= n + wide,
                    "{} {space:?} {filter:?}: {wide} of {} pixels in the window left out for a bound over 60°",
                    case.name,
                    n + wide
                );
                assert!(
                    n * 2 >= px.len(),
                    "{} {space:?} {filter:?}: only {n} of {} pixels checked",
                    case.name,
                    px.len()
                );
                eprintln!(
                    "{} {space:?} {filter:?}: {n} pixels; worst map/bound {worst_map:.2}, datapath/bound {worst_dp:.2}, L/bound {worst_l:.2}; left out: {outside} outside the window, {wide} with a bound over 60°, {no_dp} without a datapath bound",
                    case.name
                );
            }
        }
    }
}
