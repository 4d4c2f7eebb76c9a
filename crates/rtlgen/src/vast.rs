//! The Verilog AST: modules, ports, nets, continuous assigns, always blocks, instances and
//! expressions as data, and the one printer that writes them as Verilog-2005.
//!
//! Names are final when they get here: [`crate::naming`] escapes them and the printer
//! ([`crate::verilog`]) makes them unique before it builds the tree, so printing adds no
//! name and changes none. Expressions print exactly as built: the tree holds its own
//! parentheses ([`Expr::Paren`]), so the text never depends on a precedence table.

use std::fmt::Write as _;

/// A port's or a net's kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NetKind {
    Wire,
    /// Driven from an always block.
    Reg,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PortDir {
    Input,
    Output,
}

#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct PortDecl {
    pub dir: PortDir,
    pub kind: NetKind,
    /// The width; None for a 1-bit port declared without a range (`clk`, `rst`).
    pub width: Option<u32>,
    pub name: String,
    /// A trailing comment (the port's fixed-point format).
    pub comment: Option<String>,
}

impl PortDecl {
    pub fn bits(&self) -> u32 {
        self.width.unwrap_or(1)
    }
}

/// A net declared in a module's body.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct NetDecl {
    pub kind: NetKind,
    pub width: u32,
    pub name: String,
    pub comment: Option<String>,
}

/// Unary operators; reductions included.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum UnOp {
    Not,
    OrReduce,
    AndReduce,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Shl,
    Shr,
    AShr,
    Lt,
    Ge,
    Eq,
    And,
    Or,
}

/// How a constant is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Radix {
    Bin,
    Dec,
    Hex,
}

#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Expr {
    Ident(String),
    /// A sized constant; `value` holds only the low `width` bits.
    Const {
        width: u32,
        value: u128,
        radix: Radix,
    },
    /// `name[bit]`.
    Bit(String, u32),
    /// `name[hi:lo]`.
    Slice(String, u32, u32),
    Concat(Vec<Expr>),
    /// `{k{e}}`.
    Repeat(u32, Box<Expr>),
    Unary(UnOp, Box<Expr>),
    Binary(BinOp, Box<Expr>, Box<Expr>),
    /// `c ? t : e`.
    Cond(Box<Expr>, Box<Expr>, Box<Expr>),
    /// `$signed(e)`.
    Signed(Box<Expr>),
    Paren(Box<Expr>),
}

impl Expr {
    pub fn id(name: impl Into<String>) -> Expr {
        Expr::Ident(name.into())
    }
    /// The low `width` bits of `raw` (two's complement), in hex.
    pub fn hex(raw: i128, width: u32) -> Expr {
        Expr::sized(raw, width, Radix::Hex)
    }
    pub fn sized(raw: i128, width: u32, radix: Radix) -> Expr {
        let mask = if width >= 128 {
            u128::MAX
        } else {
            (1u128 << width) - 1
        };
        Expr::Const {
            width,
            value: (raw as u128) & mask,
            radix,
        }
    }
    pub fn bit(b: bool) -> Expr {
        Expr::sized(b as i128, 1, Radix::Bin)
    }
    pub fn bin(op: BinOp, a: Expr, b: Expr) -> Expr {
        Expr::Binary(op, Box::new(a), Box::new(b))
    }
    pub fn un(op: UnOp, a: Expr) -> Expr {
        Expr::Unary(op, Box::new(a))
    }
    pub fn cond(c: Expr, t: Expr, e: Expr) -> Expr {
        Expr::Cond(Box::new(c), Box::new(t), Box::new(e))
    }
    pub fn paren(self) -> Expr {
        Expr::Paren(Box::new(self))
    }
    pub fn signed(self) -> Expr {
        Expr::Signed(Box::new(self))
    }
    /// The name of a whole signal, if this is one.
    pub fn ident(&self) -> Option<&str> {
        match self {
            Expr::Ident(n) => Some(n),
            _ => None,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Stmt {
    /// `lhs = e;`
    Blocking(String, Expr),
    /// `lhs <= e;`
    NonBlocking(String, Expr),
    /// `if (c) s; else s;`, each branch on its own line.
    If(Expr, Box<Stmt>, Option<Box<Stmt>>),
    /// `case (sel) label: s; ... default: s; endcase`.
    Case {
        sel: Expr,
        arms: Vec<(Expr, Stmt)>,
        default: Box<Stmt>,
    },
}

#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Item {
    /// `module name (.port(signal), ...);`
    Instance {
        module: String,
        name: String,
        conns: Vec<(String, String)>,
    },
    /// `assign lhs = e;`
    Assign(String, Expr),
    /// `always @(*) begin ... end`
    Comb(Vec<Stmt>),
    /// `always @(posedge clock) begin ... end`
    Clocked { clock: String, body: Vec<Stmt> },
    /// `wire name = e;`, a 1-bit net declared with its driver.
    WireInit(String, Expr),
}

/// One module and what its file says about it.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Module {
    pub name: String,
    /// Whether it is a unit's top module (its file's banner says so).
    pub top: bool,
    /// Comment lines just before `module`, without their `// `.
    pub comments: Vec<String>,
    pub ports: Vec<PortDecl>,
    pub nets: Vec<NetDecl>,
    pub items: Vec<Item>,
}

impl Module {
    /// The net or port `name`'s width.
    pub fn width_of(&self, name: &str) -> Option<u32> {
        self.nets
            .iter()
            .find(|n| n.name == name)
            .map(|n| n.width)
            .or_else(|| self.ports.iter().find(|p| p.name == name).map(|p| p.bits()))
    }

    /// The whole module as one file: `header` (the generator's lines), a banner naming the
    /// module, and the module between `default_nettype` guards.
    pub fn file(&self, header: &str) -> String {
        let mut s = String::from(header);
        let role = if self.top { " (top)" } else { "" };
        let _ = writeln!(s, "// module: {}{role}\n`default_nettype none\n", self.name);
        for c in &self.comments {
            let _ = writeln!(s, "// {c}");
        }
        self.print(&mut s);
        s + "\n`default_nettype wire\n"
    }

    fn print(&self, s: &mut String) {
        let _ = writeln!(s, "module {} (", self.name);
        for (k, p) in self.ports.iter().enumerate() {
            let dir = match p.dir {
                PortDir::Input => "input ",
                PortDir::Output => "output",
            };
            let range = p
                .width
                .map(|w| format!(" {}", range(w)))
                .unwrap_or_default();
            let comma = if k + 1 < self.ports.len() { "," } else { "" };
            let comment = comment(&p.comment);
            let _ = writeln!(
                s,
                "    {dir} {}{range} {}{comma}{comment}",
                kind(p.kind),
                p.name
            );
        }
        s.push_str(");\n");
        for n in &self.nets {
            let _ = writeln!(
                s,
                "    {} {} {};{}",
                kind(n.kind),
                range(n.width),
                n.name,
                comment(&n.comment)
            );
        }
        for item in &self.items {
            match item {
                Item::Instance {
                    module,
                    name,
                    conns,
                } => {
                    let c: Vec<String> = conns.iter().map(|(p, v)| format!(".{p}({v})")).collect();
                    let _ = writeln!(s, "    {module} {name} ({});", c.join(", "));
                }
                Item::Assign(lhs, e) => {
                    let _ = writeln!(s, "    assign {lhs} = {};", expr(e));
                }
                Item::Comb(body) => block(s, "*", body),
                Item::Clocked { clock, body } => block(s, &format!("posedge {clock}"), body),
                Item::WireInit(name, e) => {
                    let _ = writeln!(s, "    wire {name} = {};", expr(e));
                }
            }
        }
        s.push_str("endmodule\n");
    }
}

pub fn range(w: u32) -> String {
    format!("[{}:0]", w - 1)
}

fn kind(k: NetKind) -> &'static str {
    match k {
        NetKind::Wire => "wire",
        NetKind::Reg => "reg ",
    }
}

fn comment(c: &Option<String>) -> String {
    c.as_ref().map(|c| format!("  // {c}")).unwrap_or_default()
}

fn block(s: &mut String, event: &str, body: &[Stmt]) {
    let _ = writeln!(s, "    always @({event}) begin");
    for st in body {
        stmt(s, 8, st);
    }
    s.push_str("    end\n");
}

fn stmt(s: &mut String, indent: usize, st: &Stmt) {
    let pad = " ".repeat(indent);
    match st {
        Stmt::If(c, then, other) => {
            let _ = writeln!(s, "{pad}if ({}) {}", expr(c), inline(then));
            if let Some(o) = other {
                let _ = writeln!(s, "{pad}else {}", inline(o));
            }
        }
        Stmt::Case { sel, arms, default } => {
            let _ = writeln!(s, "{pad}case ({})", expr(sel));
            for (label, st) in arms {
                let _ = writeln!(s, "{pad}    {}: {}", expr(label), inline(st));
            }
            let _ = writeln!(s, "{pad}    default: {}", inline(default));
            let _ = writeln!(s, "{pad}endcase");
        }
        _ => {
            let _ = writeln!(s, "{pad}{}", inline(st));
        }
    }
}

/// A one-line statement (an assignment), as a branch or an arm prints it.
fn inline(st: &Stmt) -> String {
    match st {
        Stmt::Blocking(lhs, e) => format!("{lhs} = {};", expr(e)),
        Stmt::NonBlocking(lhs, e) => format!("{lhs} <= {};", expr(e)),
        Stmt::If(..) | Stmt::Case { .. } => {
            unreachable!("the printer builds no nested if or case")
        }
    }
}

pub fn expr(e: &Expr) -> String {
    let mut s = String::new();
    write_expr(&mut s, e);
    s
}

fn write_expr(s: &mut String, e: &Expr) {
    match e {
        Expr::Ident(n) => s.push_str(n),
        Expr::Const {
            width,
            value,
            radix,
        } => {
            let _ = match radix {
                Radix::Bin => write!(s, "{width}'b{value:b}"),
                Radix::Dec => write!(s, "{width}'d{value}"),
                Radix::Hex => write!(s, "{width}'h{value:x}"),
            };
        }
        Expr::Bit(n, b) => {
            let _ = write!(s, "{n}[{b}]");
        }
        Expr::Slice(n, hi, lo) => {
            let _ = write!(s, "{n}[{hi}:{lo}]");
        }
        Expr::Concat(parts) => {
            s.push('{');
            for (k, p) in parts.iter().enumerate() {
                if k > 0 {
                    s.push_str(", ");
                }
                write_expr(s, p);
            }
            s.push('}');
        }
        Expr::Repeat(k, e) => {
            let _ = write!(s, "{{{k}{{");
            write_expr(s, e);
            s.push_str("}}");
        }
        Expr::Unary(op, a) => {
            s.push_str(match op {
                UnOp::Not => "~",
                UnOp::OrReduce => "|",
                UnOp::AndReduce => "&",
            });
            write_expr(s, a);
        }
        Expr::Binary(op, a, b) => {
            write_expr(s, a);
            s.push_str(match op {
                BinOp::Add => " + ",
                BinOp::Sub => " - ",
                BinOp::Mul => " * ",
                BinOp::Shl => " << ",
                BinOp::Shr => " >> ",
                BinOp::AShr => " >>> ",
                BinOp::Lt => " < ",
                BinOp::Ge => " >= ",
                BinOp::Eq => " == ",
                BinOp::And => " & ",
                BinOp::Or => " | ",
            });
            write_expr(s, b);
        }
        Expr::Cond(c, t, e) => {
            write_expr(s, c);
            s.push_str(" ? ");
            write_expr(s, t);
            s.push_str(" : ");
            write_expr(s, e);
        }
        Expr::Signed(a) => {
            s.push_str("$signed(");
            write_expr(s, a);
            s.push(')');
        }
        Expr::Paren(a) => {
            s.push('(');
            write_expr(s, a);
            s.push(')');
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expressions_print_as_built() {
        let e = Expr::cond(
            Expr::Bit("a".into(), 3),
            Expr::hex(-1, 4),
            Expr::bin(
                BinOp::Or,
                Expr::id("b"),
                Expr::un(UnOp::OrReduce, Expr::Slice("c".into(), 2, 0)),
            )
            .paren(),
        );
        assert_eq!(expr(&e), "a[3] ? 4'hf : (b | |c[2:0])");
        let x = Expr::Concat(vec![
            Expr::Repeat(2, Box::new(Expr::Bit("a".into(), 7))),
            Expr::id("a"),
            Expr::Repeat(3, Box::new(Expr::bit(false))),
        ]);
        assert_eq!(expr(&x), "{{2{a[7]}}, a, {3{1'b0}}}");
        assert_eq!(expr(&Expr::sized(5, 4, Radix::Dec)), "4'd5");
        assert_eq!(
            expr(&Expr::bin(
                BinOp::AShr,
                Expr::id("a").signed(),
                Expr::id("s")
            )),
            "$signed(a) >>> s"
        );
    }

    #[test]
    fn a_module_prints_ports_nets_and_blocks() {
        let m = Module {
            name: "m".into(),
            top: false,
            comments: vec!["Block `b`.".into()],
            ports: vec![
                PortDecl {
                    dir: PortDir::Input,
                    kind: NetKind::Wire,
                    width: None,
                    name: "clk".into(),
                    comment: None,
                },
                PortDecl {
                    dir: PortDir::Output,
                    kind: NetKind::Reg,
                    width: Some(2),
                    name: "y".into(),
                    comment: Some("u2.0".into()),
                },
            ],
            nets: vec![NetDecl {
                kind: NetKind::Reg,
                width: 2,
                name: "v".into(),
                comment: None,
            }],
            items: vec![Item::Clocked {
                clock: "clk".into(),
                body: vec![Stmt::If(
                    Expr::id("clk"),
                    Box::new(Stmt::NonBlocking("v".into(), Expr::hex(0, 2))),
                    Some(Box::new(Stmt::NonBlocking("v".into(), Expr::id("y")))),
                )],
            }],
        };
        let text = m.file("// h\n");
        assert_eq!(
            text,
            "// h\n// module: m\n`default_nettype none\n\n// Block `b`.\nmodule m (\n    \
             input  wire clk,\n    output reg  [1:0] y  // u2.0\n);\n    reg  [1:0] v;\n    \
             always @(posedge clk) begin\n        if (clk) v <= 2'h0;\n        else v <= y;\n    \
             end\nendmodule\n\n`default_nettype wire\n"
        );
        assert_eq!(m.width_of("y"), Some(2));
        assert_eq!(m.width_of("clk"), Some(1));
        assert_eq!(m.width_of("w"), None);
    }
}
