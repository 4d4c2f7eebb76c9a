//! Verilog-2005 emission of a netlist.
//!
//! * One module per file, named after the module; one top module per unit, one module
//!   per distinct block body (identical bodies, such as the normalizers of equal input
//!   width, share a module) and one ROM module per table.
//! * Every operator works on operands explicitly extended to the result width by
//!   concatenation (`{{k{a[W-1]}}, a}`), so no result depends on Verilog's context-dependent
//!   width rules.
//! * Local names are canonical (ports `i0..`, `o0..`, wires `v_<k>[_label]`), so the text
//!   depends only on structure: the same config gives byte-identical files.
//! * Pipelining: register stages sit between the unit's top-level blocks, placed by
//!   estimated logic depth and balanced so every path from input to output has the
//!   same latency.

use crate::ir::{Netlist, NodeId, Op};
use hwmodel::datapath::{CmpOp, Quantizer};
use hwmodel::fixed::{Format, Overflow, Quant};
use hwmodel::Resolved;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

pub const GENERATOR: &str = concat!("bumpmux ", env!("CARGO_PKG_VERSION"));

/// One emitted file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RtlFile {
    pub module: String,
    pub text: String,
}

/// The RTL of one unit.
#[derive(Debug, Clone)]
pub struct Rtl {
    pub top: String,
    /// Sorted by module name.
    pub files: Vec<RtlFile>,
    /// Register stages from inputs to outputs.
    pub latency: u32,
    /// Estimated logic depth of the deepest stage (abstract gate levels).
    pub stage_depth: u32,
    /// Estimated logic depth of the whole unit without registers.
    pub total_depth: u32,
}

const KEYWORDS: &[&str] = &[
    "always",
    "and",
    "assign",
    "automatic",
    "begin",
    "buf",
    "case",
    "casex",
    "casez",
    "cell",
    "cmos",
    "config",
    "deassign",
    "default",
    "defparam",
    "design",
    "disable",
    "edge",
    "else",
    "end",
    "endcase",
    "endconfig",
    "endfunction",
    "endgenerate",
    "endmodule",
    "endprimitive",
    "endspecify",
    "endtable",
    "endtask",
    "event",
    "for",
    "force",
    "forever",
    "fork",
    "function",
    "generate",
    "genvar",
    "highz0",
    "highz1",
    "if",
    "ifnone",
    "incdir",
    "include",
    "initial",
    "inout",
    "input",
    "instance",
    "integer",
    "join",
    "large",
    "liblist",
    "library",
    "localparam",
    "macromodule",
    "medium",
    "module",
    "nand",
    "negedge",
    "nmos",
    "nor",
    "noshowcancelled",
    "not",
    "notif0",
    "notif1",
    "or",
    "output",
    "parameter",
    "pmos",
    "posedge",
    "primitive",
    "pull0",
    "pull1",
    "pulldown",
    "pullup",
    "pulsestyle_ondetect",
    "pulsestyle_onevent",
    "rcmos",
    "real",
    "realtime",
    "reg",
    "release",
    "repeat",
    "rnmos",
    "rpmos",
    "rtran",
    "rtranif0",
    "rtranif1",
    "scalared",
    "showcancelled",
    "signed",
    "small",
    "specify",
    "specparam",
    "strong0",
    "strong1",
    "supply0",
    "supply1",
    "table",
    "task",
    "time",
    "tran",
    "tranif0",
    "tranif1",
    "tri",
    "tri0",
    "tri1",
    "triand",
    "trior",
    "trireg",
    "unsigned",
    "use",
    "uwire",
    "vectored",
    "wait",
    "wand",
    "weak0",
    "weak1",
    "while",
    "wire",
    "wor",
    "xnor",
    "xor",
    "logic",
    "bit",
    "byte",
    "int",
    "clk",
    "rst",
];

/// A legal, non-reserved Verilog identifier for a user-visible name.
pub fn escape(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, 'p');
    }
    if KEYWORDS.contains(&s.as_str()) || s.starts_with("v_") || s.starts_with("unused") {
        s.push_str("_p");
    }
    s
}

fn range(w: u32) -> String {
    format!("[{}:0]", w - 1)
}

fn hex(raw: i128, w: u32) -> String {
    let mask = if w >= 128 {
        u128::MAX
    } else {
        (1u128 << w) - 1
    };
    format!("{w}'h{:x}", (raw as u128) & mask)
}

/// `a` (format `f`) as a `to`-bit expression: `shl` zero bits appended below, then
/// sign- or zero-extended above according to `f`'s signedness.
fn ext(a: &str, f: Format, to: u32, shl: u32) -> String {
    let w = f.width();
    assert!(to >= w + shl, "extension {a}: {w} + {shl} > {to}");
    let k = to - w - shl;
    let mut parts = Vec::new();
    if k > 0 {
        let bit = if f.signed {
            format!("{a}[{}]", w - 1)
        } else {
            "1'b0".to_string()
        };
        parts.push(if k == 1 {
            bit
        } else {
            format!("{{{k}{{{bit}}}}}")
        });
    }
    parts.push(a.to_string());
    if shl > 0 {
        parts.push(format!("{{{shl}{{1'b0}}}}"));
    }
    if parts.len() == 1 {
        parts.pop().expect("one part")
    } else {
        format!("{{{}}}", parts.join(", "))
    }
}

/// Estimated logic depth of one node, in abstract gate levels (for stage placement).
fn node_depth(net: &Netlist, id: NodeId) -> u32 {
    let n = &net.nodes[id];
    let lg = |w: u32| 32 - w.max(1).leading_zeros();
    let w = n.fmt.width();
    match n.op {
        Op::Input(_) | Op::Const(_) | Op::Scale(_) | Op::Slice(..) => 0,
        Op::Add(..) | Op::Sub(..) | Op::Neg(_) => lg(w) + 2,
        Op::Mul(a, b) => {
            let (wa, wb) = (net.nodes[a].fmt.width(), net.nodes[b].fmt.width());
            2 * lg(wa.min(wb)) + lg(w) + 4
        }
        Op::Requant(a, _) => lg(net.nodes[a].fmt.width()) + 4,
        Op::Lzc(a) => lg(net.nodes[a].fmt.width()) + 2,
        Op::Shl(_, s) | Op::Shr(_, s) => net.nodes[s].fmt.width() + 1,
        Op::Cmp(..) => lg(w) + 2,
        Op::Select(..) => 1,
        Op::Lut(a, _) => net.nodes[a].fmt.width() + 1,
    }
}

/// Arrival depth of every node from the inputs.
fn arrivals(net: &Netlist) -> Vec<u32> {
    let mut at = vec![0u32; net.nodes.len()];
    for id in 0..net.nodes.len() {
        let start = net.nodes[id]
            .op
            .operands()
            .iter()
            .map(|&o| at[o])
            .max()
            .unwrap_or(0);
        at[id] = start + node_depth(net, id);
    }
    at
}

struct Emitter<'a> {
    net: &'a Netlist,
    header: String,
    unit: String,
    /// Module text (without name) -> module name, for sharing identical bodies.
    bodies: BTreeMap<String, String>,
    names_used: BTreeMap<String, usize>,
    files: Vec<RtlFile>,
    users: Vec<Vec<NodeId>>,
    outputs: BTreeSet<NodeId>,
}

impl Emitter<'_> {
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

    /// Register a module body; identical bodies share one module. `{NAME}` in `body`
    /// stands for the module's name.
    fn module(&mut self, kind: &str, body: String) -> String {
        if let Some(n) = self.bodies.get(&body) {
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
        self.bodies.insert(body, name.clone());
        name
    }

    fn rom(&mut self, t: usize) -> String {
        let table = &self.net.tables[t];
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
        self.module(&kind, b)
    }

    /// Emit the module for block `b` (all nodes within it); returns its name and its
    /// input and output node lists.
    fn block(&mut self, b: usize) -> (String, Vec<NodeId>, Vec<NodeId>) {
        let net = self.net;
        let inside = |id: NodeId| net.within(net.nodes[id].block, b);
        let members: Vec<NodeId> = (0..net.nodes.len()).filter(|&i| inside(i)).collect();
        let mut ins = BTreeSet::new();
        let mut outs = BTreeSet::new();
        for &id in &members {
            for o in net.nodes[id].op.operands() {
                if !inside(o) {
                    ins.insert(o);
                }
            }
            if self.outputs.contains(&id) || self.users[id].iter().any(|&u| !inside(u)) {
                outs.insert(id);
            }
        }
        let ins: Vec<NodeId> = ins.into_iter().collect();
        let outs: Vec<NodeId> = outs.into_iter().collect();
        let mut names: BTreeMap<NodeId, String> = BTreeMap::new();
        for (k, &i) in ins.iter().enumerate() {
            names.insert(i, format!("i{k}"));
        }
        let mut body = String::new();
        let kind = net.blocks[b].kind;
        let _ = writeln!(body, "// Block `{kind}`.");
        let mut ports = Vec::new();
        for (k, &i) in ins.iter().enumerate() {
            let f = net.nodes[i].fmt;
            ports.push((
                format!("input  wire {} i{k}", range(f.width())),
                fmt_comment(f),
            ));
        }
        for (k, &o) in outs.iter().enumerate() {
            let f = net.nodes[o].fmt;
            ports.push((
                format!("output wire {} o{k}", range(f.width())),
                fmt_comment(f),
            ));
        }
        body += "module {NAME} ";
        body += &port_list(&ports);
        let (decl, logic, unused) = self.contents(b, &members, &mut names, &outs);
        body += &decl;
        body += &logic;
        for (k, &o) in outs.iter().enumerate() {
            let _ = writeln!(body, "    assign o{k} = {};", names[&o]);
        }
        if !unused.is_empty() {
            let _ = writeln!(
                body,
                "    wire unused_ok = &{{1'b0, {}}};",
                unused.join(", ")
            );
        }
        body += "endmodule\n";
        let name = self.module(kind, body);
        (name, ins, outs)
    }

    /// Declarations and logic for the nodes directly in `b`, and instances of its children.
    fn contents(
        &mut self,
        b: usize,
        members: &[NodeId],
        names: &mut BTreeMap<NodeId, String>,
        outs: &[NodeId],
    ) -> (String, String, Vec<String>) {
        let net = self.net;
        let children = net.children(b);
        let built: Vec<(usize, String, Vec<NodeId>, Vec<NodeId>)> = children
            .iter()
            .map(|&c| {
                let (m, i, o) = self.block(c);
                (c, m, i, o)
            })
            .collect();
        // Wires here: this block's own nodes and its children's outputs, named in id order.
        let mut here: BTreeSet<NodeId> = members
            .iter()
            .copied()
            .filter(|&id| net.nodes[id].block == b)
            .collect();
        for (_, _, _, couts) in &built {
            here.extend(couts.iter().copied());
        }
        let mut decl = String::new();
        let mut logic = String::new();
        let mut unused = Vec::new();
        for (local, &id) in here.iter().enumerate() {
            let label = net.nodes[id]
                .label
                .as_deref()
                .map(|l| format!("_{}", escape(l)))
                .unwrap_or_default();
            let name = format!("v_{local}{label}");
            let f = net.nodes[id].fmt;
            // Own logic is evaluated in one `always @(*)` in topological order, so an
            // event-driven simulator computes each node once per input change.
            let own = net.nodes[id].block == b && !matches!(net.nodes[id].op, Op::Lut(..));
            let kind = if own { "reg " } else { "wire" };
            let _ = writeln!(
                decl,
                "    {kind} {} {name};{}",
                range(f.width()),
                fmt_comment(f)
            );
            names.insert(id, name);
        }
        for (c, module, cins, couts) in &built {
            let mut conns = Vec::new();
            for (k, i) in cins.iter().enumerate() {
                conns.push(format!(".i{k}({})", names[i]));
            }
            for (k, o) in couts.iter().enumerate() {
                conns.push(format!(".o{k}({})", names[o]));
            }
            let _ = writeln!(
                logic,
                "    {module} u_{} ({});",
                escape(&net.blocks[*c].name),
                conns.join(", ")
            );
        }
        // Level = instance crossings (ROMs, child blocks) on the way to a node. One
        // `always @(*)` per level keeps each block free of a loop through an instance.
        let mut level: BTreeMap<NodeId, usize> = BTreeMap::new();
        let lv = |level: &BTreeMap<NodeId, usize>, x: NodeId| level.get(&x).copied().unwrap_or(0);
        for &id in &here {
            let n = &net.nodes[id];
            let l = if n.block == b {
                let base =
                    n.op.operands()
                        .iter()
                        .map(|&o| lv(&level, o))
                        .max()
                        .unwrap_or(0);
                base + matches!(n.op, Op::Lut(..)) as usize
            } else {
                let (_, _, cins, _) = built
                    .iter()
                    .find(|(_, _, _, o)| o.contains(&id))
                    .expect("child output");
                1 + cins.iter().map(|&i| lv(&level, i)).max().unwrap_or(0)
            };
            level.insert(id, l);
        }
        let levels = level.values().copied().max().unwrap_or(0);
        let mut comb = vec![String::new(); levels + 1];
        for &id in members.iter().filter(|&&id| net.nodes[id].block == b) {
            let l = lv(&level, id);
            self.node(id, names, &mut decl, &mut logic, &mut comb[l], &mut unused);
        }
        for c in comb.iter().filter(|c| !c.is_empty()) {
            let _ = write!(logic, "    always @(*) begin\n{c}    end\n");
        }
        // Signals some of whose bits are dropped on purpose (read only through slices) go to
        // the `unused_ok` sink; a sink of everything would slow event-driven simulation.
        let child_inputs: BTreeSet<NodeId> = built
            .iter()
            .flat_map(|(_, _, i, _)| i.iter().copied())
            .collect();
        let candidates: Vec<NodeId> = names.keys().copied().collect();
        for id in candidates {
            let full = child_inputs.contains(&id)
                || outs.contains(&id)
                || members.iter().any(|&u| {
                    net.nodes[u].block == b
                        && !matches!(net.nodes[u].op, Op::Slice(..))
                        && net.nodes[u].op.operands().contains(&id)
                });
            if !full {
                unused.push(names[&id].clone());
            }
        }
        (decl, logic, unused)
    }

    fn node(
        &mut self,
        id: NodeId,
        names: &BTreeMap<NodeId, String>,
        decl: &mut String,
        logic: &mut String,
        comb: &mut String,
        unused: &mut Vec<String>,
    ) {
        let net = self.net;
        let n = &net.nodes[id];
        let y = &names[&id];
        let f = n.fmt;
        let w = f.width();
        let nm = |x: NodeId| names[&x].clone();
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

/// Requantization logic: rounding of the dropped fraction bits by `q.quant`, then the
/// overflow mode. Mirrors `hwmodel::fixed::requantize` bit for bit.
fn requant(
    y: &str,
    a: &str,
    fa: Format,
    q: Quantizer,
    decl: &mut String,
    comb: &mut String,
    unused: &mut Vec<String>,
) -> String {
    let to = q.fmt;
    let w = to.width();
    let d = to.frac() - fa.frac();
    let mut wire = |suffix: &str, width: u32, e: String| -> String {
        let name = format!("{y}_{suffix}");
        let _ = writeln!(decl, "    reg  {} {name};", range(width));
        let _ = writeln!(comb, "        {name} = {e};");
        name
    };
    // Step 1: the value at the target's binary point, rounded: `r` of width `wr`, with the
    // source's signedness.
    let (r, wr) = if d >= 0 {
        let wr = fa.width() + d as u32;
        (wire("r", wr, ext(a, fa, wr, d as u32)), wr)
    } else {
        let s = (-d) as u32;
        let we = fa.width().max(s + 1);
        let ae = wire("e", we, ext(a, fa, we, 0));
        let wf = we - s;
        let half = format!("{ae}[{}]", s - 1);
        let sticky = if s >= 2 {
            format!("(|{ae}[{}:0])", s - 2)
        } else {
            "1'b0".into()
        };
        let neg = if fa.signed {
            format!("{ae}[{}]", we - 1)
        } else {
            "1'b0".into()
        };
        let lsb = format!("{ae}[{s}]");
        let inc = match q.quant {
            Quant::Trn => "1'b0".to_string(),
            Quant::TrnZero => format!("{neg} & ({half} | {sticky})"),
            Quant::Rnd => half.clone(),
            Quant::RndZero => format!("{half} & ({sticky} | {neg})"),
            Quant::RndInf => format!("{half} & ({sticky} | ~{neg})"),
            Quant::RndMinInf => format!("{half} & {sticky}"),
            Quant::RndConv => format!("{half} & ({sticky} | {lsb})"),
            Quant::RndConvOdd => format!("{half} & ({sticky} | ~{lsb})"),
        };
        let inc = wire("inc", 1, inc);
        // TRN reads none of the dropped bits and RND only the half bit.
        if q.quant == Quant::Trn || (q.quant == Quant::Rnd && s >= 2) {
            unused.push(ae.clone());
        }
        let floor_f = Format {
            signed: fa.signed,
            width: wf as u8,
            frac: 0,
        };
        let fl = wire("f", wf, format!("{ae}[{}:{s}]", we - 1));
        let wr = wf + 1;
        (
            wire(
                "r",
                wr,
                format!(
                    "{} + {}",
                    ext(&fl, floor_f, wr, 0),
                    ext(&inc, Format::bool(), wr, 0)
                ),
            ),
            wr,
        )
    };
    // Step 2: overflow. If the rounded range always fits, the low bits are the result.
    let rf = Format {
        signed: fa.signed,
        width: wr as u8,
        frac: 0,
    };
    let (rmin, rmax) = (rf.min_raw(), rf.max_raw());
    let fits = rmin >= to.min_raw() && rmax <= to.max_raw() && q.overflow != Overflow::SatSym;
    if fits || q.overflow == Overflow::Wrap {
        if wr > w {
            unused.push(r.clone());
        }
        return if wr >= w {
            format!("{r}[{}:0]", w - 1)
        } else {
            ext(&r, rf, w, 0)
        };
    }
    let wx = wr.max(w + 2);
    let rx = if wx > wr {
        wire("x", wx, ext(&r, rf, wx, 0))
    } else {
        r
    };
    let low = format!("{rx}[{}:0]", w - 1);
    let (hi, lo) = match (fa.signed, to.signed) {
        (true, true) => (
            format!("~{rx}[{}] & (|{rx}[{}:{}])", wx - 1, wx - 2, w - 1),
            format!("{rx}[{}] & ~(&{rx}[{}:{}])", wx - 1, wx - 2, w - 1),
        ),
        (true, false) => (
            format!("~{rx}[{}] & (|{rx}[{}:{w}])", wx - 1, wx - 2),
            format!("{rx}[{}]", wx - 1),
        ),
        (false, true) => (format!("|{rx}[{}:{}]", wx - 1, w - 1), "1'b0".to_string()),
        (false, false) => (format!("|{rx}[{}:{w}]", wx - 1), "1'b0".to_string()),
    };
    let hi = wire("hi", 1, hi);
    let lo = wire("lo", 1, lo);
    let (max, min) = (hex(to.max_raw(), w), hex(to.min_raw(), w));
    match q.overflow {
        Overflow::Wrap => unreachable!("handled above"),
        Overflow::Sat => format!("{hi} ? {max} : ({lo} ? {min} : {low})"),
        Overflow::SatZero => format!("({hi} | {lo}) ? {} : {low}", hex(0, w)),
        Overflow::SatSym => {
            if to.signed {
                let negmax = hex(-to.max_raw(), w);
                format!("{hi} ? {max} : (({lo} | ({low} == {min})) ? {negmax} : {low})")
            } else {
                format!("{hi} ? {max} : ({lo} ? {min} : {low})")
            }
        }
    }
}

/// Pipeline stage of each of the unit's top-level blocks, and the stage count.
fn place_stages(
    net: &Netlist,
    cfg: &Resolved,
    scope: usize,
) -> (BTreeMap<usize, u32>, u32, u32, u32) {
    let at = arrivals(net);
    let total = net
        .outputs
        .iter()
        .map(|&(_, id)| at[id])
        .max()
        .unwrap_or(0)
        .max(1);
    let stages = match cfg.pipeline_target_depth {
        Some(t) => total.div_ceil(t).saturating_sub(1),
        None => cfg.pipeline_stages,
    };
    let mut place = BTreeMap::new();
    let mut bounds: BTreeMap<usize, (u32, u32)> = BTreeMap::new();
    for c in net.children(scope) {
        let mut start = u32::MAX;
        let mut end = 0;
        for (id, n) in net.nodes.iter().enumerate() {
            if net.within(n.block, c) {
                let s = n.op.operands().iter().map(|&o| at[o]).max().unwrap_or(0);
                start = start.min(s);
                end = end.max(at[id]);
            }
        }
        bounds.insert(c, (start.min(end), end));
    }
    for (&c, &(s, e)) in &bounds {
        let mid = (s + e) as u64;
        // Monotone along every edge: a consumer starts after its producer ends.
        let st = ((stages as u64 + 1) * mid / (2 * total as u64)).min(stages as u64) as u32;
        place.insert(c, st);
    }
    // Deepest stage: per stage, the spread of arrival depths of its blocks.
    let mut depth = 0;
    for st in 0..=stages {
        let (mut lo, mut hi) = (u32::MAX, 0);
        for (&c, &(s, e)) in &bounds {
            if place[&c] == st {
                lo = lo.min(s);
                hi = hi.max(e);
            }
        }
        if hi >= lo && lo != u32::MAX {
            depth = depth.max(hi - lo);
        }
    }
    (place, stages, depth, total)
}

/// Emit the RTL of one unit.
pub fn emit(cfg: &Resolved, net: &Netlist) -> Rtl {
    let unit = net.unit.name().to_string();
    let header = format!(
        "// Generated by {GENERATOR} from config `{}` (hash {}), unit `{unit}`.\n// Do not edit: regenerate with `bumpmux gen`.\n",
        cfg.name,
        cfg.hash()
    );
    let mut users = vec![Vec::new(); net.nodes.len()];
    for (id, n) in net.nodes.iter().enumerate() {
        for o in n.op.operands() {
            users[o].push(id);
        }
    }
    let outputs: BTreeSet<NodeId> = net.outputs.iter().map(|&(_, id)| id).collect();
    let mut em = Emitter {
        net,
        header: header.clone(),
        unit: unit.clone(),
        bodies: BTreeMap::new(),
        names_used: BTreeMap::new(),
        files: Vec::new(),
        users,
        outputs,
    };
    // The unit's scope is block 1 (the first child of the root); its children are the
    // pipelined blocks, instantiated directly by the top module.
    let scope = net.children(0).first().copied().expect("unit scope");
    assert!(
        net.nodes.iter().all(|n| n.block != scope),
        "every operation of a unit belongs to one of its blocks"
    );
    let (place, stages, stage_depth, total_depth) = place_stages(net, cfg, scope);
    let mut top = String::new();
    let _ = writeln!(
        top,
        "{header}// module: {unit} (top)\n`default_nettype none\n"
    );
    let _ = writeln!(
        top,
        "// Unit `{unit}`: latency {stages} cycle(s); one vector per clock. Data registers have no\n// reset; `rst` clears the valid pipeline."
    );
    let mut ports: Vec<(String, String)> = ["clk", "rst", "in_valid"]
        .iter()
        .map(|p| (format!("input  wire {p}"), String::new()))
        .collect();
    let mut names: BTreeMap<NodeId, String> = BTreeMap::new();
    let mut stage_of: BTreeMap<NodeId, u32> = BTreeMap::new();
    for (id, n) in net.nodes.iter().enumerate() {
        if let Op::Input(i) = n.op {
            let pname = escape(&net.inputs[i].0);
            ports.push((
                format!("input  wire {} {pname}", range(n.fmt.width())),
                fmt_comment(n.fmt),
            ));
            names.insert(id, pname);
            stage_of.insert(id, 0);
        }
    }
    ports.push(("output wire out_valid".into(), String::new()));
    for (oname, id) in &net.outputs {
        let f = net.nodes[*id].fmt;
        ports.push((
            format!("output wire {} {}", range(f.width()), escape(oname)),
            fmt_comment(f),
        ));
    }
    top += &format!("module {unit} ");
    top += &port_list(&ports);
    let mut decl = String::new();
    let mut logic = String::new();
    let mut unused: Vec<String> = Vec::new();
    let mut regs: BTreeMap<(NodeId, u32), String> = BTreeMap::new();
    let mut reg_logic = String::new();
    // Delayed copy of node `id` by `k` stages (a shared chain per node).
    let mut delayed =
        |id: NodeId, k: u32, names: &BTreeMap<NodeId, String>, decl: &mut String| -> String {
            let mut cur = names[&id].clone();
            for j in 1..=k {
                let key = (id, j);
                if let Some(r) = regs.get(&key) {
                    cur = r.clone();
                    continue;
                }
                let r = format!("v_{}_d{j}", escape(&names[&id]));
                let wdt = net.nodes[id].fmt.width();
                let _ = writeln!(decl, "    reg  {} {r};", range(wdt));
                let _ = writeln!(reg_logic, "        {r} <= {cur};");
                regs.insert(key, r.clone());
                cur = r;
            }
            cur
        };
    let mut local = 0;
    for c in net.children(scope) {
        let (module, cins, couts) = em.block(c);
        // A block never runs before its producers, whatever the depth estimate says.
        let st = cins
            .iter()
            .map(|i| stage_of[i])
            .max()
            .unwrap_or(0)
            .max(place[&c]);
        let mut conns = Vec::new();
        for (k, i) in cins.iter().enumerate() {
            let k_del = st - stage_of[i];
            let src = delayed(*i, k_del, &names, &mut decl);
            conns.push(format!(".i{k}({src})"));
        }
        for (k, o) in couts.iter().enumerate() {
            let f = net.nodes[*o].fmt;
            let nm = format!("v_{local}");
            local += 1;
            let _ = writeln!(
                decl,
                "    wire {} {nm};{}",
                range(f.width()),
                fmt_comment(f)
            );
            names.insert(*o, nm.clone());
            stage_of.insert(*o, st);
            conns.push(format!(".o{k}({nm})"));
        }
        let _ = writeln!(
            logic,
            "    {module} u_{} ({});",
            escape(&net.blocks[c].name),
            conns.join(", ")
        );
    }
    for (oname, id) in &net.outputs {
        let src = delayed(*id, stages - stage_of[id], &names, &mut decl);
        let _ = writeln!(logic, "    assign {} = {src};", escape(oname));
    }
    // Valid pipeline.
    if stages == 0 {
        let _ = writeln!(logic, "    assign out_valid = in_valid;");
    } else {
        let _ = writeln!(decl, "    reg  {} valid_pipe;", range(stages));
        let shift = if stages == 1 {
            "in_valid".to_string()
        } else {
            format!("{{valid_pipe[{}:0], in_valid}}", stages - 2)
        };
        let _ = writeln!(
            logic,
            "    always @(posedge clk) begin\n        if (rst) valid_pipe <= {};\n        else valid_pipe <= {shift};\n    end",
            hex(0, stages)
        );
        let _ = writeln!(logic, "    assign out_valid = valid_pipe[{}];", stages - 1);
    }
    if !reg_logic.is_empty() {
        let _ = writeln!(logic, "    always @(posedge clk) begin\n{reg_logic}    end");
    }
    for (id, n) in net.nodes.iter().enumerate() {
        // An input no block reads (the exponent when max_exponent = 1) is kept as a port.
        if matches!(n.op, Op::Input(_)) && em.users[id].is_empty() {
            unused.push(names[&id].clone());
        }
    }
    if stages == 0 {
        // A combinational unit keeps the clock and reset ports for a uniform interface.
        unused.extend(["clk".to_string(), "rst".to_string()]);
    }
    top += &decl;
    top += &logic;
    if !unused.is_empty() {
        let _ = writeln!(
            top,
            "    wire unused_ok = &{{1'b0, {}}};",
            unused.join(", ")
        );
    }
    top += "endmodule\n\n`default_nettype wire\n";
    em.files.push(RtlFile {
        module: unit.clone(),
        text: top,
    });
    let mut files = em.files;
    files.sort_by(|a, b| a.module.cmp(&b.module));
    Rtl {
        top: unit,
        files,
        latency: stages,
        stage_depth,
        total_depth,
    }
}
