//! Verilog-2005 printing of lowered module plans ([`crate::lower`]).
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

use crate::lower::{Child, Lowering, Plan, Tap};
use crate::pipeline::Schedule;
use crate::rtl::{BodyKey, Dir, Instance, Module, ModuleKind, Port, Register};
pub use crate::rtl::{Rtl, RtlFile};
use crate::Error;
use hwmodel::datapath::{CmpOp, Quantizer};
use hwmodel::fixed::{Format, Overflow, Quant};
use hwmodel::Resolved;
use ir::{Netlist, NodeId, Op};
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::fmt::Write as _;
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
}

/// A module's body while it is printed.
#[derive(Default)]
struct Body {
    decl: String,
    logic: String,
    regs: String,
    unused: Vec<String>,
    registers: Vec<Register>,
    instances: Vec<Instance>,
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

    /// Register a module body; bodies with equal keys share one module. `{NAME}` in
    /// `body` stands for the module's name.
    fn module(&mut self, kind: &str, body: String, data: Module, key: BodyKey) -> String {
        let key = Arc::new(key);
        if let Some(n) = self.bodies.get(&key) {
            return n.clone();
        }
        let name = self.unique_name(kind);
        let text = format!(
            "{}// module: {name}\n`default_nettype none\n\n{}\n`default_nettype wire\n",
            self.header,
            body.replace("{NAME}", &name)
        );
        self.files.push(RtlFile {
            module: name.clone(),
            text,
        });
        self.modules.push(Module {
            name: name.clone(),
            instances: data
                .instances
                .into_iter()
                .map(|i| Instance {
                    module: i.module.replace("{NAME}", &name),
                    ..i
                })
                .collect(),
            key: Some(key.clone()),
            ..data
        });
        self.bodies.insert(key, name.clone());
        name
    }

    fn rom(&mut self, t: usize) -> String {
        let table = &self.low.net.tables[t];
        let (a, w) = (table.addr_bits, table.fmt.width());
        let mut b = String::new();
        let _ = writeln!(
            b,
            "// ROM `{}`: {} entries of {} ({} bits).",
            table.name,
            table.values.len(),
            table.fmt,
            table.bits()
        );
        let _ = writeln!(
            b,
            "module {{NAME}} (\n    input  wire {} addr,\n    output reg  {} data\n);",
            range(a),
            range(w)
        );
        let _ = writeln!(b, "    always @(*) begin\n        case (addr)");
        for (i, v) in table.values.iter().enumerate() {
            let _ = writeln!(b, "            {a}'d{i}: data = {};", hex(*v, w));
        }
        let _ = writeln!(
            b,
            "            default: data = {};\n        endcase\n    end\nendmodule",
            hex(0, w)
        );
        let kind = format!("rom_{}", table.name);
        let data = Module {
            name: String::new(),
            kind: ModuleKind::Rom(table.name.clone()),
            ports: vec![
                Port {
                    name: "addr".into(),
                    dir: Dir::In,
                    width: a,
                },
                Port {
                    name: "data".into(),
                    dir: Dir::Out,
                    width: w,
                },
            ],
            instances: Vec::new(),
            registers: Vec::new(),
            assigns: Vec::new(),
            has_logic: true,
            key: None,
        };
        let key = self.rom_key(t);
        self.module(&kind, b, data, key)
    }

    /// Lower and print block `b` and everything below it; returns it as a child.
    fn block(&mut self, b: usize) -> Child {
        let kids: Vec<usize> = self.low.net.children(b);
        let children: Vec<Child> = kids.into_iter().map(|c| self.block(c)).collect();
        let plan = self.low.plan(b, children);
        let net = self.low.net;
        let kind = net.blocks[b].kind;
        let mut ports: Vec<(String, String)> = Vec::new();
        let mut port_data = Vec::new();
        let mut port_shapes = Vec::new();
        if plan.clocked {
            ports.push(("input  wire clk".into(), String::new()));
            port_data.push(Port {
                name: "clk".into(),
                dir: Dir::In,
                width: 1,
            });
        }
        for (dir, list) in [(Dir::In, &plan.inputs), (Dir::Out, &plan.outputs)] {
            for p in list {
                let f = net.nodes[p.tap.0].fmt;
                let d = if dir == Dir::In { "input " } else { "output" };
                ports.push((
                    format!("{d} wire {} {}", range(f.width()), p.name),
                    fmt_comment(f),
                ));
                port_data.push(Port {
                    name: p.name.clone(),
                    dir,
                    width: f.width(),
                });
                port_shapes.push((dir, p.name.clone(), f));
            }
        }
        let mut text = format!("// Block `{kind}`.\nmodule {{NAME}} ");
        text += &port_list(&ports);
        let mut body = Body::default();
        let has_logic = self.contents(&plan, &mut body);
        let mut assigns = Vec::new();
        for p in &plan.outputs {
            let src = plan.names[&p.tap].clone();
            let _ = writeln!(body.logic, "    assign {} = {src};", p.name);
            assigns.push((p.name.clone(), src));
        }
        text += &body.decl;
        text += &body.logic;
        if !body.regs.is_empty() {
            let _ = writeln!(
                text,
                "    always @(posedge clk) begin\n{}    end",
                body.regs
            );
        }
        if !body.unused.is_empty() {
            let _ = writeln!(
                text,
                "    wire unused_ok = &{{1'b0, {}}};",
                body.unused.join(", ")
            );
        }
        text += "endmodule\n";
        let data = Module {
            name: String::new(),
            kind: ModuleKind::Block(kind.to_string()),
            ports: port_data,
            instances: body.instances,
            registers: body.registers,
            assigns,
            has_logic,
            key: None,
        };
        let key = self.block_key(&plan, kind, &port_shapes);
        let module = self.module(kind, text, data, key);
        Child {
            block: b,
            module,
            inputs: plan.inputs,
            outputs: plan.outputs,
            clocked: plan.clocked,
        }
    }

    /// Declarations, child instances, logic and register chains of a plan; returns
    /// whether the module computes anything itself.
    fn contents(&mut self, plan: &Plan, body: &mut Body) -> bool {
        let low_net = self.low.net;
        let net: &Netlist = low_net;
        let stage = &self.low.sched.stage;
        let names = &plan.names;
        let own_stage = |id: NodeId| (id, stage[id]);
        // Declarations: own nodes (a `reg` when computed by an always block), register
        // chains, child outputs.
        for &id in &plan.own {
            let n = &net.nodes[id];
            let f = n.fmt;
            if !matches!(n.op, Op::Input(_)) {
                let kind = if matches!(n.op, Op::Lut(..)) {
                    "wire"
                } else {
                    "reg "
                };
                let _ = writeln!(
                    body.decl,
                    "    {kind} {} {};{}",
                    range(f.width()),
                    names[&own_stage(id)],
                    fmt_comment(f)
                );
            }
            for j in 1..=self.low.chain[id] {
                let _ = writeln!(
                    body.decl,
                    "    reg  {} {};",
                    range(f.width()),
                    names[&(id, stage[id] + j)]
                );
            }
        }
        for c in &plan.children {
            for p in &c.outputs {
                let f = net.nodes[p.tap.0].fmt;
                let _ = writeln!(
                    body.decl,
                    "    wire {} {};{}",
                    range(f.width()),
                    names[&p.tap],
                    fmt_comment(f)
                );
            }
        }
        // Child instances.
        for c in &plan.children {
            let inst = format!("u_{}", escape(&net.blocks[c.block].name));
            let mut conns: Vec<(String, String)> = Vec::new();
            if c.clocked {
                conns.push(("clk".into(), "clk".into()));
            }
            for p in c.inputs.iter().chain(&c.outputs) {
                conns.push((p.name.clone(), names[&p.tap].clone()));
            }
            let text: Vec<String> = conns.iter().map(|(p, s)| format!(".{p}({s})")).collect();
            let _ = writeln!(body.logic, "    {} {inst} ({});", c.module, text.join(", "));
            body.instances.push(Instance {
                module: c.module.clone(),
                name: inst,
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
        let mut comb = vec![String::new(); levels + 1];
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
            let mut logic = String::new();
            self.node(
                id,
                &y,
                &nm,
                &mut body.decl,
                &mut logic,
                &mut comb[l],
                &mut body.unused,
            );
            if let Op::Lut(a, t) = n.op {
                let rom = self.rom(t);
                body.instances.push(Instance {
                    module: rom,
                    name: format!("u_rom_{y}"),
                    conns: vec![("addr".into(), nm(a)), ("data".into(), y.clone())],
                });
            }
            body.logic += &logic;
        }
        for c in comb.iter().filter(|c| !c.is_empty()) {
            let _ = write!(body.logic, "    always @(*) begin\n{c}    end\n");
        }
        // Register chains.
        for &(id, len) in &plan.chains {
            let w = net.nodes[id].fmt.width();
            for j in 1..=len {
                let q = names[&(id, stage[id] + j)].clone();
                let d = names[&(id, stage[id] + j - 1)].clone();
                let _ = writeln!(body.regs, "        {q} <= {d};");
                body.registers.push(Register {
                    name: q,
                    width: w,
                    d,
                });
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

    #[allow(clippy::too_many_arguments)]
    fn node(
        &mut self,
        id: NodeId,
        y: &str,
        nm: &dyn Fn(NodeId) -> String,
        decl: &mut String,
        logic: &mut String,
        comb: &mut String,
        unused: &mut Vec<String>,
    ) {
        let net = self.low.net;
        let n = &net.nodes[id];
        let f = n.fmt;
        let w = f.width();
        let fa = |x: NodeId| net.nodes[x].fmt;
        let expr = match n.op {
            Op::Input(_) => unreachable!("inputs are ports of the top module"),
            Op::Const(c) => hex(c, w),
            Op::Add(a, b) | Op::Sub(a, b) => {
                let ax = ext(&nm(a), fa(a), w, (f.frac() - fa(a).frac()) as u32);
                let bx = ext(&nm(b), fa(b), w, (f.frac() - fa(b).frac()) as u32);
                let op = if matches!(n.op, Op::Add(..)) {
                    "+"
                } else {
                    "-"
                };
                format!("{ax} {op} {bx}")
            }
            Op::Mul(a, b) => {
                let ax = ext(&nm(a), fa(a), w, 0);
                let bx = ext(&nm(b), fa(b), w, 0);
                if f.signed {
                    format!("$signed({ax}) * $signed({bx})")
                } else {
                    format!("{ax} * {bx}")
                }
            }
            Op::Neg(a) => format!("{} - {}", hex(0, w), ext(&nm(a), fa(a), w, 0)),
            Op::Requant(a, q) => requant(y, &nm(a), fa(a), q, decl, comb, unused),
            Op::Scale(a) => nm(a),
            Op::Lzc(a) => {
                let wa = fa(a).width();
                let mut e = hex(wa as i128, w);
                for bit in 0..wa {
                    // Built inside out: the most significant set bit wins.
                    e = format!(
                        "{}[{bit}] ? {} : ({e})",
                        nm(a),
                        hex((wa - 1 - bit) as i128, w)
                    );
                }
                e
            }
            Op::Shl(a, s) => format!("{} << {}", nm(a), nm(s)),
            Op::Shr(a, s) => {
                if f.signed {
                    format!("$signed({}) >>> {}", nm(a), nm(s))
                } else {
                    format!("{} >> {}", nm(a), nm(s))
                }
            }
            Op::Slice(a, hi, lo) => format!("{}[{hi}:{lo}]", nm(a)),
            Op::Concat(a, b) => format!("{{{}, {}}}", nm(a), nm(b)),
            Op::Cmp(op, a, b) => {
                let c = Format::common(fa(a), fa(b)).expect("checked by the probe");
                let ax = ext(&nm(a), fa(a), c.width(), (c.frac() - fa(a).frac()) as u32);
                let bx = ext(&nm(b), fa(b), c.width(), (c.frac() - fa(b).frac()) as u32);
                let sym = match op {
                    CmpOp::Lt => "<",
                    CmpOp::Ge => ">=",
                    CmpOp::Eq => "==",
                };
                if c.signed && op != CmpOp::Eq {
                    format!("$signed({ax}) {sym} $signed({bx})")
                } else {
                    format!("{ax} {sym} {bx}")
                }
            }
            Op::Select(c, t, e) => format!("{} ? {} : {}", nm(c), nm(t), nm(e)),
            Op::Lut(a, t) => {
                let rom = self.rom(t);
                let _ = writeln!(logic, "    {rom} u_rom_{y} (.addr({}), .data({y}));", nm(a));
                return;
            }
        };
        let _ = writeln!(comb, "        {y} = {expr};");
    }
}

fn fmt_comment(f: Format) -> String {
    format!("  // {f}")
}

/// A port list, one port a line, each line's comment after its comma.
fn port_list(ports: &[(String, String)]) -> String {
    let mut s = String::from("(\n");
    for (k, (decl, comment)) in ports.iter().enumerate() {
        let comma = if k + 1 < ports.len() { "," } else { "" };
        let _ = writeln!(s, "    {decl}{comma}{comment}");
    }
    s + ");\n"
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
    let rtl = emit_scheduled(cfg, &net, sched);
    verify::check(&rtl).map_err(breach("printed RTL"))?;
    Ok((net, rtl))
}

/// Emit the RTL of one unit with a given register schedule.
pub fn emit_scheduled(cfg: &Resolved, net: &Netlist, sched: Schedule) -> Rtl {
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
    };
    let children: Vec<Child> = net
        .children(scope)
        .into_iter()
        .map(|c| p.block(c))
        .collect();
    let plan = p.low.plan(0, children);
    let mut top = String::new();
    let _ = writeln!(
        top,
        "{header}// module: {unit} (top)\n`default_nettype none\n"
    );
    let clock = match sched.clock_ps {
        Some(c) => format!(" for a {c} ps clock"),
        None => String::new(),
    };
    let _ = writeln!(
        top,
        "// Unit `{unit}`: latency {stages} cycle(s){clock}; one vector per clock. Data registers\n// have no reset; `rst` clears the valid pipeline."
    );
    let mut ports: Vec<(String, String)> = Vec::new();
    let mut port_data = Vec::new();
    // The data ports (those with a format) again for the top's key, which the verifier reads.
    let mut data_ports: Vec<(Dir, String, Format)> = Vec::new();
    let mut port =
        |ports: &mut Vec<(String, String)>, dir: Dir, name: String, f: Option<Format>| {
            let d = if dir == Dir::In { "input " } else { "output" };
            let width = f.map(|f| f.width()).unwrap_or(1);
            match f {
                Some(f) => {
                    ports.push((format!("{d} wire {} {name}", range(width)), fmt_comment(f)));
                    data_ports.push((dir, name.clone(), f));
                }
                None => ports.push((format!("{d} wire {name}"), String::new())),
            }
            port_data.push(Port { name, dir, width });
        };
    for name in ["clk", "rst", "in_valid"] {
        port(&mut ports, Dir::In, name.into(), None);
    }
    for n in net.nodes.iter() {
        if let Op::Input(i) = n.op {
            port(&mut ports, Dir::In, escape(&net.inputs[i].0), Some(n.fmt));
        }
    }
    port(&mut ports, Dir::Out, "out_valid".into(), None);
    for (oname, id) in &net.outputs {
        port(
            &mut ports,
            Dir::Out,
            escape(oname),
            Some(net.nodes[*id].fmt),
        );
    }
    top += &format!("module {unit} ");
    top += &port_list(&ports);
    let mut body = Body::default();
    p.contents(&plan, &mut body);
    let mut assigns = Vec::new();
    for (oname, id) in &net.outputs {
        let src = plan.names[&p.low.tap(*id, stages)].clone();
        let _ = writeln!(body.logic, "    assign {} = {src};", escape(oname));
        assigns.push((escape(oname), src));
    }
    // The top's key is for the verifier (a top is never shared): its data ports, and the
    // outputs driven by the assigns above.
    let mut top_key = p.block_key(&plan, "top", &data_ports);
    if let BodyKey::Block { outputs, .. } = &mut top_key {
        *outputs = assigns.clone();
    }
    // Valid pipeline.
    if stages == 0 {
        let _ = writeln!(body.logic, "    assign out_valid = in_valid;");
        assigns.push(("out_valid".into(), "in_valid".into()));
        // A combinational unit keeps the clock and reset ports for a uniform interface.
        body.unused.extend(["clk".to_string(), "rst".to_string()]);
    } else {
        let _ = writeln!(body.decl, "    reg  {} valid_pipe;", range(stages));
        let shift = if stages == 1 {
            "in_valid".to_string()
        } else {
            format!("{{valid_pipe[{}:0], in_valid}}", stages - 2)
        };
        let _ = writeln!(
            body.logic,
            "    always @(posedge clk) begin\n        if (rst) valid_pipe <= {};\n        else valid_pipe <= {shift};\n    end",
            hex(0, stages)
        );
        let _ = writeln!(
            body.logic,
            "    assign out_valid = valid_pipe[{}];",
            stages - 1
        );
        body.registers.push(Register {
            name: "valid_pipe".into(),
            width: stages,
            d: "in_valid".into(),
        });
    }
    if !body.regs.is_empty() {
        let _ = writeln!(
            body.logic,
            "    always @(posedge clk) begin\n{}    end",
            body.regs
        );
    }
    top += &body.decl;
    top += &body.logic;
    if !body.unused.is_empty() {
        let _ = writeln!(
            top,
            "    wire unused_ok = &{{1'b0, {}}};",
            body.unused.join(", ")
        );
    }
    top += "endmodule\n\n`default_nettype wire\n";
    p.files.push(RtlFile {
        module: unit.clone(),
        text: top,
    });
    p.modules.push(Module {
        name: unit.clone(),
        kind: ModuleKind::Top,
        ports: port_data,
        instances: body.instances,
        registers: body.registers,
        assigns,
        has_logic: false,
        key: Some(Arc::new(top_key)),
    });
    let mut files = p.files;
    files.sort_by(|a, b| a.module.cmp(&b.module));
    let mut modules = p.modules;
    modules.sort_by(|a, b| a.name.cmp(&b.name));
    Rtl {
        top: unit,
        files,
        modules,
        latency: stages,
        schedule: sched,
    }
}
