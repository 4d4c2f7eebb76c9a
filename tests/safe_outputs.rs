//! Outputs are safe: nothing is written outside the output directory, a file bumpmux did
//! not write (or one edited since) is not overwritten without --force, and an interrupted
//! run leaves no half-written file.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// bumpmux run from `cwd`, with repository files given by absolute path.
fn bumpmux(cwd: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_bumpmux"));
    c.current_dir(cwd);
    c
}

fn tree(dir: &Path) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = walkdir::WalkDir::new(dir)
        .into_iter()
        .flatten()
        .filter(|e| !e.file_type().is_dir())
        .map(walkdir::DirEntry::into_path)
        .collect();
    out.sort();
    out
}

fn ok(c: &mut Command) -> String {
    let o = c.output().unwrap();
    assert!(
        o.status.success(),
        "{:?}: {}",
        c,
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn nothing_is_written_outside_the_output_directory() {
    let cwd = tempfile::tempdir().unwrap();
    let out = cwd.path().join("out");
    let minimal = repo().join("configs/minimal.toml");
    let scene_text = std::fs::read_to_string(repo().join("configs/scenes/brick_wall.toml"))
        .unwrap()
        .replace("width = 256", "width = 32")
        .replace("height = 256", "height = 32")
        .replace("frames = 4", "frames = 1")
        .replace("map_size = 256", "map_size = 32")
        .replace("exponent = 16", "exponent = 8");
    let scene_dir = tempfile::tempdir().unwrap();
    let scene = scene_dir.path().join("wall.toml");
    std::fs::write(&scene, scene_text).unwrap();
    ok(bumpmux(cwd.path())
        .arg("gen")
        .arg(&minimal)
        .arg("--out")
        .arg(out.join("rtl")));
    ok(bumpmux(cwd.path())
        .args(["vectors", "-u", "proposed", "-n", "500", "-c"])
        .arg(&minimal)
        .arg("--out")
        .arg(out.join("vectors")));
    ok(bumpmux(cwd.path())
        .args(["render", "--units", "proposed", "--scene"])
        .arg(&scene)
        .arg("--config")
        .arg(&minimal)
        .arg("--out")
        .arg(out.join("render")));
    let all = tree(cwd.path());
    assert!(!all.is_empty());
    for p in &all {
        assert!(
            p.starts_with(&out),
            "written outside --out: {}",
            p.display()
        );
        let name = p.file_name().unwrap().to_string_lossy();
        assert!(
            !name.contains(".tmp"),
            "temporary file left: {}",
            p.display()
        );
    }
    assert_eq!(
        tree(scene_dir.path()),
        vec![scene.clone()],
        "the scene's directory changed"
    );
    // Each output directory lists what bumpmux wrote there.
    let manifest = std::fs::read_to_string(out.join("vectors/.bumpmux-files")).unwrap();
    for f in ["inputs.hex", "expected.hex", "layout.json", "summary.json"] {
        assert!(
            manifest.contains(&format!("  {f}\n")),
            "{f} not in manifest:\n{manifest}"
        );
    }
}

#[test]
fn a_file_bumpmux_did_not_write_needs_force() {
    let cwd = tempfile::tempdir().unwrap();
    let out = cwd.path().join("rtl");
    let minimal = repo().join("configs/minimal.toml");
    let gen = |force: bool| {
        let mut c = bumpmux(cwd.path());
        c.arg("gen")
            .arg(&minimal)
            .args(["-u", "phong", "--out"])
            .arg(&out);
        if force {
            c.arg("--force");
        }
        c.output().unwrap()
    };
    // A hand-written file where bumpmux would write phong.v.
    std::fs::create_dir_all(out.join("phong")).unwrap();
    let mine = out.join("phong/phong.v");
    std::fs::write(&mine, "// my hand-written phong unit\n").unwrap();
    let o = gen(false);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("phong.v")
            && err.contains("was not written by bumpmux")
            && err.contains("--force"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(&mine).unwrap(),
        "// my hand-written phong unit\n",
        "the user's file was changed"
    );
    // --force overwrites it; from then on bumpmux owns it and regenerates freely.
    assert!(gen(true).status.success());
    assert!(std::fs::read_to_string(&mine).unwrap().contains("bumpmux"));
    assert!(gen(false).status.success(), "regenerating its own output");
    // A generated file edited by hand is the user's again.
    let mut t = std::fs::read_to_string(&mine).unwrap();
    t.push_str("// local fix\n");
    std::fs::write(&mine, &t).unwrap();
    let o = gen(false);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("edited since"), "{err}");
    assert_eq!(std::fs::read_to_string(&mine).unwrap(), t);
}

/// Start a long `vectors` run, interrupt it with `signal` once it has begun writing,
/// and return the files left in its output directory.
fn interrupted(signal: &str) -> Vec<PathBuf> {
    let cwd = tempfile::tempdir().unwrap();
    let out = cwd.path().join("v");
    let mut child = bumpmux(cwd.path())
        .args(["vectors", "-u", "classic", "-n", "50000000", "-c"])
        .arg(repo().join("configs/default.toml"))
        .arg("--out")
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Wait until the temporary vector files exist, so the signal lands mid-write.
    let t0 = std::time::Instant::now();
    while !tree(&out)
        .iter()
        .any(|p| p.to_string_lossy().contains(".tmp"))
    {
        assert!(t0.elapsed().as_secs() < 60, "vectors never started writing");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    std::thread::sleep(std::time::Duration::from_millis(500));
    let st = Command::new("kill")
        .arg(format!("-{signal}"))
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(st.success());
    let status = child.wait().unwrap();
    assert!(!status.success(), "the run was not interrupted");
    tree(&out)
}

#[test]
fn an_interrupted_run_leaves_no_half_written_file() {
    // Ctrl-C and SIGTERM: the handler deletes the temporary files too.
    for sig in ["INT", "TERM"] {
        let left = interrupted(sig);
        assert!(left.is_empty(), "SIG{sig} left {left:?}");
    }
    // SIGKILL cannot be handled: a temporary file may remain, but nothing under a real name.
    for p in interrupted("KILL") {
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            name.starts_with('.') && name.contains(".tmp"),
            "SIGKILL left a file under its real name: {}",
            p.display()
        );
    }
}
