#!/usr/bin/env bash
# Run every bumpmux test: formatting, lints, the model's tests, the cross-checks that
# drive Icarus Verilog, Verilator and Yosys (installed first when missing), the
# malformed-input corpus, a short differential soak, and a bounded fuzz run.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/ensure-tools.sh
cargo fmt --all --check
cargo clippy --workspace --all-targets --quiet -- -D warnings
cargo test --workspace --quiet
# Every fuzz target for 60 s, all three at once (libFuzzer on nightly; proptest otherwise).
bash scripts/fuzz.sh "${BUMPMUX_FUZZ_SECS:-60}"
