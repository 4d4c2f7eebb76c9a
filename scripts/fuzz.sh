#!/usr/bin/env bash
# Run every fuzz target for SECONDS (default 60) each, all at once, with libFuzzer.
#
#   scripts/fuzz.sh [SECONDS] [TARGET...]
#
# Targets: config_parse, scene_parse, model_vs_interp (bodies in crates/fuzzing). Needs a
# nightly toolchain; `cargo fuzz` is used when installed, otherwise the same flags are
# passed to `cargo +nightly build` directly. Without nightly it falls back to the
# proptest fuzzer (crates/fuzzing/tests), and says so. A crash is copied to
# fuzz/regressions/<target>/ (replayed by `cargo test -p fuzzing` from then on) and the
# script exits non-zero. The executions per target go to out/fuzz/summary.json.
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-60}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(config_parse scene_parse model_vs_interp)
out=out/fuzz
mkdir -p "$out"

if ! cargo +nightly --version >/dev/null 2>&1; then
  echo "fuzz: no nightly toolchain; running the proptest fuzzer instead" >&2
  PROPTEST_CASES=$((secs * 50)) cargo test -p fuzzing --release --quiet
  printf '{"engine": "proptest", "seconds": %s}\n' "$secs" > "$out/summary.json"
  exit 0
fi

# The flags cargo-fuzz passes (coverage counters, comparison tracing), without ASan:
# the code under test is safe Rust, and the sanitizer runtime would triple the build.
flags="-Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4 \
-Cllvm-args=-sanitizer-coverage-inline-8bit-counters -Cllvm-args=-sanitizer-coverage-pc-table \
-Cllvm-args=-sanitizer-coverage-trace-compares --cfg fuzzing -Cdebug-assertions -Coverflow-checks"
# An explicit --target keeps the flags off build scripts and proc macros, as cargo-fuzz does.
host=$(rustc +nightly -vV | sed -n 's/^host: //p')
(cd fuzz && RUSTFLAGS="$flags" cargo +nightly build --release --quiet --bins --target "$host")
bin=fuzz/target/$host/release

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
  printf '  "%s": {"executions": %s, "per_second": %s, "coverage": %s, "crashes": %s, "seconds": %s}' \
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
