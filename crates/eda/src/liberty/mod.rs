//! The cell library: the one model of a Liberty file that synthesis, timing, gate-level
//! simulation and energy all read. The file is parsed once by the `liberty-db` crate
//! (scalar or NLDM tables, plain or gzipped) and reduced to what bumpmux uses: units,
//! areas, pin directions and capacitances, functions, `ff` groups, timing arcs with their
//! tables, setup constraints, leakage, and which cells synthesis may not use.
//!
//! The flow needs three kinds of cell:
//! - an inverter and a 2-input NAND, without which ABC cannot map arbitrary logic; the
//!   NAND's area is also the gate equivalent (GE) every reported area is divided by;
//! - a D flip-flop clocked on the rising edge, for pipeline registers (`dfflibmap`).
//!   Data registers have no reset and the valid chain a synchronous one, so a plain D
//!   flip-flop is enough.
//!
//! Functions are read from the crate's expression trees and recognized by their truth
//! table, not by cell name, so `NAND2_X1`, `sky130_fd_sc_hd__nand2_1` and `ND2` all count.
//!
//! Cells that a real flow never maps to (isolation, probe, tap, fill, decap, diode, clock
//! and delay cells, the library's own `dont_use`, and the user's `--dont-use` globs) are
//! left out of the copy of the library that Yosys maps to; OpenSTA reads the whole file.

use crate::Error;
use liberty_db::biodivine_lib_bdd::boolean_expression::BooleanExpression as Expr;
use liberty_db::pin::Direction;
use liberty_db::timing::{TimingTableLookUp, TimingType};
use liberty_db::{DefaultCtx, Library};
use std::path::{Path, PathBuf};
use std::sync::Arc;

mod read;
pub use read::parse;

/// The shipped library (NanGate-45 X1 areas divided by NAND2_X1's, scalar delays).
pub const BUILT_IN_TEXT: &str = include_str!("../../../../lib/bumpmux_ge.lib");

/// Name patterns of cells no synthesis flow maps logic to, with the reason reported.
pub const DEFAULT_DONT_USE: &[(&str, &str)] = &[
    ("*lpflow*", "isolation / power-gating cell"),
    ("*isobuf*", "isolation cell"),
    ("*probe*", "probe cell"),
    ("*tap*", "tap cell"),
    ("*fill*", "filler cell"),
    ("*decap*", "decap cell"),
    ("*diode*", "antenna diode"),
    ("*clkbuf*", "clock buffer"),
    ("*clkinv*", "clock inverter"),
    ("*clkdlybuf*", "clock delay cell"),
    ("*dlygate*", "delay cell"),
    ("*dlymetal*", "delay cell"),
];

/// A two-dimensional lookup table (NLDM): `values[i1 * index_2.len() + i2]`, read by
/// bilinear interpolation, and extrapolation past the last index as Liberty specifies. A
/// scalar table has empty indices and one value.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    pub index_1: Vec<f64>,
    pub index_2: Vec<f64>,
    pub values: Vec<f64>,
}

/// A lookup-table template's two indices, when it gives them.
type TemplateIndices<'a> = (&'a Option<Vec<f64>>, &'a Option<Vec<f64>>);

impl Table {
    /// A table from its indices and values; an index the table does not write is its
    /// template's.
    fn with_template(
        index_1: &[f64],
        index_2: &[f64],
        values: &[f64],
        template: Option<TemplateIndices>,
    ) -> Table {
        let pick = |own: &[f64], t: Option<&Option<Vec<f64>>>| {
            if own.is_empty() {
                t.and_then(|t| t.clone()).unwrap_or_default()
            } else {
                own.to_vec()
            }
        };
        Table {
            index_1: pick(index_1, template.map(|t| t.0)),
            index_2: pick(index_2, template.map(|t| t.1)),
            values: values.to_vec(),
        }
    }

    fn from_timing(t: &TimingTableLookUp<DefaultCtx>) -> Table {
        let tm = t.extra_ctx.lut_template.as_ref();
        Table::with_template(
            &t.index_1,
            &t.index_2,
            &t.values,
            tm.map(|tm| (&tm.index_1, &tm.index_2)),
        )
    }

    fn from_lookup(t: &liberty_db::table::TableLookUp<DefaultCtx>) -> Table {
        use liberty_db::table::TableCtx as _;
        let tm = t.extra_ctx.lut_template().as_ref();
        Table::with_template(
            &t.index_1,
            &t.index_2,
            &t.values.inner,
            tm.map(|tm| (&tm.index_1, &tm.index_2)),
        )
    }

    /// The value at (x on index_1, y on index_2).
    pub fn at(&self, x: f64, y: f64) -> f64 {
        fn bracket(idx: &[f64], x: f64) -> (usize, f64) {
            if idx.len() < 2 {
                return (0, 0.0);
            }
            let k = idx
                .windows(2)
                .position(|w| x <= w[1])
                .unwrap_or(idx.len() - 2);
            let (a, b) = (idx[k], idx[k + 1]);
            (k, if b > a { (x - a) / (b - a) } else { 0.0 })
        }
        let n2 = self.index_2.len().max(1);
        let v = |i: usize, j: usize| self.values.get(i * n2 + j).copied().unwrap_or(0.0);
        match (self.index_1.len() >= 2, self.index_2.len() >= 2) {
            (false, false) => v(0, 0),
            (true, false) => {
                let (i, t) = bracket(&self.index_1, x);
                // One row of index_1 values.
                let w = |k| self.values.get(k).copied().unwrap_or(0.0);
                w(i) + t * (w(i + 1) - w(i))
            }
            (false, true) => {
                let (j, u) = bracket(&self.index_2, y);
                v(0, j) + u * (v(0, j + 1) - v(0, j))
            }
            (true, true) => {
                let (i, t) = bracket(&self.index_1, x);
                let (j, u) = bracket(&self.index_2, y);
                let a = v(i, j) + u * (v(i, j + 1) - v(i, j));
                let b = v(i + 1, j) + u * (v(i + 1, j + 1) - v(i + 1, j));
                a + t * (b - a)
            }
        }
    }
}

/// A timing arc from an input (or the clock) to an output pin, in library units.
#[derive(Debug, Clone, PartialEq)]
pub struct TimingArc {
    pub from: String,
    /// A clock-to-output arc of a flip-flop.
    pub clock_edge: bool,
    pub cell_rise: Option<Table>,
    pub cell_fall: Option<Table>,
    pub rise_transition: Option<Table>,
    pub fall_transition: Option<Table>,
}

impl TimingArc {
    /// The slower edge's delay at input slew `slew` and output load `load`.
    pub fn delay(&self, slew: f64, load: f64) -> f64 {
        let r = self.cell_rise.as_ref().map_or(0.0, |t| t.at(slew, load));
        let f = self.cell_fall.as_ref().map_or(0.0, |t| t.at(slew, load));
        r.max(f)
    }
    /// The slower edge's output transition.
    pub fn transition(&self, slew: f64, load: f64) -> f64 {
        let r = self
            .rise_transition
            .as_ref()
            .map_or(0.0, |t| t.at(slew, load));
        let f = self
            .fall_transition
            .as_ref()
            .map_or(0.0, |t| t.at(slew, load));
        r.max(f)
    }
}

/// One `internal_power` group: the energy a pin's rising and falling transitions take
/// inside the cell, in the library's energy unit (capacitance unit × voltage unit²), by
/// (input slew, output load) on an output pin and by input slew on an input pin.
#[derive(Debug, Clone, PartialEq)]
pub struct InternalPower {
    pub related: Vec<String>,
    pub rise: Option<Table>,
    pub fall: Option<Table>,
}

/// The mean internal energy of a rising (or falling) transition over a pin's groups,
/// whichever input or state they are for: a simulation counts the pin's edges, not
/// their causes.
pub fn internal_energy(groups: &[InternalPower], rise: bool, slew: f64, load: f64) -> f64 {
    let e: Vec<f64> = groups
        .iter()
        .filter_map(|g| {
            if rise {
                g.rise.as_ref()
            } else {
                g.fall.as_ref()
            }
        })
        .map(|t| t.at(slew, load))
        .collect();
    if e.is_empty() {
        0.0
    } else {
        e.iter().sum::<f64>() / e.len() as f64
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct InputPin {
    pub name: String,
    /// Input capacitance in the library's capacitance unit (0 when not given).
    pub capacitance: f64,
    pub clock: bool,
    /// Setup constraint against the clock (flip-flop data pins), by (clock slew, data slew).
    pub setup: Option<Table>,
    /// Energy of the pin's own transitions (a flip-flop's clock pin, say).
    pub internal: Vec<InternalPower>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct OutputPin {
    pub name: String,
    /// The function, as the crate's expression tree; `None` for a pin without one.
    pub function: Option<Expr>,
    pub arcs: Vec<TimingArc>,
    /// Energy of the output's transitions.
    pub internal: Vec<InternalPower>,
}

/// An `ff` group: its state variables and the expressions over the cell's pins.
#[derive(Debug, Clone, PartialEq)]
pub struct Ff {
    pub state: String,
    pub state_n: String,
    pub next_state: Expr,
    pub clocked_on: Expr,
    pub clear: Option<Expr>,
    pub preset: Option<Expr>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    pub name: String,
    pub area: f64,
    pub inputs: Vec<InputPin>,
    pub outputs: Vec<OutputPin>,
    pub ff: Option<Ff>,
    /// A latch or a state table: sequential, but not modelled.
    pub other_state: bool,
    /// Leakage, in the library's leakage power unit.
    pub leakage: f64,
}

impl Cell {
    /// The truth table of the single output over the inputs (row r sets input k to bit
    /// k of r), for a combinational cell with one output.
    pub fn truth_table(&self) -> Option<Vec<bool>> {
        if self.ff.is_some() || self.other_state {
            return None;
        }
        let [out] = self.outputs.as_slice() else {
            return None;
        };
        let f = out.function.as_ref()?;
        let names: Vec<&str> = self.inputs.iter().map(|p| p.name.as_str()).collect();
        (0..1usize << names.len())
            .map(|row| {
                eval(f, &|v| {
                    names
                        .iter()
                        .position(|n| *n == v)
                        .map(|k| row >> k & 1 == 1)
                })
            })
            .collect()
    }
    pub fn input(&self, name: &str) -> Option<&InputPin> {
        self.inputs.iter().find(|p| p.name == name)
    }
}

/// The value of `e` with variables read by `var`; `None` if one is unknown.
pub fn eval(e: &Expr, var: &dyn Fn(&str) -> Option<bool>) -> Option<bool> {
    Some(match e {
        Expr::Const(b) => *b,
        Expr::Variable(v) => var(v)?,
        Expr::Not(a) => !eval(a, var)?,
        Expr::And(a, b) => eval(a, var)? & eval(b, var)?,
        Expr::Or(a, b) => eval(a, var)? | eval(b, var)?,
        Expr::Xor(a, b) => eval(a, var)? ^ eval(b, var)?,
        Expr::Imp(a, b) => !eval(a, var)? | eval(b, var)?,
        Expr::Iff(a, b) => eval(a, var)? == eval(b, var)?,
        Expr::Cond(c, a, b) => {
            if eval(c, var)? {
                eval(a, var)?
            } else {
                eval(b, var)?
            }
        }
    })
}

/// A function as a Verilog expression (fully parenthesized, so no precedence question).
pub fn to_verilog(e: &Expr) -> String {
    match e {
        Expr::Const(b) => if *b { "1'b1" } else { "1'b0" }.into(),
        Expr::Variable(v) => v.clone(),
        Expr::Not(a) => format!("~({})", to_verilog(a)),
        Expr::And(a, b) => format!("({} & {})", to_verilog(a), to_verilog(b)),
        Expr::Or(a, b) => format!("({} | {})", to_verilog(a), to_verilog(b)),
        Expr::Xor(a, b) => format!("({} ^ {})", to_verilog(a), to_verilog(b)),
        Expr::Imp(a, b) => format!("(~({}) | {})", to_verilog(a), to_verilog(b)),
        Expr::Iff(a, b) => format!("({} ~^ {})", to_verilog(a), to_verilog(b)),
        Expr::Cond(c, a, b) => format!(
            "({} ? {} : {})",
            to_verilog(c),
            to_verilog(a),
            to_verilog(b)
        ),
    }
}

/// A cell left out of mapping, and why.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Excluded {
    pub cell: String,
    pub reason: String,
}

/// A checked cell library.
#[derive(Debug, Clone, PartialEq)]
pub struct Liberty {
    /// The file as given (the built-in library: its copy under the cache directory).
    pub path: PathBuf,
    /// What Yosys maps to: `path`, or a copy without the excluded cells.
    pub map_path: PathBuf,
    /// A plain-text copy (a gzipped library unpacked) for the tools that read it whole.
    pub text_path: PathBuf,
    /// The `library (name)` it declares.
    pub name: String,
    /// Every cell of the file, excluded ones too.
    pub cells: Arc<Vec<Cell>>,
    /// Area of its smallest usable 2-input NAND, in the library's area unit.
    pub nand2_area: f64,
    /// Input capacitance of that NAND's first pin: the fan-out unit of default loads.
    pub nand2_input_cap: f64,
    /// Names of its flip-flop cells (cells with an `ff` group).
    pub flip_flops: Vec<String>,
    /// One `time_unit` in ps, one capacitance unit in fF, volts, one leakage unit in nW.
    pub time_unit_ps: f64,
    pub cap_unit_ff: f64,
    pub voltage: f64,
    pub leakage_unit_nw: f64,
    /// Cells synthesis may not map to.
    pub excluded: Vec<Excluded>,
    /// SHA-256 of the file's text, first 12 hex digits: the key of per-library caches.
    pub hash: String,
    /// The built-in library, not a user's file.
    pub built_in: bool,
}

impl Liberty {
    /// How reports name it: the built-in library by its place in the repository, a
    /// user's by its path.
    pub fn label(&self) -> String {
        if self.built_in {
            "lib/bumpmux_ge.lib".into()
        } else {
            self.path.display().to_string()
        }
    }
    /// The unit areas are given in: GE for the built-in library (whose areas are GE
    /// already), the library's own unit otherwise (µm² in every foundry library).
    pub fn area_unit(&self) -> &'static str {
        if self.built_in {
            "GE"
        } else {
            "µm²"
        }
    }
    /// Whether any delay depends on the output load (NLDM tables), so that buffering and
    /// gate sizing pay off in mapping.
    pub fn load_dependent(&self) -> bool {
        self.cells.iter().any(|c| {
            c.outputs.iter().flat_map(|o| &o.arcs).any(|a| {
                [&a.cell_rise, &a.cell_fall]
                    .into_iter()
                    .flatten()
                    .any(|t| t.index_2.len() >= 2 || t.index_1.len() >= 2)
            })
        })
    }
    pub fn cell(&self, name: &str) -> Option<&Cell> {
        self.cells.iter().find(|c| c.name == name)
    }
    pub fn is_excluded(&self, name: &str) -> bool {
        self.excluded.iter().any(|e| e.cell == name)
    }
    /// The default output load of a unit and its nominal fan-out load: four NAND2 inputs.
    pub fn fo4_load(&self) -> f64 {
        4.0 * self.nand2_input_cap
    }
    /// The nominal input slew: the library inverter's output transition at FO4, driven
    /// by its own smallest slew index.
    pub fn nominal_slew(&self) -> f64 {
        let inv = self
            .cells
            .iter()
            .filter(|c| !self.is_excluded(&c.name))
            .filter(|c| c.truth_table() == Some(vec![true, false]))
            .min_by(|a, b| a.area.total_cmp(&b.area));
        let arc = inv.and_then(|c| c.outputs[0].arcs.first());
        let first = arc
            .and_then(|a| a.rise_transition.as_ref())
            .and_then(|t| t.index_1.first().copied())
            .unwrap_or(0.0);
        arc.map_or(0.0, |a| a.transition(first, self.fo4_load()))
    }
}

/// The built-in library as a file (Yosys reads files): written once, by content hash,
/// under the cache directory, so an installed binary needs no source tree.
/// A read-only cache directory falls back to the temp directory.
pub fn built_in() -> Result<Liberty, Error> {
    let cache = crate::workdir::cache_dir().join("liberty");
    let name = |tag: &str| format!("bumpmux_ge-{tag}.lib");
    let path = match write_cached(&cache, BUILT_IN_TEXT, name) {
        Ok(p) => p,
        Err(_) => write_cached(
            &std::env::temp_dir().join("bumpmux-liberty"),
            BUILT_IN_TEXT,
            name,
        )?,
    };
    let mut lib = parse(BUILT_IN_TEXT, &path, &[])?;
    lib.built_in = true;
    Ok(lib)
}

fn digest(text: &str) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(text.as_bytes())
        .iter()
        .take(6)
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// `text` as a file under `dir`, named by its content hash; reused when present.
fn write_cached(dir: &Path, text: &str, name: impl Fn(&str) -> String) -> Result<PathBuf, Error> {
    let tag = digest(text);
    let path = dir.join(name(&tag));
    if std::fs::metadata(&path).is_ok_and(|m| m.len() == text.len() as u64) {
        return Ok(path);
    }
    let err = |source| Error::Write {
        path: path.display().to_string(),
        source,
    };
    std::fs::create_dir_all(dir).map_err(err)?;
    // A private temporary name, renamed into place: concurrent runs never see a partial
    // file.
    let tmp = dir.join(format!(".{}.{}.tmp", name(&tag), std::process::id()));
    std::fs::write(&tmp, text).map_err(err)?;
    std::fs::rename(&tmp, &path).map_err(err)?;
    Ok(path)
}

/// Read and check a user's Liberty file (plain or gzipped). `dont_use` adds glob
/// patterns of cells synthesis may not map to, beside the defaults.
pub fn read(path: &Path, dont_use: &[String]) -> Result<Liberty, Error> {
    let shown = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| Error::LibraryRead {
        path: shown.clone(),
        source,
    })?;
    let text = if bytes.starts_with(&[0x1f, 0x8b]) {
        use std::io::Read as _;
        let mut s = String::new();
        flate2::read::GzDecoder::new(bytes.as_slice())
            .read_to_string(&mut s)
            .map_err(|source| Error::LibraryRead {
                path: shown.clone(),
                source,
            })?;
        s
    } else {
        String::from_utf8(bytes).map_err(|e| Error::LibraryRead {
            path: shown.clone(),
            source: std::io::Error::new(std::io::ErrorKind::InvalidData, e),
        })?
    };
    let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    parse(&text, &abs, dont_use)
}

fn pattern_matches(pattern: &str, name: &str) -> Result<bool, Error> {
    glob::Pattern::new(pattern)
        .map(|p| p.matches(name))
        .map_err(|e| Error::Pattern {
            pattern: pattern.to_string(),
            reason: e.to_string(),
        })
}

#[cfg(test)]
mod tests;
