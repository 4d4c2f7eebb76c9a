//! LUT contents, computed in f64 and quantized once. The model reads these tables and
//! rtlgen emits them as ROMs, so both see the same bits.

use crate::datapath::{Quantizer, Table};
use crate::fixed::{bits_for, quantize_f64, Format, Overflow, Quant};

fn from_raw(name: &str, addr_bits: u32, frac: i32, values: Vec<i128>) -> Table {
    let max = values.iter().copied().max().unwrap_or(0).max(1);
    Table {
        name: name.to_string(),
        addr_bits,
        fmt: Format::unsigned(bits_for(max as u64), frac),
        values,
        key: None,
    }
}

fn quantized(f: impl Fn(f64) -> f64, n: u64, frac: i32, q: Quant) -> Vec<i128> {
    let wide = Format::unsigned(64, frac);
    (0..=n)
        .map(|a| quantize_f64(f(a as f64 / n as f64), wide, q, Overflow::Sat))
        .collect()
}

/// Seed for rsqrt(m), m in [0.25, 1) addressed by its top `lut_bits` bits: the value at the
/// middle of each segment. Addresses below 0.25 occur only for a zero vector and hold 2.
pub fn rsqrt_seed(lut_bits: u32, rsqrt: Quantizer) -> Table {
    let n = 1u64 << lut_bits;
    let quarter = n / 4;
    let seed = Table::from_fn("rsqrt_seed", lut_bits, rsqrt.fmt.frac(), rsqrt.quant, |a| {
        if a < quarter {
            2.0
        } else {
            1.0 / ((a as f64 + 0.5) / n as f64).sqrt()
        }
    });
    // The seed is an rsqrt value: its range is the rsqrt key's too.
    Table {
        key: rsqrt.key,
        ..seed
    }
}

/// Piecewise-linear rsqrt on [0.25, 1): `y = base[a] - drop[a] · d`, d in [0, 1) the bits
/// below the address. The drops are differences of quantized bases, so segments join.
pub fn rsqrt_linear(lut_bits: u32, rsqrt: Quantizer) -> (Table, Table) {
    let n = 1u64 << lut_bits;
    let quarter = n / 4;
    let pts = quantized(
        |m| if m < 0.25 { 2.0 } else { 1.0 / m.sqrt() },
        n,
        rsqrt.fmt.frac(),
        rsqrt.quant,
    );
    let base: Vec<i128> = pts[..n as usize].to_vec();
    let drop: Vec<i128> = (0..n as usize)
        .map(|a| {
            if (a as u64) < quarter {
                0
            } else {
                pts[a] - pts[a + 1]
            }
        })
        .collect();
    (
        Table {
            key: rsqrt.key,
            ..from_raw("rsqrt_base", lut_bits, rsqrt.fmt.frac(), base)
        },
        from_raw("rsqrt_drop", lut_bits, rsqrt.fmt.frac(), drop),
    )
}

/// Piecewise-linear log2(1 + f), f in [0, 1): `g = base[a] + rise[a] · d`.
pub fn log2_linear(
    lut_bits: u32,
    log: Quantizer,
) -> (std::sync::Arc<Table>, std::sync::Arc<Table>) {
    let n = 1u64 << lut_bits;
    let pts = quantized(|f| (1.0 + f).log2(), n, log.fmt.frac(), log.quant);
    let base = pts[..n as usize].to_vec();
    let rise = (0..n as usize).map(|a| pts[a + 1] - pts[a]).collect();
    (
        std::sync::Arc::new(from_raw("log2_base", lut_bits, log.fmt.frac(), base)),
        std::sync::Arc::new(from_raw("log2_rise", lut_bits, log.fmt.frac(), rise)),
    )
}

/// Piecewise-linear exp2(-f), f in [0, 1): `e = base[a] - drop[a] · d`, in the dot format.
pub fn exp2_linear(
    lut_bits: u32,
    dot: Format,
    q: Quant,
) -> (std::sync::Arc<Table>, std::sync::Arc<Table>) {
    let n = 1u64 << lut_bits;
    let pts = quantized(|f| (-f).exp2(), n, dot.frac(), q);
    let base = pts[..n as usize].to_vec();
    let drop = (0..n as usize).map(|a| pts[a] - pts[a + 1]).collect();
    (
        std::sync::Arc::new(from_raw("exp2_base", lut_bits, dot.frac(), base)),
        std::sync::Arc::new(from_raw("exp2_drop", lut_bits, dot.frac(), drop)),
    )
}
