//! The pixel unit's blocks (the table in ARCHITECTURE.md, "Where each concept lives"), each written once against [`Datapath`] so that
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

/// Component suffixes of a block's vector ports.
pub const XYZ: [&str; 4] = ["x", "y", "z", "w"];
/// Component suffixes of a colour port.
pub const RGB: [&str; 3] = ["r", "g", "b"];

/// Name each component of a vector as a port of the current block:
/// `{name}_{comp}`, with the name built only by a reading that keeps names.
pub fn ports<D: Datapath, const C: usize>(
    d: &mut D,
    v: &[D::Sig; C],
    name: impl FnOnce() -> String,
    comps: &[&str],
) -> [D::Sig; C] {
    if !d.names_ports() {
        return v.clone();
    }
    let name = name();
    std::array::from_fn(|c| d.port(v[c].clone(), format_args!("{name}_{}", comps[c])))
}
