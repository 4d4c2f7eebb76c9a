#!/usr/bin/env bash
# Run every bumpmux test: formatting, lints, the model's tests, and the cross-checks that
# drive Icarus Verilog, Verilator and Yosys (installed first when missing).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/ensure-tools.sh
cargo fmt --all --check
cargo clippy --workspace --all-targets --quiet -- -D warnings
cargo test --workspace --quiet
