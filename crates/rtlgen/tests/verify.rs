//! The verifier after printing passes every shipped unit and names each breach planted in
//! a printed unit's data: a read of an undriven signal, a width mismatch, two signals of
//! one name, an undriven output port, an unconnected child port and a valid pipeline
//! shorter than the schedule; and in a module's AST, a net left undeclared or declared twice,
//! a second driver, a net left undriven, a bit past a net's width, an input driven inside,
//! a wire driven from an always block, a reg driven by an assign, and an instance
//! connected at the wrong width or with a port left open; and in lowering's plans, two
//! taps of one name, an unnamed tap, two ports of one name and a child planned late.

use hwmodel::{config, Unit};
use rtlgen::delay::Calibration;
use rtlgen::rtl::BodyKey;
use rtlgen::verify::check;
use rtlgen::verilog::Rtl;
use std::path::PathBuf;
use std::sync::Arc;

fn unit(name: &str, unit: Unit) -> Rtl {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let cfg = config::load(&root.join(format!("configs/{name}.toml"))).unwrap();
    let net = ir::Netlist::build(&cfg, unit).unwrap();
    rtlgen::verilog::emit(&cfg, net, &Calibration::built_in())
        .unwrap()
        .1
}

#[test]
fn every_shipped_unit_passes() {
    for name in ["default", "wide", "minimal", "pipelined", "texel8"] {
        for u in [Unit::Phong, Unit::Proposed, Unit::Classic] {
            check(&unit(name, u)).unwrap_or_else(|e| panic!("{name} {u}: {e}"));
        }
    }
}

/// The normalizer module of a unit's RTL.
fn normalizer(rtl: &mut Rtl) -> &mut rtlgen::rtl::Module {
    rtl.modules
        .iter_mut()
        .find(|m| m.name.ends_with("_normalizer"))
        .expect("a normalizer module")
}

/// The pipelined normalizer of the proposed unit, with its key edited by `edit`.
fn breach(edit: impl Fn(&mut BodyKey)) -> String {
    let mut rtl = unit("pipelined", Unit::Proposed);
    let m = normalizer(&mut rtl);
    let mut key = m.key.as_deref().unwrap().clone();
    edit(&mut key);
    m.key = Some(Arc::new(key));
    check(&rtl).expect_err("the breach is found")
}

fn block(key: &mut BodyKey) -> (&mut Vec<rtlgen::rtl::NodeShape>, &mut Vec<String>) {
    match key {
        BodyKey::Block { nodes, locals, .. } => (nodes, locals),
        BodyKey::Rom { .. } => unreachable!(),
    }
}

#[test]
fn each_breach_is_named() {
    let e = breach(|k| {
        let (nodes, _) = block(k);
        let n = nodes.iter_mut().find(|n| !n.operands.is_empty()).unwrap();
        n.operands[0].0 = "nowhere".into();
    });
    assert!(e.contains("reads `nowhere`, which nothing drives"), "{e}");

    let e = breach(|k| {
        let (nodes, _) = block(k);
        let n = nodes.iter_mut().find(|n| !n.operands.is_empty()).unwrap();
        n.operands[0].1.width += 1;
    });
    assert!(e.contains("bits) as"), "{e}");

    let e = breach(|k| {
        let (_, locals) = block(k);
        let l = locals[1].clone();
        locals.push(l);
    });
    assert!(e.contains("two signals are named"), "{e}");

    let e = breach(|k| {
        if let BodyKey::Block { outputs, .. } = k {
            outputs.pop();
        }
    });
    assert!(e.contains("is not driven"), "{e}");

    let e = breach(|k| {
        let (nodes, _) = block(k);
        let n = nodes.iter_mut().find(|n| !n.chain.is_empty()).unwrap();
        if let Some(r) = n.chain.first_mut() {
            *r = "clk".into();
        }
    });
    assert!(e.contains("has a port's name"), "{e}");

    // Two ports of one name, which lowering leaves as they are rather than renaming one.
    let mut rtl = unit("pipelined", Unit::Proposed);
    let m = rtl
        .modules
        .iter_mut()
        .find(|m| m.name.ends_with("_normalizer"))
        .unwrap();
    let data: Vec<usize> = (0..m.ports.len())
        .filter(|&k| m.ports[k].name != "clk")
        .collect();
    m.ports[data[1]].name = m.ports[data[0]].name.clone();
    let e = check(&rtl).unwrap_err();
    assert!(e.contains("two ports are named"), "{e}");

    // The top's valid pipeline one stage short.
    let mut rtl = unit("pipelined", Unit::Proposed);
    let top = rtl.top.clone();
    let m = rtl.modules.iter_mut().find(|m| m.name == top).unwrap();
    m.registers
        .iter_mut()
        .find(|r| r.name == "valid_pipe")
        .unwrap()
        .width -= 1;
    let e = check(&rtl).unwrap_err();
    assert!(e.contains("the valid pipeline has"), "{e}");
}

/// The top of the pipelined proposed unit, its first clocked instance's connections
/// edited by `edit`.
fn child_breach(edit: impl Fn(&mut Vec<(String, String)>)) -> String {
    let mut rtl = unit("pipelined", Unit::Proposed);
    let top = rtl.top.clone();
    let m = rtl.modules.iter_mut().find(|m| m.name == top).unwrap();
    let mut key = m.key.as_deref().unwrap().clone();
    if let BodyKey::Block { children, .. } = &mut key {
        let c = children
            .iter_mut()
            .find(|c| c.conns.iter().any(|(p, _)| p == "clk"))
            .expect("a clocked instance");
        edit(&mut c.conns);
    }
    m.key = Some(Arc::new(key));
    check(&rtl).unwrap_err()
}

#[test]
fn an_unconnected_child_port_or_clock_is_named() {
    let e = child_breach(|conns| {
        conns.retain(|(p, _)| p == "clk");
    });
    assert!(e.contains("unconnected"), "{e}");
    let e = child_breach(|conns| conns.retain(|(p, _)| p != "clk"));
    assert!(e.contains("gets no clock"), "{e}");
}

#[test]
fn a_register_read_at_another_width_is_named() {
    let mut rtl = unit("pipelined", Unit::Proposed);
    let m = rtl
        .modules
        .iter_mut()
        .find(|m| m.key.is_some() && m.registers.iter().any(|r| r.name != "valid_pipe"))
        .expect("a module with a data register");
    let r = m
        .registers
        .iter_mut()
        .find(|r| r.name != "valid_pipe")
        .unwrap();
    r.width += 1;
    let e = check(&rtl).unwrap_err();
    assert!(e.contains("register `") && e.contains("bits) as"), "{e}");
}

/// The pipelined proposed unit with the AST of its normalizer edited by `edit`; the
/// breach [`rtlgen::verify::check_ast`] names.
fn ast_breach(edit: impl Fn(&mut rtlgen::vast::Module)) -> String {
    let mut rtl = unit("pipelined", Unit::Proposed);
    let m = normalizer(&mut rtl);
    edit(&mut m.ast);
    rtlgen::verify::check_ast(&rtl).expect_err("the breach is found")
}

#[test]
fn each_ast_breach_is_named() {
    use rtlgen::vast::{Expr, Item, Stmt};
    rtlgen::verify::check_ast(&unit("pipelined", Unit::Proposed)).unwrap();
    // A net dropped from the declarations.
    let e = ast_breach(|m| {
        m.nets.remove(0);
    });
    assert!(
        e.contains("is read but not declared") || e.contains("is driven but not declared"),
        "{e}"
    );
    // A net declared twice.
    let e = ast_breach(|m| {
        let n = m.nets[0].clone();
        m.nets.push(n);
    });
    assert!(e.contains("is declared twice"), "{e}");
    // A second driver of an output port.
    let e = ast_breach(|m| {
        let p = m
            .ports
            .iter()
            .rev()
            .find(|p| p.dir == rtlgen::vast::PortDir::Output)
            .unwrap();
        m.items
            .push(Item::Assign(p.name.clone(), Expr::hex(0, p.bits())));
    });
    assert!(e.contains("has 2 drivers"), "{e}");
    // A computed net nobody drives: its comb assignment removed.
    let e = ast_breach(|m| {
        for item in &mut m.items {
            if let Item::Comb(body) = item {
                body.pop();
                return;
            }
        }
        panic!("no always block");
    });
    assert!(e.contains("is not driven"), "{e}");
    // A bit past a net's width.
    let e = ast_breach(|m| {
        let n = m.nets[0].clone();
        m.items
            .push(Item::WireInit("probe".into(), Expr::Bit(n.name, n.width)));
    });
    assert!(e.contains("which has"), "{e}");
    // An input port driven inside.
    let e = ast_breach(|m| {
        let p = m.ports.iter().find(|p| p.name != "clk").unwrap().clone();
        let zero = Expr::hex(0, p.bits());
        m.items.push(Item::Assign(p.name, zero));
    });
    assert!(e.contains("is driven inside"), "{e}");
    // A wire driven from an always block, and a reg by an assign.
    let e = ast_breach(|m| {
        let p = m.ports.iter().find(|p| p.name != "clk").unwrap().clone();
        let zero = Expr::hex(0, p.bits());
        m.items.push(Item::Comb(vec![Stmt::Blocking(p.name, zero)]));
    });
    assert!(e.contains("is driven from an always block"), "{e}");
    let e = ast_breach(|m| {
        let n = m
            .nets
            .iter()
            .find(|n| n.kind == rtlgen::vast::NetKind::Reg)
            .unwrap()
            .clone();
        m.items.push(Item::Assign(n.name, Expr::hex(0, n.width)));
    });
    assert!(e.contains("is driven by an assign"), "{e}");
    // An instance connected at the wrong width, or with a port left open.
    let e = ast_breach(|m| {
        for item in &mut m.items {
            if let Item::Instance { conns, .. } = item {
                let signal = conns.last().unwrap().1.clone();
                let w = m.nets.iter().find(|n| n.name == signal).map(|n| n.width);
                for n in &mut m.nets {
                    if Some(n.width) == w && n.name == signal {
                        n.width += 1;
                    }
                }
                return;
            }
        }
        panic!("no instance");
    });
    assert!(e.contains("bits) to port"), "{e}");
    let e = ast_breach(|m| {
        for item in &mut m.items {
            if let Item::Instance { conns, .. } = item {
                conns.pop();
                return;
            }
        }
    });
    assert!(e.contains("times"), "{e}");
}

/// The plans of the pipelined proposed unit, edited by `edit`; the breach
/// [`rtlgen::verify::check_plans`] names.
fn plan_breach(edit: impl Fn(&mut Vec<rtlgen::lower::Plan>)) -> String {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let cfg = config::load(&root.join("configs/pipelined.toml")).unwrap();
    let net = ir::Netlist::build(&cfg, Unit::Proposed).unwrap();
    let (net, sched) = rtlgen::pipeline::schedule(&cfg, &net, &Calibration::built_in()).unwrap();
    let low = rtlgen::lower::Lowering::new(&net, &sched);
    let mut plans = low.lower();
    rtlgen::verify::check_plans(&net, &sched, &plans).unwrap();
    edit(&mut plans);
    rtlgen::verify::check_plans(&net, &sched, &plans).expect_err("the breach is found")
}

#[test]
fn each_lowering_breach_is_named() {
    // Two taps of one name: an error, where a renaming would hide the datapath's bug.
    let e = plan_breach(|plans| {
        let p = plans.iter_mut().find(|p| p.names.len() > 2).unwrap();
        let first = p.names.values().next().unwrap().clone();
        let last = p.names.values_mut().last().unwrap();
        *last = first;
    });
    assert!(e.contains("are both named"), "{e}");
    // A tap an op reads, left without a name.
    let e = plan_breach(|plans| {
        let p = plans
            .iter_mut()
            .find(|p| !p.inputs.is_empty() && !p.own.is_empty())
            .unwrap();
        let tap = p.inputs[0].tap;
        p.names.remove(&tap);
    });
    assert!(e.contains("which has no name here"), "{e}");
    // Two ports of one name.
    let e = plan_breach(|plans| {
        let p = plans.iter_mut().find(|p| p.inputs.len() >= 2).unwrap();
        p.inputs[1].name = p.inputs[0].name.clone();
    });
    assert!(e.contains("two ports are named"), "{e}");
    // A child whose plan does not come before its parent's.
    let e = plan_breach(|plans| {
        let k = plans.len() - 1;
        let c = &mut plans[k].children[0];
        c.plan = k;
    });
    assert!(e.contains("has no plan before its parent's"), "{e}");
}
