//! Per-block error bounds against f64, and unit-level properties of the model.
//!
//! Blocks whose only error is one final requantization are checked for *equality* with the
//! exactly computed value sent through the same quantizer. The normalizer, the specular
//! power and the bilinear filter are checked against bounds derived from their methods and
//! formats (not measured, and not from the model's tables; see `derived/mod.rs`):
//! exhaustively where the input space is at most 2^18, randomly elsewhere.

mod derived;

use hwmodel::blocks;
use hwmodel::config::{self, Resolved};
use hwmodel::datapath::{Eval, Quantizer};
use hwmodel::fixed::{quantize_f64, Format, Fx};
use hwmodel::units::{read_inputs, Unit};
use hwmodel::vectors::{self, Model, Stats};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

fn cfg(name: &str) -> Resolved {
    config::load(Path::new(&format!(
        "{}/../../configs/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    )))
    .unwrap_or_else(|e| panic!("{e}"))
}

fn rand_fx(rng: &mut ChaCha8Rng, f: Format) -> Fx {
    Fx::new(rng.gen_range(f.min_raw()..=f.max_raw()), f)
}

fn quantized(x: f64, q: Quantizer) -> i128 {
    quantize_f64(x, q.fmt, q.quant, q.overflow)
}

#[test]
fn interpolator_is_one_rounding_of_the_exact_sum() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for name in ["default", "minimal", "wide"] {
        let c = cfg(name);
        let (vf, wf, out) = (c.interp.vertex, c.interp.weight, c.interp.out);
        let mut d = Eval::new();
        for _ in 0..50_000 {
            let a: [[Fx; 1]; 3] = std::array::from_fn(|_| [rand_fx(&mut rng, vf)]);
            let (w1, w2) = (rand_fx(&mut rng, wf), rand_fx(&mut rng, wf));
            let got = blocks::interpolator(&mut d, &a, &w1, &w2, out)[0];
            let v = |i: usize| a[i][0].to_f64();
            let exact = v(0) + w1.to_f64() * (v(1) - v(0)) + w2.to_f64() * (v(2) - v(0));
            assert_eq!(
                got.raw,
                quantized(exact, out),
                "{name}: {a:?} {w1:?} {w2:?}"
            );
        }
    }
}

#[test]
fn dot_is_clamped_and_rounded_once() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for name in ["default", "minimal", "wide"] {
        let c = cfg(name);
        let nf = c.normalizer.out.fmt;
        let mut d = Eval::new();
        for _ in 0..50_000 {
            let a: [Fx; 3] = std::array::from_fn(|_| rand_fx(&mut rng, nf));
            let b: [Fx; 3] = std::array::from_fn(|_| rand_fx(&mut rng, nf));
            let got = blocks::dot(&mut d, &a, &b, c.dot);
            let exact: f64 = (0..3).map(|i| a[i].to_f64() * b[i].to_f64()).sum();
            let want = quantized(exact, c.dot).min(1 << c.dot.fmt.frac());
            assert_eq!(got.raw, want, "{name}: {a:?}·{b:?} = {exact}");
        }
    }
}

#[test]
fn combine_is_one_rounding() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let c = cfg("default");
    let mut d = Eval::new();
    for _ in 0..50_000 {
        let k: [[Fx; 3]; 3] =
            std::array::from_fn(|_| std::array::from_fn(|_| rand_fx(&mut rng, c.combine.coef)));
        let (df, sp) = (rand_fx(&mut rng, c.dot.fmt), rand_fx(&mut rng, c.dot.fmt));
        let got = blocks::combine(
            &mut d,
            &k[0],
            &k[1],
            Some(&k[2]),
            &df,
            Some(&sp),
            c.combine.out,
        );
        for ch in 0..3 {
            let exact = k[0][ch].to_f64()
                + k[1][ch].to_f64() * df.to_f64()
                + k[2][ch].to_f64() * sp.to_f64();
            assert_eq!(got[ch].raw, quantized(exact, c.combine.out));
        }
    }
}

#[test]
fn classic_perturb_cross_products_are_exact_before_rounding() {
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    let c = cfg("default");
    let p = c.classic.clone().unwrap();
    let mut d = Eval::new();
    for _ in 0..20_000 {
        let n: [Fx; 3] = std::array::from_fn(|_| rand_fx(&mut rng, c.interp.out.fmt));
        let zero = Fx::new(0, p.gradient_filtered.fmt);
        let one = Fx::new(1 << p.gradient_filtered.fmt.frac(), p.gradient_filtered.fmt);
        let pv: [Fx; 3] = std::array::from_fn(|_| {
            let f = p.tangent.fmt;
            Fx::new(rng.gen_range(f.min_raw() / 16..=f.max_raw() / 16), f)
        });
        let pu = [Fx::new(0, p.tangent.fmt); 3];
        // Fu = 1, Fv = 0 isolates N + N × Pv.
        let got = blocks::classic_perturb(&mut d, &n, &pu, &pv, &one, &zero, &p);
        let (nv, vv): (Vec<f64>, Vec<f64>) = (
            n.iter().map(|x| x.to_f64()).collect(),
            pv.iter().map(|x| x.to_f64()).collect(),
        );
        for i in 0..3 {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            let cross = quantize_f64(
                nv[j] * vv[k] - nv[k] * vv[j],
                p.cross.fmt,
                p.cross.quant,
                p.cross.overflow,
            );
            let want = quantized(nv[i] + p.cross.fmt.to_f64(cross), p.perturbed);
            assert_eq!(got[i].raw, want);
        }
    }
}

/// The normalizer's output on `v` and its error per component against v/|v| (clamped to
/// the output range), in output LSBs.
fn normalizer_error(c: &Resolved, v: &[Fx; 3]) -> ([Fx; 3], [f64; 3]) {
    let mut d = Eval::new();
    let got = blocks::normalizer(&mut d, v, &c.normalizer);
    let x: Vec<f64> = v.iter().map(|c| c.to_f64()).collect();
    let len = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
    let out = c.normalizer.out.fmt;
    let err = std::array::from_fn(|i| {
        let want = if len == 0.0 { 0.0 } else { x[i] / len };
        let want = want.clamp(out.min_value(), out.max_value());
        (got[i].to_f64() - want).abs() / out.lsb()
    });
    (got, err)
}

fn check_normalizer(c: &Resolved, v: [Fx; 3], bound_lsb: f64, worst: &mut f64) {
    let (got, err) = normalizer_error(c, &v);
    let zero = v.iter().all(|x| x.raw == 0);
    for i in 0..3 {
        *worst = worst.max(err[i]);
        assert!(
            err[i] <= bound_lsb,
            "normalizer({v:?}) component {i}: {:?}, {:.3} LSB > bound {bound_lsb:.3}",
            got[i],
            err[i]
        );
        if zero {
            assert_eq!(got[i].raw, 0, "a zero vector normalizes to zero");
        }
    }
}

/// Every input vector of a config whose three components fit in 18 bits together.
fn every_vector(c: &Resolved) -> Vec<[Fx; 3]> {
    let f = c.interp.out.fmt;
    assert!(3 * f.width() <= 18, "exhaustive only for small inputs");
    let codes = f.min_raw()..=f.max_raw();
    let mut v = Vec::new();
    for a in codes.clone() {
        for b in codes.clone() {
            for z in codes.clone() {
                v.push([Fx::new(a, f), Fx::new(b, f), Fx::new(z, f)]);
            }
        }
    }
    v
}

/// The normalizer's per-component bound in output LSBs, derived from its method, LUT size
/// and formats alone (`derived::normalizer_bound`), never from the table it uses: a wrong
/// table entry cannot raise its own bound.
fn normalizer_bound_lsb(c: &Resolved) -> f64 {
    derived::normalizer_bound(&c.normalizer) / c.normalizer.out.fmt.lsb()
}

#[test]
fn normalizer_exhaustive_on_minimal() {
    let c = cfg("minimal");
    let bound = normalizer_bound_lsb(&c);
    let mut worst = 0.0;
    for v in every_vector(&c) {
        check_normalizer(&c, v, bound, &mut worst);
    }
    eprintln!("minimal normalizer: worst {worst:.3} LSB, derived bound {bound:.3} LSB");
}

/// The bound is independent of the table, so a corrupted table fails it: on minimal (no
/// Newton step, so a seed error reaches the output undamped) every seed entry moved by 4
/// LSB, either way, breaks the derived bound on some input. (One LSB stays within it; the
/// entries themselves are checked against f64 one by one in `methods_vs_reference.rs`.)
#[test]
fn normalizer_bound_rejects_a_corrupted_seed_table() {
    let c = cfg("minimal");
    assert_eq!(c.normalizer.newton_steps, 0);
    let bound = normalizer_bound_lsb(&c);
    let vectors = every_vector(&c);
    let n = 1usize << c.normalizer.lut_bits;
    for a in n / 4..n {
        for delta in [4i128, -4] {
            let mut bad = c.clone();
            let mut table = (*bad.normalizer.table).clone();
            table.values[a] += delta;
            bad.normalizer.table = std::sync::Arc::new(table);
            let worst = vectors
                .iter()
                .flat_map(|v| normalizer_error(&bad, v).1)
                .fold(0.0, f64::max);
            assert!(
                worst > bound,
                "seed entry {a} moved by {delta}: worst {worst:.3} LSB within bound {bound:.3}"
            );
        }
    }
}

#[test]
fn normalizer_random_on_default_wide_and_linear() {
    let text = std::fs::read_to_string(format!(
        "{}/../../configs/default.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let text = text
        .replace(
            "method = \"newton\"              # newton | linear",
            "method = \"linear\"",
        )
        .replace("newton_steps = 1", "interp_bits = 8")
        .replace("lut_bits = 7", "lut_bits = 6");
    let linear = config::parse(&text, "linear", "linear").expect("linear variant parses");
    assert!(linear.normalizer.slope.is_some());
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for c in [cfg("default"), cfg("wide"), linear] {
        let f = c.interp.out.fmt;
        let bound = normalizer_bound_lsb(&c);
        let mut worst = 0.0;
        for i in 0..200_000 {
            // Mix full-range vectors with short ones, which exercise the range reduction.
            let shift = if i % 2 == 0 {
                0
            } else {
                rng.gen_range(0..f.width() - 1)
            };
            let v = std::array::from_fn(|_| {
                let r = rand_fx(&mut rng, f);
                Fx::new(r.raw >> shift, f)
            });
            check_normalizer(&c, v, bound, &mut worst);
        }
        eprintln!(
            "{} normalizer: worst {worst:.3} LSB, derived bound {bound:.3} LSB",
            c.name
        );
    }
}

#[test]
fn specular_squaring_error_grows_as_derived() {
    // The configs whose specular power is repeated squaring.
    for name in ["texel8", "minimal"] {
        let c = cfg(name);
        let sp = c.specular.clone().unwrap();
        let f = c.dot.fmt;
        let k_max = sp.max_exponent.trailing_zeros();
        let mut d = Eval::new();
        for raw in 0..=(1i128 << f.frac()) {
            let x = Fx::new(raw, f);
            for k in 0..=k_max + 1 {
                let kin = Fx::new(k.min((1 << sp.exponent.width()) - 1) as i128, sp.exponent);
                let got = blocks::specular_power(&mut d, &x, &kin, &sp);
                let j = (kin.raw as u32).min(k_max);
                let want = x.to_f64().powf((j as f64).exp2());
                // Each squaring adds 1/2 LSB and at most doubles the error before it.
                let bound = ((1u64 << j) - 1) as f64 * 0.5 + 1e-9;
                let err = (got.to_f64() - want).abs() / f.lsb();
                assert!(
                    err <= bound,
                    "{name}: {}^(2^{j}) = {} vs {want}: {err} LSB > {bound}",
                    x.to_f64(),
                    got.to_f64()
                );
            }
        }
    }
}

#[test]
fn specular_logexp_error_within_derived_bound() {
    let c = cfg("wide");
    let sp = c.specular.clone().unwrap();
    let f = c.dot.fmt;
    let lsb_log = sp.log.fmt.lsb();
    let h = (-(sp.lut_bits as f64)).exp2();
    let dtrunc = (-((sp.lut_bits + sp.interp_bits) as f64)).exp2();
    // log2(1+f): chord sag h²/(8 ln 2), truncation of d, table and product roundings.
    let dlog =
        h * h / (8.0 * std::f64::consts::LN_2) + dtrunc / std::f64::consts::LN_2 + 3.0 * lsb_log;
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut d = Eval::new();
    for _ in 0..200_000 {
        let x = Fx::new(rng.gen_range(0..=(1i128 << f.frac())), f);
        let n = rng.gen_range(0..=sp.max_exponent) as i128;
        let got = blocks::specular_power(&mut d, &x, &Fx::new(n, sp.exponent), &sp);
        let want = x.to_f64().powf(n as f64);
        let dt = n as f64 * dlog + lsb_log;
        // exp2: sag, truncation and roundings in the dot format.
        let bound = want * std::f64::consts::LN_2 * dt * 1.01 + 3.0 * f.lsb() + h * h * want / 8.0;
        let err = (got.to_f64() - want).abs();
        assert!(
            err <= bound,
            "{}^{n} = {} vs {want}: error {err:e} > {bound:e}",
            x.to_f64(),
            got.to_f64()
        );
    }
}

#[test]
fn bilinear_filter_within_two_roundings() {
    let c = cfg("default");
    let t = &c.texture;
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let mut d = Eval::new();
    let stage_lsb = t.filtered.fmt.lsb();
    // Two requantizations to the stage format (the rows, then the column) pass through a
    // convex blend no larger, and the output keeps the stage's format: 2 r(stage), 1 LSB
    // for a rounding mode (derived::filter_bound).
    let bound = derived::filter_bound(config::Filter::Bilinear, t.texel, t.filtered, t.filtered)
        / stage_lsb;
    let mut worst: f64 = 0.0;
    for _ in 0..50_000 {
        let lv = blocks::Level {
            texels: (0..4).map(|_| [rand_fx(&mut rng, t.texel)]).collect(),
            fu: Some(rand_fx(&mut rng, t.blend)),
            fv: Some(rand_fx(&mut rng, t.blend)),
        };
        let fetch = blocks::Fetch {
            levels: vec![lv.clone()],
            lod: None,
        };
        let got = blocks::texture_filter(
            &mut d,
            &fetch,
            config::Filter::Bilinear,
            t.filtered,
            t.filtered,
        )[0];
        let v = |i: usize| lv.texels[i][0].to_f64();
        let (fu, fv) = (lv.fu.unwrap().to_f64(), lv.fv.unwrap().to_f64());
        let lerp = |a: f64, b: f64, f: f64| a + f * (b - a);
        let want = lerp(lerp(v(0), v(1), fu), lerp(v(2), v(3), fu), fv);
        let err = (got.to_f64() - want).abs() / stage_lsb;
        worst = worst.max(err);
        assert!(
            err <= bound + 1e-9,
            "bilinear error {err} LSB > derived {bound}"
        );
    }
    eprintln!("default bilinear: worst {worst:.3} LSB, derived bound {bound:.3} LSB");
}

/// Collects the port index of every input.
struct Indexer(usize);
impl hwmodel::datapath::InputSource for Indexer {
    type Sig = usize;
    fn input(&mut self, _n: std::fmt::Arguments, _f: Format) -> usize {
        self.0 += 1;
        self.0 - 1
    }
}

#[test]
fn port_order_is_defined_once() {
    for name in ["default", "minimal", "wide"] {
        let c = cfg(name);
        for unit in c.units.clone() {
            let idx = read_inputs(&mut Indexer(0), &c, unit);
            let mut seen = Vec::new();
            idx.each(|i| seen.push(*i));
            assert_eq!(
                seen,
                (0..seen.len()).collect::<Vec<_>>(),
                "{name} {unit}: each() order differs"
            );
            assert_eq!(seen.len(), hwmodel::units::Ports::of(&c, unit).inputs.len());
        }
    }
}

#[test]
fn proposed_without_bump_is_phong_bit_for_bit() {
    for name in ["default", "minimal", "wide"] {
        let c = cfg(name);
        let mut phong = Model::new(&c, Unit::Phong);
        let mut prop = Model::new(&c, Unit::Proposed);
        let names: Vec<&str> = prop.ports.inputs.iter().map(|(n, _)| n.as_str()).collect();
        let bump = names.iter().position(|n| *n == "bump").unwrap();
        let map: Vec<usize> = phong
            .ports
            .inputs
            .iter()
            .map(|(n, _)| names.iter().position(|m| m == n).unwrap())
            .collect();
        for chunk in 0..5 {
            for mut v in vectors::random_chunk(&prop, 3, chunk, vectors::CHUNK) {
                v[bump] = 0;
                let pv: Vec<i128> = map.iter().map(|&i| v[i]).collect();
                assert_eq!(prop.eval(&v), phong.eval(&pv), "{name}: {v:?}");
            }
        }
    }
}

fn unit_stats(c: &Resolved, unit: Unit, count: usize) -> (Stats, Stats) {
    let mut m = Model::new(c, unit);
    let mut ext = Stats::default();
    for e in vectors::extremes(&m) {
        let (g, w) = vectors::evaluate(&mut m, &e.raws);
        ext.add(&g, &w);
    }
    let mut st = Stats::default();
    for chunk in 0..count.div_ceil(vectors::CHUNK) {
        for v in vectors::random_chunk(&m, 1, chunk as u64, vectors::CHUNK) {
            let (g, w) = vectors::evaluate(&mut m, &v);
            st.add(&g, &w);
        }
    }
    st.finish();
    ext.finish();
    (st, ext)
}

/// Regression bounds on the shipped configs' accuracy over 40,960 random vectors and the
/// extremes (measured: default at most 2 LSB, 97.4 % exact (classic); texel8 at most 4
/// LSB, 97 %; wide at most 3 LSB; minimal at most 9 LSB). A change that loses accuracy
/// fails here.
#[test]
fn shipped_configs_meet_their_accuracy() {
    for (name, max_lsb, min_exact) in [
        ("default", 3, 96.5),
        ("texel8", 4, 95.0),
        ("wide", 4, 90.0),
        ("minimal", 12, 50.0),
    ] {
        let c = cfg(name);
        for unit in Unit::ALL {
            let (st, ext) = unit_stats(&c, unit, 40_000);
            eprintln!(
                "{name} {unit}: max {} LSB, {:.2}% exact; extremes max {}",
                st.max_err_lsb, st.exact_pct, ext.max_err_lsb
            );
            assert!(
                st.max_err_lsb <= max_lsb,
                "{name} {unit}: max error {} > {max_lsb} LSB",
                st.max_err_lsb
            );
            assert!(
                st.exact_pct >= min_exact,
                "{name} {unit}: {:.2}% exact < {min_exact}%",
                st.exact_pct
            );
            assert!(
                ext.max_err_lsb <= max_lsb.max(3),
                "{name} {unit}: an extreme errs by {} LSB",
                ext.max_err_lsb
            );
        }
    }
}

fn vectors_manifest() -> &'static str {
    hwmodel::outfile::MANIFEST
}

#[test]
fn vector_files_are_deterministic_across_thread_counts() {
    let c = cfg("default");
    let dirs: Vec<tempfile::TempDir> = (0..2).map(|_| tempfile::tempdir().unwrap()).collect();
    for (threads, dir) in [1, 2].iter().zip(&dirs) {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(*threads)
            .build()
            .unwrap();
        pool.install(|| {
            vectors::write_set(&c, Unit::Proposed, 20_000, 5, dir.path(), &|_| {}).unwrap()
        });
    }
    for f in ["inputs.hex", "expected.hex", "layout.json", "summary.json"] {
        let a = std::fs::read(dirs[0].path().join(f)).unwrap();
        let b = std::fs::read(dirs[1].path().join(f)).unwrap();
        assert!(a == b, "{f} differs between 1 and 2 threads");
    }
    // No temporary files are left behind; the manifest lists the four files.
    let names: Vec<String> = std::fs::read_dir(dirs[0].path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != vectors_manifest() && n != hwmodel::outfile::MANIFEST_LOCK_FILE)
        .collect();
    assert_eq!(names.len(), 4, "{names:?}");
}

#[test]
fn hex_lines_round_trip() {
    let c = cfg("default");
    let m = Model::new(&c, Unit::Classic);
    let fmts: Vec<Format> = m.ports.inputs.iter().map(|(_, f)| *f).collect();
    let widths: Vec<u32> = fmts.iter().map(|f| f.width()).collect();
    for e in vectors::extremes(&m)
        .iter()
        .map(|e| e.raws.clone())
        .chain(vectors::random_chunk(&m, 9, 0, 500))
    {
        let mut s = String::new();
        vectors::pack_hex(
            e.iter().copied().zip(widths.iter().copied()),
            m.ports.input_bits(),
            &mut s,
        );
        assert_eq!(vectors::unpack_hex(&s, &fmts).unwrap(), e);
    }
}
