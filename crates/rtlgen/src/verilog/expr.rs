//! Verilog expressions: ranges, constants, operands extended to a width, and the
//! requantizer (shift, rounding increment, overflow) as one expression per node.

use super::*;

pub(super) fn range(w: u32) -> String {
    format!("[{}:0]", w - 1)
}

pub(super) fn hex(raw: i128, w: u32) -> String {
    let mask = if w >= 128 {
        u128::MAX
    } else {
        (1u128 << w) - 1
    };
    format!("{w}'h{:x}", (raw as u128) & mask)
}

/// `a` (format `f`) as a `to`-bit expression: `shl` zero bits appended below, then
/// sign- or zero-extended above according to `f`'s signedness.
pub(super) fn ext(a: &str, f: Format, to: u32, shl: u32) -> String {
    let w = f.width();
    assert!(to >= w + shl, "extension {a}: {w} + {shl} > {to}");
    let k = to - w - shl;
    let mut parts = Vec::new();
    if k > 0 {
        let bit = if f.signed {
            format!("{a}[{}]", w - 1)
        } else {
            "1'b0".to_string()
        };
        parts.push(if k == 1 {
            bit
        } else {
            format!("{{{k}{{{bit}}}}}")
        });
    }
    parts.push(a.to_string());
    if shl > 0 {
        parts.push(format!("{{{shl}{{1'b0}}}}"));
    }
    if parts.len() == 1 {
        parts.pop().expect("one part")
    } else {
        format!("{{{}}}", parts.join(", "))
    }
}

/// Requantization logic: rounding of the dropped fraction bits by `q.quant`, then the
/// overflow mode. Mirrors `hwmodel::fixed::requantize` bit for bit.
pub(super) fn requant(
    y: &str,
    a: &str,
    fa: Format,
    q: Quantizer,
    decl: &mut String,
    comb: &mut String,
    unused: &mut Vec<String>,
) -> String {
    let to = q.fmt;
    let w = to.width();
    let d = to.frac() - fa.frac();
    let mut wire = |suffix: &str, width: u32, e: String| -> String {
        let name = format!("{y}_{suffix}");
        let _ = writeln!(decl, "    reg  {} {name};", range(width));
        let _ = writeln!(comb, "        {name} = {e};");
        name
    };
    // Step 1: the value at the target's binary point, rounded: `r` of width `wr`, with the
    // source's signedness.
    let (r, wr) = if d >= 0 {
        let wr = fa.width() + d as u32;
        (wire("r", wr, ext(a, fa, wr, d as u32)), wr)
    } else {
        let s = (-d) as u32;
        let we = fa.width().max(s + 1);
        let ae = wire("e", we, ext(a, fa, we, 0));
        let wf = we - s;
        let half = format!("{ae}[{}]", s - 1);
        let sticky = if s >= 2 {
            format!("(|{ae}[{}:0])", s - 2)
        } else {
            "1'b0".into()
        };
        let neg = if fa.signed {
            format!("{ae}[{}]", we - 1)
        } else {
            "1'b0".into()
        };
        let lsb = format!("{ae}[{s}]");
        let inc = match q.quant {
            Quant::Trn => "1'b0".to_string(),
            Quant::TrnZero => format!("{neg} & ({half} | {sticky})"),
            Quant::Rnd => half.clone(),
            Quant::RndZero => format!("{half} & ({sticky} | {neg})"),
            Quant::RndInf => format!("{half} & ({sticky} | ~{neg})"),
            Quant::RndMinInf => format!("{half} & {sticky}"),
            Quant::RndConv => format!("{half} & ({sticky} | {lsb})"),
            Quant::RndConvOdd => format!("{half} & ({sticky} | ~{lsb})"),
        };
        let inc = wire("inc", 1, inc);
        // TRN reads none of the dropped bits and RND only the half bit.
        if q.quant == Quant::Trn || (q.quant == Quant::Rnd && s >= 2) {
            unused.push(ae.clone());
        }
        let floor_f = Format {
            signed: fa.signed,
            width: wf as u8,
            frac: 0,
        };
        let fl = wire("f", wf, format!("{ae}[{}:{s}]", we - 1));
        let wr = wf + 1;
        (
            wire(
                "r",
                wr,
                format!(
                    "{} + {}",
                    ext(&fl, floor_f, wr, 0),
                    ext(&inc, Format::bool(), wr, 0)
                ),
            ),
            wr,
        )
    };
    // Step 2: overflow. If the rounded range always fits, the low bits are the result.
    let rf = Format {
        signed: fa.signed,
        width: wr as u8,
        frac: 0,
    };
    let (rmin, rmax) = (rf.min_raw(), rf.max_raw());
    let fits = rmin >= to.min_raw() && rmax <= to.max_raw() && q.overflow != Overflow::SatSym;
    if fits || q.overflow == Overflow::Wrap {
        if wr > w {
            unused.push(r.clone());
        }
        return if wr >= w {
            format!("{r}[{}:0]", w - 1)
        } else {
            ext(&r, rf, w, 0)
        };
    }
    let wx = wr.max(w + 2);
    let rx = if wx > wr {
        wire("x", wx, ext(&r, rf, wx, 0))
    } else {
        r
    };
    let low = format!("{rx}[{}:0]", w - 1);
    let (hi, lo) = match (fa.signed, to.signed) {
        (true, true) => (
            format!("~{rx}[{}] & (|{rx}[{}:{}])", wx - 1, wx - 2, w - 1),
            format!("{rx}[{}] & ~(&{rx}[{}:{}])", wx - 1, wx - 2, w - 1),
        ),
        (true, false) => (
            format!("~{rx}[{}] & (|{rx}[{}:{w}])", wx - 1, wx - 2),
            format!("{rx}[{}]", wx - 1),
        ),
        (false, true) => (format!("|{rx}[{}:{}]", wx - 1, w - 1), "1'b0".to_string()),
        (false, false) => (format!("|{rx}[{}:{w}]", wx - 1), "1'b0".to_string()),
    };
    let hi = wire("hi", 1, hi);
    let lo = wire("lo", 1, lo);
    let (max, min) = (hex(to.max_raw(), w), hex(to.min_raw(), w));
    match q.overflow {
        Overflow::Wrap => unreachable!("handled above"),
        Overflow::Sat => format!("{hi} ? {max} : ({lo} ? {min} : {low})"),
        Overflow::SatZero => format!("({hi} | {lo}) ? {} : {low}", hex(0, w)),
        Overflow::SatSym => {
            if to.signed {
                let negmax = hex(-to.max_raw(), w);
                format!("{hi} ? {max} : (({lo} | ({low} == {min})) ? {negmax} : {low})")
            } else {
                format!("{hi} ? {max} : ({lo} ? {min} : {low})")
            }
        }
    }
}
