//! Compiling a netlist into the program: dead nodes dropped, constants folded, formats
//! resolved into each instruction, a lane type per node and slots reused.

use super::*;

impl Compiled {
    pub(super) fn build(net: &Netlist, extra: &[NodeId], keep_all: bool) -> Compiled {
        let n = net.nodes.len();
        let wide_tables: Vec<Vec<i128>> = net.tables.iter().map(|t| t.values.clone()).collect();
        // Representative of each node: a Scale is its operand's bits.
        let mut rep: Vec<NodeId> = (0..n).collect();
        for (id, node) in net.nodes.iter().enumerate() {
            if let Op::Scale(x) = node.op {
                rep[id] = rep[x];
            }
        }
        // Constant folding, in topological (node) order.
        let mut konst: Vec<Option<i128>> = vec![None; n];
        for (id, node) in net.nodes.iter().enumerate() {
            let ops = node.op.operands();
            konst[id] = match node.op {
                Op::Input(_) => None,
                Op::Const(c) => Some(c),
                _ if !ops.is_empty() && ops.iter().all(|&x| konst[x].is_some()) => {
                    let v: Vec<i128> = ops.iter().map(|&x| konst[x].expect("const")).collect();
                    Some(scalar(&net.nodes, &wide_tables, id, &v))
                }
                _ => None,
            };
        }
        // Liveness: what the outputs (and extras) read.
        let roots: Vec<NodeId> = net
            .outputs
            .iter()
            .map(|&(_, id)| id)
            .chain(extra.iter().copied())
            .collect();
        let mut live = vec![keep_all; n];
        let mut stack = roots.clone();
        while let Some(x) = stack.pop() {
            if live[x] && !keep_all {
                continue;
            }
            if !live[x] {
                live[x] = true;
            }
            if konst[x].is_none() {
                stack.extend(net.nodes[x].op.operands().into_iter().filter(|&y| !live[y]));
            }
        }
        // The nodes that compute: live, not constant, not an alias.
        let computes = |id: NodeId| {
            live[id]
                && konst[id].is_none()
                && rep[id] == id
                && !matches!(net.nodes[id].op, Op::Input(_))
        };
        // Last reader of each representative (in node order); roots live to the end.
        let mut last_use = vec![0usize; n];
        for id in 0..n {
            if computes(id) {
                for x in net.nodes[id].op.operands() {
                    let r = rep[x];
                    last_use[r] = last_use[r].max(id);
                }
            }
        }
        for &r in &roots {
            last_use[rep[r]] = usize::MAX;
        }
        let mut c = Compiled {
            net_nodes: net.nodes.clone().into(),
            tables: net
                .tables
                .iter()
                .map(|t| t.values.iter().map(|&v| v as i64).collect())
                .collect(),
            wide_tables: wide_tables.clone().into(),
            prog: Arc::new([]),
            narrow_inputs: Vec::new(),
            wide_inputs: Vec::new(),
            port_locs: vec![None; net.inputs.len()],
            port_wide: net.inputs.iter().map(|(_, f)| !narrow_fmt(*f)).collect(),
            outputs: Vec::new(),
            output_fmts: Vec::new(),
            narrow: Vec::new(),
            wide: Vec::new(),
            node_locs: None,
        };
        // Free narrow and wide columns.
        let mut free: (Vec<u32>, Vec<u32>) = (Vec::new(), Vec::new());
        let mut loc: Vec<Option<Loc>> = vec![None; n];
        let alloc = |c: &mut Compiled, free: &mut (Vec<u32>, Vec<u32>), wide: bool| -> Loc {
            if wide {
                match free.1.pop() {
                    Some(s) => Loc::W(s),
                    None => {
                        c.wide.push([0; LANES]);
                        Loc::W(c.wide.len() as u32 - 1)
                    }
                }
            } else {
                match free.0.pop() {
                    Some(s) => Loc::N(s),
                    None => {
                        c.narrow.push([0; LANES]);
                        Loc::N(c.narrow.len() as u32 - 1)
                    }
                }
            }
        };
        // Constants and inputs first: constant columns are filled once and never freed.
        for id in 0..n {
            if !live[id] {
                continue;
            }
            if let Some(v) = konst[id] {
                let l = alloc(&mut c, &mut free, !narrow_fmt(net.nodes[id].fmt));
                match l {
                    Loc::N(s) => c.narrow[s as usize] = [v as i64; LANES],
                    Loc::W(s) => c.wide[s as usize] = [v; LANES],
                }
                loc[id] = Some(l);
            } else if let Op::Input(p) = net.nodes[id].op {
                let l = alloc(&mut c, &mut free, !narrow_fmt(net.nodes[id].fmt));
                let f = net.nodes[id].fmt;
                c.port_locs[p] = Some((l, f));
                match l {
                    Loc::N(s) => c.narrow_inputs.push((p, s, 64 - f.width(), f.signed)),
                    Loc::W(s) => c.wide_inputs.push((p, s, f)),
                }
                loc[id] = Some(l);
            }
        }
        let mut releases: Vec<(NodeId, Loc)> = Vec::new();
        let mut prog: Vec<Ins> = Vec::new();
        for id in 0..n {
            if !live[id] {
                continue;
            }
            if rep[id] != id {
                loc[id] = loc[rep[id]];
                continue;
            }
            if !computes(id) {
                continue;
            }
            let node = &net.nodes[id];
            let ops = node.op.operands();
            let o = alloc(&mut c, &mut free, !narrow_fmt(node.fmt));
            loc[id] = Some(o);
            let arg = |k: usize| loc[rep[ops[k]]].expect("operand placed before use");
            let ins = if narrow_node(net, id) {
                let a = |k: usize| match arg(k) {
                    Loc::N(s) => s,
                    Loc::W(_) => unreachable!("narrow node with a wide operand"),
                };
                let Loc::N(o) = o else {
                    unreachable!("narrow node with a wide result")
                };
                narrow_ins(net, id, &ops, a, o)
            } else {
                let mut args = [Loc::N(0); 3];
                for (k, slot) in args.iter_mut().enumerate().take(ops.len()) {
                    *slot = arg(k);
                }
                Ins::Wide {
                    node: id,
                    args,
                    nargs: ops.len() as u8,
                    o,
                }
            };
            prog.push(ins);
            // Free operand columns whose value is read for the last time (after the
            // result's column is taken, so a result never overwrites its own operand).
            if !keep_all {
                for &x in &ops {
                    let r = rep[x];
                    if last_use[r] == id && konst[r].is_none() {
                        if let Some(l) = loc[r] {
                            if !releases.iter().any(|&(q, _)| q == r) {
                                releases.push((r, l));
                            }
                        }
                    }
                }
                for (_, l) in releases.drain(..) {
                    match l {
                        Loc::N(s) => free.0.push(s),
                        Loc::W(s) => free.1.push(s),
                    }
                }
            }
        }
        for &r in &roots {
            c.outputs.push(loc[r].expect("output computed"));
            c.output_fmts.push(net.nodes[r].fmt);
        }
        if keep_all {
            c.node_locs = Some(loc);
        }
        c.prog = prog.into();
        c
    }
}

pub(super) fn fits_i32(f: Format) -> bool {
    f.width() <= if f.signed { 32 } else { 31 }
}

pub(super) fn narrow_fmt(f: Format) -> bool {
    f.width() <= NARROW_BITS
}

/// Can this node run in `i64` lanes (result, operands and any intermediate)?
pub(super) fn narrow_node(net: &Netlist, id: NodeId) -> bool {
    let n = &net.nodes[id];
    let ops = n.op.operands();
    if !narrow_fmt(n.fmt) || !ops.iter().all(|&x| narrow_fmt(net.nodes[x].fmt)) {
        return false;
    }
    match n.op {
        Op::Cmp(_, a, b) => Format::common(net.nodes[a].fmt, net.nodes[b].fmt)
            .is_ok_and(|c| c.width() <= NARROW_BITS),
        Op::Requant(a, q) => {
            let from = net.nodes[a].fmt;
            let d = q.fmt.frac() - from.frac();
            // Left shifts must be exact; right shifts must leave a rounding bit.
            (d >= 0 && from.width() as i32 + d <= NARROW_BITS as i32)
                || (d < 0 && (-d) as u32 <= NARROW_BITS)
        }
        Op::Lut(_, t) => net.tables[t]
            .values
            .iter()
            .all(|v| v.unsigned_abs() < 1 << 62),
        // Rare (split operators only): the scalar definition in wide lanes.
        Op::Concat(..) => false,
        _ => true,
    }
}

/// The `i64` instruction for a node whose values all fit [`NARROW_BITS`].
pub(super) fn narrow_ins(
    net: &Netlist,
    id: NodeId,
    ops: &[NodeId],
    a: impl Fn(usize) -> u32,
    o: u32,
) -> Ins {
    let node = &net.nodes[id];
    let fa = |k: usize| net.nodes[ops[k]].fmt;
    let align = |k: usize| (node.fmt.frac() - fa(k).frac()) as u32;
    match node.op {
        Op::Add(..) => Ins::Add {
            a: a(0),
            sa: align(0),
            b: a(1),
            sb: align(1),
            o,
        },
        Op::Sub(..) => Ins::Sub {
            a: a(0),
            sa: align(0),
            b: a(1),
            sb: align(1),
            o,
        },
        Op::Mul(..) if fits_i32(fa(0)) && fits_i32(fa(1)) => Ins::Mul32 {
            a: a(0),
            b: a(1),
            o,
        },
        Op::Mul(..) => Ins::Mul {
            a: a(0),
            b: a(1),
            o,
        },
        Op::Neg(_) => Ins::Neg { a: a(0), o },
        Op::Requant(_, q) => {
            let from = fa(0);
            let d = q.fmt.frac() - from.frac();
            let (lo, hi) = (q.fmt.min_raw() as i64, q.fmt.max_raw() as i64);
            match (d, q.quant, q.overflow) {
                (d, _, Overflow::Sat) if d >= 0 => Ins::ShlSat {
                    a: a(0),
                    d: d as u32,
                    lo,
                    hi,
                    o,
                },
                (d, Quant::Rnd, Overflow::Sat) if d < 0 => Ins::RndSat {
                    a: a(0),
                    s: (-d) as u32,
                    lo,
                    hi,
                    o,
                },
                (d, Quant::Trn, Overflow::Sat) if d < 0 => Ins::TrnSat {
                    a: a(0),
                    s: (-d) as u32,
                    lo,
                    hi,
                    o,
                },
                (d, Quant::Trn, Overflow::Wrap) if d <= 0 => Ins::TrnWrap {
                    a: a(0),
                    s: (-d) as u32,
                    k: 64 - q.fmt.width(),
                    signed: q.fmt.signed,
                    o,
                },
                (d, _, ov) if d >= 0 => Ins::ShlOv {
                    a: a(0),
                    d: d as u32,
                    ov,
                    b: Bounds::of(q.fmt),
                    o,
                },
                (d, quant, ov) => Ins::Round {
                    a: a(0),
                    s: (-d) as u32,
                    quant,
                    ov,
                    b: Bounds::of(q.fmt),
                    o,
                },
            }
        }
        Op::Lzc(_) => Ins::Lzc {
            a: a(0),
            w: fa(0).width(),
            o,
        },
        Op::Shl(..) => Ins::Shl {
            a: a(0),
            k: a(1),
            w: node.fmt.width() as i64,
            kk: 64 - node.fmt.width(),
            signed: node.fmt.signed,
            o,
        },
        Op::Shr(..) => Ins::Shr {
            a: a(0),
            k: a(1),
            o,
        },
        Op::Slice(_, hi, lo) => Ins::Slice {
            a: a(0),
            lo,
            mask: (1i64 << (hi - lo + 1)) - 1,
            o,
        },
        Op::Cmp(op, ..) => {
            let f = fa(0).frac().max(fa(1).frac());
            Ins::Cmp {
                op,
                a: a(0),
                sa: (f - fa(0).frac()) as u32,
                b: a(1),
                sb: (f - fa(1).frac()) as u32,
                o,
            }
        }
        Op::Select(..) => Ins::Select {
            c: a(0),
            t: a(1),
            f: a(2),
            o,
        },
        Op::Lut(_, t) => Ins::Lut {
            a: a(0),
            table: t as u32,
            o,
        },
        Op::Input(_) | Op::Const(_) | Op::Scale(_) => {
            unreachable!("inputs, constants and aliases are placed, not computed")
        }
        Op::Concat(..) => unreachable!("a concatenation runs in wide lanes"),
    }
}
