#!/usr/bin/env bash
# Regenerate the committed reports: reports/area-default.md with its charts (Yosys synthesis,
# gate-level re-verification and the width series; about 15 minutes on 2 cores), and for
# every shipped scene its contact sheet and metrics under reports/scenes/<scene>/, and
# reports/reliability.md (the malformed-input corpus, every fuzz target for
# BUMPMUX_FUZZ_SECS = 600 s each, and a 1000-config soak; about 2 hours).
# Usage: scripts/gen-reports.sh [area|scenes|reliability]   (default: area and scenes)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
B=target/release/bumpmux
what="${1:-all}"
if [[ "$what" == all || "$what" == scenes ]]; then
  for s in configs/scenes/*.toml; do
    n=$(basename "$s" .toml)
    $B render --scene "$s" --config configs/default.toml --out "out/render/$n" > /dev/null
    mkdir -p "reports/scenes/$n"
    cp "out/render/$n/contact_sheet.png" "out/render/$n/metrics.md" "out/render/$n/metrics.json" "reports/scenes/$n/"
    echo "reports/scenes/$n"
  done
fi
if [[ "$what" == all || "$what" == area ]]; then
  bash scripts/ensure-tools.sh
  $B area --config configs/default.toml --report reports/area-default.md --work out/area-report
fi
if [[ "$what" == reliability ]]; then
  bash scripts/ensure-tools.sh
  mkdir -p out/reliability
  BUMPMUX_CORPUS_REPORT="$PWD/out/reliability/corpus.md" \
    cargo test --release --quiet --test bad_inputs every_bad_input
  bash scripts/fuzz.sh "${BUMPMUX_FUZZ_SECS:-600}"
  $B soak --configs "${BUMPMUX_SOAK_CONFIGS:-1000}" --vectors 2000 --seed 1 \
    --json out/reliability/soak.json --work out/reliability/soak
  $B reliability-report --corpus out/reliability/corpus.md --fuzz out/fuzz/summary.json \
    --soak out/reliability/soak.json --out reports/reliability.md
fi
