//! Operators split across register stages: a netlist pass that rewrites every adder,
//! subtractor and multiplier too slow for one stage into narrower pieces that placement
//! can put registers between.
//!
//! - An adder of width `w` becomes a low part of `k` bits, whose carry (or borrow) is a
//!   bit of its own, and a high part that takes it as the carry in: `{x_hi, 1} +
//!   {y_hi, c}` drops its low bit and leaves `x_hi + y_hi + c` in one carry chain. The
//!   result is `{hi, lo}`. The high part is split again if it is still too slow.
//! - A multiplier splits the operand whose split leaves the faster pieces, into halves:
//!   `a · b = a · b_hi · 2^k + a · b_lo`, the low half read unsigned and the high half
//!   with `b`'s sign. The partial products are split again while too slow, and their
//!   sum is an adder that is split in its turn.
//!
//! Every piece is exact: the pass changes no value, bit for bit. Nothing else is split,
//! so the slowest op that is not an adder or a multiplier, or the narrowest pieces
//! ([`MIN_ADD_BITS`], [`MIN_MUL_BITS`]), set the fastest clock a config can meet.
//!
//! A piece is too slow when its delay alone, its operands launched by registers, passes
//! the stage budget: the same test placement uses, so a config that needed no split is
//! left exactly as it was.

use crate::delay::{latest, profile, Calibration};
use hwmodel::datapath::Quantizer;
use hwmodel::fixed::{Format, Overflow, Quant};
use ir::{Netlist, Node, NodeId, Op};

/// The narrowest low part an adder is cut into.
pub const MIN_ADD_BITS: u32 = 4;
/// The narrowest operand a multiplier is cut into.
pub const MIN_MUL_BITS: u32 = 2;

/// What [`split`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Splits {
    /// Adders and subtractors of the input netlist that were split.
    pub adders: usize,
    /// Multipliers of the input netlist that were split.
    pub multipliers: usize,
}

impl Splits {
    pub fn any(&self) -> bool {
        self.adders + self.multipliers > 0
    }
}

/// `net` with every adder, subtractor and multiplier whose delay alone passes `budget_ps`
/// cut into pieces that fit it, or into the narrowest pieces ([`MIN_ADD_BITS`],
/// [`MIN_MUL_BITS`]) where none does: then the slowest op of the result is the floor.
/// Ports, blocks, labels, port names and observed nodes are kept; the outputs and every
/// other node read the same values.
pub fn split(net: &Netlist, budget_ps: f64, cal: &Calibration) -> (Netlist, Splits) {
    let mut b = Builder {
        out: Netlist {
            nodes: Vec::with_capacity(net.nodes.len()),
            ..net.clone()
        },
        budget_ps,
        cal,
        block: 0,
    };
    let mut map: Vec<NodeId> = Vec::with_capacity(net.nodes.len());
    let mut splits = Splits::default();
    for node in &net.nodes {
        let m = |x: NodeId| map[x];
        let op = match node.op {
            Op::Add(x, y) => Op::Add(m(x), m(y)),
            Op::Sub(x, y) => Op::Sub(m(x), m(y)),
            Op::Mul(x, y) => Op::Mul(m(x), m(y)),
            Op::Neg(x) => Op::Neg(m(x)),
            Op::Requant(x, q) => Op::Requant(m(x), q),
            Op::Scale(x) => Op::Scale(m(x)),
            Op::Lzc(x) => Op::Lzc(m(x)),
            Op::Shl(x, y) => Op::Shl(m(x), m(y)),
            Op::Shr(x, y) => Op::Shr(m(x), m(y)),
            Op::Slice(x, hi, lo) => Op::Slice(m(x), hi, lo),
            Op::Concat(x, y) => Op::Concat(m(x), m(y)),
            Op::Cmp(c, x, y) => Op::Cmp(c, m(x), m(y)),
            Op::Select(c, t, f) => Op::Select(m(c), m(t), m(f)),
            Op::Lut(x, t) => Op::Lut(m(x), t),
            ref op @ (Op::Input(_) | Op::Const(_)) => op.clone(),
        };
        b.block = node.block;
        let before = b.out.nodes.len();
        let id = b.op(op, node.fmt);
        if b.out.nodes.len() > before + 1 {
            match node.op {
                Op::Mul(..) => splits.multipliers += 1,
                _ => splits.adders += 1,
            }
        }
        let n = &mut b.out.nodes[id];
        if node.label.is_some() {
            n.label = node.label.clone();
        }
        if node.key.is_some() {
            n.key = node.key;
        }
        map.push(id);
    }
    let mut out = b.out;
    for (_, id) in out.outputs.iter_mut() {
        *id = map[*id];
    }
    for (_, id) in out.observed.iter_mut() {
        *id = map[*id];
    }
    out.port_names = out
        .port_names
        .into_iter()
        .map(|((blk, id), name)| ((blk, map[id]), name))
        .collect();
    (out, splits)
}

struct Builder<'a> {
    out: Netlist,
    budget_ps: f64,
    cal: &'a Calibration,
    /// The block new nodes belong to: the split op's.
    block: usize,
}

impl Builder<'_> {
    fn push(&mut self, op: Op, fmt: Format) -> NodeId {
        self.out.nodes.push(Node {
            op,
            fmt,
            block: self.block,
            label: None,
            key: None,
        });
        self.out.nodes.len() - 1
    }

    /// The delay of node `id` alone, its operands launched by registers.
    fn alone_ps(&self, id: NodeId) -> f64 {
        let ops: Vec<Vec<f64>> = self.out.nodes[id]
            .op
            .operands()
            .iter()
            .map(|&o| vec![self.cal.clk_to_q_ps; self.out.nodes[o].fmt.width() as usize])
            .collect();
        let refs: Vec<&[f64]> = ops.iter().map(|p| p.as_slice()).collect();
        latest(&profile(&self.out, id, &refs, self.cal))
    }

    /// Whether `op` of format `fmt` fits the budget alone (tried, then taken back).
    fn fits(&mut self, op: Op, fmt: Format) -> bool {
        let id = self.push(op, fmt);
        let ok = self.alone_ps(id) <= self.budget_ps;
        self.out.nodes.pop();
        ok
    }

    /// `op`, split if it is an adder or a multiplier too slow for the budget.
    fn op(&mut self, op: Op, fmt: Format) -> NodeId {
        let cut = match op {
            Op::Add(x, y) | Op::Sub(x, y) if !self.fits(op.clone(), fmt) => {
                self.adder(x, y, matches!(op, Op::Sub(..)), fmt)
            }
            Op::Mul(x, y) if !self.fits(op.clone(), fmt) => self.multiplier(x, y, fmt),
            _ => None,
        };
        cut.unwrap_or_else(|| self.push(op, fmt))
    }

    fn fmt(&self, id: NodeId) -> Format {
        self.out.nodes[id].fmt
    }

    /// `x` as a value of `w` bits at binary point `frac`, with its own signedness (the
    /// requantization is wiring: the binary point moves right, the width does not drop).
    fn aligned(&mut self, x: NodeId, w: u32, frac: i32) -> NodeId {
        let f = self.fmt(x);
        let to = Format::new(f.signed, w as i64, frac as i64, "split").expect("a valid format");
        if f == to {
            return x;
        }
        self.push(
            Op::Requant(x, Quantizer::new(to, Quant::Trn, Overflow::Wrap)),
            to,
        )
    }

    fn slice(&mut self, x: NodeId, hi: u32, lo: u32, frac: i32) -> NodeId {
        self.push(Op::Slice(x, hi, lo), Format::unsigned(hi - lo + 1, frac))
    }

    fn concat(&mut self, hi: NodeId, lo: NodeId, fmt: Format) -> NodeId {
        self.push(Op::Concat(hi, lo), fmt)
    }

    /// `x ± y` in `fmt` as a `k`-bit low part and the rest, or `None` where the adder is
    /// too narrow to cut ([`MIN_ADD_BITS`] and a bit above it).
    fn adder(&mut self, x: NodeId, y: NodeId, sub: bool, fmt: Format) -> Option<NodeId> {
        let w = fmt.width();
        if w <= MIN_ADD_BITS + 1 {
            return None;
        }
        let frac = fmt.frac();
        let low_fmt = |k: u32| {
            if sub {
                Format::signed(k + 1, 0)
            } else {
                Format::unsigned(k + 1, 0)
            }
        };
        let (xa, ya) = (self.aligned(x, w, frac), self.aligned(y, w, frac));
        // The widest low part that fits alone; the narrowest allowed where none does,
        // so that the pieces reach their floor and a refusal can name it.
        let lo_op = |b: &mut Self, k: u32| {
            let xl = b.slice(xa, k - 1, 0, 0);
            let yl = b.slice(ya, k - 1, 0, 0);
            if sub {
                Op::Sub(xl, yl)
            } else {
                Op::Add(xl, yl)
            }
        };
        let mark = self.out.nodes.len();
        let fits = |b: &mut Self, k: u32| {
            let op = lo_op(b, k);
            let ok = b.fits(op, low_fmt(k));
            b.out.nodes.truncate(mark);
            ok
        };
        // Bisection: a narrower low part is never slower.
        let (mut lo, mut hi) = (MIN_ADD_BITS, w - 1);
        if fits(self, hi) {
            lo = hi;
        }
        while lo < hi {
            let mid = (lo + hi).div_ceil(2);
            if fits(self, mid) {
                lo = mid;
            } else {
                hi = mid - 1;
            }
        }
        let k = lo;
        let op = lo_op(self, k);
        let lo = self.push(op, low_fmt(k));
        let carry = self.slice(lo, k, k, 0);
        // `{x_hi, 1} + {y_hi, c}` or `{x_hi, 0} − {y_hi, b}`: the carry (borrow) in as
        // the low bit of a chain one bit wider, that bit then dropped.
        let hw = w - k;
        let part = |b: &mut Self, v: NodeId| {
            let s = b.fmt(v).signed;
            let bits = b.slice(v, w - 1, k, 0);
            (
                bits,
                Format::new(s, hw as i64 + 1, 0, "split").expect("a valid format"),
            )
        };
        let (xh, xf) = part(self, xa);
        let (yh, yf) = part(self, ya);
        let one = self.push(Op::Const(!sub as i128), Format::unsigned(1, 0));
        let xc = self.concat(xh, one, xf);
        let yc = self.concat(yh, carry, yf);
        let (hop, hfmt) = if sub {
            (Op::Sub(xc, yc), Format::of_difference(xf, yf))
        } else {
            (Op::Add(xc, yc), Format::of_sum(xf, yf))
        };
        let hfmt = hfmt.expect("the high part's format");
        let high = self.op(hop, hfmt);
        let hi = self.slice(high, hw, 1, 0);
        let lo_bits = self.slice(lo, k - 1, 0, 0);
        Some(self.concat(hi, lo_bits, fmt))
    }

    /// `x · y` in `fmt` as two partial products and their sum, or `None` where both
    /// operands are at most [`MIN_MUL_BITS`] wide.
    fn multiplier(&mut self, x: NodeId, y: NodeId, fmt: Format) -> Option<NodeId> {
        // Split the operand whose halves give the faster partial product.
        let mut best: Option<(f64, bool)> = None;
        for cut_y in [true, false] {
            let (a, b) = if cut_y { (x, y) } else { (y, x) };
            let wb = self.fmt(b).width();
            if wb <= MIN_MUL_BITS {
                continue;
            }
            let mark = self.out.nodes.len();
            let (hi, _) = self.halves(b);
            let pf = Format::of_product(self.fmt(a), self.fmt(hi)).expect("a product format");
            let p = self.push(Op::Mul(a, hi), pf);
            let d = self.alone_ps(p);
            self.out.nodes.truncate(mark);
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, cut_y));
            }
        }
        let (_, cut_y) = best?;
        let (a, b) = if cut_y { (x, y) } else { (y, x) };
        let (hi, lo) = self.halves(b);
        let fa = self.fmt(a);
        let ph = Format::of_product(fa, self.fmt(hi)).expect("a product format");
        let pl = Format::of_product(fa, self.fmt(lo)).expect("a product format");
        let p_hi = self.op(Op::Mul(a, hi), ph);
        let p_lo = self.op(Op::Mul(a, lo), pl);
        Some(self.op(Op::Add(p_hi, p_lo), fmt))
    }

    /// `b` as its high half (with `b`'s sign, binary point `k` bits coarser) and its low
    /// half (unsigned), so that `b = hi + lo` exactly.
    fn halves(&mut self, b: NodeId) -> (NodeId, NodeId) {
        let f = self.fmt(b);
        let w = f.width();
        let k = w / 2;
        let lo = self.slice(b, k - 1, 0, f.frac());
        let hf = Format::new(
            f.signed,
            (w - k) as i64,
            (f.frac() - k as i32) as i64,
            "split",
        )
        .expect("a valid format");
        let bits = self.slice(b, w - 1, k, hf.frac());
        let hi = if f.signed {
            self.push(
                Op::Requant(bits, Quantizer::new(hf, Quant::Trn, Overflow::Wrap)),
                hf,
            )
        } else {
            bits
        };
        (hi, lo)
    }
}

#[cfg(test)]
mod tests {
    use super::{split, MIN_ADD_BITS};
    use crate::delay::Calibration;
    use ir::compiled::Compiled;
    use ir::{Netlist, Op};

    fn config(name: &str) -> hwmodel::Resolved {
        let text = hwmodel::config::built_in(name).expect("a built-in config");
        hwmodel::config::parse(text, name, name).expect("it parses")
    }

    /// Every port at its extremes, then random codes.
    fn rows(net: &Netlist, n: usize, seed: u64) -> Vec<Vec<i128>> {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let extremes = [true, false].map(|hi| {
            net.inputs
                .iter()
                .map(|(_, f)| if hi { f.max_raw() } else { f.min_raw() })
                .collect::<Vec<i128>>()
        });
        let random = (0..n).map(|_| {
            net.inputs
                .iter()
                .map(|(_, f)| rng.gen_range(f.min_raw()..=f.max_raw()))
                .collect()
        });
        extremes.into_iter().chain(random).collect()
    }

    /// `BUMPMUX_SEED` replays a run; otherwise each run draws other codes.
    fn seed() -> u64 {
        std::env::var("BUMPMUX_SEED")
            .ok()
            .and_then(|s| s.trim().parse().ok())
            .unwrap_or_else(rand::random)
    }

    /// The split netlist's reading equals the traced one's on every output, bit for bit,
    /// at budgets from the narrowest pieces up, on every shipped config and unit.
    #[test]
    fn splitting_changes_no_value() {
        let cal = Calibration::built_in();
        let seed = seed();
        for name in ["minimal", "default", "texel8", "wide"] {
            let cfg = config(name);
            for &unit in &cfg.units {
                let net = Netlist::build(&cfg, unit).unwrap();
                let inputs = rows(&net, 3000, seed);
                let want = Compiled::new(&net).eval(&inputs);
                // The narrowest pieces everywhere (budget 0) only on the smallest config:
                // the default's units grow to 0.1M-0.3M nodes there.
                let budgets: &[f64] = if name == "minimal" {
                    &[0.0, 300.0, 600.0, 1000.0]
                } else {
                    &[300.0, 600.0, 1000.0]
                };
                for &budget in budgets {
                    let (cut, splits) = split(&net, budget, &cal);
                    if budget <= 300.0 {
                        assert!(splits.any(), "{name} {unit} at {budget} ps: nothing split");
                        assert!(cut.nodes.iter().any(|n| matches!(n.op, Op::Concat(..))));
                    }
                    assert_eq!(cut.inputs, net.inputs);
                    let names = |n: &Netlist| -> Vec<String> {
                        n.outputs.iter().map(|(s, _)| s.clone()).collect()
                    };
                    assert_eq!(names(&cut), names(&net));
                    let got = Compiled::new(&cut).eval(&inputs);
                    if let Some(k) = (0..want.len()).find(|&k| want[k] != got[k]) {
                        panic!(
                            "{name} {unit} split at {budget} ps: row {k} (inputs {:?}) gives \
                             {:?}, the traced netlist {:?}; replay with BUMPMUX_SEED={seed}",
                            inputs[k], got[k], want[k]
                        );
                    }
                }
            }
        }
    }

    /// At a budget every piece can meet, every adder and multiplier left fits it alone;
    /// where all of them already fit, the pass returns the netlist unchanged.
    #[test]
    fn pieces_fit_the_budget_and_fitting_ops_are_left_alone() {
        let cal = Calibration::built_in();
        let cfg = config("default");
        for &unit in &cfg.units {
            let net = Netlist::build(&cfg, unit).unwrap();
            for budget in [500.0, 700.0] {
                let (cut, _) = split(&net, budget, &cal);
                for (id, n) in cut.nodes.iter().enumerate() {
                    if let Op::Add(..) | Op::Sub(..) | Op::Mul(..) = n.op {
                        let d = crate::delay::op_delay_ps(&cut, id, &cal) + cal.clk_to_q_ps;
                        assert!(
                            d <= budget || n.fmt.width() <= MIN_ADD_BITS + 2,
                            "{unit} at {budget} ps: {} ({}) takes {d:.0} ps",
                            n.op.name(),
                            n.fmt
                        );
                    }
                }
            }
            let (same, splits) = split(&net, 1.0e6, &cal);
            assert!(!splits.any());
            assert_eq!(same.nodes, net.nodes, "{unit}");
        }
    }
}
