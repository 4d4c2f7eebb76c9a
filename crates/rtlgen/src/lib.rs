//! rtlgen: the netlist IR traced from hwmodel's datapath, its interpreter, the Verilog and
//! testbench emitters, and the drivers for Icarus Verilog, Verilator and Yosys.
//!
//! Flow: `ir::Netlist::build` (trace the model's datapath) -> `verilog::emit` (modules,
//! pipelining, ROMs) -> `testbench::emit` -> `sim::simulate` (Icarus or Verilator).

pub mod analytic;
pub mod area;
pub mod compiled;
pub mod delay;
pub mod flow;
pub mod gates;
pub mod ir;
pub mod liberty;
pub mod lower;
pub mod pipeline;
pub mod rtl;
pub mod sim;
pub mod synth;
pub mod testbench;
pub mod timing;
pub mod tools;
pub mod verilator_main;
pub mod verilog;
