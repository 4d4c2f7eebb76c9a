//! The fixed-point core against exact rational arithmetic, exhaustively: every value of
//! every format up to 8 bits through requantize in every mode, and every pair of values of
//! every format up to 5 bits through add, sub, mul and compare. The oracle is written from
//! the modes' definitions (floor / ceil of rationals), not from the core's shift code.

use hwmodel::fixed::{requantize, Format, Fx, Overflow, Quant};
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

fn overflow_oracle(v: i128, f: Format, o: Overflow) -> i128 {
    let (lo, hi) = (f.min_raw(), f.max_raw());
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

#[test]
fn quantize_f64_agrees_with_rational_rounding() {
    for &to in &formats(8) {
        for num in -2048i128..=2048 {
            // num / 64: six fraction bits, so every mode's ties occur.
            let x = num as f64 / 64.0;
            for q in Quant::ALL {
                for o in Overflow::ALL {
                    let got = hwmodel::fixed::quantize_f64(x, to, q, o);
                    let want = requantize_oracle(num, Format::signed(14, 6), to, q, o);
                    assert_eq!(got, want, "quantize {x} to {to} {} {}", q.name(), o.name());
                }
            }
        }
    }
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
