//! `Eval` derives each sum's and difference's format once and keeps it for the op's place in
//! the datapath's sequence. One `Eval` shared by every built-in config, unit and reading (the
//! shaded output and the shading normal, whose op sequences differ) must give each vector
//! exactly what a fresh `Eval` gives it.

use hwmodel::datapath::Eval;
use hwmodel::{config, units, vectors, Unit};

fn fresh_output(cfg: &hwmodel::Resolved, unit: Unit, raws: &[i128]) -> Vec<i128> {
    let mut e = Eval::new();
    e.load(raws);
    units::shade(&mut e, cfg, unit);
    e.outputs().to_vec()
}

fn fresh_normal(cfg: &hwmodel::Resolved, unit: Unit, raws: &[i128]) -> Vec<i128> {
    let mut e = Eval::new();
    e.load(raws);
    let ins = units::read_inputs(&mut e, cfg, unit);
    units::shading_normal(&mut e, cfg, unit, &ins)
        .iter()
        .map(|x| x.raw)
        .collect()
}

#[test]
fn one_eval_across_configs_units_and_readings_matches_fresh_ones() {
    let cfgs: Vec<hwmodel::Resolved> = ["minimal", "default", "texel8", "wide"]
        .into_iter()
        .map(|n| config::parse(config::built_in(n).unwrap(), n, n).unwrap())
        .collect();
    let mut streams = Vec::new();
    for cfg in &cfgs {
        for &unit in &cfg.units {
            let model = vectors::Model::new(cfg, unit);
            streams.push((cfg, unit, vectors::random_chunk(&model, 20261222, 0, 40)));
        }
    }
    let mut shared = Eval::new();
    let mut checked = 0;
    // Interleave: every vector of every stream, round-robin, on the one Eval.
    for k in 0..40 {
        for (cfg, unit, raws) in &streams {
            let raws = &raws[k];
            let normal = k % 3 == 1;
            let got: Vec<i128> = if normal {
                shared.load(raws);
                let ins = units::read_inputs(&mut shared, cfg, *unit);
                units::shading_normal(&mut shared, cfg, *unit, &ins)
                    .iter()
                    .map(|x| x.raw)
                    .collect()
            } else {
                shared.load(raws);
                units::shade(&mut shared, cfg, *unit);
                shared.outputs().to_vec()
            };
            let want = if normal {
                fresh_normal(cfg, *unit, raws)
            } else {
                fresh_output(cfg, *unit, raws)
            };
            assert_eq!(
                got,
                want,
                "{} {unit}, vector {k} ({}): inputs {raws:?}",
                cfg.name,
                if normal { "normal" } else { "output" }
            );
            checked += 1;
        }
    }
    assert!(checked >= 40 * 8, "{checked} checks");
}
