//! Blinn's perturbation, the classic unit's extra datapath (paper eq. 4):
//! `N' = N + Fu·(N × Pv) + Fv·(Pu × N)`, in the wide formats Pu and Pv need.
//!
//! Error: each cross product is exact before its requantization to `cross`
//! (1/2 LSB there); the scale-and-add is exact before one requantization to `perturbed`.

use crate::config::ClassicParams;
use crate::datapath::{Datapath, Quantizer};

fn cross<D: Datapath>(d: &mut D, a: &[D::Sig; 3], b: &[D::Sig; 3], q: Quantizer) -> [D::Sig; 3] {
    d.block("cross_product", |d| {
        let a = &super::ports(d, a, || "a".into(), &super::XYZ);
        let b = &super::ports(d, b, || "b".into(), &super::XYZ);
        std::array::from_fn(|i| {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            let p = d.mul(&a[j], &b[k]);
            let m = d.mul(&a[k], &b[j]);
            let s = d.sub(&p, &m);
            let r = d.requant(&s, q);
            d.port(r, format_args!("cross_{}", super::XYZ[i]))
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
        let n = &super::ports(d, n, || "n".into(), &super::XYZ);
        let pu = &super::ports(d, pu, || "pu".into(), &super::XYZ);
        let pv = &super::ports(d, pv, || "pv".into(), &super::XYZ);
        let fu = &d.port(fu.clone(), format_args!("fu"));
        let fv = &d.port(fv.clone(), format_args!("fv"));
        let n_x_pv = cross(d, n, pv, p.cross);
        let pu_x_n = cross(d, pu, n, p.cross);
        let r: [D::Sig; 3] = d.block("scale_add", |d| {
            let n = &super::ports(d, n, || "n".into(), &super::XYZ);
            let n_x_pv = &super::ports(d, &n_x_pv, || "n_x_pv".into(), &super::XYZ);
            let pu_x_n = &super::ports(d, &pu_x_n, || "pu_x_n".into(), &super::XYZ);
            let fu = &d.port(fu.clone(), format_args!("fu"));
            let fv = &d.port(fv.clone(), format_args!("fv"));
            std::array::from_fn(|c| {
                let a = d.mul(fu, &n_x_pv[c]);
                let b = d.mul(fv, &pu_x_n[c]);
                let s = d.add(&a, &b);
                let s = d.add(&n[c], &s);
                let r = d.requant(&s, p.perturbed);
                let r = d.label(r, "n_perturbed");
                d.port(r, format_args!("n_perturbed_{}", super::XYZ[c]))
            })
        });
        super::ports(d, &r, || "n_perturbed".into(), &super::XYZ)
    })
}
