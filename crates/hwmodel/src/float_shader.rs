//! An f32 glam shader of the same mathematics: the speed baseline the bit-true model is
//! measured against, and the "float shader" reading in speed-versus-fidelity tables.

use crate::config::{Filter, Resolved};
use crate::reference::{exponent_of, RealSource};
use crate::units::{read_inputs, Tri, Unit};
use glam::{Vec2, Vec3};

/// One fragment, decoded once to f32.
#[derive(Debug, Clone)]
pub struct FloatFragment {
    w1: f32,
    w2: f32,
    n: [Vec3; 3],
    l: [Vec3; 3],
    h: Option<[Vec3; 3]>,
    ka: Vec3,
    kd: Vec3,
    ks: Vec3,
    exponent: f32,
    bump: bool,
    texels: Vec<[Vec3; 4]>,
    grads: Vec<[Vec2; 4]>,
    fu: [f32; 2],
    fv: [f32; 2],
    lod: f32,
    pu: [Vec3; 3],
    pv: [Vec3; 3],
    filter: Filter,
    unit: Unit,
    scale: f32,
}

fn v3(t: &Tri<f64>) -> [Vec3; 3] {
    std::array::from_fn(|i| Vec3::new(t[i][0] as f32, t[i][1] as f32, t[i][2] as f32))
}

/// Decode raw input codes once, outside the timed loop.
pub fn prepare(cfg: &Resolved, unit: Unit, raws: &[i128]) -> FloatFragment {
    let f = read_inputs(&mut RealSource::new(raws), cfg, unit);
    let rgb = |a: [f64; 3]| Vec3::new(a[0] as f32, a[1] as f32, a[2] as f32);
    let corners = |t: &[[f64; 3]]| -> [Vec3; 4] {
        std::array::from_fn(|i| {
            let x = t.get(i).or(t.first()).copied().unwrap_or([0.0; 3]);
            rgb(x)
        })
    };
    let mut fu = [0.0; 2];
    let mut fv = [0.0; 2];
    let mut texels = Vec::new();
    let mut grads = Vec::new();
    let mut lod = 0.0;
    if let Some(m) = &f.normal_map {
        for (i, lv) in m.levels.iter().enumerate() {
            texels.push(corners(&lv.texels));
            fu[i] = lv.fu.unwrap_or(0.0) as f32;
            fv[i] = lv.fv.unwrap_or(0.0) as f32;
        }
        lod = m.lod.unwrap_or(0.0) as f32;
    }
    if let Some(g) = &f.gradient {
        for (i, lv) in g.levels.iter().enumerate() {
            grads.push(std::array::from_fn(|k| {
                let x = lv
                    .texels
                    .get(k)
                    .or(lv.texels.first())
                    .copied()
                    .unwrap_or([0.0; 2]);
                Vec2::new(x[0] as f32, x[1] as f32)
            }));
            fu[i] = lv.fu.unwrap_or(0.0) as f32;
            fv[i] = lv.fv.unwrap_or(0.0) as f32;
        }
        lod = g.lod.unwrap_or(0.0) as f32;
    }
    // `texel = "filtered"`: the texture unit's value, read as one nearest texel.
    let mut filter = cfg.texture.filter;
    if let Some(n) = f.filtered_normal {
        texels.push([rgb(n); 4]);
        filter = Filter::Nearest;
    }
    if let Some([u, v]) = f.filtered_gradient {
        grads.push([Vec2::new(u as f32, v as f32); 4]);
        filter = Filter::Nearest;
    }
    FloatFragment {
        w1: f.w1 as f32,
        w2: f.w2 as f32,
        n: v3(&f.n),
        l: v3(&f.l),
        h: f.h.as_ref().map(v3),
        ka: rgb(f.ka),
        kd: rgb(f.kd),
        ks: rgb(f.ks.unwrap_or([0.0; 3])),
        exponent: f.exponent.map(|e| exponent_of(cfg, e)).unwrap_or(0.0) as f32,
        bump: f.bump.unwrap_or(0.0) != 0.0,
        texels,
        grads,
        fu,
        fv,
        lod,
        pu: f.pu.as_ref().map(v3).unwrap_or([Vec3::ZERO; 3]),
        pv: f.pv.as_ref().map(v3).unwrap_or([Vec3::ZERO; 3]),
        filter,
        unit,
        scale: (cfg.combine.out.fmt.frac() as f32).exp2(),
    }
}

fn interp<
    T: Copy + std::ops::Sub<Output = T> + std::ops::Add<Output = T> + std::ops::Mul<f32, Output = T>,
>(
    a: &[T; 3],
    w1: f32,
    w2: f32,
) -> T {
    a[0] + (a[1] - a[0]) * w1 + (a[2] - a[0]) * w2
}

fn filter<
    T: Copy + std::ops::Sub<Output = T> + std::ops::Add<Output = T> + std::ops::Mul<f32, Output = T>,
>(
    levels: &[[T; 4]],
    fu: [f32; 2],
    fv: [f32; 2],
    lod: f32,
    kind: Filter,
) -> T {
    let lerp = |a: T, b: T, f: f32| a + (b - a) * f;
    let bil = |l: usize| {
        let t = &levels[l];
        lerp(lerp(t[0], t[1], fu[l]), lerp(t[2], t[3], fu[l]), fv[l])
    };
    match kind {
        Filter::Nearest => levels[0][0],
        Filter::Bilinear => bil(0),
        Filter::Trilinear => lerp(bil(0), bil(1), lod),
    }
}

/// Shade one fragment in f32; returns the output codes as f32.
#[inline]
pub fn shade(f: &FloatFragment) -> [f32; 3] {
    let mut n = interp(&f.n, f.w1, f.w2);
    match f.unit {
        Unit::Phong => {}
        Unit::Proposed => {
            if f.bump {
                n = filter(&f.texels, f.fu, f.fv, f.lod, f.filter);
            }
        }
        Unit::Classic => {
            let pu = interp(&f.pu, f.w1, f.w2);
            let pv = interp(&f.pv, f.w1, f.w2);
            let g = filter(&f.grads, f.fu, f.fv, f.lod, f.filter);
            n = n + n.cross(pv) * g.x + pu.cross(n) * g.y;
        }
    }
    let n = n.normalize_or_zero();
    let l = interp(&f.l, f.w1, f.w2).normalize_or_zero();
    let diffuse = n.dot(l).clamp(0.0, 1.0);
    let spec = match &f.h {
        Some(h) => n
            .dot(interp(h, f.w1, f.w2).normalize_or_zero())
            .clamp(0.0, 1.0)
            .powf(f.exponent),
        None => 0.0,
    };
    let c = f.ka + f.kd * diffuse + f.ks * spec;
    let max = f.scale - 1.0;
    let q = |x: f32| (x * f.scale).round().clamp(0.0, max);
    [q(c.x), q(c.y), q(c.z)]
}
