//! The verifier after lowering, naming and sharing: checks on the printed RTL's data
//! (`rtl::Module` and each module's [`BodyKey`]), not on its text.
//!
//! * **Names are unique**: no two signals of a module, and no signal and port, share a
//!   name, and no two ports do.
//! * **No net is undriven**: every operand, register input, child connection and output
//!   port reads a port, an op's result, a register of a chain or a child's output.
//! * **Widths match**: each operand and register input is read at its own width, each
//!   child port gets a signal of its width, each output port is driven at its width.
//! * **Clocks reach every register**: a module with a register of its own or a clocked
//!   child has a clock, and passes it to that child; the top's valid pipeline has the
//!   schedule's latency (both are set from the schedule, so this guards the printer's
//!   bookkeeping, not the placement, which `pipeline` checks itself).
//!
//! ROM address and data widths and the requantizer's own temporaries are not checked:
//! they are printed from the ROM's table and the op's formats alone.
//!
//! [`crate::verilog::emit`] runs it on every unit it prints (the calibration cases, printed
//! by `emit_scheduled` from a given schedule, are not); a failure is an internal error
//! that names the module and what broke.

use crate::rtl::{BodyKey, Dir, ModuleKind, Rtl};
use std::collections::{BTreeMap, BTreeSet};

/// Every invariant above, over every module of `rtl`; the first breach, named.
pub fn check(rtl: &Rtl) -> Result<(), String> {
    for m in &rtl.modules {
        let at = |what: String| format!("module `{}`: {what}", m.name);
        let mut ports: BTreeMap<&str, (Dir, u32)> = BTreeMap::new();
        for p in &m.ports {
            if ports.insert(&p.name, (p.dir, p.width)).is_some() {
                return Err(at(format!("two ports are named `{}`", p.name)));
            }
        }
        if m.kind == ModuleKind::Top {
            // The valid pipeline is the schedule's latency.
            let valid = m.registers.iter().find(|r| r.name == "valid_pipe");
            let stages = valid.map(|r| r.width).unwrap_or(0);
            if stages != rtl.latency {
                return Err(at(format!(
                    "the valid pipeline has {stages} stage(s), the schedule {}",
                    rtl.latency
                )));
            }
        }
        let Some(key) = &m.key else {
            return Err(at("it has no key".into()));
        };
        let top = m.kind == ModuleKind::Top;
        let BodyKey::Block {
            clocked,
            ports: shaped,
            nodes,
            children,
            locals,
            outputs,
            ..
        } = key.as_ref()
        else {
            continue;
        };
        // Every local signal's width: ports, ops, their registers, children's outputs.
        let mut width: BTreeMap<&str, u32> = BTreeMap::new();
        for (_, name, f) in shaped {
            width.insert(name, f.width());
        }
        let mut seen: BTreeSet<&str> = BTreeSet::new();
        for l in locals {
            if !seen.insert(l) {
                return Err(at(format!("two signals are named `{l}`")));
            }
        }
        for n in nodes {
            // The top's inputs are ops whose result is the port itself.
            let input = matches!(n.op, ir::Op::Input(_));
            for (k, name) in std::iter::once(&n.name).chain(&n.chain).enumerate() {
                if ports.contains_key(name.as_str()) && !(input && k == 0) {
                    return Err(at(format!("signal `{name}` has a port's name")));
                }
                width.insert(name, n.fmt.width());
            }
        }
        let has_registers = nodes.iter().any(|n| !n.chain.is_empty());
        for c in children {
            let BodyKey::Block {
                ports: child_ports,
                clocked: child_clocked,
                ..
            } = c.key.as_ref()
            else {
                return Err(at(format!("instance `{}` is not a block", c.instance)));
            };
            for (dir, port, f) in child_ports {
                let Some((_, signal)) = c.conns.iter().find(|(p, _)| p == port) else {
                    return Err(at(format!(
                        "instance `{}` leaves port `{port}` unconnected",
                        c.instance
                    )));
                };
                if *dir == Dir::Out {
                    width.insert(signal, f.width());
                }
            }
            if *child_clocked && !clocked && !top {
                return Err(at(format!(
                    "instance `{}` holds registers but the module has no clock",
                    c.instance
                )));
            }
            if *child_clocked && !c.conns.iter().any(|(p, s)| p == "clk" && s == "clk") {
                return Err(at(format!(
                    "instance `{}` holds registers but gets no clock",
                    c.instance
                )));
            }
        }
        if has_registers && !clocked && !top {
            return Err(at("it holds registers but has no clock".into()));
        }
        let driven = |name: &str, w: u32, what: &str| -> Result<(), String> {
            match width.get(name) {
                None => Err(at(format!("{what} reads `{name}`, which nothing drives"))),
                Some(&have) if have != w => Err(at(format!(
                    "{what} reads `{name}` ({have} bits) as {w} bits"
                ))),
                Some(_) => Ok(()),
            }
        };
        for n in nodes {
            for (name, f) in &n.operands {
                driven(name, f.width(), &format!("op `{}`", n.name))?;
            }
        }
        for c in children {
            let BodyKey::Block {
                ports: child_ports, ..
            } = c.key.as_ref()
            else {
                continue;
            };
            for (_, port, f) in child_ports.iter().filter(|p| p.0 == Dir::In) {
                let signal = &c.conns.iter().find(|(p, _)| p == port).expect("checked").1;
                driven(
                    signal,
                    f.width(),
                    &format!("port `{port}` of instance `{}`", c.instance),
                )?;
            }
        }
        for r in &m.registers {
            // The top's valid pipeline shifts in `in_valid`, a control port.
            if top && r.name == "valid_pipe" {
                continue;
            }
            driven(&r.d, r.width, &format!("register `{}`", r.name))?;
        }
        for (_, port, f) in shaped.iter().filter(|p| p.0 == Dir::Out) {
            let Some((_, src)) = outputs.iter().find(|(p, _)| p == port) else {
                return Err(at(format!("output port `{port}` is not driven")));
            };
            driven(src, f.width(), &format!("output port `{port}`"))?;
        }
    }
    Ok(())
}
