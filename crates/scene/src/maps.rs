//! Normal-map precomputation (the paper's eq. 9 and eq. 11; README "Scenes and rendered
//! images"), the gradient map the
//! classic unit reads, their box-filtered mip chains, and the texel fetch a fragment
//! issues (nearest, bilinear or trilinear).

use crate::format::{Bump, MapKind, Space};
use crate::height::HeightField;
use crate::surface::Geometry;
use glam::DVec3;
use hwmodel::config::Filter;
use hwmodel::vectors::{Fetch, Level};

#[derive(Debug, Clone)]
pub struct MipLevel<const C: usize> {
    pub size: usize,
    pub texels: Vec<[f64; C]>,
}

impl<const C: usize> MipLevel<C> {
    fn texel(&self, x: i64, y: i64) -> [f64; C] {
        let n = self.size as i64;
        self.texels[(y.rem_euclid(n) * n + x.rem_euclid(n)) as usize]
    }
    fn down(&self) -> MipLevel<C> {
        let s = (self.size / 2).max(1);
        let texels = (0..s * s)
            .map(|k| {
                let (x, y) = ((k % s) as i64 * 2, (k / s) as i64 * 2);
                let q = [
                    self.texel(x, y),
                    self.texel(x + 1, y),
                    self.texel(x, y + 1),
                    self.texel(x + 1, y + 1),
                ];
                std::array::from_fn(|c| q.iter().map(|t| t[c]).sum::<f64>() / 4.0)
            })
            .collect();
        MipLevel { size: s, texels }
    }
}

pub type Chain<const C: usize> = Vec<MipLevel<C>>;

fn chain<const C: usize>(level0: MipLevel<C>) -> Chain<C> {
    let mut c = vec![level0];
    while c.last().expect("level 0").size > 1 {
        let next = c.last().expect("a level").down();
        c.push(next);
    }
    c
}

/// Height-field derivatives (k·Fu, k·Fv) per unit of the surface parameters u and v.
pub fn gradient(h: &HeightField, b: &Bump, u: f64, v: f64) -> (f64, f64) {
    let d = 1.0 / b.map_size as f64;
    let f = |u: f64, v: f64| h.at(u * b.repeat[0], v * b.repeat[1]);
    let fu = (f(u + d, v) - f(u - d, v)) / (2.0 * d);
    let fv = (f(u, v + d) - f(u, v - d)) / (2.0 * d);
    (b.k * fu, b.k * fv)
}

/// Eq. 9: the perturbed normal in tangent space from the surface's Pu and Pv.
pub fn eq9(fu: f64, fv: f64, pu: DVec3, pv: DVec3, t: DVec3, bt: DVec3) -> DVec3 {
    DVec3::new(
        -fu * bt.dot(pv),
        fu * t.dot(pv) - fv * pu.length(),
        pu.cross(pv).length(),
    )
}

/// Eq. 11: the square-patch map, |Pu| = |Pv| = scale and Pu ⊥ Pv.
pub fn eq11(fu: f64, fv: f64, scale: f64) -> DVec3 {
    DVec3::new(-fu / scale, -fv / scale, 1.0)
}

pub struct Maps {
    pub size: usize,
    /// Level 0 is unit length; higher levels are box averages, not renormalized (the
    /// pixel unit renormalizes every filtered texel).
    pub normal: Chain<3>,
    /// Classic unit: (k·Fu, k·Fv) × `gradient_scale`, so the texels fill their format.
    pub gradient: Chain<2>,
    pub gradient_scale: f64,
    /// The |Pu| = |Pv| that eq. 11 assumes (the mean sqrt|Pu × Pv| of the surface).
    pub square_scale: f64,
}

/// Build every map of a bumped surface. `gradient_max` is the largest value the classic
/// unit's gradient texel format holds.
pub fn build(g: &Geometry, h: &HeightField, b: &Bump, gradient_max: f64) -> Maps {
    let m = b.map_size as usize;
    // Each texel's surface frame, computed once: eq. 11's scale needs all of them first.
    let texels: Vec<(f64, f64, crate::surface::Frame)> = (0..m * m)
        .map(|k| {
            let (u, v) = (
                ((k % m) as f64 + 0.5) / m as f64,
                ((k / m) as f64 + 0.5) / m as f64,
            );
            (u, v, g.frame(u, v))
        })
        .collect();
    let square_scale = texels
        .iter()
        .map(|(_, _, f)| f.pu.cross(f.pv).length().sqrt())
        .sum::<f64>()
        / (m * m) as f64;
    let mut normal = Vec::with_capacity(m * m);
    let mut grad = Vec::with_capacity(m * m);
    for &(u, v, f) in &texels {
        let (fu, fv) = gradient(h, b, u, v);
        let nt = match b.map {
            MapKind::General => eq9(fu, fv, f.pu, f.pv, f.t, f.b),
            MapKind::Square => eq11(fu, fv, square_scale),
        }
        .normalize_or_zero();
        let n = match b.space {
            Space::Tangent => nt,
            Space::Object => (nt.x * f.t + nt.y * f.b + nt.z * f.n).normalize_or_zero(),
        };
        normal.push(n.to_array());
        grad.push([fu, fv]);
    }
    let gmax = grad
        .iter()
        .flat_map(|g| g.iter().map(|x| x.abs()))
        .fold(0.0, f64::max);
    let gradient_scale = if gmax > 0.0 {
        0.9 * gradient_max / gmax
    } else {
        1.0
    };
    for g in &mut grad {
        *g = [g[0] * gradient_scale, g[1] * gradient_scale];
    }
    Maps {
        size: m,
        normal: chain(MipLevel {
            size: m,
            texels: normal,
        }),
        gradient: chain(MipLevel {
            size: m,
            texels: grad,
        }),
        gradient_scale,
        square_scale,
    }
}

/// The texel fetch for one fragment at (u, v) with level of detail `lod` (log2 of texels
/// per pixel at level 0): the texels, blend fractions and LOD fraction the unit reads.
pub fn fetch<const C: usize>(
    c: &Chain<C>,
    u: f64,
    v: f64,
    lod: f64,
    filter: Filter,
) -> Fetch<f64, C> {
    let top = c.len() - 1;
    let level_of = |l: f64| (l.max(0.0) as usize).min(top);
    let bilinear = |l: usize| {
        let lv = &c[l];
        let (x, y) = (u * lv.size as f64 - 0.5, v * lv.size as f64 - 0.5);
        let (x0, y0) = (x.floor(), y.floor());
        let (xi, yi) = (x0 as i64, y0 as i64);
        Level {
            texels: vec![
                lv.texel(xi, yi),
                lv.texel(xi + 1, yi),
                lv.texel(xi, yi + 1),
                lv.texel(xi + 1, yi + 1),
            ],
            fu: Some(x - x0),
            fv: Some(y - y0),
        }
    };
    match filter {
        Filter::Nearest => {
            let lv = &c[level_of(lod.round())];
            let (x, y) = (
                (u * lv.size as f64).floor() as i64,
                (v * lv.size as f64).floor() as i64,
            );
            Fetch {
                levels: vec![Level {
                    texels: vec![lv.texel(x, y)],
                    fu: None,
                    fv: None,
                }],
                lod: None,
            }
        }
        Filter::Bilinear => Fetch {
            levels: vec![bilinear(level_of(lod.round()))],
            lod: None,
        },
        Filter::Trilinear => {
            let l0 = level_of(lod.floor());
            let frac = if lod <= 0.0 || l0 == top {
                0.0
            } else {
                (lod - l0 as f64).clamp(0.0, 1.0)
            };
            Fetch {
                levels: vec![bilinear(l0), bilinear((l0 + 1).min(top))],
                lod: Some(frac),
            }
        }
    }
}
