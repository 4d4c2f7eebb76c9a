//! The third reading: an interpreter of the netlist IR. It evaluates a batch of vectors
//! node by node (each node's loop runs over the batch), with every operation's meaning the
//! one `hwmodel::fixed` defines, so it differs from the model only if the IR does.
//!
//! Formats are resolved once per node, before any vector runs. When every node of a
//! netlist fits 62 bits the lanes are `i64`, otherwise `i128`; the code is generic over the
//! lane type (num-traits), so both widths run the same loops.

use crate::ir::{Netlist, Op};
use hwmodel::datapath::Quantizer;
use hwmodel::fixed::{self, Format, Overflow, Quant};
use num_traits::{PrimInt, Signed};

/// An integer type the interpreter computes in.
pub trait Lane: PrimInt + Signed + Default + std::fmt::Debug {
    const BITS: u32;
    fn narrow(x: i128) -> Self;
    fn wide(self) -> i128;
}

impl Lane for i64 {
    const BITS: u32 = 64;
    #[inline(always)]
    fn narrow(x: i128) -> Self {
        x as i64
    }
    #[inline(always)]
    fn wide(self) -> i128 {
        self as i128
    }
}

impl Lane for i128 {
    const BITS: u32 = 128;
    #[inline(always)]
    fn narrow(x: i128) -> Self {
        x
    }
    #[inline(always)]
    fn wide(self) -> i128 {
        self
    }
}

/// Two's-complement reinterpretation of the low `f.width` bits (as `fixed::wrap`).
#[inline(always)]
fn wrap<T: Lane>(x: T, f: Format) -> T {
    let k = (T::BITS - f.width()) as usize;
    if f.signed {
        (x << k) >> k
    } else {
        x & ((T::one() << f.width() as usize) - T::one())
    }
}

/// Does every value and alignment of this netlist fit `bits`-bit lanes with headroom?
fn fits(net: &Netlist, bits: u32) -> bool {
    let limit = bits - 2;
    net.nodes.iter().all(|n| {
        let own = n.fmt.width() <= limit;
        let extra = match n.op {
            Op::Cmp(_, a, b) => {
                Format::common(net.nodes[a].fmt, net.nodes[b].fmt).is_ok_and(|c| c.width() <= limit)
            }
            Op::Requant(a, q) => {
                let from = net.nodes[a].fmt;
                let d = q.fmt.frac() - from.frac();
                d < 0 || from.width() as i32 + d <= limit as i32
            }
            _ => true,
        };
        own && extra
    })
}

/// A netlist prepared for repeated evaluation.
pub struct Interpreter<'a> {
    net: &'a Netlist,
    narrow: bool,
    v64: Vec<i64>,
    v128: Vec<i128>,
}

impl<'a> Interpreter<'a> {
    pub fn new(net: &'a Netlist) -> Self {
        Interpreter {
            net,
            narrow: fits(net, 64),
            v64: Vec::new(),
            v128: Vec::new(),
        }
    }

    /// The lane width in use (64 or 128 bits).
    pub fn lane_bits(&self) -> u32 {
        if self.narrow {
            64
        } else {
            128
        }
    }

    /// Evaluate vectors of raw input codes (port order); returns each vector's outputs.
    pub fn eval(&mut self, vectors: &[Vec<i128>]) -> Vec<Vec<i128>> {
        if self.narrow {
            run(self.net, vectors, &mut self.v64)
        } else {
            run(self.net, vectors, &mut self.v128)
        }
    }

    /// Evaluate, and widen `ranges` (per node, the smallest and largest raw value) to
    /// cover every value the batch produced. Start from `Ranges::new`.
    pub fn eval_ranges(&mut self, vectors: &[Vec<i128>], ranges: &mut Ranges) {
        if vectors.is_empty() {
            return;
        }
        if self.narrow {
            run(self.net, vectors, &mut self.v64);
            ranges.widen(&self.v64, vectors.len());
        } else {
            run(self.net, vectors, &mut self.v128);
            ranges.widen(&self.v128, vectors.len());
        }
    }
}

/// Per node of a netlist, the smallest and largest raw value seen (None: none yet).
#[derive(Debug, Clone)]
pub struct Ranges(pub Vec<Option<(i128, i128)>>);

impl Ranges {
    pub fn new(net: &Netlist) -> Self {
        Ranges(vec![None; net.nodes.len()])
    }
    fn widen<T: Lane>(&mut self, vals: &[T], batch: usize) {
        for (r, col) in self.0.iter_mut().zip(vals.chunks(batch)) {
            let (lo, hi) = col
                .iter()
                .fold((T::max_value(), T::min_value()), |(a, b), &x| {
                    (if x < a { x } else { a }, if x > b { x } else { b })
                });
            let (lo, hi) = (lo.wide(), hi.wide());
            *r = Some(match *r {
                Some((a, b)) => (a.min(lo), b.max(hi)),
                None => (lo, hi),
            });
        }
    }
}

fn run<T: Lane>(net: &Netlist, vectors: &[Vec<i128>], vals: &mut Vec<T>) -> Vec<Vec<i128>> {
    let b = vectors.len();
    vals.clear();
    vals.resize(net.nodes.len() * b, T::zero());
    for (id, node) in net.nodes.iter().enumerate() {
        let (done, rest) = vals.split_at_mut(id * b);
        let out = &mut rest[..b];
        let col = |x: usize| &done[x * b..x * b + b];
        let fa = |x: usize| net.nodes[x].fmt;
        match node.op {
            Op::Input(i) => {
                for (o, v) in out.iter_mut().zip(vectors) {
                    *o = wrap(T::narrow(v[i]), node.fmt);
                }
            }
            Op::Const(c) => out.fill(T::narrow(c)),
            Op::Add(x, y) | Op::Sub(x, y) => {
                let sx = (node.fmt.frac() - fa(x).frac()) as usize;
                let sy = (node.fmt.frac() - fa(y).frac()) as usize;
                let (a, c) = (col(x), col(y));
                if matches!(node.op, Op::Sub(..)) {
                    for i in 0..b {
                        out[i] = (a[i] << sx) - (c[i] << sy);
                    }
                } else {
                    for i in 0..b {
                        out[i] = (a[i] << sx) + (c[i] << sy);
                    }
                }
            }
            Op::Mul(x, y) => {
                let (a, c) = (col(x), col(y));
                for i in 0..b {
                    out[i] = a[i] * c[i];
                }
            }
            Op::Neg(x) => {
                let a = col(x);
                for i in 0..b {
                    out[i] = -a[i];
                }
            }
            Op::Requant(x, q) => requant_column(out, col(x), fa(x), q),
            Op::Scale(x) => out.copy_from_slice(col(x)),
            Op::Lzc(x) => {
                let w = fa(x).width();
                let a = col(x);
                for i in 0..b {
                    out[i] = if a[i].is_zero() {
                        T::narrow(w as i128)
                    } else {
                        T::narrow((a[i].leading_zeros() - (T::BITS - w)) as i128)
                    };
                }
            }
            Op::Shl(x, s) => {
                let (a, k) = (col(x), col(s));
                let w = T::narrow(node.fmt.width() as i128);
                for i in 0..b {
                    out[i] = if k[i] >= w || k[i] < T::zero() {
                        T::zero()
                    } else {
                        wrap(a[i] << k[i].wide() as usize, node.fmt)
                    };
                }
            }
            Op::Shr(x, s) => {
                let (a, k) = (col(x), col(s));
                let max = (T::BITS - 1) as i128;
                for i in 0..b {
                    out[i] = a[i] >> k[i].wide().clamp(0, max) as usize;
                }
            }
            Op::Slice(x, hi, lo) => {
                let mask = (T::one() << (hi - lo + 1) as usize) - T::one();
                let a = col(x);
                for i in 0..b {
                    out[i] = (a[i] >> lo as usize) & mask;
                }
            }
            Op::Cmp(op, x, y) => {
                let f = fa(x).frac().max(fa(y).frac());
                let (sx, sy) = ((f - fa(x).frac()) as usize, (f - fa(y).frac()) as usize);
                let (a, c) = (col(x), col(y));
                for i in 0..b {
                    let holds = op.holds((a[i] << sx).cmp(&(c[i] << sy)));
                    out[i] = if holds { T::one() } else { T::zero() };
                }
            }
            Op::Select(c, t, f) => {
                let (cc, tt, ff) = (col(c), col(t), col(f));
                for i in 0..b {
                    out[i] = if cc[i].is_zero() { ff[i] } else { tt[i] };
                }
            }
            Op::Lut(x, t) => {
                let table = &net.tables[t].values;
                let a = col(x);
                for i in 0..b {
                    out[i] = T::narrow(table[a[i].wide() as usize]);
                }
            }
        }
    }
    (0..b)
        .map(|lane| {
            net.outputs
                .iter()
                .map(|&(_, id)| vals[id * b + lane].wide())
                .collect()
        })
        .collect()
}

/// Requantize a column with the shift direction, rounding mode and overflow mode decided
/// once for the column. Same results as `fixed::requantize`, element by element.
fn requant_column<T: Lane>(out: &mut [T], inp: &[T], from: Format, q: Quantizer) {
    let d = q.fmt.frac() - from.frac();
    let (lo, hi) = (T::narrow(q.fmt.min_raw()), T::narrow(q.fmt.max_raw()));
    let clamp = |x: T| {
        if x < lo {
            lo
        } else if x > hi {
            hi
        } else {
            x
        }
    };
    if d >= 0 {
        // Exact left shift: `fits` guarantees headroom in T.
        let d = d as usize;
        match q.overflow {
            Overflow::Sat => {
                for (o, a) in out.iter_mut().zip(inp) {
                    *o = clamp(*a << d);
                }
            }
            ov => {
                for (o, a) in out.iter_mut().zip(inp) {
                    *o = T::narrow(fixed::overflow((*a << d).wide(), q.fmt, ov));
                }
            }
        }
        return;
    }
    let s = (-d) as u32;
    if s >= T::BITS - 2 {
        for (o, a) in out.iter_mut().zip(inp) {
            *o = T::narrow(fixed::requantize(
                a.wide(),
                from,
                q.fmt,
                q.quant,
                q.overflow,
            ));
        }
        return;
    }
    let su = s as usize;
    let half = T::one() << (su - 1);
    let mask = (T::one() << su) - T::one();
    match (q.quant, q.overflow) {
        (Quant::Rnd, Overflow::Sat) => {
            for (o, a) in out.iter_mut().zip(inp) {
                *o = clamp((*a + half) >> su);
            }
        }
        (Quant::Trn, Overflow::Sat) => {
            for (o, a) in out.iter_mut().zip(inp) {
                *o = clamp(*a >> su);
            }
        }
        (Quant::Trn, Overflow::Wrap) => {
            for (o, a) in out.iter_mut().zip(inp) {
                *o = wrap(*a >> su, q.fmt);
            }
        }
        (quant, ov) => {
            for (o, a) in out.iter_mut().zip(inp) {
                let a = *a;
                let floor = a >> su;
                let rem = a & mask;
                let neg = a < T::zero();
                let odd = !(floor & T::one()).is_zero();
                let up = match quant {
                    Quant::Trn => false,
                    Quant::TrnZero => neg && !rem.is_zero(),
                    Quant::Rnd => rem >= half,
                    Quant::RndZero => rem > half || (rem == half && neg),
                    Quant::RndInf => rem > half || (rem == half && !neg),
                    Quant::RndMinInf => rem > half,
                    Quant::RndConv => rem > half || (rem == half && odd),
                    Quant::RndConvOdd => rem > half || (rem == half && !odd),
                };
                let r = if up { floor + T::one() } else { floor };
                *o = T::narrow(fixed::overflow(r.wide(), q.fmt, ov));
            }
        }
    }
}
