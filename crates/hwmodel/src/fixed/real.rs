//! Real numbers to codes: the one rounding of an f64 to a format (`quantize_f64`), and the
//! same rounding over batches of values (`RealQuantizer`).

use super::*;

/// Quantize a real number to a raw code of `fmt`. Exact for every binary fraction that the
/// f64 holds; the rounding decision is made on the exact f64 value.
pub fn quantize_f64(x: f64, fmt: Format, q: Quant, o: Overflow) -> i128 {
    if x.is_nan() {
        return 0;
    }
    let huge = |negative: bool| {
        let big = if negative {
            -(1i128 << 125)
        } else {
            1i128 << 125
        };
        overflow(big, fmt, o)
    };
    if x.is_infinite() {
        return huge(x < 0.0);
    }
    // x = m · 2^e exactly, from the IEEE-754 fields; |m| < 2^53.
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let fraction = (bits & ((1u64 << 52) - 1)) as i128;
    let (m, e) = if biased == 0 {
        (fraction, -1074)
    } else {
        (fraction | (1i128 << 52), biased - 1075)
    };
    let m = if x < 0.0 { -m } else { m };
    // x · 2^frac = m · 2^k: an integer to saturate or wrap, or an exact binary fraction to
    // round by the integer rounder, with no f64 arithmetic that could round first.
    let k = e + fmt.frac();
    if k >= 0 {
        // Held exactly up to 2^125; beyond, out of range of every format up to 72 bits,
        // and WRAP keeps the low bits.
        if k <= 72 {
            return overflow(m << k, fmt, o);
        }
        if o == Overflow::Wrap {
            return if k >= 127 {
                0
            } else {
                wrap(m.wrapping_shl(k as u32), fmt)
            };
        }
        return if m == 0 { 0 } else { huge(m < 0) };
    }
    overflow(shift_round(m, (-k) as u32, q), fmt, o)
}

/// [`quantize_f64`] for one format and mode, with the scale resolved once: round to
/// nearest and saturate (how every input port is quantized) by one multiply and a floor,
/// which is exact where it is taken, and the exact path otherwise.
#[derive(Debug, Clone, Copy)]
pub struct RealQuantizer {
    fmt: Format,
    q: Quant,
    o: Overflow,
    scale: f64,
    lo: i64,
    hi: i64,
    fast: bool,
}

impl RealQuantizer {
    pub fn new(fmt: Format, q: Quant, o: Overflow) -> RealQuantizer {
        RealQuantizer {
            fmt,
            q,
            o,
            scale: (2f64).powi(fmt.frac()),
            lo: fmt.min_raw().max(i64::MIN as i128) as i64,
            hi: fmt.max_raw().min(i64::MAX as i128) as i64,
            // 2^frac >= 1 scales every finite f64 exactly (no underflow); formats up to 52
            // bits have bounds that are exact f64 integers.
            fast: q == Quant::Rnd && o == Overflow::Sat && fmt.frac() >= 0 && fmt.width() <= 52,
        }
    }
    #[inline]
    pub fn code(&self, x: f64) -> i128 {
        if self.fast {
            let y = x * self.scale;
            // Below 2^52 in magnitude, floor(y) and y - floor(y) are exact (y + 1/2 is
            // not: 0.49999999999999994 + 0.5 rounds to 1), so RND is floor plus one when
            // the dropped fraction is at least a half. The floor is taken by truncation
            // and a correction, without a libm call. Above 2^52, y is an integer beyond
            // every bound of a 52-bit format and only saturation remains.
            if y.abs() < 4503599627370496.0 {
                let t = y as i64;
                let floor = t - ((t as f64) > y) as i64;
                let up = (y - floor as f64 >= 0.5) as i64;
                return (floor + up).clamp(self.lo, self.hi) as i128;
            }
            if y.is_finite() {
                return if y < 0.0 { self.lo } else { self.hi } as i128;
            }
        }
        quantize_f64(x, self.fmt, self.q, self.o)
    }

    /// [`RealQuantizer::code`] over lanes, into `i64` codes (formats up to 62 bits).
    pub fn codes(&self, xs: &[f64], out: &mut [i64]) {
        debug_assert!(self.fmt.width() <= 62);
        if !self.fast {
            for (o, &x) in out.iter_mut().zip(xs) {
                *o = self.code(x) as i64;
            }
            return;
        }
        #[cfg(target_arch = "x86_64")]
        {
            match crate::simd::level() {
                // SAFETY: the CPU was checked for these features.
                2 => unsafe { self.codes_avx512(xs, out) },
                1 => unsafe { self.codes_avx2(xs, out) },
                _ => self.codes_fast(xs, out, false),
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        self.codes_fast(xs, out, false);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512dq,avx512vl,avx512bw")]
    unsafe fn codes_avx512(&self, xs: &[f64], out: &mut [i64]) {
        self.codes_fast(xs, out, true)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn codes_avx2(&self, xs: &[f64], out: &mut [i64]) {
        self.codes_fast(xs, out, true)
    }

    /// The fast path without branches, so it vectorizes: below 2^52, floor(y) and
    /// y - floor(y) are exact, so RND is the floor plus one when that fraction is at least
    /// a half; above, y is an integer beyond every bound of a 52-bit format and saturates;
    /// an infinity saturates (its fraction is NaN, so no increment) and NaN becomes 0, as
    /// in `quantize_f64`. `floor` is a libm call without SSE4.1, so the baseline build
    /// takes the scalar path instead.
    #[inline(always)]
    fn codes_fast(&self, xs: &[f64], out: &mut [i64], has_floor: bool) {
        let (lo, hi) = (self.lo as f64, self.hi as f64);
        if has_floor {
            for (o, &x) in out.iter_mut().zip(xs) {
                let y = x * self.scale;
                let f = y.floor();
                let up = if y - f >= 0.5 { 1.0 } else { 0.0 };
                let v = (f + up).clamp(lo, hi);
                let v = if v.is_nan() { 0.0 } else { v };
                // SAFETY: v is finite and within lo..=hi, which are i64 values. (`as`
                // would also check for NaN and range lane by lane, which stops the loop
                // from vectorizing.)
                *o = unsafe { v.to_int_unchecked::<i64>() };
            }
        } else {
            for (o, &x) in out.iter_mut().zip(xs) {
                *o = self.code(x) as i64;
            }
        }
    }
}
