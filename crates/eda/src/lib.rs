//! eda: every run of an outside tool. Finding Icarus Verilog, Verilator, Yosys and ABC
//! (`tools`; `sim` also spawns ccache and `gates` ABC directly), simulating a unit's RTL
//! (`sim`), the one comparison of a unit's readings on a vector set with typed mismatches
//! (`readings`), synthesizing its blocks (`synth`, `area`), the cell library (`liberty`),
//! stitched timing (`timing`, an estimate), sign-off timing by OpenSTA (`sta`), gate-level
//! netlists and equivalence (`gates`, simulated with the Liberty-derived `cell_models`),
//! calibration runs of the delay model (`calibrate`), and a unit end to end (`flow`).
//! Identical Verilator builds and Yosys syntheses are kept by content (`cache`) and copied
//! instead of repeated.
//!
//! Modules, bottom up (each imports only from those above it in this list):
//! `parallel`, `tools`, `workdir`, `cache`, `liberty`, `cell_models`, `sim`, `readings`,
//! `flow`, `synth`, `calibrate`, `timing`, `sta`, `area`, `gates`.

pub mod area;
mod error;
pub use error::Error;
mod cache;
pub mod calibrate;
pub mod cell_models;
pub mod flow;
pub mod gates;
pub mod liberty;
pub mod parallel;
pub mod power;
pub mod readings;
pub mod sim;
pub mod sta;
pub mod synth;
pub mod timing;
pub mod tools;
pub mod workdir;
