//! The pixel unit's blocks (DESIGN.md §3), each written once against [`Datapath`] so that
//! the same code is the bit-true model and the netlist. Each block documents its error.
//!
//! [`Datapath`]: crate::datapath::Datapath

pub mod classic_perturb;
pub mod combine;
pub mod dot;
pub mod interpolator;
pub mod normal_mux;
pub mod normalizer;
pub mod specular_power;
pub mod texture_filter;

pub use classic_perturb::classic_perturb;
pub use combine::combine;
pub use dot::dot;
pub use interpolator::interpolator;
pub use normal_mux::normal_mux;
pub use normalizer::normalizer;
pub use specular_power::specular_power;
pub use texture_filter::{texture_filter, Fetch, Level};

use crate::datapath::Datapath;

/// Requantize every component of a vector.
pub fn requant_all<D: Datapath, const C: usize>(
    d: &mut D,
    v: &[D::Sig; C],
    q: crate::datapath::Quantizer,
) -> [D::Sig; C] {
    std::array::from_fn(|c| d.requant(&v[c], q))
}
