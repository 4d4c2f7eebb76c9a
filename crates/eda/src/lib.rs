//! eda: every run of an outside tool. Finding Icarus Verilog, Verilator, Yosys and ABC
//! (`tools`; `sim` also spawns ccache and `gates` ABC directly), simulating a unit's RTL (`sim`),
//! synthesizing its blocks (`synth`, `area`), the cell library (`liberty`), stitched
//! timing (`timing`, an estimate), sign-off timing by OpenSTA (`sta`), gate-level netlists and equivalence (`gates`), calibration runs of
//! the delay model (`calibrate`), and a unit end to end (`flow`).
//!
//! Modules, bottom up (each imports only from those above it in this list):
//! `tools`, `workdir`, `liberty`, `sim`, `flow`, `synth`, `calibrate`, `timing`, `sta`,
//! `area`, `gates`.

pub mod area;
pub mod calibrate;
pub mod flow;
pub mod gates;
pub mod liberty;
pub mod power;
pub mod sim;
pub mod sta;
pub mod synth;
pub mod timing;
pub mod tools;
pub mod workdir;
