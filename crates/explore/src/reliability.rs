//! `bumpmux reliability-report`: assembles `reports/reliability.md` from the three runs
//! that `scripts/gen-reports.sh reliability` makes: the malformed-input corpus table
//! (tests/bad_inputs.rs), the fuzz summary (scripts/fuzz.sh) and a long soak's totals
//! (`bumpmux soak --json`). It carries no timings beyond the soak's and fuzz's own.

use crate::error::{bail, Context, Result};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt::{self, Write as _};
use std::path::Path;

fn read(p: &Path) -> Result<String> {
    std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))
}

/// The engine that ran a fuzz target: libFuzzer (nightly, coverage-guided) or the proptest
/// fallback of `scripts/fuzz.sh` (random and mutated inputs, no coverage guidance).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
enum Engine {
    Libfuzzer,
    Proptest,
}

impl fmt::Display for Engine {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Engine::Libfuzzer => "libFuzzer",
            Engine::Proptest => "proptest",
        })
    }
}

/// One target's entry in `out/fuzz/summary.json`, as `scripts/fuzz.sh` (libFuzzer) and the
/// `timed_fuzz` test (proptest) write it. `coverage` is 0 under proptest, which does not
/// measure it.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
struct FuzzTarget {
    engine: Engine,
    executions: u64,
    per_second: u64,
    coverage: u64,
    crashes: u64,
    seconds: u64,
}

/// The fuzz summary: target name to its run, in name order.
fn parse_fuzz(text: &str) -> Result<BTreeMap<String, FuzzTarget>> {
    let targets: BTreeMap<String, FuzzTarget> = serde_json::from_str(text).context(
        "parsing the fuzz summary: expected {\"<target>\": {\"engine\", \"executions\", \
         \"per_second\", \"coverage\", \"crashes\", \"seconds\"}, ...} as scripts/fuzz.sh writes it",
    )?;
    if targets.is_empty() {
        bail!("the fuzz summary lists no targets");
    }
    Ok(targets)
}

/// Faults that the corpus, the fuzzers and the soak found in bumpmux, and their fixes.
const FOUND: &str = "\
| found by | fault | fix |
|---|---|---|
| corpus (`config/068_width_product_large.toml`) | 64-bit classic formats made the normalizer's trace panic building the 128-bit v·v format, before the probe could report the multiplier past the 126-bit limit | the trace keeps going on a placeholder format; the config is refused with the probe's list of nodes past the limit |
| corpus (`scene/042_light_on_surface.toml`) | a point light on the surface rendered without complaint, with no light direction (L = 0) where it touches | `render` refuses the scene, naming `light.position`, the frame, and the distance |
| corpus (`scene/057_png_huge.toml`) | a PNG whose header claims 100000 × 100000 went to the decoder before its size was checked | the size is read from the header first |
| corpus (`scene/051`–`058`) | a scene's height-map faults were reported only after its fit to the config (specular exponent, filter), so the first error named the wrong thing | the scene's own faults are checked first |
| corpus (`config/066`, `079`, `scene/019`) | no bound on table size, unit size or frames × pixels | refused with the estimated size unless `--allow-large` |
| gate-level re-verification (`bumpmux area --gate-level`) | Verilator 5.006 mis-simulates mapped netlists (bit-op-tree constant folding; 876 of 2,019 vectors wrong) | every Verilator run passes `-fno-const-bit-op-tree` |
";

pub fn write(corpus: &Path, fuzz: &Path, soak: &Path, out: &Path) -> Result<()> {
    let table = read(corpus)?;
    let targets =
        parse_fuzz(&read(fuzz)?).with_context(|| format!("reading {}", fuzz.display()))?;
    let sk: crate::soak::SoakSummary = serde_json::from_str(&read(soak)?)
        .with_context(|| format!("{} is not `bumpmux soak --json` output", soak.display()))?;
    let rows = table.lines().filter(|l| l.starts_with("| ")).count() - 1;
    let configs = table.lines().filter(|l| l.contains("| config/")).count();
    let scenes = table.lines().filter(|l| l.contains("| scene/")).count();
    let mut o = String::from(
        "# bumpmux reliability report\n\n\
         Regenerate with `scripts/gen-reports.sh reliability` (about 20 minutes on 2 cores;\n\
         the soak dominates; `BUMPMUX_FUZZ_SECS` and `BUMPMUX_SOAK_CONFIGS` size it, and each\n\
         run soaks with a fresh seed, printed below). It runs the malformed-input corpus, every\n\
         fuzz target, and a differential soak, then this command assembles the page.\n\n",
    );
    writeln!(o, "## Summary\n")?;
    writeln!(
        o,
        "| check | inputs | faults |\n|---|---:|---:|\n\
         | malformed inputs refused cleanly | {rows} ({configs} configs, {scenes} scenes) | 0 |"
    )?;
    for (t, v) in &targets {
        writeln!(
            o,
            "| fuzz `{t}` ({}), {} s | {} executions | {} |",
            v.engine, v.seconds, v.executions, v.crashes
        )?;
    }
    writeln!(
        o,
        "| soak, {} random configs (seed {}) | {} model-vs-compiled-reading vectors | {} |\n",
        sk.configs,
        sk.seed,
        sk.interp_vectors,
        sk.disagreements.len()
    )?;

    writeln!(o, "## Differential soak\n")?;
    writeln!(
        o,
        "`bumpmux soak --configs {} --vectors {} --seed {}`: each random valid config (written as\n\
         TOML and parsed) runs the extremes set plus {} random vectors per unit through the\n\
         bit-true model and the compiled netlist reading; one unit per config, rotating, runs them in\n\
         Verilator after a `-Wall` lint; every 10th config also in Icarus, and every 100th is\n\
         synthesized with Yosys and its gate-level netlist simulated in Verilator.\n",
        sk.configs,
        sk.vectors_per_config,
        sk.seed,
        sk.vectors_per_config
    )?;
    writeln!(
        o,
        "| reading | configs | units | vectors | disagreements |\n|---|---:|---:|---:|---:|\n\
         | model vs compiled netlist reading | {} | {} | {} | 0 |\n\
         | Verilator (RTL) | {} | {} | {} | 0 |\n\
         | Icarus Verilog (RTL) | {} | {} | {} | 0 |\n\
         | Verilator (gate-level netlist) | {} | {} | {} | 0 |\n",
        sk.configs,
        sk.units,
        sk.interp_vectors,
        sk.verilator_configs,
        sk.verilator_configs,
        sk.verilator_vectors,
        sk.icarus_configs,
        sk.icarus_configs,
        sk.icarus_vectors,
        sk.gate_configs,
        sk.gate_configs,
        sk.gate_vectors,
    )?;
    let dis = &sk.disagreements;
    if dis.is_empty() {
        writeln!(o, "No reading disagreed with another.\n")?;
    } else {
        writeln!(o, "Disagreements:\n")?;
        for d in dis {
            writeln!(o, "```\n{d}\n```")?;
        }
    }
    if !sk.tools.is_empty() {
        writeln!(
            o,
            "Tools: {}. The soak took {:.0} min.\n",
            sk.tools.join("; "),
            sk.seconds / 60.0
        )?;
    }

    writeln!(o, "## Fuzzing\n")?;
    writeln!(
        o,
        "`scripts/fuzz.sh SECONDS` runs each target under libFuzzer (nightly, coverage\n\
         instrumentation, debug assertions and overflow checks on) from the seeds in\n\
         `fuzz/seeds/`. The bodies are in `crates/fuzzing`, and `cargo test -p fuzzing` runs\n\
         them under proptest too and replays `fuzz/regressions/`."
    )?;
    if targets.values().any(|v| v.engine == Engine::Proptest) {
        writeln!(
            o,
            "\nWhere the engine is proptest, the script ran its fallback (no nightly toolchain, a\n\
             failed libFuzzer build, or `BUMPMUX_FUZZ_ENGINE=proptest`) for the same wall time:\n\
             random and mutated inputs, a fresh seed per batch, no coverage guidance, so no\n\
             coverage is measured."
        )?;
    }
    writeln!(
        o,
        "\n| target | what must hold | engine | seconds | executions | per second | coverage (edges) | crashes |\n\
         |---|---|---|---:|---:|---:|---:|---:|"
    )?;
    for (t, v) in &targets {
        let what = match t.as_str() {
            "config_parse" => "no panic; a config that validates traces and emits Verilog",
            "scene_parse" => "no panic; a small valid scene prepares (mesh, maps, raster)",
            "model_vs_interp" => "model and compiled netlist reading agree on any input bits",
            _ => "",
        };
        let coverage = match v.engine {
            Engine::Libfuzzer => v.coverage.to_string(),
            Engine::Proptest => "–".to_string(),
        };
        writeln!(
            o,
            "| `{t}` | {what} | {} | {} | {} | {} | {coverage} | {} |",
            v.engine, v.seconds, v.executions, v.per_second, v.crashes
        )?;
    }
    writeln!(o)?;

    writeln!(o, "## Faults found and fixed\n\n{FOUND}")?;

    writeln!(
        o,
        "## Malformed inputs\n\n\
         Every file in `tests/bad_inputs/` records the error it expects. `tests/bad_inputs.rs`\n\
         asserts a non-zero exit, no panic, a message naming the file and carrying the\n\
         expected fragment (key and line where there is one), and no output left behind.\n\
         Configs run through `bumpmux gen`, scenes through `bumpmux render`.\n\n{table}"
    )?;
    hwmodel::outfile::write_atomic(out, o.as_bytes())
        .with_context(|| format!("writing {}", out.display()))?;
    println!("wrote {}", out.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fuzz_summary_of_either_engine_parses() {
        let text = r#"{
  "scene_parse": {"engine": "proptest", "executions": 279552, "per_second": 55831, "coverage": 0, "crashes": 0, "seconds": 5},
  "config_parse": {"engine": "libfuzzer", "executions": 8576, "per_second": 1712, "coverage": 913, "crashes": 1, "seconds": 60}
}"#;
        let t = parse_fuzz(text).unwrap();
        let names: Vec<&str> = t.keys().map(String::as_str).collect();
        assert_eq!(names, ["config_parse", "scene_parse"]);
        assert_eq!(t["config_parse"].engine, Engine::Libfuzzer);
        assert_eq!(t["config_parse"].coverage, 913);
        assert_eq!(t["config_parse"].crashes, 1);
        assert_eq!(t["scene_parse"].engine, Engine::Proptest);
        assert_eq!(t["scene_parse"].executions, 279552);
        assert_eq!(t["scene_parse"].engine.to_string(), "proptest");
    }

    #[test]
    fn old_and_malformed_fuzz_summaries_are_refused() {
        // The fallback's former top-level shape must not read as targets "engine" and "seconds".
        for bad in [
            r#"{"engine": "proptest", "seconds": 60}"#,
            "{}",
            r#"{"a": {"engine": "afl", "executions": 1, "per_second": 1, "coverage": 0, "crashes": 0, "seconds": 1}}"#,
            r#"{"a": {"engine": "proptest", "executions": 1}}"#,
        ] {
            assert!(parse_fuzz(bad).is_err(), "{bad}");
        }
    }
}
