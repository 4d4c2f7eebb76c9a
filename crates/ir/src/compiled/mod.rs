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

mod exec;
mod lower;

use exec::*;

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
}
