//! The f64 reference: the same mathematics as the units with no quantization, written
//! independently with glam so that it tests the datapath's mathematics rather than
//! repeating it. It reads the same (quantized) input codes the bit-true unit reads.

use crate::blocks::Fetch;
use crate::config::{Filter, Resolved, SpecularMethod};
use crate::datapath::InputSource;
use crate::fixed::{quantize_f64, Format};
use crate::units::{read_inputs, FragmentInputs, Tri, Unit};
use glam::DVec3;

/// Reads raw input codes as reals.
pub struct RealSource<'a> {
    raws: &'a [i128],
    next: usize,
}

impl<'a> RealSource<'a> {
    pub fn new(raws: &'a [i128]) -> Self {
        RealSource { raws, next: 0 }
    }
}

impl InputSource for RealSource<'_> {
    type Sig = f64;
    fn input(&mut self, _name: std::fmt::Arguments, fmt: Format) -> f64 {
        let raw = self.raws.get(self.next).copied().unwrap_or(0);
        self.next += 1;
        fmt.to_f64(raw)
    }
}

/// The reference result for one fragment.
#[derive(Debug, Clone, Copy)]
pub struct Shaded {
    /// `ka + kd·diffuse + ks·specular` per channel, before clamping.
    pub colour: [f64; 3],
    /// The unit-length shading normal (zero for a zero-length input).
    pub normal: DVec3,
    pub diffuse: f64,
    pub specular: f64,
}

fn interp(t: &Tri<f64>, w1: f64, w2: f64) -> DVec3 {
    let v = |i: usize| DVec3::from_array(t[i]);
    v(0) + w1 * (v(1) - v(0)) + w2 * (v(2) - v(0))
}

fn lerp(a: f64, b: f64, f: f64) -> f64 {
    a + f * (b - a)
}

fn filter<const C: usize>(x: &Fetch<f64, C>, filter: Filter) -> [f64; C] {
    let bilinear = |l: usize| -> [f64; C] {
        let lv = &x.levels[l];
        let (fu, fv) = (lv.fu.unwrap_or(0.0), lv.fv.unwrap_or(0.0));
        let t = &lv.texels;
        std::array::from_fn(|c| lerp(lerp(t[0][c], t[1][c], fu), lerp(t[2][c], t[3][c], fu), fv))
    };
    match filter {
        Filter::Nearest => x.levels[0].texels[0],
        Filter::Bilinear => bilinear(0),
        Filter::Trilinear => {
            let (a, b) = (bilinear(0), bilinear(1));
            let lod = x.lod.unwrap_or(0.0);
            std::array::from_fn(|c| lerp(a[c], b[c], lod))
        }
    }
}

/// The exponent n a fragment asks for.
pub fn exponent_of(cfg: &Resolved, e: f64) -> f64 {
    match cfg.specular.as_ref().map(|s| (s.method, s.max_exponent)) {
        Some((SpecularMethod::Squaring, max)) => (e.min(max.trailing_zeros() as f64)).exp2(),
        Some((SpecularMethod::Logexp, _)) => e,
        None => 0.0,
    }
}

pub fn shade_inputs(cfg: &Resolved, unit: Unit, ins: &FragmentInputs<f64>) -> Shaded {
    let (w1, w2) = (ins.w1, ins.w2);
    let mut n = interp(&ins.n, w1, w2);
    match unit {
        Unit::Phong => {}
        Unit::Proposed => {
            if ins.bump.unwrap_or(0.0) != 0.0 {
                // `texel = "filtered"`: the texture unit filtered it (its error is upstream).
                let t = match ins.filtered_normal {
                    Some(t) => t,
                    None => filter(
                        ins.normal_map.as_ref().expect("normal map"),
                        cfg.texture.filter,
                    ),
                };
                n = DVec3::from_array(t);
            }
        }
        Unit::Classic => {
            let pu = interp(ins.pu.as_ref().expect("pu"), w1, w2);
            let pv = interp(ins.pv.as_ref().expect("pv"), w1, w2);
            let [fu, fv] = match ins.filtered_gradient {
                Some(g) => g,
                None => filter(ins.gradient.as_ref().expect("gradient"), cfg.texture.filter),
            };
            n = n + fu * n.cross(pv) + fv * pu.cross(n);
        }
    }
    let n = n.normalize_or_zero();
    let l = interp(&ins.l, w1, w2).normalize_or_zero();
    let diffuse = n.dot(l).clamp(0.0, 1.0);
    let specular = match (&ins.h, ins.exponent) {
        (Some(h), Some(e)) => {
            let h = interp(h, w1, w2).normalize_or_zero();
            n.dot(h).clamp(0.0, 1.0).powf(exponent_of(cfg, e))
        }
        _ => 0.0,
    };
    let ks = ins.ks.unwrap_or([0.0; 3]);
    let colour = std::array::from_fn(|c| ins.ka[c] + ins.kd[c] * diffuse + ks[c] * specular);
    Shaded {
        colour,
        normal: n,
        diffuse,
        specular,
    }
}

/// Shade one vector of raw input codes.
pub fn shade(cfg: &Resolved, unit: Unit, raws: &[i128]) -> Shaded {
    let ins = read_inputs(&mut RealSource::new(raws), cfg, unit);
    shade_inputs(cfg, unit, &ins)
}

/// The output codes an exact unit would produce: the reference colour through the
/// config's output quantizer.
pub fn output_codes(cfg: &Resolved, s: &Shaded) -> [i128; 3] {
    let q = cfg.combine.out;
    std::array::from_fn(|c| quantize_f64(s.colour[c], q.fmt, q.quant, q.overflow))
}
