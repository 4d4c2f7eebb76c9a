//! The malformed-input corpus, `tests/bad_inputs/`: every config and scene there must be
//! refused with a non-zero exit, no panic, a message that names the file and carries the
//! fragments the file records (`# expect: ...` on its second line, and on the lines right
//! after it when the reason needs more than one fragment, or in `<file>.expect` for files
//! that cannot hold a comment), and no output file left behind.
//!
//! With `BUMPMUX_CORPUS_REPORT=FILE.md` the test also writes a table of every case and the
//! first line of its error, which `reports/reliability.md` includes.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

struct Case {
    kind: &'static str,
    file: PathBuf,
    what: String,
    /// The first fragment; `also` the further ones, all of which must appear.
    expect: String,
    also: Vec<String>,
}

fn header(text: &str, tag: &str) -> Option<String> {
    text.lines()
        .take(3)
        .find_map(|l| l.strip_prefix(tag))
        .map(|s| s.trim().to_string())
}

fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    for kind in ["config", "scene"] {
        let dir = root().join("tests/bad_inputs").join(kind);
        let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_none_or(|x| x != "expect"))
            .collect();
        files.sort();
        for file in files {
            let side = PathBuf::from(format!("{}.expect", file.display()));
            let meta = if side.exists() {
                std::fs::read_to_string(&side).unwrap()
            } else {
                String::from_utf8_lossy(&std::fs::read(&file).unwrap()).into_owned()
            };
            let expect = header(&meta, "# expect:")
                .unwrap_or_else(|| panic!("{} records no `# expect:` line", file.display()));
            let what = header(&meta, "# case:").unwrap_or_default();
            // Further `# expect:` lines directly after the first.
            let also = meta
                .lines()
                .skip_while(|l| !l.starts_with("# expect:"))
                .skip(1)
                .map_while(|l| l.strip_prefix("# expect:"))
                .map(|x| x.trim().to_string())
                .collect();
            out.push(Case {
                kind,
                file,
                what,
                expect,
                also,
            });
        }
    }
    out
}

/// Every file under `dir`, recursively.
fn files_under(dir: &Path) -> Vec<PathBuf> {
    walkdir::WalkDir::new(dir)
        .into_iter()
        .flatten()
        .filter(|e| !e.file_type().is_dir())
        .map(walkdir::DirEntry::into_path)
        .collect()
}

/// Run one case; returns (first error line, failures).
fn run(case: &Case, work: &Path) -> (String, Vec<String>) {
    let out = work.join("out");
    let rel = case.file.strip_prefix(root()).unwrap().to_path_buf();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_bumpmux"));
    cmd.current_dir(root());
    match case.kind {
        // `gen` parses, validates, builds every unit's datapath and would write Verilog.
        "config" => cmd.arg("gen").arg(&rel).arg("--out").arg(&out),
        _ => cmd
            .args(["render", "--config", "configs/default.toml", "--scene"])
            .arg(&rel)
            .arg("--out")
            .arg(&out),
    };
    let o = cmd.output().expect("running bumpmux");
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    let mut bad = Vec::new();
    if o.status.success() {
        bad.push("exited 0".to_string());
    }
    if o.status.code() == Some(101) || stderr.contains("panicked") {
        bad.push("panicked".to_string());
    }
    if !stderr.contains(&rel.display().to_string())
        && !stderr.contains(&case.file.display().to_string())
    {
        bad.push("the message does not name the file".to_string());
    }
    for e in std::iter::once(&case.expect).chain(&case.also) {
        if !stderr.contains(e) {
            bad.push(format!("the message lacks `{e}`"));
        }
    }
    let left = files_under(&out);
    if !left.is_empty() {
        bad.push(format!("left output behind: {left:?}"));
    }
    // The first line, and the line with the expected fragment when that is another one
    // (TOML syntax errors put the reason under a source excerpt).
    let mut first = stderr
        .lines()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("")
        .to_string();
    if !first.contains(&case.expect) {
        if let Some(l) = stderr.lines().find(|l| l.contains(&case.expect)) {
            first = format!("{first} … {}", l.trim());
        }
    }
    let failures = bad
        .into_iter()
        .map(|b| format!("{}: {b}\n  stderr: {}", rel.display(), stderr.trim_end()))
        .collect();
    (first, failures)
}

#[test]
fn every_bad_input_is_refused_cleanly() {
    let cases = cases();
    assert!(
        cases.len() >= 100,
        "the corpus has {} files; it should have at least 100",
        cases.len()
    );
    let work = tempfile::tempdir().unwrap();
    let mut failures = Vec::new();
    let mut rows = Vec::new();
    for (k, c) in cases.iter().enumerate() {
        let w = work.path().join(k.to_string());
        let (first, f) = run(c, &w);
        failures.extend(f);
        rows.push((c, first));
    }
    if let Ok(p) = std::env::var("BUMPMUX_CORPUS_REPORT") {
        let mut md = String::from("| # | input | case | bumpmux said |\n|---:|---|---|---|\n");
        for (k, (c, first)) in rows.iter().enumerate() {
            let name = c.file.file_name().unwrap().to_string_lossy();
            let said = first
                .replace(&root().display().to_string(), "")
                .replace('|', "\\|")
                .replace('`', "'");
            md += &format!(
                "| {} | {}/{} | {} | {} |\n",
                k + 1,
                c.kind,
                name,
                c.what.replace('|', "\\|"),
                said
            );
        }
        std::fs::write(&p, md).unwrap();
    }
    assert!(
        failures.is_empty(),
        "{} of {} bad inputs were not refused cleanly:\n\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n\n")
    );
}

/// Inputs that cannot live in the corpus as files: a missing path and a directory.
#[test]
fn missing_files_and_directories_are_refused() {
    let work = tempfile::tempdir().unwrap();
    let out = work.path().join("out");
    for (args, expect) in [
        (
            vec!["gen", "no/such/config.toml"],
            "cannot read config `no/such/config.toml`",
        ),
        (vec!["gen", "configs"], "cannot read config `configs`"),
        (
            vec!["render", "--scene", "no/such/scene.toml"],
            "cannot read scene `no/such/scene.toml`",
        ),
        (
            vec!["render", "--scene", "configs/scenes"],
            "cannot read scene `configs/scenes`",
        ),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_bumpmux"))
            .current_dir(root())
            .args(&args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains(expect), "{args:?}: {stderr}");
        assert!(files_under(&out).is_empty(), "{args:?} left output");
    }
}

/// The size bounds are bounds, not faults: `--allow-large` accepts the same inputs.
#[test]
fn allow_large_accepts_what_the_bounds_refuse() {
    for args in [
        vec![
            "--allow-large",
            "check-config",
            "tests/bad_inputs/config/066_lut_bits_large.toml",
        ],
        vec![
            "--allow-large",
            "check-config",
            "tests/bad_inputs/config/079_unit_ge_large.toml",
        ],
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_bumpmux"))
            .current_dir(root())
            .args(&args)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}
