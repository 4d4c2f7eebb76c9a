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
    fn model_agrees_with_interpreter(data in proptest::collection::vec(any::<u8>(), 8..160)) {
        fuzzing::model_vs_interp(&data);
    }
}

/// Every saved crash and every seed input, through its target.
#[test]
fn regressions_and_seeds_replay() {
    type Target = fn(&[u8]);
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
