//! The third reading: an interpreter of the netlist IR. It evaluates a batch of vectors
//! node by node (each node's loop runs over the batch), with every operation's meaning
//! taken from `hwmodel::fixed`, so it differs from the model only if the IR does.

use crate::ir::{Netlist, Op};
use hwmodel::fixed::{self, Format};

/// A netlist prepared for repeated evaluation.
pub struct Interpreter<'a> {
    net: &'a Netlist,
    vals: Vec<i128>,
    lanes: usize,
}

impl<'a> Interpreter<'a> {
    pub fn new(net: &'a Netlist) -> Self {
        Interpreter {
            net,
            vals: Vec::new(),
            lanes: 0,
        }
    }

    /// Evaluate vectors of raw input codes (port order); returns each vector's outputs.
    pub fn eval(&mut self, vectors: &[Vec<i128>]) -> Vec<Vec<i128>> {
        let b = vectors.len();
        let n = self.net.nodes.len();
        if self.lanes != b {
            self.vals = vec![0; n * b];
            self.lanes = b;
        }
        for (id, node) in self.net.nodes.iter().enumerate() {
            let (done, rest) = self.vals.split_at_mut(id * b);
            let out = &mut rest[..b];
            let col = |x: usize| &done[x * b..x * b + b];
            let fa = |x: usize| self.net.nodes[x].fmt;
            match node.op {
                Op::Input(i) => {
                    for (o, v) in out.iter_mut().zip(vectors) {
                        *o = fixed::wrap(v[i], node.fmt);
                    }
                }
                Op::Const(c) => out.fill(c),
                Op::Add(x, y) | Op::Sub(x, y) => {
                    let (sx, sy) = (shift(fa(x), node.fmt), shift(fa(y), node.fmt));
                    let sub = matches!(node.op, Op::Sub(..));
                    for ((o, a), c) in out.iter_mut().zip(col(x)).zip(col(y)) {
                        *o = if sub {
                            (a << sx) - (c << sy)
                        } else {
                            (a << sx) + (c << sy)
                        };
                    }
                }
                Op::Mul(x, y) => {
                    for ((o, a), c) in out.iter_mut().zip(col(x)).zip(col(y)) {
                        *o = a * c;
                    }
                }
                Op::Neg(x) => {
                    for (o, a) in out.iter_mut().zip(col(x)) {
                        *o = -a;
                    }
                }
                Op::Requant(x, q) => requant_column(out, col(x), fa(x), q),
                Op::Scale(x) => out.copy_from_slice(col(x)),
                Op::Lzc(x) => {
                    let w = fa(x).width();
                    for (o, a) in out.iter_mut().zip(col(x)) {
                        *o = fixed::lzc(*a, w);
                    }
                }
                Op::Shl(x, s) => {
                    for ((o, a), k) in out.iter_mut().zip(col(x)).zip(col(s)) {
                        *o = fixed::shl(*a, *k, node.fmt);
                    }
                }
                Op::Shr(x, s) => {
                    for ((o, a), k) in out.iter_mut().zip(col(x)).zip(col(s)) {
                        *o = fixed::shr(*a, *k);
                    }
                }
                Op::Slice(x, hi, lo) => {
                    let mask = (1i128 << (hi - lo + 1)) - 1;
                    for (o, a) in out.iter_mut().zip(col(x)) {
                        *o = (a >> lo) & mask;
                    }
                }
                Op::Cmp(op, x, y) => {
                    let (f1, f2) = (fa(x), fa(y));
                    for ((o, a), c) in out.iter_mut().zip(col(x)).zip(col(y)) {
                        *o = op.holds(fixed::compare(*a, f1, *c, f2)) as i128;
                    }
                }
                Op::Select(c, t, f) => {
                    for (((o, c), t), f) in out.iter_mut().zip(col(c)).zip(col(t)).zip(col(f)) {
                        *o = if *c != 0 { *t } else { *f };
                    }
                }
                Op::Lut(x, t) => {
                    let table = &self.net.tables[t].values;
                    for (o, a) in out.iter_mut().zip(col(x)) {
                        *o = table[*a as usize];
                    }
                }
            }
        }
        (0..b)
            .map(|lane| {
                self.net
                    .outputs
                    .iter()
                    .map(|&(_, id)| self.vals[id * b + lane])
                    .collect()
            })
            .collect()
    }
}

/// Requantize a column with the shift direction, rounding mode and overflow mode decided
/// once for the column. Same results as `fixed::requantize`, element by element.
fn requant_column(out: &mut [i128], inp: &[i128], from: Format, q: hwmodel::datapath::Quantizer) {
    use hwmodel::fixed::{Overflow, Quant};
    let d = q.fmt.frac() - from.frac();
    // Only right shifts of in-range codes take the fast path; the rest go through the core.
    if d >= 0 || -d >= 120 || from.width() > 120 {
        for (o, a) in out.iter_mut().zip(inp) {
            *o = fixed::requantize(*a, from, q.fmt, q.quant, q.overflow);
        }
        return;
    }
    let s = (-d) as u32;
    let half = 1i128 << (s - 1);
    let mask = (1i128 << s) - 1;
    let round = |a: i128| -> i128 {
        let floor = a >> s;
        let rem = a & mask;
        let up = match q.quant {
            Quant::Trn => false,
            Quant::TrnZero => a < 0 && rem != 0,
            Quant::Rnd => rem >= half,
            Quant::RndZero => rem > half || (rem == half && a < 0),
            Quant::RndInf => rem > half || (rem == half && a >= 0),
            Quant::RndMinInf => rem > half,
            Quant::RndConv => rem > half || (rem == half && floor & 1 == 1),
            Quant::RndConvOdd => rem > half || (rem == half && floor & 1 == 0),
        };
        floor + up as i128
    };
    let (lo, hi) = (q.fmt.min_raw(), q.fmt.max_raw());
    match (q.quant, q.overflow) {
        (Quant::Rnd, Overflow::Sat) => {
            for (o, a) in out.iter_mut().zip(inp) {
                *o = ((a + half) >> s).clamp(lo, hi);
            }
        }
        (Quant::Trn, Overflow::Wrap) => {
            for (o, a) in out.iter_mut().zip(inp) {
                *o = fixed::wrap(a >> s, q.fmt);
            }
        }
        (_, ov) => {
            for (o, a) in out.iter_mut().zip(inp) {
                *o = fixed::overflow(round(*a), q.fmt, ov);
            }
        }
    }
}

/// Left shift that aligns an operand's fraction bits to the result's.
fn shift(from: Format, to: Format) -> u32 {
    (to.frac() - from.frac()) as u32
}
