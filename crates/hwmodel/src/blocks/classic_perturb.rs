//! Blinn's perturbation, the classic unit's extra datapath (paper eq. 4):
//! `N' = N + Fu·(N × Pv) + Fv·(Pu × N)`, in the wide formats Pu and Pv need.
//!
//! Error: each cross product is exact before its requantization to `cross`
//! (1/2 LSB there); the scale-and-add is exact before one requantization to `perturbed`.

use crate::config::ClassicParams;
use crate::datapath::{Datapath, Quantizer};

fn cross<D: Datapath>(d: &mut D, a: &[D::Sig; 3], b: &[D::Sig; 3], q: Quantizer) -> [D::Sig; 3] {
    d.block("cross_product", |d| {
        std::array::from_fn(|i| {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            let p = d.mul(&a[j], &b[k]);
            let m = d.mul(&a[k], &b[j]);
            let s = d.sub(&p, &m);
            d.requant(&s, q)
        })
    })
}

pub fn classic_perturb<D: Datapath>(
    d: &mut D,
    n: &[D::Sig; 3],
    pu: &[D::Sig; 3],
    pv: &[D::Sig; 3],
    fu: &D::Sig,
    fv: &D::Sig,
    p: &ClassicParams,
) -> [D::Sig; 3] {
    d.block("classic_perturb", |d| {
        let n_x_pv = cross(d, n, pv, p.cross);
        let pu_x_n = cross(d, pu, n, p.cross);
        d.block("scale_add", |d| {
            std::array::from_fn(|c| {
                let a = d.mul(fu, &n_x_pv[c]);
                let b = d.mul(fv, &pu_x_n[c]);
                let s = d.add(&a, &b);
                let s = d.add(&n[c], &s);
                let r = d.requant(&s, p.perturbed);
                d.label(r, "n_perturbed")
            })
        })
    })
}
