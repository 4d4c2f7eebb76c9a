//! Unit-level static timing over the mapped netlists: every top-level block's Yosys
//! netlist, stitched together through the top module's wiring and registers (from
//! [`rtlgen::rtl`], not from text), timed with the library model's arcs at nominal slew
//! and load: a fast estimate beside OpenSTA's sign-off ([`crate::sta`]).
//!
//! This is what ABC's `stime` computes, but across the hierarchy: paths start at the
//! unit's inputs and at register outputs, end at register inputs and at the unit's
//! outputs, and each is classified as input-to-register, register-to-register,
//! register-to-output or input-to-output. Without registers the result is the unit's
//! full critical path through every block in series, which a per-block figure misses.

use crate::Error;
use rtlgen::rtl::{Dir, Rtl};
use std::collections::{BTreeMap, HashMap};

/// A cell's timing: pin-to-pin delays (ps) and, for a flip-flop, its data and output pins.
#[derive(Debug, Clone, Default)]
pub struct CellTiming {
    pub inputs: Vec<String>,
    pub outputs: Vec<String>,
    /// (input pin, output pin) -> delay, ps.
    pub arcs: Vec<(String, String, f64)>,
    /// A sequential cell: its outputs start paths, its inputs end them.
    pub sequential: bool,
    /// Clock-to-output delay of a sequential cell.
    pub clk_to_q_ps: f64,
}

/// Pin-to-pin delays of every cell of a library, in ps: each arc's slower edge at the
/// library's nominal slew and a fan-out-of-four load. Scalar libraries give their one
/// value; NLDM tables are read at that point, so this is an estimate beside OpenSTA's
/// sign-off timing, which sees every pin's real slew and load.
pub fn library(liberty: &crate::liberty::Liberty) -> BTreeMap<String, CellTiming> {
    let (slew, load) = (liberty.nominal_slew(), liberty.fo4_load());
    let ps = liberty.time_unit_ps;
    let mut cells = BTreeMap::new();
    for c in liberty.cells.iter() {
        let mut t = CellTiming {
            inputs: c.inputs.iter().map(|p| p.name.clone()).collect(),
            outputs: c.outputs.iter().map(|p| p.name.clone()).collect(),
            sequential: c.ff.is_some() || c.other_state,
            ..CellTiming::default()
        };
        for o in &c.outputs {
            for arc in &o.arcs {
                let d = arc.delay(slew, load) * ps;
                if arc.clock_edge {
                    t.clk_to_q_ps = t.clk_to_q_ps.max(d);
                }
                match t
                    .arcs
                    .iter_mut()
                    .find(|(a, b, _)| *a == arc.from && *b == o.name)
                {
                    Some(x) => x.2 = x.2.max(d),
                    None => t.arcs.push((arc.from.clone(), o.name.clone(), d)),
                }
            }
        }
        cells.insert(c.name.clone(), t);
    }
    cells
}

/// A parsed mapped netlist: declared signal widths, cells and bit-level assigns.
#[derive(Debug, Clone, Default)]
struct Mapped {
    widths: BTreeMap<String, (i64, i64)>,
    /// (cell type, [(pin, bit)]).
    cells: Vec<(String, Vec<(String, Bit)>)>,
    /// lhs bit = rhs bit.
    assigns: Vec<(Bit, Bit)>,
}

/// A bit of a signal, or a constant.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Bit {
    Net(String, i64),
    Const,
}

fn tokens(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut it = text.chars().peekable();
    while let Some(&c) = it.peek() {
        if c.is_whitespace() {
            it.next();
        } else if c == '/' {
            it.next();
            match it.peek() {
                Some('*') => {
                    let mut prev = ' ';
                    for x in it.by_ref() {
                        if prev == '*' && x == '/' {
                            break;
                        }
                        prev = x;
                    }
                }
                Some('/') => {
                    for x in it.by_ref() {
                        if x == '\n' {
                            break;
                        }
                    }
                }
                _ => out.push("/".into()),
            }
        } else if c == '\\' {
            // An escaped identifier runs to the next white space.
            let mut s = String::new();
            it.next();
            while let Some(&x) = it.peek() {
                if x.is_whitespace() {
                    break;
                }
                s.push(x);
                it.next();
            }
            out.push(s);
        } else if c.is_ascii_alphanumeric() || c == '_' || c == '$' || c == '\'' {
            let mut s = String::new();
            while let Some(&x) = it.peek() {
                if x.is_ascii_alphanumeric() || x == '_' || x == '$' || x == '\'' {
                    s.push(x);
                    it.next();
                } else {
                    break;
                }
            }
            out.push(s);
        } else {
            out.push(c.to_string());
            it.next();
        }
    }
    out
}

struct Parser<'a> {
    toks: &'a [String],
    at: usize,
    module: &'a str,
}

impl Parser<'_> {
    fn peek(&self) -> &str {
        self.toks.get(self.at).map(|s| s.as_str()).unwrap_or("")
    }
    fn next(&mut self) -> String {
        let t = self.peek().to_string();
        self.at += 1;
        t
    }
    fn err(&self, what: &str) -> Error {
        Error::Netlist {
            module: self.module.to_string(),
            reason: format!("{what} at token {} (`{}`)", self.at, self.peek()),
        }
    }
    fn expect(&mut self, t: &str) -> Result<(), Error> {
        if self.peek() == t {
            self.at += 1;
            Ok(())
        } else {
            Err(self.err(&format!("expected `{t}`")))
        }
    }
    fn number(&mut self) -> Result<i64, Error> {
        let t = self.next();
        t.parse().map_err(|_| self.err("expected a number"))
    }
    /// `[h:l]`, if present.
    fn range(&mut self) -> Result<Option<(i64, i64)>, Error> {
        if self.peek() != "[" {
            return Ok(None);
        }
        self.next();
        let h = self.number()?;
        let l = if self.peek() == ":" {
            self.next();
            self.number()?
        } else {
            h
        };
        self.expect("]")?;
        Ok(Some((h, l)))
    }
    /// An expression's bits, least significant first.
    fn expr(&mut self, widths: &BTreeMap<String, (i64, i64)>) -> Result<Vec<Bit>, Error> {
        let t = self.next();
        if t == "{" {
            let mut parts = Vec::new();
            loop {
                parts.push(self.expr(widths)?);
                match self.next().as_str() {
                    "," => continue,
                    "}" => break,
                    _ => return Err(self.err("expected `,` or `}` in a concatenation")),
                }
            }
            // The first part is the most significant.
            return Ok(parts.into_iter().rev().flatten().collect());
        }
        if let Some(i) = t.find('\'') {
            let n: usize = t[..i].parse().map_err(|_| self.err("a sized constant"))?;
            return Ok(vec![Bit::Const; n]);
        }
        if t.chars().all(|c| c.is_ascii_digit()) {
            return Ok(vec![Bit::Const; 32]);
        }
        let (h, l) = match self.range()? {
            Some(r) => r,
            None => widths.get(&t).copied().unwrap_or((0, 0)),
        };
        let (lo, hi) = (h.min(l), h.max(l));
        Ok((lo..=hi).map(|b| Bit::Net(t.clone(), b)).collect())
    }
}

fn parse_mapped(module: &str, text: &str) -> Result<Mapped, Error> {
    let toks = tokens(text);
    let mut p = Parser {
        toks: &toks,
        at: 0,
        module,
    };
    let mut m = Mapped::default();
    while p.at < toks.len() && p.peek() != "module" {
        p.next();
    }
    p.expect("module")?;
    p.next();
    while p.peek() != ";" {
        if p.at >= toks.len() {
            return Err(p.err("unterminated port list"));
        }
        p.next();
    }
    p.next();
    loop {
        let t = p.next();
        match t.as_str() {
            "endmodule" => break,
            "" => return Err(p.err("no endmodule")),
            "input" | "output" | "wire" | "reg" | "inout" => {
                let r = p.range()?.unwrap_or((0, 0));
                loop {
                    let name = p.next();
                    m.widths.insert(name, r);
                    match p.next().as_str() {
                        "," => continue,
                        ";" => break,
                        _ => return Err(p.err("a declaration")),
                    }
                }
            }
            "assign" => {
                let lhs = p.expr(&m.widths)?;
                p.expect("=")?;
                let rhs = p.expr(&m.widths)?;
                p.expect(";")?;
                for (k, l) in lhs.into_iter().enumerate() {
                    let r = rhs.get(k).cloned().unwrap_or(Bit::Const);
                    m.assigns.push((l, r));
                }
            }
            cell => {
                let _inst = p.next();
                p.expect("(")?;
                let mut pins = Vec::new();
                while p.peek() != ")" {
                    p.expect(".")?;
                    let pin = p.next();
                    p.expect("(")?;
                    let bits = if p.peek() == ")" {
                        vec![Bit::Const]
                    } else {
                        p.expr(&m.widths)?
                    };
                    p.expect(")")?;
                    pins.push((pin, bits.into_iter().next().unwrap_or(Bit::Const)));
                    if p.peek() == "," {
                        p.next();
                    }
                }
                p.expect(")")?;
                p.expect(";")?;
                m.cells.push((cell.to_string(), pins));
            }
        }
    }
    Ok(m)
}

/// The worst path of one kind: its delay (ps, logic only, as `stime` counts it) and the
/// cells on it.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TimedPath {
    pub delay_ps: f64,
    pub cells: u64,
}

/// A unit's timing from its mapped netlists.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct UnitTiming {
    pub in_to_reg: TimedPath,
    pub reg_to_reg: TimedPath,
    pub reg_to_out: TimedPath,
    pub in_to_out: TimedPath,
    /// The worst of the four: the unit's critical path.
    pub critical: TimedPath,
    /// The clock this netlist runs at: the critical path plus the flip-flop's
    /// clock-to-Q (inputs are taken to come from registers too).
    pub stage_ps: f64,
}

#[derive(Clone, Copy, Default)]
struct Arrival {
    /// (delay, cells) from the unit's inputs and from register outputs.
    from_in: Option<(f64, u64)>,
    from_reg: Option<(f64, u64)>,
}

fn worse(a: Option<(f64, u64)>, b: Option<(f64, u64)>) -> Option<(f64, u64)> {
    match (a, b) {
        (Some(x), Some(y)) => Some(if y.0 > x.0 { y } else { x }),
        (x, None) => x,
        (None, y) => y,
    }
}

/// Time a unit: its top module's wiring and registers from `rtl`, each block instance
/// from its mapped netlist (`netlists`, by module name).
pub fn unit_timing(
    rtl: &Rtl,
    netlists: &BTreeMap<String, String>,
    cells: &BTreeMap<String, CellTiming>,
) -> Result<UnitTiming, Error> {
    // Bits of the stitched design, each an id.
    let mut ids: HashMap<(String, Bit), usize> = HashMap::new();
    let mut id = |scope: &str, b: &Bit| -> Option<usize> {
        if *b == Bit::Const {
            return None;
        }
        let n = ids.len();
        Some(*ids.entry((scope.to_string(), b.clone())).or_insert(n))
    };
    // Edges (from, to, delay, cells), start points and end points.
    let mut edges: Vec<(usize, usize, f64, u64)> = Vec::new();
    let mut reg_starts: Vec<usize> = Vec::new();
    let mut reg_ends: Vec<usize> = Vec::new();
    let top = rtl.top_module();
    let bits = |name: &str, w: u32| -> Vec<Bit> {
        (0..w as i64)
            .map(|k| Bit::Net(name.to_string(), k))
            .collect()
    };
    let width_of = |name: &str| -> u32 {
        top.port(name)
            .map(|p| p.width)
            .or_else(|| {
                top.registers
                    .iter()
                    .find(|r| r.name == name)
                    .map(|r| r.width)
            })
            .unwrap_or(0)
    };
    let mut parsed: BTreeMap<String, Mapped> = BTreeMap::new();
    for inst in &top.instances {
        let module = rtl.module(&inst.module).ok_or_else(|| Error::Netlist {
            module: inst.module.clone(),
            reason: "not a module of this unit".into(),
        })?;
        let text = netlists.get(&inst.module).ok_or_else(|| Error::Netlist {
            module: inst.module.clone(),
            reason: "no mapped netlist".into(),
        })?;
        if !parsed.contains_key(&inst.module) {
            parsed.insert(inst.module.clone(), parse_mapped(&inst.module, text)?);
        }
        let m = &parsed[&inst.module];
        let scope = inst.name.clone();
        for (cell, pins) in &m.cells {
            let c = cells.get(cell).ok_or_else(|| Error::UnknownCell {
                module: inst.module.clone(),
                cell: cell.clone(),
            })?;
            let pin = |p: &str| pins.iter().find(|(n, _)| n == p).map(|(_, b)| b.clone());
            if c.sequential {
                for o in &c.outputs {
                    if let Some(q) = pin(o).and_then(|b| id(&scope, &b)) {
                        reg_starts.push(q);
                    }
                }
                for i in &c.inputs {
                    let is_clock = c.arcs.iter().any(|(from, _, _)| from == i);
                    if !is_clock {
                        if let Some(d) = pin(i).and_then(|b| id(&scope, &b)) {
                            reg_ends.push(d);
                        }
                    }
                }
                continue;
            }
            for (from, to, ps) in &c.arcs {
                if let (Some(a), Some(b)) = (
                    pin(from).and_then(|b| id(&scope, &b)),
                    pin(to).and_then(|b| id(&scope, &b)),
                ) {
                    edges.push((a, b, *ps, 1));
                }
            }
        }
        for (l, r) in &m.assigns {
            if let (Some(a), Some(b)) = (id(&scope, r), id(&scope, l)) {
                edges.push((a, b, 0.0, 0));
            }
        }
        // Ports: the instance's port bits are the top signal's bits.
        for (port, sig) in &inst.conns {
            let Some(p) = module.port(port) else { continue };
            for (a, b) in bits(port, p.width).iter().zip(bits(sig, p.width)) {
                let (inner, outer) = (id(&scope, a), id("", &b));
                if let (Some(i), Some(o)) = (inner, outer) {
                    match p.dir {
                        Dir::In => edges.push((o, i, 0.0, 0)),
                        Dir::Out => edges.push((i, o, 0.0, 0)),
                    }
                }
            }
        }
    }
    for r in &top.registers {
        let w = r.width.min(width_of(&r.d).max(1));
        for (q, d) in bits(&r.name, r.width).iter().zip(bits(&r.d, w)) {
            if let Some(q) = id("", q) {
                reg_starts.push(q);
            }
            if let Some(d) = id("", &d) {
                reg_ends.push(d);
            }
        }
    }
    for (lhs, rhs) in &top.assigns {
        let w = width_of(lhs);
        for (l, r) in bits(lhs, w).iter().zip(bits(rhs, w)) {
            if let (Some(a), Some(b)) = (id("", &r), id("", l)) {
                edges.push((a, b, 0.0, 0));
            }
        }
    }
    let mut in_starts = Vec::new();
    let mut out_ends = Vec::new();
    for p in &top.ports {
        if ["clk", "rst"].contains(&p.name.as_str()) {
            continue;
        }
        for b in bits(&p.name, p.width) {
            if let Some(i) = id("", &b) {
                match p.dir {
                    Dir::In => in_starts.push(i),
                    Dir::Out => out_ends.push(i),
                }
            }
        }
    }
    // Longest paths in topological order.
    let n = ids.len();
    let mut indeg = vec![0usize; n];
    let mut out: Vec<Vec<(usize, f64, u64)>> = vec![Vec::new(); n];
    for &(a, b, d, c) in &edges {
        out[a].push((b, d, c));
        indeg[b] += 1;
    }
    let mut arr = vec![Arrival::default(); n];
    for &i in &in_starts {
        arr[i].from_in = Some((0.0, 0));
    }
    for &q in &reg_starts {
        arr[q].from_reg = Some((0.0, 0));
    }
    let mut queue: Vec<usize> = (0..n).filter(|&i| indeg[i] == 0).collect();
    let mut seen = 0;
    while let Some(a) = queue.pop() {
        seen += 1;
        let here = arr[a];
        for &(b, d, c) in &out[a] {
            let step = |x: Option<(f64, u64)>| x.map(|(t, k)| (t + d, k + c));
            arr[b].from_in = worse(arr[b].from_in, step(here.from_in));
            arr[b].from_reg = worse(arr[b].from_reg, step(here.from_reg));
            indeg[b] -= 1;
            if indeg[b] == 0 {
                queue.push(b);
            }
        }
    }
    if seen < n {
        return Err(Error::Loop(rtl.top.clone()));
    }
    let path = |ends: &[usize], f: fn(&Arrival) -> Option<(f64, u64)>| -> TimedPath {
        ends.iter()
            .filter_map(|&e| f(&arr[e]))
            .fold(TimedPath::default(), |p, (t, k)| {
                if t > p.delay_ps {
                    TimedPath {
                        delay_ps: t,
                        cells: k,
                    }
                } else {
                    p
                }
            })
    };
    let t = UnitTiming {
        in_to_reg: path(&reg_ends, |a| a.from_in),
        reg_to_reg: path(&reg_ends, |a| a.from_reg),
        reg_to_out: path(&out_ends, |a| a.from_reg),
        in_to_out: path(&out_ends, |a| a.from_in),
        ..UnitTiming::default()
    };
    let critical = [t.in_to_reg, t.reg_to_reg, t.reg_to_out, t.in_to_out]
        .into_iter()
        .fold(TimedPath::default(), |a, b| {
            if b.delay_ps > a.delay_ps {
                b
            } else {
                a
            }
        });
    // The flip-flops the netlists use (the library's fastest when there are none).
    let used: Vec<f64> = parsed
        .values()
        .flat_map(|m| m.cells.iter())
        .filter_map(|(c, _)| cells.get(c).filter(|c| c.sequential))
        .map(|c| c.clk_to_q_ps)
        .collect();
    let clk_to_q = if used.is_empty() {
        cells
            .values()
            .filter(|c| c.sequential)
            .map(|c| c.clk_to_q_ps)
            .fold(f64::INFINITY, f64::min)
            .min(1e9)
    } else {
        used.into_iter().fold(0.0, f64::max)
    };
    Ok(UnitTiming {
        critical,
        stage_ps: critical.delay_ps + clk_to_q,
        ..t
    })
}
