//! `v · rsqrt(v·v)` with range reduction, so short vectors keep their accuracy.
//!
//! 1. `s = |v|²`, exact, as an unsigned integer of 2W bits (W = input width).
//! 2. Range reduction: `k = lzc(s) / 2`, `s' = s << 2k`. Read as a fraction of 2W bits,
//!    `m = s'` lies in [0.25, 1), and `rsqrt(s) = rsqrt(m) · 2^(k - E)`, with E the
//!    input's integer bits. An even shift keeps the square root exact.
//! 3. `r = rsqrt(m)` in (1, 2]: a LUT seed at the segment's midpoint refined by Newton
//!    steps `y ← y·(3/2 - m·y²/2)`, or piecewise-linear `base - drop·d` between entries.
//! 4. `n = (v · r) << k`, requantized to the output format.
//!
//! A zero vector gives the zero vector. Error of `r`, relative, with L = 2^lut_bits and
//! r_q one rounding of the `rsqrt` format: the seed errs by at most 1/(L + 1) + r_q (the
//! largest error is at the bottom of the lowest used segment, [1/4, 1/4 + 1/L), and
//! approaches 1/(L + 1) as L grows); each Newton step takes an error e to
//! 3e²/2 + e³/2 + (2 + e)·r_q; piecewise-linear interpolation errs by the chord's sag,
//! 3/L², plus 4/L · 2^-interp_bits for the dropped bits of the position, plus 2 r_q. Each
//! output component is within that plus one rounding of `output` of v_c/|v|. The
//! derivation is `rsqrt_rel_bound` in `tests/derived/mod.rs`; `tests/model_bounds.rs`
//! and `tests/methods_vs_reference.rs` check the block against it, and the tables against
//! f64 entry by entry.

use crate::config::{NormalizerParams, RsqrtMethod};
use crate::datapath::{Datapath, Quantizer};
use crate::fixed::{Format, Overflow, Quant};

pub fn normalizer<D: Datapath>(d: &mut D, v: &[D::Sig; 3], p: &NormalizerParams) -> [D::Sig; 3] {
    d.block("normalizer", |d| {
        let v = &super::ports(d, v, || "v".into(), &super::XYZ);
        let fv = d.fmt(&v[0]);
        let w = fv.width();
        let e = fv.int_bits();
        // |v|² < 3 · 2^(2W-2) raw, so it fits 2W unsigned bits exactly.
        let sq: [D::Sig; 3] = std::array::from_fn(|c| d.mul(&v[c], &v[c]));
        let s = d.add(&sq[0], &sq[1]);
        let s = d.add(&s, &sq[2]);
        // A vector too wide to square exactly is refused by the probe at the multiplier;
        // the widest format keeps the trace going until the probe reports it.
        let sumsq = Format::new(false, 2 * w as i64, 2 * fv.frac() as i64, "|v|²")
            .unwrap_or_else(|_| Format::unsigned(crate::fixed::MAX_WIDTH, 0));
        let s = d.requant(&s, Quantizer::new(sumsq, Quant::Trn, Overflow::Wrap));
        let s = d.label(s, "sumsq");

        let z = d.lzc(&s);
        let zw = d.fmt(&z).width();
        let k = d.slice(&z, zw - 1, 1);
        let k = d.label(k, "half_shift");
        let kw = d.fmt(&k).width();
        let two_k = d.scale(&k, 1);
        let two_k = d.requant(
            &two_k,
            Quantizer::new(Format::unsigned(kw + 1, 0), Quant::Trn, Overflow::Wrap),
        );
        let sn = d.shl(&s, &two_k);
        let m = d.scale(&sn, -2 * e);
        let m = d.label(m, "reduced_sumsq");

        let top = 2 * w - 1;
        let addr = d.slice(&sn, top, top + 1 - p.lut_bits);
        let r = match p.method {
            RsqrtMethod::Newton => {
                let mut y = d.lut(&addr, &p.table);
                for _ in 0..p.newton_steps {
                    y = newton_step(d, &m, &y, p.rsqrt);
                }
                y
            }
            RsqrtMethod::Linear => {
                let base = d.lut(&addr, &p.table);
                let drop = d.lut(
                    &addr,
                    p.slope.as_ref().expect("linear method has a slope table"),
                );
                let lo = top + 1 - p.lut_bits - p.interp_bits;
                let bits = d.slice(&sn, top - p.lut_bits, lo);
                let frac = d.scale(&bits, -(p.interp_bits as i32));
                let t = d.mul(&drop, &frac);
                let y = d.sub(&base, &t);
                d.requant(&y, p.rsqrt)
            }
        };
        let r = d.label(r, "rsqrt");

        std::array::from_fn(|c| {
            let prod = d.mul(&v[c], &r);
            // v·r·2^-E is below 2 in magnitude; shifting left by k restores v/|v|.
            let prod = d.scale(&prod, -e);
            let n = d.shl(&prod, &k);
            let n = d.requant(&n, p.out);
            d.port(n, format_args!("n_{}", super::XYZ[c]))
        })
    })
}

/// One Newton-Raphson step for 1/sqrt(m): `y · (3/2 - m·y²/2)`.
fn newton_step<D: Datapath>(d: &mut D, m: &D::Sig, y: &D::Sig, q: Quantizer) -> D::Sig {
    let y2 = d.mul(y, y);
    let y2 = d.requant(&y2, q);
    let my2 = d.mul(m, &y2);
    let my2 = d.requant(&my2, q);
    let half = d.scale(&my2, -1);
    let three_halves = d.constant(3, Format::unsigned(2, 1));
    let u = d.sub(&three_halves, &half);
    let y = d.mul(y, &u);
    d.requant(&y, q)
}
