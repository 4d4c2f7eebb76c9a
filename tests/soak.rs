//! `bumpmux soak` in CI: a short differential soak of random valid configs (some with
//! clock targets) through the model, the compiled netlist reading, Verilator (every config) and
//! Icarus (every fourth), the smallest configs that cover every texture filter, specular
//! method and normalizer method at gate level, and a check that an injected disagreement
//! is reported with its reproduction command.
//! `reports/reliability.md` quotes a long soak (`scripts/gen-reports.sh reliability`).

use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn simulators() -> bool {
    use eda::tools::{find, Tool};
    for t in [Tool::Iverilog, Tool::Vvp, Tool::Verilator] {
        if let Err(e) = find(t) {
            if std::env::var("CI").is_ok_and(|v| v == "true") {
                panic!("{e} (simulator tests are not skipped in CI)");
            }
            eprintln!("skipping: {e}");
            return false;
        }
    }
    true
}

fn soak(args: &[&str], work: &std::path::Path) -> (bool, String) {
    let json = work.join("soak.json");
    let o = Command::new(env!("CARGO_BIN_EXE_bumpmux"))
        .current_dir(root())
        .arg("soak")
        .args(args)
        .arg("--work")
        .arg(work.join("soak"))
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
    (o.status.success(), text)
}

#[test]
fn short_soak_finds_no_disagreement() {
    if !simulators() {
        return;
    }
    let work = tempfile::tempdir().unwrap();
    let seed = std::env::var("BUMPMUX_SEED").unwrap_or_else(|_| "20261214".into());
    let (ok, text) = soak(
        &[
            "--configs",
            "8",
            "--vectors",
            "1000",
            "--seed",
            &seed,
            "--icarus-every",
            "4",
            "--gate-every",
            "0",
            "--gate-cover",
        ],
        work.path(),
    );
    assert!(
        ok,
        "soak (seed {seed}) failed:\n{text}\nreplay: BUMPMUX_SEED={seed} cargo test --test soak"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(work.path().join("soak.json")).unwrap())
            .unwrap();
    // Method coverage may bring in configs past the 8 (from the same stream).
    let configs = s["configs"].as_u64().unwrap();
    assert!((8..=15).contains(&configs), "{text}");
    assert_eq!(s["verilator_configs"], configs, "{text}");
    assert!(s["icarus_configs"].as_u64().unwrap() >= 2, "{text}");
    // Every texture filter, specular method and normalizer method was synthesized and
    // run at gate level.
    let covered: Vec<&str> = s["gate_coverage"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m.as_str().unwrap())
        .collect();
    for m in [
        "filter nearest",
        "filter bilinear",
        "filter trilinear",
        "specular squaring",
        "specular logexp",
        "normalizer newton",
        "normalizer linear",
    ] {
        assert!(
            covered.contains(&m),
            "{m} not run at gate level: {covered:?}\n{text}"
        );
    }
    assert!(s["units"].as_u64().unwrap() >= 8, "{text}");
    // Each unit runs the extremes set plus the 1000 random vectors.
    assert!(s["interp_vectors"].as_u64().unwrap() >= 8 * 1000, "{text}");
    assert!(
        s["verilator_vectors"].as_u64().unwrap() >= 8 * 1000,
        "{text}"
    );
    assert_eq!(s["disagreements"].as_array().unwrap().len(), 0, "{text}");
    // Directories of configs that agreed are removed.
    assert_eq!(
        std::fs::read_dir(work.path().join("soak")).unwrap().count(),
        0
    );
}

/// Config 7 of seed 1 alone (one pipelined phong unit, whose netlist Verilator builds in
/// about half the time of the three-unit config 3), 200 vectors, with a fault of `kind`
/// planted.
fn faulted_soak(
    kind: &str,
    icarus_every: &str,
    gate_every: &str,
    work: &std::path::Path,
) -> (bool, String) {
    soak(
        &[
            "--configs",
            "1",
            "--first",
            "7",
            "--vectors",
            "200",
            "--icarus-every",
            icarus_every,
            "--gate-every",
            gate_every,
            "--inject-fault",
            kind,
        ],
        work,
    )
}

#[test]
fn soak_reports_a_disagreement_with_its_reproduction() {
    if !simulators() {
        return;
    }
    let work = tempfile::tempdir().unwrap();
    let (ok, text) = faulted_soak("expected", "0", "0", work.path());
    assert!(!ok, "an injected fault went unnoticed:\n{text}");
    assert!(text.contains("DISAGREEMENT: config 7"), "{text}");
    assert!(
        text.contains("verilator: ") && text.contains(" failed of "),
        "{text}"
    );
    assert!(
        text.contains("reproduce: bumpmux soak --seed 1 --first 7 --configs 1"),
        "{text}"
    );
    // The failing config's directory, with its TOML, is kept for reproduction.
    assert!(work.path().join("soak/00007/config.toml").exists());
    // An adder of the RTL made an XOR: the simulators see the Verilog disagree, and so
    // does its netlist, in Verilator and then, for the second opinion, in Icarus.
    let work = tempfile::tempdir().unwrap();
    let (ok, text) = faulted_soak("rtl", "1", "1", work.path());
    assert!(!ok, "a flipped operator in the RTL went unnoticed:\n{text}");
    for sim in ["verilator: ", "icarus: "] {
        assert!(
            text.contains(sim) && text.contains(" failed of "),
            "{sim}{text}"
        );
    }
    assert!(
        text.contains("gate-level netlist in verilator: ")
            && text.contains("the same netlist in Icarus: ")
            && text.contains("vectors wrong too: the netlist is wrong"),
        "{text}"
    );
}
