//! Every method of every block against f64 mathematics, at a small and at a large width,
//! with bounds derived from the formats (`derived/mod.rs`), and the tables themselves
//! against f64, entry by entry.
//!
//! The model, the RTL and the compiled reading are three readings of one datapath and share
//! its tables, so their agreement proves the emission but not the method. These tests
//! are the method's oracle: no expected value and no bound is read from the model's
//! tables or computed by the model's code.
//!
//! * tables: every rsqrt seed, rsqrt / log2 / exp2 piecewise-linear entry against the
//!   function it samples (within one rounding), for a grid of sizes, formats and
//!   rounding modes, and the tables of every config below;
//! * blocks: the normalizer (Newton with 0, 1 and 2 steps, linear), the texture filter
//!   (nearest, bilinear, trilinear), the specular power (squaring, log/exp) and Blinn's
//!   perturbation (random Fu, Fv, Pu, Pv against eq. 4);
//! * units: phong and proposed under eight method configs against `reference::shade`,
//!   with a per-vector bound on the shading normal and on the output codes propagated
//!   from the block bounds;
//! * vector files: the `inputs.hex` / `expected.hex` / `layout.json` the simulators read,
//!   decoded here by port name (not through the model's `read_inputs`) and held to the
//!   same bounds, with a swapped port pair shown to break them;
//! * the classic unit on the shipped configs, with its vector before the normalizer
//!   bounded from its formats through eq. 4 (`classic_before_normalizer`).

#[path = "../derived/mod.rs"]
mod derived;
mod units;

use derived::{
    blend, direction_bound, filter_bound, normalizer_bound, r, rsqrt_rel_bound, specular_bound,
};
use glam::DVec3;
use hwmodel::blocks::{self, Fetch, Level};
use hwmodel::config::{self, Filter, Resolved, SpecularMethod};
use hwmodel::datapath::{Eval, Quantizer, Table};
use hwmodel::fixed::{Format, Fx, Overflow, Quant};
use hwmodel::reference::{self, RealSource};
use hwmodel::tables;
use hwmodel::units::{read_inputs, FragmentInputs, Tri, Unit};
use hwmodel::vectors::{self, Model};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::LN_2;

// ---------------------------------------------------------------------------------------
// Configs: one method per block, at two widths.

#[derive(Debug, Clone, Copy)]
enum Norm {
    /// lut_bits, newton_steps
    Newton(u32, u32),
    /// lut_bits, interp_bits
    Linear(u32, u32),
}

#[derive(Debug, Clone, Copy)]
enum Spec {
    Squaring(u32),
    /// max_exponent, lut_bits, interp_bits
    Logexp(u32, u32, u32),
}

/// The formats of a width class, as (width, frac).
struct Widths {
    name: &'static str,
    quant: &'static str,
    weight_bits: u32,
    vertex: (u32, u32),
    out: (u32, u32),
    texel: (u32, u32),
    blend_bits: u32,
    filtered: (u32, u32),
    rsqrt: (u32, u32),
    norm_out: (u32, u32),
    dot: (u32, u32),
    log: (u32, u32),
    coef: (u32, u32),
    out_bits: u32,
}

/// 4-bit colour, 5-bit texels, 6-bit vectors.
const SMALL: Widths = Widths {
    name: "small",
    quant: "RND",
    weight_bits: 5,
    vertex: (6, 4),
    out: (6, 4),
    texel: (5, 4),
    blend_bits: 3,
    filtered: (6, 4),
    rsqrt: (8, 6),
    norm_out: (6, 4),
    dot: (6, 5),
    log: (12, 6),
    coef: (5, 4),
    out_bits: 4,
};

/// 12-bit colour, 16-bit texels, 20-bit vectors.
const LARGE: Widths = Widths {
    name: "large",
    quant: "RND_CONV",
    weight_bits: 20,
    vertex: (20, 18),
    out: (20, 18),
    texel: (16, 15),
    blend_bits: 12,
    filtered: (18, 16),
    rsqrt: (24, 22),
    norm_out: (20, 18),
    dot: (21, 20),
    log: (28, 20),
    coef: (17, 16),
    out_bits: 12,
};

/// LARGE with truncation everywhere: the bounds' 1-LSB case.
const LARGE_TRN: Widths = Widths {
    name: "large-trn",
    quant: "TRN",
    ..LARGE
};

fn fmt((w, f): (u32, u32)) -> String {
    format!("{{ width = {w}, frac = {f} }}")
}

fn config_text(w: &Widths, filter: Filter, norm: Norm, spec: Spec) -> String {
    let filter = match filter {
        Filter::Nearest => "nearest",
        Filter::Bilinear => "bilinear",
        Filter::Trilinear => "trilinear",
    };
    let norm = match norm {
        Norm::Newton(l, s) => format!("method = \"newton\"\nlut_bits = {l}\nnewton_steps = {s}"),
        Norm::Linear(l, i) => format!("method = \"linear\"\nlut_bits = {l}\ninterp_bits = {i}"),
    };
    let spec = match spec {
        Spec::Squaring(m) => format!("method = \"squaring\"\nmax_exponent = {m}"),
        Spec::Logexp(m, l, i) => format!(
            "method = \"logexp\"\nmax_exponent = {m}\nlut_bits = {l}\ninterp_bits = {i}\nlog = {}",
            fmt(w.log)
        ),
    };
    format!(
        "[defaults]\nquant = \"{}\"\noverflow = \"SAT\"\n\
         [units]\nphong = true\nproposed = true\nclassic = false\n\
         [features]\nspecular = true\nfilter = \"{filter}\"\n\
         [interpolator]\nweight_bits = {}\nvertex = {}\noutput = {}\n\
         [texture]\ntexel = {}\nblend_bits = {}\nfiltered = {}\n\
         [normalizer]\n{norm}\nrsqrt = {}\noutput = {}\n\
         [dot]\nformat = {}\n\
         [specular]\n{spec}\n\
         [combine]\ncoef = {}\noutput_bits = {}\n",
        w.quant,
        w.weight_bits,
        fmt(w.vertex),
        fmt(w.out),
        fmt(w.texel),
        w.blend_bits,
        fmt(w.filtered),
        fmt(w.rsqrt),
        fmt(w.norm_out),
        fmt(w.dot),
        fmt(w.coef),
        w.out_bits,
    )
}

/// The method matrix: every filter, normalizer and specular method appears at both widths.
fn matrix() -> Vec<(String, Resolved)> {
    use Filter::*;
    let rows: [(&Widths, Filter, Norm, Spec); 8] = [
        (&SMALL, Nearest, Norm::Newton(3, 0), Spec::Squaring(8)),
        (&SMALL, Bilinear, Norm::Newton(3, 1), Spec::Logexp(16, 3, 2)),
        (&SMALL, Trilinear, Norm::Linear(3, 2), Spec::Squaring(8)),
        (&SMALL, Bilinear, Norm::Newton(4, 2), Spec::Logexp(16, 2, 3)),
        (
            &LARGE,
            Nearest,
            Norm::Linear(7, 10),
            Spec::Logexp(256, 8, 10),
        ),
        (&LARGE, Bilinear, Norm::Newton(8, 0), Spec::Squaring(128)),
        (
            &LARGE,
            Trilinear,
            Norm::Newton(7, 1),
            Spec::Logexp(256, 8, 10),
        ),
        (
            &LARGE_TRN,
            Trilinear,
            Norm::Newton(8, 2),
            Spec::Squaring(256),
        ),
    ];
    rows.iter()
        .map(|&(w, f, n, s)| {
            let name = format!("{} {f:?} {n:?} {s:?}", w.name);
            let text = config_text(w, f, n, s);
            let c = config::parse(&text, "matrix.toml", "matrix")
                .unwrap_or_else(|e| panic!("{name}: {e}\n{text}"));
            (name, c)
        })
        .collect()
}

// ---------------------------------------------------------------------------------------
// Tables against f64 mathematics.

/// Entry `a` of a table as a real.
fn value(t: &Table, a: usize) -> f64 {
    t.fmt.to_f64(t.values[a])
}

fn rsqrt_f(m: f64) -> f64 {
    1.0 / m.sqrt()
}

/// The seed for segment a of n must be 1/sqrt of the segment's midpoint, rounded once;
/// the segments below 1/4 (reached only by a zero vector) hold 2. And the seed's relative
/// error over its segment stays below the bound derived from the segment count,
/// 1/(n+1) + r (derived/mod.rs).
fn check_rsqrt_seed(t: &Table, q: Quantizer, what: &str) {
    let n = 1usize << t.addr_bits;
    assert_eq!(t.fmt.frac(), q.fmt.frac(), "{what}: table fraction bits");
    assert_eq!(t.values.len(), n, "{what}: entries");
    let rr = r(q);
    let seg = 1.0 / (n as f64 + 1.0) + rr;
    for a in 0..n {
        let y = value(t, a);
        if a < n / 4 {
            assert_eq!(y, 2.0, "{what}: seed[{a}] below 1/4 must be 2");
            continue;
        }
        let mid = (a as f64 + 0.5) / n as f64;
        let want = rsqrt_f(mid);
        assert!(
            (y - want).abs() <= rr + 1e-15,
            "{what}: seed[{a}] = {y}, 1/sqrt({mid}) = {want}: off by more than one rounding ({rr:e})"
        );
        for m in [a as f64 / n as f64, (a + 1) as f64 / n as f64] {
            let e = (y * m.sqrt() - 1.0).abs();
            assert!(
                e <= seg,
                "{what}: seed[{a}] errs by {e:e} at m = {m}, over 1/(n+1) + r = {seg:e}"
            );
        }
    }
}

/// A piecewise-linear table `y = base[a] ± delta[a]·d`: each base within one rounding of
/// f at the segment's start, base ± delta within one rounding of f at its end (so the
/// segments join where f does), and the chord within `sag` + one rounding of f inside.
#[allow(clippy::too_many_arguments)]
fn check_pwl(
    base: &Table,
    delta: &Table,
    rising: bool,
    f: impl Fn(f64) -> f64,
    from: usize,
    sag: f64,
    rr: f64,
    what: &str,
) {
    let n = 1usize << base.addr_bits;
    assert_eq!(base.values.len(), n, "{what}: entries");
    assert_eq!(delta.values.len(), n, "{what}: entries");
    assert_eq!(base.fmt.frac(), delta.fmt.frac(), "{what}: formats");
    for a in from..n {
        let (x0, x1) = (a as f64 / n as f64, (a + 1) as f64 / n as f64);
        let b = value(base, a);
        let d = value(delta, a);
        let end = if rising { b + d } else { b - d };
        assert!(
            (b - f(x0)).abs() <= rr + 1e-15,
            "{what}: base[{a}] = {b}, f({x0}) = {}: off by more than one rounding ({rr:e})",
            f(x0)
        );
        assert!(
            (end - f(x1)).abs() <= rr + 1e-15,
            "{what}: segment {a} ends at {end}, f({x1}) = {}: off by more than one rounding ({rr:e})",
            f(x1)
        );
        for k in 0..=32 {
            let t = k as f64 / 32.0;
            let y = if rising { b + d * t } else { b - d * t };
            let e = (y - f(x0 + t * (x1 - x0))).abs();
            assert!(
                e <= sag + rr + 1e-15,
                "{what}: segment {a} at {t}: chord errs by {e:e} > sag {sag:e} + r"
            );
        }
    }
}

fn check_rsqrt_linear(base: &Table, drop: &Table, q: Quantizer, what: &str) {
    let n = 1usize << base.addr_bits;
    assert_eq!(base.fmt.frac(), q.fmt.frac(), "{what}: table fraction bits");
    for a in 0..n / 4 {
        assert_eq!(value(base, a), 2.0, "{what}: base[{a}] below 1/4 must be 2");
        assert_eq!(value(drop, a), 0.0, "{what}: drop[{a}] below 1/4 must be 0");
    }
    // f = 1/sqrt on [1/4, 1): |f''| = 3/4 m^-2.5 <= 24, chord sag h²/8·24 = 3h².
    let h = 1.0 / n as f64;
    check_pwl(base, drop, false, rsqrt_f, n / 4, 3.0 * h * h, r(q), what);
}

fn check_log2(base: &Table, rise: &Table, q: Quantizer, what: &str) {
    assert_eq!(base.fmt.frac(), q.fmt.frac(), "{what}: table fraction bits");
    // log2(1 + f): |g''| = 1/((1+f)² ln 2) <= 1/ln 2, sag h²/(8 ln 2).
    let h = (-(base.addr_bits as f64)).exp2();
    check_pwl(
        base,
        rise,
        true,
        |f| (1.0 + f).log2(),
        0,
        h * h / (8.0 * LN_2),
        r(q),
        what,
    );
}

fn check_exp2(base: &Table, drop: &Table, q: Quantizer, what: &str) {
    assert_eq!(base.fmt.frac(), q.fmt.frac(), "{what}: table fraction bits");
    // exp2(-f): |e''| = ln²2 · 2^-f <= ln²2, sag h² ln²2 / 8.
    let h = (-(base.addr_bits as f64)).exp2();
    check_pwl(
        base,
        drop,
        false,
        |f| (-f).exp2(),
        0,
        h * h * LN_2 * LN_2 / 8.0,
        r(q),
        what,
    );
}

#[test]
fn tables_match_f64_entry_by_entry() {
    let mut n = 0;
    for lut in [2u32, 3, 4, 6, 8, 10] {
        for frac in [4i32, 6, 10, 14, 22] {
            for quant in [Quant::Rnd, Quant::Trn, Quant::RndConv, Quant::TrnZero] {
                let q = Quantizer::new(
                    Format::unsigned(frac as u32 + 2, frac),
                    quant,
                    Overflow::Sat,
                );
                let what = |t: &str| format!("{t} lut {lut} frac {frac} {quant:?}");
                check_rsqrt_seed(&tables::rsqrt_seed(lut, q), q, &what("rsqrt_seed"));
                let (b, d) = tables::rsqrt_linear(lut, q);
                check_rsqrt_linear(&b, &d, q, &what("rsqrt_linear"));
                let lq = Quantizer::new(
                    Format::unsigned(frac as u32 + 6, frac),
                    quant,
                    Overflow::Sat,
                );
                let (b, d) = tables::log2_linear(lut, lq);
                check_log2(&b, &d, lq, &what("log2"));
                let dot = Format::unsigned(frac as u32 + 1, frac);
                let (b, d) = tables::exp2_linear(lut, dot, quant);
                check_exp2(
                    &b,
                    &d,
                    Quantizer::new(dot, quant, Overflow::Sat),
                    &what("exp2"),
                );
                n += 4;
            }
        }
    }
    // The tables every config below actually reads.
    for (name, c) in matrix() {
        let p = &c.normalizer;
        match &p.slope {
            None => check_rsqrt_seed(&p.table, p.rsqrt, &name),
            Some(drop) => check_rsqrt_linear(&p.table, drop, p.rsqrt, &name),
        }
        let sp = c.specular.as_ref().expect("specular enabled");
        if let (Some(lt), Some(et)) = (&sp.log_tables, &sp.exp_tables) {
            check_log2(&lt.0, &lt.1, sp.log, &name);
            check_exp2(
                &et.0,
                &et.1,
                Quantizer::new(c.dot.fmt, sp.log.quant, Overflow::Sat),
                &name,
            );
        }
        n += 2;
    }
    eprintln!("{n} tables checked entry by entry");
}

// ---------------------------------------------------------------------------------------
// Blocks.

fn rand_fx(rng: &mut ChaCha8Rng, f: Format) -> Fx {
    Fx::new(rng.gen_range(f.min_raw()..=f.max_raw()), f)
}

/// The normalizer on `v` against v/|v|: per component within `bound`; zero gives zero.
fn check_normalizer(c: &Resolved, v: [Fx; 3], bound: f64, worst: &mut f64, what: &str) {
    let mut d = Eval::new();
    let got = blocks::normalizer(&mut d, &v, &c.normalizer);
    let x = DVec3::new(v[0].to_f64(), v[1].to_f64(), v[2].to_f64());
    let len = x.length();
    for i in 0..3 {
        if len == 0.0 {
            assert_eq!(got[i].raw, 0, "{what}: a zero vector normalizes to zero");
            continue;
        }
        let err = (got[i].to_f64() - x[i] / len).abs();
        *worst = worst.max(err);
        assert!(
            err <= bound,
            "{what}: normalizer({x}) component {i} = {} vs {}: error {err:e} > derived bound {bound:e}",
            got[i].to_f64(),
            x[i] / len
        );
    }
}

#[test]
fn normalizer_methods_within_derived_bounds() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for (name, c) in matrix() {
        let f = c.interp.out.fmt;
        let bound = normalizer_bound(&c.normalizer);
        let lsb = c.normalizer.out.fmt.lsb();
        let mut worst = 0.0;
        if 3 * f.width() <= 18 {
            // Every input vector.
            for a in f.min_raw()..=f.max_raw() {
                for b in f.min_raw()..=f.max_raw() {
                    for z in f.min_raw()..=f.max_raw() {
                        let v = [Fx::new(a, f), Fx::new(b, f), Fx::new(z, f)];
                        check_normalizer(&c, v, bound, &mut worst, &name);
                    }
                }
            }
        } else {
            for i in 0..100_000 {
                // Half full-range, half short vectors, which exercise the range reduction
                // down to a few bits.
                let shift = if i % 2 == 0 {
                    0
                } else {
                    rng.gen_range(0..f.width() - 1)
                };
                let v = std::array::from_fn(|_| {
                    let x = rand_fx(&mut rng, f);
                    Fx::new(x.raw >> shift, f)
                });
                check_normalizer(&c, v, bound, &mut worst, &name);
            }
        }
        eprintln!(
            "normalizer {name}: worst {:.3} LSB, derived bound {:.3} LSB (rsqrt relative {:.2e})",
            worst / lsb,
            bound / lsb,
            rsqrt_rel_bound(&c.normalizer)
        );
    }
}

fn to_f64_fetch<const C: usize>(x: &Fetch<Fx, C>) -> Fetch<f64, C> {
    Fetch {
        levels: x
            .levels
            .iter()
            .map(|l| Level {
                texels: l.texels.iter().map(|t| t.map(|v| v.to_f64())).collect(),
                fu: l.fu.map(|v| v.to_f64()),
                fv: l.fv.map(|v| v.to_f64()),
            })
            .collect(),
        lod: x.lod.map(|v| v.to_f64()),
    }
}

#[test]
fn texture_filter_methods_within_derived_bounds() {
    let mut rng = ChaCha8Rng::seed_from_u64(22);
    for (name, c) in matrix() {
        let t = &c.texture;
        let out = c.interp.out;
        let bound = filter_bound(t.filter, t.texel, t.filtered, out);
        let (levels, corners) = match t.filter {
            Filter::Nearest => (1, 1),
            Filter::Bilinear => (1, 4),
            Filter::Trilinear => (2, 4),
        };
        let mut d = Eval::new();
        let mut worst: f64 = 0.0;
        for _ in 0..50_000 {
            let fetch: Fetch<Fx, 3> = Fetch {
                levels: (0..levels)
                    .map(|_| Level {
                        texels: (0..corners)
                            .map(|_| std::array::from_fn(|_| rand_fx(&mut rng, t.texel)))
                            .collect(),
                        fu: (corners == 4).then(|| rand_fx(&mut rng, t.blend)),
                        fv: (corners == 4).then(|| rand_fx(&mut rng, t.blend)),
                    })
                    .collect(),
                lod: (levels == 2).then(|| rand_fx(&mut rng, t.blend)),
            };
            let got = blocks::texture_filter(&mut d, &fetch, t.filter, t.filtered, out);
            let want = blend(&to_f64_fetch(&fetch), t.filter);
            for k in 0..3 {
                let e = (got[k].to_f64() - want[k]).abs();
                worst = worst.max(e);
                assert!(
                    e <= bound + 1e-15,
                    "{name}: filter component {k} = {} vs exact {}: {e:e} > derived {bound:e}",
                    got[k].to_f64(),
                    want[k]
                );
            }
        }
        eprintln!(
            "filter {name}: worst {:.3} LSB of the stage, derived bound {:.3}",
            worst / t.filtered.fmt.lsb(),
            bound / t.filtered.fmt.lsb()
        );
    }
}

#[test]
fn specular_methods_within_derived_bounds() {
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    for (name, c) in matrix() {
        let sp = c.specular.clone().expect("specular enabled");
        let f = c.dot.fmt;
        let mut d = Eval::new();
        let mut worst: f64 = 0.0;
        let exponents: Vec<i128> = match sp.method {
            SpecularMethod::Squaring => (0..=sp.max_exponent.trailing_zeros() as i128 + 1)
                .map(|k| k.min(sp.exponent.max_raw()))
                .collect(),
            SpecularMethod::Logexp => (0..=sp.max_exponent as i128).collect(),
        };
        let one = 1i128 << f.frac();
        let xs: Vec<i128> = if f.frac() <= 8 {
            (0..=one).collect()
        } else {
            (0..4096).map(|_| rng.gen_range(0..=one)).collect()
        };
        for &e in &exponents {
            for &x in &xs {
                let xv = Fx::new(x, f);
                let got = blocks::specular_power(&mut d, &xv, &Fx::new(e, sp.exponent), &sp);
                let (bound, n) = specular_bound(&sp, c.dot, e as f64, xv.to_f64());
                let want = xv.to_f64().powf(n);
                let err = (got.to_f64() - want).abs();
                worst = worst.max(err / f.lsb());
                assert!(
                    err <= bound + 1e-15,
                    "{name}: {}^{n} = {} vs {want}: {err:e} > derived {bound:e}",
                    xv.to_f64(),
                    got.to_f64()
                );
            }
        }
        eprintln!("specular {name}: worst {worst:.2} LSB of the dot format");
    }
}

/// Blinn's perturbation with random Fu, Fv, Pu and Pv (each component's magnitude
/// log-uniform over its format, random signs) against the f64 eq. 4,
/// N + Fu (N × Pv) + Fv (Pu × N). Derivation: each cross product is exact before its
/// requantization (r(cross) per component); the scale-and-add is exact before one
/// requantization, so |got - eq4| <= (|Fu| + |Fv|) r(cross) + r(perturbed), while every
/// exact intermediate stays in its format. Where eq. 4 leaves the `perturbed` format the
/// result must saturate to the end of the range on eq. 4's side.
#[test]
fn classic_perturbation_matches_eq4() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs");
    let mut rng = ChaCha8Rng::seed_from_u64(24);
    for name in ["minimal", "default", "wide"] {
        let c = config::load(std::path::Path::new(&format!("{root}/{name}.toml")))
            .unwrap_or_else(|e| panic!("{e}"));
        let p = c.classic.clone().expect("classic enabled");
        let nf = c.interp.out.fmt;
        let (tf, gf) = (p.tangent.fmt, p.gradient_filtered.fmt);
        let draw = |rng: &mut ChaCha8Rng, f: Format| -> Fx {
            // Magnitude 2^U(-frac, int_bits - 1), so small and large values are as common.
            let e = rng.gen_range(-(f.frac() as f64)..(f.int_bits() as f64 - 1.0));
            let x = e.exp2() * if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
            let raw = (x / f.lsb()).round() as i128;
            Fx::new(raw.clamp(f.min_raw(), f.max_raw()), f)
        };
        let cross = |a: [f64; 3], b: [f64; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        let inside = |x: f64, f: Format| x >= f.min_value() && x <= f.max_value();
        let mut d = Eval::new();
        let (mut checked, mut saturated, mut worst) = (0, 0, 0.0f64);
        let bound_of = |fu: f64, fv: f64| (fu.abs() + fv.abs()) * r(p.cross) + r(p.perturbed);
        while checked < 20_000 || saturated < 500 {
            let n: [Fx; 3] = std::array::from_fn(|_| draw(&mut rng, nf));
            let pu: [Fx; 3] = std::array::from_fn(|_| draw(&mut rng, tf));
            let pv: [Fx; 3] = std::array::from_fn(|_| draw(&mut rng, tf));
            let (fu, fv) = (draw(&mut rng, gf), draw(&mut rng, gf));
            let (nv, uv, vv) = (n.map(Fx::to_f64), pu.map(Fx::to_f64), pv.map(Fx::to_f64));
            let (n_pv, pu_n) = (cross(nv, vv), cross(uv, nv));
            if !n_pv.iter().chain(&pu_n).all(|&x| inside(x, p.cross.fmt)) {
                continue;
            }
            let (a, b) = (fu.to_f64(), fv.to_f64());
            let eq4: [f64; 3] = std::array::from_fn(|i| nv[i] + a * n_pv[i] + b * pu_n[i]);
            let got = blocks::classic_perturb(&mut d, &n, &pu, &pv, &fu, &fv, &p);
            let bound = bound_of(a, b);
            let pf = p.perturbed.fmt;
            if eq4.iter().all(|&x| inside(x, pf)) {
                for i in 0..3 {
                    let e = (got[i].to_f64() - eq4[i]).abs();
                    worst = worst.max(e / pf.lsb());
                    assert!(
                        e <= bound,
                        "{name}: N {nv:?} Pu {uv:?} Pv {vv:?} Fu {a} Fv {b}: component {i} = {} vs eq. 4 {}: {e:e} > derived {bound:e}",
                        got[i].to_f64(),
                        eq4[i]
                    );
                }
                checked += 1;
            } else {
                for i in 0..3 {
                    // Beyond the range by more than the bound: saturated on eq. 4's side.
                    if eq4[i] > pf.max_value() + bound {
                        assert_eq!(got[i].raw, pf.max_raw(), "{name}: {eq4:?} saturates");
                    } else if eq4[i] < pf.min_value() - bound {
                        assert_eq!(got[i].raw, pf.min_raw(), "{name}: {eq4:?} saturates");
                    }
                }
                saturated += 1;
            }
        }
        eprintln!(
            "classic perturbation {name}: {checked} in range (worst {worst:.3} LSB), {saturated} saturated"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Units.
