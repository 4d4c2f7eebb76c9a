#!/usr/bin/env bash
# Run every bumpmux test: formatting, lints, the model's tests, the cross-checks that
# drive Icarus Verilog, Verilator and Yosys (installed first when missing), the
# malformed-input corpus, a short differential soak, and a bounded fuzz run.
set -euo pipefail
cd "$(dirname "$0")/.."
# Each phase's end, in seconds from the start, so a slow run shows where its time went.
phase() { echo "== $1 done at ${SECONDS}s"; }
bash scripts/ensure-tools.sh
phase tools
# A fresh seed every run, so that the soak, the compiled-reading tests and the testbench's
# bubbles and reset point see new stimulus each time; BUMPMUX_SEED=N replays a run.
export BUMPMUX_SEED="${BUMPMUX_SEED:-$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}"
echo "BUMPMUX_SEED=$BUMPMUX_SEED (replay this run: BUMPMUX_SEED=$BUMPMUX_SEED bash scripts/test.sh)"
# A clean CI checkout builds everything once: incremental compilation only adds work there.
if [ "${CI:-}" = true ]; then export CARGO_INCREMENTAL="${CARGO_INCREMENTAL:-0}"; fi
cargo fmt --all --check
cargo clippy --workspace --all-targets --quiet -- -D warnings
phase "fmt and clippy"
# cargo-nextest, when installed, runs the tests two at a time across all binaries, the
# slowest first (.config/nextest.toml); cargo test runs one binary after another.
if cargo nextest --version > /dev/null 2>&1; then
  cargo nextest run --workspace --cargo-quiet
  phase "build and tests"
  cargo test --workspace --doc --quiet
  phase "doc tests"
else
  cargo test --workspace --quiet
  phase "build and tests"
fi
# Every fuzz target for 60 s, all three at once (libFuzzer on nightly; proptest otherwise).
bash scripts/fuzz.sh "${BUMPMUX_FUZZ_SECS:-60}"
phase fuzz
