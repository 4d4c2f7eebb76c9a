//! ir: the netlist IR and its compiled reading, the bottom of bumpmux's RTL flow. `scene`
//! and `fuzzing` need only this crate (no printer, no tool drivers).
//!
//! The netlist IR: one node per datapath operation, each with its result format and the
//! block instance it belongs to. Built by running the model's generic datapath with the
//! graph-building [`Trace`] reading, so the netlist is the model's own code.

pub mod compiled;

use hwmodel::datapath::{CmpOp, Datapath, InputSource, Quantizer, Table};
use hwmodel::fixed::Format;
use hwmodel::Error;
use hwmodel::{units, Resolved, Unit};
use std::collections::BTreeMap;
use std::sync::Arc;

pub type NodeId = usize;

#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Op {
    /// Input port `index` (in port order).
    Input(usize),
    Const(i128),
    Add(NodeId, NodeId),
    Sub(NodeId, NodeId),
    Mul(NodeId, NodeId),
    Neg(NodeId),
    Requant(NodeId, Quantizer),
    /// Same raw bits, binary point moved.
    Scale(NodeId),
    Lzc(NodeId),
    Shl(NodeId, NodeId),
    Shr(NodeId, NodeId),
    Slice(NodeId, u32, u32),
    /// The bits of the first operand above those of the second, read in the node's
    /// format (whose width is the sum of theirs). Only the split of a wide operator
    /// across register stages makes one ([`Netlist`] passes, never the datapath).
    Concat(NodeId, NodeId),
    Cmp(CmpOp, NodeId, NodeId),
    Select(NodeId, NodeId, NodeId),
    /// ROM lookup in `Netlist::tables[table]`.
    Lut(NodeId, usize),
}

impl Op {
    pub fn operands(&self) -> Vec<NodeId> {
        match *self {
            Op::Input(_) | Op::Const(_) => vec![],
            Op::Neg(a)
            | Op::Requant(a, _)
            | Op::Scale(a)
            | Op::Lzc(a)
            | Op::Slice(a, _, _)
            | Op::Lut(a, _) => vec![a],
            Op::Add(a, b)
            | Op::Sub(a, b)
            | Op::Mul(a, b)
            | Op::Concat(a, b)
            | Op::Shl(a, b)
            | Op::Shr(a, b)
            | Op::Cmp(_, a, b) => {
                vec![a, b]
            }
            Op::Select(c, t, f) => vec![c, t, f],
        }
    }
    pub fn name(&self) -> &'static str {
        match self {
            Op::Input(_) => "input",
            Op::Const(_) => "const",
            Op::Add(..) => "add",
            Op::Sub(..) => "sub",
            Op::Mul(..) => "mul",
            Op::Neg(..) => "neg",
            Op::Requant(..) => "requant",
            Op::Scale(..) => "scale",
            Op::Lzc(..) => "lzc",
            Op::Shl(..) => "shl",
            Op::Shr(..) => "shr",
            Op::Slice(..) => "slice",
            Op::Concat(..) => "concat",
            Op::Cmp(..) => "cmp",
            Op::Select(..) => "select",
            Op::Lut(..) => "lut",
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    pub op: Op,
    pub fmt: Format,
    /// Index into `Netlist::blocks`.
    pub block: usize,
    pub label: Option<String>,
    /// The config knob whose format this node is ([`hwmodel::config::KNOBS`]): set on
    /// requantizations, tables and input ports that carry one.
    pub key: Option<&'static str>,
}

/// A block instance: `kind` is the block's name (`normalizer`), `name` its instance name
/// among its siblings (`normalizer_2`).
#[derive(Debug, Clone, PartialEq)]
pub struct Block {
    pub kind: &'static str,
    pub name: String,
    pub parent: Option<usize>,
}

#[derive(Debug, Clone)]
pub struct Netlist {
    pub unit: Unit,
    pub nodes: Vec<Node>,
    pub inputs: Vec<(String, Format)>,
    pub outputs: Vec<(String, NodeId)>,
    /// Block 0 is the root (the unit's ports); the unit's own scope is its child.
    pub blocks: Vec<Block>,
    pub tables: Vec<Arc<Table>>,
    /// The block's own name for a signal that crosses its boundary, keyed by (block,
    /// node): inputs named as the block is entered, outputs as it returns.
    pub port_names: BTreeMap<(usize, NodeId), String>,
    /// Internal signals marked with `Datapath::observe`, in order (not ports).
    pub observed: Vec<(String, NodeId)>,
}

impl Netlist {
    /// Trace a unit's datapath into a netlist.
    pub fn build(cfg: &Resolved, unit: Unit) -> Result<Netlist, Error> {
        let mut t = Trace::new(unit);
        units::shade(&mut t, cfg, unit);
        if let Some(e) = t.error {
            return Err(e);
        }
        Ok(t.net)
    }
    /// How a message names node `id`: its label, else its op and format (`mul (s34.30)`).
    pub fn node_name(&self, id: NodeId) -> String {
        let n = &self.nodes[id];
        n.label
            .clone()
            .unwrap_or_else(|| format!("{} ({})", n.op.name(), n.fmt))
    }
    /// The node marked with `Datapath::observe` under `name`.
    pub fn observed(&self, name: &str) -> Option<NodeId> {
        self.observed
            .iter()
            .find(|(n, _)| n == name)
            .map(|&(_, id)| id)
    }
    /// Depth of a block in the hierarchy (root = 0).
    pub fn depth(&self, b: usize) -> usize {
        let mut d = 0;
        let mut x = b;
        while let Some(p) = self.blocks[x].parent {
            d += 1;
            x = p;
        }
        d
    }
    /// Is `b` inside (or equal to) `ancestor`?
    pub fn within(&self, mut b: usize, ancestor: usize) -> bool {
        loop {
            if b == ancestor {
                return true;
            }
            match self.blocks[b].parent {
                Some(p) => b = p,
                None => return false,
            }
        }
    }
    /// Children of a block, in creation order.
    pub fn children(&self, b: usize) -> Vec<usize> {
        (0..self.blocks.len())
            .filter(|&c| self.blocks[c].parent == Some(b))
            .collect()
    }
}

/// A signal while tracing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TraceSig {
    pub id: NodeId,
    pub fmt: Format,
}

/// The graph-building reading of [`Datapath`].
pub struct Trace {
    net: Netlist,
    scope: Vec<usize>,
    siblings: Vec<BTreeMap<&'static str, usize>>,
    table_ids: BTreeMap<String, usize>,
    error: Option<Error>,
}

impl Trace {
    pub fn new(unit: Unit) -> Self {
        Trace {
            net: Netlist {
                unit,
                nodes: Vec::new(),
                inputs: Vec::new(),
                outputs: Vec::new(),
                blocks: vec![Block {
                    kind: "top",
                    name: unit.name().to_string(),
                    parent: None,
                }],
                tables: Vec::new(),
                port_names: BTreeMap::new(),
                observed: Vec::new(),
            },
            scope: vec![0],
            siblings: vec![BTreeMap::new()],
            table_ids: BTreeMap::new(),
            error: None,
        }
    }

    /// The traced netlist. Panics if a format failed while tracing (a probe-validated
    /// config never does; the calibration cases are built from valid formats).
    pub fn finish(self) -> Netlist {
        if let Some(e) = self.error {
            panic!("tracing failed: {e}");
        }
        self.net
    }

    fn push(&mut self, op: Op, fmt: Result<Format, Error>) -> TraceSig {
        let fmt = match fmt {
            Ok(f) => f,
            Err(e) => {
                self.error.get_or_insert(e);
                Format::bool()
            }
        };
        let block = *self.scope.last().expect("root scope");
        self.net.nodes.push(Node {
            op,
            fmt,
            block,
            label: None,
            key: None,
        });
        TraceSig {
            id: self.net.nodes.len() - 1,
            fmt,
        }
    }
}

impl InputSource for Trace {
    type Sig = TraceSig;
    fn input(&mut self, name: std::fmt::Arguments, fmt: Format) -> TraceSig {
        let idx = self.net.inputs.len();
        self.net.inputs.push((name.to_string(), fmt));
        self.push(Op::Input(idx), Ok(fmt))
    }
    fn keyed_input(
        &mut self,
        name: std::fmt::Arguments,
        fmt: Format,
        key: &'static str,
    ) -> TraceSig {
        let s = self.input(name, fmt);
        self.net.nodes[s.id].key = Some(key);
        s
    }
}

impl Datapath for Trace {
    fn fmt(&self, s: &TraceSig) -> Format {
        s.fmt
    }
    fn output(&mut self, name: &str, s: &TraceSig) {
        self.net.outputs.push((name.to_string(), s.id));
    }
    fn constant(&mut self, raw: i128, fmt: Format) -> TraceSig {
        self.push(Op::Const(raw), Ok(fmt))
    }
    fn add(&mut self, a: &TraceSig, b: &TraceSig) -> TraceSig {
        self.push(Op::Add(a.id, b.id), Format::of_sum(a.fmt, b.fmt))
    }
    fn sub(&mut self, a: &TraceSig, b: &TraceSig) -> TraceSig {
        self.push(Op::Sub(a.id, b.id), Format::of_difference(a.fmt, b.fmt))
    }
    fn mul(&mut self, a: &TraceSig, b: &TraceSig) -> TraceSig {
        self.push(Op::Mul(a.id, b.id), Format::of_product(a.fmt, b.fmt))
    }
    fn neg(&mut self, a: &TraceSig) -> TraceSig {
        self.push(Op::Neg(a.id), Format::of_negation(a.fmt))
    }
    fn requant(&mut self, a: &TraceSig, to: Quantizer) -> TraceSig {
        let s = self.push(Op::Requant(a.id, to), Ok(to.fmt));
        self.net.nodes[s.id].key = to.key;
        s
    }
    fn scale(&mut self, a: &TraceSig, k: i32) -> TraceSig {
        self.push(Op::Scale(a.id), a.fmt.scaled(k))
    }
    fn lzc(&mut self, a: &TraceSig) -> TraceSig {
        self.push(Op::Lzc(a.id), Ok(Format::uint_for(a.fmt.width() as u64)))
    }
    fn shl(&mut self, a: &TraceSig, amt: &TraceSig) -> TraceSig {
        self.push(Op::Shl(a.id, amt.id), Ok(a.fmt))
    }
    fn shr(&mut self, a: &TraceSig, amt: &TraceSig) -> TraceSig {
        self.push(Op::Shr(a.id, amt.id), Ok(a.fmt))
    }
    fn slice(&mut self, a: &TraceSig, hi: u32, lo: u32) -> TraceSig {
        self.push(
            Op::Slice(a.id, hi, lo),
            Ok(Format::unsigned(hi - lo + 1, 0)),
        )
    }
    fn cmp(&mut self, op: CmpOp, a: &TraceSig, b: &TraceSig) -> TraceSig {
        self.push(Op::Cmp(op, a.id, b.id), Ok(Format::bool()))
    }
    fn select(&mut self, c: &TraceSig, t: &TraceSig, f: &TraceSig) -> TraceSig {
        self.push(Op::Select(c.id, t.id, f.id), Ok(t.fmt))
    }
    fn lut(&mut self, addr: &TraceSig, table: &Arc<Table>) -> TraceSig {
        // Tables are shared by content: the same ROM serves every instance that reads it.
        let key = format!("{}:{}:{:?}", table.name, table.fmt, table.values);
        let idx = match self.table_ids.get(&key) {
            Some(&i) => i,
            None => {
                self.net.tables.push(table.clone());
                self.table_ids.insert(key, self.net.tables.len() - 1);
                self.net.tables.len() - 1
            }
        };
        let s = self.push(Op::Lut(addr.id, idx), Ok(table.fmt));
        self.net.nodes[s.id].key = table.key;
        s
    }
    fn port(&mut self, s: TraceSig, name: std::fmt::Arguments) -> TraceSig {
        let block = *self.scope.last().expect("root scope");
        self.net
            .port_names
            .entry((block, s.id))
            .or_insert_with(|| name.to_string());
        s
    }
    fn names_ports(&self) -> bool {
        true
    }
    fn observe(&mut self, name: &str, s: &TraceSig) {
        self.net.observed.push((name.to_string(), s.id));
    }
    fn label(&mut self, s: TraceSig, name: &str) -> TraceSig {
        self.net.nodes[s.id].label = Some(name.to_string());
        s
    }
    fn enter(&mut self, kind: &'static str) {
        let parent = *self.scope.last().expect("root scope");
        let n = self
            .siblings
            .last_mut()
            .expect("sibling map")
            .entry(kind)
            .or_insert(0);
        let name = if *n == 0 {
            kind.to_string()
        } else {
            format!("{kind}_{n}")
        };
        *n += 1;
        self.net.blocks.push(Block {
            kind,
            name,
            parent: Some(parent),
        });
        self.scope.push(self.net.blocks.len() - 1);
        self.siblings.push(BTreeMap::new());
    }
    fn leave(&mut self) {
        self.scope.pop();
        self.siblings.pop();
    }
}
