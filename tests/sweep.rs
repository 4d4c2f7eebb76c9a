//! `bumpmux sweep` and `sweep-merge` as a user runs them.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bumpmux() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_bumpmux"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn run(args: &[&str], out: &Path) -> String {
    let o = bumpmux().args(args).arg("--out").arg(out).output().unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// points.json without the throughput ratio, which is a timing.
fn points(dir: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("points.json")).unwrap()).unwrap();
    for p in v.as_array_mut().unwrap() {
        for u in p["units"].as_array_mut().unwrap() {
            u["model_vs_f32"] = 0.into();
        }
    }
    v
}

/// The shipped brick wall, shrunk to `side`² pixels, `frames` frames and a `map`² normal
/// map; `low_exponent` lowers the specular exponent to 8 for the minimal config.
fn small_wall(dir: &Path, side: u32, frames: u32, map: u32, low_exponent: bool) -> PathBuf {
    let mut text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/scenes/brick_wall.toml"),
    )
    .unwrap()
    .replace("width = 256", &format!("width = {side}"))
    .replace("height = 256", &format!("height = {side}"))
    .replace("frames = 4", &format!("frames = {frames}"))
    .replace("map_size = 256", &format!("map_size = {map}"));
    if low_exponent {
        text = text.replace("exponent = 16", "exponent = 8");
    }
    let p = dir.join("wall.toml");
    std::fs::write(&p, text).unwrap();
    p
}

const GRID: &[&str] = &[
    "sweep",
    "--base",
    "configs/minimal.toml",
    "--vary",
    "rsqrt.lut_bits=3..5,rsqrt.newton=0|1",
    "--units",
    "phong,proposed",
    "--analytic",
    "-n",
    "3000",
];

#[test]
fn sweep_measures_every_point_resumes_and_shards() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full");
    let text = run(GRID, &full);
    let pts = points(&full);
    let arr = pts.as_array().unwrap();
    assert_eq!(arr.len(), 6, "3 LUT sizes x 2 Newton settings");
    for p in arr {
        assert!(p["invalid"].is_null(), "{p}");
        assert_eq!(p["units"].as_array().unwrap().len(), 2);
        for u in p["units"].as_array().unwrap() {
            assert!(u["ge"].as_f64().unwrap() > 1000.0, "{u}");
            assert!(u["vectors"].as_u64().unwrap() > 3000, "{u}");
        }
    }
    // A Newton step costs area at every LUT size. At minimal's narrow rsqrt format it
    // buys accuracy only on the 3-bit LUT; without it, a larger LUT is more accurate.
    let proposed = |k: usize| &arr[k]["units"][1];
    let mean = |k: usize| proposed(k)["mean_lsb"].as_f64().unwrap();
    for lut in 0..3 {
        let (a, b) = (proposed(2 * lut), proposed(2 * lut + 1));
        assert!(b["ge"].as_f64() > a["ge"].as_f64(), "{a}\n{b}");
    }
    assert!(mean(1) < mean(0), "{}\n{}", proposed(0), proposed(1));
    assert!(mean(4) < mean(0), "{}\n{}", proposed(0), proposed(4));
    assert!(
        text.contains("normalizer.lut_bits=3 normalizer.newton_steps=0"),
        "{text}"
    );
    for f in ["points.csv", "pareto-ge.svg"] {
        assert!(full.join(f).exists(), "{f} missing");
    }
    // The PNG is the same chart: it decodes, and it shows the proposed unit's red points.
    let png = image::open(full.join("pareto-ge.png")).unwrap().to_rgb8();
    assert_eq!(png.dimensions(), (820, 520));
    let red = png
        .pixels()
        .filter(|p| p.0[0] > 180 && p.0[1] < 80 && p.0[2] < 80)
        .count();
    assert!(red > 50, "only {red} red pixels in pareto-ge.png");
    let png_before = std::fs::read(full.join("pareto-ge.png")).unwrap();
    let csv = std::fs::read_to_string(full.join("points.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 12, "{csv}");
    // A rerun is served from the cache and gives the same results.
    let before = std::fs::read_to_string(full.join("points.json")).unwrap();
    run(GRID, &full);
    let after = std::fs::read_to_string(full.join("points.json")).unwrap();
    assert!(before == after, "a cached rerun changed points.json");
    let png_after = std::fs::read(full.join("pareto-ge.png")).unwrap();
    assert!(png_before == png_after, "a rerun drew a different PNG");
    // Two shards, merged, equal the whole sweep.
    let mut shards: Vec<PathBuf> = Vec::new();
    for i in 0..2 {
        let d = dir.path().join(format!("s{i}"));
        let mut args = GRID.to_vec();
        let s = format!("{i}/2");
        args.extend(["--shard", &s]);
        run(&args, &d);
        shards.push(d.join(format!("shard-{i}-of-2.json")));
    }
    let merged = dir.path().join("merged");
    let o = bumpmux()
        .arg("sweep-merge")
        .args(&shards)
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(points(&merged), pts);
}

#[test]
fn refused_points_are_reported_and_bad_specs_explained() {
    let dir = tempfile::tempdir().unwrap();
    // lut_bits past |v|²'s bits is refused by validation; the sweep records why.
    let out = dir.path().join("o");
    run(
        &[
            "sweep",
            "--base",
            "configs/minimal.toml",
            "--vary",
            "rsqrt.lut_bits=4|15",
            "--units",
            "phong",
            "--analytic",
            "-n",
            "500",
        ],
        &out,
    );
    let pts = points(&out);
    assert!(pts[0]["invalid"].is_null());
    let why = pts[1]["invalid"].as_str().unwrap();
    assert!(why.contains("normalizer.lut_bits"), "{why}");
    for (spec, want) in [
        ("rsqrt.lut_bits", "expected KEY=RANGE"),
        ("rsqrt.lut_bits=9..4", "a range runs upwards"),
        ("rsqrt.lut_bits=a..4", "is not an integer"),
        ("nosuch.key=1|2", "the base config has no `nosuch`"),
    ] {
        let o = bumpmux()
            .args([
                "sweep",
                "--base",
                "configs/minimal.toml",
                "--analytic",
                "--vary",
                spec,
                "--out",
            ])
            .arg(dir.path().join("bad"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{spec}: {err}");
        assert!(err.contains(want), "{spec}: {err}");
    }
}

#[test]
fn sweep_with_yosys_reports_area_and_depth() {
    if eda::tools::find(eda::tools::Tool::Yosys).is_err() {
        assert!(
            std::env::var("CI").map_or(true, |v| v != "true"),
            "yosys missing in CI"
        );
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    run(
        &[
            "sweep",
            "--base",
            "configs/minimal.toml",
            "--vary",
            "rsqrt.newton=0|1,pipeline.clock_ps=0|1500",
            "--units",
            "proposed",
            "-n",
            "500",
        ],
        dir.path(),
    );
    let pts = points(dir.path());
    let pts = pts.as_array().unwrap();
    assert_eq!(pts.len(), 4);
    for p in pts {
        let u = &p["units"][0];
        assert_eq!(u["area_source"], "yosys");
        assert!(u["depth"].as_u64().unwrap() > 5, "{u}");
        // Yosys and the analytic model agree within the factor tests/area.rs allows.
        let r = u["ge"].as_f64().unwrap() / u["analytic_ge"].as_f64().unwrap();
        assert!((0.5..2.0).contains(&r), "{u}");
    }
    // The clock axis: the pipelined point of each newton setting has registers and runs
    // at a faster clock, near its target, than the unpipelined one.
    let at = |newton: &str, clock: &str| {
        pts.iter()
            .find(|p| p["settings"][0][1] == newton && p["settings"][1][1] == clock)
            .map(|p| p["units"][0].clone())
            .unwrap()
    };
    for newton in ["0", "1"] {
        let (flat, piped) = (at(newton, "0"), at(newton, "1500"));
        assert_eq!(flat["latency"], 0, "{flat}");
        assert!(piped["latency"].as_u64().unwrap() >= 1, "{piped}");
        let (d0, d1) = (
            flat["delay_ps"].as_f64().unwrap(),
            piped["delay_ps"].as_f64().unwrap(),
        );
        assert!(
            d1 < d0 && d1 <= 1500.0 * 1.2,
            "unpipelined {d0} ps, pipelined {d1} ps"
        );
    }
    assert!(dir.path().join("pareto-delay.svg").exists());
}

#[test]
fn attribute_ranks_the_nodes_by_their_share_of_the_error() {
    let dir = tempfile::tempdir().unwrap();
    let scene = small_wall(dir.path(), 48, 1, 64, true);
    let md = dir.path().join("attr.md");
    let o = bumpmux()
        .args([
            "attribute",
            "-c",
            "configs/minimal.toml",
            "--units",
            "proposed",
            "-s",
        ])
        .arg(&scene)
        .arg("--out")
        .arg(&md)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(md.with_extension("json")).unwrap()).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows[0]["node"], "(base config)");
    let base = rows[0]["mse"].as_f64().unwrap();
    assert!(base > 0.0);
    // Ranked by share; at minimal widths some node removes a real part of the error.
    let shares: Vec<f64> = rows[1..]
        .iter()
        .map(|r| r["share"].as_f64().unwrap())
        .collect();
    assert!(shares.windows(2).all(|w| w[0] >= w[1]), "{shares:?}");
    assert!(shares[0] > 0.1, "{rows:?}");
    // A share is what the MSE says it is.
    let top = &rows[1];
    let want = (base - top["mse"].as_f64().unwrap()) / base;
    assert!((top["share"].as_f64().unwrap() - want).abs() < 1e-9);
    // The classic unit's formats are not offered for the proposed unit.
    assert!(rows
        .iter()
        .all(|r| !r["node"].as_str().unwrap().starts_with("classic.")));
    assert!(std::fs::read_to_string(&md)
        .unwrap()
        .contains("| proposed |"));
}

#[test]
fn speed_and_fidelity_table_covers_every_reading() {
    let dir = tempfile::tempdir().unwrap();
    let scene = small_wall(dir.path(), 40, 1, 32, true);
    let sims = eda::tools::find(eda::tools::Tool::Verilator).is_ok()
        && eda::tools::find(eda::tools::Tool::Iverilog).is_ok();
    assert!(
        sims || std::env::var("CI").map_or(true, |v| v != "true"),
        "simulators missing in CI"
    );
    let mut c = bumpmux();
    c.args([
        "bench",
        "-c",
        "configs/minimal.toml",
        "--rounds",
        "1",
        "--scene",
    ])
    .arg(&scene);
    if sims {
        c.args(["--sims", "300"]);
    }
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = String::from_utf8_lossy(&o.stdout);
    let row = |name: &str| -> Vec<String> {
        t.lines()
            .find(|l| l.starts_with(&format!("| {name} |")))
            .unwrap_or_else(|| panic!("no {name} row:\n{t}"))
            .split('|')
            .map(|c| c.trim().to_string())
            .collect()
    };
    // Columns: name, fragments/s, ratio, checked, differ, max LSB.
    assert_eq!(row("f32 float shader")[3], "1.0000");
    assert_eq!(row("bit-true model")[5], "0");
    assert_eq!(
        row("compiled netlist")[5],
        "0",
        "the compiled reading is bit-true"
    );
    // At minimal widths the float readings differ from the hardware somewhere.
    assert_ne!(row("f64 reference")[5], "0", "{t}");
    if sims {
        for s in ["Verilator", "Icarus Verilog"] {
            assert_eq!(row(s)[5], "0", "{s} disagrees:\n{t}");
            assert!(row(s)[4].parse::<u64>().unwrap() > 300);
        }
    }
}

/// `bumpmux fit` on a small brick wall: the fitted config meets its bound when rendered,
/// passes `bumpmux verify`, says why it chose each width, and is smaller than the default.
#[test]
fn fit_yields_a_verified_config_within_its_bound() {
    let sims = eda::tools::find(eda::tools::Tool::Verilator).is_ok();
    assert!(
        sims || std::env::var("CI").map_or(true, |v| v != "true"),
        "verilator missing in CI"
    );
    let dir = tempfile::tempdir().unwrap();
    let scene = small_wall(dir.path(), 48, 2, 64, false);
    let fitted = dir.path().join("fitted.toml");
    let mut c = bumpmux();
    c.args(["fit", "--max-lsb", "1", "-s"])
        .arg(&scene)
        .arg("-o")
        .arg(&fitted)
        .arg("--work")
        .arg(dir.path().join("work"))
        .args(["--rtl-vectors", if sims { "500" } else { "0" }])
        .arg("--json")
        .arg(dir.path().join("fit.json"));
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = String::from_utf8_lossy(&o.stdout);
    // The measured ranges: normalized components lie in [-1, 1], and the wall's
    // interpolated normals never come near zero length.
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("fit.json")).unwrap())
            .unwrap();
    let key = |k: &str| {
        r["ranges"]
            .as_array()
            .unwrap()
            .iter()
            .find(|x| x["key"] == k)
            .unwrap_or_else(|| panic!("no range for {k}: {r}"))
            .clone()
    };
    let n = key("normalizer.output");
    let (lo, hi) = (n["lo"].as_f64().unwrap(), n["hi"].as_f64().unwrap());
    assert!(-1.01 <= lo && lo < hi && hi <= 1.01, "{n}");
    let sumsq = r["labelled"]
        .as_array()
        .unwrap()
        .iter()
        .find(|x| x["label"] == "sumsq")
        .unwrap()
        .clone();
    assert!(sumsq["lo"].as_f64().unwrap() > 0.25, "{sumsq}");
    let t = std::fs::read_to_string(&fitted).unwrap();
    assert!(
        t.contains("proposed = true") && t.contains("classic = false"),
        "{t}"
    );
    assert!(t.matches("# fit: narrowed from").count() >= 3, "{t}");
    assert!(t.contains("saves"), "{t}");
    // The saving is real: the analytic GE of the fitted proposed unit is below the default's.
    let ge = |cfg: &str| -> f64 {
        let out = bumpmux().args(["check-config", cfg]).output().unwrap();
        let s = String::from_utf8_lossy(&out.stdout);
        let l = s
            .lines()
            .find(|l| l.starts_with("== proposed"))
            .unwrap()
            .to_string();
        l.split("about ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    assert!(
        ge(fitted.to_str().unwrap()) < ge("configs/default.toml"),
        "{summary}"
    );
    // Its bound holds when rendered.
    let out = dir.path().join("render");
    let o = bumpmux()
        .args(["render", "--units", "proposed", "--scene"])
        .arg(&scene)
        .arg("--config")
        .arg(&fitted)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert!(m["units"][0]["max_abs_lsb"].as_u64().unwrap() <= 1, "{m}");
    // And it passes verify.
    if sims {
        let o = bumpmux()
            .arg("verify")
            .arg(&fitted)
            .args(["-n", "2000", "--sim", "verilator", "--work"])
            .arg(dir.path().join("verify"))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
    }
    tradeoff_report_from(dir.path(), &scene, &r);
}

/// The classic unit fitted to the same bound, a small width sweep and the fidelity table,
/// assembled with the proposed fit into the trade-off report.
fn tradeoff_report_from(dir: &Path, scene: &Path, proposed: &serde_json::Value) {
    let fits = dir.join("fits");
    std::fs::create_dir_all(&fits).unwrap();
    std::fs::copy(dir.join("fit.json"), fits.join("wall.json")).unwrap();
    let o = bumpmux()
        .args([
            "fit",
            "--unit",
            "classic",
            "--max-lsb",
            "1",
            "--rtl-vectors",
            "0",
            "-s",
        ])
        .arg(scene)
        .arg("-o")
        .arg(dir.join("fitted-classic.toml"))
        .arg("--json")
        .arg(fits.join("wall-classic.json"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let classic: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fits.join("wall-classic.json")).unwrap())
            .unwrap();
    assert_eq!(classic["unit"], "classic");
    assert!(classic["max_lsb"].as_u64().unwrap() <= 1, "{classic}");
    let t = std::fs::read_to_string(dir.join("fitted-classic.toml")).unwrap();
    assert!(
        t.contains("classic = true   # fit:") && t.contains("proposed = false"),
        "{t}"
    );
    let o = bumpmux()
        .args([
            "sweep",
            "--base",
            "configs/default.toml",
            "--vary",
            "vector.width=8|12",
            "--units",
            "proposed,classic",
            "--analytic",
            "-n",
            "500",
            "--scene",
        ])
        .arg(scene)
        .arg("--out")
        .arg(dir.join("sweep"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = bumpmux()
        .args(["bench", "--rounds", "1", "--scene"])
        .arg(scene)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::write(dir.join("fidelity.md"), &o.stdout).unwrap();
    let report = dir.join("report").join("tradeoff.md");
    std::fs::create_dir_all(report.parent().unwrap()).unwrap();
    let assemble = || {
        let o = bumpmux()
            .arg("tradeoff-report")
            .arg("--sweep")
            .arg(dir.join("sweep/points.json"))
            .arg("--fits")
            .arg(&fits)
            .arg("--fidelity")
            .arg(dir.join("fidelity.md"))
            .arg("--out")
            .arg(&report)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(&report).unwrap()
    };
    let md = assemble();
    // The headline ratio is the two fits' own figures.
    let (pge, cge) = (
        proposed["ge"].as_f64().unwrap(),
        classic["ge"].as_f64().unwrap(),
    );
    let headline = format!("classic unit is {:.2}x the proposed unit's area", cge / pge);
    assert!(md.contains(&headline), "{headline}\n{md}");
    assert!(
        md.contains(&format!(
            "| [wall](tradeoff/fit-wall.toml) | proposed | {pge:.0} |"
        )),
        "{md}"
    );
    assert!(md.contains("| f32 "), "{md}");
    for f in ["tradeoff-pareto-ge.svg", "tradeoff-pareto-ge.png"] {
        assert!(report.parent().unwrap().join(f).exists(), "{f} missing");
    }
    // The same inputs give the same page.
    assert!(assemble() == md, "the report is not deterministic");
}

/// Shards of one sweep written concurrently into one directory, as a job array does: each
/// process's files stay in the manifest, so a rerun may overwrite them.
#[test]
fn concurrent_shards_share_an_output_directory() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let spawn = |i: usize| {
        let mut args = GRID.to_vec();
        let s = format!("{i}/3");
        args.extend(["--shard", &s]);
        bumpmux()
            .args(&args)
            .arg("--out")
            .arg(&out)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    for round in 0..2 {
        let kids: Vec<_> = (0..3).map(spawn).collect();
        for k in kids {
            let o = k.wait_with_output().unwrap();
            assert!(
                o.status.success(),
                "round {round}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
    }
    let manifest = std::fs::read_to_string(out.join(".bumpmux-files")).unwrap();
    for i in 0..3 {
        assert!(
            manifest.contains(&format!("  shard-{i}-of-3.json\n")),
            "{manifest}"
        );
    }
}
