#!/usr/bin/env bash
# Regenerate rtl_out/ (committed) from every config in configs/.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
rm -rf rtl_out
for c in configs/*.toml; do
  name=$(basename "$c" .toml)
  target/release/bumpmux gen "$c" --out "rtl_out/$name"
done
