//! The verifiers after splitting and after register placement pass every shipped unit,
//! combinational, pipelined and split, and name each breach planted in a netlist or a
//! schedule.

use hwmodel::{config, Resolved, Unit};
use ir::{Netlist, Op};
use rtlgen::delay::Calibration;
use rtlgen::pipeline::{schedule, Schedule};
use rtlgen::verify::{check_netlist, check_schedule};
use std::path::PathBuf;

fn load(name: &str, clock_ps: Option<u32>) -> Resolved {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let path = root.join(format!("configs/{name}.toml"));
    let text = std::fs::read_to_string(&path).unwrap();
    let text = match clock_ps {
        None => text,
        Some(c) => {
            // A commented-out example clock may be there; a live one must not.
            assert!(
                !text.lines().any(|l| l.trim_start().starts_with("clock_ps")),
                "{name} sets its own clock"
            );
            text.replace("[pipeline]\n", &format!("[pipeline]\nclock_ps = {c}\n"))
        }
    };
    config::parse(&text, name, &path.display().to_string()).unwrap()
}

fn placed(cfg: &Resolved, unit: Unit) -> (Netlist, Schedule) {
    let net = Netlist::build(cfg, unit).unwrap();
    let (net, sched) = schedule(cfg, &net, &Calibration::built_in()).unwrap();
    (net.into_owned(), sched)
}

#[test]
fn every_shipped_placement_passes() {
    let mut split = 0;
    let mut cases: Vec<(&str, Option<u32>)> = vec![("pipelined", None), ("texel8", None)];
    for c in [None, Some(4000), Some(1500), Some(700)] {
        cases.push(("default", c));
        cases.push(("minimal", c));
    }
    for (name, clock) in cases {
        let cfg = load(name, clock);
        for &u in &cfg.units {
            let (net, sched) = placed(&cfg, u);
            check_netlist(&net).unwrap_or_else(|e| panic!("{name} {clock:?} {u}: {e}"));
            check_schedule(&net, &sched).unwrap_or_else(|e| panic!("{name} {clock:?} {u}: {e}"));
            split += usize::from(sched.splits.any());
        }
    }
    // The split netlist's verifier ran on something split.
    assert!(split > 0, "no clock above split an op");
}

fn net_breach(edit: impl Fn(&mut Netlist)) -> String {
    let cfg = load("default", None);
    let mut net = Netlist::build(&cfg, Unit::Proposed).unwrap();
    check_netlist(&net).unwrap();
    edit(&mut net);
    check_netlist(&net).expect_err("the breach is found")
}

fn first(net: &Netlist, pick: impl Fn(&Op) -> bool) -> usize {
    net.nodes
        .iter()
        .position(|n| pick(&n.op))
        .expect("such a node")
}

#[test]
fn each_netlist_breach_is_named() {
    let e = net_breach(|net| {
        let id = first(net, |op| matches!(op, Op::Add(..)));
        net.nodes[id].op = Op::Add(id, id);
    });
    assert!(e.contains("which does not come before it"), "{e}");

    let e = net_breach(|net| {
        let id = first(net, |op| matches!(op, Op::Slice(..)));
        let Op::Slice(a, _, lo) = net.nodes[id].op else {
            unreachable!()
        };
        let w = net.nodes[a].fmt.width();
        net.nodes[id].op = Op::Slice(a, w, lo);
    });
    assert!(e.contains("-bit operand"), "{e}");

    let e = net_breach(|net| {
        let id = first(net, |op| matches!(op, Op::Select(..)));
        let Op::Select(_, t, f) = net.nodes[id].op else {
            unreachable!()
        };
        net.nodes[id].op = Op::Select(t, t, f);
    });
    assert!(e.contains("-bit condition"), "{e}");

    let e = net_breach(|net| {
        let id = first(net, |op| matches!(op, Op::Shl(..) | Op::Shr(..)));
        net.nodes[id].fmt = hwmodel::fixed::Format::unsigned(net.nodes[id].fmt.width() + 1, 0);
    });
    assert!(e.contains("bits where its operands give"), "{e}");

    let e = net_breach(|net| {
        let id = first(net, |op| matches!(op, Op::Input(_)));
        net.nodes[id].op = Op::Input(net.inputs.len());
    });
    assert!(
        e.contains("input port") && e.contains("does not exist"),
        "{e}"
    );

    let e = net_breach(|net| {
        let o = net.outputs[0].clone();
        net.outputs.push(o);
    });
    assert!(e.contains("two outputs are named"), "{e}");
}

fn sched_breach(edit: impl Fn(&Netlist, &mut Schedule)) -> String {
    let cfg = load("pipelined", None);
    let (net, mut sched) = placed(&cfg, Unit::Proposed);
    assert!(sched.latency > 0);
    check_schedule(&net, &sched).unwrap();
    edit(&net, &mut sched);
    check_schedule(&net, &sched).expect_err("the breach is found")
}

#[test]
fn each_schedule_breach_is_named() {
    // An operand moved one stage past its user.
    let e = sched_breach(|net, s| {
        let (id, o) = (0..net.nodes.len())
            .flat_map(|id| {
                net.nodes[id]
                    .op
                    .operands()
                    .into_iter()
                    .map(move |o| (id, o))
            })
            .find(|&(id, o)| {
                !s.stage_free[o]
                    && !matches!(net.nodes[o].op, Op::Input(_))
                    && s.stage[o] == s.stage[id]
                    && s.stage[id] < s.latency
            })
            .expect("an operand in its user's stage");
        s.stage[o] = s.stage[id] + 1;
    });
    assert!(e.contains("before its operand"), "{e}");

    let e = sched_breach(|_, s| {
        let last = s.stage.len() - 1;
        s.stage[last] = s.latency + 1;
    });
    assert!(e.contains("past the latency"), "{e}");

    let e = sched_breach(|net, s| {
        let id = first(net, |op| matches!(op, Op::Input(_)));
        s.stage[id] = 1;
    });
    assert!(e.contains("an input in stage 1"), "{e}");

    let e = sched_breach(|net, s| {
        let id = first(net, |op| matches!(op, Op::Const(_)));
        s.stage_free[id] = false;
    });
    assert!(e.contains("stage-free"), "{e}");

    let e = sched_breach(|net, s| {
        let id = first(net, |op| matches!(op, Op::Mul(..)));
        s.arrival_ps[id] = s.clock_ps.unwrap() as f64;
    });
    assert!(e.contains("past the stage budget"), "{e}");

    let e = sched_breach(|_, s| {
        s.arrival_ps.pop();
    });
    assert!(e.contains("arrivals"), "{e}");
}
