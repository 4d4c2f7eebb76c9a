//! Yosys area of the minimal config: the normal mux is exactly three W-bit 2:1 muxes of the
//! library's MUX2, and per-block synthesis makes proposed − phong (texture filter shared)
//! exactly the normal mux, while classic − phong is dominated by the perturbation.

use eda::area;
use eda::tools::{self, Tool};
use hwmodel::{config, Unit};

fn yosys_here() -> bool {
    if let Err(e) = tools::find(Tool::Yosys) {
        if std::env::var("CI").is_ok_and(|v| v == "true") {
            panic!("CI=true and yosys is missing: {e}");
        }
        eprintln!("SKIPPED (not under CI): {e}");
        return false;
    }
    true
}

/// Every unit of a shipped config, synthesized block by block.
fn synthesize(name: &str) -> (hwmodel::Resolved, Vec<area::UnitArea>) {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let cfg = config::load(&root.join(format!("configs/{name}.toml"))).unwrap();
    let built: Vec<_> = Unit::ALL
        .iter()
        .map(|&u| eda::flow::build(&cfg, u).unwrap())
        .collect();
    let refs: Vec<_> = built.iter().collect();
    let work = tempfile::tempdir().unwrap();
    let a = area::units_area(&refs, &eda::liberty::built_in().unwrap(), work.path()).unwrap();
    (cfg, a)
}

#[test]
fn headline_differences_are_the_blocks_that_differ() {
    if !yosys_here() {
        return;
    }
    let (cfg, a) = synthesize("minimal");
    let (ph, pr, cl) = (&a[0], &a[1], &a[2]);
    let w = cfg.interp.out.fmt.width() as f64;
    let mux2 = 1.862 / 0.798;
    let mux = pr.kind_ge("normal_mux");
    assert!(
        (mux - 3.0 * w * mux2).abs() < 0.01,
        "normal mux {mux} GE, want 3 x {w} MUX2"
    );
    let shared = pr.area_ge - pr.kind_ge("texture_filter") - ph.area_ge;
    assert!(
        (shared - mux).abs() < 1e-6,
        "proposed - phong (shared filter) = {shared}, mux = {mux}"
    );
    let classic = cl.area_ge - cl.kind_ge("texture_filter") - ph.area_ge;
    assert!(classic > 50.0 * mux, "classic - phong = {classic} GE");
    assert!(
        cl.kind_ge("classic_perturb") > 0.5 * classic,
        "perturbation should dominate classic - phong"
    );
    for u in &a {
        assert!(
            u.transistors > 0 && u.cells > 0 && u.depth > 0,
            "{:?}",
            u.unit
        );
    }
}

/// The analytic model (`rtlgen::analytic`) and Yosys agree within the documented factor for
/// every block of every unit at texel8 (the config the calibration was measured at, the
/// earlier default); a model that drifts fails here.
#[test]
fn analytic_model_tracks_yosys_at_texel8() {
    if !yosys_here() {
        return;
    }
    let (_, a) = synthesize("texel8");
    let k = rtlgen::analytic::AGREEMENT_FACTOR;
    let mut worst = (1.0f64, String::new());
    for u in &a {
        for b in &u.blocks {
            let r = b.cost.area_ge / b.analytic_ge;
            eprintln!(
                "{} {}: yosys {:.0} GE, model {:.0} GE, ratio {r:.2}",
                u.unit, b.instance, b.cost.area_ge, b.analytic_ge
            );
            assert!(
                r <= k && r >= 1.0 / k,
                "{} {}: Yosys {:.1} GE against the analytic {:.1} GE (ratio {r:.2}, allowed 1/{k}..{k})",
                u.unit,
                b.instance,
                b.cost.area_ge,
                b.analytic_ge
            );
            if (r.ln()).abs() > worst.0.ln().abs() {
                worst = (r, format!("{} {}", u.unit, b.instance));
            }
        }
    }
    eprintln!("worst ratio {:.2} at {}", worst.0, worst.1);
    // The calibrated band: each distinct block module against its recorded ratio.
    let mut calibrated = 0;
    for u in &a {
        for b in &u.blocks {
            let Some(&(_, want)) = rtlgen::analytic::TEXEL8_CALIBRATION
                .iter()
                .find(|(m, _)| *m == b.cost.module)
            else {
                panic!(
                    "{}: no calibration recorded for module {}",
                    u.unit, b.cost.module
                );
            };
            let r = b.cost.area_ge / b.analytic_ge;
            assert!(
                (r / want - 1.0).abs() <= rtlgen::analytic::CALIBRATED_BAND,
                "{} {} ({}): Yosys / analytic {r:.3}, calibrated {want:.3}",
                u.unit,
                b.instance,
                b.cost.module
            );
            calibrated += 1;
        }
    }
    assert!(calibrated >= 30, "{calibrated} blocks checked");
    // Timing: the unit's critical path runs through its blocks in series, so it is longer
    // than its deepest block; the delay model predicts each block, and the unit, within
    // the bands docs/delay-model.md records (worst block 19%, worst unit 10%).
    for u in &a {
        let deepest = u.blocks.iter().map(|b| b.cost.delay_ps).fold(0.0, f64::max);
        assert!(
            u.delay_ps > 2.0 * deepest,
            "{}: critical path {} ps, deepest block {deepest} ps",
            u.unit,
            u.delay_ps
        );
        let r = u.model_unpipelined_ps / u.timing.critical.delay_ps;
        assert!(
            (0.9..=1.1).contains(&r),
            "{}: unit model/netlist {r:.2}",
            u.unit
        );
        for b in &u.blocks {
            let r = b.model_delay_ps / b.cost.delay_ps.max(1.0);
            assert!(
                b.cost.delay_ps < 100.0 || (0.75..=1.25).contains(&r),
                "{} {}: delay model {:.0} ps against ABC {:.0} ps",
                u.unit,
                b.instance,
                b.model_delay_ps,
                b.cost.delay_ps
            );
        }
    }
}

/// The stitched per-block timing agrees with the whole unit synthesized flattened (ABC
/// across block boundaries) within 10%, unpipelined and pipelined; a pipelined unit's clock
/// target is met by OpenSTA (WNS >= 0).
#[test]
fn stitched_timing_matches_flattened_synthesis() {
    if !yosys_here() {
        return;
    }
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let base = std::fs::read_to_string(root.join("configs/minimal.toml")).unwrap();
    let work = tempfile::tempdir().unwrap();
    let lib = eda::liberty::built_in().unwrap();
    for (tag, clock) in [("flat", None), ("piped", Some(1500u32))] {
        let text = match clock {
            // ASAP's cuts: the test is of the timer, not the schedule. With min_registers'
            // cuts at this clock the stitched estimate of minimal proposed is 17% over the
            // flattened netlist (1222 against 1044 ps): a stage there crosses block
            // boundaries that flattened ABC optimizes across, and the shipped hierarchical
            // netlist cannot. OpenSTA signs that netlist off, and timing closure holds it to
            // the clock (the_shipped_pipelined_config_meets_its_clock_by_opensta).
            Some(c) => base.replace(
                "# clock_ps = 3500",
                &format!("clock_ps = {c}\nschedule = \"asap\""),
            ),
            None => base.clone(),
        };
        let cfg = config::parse(&text, tag, tag).unwrap();
        // The proposed unit: its path crosses every block kind but the perturbation, whose
        // timing the default-config test above covers.
        #[allow(clippy::single_element_loop)]
        for unit in [Unit::Proposed] {
            let u = eda::flow::build(&cfg, unit).unwrap();
            let dir = work.path().join(format!("{tag}_{unit}"));
            let a = &area::units_area(&[&u], &lib, &dir.join("blocks")).unwrap()[0];
            let flat = area::flat_synthesis(&u, &lib, &dir.join("flat")).unwrap();
            let r = a.timing.critical.delay_ps / flat.delay_ps;
            eprintln!(
                "{tag} {unit}: stitched {:.0} ps, flattened {:.0} ps ({r:.3}); latency {}",
                a.timing.critical.delay_ps, flat.delay_ps, a.latency
            );
            assert!((0.9..=1.1).contains(&r), "{tag} {unit}: ratio {r:.3}");
            if let Some(c) = clock {
                assert!(a.latency >= 2, "{tag} {unit}");
                assert!(
                    a.timing.reg_to_reg.cells > 0,
                    "{tag} {unit}: {:?}",
                    a.timing
                );
                assert!(
                    a.misses_clock().is_none(),
                    "{tag} {unit}: stage {:.0} ps against {c} ps",
                    a.timing.stage_ps
                );
            } else {
                assert_eq!(a.timing.in_to_out, a.timing.critical);
            }
        }
    }
}

/// A nearest-texel filter is only wiring: its module maps to no cell, counts 0 GE and
/// still goes through area and timing.
#[test]
fn a_block_without_logic_has_zero_area() {
    if !yosys_here() {
        return;
    }
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("configs/minimal.toml"))
        .unwrap()
        .replace("filter = \"bilinear\"", "filter = \"nearest\"");
    let cfg = config::parse(&text, "nearest", "nearest").unwrap();
    let u = eda::flow::build(&cfg, Unit::Proposed).unwrap();
    let work = tempfile::tempdir().unwrap();
    let a = &area::units_area(&[&u], &eda::liberty::built_in().unwrap(), work.path()).unwrap()[0];
    let tf = a
        .blocks
        .iter()
        .find(|b| b.kind == "texture_filter")
        .unwrap();
    assert_eq!(tf.cost.cells, 0);
    assert_eq!(tf.cost.area_ge, 0.0);
    assert!(a.area_ge > 0.0 && a.delay_ps > 0.0);
}

/// The built-in library with other cell names and areas in µm² (NanGate-45 X1: GE ×
/// 0.798), as a foundry library would give them.
fn user_library(dir: &std::path::Path, drop_flip_flops: bool) -> std::path::PathBuf {
    let mut t = eda::liberty::BUILT_IN_TEXT.replace("library (bumpmux_ge)", "library (user45)");
    for cell in [
        "INV", "BUF", "NAND2", "NAND3", "NOR2", "NOR3", "AND2", "OR2", "XOR2", "XNOR2", "AOI21",
        "OAI21", "MUX2", "DFF", "DFFR",
    ] {
        t = t.replace(&format!("cell ({cell})"), &format!("cell (U_{cell}_X1)"));
    }
    let mut out = String::new();
    for line in t.lines() {
        match line
            .trim()
            .strip_prefix("area : ")
            .and_then(|a| a.strip_suffix(';'))
        {
            Some(a) => {
                let um2 = a.parse::<f64>().unwrap() * 0.798;
                out += &format!("    area : {um2:.4};\n");
            }
            None => out += &format!("{line}\n"),
        }
    }
    if drop_flip_flops {
        out = out.replace("ff (IQ, IQN)", "statetable (IQ, IQN)");
    }
    let p = dir.join(if drop_flip_flops {
        "noff.lib"
    } else {
        "user45.lib"
    });
    std::fs::write(&p, out).unwrap();
    p
}

fn area_json(args: &[&str], env: Option<(&str, &std::path::Path)>) -> std::process::Output {
    area_printed("json", args, env)
}

/// The bumpmux binary run from the repository root on the built-in library, whatever
/// `BUMPMUX_LIBERTY` the caller's environment names.
fn bumpmux() -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_bumpmux"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"))
        .env_remove("BUMPMUX_LIBERTY");
    c
}

/// `area minimal --units phong` printed in `format`, in a fresh work directory.
fn area_printed(
    format: &str,
    args: &[&str],
    env: Option<(&str, &std::path::Path)>,
) -> std::process::Output {
    let work = tempfile::tempdir().unwrap();
    let mut c = bumpmux();
    c.args(["area", "minimal", "--units", "phong", "--format", format])
        .arg("--work")
        .arg(work.path())
        .args(args);
    if let Some((k, v)) = env {
        c.env(k, v);
    }
    c.output().unwrap()
}

fn total_ge(out: &std::process::Output) -> f64 {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    j["units"][0]["area_ge"].as_f64().unwrap()
}

/// The same config gives a byte-identical report, printed as markdown or as JSON: no wall
/// time, work path or cache state reaches stdout (the second run of each reads the
/// synthesis cache the first one filled, unless `BUMPMUX_NO_CACHE` is set).
#[test]
fn the_printed_area_report_is_byte_identical_run_to_run() {
    if !yosys_here() {
        return;
    }
    for format in ["md", "json"] {
        let runs: Vec<_> = (0..2)
            .map(|_| {
                let out = area_printed(format, &[], None);
                assert!(
                    out.status.success(),
                    "{}",
                    String::from_utf8_lossy(&out.stderr)
                );
                String::from_utf8(out.stdout).unwrap()
            })
            .collect();
        assert!(runs[0].contains("phong"), "{format}: {}", runs[0]);
        if let Some((k, (a, b))) = runs[0]
            .lines()
            .zip(runs[1].lines())
            .enumerate()
            .find(|(_, (a, b))| a != b)
        {
            panic!(
                "{format} report differs at line {}:
  {a}
  {b}",
                k + 1
            );
        }
        assert_eq!(runs[0], runs[1], "{format}: the reports differ in length");
    }
}

/// A user's library in µm² gives the same GE as the built-in one in GE, within ABC's
/// mapping noise (its cells are renamed, so ABC's tie-breaks differ): areas are divided
/// by the library's own 2-input NAND. Without that the unit would read 20% smaller.
#[test]
fn a_user_liberty_library_reports_in_its_own_gate_equivalents() {
    if !yosys_here() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let lib = user_library(dir.path(), false);
    let built_in = total_ge(&area_json(&[], None));
    let flag = area_json(&["--liberty", lib.to_str().unwrap()], None);
    let user = total_ge(&flag);
    let j: serde_json::Value = serde_json::from_slice(&flag.stdout).unwrap();
    assert_eq!(j["library"], lib.display().to_string());
    assert!(
        (user / built_in - 1.0).abs() < 0.05,
        "built-in {built_in:.0} GE, user library {user:.0} GE"
    );
    // The environment variable is the same choice.
    let env = total_ge(&area_json(&[], Some(("BUMPMUX_LIBERTY", &lib))));
    assert_eq!(env, user);
}

/// A library missing a cell the flow needs is refused before synthesis, naming the
/// file and the cell; so is a file that is not there.
#[test]
fn a_library_missing_a_needed_cell_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let lib = user_library(dir.path(), true);
    let out = area_json(&["--liberty", lib.to_str().unwrap()], None);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("noff.lib") && err.contains("D flip-flop"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    let missing = dir.path().join("absent.lib");
    let out = area_json(&["--liberty", missing.to_str().unwrap()], None);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("cannot read cell library") && err.contains("absent.lib"),
        "{err}"
    );
}

/// The units the closure test times: `BUMPMUX_CLOSURE_UNITS` (`all`, or a comma list), else
/// one unit drawn from the run's seed. Each closure of a pipelined unit is two or more
/// syntheses and OpenSTA runs of the whole unit, about four minutes of one core, so a CI
/// run times one unit, a different one as the seed changes, and `scripts/gen-reports.sh
/// timing` times all three.
fn closure_units() -> Vec<Unit> {
    match std::env::var("BUMPMUX_CLOSURE_UNITS").ok().as_deref() {
        None | Some("") => {
            let seed = eda::sim::env_seed().unwrap_or(1);
            vec![Unit::ALL[(seed % 3) as usize]]
        }
        Some("all") => Unit::ALL.to_vec(),
        Some(list) => list
            .split(',')
            .map(|n| {
                n.trim()
                    .parse()
                    .unwrap_or_else(|e| panic!("BUMPMUX_CLOSURE_UNITS: {e}"))
            })
            .collect(),
    }
}

/// Every unit of the shipped pipelined config meets its clock target by OpenSTA, the timer
/// that decides "met" (WNS ≥ 0 on the mapped netlist, timing closure included), with the
/// register stages the target asks for; `area` exits 0 only then. A CI run times one unit
/// ([`closure_units`]).
#[test]
fn the_shipped_pipelined_config_meets_its_clock_by_opensta() {
    if !yosys_here() {
        return;
    }
    let units = closure_units();
    let names: Vec<String> = units.iter().map(|u| u.to_string()).collect();
    eprintln!(
        "timing {} (BUMPMUX_SEED={}; BUMPMUX_CLOSURE_UNITS=all times every unit)",
        names.join(","),
        std::env::var("BUMPMUX_SEED").unwrap_or_default()
    );
    let work = tempfile::tempdir().unwrap();
    let out = bumpmux()
        .args([
            "area",
            "configs/pipelined.toml",
            "--units",
            &names.join(","),
            "--format",
            "json",
            "--work",
        ])
        .arg(work.path())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "area on pipelined.toml failed:\n{text}"
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let timed = j["units"].as_array().unwrap();
    let got: Vec<&str> = timed.iter().map(|u| u["unit"].as_str().unwrap()).collect();
    assert_eq!(got, names, "the units asked for, each timed");
    for u in timed {
        let so = &u["sign_off"];
        let clock = so["clock_ps"].as_f64().expect("a clock target");
        let wns = so["wns_ps"].as_f64().unwrap();
        let stage = so["stage_ps"].as_f64().unwrap();
        assert!(so["constrained"].as_bool().unwrap(), "{u}");
        assert!(
            wns >= 0.0 && stage <= clock,
            "{}: OpenSTA finds stage {stage} ps, WNS {wns} ps at {clock} ps",
            u["unit"]
        );
        assert!(u["latency"].as_u64().unwrap() >= 2, "{}", u["unit"]);
        // The register-to-register path exists and is what the stage is.
        assert!(so["reg_to_reg"].is_object(), "{so}");
    }
}

/// `clocks` with a given series: every unit is synthesized and timed at each target, every
/// target is met by OpenSTA on the built-in library, and the header names the series as
/// given and puts its fastest target against the floor it prints, rather than claiming the
/// default series' margin.
#[test]
fn a_given_clock_series_is_met_and_named_as_given() {
    if !yosys_here() {
        return;
    }
    let work = tempfile::tempdir().unwrap();
    let out = work.path().join("clocks.md");
    let o = bumpmux()
        .args([
            "clocks",
            "--config",
            "configs/minimal.toml",
            "--clocks",
            "0,3000",
        ])
        .arg("--out")
        .arg(&out)
        .arg("--work")
        .arg(work.path().join("w"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(&out).unwrap();
    assert!(
        md.contains("clocks --config configs/minimal.toml --clocks 0,3000 --out"),
        "the header names the series:\n{md}"
    );
    // "split, it is F ps, set by ..." then "its fastest target, 3000 ps, is P% above".
    let number_after = |key: &str| -> f64 {
        let rest = &md[md.find(key).unwrap_or_else(|| panic!("{key:?} in\n{md}")) + key.len()..];
        let end = rest
            .find(|c: char| !(c.is_ascii_digit() || c == '.'))
            .unwrap();
        rest[..end].parse().unwrap()
    };
    let floor = number_after("split, it is\n");
    let above = number_after("its fastest target, 3000 ps, is ");
    assert!(
        (above - (3000.0 / floor - 1.0) * 100.0).abs() < 0.51,
        "{above}% above a {floor} ps floor"
    );
    assert!(!md.contains("The series' fastest target is"), "{md}");
    // Each unit at 3000 ps, raw and filtered where the unit has a texel path: met.
    let rows: Vec<&str> = md
        .lines()
        .filter(|l| {
            ["phong", "proposed", "classic"]
                .iter()
                .any(|u| l.starts_with(&format!("| 3000 ps | {u}")))
        })
        .collect();
    assert_eq!(
        rows.len(),
        5,
        "phong, proposed, classic and two filtered rows:\n{md}"
    );
    for r in rows {
        assert!(r.contains("| yes |"), "not met: {r}");
    }
}
