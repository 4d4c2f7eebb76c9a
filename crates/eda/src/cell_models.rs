//! Verilog simulation models of a library's cells, from their Liberty `function` strings
//! and `ff` groups, so the simulation model and the mapping share one definition. Icarus
//! and Verilator read the same file.

use crate::liberty::{to_verilog, Liberty};
use crate::Error;
use liberty_db::biodivine_lib_bdd::boolean_expression::BooleanExpression as Expr;
use rtlgen::naming::GENERATOR;
use rtlgen::verilog::RtlFile;
use std::fmt::Write as _;

/// The library cells a set of mapped netlists instantiates: every line's first word that
/// names a cell of the library (Yosys writes one instance per statement).
pub fn cells_used<'a>(
    netlists: impl IntoIterator<Item = &'a str>,
    liberty: &Liberty,
) -> std::collections::BTreeSet<String> {
    let names: std::collections::BTreeSet<&str> =
        liberty.cells.iter().map(|c| c.name.as_str()).collect();
    let mut used = std::collections::BTreeSet::new();
    for text in netlists {
        for line in text.lines() {
            if let Some(w) = line.split_whitespace().next() {
                if names.contains(w) {
                    used.insert(w.to_string());
                }
            }
        }
    }
    used
}

/// An edge of an `always` sensitivity list for a clock, clear or preset expression: a pin
/// (`posedge P`) or its negation (`negedge P`), and the condition that is active.
fn edge(e: &Expr) -> Option<(String, String)> {
    match e {
        Expr::Variable(v) => Some((format!("posedge {v}"), v.clone())),
        Expr::Not(a) => match a.as_ref() {
            Expr::Variable(v) => Some((format!("negedge {v}"), format!("!{v}"))),
            _ => None,
        },
        _ => None,
    }
}

/// The prefix of the nets inside a cell model that join its gate primitives; no pin or
/// state variable of the cell has it, and energy runs leave these nets out of the toggle
/// count.
pub const CELL_NET_PREFIX: &str = "bumpmux_n";

/// A Liberty function written as Verilog gate primitives (`and`, `nand`, `or`, `nor`,
/// `xor`, `xnor`, `not`, `buf`), nested operators joined by [`CELL_NET_PREFIX`] nets.
/// Icarus evaluates a primitive about twice as fast as a continuous assign of the same
/// expression, and their four-state truth tables are the same (a Z input reads as X in
/// both), so a gate-level netlist simulates the same values, and each of its nets the
/// same edges. An output that is an input as it is stays an assign, which passes Z on
/// where `buf` would make it X.
struct Gates<'a> {
    pins: Vec<&'a str>,
    temps: usize,
    text: String,
}

impl Gates<'_> {
    fn temp(&self, k: usize) -> String {
        let mut name = format!("{CELL_NET_PREFIX}{k}");
        while self.pins.contains(&name.as_str()) {
            name.push('_');
        }
        name
    }

    fn fresh(&mut self) -> String {
        self.temps += 1;
        self.temp(self.temps - 1)
    }

    /// The net a gate drives: `to` when given, else a new one.
    fn dst(&mut self, to: Option<&str>) -> String {
        to.map_or_else(|| self.fresh(), str::to_string)
    }

    /// The net that carries `e`: `to` when given (driven here), else a pin or a new net.
    fn net(&mut self, e: &Expr, to: Option<&str>) -> String {
        match e {
            Expr::Variable(name) => match to {
                None => name.clone(),
                Some(d) => {
                    let _ = writeln!(self.text, "    assign {d} = {name};");
                    d.to_string()
                }
            },
            Expr::Const(b) => {
                let d = self.dst(to);
                let _ = writeln!(self.text, "    assign {d} = 1'b{};", u8::from(*b));
                d
            }
            Expr::Not(a) => {
                let (kind, operands) = match a.as_ref() {
                    Expr::And(..) => ("nand", self.operands(a)),
                    Expr::Or(..) => ("nor", self.operands(a)),
                    Expr::Xor(..) => ("xnor", self.operands(a)),
                    other => ("not", vec![self.net(other, None)]),
                };
                self.gate(kind, to, operands)
            }
            Expr::And(..) => {
                let ops = self.operands(e);
                self.gate("and", to, ops)
            }
            Expr::Or(..) => {
                let ops = self.operands(e);
                self.gate("or", to, ops)
            }
            Expr::Xor(..) => {
                let ops = self.operands(e);
                self.gate("xor", to, ops)
            }
            Expr::Imp(a, b) => {
                let na = Expr::Not(a.clone());
                let ops = vec![self.net(&na, None), self.net(b, None)];
                self.gate("or", to, ops)
            }
            Expr::Iff(a, b) => {
                let ops = vec![self.net(a, None), self.net(b, None)];
                self.gate("xnor", to, ops)
            }
            Expr::Cond(..) => {
                // No primitive selects; the operator's four-state reading is kept.
                let d = self.dst(to);
                let _ = writeln!(self.text, "    assign {d} = {};", to_verilog(e));
                d
            }
        }
    }

    /// The operands of a chain of one associative operator (`a & b & c`), each as a net.
    fn operands(&mut self, e: &Expr) -> Vec<String> {
        fn flatten<'e>(e: &'e Expr, like: &Expr, out: &mut Vec<&'e Expr>) {
            match (e, like) {
                (Expr::And(a, b), Expr::And(..))
                | (Expr::Or(a, b), Expr::Or(..))
                | (Expr::Xor(a, b), Expr::Xor(..)) => {
                    flatten(a, like, out);
                    flatten(b, like, out);
                }
                _ => out.push(e),
            }
        }
        let mut leaves = Vec::new();
        flatten(e, e, &mut leaves);
        leaves.into_iter().map(|l| self.net(l, None)).collect()
    }

    fn gate(&mut self, kind: &str, to: Option<&str>, operands: Vec<String>) -> String {
        let dst = self.dst(to);
        let _ = writeln!(self.text, "    {kind} ({dst}, {});", operands.join(", "));
        dst
    }
}

/// Verilog simulation models of the library cells in `used`, each from its Liberty
/// functions and `ff` group (so the simulation model and the mapping share one definition).
pub fn cell_models(
    liberty: &Liberty,
    used: &std::collections::BTreeSet<String>,
) -> Result<RtlFile, Error> {
    let path = liberty.label();
    let bad = |cell: &str, reason: &str| Error::Cell {
        path: path.clone(),
        cell: cell.to_string(),
        reason: reason.to_string(),
    };
    let mut v = format!(
        "// Generated by {GENERATOR} from `{}`.\n// Cell models for gate-level simulation: each Liberty function as gate primitives.\n",
        liberty.path.file_name().map(|f| f.to_string_lossy()).unwrap_or_default()
    );
    for name in used {
        let c = liberty
            .cell(name)
            .ok_or_else(|| bad(name, "instantiated by a netlist, but not in the library"))?;
        if c.other_state {
            return Err(bad(
                name,
                "a latch or state-table cell, which gate-level simulation does not model",
            ));
        }
        if c.outputs.is_empty() || c.outputs.iter().any(|o| o.function.is_none()) {
            return Err(bad(name, "an output pin without a function"));
        }
        let ports: Vec<String> = c
            .inputs
            .iter()
            .map(|p| format!("input wire {}", p.name))
            .chain(c.outputs.iter().map(|o| format!("output wire {}", o.name)))
            .collect();
        let _ = writeln!(v, "module {}({});", c.name, ports.join(", "));
        if let Some(ff) = &c.ff {
            let (clk, _) = edge(&ff.clocked_on)
                .ok_or_else(|| bad(name, "clocked_on is not a pin or its negation"))?;
            let _ = writeln!(v, "    reg {};", ff.state);
            let _ = writeln!(v, "    wire {} = ~{};", ff.state_n, ff.state);
            let mut sens = vec![clk];
            let mut body = String::new();
            for (e, value) in [(&ff.clear, "1'b0"), (&ff.preset, "1'b1")] {
                if let Some(e) = e {
                    let (s, active) = edge(e).ok_or_else(|| {
                        bad(name, "a clear or preset that is not a pin or its negation")
                    })?;
                    sens.push(s);
                    let _ = write!(body, "if ({active}) {} <= {value}; else ", ff.state);
                }
            }
            let _ = writeln!(
                v,
                "    always @({}) {body}{} <= {};",
                sens.join(" or "),
                ff.state,
                to_verilog(&ff.next_state)
            );
        }
        let mut gates = Gates {
            // Every name the module declares: its pins and a flip-flop's state.
            pins: c
                .inputs
                .iter()
                .map(|p| p.name.as_str())
                .chain(c.outputs.iter().map(|o| o.name.as_str()))
                .chain(
                    c.ff.iter()
                        .flat_map(|f| [f.state.as_str(), f.state_n.as_str()]),
                )
                .collect(),
            temps: 0,
            text: String::new(),
        };
        for o in &c.outputs {
            let f = o.function.as_ref().expect("checked above");
            gates.net(f, Some(&o.name));
        }
        for k in 0..gates.temps {
            let _ = writeln!(v, "    wire {};", gates.temp(k));
        }
        v.push_str(&gates.text);
        let _ = writeln!(v, "endmodule");
    }
    Ok(RtlFile {
        module: "bumpmux_cells".into(),
        text: v,
    })
}
