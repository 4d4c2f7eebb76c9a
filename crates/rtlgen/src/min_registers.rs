//! The min-register schedule: the stage of every node that holds the fewest register bits
//! at a given latency and clock budget, solved exactly as a linear program.
//!
//! The formulation is the system of difference constraints that XLS's SDC scheduler
//! uses. Each live node `v` has a stage `s_v` and a last-use stage `t_v`:
//!
//! - an operand is computed no later than its user: `s_u - s_o >= 0`, and is held until
//!   then: `t_o - s_u >= 0`; an output is held until the latency: `t_v >= latency`;
//! - the clock: when the path from node `a` (its operands from registers) to node `b`
//!   is longer than the budget, they cannot share a stage: `s_b - s_a >= 1`
//!   ([`timing_pairs`]);
//! - inputs are in stage 0.
//!
//! The objective is the register bits, `sum of width_v * (t_v - s_v)`. Every constraint
//! is a difference of two variables, so the matrix is totally unimodular and the simplex
//! optimum is integral: the LP answers the integer problem exactly. The solver is
//! `microlp` (pure Rust, through `good_lp`), so the build needs no C library.
//!
//! Because the delay model's profiles are max-plus ([`crate::delay::profile`]), a
//! stage's arrival at `b` is the latest over the paths that enter the stage, each of which
//! is one pair above: the pairs are exact. The caller still times the result bit by bit.

use crate::delay::{latest, profile, Calibration, Profile};
use crate::Error;
use good_lp::{
    constraint, microlp, variable, Expression, ProblemVariables, Solution, SolverModel, Variable,
};
use ir::{Netlist, NodeId, Op};

/// Node pairs `(a, b)` that cannot share a stage at `budget_ps`: the first nodes along
/// each path from `a` at which the path, started with `a`'s operands registered, passes
/// the budget. Later nodes on the same path follow from these by the operand order.
/// `extra` holds pairs the caller adds after a timing check.
pub fn timing_pairs(
    net: &Netlist,
    free: &[bool],
    users: &[Vec<NodeId>],
    budget_ps: f64,
    cal: &Calibration,
) -> Vec<(NodeId, NodeId)> {
    let n = net.nodes.len();
    let registered = |o: NodeId| vec![cal.clk_to_q_ps; net.nodes[o].fmt.width() as usize];
    // Values computed from constants alone arrive at their own time in every stage.
    let mut constant: Vec<Option<Profile>> = vec![None; n];
    for id in 0..n {
        if free[id] {
            let ops: Vec<Profile> = net.nodes[id]
                .op
                .operands()
                .iter()
                .map(|&o| constant[o].clone().unwrap_or_default())
                .collect();
            let refs: Vec<&[f64]> = ops.iter().map(|p| p.as_slice()).collect();
            constant[id] = Some(profile(net, id, &refs, cal));
        }
    }
    let operand = |o: NodeId, reached: &[Option<Profile>]| -> Profile {
        match (&reached[o], &constant[o]) {
            (Some(p), _) | (None, Some(p)) => p.clone(),
            (None, None) => registered(o),
        }
    };
    let mut pairs = Vec::new();
    let mut reached: Vec<Option<Profile>> = vec![None; n];
    let mut touched: Vec<NodeId> = Vec::new();
    let mut next = std::collections::BTreeSet::new();
    for a in 0..n {
        if free[a] || matches!(net.nodes[a].op, Op::Input(_)) {
            continue;
        }
        next.insert(a);
        while let Some(b) = next.pop_first() {
            let ops: Vec<Profile> = net.nodes[b]
                .op
                .operands()
                .iter()
                .map(|&o| {
                    if b == a {
                        constant[o].clone().unwrap_or_else(|| registered(o))
                    } else {
                        operand(o, &reached)
                    }
                })
                .collect();
            let refs: Vec<&[f64]> = ops.iter().map(|p| p.as_slice()).collect();
            let p = profile(net, b, &refs, cal);
            if latest(&p) > budget_ps {
                // `a` alone too slow is the caller's refusal, not a constraint.
                if b != a {
                    pairs.push((a, b));
                }
                continue;
            }
            reached[b] = Some(p);
            touched.push(b);
            next.extend(users[b].iter().copied().filter(|&u| !free[u]));
        }
        for t in touched.drain(..) {
            reached[t] = None;
        }
    }
    pairs
}

/// The stage of every node (stage-free nodes at 0) that minimizes the register bits at
/// `latency`, subject to the operand order and `pairs`.
pub fn solve(
    net: &Netlist,
    free: &[bool],
    latency: u32,
    pairs: &[(NodeId, NodeId)],
) -> Result<Vec<u32>, Error> {
    let n = net.nodes.len();
    let top = latency as f64;
    let mut vars = ProblemVariables::new();
    let mut s: Vec<Option<Variable>> = vec![None; n];
    let mut t: Vec<Option<Variable>> = vec![None; n];
    let is_output: Vec<bool> = {
        let mut o = vec![false; n];
        for &(_, id) in &net.outputs {
            o[id] = true;
        }
        o
    };
    for id in 0..n {
        if free[id] {
            continue;
        }
        let input = matches!(net.nodes[id].op, Op::Input(_));
        s[id] = Some(vars.add(variable().min(0.0).max(if input { 0.0 } else { top })));
        t[id] = Some(
            vars.add(
                variable()
                    .min(if is_output[id] { top } else { 0.0 })
                    .max(top),
            ),
        );
    }
    let mut objective = Expression::from(0.0);
    for id in 0..n {
        if let (Some(sv), Some(tv)) = (s[id], t[id]) {
            let w = net.nodes[id].fmt.width() as f64;
            objective += w * tv - w * sv;
        }
    }
    let mut model = vars.minimise(objective).using(microlp);
    for id in 0..n {
        let (Some(sv), Some(tv)) = (s[id], t[id]) else {
            continue;
        };
        model = model.with(constraint!(tv - sv >= 0.0));
        for o in net.nodes[id].op.operands() {
            if let (Some(so), Some(to)) = (s[o], t[o]) {
                model = model.with(constraint!(sv - so >= 0.0));
                model = model.with(constraint!(to - sv >= 0.0));
            }
        }
    }
    for &(a, b) in pairs {
        if let (Some(sa), Some(sb)) = (s[a], s[b]) {
            model = model.with(constraint!(sb - sa >= 1.0));
        }
    }
    let sol = model.solve().map_err(|e| Error::LpSolver(e.to_string()))?;
    let mut stage = vec![0u32; n];
    for id in 0..n {
        if let Some(sv) = s[id] {
            let x = sol.value(sv);
            let r = x.round();
            if (x - r).abs() > 1e-6 || r < 0.0 {
                return Err(Error::LpFractional { node: id, value: x });
            }
            stage[id] = r as u32;
        }
    }
    Ok(stage)
}
