//! The fast reading: the netlist IR compiled once into a flat program over batches of
//! [`LANES`] fragments, for every command that needs throughput (vectors, verify, render,
//! sweep, attribute, fit, soak). `hwmodel`'s `Eval` stays the definition; this reading is
//! checked against it in the tests, the soak and the `model_vs_interp` fuzz target.
//!
//! Compilation does, once per netlist:
//! - dead-node elimination (only what the outputs, and the observed signals asked for, read);
//! - constant folding (a node of constants is a constant), and `Scale` as an alias (same raw
//!   bits, no work);
//! - every format decision resolved into the instruction: alignment shifts of adds, subs
//!   and compares, and for each requantizer its shift, rounding increment and saturation
//!   bounds, specialised for the common rounding and overflow modes;
//! - a lane type per node: `i64` when the node and its operands fit 62 bits, `i128`
//!   otherwise, so one wide product does not slow the whole netlist down;
//! - slot reuse: a column is freed at its value's last read, so a batch's working set stays
//!   in the first-level cache.
//!
//! Each `i64` instruction is a loop over a fixed-size array, which the compiler vectorizes;
//! an instruction touching an `i128` value runs the scalar definition lane by lane
//! ([`scalar`]), which is also what constant folding uses, so the two cannot drift apart.

use crate::{Netlist, NodeId, Op};
use hwmodel::datapath::CmpOp;
use hwmodel::fixed::{self, Format, Overflow, Quant};
use std::sync::Arc;

/// Fragments per batch. 64 lanes of `i64` are 512 bytes a column, so the live columns of
/// the default unit fit the first-level cache.
pub const LANES: usize = 64;

/// Values that fit this many bits (with sign) run in `i64` lanes: two bits of headroom.
const NARROW_BITS: u32 = 62;

type Col = [i64; LANES];
type WideCol = [i128; LANES];

/// Where a value lives: a narrow (`i64`) or a wide (`i128`) column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Loc {
    N(u32),
    W(u32),
}

/// A result format's range, for the overflow modes: raw bounds, and for `WRAP` the shift
/// `k = 64 - width` that sign- or zero-extends the low bits.
#[derive(Clone, Copy, Debug)]
struct Bounds {
    lo: i64,
    hi: i64,
    k: u32,
    signed: bool,
}

impl Bounds {
    fn of(f: Format) -> Bounds {
        Bounds {
            lo: f.min_raw() as i64,
            hi: f.max_raw() as i64,
            k: 64 - f.width(),
            signed: f.signed,
        }
    }
}

/// The low `64 - k` bits of `v`, sign- or zero-extended (`fixed::wrap` in an `i64`).
#[inline(always)]
fn wrap_low(v: i64, k: u32, signed: bool) -> i64 {
    if signed {
        (v << k) >> k
    } else {
        ((v << k) as u64 >> k) as i64
    }
}

/// The overflow mode on a column, in place (as `fixed::overflow`).
#[inline(always)]
fn overflow_lanes(o: &mut Col, ov: Overflow, b: Bounds) {
    match ov {
        Overflow::Sat => {
            for x in o.iter_mut() {
                *x = (*x).clamp(b.lo, b.hi);
            }
        }
        Overflow::SatSym => {
            let lo = if b.signed { -b.hi } else { b.lo };
            for x in o.iter_mut() {
                *x = (*x).clamp(lo, b.hi);
            }
        }
        Overflow::SatZero => {
            for x in o.iter_mut() {
                *x = if *x < b.lo || *x > b.hi { 0 } else { *x };
            }
        }
        Overflow::Wrap => {
            let k = b.k;
            if b.signed {
                for x in o.iter_mut() {
                    *x = (*x << k) >> k;
                }
            } else {
                for x in o.iter_mut() {
                    *x = ((*x << k) as u64 >> k) as i64;
                }
            }
        }
    }
}

/// Drop `s >= 1` fraction bits of each lane, rounding by `q`: the decision is
/// `fixed::rounds_up`, the one definition, called with `q` a constant in each arm so the
/// loop vectorizes.
#[inline(always)]
fn round_lanes(o: &mut Col, a: &Col, s: u32, q: Quant) {
    let half = 1i64 << (s - 1);
    let mask = (1i64 << s) - 1;
    macro_rules! each {
        ($q:expr) => {
            for i in 0..LANES {
                let x = a[i];
                let floor = x >> s;
                let rem = x & mask;
                let up = fixed::rounds_up($q, x < 0, floor & 1 == 1, rem.cmp(&half), rem != 0);
                o[i] = floor + up as i64;
            }
        };
    }
    match q {
        Quant::Trn => each!(Quant::Trn),
        Quant::TrnZero => each!(Quant::TrnZero),
        Quant::Rnd => each!(Quant::Rnd),
        Quant::RndZero => each!(Quant::RndZero),
        Quant::RndInf => each!(Quant::RndInf),
        Quant::RndMinInf => each!(Quant::RndMinInf),
        Quant::RndConv => each!(Quant::RndConv),
        Quant::RndConvOdd => each!(Quant::RndConvOdd),
    }
}

/// One instruction of the flat program. Operand and result fields are column indices;
/// every narrow instruction reads and writes narrow columns only.
#[derive(Clone, Debug)]
enum Ins {
    Add {
        a: u32,
        sa: u32,
        b: u32,
        sb: u32,
        o: u32,
    },
    Sub {
        a: u32,
        sa: u32,
        b: u32,
        sb: u32,
        o: u32,
    },
    Mul {
        a: u32,
        b: u32,
        o: u32,
    },
    /// Both operands fit `i32`: the vector unit's 32x32->64 multiply.
    Mul32 {
        a: u32,
        b: u32,
        o: u32,
    },
    Neg {
        a: u32,
        o: u32,
    },
    /// Exact left shift, then clamp (the `SAT` overflow mode).
    ShlSat {
        a: u32,
        d: u32,
        lo: i64,
        hi: i64,
        o: u32,
    },
    /// Round half up (`RND`), then clamp.
    RndSat {
        a: u32,
        s: u32,
        lo: i64,
        hi: i64,
        o: u32,
    },
    /// Truncate (`TRN`), then clamp.
    TrnSat {
        a: u32,
        s: u32,
        lo: i64,
        hi: i64,
        o: u32,
    },
    /// Truncate, then keep the low bits (`WRAP`): `k = 64 - width`.
    TrnWrap {
        a: u32,
        s: u32,
        k: u32,
        signed: bool,
        o: u32,
    },
    /// Any other right-shifting requantizer: drop `s` bits rounding by `quant`, then
    /// bring into range by `ov` (`lo`..`hi`, or the low bits: `k = 64 - width`).
    Round {
        a: u32,
        s: u32,
        quant: Quant,
        ov: Overflow,
        b: Bounds,
        o: u32,
    },
    /// Any other left-shifting requantizer: exact shift by `d`, then `ov`.
    ShlOv {
        a: u32,
        d: u32,
        ov: Overflow,
        b: Bounds,
        o: u32,
    },
    Lzc {
        a: u32,
        w: u32,
        o: u32,
    },
    /// `a << k` within the result's `w` bits (0 once `k >= w`); `kk = 64 - w`.
    Shl {
        a: u32,
        k: u32,
        w: i64,
        kk: u32,
        signed: bool,
        o: u32,
    },
    Shr {
        a: u32,
        k: u32,
        o: u32,
    },
    Slice {
        a: u32,
        lo: u32,
        mask: i64,
        o: u32,
    },
    Cmp {
        op: CmpOp,
        a: u32,
        sa: u32,
        b: u32,
        sb: u32,
        o: u32,
    },
    Select {
        c: u32,
        t: u32,
        f: u32,
        o: u32,
    },
    Lut {
        a: u32,
        table: u32,
        o: u32,
    },
    /// A node that touches an `i128` value: [`scalar`] lane by lane.
    Wide {
        node: NodeId,
        args: [Loc; 3],
        nargs: u8,
        o: Loc,
    },
}

/// A netlist compiled for repeated evaluation. Evaluation needs `&mut` (the batch columns
/// live inside), so each thread works on its own clone, which shares the program and
/// copies only the columns.
#[derive(Clone)]
pub struct Compiled {
    // The program and what it reads are shared by every clone (one per thread).
    net_nodes: Arc<[crate::Node]>,
    tables: Arc<[Vec<i64>]>,
    wide_tables: Arc<[Vec<i128>]>,
    prog: Arc<[Ins]>,
    /// The ports read: (port, narrow column, 64 - width, signed), and (port, wide
    /// column, format).
    narrow_inputs: Vec<(usize, u32, u32, bool)>,
    wide_inputs: Vec<(usize, u32, Format)>,
    /// Per input port, where [`Compiled::set_input`] writes (None: never read).
    port_locs: Vec<Option<(Loc, Format)>>,
    /// Per input port, whether its codes need `i128`.
    port_wide: Vec<bool>,
    /// Output columns: the netlist's outputs, then the observed signals asked for.
    outputs: Vec<Loc>,
    output_fmts: Vec<Format>,
    narrow: Vec<Col>,
    wide: Vec<WideCol>,
    /// In range mode, each node's column (every node kept, none freed).
    node_locs: Option<Vec<Option<Loc>>>,
}

/// Input codes in structure-of-arrays form: one column per input port, `len` fragments,
/// in `i64` for ports of up to 62 bits and `i128` beyond. Made by [`Compiled::columns`];
/// filled once, evaluated by [`Compiled::run_columns`] without any transposition.
#[derive(Debug, Clone, Default)]
pub struct Columns {
    len: usize,
    narrow: Vec<Vec<i64>>,
    wide: Vec<Vec<i128>>,
    is_wide: Vec<bool>,
}

impl Columns {
    /// Append `code` to `port`'s column; after every port, [`Columns::end_row`].
    #[inline]
    pub fn push(&mut self, port: usize, code: i128) {
        if self.is_wide[port] {
            self.wide[port].push(code);
        } else {
            self.narrow[port].push(code as i64);
        }
    }
    /// Close a fragment started with [`Columns::push`].
    pub fn end_row(&mut self) {
        self.len += 1;
    }
    pub fn push_row(&mut self, row: &[i128]) {
        for (p, &v) in row.iter().enumerate() {
            self.push(p, v);
        }
        self.end_row();
    }
    pub fn len(&self) -> usize {
        self.len
    }
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    pub fn clear(&mut self) {
        self.len = 0;
        self.narrow.iter_mut().for_each(Vec::clear);
        self.wide.iter_mut().for_each(Vec::clear);
    }
    /// Fragment `i`'s codes, in port order.
    pub fn row(&self, i: usize) -> Vec<i128> {
        (0..self.is_wide.len())
            .map(|p| {
                if self.is_wide[p] {
                    self.wide[p][i]
                } else {
                    self.narrow[p][i] as i128
                }
            })
            .collect()
    }
}

/// Per node of a netlist, the smallest and largest raw value seen (None: none yet): what
/// `fit` reads to find the integer bits a format does not need.
#[derive(Debug, Clone)]
pub struct Ranges(pub Vec<Option<(i128, i128)>>);

impl Ranges {
    pub fn new(net: &Netlist) -> Self {
        Ranges(vec![None; net.nodes.len()])
    }
}

/// The scalar meaning of a node on its operands' raw codes: the fixed-point core's
/// definition, for constant folding and for `i128` lanes.
fn scalar(net_nodes: &[crate::Node], tables: &[Vec<i128>], id: NodeId, v: &[i128]) -> i128 {
    let node = &net_nodes[id];
    let fa = |x: NodeId| net_nodes[x].fmt;
    let align = |x: NodeId| (node.fmt.frac() - fa(x).frac()) as u32;
    match node.op {
        Op::Input(_) => fixed::wrap(v[0], node.fmt),
        Op::Const(c) => c,
        Op::Add(x, y) => (v[0] << align(x)) + (v[1] << align(y)),
        Op::Sub(x, y) => (v[0] << align(x)) - (v[1] << align(y)),
        Op::Mul(..) => v[0] * v[1],
        Op::Neg(_) => -v[0],
        Op::Requant(x, q) => fixed::requantize(v[0], fa(x), q.fmt, q.quant, q.overflow),
        Op::Scale(_) => v[0],
        Op::Lzc(x) => fixed::lzc(v[0], fa(x).width()),
        Op::Shl(..) => fixed::shl(v[0], v[1], node.fmt),
        Op::Shr(..) => fixed::shr(v[0], v[1]),
        Op::Slice(_, hi, lo) => (v[0] >> lo) & ((1i128 << (hi - lo + 1)) - 1),
        Op::Concat(_, y) => {
            let w = fa(y).width();
            fixed::wrap((v[0] << w) | (v[1] & ((1i128 << w) - 1)), node.fmt)
        }
        Op::Cmp(op, x, y) => op.holds(fixed::compare(v[0], fa(x), v[1], fa(y))) as i128,
        Op::Select(..) => {
            if v[0] != 0 {
                v[1]
            } else {
                v[2]
            }
        }
        Op::Lut(_, t) => tables[t][v[0] as usize],
    }
}

fn fits_i32(f: Format) -> bool {
    f.width() <= if f.signed { 32 } else { 31 }
}

fn narrow_fmt(f: Format) -> bool {
    f.width() <= NARROW_BITS
}

/// Can this node run in `i64` lanes (result, operands and any intermediate)?
fn narrow_node(net: &Netlist, id: NodeId) -> bool {
    let n = &net.nodes[id];
    let ops = n.op.operands();
    if !narrow_fmt(n.fmt) || !ops.iter().all(|&x| narrow_fmt(net.nodes[x].fmt)) {
        return false;
    }
    match n.op {
        Op::Cmp(_, a, b) => Format::common(net.nodes[a].fmt, net.nodes[b].fmt)
            .is_ok_and(|c| c.width() <= NARROW_BITS),
        Op::Requant(a, q) => {
            let from = net.nodes[a].fmt;
            let d = q.fmt.frac() - from.frac();
            // Left shifts must be exact; right shifts must leave a rounding bit.
            (d >= 0 && from.width() as i32 + d <= NARROW_BITS as i32)
                || (d < 0 && (-d) as u32 <= NARROW_BITS)
        }
        Op::Lut(_, t) => net.tables[t]
            .values
            .iter()
            .all(|v| v.unsigned_abs() < 1 << 62),
        // Rare (split operators only): the scalar definition in wide lanes.
        Op::Concat(..) => false,
        _ => true,
    }
}

impl Compiled {
    /// Compile a netlist; its outputs are read back in order.
    pub fn new(net: &Netlist) -> Compiled {
        Compiled::build(net, &[], false)
    }

    /// Compile with extra outputs after the netlist's own: internal nodes (for example
    /// the observed shading normal), read back as raw codes of their formats.
    pub fn with_extra_outputs(net: &Netlist, extra: &[NodeId]) -> Compiled {
        Compiled::build(net, extra, false)
    }

    /// Compile keeping every node's value after each batch, for [`Compiled::eval_ranges`].
    pub fn for_ranges(net: &Netlist) -> Compiled {
        Compiled::build(net, &[], true)
    }

    fn build(net: &Netlist, extra: &[NodeId], keep_all: bool) -> Compiled {
        let n = net.nodes.len();
        let wide_tables: Vec<Vec<i128>> = net.tables.iter().map(|t| t.values.clone()).collect();
        // Representative of each node: a Scale is its operand's bits.
        let mut rep: Vec<NodeId> = (0..n).collect();
        for (id, node) in net.nodes.iter().enumerate() {
            if let Op::Scale(x) = node.op {
                rep[id] = rep[x];
            }
        }
        // Constant folding, in topological (node) order.
        let mut konst: Vec<Option<i128>> = vec![None; n];
        for (id, node) in net.nodes.iter().enumerate() {
            let ops = node.op.operands();
            konst[id] = match node.op {
                Op::Input(_) => None,
                Op::Const(c) => Some(c),
                _ if !ops.is_empty() && ops.iter().all(|&x| konst[x].is_some()) => {
                    let v: Vec<i128> = ops.iter().map(|&x| konst[x].expect("const")).collect();
                    Some(scalar(&net.nodes, &wide_tables, id, &v))
                }
                _ => None,
            };
        }
        // Liveness: what the outputs (and extras) read.
        let roots: Vec<NodeId> = net
            .outputs
            .iter()
            .map(|&(_, id)| id)
            .chain(extra.iter().copied())
            .collect();
        let mut live = vec![keep_all; n];
        let mut stack = roots.clone();
        while let Some(x) = stack.pop() {
            if live[x] && !keep_all {
                continue;
            }
            if !live[x] {
                live[x] = true;
            }
            if konst[x].is_none() {
                stack.extend(net.nodes[x].op.operands().into_iter().filter(|&y| !live[y]));
            }
        }
        // The nodes that compute: live, not constant, not an alias.
        let computes = |id: NodeId| {
            live[id]
                && konst[id].is_none()
                && rep[id] == id
                && !matches!(net.nodes[id].op, Op::Input(_))
        };
        // Last reader of each representative (in node order); roots live to the end.
        let mut last_use = vec![0usize; n];
        for id in 0..n {
            if computes(id) {
                for x in net.nodes[id].op.operands() {
                    let r = rep[x];
                    last_use[r] = last_use[r].max(id);
                }
            }
        }
        for &r in &roots {
            last_use[rep[r]] = usize::MAX;
        }
        let mut c = Compiled {
            net_nodes: net.nodes.clone().into(),
            tables: net
                .tables
                .iter()
                .map(|t| t.values.iter().map(|&v| v as i64).collect())
                .collect(),
            wide_tables: wide_tables.clone().into(),
            prog: Arc::new([]),
            narrow_inputs: Vec::new(),
            wide_inputs: Vec::new(),
            port_locs: vec![None; net.inputs.len()],
            port_wide: net.inputs.iter().map(|(_, f)| !narrow_fmt(*f)).collect(),
            outputs: Vec::new(),
            output_fmts: Vec::new(),
            narrow: Vec::new(),
            wide: Vec::new(),
            node_locs: None,
        };
        // Free narrow and wide columns.
        let mut free: (Vec<u32>, Vec<u32>) = (Vec::new(), Vec::new());
        let mut loc: Vec<Option<Loc>> = vec![None; n];
        let alloc = |c: &mut Compiled, free: &mut (Vec<u32>, Vec<u32>), wide: bool| -> Loc {
            if wide {
                match free.1.pop() {
                    Some(s) => Loc::W(s),
                    None => {
                        c.wide.push([0; LANES]);
                        Loc::W(c.wide.len() as u32 - 1)
                    }
                }
            } else {
                match free.0.pop() {
                    Some(s) => Loc::N(s),
                    None => {
                        c.narrow.push([0; LANES]);
                        Loc::N(c.narrow.len() as u32 - 1)
                    }
                }
            }
        };
        // Constants and inputs first: constant columns are filled once and never freed.
        for id in 0..n {
            if !live[id] {
                continue;
            }
            if let Some(v) = konst[id] {
                let l = alloc(&mut c, &mut free, !narrow_fmt(net.nodes[id].fmt));
                match l {
                    Loc::N(s) => c.narrow[s as usize] = [v as i64; LANES],
                    Loc::W(s) => c.wide[s as usize] = [v; LANES],
                }
                loc[id] = Some(l);
            } else if let Op::Input(p) = net.nodes[id].op {
                let l = alloc(&mut c, &mut free, !narrow_fmt(net.nodes[id].fmt));
                let f = net.nodes[id].fmt;
                c.port_locs[p] = Some((l, f));
                match l {
                    Loc::N(s) => c.narrow_inputs.push((p, s, 64 - f.width(), f.signed)),
                    Loc::W(s) => c.wide_inputs.push((p, s, f)),
                }
                loc[id] = Some(l);
            }
        }
        let mut releases: Vec<(NodeId, Loc)> = Vec::new();
        let mut prog: Vec<Ins> = Vec::new();
        for id in 0..n {
            if !live[id] {
                continue;
            }
            if rep[id] != id {
                loc[id] = loc[rep[id]];
                continue;
            }
            if !computes(id) {
                continue;
            }
            let node = &net.nodes[id];
            let ops = node.op.operands();
            let o = alloc(&mut c, &mut free, !narrow_fmt(node.fmt));
            loc[id] = Some(o);
            let arg = |k: usize| loc[rep[ops[k]]].expect("operand placed before use");
            let ins = if narrow_node(net, id) {
                let a = |k: usize| match arg(k) {
                    Loc::N(s) => s,
                    Loc::W(_) => unreachable!("narrow node with a wide operand"),
                };
                let Loc::N(o) = o else {
                    unreachable!("narrow node with a wide result")
                };
                narrow_ins(net, id, &ops, a, o)
            } else {
                let mut args = [Loc::N(0); 3];
                for (k, slot) in args.iter_mut().enumerate().take(ops.len()) {
                    *slot = arg(k);
                }
                Ins::Wide {
                    node: id,
                    args,
                    nargs: ops.len() as u8,
                    o,
                }
            };
            prog.push(ins);
            // Free operand columns whose value is read for the last time (after the
            // result's column is taken, so a result never overwrites its own operand).
            if !keep_all {
                for &x in &ops {
                    let r = rep[x];
                    if last_use[r] == id && konst[r].is_none() {
                        if let Some(l) = loc[r] {
                            if !releases.iter().any(|&(q, _)| q == r) {
                                releases.push((r, l));
                            }
                        }
                    }
                }
                for (_, l) in releases.drain(..) {
                    match l {
                        Loc::N(s) => free.0.push(s),
                        Loc::W(s) => free.1.push(s),
                    }
                }
            }
        }
        for &r in &roots {
            c.outputs.push(loc[r].expect("output computed"));
            c.output_fmts.push(net.nodes[r].fmt);
        }
        if keep_all {
            c.node_locs = Some(loc);
        }
        c.prog = prog.into();
        c
    }

    /// Empty input columns for this netlist's ports.
    pub fn columns(&self) -> Columns {
        let n = self.port_wide.len();
        Columns {
            len: 0,
            narrow: vec![Vec::new(); n],
            wide: vec![Vec::new(); n],
            is_wide: self.port_wide.clone(),
        }
    }

    /// Columns holding `rows` (port order).
    pub fn columns_of<R: AsRef<[i128]>>(&self, rows: &[R]) -> Columns {
        let mut c = self.columns();
        for r in rows {
            c.push_row(r.as_ref());
        }
        c
    }

    /// How many values each evaluated vector returns (outputs, then extras).
    pub fn output_count(&self) -> usize {
        self.outputs.len()
    }

    /// The format of output `k` (for reading an extra output as a value).
    pub fn output_format(&self, k: usize) -> Format {
        self.output_fmts[k]
    }

    /// Instructions in the flat program, and how many of them run on `i128` lanes.
    pub fn size(&self) -> (usize, usize) {
        let wide = self
            .prog
            .iter()
            .filter(|i| matches!(i, Ins::Wide { .. }))
            .count();
        (self.prog.len(), wide)
    }

    /// Evaluate rows of raw input codes (port order). `out` receives, row after row,
    /// [`Compiled::output_count`] raw codes each.
    pub fn run<R: AsRef<[i128]>>(&mut self, rows: &[R], out: &mut Vec<i128>) {
        out.clear();
        out.reserve(rows.len() * self.outputs.len());
        for batch in rows.chunks(LANES) {
            self.load(batch);
            self.exec();
            self.store(batch.len(), out);
        }
    }

    /// Evaluate input columns; `out` receives, fragment after fragment,
    /// [`Compiled::output_count`] raw codes each.
    pub fn run_columns(&mut self, cols: &Columns, out: &mut Vec<i128>) {
        out.clear();
        out.reserve(cols.len * self.outputs.len());
        let mut at = 0;
        while at < cols.len {
            let m = (cols.len - at).min(LANES);
            self.step(Some((cols, at, m)));
            self.store(m, out);
            at += m;
        }
    }

    /// Write one input code straight into the batch (`lane < LANES`): the fastest way
    /// in, for a producer that makes codes port by port (a quantizer). Then
    /// [`Compiled::run_lanes`].
    #[inline]
    pub fn set_input(&mut self, lane: usize, port: usize, code: i128) {
        match self.port_locs[port] {
            Some((Loc::N(s), f)) => {
                self.narrow[s as usize][lane] = wrap_low(code as i64, 64 - f.width(), f.signed);
            }
            Some((Loc::W(s), f)) => self.wide[s as usize][lane] = fixed::wrap(code, f),
            None => {}
        }
    }

    /// The batch column of input `port`, for a producer that writes a whole port at once
    /// (None: the port is never read, or needs `i128` lanes; use `set_input`). Codes
    /// written here must lie in the port's format.
    pub fn input_lanes(&mut self, port: usize) -> Option<&mut [i64; LANES]> {
        match self.port_locs[port] {
            Some((Loc::N(s), _)) => Some(&mut self.narrow[s as usize]),
            _ => None,
        }
    }

    /// Whether input `port` is read at all.
    pub fn reads_input(&self, port: usize) -> bool {
        self.port_locs[port].is_some()
    }

    /// Evaluate the first `m` lanes written with [`Compiled::set_input`], appending
    /// their outputs to `out`.
    pub fn run_lanes(&mut self, m: usize, out: &mut Vec<i128>) {
        assert!(
            (1..=LANES).contains(&m),
            "a batch holds 1..={LANES} fragments, not {m}"
        );
        self.fill_idle_lanes(m);
        self.exec();
        self.store(m, out);
    }

    /// Evaluate vectors; each vector's outputs as one row (the `Interpreter::eval` shape).
    pub fn eval(&mut self, vectors: &[Vec<i128>]) -> Vec<Vec<i128>> {
        let mut flat = Vec::new();
        self.run(vectors, &mut flat);
        flat.chunks(self.outputs.len().max(1))
            .map(<[i128]>::to_vec)
            .collect()
    }

    /// Evaluate (a [`Compiled::for_ranges`] program), widening `ranges` to every value.
    pub fn eval_ranges<R: AsRef<[i128]>>(&mut self, rows: &[R], ranges: &mut Ranges) {
        let locs = self
            .node_locs
            .clone()
            .expect("eval_ranges needs a Compiled::for_ranges program");
        for batch in rows.chunks(LANES) {
            self.load(batch);
            self.exec();
            let m = batch.len();
            for (r, l) in ranges.0.iter_mut().zip(&locs) {
                let Some(l) = *l else { continue };
                let (lo, hi) = match l {
                    Loc::N(s) => {
                        let col = &self.narrow[s as usize][..m];
                        (
                            *col.iter().min().expect("nonempty") as i128,
                            *col.iter().max().expect("nonempty") as i128,
                        )
                    }
                    Loc::W(s) => {
                        let col = &self.wide[s as usize][..m];
                        (
                            *col.iter().min().expect("nonempty"),
                            *col.iter().max().expect("nonempty"),
                        )
                    }
                };
                *r = Some(match *r {
                    Some((a, b)) => (a.min(lo), b.max(hi)),
                    None => (lo, hi),
                });
            }
        }
    }

    fn load<R: AsRef<[i128]>>(&mut self, batch: &[R]) {
        let m = batch.len();
        // Row by row (each row is contiguous), into the columns of the ports read.
        for (lane, row) in batch.iter().enumerate() {
            let row = row.as_ref();
            for &(p, s, k, signed) in &self.narrow_inputs {
                // The low 64 bits of the code hold its `64 - k` bits: wrap them there.
                self.narrow[s as usize][lane] = wrap_low(row[p] as i64, k, signed);
            }
            for &(p, s, fmt) in &self.wide_inputs {
                self.wide[s as usize][lane] = fixed::wrap(row[p], fmt);
            }
        }
        self.fill_idle_lanes(m);
    }

    #[inline(always)]
    fn load_columns(&mut self, cols: &Columns, at: usize, m: usize) {
        for &(p, s, k, signed) in &self.narrow_inputs {
            let src = &cols.narrow[p][at..at + m];
            let col = &mut self.narrow[s as usize];
            for (d, &v) in col.iter_mut().zip(src) {
                *d = wrap_low(v, k, signed);
            }
        }
        for &(p, s, fmt) in &self.wide_inputs {
            let col = &mut self.wide[s as usize];
            for (lane, d) in col.iter_mut().enumerate().take(m) {
                *d = fixed::wrap(
                    if cols.is_wide[p] {
                        cols.wide[p][at + lane]
                    } else {
                        cols.narrow[p][at + lane] as i128
                    },
                    fmt,
                );
            }
        }
        self.fill_idle_lanes(m);
    }

    /// Idle lanes (from `m` on) repeat the last fragment, so every lane holds a real input.
    #[inline(always)]
    fn fill_idle_lanes(&mut self, m: usize) {
        if m == LANES {
            return;
        }
        for &(_, s, _, _) in &self.narrow_inputs {
            let col = &mut self.narrow[s as usize];
            let last = col[m - 1];
            col[m..].fill(last);
        }
        for &(_, s, _) in &self.wide_inputs {
            let col = &mut self.wide[s as usize];
            let last = col[m - 1];
            col[m..].fill(last);
        }
    }

    fn store(&self, m: usize, out: &mut Vec<i128>) {
        for lane in 0..m {
            for &l in &self.outputs {
                out.push(match l {
                    Loc::N(s) => self.narrow[s as usize][lane] as i128,
                    Loc::W(s) => self.wide[s as usize][lane],
                });
            }
        }
    }

    fn exec(&mut self) {
        self.step(None)
    }

    /// Load a batch from columns (if given), then run the program.
    fn step(&mut self, feed: Option<(&Columns, usize, usize)>) {
        let prog = self.prog.clone();
        #[cfg(target_arch = "x86_64")]
        {
            if hwmodel::simd::level() == 2 {
                // SAFETY: the CPU was checked for these features.
                unsafe { self.step_avx512(&prog, feed) }
            } else if hwmodel::simd::level() == 1 {
                // SAFETY: as above.
                unsafe { self.step_avx2(&prog, feed) }
            } else {
                self.step_in(&prog, feed)
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        self.step_in(&prog, feed);
    }

    // The same loops compiled for wider vector units, picked at run time, so one binary
    // runs everywhere and uses what the machine has.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512dq,avx512vl,avx512bw")]
    unsafe fn step_avx512(&mut self, prog: &[Ins], feed: Option<(&Columns, usize, usize)>) {
        self.step_in(prog, feed)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn step_avx2(&mut self, prog: &[Ins], feed: Option<(&Columns, usize, usize)>) {
        self.step_in(prog, feed)
    }

    #[inline(always)]
    fn step_in(&mut self, prog: &[Ins], feed: Option<(&Columns, usize, usize)>) {
        if let Some((cols, at, m)) = feed {
            self.load_columns(cols, at, m);
        }
        self.exec_prog(prog)
    }

    #[inline(always)]
    fn exec_prog(&mut self, prog: &[Ins]) {
        let tables = self.tables.clone();
        for ins in prog {
            if let Ins::Wide {
                node,
                args,
                nargs,
                o,
            } = *ins
            {
                self.exec_wide(node, args, nargs as usize, o);
                continue;
            }
            let base = self.narrow.as_mut_ptr();
            // SAFETY: every instruction's result column differs from its operand columns
            // (the result is allocated before any operand is freed), and all indices are
            // in range (they were allocated from this vector, which never grows after
            // compilation). So the shared operand borrows never alias the mutable result
            // borrow, and none outlives this iteration.
            let col = |s: u32| -> &Col { unsafe { &*base.add(s as usize) } };
            #[allow(clippy::mut_from_ref)]
            let out = |s: u32| -> &mut Col { unsafe { &mut *base.add(s as usize) } };
            match *ins {
                Ins::Add { a, sa, b, sb, o } => {
                    let (a, b, o) = (col(a), col(b), out(o));
                    for i in 0..LANES {
                        o[i] = (a[i] << sa) + (b[i] << sb);
                    }
                }
                Ins::Sub { a, sa, b, sb, o } => {
                    let (a, b, o) = (col(a), col(b), out(o));
                    for i in 0..LANES {
                        o[i] = (a[i] << sa) - (b[i] << sb);
                    }
                }
                Ins::Mul { a, b, o } => {
                    let (a, b, o) = (col(a), col(b), out(o));
                    for i in 0..LANES {
                        o[i] = a[i] * b[i];
                    }
                }
                Ins::Mul32 { a, b, o } => {
                    let (a, b, o) = (col(a), col(b), out(o));
                    for i in 0..LANES {
                        o[i] = (a[i] as i32 as i64) * (b[i] as i32 as i64);
                    }
                }
                Ins::Neg { a, o } => {
                    let (a, o) = (col(a), out(o));
                    for i in 0..LANES {
                        o[i] = -a[i];
                    }
                }
                Ins::ShlSat { a, d, lo, hi, o } => {
                    let (a, o) = (col(a), out(o));
                    for i in 0..LANES {
                        o[i] = (a[i] << d).clamp(lo, hi);
                    }
                }
                Ins::RndSat { a, s, lo, hi, o } => {
                    let (a, o) = (col(a), out(o));
                    round_lanes(o, a, s, Quant::Rnd);
                    for x in o.iter_mut() {
                        *x = (*x).clamp(lo, hi);
                    }
                }
                Ins::TrnSat { a, s, lo, hi, o } => {
                    let (a, o) = (col(a), out(o));
                    round_lanes(o, a, s, Quant::Trn);
                    for x in o.iter_mut() {
                        *x = (*x).clamp(lo, hi);
                    }
                }
                Ins::TrnWrap { a, s, k, signed, o } => {
                    // Truncation is the floor: no rounding decision to make.
                    let (a, o) = (col(a), out(o));
                    if signed {
                        for i in 0..LANES {
                            o[i] = ((a[i] >> s) << k) >> k;
                        }
                    } else {
                        for i in 0..LANES {
                            o[i] = (((a[i] >> s) << k) as u64 >> k) as i64;
                        }
                    }
                }
                Ins::Round {
                    a,
                    s,
                    quant,
                    ov,
                    b,
                    o,
                } => {
                    let (a, o) = (col(a), out(o));
                    round_lanes(o, a, s, quant);
                    overflow_lanes(o, ov, b);
                }
                Ins::ShlOv { a, d, ov, b, o } => {
                    let (a, o) = (col(a), out(o));
                    for i in 0..LANES {
                        o[i] = a[i] << d;
                    }
                    overflow_lanes(o, ov, b);
                }
                Ins::Lzc { a, w, o } => {
                    let (a, o) = (col(a), out(o));
                    for i in 0..LANES {
                        // An unsigned w-bit code: its leading zeros within w bits.
                        o[i] = if a[i] == 0 {
                            w as i64
                        } else {
                            (a[i].leading_zeros() - (64 - w)) as i64
                        };
                    }
                }
                Ins::Shl {
                    a,
                    k,
                    w,
                    kk,
                    signed,
                    o,
                } => {
                    let (a, k, o) = (col(a), col(k), out(o));
                    for i in 0..LANES {
                        let amt = k[i];
                        let shifted = a[i].wrapping_shl(amt as u32);
                        let v = if signed {
                            (shifted << kk) >> kk
                        } else {
                            ((shifted << kk) as u64 >> kk) as i64
                        };
                        o[i] = if amt >= w || amt < 0 { 0 } else { v };
                    }
                }
                Ins::Shr { a, k, o } => {
                    let (a, k, o) = (col(a), col(k), out(o));
                    for i in 0..LANES {
                        o[i] = a[i] >> k[i].clamp(0, 63);
                    }
                }
                Ins::Slice { a, lo, mask, o } => {
                    let (a, o) = (col(a), out(o));
                    for i in 0..LANES {
                        o[i] = (a[i] >> lo) & mask;
                    }
                }
                Ins::Cmp {
                    op,
                    a,
                    sa,
                    b,
                    sb,
                    o,
                } => {
                    let (a, b, o) = (col(a), col(b), out(o));
                    match op {
                        CmpOp::Lt => {
                            for i in 0..LANES {
                                o[i] = ((a[i] << sa) < (b[i] << sb)) as i64;
                            }
                        }
                        CmpOp::Ge => {
                            for i in 0..LANES {
                                o[i] = ((a[i] << sa) >= (b[i] << sb)) as i64;
                            }
                        }
                        CmpOp::Eq => {
                            for i in 0..LANES {
                                o[i] = ((a[i] << sa) == (b[i] << sb)) as i64;
                            }
                        }
                    }
                }
                Ins::Select { c, t, f, o } => {
                    let (c, t, f, o) = (col(c), col(t), col(f), out(o));
                    for i in 0..LANES {
                        o[i] = if c[i] != 0 { t[i] } else { f[i] };
                    }
                }
                Ins::Lut { a, table, o } => {
                    let (a, o) = (col(a), out(o));
                    let t = &tables[table as usize];
                    for i in 0..LANES {
                        o[i] = t[a[i] as usize];
                    }
                }
                Ins::Wide { .. } => unreachable!("run above"),
            }
        }
    }

    #[inline(never)]
    fn exec_wide(&mut self, node: NodeId, args: [Loc; 3], nargs: usize, o: Loc) {
        for lane in 0..LANES {
            let mut v = [0i128; 3];
            for k in 0..nargs {
                v[k] = match args[k] {
                    Loc::N(s) => self.narrow[s as usize][lane] as i128,
                    Loc::W(s) => self.wide[s as usize][lane],
                };
            }
            let r = scalar(&self.net_nodes, &self.wide_tables, node, &v[..nargs]);
            match o {
                Loc::N(s) => self.narrow[s as usize][lane] = r as i64,
                Loc::W(s) => self.wide[s as usize][lane] = r,
            }
        }
    }
}

/// The `i64` instruction for a node whose values all fit [`NARROW_BITS`].
fn narrow_ins(net: &Netlist, id: NodeId, ops: &[NodeId], a: impl Fn(usize) -> u32, o: u32) -> Ins {
    let node = &net.nodes[id];
    let fa = |k: usize| net.nodes[ops[k]].fmt;
    let align = |k: usize| (node.fmt.frac() - fa(k).frac()) as u32;
    match node.op {
        Op::Add(..) => Ins::Add {
            a: a(0),
            sa: align(0),
            b: a(1),
            sb: align(1),
            o,
        },
        Op::Sub(..) => Ins::Sub {
            a: a(0),
            sa: align(0),
            b: a(1),
            sb: align(1),
            o,
        },
        Op::Mul(..) if fits_i32(fa(0)) && fits_i32(fa(1)) => Ins::Mul32 {
            a: a(0),
            b: a(1),
            o,
        },
        Op::Mul(..) => Ins::Mul {
            a: a(0),
            b: a(1),
            o,
        },
        Op::Neg(_) => Ins::Neg { a: a(0), o },
        Op::Requant(_, q) => {
            let from = fa(0);
            let d = q.fmt.frac() - from.frac();
            let (lo, hi) = (q.fmt.min_raw() as i64, q.fmt.max_raw() as i64);
            match (d, q.quant, q.overflow) {
                (d, _, Overflow::Sat) if d >= 0 => Ins::ShlSat {
                    a: a(0),
                    d: d as u32,
                    lo,
                    hi,
                    o,
                },
                (d, Quant::Rnd, Overflow::Sat) if d < 0 => Ins::RndSat {
                    a: a(0),
                    s: (-d) as u32,
                    lo,
                    hi,
                    o,
                },
                (d, Quant::Trn, Overflow::Sat) if d < 0 => Ins::TrnSat {
                    a: a(0),
                    s: (-d) as u32,
                    lo,
                    hi,
                    o,
                },
                (d, Quant::Trn, Overflow::Wrap) if d <= 0 => Ins::TrnWrap {
                    a: a(0),
                    s: (-d) as u32,
                    k: 64 - q.fmt.width(),
                    signed: q.fmt.signed,
                    o,
                },
                (d, _, ov) if d >= 0 => Ins::ShlOv {
                    a: a(0),
                    d: d as u32,
                    ov,
                    b: Bounds::of(q.fmt),
                    o,
                },
                (d, quant, ov) => Ins::Round {
                    a: a(0),
                    s: (-d) as u32,
                    quant,
                    ov,
                    b: Bounds::of(q.fmt),
                    o,
                },
            }
        }
        Op::Lzc(_) => Ins::Lzc {
            a: a(0),
            w: fa(0).width(),
            o,
        },
        Op::Shl(..) => Ins::Shl {
            a: a(0),
            k: a(1),
            w: node.fmt.width() as i64,
            kk: 64 - node.fmt.width(),
            signed: node.fmt.signed,
            o,
        },
        Op::Shr(..) => Ins::Shr {
            a: a(0),
            k: a(1),
            o,
        },
        Op::Slice(_, hi, lo) => Ins::Slice {
            a: a(0),
            lo,
            mask: (1i64 << (hi - lo + 1)) - 1,
            o,
        },
        Op::Cmp(op, ..) => {
            let f = fa(0).frac().max(fa(1).frac());
            Ins::Cmp {
                op,
                a: a(0),
                sa: (f - fa(0).frac()) as u32,
                b: a(1),
                sb: (f - fa(1).frac()) as u32,
                o,
            }
        }
        Op::Select(..) => Ins::Select {
            c: a(0),
            t: a(1),
            f: a(2),
            o,
        },
        Op::Lut(_, t) => Ins::Lut {
            a: a(0),
            table: t as u32,
            o,
        },
        Op::Input(_) | Op::Const(_) | Op::Scale(_) => {
            unreachable!("inputs, constants and aliases are placed, not computed")
        }
        Op::Concat(..) => unreachable!("a concatenation runs in wide lanes"),
    }
}
