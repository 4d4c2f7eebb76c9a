//! The IR interpreter (rtlgen's reading of the traced netlist) against the model (hwmodel's
//! Eval) on 100 seeded random configs, every unit, random vectors and the extremes.

use hwmodel::random_config::random_valid;
use hwmodel::vectors::{self, Model};
use rand::SeedableRng;
use rtlgen::interp::Interpreter;
use rtlgen::ir::Netlist;

#[test]
fn interpreter_matches_model_on_random_configs() {
    let seed = 77;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut checked = 0;
    for k in 0..100 {
        let (text, cfg) = random_valid(&mut rng, &format!("r{k}"));
        for &unit in &cfg.units {
            let mut m = Model::new(&cfg, unit);
            let net = Netlist::build(&cfg, unit).unwrap();
            let mut interp = Interpreter::new(&net);
            let mut vs: Vec<Vec<i128>> =
                vectors::extremes(&m).into_iter().map(|e| e.raws).collect();
            vs.extend(vectors::random_chunk(&m, seed, k, 512));
            for (v, got) in vs.iter().zip(interp.eval(&vs)) {
                assert_eq!(
                    m.eval(v).to_vec(),
                    got,
                    "config {k} (seed {seed}), {unit}, vector {v:?}\n{text}"
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 50_000, "{checked}");
}
