//! Barycentric attribute interpolation: `A0 + w1·(A1 - A0) + w2·(A2 - A0)`.
//!
//! Error: the sum is exact, so the only error is the one requantization to `out`:
//! at most 1/2 LSB of `out` with a rounding mode, under 1 LSB with truncation,
//! unless the result leaves `out`'s range (weights with w1 + w2 > 1), where it saturates.

use crate::datapath::{Datapath, Quantizer};

pub fn interpolator<D: Datapath, const C: usize>(
    d: &mut D,
    a: &[[D::Sig; C]; 3],
    w1: &D::Sig,
    w2: &D::Sig,
    out: Quantizer,
) -> [D::Sig; C] {
    d.block("interpolator", |d| {
        let a: [[D::Sig; C]; 3] =
            std::array::from_fn(|v| super::ports(d, &a[v], || format!("vertex{v}"), &super::XYZ));
        let w1 = &d.port(w1.clone(), format_args!("w1"));
        let w2 = &d.port(w2.clone(), format_args!("w2"));
        std::array::from_fn(|c| {
            let d1 = d.sub(&a[1][c], &a[0][c]);
            let d2 = d.sub(&a[2][c], &a[0][c]);
            let t1 = d.mul(w1, &d1);
            let t2 = d.mul(w2, &d2);
            let s = d.add(&t1, &t2);
            let s = d.add(&a[0][c], &s);
            let r = d.requant(&s, out);
            d.port(r, format_args!("interp_{}", super::XYZ[c]))
        })
    })
}
