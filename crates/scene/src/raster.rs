//! Camera, projection and rasterization: barycentric weights with a top-left fill rule and
//! a depth test, then, per covered pixel, the exact inputs each unit's datapath reads.

use crate::format::{LightKind, Projection, Scene, SceneError, Space};
use crate::maps::{self, Maps};
use crate::surface::Mesh;
use glam::{DMat3, DMat4, DVec3, DVec4};
use hwmodel::config::{Resolved, SpecularMethod};
use hwmodel::units::{FragmentInputs, Unit};
use hwmodel::vectors::zero_fragment;

/// A covered pixel: its triangle and perspective-correct barycentric weights.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    pub tri: u32,
    pub b: [f64; 3],
    /// Level of detail: log2 of level-0 texels per pixel.
    pub lod: f64,
}

/// Per-vertex vectors of one frame (the light has moved).
pub struct VertexData {
    pub l: Vec<DVec3>,
    pub h: Vec<DVec3>,
}

pub struct Raster {
    pub width: usize,
    pub height: usize,
    pub samples: Vec<Option<Sample>>,
}

fn view_proj(s: &Scene) -> DMat4 {
    let c = &s.camera;
    let view = DMat4::look_at_rh(c.eye.into(), c.target.into(), c.up.into());
    let aspect = s.image.width as f64 / s.image.height as f64;
    let proj = match c.projection {
        Projection::Perspective => {
            DMat4::perspective_rh(c.fov_deg.to_radians(), aspect, 0.05, 100.0)
        }
        Projection::Orthographic => {
            let (h, w) = (c.height / 2.0, c.height / 2.0 * aspect);
            DMat4::orthographic_rh(-w, w, -h, h, 0.05, 100.0)
        }
    };
    proj * view
}

/// Sub-pixel precision of the rasterizer: screen coordinates are snapped to 1/256 pixel
/// so that edge functions are exact integers, and two triangles sharing an edge see
/// exactly opposite values (no cracks, no double coverage).
const SUBPIXEL: f64 = 256.0;

fn snap(p: [f64; 2]) -> [i64; 2] {
    [
        (p[0] * SUBPIXEL).round() as i64,
        (p[1] * SUBPIXEL).round() as i64,
    ]
}

fn edge_i(a: [i64; 2], b: [i64; 2], p: [i64; 2]) -> i64 {
    (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
}

fn edge(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
}

/// An edge owns the pixels exactly on it when it is a top or left edge; the predicate is
/// antisymmetric in (a, b), so of two triangles sharing an edge exactly one owns it.
fn top_left(a: [i64; 2], b: [i64; 2]) -> bool {
    (a[1] == b[1] && b[0] < a[0]) || b[1] < a[1]
}

/// Rasterize the mesh: one sample per pixel centre, nearest surface wins.
pub fn rasterize(s: &Scene, mesh: &Mesh, map_size: f64) -> Raster {
    let (w, h) = (s.image.width as usize, s.image.height as usize);
    let vp = view_proj(s);
    let eye = DVec3::from(s.camera.eye);
    let ortho_view = (eye - DVec3::from(s.camera.target)).normalize();
    // Screen position, 1/w and depth of every vertex.
    let proj: Vec<([f64; 2], f64, f64)> = mesh
        .frames
        .iter()
        .map(|f| {
            let c = vp * DVec4::new(f.p.x, f.p.y, f.p.z, 1.0);
            let iw = 1.0 / c.w;
            let (x, y) = (c.x * iw, c.y * iw);
            (
                [(x + 1.0) * 0.5 * w as f64, (1.0 - y) * 0.5 * h as f64],
                iw,
                c.z * iw,
            )
        })
        .collect();
    let mut depth = vec![f64::INFINITY; w * h];
    let mut samples: Vec<Option<Sample>> = vec![None; w * h];
    for (ti, t) in mesh.triangles.iter().enumerate() {
        let (p0, p1, p2) = (&mesh.frames[t[0]], &mesh.frames[t[1]], &mesh.frames[t[2]]);
        // Back faces (and degenerate triangles) are culled.
        let face = (p1.p - p0.p).cross(p2.p - p0.p);
        let mean_n = p0.n + p1.n + p2.n;
        if face.length() < 1e-14 || mean_n.length() < 1e-12 {
            continue;
        }
        let face = if face.dot(mean_n) < 0.0 { -face } else { face };
        let to_eye = match s.camera.projection {
            Projection::Perspective => eye - p0.p,
            Projection::Orthographic => ortho_view,
        };
        if face.dot(to_eye) <= 0.0 {
            continue;
        }
        let v = [proj[t[0]], proj[t[1]], proj[t[2]]];
        if v.iter()
            .any(|(_, iw, z)| *iw <= 0.0 || !(0.0..=1.0).contains(z))
        {
            continue;
        }
        let mut idx = [0usize, 1, 2];
        let si = [snap(v[0].0), snap(v[1].0), snap(v[2].0)];
        let area_i = edge_i(si[0], si[1], si[2]);
        if area_i == 0 {
            continue;
        }
        if area_i < 0 {
            idx = [0, 2, 1];
        }
        let qi = [si[idx[0]], si[idx[1]], si[idx[2]]];
        let q = qi.map(|p| [p[0] as f64 / SUBPIXEL, p[1] as f64 / SUBPIXEL]);
        let area = edge(q[0], q[1], q[2]);
        let xmin = q
            .iter()
            .map(|p| p[0])
            .fold(f64::INFINITY, f64::min)
            .floor()
            .max(0.0) as usize;
        let xmax = (q
            .iter()
            .map(|p| p[0])
            .fold(f64::NEG_INFINITY, f64::max)
            .ceil() as usize)
            .min(w);
        let ymin = q
            .iter()
            .map(|p| p[1])
            .fold(f64::INFINITY, f64::min)
            .floor()
            .max(0.0) as usize;
        let ymax = (q
            .iter()
            .map(|p| p[1])
            .fold(f64::NEG_INFINITY, f64::max)
            .ceil() as usize)
            .min(h);
        let owns = [
            top_left(qi[1], qi[2]),
            top_left(qi[2], qi[0]),
            top_left(qi[0], qi[1]),
        ];
        // Perspective-correct weights of the original vertex order at a screen point.
        let bary = |px: f64, py: f64| -> [f64; 3] {
            let p = [px, py];
            let l = [
                edge(q[1], q[2], p) / area,
                edge(q[2], q[0], p) / area,
                edge(q[0], q[1], p) / area,
            ];
            let mut b = [0.0; 3];
            let mut sum = 0.0;
            for k in 0..3 {
                let x = l[k] * v[idx[k]].1;
                b[idx[k]] = x;
                sum += x;
            }
            b.map(|x| x / sum)
        };
        let uv = |b: [f64; 3]| mesh.uv_at(*t, b);
        for y in ymin..ymax {
            for x in xmin..xmax {
                let p = [x as f64 + 0.5, y as f64 + 0.5];
                let pi = snap(p);
                let ei = [
                    edge_i(qi[1], qi[2], pi),
                    edge_i(qi[2], qi[0], pi),
                    edge_i(qi[0], qi[1], pi),
                ];
                if (0..3).any(|k| ei[k] < 0 || (ei[k] == 0 && !owns[k])) {
                    continue;
                }
                let l = ei.map(|x| x as f64 / (area * SUBPIXEL * SUBPIXEL));
                let z = l[0] * v[idx[0]].2 + l[1] * v[idx[1]].2 + l[2] * v[idx[2]].2;
                let k = y * w + x;
                if z >= depth[k] {
                    continue;
                }
                depth[k] = z;
                let b = bary(p[0], p[1]);
                let (u0, ux, uy) = (
                    uv(b),
                    uv(bary(p[0] + 1.0, p[1])),
                    uv(bary(p[0], p[1] + 1.0)),
                );
                let dx = ((ux[0] - u0[0]).powi(2) + (ux[1] - u0[1]).powi(2)).sqrt();
                let dy = ((uy[0] - u0[0]).powi(2) + (uy[1] - u0[1]).powi(2)).sqrt();
                let lod = (dx.max(dy) * map_size).max(1e-12).log2();
                samples[k] = Some(Sample {
                    tri: ti as u32,
                    b,
                    lod,
                });
            }
        }
    }
    Raster {
        width: w,
        height: h,
        samples,
    }
}

/// The light's rotation about the camera's up axis at frame `frame` (it orbits the target).
fn light_rotation(s: &Scene, frame: u32) -> DMat3 {
    let frames = s.image.frames.max(1);
    let angle = if frames > 1 {
        s.light.orbit_deg.to_radians() * frame as f64 / (frames - 1) as f64
    } else {
        0.0
    };
    DMat3::from_axis_angle(DVec3::from(s.camera.up).normalize(), angle)
}

/// A point light's position at frame `frame`.
pub fn light_position(s: &Scene, frame: u32) -> DVec3 {
    let target = DVec3::from(s.camera.target);
    target + light_rotation(s, frame) * (DVec3::from(s.light.position) - target)
}

/// The light and half-way vectors at every vertex for frame `frame`.
pub fn vertex_data(s: &Scene, mesh: &Mesh, frame: u32) -> VertexData {
    let c = &s.camera;
    let rot = light_rotation(s, frame);
    let eye = DVec3::from(c.eye);
    let target = DVec3::from(c.target);
    let light = light_position(s, frame);
    let (mut l, mut h) = (Vec::new(), Vec::new());
    for f in &mesh.frames {
        let lv = match s.light.kind {
            LightKind::Directional => rot * DVec3::from(s.light.direction),
            LightKind::Point => light - f.p,
        }
        .normalize_or_zero();
        let vv = match c.projection {
            Projection::Perspective => eye - f.p,
            Projection::Orthographic => eye - target,
        }
        .normalize_or_zero();
        l.push(lv);
        h.push((lv + vv).normalize_or_zero());
    }
    VertexData { l, h }
}

/// The exponent input the config's specular block reads for exponent n.
pub fn exponent_input(cfg: &Resolved, n: f64) -> Result<Option<f64>, SceneError> {
    let Some(sp) = &cfg.specular else {
        return Ok(None);
    };
    if n > sp.max_exponent as f64 {
        return Err(SceneError::ExponentTooLarge {
            n,
            max: sp.max_exponent,
        });
    }
    Ok(Some(match sp.method {
        SpecularMethod::Squaring => {
            let k = n.log2();
            if (k - k.round()).abs() > 1e-9 {
                return Err(SceneError::NotPowerOfTwo { n });
            }
            k.round()
        }
        SpecularMethod::Logexp => n,
    }))
}

/// Everything constant over a render that the per-fragment inputs need.
pub struct Inputs<'a> {
    pub scene: &'a Scene,
    pub cfg: &'a Resolved,
    pub mesh: &'a Mesh,
    pub maps: Option<&'a Maps>,
    pub exponent: Option<f64>,
    /// The all-zero fragment of the first unit asked for, which every fragment starts
    /// from (reading it takes a walk over the config's input list).
    pub zero: std::sync::OnceLock<(Unit, FragmentInputs<f64>)>,
}

fn tri3(v: [DVec3; 3]) -> [[f64; 3]; 3] {
    v.map(|x| x.to_array())
}

impl Inputs<'_> {
    /// The exact (unquantized) inputs of `unit` at one sample.
    pub fn fragment(&self, unit: Unit, vd: &VertexData, s: &Sample) -> FragmentInputs<f64> {
        let t = self.mesh.triangles[s.tri as usize];
        let fr = t.map(|i| self.mesh.frames[i]);
        let zero = self
            .zero
            .get_or_init(|| (unit, zero_fragment(self.cfg, unit)));
        let mut f = if zero.0 == unit {
            zero.1.clone()
        } else {
            zero_fragment(self.cfg, unit)
        };
        f.w1 = s.b[1];
        f.w2 = s.b[2];
        let m = &self.scene.material;
        f.ka = m.ka;
        f.kd = m.kd;
        if f.ks.is_some() {
            f.ks = Some(m.ks);
        }
        f.exponent = self.exponent;
        let l = t.map(|i| vd.l[i]);
        let h = t.map(|i| vd.h[i]);
        let bump = self.scene.bump.as_ref().zip(self.maps);
        let tangent =
            unit == Unit::Proposed && bump.is_some_and(|(b, _)| b.space == Space::Tangent);
        if tangent {
            // The geometry stage moves L and H into each vertex's tangent frame.
            let to_t =
                |v: DVec3, k: usize| DVec3::new(v.dot(fr[k].t), v.dot(fr[k].b), v.dot(fr[k].n));
            f.n = [[0.0, 0.0, 1.0]; 3];
            f.l = tri3([to_t(l[0], 0), to_t(l[1], 1), to_t(l[2], 2)]);
            if f.h.is_some() {
                f.h = Some(tri3([to_t(h[0], 0), to_t(h[1], 1), to_t(h[2], 2)]));
            }
        } else {
            f.n = tri3(fr.map(|x| x.n));
            f.l = tri3(l);
            if f.h.is_some() {
                f.h = Some(tri3(h));
            }
        }
        let uv = self.mesh.uv_at(t, s.b);
        let filter = self.cfg.texture.filter;
        match unit {
            Unit::Proposed => match bump {
                Some((_, mp)) => {
                    f.bump = Some(1.0);
                    f.normal_map = Some(maps::fetch(&mp.normal, uv[0], uv[1], s.lod, filter));
                }
                None => {
                    // No bump: the unit runs in Phong mode; the fetch is unused.
                    f.bump = Some(0.0);
                }
            },
            Unit::Classic => {
                if let Some((_, mp)) = bump {
                    // Blinn: N' = N + Fu (N x Pv) + Fv (Pu x N), with Pu, Pv divided by
                    // |Pu x Pv| (N is unit length) and by the gradient texels' scale.
                    let scale =
                        |k: usize| 1.0 / (fr[k].pu.cross(fr[k].pv).length() * mp.gradient_scale);
                    f.pu = Some(tri3([0, 1, 2].map(|k| fr[k].pu * scale(k))));
                    f.pv = Some(tri3([0, 1, 2].map(|k| fr[k].pv * scale(k))));
                    f.gradient = Some(maps::fetch(&mp.gradient, uv[0], uv[1], s.lod, filter));
                }
            }
            Unit::Phong => {}
        }
        f
    }
}
