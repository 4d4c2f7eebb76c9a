//! The per-op delay model that register placement reads: the critical-path delay of each
//! IR op, in the cell library's delay unit (ps), as a function of its operand and result
//! widths.
//!
//! The constants are calibrated against Yosys and ABC on `lib/bumpmux_ge.lib`: every
//! case of [`calibration_cases`] is one op alone in a module, synthesized with the same
//! script as the area flow and timed by ABC's `stime`. `docs/delay-model.md` records the
//! calibration (`bumpmux delay-calibration` regenerates it), and `tests/delay_model.rs`
//! holds the model to a sample of it.

use crate::ir::{Netlist, NodeId, Op, Trace};
use hwmodel::datapath::{CmpOp, Datapath, InputSource, Quantizer, Table};
use hwmodel::fixed::{Format, Overflow, Quant};
use hwmodel::Unit;
use std::sync::Arc;

/// Clock-to-Q of the library's DFF: every register-launched path starts this late, and a
/// stage's delay is this plus its logic.
pub const CLK_TO_Q_PS: f64 = 60.0;

/// The model's stated tolerance: ABC's figure for a path may exceed the model's by this
/// fraction before a clock target counts as missed.
pub const TOLERANCE: f64 = 0.15;

fn lg(w: u32) -> f64 {
    (w.max(2) as f64).log2()
}

/// Linear interpolation in a table of (x, y) points, extended by the end segments' slopes.
fn interpolate(points: &[(f64, f64)], x: f64) -> f64 {
    let seg = points
        .windows(2)
        .find(|p| x <= p[1].0)
        .unwrap_or(&points[points.len() - 2..]);
    let ((x0, y0), (x1, y1)) = (seg[0], seg[1]);
    y0 + (y1 - y0) * (x - x0) / (x1 - x0)
}

/// Yosys builds `$add`/`$sub` as ripple-carry chains: ABC times them at 24 ps a bit.
const CARRY_PS_PER_BIT: f64 = 24.0;

/// A carry chain over `bits` result bits.
fn carry(bits: u32) -> f64 {
    CARRY_PS_PER_BIT * bits.max(1) as f64
}

/// Multiplier delay against the sum of the operand widths, measured (signed and mixed
/// operands fall on one curve within about 10%).
const MUL_PS: [(f64, f64); 7] = [
    (2.0, 40.0),
    (8.0, 284.0),
    (16.0, 574.0),
    (24.0, 720.0),
    (32.0, 968.0),
    (40.0, 1104.0),
    (48.0, 1260.0),
];

/// Critical-path delay of node `id` alone, in ps. Wiring ops (inputs, constants, scale,
/// slice) cost nothing.
pub fn op_delay_ps(net: &Netlist, id: NodeId) -> f64 {
    let n = &net.nodes[id];
    let w = n.fmt.width();
    let fmt = |x: NodeId| net.nodes[x].fmt;
    match n.op {
        Op::Input(_) | Op::Const(_) | Op::Scale(_) | Op::Slice(..) => 0.0,
        Op::Add(a, b) | Op::Sub(a, b) => {
            // The bits below the finer operand's overlap pass through without a carry.
            let through = (fmt(a).frac() - fmt(b).frac()).unsigned_abs();
            let sub = matches!(n.op, Op::Sub(..)) as u32;
            carry(w.saturating_sub(through) + sub) - 8.0 * sub as f64
        }
        Op::Neg(_) => carry(w + 1) - 8.0,
        Op::Mul(a, b) => {
            let (wa, wb) = (fmt(a).width(), fmt(b).width());
            if wa.min(wb) <= 1 {
                return 30.0;
            }
            interpolate(&MUL_PS, (wa + wb) as f64)
        }
        Op::Requant(a, q) => requant_ps(fmt(a), q),
        Op::Lzc(a) => 10.0 + 12.0 * fmt(a).width() as f64,
        Op::Shl(_, s) | Op::Shr(_, s) => 6.0 + 38.0 * fmt(s).width() as f64,
        Op::Cmp(_, a, b) => {
            let c = Format::common(fmt(a), fmt(b))
                .map(|f| f.width())
                .unwrap_or(w);
            20.0 + 42.0 * lg(c)
        }
        Op::Select(..) => 38.0,
        Op::Lut(a, _) => 28.0 * fmt(a).width() as f64 - 8.0,
    }
}

/// Requantization: the rounding increment ripples over the kept bits, then saturation
/// muxes each bit on the overflow flags.
fn requant_ps(fa: Format, q: Quantizer) -> f64 {
    let to = q.fmt;
    let d = to.frac() - fa.frac();
    let s = (-d).max(0) as u32;
    let rounds = s > 0 && q.quant != Quant::Trn;
    let wr = if d >= 0 {
        fa.width() + d as u32
    } else {
        fa.width().max(s + 1) - s + rounds as u32
    };
    let rf = Format {
        signed: fa.signed,
        width: wr as u8,
        frac: 0,
    };
    let fits = rf.min_raw() >= to.min_raw()
        && rf.max_raw() <= to.max_raw()
        && q.overflow != Overflow::SatSym;
    let saturates = !fits && q.overflow != Overflow::Wrap;
    let mut t = if saturates { 34.0 } else { 0.0 };
    if rounds {
        t += 26.0 + 13.0 * to.width() as f64;
        // Modes that read the sticky bit OR the dropped bits before the increment.
        let sticky = !matches!(q.quant, Quant::Rnd | Quant::Trn);
        if sticky && s > 8 {
            t += 8.0 * (s - 8) as f64;
        }
    } else if saturates {
        t += 26.0;
    }
    t
}

/// One calibration case: a named op alone in a unit.
pub struct Case {
    pub name: String,
    pub net: Netlist,
}

/// Trace a unit of one block that holds `f`'s ops, reading its inputs as ports.
fn one_op(
    name: String,
    ins: &[Format],
    f: impl FnOnce(&mut Trace, &[crate::ir::TraceSig]) -> crate::ir::TraceSig,
) -> Case {
    let mut t = Trace::new(Unit::Phong);
    let sigs: Vec<_> = ins
        .iter()
        .enumerate()
        .map(|(k, &fmt)| t.input(format_args!("in{k}"), fmt))
        .collect();
    t.enter("calibration");
    t.enter("op");
    let y = f(&mut t, &sigs);
    t.leave();
    t.leave();
    t.output("y", &y);
    Case {
        name,
        net: t.finish(),
    }
}

/// The calibration set: each op kind over the widths the shipped configs use.
pub fn calibration_cases() -> Vec<Case> {
    let mut v = Vec::new();
    let s = |w: u32, f: i32| Format::signed(w, f);
    let u = |w: u32, f: i32| Format::unsigned(w, f);
    for w in [4u32, 8, 12, 16, 24, 32] {
        v.push(one_op(format!("add s{w}+s{w}"), &[s(w, 0), s(w, 0)], |t, i| {
            t.add(&i[0], &i[1])
        }));
        v.push(one_op(format!("sub u{w}-u{w}"), &[u(w, 0), u(w, 0)], |t, i| {
            t.sub(&i[0], &i[1])
        }));
        v.push(one_op(format!("cmp s{w}<s{w}"), &[s(w, 0), s(w, 0)], |t, i| {
            t.cmp(CmpOp::Lt, &i[0], &i[1])
        }));
        v.push(one_op(format!("select {w}"), &[u(1, 0), s(w, 0), s(w, 0)], |t, i| {
            t.select(&i[0], &i[1], &i[2])
        }));
        v.push(one_op(format!("lzc u{w}"), &[u(w, 0)], |t, i| t.lzc(&i[0])));
    }
    for w in [4u32, 8, 12, 16, 20, 24] {
        v.push(one_op(format!("mul s{w}*s{w}"), &[s(w, 0), s(w, 0)], |t, i| {
            t.mul(&i[0], &i[1])
        }));
    }
    for (a, b) in [(8u32, 16u32), (12, 24), (4, 20), (16, 32)] {
        v.push(one_op(format!("mul u{a}*s{b}"), &[u(a, 0), s(b, 0)], |t, i| {
            t.mul(&i[0], &i[1])
        }));
    }
    for (w, to) in [(16u32, 8u32), (24, 12), (32, 16), (48, 24), (20, 16)] {
        for (quant, overflow) in [
            (Quant::Rnd, Overflow::Sat),
            (Quant::Trn, Overflow::Sat),
            (Quant::Rnd, Overflow::Wrap),
            (Quant::RndConv, Overflow::Sat),
        ] {
            let q = Quantizer::new(s(to, to as i32 - 2), quant, overflow);
            v.push(one_op(
                format!(
                    "requant s{w}.{} -> s{to}.{} {}/{}",
                    w - 4,
                    to - 2,
                    quant.name(),
                    overflow.name()
                ),
                &[s(w, w as i32 - 4)],
                move |t, i| t.requant(&i[0], q),
            ));
        }
    }
    for (w, sb) in [(8u32, 3u32), (16, 4), (24, 5), (32, 5), (48, 6)] {
        v.push(one_op(format!("shl u{w} by u{sb}"), &[u(w, 0), u(sb, 0)], |t, i| {
            t.shl(&i[0], &i[1])
        }));
        v.push(one_op(format!("shr s{w} by u{sb}"), &[s(w, 0), u(sb, 0)], |t, i| {
            t.shr(&i[0], &i[1])
        }));
    }
    for (a, dw) in [(4u32, 12u32), (6, 12), (8, 14), (10, 16)] {
        let table = Arc::new(Table::from_fn(
            &format!("cal{a}"),
            a,
            dw as i32 - 1,
            Quant::Rnd,
            |x| 1.0 / (1.0 + x as f64 / (1u64 << a) as f64).sqrt(),
        ));
        v.push(one_op(format!("lut {a} -> {dw}"), &[u(a, 0)], move |t, i| {
            t.lut(&i[0], &table)
        }));
    }
    v
}
