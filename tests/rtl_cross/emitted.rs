//! The emitted RTL itself: determinism, the committed `rtl_out/`, Yosys reading it, a
//! missing simulator named, relative work directories, scene fragments in Verilator.

use super::*;

#[test]
fn emitted_rtl_is_deterministic_and_carries_the_config_hash() {
    let cfg = load("default");
    for unit in Unit::ALL {
        let a = build(&cfg, unit).unwrap();
        let b = build(&cfg, unit).unwrap();
        assert_eq!(a.rtl.files, b.rtl.files);
        for f in &a.rtl.files {
            assert!(
                f.text.contains(&format!("(hash {})", cfg.hash())),
                "{}",
                f.module
            );
            assert!(
                f.text.contains(&format!("module {}", f.module)),
                "{}",
                f.module
            );
        }
    }
}

/// Regenerate rtl_out/ for every config in configs/ and compare byte for byte.
#[test]
fn rtl_out_is_current() {
    let mut stale = Vec::new();
    let configs: Vec<PathBuf> = {
        let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("configs"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        v.sort();
        v
    };
    assert!(configs.len() >= 3);
    for path in configs {
        let cfg = config::load(&path).unwrap();
        for &unit in &cfg.units {
            let u = build(&cfg, unit).unwrap();
            let dir = root().join("rtl_out").join(&cfg.name).join(unit.name());
            let mut want: Vec<(String, String)> = u
                .rtl
                .files
                .iter()
                .chain([&u.testbench.file])
                .map(|f| (format!("{}.v", f.module), f.text.clone()))
                .collect();
            want.push((
                "files.f".into(),
                u.rtl
                    .files
                    .iter()
                    .map(|f| format!("{}.v\n", f.module))
                    .collect(),
            ));
            for (name, text) in &want {
                match std::fs::read_to_string(dir.join(name)) {
                    Ok(t) if &t == text => {}
                    _ => stale.push(dir.join(name).display().to_string()),
                }
            }
            if let Ok(rd) = std::fs::read_dir(&dir) {
                for e in rd {
                    let n = e.unwrap().file_name().to_string_lossy().into_owned();
                    let bookkeeping = [
                        hwmodel::outfile::MANIFEST,
                        hwmodel::outfile::MANIFEST_LOCK_FILE,
                    ];
                    if !bookkeeping.contains(&n.as_str()) && !want.iter().any(|(w, _)| *w == n) {
                        stale.push(format!(
                            "{} (not generated any more)",
                            dir.join(n).display()
                        ));
                    }
                }
            }
        }
    }
    assert!(
        stale.is_empty(),
        "rtl_out/ is stale; run `scripts/gen-rtl-out.sh`:\n  {}",
        stale.join("\n  ")
    );
}

/// Yosys reads every emitted unit of the shipped configs and elaborates its hierarchy.
#[test]
fn yosys_reads_the_emitted_rtl() {
    let yosys = match tools::find(Tool::Yosys) {
        Ok(y) => y,
        Err(e) if std::env::var("CI").is_ok_and(|v| v == "true") => {
            panic!("CI=true and yosys is missing: {e}")
        }
        Err(e) => {
            eprintln!("SKIPPED (not under CI): {e}");
            return;
        }
    };
    let work = tempfile::tempdir().unwrap();
    for name in ["default", "minimal", "wide"] {
        let cfg = load(name);
        for &unit in &cfg.units {
            let u = build(&cfg, unit).unwrap();
            let dir = work.path().join(format!("{name}_{unit}"));
            let paths = eda::workdir::write_files(&u.rtl.files, &dir).unwrap();
            let files: Vec<String> = paths
                .iter()
                .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
                .collect();
            let script = format!(
                "read_verilog {}; hierarchy -check -top {}; proc; check -assert",
                files.join(" "),
                u.rtl.top
            );
            let out = tools::run(&yosys, &["-q", "-p", &script], &dir, "yosys.log");
            assert!(out.is_ok(), "{name} {unit}: {}", out.unwrap_err());
        }
    }
}

/// A simulator that is not there gets a message naming the package to install.
#[test]
fn missing_simulator_names_its_package() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_bumpmux"))
        .current_dir(root())
        .env("BUMPMUX_VERILATOR", "/nonexistent/verilator")
        .args([
            "verify",
            "configs/minimal.toml",
            "--unit",
            "phong",
            "--count",
            "10",
            "--sim",
            "verilator",
            "--no-interp",
        ])
        .arg("--work")
        .arg(tempfile::tempdir().unwrap().path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("apt-get install -y verilator") && err.contains("BUMPMUX_VERILATOR"),
        "{err}"
    );
}

/// `verify` with a relative work directory (the default `out/verify` is relative).
#[test]
fn verify_runs_with_a_relative_work_directory() {
    if !simulators() {
        return;
    }
    let here = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_bumpmux"))
        .current_dir(here.path())
        .arg("verify")
        .arg(root().join("configs/minimal.toml"))
        .args([
            "--unit", "phong", "--count", "300", "--sim", "both", "--work", "rel/work",
        ])
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("icarus    319 passed, 0 failed"), "{text}");
    assert!(text.contains("verilator 319 passed, 0 failed"), "{text}");
    assert!(here
        .path()
        .join("rel/work/minimal/phong/verilator/obj/sim")
        .exists());
}

/// Real scene traffic through the RTL: every fragment of a small receding floor (trilinear
/// filtering, a wide LOD range) through the proposed and classic units in Verilator.
#[test]
fn scene_fragments_are_bit_exact_in_verilator() {
    if !simulators() {
        return;
    }
    let here = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("configs/scenes/receding_plane.toml"))
        .unwrap()
        .replace("width = 256", "width = 96")
        .replace("height = 256", "height = 96")
        .replace("map_size = 512", "map_size = 128");
    let scene = here.path().join("floor.toml");
    std::fs::write(&scene, text).unwrap();
    for unit in ["proposed", "classic"] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_bumpmux"))
            .arg("verify")
            .arg(root().join("configs/default.toml"))
            .args(["--unit", unit, "--sim", "verilator", "--scene"])
            .arg(&scene)
            .arg("--work")
            .arg(here.path().join("work"))
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout).to_string()
            + &String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{text}");
        assert!(
            text.contains("fragments of scene") && text.contains(", 0 failed"),
            "{text}"
        );
    }
}
