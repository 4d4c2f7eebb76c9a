//! The cell library synthesis maps to: the built-in one, or a user's Liberty file, read
//! once and checked for the cells the flow needs before Yosys sees it.
//!
//! The flow needs three kinds of cell:
//! - an inverter and a 2-input NAND, without which ABC cannot map arbitrary logic; the
//!   NAND's area is also the gate equivalent (GE) every reported area is divided by;
//! - a D flip-flop clocked on the rising edge, for pipeline registers (`dfflibmap`).
//!   Registers have a synchronous reset, so a plain D flip-flop is enough.
//!
//! Functions are read as Liberty boolean expressions and recognized by their truth
//! table, not by cell name, so `NAND2_X1`, `sky130_fd_sc_hd__nand2_1` and `ND2` all
//! count.

use std::path::{Path, PathBuf};

/// The shipped library (NanGate-45 X1 areas divided by NAND2_X1's, scalar delays).
pub const BUILT_IN_TEXT: &str = include_str!("../../../lib/bumpmux_ge.lib");

/// A checked cell library.
#[derive(Debug, Clone, PartialEq)]
pub struct Liberty {
    pub path: PathBuf,
    /// The `library (name)` it declares.
    pub name: String,
    pub cells: usize,
    /// Area of its smallest 2-input NAND, in the library's area unit.
    pub nand2_area: f64,
    /// Names of its flip-flop cells (cells with an `ff` group).
    pub flip_flops: Vec<String>,
    /// The built-in library, not a user's file.
    pub built_in: bool,
}

#[derive(Debug, thiserror::Error)]
pub enum LibertyError {
    #[error("cannot read cell library `{path}`")]
    Read {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error(
        "cell library `{path}` has no cell groups (`cell (NAME) {{ ... }}`); is it a Liberty file?"
    )]
    NoCells { path: String },
    #[error("cell library `{path}` has no {what}, which the synthesis flow needs: {why}")]
    Missing {
        path: String,
        what: &'static str,
        why: &'static str,
    },
    #[error("cannot write the built-in cell library to `{path}`")]
    Write {
        path: String,
        #[source]
        source: std::io::Error,
    },
}

#[derive(Debug, Default)]
struct Cell {
    name: String,
    area: Option<f64>,
    inputs: Vec<String>,
    /// Output pin functions.
    functions: Vec<String>,
    ff: Option<(String, String)>,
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
}

/// The built-in library as a file (Yosys reads files): written once, by content hash,
/// under the cache directory, so an installed binary needs no source tree.
/// A read-only cache directory falls back to the temp directory.
pub fn built_in() -> Result<Liberty, LibertyError> {
    let cache = crate::workdir::cache_dir().join("liberty");
    let path = match write_built_in(&cache) {
        Ok(p) => p,
        Err(_) => write_built_in(&std::env::temp_dir().join("bumpmux-liberty"))?,
    };
    let mut lib = parse(BUILT_IN_TEXT, &path)?;
    lib.built_in = true;
    Ok(lib)
}

fn write_built_in(dir: &Path) -> Result<PathBuf, LibertyError> {
    use sha2::{Digest, Sha256};
    let digest = Sha256::digest(BUILT_IN_TEXT.as_bytes());
    let tag: String = digest.iter().take(6).map(|b| format!("{b:02x}")).collect();
    let path = dir.join(format!("bumpmux_ge-{tag}.lib"));
    if std::fs::read(&path).ok().as_deref() == Some(BUILT_IN_TEXT.as_bytes()) {
        return Ok(path);
    }
    let err = |source| LibertyError::Write {
        path: path.display().to_string(),
        source,
    };
    std::fs::create_dir_all(dir).map_err(err)?;
    // A private temporary name, renamed into place: concurrent runs never see a partial
    // file.
    let tmp = dir.join(format!(".bumpmux_ge-{tag}.{}.tmp", std::process::id()));
    std::fs::write(&tmp, BUILT_IN_TEXT).map_err(err)?;
    std::fs::rename(&tmp, &path).map_err(err)?;
    Ok(path)
}

/// Read and check a user's Liberty file.
pub fn read(path: &Path) -> Result<Liberty, LibertyError> {
    let text = std::fs::read_to_string(path).map_err(|source| LibertyError::Read {
        path: path.display().to_string(),
        source,
    })?;
    let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    parse(&text, &abs)
}

/// Read and check Liberty text; `path` is where Yosys will read it.
pub fn parse(text: &str, path: &Path) -> Result<Liberty, LibertyError> {
    let shown = path.display().to_string();
    let (name, cells) = scan(text);
    if cells.is_empty() {
        return Err(LibertyError::NoCells { path: shown });
    }
    let table = |c: &Cell| -> Option<Vec<bool>> {
        let [f] = c.functions.as_slice() else {
            return None;
        };
        truth_table(f, &c.inputs)
    };
    let has_inverter = cells
        .iter()
        .any(|c| c.ff.is_none() && c.inputs.len() == 1 && table(c) == Some(vec![true, false]));
    if !has_inverter {
        return Err(LibertyError::Missing {
            path: shown,
            what: "inverter (a 1-input cell with function !A)",
            why: "ABC maps logic to the library's cells and needs an inverter",
        });
    }
    // Rows in input order: (A, B) = 00, 10, 01, 11 with the first input as bit 0.
    let nand2_area = cells
        .iter()
        .filter(|c| c.ff.is_none() && c.inputs.len() == 2)
        .filter(|c| table(c) == Some(vec![true, true, true, false]))
        .filter_map(|c| c.area)
        .fold(None, |m: Option<f64>, a| Some(m.map_or(a, |m| m.min(a))));
    let Some(nand2_area) = nand2_area.filter(|&a| a > 0.0) else {
        return Err(LibertyError::Missing {
            path: shown,
            what: "2-input NAND with an area (function !(A&B), `area : X;`)",
            why: "ABC needs it to map logic, and reported areas are in its gate equivalents",
        });
    };
    let rising_d = |c: &Cell| {
        c.ff.as_ref().is_some_and(|(next, clk)| {
            c.inputs.iter().any(|p| p == next.trim()) && c.inputs.iter().any(|p| p == clk.trim())
        })
    };
    let flip_flops: Vec<String> = cells
        .iter()
        .filter(|c| c.ff.is_some())
        .map(|c| c.name.clone())
        .collect();
    if !cells.iter().any(rising_d) {
        return Err(LibertyError::Missing {
            path: shown,
            what: "D flip-flop clocked on the rising edge (an `ff` group with next_state a pin and clocked_on a pin)",
            why: "pipeline registers map to it (`dfflibmap`)",
        });
    }
    Ok(Liberty {
        path: path.to_path_buf(),
        name,
        cells: cells.len(),
        nand2_area,
        flip_flops,
        built_in: false,
    })
}

/// The library name and its cells. Liberty is a nest of `name (args) { ... }` groups and
/// `attr : value;` pairs; this reads only what the checks need and skips the rest
/// (timing tables, comments).
fn scan(text: &str) -> (String, Vec<Cell>) {
    let text = strip_comments(text);
    let mut lib = String::new();
    let mut cells: Vec<Cell> = Vec::new();
    // The group stack: (group name, its argument).
    let mut stack: Vec<(String, String)> = Vec::new();
    let mut pin_dir: Option<(String, Option<String>)> = None;
    let mut i = 0;
    let b = text.as_bytes();
    while i < b.len() {
        match b[i] {
            b'{' => i += 1,
            b'}' => {
                if let Some((g, _)) = stack.pop() {
                    if g == "pin" {
                        if let (Some((pin, dir)), Some(c)) = (pin_dir.take(), cells.last_mut()) {
                            if dir.as_deref() == Some("input") {
                                c.inputs.push(pin);
                            }
                        }
                    }
                }
                i += 1;
            }
            _ => {
                // A statement runs to `;` or `{` (a group header) or `}`.
                let end = text[i..]
                    .find([';', '{', '}'])
                    .map(|e| i + e)
                    .unwrap_or(b.len());
                let stmt = text[i..end].trim();
                let opens = end < b.len() && b[end] == b'{';
                if opens {
                    let (g, arg) = group_header(stmt);
                    match g.as_str() {
                        "library" if stack.is_empty() => lib = arg.clone(),
                        "cell" if stack.len() == 1 => cells.push(Cell {
                            name: arg.clone(),
                            ..Cell::default()
                        }),
                        "pin" if stack.len() == 2 => pin_dir = Some((arg.clone(), None)),
                        "ff" if stack.len() == 2 => {
                            if let Some(c) = cells.last_mut() {
                                c.ff = Some((String::new(), String::new()));
                            }
                        }
                        _ => {}
                    }
                    stack.push((g, arg));
                    i = end + 1;
                    continue;
                }
                if let Some((k, v)) = stmt.split_once(':') {
                    let (k, v) = (k.trim(), v.trim().trim_matches('"').trim());
                    let top = stack.last().map(|(g, _)| g.as_str());
                    match (stack.len(), top, k) {
                        (2, Some("cell"), "area") => {
                            if let Some(c) = cells.last_mut() {
                                c.area = v.parse().ok();
                            }
                        }
                        (3, Some("pin"), "direction") => {
                            if let Some(p) = pin_dir.as_mut() {
                                p.1 = Some(v.to_string());
                            }
                        }
                        (3, Some("pin"), "function") => {
                            if let Some(c) = cells.last_mut() {
                                c.functions.push(v.to_string());
                            }
                        }
                        (3, Some("ff"), "next_state") | (3, Some("ff"), "clocked_on") => {
                            if let Some((n, c)) = cells.last_mut().and_then(|c| c.ff.as_mut()) {
                                if k == "next_state" {
                                    *n = v.to_string();
                                } else {
                                    *c = v.to_string();
                                }
                            }
                        }
                        _ => {}
                    }
                }
                i = if end < b.len() && b[end] == b';' {
                    end + 1
                } else {
                    end
                };
            }
        }
    }
    (lib, cells)
}

fn strip_comments(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(s) = rest.find("/*") {
        out.push_str(&rest[..s]);
        rest = rest[s + 2..]
            .find("*/")
            .map_or("", |e| &rest[s + 2 + e + 2..]);
    }
    out.push_str(rest);
    // Line continuations join a statement's lines.
    out.replace("\\\n", " ")
}

fn group_header(stmt: &str) -> (String, String) {
    match stmt.split_once('(') {
        Some((g, rest)) => (
            g.trim().to_string(),
            rest.rsplit_once(')')
                .map_or(rest, |(a, _)| a)
                .trim()
                .trim_matches('"')
                .to_string(),
        ),
        None => (stmt.trim().to_string(), String::new()),
    }
}

/// The truth table of a Liberty boolean function over `inputs` (row r sets input k to
/// bit k of r), or None if it names another pin or does not parse.
fn truth_table(f: &str, inputs: &[String]) -> Option<Vec<bool>> {
    (0..1usize << inputs.len())
        .map(|row| {
            let mut p = Expr {
                s: f.as_bytes(),
                i: 0,
                inputs,
                row,
            };
            let v = p.or()?;
            p.skip();
            (p.i == p.s.len()).then_some(v)
        })
        .collect()
}

/// A recursive-descent reader of Liberty functions: `+` or `|` (or), `^` (xor), `*`, `&`
/// or juxtaposition (and), prefix `!` and postfix `'` (not), parentheses, 0 and 1.
struct Expr<'a> {
    s: &'a [u8],
    i: usize,
    inputs: &'a [String],
    row: usize,
}

impl Expr<'_> {
    fn skip(&mut self) {
        while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
            self.i += 1;
        }
    }
    fn peek(&mut self) -> Option<u8> {
        self.skip();
        self.s.get(self.i).copied()
    }
    fn or(&mut self) -> Option<bool> {
        let mut v = self.xor()?;
        while matches!(self.peek(), Some(b'+' | b'|')) {
            self.i += 1;
            v |= self.xor()?;
        }
        Some(v)
    }
    fn xor(&mut self) -> Option<bool> {
        let mut v = self.and()?;
        while self.peek() == Some(b'^') {
            self.i += 1;
            v ^= self.and()?;
        }
        Some(v)
    }
    fn and(&mut self) -> Option<bool> {
        let mut v = self.unary()?;
        loop {
            match self.peek() {
                Some(b'*' | b'&') => {
                    self.i += 1;
                    v &= self.unary()?;
                }
                // Juxtaposition is and.
                Some(c) if c == b'(' || c == b'!' || c.is_ascii_alphanumeric() || c == b'_' => {
                    v &= self.unary()?;
                }
                _ => return Some(v),
            }
        }
    }
    fn unary(&mut self) -> Option<bool> {
        let mut v = match self.peek()? {
            b'!' => {
                self.i += 1;
                !self.unary()?
            }
            b'(' => {
                self.i += 1;
                let v = self.or()?;
                (self.peek()? == b')').then_some(())?;
                self.i += 1;
                v
            }
            _ => {
                let start = self.i;
                while self.i < self.s.len()
                    && (self.s[self.i].is_ascii_alphanumeric() || b"_[]".contains(&self.s[self.i]))
                {
                    self.i += 1;
                }
                let name = std::str::from_utf8(&self.s[start..self.i]).ok()?;
                match name {
                    "" => return None,
                    "0" => false,
                    "1" => true,
                    _ => {
                        let k = self.inputs.iter().position(|p| p == name)?;
                        self.row >> k & 1 == 1
                    }
                }
            }
        };
        while self.peek() == Some(b'\'') {
            self.i += 1;
            v = !v;
        }
        Some(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lib(cells: &str) -> String {
        format!("library (t) {{\n  time_unit : \"1ns\";\n{cells}}}\n")
    }
    const INV: &str = "cell (I) { area : 0.5; pin (A) { direction : input; } pin (Y) { direction : output; function : \"A'\"; } }\n";
    const NAND: &str = "cell (ND2) { area : 0.8;\n pin (A) { direction : input; }\n pin (B) { direction : input; }\n pin (Y) { direction : output; function : \"(A B)'\"; } }\n";
    const BIG_NAND: &str = "cell (ND2X4) { area : 2.4; pin (A) { direction : input; } pin (B) { direction : input; } pin (Y) { direction : output; function : \"!(A&B)\"; } }\n";
    const DFF: &str = "cell (FD) { area : 4.5;\n ff (IQ, IQN) {\n next_state : \"D\";\n clocked_on : \"CK\";\n }\n pin (D) { direction : input; }\n pin (CK) { direction : input; clock : true; }\n pin (Q) { direction : output; function : \"IQ\"; } }\n";

    #[test]
    fn the_built_in_library_has_every_cell_the_flow_needs() {
        let l = parse(BUILT_IN_TEXT, Path::new("bumpmux_ge.lib")).unwrap();
        assert_eq!(l.name, "bumpmux_ge");
        assert_eq!(l.nand2_area, 1.0);
        assert_eq!(l.flip_flops, ["DFF", "DFFR"]);
    }

    #[test]
    fn cells_are_known_by_function_not_name() {
        let l = parse(
            &lib(&[INV, BIG_NAND, NAND, DFF].concat()),
            Path::new("x.lib"),
        )
        .unwrap();
        // The smallest NAND2 is the gate equivalent.
        assert_eq!(l.nand2_area, 0.8);
        assert_eq!(l.flip_flops, ["FD"]);
        assert_eq!(l.cells, 4);
    }

    #[test]
    fn a_missing_cell_is_named() {
        let p = Path::new("user.lib");
        let e = parse(&lib(&[NAND, DFF].concat()), p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("user.lib") && e.contains("inverter"), "{e}");
        let e = parse(&lib(&[INV, DFF].concat()), p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("2-input NAND"), "{e}");
        let e = parse(&lib(&[INV, NAND].concat()), p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("D flip-flop"), "{e}");
        let e = parse("/* nothing */", p).unwrap_err().to_string();
        assert!(e.contains("no cell groups"), "{e}");
    }

    #[test]
    fn functions_read_as_liberty_writes_them() {
        let ab = ["A".to_string(), "B".to_string()];
        let t = |f: &str| truth_table(f, &ab);
        let nand = Some(vec![true, true, true, false]);
        for f in ["!(A&B)", "(A*B)'", "!(A B)", "!A+!B", "A'|B'"] {
            assert_eq!(t(f), nand, "{f}");
        }
        assert_eq!(t("A^B"), Some(vec![false, true, true, false]));
        assert_eq!(t("A&C"), None, "an unknown pin");
        assert_eq!(t("A&"), None, "does not parse");
    }
}
