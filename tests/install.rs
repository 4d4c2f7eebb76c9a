//! The `bumpmux` binary works from an empty directory with the source tree out of reach:
//! the cell library and the shipped configs are built into it.
//!
//! Where the test may make a private mount namespace (`unshare -m`, as root), the suite's
//! own binary is copied out of the checkout and run with an empty tmpfs mounted over the
//! checkout, so that no path compiled into it (`CARGO_MANIFEST_DIR` and the like) can
//! reach a source file. Elsewhere the source is copied, `cargo install`ed from the copy
//! into a temporary root, and the copy deleted before the binary runs. That second way
//! rebuilds most dependencies (an install resolves features without the dev-dependencies,
//! so serde and its dependents differ from the suite's), several minutes on 2 cores, which
//! is why it is the fallback. Either way the binary then runs `gen`, `verify`, `area` and
//! `fit`.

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

fn run(bin: &Path, how: &Isolation, dir: &Path, cache: &Path, args: &[&str]) -> String {
    let mut cmd = match how {
        Isolation::Installed => Command::new(bin),
        Isolation::Namespace { hide } => {
            // The checkout is an empty tmpfs for this one process tree; a read of any
            // source file through a compiled-in path fails.
            let mut c = Command::new("unshare");
            c.args([
                "-m",
                "sh",
                "-c",
                &format!("{MOUNT_OVER_1} && shift && exec \"$@\""),
                "sh",
            ])
            .arg(hide)
            .arg(bin);
            c
        }
    };
    let out = cmd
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

/// The shell step that covers the directory given as `$1` with an empty tmpfs.
const MOUNT_OVER_1: &str = "mount -t tmpfs none \"$1\"";

/// How the binary under test runs with no source tree in reach.
enum Isolation {
    /// The suite's binary, copied out, run under `unshare -m` with a tmpfs over `hide`.
    Namespace { hide: PathBuf },
    /// A binary installed from a copy of the source that has since been deleted.
    Installed,
}

/// Whether this process may make a mount namespace and mount a tmpfs in it.
fn namespaces_work(over: &Path) -> bool {
    Command::new("unshare")
        .args([
            "-m",
            "sh",
            "-c",
            &format!("{MOUNT_OVER_1} && test -z \"$(ls -A \"$1\")\""),
            "sh",
        ])
        .arg(over)
        .output()
        .is_ok_and(|o| o.status.success())
}

/// `cargo install` from a copy of the source, into `prefix`; the copy is deleted after.
fn install_from_copy(root: &Path, tmp: &Path) -> PathBuf {
    let src = tmp.join("src");
    copy_source(root, &src);
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let prefix = tmp.join("root");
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
    prefix.join("bin/bumpmux")
}

#[test]
fn the_binary_needs_no_source_tree() {
    if !tools_here() {
        return;
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let tmp = tempfile::tempdir().unwrap();
    assert!(
        !tmp.path().starts_with(&root),
        "the scratch directory {} must lie outside the checkout it hides",
        tmp.path().display()
    );
    let (bin, how) = if namespaces_work(&root) {
        let bin = tmp.path().join("bin/bumpmux");
        std::fs::create_dir_all(bin.parent().unwrap()).unwrap();
        std::fs::copy(env!("CARGO_BIN_EXE_bumpmux"), &bin).unwrap();
        (bin, Isolation::Namespace { hide: root.clone() })
    } else {
        eprintln!("no mount namespace here: installing from a copy of the source instead");
        (install_from_copy(&root, tmp.path()), Isolation::Installed)
    };
    let run = |dir: &Path, cache: &Path, args: &[&str]| run(&bin, &how, dir, cache, args);
    let (empty, cache) = (tmp.path().join("empty"), tmp.path().join("cache"));
    std::fs::create_dir_all(&empty).unwrap();

    run(&empty, &cache, &["gen", "default", "--out", "rtl"]);
    assert!(empty.join("rtl/proposed/files.f").is_file());
    let v = run(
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
    let a = run(&empty, &cache, &["area", "minimal", "--units", "phong"]);
    assert!(a.contains("GE"), "{a}");
    // The built-in library was written where the cache is, not read from a checkout.
    let libs: Vec<_> = std::fs::read_dir(cache.join("liberty")).unwrap().collect();
    assert_eq!(libs.len(), 1);
    // A user's scene, fitted from the built-in wide config.
    let scene = small_wall_scene();
    std::fs::write(empty.join("wall.toml"), scene).unwrap();
    let f = run(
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
