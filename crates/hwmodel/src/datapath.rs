//! The signal trait every block is written against, and the readings of it that live in
//! this crate.
//!
//! A block is a Rust function generic over [`Datapath`]. Run it with [`Eval`] and it
//! computes bit-true values; run it with [`Probe`] and it resolves the format of every node
//! (that is how configs are validated and `check-config` prints its table); run it with
//! rtlgen's graph builder and it becomes a netlist. There is no second copy of a datapath.
//!
//! Every operation is explicit about formats: `add`, `sub`, `mul` and `neg` are exact and
//! widen; only `requant` drops bits, by a named mode; shifts and selects keep their format.

use crate::fixed::{self, Format, Fx, Overflow, Quant};
use crate::Error;
use std::cmp::Ordering;
use std::sync::Arc;

/// A requantization target: result format plus its quantization and overflow modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub struct Quantizer {
    pub fmt: Format,
    pub quant: Quant,
    pub overflow: Overflow,
    /// The config key this requantization's format comes from ([`crate::config::KNOBS`]),
    /// carried into the netlist so exploration finds a key's nodes by name, never by
    /// format. Not part of the hardware: the config hash skips it.
    #[serde(skip)]
    pub key: Option<&'static str>,
}

impl Quantizer {
    pub fn new(fmt: Format, quant: Quant, overflow: Overflow) -> Self {
        Quantizer {
            fmt,
            quant,
            overflow,
            key: None,
        }
    }
    /// The same requantization, attributed to config key `key`.
    pub fn keyed(self, key: &'static str) -> Self {
        Quantizer {
            key: Some(key),
            ..self
        }
    }
}

/// Comparison operators; the result is a 1-bit unsigned signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CmpOp {
    Lt,
    Ge,
    Eq,
}

impl CmpOp {
    pub fn holds(self, o: Ordering) -> bool {
        match self {
            CmpOp::Lt => o == Ordering::Less,
            CmpOp::Ge => o != Ordering::Less,
            CmpOp::Eq => o == Ordering::Equal,
        }
    }
}

/// A lookup table: `values[addr]` are raw codes of `fmt`. Shared by the model and the ROM
/// that rtlgen emits, so both read the same contents.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Table {
    pub name: String,
    pub addr_bits: u32,
    pub fmt: Format,
    pub values: Vec<i128>,
    /// The config key whose values the table holds (the rsqrt seed holds
    /// `normalizer.rsqrt`'s), as for [`Quantizer::key`].
    pub key: Option<&'static str>,
}

impl Table {
    /// Build a table by quantizing `f(addr)`; the format is the narrowest unsigned format
    /// with `frac` fraction bits that holds every entry, so no entry ever saturates.
    pub fn from_fn(
        name: &str,
        addr_bits: u32,
        frac: i32,
        q: Quant,
        f: impl Fn(u64) -> f64,
    ) -> Self {
        let wide = Format::unsigned(fixed::MAX_CONFIG_WIDTH, frac);
        let values: Vec<i128> = (0..1u64 << addr_bits)
            .map(|a| fixed::quantize_f64(f(a).max(0.0), wide, q, Overflow::Sat))
            .collect();
        let max = values.iter().copied().max().unwrap_or(0).max(1);
        let width = fixed::bits_for(max as u64);
        Table {
            name: name.to_string(),
            addr_bits,
            fmt: Format::unsigned(width, frac),
            values,
            key: None,
        }
    }
    pub fn bits(&self) -> u64 {
        self.values.len() as u64 * self.fmt.width() as u64
    }
}

/// Sequential reading of a unit's inputs. Ports are numbered by the order of the calls,
/// so the order is written in exactly one place (the unit's input reader).
pub trait InputSource {
    type Sig: Clone;
    fn input(&mut self, name: std::fmt::Arguments, fmt: Format) -> Self::Sig;
    /// An input whose format is the config key `key`'s; only the netlist records the key.
    fn keyed_input(
        &mut self,
        name: std::fmt::Arguments,
        fmt: Format,
        _key: &'static str,
    ) -> Self::Sig {
        self.input(name, fmt)
    }
}

/// The operations a datapath is written in.
pub trait Datapath: InputSource {
    fn fmt(&self, s: &Self::Sig) -> Format;
    fn output(&mut self, name: &str, s: &Self::Sig);
    /// An exact constant, given as a raw code of `fmt`.
    fn constant(&mut self, raw: i128, fmt: Format) -> Self::Sig;
    fn add(&mut self, a: &Self::Sig, b: &Self::Sig) -> Self::Sig;
    fn sub(&mut self, a: &Self::Sig, b: &Self::Sig) -> Self::Sig;
    fn mul(&mut self, a: &Self::Sig, b: &Self::Sig) -> Self::Sig;
    fn neg(&mut self, a: &Self::Sig) -> Self::Sig;
    fn requant(&mut self, a: &Self::Sig, to: Quantizer) -> Self::Sig;
    /// Multiply by 2^k by moving the binary point; no hardware.
    fn scale(&mut self, a: &Self::Sig, k: i32) -> Self::Sig;
    /// Leading zeros of an unsigned signal (its width when it is zero).
    fn lzc(&mut self, a: &Self::Sig) -> Self::Sig;
    /// `raw << amt` within `a`'s format: the bits shifted out are dropped.
    fn shl(&mut self, a: &Self::Sig, amt: &Self::Sig) -> Self::Sig;
    /// `raw >> amt` (arithmetic for signed) within `a`'s format.
    fn shr(&mut self, a: &Self::Sig, amt: &Self::Sig) -> Self::Sig;
    /// Raw bits `hi..=lo` as an unsigned integer.
    fn slice(&mut self, a: &Self::Sig, hi: u32, lo: u32) -> Self::Sig;
    fn cmp(&mut self, op: CmpOp, a: &Self::Sig, b: &Self::Sig) -> Self::Sig;
    /// `c ? t : f`; `t` and `f` must have the same format.
    fn select(&mut self, c: &Self::Sig, t: &Self::Sig, f: &Self::Sig) -> Self::Sig;
    /// `table[addr]`; the address is an unsigned integer of `table.addr_bits` bits.
    fn lut(&mut self, addr: &Self::Sig, table: &Arc<Table>) -> Self::Sig;
    /// Give a node a name (kept in the netlist and in `check-config`).
    fn label(&mut self, s: Self::Sig, _name: &str) -> Self::Sig {
        s
    }
    /// Mark an internal signal that a reading may export beside the outputs (the shading
    /// normal a render compares with its reference). No port, no hardware.
    fn observe(&mut self, _name: &str, _s: &Self::Sig) {}
    /// Name a signal as a port of the current block: an input right after the block is
    /// entered, an output just before it returns. The name is the block's own (`v_x`,
    /// `texel_00_x`, `lod`), so identical blocks keep identical module ports.
    fn port(&mut self, s: Self::Sig, _name: std::fmt::Arguments) -> Self::Sig {
        s
    }
    /// Whether this reading keeps port names (only the netlist builder does), so that
    /// the value readings skip building them.
    fn names_ports(&self) -> bool {
        false
    }
    fn enter(&mut self, _block: &'static str) {}
    fn leave(&mut self) {}
    /// Run `f` as one named block: a submodule in the netlist, a scope in the probe.
    fn block<R>(&mut self, name: &'static str, f: impl FnOnce(&mut Self) -> R) -> R
    where
        Self: Sized,
    {
        self.enter(name);
        let r = f(self);
        self.leave();
        r
    }
    /// A constant equal to the real `x`, which must be exact in `fmt`.
    fn constant_f64(&mut self, x: f64, fmt: Format) -> Self::Sig {
        let raw = fixed::quantize_f64(x, fmt, Quant::Trn, Overflow::Sat);
        self.constant(raw, fmt)
    }
}

// ---------------------------------------------------------------------------------------
// Eval: the bit-true reading.

/// Bit-true evaluation. Formats are checked once per config by [`Probe`]; a config that
/// reaches `Eval` has passed that check, so the operations here cannot fail.
#[derive(Debug, Default, Clone)]
pub struct Eval {
    inputs: Vec<i128>,
    next_input: usize,
    outputs: Vec<i128>,
    /// The result format of each sum and difference, in the order the datapath forms
    /// them: that order is the same on every vector (the datapath has no value-dependent
    /// control flow), so each exact format is derived once, not once per vector. An entry
    /// keeps its op and operand formats and is derived again where they differ (another
    /// unit or reading on the same `Eval`).
    formats: Vec<(DerivedOp, Format, Format, Format)>,
    next_format: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum DerivedOp {
    Sum,
    Difference,
}

impl Eval {
    pub fn new() -> Self {
        Self::default()
    }
    /// Load one vector of raw input codes, in port order.
    pub fn load(&mut self, inputs: &[i128]) {
        self.inputs.clear();
        self.inputs.extend_from_slice(inputs);
        self.next_input = 0;
        self.next_format = 0;
        self.outputs.clear();
    }
    pub fn outputs(&self) -> &[i128] {
        &self.outputs
    }
    /// The format [`Format::of_sum`] or [`Format::of_difference`] gives for `a` and `b`,
    /// from the entry of this op's place in the sequence when it matches.
    #[inline(always)]
    fn derived(&mut self, op: DerivedOp, a: Format, b: Format) -> Format {
        let k = self.next_format;
        self.next_format += 1;
        if let Some(&(o, x, y, f)) = self.formats.get(k) {
            if o == op && x == a && y == b {
                return f;
            }
        }
        self.derive(k, op, a, b)
    }
    /// The first time at this place, or another sequence: derive the format and keep it.
    #[cold]
    fn derive(&mut self, k: usize, op: DerivedOp, a: Format, b: Format) -> Format {
        let f = match op {
            DerivedOp::Sum => Format::of_sum(a, b),
            DerivedOp::Difference => Format::of_difference(a, b),
        }
        .expect("format checked by the probe");
        let e = (op, a, b, f);
        match self.formats.get_mut(k) {
            Some(slot) => *slot = e,
            None => self.formats.push(e),
        }
        f
    }
}

impl InputSource for Eval {
    type Sig = Fx;
    fn input(&mut self, _name: std::fmt::Arguments, fmt: Format) -> Fx {
        let raw = self.inputs.get(self.next_input).copied().unwrap_or(0);
        self.next_input += 1;
        Fx::new(fixed::wrap(raw, fmt), fmt)
    }
}

impl Datapath for Eval {
    #[inline]
    fn fmt(&self, s: &Fx) -> Format {
        s.fmt
    }
    fn output(&mut self, _name: &str, s: &Fx) {
        self.outputs.push(s.raw);
    }
    #[inline]
    fn constant(&mut self, raw: i128, fmt: Format) -> Fx {
        Fx::new(raw, fmt)
    }
    #[inline]
    fn add(&mut self, a: &Fx, b: &Fx) -> Fx {
        let f = self.derived(DerivedOp::Sum, a.fmt, b.fmt);
        a.add_in(*b, f)
    }
    #[inline]
    fn sub(&mut self, a: &Fx, b: &Fx) -> Fx {
        let f = self.derived(DerivedOp::Difference, a.fmt, b.fmt);
        a.sub_in(*b, f)
    }
    #[inline]
    fn mul(&mut self, a: &Fx, b: &Fx) -> Fx {
        *a * *b
    }
    #[inline]
    fn neg(&mut self, a: &Fx) -> Fx {
        -*a
    }
    #[inline]
    fn requant(&mut self, a: &Fx, to: Quantizer) -> Fx {
        a.requantize(to.fmt, to.quant, to.overflow)
    }
    #[inline]
    fn scale(&mut self, a: &Fx, k: i32) -> Fx {
        Fx::new(a.raw, a.fmt.scaled(k).expect("format checked by the probe"))
    }
    #[inline]
    fn lzc(&mut self, a: &Fx) -> Fx {
        let w = a.fmt.width();
        Fx::new(fixed::lzc(a.raw, w), Format::uint_for(w as u64))
    }
    #[inline]
    fn shl(&mut self, a: &Fx, amt: &Fx) -> Fx {
        Fx::new(fixed::shl(a.raw, amt.raw, a.fmt), a.fmt)
    }
    #[inline]
    fn shr(&mut self, a: &Fx, amt: &Fx) -> Fx {
        Fx::new(fixed::shr(a.raw, amt.raw), a.fmt)
    }
    #[inline]
    fn slice(&mut self, a: &Fx, hi: u32, lo: u32) -> Fx {
        let w = hi - lo + 1;
        let raw = (a.raw >> lo) & ((1i128 << w) - 1);
        Fx::new(raw, Format::unsigned(w, 0))
    }
    #[inline]
    fn cmp(&mut self, op: CmpOp, a: &Fx, b: &Fx) -> Fx {
        Fx::new(op.holds(a.cmp_value(*b)) as i128, Format::bool())
    }
    #[inline]
    fn select(&mut self, c: &Fx, t: &Fx, f: &Fx) -> Fx {
        debug_assert_eq!(t.fmt, f.fmt);
        if c.raw != 0 {
            *t
        } else {
            *f
        }
    }
    #[inline]
    fn lut(&mut self, addr: &Fx, table: &Arc<Table>) -> Fx {
        Fx::new(table.values[addr.raw as usize], table.fmt)
    }
}

// ---------------------------------------------------------------------------------------
// Probe: the format-resolution reading.

/// One node seen by the probe.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ProbeNode {
    /// Block path, e.g. `proposed/normalizer`.
    pub block: String,
    pub op: &'static str,
    pub label: Option<String>,
    pub fmt: Format,
}

/// A signal in the probe: its format and the node that produced it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ProbeSig {
    pub fmt: Format,
    node: Option<usize>,
}

/// Resolves every node's format without values; records the first problems it meets.
#[derive(Debug, Default, Clone)]
pub struct Probe {
    /// The open blocks, each numbered among its siblings: `proposed/normalizer#2`.
    path: Vec<String>,
    siblings: Vec<std::collections::BTreeMap<&'static str, usize>>,
    pub nodes: Vec<ProbeNode>,
    pub inputs: Vec<(String, Format)>,
    pub outputs: Vec<(String, Format)>,
    pub tables: Vec<(String, Arc<Table>)>,
    pub errors: Vec<String>,
}

impl Probe {
    pub fn new() -> Self {
        Self::default()
    }
    fn block_path(&self) -> String {
        self.path.join("/")
    }
    fn node(&mut self, op: &'static str, r: Result<Format, Error>) -> ProbeSig {
        match r {
            Ok(fmt) => {
                self.nodes.push(ProbeNode {
                    block: self.block_path(),
                    op,
                    label: None,
                    fmt,
                });
                ProbeSig {
                    fmt,
                    node: Some(self.nodes.len() - 1),
                }
            }
            Err(e) => {
                self.fail(op, e.to_string());
                ProbeSig {
                    fmt: Format::bool(),
                    node: None,
                }
            }
        }
    }
    fn fail(&mut self, op: &str, msg: String) {
        if self.errors.len() < 32 {
            self.errors
                .push(format!("in block `{}`, {op}: {msg}", self.block_path()));
        }
    }
    /// Total ROM bits of the tables seen.
    pub fn table_bits(&self) -> u64 {
        self.tables.iter().map(|(_, t)| t.bits()).sum()
    }
}

impl InputSource for Probe {
    type Sig = ProbeSig;
    fn input(&mut self, name: std::fmt::Arguments, fmt: Format) -> ProbeSig {
        let name = name.to_string();
        if fmt.width() > fixed::MAX_CONFIG_WIDTH {
            self.fail(
                "input",
                format!(
                    "port `{name}` is {fmt}, wider than {} bits",
                    fixed::MAX_CONFIG_WIDTH
                ),
            );
        }
        self.inputs.push((name.to_string(), fmt));
        ProbeSig { fmt, node: None }
    }
}

impl Datapath for Probe {
    fn fmt(&self, s: &ProbeSig) -> Format {
        s.fmt
    }
    fn output(&mut self, name: &str, s: &ProbeSig) {
        self.outputs.push((name.to_string(), s.fmt));
    }
    fn constant(&mut self, raw: i128, fmt: Format) -> ProbeSig {
        if !fmt.contains_raw(raw) {
            self.fail("constant", format!("{raw} does not fit {fmt}"));
        }
        self.node("const", Ok(fmt))
    }
    fn add(&mut self, a: &ProbeSig, b: &ProbeSig) -> ProbeSig {
        self.node("add", Format::of_sum(a.fmt, b.fmt))
    }
    fn sub(&mut self, a: &ProbeSig, b: &ProbeSig) -> ProbeSig {
        self.node("sub", Format::of_difference(a.fmt, b.fmt))
    }
    fn mul(&mut self, a: &ProbeSig, b: &ProbeSig) -> ProbeSig {
        self.node("mul", Format::of_product(a.fmt, b.fmt))
    }
    fn neg(&mut self, a: &ProbeSig) -> ProbeSig {
        self.node("neg", Format::of_negation(a.fmt))
    }
    fn requant(&mut self, a: &ProbeSig, to: Quantizer) -> ProbeSig {
        // Alignment shifts must stay inside the i128 the core computes in.
        let a = a.fmt;
        let span = to.fmt.frac().max(a.frac()) + a.int_bits().max(to.fmt.int_bits());
        if span > fixed::MAX_WIDTH as i32 {
            self.fail("requant", format!("{a} -> {} spans {span} bits", to.fmt));
        }
        self.node("requant", Ok(to.fmt))
    }
    fn scale(&mut self, a: &ProbeSig, k: i32) -> ProbeSig {
        self.node("scale", a.fmt.scaled(k))
    }
    fn lzc(&mut self, a: &ProbeSig) -> ProbeSig {
        if a.fmt.signed {
            self.fail("lzc", format!("operand must be unsigned, got {}", a.fmt));
        }
        self.node("lzc", Ok(Format::uint_for(a.fmt.width() as u64)))
    }
    fn shl(&mut self, a: &ProbeSig, _amt: &ProbeSig) -> ProbeSig {
        self.node("shl", Ok(a.fmt))
    }
    fn shr(&mut self, a: &ProbeSig, _amt: &ProbeSig) -> ProbeSig {
        self.node("shr", Ok(a.fmt))
    }
    fn slice(&mut self, a: &ProbeSig, hi: u32, lo: u32) -> ProbeSig {
        if hi < lo || hi >= a.fmt.width() {
            self.fail("slice", format!("bits {hi}..{lo} of {}", a.fmt));
            return self.node("slice", Ok(Format::bool()));
        }
        self.node("slice", Ok(Format::unsigned(hi - lo + 1, 0)))
    }
    fn cmp(&mut self, _op: CmpOp, a: &ProbeSig, b: &ProbeSig) -> ProbeSig {
        let r = Format::common(a.fmt, b.fmt).map(|_| Format::bool());
        self.node("cmp", r)
    }
    fn select(&mut self, _c: &ProbeSig, t: &ProbeSig, f: &ProbeSig) -> ProbeSig {
        if t.fmt != f.fmt {
            let e = Error::Mismatch {
                what: "select",
                a: t.fmt,
                b: f.fmt,
            };
            self.fail("select", e.to_string());
        }
        self.node("select", Ok(t.fmt))
    }
    fn lut(&mut self, addr: &ProbeSig, table: &Arc<Table>) -> ProbeSig {
        if addr.fmt.width() != table.addr_bits || addr.fmt.signed {
            self.fail(
                "lut",
                format!(
                    "table `{}` wants a u{} address, got {}",
                    table.name, table.addr_bits, addr.fmt
                ),
            );
        }
        let path = self.block_path();
        self.tables.push((path, table.clone()));
        self.node("lut", Ok(table.fmt))
    }
    fn label(&mut self, s: ProbeSig, name: &str) -> ProbeSig {
        if let Some(n) = s.node {
            self.nodes[n].label = Some(name.to_string());
        }
        s
    }
    fn enter(&mut self, block: &'static str) {
        if self.siblings.is_empty() {
            self.siblings.push(Default::default());
        }
        let n = self
            .siblings
            .last_mut()
            .expect("root scope")
            .entry(block)
            .or_insert(0);
        let name = if *n == 0 {
            block.to_string()
        } else {
            format!("{block}#{n}")
        };
        *n += 1;
        self.path.push(name);
        self.siblings.push(Default::default());
    }
    fn leave(&mut self) {
        self.path.pop();
        self.siblings.pop();
    }
}
