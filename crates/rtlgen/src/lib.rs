//! rtlgen: from the netlist IR to Verilog text, with no tool in sight.
//!
//! Flow: `ir::Netlist` (traced from the model) -> `pipeline::schedule` (adders and
//! multipliers too slow for a stage split by `split`, then the stage of every node, from
//! `delay`'s per-op model) -> `lower::Lowering::lower` (one plan per block, all before
//! anything is shared: ports, taps, register chains, children) ->
//! `verilog::emit_scheduled` (shares equal plans by structural key, names their modules,
//! then builds each module as a `vast::Module`, the Verilog AST, and prints it with
//! `vast`'s one printer) -> `rtl::Rtl` (every module's AST, the wiring read from it and
//! its structural key, beside the text it prints as).
//!
//! A verifier runs after each pass: `verify::check_netlist` on a split netlist (operands
//! in order, widths as the ops give them), `verify::check_schedule` on the placement
//! (paths balanced, stages within budget), `verify::check_plans` on the plans (names
//! unique, every tap read named) and `verify::check` on the modules (names unique, nets
//! driven, widths matched, clocks passed down; over each AST, every net declared once and
//! driven once). `testbench` and `verilator_main` make the Icarus testbench and the
//! Verilator C++ harness for a unit's port layout. `analytic` prices a netlist in GE
//! without synthesis.
//!
//! Modules, bottom up (each imports only from those above it in this list):
//! `naming`, `vast`, `delay`, `split`, `min_registers`, `pipeline`, `analytic`, `rtl`,
//! `lower`, `verify`, `verilog`, `verilator_main`, `testbench`.

pub mod analytic;
pub mod delay;
mod error;
pub mod lower;
pub mod min_registers;
pub mod naming;
pub mod pipeline;
pub mod rtl;
pub mod split;
pub mod testbench;
pub mod vast;
pub mod verify;
pub mod verilator_main;
pub mod verilog;

pub use error::Error;
