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

mod derived;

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

fn interp(t: &Tri<f64>, w1: f64, w2: f64) -> DVec3 {
    let v = |i: usize| DVec3::from_array(t[i]);
    v(0) + w1 * (v(1) - v(0)) + w2 * (v(2) - v(0))
}

fn in_range(v: DVec3, f: Format) -> bool {
    v.to_array()
        .iter()
        .all(|&x| x >= f.min_value() && x <= f.max_value())
}

/// The bound on one normalized direction: the vector before the normalizer is within
/// `e_in` per component of the exact `v`, so |n - v/|v|| <= normalizer bound +
/// 2 sqrt(3) e_in / |v| per component (derived/mod.rs); the 2-norm is sqrt(3) times it.
fn direction(c: &Resolved, v: DVec3, e_in: f64) -> f64 {
    normalizer_bound(&c.normalizer) + direction_bound(3f64.sqrt() * e_in, v.length())
}

/// A unit against `reference::shade` on the same input codes: the shading normal per
/// component, and each output code, within a per-vector bound propagated from the block
/// bounds. Returns (vectors checked, worst normal error in normalizer LSBs, worst code
/// error). Vectors whose exact interpolation leaves the interpolator's output format (the
/// extremes' weights sum past 1) saturate by design and are skipped.
fn check_unit(c: &Resolved, unit: Unit, raws: &[i128], model: &mut Model) -> Option<(f64, i128)> {
    let ins = read_inputs(&mut RealSource::new(raws), c, unit);
    let b = unit_bound(c, unit, &ins)?;
    let got_n = DVec3::from(model.eval_normal(raws));
    let nlsb = c.normalizer.out.fmt.lsb();
    let mut worst_n: f64 = 0.0;
    for k in 0..3 {
        let e = (got_n[k] - b.want.normal[k]).abs();
        worst_n = worst_n.max(e / nlsb);
        assert!(
            e <= b.normal + 1e-15,
            "{} {unit}: shading normal component {k} {} vs reference {}: {e:e} > derived {:e}\n{raws:?}",
            c.name,
            got_n[k],
            b.want.normal[k],
            b.normal
        );
    }
    let got = model.eval(raws);
    let worst_c = check_codes(c, unit, &b, got, &format!("{raws:?}"));
    Some((worst_n, worst_c))
}

/// What the reference says of one fragment, and how far a bit-true unit may stray.
struct UnitBound {
    want: reference::Shaded,
    /// Per component of the shading normal.
    normal: f64,
    /// Per output channel, in output LSBs.
    codes: [i128; 3],
}

/// Each output code of `got` within its derived bound of the reference's code; the worst
/// error in LSBs.
fn check_codes(c: &Resolved, unit: Unit, b: &UnitBound, got: [i128; 3], what: &str) -> i128 {
    let want_codes = reference::output_codes(c, &b.want);
    let mut worst_c = 0;
    for k in 0..3 {
        let e = (got[k] - want_codes[k]).abs();
        worst_c = worst_c.max(e);
        assert!(
            e <= b.codes[k],
            "{} {unit}: channel {k} code {} vs reference {}: {e} > derived {} LSB\n{what}",
            c.name,
            got[k],
            want_codes[k],
            b.codes[k]
        );
    }
    worst_c
}

/// The classic unit's vector before its normalizer: eq. 4, v = N + Fu (N x Pv) +
/// Fv (Pu x N), on the exact interpolated N, Pu, Pv and the exact blend of the gradient
/// texels, and the per-component bound of the unit's v against it. N, Pu and Pv are each
/// within one rounding of their interpolator's format (e_n, e_t), Fu and Fv within the
/// filter bound (e_g). A cross product's component a_j b_k - a_k b_j is then within
/// e_a (|b_j| + |b_k|) + e_b (|a_j| + |a_k|) + 2 e_a e_b, plus its rounding into `cross`
/// (E_c in all); a product F c within e_g (|c| + E_c) + |F| E_c; the products and N are
/// summed exactly and rounded once into `perturbed`. None when an exact intermediate
/// comes within its bound of its format's end, where saturation is by design.
fn classic_before_normalizer(c: &Resolved, ins: &FragmentInputs<f64>) -> Option<(DVec3, f64)> {
    let p = c.classic.as_ref().expect("classic");
    let (w1, w2) = (ins.w1, ins.w2);
    let n = interp(&ins.n, w1, w2);
    let pu = interp(ins.pu.as_ref().expect("pu"), w1, w2);
    let pv = interp(ins.pv.as_ref().expect("pv"), w1, w2);
    let [fu, fv] = blend(ins.gradient.as_ref().expect("gradient"), c.texture.filter);
    let (e_n, e_t) = (r(c.interp.out), r(p.tangent));
    let gf = p.gradient_filtered;
    let e_g = filter_bound(c.texture.filter, p.gradient, gf, gf);
    let inside = |x: f64, f: Format, m: f64| x - m >= f.min_value() && x + m <= f.max_value();
    let all_inside = |v: DVec3, f: Format, m: DVec3| (0..3).all(|i| inside(v[i], f, m[i]));
    let (nf, tf) = (c.interp.out.fmt, p.tangent.fmt);
    if !all_inside(n, nf, DVec3::splat(e_n))
        || !all_inside(pu, tf, DVec3::splat(e_t))
        || !all_inside(pv, tf, DVec3::splat(e_t))
        || !inside(fu, gf.fmt, e_g)
        || !inside(fv, gf.fmt, e_g)
    {
        return None;
    }
    let cross_err = |a: DVec3, ea: f64, b: DVec3, eb: f64| {
        DVec3::from_array(std::array::from_fn(|i| {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            ea * (b[j].abs() + b[k].abs())
                + eb * (a[j].abs() + a[k].abs())
                + 2.0 * ea * eb
                + r(p.cross)
        }))
    };
    let (c1, c2) = (n.cross(pv), pu.cross(n));
    let (e1, e2) = (cross_err(n, e_n, pv, e_t), cross_err(pu, e_t, n, e_n));
    if !all_inside(c1, p.cross.fmt, e1) || !all_inside(c2, p.cross.fmt, e2) {
        return None;
    }
    let v = n + fu * c1 + fv * c2;
    let e = (0..3)
        .map(|i| {
            e_n + e_g * (c1[i].abs() + e1[i])
                + fu.abs() * e1[i]
                + e_g * (c2[i].abs() + e2[i])
                + fv.abs() * e2[i]
                + r(p.perturbed)
        })
        .fold(0.0, f64::max);
    all_inside(v, p.perturbed.fmt, DVec3::splat(e)).then_some((v, e))
}

/// The reference's shading of `ins` and the bounds propagated from the block bounds, or
/// None when the exact interpolation leaves the interpolator's output format.
fn unit_bound(c: &Resolved, unit: Unit, ins: &FragmentInputs<f64>) -> Option<UnitBound> {
    let (w1, w2) = (ins.w1, ins.w2);
    let ip = c.interp.out;
    let bump = unit == Unit::Proposed && ins.bump == Some(1.0);
    let (v, e_v, v_fmt) = if bump {
        let f = ins.normal_map.as_ref().expect("proposed fetch");
        let t = &c.texture;
        (
            DVec3::from_array(blend(f, t.filter)),
            filter_bound(t.filter, t.texel, t.filtered, ip),
            ip.fmt,
        )
    } else if unit == Unit::Classic {
        let (v, e) = classic_before_normalizer(c, ins)?;
        (v, e, c.classic.as_ref().expect("classic").perturbed.fmt)
    } else {
        (interp(&ins.n, w1, w2), r(ip), ip.fmt)
    };
    let l = interp(&ins.l, w1, w2);
    let h = ins.h.as_ref().map(|h| interp(h, w1, w2));
    if !in_range(v, v_fmt) || !in_range(l, ip.fmt) || !h.is_none_or(|h| in_range(h, ip.fmt)) {
        return None;
    }
    let want = reference::shade_inputs(c, unit, ins);
    let s3 = 3f64.sqrt();
    // A zero N or texel stays exactly zero through phong's and proposed's datapath; the
    // classic unit's v is a sum of rounded products, so it has no such case.
    let en = if v.length() > 0.0 || unit == Unit::Classic {
        direction(c, v, e_v)
    } else {
        0.0
    };
    // Propagate to the output: |n_b·l_b - n·l| <= Δn (1 + Δl) + Δl, plus the dot's
    // rounding; the clamps are 1-Lipschitz.
    let two = 2.0 + s3 * normalizer_bound(&c.normalizer);
    let dn = (s3 * en).min(two);
    let dl = (s3 * direction(c, l, r(ip))).min(two);
    let ddiff = dn * (1.0 + dl) + dl + r(c.dot);
    let dspec = match (&c.specular, h, ins.exponent) {
        (Some(sp), Some(h), Some(e)) => {
            let dh = (s3 * direction(c, h, r(ip))).min(two);
            let x = want.normal.dot(h.normalize_or_zero()).clamp(0.0, 1.0);
            let dx = dn * (1.0 + dh) + dh + r(c.dot);
            let x_max = (x + dx).min(1.0);
            let (method, n) = specular_bound(sp, c.dot, e, x_max);
            // |x_b^n - x^n| <= n·Δx·max(x_b, x)^(n-1) for n >= 1 (mean value theorem).
            let lip = if n >= 1.0 {
                n * dx * x_max.powf(n - 1.0)
            } else {
                0.0
            };
            lip.min(1.0) + method
        }
        _ => 0.0,
    };
    let lsb = c.combine.out.fmt.lsb();
    let ks = ins.ks.unwrap_or([0.0; 3]);
    // Two monotone quantizations of values dc apart differ by at most floor(dc) + 1.
    let codes = std::array::from_fn(|k| {
        let dc = ins.kd[k] * ddiff + ks[k] * dspec;
        (dc / lsb).floor() as i128 + 1
    });
    Some(UnitBound {
        want,
        normal: en,
        codes,
    })
}

/// `check_unit` over the extremes and `count` random vectors of stream `seed`: per set,
/// its name, the vectors checked, the vectors in it, and the worst normal and code errors.
fn check_sets(
    c: &Resolved,
    unit: Unit,
    seed: u64,
    count: usize,
) -> Vec<(&'static str, usize, usize, f64, i128)> {
    let mut model = Model::new(c, unit);
    let extremes: Vec<Vec<i128>> = vectors::extremes(&model)
        .into_iter()
        .map(|e| e.raws)
        .collect();
    let random = vectors::random_chunk(&model, seed, 0, count);
    let mut out = Vec::new();
    for (set, vs) in [("extremes", &extremes), ("random", &random)] {
        let (mut n, mut wn, mut wc) = (0, 0.0f64, 0);
        for raws in vs {
            if let Some((a, b)) = check_unit(c, unit, raws, &mut model) {
                n += 1;
                wn = wn.max(a);
                wc = wc.max(b);
            }
        }
        out.push((set, n, vs.len(), wn, wc));
    }
    out
}

#[test]
fn units_agree_with_the_f64_reference_within_derived_bounds() {
    for (name, c) in matrix() {
        for unit in [Unit::Phong, Unit::Proposed] {
            let mut line = format!("unit {name} {unit}:");
            for (set, n, len, wn, wc) in check_sets(&c, unit, 31, 8192) {
                assert!(
                    n * 10 >= len * 9,
                    "{name} {unit}: only {n} of {len} {set} vectors checked"
                );
                line += &format!(" {set} {n}, worst normal {wn:.2} LSB, code {wc} LSB;");
            }
            eprintln!("{line}");
        }
    }
}

// ---------------------------------------------------------------------------------------
// Vector files read by port name.

/// One port of `layout.json`, read here with serde_json rather than through the model's
/// `Layout`, so that the test shares no decoding with the model.
struct Port {
    name: String,
    width: u32,
    signed: bool,
    frac: u32,
    lsb: u32,
}

fn ports(layout: &serde_json::Value, key: &str) -> Vec<Port> {
    layout[key]
        .as_array()
        .unwrap_or_else(|| panic!("layout.json has no `{key}`"))
        .iter()
        .map(|p| Port {
            name: p["name"].as_str().unwrap().to_string(),
            width: p["width"].as_u64().unwrap() as u32,
            signed: p["signed"].as_bool().unwrap(),
            frac: p["frac"].as_u64().unwrap() as u32,
            lsb: p["lsb"].as_u64().unwrap() as u32,
        })
        .collect()
}

/// Each port's integer code in one line of a hex vector file: the line's last digit holds
/// bits 0..4, and a signed port is two's complement.
fn decode_line(line: &str, ports: &[Port]) -> std::collections::HashMap<String, (i64, u32)> {
    let bits: Vec<bool> = line
        .trim()
        .chars()
        .rev()
        .flat_map(|ch| {
            let d = ch.to_digit(16).unwrap_or_else(|| panic!("not hex: {line}"));
            (0..4).map(move |b| (d >> b) & 1 == 1)
        })
        .collect();
    ports
        .iter()
        .map(|p| {
            let mut v: i64 = 0;
            for i in (0..p.width).rev() {
                v = (v << 1) | i64::from(bits[(p.lsb + i) as usize]);
            }
            if p.signed && v >> (p.width - 1) & 1 == 1 {
                v -= 1 << p.width;
            }
            (p.name.clone(), (v, p.frac))
        })
        .collect()
}

/// Port values taken by name, each once.
struct ByName(std::collections::HashMap<String, (i64, u32)>);

impl ByName {
    fn take(&mut self, name: String) -> f64 {
        let (v, frac) = self
            .0
            .remove(&name)
            .unwrap_or_else(|| panic!("no port `{name}` in layout.json"));
        v as f64 / f64::powi(2.0, frac as i32)
    }
    fn tri(&mut self, prefix: &str) -> Tri<f64> {
        std::array::from_fn(|v| ["x", "y", "z"].map(|a| self.take(format!("{prefix}{v}_{a}"))))
    }
    fn rgb(&mut self, prefix: &str) -> [f64; 3] {
        ["r", "g", "b"].map(|ch| self.take(format!("{prefix}_{ch}")))
    }
    fn fetch<const C: usize>(
        &mut self,
        prefix: &str,
        comps: [&str; C],
        filter: Filter,
    ) -> Fetch<f64, C> {
        let (levels, corners) = match filter {
            Filter::Nearest => (1, 1),
            Filter::Bilinear => (1, 4),
            Filter::Trilinear => (2, 4),
        };
        let levels = (0..levels)
            .map(|l| Level {
                texels: ["00", "10", "01", "11"][..corners]
                    .iter()
                    .map(|t| comps.map(|c| self.take(format!("{prefix}{l}_{t}_{c}"))))
                    .collect(),
                fu: (corners == 4).then(|| self.take(format!("fu{l}"))),
                fv: (corners == 4).then(|| self.take(format!("fv{l}"))),
            })
            .collect();
        let lod = (filter == Filter::Trilinear).then(|| self.take("lod".into()));
        Fetch { levels, lod }
    }
}

/// A fragment's inputs from its ports by name, as the paper names the quantities: the
/// barycentric weights, the vertex normals, light and half vectors, the material, and the
/// unit's texture fetch. Every port of the layout must be used.
fn inputs_by_name(
    c: &Resolved,
    unit: Unit,
    ports: std::collections::HashMap<String, (i64, u32)>,
) -> FragmentInputs<f64> {
    let mut p = ByName(ports);
    let specular = c.specular.is_some();
    let filter = c.texture.filter;
    let raw = c.texture.form == hwmodel::config::TexelForm::Raw;
    let ins = FragmentInputs {
        w1: p.take("w1".into()),
        w2: p.take("w2".into()),
        n: p.tri("n"),
        l: p.tri("l"),
        h: specular.then(|| p.tri("h")),
        ka: p.rgb("ka"),
        kd: p.rgb("kd"),
        ks: specular.then(|| p.rgb("ks")),
        exponent: specular.then(|| p.take("exponent".into())),
        bump: (unit == Unit::Proposed).then(|| p.take("bump".into())),
        normal_map: (unit == Unit::Proposed && raw).then(|| p.fetch("t", ["x", "y", "z"], filter)),
        filtered_normal: (unit == Unit::Proposed && !raw)
            .then(|| ["x", "y", "z"].map(|c| p.take(format!("nt_{c}")))),
        pu: (unit == Unit::Classic).then(|| p.tri("pu")),
        pv: (unit == Unit::Classic).then(|| p.tri("pv")),
        gradient: (unit == Unit::Classic && raw).then(|| p.fetch("g", ["u", "v"], filter)),
        filtered_gradient: (unit == Unit::Classic && !raw)
            .then(|| ["u", "v"].map(|c| p.take(format!("g_{c}")))),
    };
    let mut left: Vec<&String> = p.0.keys().collect();
    left.sort();
    assert!(left.is_empty(), "{unit}: ports no quantity reads: {left:?}");
    ins
}

/// One vector file set as written for the simulators, read back by port name.
struct VectorFiles {
    inputs: Vec<Port>,
    outputs: Vec<Port>,
    lines: Vec<(String, String)>,
}

fn vector_files(c: &Resolved, unit: Unit, count: u64, seed: u64) -> VectorFiles {
    let dir = tempfile::tempdir().unwrap();
    vectors::write_set(c, unit, count, seed, dir.path(), &|_| {}).unwrap();
    let read = |f: &str| std::fs::read_to_string(dir.path().join(f)).unwrap();
    let layout: serde_json::Value = serde_json::from_str(&read("layout.json")).unwrap();
    let (inputs, outputs) = (ports(&layout, "inputs"), ports(&layout, "outputs"));
    // The fields tile the line: no gap, no overlap.
    for (ps, key) in [(&inputs, "input_bits"), (&outputs, "output_bits")] {
        let mut spans: Vec<(u32, u32)> = ps.iter().map(|p| (p.lsb, p.lsb + p.width)).collect();
        spans.sort();
        let mut end = 0;
        for (lo, hi) in spans {
            assert_eq!(lo, end, "{unit}: {key} not tiled by its ports");
            end = hi;
        }
        assert_eq!(
            u64::from(end),
            layout[key].as_u64().unwrap(),
            "{unit}: {key}"
        );
    }
    let (i, e) = (read("inputs.hex"), read("expected.hex"));
    let lines: Vec<(String, String)> = i
        .lines()
        .zip(e.lines())
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect();
    assert_eq!(lines.len() as u64, layout["vectors"].as_u64().unwrap());
    VectorFiles {
        inputs,
        outputs,
        lines,
    }
}

fn rgb_codes(line: &str, outputs: &[Port]) -> [i128; 3] {
    let mut o = decode_line(line, outputs);
    ["r", "g", "b"].map(|ch| i128::from(o.remove(ch).expect("an r, g, b output").0))
}

/// The vector files the simulators read, decoded by port name from `layout.json` with a
/// decoder of this test's own, and shaded by the reference: a port-order, naming or
/// decoding fault in `read_inputs` would be shared by the model, the RTL and the compiled
/// reading, which all read through it, but not by this reading. Every expected code is
/// within the derived bound of the reference's.
#[test]
fn vector_files_read_by_port_name_agree_with_the_reference() {
    for (name, c) in matrix() {
        for unit in [Unit::Phong, Unit::Proposed] {
            let f = vector_files(&c, unit, 3000, 41);
            let (mut n, mut worst) = (0, 0);
            for (k, (i, e)) in f.lines.iter().enumerate() {
                let ins = inputs_by_name(&c, unit, decode_line(i, &f.inputs));
                if let Some(b) = unit_bound(&c, unit, &ins) {
                    n += 1;
                    let got = rgb_codes(e, &f.outputs);
                    let what = format!("vector {k}: inputs {i} expected {e}");
                    worst = worst.max(check_codes(&c, unit, &b, got, &what));
                }
            }
            assert!(
                n * 10 >= f.lines.len() * 9,
                "{name} {unit}: only {n} of {} vectors checked",
                f.lines.len()
            );
            eprintln!("files {name} {unit}: {n} vectors by port name, worst code {worst} LSB");
        }
    }
}

/// Vectors of `unit` that leave their bounds when the ports of the vertex quantities `a`
/// and `b` are read the wrong way round, as `read_inputs` itself could do unseen, and the
/// vectors checked.
fn swapped_out_of_bounds(c: &Resolved, unit: Unit, a: &str, b: &str) -> (usize, usize) {
    let f = vector_files(c, unit, 500, 43);
    let (mut n, mut out) = (0, 0);
    for (i, e) in &f.lines {
        let mut ports = decode_line(i, &f.inputs);
        for v in 0..3 {
            for axis in ["x", "y", "z"] {
                let (pa, pb) = (format!("{a}{v}_{axis}"), format!("{b}{v}_{axis}"));
                let (va, vb) = (ports[&pa], ports[&pb]);
                ports.insert(pa, vb);
                ports.insert(pb, va);
            }
        }
        let ins = inputs_by_name(c, unit, ports);
        if let Some(bound) = unit_bound(c, unit, &ins) {
            n += 1;
            let want = reference::output_codes(c, &bound.want);
            let got = rgb_codes(e, &f.outputs);
            out += usize::from((0..3).any(|k| (got[k] - want[k]).abs() > bound.codes[k]));
        }
    }
    (out, n)
}

/// The readings above have teeth: with the light and half vectors swapped (phong), or
/// the surface derivatives Pu and Pv (classic), over a third of the vectors leave
/// their bounds (measured 442 of 518 and 265 of 515).
#[test]
fn a_swapped_port_pair_leaves_the_bounds() {
    let (_, large) = matrix().swap_remove(5);
    for (c, unit, a, b) in [
        (large, Unit::Phong, "l", "h"),
        (shipped("default"), Unit::Classic, "pu", "pv"),
    ] {
        let (out, n) = swapped_out_of_bounds(&c, unit, a, b);
        eprintln!(
            "{} {unit}, {a} and {b} swapped: {out} of {n} vectors out of bounds",
            c.name
        );
        assert!(
            n >= 400 && out * 3 > n,
            "{unit}: {out} of {n} vectors out of bounds"
        );
    }
}

fn shipped(name: &str) -> Resolved {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs");
    config::load(std::path::Path::new(&format!("{root}/{name}.toml")))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// The classic unit against `reference::shade` with bounds derived from its formats
/// (`classic_before_normalizer`, then the normalizer and the rest as for the others), on
/// the shipped configs that build it: the model's readings, and the vector files by port
/// name.
#[test]
fn classic_unit_agrees_with_the_f64_reference_within_derived_bounds() {
    for (name, median_at_most) in [
        ("minimal", None),
        ("default", Some(4)),
        ("wide", Some(8)),
        ("texel8", Some(4)),
    ] {
        let c = shipped(name);
        let random = vectors::random_chunk(&Model::new(&c, Unit::Classic), 37, 0, 8192);
        let mut line = format!("classic {name}:");
        for (set, n, len, wn, wc) in check_sets(&c, Unit::Classic, 37, 8192) {
            line += &format!(" {set} {n} of {len}, worst normal {wn:.2} LSB, code {wc} LSB;");
        }
        // The bounds bite: the median vector's widest channel bound, in output LSBs
        // (measured 3, 6 and 3). At minimal (4-bit colour from 6-bit vectors) the
        // propagated bound is wider than the output range (median 53 LSB of 15), so there
        // only the measured threshold of model_bounds.rs holds the unit.
        let mut widest: Vec<i128> = random
            .iter()
            .filter_map(|raws| {
                let ins = read_inputs(&mut RealSource::new(raws), &c, Unit::Classic);
                unit_bound(&c, Unit::Classic, &ins).map(|b| b.codes.into_iter().max().unwrap())
            })
            .collect();
        widest.sort();
        let median = widest[widest.len() / 2];
        line += &format!(" median bound {median} LSB;");
        if let Some(most) = median_at_most {
            assert!(median <= most, "{line}");
        }
        let f = vector_files(&c, Unit::Classic, 2000, 47);
        let mut n = 0;
        for (k, (i, e)) in f.lines.iter().enumerate() {
            let ins = inputs_by_name(&c, Unit::Classic, decode_line(i, &f.inputs));
            if let Some(b) = unit_bound(&c, Unit::Classic, &ins) {
                n += 1;
                let got = rgb_codes(e, &f.outputs);
                check_codes(
                    &c,
                    Unit::Classic,
                    &b,
                    got,
                    &format!("vector {k}: inputs {i}"),
                );
            }
        }
        line += &format!(" files {n} of {}", f.lines.len());
        eprintln!("{line}");
    }
}
