//! The `bumpmux` command as a user runs it.

use std::path::Path;
use std::process::Command;

fn bumpmux() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_bumpmux"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

#[test]
fn vectors_default_proposed_100k_meets_its_bounds() {
    let dir = tempfile::tempdir().unwrap();
    let out = bumpmux()
        .args([
            "vectors",
            "--config",
            "configs/default.toml",
            "--unit",
            "proposed",
            "--count",
            "100000",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let layout: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("layout.json")).unwrap()).unwrap();
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("summary.json")).unwrap()).unwrap();
    let total = layout["vectors"].as_u64().unwrap();
    assert_eq!(total, 100_000 + layout["extremes"].as_u64().unwrap());
    let inputs = std::fs::read_to_string(dir.path().join("inputs.hex")).unwrap();
    let expected = std::fs::read_to_string(dir.path().join("expected.hex")).unwrap();
    assert_eq!(inputs.lines().count() as u64, total);
    assert_eq!(expected.lines().count() as u64, total);
    let digits = (layout["input_bits"].as_u64().unwrap() as usize).div_ceil(4);
    assert!(inputs
        .lines()
        .all(|l| l.len() == digits && l.chars().all(|c| c.is_ascii_hexdigit())));
    // The accuracy figures of the default config (measured: max 2 LSB, 97.2 % exact).
    let all = &summary["all"];
    assert!(all["max_err_lsb"].as_u64().unwrap() <= 3, "{all}");
    assert!(all["exact_pct"].as_f64().unwrap() >= 95.0, "{all}");
    for ch in all["channels"].as_array().unwrap() {
        assert!(ch["mean_err_lsb"].as_f64().unwrap() < 0.1, "{ch}");
    }
    assert_eq!(
        summary["extremes"]["max_err_lsb"].as_u64().unwrap(),
        0,
        "extremes are exact at default widths"
    );
    assert_eq!(
        summary["extreme_results"].as_array().unwrap().len() as u64,
        layout["extremes"].as_u64().unwrap()
    );
}

#[test]
fn misspelt_key_names_key_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/default.toml"))
            .unwrap();
    let bad = dir.path().join("typo.toml");
    std::fs::write(&bad, text.replace("weight_bits = ", "weight_btis = ")).unwrap();
    let out = bumpmux().args(["check-config"]).arg(&bad).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    let line = text
        .lines()
        .position(|l| l.contains("weight_bits"))
        .unwrap()
        + 1;
    assert!(
        err.contains("weight_btis") && err.contains(&format!("line {line}")),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    // vectors refuses it too and writes nothing.
    let outdir = dir.path().join("v");
    let out = bumpmux()
        .args(["vectors", "-u", "phong", "-o"])
        .arg(&outdir)
        .arg("--config")
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(!outdir.exists());
}

#[test]
fn a_unit_the_config_leaves_out_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/default.toml"))
            .unwrap();
    let cfg = dir.path().join("noclassic.toml");
    std::fs::write(&cfg, text.replace("classic = true", "classic = false")).unwrap();
    let out = bumpmux()
        .args(["vectors", "-u", "classic", "-n", "10", "-o"])
        .arg(dir.path().join("v"))
        .arg("--config")
        .arg(&cfg)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("classic unit is not enabled"), "{err}");
}

#[test]
fn check_config_lists_every_unit_and_lut() {
    let out = bumpmux()
        .args(["check-config", "configs/default.toml"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let s = String::from_utf8_lossy(&out.stdout);
    for want in [
        "== phong",
        "== proposed",
        "== classic",
        "proposed/normal_mux",
        // The default's normalizer is piecewise linear.
        "rsqrt_base",
        "rsqrt_drop",
        "`sumsq`",
    ] {
        assert!(s.contains(want), "missing {want}");
    }
}

/// Two frames of a square of side 53..=56 pixels.
fn square_wall(fragments: u64) -> bool {
    let n = fragments / 2;
    let side = (n as f64).sqrt().round() as u64;
    fragments.is_multiple_of(2) && side * side == n && (53..=56).contains(&side)
}

/// A small scene for command-line tests: the shipped brick wall at 64 x 64, one frame.
fn small_scene(dir: &Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/scenes/brick_wall.toml"),
    )
    .unwrap()
    .replace("width = 256", "width = 64")
    .replace("height = 256", "height = 64")
    .replace("frames = 4", "frames = 2")
    .replace("map_size = 256", "map_size = 64");
    let p = dir.join("small_wall.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn render_writes_images_metrics_and_is_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let scene = small_scene(dir.path());
    let run = |out: &str| {
        let o = bumpmux()
            .args(["render", "--scene"])
            .arg(&scene)
            .args(["--config", "configs/default.toml", "--out"])
            .arg(dir.path().join(out))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).to_string()
    };
    let text = run("a");
    assert!(
        text.contains("| proposed |") && text.contains("Mpixel/s"),
        "{text}"
    );
    run("b");
    for f in [
        "reference.png",
        "phong.png",
        "proposed.png",
        "classic.png",
        "proposed_error.png",
        "proposed_frame1.png",
        "contact_sheet.png",
        "normal_map.png",
        "normal_map_mips.png",
        "height_map.png",
        "metrics.json",
        "metrics.md",
    ] {
        let a =
            std::fs::read(dir.path().join("a").join(f)).unwrap_or_else(|_| panic!("{f} missing"));
        let b = std::fs::read(dir.path().join("b").join(f)).unwrap();
        assert!(a == b, "{f} differs between two renders of the same scene");
    }
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("a/metrics.json")).unwrap()).unwrap();
    let units = m["units"].as_array().unwrap();
    assert_eq!(units.len(), 3);
    for u in units {
        // The square wall faces the camera, so it covers a square of about 55 pixels a
        // side (64 x 220 / 256) in each of the two frames.
        assert!(square_wall(u["fragments"].as_u64().unwrap()), "{u}");
        assert!(u["psnr_db"].as_f64().unwrap() > 40.0, "{u}");
    }
    // No temporary file is left behind.
    for e in std::fs::read_dir(dir.path().join("a")).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!n.contains(".tmp"), "left behind: {n}");
    }
}

#[test]
fn render_rejects_a_bad_scene_with_key_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = small_scene(dir.path());
    let text = std::fs::read_to_string(&p)
        .unwrap()
        .replace("k = 0.03", "k = -1.0");
    std::fs::write(&p, text).unwrap();
    let o = bumpmux()
        .args(["render", "--scene"])
        .arg(&p)
        .args(["--out"])
        .arg(dir.path().join("out"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("bump.k") && e.contains("small_wall.toml:"),
        "{e}"
    );
    assert!(!e.contains("panicked"), "{e}");
}

#[test]
fn vectors_from_a_scene_are_its_fragments() {
    let dir = tempfile::tempdir().unwrap();
    let scene = small_scene(dir.path());
    let o = bumpmux()
        .args([
            "vectors",
            "--config",
            "configs/default.toml",
            "--unit",
            "proposed",
            "--scene",
        ])
        .arg(&scene)
        .arg("--out")
        .arg(dir.path().join("v"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let layout: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("v/layout.json")).unwrap()).unwrap();
    let frags = layout["vectors"].as_u64().unwrap() - layout["extremes"].as_u64().unwrap();
    assert!(square_wall(frags), "{frags} fragments");
    let lines = std::fs::read_to_string(dir.path().join("v/inputs.hex"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(lines as u64, layout["vectors"].as_u64().unwrap());
}

/// `equiv --shard` takes i/n with 0 <= i < n (as `sweep` does), only with --all, and says so.
#[test]
fn a_bad_equiv_shard_is_refused_with_its_form() {
    for (args, want) in [
        (&["--all", "--shard", "3/3"][..], "needs 0 <= i < n"),
        (&["--all", "--shard", "two"][..], "expected i/n"),
        (&["-b", "dot", "--shard", "1/3"][..], "cannot be used with"),
    ] {
        let out = bumpmux()
            .args(["equiv", "--config", "minimal"])
            .args(args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(want), "{args:?}: {err}");
    }
}
