//! An analytic area model in NAND2 gate equivalents (GE), read straight off the netlist IR.
//! It is a cross-check beside Yosys, not a replacement: it knows nothing of logic
//! optimization, so it over-counts operators whose operands are partly constant and
//! under-counts carry-lookahead or wide LUT decoders. `tests/area.rs` asserts that Yosys
//! and this model agree within [`AGREEMENT_FACTOR`] for every block at the default config.
//!
//! Unit costs are built from the cells of `lib/bumpmux_ge.lib` (NanGate-45 X1 areas
//! relative to NAND2_X1), since the library has no multi-output adder cell:
//! - full adder: sum = two XOR2 (4 GE), carry = AOI21 + OAI21-style majority (~2.33 GE);
//! - half adder: XOR2 + AND2;
//! - 2:1 mux: MUX2.

use hwmodel::fixed::{Overflow, Quant};
use ir::{Netlist, NodeId, Op};

/// Yosys and the analytic model agree within this factor, either way, for every block
/// of every unit at `configs/default.toml` (measured: 0.97 to 1.55, the squaring specular
/// power being the one the model under-counts most).
pub const AGREEMENT_FACTOR: f64 = 2.0;

/// The calibration at `configs/texel8.toml`: Yosys GE / analytic GE of every distinct
/// block module, as Yosys 0.23 and `lib/bumpmux_ge.lib` give it (`bumpmux area
/// configs/texel8.toml --format json`). `tests/area.rs` holds each block to its ratio
/// within [`CALIBRATED_BAND`], so a 15% drift of the model, or of synthesis, fails.
pub const TEXEL8_CALIBRATION: &[(&str, f64)] = &[
    ("phong_interpolator", 1.118),
    ("phong_normalizer", 1.203),
    ("phong_dot", 1.219),
    ("phong_specular_power", 1.546),
    ("phong_combine", 0.975),
    ("proposed_texture_filter", 1.169),
    ("proposed_normal_mux", 1.000),
    ("classic_interpolator_1", 1.190),
    ("classic_texture_filter", 1.218),
    ("classic_classic_perturb", 1.197),
    ("classic_normalizer", 1.253),
];

/// How far a block's Yosys / analytic ratio may move from its calibration.
pub const CALIBRATED_BAND: f64 = 0.07;

pub const FULL_ADDER_GE: f64 = 6.33;
pub const HALF_ADDER_GE: f64 = 3.33;
pub const MUX2_GE: f64 = 2.333;
pub const AND2_GE: f64 = 1.333;
pub const INV_GE: f64 = 0.667;
/// A ROM of smooth-function entries, per stored bit after two-level minimization.
/// Calibrated once against Yosys on the rsqrt seed and log/exp tables; the decoder is
/// shared across output bits, so cost grows about linearly in entries × bits.
pub const ROM_GE_PER_BIT: f64 = 0.35;
/// One D flip-flop (NanGate DFF_X1 / NAND2_X1).
pub const DFF_GE: f64 = 4.522 / 0.798;

fn is_const(net: &Netlist, id: NodeId) -> Option<i128> {
    match net.nodes[id].op {
        Op::Const(c) => Some(c),
        _ => None,
    }
}

/// GE of one node. Formulas, with w the result width and a, b the operand widths:
/// - add/sub: w full adders (w half adders against a constant), plus w inverters to
///   negate the subtrahend;
/// - mul: a·b AND2 partial products and (a−1)·b full adders (an array multiplier);
///   by a constant c, (popcount(c) − 1) adders of width a; a squarer costs half;
/// - neg: w inverters and w half adders;
/// - requantize: a w-bit rounding incrementer when bits are dropped with rounding, and
///   w MUX2 plus one gate per dropped integer bit for saturation;
/// - lzc: 3 GE a bit (a priority encoder); shifts: a barrel of w MUX2 per amount bit;
/// - compare: half an adder; select: w MUX2; ROM: entries × bits × [`ROM_GE_PER_BIT`].
pub fn node_ge(net: &Netlist, id: NodeId) -> f64 {
    let n = &net.nodes[id];
    let w = n.fmt.width() as f64;
    let width = |x: NodeId| net.nodes[x].fmt.width() as f64;
    match &n.op {
        Op::Input(_) | Op::Const(_) | Op::Scale(_) | Op::Slice(..) | Op::Concat(..) => 0.0,
        Op::Add(a, b) | Op::Sub(a, b) => {
            let sub = matches!(n.op, Op::Sub(..));
            if is_const(net, *a).is_some() || is_const(net, *b).is_some() {
                w * HALF_ADDER_GE
            } else {
                w * FULL_ADDER_GE + if sub { w * INV_GE } else { 0.0 }
            }
        }
        Op::Mul(a, b) => {
            let (wa, wb) = (width(*a), width(*b));
            match (is_const(net, *a), is_const(net, *b)) {
                (Some(c), _) | (_, Some(c)) => {
                    let other = if is_const(net, *a).is_some() { wb } else { wa };
                    let ones = c.unsigned_abs().count_ones().max(1) as f64;
                    (ones - 1.0) * other * FULL_ADDER_GE
                }
                _ => {
                    let array = wa * wb * AND2_GE + (wa - 1.0).max(0.0) * wb * FULL_ADDER_GE;
                    if a == b {
                        array / 2.0
                    } else {
                        array
                    }
                }
            }
        }
        Op::Neg(_) => w * (INV_GE + HALF_ADDER_GE),
        Op::Requant(a, q) => {
            let from = net.nodes[*a].fmt;
            let dropped_frac = (from.frac() - q.fmt.frac()).max(0);
            let dropped_int = (from.int_bits() - q.fmt.int_bits()).max(0) as f64;
            let round = if dropped_frac > 0 && q.quant != Quant::Trn {
                w * HALF_ADDER_GE
            } else {
                0.0
            };
            let sat = if dropped_int > 0.0 && q.overflow != Overflow::Wrap {
                w * MUX2_GE + dropped_int
            } else {
                0.0
            };
            round + sat
        }
        Op::Lzc(a) => 3.0 * width(*a),
        Op::Shl(_, s) | Op::Shr(_, s) => w * width(*s) * MUX2_GE,
        Op::Cmp(_, a, b) => 0.5 * width(*a).max(width(*b)) * FULL_ADDER_GE,
        Op::Select(..) => w * MUX2_GE,
        Op::Lut(_, t) => {
            let t = &net.tables[*t];
            (t.values.len() as f64) * t.fmt.width() as f64 * ROM_GE_PER_BIT
        }
    }
}

/// Analytic GE of a unit's blocks together (its pipeline registers not counted).
pub fn unit_ge(net: &Netlist) -> f64 {
    block_ge(net).iter().map(|(_, g)| g).sum()
}

/// Analytic GE of a unit with its pipeline registers at the DFF's area.
pub fn pipelined_unit_ge(net: &Netlist, sched: &crate::pipeline::Schedule) -> f64 {
    unit_ge(net) + sched.register_bits(net) as f64 * DFF_GE
}

/// Pipeline register GE inside each top-level block instance, by instance name (the
/// chains of the nodes the block computes).
pub fn block_register_ge(net: &Netlist, sched: &crate::pipeline::Schedule) -> Vec<(String, f64)> {
    let users = crate::pipeline::users(net);
    let scope = net.children(0).first().copied().expect("unit scope");
    net.children(scope)
        .into_iter()
        .map(|c| {
            let bits: u64 = (0..net.nodes.len())
                .filter(|&i| net.within(net.nodes[i].block, c))
                .map(|i| {
                    sched.chain_length(net, &users, i) as u64 * net.nodes[i].fmt.width() as u64
                })
                .sum();
            (net.blocks[c].name.clone(), bits as f64 * DFF_GE)
        })
        .collect()
}

/// Analytic GE of each top-level block instance, by instance name, in port order.
pub fn block_ge(net: &Netlist) -> Vec<(String, f64)> {
    let scope = net.children(0).first().copied().expect("unit scope");
    net.children(scope)
        .into_iter()
        .map(|c| {
            let ge = (0..net.nodes.len())
                .filter(|&i| net.within(net.nodes[i].block, c))
                .map(|i| node_ge(net, i))
                .sum();
            (net.blocks[c].name.clone(), ge)
        })
        .collect()
}
