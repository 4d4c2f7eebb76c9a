//! Parametric surfaces P(u, v) over the unit square, with their derivatives Pu, Pv and the
//! tangent frame the paper uses: N = Pu × Pv / |Pu × Pv|, T = Pu / |Pu|, B = N × T.
//! This is the vertex processor's work, in f64; it is not bit-true hardware.

use crate::format::{Surface, SurfaceKind};
use glam::{DMat3, DVec3};
use std::f64::consts::PI;

#[derive(Debug, Clone, Copy)]
pub struct Frame {
    pub p: DVec3,
    pub pu: DVec3,
    pub pv: DVec3,
    pub n: DVec3,
    pub t: DVec3,
    pub b: DVec3,
}

pub struct Geometry<'a> {
    pub s: &'a Surface,
    rot: DMat3,
}

impl<'a> Geometry<'a> {
    pub fn new(s: &'a Surface) -> Self {
        let rot = DMat3::from_rotation_y(s.rotate_deg[1].to_radians())
            * DMat3::from_rotation_x(s.rotate_deg[0].to_radians());
        Geometry { s, rot }
    }

    fn local(&self, u: f64, v: f64) -> DVec3 {
        let s = self.s;
        match s.kind {
            SurfaceKind::Plane => DVec3::new((u - 0.5) * s.size[0], (v - 0.5) * s.size[1], 0.0),
            SurfaceKind::Patch => {
                let x = (u - 0.5) * s.size[0];
                DVec3::new(x, (v - 0.5) * s.size[1], s.bend * (PI * u).sin())
            }
            SurfaceKind::Sphere => {
                // v from the south pole (0) to the north pole (1); u around.
                let (th, ph) = (2.0 * PI * u, PI * (v - 0.5));
                s.radius * DVec3::new(ph.cos() * th.cos(), ph.cos() * th.sin(), ph.sin())
            }
            SurfaceKind::Torus => {
                let (th, ph) = (2.0 * PI * u, 2.0 * PI * v);
                let r = s.major_radius + s.minor_radius * ph.cos();
                DVec3::new(r * th.cos(), r * th.sin(), s.minor_radius * ph.sin())
            }
            SurfaceKind::Revolution => {
                let (r, z) = profile_at(&s.profile, v);
                let th = 2.0 * PI * u;
                DVec3::new(r * th.cos(), r * th.sin(), z)
            }
        }
    }

    /// P, Pu, Pv (central differences, exact to ~1e-10 for these smooth surfaces) and the
    /// TBN frame at (u, v).
    pub fn frame(&self, u: f64, v: f64) -> Frame {
        let h = 1e-6;
        let p = self.rot * self.local(u, v);
        let pu = self.rot * (self.local(u + h, v) - self.local(u - h, v)) / (2.0 * h);
        let pv = self.rot * (self.local(u, v + h) - self.local(u, v - h)) / (2.0 * h);
        let n = pu.cross(pv).normalize_or_zero();
        let t = pu.normalize_or_zero();
        let b = n.cross(t);
        Frame { p, pu, pv, n, t, b }
    }
}

/// The profile curve at parameter v: piecewise linear in arc length between the points,
/// smoothed by a Catmull-Rom spline so the normals vary continuously.
fn profile_at(pts: &[[f64; 2]], v: f64) -> (f64, f64) {
    let n = pts.len() - 1;
    let x = v.clamp(0.0, 1.0) * n as f64;
    let i = (x.floor() as usize).min(n - 1);
    let t = x - i as f64;
    let p = |k: isize| {
        let k = k.clamp(0, n as isize) as usize;
        pts[k]
    };
    let (p0, p1, p2, p3) = (
        p(i as isize - 1),
        p(i as isize),
        p(i as isize + 1),
        p(i as isize + 2),
    );
    let cr = |a: f64, b: f64, c: f64, d: f64| {
        0.5 * ((2.0 * b)
            + (-a + c) * t
            + (2.0 * a - 5.0 * b + 4.0 * c - d) * t * t
            + (-a + 3.0 * b - 3.0 * c + d) * t * t * t)
    };
    (
        cr(p0[0], p1[0], p2[0], p3[0]).max(1e-6),
        cr(p0[1], p1[1], p2[1], p3[1]),
    )
}

/// A tessellated surface: a (nu+1) × (nv+1) vertex grid with two triangles per quad.
pub struct Mesh {
    pub uv: Vec<[f64; 2]>,
    pub frames: Vec<Frame>,
    pub triangles: Vec<[usize; 3]>,
}

impl Mesh {
    /// Texture coordinates at barycentric weights `b` of triangle `t`.
    pub fn uv_at(&self, t: [usize; 3], b: [f64; 3]) -> [f64; 2] {
        let mut u = [0.0; 2];
        for (w, &vi) in b.iter().zip(&t) {
            u[0] += w * self.uv[vi][0];
            u[1] += w * self.uv[vi][1];
        }
        u
    }
}

pub fn tessellate(g: &Geometry) -> Mesh {
    let [nu, nv] = g.s.tessellation;
    let (nu, nv) = (nu as usize, nv as usize);
    let mut uv = Vec::new();
    let mut frames = Vec::new();
    for j in 0..=nv {
        for i in 0..=nu {
            let (u, v) = (i as f64 / nu as f64, j as f64 / nv as f64);
            // Keep sphere poles off the singular point, where Pu vanishes.
            let v_eval = if g.s.kind == SurfaceKind::Sphere {
                v.clamp(1e-4, 1.0 - 1e-4)
            } else {
                v
            };
            uv.push([u, v]);
            frames.push(g.frame(u, v_eval));
        }
    }
    let idx = |i: usize, j: usize| j * (nu + 1) + i;
    let mut triangles = Vec::new();
    for j in 0..nv {
        for i in 0..nu {
            let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i, j + 1), idx(i + 1, j + 1));
            triangles.push([a, b, d]);
            triangles.push([a, d, c]);
        }
    }
    Mesh {
        uv,
        frames,
        triangles,
    }
}

/// The distance from `p` to triangle `abc` (closest point by Voronoi region, after
/// Ericson, Real-Time Collision Detection §5.1.5).
pub fn point_triangle_distance(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return ap.length();
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return bp.length();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return (p - (a + ab * (d1 / (d1 - d3)))).length();
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return cp.length();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return (p - (a + ac * (d2 / (d2 - d6)))).length();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (p - (b + (c - b) * w)).length();
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    (p - (a + ab * v + ac * w)).length()
}
