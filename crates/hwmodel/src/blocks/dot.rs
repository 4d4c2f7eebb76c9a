//! Clamped dot product `clamp(a·b, 0, 1)`.
//!
//! Error: the sum of products is exact; the clamp to 0 is saturation into the unsigned
//! result format and the clamp to 1 a compare and select, so the only error is one
//! requantization: 1/2 LSB of `out` with a rounding mode.

use crate::datapath::{CmpOp, Datapath, Quantizer};

pub fn dot<D: Datapath>(d: &mut D, a: &[D::Sig; 3], b: &[D::Sig; 3], out: Quantizer) -> D::Sig {
    d.block("dot", |d| {
        let a = &super::ports(d, a, || "a".into(), &super::XYZ);
        let b = &super::ports(d, b, || "b".into(), &super::XYZ);
        let p0 = d.mul(&a[0], &b[0]);
        let p1 = d.mul(&a[1], &b[1]);
        let p2 = d.mul(&a[2], &b[2]);
        let s = d.add(&p0, &p1);
        let s = d.add(&s, &p2);
        let x = d.requant(&s, out);
        let one = d.constant(1i128 << out.fmt.frac(), out.fmt);
        let over = d.cmp(CmpOp::Ge, &x, &one);
        let r = d.select(&over, &one, &x);
        let r = d.label(r, "dot_clamped");
        d.port(r, format_args!("dot"))
    })
}
