//! Error bounds derived from a block's formats and its method's mathematics, never from
//! the contents of the model's tables (those are checked against f64 separately, entry by
//! entry, in `methods_vs_reference.rs`). Shared by `methods_vs_reference.rs` and by
//! `crates/scene/tests/analytic.rs` (included there by path).
//!
//! Notation: r(q) is the largest error of one requantization by q: 1/2 LSB for the
//! rounding modes, 1 LSB for the two truncations (one-sided, but below 1 LSB).
//! All bounds are absolute unless named relative.
#![allow(dead_code)]

use hwmodel::blocks::Fetch;
use hwmodel::config::{Filter, NormalizerParams, RsqrtMethod, SpecularMethod, SpecularParams};
use hwmodel::datapath::Quantizer;
use hwmodel::fixed::{Format, Quant};
use std::f64::consts::LN_2;

/// One requantization's largest error in LSBs of its target.
pub fn round_lsb(q: Quant) -> f64 {
    if matches!(q, Quant::Trn | Quant::TrnZero) {
        1.0
    } else {
        0.5
    }
}

/// One requantization's largest error, absolute.
pub fn r(q: Quantizer) -> f64 {
    round_lsb(q.quant) * q.fmt.lsb()
}

/// The error of requantizing a value with `from` fraction bits into `q`: zero when `q`
/// keeps at least as many fraction bits (and the value is in range).
pub fn r_from(from: Format, q: Quantizer) -> f64 {
    if q.fmt.frac() >= from.frac() {
        0.0
    } else {
        r(q)
    }
}

/// Relative error bound of the normalizer's rsqrt(m), m in [1/4, 1), from the method,
/// `lut_bits` (n = 2^lut_bits segments of [0, 1), of which [1/4, 1) is used),
/// `interp_bits`, the Newton steps and the rsqrt format. Derivation:
///
/// * Newton seed: the entry for segment a (m in [a/n, (a+1)/n), a >= n/4) is
///   1/sqrt(mid), mid = (a + 1/2)/n, rounded to the rsqrt format. Its relative error at m
///   is |sqrt(m/mid) - 1| + r·sqrt(m). With x = (1/2)/(a + 1/2) <= 2/(n+2):
///   at the top of the segment sqrt(1 + x) - 1 <= x/2 <= 1/(n+2); at the bottom
///   1 - sqrt(1 - x) = x/(1 + sqrt(1 - x)) <= x/(2 - x) <= 1/(n+1). So
///   e0 <= 1/(n+1) + r.
/// * One Newton step y' = y(3 - m y²)/2 on y = (1 + e)/sqrt(m) gives exactly
///   (1 - 3e²/2 - e³/2)/sqrt(m). Its roundings: y² (r), m·y² (m r + r <= 2r), halved
///   (r), so 3/2 - m y²/2 is off by r, and y·u adds |y|·r + r; times sqrt(m) (relative,
///   |y| sqrt(m) = 1 + e, sqrt(m) <= 1): (2 + |e|) r. So e' <= 3e²/2 + |e|³/2 + (2 + |e|) r.
/// * Linear: y = base[a] - drop[a]·d with base[a] = Q(f(a/n)), drop[a] = base[a] -
///   base[a+1], f = 1/sqrt, d the `interp_bits` bits below the address (the exact
///   position t in the segment truncated: 0 <= t - d < 2^-ib). So y is the chord between
///   the rounded end points at d: within r of the exact chord at d; the exact chord moves
///   by (f(a/n) - f((a+1)/n))(t - d) <= h·max|f'|·2^-ib = 4h·2^-ib (h = 1/n,
///   |f'| = m^-1.5/2 <= 4); the chord is within h²/8·max|f''| = 3h² of f
///   (|f''| = 3/4·m^-2.5 <= 24); the requantization adds r. Relative: f >= 1, so the
///   same: 3h² + 4h·2^-ib + 2r.
pub fn rsqrt_rel_bound(p: &NormalizerParams) -> f64 {
    let n = (1u64 << p.lut_bits) as f64;
    let rr = r(p.rsqrt);
    match p.method {
        RsqrtMethod::Newton => {
            let mut e = 1.0 / (n + 1.0) + rr;
            for _ in 0..p.newton_steps {
                e = 1.5 * e * e + 0.5 * e.powi(3) + (2.0 + e) * rr;
            }
            e
        }
        RsqrtMethod::Linear => {
            let h = 1.0 / n;
            3.0 * h * h + 4.0 * h * (-(p.interp_bits as f64)).exp2() + 2.0 * rr
        }
    }
}

/// Per-component bound of the normalizer's output against v/|v| for any non-zero input:
/// the range reduction is exact, so n_c = Q_out(v_c/|v| · (1 + e)) and
/// |n_c - v_c/|v|| <= |e| + r(out).
pub fn normalizer_bound(p: &NormalizerParams) -> f64 {
    rsqrt_rel_bound(p) + r(p.out)
}

/// Per-component bound of the texture filter's output against the exact blend of the
/// same texels and fractions. Each lerp a + f(b - a) is exact before its requantization
/// to `stage` (r each), and the errors of a lerp's operands pass through its convex
/// blend no larger: bilinear 2 r(stage) (the top or bottom row, then the column),
/// trilinear 3 r(stage) (two bilinear results blended by the LOD fraction), nearest one
/// requantization of the texel into `stage` (none if `stage` keeps its fraction bits);
/// then the conversion to `out` (none if `out` keeps the stage's fraction bits).
pub fn filter_bound(filter: Filter, texel: Format, stage: Quantizer, out: Quantizer) -> f64 {
    let blend = match filter {
        Filter::Nearest => r_from(texel, stage),
        Filter::Bilinear => 2.0 * r(stage),
        Filter::Trilinear => 3.0 * r(stage),
    };
    blend + r_from(stage.fmt, out)
}

/// Squaring: x_j = Q(x_{j-1}²) in the dot format with |x| <= 1, so
/// e_j <= (|x_{j-1}| + |x̃_{j-1}|) e_{j-1} + r <= 2 e_{j-1} + r, e_0 = 0:
/// e_j <= (2^j - 1) r against x^(2^j).
pub fn squaring_bound(sp: &SpecularParams, dot: Format, j: u32) -> f64 {
    let q = Quantizer::new(dot, sp.log.quant, sp.log.overflow);
    ((1u64 << j) - 1) as f64 * r(q)
}

/// Log/exp: `x^n = exp2(-n·(-log2 x))`, |got - x^n| for x in [0, 1] given `xn_max`, an
/// upper bound on x^n. With h = 2^-lut_bits, ib = interp_bits:
///
/// * log2(1 + f) piecewise linear (rising): chord sag h²/8·max|g''| = h²/(8 ln 2); the
///   mantissa bits below the address and interpolation bits are dropped, which moves the
///   chord by at most (h/ln 2 + 2 r_log)·2^-ib (the largest rise, its end points
///   rounded); the rounded end points r_log; the requantization r_log. The leading-zero
///   shift and the integer part are exact, so -log2 x is off by
///   δlog = h²/(8 ln 2) + (h/ln 2 + 2 r_log) 2^-ib + 2 r_log.
/// * t = Q_log(n · (-log2 x)) is off by n·δlog + r_log =: δt, so exp2(-t) is x^n times
///   2^(±δt): off by at most x^n (2^δt - 1).
/// * exp2(-f) piecewise linear in the dot format on f in [0, 1): sag h² ln²2/8, the
///   dropped bits of t (h ln 2 + 2 r_dot)·2^-ib (the largest drop, its end points
///   rounded, times the dropped fraction), rounded end points r_dot and the
///   requantization r_dot: δexp; the shift by the integer part of t scales that by
///   2^-int <= 1 and truncates, under 1 LSB of the dot format.
pub fn logexp_bound(sp: &SpecularParams, dot: Quantizer, n: f64, xn_max: f64) -> f64 {
    let h = (-(sp.lut_bits as f64)).exp2();
    let ib = (-(sp.interp_bits as f64)).exp2();
    let rl = r(sp.log);
    let q_dot = Quantizer::new(dot.fmt, sp.log.quant, sp.log.overflow);
    let rd = r(q_dot);
    let dlog = h * h / (8.0 * LN_2) + (h / LN_2 + 2.0 * rl) * ib + 2.0 * rl;
    let dt = n * dlog + rl;
    let dexp = h * h * LN_2 * LN_2 / 8.0 + (LN_2 * h + 2.0 * rd) * ib + 2.0 * rd;
    xn_max * (dt.exp2() - 1.0) + dexp + dot.fmt.lsb()
}

/// The specular block's bound for exponent input `e` (k for squaring, n for log/exp) on
/// an input x <= `x_max`, and the exponent n it computes.
pub fn specular_bound(sp: &SpecularParams, dot: Quantizer, e: f64, x_max: f64) -> (f64, f64) {
    match sp.method {
        SpecularMethod::Squaring => {
            let j = (e as u32).min(sp.max_exponent.trailing_zeros());
            let n = (1u64 << j) as f64;
            (squaring_bound(sp, dot.fmt, j), n)
        }
        SpecularMethod::Logexp => {
            let x = x_max.clamp(0.0, 1.0);
            (logexp_bound(sp, dot, e, x.powf(e)), e)
        }
    }
}

/// |a/|a| - b/|b|| <= 2 |a - b| / |b| for any non-zero b (triangle inequality through
/// a/|b|): the step from an input error to a normalized-direction error.
pub fn direction_bound(err_norm: f64, len: f64) -> f64 {
    if len > 0.0 {
        2.0 * err_norm / len
    } else {
        f64::INFINITY
    }
}

/// The exact blend of a fetch's texels (a lerp per row, then between rows, then between
/// levels by the LOD fraction): the specification of each filter.
pub fn blend<const C: usize>(x: &Fetch<f64, C>, filter: Filter) -> [f64; C] {
    let lerp = |a: f64, b: f64, t: f64| a + t * (b - a);
    let bilinear = |l: usize| -> [f64; C] {
        let lv = &x.levels[l];
        let (u, v) = (lv.fu.expect("fu"), lv.fv.expect("fv"));
        let t = &lv.texels;
        std::array::from_fn(|c| lerp(lerp(t[0][c], t[1][c], u), lerp(t[2][c], t[3][c], u), v))
    };
    match filter {
        Filter::Nearest => x.levels[0].texels[0],
        Filter::Bilinear => bilinear(0),
        Filter::Trilinear => {
            let (a, b) = (bilinear(0), bilinear(1));
            let t = x.lod.expect("lod");
            std::array::from_fn(|c| lerp(a[c], b[c], t))
        }
    }
}
