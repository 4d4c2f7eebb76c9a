//! Committed reports are current: every report under `reports/` and its folders that
//! names the config it was made from (`config `NAME`, hash H` or `config `NAME` (hash H)`
//! in its header) must carry that config's hash today, so a change to `configs/NAME.toml` without its reports
//! fails here, as `rtl_out_is_current` does for the RTL.
//!
//! A report listed in [`STALE`] is known to predate the current default and takes long
//! to regenerate. The test holds it to being stale or unhashed, so that once it is
//! regenerated it must leave the list. None is listed today.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Reports regenerated less often than their config changes, each with the command that
/// brings it up to date.
const STALE: [(&str, &str); 0] = [];

/// The (config, hash) pairs a report's text names.
fn named_configs(text: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(k) = rest.find("config `") {
        rest = &rest[k + "config `".len()..];
        let Some(end) = rest.find('`') else { break };
        let name = rest[..end].to_string();
        let after = &rest[end + 1..];
        let tail = after
            .strip_prefix(" (hash ")
            .or_else(|| after.strip_prefix(", hash "));
        if let Some(t) = tail {
            let hash: String = t.chars().take_while(|c| c.is_ascii_hexdigit()).collect();
            if hash.len() >= 8 {
                out.push((name, hash));
            }
        }
    }
    out
}

fn config_hash(name: &str) -> Option<String> {
    let path = root().join(format!("configs/{name}.toml"));
    path.exists()
        .then(|| hwmodel::config::load(&path).unwrap().hash())
}

/// Every markdown report under `reports/`, the scenes' metrics in their folders included.
fn reports() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = walkdir::WalkDir::new(root().join("reports"))
        .into_iter()
        .map(|e| e.unwrap())
        .filter(|e| !e.file_type().is_dir() && e.path().extension().is_some_and(|x| x == "md"))
        .map(walkdir::DirEntry::into_path)
        .collect();
    v.sort();
    v
}

fn current(path: &Path) -> Result<bool, String> {
    let text = std::fs::read_to_string(path).unwrap();
    let named = named_configs(&text);
    let mut checked = false;
    for (name, hash) in &named {
        let Some(now) = config_hash(name) else {
            continue; // a config made on the fly (a fitted or edited one)
        };
        if &now != hash {
            return Err(format!(
                "names config `{name}` at hash {hash}, which is {now} now"
            ));
        }
        checked = true;
    }
    Ok(checked)
}

#[test]
fn committed_reports_carry_their_configs_current_hash() {
    let mut checked = 0;
    for path in reports() {
        let file = path
            .strip_prefix(root().join("reports"))
            .unwrap()
            .to_string_lossy()
            .into_owned();
        let stale = STALE.iter().find(|(f, _)| *f == file);
        match (current(&path), stale) {
            (Ok(true), None) => checked += 1,
            (Ok(false), None) => {}
            (Err(why), None) => {
                panic!("reports/{file} is stale: it {why}; regenerate it (scripts/gen-reports.sh)")
            }
            (Ok(true), Some((_, cmd))) => panic!(
                "reports/{file} is current now ({cmd} was run): take it off STALE in {}",
                file!()
            ),
            (_, Some(_)) => {}
        }
    }
    // The area, clock, proof, silicon, trade-off and analytic reports and the nine
    // scenes' metrics each name one.
    assert!(
        checked >= 15,
        "only {checked} reports name a shipped config's hash"
    );
}

/// The check reads what a report names, so it can fail: a header with another hash is
/// found stale, and one with today's passes.
#[test]
fn a_report_with_an_old_hash_is_found_stale() {
    let now = config_hash("default").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let old = dir.path().join("old.md");
    std::fs::write(&old, "# Area of config `default` (hash 0123456789abcdef)\n").unwrap();
    let why = current(&old).unwrap_err();
    assert!(
        why.contains("0123456789abcdef") && why.contains(&now),
        "{why}"
    );
    let new = dir.path().join("new.md");
    std::fs::write(
        &new,
        format!("# The units (config `default`, hash {now})\n"),
    )
    .unwrap();
    assert_eq!(current(&new), Ok(true));
    let none = dir.path().join("none.md");
    std::fs::write(&none, "# A report of no config\n").unwrap();
    assert_eq!(current(&none), Ok(false));
}
