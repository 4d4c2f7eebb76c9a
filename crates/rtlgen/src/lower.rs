//! Lowering: a netlist and its register schedule become one module plan per block, with
//! named ports, local signal names, register chains and child instances, all of them
//! before anything is shared, named or printed ([`Lowering::lower`]). [`crate::verilog`]
//! then shares equal plans, names their modules and builds each one's AST; nothing here
//! writes Verilog.
//!
//! A value crosses module boundaries as a *tap*: a node read at some stage. Node `a`'s
//! register chain lives in the module of `a`'s own block (the top module for the unit's
//! inputs) and has one register per stage up to `a`'s last use; a consumer in stage `s`
//! reads tap `(a, s)`. A module has an input port for each tap it reads from outside and
//! an output port for each tap of its own that is read outside, so every path crosses
//! the same number of registers wherever the cut falls.

use crate::pipeline::Schedule;
use ir::{Netlist, NodeId, Op};
use std::collections::BTreeMap;

/// A node read at a stage.
pub type Tap = (NodeId, u32);

/// Who reads a tap: a node, or the unit's output ports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Reader {
    Node(NodeId),
    Output,
}

pub struct Lowering<'a> {
    pub net: &'a Netlist,
    pub sched: &'a Schedule,
    pub users: Vec<Vec<NodeId>>,
    /// Every tap and its readers.
    readers: BTreeMap<Tap, Vec<Reader>>,
    /// Chain length of each node (registers after its own stage).
    pub chain: Vec<u32>,
}

/// A module port carrying a tap.
#[derive(Debug, Clone)]
pub struct TapPort {
    pub tap: Tap,
    pub name: String,
    pub width: u32,
}

/// A child instance in a plan: its block, its ports and the local signal on each.
#[derive(Debug, Clone)]
pub struct Child {
    pub block: usize,
    /// The child's own plan: its index in [`Lowering::lower`]'s list.
    pub plan: usize,
    pub inputs: Vec<TapPort>,
    pub outputs: Vec<TapPort>,
    pub clocked: bool,
}

/// Everything the printer needs for one block's module.
#[derive(Debug, Clone)]
pub struct Plan {
    pub block: usize,
    pub inputs: Vec<TapPort>,
    pub outputs: Vec<TapPort>,
    /// Nodes computed in this module, in id (topological) order.
    pub own: Vec<NodeId>,
    pub children: Vec<Child>,
    /// Local name of every tap present in the module.
    pub names: BTreeMap<Tap, String>,
    /// Register chains of own nodes: (node, length).
    pub chains: Vec<(NodeId, u32)>,
    /// Whether this module or one below it holds a register (it then has a `clk` port).
    pub clocked: bool,
}

impl<'a> Lowering<'a> {
    pub fn new(net: &'a Netlist, sched: &'a Schedule) -> Self {
        let users = crate::pipeline::users(net);
        let mut readers: BTreeMap<Tap, Vec<Reader>> = BTreeMap::new();
        let tap = |a: NodeId, st: u32| -> Tap {
            if sched.stage_free[a] {
                (a, sched.stage[a])
            } else {
                (a, st)
            }
        };
        for (id, n) in net.nodes.iter().enumerate() {
            for a in n.op.operands() {
                readers
                    .entry(tap(a, sched.stage[id]))
                    .or_default()
                    .push(Reader::Node(id));
            }
        }
        for &(_, o) in &net.outputs {
            readers
                .entry(tap(o, sched.latency))
                .or_default()
                .push(Reader::Output);
        }
        let chain = (0..net.nodes.len())
            .map(|id| sched.chain_length(net, &users, id))
            .collect();
        Lowering {
            net,
            sched,
            users,
            readers,
            chain,
        }
    }

    /// The tap node `a` is read at by a consumer in stage `st`.
    pub fn tap(&self, a: NodeId, st: u32) -> Tap {
        if self.sched.stage_free[a] {
            (a, self.sched.stage[a])
        } else {
            (a, st)
        }
    }

    /// The unit's scope: its blocks are the top module's instances.
    pub fn scope(&self) -> usize {
        self.net
            .children(0)
            .first()
            .copied()
            .expect("a unit has its scope block")
    }

    /// The block a node is computed in; the unit's inputs belong to the top (block 0).
    fn home(&self, id: NodeId) -> usize {
        let b = self.net.nodes[id].block;
        if b == self.scope() {
            0
        } else {
            b
        }
    }

    fn reader_block(&self, r: Reader) -> usize {
        match r {
            Reader::Node(u) => self.home(u),
            Reader::Output => 0,
        }
    }

    fn within(&self, b: usize, x: usize) -> bool {
        x == 0 || self.net.within(b, x)
    }

    /// Taps read inside `x` whose node is outside, and taps of nodes inside `x` read
    /// outside it.
    fn boundary(&self, x: usize) -> (Vec<Tap>, Vec<Tap>) {
        let (mut ins, mut outs) = (Vec::new(), Vec::new());
        for (&tap, rs) in &self.readers {
            let inside = self.within(self.home(tap.0), x);
            let read_in = rs.iter().any(|&r| self.within(self.reader_block(r), x));
            let read_out = rs.iter().any(|&r| !self.within(self.reader_block(r), x));
            if !inside && read_in {
                ins.push(tap);
            }
            if inside && read_out {
                outs.push(tap);
            }
        }
        (ins, outs)
    }

    /// Port names of a block: the block's own names for its signals where it gave them,
    /// a later tap of the same signal with `_d<k>` (k registers later), escaped to be
    /// legal. Two ports of one name are not renamed here: the verifier after lowering
    /// ([`crate::verify::check_plans`]) refuses the plan, since a name the datapath gave
    /// twice is a bug in the datapath's names, which a suffix would hide.
    fn port_names(&self, x: usize, ins: &[Tap], outs: &[Tap]) -> (Vec<TapPort>, Vec<TapPort>) {
        let net = self.net;
        let name_of = |_: Tap, base: String, delay: u32| -> String {
            let n = if delay > 0 {
                format!("{base}_d{delay}")
            } else {
                base
            };
            crate::naming::escape(&n)
        };
        let base = |a: NodeId, fallback: String| -> String {
            net.port_names
                .get(&(x, a))
                .cloned()
                .or_else(|| net.nodes[a].label.clone())
                .or_else(|| match net.nodes[a].op {
                    Op::Input(i) => Some(net.inputs[i].0.clone()),
                    _ => None,
                })
                .unwrap_or(fallback)
        };
        let mut first_stage: BTreeMap<NodeId, u32> = BTreeMap::new();
        for &(a, st) in ins {
            first_stage.entry(a).or_insert(st);
        }
        let inputs = ins
            .iter()
            .enumerate()
            .map(|(k, &(a, st))| TapPort {
                tap: (a, st),
                name: name_of((a, st), base(a, format!("in{k}")), st - first_stage[&a]),
                width: net.nodes[a].fmt.width(),
            })
            .collect();
        let outputs = outs
            .iter()
            .enumerate()
            .map(|(k, &(a, st))| TapPort {
                tap: (a, st),
                name: name_of(
                    (a, st),
                    base(a, format!("out{k}")),
                    st - self.sched.stage[a].min(st),
                ),
                width: net.nodes[a].fmt.width(),
            })
            .collect();
        (inputs, outputs)
    }

    /// The plan of every block's module, each block's children before it and the top's
    /// (block 0) last.
    pub fn lower(&self) -> Vec<Plan> {
        let mut plans = Vec::new();
        let children = self
            .net
            .children(self.scope())
            .into_iter()
            .map(|c| self.lower_block(c, &mut plans))
            .collect();
        let top = self.plan(0, children);
        plans.push(top);
        plans
    }

    /// Block `b`'s plan and its children's, appended to `plans`; `b` as a child.
    fn lower_block(&self, b: usize, plans: &mut Vec<Plan>) -> Child {
        let children = self
            .net
            .children(b)
            .into_iter()
            .map(|c| self.lower_block(c, plans))
            .collect();
        let plan = self.plan(b, children);
        let child = Child {
            block: b,
            plan: plans.len(),
            inputs: plan.inputs.clone(),
            outputs: plan.outputs.clone(),
            clocked: plan.clocked,
        };
        plans.push(plan);
        child
    }

    /// The plan of block `x`'s module (`x = 0`: the top), given its children's plans.
    fn plan(&self, x: usize, children: Vec<Child>) -> Plan {
        let net = self.net;
        let (inputs, outputs) = if x == 0 {
            (Vec::new(), Vec::new())
        } else {
            let (ins, outs) = self.boundary(x);
            self.port_names(x, &ins, &outs)
        };
        let own: Vec<NodeId> = (0..net.nodes.len())
            .filter(|&id| self.home(id) == x)
            .collect();
        let mut names: BTreeMap<Tap, String> = BTreeMap::new();
        for p in &inputs {
            names.insert(p.tap, p.name.clone());
        }
        let mut chains = Vec::new();
        for (local, &id) in own.iter().enumerate() {
            let n = &net.nodes[id];
            let base = match n.op {
                Op::Input(i) => crate::naming::escape(&net.inputs[i].0),
                _ => {
                    let label = n
                        .label
                        .as_deref()
                        .map(|l| format!("_{}", crate::naming::escape(l)))
                        .unwrap_or_default();
                    format!("v_{local}{label}")
                }
            };
            let s = self.sched.stage[id];
            for j in 1..=self.chain[id] {
                names.insert((id, s + j), format!("{base}_d{j}"));
            }
            if self.chain[id] > 0 {
                chains.push((id, self.chain[id]));
            }
            names.insert((id, s), base);
        }
        for c in &children {
            let inst = crate::naming::escape(&net.blocks[c.block].name);
            for p in &c.outputs {
                names.insert(p.tap, format!("u_{inst}_{}", p.name));
            }
        }
        let clocked = !chains.is_empty() || children.iter().any(|c| c.clocked);
        Plan {
            block: x,
            inputs,
            outputs,
            own,
            children,
            names,
            chains,
            clocked,
        }
    }
}
