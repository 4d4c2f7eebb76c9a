//! Lowered module plans ([`crate::lower`]) as Verilog-2005 ASTs ([`crate::vast`]), each
//! printed by `vast`'s printer into its file.
//!
//! * One module per file, named after the module; one top module per unit, one module
//!   per distinct block (equal structural keys, [`BodyKey`], such as the normalizers of L
//!   and H with equal register cuts, share a module) and one ROM module per table.
//! * Every operator works on operands explicitly extended to the result width by
//!   concatenation (`{{k{a[W-1]}}, a}`), so no result depends on Verilog's context-dependent
//!   width rules.
//! * Ports carry the block's own names for its signals (`v_x`, `texel_00_x`, `lod`);
//!   local wires are `v_<k>[_label]`, registers `<wire>_d<k>`, child outputs
//!   `u_<instance>_<port>`. The text depends only on structure: the same config gives
//!   byte-identical files.
//! * Pipelining: registers sit where [`crate::pipeline`] cut the datapath, inside blocks
//!   too; each module with a register below it has a `clk` port.

use crate::lower::{Lowering, Plan, Tap};
use crate::pipeline::Schedule;
use crate::rtl::{BodyKey, Dir, Module, ModuleKind};
pub use crate::rtl::{Rtl, RtlFile};
use crate::vast::{self, BinOp, Expr, Item, NetDecl, NetKind, PortDecl, PortDir, Radix, Stmt};
use crate::Error;
use hwmodel::datapath::{CmpOp, Quantizer};
use hwmodel::fixed::{Format, Overflow, Quant};
use hwmodel::Resolved;
use ir::{Netlist, NodeId, Op};
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::sync::Arc;

use crate::naming::{escape, GENERATOR};

mod expr;
mod key;
use expr::*;

struct Printer<'a> {
    low: Lowering<'a>,
    header: String,
    unit: String,
    /// Body key -> module name, for sharing equal bodies.
    bodies: HashMap<Arc<BodyKey>, String>,
    names_used: BTreeMap<String, usize>,
    files: Vec<RtlFile>,
    modules: Vec<Module>,
    /// Each plan's structural key and module name, from [`Printer::share`].
    keys: Vec<Arc<BodyKey>>,
    names: Vec<String>,
}

/// A module's body while it is built: its nets and items in print order, the register
/// chains' assignments (one clocked block, after the items) and the signals whose bits it
/// drops on purpose.
#[derive(Default)]
struct Body {
    nets: Vec<NetDecl>,
    items: Vec<Item>,
    regs: Vec<Stmt>,
    unused: Vec<String>,
}

impl Body {
    /// The module: `items`, then the register chains' block and the sink of unused bits.
    fn module(mut self, comments: Vec<String>, ports: Vec<PortDecl>, top: bool) -> vast::Module {
        if !self.regs.is_empty() {
            self.items.push(Item::Clocked {
                clock: "clk".into(),
                body: self.regs,
            });
        }
        if !self.unused.is_empty() {
            let mut parts = vec![Expr::bit(false)];
            parts.extend(self.unused.into_iter().map(Expr::Ident));
            self.items.push(Item::WireInit(
                "unused_ok".into(),
                Expr::un(vast::UnOp::AndReduce, Expr::Concat(parts)),
            ));
        }
        vast::Module {
            name: String::new(),
            top,
            comments,
            ports,
            nets: self.nets,
            items: self.items,
        }
    }
}

fn port(dir: Dir, name: String, width: Option<u32>, f: Option<Format>) -> PortDecl {
    PortDecl {
        dir: match dir {
            Dir::In => PortDir::Input,
            Dir::Out => PortDir::Output,
        },
        kind: NetKind::Wire,
        width,
        name,
        comment: f.map(|f| f.to_string()),
    }
}

impl Printer<'_> {
    fn unique_name(&mut self, kind: &str) -> String {
        let base = format!("{}_{kind}", self.unit);
        let n = self.names_used.entry(base.clone()).or_insert(0);
        *n += 1;
        if *n == 1 {
            base
        } else {
            format!("{base}_{}", *n - 1)
        }
    }

    /// Add a module under its name.
    fn add(
        &mut self,
        name: &str,
        mut ast: vast::Module,
        role: ModuleKind,
        has_logic: bool,
        key: Arc<BodyKey>,
    ) {
        ast.name = name.to_string();
        self.files.push(RtlFile {
            module: name.to_string(),
            text: ast.file(&self.header),
        });
        self.modules
            .push(Module::new(ast, role, has_logic, Some(key)));
    }

    /// The name of the module with `key`: the shared one, or a new one for `kind` (then
    /// `true`). Equal keys share one module.
    fn share_name(&mut self, kind: &str, key: &Arc<BodyKey>) -> (String, bool) {
        if let Some(n) = self.bodies.get(key) {
            return (n.clone(), false);
        }
        let name = self.unique_name(kind);
        self.bodies.insert(key.clone(), name.clone());
        (name, true)
    }

    /// Sharing and naming of plan `k` (every plan before it done): its structural key,
    /// its module's name, and the names of the ROMs its lookups read, in node order.
    fn share(&mut self, k: usize, plan: &Plan) {
        for &id in &plan.own {
            if let Op::Lut(_, t) = self.low.net.nodes[id].op {
                self.rom(t);
            }
        }
        let kind = self.low.net.blocks[plan.block].kind;
        let key = Arc::new(self.block_key(plan, kind, &self.port_shapes(plan)));
        let (name, _) = self.share_name(kind, &key);
        debug_assert_eq!(self.keys.len(), k, "plans are shared in order");
        self.keys.push(key);
        self.names.push(name);
    }

    /// A block's data ports: (direction, name, format), in port order.
    fn port_shapes(&self, plan: &Plan) -> Vec<(Dir, String, Format)> {
        let net = self.low.net;
        [(Dir::In, &plan.inputs), (Dir::Out, &plan.outputs)]
            .into_iter()
            .flat_map(|(dir, list)| {
                list.iter()
                    .map(move |p| (dir, p.name.clone(), net.nodes[p.tap.0].fmt))
            })
            .collect()
    }

    /// The ROM module of table `t`, added the first time its key is seen.
    fn rom(&mut self, t: usize) -> String {
        let table = &self.low.net.tables[t];
        let key = Arc::new(self.rom_key(t));
        let (name, new) = self.share_name(&format!("rom_{}", table.name), &key);
        if !new {
            return name;
        }
        let (a, w) = (table.addr_bits, table.fmt.width());
        let comments = vec![format!(
            "ROM `{}`: {} entries of {} ({} bits).",
            table.name,
            table.values.len(),
            table.fmt,
            table.bits()
        )];
        let data = |e: Expr| Stmt::Blocking("data".into(), e);
        let arms = table
            .values
            .iter()
            .enumerate()
            .map(|(i, v)| {
                (
                    Expr::sized(i as i128, a, Radix::Dec),
                    data(Expr::hex(*v, w)),
                )
            })
            .collect();
        let ast = vast::Module {
            name: String::new(),
            top: false,
            comments,
            ports: vec![
                port(Dir::In, "addr".into(), Some(a), None),
                PortDecl {
                    kind: NetKind::Reg,
                    ..port(Dir::Out, "data".into(), Some(w), None)
                },
            ],
            nets: Vec::new(),
            items: vec![Item::Comb(vec![Stmt::Case {
                sel: Expr::id("addr"),
                arms,
                default: Box::new(data(Expr::hex(0, w))),
            }])],
        };
        let role = ModuleKind::Rom(table.name.clone());
        self.add(&name, ast, role, true, key);
        name
    }

    /// The AST of plan `k`'s module, added under its name.
    fn block(&mut self, k: usize, plan: &Plan) {
        let net = self.low.net;
        let kind = net.blocks[plan.block].kind;
        let mut ports = Vec::new();
        if plan.clocked {
            ports.push(port(Dir::In, "clk".into(), None, None));
        }
        for (dir, name, f) in self.port_shapes(plan) {
            ports.push(port(dir, name, Some(f.width()), Some(f)));
        }
        let mut body = Body::default();
        let has_logic = self.contents(plan, &mut body);
        for p in &plan.outputs {
            let src = plan.names[&p.tap].clone();
            body.items
                .push(Item::Assign(p.name.clone(), Expr::Ident(src)));
        }
        let ast = body.module(vec![format!("Block `{kind}`.")], ports, false);
        let role = ModuleKind::Block(kind.to_string());
        let (name, key) = (self.names[k].clone(), self.keys[k].clone());
        self.add(&name, ast, role, has_logic, key);
    }

    /// Declarations, child instances, logic and register chains of a plan; returns
    /// whether the module computes anything itself.
    fn contents(&mut self, plan: &Plan, body: &mut Body) -> bool {
        let low_net = self.low.net;
        let net: &Netlist = low_net;
        let stage = &self.low.sched.stage;
        let names = &plan.names;
        let own_stage = |id: NodeId| (id, stage[id]);
        let decl = |kind, width, name: &str, f: Option<Format>| NetDecl {
            kind,
            width,
            name: name.to_string(),
            comment: f.map(|f| f.to_string()),
        };
        // Declarations: own nodes (a `reg` when computed by an always block), register
        // chains, child outputs.
        for &id in &plan.own {
            let n = &net.nodes[id];
            let f = n.fmt;
            if !matches!(n.op, Op::Input(_)) {
                let kind = if matches!(n.op, Op::Lut(..)) {
                    NetKind::Wire
                } else {
                    NetKind::Reg
                };
                let name = &names[&own_stage(id)];
                body.nets.push(decl(kind, f.width(), name, Some(f)));
            }
            for j in 1..=self.low.chain[id] {
                let name = &names[&(id, stage[id] + j)];
                body.nets.push(decl(NetKind::Reg, f.width(), name, None));
            }
        }
        for c in &plan.children {
            for p in &c.outputs {
                let f = net.nodes[p.tap.0].fmt;
                body.nets
                    .push(decl(NetKind::Wire, f.width(), &names[&p.tap], Some(f)));
            }
        }
        // Child instances.
        for c in &plan.children {
            let mut conns: Vec<(String, String)> = Vec::new();
            if c.clocked {
                conns.push(("clk".into(), "clk".into()));
            }
            for p in c.inputs.iter().chain(&c.outputs) {
                conns.push((p.name.clone(), names[&p.tap].clone()));
            }
            body.items.push(Item::Instance {
                module: self.names[c.plan].clone(),
                name: format!("u_{}", escape(&net.blocks[c.block].name)),
                conns,
            });
        }
        // Level = instance crossings (ROMs, child blocks) on the way to a signal; one
        // `always @(*)` per level keeps a block free of a loop through an instance.
        // Registered taps and input ports are level 0.
        let mut level: BTreeMap<Tap, usize> = BTreeMap::new();
        let lv = |level: &BTreeMap<Tap, usize>, t: &Tap| level.get(t).copied().unwrap_or(0);
        let mut order: Vec<(NodeId, Option<usize>)> = plan.own.iter().map(|&i| (i, None)).collect();
        for (k, c) in plan.children.iter().enumerate() {
            order.extend(c.outputs.iter().map(|p| (p.tap.0, Some(k))));
        }
        order.sort();
        for (id, child) in order {
            match child {
                None => {
                    let n = &net.nodes[id];
                    let base =
                        n.op.operands()
                            .iter()
                            .map(|&o| lv(&level, &self.low.tap(o, stage[id])))
                            .max()
                            .unwrap_or(0);
                    level.insert(own_stage(id), base + matches!(n.op, Op::Lut(..)) as usize);
                }
                Some(k) => {
                    let c = &plan.children[k];
                    let l = 1 + c
                        .inputs
                        .iter()
                        .map(|p| lv(&level, &p.tap))
                        .max()
                        .unwrap_or(0);
                    for p in c.outputs.iter().filter(|p| p.tap.0 == id) {
                        level.insert(p.tap, l);
                    }
                }
            }
        }
        let levels = level.values().copied().max().unwrap_or(0);
        let mut comb: Vec<Vec<Stmt>> = vec![Vec::new(); levels + 1];
        let mut has_logic = false;
        for &id in &plan.own {
            let n = &net.nodes[id];
            if matches!(n.op, Op::Input(_)) {
                continue;
            }
            has_logic |= !matches!(n.op, Op::Scale(_) | Op::Slice(..) | Op::Concat(..));
            let l = lv(&level, &own_stage(id));
            let st = stage[id];
            let operands: BTreeMap<NodeId, String> =
                n.op.operands()
                    .into_iter()
                    .map(|a| (a, names[&self.low.tap(a, st)].clone()))
                    .collect();
            let nm = |a: NodeId| operands[&a].clone();
            let y = names[&own_stage(id)].clone();
            if let Op::Lut(a, t) = n.op {
                let rom = self.rom(t);
                body.items.push(Item::Instance {
                    module: rom,
                    name: format!("u_rom_{y}"),
                    conns: vec![("addr".into(), nm(a)), ("data".into(), y.clone())],
                });
                continue;
            }
            let temps = Temps {
                nets: &mut body.nets,
                comb: &mut comb[l],
                unused: &mut body.unused,
            };
            let e = self.node(id, &y, &nm, temps);
            comb[l].push(Stmt::Blocking(y, e));
        }
        for c in comb.into_iter().filter(|c| !c.is_empty()) {
            body.items.push(Item::Comb(c));
        }
        // Register chains.
        for &(id, len) in &plan.chains {
            for j in 1..=len {
                let q = names[&(id, stage[id] + j)].clone();
                let d = names[&(id, stage[id] + j - 1)].clone();
                body.regs.push(Stmt::NonBlocking(q, Expr::Ident(d)));
            }
        }
        // Signals some of whose bits are dropped on purpose (read only through slices,
        // or not at all) go to the `unused_ok` sink; a sink of everything would slow
        // event-driven simulation.
        let mut full: BTreeSet<Tap> = BTreeSet::new();
        for c in &plan.children {
            full.extend(c.inputs.iter().map(|p| p.tap));
        }
        full.extend(plan.outputs.iter().map(|p| p.tap));
        for &(id, len) in &plan.chains {
            full.extend((0..len).map(|j| (id, stage[id] + j)));
        }
        for &u in &plan.own {
            let n = &net.nodes[u];
            if !matches!(n.op, Op::Slice(..)) {
                for a in n.op.operands() {
                    full.insert(self.low.tap(a, stage[u]));
                }
            }
        }
        for (tap, name) in names {
            if !full.contains(tap) {
                body.unused.push(name.clone());
            }
        }
        has_logic
    }

    /// The expression node `id` (named `y`, operands named by `nm`) computes; the
    /// requantizer's temporaries go to `temps`.
    fn node(&mut self, id: NodeId, y: &str, nm: &dyn Fn(NodeId) -> String, temps: Temps) -> Expr {
        let net = self.low.net;
        let n = &net.nodes[id];
        let f = n.fmt;
        let w = f.width();
        let fa = |x: NodeId| net.nodes[x].fmt;
        let signed2 = |op, a: Expr, b: Expr, signed: bool| {
            if signed {
                Expr::bin(op, a.signed(), b.signed())
            } else {
                Expr::bin(op, a, b)
            }
        };
        match n.op {
            Op::Input(_) => unreachable!("inputs are ports of the top module"),
            Op::Lut(..) => unreachable!("a lookup is a ROM instance"),
            Op::Const(c) => Expr::hex(c, w),
            Op::Add(a, b) | Op::Sub(a, b) => {
                let ax = ext(&nm(a), fa(a), w, (f.frac() - fa(a).frac()) as u32);
                let bx = ext(&nm(b), fa(b), w, (f.frac() - fa(b).frac()) as u32);
                let op = if matches!(n.op, Op::Add(..)) {
                    BinOp::Add
                } else {
                    BinOp::Sub
                };
                Expr::bin(op, ax, bx)
            }
            Op::Mul(a, b) => {
                let ax = ext(&nm(a), fa(a), w, 0);
                let bx = ext(&nm(b), fa(b), w, 0);
                signed2(BinOp::Mul, ax, bx, f.signed)
            }
            Op::Neg(a) => Expr::bin(BinOp::Sub, Expr::hex(0, w), ext(&nm(a), fa(a), w, 0)),
            Op::Requant(a, q) => requant(y, &nm(a), fa(a), q, temps),
            Op::Scale(a) => Expr::Ident(nm(a)),
            Op::Lzc(a) => {
                let wa = fa(a).width();
                let mut e = Expr::hex(wa as i128, w);
                for bit in 0..wa {
                    // Built inside out: the most significant set bit wins.
                    e = Expr::cond(
                        Expr::Bit(nm(a), bit),
                        Expr::hex((wa - 1 - bit) as i128, w),
                        e.paren(),
                    );
                }
                e
            }
            Op::Shl(a, s) => Expr::bin(BinOp::Shl, Expr::Ident(nm(a)), Expr::Ident(nm(s))),
            Op::Shr(a, s) => {
                if f.signed {
                    Expr::bin(BinOp::AShr, Expr::Ident(nm(a)).signed(), Expr::Ident(nm(s)))
                } else {
                    Expr::bin(BinOp::Shr, Expr::Ident(nm(a)), Expr::Ident(nm(s)))
                }
            }
            Op::Slice(a, hi, lo) => Expr::Slice(nm(a), hi, lo),
            Op::Concat(a, b) => Expr::Concat(vec![Expr::Ident(nm(a)), Expr::Ident(nm(b))]),
            Op::Cmp(op, a, b) => {
                let c = Format::common(fa(a), fa(b)).expect("checked by the probe");
                let ax = ext(&nm(a), fa(a), c.width(), (c.frac() - fa(a).frac()) as u32);
                let bx = ext(&nm(b), fa(b), c.width(), (c.frac() - fa(b).frac()) as u32);
                let op2 = match op {
                    CmpOp::Lt => BinOp::Lt,
                    CmpOp::Ge => BinOp::Ge,
                    CmpOp::Eq => BinOp::Eq,
                };
                signed2(op2, ax, bx, c.signed && op != CmpOp::Eq)
            }
            Op::Select(c, t, e) => {
                Expr::cond(Expr::Ident(nm(c)), Expr::Ident(nm(t)), Expr::Ident(nm(e)))
            }
        }
    }
}

/// Emit the RTL of one unit: place its registers by the config's `[pipeline]` section
/// (splitting the ops too slow for a stage), then lower and print every module, with the
/// verifier of [`crate::verify`] after splitting, after placement and after printing. `cal` is
/// the delay model's fit to the cell library the clock target is in. Returns the netlist
/// the RTL was printed from (`net`, or `net` with ops split) beside it.
pub fn emit(
    cfg: &Resolved,
    net: Netlist,
    cal: &crate::delay::Calibration,
) -> Result<(Netlist, Rtl), Error> {
    use crate::verify;
    let breach = |pass: &'static str| move |what| Error::Invariant { pass, what };
    let (cut, sched) = crate::pipeline::schedule(cfg, &net, cal)?;
    // The traced netlist itself where nothing was split: no copy.
    let net = match cut {
        std::borrow::Cow::Owned(cut) => {
            verify::check_netlist(&cut).map_err(breach("split netlist"))?;
            cut
        }
        std::borrow::Cow::Borrowed(_) => net,
    };
    verify::check_schedule(&net, &sched).map_err(breach("schedule"))?;
    let rtl = emit_scheduled(cfg, &net, sched)?;
    verify::check(&rtl).map_err(breach("printed RTL"))?;
    Ok((net, rtl))
}

/// Emit the RTL of one unit with a given register schedule, in passes: lowering (every
/// block's plan, checked by [`crate::verify::check_plans`]), sharing and naming (each
/// plan's structural key; equal keys get one module name), then each distinct module's
/// AST, printed.
pub fn emit_scheduled(cfg: &Resolved, net: &Netlist, sched: Schedule) -> Result<Rtl, Error> {
    let unit = net.unit.name().to_string();
    let header = format!(
        "// Generated by {GENERATOR} from config `{}` (hash {}), unit `{unit}`.\n// Do not edit: regenerate with `bumpmux gen`.\n",
        cfg.name,
        cfg.hash()
    );
    let low = Lowering::new(net, &sched);
    let scope = low.scope();
    assert!(
        net.nodes.iter().all(|n| n.block != scope),
        "every operation of a unit belongs to one of its blocks"
    );
    let stages = sched.latency;
    let mut p = Printer {
        low,
        header: header.clone(),
        unit: unit.clone(),
        bodies: HashMap::new(),
        names_used: BTreeMap::new(),
        files: Vec::new(),
        modules: Vec::new(),
        keys: Vec::new(),
        names: Vec::new(),
    };
    // Lowering.
    let mut plans = p.low.lower();
    crate::verify::check_plans(net, &sched, &plans).map_err(|what| Error::Invariant {
        pass: "lowering",
        what,
    })?;
    let plan = plans.pop().expect("the top's plan is last");
    // Sharing and naming, then the AST of each module the first time its name is seen.
    for (k, b) in plans.iter().enumerate() {
        p.share(k, b);
    }
    let mut built = BTreeSet::new();
    for (k, b) in plans.iter().enumerate() {
        if built.insert(p.names[k].clone()) {
            p.block(k, b);
        }
    }
    let clock = match sched.clock_ps {
        Some(c) => format!(" for a {c} ps clock"),
        None => String::new(),
    };
    let comments = vec![
        format!(
            "Unit `{unit}`: latency {stages} cycle(s){clock}; one vector per clock. Data registers"
        ),
        "have no reset; `rst` clears the valid pipeline.".to_string(),
    ];
    let mut ports = Vec::new();
    // The data ports (those with a format) again for the top's key, which the verifier reads.
    let mut data_ports: Vec<(Dir, String, Format)> = Vec::new();
    let mut add = |dir: Dir, name: String, f: Option<Format>| {
        if let Some(f) = f {
            data_ports.push((dir, name.clone(), f));
        }
        ports.push(port(dir, name, f.map(|f| f.width()), f));
    };
    for name in ["clk", "rst", "in_valid"] {
        add(Dir::In, name.into(), None);
    }
    for n in net.nodes.iter() {
        if let Op::Input(i) = n.op {
            add(Dir::In, escape(&net.inputs[i].0), Some(n.fmt));
        }
    }
    add(Dir::Out, "out_valid".into(), None);
    for (oname, id) in &net.outputs {
        add(Dir::Out, escape(oname), Some(net.nodes[*id].fmt));
    }
    let mut body = Body::default();
    p.contents(&plan, &mut body);
    let mut outputs = Vec::new();
    for (oname, id) in &net.outputs {
        let src = plan.names[&p.low.tap(*id, stages)].clone();
        body.items
            .push(Item::Assign(escape(oname), Expr::Ident(src.clone())));
        outputs.push((escape(oname), src));
    }
    // The top's key is for the verifier (a top is never shared): its data ports, and the
    // outputs driven by the assigns above.
    let mut top_key = p.block_key(&plan, "top", &data_ports);
    if let BodyKey::Block { outputs: o, .. } = &mut top_key {
        *o = outputs;
    }
    // Valid pipeline.
    if stages == 0 {
        body.items
            .push(Item::Assign("out_valid".into(), Expr::id("in_valid")));
        // A combinational unit keeps the clock and reset ports for a uniform interface.
        body.unused.extend(["clk".to_string(), "rst".to_string()]);
    } else {
        body.nets.push(NetDecl {
            kind: NetKind::Reg,
            width: stages,
            name: "valid_pipe".into(),
            comment: None,
        });
        let shift = if stages == 1 {
            Expr::id("in_valid")
        } else {
            Expr::Concat(vec![
                Expr::Slice("valid_pipe".into(), stages - 2, 0),
                Expr::id("in_valid"),
            ])
        };
        let load = |e| Box::new(Stmt::NonBlocking("valid_pipe".into(), e));
        body.items.push(Item::Clocked {
            clock: "clk".into(),
            body: vec![Stmt::If(
                Expr::id("rst"),
                load(Expr::hex(0, stages)),
                Some(load(shift)),
            )],
        });
        body.items.push(Item::Assign(
            "out_valid".into(),
            Expr::Bit("valid_pipe".into(), stages - 1),
        ));
    }
    let mut ast = body.module(comments, ports, true);
    ast.name = unit.clone();
    p.files.push(RtlFile {
        module: unit.clone(),
        text: ast.file(&header),
    });
    p.modules.push(Module::new(
        ast,
        ModuleKind::Top,
        false,
        Some(Arc::new(top_key)),
    ));
    let mut files = p.files;
    files.sort_by(|a, b| a.module.cmp(&b.module));
    let mut modules = p.modules;
    modules.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(Rtl {
        top: unit,
        files,
        modules,
        latency: stages,
        schedule: sched,
    })
}
