#!/usr/bin/env bash
# Regenerate the committed reports: reports/area-default.md with its charts (Yosys synthesis,
# gate-level re-verification and the width series; about 4.5 minutes on 2 cores with every
# synthesis cached, 13 with the width series' not, about 3 of it the Icarus sample of the
# gate-level netlists, which runs beside the Verilator builds), and for
# every shipped scene its contact sheet and metrics under reports/scenes/<scene>/, and
# reports/reliability.md (the malformed-input corpus, every fuzz target for
# BUMPMUX_FUZZ_SECS = 120 s, and a soak of BUMPMUX_SOAK_CONFIGS = 100 configs with a fresh
# seed, printed; about 20 minutes; 1000 configs take about 2 hours), and
# reports/tradeoff.md (a Yosys width sweep of the proposed and classic units, `fit` on every
# shipped scene, classic fitted to the same bound, and the speed-versus-fidelity table;
# about 25 minutes alone, 55 beside a test run and another report).
# reports/clocks.md (phong, proposed and classic at a series of clock targets, with
# proposed and classic in both texel forms; 25 minutes with the raw forms cached), and
# docs/delay-model.md (the delay model's calibration against ABC).
# reports/analytic-normals.md (the normal maps against exact normals, about 10 s once built).
# reports/silicon.md (the default config on sky130 beside the built-in library; needs
# BUMPMUX_PDK_DIR).
# reports/proofs.md (every block of every shipped config proved equal to its RTL).
# Every unit of configs/pipelined.toml closed at its clock by OpenSTA (timing), and every
# pinned netlist that Verilator once mis-simulated run again (netlists); CI draws one of each.
# Usage: scripts/gen-reports.sh [area|scenes|analytic|proofs|timing|netlists|reliability|tradeoff|clocks|delay|silicon]
#   (default: scenes, analytic, area, proofs, timing and netlists; the others one at a time)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
B=target/release/bumpmux
# Each report says how long it took, so that regeneration costs are measured, not guessed.
took() { echo "gen-reports.sh $1: $(( SECONDS - $2 )) s" >&2; }
what="${1:-all}"
if [[ "$what" == all || "$what" == scenes ]]; then
  t0=$SECONDS
  for s in configs/scenes/*.toml; do
    n=$(basename "$s" .toml)
    $B render --scene "$s" --config configs/default.toml --out "out/render/$n" > /dev/null
    mkdir -p "reports/scenes/$n"
    cp "out/render/$n/contact_sheet.png" "out/render/$n/metrics.md" "out/render/$n/metrics.json" "reports/scenes/$n/"
    echo "reports/scenes/$n"
  done
  took scenes "$t0"
fi
if [[ "$what" == all || "$what" == analytic ]]; then
  t0=$SECONDS
  cargo run --release --quiet -p scene --example analytic_report -- reports/analytic-normals.md
  echo reports/analytic-normals.md
  took analytic "$t0"
fi
if [[ "$what" == all || "$what" == area ]]; then
  t0=$SECONDS
  bash scripts/ensure-tools.sh
  $B area --config configs/default.toml --report reports/area-default.md --work out/area-report
  took area "$t0"
fi
if [[ "$what" == reliability ]]; then
  t0=$SECONDS
  bash scripts/ensure-tools.sh
  mkdir -p out/reliability
  BUMPMUX_CORPUS_REPORT="$PWD/out/reliability/corpus.md" \
    cargo test --release --quiet --test bad_inputs every_bad_input
  bash scripts/fuzz.sh "${BUMPMUX_FUZZ_SECS:-120}"
  # A fresh seed each time (BUMPMUX_SEED replays one): a fixed seed finds only what it
  # has already found.
  seed="${BUMPMUX_SEED:-$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}"
  echo "soak seed $seed (replay: BUMPMUX_SEED=$seed scripts/gen-reports.sh reliability)"
  $B soak --configs "${BUMPMUX_SOAK_CONFIGS:-100}" --vectors 2000 --seed "$seed" \
    --json out/reliability/soak.json --work out/reliability/soak
  $B reliability-report --corpus out/reliability/corpus.md --fuzz out/fuzz/summary.json \
    --soak out/reliability/soak.json --out reports/reliability.md
  took reliability "$t0"
fi
if [[ "$what" == tradeoff ]]; then
  t0=$SECONDS
  bash scripts/ensure-tools.sh
  T=out/tradeoff
  wall=configs/scenes/brick_wall.toml
  mkdir -p "$T/fits" reports/tradeoff
  $B sweep --base configs/texel8.toml --vary vector.width=8..16 --units proposed,classic \
    --scene "$wall" -n 20000 -o "$T/sweep" > "$T/sweep.md"
  for s in configs/scenes/*.toml; do
    n=$(basename "$s" .toml)
    $B fit --scene "$s" --max-lsb 1 -o "reports/tradeoff/fit-$n.toml" \
      --json "$T/fits/$n.json" --work "$T/work/$n" > "$T/fits/$n.md"
    echo "reports/tradeoff/fit-$n.toml"
  done
  $B fit --scene "$wall" --unit classic --max-lsb 1 -o reports/tradeoff/fit-brick_wall-classic.toml \
    --json "$T/fits/brick_wall-classic.json" --work "$T/work/brick_wall-classic" \
    > "$T/fits/brick_wall-classic.md"
  $B area --config reports/tradeoff/fit-brick_wall.toml --format json --work "$T/area-p" > "$T/area-proposed.json"
  $B area --config reports/tradeoff/fit-brick_wall-classic.toml --format json --work "$T/area-c" > "$T/area-classic.json"
  $B bench --config configs/default.toml --unit proposed --scene "$wall" --sims 2000 > "$T/fidelity.md"
  $B tradeoff-report --sweep "$T/sweep/points.json" --fits "$T/fits" \
    --area-proposed "$T/area-proposed.json" --area-classic "$T/area-classic.json" \
    --fidelity "$T/fidelity.md" --out reports/tradeoff.md
  echo reports/tradeoff.md
  took tradeoff "$t0"
fi
if [[ "$what" == silicon ]]; then
  t0=$SECONDS
  # The default config's units on sky130 hd beside the built-in library (about 45 minutes
  # on 2 cores with the energy runs). The library comes from $BUMPMUX_PDK_DIR (sky130hd_tt.lib or .lib.gz).
  bash scripts/ensure-tools.sh
  pdk="${BUMPMUX_PDK_DIR:?set BUMPMUX_PDK_DIR to the folder holding sky130hd_tt.lib.gz}"
  lib="$pdk/sky130hd_tt.lib.gz"; [ -f "$lib" ] || lib="$pdk/sky130hd_tt.lib"
  S=out/silicon; mkdir -p "$S"
  $B area --config configs/default.toml --format json --work "$S/built-in" > "$S/built-in.json"
  # With energy per fragment on a bump-mapped scene: 200 fragments through each unit's
  # gate-level netlist in Icarus with a VCD (about 35 minutes on the default config).
  $B area --config configs/default.toml --format json --liberty "$lib" --work "$S/sky130" \
    --power 200 --scene configs/scenes/grazing_light.toml > "$S/sky130.json"
  $B silicon-report --built-in "$S/built-in.json" --foundry "$S/sky130.json" \
    --command "scripts/gen-reports.sh silicon (bumpmux area --config configs/default.toml --format json [--liberty sky130hd_tt.lib.gz --power 200 --scene configs/scenes/grazing_light.toml])" \
    --out reports/silicon.md
  # The equal-clock series on sky130, registers placed by the committed fit to the
  # library (docs/calibration/, made by `delay`), so the series does not hang on the cache.
  # The targets are the default series' first three (unpipelined, then 35.35, 16.8 and
  # 8 ns): about 70 minutes with nothing cached, of which the 8 ns point took 35. Its
  # fourth, 4.55 ns (20% above the floor), is left out: it places more stages still, and
  # with timing closure's further placements would make the section hours long. The
  # report names the series as given and how far above the floor it stops.
  $B --liberty "$lib" clocks --config configs/default.toml --clocks 0,35350,16800,8000 \
    --out reports/clocks-sky130.md \
    --calibration docs/calibration/sky130_fd_sc_hd__tt_025C_1v80.json --work "$S/clocks"
  echo reports/silicon.md reports/clocks-sky130.md
  took silicon "$t0"
fi
if [[ "$what" == all || "$what" == proofs ]]; then
  t0=$SECONDS
  # Every distinct block of every shipped config proved equal to its RTL (bumpmux equiv
  # --all, two proofs at a time).
  bash scripts/ensure-tools.sh
  P=out/proofs; mkdir -p "$P"
  # An undecided block is a row of the report, never a proof: the table is kept whole,
  # and the script fails after writing it.
  proofs_status=0
  {
    echo "# Formal equivalence: every block's mapped netlist against its RTL"
    echo
    echo "Made by \`scripts/gen-reports.sh proofs\`: \`bumpmux equiv --config C --all\` for every"
    echo "shipped config, on the built-in cell library. The method and what it trusts are in"
    echo "[docs/verification.md](../docs/verification.md)."
    for c in default pipelined wide texel8 minimal; do
      echo
      echo "## $c"
      echo
      $B equiv --config "$c" --all --work "$P/work" || proofs_status=1
    done
  } > "$P/proofs.md"
  mv "$P/proofs.md" reports/proofs.md
  echo reports/proofs.md
  [ "$proofs_status" -eq 0 ] || { echo "reports/proofs.md: a block is not proved" >&2; exit 1; }
  took proofs "$t0"
fi
if [[ "$what" == all || "$what" == timing ]]; then
  t0=$SECONDS
  # Every unit of the shipped pipelined config synthesized, timed by OpenSTA and closed at
  # its clock target (CI times one unit per run, drawn from its seed; about 13 minutes).
  bash scripts/ensure-tools.sh
  BUMPMUX_CLOSURE_UNITS=all cargo test --quiet --test area the_shipped_pipelined_config_meets_its_clock_by_opensta
  took timing "$t0"
fi
if [[ "$what" == all || "$what" == netlists ]]; then
  t0=$SECONDS
  # Every pinned netlist of tests/data/verilator_*_netlist.toml synthesized and simulated in
  # Verilator with every pass on (CI checks one per run, drawn from its seed).
  bash scripts/ensure-tools.sh
  BUMPMUX_SPLIT_NETS=all cargo test --quiet --test gate_level pinned_split_net_netlists_pass_with_every_verilator_pass_on
  took netlists "$t0"
fi
if [[ "$what" == clocks ]]; then
  t0=$SECONDS
  # The three units at equal clock: unpipelined down to the fastest clock the library
  # allows, each point synthesized, timed by OpenSTA and closed, proposed and classic in
  # both texel forms (55 minutes on 2 cores with every pipelined point synthesized afresh and another run beside it).
  bash scripts/ensure-tools.sh
  $B clocks --config configs/default.toml --out reports/clocks.md --work out/clocks
  echo reports/clocks.md
  took clocks "$t0"
fi
if [[ "$what" == delay ]]; then
  t0=$SECONDS
  # The delay model fitted to the built-in library and held to OpenSTA: every op alone,
  # chains, every block of the default config (about 6 minutes on 2 cores); with
  # BUMPMUX_PDK_DIR, the same for sky130 hd (5 minutes more with the blocks' syntheses
  # cached, about 20 without). The built-in fit is the one the binary ships.
  bash scripts/ensure-tools.sh
  $B calibrate --configs configs/default.toml --save crates/rtlgen/calibration/bumpmux_ge.json \
    --out docs/delay-model.md --work out/calibrate/built-in
  if [ -n "${BUMPMUX_PDK_DIR:-}" ]; then
    lib="$BUMPMUX_PDK_DIR/sky130hd_tt.lib.gz"; [ -f "$lib" ] || lib="$BUMPMUX_PDK_DIR/sky130hd_tt.lib"
    # Held to the blocks of minimal and texel8 as well as default's: configs the fit never
    # saw, whose blocks differ in structure (bilinear, squaring specular, Newton normalizer).
    $B --liberty "$lib" calibrate --configs configs/default.toml,configs/minimal.toml,configs/texel8.toml \
      --save docs/calibration/sky130_fd_sc_hd__tt_025C_1v80.json \
      --out docs/delay-model-sky130.md --work out/calibrate/sky130
  fi
  echo docs/delay-model.md
  took delay "$t0"
fi
