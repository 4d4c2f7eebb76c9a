//! `I = ka + kd·diffuse + ks·specular` per colour channel, clamped and rounded to the
//! output bits (a code of u(B, B): 1.0 and above saturate to 2^B - 1).
//!
//! Error: exact before one requantization: 1/2 output LSB with a rounding mode.

use crate::datapath::{Datapath, Quantizer};

pub fn combine<D: Datapath>(
    d: &mut D,
    ka: &[D::Sig; 3],
    kd: &[D::Sig; 3],
    ks: Option<&[D::Sig; 3]>,
    diffuse: &D::Sig,
    specular: Option<&D::Sig>,
    out: Quantizer,
) -> [D::Sig; 3] {
    d.block("combine", |d| {
        let ka = &super::ports(d, ka, || "ka".into(), &super::RGB);
        let kd = &super::ports(d, kd, || "kd".into(), &super::RGB);
        let ks = ks.map(|ks| super::ports(d, ks, || "ks".into(), &super::RGB));
        let diffuse = &d.port(diffuse.clone(), format_args!("diffuse"));
        let specular = specular.map(|s| d.port(s.clone(), format_args!("specular")));
        let (ks, specular) = (ks.as_ref(), specular.as_ref());
        std::array::from_fn(|c| {
            let t = d.mul(&kd[c], diffuse);
            let mut acc = d.add(&ka[c], &t);
            if let (Some(ks), Some(spec)) = (ks, specular) {
                let t = d.mul(&ks[c], spec);
                acc = d.add(&acc, &t);
            }
            let r = d.requant(&acc, out);
            d.port(r, format_args!("colour_{}", super::RGB[c]))
        })
    })
}
