//! The emitted RTL as data: each module's Verilog AST ([`crate::vast`]) and, read from
//! it, its ports, instances, registers and whole-signal assigns, beside the text the AST
//! prints as. Area, synthesis, gate-level runs and timing read this structure for a
//! unit's wiring, and modules are shared by their [`BodyKey`], never by comparing
//! printed text.

use crate::pipeline::Schedule;
use crate::vast;
use hwmodel::fixed::Format;
use ir::Op;
use std::sync::Arc;

/// What a module's body is printed from, with every name local to the module and each
/// module it instantiates given by its own key, so no unit's prefix enters it. Equal keys
/// print equal bodies: the printer shares one module between equal blocks of a unit, and
/// the area flow and `equiv` synthesize or prove each key once across units.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum BodyKey {
    Rom {
        table: String,
        addr_bits: u32,
        fmt: Format,
        values: Vec<i128>,
    },
    Block {
        kind: String,
        clocked: bool,
        /// (direction, name, format), in port order.
        ports: Vec<(Dir, String, Format)>,
        nodes: Vec<NodeShape>,
        children: Vec<ChildShape>,
        /// Every local signal's name, in the order of the signals' nodes and stages (the
        /// order the sink of unused bits lists them in).
        locals: Vec<String>,
        /// Output port and the local signal that drives it.
        outputs: Vec<(String, String)>,
    },
}

/// One op computed in a module: its local name and format, the op with its operands
/// numbered 0 (they are given by name), and the register chain behind it.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct NodeShape {
    pub name: String,
    pub op: Op,
    pub fmt: Format,
    /// The local signal and format of each operand, in operand order.
    pub operands: Vec<(String, Format)>,
    /// The registers after the op, by local name (none: empty).
    pub chain: Vec<String>,
    /// The ROM a lookup reads.
    pub rom: Option<Arc<BodyKey>>,
}

/// A child instance: the child's key, the instance name and each port's local signal.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct ChildShape {
    pub key: Arc<BodyKey>,
    pub instance: String,
    pub conns: Vec<(String, String)>,
}

/// One emitted file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RtlFile {
    pub module: String,
    pub text: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Dir {
    In,
    Out,
}

#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Port {
    pub name: String,
    pub dir: Dir,
    pub width: u32,
}

/// An instance of a module: every port connected to a whole local signal.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Instance {
    pub module: String,
    pub name: String,
    /// (port, local signal), in the module's port order.
    pub conns: Vec<(String, String)>,
}

/// A pipeline register: `name <= d` on every rising clock edge (no reset on data).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Register {
    pub name: String,
    pub width: u32,
    pub d: String,
}

#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub enum ModuleKind {
    /// The unit's top module.
    Top,
    /// A block of the datapath (`normalizer`, `cross_product`, ...).
    Block(String),
    /// A ROM holding one table.
    Rom(String),
}

#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Module {
    pub name: String,
    pub kind: ModuleKind,
    pub ports: Vec<Port>,
    pub instances: Vec<Instance>,
    pub registers: Vec<Register>,
    /// Whole-signal assigns `lhs = rhs` (output ports driven by a local signal).
    pub assigns: Vec<(String, String)>,
    /// Whether the module holds logic of its own (operators, constants or a ROM) beyond
    /// wires, instances and registers.
    pub has_logic: bool,
    /// What the body is printed from. A unit's top module has one too, for the verifier,
    /// but is never shared.
    #[serde(skip)]
    pub key: Option<Arc<BodyKey>>,
    /// The module itself; the fields above are read from it.
    #[serde(skip)]
    pub ast: vast::Module,
}

impl Module {
    /// The module `ast` is, with its ports, instances, registers (the targets of its
    /// clocked blocks' nonblocking assignments, each with the signal it loads or shifts
    /// in) and whole-signal assigns read from it.
    pub fn new(
        ast: vast::Module,
        kind: ModuleKind,
        has_logic: bool,
        key: Option<Arc<BodyKey>>,
    ) -> Module {
        let ports = ast
            .ports
            .iter()
            .map(|p| Port {
                name: p.name.clone(),
                dir: match p.dir {
                    vast::PortDir::Input => Dir::In,
                    vast::PortDir::Output => Dir::Out,
                },
                width: p.bits(),
            })
            .collect();
        let mut instances = Vec::new();
        let mut registers = Vec::new();
        let mut assigns = Vec::new();
        // The signal a register loads: itself, or the last part of a shift.
        fn shifted_in(e: &vast::Expr) -> Option<&str> {
            match e {
                vast::Expr::Ident(n) => Some(n),
                vast::Expr::Concat(parts) => parts.last().and_then(|p| p.ident()),
                _ => None,
            }
        }
        // Every nonblocking assignment, however deep; a register assigned in two branches
        // (`if (rst) q <= 0; else q <= d;`) is one register, loaded by the last.
        fn loads<'s>(st: &'s vast::Stmt, out: &mut Vec<(&'s str, &'s vast::Expr)>) {
            match st {
                vast::Stmt::NonBlocking(q, e) => match out.iter_mut().find(|(r, _)| r == q) {
                    Some(l) => l.1 = e,
                    None => out.push((q, e)),
                },
                vast::Stmt::Blocking(..) => {}
                vast::Stmt::If(_, t, e) => {
                    loads(t, out);
                    if let Some(e) = e {
                        loads(e, out);
                    }
                }
                vast::Stmt::Case { arms, default, .. } => {
                    arms.iter().for_each(|(_, s)| loads(s, out));
                    loads(default, out);
                }
            }
        }
        for item in &ast.items {
            match item {
                vast::Item::Instance {
                    module,
                    name,
                    conns,
                } => instances.push(Instance {
                    module: module.clone(),
                    name: name.clone(),
                    conns: conns.clone(),
                }),
                vast::Item::Assign(lhs, e) => {
                    if let Some(src) = e.ident() {
                        assigns.push((lhs.clone(), src.to_string()));
                    }
                }
                vast::Item::Clocked { body, .. } => {
                    let mut l = Vec::new();
                    body.iter().for_each(|st| loads(st, &mut l));
                    // An undeclared register reads as 0 bits here; `verify::check_ast`
                    // names it.
                    registers.extend(l.into_iter().map(|(q, e)| Register {
                        name: q.to_string(),
                        width: ast.width_of(q).unwrap_or(0),
                        d: shifted_in(e).unwrap_or_default().to_string(),
                    }));
                }
                vast::Item::Comb(_) | vast::Item::WireInit(..) => {}
            }
        }
        Module {
            name: ast.name.clone(),
            kind,
            ports,
            instances,
            registers,
            assigns,
            has_logic,
            key,
            ast,
        }
    }
    pub fn port(&self, name: &str) -> Option<&Port> {
        self.ports.iter().find(|p| p.name == name)
    }
    pub fn register_bits(&self) -> u64 {
        self.registers.iter().map(|r| r.width as u64).sum()
    }
}

/// The RTL of one unit.
#[derive(Debug, Clone)]
pub struct Rtl {
    pub top: String,
    /// Sorted by module name.
    pub files: Vec<RtlFile>,
    /// The same modules as data, sorted by name.
    pub modules: Vec<Module>,
    /// Register stages from inputs to outputs.
    pub latency: u32,
    /// Where the registers went, and the delay model's figures for it.
    pub schedule: Schedule,
}

impl Rtl {
    pub fn module(&self, name: &str) -> Option<&Module> {
        self.modules.iter().find(|m| m.name == name)
    }
    /// A module's file.
    pub fn module_file(&self, name: &str) -> Option<&RtlFile> {
        self.files.iter().find(|f| f.module == name)
    }
    pub fn top_module(&self) -> &Module {
        self.module(&self.top)
            .expect("a unit's RTL has its top module")
    }
    /// The top module's block instances: (module, instance name without `u_`).
    pub fn instances(&self) -> Vec<(String, String)> {
        self.top_module()
            .instances
            .iter()
            .map(|i| {
                (
                    i.module.clone(),
                    i.name.trim_start_matches("u_").to_string(),
                )
            })
            .collect()
    }
    /// The files a module needs: itself and every module it instantiates, transitively.
    pub fn closure(&self, module: &str) -> Vec<RtlFile> {
        let mut need = vec![module.to_string()];
        let mut names = std::collections::BTreeSet::new();
        while let Some(m) = need.pop() {
            if !names.insert(m.clone()) {
                continue;
            }
            if let Some(md) = self.module(&m) {
                need.extend(md.instances.iter().map(|i| i.module.clone()));
            }
        }
        self.files
            .iter()
            .filter(|f| names.contains(&f.module))
            .cloned()
            .collect()
    }
    /// Register bits in every module instance of the unit, counted through the hierarchy.
    pub fn register_bits(&self) -> u64 {
        fn bits(rtl: &Rtl, m: &str) -> u64 {
            let Some(md) = rtl.module(m) else { return 0 };
            md.register_bits()
                + md.instances
                    .iter()
                    .map(|i| bits(rtl, &i.module))
                    .sum::<u64>()
        }
        bits(self, &self.top)
    }
}
