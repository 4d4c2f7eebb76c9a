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
//! Most clock pairs follow from others through the operand order, so [`prune`] drops them
//! before the LP sees them, and a value with one user takes that user's stage as its last
//! use instead of a variable of its own: on the default config's classic unit split for a
//! 4 ns sky130 clock (12,160 nodes) the solve takes 5 s instead of 75 s.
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
    // A value read by one user alone is held exactly until that user's stage, so its
    // last-use stage is that user's stage variable, not one of its own: most nodes have
    // one user, and the LP shrinks by their variables and rows.
    let mut is_output = vec![false; n];
    for &(_, id) in &net.outputs {
        is_output[id] = true;
    }
    let mut sole_user: Vec<Option<NodeId>> = vec![None; n];
    let mut readers = vec![0usize; n];
    for id in 0..n {
        if free[id] {
            continue;
        }
        let mut ops = net.nodes[id].op.operands();
        ops.sort_unstable();
        ops.dedup();
        for o in ops {
            if !free[o] {
                readers[o] += 1;
                sole_user[o] = Some(id);
            }
        }
    }
    let mut vars = ProblemVariables::new();
    let mut s: Vec<Option<Variable>> = vec![None; n];
    let mut t: Vec<Option<Variable>> = vec![None; n];
    for id in 0..n {
        if free[id] {
            continue;
        }
        let input = matches!(net.nodes[id].op, Op::Input(_));
        s[id] = Some(vars.add(variable().min(0.0).max(if input { 0.0 } else { top })));
    }
    for id in 0..n {
        if free[id] || (readers[id] == 1 && !is_output[id]) {
            continue;
        }
        t[id] = Some(
            vars.add(
                variable()
                    .min(if is_output[id] { top } else { 0.0 })
                    .max(top),
            ),
        );
    }
    let last =
        |id: NodeId| -> Option<Variable> { t[id].or_else(|| sole_user[id].and_then(|u| s[u])) };
    let mut objective = Expression::from(0.0);
    for (id, node) in net.nodes.iter().enumerate() {
        if let (Some(sv), Some(lv)) = (s[id], last(id)) {
            let w = node.fmt.width() as f64;
            objective += w * lv - w * sv;
        }
    }
    let mut model = vars.minimise(objective).using(microlp);
    for id in 0..n {
        let Some(sv) = s[id] else {
            continue;
        };
        if let Some(tv) = t[id] {
            model = model.with(constraint!(tv - sv >= 0.0));
        }
        let mut ops = net.nodes[id].op.operands();
        ops.sort_unstable();
        ops.dedup();
        for o in ops {
            if let Some(so) = s[o] {
                model = model.with(constraint!(sv - so >= 0.0));
                if let Some(to) = t[o] {
                    model = model.with(constraint!(to - sv >= 0.0));
                }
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

/// `pairs` less those another pair implies through the operand order, which the LP then
/// need not carry: `s_b - s_a >= 1` follows from `s_b2 - s_a2 >= 1` when `a2` descends from
/// `a` (so `s_a2 >= s_a`) and `b` from `b2`. [`timing_pairs`] keeps only the first node
/// past the budget along each path, but many sources share a target: on the default
/// config's classic unit split for a 4 ns sky130 clock, 75,104 pairs reduce to 1,769.
pub fn prune(users: &[Vec<NodeId>], pairs: &[(NodeId, NodeId)]) -> Vec<(NodeId, NodeId)> {
    // Sources of the same target implied by a later one, then targets of the same source
    // implied by an earlier one.
    let by_target = group(pairs.iter().map(|&(a, b)| (b, a)));
    let step = keep_unimplied(users, &by_target, |b, a| (a, b), |a, a2| (a, a2));
    let by_source = group(step.iter().copied());
    keep_unimplied(users, &by_source, |a, b| (a, b), |b, b2| (b2, b))
}

/// Pairs grouped by a key, each group sorted by id, keys in order.
fn group(pairs: impl Iterator<Item = (NodeId, NodeId)>) -> Vec<(NodeId, Vec<NodeId>)> {
    let mut map: std::collections::BTreeMap<NodeId, Vec<NodeId>> = Default::default();
    for (k, v) in pairs {
        map.entry(k).or_default().push(v);
    }
    map.into_iter()
        .map(|(k, mut v)| {
            v.sort_unstable();
            v.dedup();
            (k, v)
        })
        .collect()
}

/// The members `m` of each group that no other member `o` implies, where `o` implies `m`
/// when `descends(query(m, o))`; `pair(key, m)` is the pair kept.
fn keep_unimplied(
    users: &[Vec<NodeId>],
    groups: &[(NodeId, Vec<NodeId>)],
    pair: impl Fn(NodeId, NodeId) -> (NodeId, NodeId),
    query: impl Fn(NodeId, NodeId) -> (NodeId, NodeId),
) -> Vec<(NodeId, NodeId)> {
    let mut queries = Vec::new();
    for (_, members) in groups {
        for &m in members {
            for &o in members {
                let (from, to) = query(m, o);
                if from < to {
                    queries.push((from, to));
                }
            }
        }
    }
    let yes = descendants(users, &queries);
    let mut out = Vec::new();
    for (key, members) in groups {
        for &m in members {
            let implied = members.iter().any(|&o| {
                let q = query(m, o);
                q.0 < q.1 && yes.contains(&q)
            });
            if !implied {
                out.push(pair(*key, m));
            }
        }
    }
    out
}

/// The queries `(a, x)` for which `x` is a strict descendant of `a` (reached through users).
/// Ids are in operand order, so every descendant has a larger id. Bitsets of descendants
/// are built over one window of `x` ids at a time, so memory stays at the node count times
/// the window, not the node count squared.
fn descendants(
    users: &[Vec<NodeId>],
    queries: &[(NodeId, NodeId)],
) -> std::collections::HashSet<(NodeId, NodeId)> {
    const WINDOW: usize = 4096;
    const WORDS: usize = WINDOW / 64;
    let mut by_window: std::collections::BTreeMap<usize, Vec<(NodeId, NodeId)>> =
        Default::default();
    for &q in queries {
        by_window.entry(q.1 / WINDOW).or_default().push(q);
    }
    let mut yes = std::collections::HashSet::new();
    for (w, qs) in by_window {
        let lo = w * WINDOW;
        let hi = (lo + WINDOW).min(users.len());
        // A node at or past `hi` has no descendant in the window.
        let mut bits = vec![0u64; hi * WORDS];
        for a in (0..hi).rev() {
            for &u in &users[a] {
                if u >= hi {
                    continue;
                }
                let (head, tail) = bits.split_at_mut(u * WORDS);
                let dst = &mut head[a * WORDS..(a + 1) * WORDS];
                for (d, s) in dst.iter_mut().zip(&tail[..WORDS]) {
                    *d |= *s;
                }
                if u >= lo {
                    dst[(u - lo) / 64] |= 1 << ((u - lo) % 64);
                }
            }
        }
        for (a, x) in qs {
            if bits[a * WORDS + (x - lo) / 64] >> ((x - lo) % 64) & 1 == 1 {
                yes.insert((a, x));
            }
        }
    }
    yes
}

#[cfg(test)]
mod tests {
    use super::descendants;

    /// Descent is found across the windows of the bitsets, and only along users.
    #[test]
    fn descendants_cross_windows_and_follow_users_only() {
        // A chain 0 -> 1 -> ... -> 9999, and node 10000 used by nobody, using node 5.
        let mut users = vec![Vec::new(); 10_001];
        for (id, u) in users.iter_mut().enumerate().take(9_999) {
            u.push(id + 1);
        }
        users[5].push(10_000);
        let queries = [
            (0, 9_999),
            (4_095, 4_096),
            (5, 10_000),
            (6, 10_000),
            (9_999, 10_000),
        ];
        let yes = descendants(&users, &queries);
        let got: Vec<bool> = queries.iter().map(|q| yes.contains(q)).collect();
        assert_eq!(got, [true, true, true, false, false]);
    }
}
