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
        std::array::from_fn(|c| {
            let s = d.select(bump, &n_tex[c], &n_interp[c]);
            d.label(s, "n_selected")
        })
    })
}
