//! The per-op delay model that register placement reads: the critical-path delay of each
//! IR op, in the cell library's delay unit (ps), as a function of its operand and result
//! widths.
//!
//! The constants are calibrated against Yosys and ABC on `lib/bumpmux_ge.lib`: every
//! case of [`calibration_cases`] is one op alone in a module, synthesized with the same
//! script as the area flow and timed by ABC's `stime`. `docs/delay-model.md` records the
//! calibration (`bumpmux delay-calibration` regenerates it), and `tests/delay_model.rs`
//! holds the model to a sample of it.

use hwmodel::datapath::{CmpOp, Datapath, InputSource, Quantizer, Table};
use hwmodel::fixed::{Format, Overflow, Quant};
use hwmodel::Unit;
use ir::{Netlist, NodeId, Op, Trace};
use std::sync::Arc;

/// The model's fit to one cell library: how much slower (or faster) each class of op is
/// there than in the built-in library the constants below were measured on, and the
/// library's register timing. Placement reads every delay through one of these, so
/// `clock_ps` means picoseconds of the library in use.
///
/// `eda::calibrate` fits one by synthesizing [`calibration_cases`] on a library and timing
/// them with OpenSTA; the built-in library's ships with the binary
/// ([`Calibration::built_in`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Calibration {
    /// The library's name and content hash (`eda::liberty::Liberty::hash`): a calibration
    /// applies to that file only.
    pub library: String,
    pub library_hash: String,
    /// Library ps per model ps, by op class.
    pub scale: Scales,
    /// The DFF's clock-to-Q at the nominal slew and a fan-out-of-four load (ps): every
    /// register-launched path starts this late.
    pub clk_to_q_ps: f64,
    /// The DFF's setup time (ps): a stage must end this much before the clock edge.
    pub setup_ps: f64,
    /// Registers are placed for this fraction less than the clock target: the model's worst
    /// underestimate on the calibration chains. Timing closure raises it where a target
    /// still misses.
    pub guard: f64,
}

/// Library ps per model ps, for each class of op.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Scales {
    /// Adders, subtractors and negation (ripple chains).
    pub add: f64,
    /// Multipliers and squarers.
    pub mul: f64,
    /// Rounding and saturation.
    pub requant: f64,
    pub cmp: f64,
    pub select: f64,
    pub lzc: f64,
    pub shift: f64,
    pub lut: f64,
}

/// The op classes a calibration scales, by name (the keys of [`Scales`]).
pub const CLASSES: [&str; 8] = [
    "add", "mul", "requant", "cmp", "select", "lzc", "shift", "lut",
];

impl Scales {
    pub const ONE: Scales = Scales {
        add: 1.0,
        mul: 1.0,
        requant: 1.0,
        cmp: 1.0,
        select: 1.0,
        lzc: 1.0,
        shift: 1.0,
        lut: 1.0,
    };
    /// The class of an op, by name; `None` for ops that cost no logic.
    pub fn class(op: &Op) -> Option<&'static str> {
        Some(match op {
            Op::Add(..) | Op::Sub(..) | Op::Neg(_) => "add",
            Op::Mul(..) => "mul",
            Op::Requant(..) => "requant",
            Op::Cmp(..) => "cmp",
            Op::Select(..) => "select",
            Op::Lzc(_) => "lzc",
            Op::Shl(..) | Op::Shr(..) => "shift",
            Op::Lut(..) => "lut",
            Op::Input(_) | Op::Const(_) | Op::Scale(_) | Op::Slice(..) | Op::Concat(..) => {
                return None
            }
        })
    }
    pub fn get(&self, class: &str) -> f64 {
        match class {
            "add" => self.add,
            "mul" => self.mul,
            "requant" => self.requant,
            "cmp" => self.cmp,
            "select" => self.select,
            "lzc" => self.lzc,
            "shift" => self.shift,
            "lut" => self.lut,
            _ => 1.0,
        }
    }
    pub fn set(&mut self, class: &str, v: f64) {
        match class {
            "add" => self.add = v,
            "mul" => self.mul = v,
            "requant" => self.requant = v,
            "cmp" => self.cmp = v,
            "select" => self.select = v,
            "lzc" => self.lzc = v,
            "shift" => self.shift = v,
            "lut" => self.lut = v,
            _ => {}
        }
    }
    fn of(&self, op: &Op) -> f64 {
        Self::class(op).map(|c| self.get(c)).unwrap_or(1.0)
    }
}

/// The built-in library's calibration, as `bumpmux calibrate` wrote it.
const BUILT_IN: &str = include_str!("../calibration/bumpmux_ge.json");

impl Calibration {
    /// The calibration of the built-in library (`lib/bumpmux_ge.lib`), shipped with the
    /// binary; a test holds it to that library's hash.
    pub fn built_in() -> Calibration {
        // `bumpmux calibrate --save` writes the whole fit, the calibration under a key.
        #[derive(serde::Deserialize)]
        struct Fit {
            calibration: Calibration,
        }
        serde_json::from_str::<Fit>(BUILT_IN)
            .map(|f| f.calibration)
            .or_else(|_| serde_json::from_str(BUILT_IN))
            .expect("the shipped calibration is valid JSON")
    }
    /// The same calibration with another guard band (timing closure's step).
    pub fn with_guard(&self, guard: f64) -> Calibration {
        Calibration {
            guard,
            ..self.clone()
        }
    }
    /// A stage's budget for the model's logic plus clock-to-Q at `clock_ps`.
    pub fn budget_ps(&self, clock_ps: f64) -> f64 {
        clock_ps * (1.0 - self.guard) - self.setup_ps
    }
    /// The slowest clock the calibration would place a stage of `delay_ps` logic into.
    pub fn clock_for(&self, delay_ps: f64) -> f64 {
        (delay_ps + self.clk_to_q_ps + self.setup_ps) / (1.0 - self.guard)
    }
}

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
const CARRY_PS: f64 = 24.0;
/// A sum bit after its carry; the subtractor's inverted operand costs less at the top.
const SUM_PS: f64 = 24.0;
const DIFF_PS: f64 = 16.0;
/// The rounding increment's chain and the saturation flag-and-mux behind it.
const INC_PS: f64 = 13.0;
const SAT_PS: f64 = 16.0;
const SAT_ONLY_PS: f64 = 60.0;
const MUX_PS: f64 = 38.0;
/// What summing two products costs beyond the later one, measured on a cross-product term
/// (s16.14 · s16.14 − s16.14 · s16.14: 1,162 ps against 968 ps for one product).
const PRODUCT_PAIR_PS: f64 = 110.0;
/// The share of a multiplier's delay that a requantization dropping its low bits hides.
const MUL_REQUANT_OVERLAP: f64 = 0.17;
/// A multiplier's lowest product bit (an AND and a half adder).
const MUL_LSB_PS: f64 = 40.0;

/// Multiplier delay to its top bit: `A(s) + B(s)·l` for the narrower operand's width
/// `s` and the wider's `l` (points (s, A, B), measured; an array's rows for `s`, then the
/// final carry along `l`, which a wider tree shortens).
const MUL_PS: [(f64, f64, f64); 8] = [
    (2.0, 2.0, 24.0),
    (4.0, 165.0, 24.0),
    (6.0, 330.0, 22.8),
    (8.0, 388.0, 23.2),
    (12.0, 610.0, 13.5),
    (16.0, 698.0, 16.9),
    (20.0, 804.0, 15.0),
    (24.0, 942.0, 14.0),
];

/// A squarer (`x·x`) against a multiplier of the same widths: Yosys and ABC fold the
/// symmetric partial products, which pays off at small widths.
const SQUARE_FACTOR: [(f64, f64); 4] = [(6.0, 0.64), (8.0, 0.93), (12.0, 0.98), (16.0, 0.98)];

fn mul_ps(s: u32, l: u32) -> f64 {
    let a: Vec<(f64, f64)> = MUL_PS.iter().map(|&(s, a, _)| (s, a)).collect();
    let b: Vec<(f64, f64)> = MUL_PS.iter().map(|&(s, _, b)| (s, b)).collect();
    let (s, l) = (s as f64, l as f64);
    interpolate(&a, s) + interpolate(&b, s).max(8.0) * l
}

/// Arrival of each bit of a value (ps), least significant first. The model works per
/// bit because ripple chains overlap: an adder fed by a multiplier starts on the
/// product's early low bits, so a path is much shorter than the sum of its ops.
pub type Profile = Vec<f64>;

/// Operand `p` (format `fa`) as the bits of format `to`: below its LSB there is no
/// bit (`None`), above its MSB the sign bit (signed) or a constant zero (unsigned).
fn aligned(p: &[f64], fa: Format, to: Format) -> Vec<Option<f64>> {
    let shift = to.frac() - fa.frac();
    (0..to.width() as i64)
        .map(|i| {
            let j = i - shift as i64;
            if j < 0 {
                None
            } else if (j as usize) < p.len() {
                Some(p[j as usize])
            } else if fa.signed {
                p.last().copied()
            } else {
                None
            }
        })
        .collect()
}

/// The latest bit of a profile.
pub fn latest(p: &[f64]) -> f64 {
    p.iter().copied().fold(0.0, f64::max)
}

/// A ripple chain over `bits`: each output bit after the carry into it, `per_bit` a
/// stage, starting from `carry_in`; bits before the chain starts pass through.
fn ripple(bits: &[Option<f64>], starts: usize, carry_in: f64, per_bit: f64, sum: f64) -> Profile {
    let mut c = carry_in;
    bits.iter()
        .enumerate()
        .map(|(i, &b)| {
            let x = b.unwrap_or(0.0);
            if i < starts {
                return x;
            }
            let t = c.max(x);
            c = t + per_bit;
            t + sum
        })
        .collect()
}

/// The bit arrivals of node `id`'s result in library `cal`, given its operands' (in
/// operand order).
///
/// Every profile below is a max-plus expression of the operands' arrivals and the
/// op's constants, so scaling all of an op's constants by `k` is the same as reading
/// the operands in units of `k` and scaling the result back.
pub fn profile(net: &Netlist, id: NodeId, ops: &[&[f64]], cal: &Calibration) -> Profile {
    let k = cal.scale.of(&net.nodes[id].op);
    if k == 1.0 {
        return model_profile(net, id, ops, cal);
    }
    let scaled: Vec<Vec<f64>> = ops
        .iter()
        .map(|p| p.iter().map(|t| t / k).collect())
        .collect();
    let refs: Vec<&[f64]> = scaled.iter().map(|p| p.as_slice()).collect();
    model_profile(net, id, &refs, cal)
        .into_iter()
        .map(|t| t * k)
        .collect()
}

/// The profile in the built-in library's units.
fn model_profile(net: &Netlist, id: NodeId, ops: &[&[f64]], cal: &Calibration) -> Profile {
    let n = &net.nodes[id];
    let f = n.fmt;
    let w = f.width() as usize;
    let fmt = |x: NodeId| net.nodes[x].fmt;
    let all = |t: f64| vec![t; w];
    let top = |k: usize| ops[k].iter().copied().fold(0.0, f64::max);
    match n.op {
        Op::Input(_) | Op::Const(_) => all(0.0),
        Op::Scale(_) => ops[0].to_vec(),
        Op::Slice(_, hi, lo) => ops[0][lo as usize..=hi as usize].to_vec(),
        Op::Concat(..) => ops[1].iter().chain(ops[0]).copied().collect(),
        Op::Add(a, b) | Op::Sub(a, b) => {
            let (pa, pb) = (aligned(ops[0], fmt(a), f), aligned(ops[1], fmt(b), f));
            let sub = matches!(n.op, Op::Sub(..));
            // Below the other operand's LSB a bit passes through (a subtrahend's starts
            // the borrow chain at once).
            let starts = (0..w)
                .find(|&i| (pa[i].is_some() && pb[i].is_some()) || (sub && pb[i].is_some()))
                .unwrap_or(w);
            let bits: Vec<Option<f64>> = (0..w)
                .map(|i| match (pa[i], pb[i]) {
                    (None, None) => None,
                    (x, y) => Some(x.unwrap_or(0.0).max(y.unwrap_or(0.0))),
                })
                .collect();
            let mut p = ripple(&bits, starts, 0.0, CARRY_PS, SUM_PS);
            // Two products summed: Yosys merges them into one `$macc` whose reduction
            // rows and final adder are slower than a ripple over the products' outputs.
            let is_mul = |x: NodeId| matches!(net.nodes[x].op, Op::Mul(..));
            if is_mul(a) && is_mul(b) {
                p.iter_mut().for_each(|t| *t += PRODUCT_PAIR_PS);
            }
            if sub {
                if let Some(t) = p.last_mut() {
                    *t -= SUM_PS - DIFF_PS;
                }
            }
            p
        }
        Op::Neg(a) => {
            let pa = aligned(ops[0], fmt(a), f);
            let mut p = ripple(&pa, 0, 0.0, CARRY_PS, SUM_PS);
            if let Some(t) = p.last_mut() {
                *t -= SUM_PS - DIFF_PS;
            }
            p
        }
        Op::Mul(a, b) => {
            let (wa, wb) = (fmt(a).width(), fmt(b).width());
            let t0 = top(0).max(top(1));
            if wa.min(wb) <= 1 {
                return all(t0 + 30.0);
            }
            let mut full = mul_ps(wa.min(wb), wa.max(wb));
            if a == b {
                let w = (wa as f64).clamp(SQUARE_FACTOR[0].0, SQUARE_FACTOR[3].0);
                full *= interpolate(&SQUARE_FACTOR, w);
            }
            (0..w)
                .map(|k| t0 + MUL_LSB_PS + (full - MUL_LSB_PS) * (k + 1) as f64 / w as f64)
                .collect()
        }
        Op::Requant(a, q) => {
            // A product whose low bits are rounded away: ABC folds the increment into the
            // multiplier's final adder and restructures it for the top bits alone
            // (measured: u16.14 · u28.28 to u16.14 takes 1,042 ps, the product alone 1,148).
            let drops = q.fmt.frac() < fmt(a).frac();
            if drops && matches!(net.nodes[a].op, Op::Mul(..)) {
                // In model units, as the rest of this profile.
                let early = MUL_REQUANT_OVERLAP * op_delay_ps(net, a, cal) / cal.scale.of(&n.op);
                let p: Vec<f64> = ops[0].iter().map(|t| (t - early).max(0.0)).collect();
                requant_profile(&p, fmt(a), q)
            } else {
                requant_profile(ops[0], fmt(a), q)
            }
        }
        Op::Lzc(a) => all(top(0) + 10.0 + 12.0 * fmt(a).width() as f64),
        Op::Shl(_, s) | Op::Shr(_, s) => {
            all(top(0).max(top(1)) + 6.0 + 38.0 * fmt(s).width() as f64)
        }
        Op::Cmp(_, a, b) => {
            let c = Format::common(fmt(a), fmt(b))
                .map(|f| f.width())
                .unwrap_or(f.width());
            // Against a constant the comparison is a tree over the operand's bits.
            let constant = |x: NodeId| matches!(net.nodes[x].op, Op::Const(_));
            let per_level = if constant(a) || constant(b) {
                20.0
            } else {
                42.0
            };
            all(top(0).max(top(1)) + 20.0 + per_level * lg(c))
        }
        Op::Select(..) => {
            let c = top(0);
            (0..w)
                .map(|i| c.max(ops[1][i]).max(ops[2][i]) + MUX_PS)
                .collect()
        }
        Op::Lut(a, _) => all(top(0) + 28.0 * fmt(a).width() as f64 - 8.0),
    }
}

/// Requantization: the rounding increment ripples up the kept bits from the half (and
/// sticky) bit, then the overflow flag muxes every bit to the bound.
fn requant_profile(pa: &[f64], fa: Format, q: Quantizer) -> Profile {
    let to = q.fmt;
    let w = to.width() as usize;
    let d = to.frac() - fa.frac();
    let s = (-d).max(0) as usize;
    let rounds = s > 0 && q.quant != Quant::Trn;
    // The kept bits, extended to the rounded width.
    let wr = if d >= 0 {
        fa.width() as usize + d as usize
    } else {
        fa.width().max(s as u32 + 1) as usize - s + rounds as usize
    };
    let bit = |j: usize| -> f64 {
        let k = j as i64 - d as i64;
        if k < 0 {
            0.0
        } else if (k as usize) < pa.len() {
            pa[k as usize]
        } else if fa.signed {
            latest(pa[pa.len() - 1..].as_ref())
        } else {
            0.0
        }
    };
    let kept: Vec<Option<f64>> = (0..wr).map(|j| Some(bit(j))).collect();
    let r: Profile = if rounds {
        let half = pa.get(s - 1).copied().unwrap_or(0.0);
        let sticky_modes = !matches!(q.quant, Quant::Rnd | Quant::Trn);
        let inc = if sticky_modes && s > 1 {
            latest(&pa[..s - 1]).max(half) + 8.0 * (s as f64 - 8.0).max(0.0)
        } else {
            half
        };
        // The increment's logic, then its chain up the kept bits.
        ripple(&kept, 0, inc + 2.0 * INC_PS, INC_PS, INC_PS)
    } else {
        kept.iter().map(|b| b.unwrap_or(0.0)).collect()
    };
    let rf = Format {
        signed: fa.signed,
        width: wr as u8,
        frac: 0,
    };
    let fits = rf.min_raw() >= to.min_raw()
        && rf.max_raw() <= to.max_raw()
        && q.overflow != Overflow::SatSym;
    if fits || q.overflow == Overflow::Wrap {
        return (0..w)
            .map(|j| r.get(j).copied().unwrap_or_else(|| latest(&r)))
            .collect();
    }
    // Saturation: the flag reads the carry into the result's top bit and the bits above
    // it, which ABC computes beside the chain; every bit waits for it.
    let low = latest(&r[..w.min(r.len())]);
    let above = latest(
        &kept[w.min(kept.len())..]
            .iter()
            .map(|b| b.unwrap_or(0.0))
            .collect::<Vec<_>>(),
    );
    let t = if rounds {
        low.max(above) + SAT_PS
    } else {
        low.max(above) + SAT_ONLY_PS
    };
    vec![t; w]
}

/// Critical-path delay of node `id` alone, its operands all arriving at 0, in ps of `cal`'s
/// library.
pub fn op_delay_ps(net: &Netlist, id: NodeId, cal: &Calibration) -> f64 {
    let ops: Vec<Vec<f64>> = net.nodes[id]
        .op
        .operands()
        .iter()
        .map(|&o| vec![0.0; net.nodes[o].fmt.width() as usize])
        .collect();
    let refs: Vec<&[f64]> = ops.iter().map(|p| p.as_slice()).collect();
    latest(&profile(net, id, &refs, cal))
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
    f: impl FnOnce(&mut Trace, &[ir::TraceSig]) -> ir::TraceSig,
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
        v.push(one_op(
            format!("add s{w}+s{w}"),
            &[s(w, 0), s(w, 0)],
            |t, i| t.add(&i[0], &i[1]),
        ));
        v.push(one_op(
            format!("sub u{w}-u{w}"),
            &[u(w, 0), u(w, 0)],
            |t, i| t.sub(&i[0], &i[1]),
        ));
        v.push(one_op(
            format!("cmp s{w}<s{w}"),
            &[s(w, 0), s(w, 0)],
            |t, i| t.cmp(CmpOp::Lt, &i[0], &i[1]),
        ));
        v.push(one_op(
            format!("select {w}"),
            &[u(1, 0), s(w, 0), s(w, 0)],
            |t, i| t.select(&i[0], &i[1], &i[2]),
        ));
        v.push(one_op(format!("lzc u{w}"), &[u(w, 0)], |t, i| t.lzc(&i[0])));
    }
    for w in [4u32, 8, 12, 16, 20, 24] {
        v.push(one_op(
            format!("mul s{w}*s{w}"),
            &[s(w, 0), s(w, 0)],
            |t, i| t.mul(&i[0], &i[1]),
        ));
    }
    for w in [6u32, 8, 12, 16] {
        v.push(one_op(format!("square u{w}"), &[u(w, 0)], |t, i| {
            t.mul(&i[0], &i[0])
        }));
    }
    for (a, b) in [
        (8u32, 16u32),
        (12, 24),
        (4, 20),
        (16, 32),
        (3, 9),
        (4, 10),
        (4, 16),
        (6, 12),
        (2, 12),
        (6, 24),
    ] {
        v.push(one_op(
            format!("mul u{a}*s{b}"),
            &[u(a, 0), s(b, 0)],
            |t, i| t.mul(&i[0], &i[1]),
        ));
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
        v.push(one_op(
            format!("shl u{w} by u{sb}"),
            &[u(w, 0), u(sb, 0)],
            |t, i| t.shl(&i[0], &i[1]),
        ));
        v.push(one_op(
            format!("shr s{w} by u{sb}"),
            &[s(w, 0), u(sb, 0)],
            |t, i| t.shr(&i[0], &i[1]),
        ));
    }
    for (a, dw) in [(4u32, 12u32), (6, 12), (8, 14), (10, 16)] {
        let table = Arc::new(Table::from_fn(
            &format!("cal{a}"),
            a,
            dw as i32 - 1,
            Quant::Rnd,
            |x| 1.0 / (1.0 + x as f64 / (1u64 << a) as f64).sqrt(),
        ));
        v.push(one_op(
            format!("lut {a} -> {dw}"),
            &[u(a, 0)],
            move |t, i| t.lut(&i[0], &table),
        ));
    }
    v
}

/// One calibration measurement: the model's delay of a case against the timer's.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Measured {
    pub name: String,
    /// The op class the case calibrates (a chain: `None`).
    pub class: Option<String>,
    pub model_ps: f64,
    /// The timer's delay (OpenSTA's arrival, or ABC's `stime`), ps.
    pub timed_ps: f64,
}

impl Measured {
    pub fn ratio(&self) -> f64 {
        self.model_ps / self.timed_ps.max(1e-9)
    }
}

/// The class a case calibrates: the class of its one costly op.
pub fn case_class(c: &Case) -> Option<&'static str> {
    let classes: std::collections::BTreeSet<_> = c
        .net
        .nodes
        .iter()
        .filter_map(|n| Scales::class(&n.op))
        .collect();
    (classes.len() == 1).then(|| *classes.iter().next().expect("one class"))
}

/// Ops in the chains the blocks are made of, timed together: what the model's
/// composition (bit arrivals, the rounding that folds into a product) is held to.
pub fn chain_cases() -> Vec<Case> {
    let u = |w: u32, f: i32| Format::unsigned(w, f);
    let s = |w: u32, f: i32| Format::signed(w, f);
    let rnd = |f: Format| Quantizer::new(f, Quant::Rnd, Overflow::Sat);
    vec![
        one_op("u6.5 squared, rounded".into(), &[u(6, 5)], move |t, i| {
            let m = t.mul(&i[0], &i[0]);
            t.requant(&m, rnd(u(6, 5)))
        }),
        one_op("three squarings of u6.5".into(), &[u(6, 5)], move |t, i| {
            let mut x = i[0];
            for _ in 0..3 {
                let m = t.mul(&x, &x);
                x = t.requant(&m, rnd(u(6, 5)));
            }
            x
        }),
        one_op(
            "u16.14 * u28.28, rounded".into(),
            &[u(16, 14), u(28, 28)],
            move |t, i| {
                let m = t.mul(&i[0], &i[1]);
                t.requant(&m, rnd(u(16, 14)))
            },
        ),
        one_op(
            "dot3 s14.12, rounded".into(),
            &[s(14, 12); 6],
            move |t, i| {
                let a = t.mul(&i[0], &i[1]);
                let b = t.mul(&i[2], &i[3]);
                let c = t.mul(&i[4], &i[5]);
                let s1 = t.add(&a, &b);
                let s2 = t.add(&s1, &c);
                t.requant(&s2, rnd(s(15, 14)))
            },
        ),
        one_op(
            "lerp u8.8 by u6.6".into(),
            &[u(8, 8), u(8, 8), u(6, 6)],
            move |t, i| {
                let d = t.sub(&i[1], &i[0]);
                let m = t.mul(&i[2], &d);
                let r = t.add(&i[0], &m);
                t.requant(&r, rnd(s(10, 8)))
            },
        ),
        one_op("cross term s16.14".into(), &[s(16, 14); 4], move |t, i| {
            let p = t.mul(&i[0], &i[1]);
            let m = t.mul(&i[2], &i[3]);
            let d = t.sub(&p, &m);
            t.requant(&d, rnd(s(20, 14)))
        }),
    ]
}
