use hwmodel::vectors::*;
use hwmodel::*;
fn main() {
    for c in std::env::args().skip(1).collect::<Vec<_>>() {
        let c = c.as_str();
        let cfg =
            config::load(std::path::Path::new(&c.to_string())).unwrap_or_else(|e| panic!("{e}"));
        for unit in cfg.units.clone() {
            let mut m = Model::new(&cfg, unit);
            let mut st = Stats::default();
            let t = std::time::Instant::now();
            let n = 20000;
            for ch in 0..(n / CHUNK as u64) {
                for v in random_chunk(&m, 1, ch, CHUNK) {
                    let (g, w) = evaluate(&mut m, &v);
                    st.add(&g, &w);
                }
            }
            st.finish();
            let ex = extremes(&m);
            let mut exmax = 0;
            for e in &ex {
                let (g, w) = evaluate(&mut m, &e.raws);
                exmax = exmax.max((0..3).map(|c| (g[c] - w[c]).abs()).max().unwrap());
            }
            println!("{c} {unit}: ins={} bits={} max={} mean={:.3} exact={:.1}% extremes={} exmax={} {:?}/vec", m.ports.inputs.len(), m.ports.input_bits(), st.max_err_lsb, st.channels[0].mean_err_lsb, st.exact_pct, ex.len(), exmax, t.elapsed()/ (n as u32));
        }
    }
}
