//! Every command block of README.md runs as shown on the current default.
//!
//! The test reads README.md, collects each command of its `sh` blocks and each `$ command`
//! transcript, and requires every one of them to be in [`PLAN`]: run here (with small
//! counts where the README's would take minutes), compared line for line with the
//! transcript, or named with the test that runs it. A command added to README without a
//! plan, or a plan whose command left README, fails the test.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// One command of README: its text with continuation lines joined, and for a transcript
/// the output README shows after it.
#[derive(Debug)]
struct Shown {
    command: String,
    transcript: Option<Vec<String>>,
}

/// The commands of README's `sh` blocks and its `$ ` transcripts.
fn shown_commands(readme: &str) -> Vec<Shown> {
    let mut out = Vec::new();
    let mut lines = readme.lines();
    while let Some(l) = lines.next() {
        let Some(info) = l.strip_prefix("```") else {
            continue;
        };
        let body: Vec<&str> = lines
            .by_ref()
            .take_while(|l| !l.starts_with("```"))
            .collect();
        if info.trim() == "sh" {
            let mut cmd = String::new();
            for line in body {
                let code = match line.find(" #") {
                    Some(i) => &line[..i],
                    None if line.trim_start().starts_with('#') => "",
                    None => line,
                };
                let code = code.trim();
                if let Some(head) = code.strip_suffix('\\') {
                    cmd.push_str(head.trim());
                    cmd.push(' ');
                    continue;
                }
                cmd.push_str(code);
                if !cmd.trim().is_empty() {
                    out.push(Shown {
                        command: cmd.trim().to_string(),
                        transcript: None,
                    });
                }
                cmd.clear();
            }
        } else if let Some(first) = body.first().and_then(|l| l.strip_prefix("$ ")) {
            out.push(Shown {
                command: first.trim().to_string(),
                transcript: Some(body[1..].iter().map(|s| s.to_string()).collect()),
            });
        }
    }
    out
}

/// What the test does with one README command.
enum Plan {
    /// Run it in a scratch directory, with these replacements of README's text (small
    /// counts, a smaller scene), and check the result with the function.
    Run(&'static [(&'static str, &'static str)], fn(&Path, &str)),
    /// Run it and compare its output with README's transcript, line for line.
    Transcript,
    /// Run elsewhere: the test file and a fragment of its text that holds the same command.
    RunBy(&'static str, &'static str),
    /// A script of bumpmux steps (`$B` the binary, `"$C"` the default config): each step
    /// run in turn with these replacements.
    Script(&'static str, &'static [(&'static str, &'static str)]),
}

const SWEEP: &str = "bumpmux sweep --base configs/default.toml --vary rsqrt.lut_bits=4..10:2,rsqrt.newton=0..2,specular.method='squaring|logexp' --scene configs/scenes/brick_wall.toml --out out/sweep";
const SHARDS: &str = "parallel bumpmux sweep --base configs/default.toml --vary 'vector.width=8..16' --shard {}/8 --out out/sweep ::: 0 1 2 3 4 5 6 7";

/// Every README command, and how it is exercised.
const PLAN: &[(&str, Plan)] = &[
    (
        "scripts/run.sh",
        // Each bumpmux step of the script, in its order, with small counts: the area step
        // synthesizes the minimal config (the default's three units take minutes), and the
        // render draws the small brick wall.
        Plan::Script(
            "scripts/run.sh",
            &[
                ("--count 100000", "--count 2000"),
                ("--count 20000", "--count 500"),
                ("area configs/default.toml", "area configs/minimal.toml"),
                ("configs/scenes/brick_wall.toml", "small_wall.toml"),
            ],
        ),
    ),
    ("scripts/test.sh", Plan::RunBy(".ci/run", "scripts/test.sh")),
    (
        "cargo install --path . --locked",
        Plan::RunBy("tests/install.rs", "\"install\""),
    ),
    (
        "bumpmux gen default --out rtl",
        Plan::Run(&[], |dir, _| {
            for unit in ["phong", "proposed", "classic"] {
                let top = dir.join(format!("rtl/{unit}/{unit}.v"));
                let text = std::fs::read_to_string(&top)
                    .unwrap_or_else(|e| panic!("{}: {e}", top.display()));
                assert!(text.contains(&format!("module {unit} (")), "{}", top.display());
            }
        }),
    ),
    (
        "bumpmux area minimal --units phong --liberty sky130_fd_sc_hd__tt_025C_1v80.lib.gz --gate-level 300",
        Plan::RunBy("tests/silicon/main.rs", "&[\"--units\", \"phong\", \"--gate-level\", \"300\"]"),
    ),
    (
        SWEEP,
        Plan::Run(
            &[
                ("--out out/sweep", "--out out/sweep --analytic -n 200"),
                ("configs/scenes/brick_wall.toml", "small_wall.toml"),
            ],
            |dir, _| {
                let points: serde_json::Value = serde_json::from_str(
                    &std::fs::read_to_string(dir.join("out/sweep/points.json")).unwrap(),
                )
                .unwrap();
                let points = points.as_array().expect("points.json is an array of points");
                assert_eq!(points.len(), 4 * 3 * 2, "README's sweep has 24 points");
                let refused: Vec<String> = points
                    .iter()
                    .filter(|p| !p["invalid"].is_null())
                    .map(|p| p.to_string())
                    .collect();
                assert!(refused.is_empty(), "README's sweep refuses points: {refused:?}");
                for f in ["points.csv", "pareto-ge.svg", "pareto-ge.png", "pareto-delay.svg", "pareto-delay.png"] {
                    assert!(dir.join("out/sweep").join(f).is_file(), "README's sweep writes no {f}");
                }
            },
        ),
    ),
    (
        SHARDS,
        Plan::Run(
            &[
                ("parallel bumpmux", "bumpmux"),
                ("--out out/sweep", "--out out/shards --analytic -n 100"),
            ],
            |_, _| {},
        ),
    ),
    (
        "bumpmux sweep-merge out/sweep --out out/sweep",
        Plan::Run(&[("out/sweep", "out/shards")], |dir, _| {
            let points: serde_json::Value = serde_json::from_str(
                &std::fs::read_to_string(dir.join("out/shards/points.json")).unwrap(),
            )
            .unwrap();
            // vector.width = 8..16 is nine widths, each measured for every unit of default.
            let n = points.as_array().map_or(0, |p| p.len());
            assert_eq!(n, 9, "the merged shards hold every point: {points}");
        }),
    ),
    (
        "bumpmux sweep --base configs/default.toml --vary 'vector.width=8..16' --shard ${SLURM_ARRAY_TASK_ID}/8 --out /shared/sweep",
        // The same command as the GNU parallel line, one shard a task.
        Plan::RunBy("tests/readme.rs", "--shard {}/8"),
    ),
    ("bumpmux check-config typo.toml", Plan::Transcript),
    (
        "bumpmux gen configs/pipelined.toml --unit proposed --out out/rtl",
        Plan::Transcript,
    ),
];

/// Split a command line into words, honouring single quotes (all README uses).
fn words(cmd: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut any = false;
    for c in cmd.chars() {
        match c {
            '\'' => {
                quoted = !quoted;
                any = true;
            }
            c if c.is_whitespace() && !quoted => {
                if any || !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
                any = false;
            }
            c => cur.push(c),
        }
    }
    if any || !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Run one README command line in `dir` with the test's bumpmux; `{}` with `:::` after it
/// expands as GNU parallel does (one run per value, in turn).
fn run_line(dir: &Path, line: &str) -> (bool, String, String) {
    let (cmd, values) = match line.split_once(" ::: ") {
        Some((c, v)) => (c, v.split_whitespace().collect::<Vec<_>>()),
        None => (line, vec![""]),
    };
    let mut stdout = String::new();
    let mut stderr = String::new();
    for v in values {
        let w = words(&cmd.replace("{}", v));
        assert_eq!(w[0], "bumpmux", "{line}");
        let out = Command::new(env!("CARGO_BIN_EXE_bumpmux"))
            .args(&w[1..])
            .current_dir(dir)
            .env("BUMPMUX_CACHE_DIR", dir.join("cache"))
            .env_remove("BUMPMUX_LIBERTY")
            .output()
            .unwrap();
        stdout.push_str(&String::from_utf8_lossy(&out.stdout));
        stderr.push_str(&String::from_utf8_lossy(&out.stderr));
        if !out.status.success() {
            return (false, stdout, stderr);
        }
    }
    (true, stdout, stderr)
}

/// A copy of what README's commands read, under `dir`: the configs, and the brick wall at a
/// small size for the sweep.
fn scratch(dir: &Path) {
    let cfgs = dir.join("configs/scenes");
    std::fs::create_dir_all(&cfgs).unwrap();
    for sub in ["configs", "configs/scenes"] {
        for e in std::fs::read_dir(root().join(sub)).unwrap().flatten() {
            if e.path().is_file() {
                std::fs::copy(e.path(), dir.join(sub).join(e.file_name())).unwrap();
            }
        }
    }
    let wall = std::fs::read_to_string(root().join("configs/scenes/brick_wall.toml")).unwrap();
    let small = wall
        .replace("width = 256", "width = 24")
        .replace("height = 256", "height = 24")
        .replace("frames = 4", "frames = 1");
    assert_ne!(small, wall, "the brick wall's image size moved");
    std::fs::write(dir.join("small_wall.toml"), small).unwrap();
    // README's typo: the normalizer's `lut_bits` misspelt in a copy of the default.
    let default = std::fs::read_to_string(root().join("configs/default.toml")).unwrap();
    std::fs::write(
        dir.join("typo.toml"),
        default.replacen("lut_bits = ", "lut_bitz = ", 1),
    )
    .unwrap();
}

#[test]
fn every_readme_command_is_planned_and_every_plan_is_in_readme() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let shown = shown_commands(&readme);
    for s in &shown {
        assert!(
            PLAN.iter().any(|(c, _)| *c == s.command),
            "README.md shows `{}`, which tests/readme.rs does not run: add it to PLAN",
            s.command
        );
    }
    for (c, _) in PLAN {
        assert!(
            shown.iter().any(|s| s.command == *c),
            "PLAN in tests/readme.rs holds `{c}`, which README.md no longer shows"
        );
    }
}

#[test]
fn every_readme_command_runs_as_shown() {
    if let Err(e) = eda::tools::find(eda::tools::Tool::Yosys) {
        if std::env::var("CI").is_ok_and(|v| v == "true") {
            panic!("CI=true and a tool is missing: {e}");
        }
        eprintln!("SKIPPED (not under CI): {e}");
        return;
    }
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let shown = shown_commands(&readme);
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    scratch(dir);
    // In README's order: sweep-merge joins the shards the line before it wrote.
    for s in &shown {
        let (_, plan) = PLAN.iter().find(|(c, _)| *c == s.command).unwrap();
        match plan {
            Plan::Run(edits, check) => {
                let mut line = s.command.clone();
                for (from, to) in *edits {
                    assert!(line.contains(from), "`{from}` is not in `{line}`");
                    line = line.replace(from, to);
                }
                let (ok, stdout, stderr) = run_line(dir, &line);
                assert!(
                    ok,
                    "README's `{}` (run as `{line}`) failed:\n{stderr}",
                    s.command
                );
                check(dir, &stdout);
            }
            Plan::Transcript => {
                let (_, stdout, stderr) = run_line(dir, &s.command);
                let got: Vec<&str> = stdout.lines().chain(stderr.lines()).collect();
                let want = s.transcript.as_ref().unwrap();
                assert_eq!(
                    got.len(),
                    want.len(),
                    "README's `{}` prints {} lines, README shows {}:\n{}",
                    s.command,
                    got.len(),
                    want.len(),
                    got.join("\n")
                );
                for (i, (g, w)) in got.iter().zip(want).enumerate() {
                    assert_eq!(
                        g.trim_end(),
                        w.trim_end(),
                        "README's `{}`, line {} of its output",
                        s.command,
                        i + 1
                    );
                }
            }
            Plan::Script(file, edits) => {
                let text = std::fs::read_to_string(root().join(file)).unwrap();
                let steps: Vec<String> = text
                    .lines()
                    .filter_map(|l| l.strip_prefix("$B "))
                    .map(|l| format!("bumpmux {}", l.replace("\"$C\"", "configs/default.toml")))
                    .map(|l| l.split(" | ").next().unwrap().to_string())
                    .collect();
                assert!(steps.len() >= 5, "{file} has {} bumpmux steps", steps.len());
                for (from, _) in *edits {
                    assert!(
                        steps.iter().any(|l| l.contains(from)),
                        "`{from}` is in no step of {file}"
                    );
                }
                for step in steps {
                    let mut line = step.clone();
                    for (from, to) in *edits {
                        line = line.replace(from, to);
                    }
                    let (ok, stdout, stderr) = run_line(dir, &line);
                    assert!(
                        ok,
                        "{file}'s `{step}` (run as `{line}`) failed:\n{stdout}{stderr}"
                    );
                    if step.starts_with("bumpmux verify") {
                        assert!(stdout.contains("proposed: PASS in "), "{stdout}");
                    }
                }
            }
            Plan::RunBy(file, fragment) => {
                let text = std::fs::read_to_string(root().join(file)).unwrap();
                assert!(
                    text.contains(fragment),
                    "README's `{}` is said to run in {file}, which no longer holds `{fragment}`",
                    s.command
                );
            }
        }
    }
}
