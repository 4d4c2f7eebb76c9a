//! Property tests of the core against the `fixed` crate where formats and behaviour
//! coincide: wrapping and saturating add and mul on I16F16 (whose multiply truncates toward
//! minus infinity), fixed-to-fixed conversion (truncation) and f64 conversion (ties to even).

use fixed::types::{I16F16, I8F8};
use hwmodel::fixed::{quantize_f64, Format, Fx, Overflow, Quant};
use proptest::prelude::*;

const Q16: fn() -> Format = || Format::signed(32, 16);

fn fx(bits: i32) -> Fx {
    Fx::new(bits as i128, Q16())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(20_000))]

    #[test]
    fn add_wrapping_and_saturating(a: i32, b: i32) {
        let (x, y) = (I16F16::from_bits(a), I16F16::from_bits(b));
        let s = fx(a) + fx(b);
        prop_assert_eq!(s.requantize(Q16(), Quant::Trn, Overflow::Wrap).raw, x.wrapping_add(y).to_bits() as i128);
        prop_assert_eq!(s.requantize(Q16(), Quant::Trn, Overflow::Sat).raw, x.saturating_add(y).to_bits() as i128);
        let d = fx(a) - fx(b);
        prop_assert_eq!(d.requantize(Q16(), Quant::Trn, Overflow::Wrap).raw, x.wrapping_sub(y).to_bits() as i128);
    }

    #[test]
    fn mul_wrapping_and_saturating(a: i32, b: i32) {
        let (x, y) = (I16F16::from_bits(a), I16F16::from_bits(b));
        let p = fx(a) * fx(b);
        prop_assert_eq!(p.requantize(Q16(), Quant::Trn, Overflow::Wrap).raw, x.wrapping_mul(y).to_bits() as i128);
        prop_assert_eq!(p.requantize(Q16(), Quant::Trn, Overflow::Sat).raw, x.saturating_mul(y).to_bits() as i128);
    }

    #[test]
    fn narrowing_conversion_truncates(a: i32) {
        let x = I16F16::from_bits(a);
        let to = Format::signed(16, 8);
        prop_assert_eq!(fx(a).requantize(to, Quant::Trn, Overflow::Wrap).raw, I8F8::wrapping_from_num(x).to_bits() as i128);
        prop_assert_eq!(fx(a).requantize(to, Quant::Trn, Overflow::Sat).raw, I8F8::saturating_from_num(x).to_bits() as i128);
    }

    #[test]
    fn from_f64_rounds_ties_to_even(x in -40000.0f64..40000.0, k in 0u32..24) {
        // Values on a 2^-k grid make exact ties common.
        let x = (x * (k as f64).exp2()).round() / (k as f64).exp2() / 4096.0;
        let want = I16F16::saturating_from_num(x).to_bits() as i128;
        prop_assert_eq!(quantize_f64(x, Q16(), Quant::RndConv, Overflow::Sat), want);
    }
}
