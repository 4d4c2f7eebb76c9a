//! The paper's one added multiplexer: `bump ? N_tex : N_interp`, in front of the N
//! normalizer. Exact: both operands already share the interpolated-vector format.

use crate::datapath::Datapath;

pub fn normal_mux<D: Datapath>(
    d: &mut D,
    bump: &D::Sig,
    n_tex: &[D::Sig; 3],
    n_interp: &[D::Sig; 3],
) -> [D::Sig; 3] {
    d.block("normal_mux", |d| {
        let bump = &d.port(bump.clone(), format_args!("bump"));
        let n_tex = super::ports(d, n_tex, || "n_tex".into(), &super::XYZ);
        let n_interp = super::ports(d, n_interp, || "n_interp".into(), &super::XYZ);
        std::array::from_fn(|c| {
            let s = d.select(bump, &n_tex[c], &n_interp[c]);
            let s = d.label(s, "n_selected");
            d.port(s, format_args!("n_selected_{}", super::XYZ[c]))
        })
    })
}
