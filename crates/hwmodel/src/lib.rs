//! hwmodel: the bit-true fixed-point model of the bumpmux pixel-shading units.
//!
//! * [`fixed`]: formats, ac_fixed quantization and overflow modes, exact arithmetic.
//! * [`datapath`]: the signal trait the blocks are written in, with the bit-true
//!   [`datapath::Eval`] and the format-resolving [`datapath::Probe`] readings.
//! * [`blocks`]: interpolator, texture filter, normal mux, normalizer, dot products,
//!   specular power, combine and the classic perturbation.
//! * [`units`]: the `phong`, `proposed` and `classic` units and their ports.
//! * [`config`]: the TOML width config and its validation.
//! * [`tables`]: LUT contents shared by the model and the emitted ROMs.
//! * [`reference`]: the f64 reference.
//! * [`vectors`]: random and extreme test vectors, hex files, error statistics.

pub mod blocks;
pub mod config;
pub mod datapath;
mod error;
pub mod fixed;
pub mod float_shader;
pub mod outfile;
pub mod random_config;
pub mod reference;
pub mod simd;
pub mod tables;
pub mod units;
pub mod vectors;

pub use config::Resolved;
pub use error::Error;
pub use units::Unit;
