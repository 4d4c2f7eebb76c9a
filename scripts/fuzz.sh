#!/usr/bin/env bash
# Run every fuzz target for SECONDS (default 60) each, all at once, with libFuzzer.
#
#   scripts/fuzz.sh [SECONDS] [TARGET...]
#
# Targets: config_parse, scene_parse, model_vs_interp (bodies in crates/fuzzing). Needs a
# nightly toolchain; `cargo fuzz` is used when installed, otherwise the same flags are
# passed to `cargo +nightly build` directly.
#
# Without nightly (or when the libFuzzer build fails, or with BUMPMUX_FUZZ_ENGINE=proptest)
# it runs the proptest fuzzer instead, for the same SECONDS of wall time per target: fresh
# random and mutated inputs batch after batch until the time is up (the `timed_fuzz` test
# in crates/fuzzing/tests), and says so. Under CI=true a missing nightly is installed with
# rustup, and if that or the libFuzzer build fails the script fails: CI never passes on a
# fuzz run that did not happen as described.
#
# A crash is copied to fuzz/regressions/<target>/ (replayed by `cargo test -p fuzzing` from
# then on) and the script exits non-zero. The executions per target, with the engine that
# ran them, go to out/fuzz/summary.json.
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-60}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(config_parse scene_parse model_vs_interp)
out=out/fuzz
mkdir -p "$out"
ci=false
[ "${CI:-}" = true ] && ci=true

# Copy crash inputs of each target to fuzz/regressions/; non-zero if there were any.
keep_crashes() {
  local status=0 t crashes
  for t in "${targets[@]}"; do
    crashes=$(find "fuzz/artifacts/$t" -type f 2>/dev/null | wc -l)
    if [ "$crashes" -gt 0 ]; then
      mkdir -p "fuzz/regressions/$t"
      cp fuzz/artifacts/$t/* "fuzz/regressions/$t/"
      echo "fuzz $t: crash inputs copied to fuzz/regressions/$t/" >&2
      status=1
    fi
  done
  return $status
}

proptest_fuzz() {
  echo "fuzz: $1; running the proptest fuzzer instead, ${secs} s of wall time per target" \
       "(random and mutated inputs, a fresh seed per batch; no coverage guidance)" >&2
  for t in "${targets[@]}"; do rm -rf "fuzz/artifacts/$t"; done
  local status=0
  BUMPMUX_FUZZ_SECONDS="$secs" BUMPMUX_FUZZ_TARGETS="${targets[*]}" \
    BUMPMUX_FUZZ_SUMMARY="$PWD/$out/summary.json" BUMPMUX_FUZZ_ARTIFACTS="$PWD/fuzz/artifacts" \
    cargo test -p fuzzing --release --quiet --test proptest_fuzz timed_fuzz -- --exact --nocapture \
    || status=1
  keep_crashes || status=1
  return $status
}

if [ "${BUMPMUX_FUZZ_ENGINE:-}" = proptest ]; then
  if $ci; then
    echo "fuzz: BUMPMUX_FUZZ_ENGINE=proptest under CI=true; CI runs libFuzzer" >&2
    exit 1
  fi
  proptest_fuzz "BUMPMUX_FUZZ_ENGINE=proptest"
  exit $?
fi

if ! cargo +nightly --version >/dev/null 2>&1; then
  if $ci; then
    echo "fuzz: no nightly toolchain; installing it (CI=true)" >&2
    if ! rustup toolchain install nightly --profile minimal || ! cargo +nightly --version >/dev/null 2>&1; then
      echo "fuzz: cannot install the nightly toolchain that libFuzzer needs; under CI=true that is a failure" >&2
      exit 1
    fi
  else
    proptest_fuzz "no nightly toolchain"
    exit $?
  fi
fi

# The flags cargo-fuzz passes (coverage counters, comparison tracing), without ASan:
# the code under test is safe Rust, and the sanitizer runtime would triple the build.
flags="-Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4 \
-Cllvm-args=-sanitizer-coverage-inline-8bit-counters -Cllvm-args=-sanitizer-coverage-pc-table \
-Cllvm-args=-sanitizer-coverage-trace-compares --cfg fuzzing -Cdebug-assertions -Coverflow-checks"
# An explicit --target keeps the flags off build scripts and proc macros, as cargo-fuzz does.
host=$(rustc +nightly -vV | sed -n 's/^host: //p')
if ! (cd fuzz && RUSTFLAGS="$flags" cargo +nightly build --release --quiet --bins --target "$host"); then
  if $ci; then
    echo "fuzz: the libFuzzer build failed; under CI=true that is a failure" >&2
    exit 1
  fi
  proptest_fuzz "the libFuzzer build failed"
  exit $?
fi
# cargo builds into $CARGO_TARGET_DIR when it is set (relative to fuzz/, where it ran).
target_dir=fuzz/target
if [[ -n "${CARGO_TARGET_DIR:-}" ]]; then
  case "$CARGO_TARGET_DIR" in
    /*) target_dir=$CARGO_TARGET_DIR ;;
    *) target_dir=fuzz/$CARGO_TARGET_DIR ;;
  esac
fi
bin=$target_dir/$host/release

pids=()
for t in "${targets[@]}"; do
  mkdir -p "fuzz/corpus/$t" "fuzz/artifacts/$t"
  # Seeds first; libFuzzer adds what it finds to corpus/ (not committed).
  cp -n fuzz/seeds/$t/* "fuzz/corpus/$t/" 2>/dev/null || true
  "$bin/$t" "fuzz/corpus/$t" -max_total_time="$secs" -rss_limit_mb=4096 -timeout=20 \
    -artifact_prefix="fuzz/artifacts/$t/" -print_final_stats=1 > "$out/$t.log" 2>&1 &
  pids+=($!)
done
status=0
for i in "${!targets[@]}"; do
  if ! wait "${pids[$i]}"; then status=1; fi
done

echo "{" > "$out/summary.json"
first=1
for t in "${targets[@]}"; do
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$out/$t.log" | grep -o '[0-9]*$' || echo 0)
  per=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$out/$t.log" | grep -o '[0-9]*$' || echo 0)
  cov=$(grep -o 'cov: [0-9]*' "$out/$t.log" | tail -1 | grep -o '[0-9]*' || echo 0)
  crashes=$(find "fuzz/artifacts/$t" -type f | wc -l)
  echo "fuzz $t: ${runs:-0} executions in ${secs} s (${per:-0}/s), coverage ${cov:-0} edges, ${crashes} crash(es)"
  [ $first -eq 1 ] || echo "," >> "$out/summary.json"
  first=0
  printf '  "%s": {"engine": "libfuzzer", "executions": %s, "per_second": %s, "coverage": %s, "crashes": %s, "seconds": %s}' \
    "$t" "${runs:-0}" "${per:-0}" "${cov:-0}" "$crashes" "$secs" >> "$out/summary.json"
  if [ "$crashes" -gt 0 ]; then
    mkdir -p "fuzz/regressions/$t"
    cp fuzz/artifacts/$t/* "fuzz/regressions/$t/"
    echo "fuzz $t: crash inputs copied to fuzz/regressions/$t/; the log is $out/$t.log" >&2
    tail -40 "$out/$t.log" >&2
    status=1
  fi
done
printf '\n}\n' >> "$out/summary.json"
exit $status
