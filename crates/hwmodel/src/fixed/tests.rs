use super::*;

/// The resolved quantizer is `quantize_f64`, value for value: halfway points, values
/// either side of them, the bounds, huge, tiny, subnormal, infinite and NaN inputs.
#[test]
fn real_quantizer_is_quantize_f64() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut checked = 0;
    for signed in [false, true] {
        for width in [1u32, 2, 7, 12, 31, 52, 53, 62] {
            for frac in [-3i64, 0, 1, 5, 11, 40, 60] {
                let Ok(f) = Format::new(signed, width as i64, frac, "t") else {
                    continue;
                };
                for (q, o) in [
                    (Quant::Rnd, Overflow::Sat),
                    (Quant::Trn, Overflow::Wrap),
                    (Quant::RndConv, Overflow::Sat),
                ] {
                    let rq = RealQuantizer::new(f, q, o);
                    let lsb = f.lsb();
                    let mut xs = vec![
                        0.0,
                        -0.0,
                        f64::NAN,
                        f64::INFINITY,
                        -f64::INFINITY,
                        f64::MIN_POSITIVE,
                        -f64::MIN_POSITIVE,
                        5e-324,
                        -5e-324,
                        f64::MAX,
                        f64::MIN,
                        1e300,
                        -1e300,
                    ];
                    for k in -40i64..40 {
                        let h = (k as f64 + 0.5) * lsb;
                        xs.extend([h, h.next_up(), h.next_down(), k as f64 * lsb]);
                    }
                    for b in [f.min_raw(), f.max_raw()] {
                        let v = b as f64 * lsb;
                        xs.extend([v, v + lsb / 2.0, v - lsb / 2.0, v.next_up(), v.next_down()]);
                    }
                    for _ in 0..2000 {
                        let mag = f.max_value().abs().max(lsb) * 4.0;
                        xs.push(rng.gen_range(-mag..mag));
                        xs.push(f64::from_bits(rng.gen()));
                    }
                    let mut lanes = vec![0i64; xs.len()];
                    if f.width() <= 62 {
                        rq.codes(&xs, &mut lanes);
                    }
                    for (k, &x) in xs.iter().enumerate() {
                        let want = quantize_f64(x, f, q, o);
                        assert_eq!(rq.code(x), want, "{f} {q:?} {o:?} x = {x:e}");
                        if f.width() <= 62 {
                            assert_eq!(lanes[k] as i128, want, "lanes: {f} {q:?} {o:?} x = {x:e}");
                        }
                        checked += 1;
                    }
                }
            }
        }
    }
    assert!(checked > 100_000, "{checked}");
}

#[test]
fn formats_compose_exactly() {
    let a = Format::signed(8, 4);
    let b = Format::unsigned(8, 6);
    // [-8, 8) + [0, 4) = [-8, 12): five integer bits.
    assert_eq!(Format::of_sum(a, b).unwrap(), Format::signed(11, 6));
    assert_eq!(Format::of_product(a, b).unwrap(), Format::signed(16, 10));
    // [0, 4) − [0, 4) = (−4, 4), raw ±255: eight magnitude bits and a sign.
    assert_eq!(Format::of_difference(b, b).unwrap(), Format::signed(9, 6));
    assert!(Format::of_product(Format::signed(64, 0), Format::signed(64, 0)).is_err());
}

#[test]
fn rounding_modes_on_halves() {
    // -2.5, -1.5, 1.5, 2.5 with one fraction bit dropped.
    let cases: [(Quant, [i128; 4]); 8] = [
        (Quant::Trn, [-3, -2, 1, 2]),
        (Quant::TrnZero, [-2, -1, 1, 2]),
        (Quant::Rnd, [-2, -1, 2, 3]),
        (Quant::RndZero, [-2, -1, 1, 2]),
        (Quant::RndInf, [-3, -2, 2, 3]),
        (Quant::RndMinInf, [-3, -2, 1, 2]),
        (Quant::RndConv, [-2, -2, 2, 2]),
        (Quant::RndConvOdd, [-3, -1, 1, 3]),
    ];
    for (q, want) in cases {
        let got: Vec<i128> = [-5, -3, 3, 5]
            .iter()
            .map(|&r| shift_round(r, 1, q))
            .collect();
        assert_eq!(got, want, "{q:?}");
    }
}

#[test]
fn quantize_f64_by_hand() {
    // s8.2, one LSB = 0.25. Expected codes worked out by hand from each mode's
    // definition, not from the rounder; the exhaustive sweep against exact rationals is
    // in tests/fixed_exhaustive.rs.
    let f = Format::signed(8, 2);
    let sat = Overflow::Sat;
    // Ties at -2.5, -1.5, 1.5, 2.5 LSB; then 1.5 LSB + 2^-40 and -1.5 LSB - 2^-40.
    let above = 0.375 + 2f64.powi(-40);
    let cases: [(Quant, [i128; 6]); 8] = [
        (Quant::Trn, [-3, -2, 1, 2, 1, -2]),
        (Quant::TrnZero, [-2, -1, 1, 2, 1, -1]),
        (Quant::Rnd, [-2, -1, 2, 3, 2, -2]),
        (Quant::RndZero, [-2, -1, 1, 2, 2, -2]),
        (Quant::RndInf, [-3, -2, 2, 3, 2, -2]),
        (Quant::RndMinInf, [-3, -2, 1, 2, 2, -2]),
        (Quant::RndConv, [-2, -2, 2, 2, 2, -2]),
        (Quant::RndConvOdd, [-3, -1, 1, 3, 2, -2]),
    ];
    for (q, want) in cases {
        let got = [-0.625, -0.375, 0.375, 0.625, above, -above].map(|x| quantize_f64(x, f, q, sat));
        assert_eq!(got, want, "{q:?}");
        assert_eq!(quantize_f64(0.0, f, q, sat), 0);
        assert_eq!(quantize_f64(-0.0, f, q, sat), 0);
        assert_eq!(quantize_f64(f64::NAN, f, q, sat), 0);
    }
    // ±40.0 is ±160 LSB, outside [-128, 127]; WRAP keeps the low 8 bits (160 - 256).
    let rnd = Quant::Rnd;
    let out = [
        (Overflow::Wrap, -96, 96),
        (Overflow::Sat, 127, -128),
        (Overflow::SatZero, 0, 0),
        (Overflow::SatSym, 127, -127),
    ];
    for (o, hi, lo) in out {
        assert_eq!(quantize_f64(40.0, f, rnd, o), hi, "{o:?}");
        assert_eq!(quantize_f64(-40.0, f, rnd, o), lo, "{o:?}");
    }
    assert_eq!(quantize_f64(f64::INFINITY, f, rnd, sat), 127);
    assert_eq!(quantize_f64(f64::NEG_INFINITY, f, rnd, sat), -128);
}

/// The i64 rounding shift that `requantize` takes for codes of up to 63 bits is the i128
/// one, at every shift it is used for and at the codes where the two could part: the ends
/// of the i64 range, ties and their neighbours, and random codes of every magnitude.
#[test]
fn narrow_rounding_shift_is_the_wide_one() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(20261222);
    let mut checked = 0u64;
    for s in 1u32..63 {
        let tie = 1i64 << (s - 1);
        let mut codes = vec![
            i64::MIN,
            i64::MIN + 1,
            i64::MAX,
            i64::MAX - 1,
            0,
            1,
            -1,
            tie,
            -tie,
            tie + 1,
            tie - 1,
            -tie - 1,
            3 * tie,
            -3 * tie,
        ];
        for _ in 0..200 {
            let bits = rng.gen_range(0..64);
            codes.push(rng.gen::<i64>() >> bits);
        }
        for raw in codes {
            for q in Quant::ALL {
                assert_eq!(
                    shift_round_narrow(raw, s, q) as i128,
                    shift_round(raw as i128, s, q),
                    "{raw} >> {s} by {q:?}"
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 60 * 200 * 8);
}

/// `wrap`'s 64-bit path is the i128 one at every width it takes, on codes far outside the
/// format as well as inside it.
#[test]
fn narrow_wrap_is_the_wide_one() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(20261223);
    for signed in [false, true] {
        for w in 1u32..=64 {
            let f = Format::new(signed, w as i64, 0, "t").unwrap();
            let mut codes = vec![0i128, 1, -1, i128::MAX >> 1, i128::MIN >> 1];
            codes.extend([f.min_raw(), f.max_raw(), f.min_raw() - 1, f.max_raw() + 1]);
            for _ in 0..300 {
                let bits = rng.gen_range(0..127);
                codes.push(rng.gen::<i128>() >> bits);
            }
            for raw in codes {
                assert_eq!(wrap(raw, f), wrap_wide(raw, f), "{raw} into {f}");
                assert!(f.contains_raw(wrap(raw, f)));
            }
        }
    }
}
