//! The fixed-point core: formats carried at run time, the ac_fixed quantization and
//! overflow modes, and exact arithmetic on raw two's-complement integers.
//!
//! A value is `raw · 2^-frac`, where `raw` lies in the range of a `width`-bit signed or
//! unsigned integer. Every operation is exact and names its result format; only
//! [`requantize`] loses information, and it does so by a named mode. This is the one
//! place where formats and rounding are defined: the datapath blocks, the netlist
//! emitter and the reference all defer to it.

use crate::Error;
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;
use std::fmt;

/// The widest intermediate the core holds. Raw values live in an `i128`, and one bit of
/// headroom keeps every alignment shift and rounding increment exact.
pub const MAX_WIDTH: u32 = 126;

/// Widths that configs may name for stored values, ports and tables.
pub const MAX_CONFIG_WIDTH: u32 = 64;

/// A fixed-point format: signedness, total width and fraction bits. `frac` may be
/// negative (the value has implicit trailing zeros) or exceed `width` (a small value);
/// both arise from exact shifts. Configs restrict themselves to `0 <= frac <= width`.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Format {
    pub signed: bool,
    pub width: u8,
    pub frac: i16,
}

impl Format {
    pub fn new(signed: bool, width: i64, frac: i64, what: &'static str) -> Result<Self, Error> {
        if !(1..=MAX_WIDTH as i64).contains(&width) {
            return Err(Error::Width { width, what });
        }
        if !(-1024..=1024).contains(&frac) {
            return Err(Error::Frac { frac, what });
        }
        Ok(Format {
            signed,
            width: width as u8,
            frac: frac as i16,
        })
    }
    pub fn signed(width: u32, frac: i32) -> Self {
        Self::new(true, width as i64, frac as i64, "signed format").expect("valid signed format")
    }
    pub fn unsigned(width: u32, frac: i32) -> Self {
        Self::new(false, width as i64, frac as i64, "unsigned format")
            .expect("valid unsigned format")
    }
    /// An unsigned integer wide enough for values 0..=max.
    pub fn uint_for(max: u64) -> Self {
        Self::unsigned(bits_for(max), 0)
    }
    pub fn bool() -> Self {
        Self::unsigned(1, 0)
    }
    pub fn width(self) -> u32 {
        self.width as u32
    }
    pub fn frac(self) -> i32 {
        self.frac as i32
    }
    /// Integer bits, counting the sign bit of a signed format (ac_fixed's `I`).
    pub fn int_bits(self) -> i32 {
        self.width as i32 - self.frac as i32
    }
    pub fn min_raw(self) -> i128 {
        if self.signed {
            -(1i128 << (self.width - 1))
        } else {
            0
        }
    }
    pub fn max_raw(self) -> i128 {
        if self.signed {
            (1i128 << (self.width - 1)) - 1
        } else {
            (1i128 << self.width) - 1
        }
    }
    pub fn contains_raw(self, raw: i128) -> bool {
        raw >= self.min_raw() && raw <= self.max_raw()
    }
    /// The weight of one LSB.
    pub fn lsb(self) -> f64 {
        (-(self.frac as f64)).exp2()
    }
    pub fn to_f64(self, raw: i128) -> f64 {
        raw as f64 * self.lsb()
    }
    pub fn max_value(self) -> f64 {
        self.to_f64(self.max_raw())
    }
    pub fn min_value(self) -> f64 {
        self.to_f64(self.min_raw())
    }
    /// Integer bits this format needs to sit inside a signed format.
    fn int_bits_as_signed(self) -> i32 {
        self.int_bits() + if self.signed { 0 } else { 1 }
    }

    /// Exact sum format: the common format with one more integer bit. Mixed signedness
    /// gives a signed result.
    pub fn of_sum(a: Format, b: Format) -> Result<Format, Error> {
        Format::aligned(a, b, 1, "add")
    }
    /// Exact difference format: the narrowest one holding a − b for every pair of values,
    /// at the finer binary point. It is signed unless no difference is negative, which
    /// happens only for an unsigned minus a 1-bit signed (whose values are −lsb and 0).
    pub fn of_difference(a: Format, b: Format) -> Result<Format, Error> {
        let frac = a.frac().max(b.frac());
        // At the common binary point the raw differences fill [lo, hi], lo = a.min − b.max
        // and hi = a.max − b.min. Both hi and −lo are x·2^s + y with x, y ≥ 0, x from the
        // operand that alignment shifts left by s; they are never formed, as s may exceed
        // any integer type.
        let s = (frac - a.frac().min(b.frac())) as u32;
        let split = |ta: i128, tb: i128| {
            if a.frac() < b.frac() {
                (ta, tb)
            } else {
                (tb, ta)
            }
        };
        let (hx, hy) = split(a.max_raw(), -b.min_raw());
        let (lx, ly) = split(-a.min_raw(), b.max_raw());
        let hi_bits = bits_below(hx, s, hy);
        let (signed, width) = if lx == 0 && ly == 0 {
            (false, hi_bits)
        } else {
            // hi < 2^(w−1) and −lo ≤ 2^(w−1), i.e. −lo − 1 < 2^(w−1).
            (true, 1 + hi_bits.max(bits_below(lx, s, ly - 1)))
        };
        Format::new(signed, width as i64, frac as i64, "sub")
    }
    /// Exact product format.
    pub fn of_product(a: Format, b: Format) -> Result<Format, Error> {
        Format::new(
            a.signed || b.signed,
            (a.width() + b.width()) as i64,
            (a.frac() + b.frac()) as i64,
            "mul",
        )
    }
    /// Exact negation format: signed, one bit wider.
    pub fn of_negation(a: Format) -> Result<Format, Error> {
        Format::new(true, a.width() as i64 + 1, a.frac() as i64, "neg")
    }
    /// Format in which both operands are represented exactly (for compare and select).
    pub fn common(a: Format, b: Format) -> Result<Format, Error> {
        Format::aligned(a, b, 0, "common")
    }
    /// Both operands' values at a common binary point, plus `extra` integer bits.
    fn aligned(a: Format, b: Format, extra: i32, what: &'static str) -> Result<Format, Error> {
        let frac = a.frac().max(b.frac());
        let signed = a.signed || b.signed;
        let int_of = |f: Format| {
            if signed {
                f.int_bits_as_signed()
            } else {
                f.int_bits()
            }
        };
        let int = int_of(a).max(int_of(b)) + extra;
        Format::new(signed, (int + frac) as i64, frac as i64, what)
    }
    /// Multiply the value by 2^k without touching the raw bits.
    pub fn scaled(self, k: i32) -> Result<Format, Error> {
        Format::new(
            self.signed,
            self.width() as i64,
            self.frac() as i64 - k as i64,
            "scale",
        )
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}{}.{}",
            if self.signed { "s" } else { "u" },
            self.width,
            self.frac
        )
    }
}
impl fmt::Debug for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self, f)
    }
}

/// The least k ≥ 0 with x·2^s + y < 2^k, for x ≥ 0 and −1 ≤ y < 2^126, computed without
/// forming x·2^s.
fn bits_below(x: i128, s: u32, y: i128) -> u32 {
    debug_assert!(x >= 0 && y >= -1);
    let len = |v: i128| 128 - v.leading_zeros();
    // Every format the width limit allows: x·2^s + y is below 2^127 and is formed.
    if s < 64 && x < 1 << 62 && y < 1 << 125 {
        let v = (x << s) + y;
        return if v > 0 { len(v) } else { 0 };
    }
    // x·2^s + y = h·2^s + r with 0 ≤ r < 2^s: h's bits sit above s, unless h is 0.
    let (h, r_len) = if s < 127 {
        (x + (y >> s), len(y & ((1i128 << s) - 1)))
    } else if y >= 0 {
        (x, len(y))
    } else {
        // y = −1: r = 2^s − 1.
        (x - 1, s)
    };
    match h.cmp(&0) {
        Ordering::Greater => s + len(h),
        Ordering::Equal => r_len,
        Ordering::Less => 0,
    }
}

/// Bits needed to hold the unsigned value `max` (at least 1).
pub fn bits_for(max: u64) -> u32 {
    (64 - max.leading_zeros()).max(1)
}

/// Quantization modes of Algorithmic C `ac_fixed`, applied when fraction bits are dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Quant {
    /// Truncate: round toward minus infinity.
    #[serde(rename = "TRN")]
    Trn,
    /// Truncate toward zero.
    #[serde(rename = "TRN_ZERO")]
    TrnZero,
    /// Round half up (toward plus infinity).
    #[serde(rename = "RND")]
    Rnd,
    /// Round half toward zero.
    #[serde(rename = "RND_ZERO")]
    RndZero,
    /// Round half away from zero.
    #[serde(rename = "RND_INF")]
    RndInf,
    /// Round half down (toward minus infinity).
    #[serde(rename = "RND_MIN_INF")]
    RndMinInf,
    /// Round half to even (convergent).
    #[serde(rename = "RND_CONV")]
    RndConv,
    /// Round half to odd.
    #[serde(rename = "RND_CONV_ODD")]
    RndConvOdd,
}

impl Quant {
    pub const ALL: [Quant; 8] = [
        Quant::Trn,
        Quant::TrnZero,
        Quant::Rnd,
        Quant::RndZero,
        Quant::RndInf,
        Quant::RndMinInf,
        Quant::RndConv,
        Quant::RndConvOdd,
    ];
    pub fn name(self) -> &'static str {
        match self {
            Quant::Trn => "TRN",
            Quant::TrnZero => "TRN_ZERO",
            Quant::Rnd => "RND",
            Quant::RndZero => "RND_ZERO",
            Quant::RndInf => "RND_INF",
            Quant::RndMinInf => "RND_MIN_INF",
            Quant::RndConv => "RND_CONV",
            Quant::RndConvOdd => "RND_CONV_ODD",
        }
    }
}

/// Overflow modes of `ac_fixed`, applied when the value leaves the target range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Overflow {
    /// Keep the low bits.
    #[serde(rename = "WRAP")]
    Wrap,
    /// Clamp to the format's minimum or maximum.
    #[serde(rename = "SAT")]
    Sat,
    /// Replace an overflowing value by zero.
    #[serde(rename = "SAT_ZERO")]
    SatZero,
    /// Clamp to ±max, so that the range is symmetric (the most negative code is never produced).
    #[serde(rename = "SAT_SYM")]
    SatSym,
}

impl Overflow {
    pub const ALL: [Overflow; 4] = [
        Overflow::Wrap,
        Overflow::Sat,
        Overflow::SatZero,
        Overflow::SatSym,
    ];
    pub fn name(self) -> &'static str {
        match self {
            Overflow::Wrap => "WRAP",
            Overflow::Sat => "SAT",
            Overflow::SatZero => "SAT_ZERO",
            Overflow::SatSym => "SAT_SYM",
        }
    }
}

/// Where the dropped fraction bits lie relative to one half LSB of the result.
#[derive(Debug, Clone, Copy)]
struct Remainder {
    nonzero: bool,
    vs_half: Ordering,
}

/// Floor of `raw / 2^s` and the remainder's relation to a half, for any `s >= 1`.
fn split(raw: i128, s: u32) -> (i128, Remainder) {
    if s >= 127 {
        // |raw| < 2^126 <= 2^(s-1): the quotient is 0 or -1 and the remainder is on one side.
        return match raw.cmp(&0) {
            Ordering::Equal => (
                0,
                Remainder {
                    nonzero: false,
                    vs_half: Ordering::Less,
                },
            ),
            Ordering::Greater => (
                0,
                Remainder {
                    nonzero: true,
                    vs_half: Ordering::Less,
                },
            ),
            Ordering::Less => (
                -1,
                Remainder {
                    nonzero: true,
                    vs_half: Ordering::Greater,
                },
            ),
        };
    }
    let floor = raw >> s;
    let rem = raw - (floor << s);
    let half = 1i128 << (s - 1);
    (
        floor,
        Remainder {
            nonzero: rem != 0,
            vs_half: rem.cmp(&half),
        },
    )
}

/// The rounding decision, the one definition every reading uses: whether `floor(x)` goes
/// up by one, for `x` negative or not, `floor(x)` odd or not, the dropped fraction
/// against one half, and whether the dropped fraction is nonzero.
#[inline(always)]
pub fn rounds_up(
    q: Quant,
    negative: bool,
    floor_odd: bool,
    vs_half: Ordering,
    nonzero: bool,
) -> bool {
    let (gt, eq) = (vs_half == Ordering::Greater, vs_half == Ordering::Equal);
    match q {
        Quant::Trn => false,
        Quant::TrnZero => negative & nonzero,
        Quant::Rnd => gt | eq,
        Quant::RndZero => gt | (eq & negative),
        Quant::RndInf => gt | (eq & !negative),
        Quant::RndMinInf => gt,
        Quant::RndConv => gt | (eq & floor_odd),
        Quant::RndConvOdd => gt | (eq & !floor_odd),
    }
}

/// `raw / 2^s` rounded by `q`.
pub fn shift_round(raw: i128, s: u32, q: Quant) -> i128 {
    if s == 0 {
        return raw;
    }
    let (floor, r) = split(raw, s);
    let up = rounds_up(q, raw < 0, floor & 1 == 1, r.vs_half, r.nonzero);
    floor + up as i128
}

/// Fit an integer into `fmt`'s raw range by the overflow mode. `raw` must be below 2^126 in
/// magnitude, which every caller guarantees by the width limits.
pub fn overflow(raw: i128, fmt: Format, o: Overflow) -> i128 {
    let (lo, hi) = (fmt.min_raw(), fmt.max_raw());
    match o {
        Overflow::Wrap => wrap(raw, fmt),
        Overflow::Sat => raw.clamp(lo, hi),
        Overflow::SatZero => {
            if raw < lo || raw > hi {
                0
            } else {
                raw
            }
        }
        Overflow::SatSym => {
            let lo = if fmt.signed { -hi } else { lo };
            raw.clamp(lo, hi)
        }
    }
}

/// Two's-complement reinterpretation of the low `fmt.width` bits.
pub fn wrap(raw: i128, fmt: Format) -> i128 {
    let w = fmt.width();
    if w <= 64 {
        // The low w bits survive the cast to 64; shifting them to the top and back extends
        // them by the sign (signed) or by zeros. Every input code goes through here.
        let sh = 64 - w;
        let top = (raw as u64) << sh;
        return if fmt.signed {
            ((top as i64) >> sh) as i128
        } else {
            (top >> sh) as i128
        };
    }
    wrap_wide(raw, fmt)
}

/// [`wrap`] in i128 arithmetic, for any width.
fn wrap_wide(raw: i128, fmt: Format) -> i128 {
    let w = fmt.width();
    let mask = (1i128 << w) - 1;
    let low = raw & mask;
    if fmt.signed && (low >> (w - 1)) & 1 == 1 {
        low - (1i128 << w)
    } else {
        low
    }
}

/// Convert `raw` in format `from` to format `to`: round the dropped fraction bits by `q`,
/// then bring the result into range by `o`.
pub fn requantize(raw: i128, from: Format, to: Format, q: Quant, o: Overflow) -> i128 {
    let d = to.frac() - from.frac();
    if d >= 0 {
        let d = d as u32;
        // Exact left shift; detect overflow before shifting so no bits are lost to i128.
        if d >= 127 || raw.unsigned_abs() > (1u128 << 126) >> d {
            if o == Overflow::Wrap {
                return if d >= 127 {
                    0
                } else {
                    wrap(raw.wrapping_shl(d), to)
                };
            }
            let big = if raw < 0 {
                -(1i128 << 126)
            } else {
                1i128 << 126
            };
            return if raw == 0 { 0 } else { overflow(big, to, o) };
        }
        overflow(raw << d, to, o)
    } else if from.width() <= 63 && d > -63 {
        overflow(
            shift_round_narrow(raw as i64, (-d) as u32, q) as i128,
            to,
            o,
        )
    } else {
        overflow(shift_round(raw, (-d) as u32, q), to, o)
    }
}

/// [`shift_round`] for a code that fits an i64 and a shift `1 ≤ s < 63`: the same steps
/// in narrower arithmetic, which is most of the requantizations a model run does.
#[inline]
fn shift_round_narrow(raw: i64, s: u32, q: Quant) -> i64 {
    let floor = raw >> s;
    let rem = raw - (floor << s);
    let half = 1i64 << (s - 1);
    floor + rounds_up(q, raw < 0, floor & 1 == 1, rem.cmp(&half), rem != 0) as i64
}

/// Leading zeros of an unsigned `width`-bit code (`width` for zero).
#[inline]
pub fn lzc(raw: i128, width: u32) -> i128 {
    let raw = raw as u128;
    (if raw == 0 {
        width
    } else {
        raw.leading_zeros() - (128 - width)
    }) as i128
}

/// `raw << s` within `fmt` (bits shifted out are dropped; 0 once `s >= width`).
#[inline]
pub fn shl(raw: i128, s: i128, fmt: Format) -> i128 {
    if s >= fmt.width() as i128 || s < 0 {
        0
    } else {
        wrap(raw << s, fmt)
    }
}

/// `raw >> s`, arithmetic (for signed codes), saturating the shift amount.
#[inline]
pub fn shr(raw: i128, s: i128) -> i128 {
    raw >> s.clamp(0, 127)
}

/// Compare two values of any formats exactly.
pub fn compare(a: i128, fa: Format, b: i128, fb: Format) -> Ordering {
    let f = fa.frac().max(fb.frac());
    let (sa, sb) = ((f - fa.frac()) as u32, (f - fb.frac()) as u32);
    // Widths are bounded by MAX_WIDTH and the aligned width by the common format check,
    // but compare in a way that cannot overflow regardless.
    let widen = |x: i128, s: u32| -> Option<i128> { x.checked_mul(1i128.checked_shl(s)?) };
    match (widen(a, sa), widen(b, sb)) {
        (Some(x), Some(y)) => x.cmp(&y),
        _ => (fa.to_f64(a))
            .partial_cmp(&fb.to_f64(b))
            .unwrap_or(Ordering::Equal),
    }
}

/// A value with its format.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Fx {
    pub raw: i128,
    pub fmt: Format,
}

impl fmt::Debug for Fx {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}({})", self.fmt, self.raw, self.to_f64())
    }
}

impl Fx {
    pub fn new(raw: i128, fmt: Format) -> Self {
        debug_assert!(fmt.contains_raw(raw), "{raw} outside {fmt}");
        Fx { raw, fmt }
    }
    /// Quantize a real number into `fmt` (used for inputs and table contents).
    pub fn from_f64(x: f64, fmt: Format, q: Quant, o: Overflow) -> Self {
        Fx::new(quantize_f64(x, fmt, q, o), fmt)
    }
    pub fn to_f64(self) -> f64 {
        self.fmt.to_f64(self.raw)
    }
    pub fn requantize(self, to: Format, q: Quant, o: Overflow) -> Fx {
        Fx::new(requantize(self.raw, self.fmt, to, q, o), to)
    }
    pub fn cmp_value(self, b: Fx) -> Ordering {
        compare(self.raw, self.fmt, b.raw, b.fmt)
    }
    /// The exact sum in `f`, which must be [`Format::of_sum`] of the operands' formats (a
    /// reading that derived it once passes it in).
    #[inline]
    pub fn add_in(self, b: Fx, f: Format) -> Fx {
        debug_assert_eq!(Format::of_sum(self.fmt, b.fmt).ok(), Some(f));
        Fx::new(align(self, f) + align(b, f), f)
    }
    /// The exact difference in `f`, which must be [`Format::of_difference`] of the
    /// operands' formats.
    #[inline]
    pub fn sub_in(self, b: Fx, f: Format) -> Fx {
        debug_assert_eq!(Format::of_difference(self.fmt, b.fmt).ok(), Some(f));
        Fx::new(align(self, f) - align(b, f), f)
    }
}

impl std::ops::Add for Fx {
    type Output = Fx;
    /// Exact sum in [`Format::of_sum`].
    fn add(self, b: Fx) -> Fx {
        let f = Format::of_sum(self.fmt, b.fmt).expect("format checked by the probe");
        self.add_in(b, f)
    }
}

impl std::ops::Sub for Fx {
    type Output = Fx;
    /// Exact difference in [`Format::of_difference`].
    fn sub(self, b: Fx) -> Fx {
        let f = Format::of_difference(self.fmt, b.fmt).expect("format checked by the probe");
        self.sub_in(b, f)
    }
}

impl std::ops::Mul for Fx {
    type Output = Fx;
    /// Exact product in [`Format::of_product`].
    fn mul(self, b: Fx) -> Fx {
        let f = Format::of_product(self.fmt, b.fmt).expect("format checked by the probe");
        Fx::new(self.raw * b.raw, f)
    }
}

impl std::ops::Neg for Fx {
    type Output = Fx;
    fn neg(self) -> Fx {
        let f = Format::of_negation(self.fmt).expect("format checked by the probe");
        Fx::new(-self.raw, f)
    }
}

/// `x.raw` expressed with `f.frac` fraction bits (f.frac >= x.frac by construction).
#[inline]
fn align(x: Fx, f: Format) -> i128 {
    x.raw << (f.frac() - x.fmt.frac()) as u32
}

mod real;
pub use real::{quantize_f64, RealQuantizer};

#[cfg(test)]
mod tests;
