//! `Eval` derives each sum's and difference's format once and keeps it for the op's place in
//! the datapath's sequence. One `Eval` shared by every built-in config, unit and reading (the
//! shaded output and the shading normal, whose op sequences differ) must give each vector
//! exactly what a fresh `Eval` gives it.

use hwmodel::datapath::Eval;
use hwmodel::{config, units, vectors, Unit};

/// The shaded output codes of `raws`, read on `e`.
fn output(e: &mut Eval, cfg: &hwmodel::Resolved, unit: Unit, raws: &[i128]) -> Vec<i128> {
    e.load(raws);
    units::shade(e, cfg, unit);
    e.outputs().to_vec()
}

/// The shading normal's codes of `raws`, read on `e` (another op sequence than `output`).
fn normal(e: &mut Eval, cfg: &hwmodel::Resolved, unit: Unit, raws: &[i128]) -> Vec<i128> {
    e.load(raws);
    let ins = units::read_inputs(e, cfg, unit);
    units::shading_normal(e, cfg, unit, &ins)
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
            let of_normal = k % 3 == 1;
            let read = if of_normal { normal } else { output };
            let got = read(&mut shared, cfg, *unit, raws);
            let want = read(&mut Eval::new(), cfg, *unit, raws);
            assert_eq!(
                got,
                want,
                "{} {unit}, vector {k} ({}): inputs {raws:?}",
                cfg.name,
                if of_normal { "normal" } else { "output" }
            );
            checked += 1;
        }
    }
    assert!(checked >= 40 * 8, "{checked} checks");
}
