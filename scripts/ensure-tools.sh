#!/usr/bin/env bash
# Install the EDA tools bumpmux drives (Icarus Verilog, Verilator, Yosys, OpenSTA) when any is
# missing.
set -euo pipefail
missing=()
for t in iverilog verilator yosys sta; do
  command -v "$t" >/dev/null 2>&1 || missing+=("$t")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing missing tools: ${missing[*]}" >&2
  if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq iverilog verilator yosys opensta ccache >/dev/null
fi
# ccache is optional: Verilator builds use it when present (about twice as fast).
if ! command -v ccache >/dev/null 2>&1; then
  if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq ccache >/dev/null 2>&1 || \
    echo "note: ccache not installed; Verilator builds will be slower" >&2
fi
for t in iverilog verilator yosys sta; do
  command -v "$t" >/dev/null 2>&1 || { echo "error: $t is still missing after install" >&2; exit 1; }
done
