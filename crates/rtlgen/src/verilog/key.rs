//! Structural keys of printed modules ([`BodyKey`]): what each body is printed from, so
//! that equal blocks share one module without comparing text.

use super::Printer;
use crate::lower::Plan;
use crate::naming::escape;
use crate::rtl::{BodyKey, ChildShape, Dir, NodeShape};
use hwmodel::fixed::Format;
use ir::Op;
use std::sync::Arc;

impl Printer<'_> {
    pub(super) fn rom_key(&self, t: usize) -> BodyKey {
        let table = &self.low.net.tables[t];
        BodyKey::Rom {
            table: table.name.clone(),
            addr_bits: table.addr_bits,
            fmt: table.fmt,
            values: table.values.clone(),
        }
    }

    /// The key of a block's body: everything [`Printer::contents`] and the port list build
    /// from, with children and ROMs by their keys.
    pub(super) fn block_key(
        &self,
        plan: &Plan,
        kind: &str,
        ports: &[(Dir, String, Format)],
    ) -> BodyKey {
        let net = self.low.net;
        let stage = &self.low.sched.stage;
        let names = &plan.names;
        let nodes = plan
            .own
            .iter()
            .map(|&id| {
                let n = &net.nodes[id];
                let st = stage[id];
                NodeShape {
                    name: names[&(id, st)].clone(),
                    op: operands_zeroed(&n.op),
                    fmt: n.fmt,
                    operands: n
                        .op
                        .operands()
                        .into_iter()
                        .map(|a| (names[&self.low.tap(a, st)].clone(), net.nodes[a].fmt))
                        .collect(),
                    chain: (1..=self.low.chain[id])
                        .map(|j| names[&(id, st + j)].clone())
                        .collect(),
                    rom: match n.op {
                        Op::Lut(_, t) => Some(Arc::new(self.rom_key(t))),
                        _ => None,
                    },
                }
            })
            .collect();
        let children = plan
            .children
            .iter()
            .map(|c| ChildShape {
                key: self.keys[c.plan].clone(),
                instance: escape(&net.blocks[c.block].name),
                conns: c
                    .inputs
                    .iter()
                    .chain(&c.outputs)
                    .map(|p| (p.name.clone(), names[&p.tap].clone()))
                    .chain(c.clocked.then(|| ("clk".to_string(), "clk".to_string())))
                    .collect(),
            })
            .collect();
        BodyKey::Block {
            kind: kind.to_string(),
            clocked: plan.clocked,
            ports: ports.to_vec(),
            nodes,
            children,
            locals: names.values().cloned().collect(),
            outputs: plan
                .outputs
                .iter()
                .map(|p| (p.name.clone(), names[&p.tap].clone()))
                .collect(),
        }
    }
}

/// An op with its operands numbered 0: its kind and parameters, for a [`BodyKey`] that
/// names the operands itself.
fn operands_zeroed(op: &Op) -> Op {
    match *op {
        Op::Input(i) => Op::Input(i),
        Op::Const(c) => Op::Const(c),
        Op::Add(..) => Op::Add(0, 0),
        Op::Sub(..) => Op::Sub(0, 0),
        Op::Mul(..) => Op::Mul(0, 0),
        Op::Neg(_) => Op::Neg(0),
        Op::Requant(_, q) => Op::Requant(0, q),
        Op::Scale(_) => Op::Scale(0),
        Op::Lzc(_) => Op::Lzc(0),
        Op::Shl(..) => Op::Shl(0, 0),
        Op::Shr(..) => Op::Shr(0, 0),
        Op::Slice(_, hi, lo) => Op::Slice(0, hi, lo),
        Op::Concat(..) => Op::Concat(0, 0),
        Op::Cmp(c, ..) => Op::Cmp(c, 0, 0),
        Op::Select(..) => Op::Select(0, 0, 0),
        // The table is given by the ROM's own key.
        Op::Lut(..) => Op::Lut(0, 0),
    }
}
