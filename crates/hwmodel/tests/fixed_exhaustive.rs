//! The fixed-point core against exact rational arithmetic, exhaustively: every value of
//! every format up to 8 bits through requantize in every mode, and every pair of values of
//! every format up to 5 bits through add, sub, mul and compare, and `quantize_f64` on tens
//! of thousands of f64 values per format (every code, tie and quarter with their f64
//! neighbours, ±0, subnormals, powers of two across the exponent range, infinities, NaN).
//! The oracle is written from the modes' definitions (floor / ceil of rationals, an f64 read
//! exactly as `m · 2^e` from its bits), not from the core's shift code or its helpers.

use hwmodel::fixed::{quantize_f64, requantize, Format, Fx, Overflow, Quant};
use std::cmp::Ordering;

fn formats(max_w: u32) -> Vec<Format> {
    let mut v = Vec::new();
    for signed in [false, true] {
        for w in 1..=max_w {
            for f in -2..=(w as i32 + 2) {
                v.push(Format::new(signed, w as i64, f as i64, "test").unwrap());
            }
        }
    }
    v
}

fn floor_div(p: i128, q: i128) -> i128 {
    p.div_euclid(q)
}

/// round_q(p / q) for q > 0, from the definitions.
fn round_rational(p: i128, q: i128, mode: Quant) -> i128 {
    let floor = floor_div(p, q);
    let ceil = -floor_div(-p, q);
    let half_up = floor_div(2 * p + q, 2 * q); // floor(x + 1/2)
    let half_down = -floor_div(q - 2 * p, 2 * q); // ceil(x - 1/2)
    let tie = (2 * p).rem_euclid(2 * q) == q;
    match mode {
        Quant::Trn => floor,
        Quant::TrnZero => {
            if p >= 0 {
                floor
            } else {
                ceil
            }
        }
        Quant::Rnd => half_up,
        Quant::RndMinInf => half_down,
        Quant::RndZero => {
            if p >= 0 {
                half_down
            } else {
                half_up
            }
        }
        Quant::RndInf => {
            if p >= 0 {
                half_up
            } else {
                half_down
            }
        }
        Quant::RndConv => {
            if tie {
                if half_down % 2 == 0 {
                    half_down
                } else {
                    half_up
                }
            } else {
                half_up
            }
        }
        Quant::RndConvOdd => {
            if tie {
                if half_down.rem_euclid(2) == 1 {
                    half_down
                } else {
                    half_up
                }
            } else {
                half_up
            }
        }
    }
}

/// `v` brought into `f`'s range by `o`; the range is taken from the width and signedness
/// alone, not from `Format`'s own bounds.
fn overflow_oracle(v: i128, f: Format, o: Overflow) -> i128 {
    let w = f.width();
    let (lo, hi) = if f.signed {
        (-(1i128 << (w - 1)), (1i128 << (w - 1)) - 1)
    } else {
        (0, (1i128 << w) - 1)
    };
    match o {
        Overflow::Wrap => (v - lo).rem_euclid(1i128 << f.width()) + lo,
        Overflow::Sat => v.clamp(lo, hi),
        Overflow::SatZero => {
            if v < lo || v > hi {
                0
            } else {
                v
            }
        }
        Overflow::SatSym => v.clamp(if f.signed { -hi } else { lo }, hi),
    }
}

/// Exact requantization of raw·2^-from.frac into `to`.
fn requantize_oracle(raw: i128, from: Format, to: Format, q: Quant, o: Overflow) -> i128 {
    // value · 2^to.frac = raw · 2^(to.frac - from.frac) = p / den
    let d = to.frac() - from.frac();
    let (p, den) = if d >= 0 {
        (raw << d, 1)
    } else {
        (raw, 1i128 << (-d))
    };
    overflow_oracle(round_rational(p, den, q), to, o)
}

#[test]
fn requantize_every_value_every_format_every_mode() {
    let srcs = formats(8);
    let dsts = formats(8);
    let mut checked = 0u64;
    for &from in &srcs {
        for raw in from.min_raw()..=from.max_raw() {
            for &to in &dsts {
                for q in Quant::ALL {
                    for o in Overflow::ALL {
                        let got = requantize(raw, from, to, q, o);
                        let want = requantize_oracle(raw, from, to, q, o);
                        assert_eq!(
                            got,
                            want,
                            "requantize {raw} ({from}) -> {to} {} {}: got {got}, want {want}",
                            q.name(),
                            o.name()
                        );
                        assert!(to.contains_raw(got));
                        checked += 1;
                    }
                }
            }
        }
    }
    assert!(checked > 10_000_000, "{checked}");
}

#[test]
fn arithmetic_every_pair_of_small_formats() {
    let fs = formats(5);
    for &fa in &fs {
        for &fb in &fs {
            for a in fa.min_raw()..=fa.max_raw() {
                for b in fb.min_raw()..=fb.max_raw() {
                    let (x, y) = (Fx::new(a, fa), Fx::new(b, fb));
                    // Exact values as rationals over a common power of two.
                    let f = fa.frac().max(fb.frac());
                    let va = a << (f - fa.frac());
                    let vb = b << (f - fb.frac());
                    let s = x + y;
                    assert!(
                        s.fmt.contains_raw(s.raw),
                        "add {x:?}+{y:?} escapes {}",
                        s.fmt
                    );
                    assert_eq!(
                        s.raw << (f - s.fmt.frac()).max(0),
                        (va + vb) << (s.fmt.frac() - f).max(0)
                    );
                    let d = x - y;
                    assert!(
                        d.fmt.contains_raw(d.raw),
                        "sub {x:?}-{y:?} escapes {}",
                        d.fmt
                    );
                    assert_eq!(
                        d.raw << (f - d.fmt.frac()).max(0),
                        (va - vb) << (d.fmt.frac() - f).max(0)
                    );
                    let m = x * y;
                    assert!(
                        m.fmt.contains_raw(m.raw),
                        "mul {x:?}*{y:?} escapes {}",
                        m.fmt
                    );
                    assert_eq!(m.raw, a * b);
                    assert_eq!(m.fmt.frac(), fa.frac() + fb.frac());
                    assert_eq!(x.cmp_value(y), va.cmp(&vb), "compare {x:?} {y:?}");
                }
            }
            let n = -Fx::new(fa.min_raw(), fa);
            assert!(n.fmt.contains_raw(n.raw));
        }
    }
}

/// The exact value of a finite f64 as `m · 2^e`, read from its IEEE-754 fields (sign bit,
/// 11-bit biased exponent, 52-bit fraction; a biased exponent of 0 is subnormal).
fn exact_f64(x: f64) -> (i128, i32) {
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    assert_ne!(biased, 0x7ff, "{x} is not finite");
    let fraction = (bits & ((1u64 << 52) - 1)) as i128;
    let (m, e) = if biased == 0 {
        (fraction, -1074)
    } else {
        (fraction + (1i128 << 52), biased - 1075)
    };
    (if bits >> 63 == 1 { -m } else { m }, e)
}

/// The f64 after (`dir` = 1) or before (`dir` = -1) a finite, non-zero `x`, by its bits.
fn neighbour(x: f64, dir: i64) -> f64 {
    let away = (x > 0.0) == (dir > 0);
    let bits = x.to_bits();
    f64::from_bits(if away { bits + 1 } else { bits - 1 })
}

/// `2^e` for any exponent an f64 can hold, built from its bits.
fn pow2(e: i32) -> f64 {
    if e >= -1022 {
        f64::from_bits(((e + 1023) as u64) << 52)
    } else {
        f64::from_bits(1u64 << (e + 1074))
    }
}

/// `m · 2^k` rounded to an integer by each mode of `Quant::ALL`, exactly. Beyond what the
/// oracle's i128 holds the value is replaced by one that behaves the same for formats of up
/// to 8 bits: an integer `m · 2^k` with k > 70 by `m · 2^70` (same sign, as far out of
/// range, the same low 70 bits: all zero), and a fraction `m / 2^s` with s > 120 (nonzero,
/// below 2^-67 in magnitude) by `±1 / 2^120`.
fn round_exact(m: i128, k: i32) -> [i128; 8] {
    if k >= 0 {
        return [m << k.min(70); 8];
    }
    let (p, q) = if -k > 120 {
        (m.signum(), 1i128 << 120)
    } else {
        (m, 1i128 << -k)
    };
    Quant::ALL.map(|mode| round_rational(p, q, mode))
}

/// Deterministic 64-bit generator (splitmix64), so the sweep needs no seed handling.
fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Values every format is probed with: ±0, powers of two and 3·2^e with their neighbours
/// over the whole exponent range (every exponent from 2^-80 to 2^140, where formats up to 8
/// bits and the rounder's 2^53 / 2^60 / 2^67 / 2^125 boundaries lie, every 16th beyond),
/// the extremes of the f64 range, and random bit patterns, both over all exponents and over
/// 2^-40..2^80.
fn global_values() -> Vec<f64> {
    let mut v = vec![
        0.0,
        -0.0,
        f64::MAX,
        f64::MIN,
        f64::MIN_POSITIVE,
        -f64::MIN_POSITIVE,
        f64::from_bits(1),
        -f64::from_bits(1),
        f64::from_bits((1u64 << 52) - 1),
        -f64::from_bits((1u64 << 52) - 1),
    ];
    for e in -1074..=1023 {
        if !((-80..=140).contains(&e) || e % 16 == 0 || e <= -1072 || e >= 1022) {
            continue;
        }
        let mut xs = vec![pow2(e)];
        if e < 1023 && e > -1074 {
            xs.push(pow2(e) + pow2(e - 1)); // 1.5 · 2^e: a tie once e - 1 is dropped
        }
        for x in xs {
            for y in [x, neighbour(x, 1), neighbour(x, -1)] {
                if y.is_finite() {
                    v.extend([y, -y]);
                }
            }
        }
    }
    let mut s = 0x5eed_u64;
    for _ in 0..1500 {
        let x = f64::from_bits(splitmix(&mut s));
        if x.is_finite() {
            v.push(x);
        }
        let r = splitmix(&mut s);
        let mantissa = r & ((1u64 << 52) - 1);
        let exp = 1023 - 40 + (r >> 53) % 121; // 2^-40 .. 2^80
        v.push(f64::from_bits(
            mantissa | (exp << 52) | (r & (1 << 52)) << 11,
        ));
    }
    v
}

/// Values on and around the grid of a format with `frac` fraction bits, over every raw
/// code of 8-bit formats and four codes beyond: each code, its quarter, its half (a tie)
/// and its three quarters, each with the f64 just above and just below.
fn grid_values(frac: i32) -> Vec<f64> {
    let mut v = Vec::new();
    for quarter in (4 * -132i64)..=(4 * 260) {
        let x = quarter as f64 * pow2(-frac - 2); // exact: a small integer times 2^n
        v.push(x);
        if x != 0.0 {
            v.extend([neighbour(x, 1), neighbour(x, -1)]);
        }
    }
    v
}

/// Every format up to 8 bits, every mode, on the global and grid values: every result
/// must be exact. Returns the number of checks.
fn sweep_quantize_f64() -> u64 {
    let all = formats(8);
    let global = global_values();
    let mut checked = 0u64;
    for frac in -2..=10 {
        let fmts: Vec<Format> = all.iter().copied().filter(|f| f.frac() == frac).collect();
        for &x in global.iter().chain(grid_values(frac).iter()) {
            let (m, e) = exact_f64(x);
            let k = e + frac; // x · 2^frac = m · 2^k
            let rounded = round_exact(m, k);
            for (qi, q) in Quant::ALL.into_iter().enumerate() {
                for &to in &fmts {
                    for o in Overflow::ALL {
                        let got = quantize_f64(x, to, q, o);
                        let want = overflow_oracle(rounded[qi], to, o);
                        checked += 1;
                        assert_eq!(
                            got,
                            want,
                            "quantize_f64({x:e} = {m}·2^{e}) to {to} {} {}",
                            q.name(),
                            o.name()
                        );
                    }
                }
            }
        }
    }
    // NaN is 0; infinities saturate like any value out of range.
    for &to in &all {
        for q in Quant::ALL {
            for o in Overflow::ALL {
                assert_eq!(quantize_f64(f64::NAN, to, q, o), 0);
                for (x, huge) in [(f64::INFINITY, 1i128 << 70), (f64::NEG_INFINITY, -1 << 70)] {
                    let got = quantize_f64(x, to, q, o);
                    if o == Overflow::Wrap {
                        assert!(to.contains_raw(got));
                    } else {
                        assert_eq!(
                            got,
                            overflow_oracle(huge, to, o),
                            "{x} to {to} {}",
                            o.name()
                        );
                    }
                    checked += 1;
                }
            }
        }
    }
    checked
}

#[test]
fn quantize_f64_agrees_with_exact_rationals() {
    // The decomposition itself: m · 2^e is x for values an f64 product can check exactly.
    for x in [1.0, -0.75, 3.0e-300, -1.0e300, 0.1, f64::MIN_POSITIVE] {
        let (m, e) = exact_f64(x);
        assert_eq!(m as f64 * pow2(e), x, "{x}");
    }
    assert_eq!(exact_f64(f64::from_bits(1)), (1, -1074));
    assert_eq!(exact_f64(-0.0), (0, -1074));
    let checked = sweep_quantize_f64();
    assert!(checked > 10_000_000, "{checked}");
    eprintln!("quantize_f64: {checked} checks, all exact");
}

#[test]
fn unrepresentable_formats_are_errors() {
    assert!(Format::new(true, 0, 0, "t").is_err());
    assert!(Format::new(true, 127, 0, "t").is_err());
    assert!(Format::of_product(Format::signed(64, 0), Format::signed(63, 0)).is_err());
    assert!(Format::of_sum(Format::signed(126, 0), Format::signed(2, 0)).is_err());
    assert_eq!(Format::signed(8, 4).int_bits(), 4);
    assert_eq!(
        Fx::new(-3, Format::signed(4, 1)).cmp_value(Fx::new(-1, Format::signed(4, 0))),
        Ordering::Less
    );
}
