//! Verilog expressions of the datapath's ops as [`vast`] trees: operands explicitly
//! extended to a width, and the requantizer (shift, rounding increment, overflow) as a
//! few named temporaries and one expression per node.

use super::*;
use crate::vast::{BinOp, Expr, NetDecl, NetKind, Stmt, UnOp};

/// `a` (format `f`) as a `to`-bit expression: `shl` zero bits appended below, then
/// sign- or zero-extended above according to `f`'s signedness.
pub(super) fn ext(a: &str, f: Format, to: u32, shl: u32) -> Expr {
    let w = f.width();
    assert!(to >= w + shl, "extension {a}: {w} + {shl} > {to}");
    let k = to - w - shl;
    let mut parts = Vec::new();
    if k > 0 {
        let bit = if f.signed {
            Expr::Bit(a.into(), w - 1)
        } else {
            Expr::bit(false)
        };
        parts.push(if k == 1 {
            bit
        } else {
            Expr::Repeat(k, Box::new(bit))
        });
    }
    parts.push(Expr::id(a));
    if shl > 0 {
        parts.push(Expr::Repeat(shl, Box::new(Expr::bit(false))));
    }
    if parts.len() == 1 {
        parts.pop().expect("one part")
    } else {
        Expr::Concat(parts)
    }
}

/// Where the requantizer puts its temporaries: declarations, their assignments in the
/// node's always block, and the signals whose bits it drops on purpose.
pub(super) struct Temps<'a> {
    pub(super) nets: &'a mut Vec<NetDecl>,
    pub(super) comb: &'a mut Vec<Stmt>,
    pub(super) unused: &'a mut Vec<String>,
}

/// Requantization logic: rounding of the dropped fraction bits by `q.quant`, then the
/// overflow mode. The rounding increment of each mode is the one `fixed::rounds_up`
/// decides from (the half bit, the sticky bits, the sign and the kept LSB), and the
/// whole mirrors `hwmodel::fixed::requantize` bit for bit.
pub(super) fn requant(y: &str, a: &str, fa: Format, q: Quantizer, t: Temps) -> Expr {
    let Temps { nets, comb, unused } = t;
    let to = q.fmt;
    let w = to.width();
    let d = to.frac() - fa.frac();
    let mut wire = |suffix: &str, width: u32, e: Expr| -> String {
        let name = format!("{y}_{suffix}");
        nets.push(NetDecl {
            kind: NetKind::Reg,
            width,
            name: name.clone(),
            comment: None,
        });
        comb.push(Stmt::Blocking(name.clone(), e));
        name
    };
    use BinOp::{And, Or};
    let and = |a: Expr, b: Expr| Expr::bin(And, a, b);
    let or = |a: Expr, b: Expr| Expr::bin(Or, a, b);
    let not = |a: Expr| Expr::un(UnOp::Not, a);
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
        let half = Expr::Bit(ae.clone(), s - 1);
        let sticky = if s >= 2 {
            Expr::un(UnOp::OrReduce, Expr::Slice(ae.clone(), s - 2, 0)).paren()
        } else {
            Expr::bit(false)
        };
        let neg = if fa.signed {
            Expr::Bit(ae.clone(), we - 1)
        } else {
            Expr::bit(false)
        };
        let lsb = Expr::Bit(ae.clone(), s);
        let inc = match q.quant {
            Quant::Trn => Expr::bit(false),
            Quant::TrnZero => and(neg, or(half, sticky).paren()),
            Quant::Rnd => half,
            Quant::RndZero => and(half, or(sticky, neg).paren()),
            Quant::RndInf => and(half, or(sticky, not(neg)).paren()),
            Quant::RndMinInf => and(half, sticky),
            Quant::RndConv => and(half, or(sticky, lsb).paren()),
            Quant::RndConvOdd => and(half, or(sticky, not(lsb)).paren()),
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
        let fl = wire("f", wf, Expr::Slice(ae, we - 1, s));
        let wr = wf + 1;
        let sum = Expr::bin(
            BinOp::Add,
            ext(&fl, floor_f, wr, 0),
            ext(&inc, Format::bool(), wr, 0),
        );
        (wire("r", wr, sum), wr)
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
            Expr::Slice(r, w - 1, 0)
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
    let low = || Expr::Slice(rx.clone(), w - 1, 0);
    let top = Expr::Bit(rx.clone(), wx - 1);
    let any = |hi: u32, lo: u32| Expr::un(UnOp::OrReduce, Expr::Slice(rx.clone(), hi, lo));
    let (hi, lo) = match (fa.signed, to.signed) {
        (true, true) => (
            and(not(top.clone()), any(wx - 2, w - 1).paren()),
            and(
                top,
                not(Expr::un(UnOp::AndReduce, Expr::Slice(rx.clone(), wx - 2, w - 1)).paren()),
            ),
        ),
        (true, false) => (and(not(top.clone()), any(wx - 2, w).paren()), top),
        (false, true) => (any(wx - 1, w - 1), Expr::bit(false)),
        (false, false) => (any(wx - 1, w), Expr::bit(false)),
    };
    let hi = Expr::id(wire("hi", 1, hi));
    let lo = Expr::id(wire("lo", 1, lo));
    let (max, min) = (Expr::hex(to.max_raw(), w), Expr::hex(to.min_raw(), w));
    let sat = |lo: Expr, min: Expr| {
        Expr::cond(hi.clone(), max.clone(), Expr::cond(lo, min, low()).paren())
    };
    match q.overflow {
        Overflow::Wrap => unreachable!("handled above"),
        Overflow::Sat => sat(lo, min),
        Overflow::SatZero => Expr::cond(or(hi.clone(), lo).paren(), Expr::hex(0, w), low()),
        Overflow::SatSym => {
            if to.signed {
                let at_min = Expr::bin(BinOp::Eq, low(), min).paren();
                sat(or(lo, at_min).paren(), Expr::hex(-to.max_raw(), w))
            } else {
                sat(lo, min)
            }
        }
    }
}
