//! The verifiers between rtlgen's passes, each over the pass's data, never over text:
//!
//! * [`check_netlist`], after splitting wide ops across stages (and on any netlist): every
//!   operand comes before its user, every index (input port, table, block) exists, and
//!   the result of each op whose width its operands fix (slice, concat, select, compare,
//!   shift, leading-zero count, requantization, table) has that width; the widening
//!   arithmetic ops take theirs from the format rules, which `Probe` checks.
//! * [`check_schedule`], after register placement: every path is balanced, so no node is
//!   in an earlier stage than its operands or past the latency, inputs are in stage 0,
//!   the stage-free nodes are exactly the ones computed from constants, and at a clock
//!   target every node arrives within the stage budget.
//! * [`check_plans`], after lowering and before sharing or naming: every child's plan
//!   comes before its parent's, no two signals or ports of a plan share a name (a
//!   duplicate is refused, never renamed), and every tap a plan reads is named in it.
//! * [`check`], after sharing, naming and building each module's AST, over the RTL's data
//!   (`rtl::Module` and each module's [`BodyKey`]):
//!
//! * **Names are unique**: no two signals of a module, and no signal and port, share a
//!   name, and no two ports do.
//! * **No net is undriven**: every operand, register input, child connection and output
//!   port reads a port, an op's result, a register of a chain or a child's output.
//! * **Widths match**: each operand and register input is read at its own width, each
//!   child port gets a signal of its width, each output port is driven at its width.
//! * **Clocks reach every register**: a module with a register of its own or a clocked
//!   child has a clock, and passes it to that child; the top's valid pipeline has the
//!   schedule's latency (both are set from the schedule, so this guards the printer's
//!   bookkeeping, not the placement, which `pipeline` checks itself).
//!
//! * **The AST is whole** ([`check_ast`], over each module's [`crate::vast`] tree, which
//!   is what prints): every name is declared once; every net and output port is driven
//!   exactly once (by an assign, an always block or an instance's output) and no input
//!   is, a `reg` only from an always block and a `wire` never from one; every name read
//!   is declared, and every bit index and slice lies within its net;
//!   every instance connects each port of its module once, to a net of the port's width.
//!   This covers the requantizer's temporaries and the ROMs' ports too.
//!
//! [`crate::verilog::emit`] runs them all on every unit it prints, each after its pass
//! (the calibration cases, printed by `emit_scheduled` from a given schedule, get the
//! lowering check only); a
//! failure is an internal error that names the node or module and what broke.

use crate::pipeline::Schedule;
use crate::rtl::{BodyKey, Dir, ModuleKind, Rtl};
use crate::vast;
use hwmodel::fixed::Format;
use ir::{Netlist, Op};
use std::collections::{BTreeMap, BTreeSet};

/// The structure of a netlist: operand order, indices and result widths; the first
/// breach, named.
pub fn check_netlist(net: &Netlist) -> Result<(), String> {
    let n = net.nodes.len();
    for (b, block) in net.blocks.iter().enumerate() {
        if block.parent.is_some_and(|p| p >= b) {
            return Err(format!("block `{}` comes before its parent", block.name));
        }
    }
    let mut ports_seen = vec![false; net.inputs.len()];
    for (id, node) in net.nodes.iter().enumerate() {
        let at = |what: String| Err(format!("node {id} ({}): {what}", node.op.name()));
        if node.block >= net.blocks.len() {
            return at(format!("block {} does not exist", node.block));
        }
        for o in node.op.operands() {
            if o >= id {
                return at(format!("reads node {o}, which does not come before it"));
            }
        }
        let w = |o: usize| net.nodes[o].fmt.width();
        let have = node.fmt.width();
        let want: Option<u32> = match node.op {
            Op::Input(i) => {
                let Some((name, f)) = net.inputs.get(i) else {
                    return at(format!("input port {i} does not exist"));
                };
                if std::mem::replace(&mut ports_seen[i], true) {
                    return at(format!("a second node reads input port `{name}`"));
                }
                if *f != node.fmt {
                    return at(format!("input port `{name}` is {f}, the node {}", node.fmt));
                }
                None
            }
            Op::Const(_) | Op::Add(..) | Op::Sub(..) | Op::Mul(..) | Op::Neg(_) => None,
            Op::Requant(_, q) => {
                if q.fmt != node.fmt {
                    return at(format!(
                        "requantizes to {}, the node is {}",
                        q.fmt, node.fmt
                    ));
                }
                None
            }
            Op::Scale(a) | Op::Shl(a, _) | Op::Shr(a, _) => Some(w(a)),
            Op::Lzc(a) => Some(Format::uint_for(w(a) as u64).width()),
            Op::Slice(a, hi, lo) => {
                if lo > hi || hi >= w(a) {
                    return at(format!("bits {hi}..{lo} of a {}-bit operand", w(a)));
                }
                Some(hi - lo + 1)
            }
            Op::Concat(a, b) => Some(w(a) + w(b)),
            Op::Cmp(..) => Some(1),
            Op::Select(c, t, f) => {
                if w(c) != 1 {
                    return at(format!("selects on a {}-bit condition", w(c)));
                }
                if w(t) != w(f) {
                    return at(format!("selects between {} and {} bits", w(t), w(f)));
                }
                Some(w(t))
            }
            Op::Lut(_, t) => {
                let Some(table) = net.tables.get(t) else {
                    return at(format!("table {t} does not exist"));
                };
                if table.fmt != node.fmt {
                    return at(format!(
                        "table `{}` is {}, the node {}",
                        table.name, table.fmt, node.fmt
                    ));
                }
                None
            }
        };
        if let Some(want) = want {
            if want != have {
                return at(format!("{have} bits where its operands give {want}"));
            }
        }
    }
    let mut names = BTreeSet::new();
    for (name, id) in &net.outputs {
        if *id >= n {
            return Err(format!(
                "output `{name}` reads node {id}, which does not exist"
            ));
        }
        if !names.insert(name) {
            return Err(format!("two outputs are named `{name}`"));
        }
    }
    Ok(())
}

/// A placement of `net`'s nodes in stages: balanced paths and stage budgets; the first
/// breach, named.
pub fn check_schedule(net: &Netlist, sched: &Schedule) -> Result<(), String> {
    let n = net.nodes.len();
    if sched.stage.len() != n || sched.stage_free.len() != n || sched.arrival_ps.len() != n {
        return Err(format!(
            "{} nodes, but {} stages, {} stage-free flags and {} arrivals",
            n,
            sched.stage.len(),
            sched.stage_free.len(),
            sched.arrival_ps.len()
        ));
    }
    // Half a picosecond: arrivals are sums of floating-point delays.
    let budget = sched
        .clock_ps
        .map(|c| sched.calibration.budget_ps(c as f64) + 0.5);
    for (id, node) in net.nodes.iter().enumerate() {
        let at = |what: String| Err(format!("node {id} ({}): {what}", node.op.name()));
        let operands = node.op.operands();
        let free = match node.op {
            Op::Const(_) => true,
            Op::Input(_) => false,
            _ => operands.iter().all(|&o| sched.stage_free[o]),
        };
        if free != sched.stage_free[id] {
            return at(format!(
                "marked {}stage-free, but it is {}computed from constants alone",
                if sched.stage_free[id] { "" } else { "not " },
                if free { "" } else { "not " }
            ));
        }
        if free {
            continue;
        }
        let s = sched.stage[id];
        if matches!(node.op, Op::Input(_)) && s != 0 {
            return at(format!("an input in stage {s}"));
        }
        if s > sched.latency {
            return at(format!("stage {s}, past the latency {}", sched.latency));
        }
        for &o in &operands {
            if !sched.stage_free[o] && sched.stage[o] > s {
                return at(format!(
                    "stage {s}, before its operand node {o} (stage {})",
                    sched.stage[o]
                ));
            }
        }
        if let Some(b) = budget {
            if sched.arrival_ps[id] > b {
                return at(format!(
                    "arrives at {:.1} ps, past the stage budget of {:.1} ps",
                    sched.arrival_ps[id],
                    b - 0.5
                ));
            }
        }
    }
    Ok(())
}

/// The plans of lowering ([`crate::lower::Lowering::lower`]), before anything is shared or
/// named: each child's plan comes before its parent's and is its block's; within a plan,
/// no two signals and no two ports share a name (a duplicate is refused, never renamed);
/// every tap the module's text will name has a local name: what its own nodes read and
/// compute, its register chains, its children's inputs and outputs, its output ports
/// and (the top) the unit's outputs. The stage-free rule is restated here rather than
/// taken from `lower`, so the check does not agree with lowering by construction.
pub fn check_plans(
    net: &Netlist,
    sched: &Schedule,
    plans: &[crate::lower::Plan],
) -> Result<(), String> {
    for (k, p) in plans.iter().enumerate() {
        let at = |what: String| {
            format!(
                "plan of block {} (`{}`): {what}",
                p.block, net.blocks[p.block].name
            )
        };
        let mut seen: BTreeMap<&str, (ir::NodeId, u32)> = BTreeMap::new();
        for (tap, name) in &p.names {
            if let Some(other) = seen.insert(name, *tap) {
                return Err(at(format!(
                    "taps {other:?} and {tap:?} are both named `{name}`"
                )));
            }
        }
        let mut ports = BTreeSet::new();
        for port in p.inputs.iter().chain(&p.outputs) {
            if !ports.insert(port.name.as_str()) {
                return Err(at(format!("two ports are named `{}`", port.name)));
            }
        }
        let named = |tap: (ir::NodeId, u32), what: &str| -> Result<(), String> {
            if p.names.contains_key(&tap) {
                Ok(())
            } else {
                Err(at(format!(
                    "{what} reads node {} at stage {}, which has no name here",
                    tap.0, tap.1
                )))
            }
        };
        for &u in &p.own {
            for a in net.nodes[u].op.operands() {
                let st = if sched.stage_free[a] {
                    sched.stage[a]
                } else {
                    sched.stage[u]
                };
                named((a, st), &format!("node {u}"))?;
            }
        }
        // What the module computes or holds: each own node at its stage and along its
        // register chain, and each child's outputs.
        for &u in &p.own {
            named((u, sched.stage[u]), &format!("node {u} itself"))?;
        }
        for &(u, len) in &p.chains {
            for j in 1..=len {
                named(
                    (u, sched.stage[u] + j),
                    &format!("register {j} of node {u}"),
                )?;
            }
        }
        for c in &p.children {
            if c.plan >= k || plans[c.plan].block != c.block {
                return Err(at(format!(
                    "child block {} has no plan before its parent's",
                    c.block
                )));
            }
            for port in &c.outputs {
                named(
                    port.tap,
                    &format!("output `{}` of child block {}", port.name, c.block),
                )?;
            }
            for port in &c.inputs {
                named(
                    port.tap,
                    &format!("port `{}` of child block {}", port.name, c.block),
                )?;
            }
        }
        for port in &p.outputs {
            named(port.tap, &format!("output port `{}`", port.name))?;
        }
        // The top reads the unit's outputs at the latency.
        if p.block == 0 {
            for (name, o) in &net.outputs {
                let st = if sched.stage_free[*o] {
                    sched.stage[*o]
                } else {
                    sched.latency
                };
                named((*o, st), &format!("unit output `{name}`"))?;
            }
        }
    }
    Ok(())
}

/// Every invariant of the printed RTL, over every module of `rtl`; the first breach, named.
pub fn check(rtl: &Rtl) -> Result<(), String> {
    for m in &rtl.modules {
        let at = |what: String| format!("module `{}`: {what}", m.name);
        let mut ports: BTreeMap<&str, (Dir, u32)> = BTreeMap::new();
        for p in &m.ports {
            if ports.insert(&p.name, (p.dir, p.width)).is_some() {
                return Err(at(format!("two ports are named `{}`", p.name)));
            }
        }
        if m.kind == ModuleKind::Top {
            // The valid pipeline is the schedule's latency.
            let valid = m.registers.iter().find(|r| r.name == "valid_pipe");
            let stages = valid.map(|r| r.width).unwrap_or(0);
            if stages != rtl.latency {
                return Err(at(format!(
                    "the valid pipeline has {stages} stage(s), the schedule {}",
                    rtl.latency
                )));
            }
        }
        let Some(key) = &m.key else {
            return Err(at("it has no key".into()));
        };
        let top = m.kind == ModuleKind::Top;
        let BodyKey::Block {
            clocked,
            ports: shaped,
            nodes,
            children,
            locals,
            outputs,
            ..
        } = key.as_ref()
        else {
            continue;
        };
        // Every local signal's width: ports, ops, their registers, children's outputs.
        let mut width: BTreeMap<&str, u32> = BTreeMap::new();
        for (_, name, f) in shaped {
            width.insert(name, f.width());
        }
        let mut seen: BTreeSet<&str> = BTreeSet::new();
        for l in locals {
            if !seen.insert(l) {
                return Err(at(format!("two signals are named `{l}`")));
            }
        }
        for n in nodes {
            // The top's inputs are ops whose result is the port itself.
            let input = matches!(n.op, ir::Op::Input(_));
            for (k, name) in std::iter::once(&n.name).chain(&n.chain).enumerate() {
                if ports.contains_key(name.as_str()) && !(input && k == 0) {
                    return Err(at(format!("signal `{name}` has a port's name")));
                }
                width.insert(name, n.fmt.width());
            }
        }
        let has_registers = nodes.iter().any(|n| !n.chain.is_empty());
        for c in children {
            let BodyKey::Block {
                ports: child_ports,
                clocked: child_clocked,
                ..
            } = c.key.as_ref()
            else {
                return Err(at(format!("instance `{}` is not a block", c.instance)));
            };
            for (dir, port, f) in child_ports {
                let Some((_, signal)) = c.conns.iter().find(|(p, _)| p == port) else {
                    return Err(at(format!(
                        "instance `{}` leaves port `{port}` unconnected",
                        c.instance
                    )));
                };
                if *dir == Dir::Out {
                    width.insert(signal, f.width());
                }
            }
            if *child_clocked && !clocked && !top {
                return Err(at(format!(
                    "instance `{}` holds registers but the module has no clock",
                    c.instance
                )));
            }
            if *child_clocked && !c.conns.iter().any(|(p, s)| p == "clk" && s == "clk") {
                return Err(at(format!(
                    "instance `{}` holds registers but gets no clock",
                    c.instance
                )));
            }
        }
        if has_registers && !clocked && !top {
            return Err(at("it holds registers but has no clock".into()));
        }
        let driven = |name: &str, w: u32, what: &str| -> Result<(), String> {
            match width.get(name) {
                None => Err(at(format!("{what} reads `{name}`, which nothing drives"))),
                Some(&have) if have != w => Err(at(format!(
                    "{what} reads `{name}` ({have} bits) as {w} bits"
                ))),
                Some(_) => Ok(()),
            }
        };
        for n in nodes {
            for (name, f) in &n.operands {
                driven(name, f.width(), &format!("op `{}`", n.name))?;
            }
        }
        for c in children {
            let BodyKey::Block {
                ports: child_ports, ..
            } = c.key.as_ref()
            else {
                continue;
            };
            for (_, port, f) in child_ports.iter().filter(|p| p.0 == Dir::In) {
                let signal = &c.conns.iter().find(|(p, _)| p == port).expect("checked").1;
                driven(
                    signal,
                    f.width(),
                    &format!("port `{port}` of instance `{}`", c.instance),
                )?;
            }
        }
        for r in &m.registers {
            // The top's valid pipeline shifts in `in_valid`, a control port.
            if top && r.name == "valid_pipe" {
                continue;
            }
            driven(&r.d, r.width, &format!("register `{}`", r.name))?;
        }
        for (_, port, f) in shaped.iter().filter(|p| p.0 == Dir::Out) {
            let Some((_, src)) = outputs.iter().find(|(p, _)| p == port) else {
                return Err(at(format!("output port `{port}` is not driven")));
            };
            driven(src, f.width(), &format!("output port `{port}`"))?;
        }
    }
    check_ast(rtl)
}

/// Every module's AST: declarations, drivers, reads and instance connections (see the
/// module doc); the first breach, named.
pub fn check_ast(rtl: &Rtl) -> Result<(), String> {
    use vast::{Expr, Item, PortDir, Stmt};
    for m in &rtl.modules {
        let ast = &m.ast;
        let at = |what: String| format!("module `{}`: {what}", m.name);
        // name -> (width, an input port)
        let mut decl: BTreeMap<&str, (u32, bool)> = BTreeMap::new();
        let ports = ast
            .ports
            .iter()
            .map(|p| (&p.name, p.bits(), p.dir == PortDir::Input));
        let nets = ast.nets.iter().map(|n| (&n.name, n.width, false));
        for (name, w, input) in ports.chain(nets) {
            if decl.insert(name, (w, input)).is_some() {
                return Err(at(format!("`{name}` is declared twice")));
            }
        }
        let mut drivers: BTreeMap<&str, usize> = BTreeMap::new();
        // Each driven name, and whether an always block drives it (then it is a `reg`).
        let mut procedural: Vec<(&str, bool)> = Vec::new();
        let mut reads: Vec<(&str, Option<u32>)> = Vec::new();
        fn read<'e>(e: &'e Expr, out: &mut Vec<(&'e str, Option<u32>)>) {
            match e {
                Expr::Ident(n) => out.push((n, None)),
                Expr::Bit(n, b) => out.push((n, Some(*b))),
                Expr::Slice(n, hi, lo) => {
                    out.push((n, Some(*hi)));
                    out.push((n, Some(*lo)));
                }
                Expr::Const { .. } => {}
                Expr::Concat(parts) => parts.iter().for_each(|p| read(p, out)),
                Expr::Repeat(_, a) | Expr::Unary(_, a) | Expr::Signed(a) | Expr::Paren(a) => {
                    read(a, out)
                }
                Expr::Binary(_, a, b) => {
                    read(a, out);
                    read(b, out);
                }
                Expr::Cond(c, t, e) => {
                    read(c, out);
                    read(t, out);
                    read(e, out);
                }
            }
        }
        // The nets one statement assigns (an if or a case assigns each of its targets once).
        fn stmt<'e>(
            st: &'e Stmt,
            targets: &mut BTreeSet<&'e str>,
            reads: &mut Vec<(&'e str, Option<u32>)>,
        ) {
            match st {
                Stmt::Blocking(q, e) | Stmt::NonBlocking(q, e) => {
                    targets.insert(q);
                    read(e, reads);
                }
                Stmt::If(c, t, e) => {
                    read(c, reads);
                    stmt(t, targets, reads);
                    if let Some(e) = e {
                        stmt(e, targets, reads);
                    }
                }
                Stmt::Case { sel, arms, default } => {
                    read(sel, reads);
                    for (label, s) in arms {
                        read(label, reads);
                        stmt(s, targets, reads);
                    }
                    stmt(default, targets, reads);
                }
            }
        }
        for item in &ast.items {
            match item {
                Item::Assign(q, e) | Item::WireInit(q, e) => {
                    if matches!(item, Item::WireInit(..)) && decl.insert(q, (1, false)).is_some() {
                        return Err(at(format!("`{q}` is declared twice")));
                    }
                    *drivers.entry(q).or_default() += 1;
                    procedural.push((q, false));
                    read(e, &mut reads);
                }
                Item::Comb(body) | Item::Clocked { body, .. } => {
                    if let Item::Clocked { clock, .. } = item {
                        reads.push((clock, None));
                    }
                    for st in body {
                        let mut targets = BTreeSet::new();
                        stmt(st, &mut targets, &mut reads);
                        for q in targets {
                            *drivers.entry(q).or_default() += 1;
                            procedural.push((q, true));
                        }
                    }
                }
                Item::Instance {
                    module,
                    name,
                    conns,
                } => {
                    let Some(child) = rtl.module(module) else {
                        return Err(at(format!(
                            "instance `{name}` of `{module}`, which is not emitted"
                        )));
                    };
                    for p in &child.ast.ports {
                        let n = conns.iter().filter(|(q, _)| *q == p.name).count();
                        if n != 1 {
                            return Err(at(format!(
                                "instance `{name}` connects port `{}` {n} times",
                                p.name
                            )));
                        }
                    }
                    for (q, signal) in conns {
                        let Some(p) = child.ast.ports.iter().find(|p| p.name == *q) else {
                            return Err(at(format!(
                                "instance `{name}`: `{module}` has no port `{q}`"
                            )));
                        };
                        match decl.get(signal.as_str()) {
                            Some(&(w, _)) if w == p.bits() => {}
                            Some(&(w, _)) => {
                                return Err(at(format!(
                                    "instance `{name}` connects `{signal}` ({w} bits) to port `{q}` ({} bits)",
                                    p.bits()
                                )))
                            }
                            None => {
                                return Err(at(format!(
                                    "instance `{name}` connects `{signal}`, which is not declared"
                                )))
                            }
                        }
                        if p.dir == PortDir::Output {
                            *drivers.entry(signal).or_default() += 1;
                            procedural.push((signal, false));
                        } else {
                            reads.push((signal, None));
                        }
                    }
                }
            }
        }
        for (name, bit) in reads {
            match (decl.get(name), bit) {
                (None, _) => return Err(at(format!("`{name}` is read but not declared"))),
                (Some(&(w, _)), Some(b)) if b >= w => {
                    return Err(at(format!(
                        "bit {b} of `{name}` is read, which has {w} bits"
                    )))
                }
                _ => {}
            }
        }
        let kinds: BTreeMap<&str, vast::NetKind> = ast
            .ports
            .iter()
            .map(|p| (p.name.as_str(), p.kind))
            .chain(ast.nets.iter().map(|n| (n.name.as_str(), n.kind)))
            .collect();
        for &(name, by_always) in &procedural {
            match (kinds.get(name), by_always) {
                (Some(vast::NetKind::Wire), true) => {
                    return Err(at(format!("wire `{name}` is driven from an always block")))
                }
                (Some(vast::NetKind::Reg), false) => {
                    return Err(at(format!(
                        "reg `{name}` is driven by an assign or an instance"
                    )))
                }
                _ => {}
            }
        }
        if let Some(name) = drivers.keys().find(|n| !decl.contains_key(*n)) {
            return Err(at(format!("`{name}` is driven but not declared")));
        }
        for (name, &(_, input)) in &decl {
            let n = drivers.get(name).copied().unwrap_or(0);
            match (input, n) {
                (true, 0) | (false, 1) => {}
                (true, _) => return Err(at(format!("input `{name}` is driven inside"))),
                (false, 0) => return Err(at(format!("`{name}` is not driven"))),
                (false, n) => return Err(at(format!("`{name}` has {n} drivers"))),
            }
        }
    }
    Ok(())
}
