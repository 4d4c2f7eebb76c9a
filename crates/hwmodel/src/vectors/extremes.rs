//! The extremes set: the labelled vectors at the edges of every input's range.

use super::*;

/// One labelled extreme vector.
#[derive(Debug, Clone)]
pub struct Extreme {
    pub label: String,
    pub raws: Vec<i128>,
}

/// The extremes set: zero-length and near-zero interpolated vectors, grazing light,
/// N·H → 1 at the largest exponent, texels at ±1, and every input at the end of its range.
pub fn extremes(model: &Model) -> Vec<Extreme> {
    let cfg = model.cfg;
    let unit = model.unit;
    let mut out = Vec::new();
    let z = DVec3::Z.to_array();
    let x = DVec3::X.to_array();
    let base = |bump: f64| {
        let mut f = zero_fragment(cfg, unit);
        f.n = [z; 3];
        f.l = [z; 3];
        if f.h.is_some() {
            f.h = Some([z; 3]);
        }
        f.ka = [0.1; 3];
        f.kd = [0.7; 3];
        if f.ks.is_some() {
            f.ks = Some([0.3; 3]);
        }
        if let Some(sp) = &cfg.specular {
            f.exponent = Some(match sp.method {
                SpecularMethod::Squaring => sp.max_exponent.trailing_zeros() as f64,
                SpecularMethod::Logexp => sp.max_exponent as f64,
            });
        }
        if f.bump.is_some() {
            f.bump = Some(bump);
            if let Some(nm) = &mut f.normal_map {
                for lv in &mut nm.levels {
                    lv.texels.iter_mut().for_each(|t| *t = z);
                }
            }
        }
        if f.pu.is_some() {
            f.pu = Some([x; 3]);
            f.pv = Some([DVec3::Y.to_array(); 3]);
        }
        f
    };
    let bumps: &[f64] = if unit == Unit::Proposed {
        &[0.0, 1.0]
    } else {
        &[0.0]
    };
    let vfmt = cfg.interp.vertex;
    let ulp = vfmt.lsb();
    for &bump in bumps {
        let tag = |s: &str| {
            if unit == Unit::Proposed {
                format!("{s}/bump={bump}")
            } else {
                s.to_string()
            }
        };
        let mut push = |label: String, f: FragmentInputs<f64>| {
            out.push(Extreme {
                label,
                raws: model.quantize(&f),
            })
        };
        // Opposite vertex vectors cancel at w1 = 1/2: a zero-length interpolated vector.
        let v = [0.6, -0.48, 0.64];
        let nv = [-0.6, 0.48, -0.64];
        let nv_eps = [-0.6 + ulp, 0.48, -0.64];
        for (which, name) in [(0, "n"), (1, "l"), (2, "h")] {
            for (opp, kind) in [(nv, "zero_length"), (nv_eps, "near_zero")] {
                let mut f = base(bump);
                f.w1 = 0.5;
                let tri = [v, opp, v];
                match which {
                    0 => f.n = tri,
                    1 => f.l = tri,
                    _ if f.h.is_some() => f.h = Some(tri),
                    _ => continue,
                }
                push(tag(&format!("{kind}_{name}")), f);
            }
        }
        // Grazing light: N·L = 0 exactly, and one LSB either side.
        for (dz, name) in [
            (0.0, "grazing_light"),
            (ulp, "grazing_light_above"),
            (-ulp, "grazing_light_below"),
        ] {
            let mut f = base(bump);
            f.l = [[1.0 - ulp, 0.0, dz]; 3];
            push(tag(name), f);
        }
        // N·H = 1 at the largest exponent, and just below it.
        for (hx, name) in [
            (0.0, "nh_one_max_exponent"),
            (4.0 * ulp, "nh_near_one_max_exponent"),
        ] {
            let mut f = base(bump);
            if f.h.is_some() {
                f.h = Some([[hx, 0.0, 1.0 - ulp]; 3]);
                push(tag(name), f);
            }
        }
        // Weights at the triangle's corners and outside it (saturating interpolation).
        for (w1, w2, name) in [
            (1.0, 0.0, "weight_w1_one"),
            (0.0, 1.0, "weight_w2_one"),
            (1.0, 1.0, "weights_sum_two"),
        ] {
            let mut f = base(bump);
            f.w1 = w1;
            f.w2 = w2;
            f.n = [z, x, DVec3::Y.to_array()];
            push(tag(name), f);
        }
        // Texels at +1 and -1.
        if let Some(nm) = base(bump).normal_map {
            let tfmt = cfg.texture.texel;
            for (val, name) in [
                (tfmt.max_value(), "texels_plus_one"),
                (tfmt.min_value(), "texels_minus_one"),
            ] {
                let mut f = base(bump);
                let mut m = nm.clone();
                for lv in &mut m.levels {
                    lv.texels.iter_mut().for_each(|t| *t = [val; 3]);
                    lv.fu = lv.fu.map(|_| 0.5);
                    lv.fv = lv.fv.map(|_| 0.5);
                }
                f.normal_map = Some(m);
                push(tag(name), f);
            }
        }
    }
    // Every input at its largest, its smallest, and zero; alternating ends.
    let n = model.ports.inputs.len();
    let pick = |k: usize| -> Vec<i128> {
        model
            .ports
            .inputs
            .iter()
            .enumerate()
            .map(|(i, (_, f))| match k {
                0 => f.max_raw(),
                1 => f.min_raw(),
                2 => 0,
                3 => {
                    if i % 2 == 0 {
                        f.max_raw()
                    } else {
                        f.min_raw()
                    }
                }
                _ => {
                    if i % 2 == 1 {
                        f.max_raw()
                    } else {
                        f.min_raw()
                    }
                }
            })
            .collect()
    };
    for (k, label) in [
        "all_inputs_max",
        "all_inputs_min",
        "all_inputs_zero",
        "alternating_max_min",
        "alternating_min_max",
    ]
    .iter()
    .enumerate()
    {
        let raws = pick(k);
        debug_assert_eq!(raws.len(), n);
        out.push(Extreme {
            label: label.to_string(),
            raws,
        });
    }
    out
}
