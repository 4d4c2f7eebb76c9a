//! The fuzz targets under proptest: random bytes, and mutations of valid inputs, so the
//! targets run on every `cargo test` whatever the toolchain. Every input libFuzzer ever
//! crashed on is kept in `fuzz/regressions/<target>/` and replayed here.

use proptest::prelude::*;
use std::path::PathBuf;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A shipped file's text with one byte range replaced: a cheap structure-aware mutation.
fn mutated(base: &str) -> impl Strategy<Value = Vec<u8>> {
    let len = base.len();
    let bytes = base.as_bytes().to_vec();
    (
        0..len,
        0..16usize,
        proptest::collection::vec(any::<u8>(), 0..12),
    )
        .prop_map(move |(at, cut, ins)| {
            let mut b = bytes.clone();
            let end = (at + cut).min(b.len());
            b.splice(at..end, ins);
            b
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn config_parse_never_panics(data in proptest::collection::vec(any::<u8>(), 0..512)) {
        fuzzing::config_parse(&data);
    }

    #[test]
    fn mutated_configs_never_panic(data in mutated(include_str!("../../../configs/default.toml"))) {
        fuzzing::config_parse(&data);
    }

    #[test]
    fn scene_parse_never_panics(data in proptest::collection::vec(any::<u8>(), 0..512)) {
        fuzzing::scene_parse(&data);
    }

    #[test]
    fn mutated_scenes_never_panic(data in mutated(include_str!("../../../fuzz/seeds/scene_parse/small_bricks.toml"))) {
        fuzzing::scene_parse(&data);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn model_agrees_with_compiled_reading(data in proptest::collection::vec(any::<u8>(), 8..160)) {
        fuzzing::model_vs_interp(&data);
    }
}

/// Every saved crash and every seed input, through its target.
#[test]
fn regressions_and_seeds_replay() {
    let targets: [(&str, Target); 3] = [
        ("config_parse", fuzzing::config_parse),
        ("scene_parse", fuzzing::scene_parse),
        ("model_vs_interp", fuzzing::model_vs_interp),
    ];
    let mut n = 0;
    for (name, f) in targets {
        for dir in ["fuzz/regressions", "fuzz/seeds"] {
            let d = repo().join(dir).join(name);
            let Ok(rd) = std::fs::read_dir(&d) else {
                continue;
            };
            for e in rd.flatten() {
                let data = std::fs::read(e.path()).unwrap();
                f(&data);
                n += 1;
            }
        }
    }
    assert!(n > 0, "no seeds found under fuzz/seeds");
}

/// Every shipped scene, shrunk to the fuzz target's "small" (32 × 32, one frame, a 16 × 8
/// tessellation, a 32² map), goes through `scene_parse`, which asserts that a small valid
/// scene prepares; and a point light on the surface, the one refusal it allows, does not
/// count as a failure.
#[test]
fn small_shipped_scenes_prepare_under_the_fuzz_target() {
    let dir = repo().join("configs/scenes");
    let mut n = 0;
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    for p in files {
        let text = std::fs::read_to_string(&p).unwrap();
        if text.contains("\"png\"") {
            continue;
        }
        let mut section = String::new();
        let small: String = text
            .lines()
            .map(|l| {
                let t = l.trim();
                if t.starts_with('[') {
                    section = t.to_string();
                }
                let key = t.split('=').next().unwrap_or("").trim();
                match (section.as_str(), key) {
                    ("[image]", "width") => "width = 32".into(),
                    ("[image]", "height") => "height = 32".into(),
                    ("[image]", "frames") => "frames = 1".into(),
                    ("[surface]", "tessellation") => "tessellation = [16, 8]".into(),
                    ("[bump]", "map_size") => "map_size = 32".into(),
                    _ => l.to_string(),
                }
            })
            .collect::<Vec<_>>()
            .join("\n");
        let s = scene::format::parse(&small, "small.toml")
            .unwrap_or_else(|e| panic!("{}: the shrunk scene must parse: {e}", p.display()));
        // Small as the target counts it, so that it goes on to prepare.
        assert!(
            s.image.width * s.image.height <= 64 * 64
                && s.image.frames <= 2
                && s.bump.as_ref().is_none_or(|b| b.map_size <= 64),
            "{}: not shrunk",
            p.display()
        );
        fuzzing::scene_parse(small.as_bytes());
        n += 1;
    }
    assert!(n >= 8, "only {n} shipped scenes tried");
    let seed = include_str!("../../../fuzz/seeds/scene_parse/small_bricks.toml");
    let on_surface = seed.replace("position = [-1.8, 1.2, 1.5]", "position = [0.0, 0.0, 0.0]");
    assert_ne!(on_surface, seed, "the seed's light position moved");
    fuzzing::scene_parse(on_surface.as_bytes());
}

type Target = fn(&[u8]);

/// `scripts/fuzz.sh` without nightly: every target named in `BUMPMUX_FUZZ_TARGETS` (all by
/// default) runs for `BUMPMUX_FUZZ_SECONDS` seconds of wall time, all at once as libFuzzer
/// runs them, on batches of random and mutated inputs, each batch from a fresh seed, until
/// the time is up. The executions per target go to `BUMPMUX_FUZZ_SUMMARY` (the same JSON
/// shape as the libFuzzer run, with `"engine": "proptest"`), and each failing input (the
/// one proptest reports after its shrinking) to `BUMPMUX_FUZZ_ARTIFACTS/<target>/`. Without
/// `BUMPMUX_FUZZ_SECONDS` it returns at once, so `cargo test` stays bounded.
#[test]
fn timed_fuzz() {
    use proptest::strategy::SBoxedStrategy;
    use proptest::test_runner::{Config, RngAlgorithm, TestError, TestRng, TestRunner};
    let Some(secs) = std::env::var("BUMPMUX_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse::<u64>().ok())
    else {
        return;
    };
    let names = std::env::var("BUMPMUX_FUZZ_TARGETS")
        .unwrap_or_else(|_| "config_parse scene_parse model_vs_interp".into());
    let artifacts = std::env::var("BUMPMUX_FUZZ_ARTIFACTS")
        .map(PathBuf::from)
        .unwrap_or_else(|_| repo().join("fuzz/artifacts"));
    // A fresh base seed per run (printed, so a run can be repeated with BUMPMUX_FUZZ_SEED).
    let base: u64 = std::env::var("BUMPMUX_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_nanos() as u64)
                .unwrap_or(1)
        });
    eprintln!("timed_fuzz: {secs} s per target, base seed {base}");
    let bytes = |lo: usize, hi: usize| proptest::collection::vec(any::<u8>(), lo..hi).sboxed();
    type Inputs = Vec<SBoxedStrategy<Vec<u8>>>;
    let all: Vec<(&str, Target, Inputs)> = vec![
        (
            "config_parse",
            fuzzing::config_parse,
            vec![
                bytes(0, 512),
                mutated(include_str!("../../../configs/default.toml")).sboxed(),
            ],
        ),
        (
            "scene_parse",
            fuzzing::scene_parse,
            vec![
                bytes(0, 512),
                mutated(include_str!(
                    "../../../fuzz/seeds/scene_parse/small_bricks.toml"
                ))
                .sboxed(),
            ],
        ),
        (
            "model_vs_interp",
            fuzzing::model_vs_interp,
            vec![bytes(8, 160)],
        ),
    ];
    let chosen: Vec<_> = all
        .into_iter()
        .filter(|(n, _, _)| names.split_whitespace().any(|x| x == *n))
        .collect();
    assert!(!chosen.is_empty(), "no known target in `{names}`");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(secs);
    let results: Vec<(String, u64, u64, f64)> = std::thread::scope(|sc| {
        let handles: Vec<_> = chosen
            .iter()
            .enumerate()
            .map(|(ti, (name, target, strategies))| {
                let artifacts = artifacts.join(name);
                sc.spawn(move || {
                    let start = std::time::Instant::now();
                    let (mut runs, mut crashes, mut batch) = (0u64, 0u64, 0u64);
                    while std::time::Instant::now() < deadline {
                        let mut seed = [0u8; 32];
                        seed[..8].copy_from_slice(&base.to_le_bytes());
                        seed[8..16].copy_from_slice(&(ti as u64).to_le_bytes());
                        seed[16..24].copy_from_slice(&batch.to_le_bytes());
                        let strategy = &strategies[batch as usize % strategies.len()];
                        batch += 1;
                        let cases = 32;
                        let mut runner = TestRunner::new_with_rng(
                            Config {
                                cases,
                                failure_persistence: None,
                                ..Config::default()
                            },
                            TestRng::from_seed(RngAlgorithm::ChaCha, &seed),
                        );
                        match runner.run(strategy, |data| {
                            target(&data);
                            Ok(())
                        }) {
                            Ok(()) => runs += cases as u64,
                            Err(TestError::Fail(why, input)) => {
                                runs += cases as u64;
                                crashes += 1;
                                let _ = std::fs::create_dir_all(&artifacts);
                                // Named by content (FNV-1a), so one fault found by many
                                // batches leaves one file, as libFuzzer's crash-<hash> do.
                                let hash = input.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
                                    (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
                                });
                                let file = artifacts.join(format!("crash-proptest-{hash:016x}"));
                                let _ = std::fs::write(&file, &input);
                                eprintln!(
                                    "timed_fuzz {name}: failing input in {}: {why}",
                                    file.display()
                                );
                            }
                            Err(TestError::Abort(why)) => panic!("{name}: proptest aborted: {why}"),
                        }
                    }
                    (
                        name.to_string(),
                        runs,
                        crashes,
                        start.elapsed().as_secs_f64(),
                    )
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a fuzzing thread"))
            .collect()
    });
    let mut json = String::from("{\n");
    for (i, (name, runs, crashes, took)) in results.iter().enumerate() {
        eprintln!(
            "fuzz {name}: {runs} executions in {took:.0} s ({:.0}/s) under proptest, {crashes} crash(es)",
            *runs as f64 / took
        );
        json += &format!(
            "  \"{name}\": {{\"engine\": \"proptest\", \"executions\": {runs}, \"per_second\": {}, \"coverage\": 0, \"crashes\": {crashes}, \"seconds\": {}}}{}\n",
            (*runs as f64 / took) as u64,
            took.round() as u64,
            if i + 1 < results.len() { "," } else { "" }
        );
    }
    json += "}\n";
    if let Ok(p) = std::env::var("BUMPMUX_FUZZ_SUMMARY") {
        std::fs::write(&p, json).unwrap_or_else(|e| panic!("{p}: {e}"));
    }
    let crashed: u64 = results.iter().map(|r| r.2).sum();
    assert_eq!(crashed, 0, "the timed proptest fuzzer found failing inputs");
}
