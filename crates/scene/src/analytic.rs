//! Analytic ground truth for the scene pipeline: the exact perturbed normal of a surface
//! whose parameterization and height field both have closed forms, computed with no map,
//! no finite difference and no tessellation, to check [`crate::maps`] (eq. 9, eq. 11, mip
//! chains, fetch), [`crate::surface`] (P, Pu, Pv, T, B, N) and the rasterizer's
//! per-fragment inputs against mathematics rather than against each other.
//!
//! The truth is Blinn's normal (paper eq. 4), the quantity eq. 9, eq. 11 and the classic
//! unit all approximate: the displaced surface P + h·N has derivatives Pu + hu·N and
//! Pv + hv·N (dropping the h·Nu, h·Nv terms, as Blinn does), whose cross product is
//! `Pu × Pv + hu (N × Pv) + hv (Pu × N)` with N the unit normal. Its tangent-space
//! coordinates are its dot products with T = Pu/|Pu|, B = N × T and N.
//!
//! Used by `tests/analytic.rs` and by `examples/analytic_report.rs`, which writes
//! `reports/analytic-normals.md`.

use crate::format::{Bump, LightKind, Space, Surface, SurfaceKind};
use crate::height::HeightField;
use crate::maps::{self, Maps};
use crate::raster::{self, Inputs};
use crate::render::Prepared;
use glam::{DMat3, DVec3};
use hwmodel::config::Resolved;
use hwmodel::reference;
use hwmodel::units::{FragmentInputs, Unit};
use hwmodel::vectors::{zero_fragment, Model};
use rayon::prelude::*;
use std::f64::consts::PI;

/// The exact point, derivatives and tangent frame at (u, v).
#[derive(Debug, Clone, Copy)]
pub struct ExactFrame {
    pub p: DVec3,
    pub pu: DVec3,
    pub pv: DVec3,
    pub n: DVec3,
    pub t: DVec3,
    pub b: DVec3,
}

/// P, Pu and Pv of `s` at (u, v), differentiated by hand, then rotated about x and then y
/// as the scene format says. `None` for a surface of revolution (its profile is a spline).
pub fn exact_frame(s: &Surface, u: f64, v: f64) -> Option<ExactFrame> {
    let (p, pu, pv) = match s.kind {
        SurfaceKind::Plane => (
            DVec3::new((u - 0.5) * s.size[0], (v - 0.5) * s.size[1], 0.0),
            DVec3::new(s.size[0], 0.0, 0.0),
            DVec3::new(0.0, s.size[1], 0.0),
        ),
        SurfaceKind::Patch => (
            DVec3::new(
                (u - 0.5) * s.size[0],
                (v - 0.5) * s.size[1],
                s.bend * (PI * u).sin(),
            ),
            DVec3::new(s.size[0], 0.0, s.bend * PI * (PI * u).cos()),
            DVec3::new(0.0, s.size[1], 0.0),
        ),
        SurfaceKind::Sphere => {
            // θ = 2πu around the axis, φ = π(v - 1/2) the latitude.
            let (th, ph) = (2.0 * PI * u, PI * (v - 0.5));
            let r = s.radius;
            (
                r * DVec3::new(ph.cos() * th.cos(), ph.cos() * th.sin(), ph.sin()),
                2.0 * PI * r * ph.cos() * DVec3::new(-th.sin(), th.cos(), 0.0),
                PI * r * DVec3::new(-ph.sin() * th.cos(), -ph.sin() * th.sin(), ph.cos()),
            )
        }
        SurfaceKind::Torus => {
            let (th, ph) = (2.0 * PI * u, 2.0 * PI * v);
            let (big, small) = (s.major_radius, s.minor_radius);
            let r = big + small * ph.cos();
            (
                DVec3::new(r * th.cos(), r * th.sin(), small * ph.sin()),
                2.0 * PI * r * DVec3::new(-th.sin(), th.cos(), 0.0),
                2.0 * PI * small * DVec3::new(-ph.sin() * th.cos(), -ph.sin() * th.sin(), ph.cos()),
            )
        }
        SurfaceKind::Revolution => return None,
    };
    let rot = DMat3::from_rotation_y(s.rotate_deg[1].to_radians())
        * DMat3::from_rotation_x(s.rotate_deg[0].to_radians());
    let (p, pu, pv) = (rot * p, rot * pu, rot * pv);
    let n = pu.cross(pv).normalize();
    let t = pu.normalize();
    Some(ExactFrame {
        p,
        pu,
        pv,
        n,
        t,
        b: n.cross(t),
    })
}

/// (∂F/∂s, ∂F/∂t) in closed form, for the fields that have one: [`HeightField::Waves`]
/// everywhere, [`HeightField::Dimples`] everywhere (its second derivative jumps at each
/// dimple's rim). `None` for bricks, noise and images.
pub fn field_gradient(h: &HeightField, s: f64, t: f64) -> Option<[f64; 2]> {
    let (s, t) = (s.rem_euclid(1.0), t.rem_euclid(1.0));
    match h {
        HeightField::Waves => {
            let tau = 2.0 * PI;
            Some([
                PI * (tau * s).cos() * (tau * t).sin(),
                PI * (tau * s).sin() * (tau * t).cos(),
            ])
        }
        HeightField::Dimples => {
            // F = 1 - (1 - d²)² inside a dimple of radius 0.38 (d² = (x² + y²) / 0.38²,
            // x = frac(4s) - 1/2), 1 outside: dF/ds = 2 (1 - d²) · 2x · 4 / 0.38².
            let (n, r) = (4.0, 0.38);
            let (x, y) = ((s * n).fract() - 0.5, (t * n).fract() - 0.5);
            let d2 = (x * x + y * y) / (r * r);
            if d2 < 1.0 {
                let g = 2.0 * (1.0 - d2) * 2.0 * n / (r * r);
                Some([g * x, g * y])
            } else {
                Some([0.0, 0.0])
            }
        }
        _ => None,
    }
}

/// (hu, hv): the derivatives of the bump height h = k·F(repeat_u·u, repeat_v·v) with
/// respect to the surface parameters.
pub fn height_gradient(h: &HeightField, b: &Bump, u: f64, v: f64) -> Option<[f64; 2]> {
    let g = field_gradient(h, u * b.repeat[0], v * b.repeat[1])?;
    Some([b.k * b.repeat[0] * g[0], b.k * b.repeat[1] * g[1]])
}

/// Blinn's perturbed unit normal at (u, v), in world and in tangent coordinates.
#[derive(Debug, Clone, Copy)]
pub struct Truth {
    pub world: DVec3,
    pub tangent: DVec3,
    pub frame: ExactFrame,
}

impl Truth {
    /// The truth in the space a bump's map is stored in.
    pub fn in_space(&self, space: Space) -> DVec3 {
        match space {
            Space::Tangent => self.tangent,
            Space::Object => self.world,
        }
    }
}

pub fn truth(s: &Surface, h: &HeightField, b: &Bump, u: f64, v: f64) -> Option<Truth> {
    let f = exact_frame(s, u, v)?;
    let [hu, hv] = height_gradient(h, b, u, v)?;
    let w = (f.pu.cross(f.pv) + hu * f.n.cross(f.pv) + hv * f.pu.cross(f.n)).normalize();
    Some(Truth {
        world: w,
        tangent: DVec3::new(w.dot(f.t), w.dot(f.b), w.dot(f.n)),
        frame: f,
    })
}

/// The angle between two directions in degrees, accurate for tiny angles (atan2 of the
/// cross and dot products). A zero vector is 180° from anything, so it can never pass
/// for a small error.
pub fn angle_deg(a: DVec3, b: DVec3) -> f64 {
    if a.length_squared() == 0.0 || b.length_squared() == 0.0 {
        return 180.0;
    }
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

/// Mean, RMS and maximum of a set of angles (degrees).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Angles {
    pub n: u64,
    pub sum: f64,
    pub sum2: f64,
    pub max: f64,
}

impl Angles {
    pub fn add(&mut self, a: f64) {
        self.n += 1;
        self.sum += a;
        self.sum2 += a * a;
        self.max = self.max.max(a);
    }
    pub fn mean(&self) -> f64 {
        self.sum / self.n.max(1) as f64
    }
    pub fn rms(&self) -> f64 {
        (self.sum2 / self.n.max(1) as f64).sqrt()
    }
}

impl FromIterator<f64> for Angles {
    fn from_iter<I: IntoIterator<Item = f64>>(it: I) -> Self {
        let mut a = Angles::default();
        for x in it {
            a.add(x);
        }
        a
    }
}

/// `n` points of the R2 low-discrepancy sequence (Roberts 2018) in the window
/// `u` × `v`: deterministic, and even enough that a mean over them converges like the
/// integral.
pub fn sample_points(n: usize, u: [f64; 2], v: [f64; 2]) -> Vec<[f64; 2]> {
    let g = 1.324_717_957_244_746_f64; // the plastic number, x³ = x + 1
    let (a1, a2) = (1.0 / g, 1.0 / (g * g));
    (0..n)
        .map(|i| {
            let (x, y) = ((0.5 + a1 * i as f64).fract(), (0.5 + a2 * i as f64).fract());
            [u[0] + x * (u[1] - u[0]), v[0] + y * (v[1] - v[0])]
        })
        .collect()
}

/// The f64 path's shading normal for a fragment at (u, v) with level of detail `lod`:
/// the texel fetch with the config's filter ([`maps::fetch`]), then the f64 reference's
/// filter and normalization ([`reference::shade_inputs`]), no quantization anywhere.
pub fn f64_normal(cfg: &Resolved, m: &Maps, u: f64, v: f64, lod: f64) -> DVec3 {
    let mut f = zero_fragment(cfg, Unit::Proposed);
    f.bump = Some(1.0);
    f.normal_map = Some(maps::fetch(&m.normal, u, v, lod, cfg.texture.filter));
    reference::shade_inputs(cfg, Unit::Proposed, &f).normal
}

/// Map and filter error: the f64 path at each point (fixed `lod`) against the truth in
/// the map's space. `None` if the surface or the field has no closed form.
pub fn map_error(
    cfg: &Resolved,
    m: &Maps,
    s: &Surface,
    h: &HeightField,
    b: &Bump,
    lod: f64,
    points: &[[f64; 2]],
) -> Option<Angles> {
    let angles = points
        .par_iter()
        .map(|&[u, v]| {
            let want = truth(s, h, b, u, v)?.in_space(b.space);
            Some(angle_deg(f64_normal(cfg, m, u, v, lod), want))
        })
        .collect::<Option<Vec<f64>>>()?;
    Some(angles.into_iter().collect())
}

/// The departure of eq. 11 from the truth that the square-patch assumption predicts at
/// (u, v): eq. 11 is `(-hu/s, -hv/s, 1)` with one scale s for both directions, so it
/// differs from the true tangent-space normal wherever |Pu| ≠ s, |Pv| ≠ s or Pu is not
/// perpendicular to Pv. For orthogonal Pu, Pv the truth is `(-hu/|Pu|, -hv/|Pv|, 1)`
/// (normalized), so for small slopes the departure is about
/// `|(hu (1/s - 1/|Pu|), hv (1/s - 1/|Pv|))|` radians ([`eq11_departure_first_order`]).
/// Degrees; `None` without closed forms.
pub fn eq11_departure(
    s: &Surface,
    h: &HeightField,
    b: &Bump,
    scale: f64,
    u: f64,
    v: f64,
) -> Option<f64> {
    let t = truth(s, h, b, u, v)?;
    let [hu, hv] = height_gradient(h, b, u, v)?;
    Some(angle_deg(
        t.tangent,
        DVec3::new(-hu / scale, -hv / scale, 1.0),
    ))
}

/// The small-slope form of [`eq11_departure`], in degrees (orthogonal Pu, Pv).
pub fn eq11_departure_first_order(
    s: &Surface,
    h: &HeightField,
    b: &Bump,
    scale: f64,
    u: f64,
    v: f64,
) -> Option<f64> {
    let f = exact_frame(s, u, v)?;
    let [hu, hv] = height_gradient(h, b, u, v)?;
    let (a, c) = (
        hu * (1.0 / scale - 1.0 / f.pu.length()),
        hv * (1.0 / scale - 1.0 / f.pv.length()),
    );
    Some(a.hypot(c).to_degrees())
}

/// The scale eq. 11 assumes for |Pu| = |Pv| over an m × m map: the mean of
/// sqrt|Pu × Pv| over the texel centres, from the exact derivatives.
pub fn square_scale(s: &Surface, m: usize) -> Option<f64> {
    let mut sum = 0.0;
    for k in 0..m * m {
        let (u, v) = (
            ((k % m) as f64 + 0.5) / m as f64,
            ((k / m) as f64 + 0.5) / m as f64,
        );
        let f = exact_frame(s, u, v)?;
        sum += f.pu.cross(f.pv).length().sqrt();
    }
    Some(sum / (m * m) as f64)
}

/// One covered pixel of a render, read three ways.
#[derive(Debug, Clone)]
pub struct Pixel {
    pub index: usize,
    pub uv: [f64; 2],
    pub lod: f64,
    /// Blinn's normal at the pixel's (u, v), in the space the unit's normal lives in.
    pub exact: DVec3,
    /// The f64 reference on the pixel's exact inputs (map, fetch, filter, normalize).
    pub reference: DVec3,
    /// The bit-true unit on the same inputs quantized to their formats.
    pub bit_true: DVec3,
    /// Diffuse N·L of the reference, and of the truth with the exact light direction.
    pub diffuse_reference: f64,
    pub diffuse_exact: f64,
    /// The exact (unquantized) inputs, for bounds that depend on them.
    pub inputs: FragmentInputs<f64>,
}

impl Pixel {
    /// f64 path against the truth: what the map, the filter and the geometry stage lose.
    pub fn map_deg(&self) -> f64 {
        angle_deg(self.reference, self.exact)
    }
    /// Bit-true against f64: what the quantized inputs and the datapath lose.
    pub fn datapath_deg(&self) -> f64 {
        angle_deg(self.bit_true, self.reference)
    }
    pub fn total_deg(&self) -> f64 {
        angle_deg(self.bit_true, self.exact)
    }
}

/// Every covered pixel of frame `frame` of a prepared scene with an analytic surface and
/// field, for the `proposed` unit (truth in the map's space) or `classic` (world space).
/// `None` for a scene without a bump, or whose surface or field has no closed form.
pub fn pixels(p: &Prepared, h: &HeightField, unit: Unit, frame: u32) -> Option<Vec<Pixel>> {
    let b = p.scene.bump.as_ref()?;
    truth(&p.scene.surface, h, b, 0.5, 0.5)?;
    let space = match unit {
        Unit::Proposed => b.space,
        _ => Space::Object,
    };
    let vd = raster::vertex_data(p.scene, &p.mesh, frame);
    let inp: Inputs = p.inputs();
    let light = raster::light_position(p.scene, frame);
    // A directional light turns with the frame as a point light does about the target:
    // its direction is light_position(target + d) - target.
    let directional = {
        let target = DVec3::from(p.scene.camera.target);
        let mut sc = p.scene.clone();
        sc.light.position = (target + DVec3::from(p.scene.light.direction)).to_array();
        raster::light_position(&sc, frame) - target
    };
    let covered: Vec<(usize, raster::Sample)> = p
        .raster
        .samples
        .iter()
        .enumerate()
        .filter_map(|(k, s)| s.as_ref().map(|s| (k, *s)))
        .collect();
    covered
        .par_iter()
        .map_init(
            || Model::new(p.cfg, unit),
            |model, &(index, s)| {
                let t = p.mesh.triangles[s.tri as usize];
                let uv = p.mesh.uv_at(t, s.b);
                let tr = truth(&p.scene.surface, h, b, uv[0], uv[1])?;
                let ins = inp.fragment(unit, &vd, &s);
                let r = reference::shade_inputs(p.cfg, unit, &ins);
                let raws = model.quantize(&ins);
                let bit_true = DVec3::from(model.eval_normal(&raws));
                let l = match p.scene.light.kind {
                    LightKind::Point => light - tr.frame.p,
                    LightKind::Directional => directional,
                }
                .normalize();
                Some(Pixel {
                    index,
                    uv,
                    lod: s.lod,
                    exact: tr.in_space(space),
                    reference: r.normal,
                    bit_true,
                    diffuse_reference: r.diffuse,
                    diffuse_exact: tr.world.dot(l).clamp(0.0, 1.0),
                    inputs: ins,
                })
            },
        )
        .collect()
}

/// One scene of the analytic suite: a closed-form surface under the [`HeightField::Waves`]
/// field, and the window of (u, v) where its exact normal is smooth and periodic (the
/// sphere's poles, where Pu vanishes, are left out).
#[derive(Debug, Clone)]
pub struct Case {
    pub name: &'static str,
    pub what: &'static str,
    /// Scene TOML; `[bump]` names `dimples` (any parsed kind will do) and the suite
    /// substitutes [`HeightField::Waves`] via [`crate::render::prepare_with_height`].
    pub text: String,
    pub window: [[f64; 2]; 2],
}

fn scene_text(camera: &str, surface: &str, k: f64, repeat: [f64; 2], size: u32) -> String {
    format!(
        r#"description = "analytic ground truth"
[image]
width = {size}
height = {size}
{camera}
{surface}
[material]
ka = [0.05, 0.05, 0.05]
kd = [0.8, 0.8, 0.8]
ks = [0.3, 0.3, 0.3]
exponent = 8
[light]
kind = "directional"
direction = [-0.4, -0.5, 0.75]
[bump]
height = "dimples"
k = {k}
repeat = [{}, {}]
map_size = 64
filter = "nearest"
"#,
        repeat[0], repeat[1]
    )
}

/// The suite: a square plane (where eq. 11 is exact), a non-square plane, a bent
/// non-square patch, a sphere and a torus. Slopes |∇h|/|P_u| are about 0.2 to 0.35
/// (11° to 19° of tilt). `image` is the side of the rendered image in pixels.
pub fn cases(image: u32) -> Vec<Case> {
    let ortho = |h: f64| {
        format!(
            "[camera]\nprojection = \"orthographic\"\neye = [0.0, 0.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\nheight = {h}"
        )
    };
    let persp = "[camera]\nprojection = \"perspective\"\neye = [0.0, -3.4, 1.2]\ntarget = [0.0, 0.0, 0.0]\nup = [0.0, 0.0, 1.0]\nfov_deg = 42";
    let full = [[0.0, 1.0], [0.0, 1.0]];
    vec![
        Case {
            name: "plane",
            what: "square plane 2 × 2: |Pu| = |Pv|, Pu ⊥ Pv, so eq. 11 is exact",
            text: scene_text(
                &ortho(2.2),
                "[surface]\nkind = \"plane\"\nsize = [2.0, 2.0]\ntessellation = [4, 4]",
                0.08,
                [2.0, 2.0],
                image,
            ),
            window: full,
        },
        Case {
            name: "strip",
            what: "flat non-square plane 4 × 1: |Pu| = 4 |Pv|",
            text: scene_text(
                &ortho(1.2),
                "[surface]\nkind = \"plane\"\nsize = [4.0, 1.0]\ntessellation = [8, 2]",
                0.08,
                [4.0, 1.0],
                image,
            ),
            window: full,
        },
        Case {
            name: "patch",
            what: "bent non-square patch 4 × 1, bend 0.5: |Pu| varies with u",
            text: scene_text(
                &ortho(1.2),
                "[surface]\nkind = \"patch\"\nsize = [4.0, 1.0]\nbend = 0.5\ntessellation = [32, 8]",
                0.08,
                [4.0, 1.0],
                image,
            ),
            // The world normal at u = 0 and u = 1 differs (the bend), so the object-space
            // map does not wrap there.
            window: [[0.05, 0.95], [0.0, 1.0]],
        },
        Case {
            name: "sphere",
            what: "unit sphere: |Pu| = 2π cos φ, |Pv| = π",
            text: scene_text(
                persp,
                "[surface]\nkind = \"sphere\"\nradius = 1.0\ntessellation = [64, 32]",
                0.1,
                [4.0, 2.0],
                image,
            ),
            window: [[0.0, 1.0], [0.2, 0.8]],
        },
        Case {
            name: "torus",
            what: "torus R = 1, r = 0.38: |Pu| = 2π (R + r cos φ), |Pv| = 2π r",
            text: scene_text(
                persp,
                "[surface]\nkind = \"torus\"\nmajor_radius = 1.0\nminor_radius = 0.38\ntessellation = [96, 32]",
                0.05,
                [8.0, 3.0],
                image,
            ),
            window: full,
        },
    ]
}
