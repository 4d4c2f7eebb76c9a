//! The shape of the code: each library crate's modules import only from below them (no
//! module cycle), and the crates that only read netlists (`scene`, `fuzzing`) do not
//! depend on the crate that drives the tools.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Every `.rs` file under `dir`, in a stable order.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = walkdir::WalkDir::new(dir)
        .into_iter()
        .map(|e| e.unwrap())
        .filter(|e| !e.file_type().is_dir() && e.path().extension().is_some_and(|x| x == "rs"))
        .map(walkdir::DirEntry::into_path)
        .collect();
    out.sort();
    out
}

/// The top-level module a source file belongs to (`src/blocks/dot.rs` is `blocks`).
fn module_of(src: &Path, file: &Path) -> String {
    let rel = file.strip_prefix(src).unwrap();
    let first = rel
        .components()
        .next()
        .unwrap()
        .as_os_str()
        .to_string_lossy();
    first.trim_end_matches(".rs").to_string()
}

/// Top-level modules named by `crate::` paths in `text`, including grouped
/// `use crate::{a, b::c}` imports. Comments are skipped, so doc links do not count.
fn crate_refs(text: &str) -> BTreeSet<String> {
    let mut refs = BTreeSet::new();
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(i) = rest.find("crate::") {
            let after = &rest[i + "crate::".len()..];
            if let Some(group) = after.strip_prefix('{') {
                // Names at depth 0 of the group.
                let mut depth = 0;
                let mut word = String::new();
                let mut at_start = true;
                for c in group.chars() {
                    match c {
                        '{' => depth += 1,
                        '}' if depth == 0 => break,
                        '}' => depth -= 1,
                        ',' if depth == 0 => at_start = true,
                        c if depth == 0 && at_start && (c.is_alphanumeric() || c == '_') => {
                            word.push(c)
                        }
                        _ => {
                            if !word.is_empty() {
                                refs.insert(std::mem::take(&mut word));
                            }
                            if depth == 0 && c != ' ' {
                                at_start = false;
                            }
                        }
                    }
                }
                if !word.is_empty() {
                    refs.insert(word);
                }
            } else {
                let name: String = after
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                if !name.is_empty() {
                    refs.insert(name);
                }
            }
            rest = after;
        }
    }
    refs
}

/// A cycle in `graph`, as the modules along it, if there is one.
fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    // 0 = unvisited, 1 = on the stack, 2 = done.
    fn visit(
        m: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        path: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(m.to_string(), 1);
        path.push(m.to_string());
        for n in graph.get(m).into_iter().flatten() {
            match state.get(n.as_str()).copied().unwrap_or(0) {
                1 => {
                    let at = path.iter().position(|p| p == n).unwrap();
                    let mut c = path[at..].to_vec();
                    c.push(n.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = visit(n, graph, state, path) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        path.pop();
        state.insert(m.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for m in graph.keys() {
        if state.get(m.as_str()).copied().unwrap_or(0) == 0 {
            let mut path = Vec::new();
            if let Some(c) = visit(m, graph, &mut state, &mut path) {
                return Some(c);
            }
        }
    }
    None
}

fn module_graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let files = rust_files(src);
    let modules: BTreeSet<String> = files.iter().map(|f| module_of(src, f)).collect();
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in &files {
        let m = module_of(src, f);
        if m == "lib" || m == "main" {
            continue;
        }
        let text = std::fs::read_to_string(f).unwrap();
        let deps = graph.entry(m.clone()).or_default();
        for r in crate_refs(&text) {
            if r != m && modules.contains(&r) {
                deps.insert(r);
            }
        }
    }
    graph
}

fn crate_dirs() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root.join("crates"))
        .unwrap()
        .flatten()
        .map(|e| e.path().join("src"))
        .filter(|p| p.is_dir())
        .collect();
    dirs.push(root.join("src"));
    dirs.sort();
    dirs
}

/// The one tangle left, by name: hwmodel's config loader builds every enabled unit with
/// the `Probe` reading to validate its formats (config -> units), while the units and
/// blocks read their parameters from config types (units, blocks -> config). These three
/// are checked as one node; any other cycle, or a new member of this one, fails.
const KNOWN_TANGLE: (&str, &[&str]) = ("hwmodel", &["blocks", "config", "units"]);

/// `graph` with `members` merged into one node.
fn merged(
    graph: BTreeMap<String, BTreeSet<String>>,
    members: &[&str],
) -> BTreeMap<String, BTreeSet<String>> {
    let name = members.join("+");
    let rename = |m: &String| {
        if members.contains(&m.as_str()) {
            name.clone()
        } else {
            m.clone()
        }
    };
    let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (m, deps) in &graph {
        let e = out.entry(rename(m)).or_default();
        e.extend(deps.iter().map(rename));
    }
    for (m, deps) in out.iter_mut() {
        deps.remove(m);
    }
    out
}

#[test]
fn no_crate_has_a_module_cycle() {
    let mut checked = 0;
    for src in crate_dirs() {
        let mut graph = module_graph(&src);
        if src.parent().unwrap().ends_with(KNOWN_TANGLE.0) {
            graph = merged(graph, KNOWN_TANGLE.1);
        }
        checked += graph.len();
        if let Some(c) = find_cycle(&graph) {
            panic!(
                "module cycle in {}: {} (a module may import only from modules below it)",
                src.display(),
                c.join(" -> ")
            );
        }
    }
    assert!(
        checked > 30,
        "only {checked} modules were read: is the layout right?"
    );
}

#[test]
fn the_cycle_check_finds_a_cycle() {
    // The checker itself, on a graph with a known cycle and on grouped imports.
    let refs = crate_refs("use crate::{pipeline::Schedule, rtl, verilog::{a, b}};");
    assert_eq!(
        refs,
        ["pipeline", "rtl", "verilog"]
            .map(String::from)
            .into_iter()
            .collect()
    );
    assert!(crate_refs("// see crate::verilog").is_empty());
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    g.entry("a".into()).or_default().insert("b".into());
    g.entry("b".into()).or_default().insert("c".into());
    assert!(find_cycle(&g).is_none());
    g.entry("c".into()).or_default().insert("a".into());
    let c = find_cycle(&g).expect("a -> b -> c -> a");
    assert_eq!(c.first(), c.last());
    assert_eq!(c.len(), 4);
}

/// The `[dependencies]` names of one crate's manifest.
fn dependencies(krate: &str) -> BTreeSet<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("crates").join(krate).join("Cargo.toml")).unwrap();
    let doc: toml_edit::DocumentMut = text.parse().unwrap();
    doc["dependencies"]
        .as_table()
        .unwrap()
        .iter()
        .map(|(k, _)| k.to_string())
        .collect()
}

#[test]
fn netlist_readers_do_not_depend_on_the_tool_drivers() {
    for krate in ["scene", "fuzzing", "ir", "rtlgen", "hwmodel"] {
        let deps = dependencies(krate);
        assert!(
            !deps.contains("eda") && !deps.contains("explore"),
            "{krate} depends on {deps:?}: only the tool-driving crates may depend on eda"
        );
    }
    assert!(
        !dependencies("scene").contains("rtlgen"),
        "scene needs only ir"
    );
    // rtlgen prints Verilog; it never spawns a tool.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for f in rust_files(&root.join("crates/rtlgen/src")) {
        let text = std::fs::read_to_string(&f).unwrap();
        assert!(
            !text.contains("process::Command"),
            "{} spawns a process; tool runs belong in eda",
            f.display()
        );
    }
}

/// No source file, tests included, grows past 800 lines: a file that long holds more than
/// one job and is split by job.
#[test]
fn no_source_file_is_over_800_lines() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut dirs = vec![root.join("src"), root.join("tests")];
    for e in std::fs::read_dir(root.join("crates")).unwrap().flatten() {
        for sub in ["src", "tests", "benches", "examples"] {
            let d = e.path().join(sub);
            if d.is_dir() {
                dirs.push(d);
            }
        }
    }
    let mut long = Vec::new();
    let mut read = 0;
    for d in dirs {
        for f in rust_files(&d) {
            read += 1;
            let n = std::fs::read_to_string(&f).unwrap().lines().count();
            if n > 800 {
                long.push(format!(
                    "{} ({n} lines)",
                    f.strip_prefix(root).unwrap().display()
                ));
            }
        }
    }
    // The walk found the tree: the workspace has well over a hundred source files.
    assert!(read > 100, "only {read} source files found");
    assert!(long.is_empty(), "split by job: {}", long.join(", "));
}
