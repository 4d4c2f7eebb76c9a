//! rtlgen: netlist IR, Verilog emitter, testbench emitter and EDA tool drivers.
