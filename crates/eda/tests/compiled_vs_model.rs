//! The compiled reading of the traced netlist against the model (hwmodel's Eval) on 100
//! seeded random configs, every unit, random vectors and the extremes, batches both full
//! and partial.

use hwmodel::random_config::random_valid;
use hwmodel::vectors::{self, Model};
use ir::compiled::{Compiled, Ranges};
use ir::Netlist;
use rand::SeedableRng;

/// The run's seed: `BUMPMUX_SEED` (which `scripts/test.sh` draws fresh every run), else
/// `fallback`; offset per test so that two tests never share a stream.
fn seed(fallback: u64, offset: u64) -> u64 {
    eda::sim::env_seed()
        .map(|s| s.wrapping_add(offset))
        .unwrap_or(fallback)
}

#[test]
fn compiled_reading_matches_model_on_random_configs() {
    let seed = seed(77, 0);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut checked = 0;
    for k in 0..100 {
        let (text, cfg) = random_valid(&mut rng, &format!("r{k}"));
        for &unit in &cfg.units {
            let mut m = Model::new(&cfg, unit);
            let net = Netlist::build(&cfg, unit).unwrap();
            let mut interp = Compiled::new(&net);
            let mut vs: Vec<Vec<i128>> =
                vectors::extremes(&m).into_iter().map(|e| e.raws).collect();
            vs.extend(vectors::random_chunk(&m, seed, k, 517));
            for (v, got) in vs.iter().zip(interp.eval(&vs)) {
                assert_eq!(
                    m.eval(v).to_vec(),
                    got,
                    "config {k} (seed {seed}), {unit}, vector {v:?}\n{text}\nreplay: BUMPMUX_SEED={} cargo test -p eda --test compiled_vs_model",
                    std::env::var("BUMPMUX_SEED").unwrap_or_default()
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 50_000, "{checked}");
}

/// The value ranges `fit` reads: every node's range lies inside the node's format, the
/// outputs' ranges are exactly the smallest and largest outputs, and splitting the vectors
/// into batches gives the same ranges as one batch.
#[test]
fn node_ranges_cover_exactly_what_was_computed() {
    let seed = seed(78, 1);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    for k in 0..20 {
        let (text, cfg) = random_valid(&mut rng, &format!("r{k}"));
        for &unit in &cfg.units {
            let m = Model::new(&cfg, unit);
            let net = Netlist::build(&cfg, unit).unwrap();
            let mut interp = Compiled::for_ranges(&net);
            let mut vs: Vec<Vec<i128>> =
                vectors::extremes(&m).into_iter().map(|e| e.raws).collect();
            vs.extend(vectors::random_chunk(&m, seed, k, 300));
            let outs = Compiled::new(&net).eval(&vs);
            let mut whole = Ranges::new(&net);
            interp.eval_ranges(&vs, &mut whole);
            let mut split = Ranges::new(&net);
            for part in vs.chunks(77) {
                interp.eval_ranges(part, &mut split);
            }
            assert_eq!(whole.0, split.0, "config {k}, {unit}\n{text}");
            for (id, node) in net.nodes.iter().enumerate() {
                let (lo, hi) = whole.0[id].expect("every node evaluated");
                assert!(
                    lo <= hi && node.fmt.contains_raw(lo) && node.fmt.contains_raw(hi),
                    "config {k}, {unit}, node {id} ({:?}, {}): range {lo}..{hi}\n{text}",
                    node.op,
                    node.fmt
                );
            }
            for (o, &(_, id)) in net.outputs.iter().enumerate() {
                let lo = outs.iter().map(|v| v[o]).min().unwrap();
                let hi = outs.iter().map(|v| v[o]).max().unwrap();
                assert_eq!(
                    whole.0[id],
                    Some((lo, hi)),
                    "config {k}, {unit}, output {o}"
                );
            }
        }
    }
}

/// `flow::error_stats` (the compiled reading, as `sweep` uses it) gives the statistics
/// the model gives on the same vectors, figure for figure.
#[test]
fn error_stats_from_the_compiled_reading_are_the_models() {
    let cfg = hwmodel::config::load(std::path::Path::new("../../configs/minimal.toml")).unwrap();
    for &unit in &cfg.units {
        let got = eda::flow::error_stats(&cfg, unit, 5000, 4, 7).unwrap();
        let mut m = Model::new(&cfg, unit);
        let mut want = vectors::Stats::default();
        let mut rows: Vec<Vec<i128>> = vectors::extremes(&m).into_iter().map(|e| e.raws).collect();
        rows.extend(vectors::random_chunk(&m, 4, 0, 4096));
        rows.extend(vectors::random_chunk(&m, 4, 1, 5000 - 4096));
        for r in &rows {
            let (g, w) = vectors::evaluate(&mut m, r);
            want.add(&g, &w);
        }
        want.finish();
        assert_eq!(
            serde_json::to_string(&got).unwrap(),
            serde_json::to_string(&want).unwrap(),
            "{unit}"
        );
        assert!(got.vectors > 5000);
    }
}
