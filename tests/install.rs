//! `cargo install` gives a `bumpmux` that works from an empty directory once the source
//! tree is gone: the cell library and the shipped configs are built into the binary.
//!
//! The source is copied, installed into a temporary root from the copy, and the copy
//! deleted before the binary runs `gen`, `verify`, `area` and `fit`. The install builds
//! with the test profile in the test's own target directory (cargo has released it by the
//! time tests run), so it reuses every dependency the suite compiled and builds only the
//! workspace's crates again; the copy's `bumpmux` replaces `target/debug/bumpmux`, which is
//! the same source built from another path.

use std::path::{Path, PathBuf};
use std::process::Command;

fn tools_here() -> bool {
    use eda::tools::{find, Tool};
    for t in [Tool::Yosys, Tool::Verilator] {
        if let Err(e) = find(t) {
            if std::env::var("CI").is_ok_and(|v| v == "true") {
                panic!("CI=true and a tool is missing: {e}");
            }
            eprintln!("SKIPPED (not under CI): {e}");
            return false;
        }
    }
    true
}

/// The repository's files (tracked, and new ones not ignored) copied under `to`.
fn copy_source(root: &Path, to: &Path) {
    let out = Command::new("git")
        .args([
            "ls-files",
            "-z",
            "--cached",
            "--others",
            "--exclude-standard",
        ])
        .current_dir(root)
        .output()
        .expect("git runs");
    assert!(out.status.success(), "git ls-files failed");
    for name in out.stdout.split(|&b| b == 0).filter(|n| !n.is_empty()) {
        let rel = Path::new(std::str::from_utf8(name).unwrap());
        let (src, dst) = (root.join(rel), to.join(rel));
        if !src.is_file() {
            continue; // deleted in the work tree
        }
        std::fs::create_dir_all(dst.parent().unwrap()).unwrap();
        std::fs::copy(&src, &dst).unwrap();
    }
}

fn run(bin: &Path, dir: &Path, cache: &Path, args: &[&str]) -> String {
    let out = Command::new(bin)
        .args(args)
        .current_dir(dir)
        .env("BUMPMUX_CACHE_DIR", cache)
        .env_remove("BUMPMUX_LIBERTY")
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "bumpmux {args:?} failed:\n{text}");
    text
}

#[test]
fn the_installed_binary_needs_no_source_tree() {
    if !tools_here() {
        return;
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let tmp = tempfile::tempdir().unwrap();
    let src = tmp.path().join("src");
    copy_source(&root, &src);
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let prefix = tmp.path().join("root");
    let out = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .args([
            "install",
            "--quiet",
            "--locked",
            "--offline",
            "--profile",
            "test",
            "--path",
        ])
        .arg(&src)
        .arg("--root")
        .arg(&prefix)
        .arg("--target-dir")
        .arg(&target)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "cargo install failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::remove_dir_all(&src).unwrap();
    let bin = prefix.join("bin/bumpmux");
    let (empty, cache) = (tmp.path().join("empty"), tmp.path().join("cache"));
    std::fs::create_dir_all(&empty).unwrap();

    run(&bin, &empty, &cache, &["gen", "default", "--out", "rtl"]);
    assert!(empty.join("rtl/proposed/files.f").is_file());
    let v = run(
        &bin,
        &empty,
        &cache,
        &[
            "verify",
            "default",
            "--unit",
            "proposed",
            "--count",
            "5000",
            "--sim",
            "verilator",
        ],
    );
    // The verdict: every vector (5000 random ones and the extremes) passed in Verilator.
    let line = v
        .lines()
        .find(|l| l.trim_start().starts_with("verilator ") && l.contains(" passed, "))
        .unwrap_or_else(|| panic!("no Verilator verdict line:\n{v}"));
    let passed: u64 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
    assert!(
        passed > 5000 && line.contains(" passed, 0 failed"),
        "{line}"
    );
    assert!(v.contains("proposed: PASS in "), "{v}");
    let a = run(
        &bin,
        &empty,
        &cache,
        &["area", "minimal", "--units", "phong"],
    );
    assert!(a.contains("GE"), "{a}");
    // The built-in library was written where the cache is, not read from a checkout.
    let libs: Vec<_> = std::fs::read_dir(cache.join("liberty")).unwrap().collect();
    assert_eq!(libs.len(), 1);
    // A user's scene, fitted from the built-in wide config.
    let scene = small_wall_scene();
    std::fs::write(empty.join("wall.toml"), scene).unwrap();
    let f = run(
        &bin,
        &empty,
        &cache,
        &[
            "fit",
            "--scene",
            "wall.toml",
            "--out",
            "fitted.toml",
            "--rtl-vectors",
            "2000",
        ],
    );
    assert!(f.contains("fitted proposed unit"), "{f}");
    let fitted = std::fs::read_to_string(empty.join("fitted.toml")).unwrap();
    assert!(fitted.contains("Fitted from wide"), "{fitted}");
}

/// A small bump-mapped plane: the shipped brick wall at 64×64, two frames.
fn small_wall_scene() -> String {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(root.join("configs/scenes/brick_wall.toml"))
        .unwrap()
        .replace("width = 256", "width = 64")
        .replace("height = 256", "height = 64")
        .replace("frames = 4", "frames = 2")
}
