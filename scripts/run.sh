#!/usr/bin/env bash
# The main job on the default config: build; validate the config; write 100,000 bit-true
# test vectors for the proposed unit with their error against the f64 reference; generate
# the Verilog of all three units; verify each in Icarus Verilog and Verilator; synthesize
# them and print the area headline; render the brick-wall scene with every unit.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/ensure-tools.sh
cargo build --release --quiet
B=target/release/bumpmux
C=configs/default.toml
$B check-config "$C" | head -n 2
$B vectors --config "$C" --unit proposed --count 100000 --out out/vectors/proposed
$B gen "$C" --out out/rtl/default
$B verify "$C" --count 20000 --sim both --work out/verify
$B area "$C" --work out/area
$B render --scene configs/scenes/brick_wall.toml --config "$C" --out out/render/brick_wall
