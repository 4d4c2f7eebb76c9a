//! Register placement: the stage of every node of a netlist, from a clock target or a
//! stage count, at node granularity (inside blocks too), by the per-op delay model of
//! [`crate::delay`].
//!
//! Stage `s` of a node means its value is computed combinationally in cycle `s` after
//! the inputs are presented; an operand from an earlier stage reaches it through
//! `s - s(operand)` registers, so every path from input to output crosses the same number
//! of registers. Inputs are stage 0 and outputs are read at stage `latency`: a unit with
//! latency 0 is combinational.
//!
//! Placement starts as soon as possible (ASAP): a node joins its latest operand's stage
//! unless its arrival there would pass the clock budget (the target less the calibration's
//! guard band and the DFF's setup, [`Calibration::budget_ps`]), in which case it starts
//! the next stage with all its operands registered. ASAP fixes the latency; with
//! `schedule = "min_registers"` (the default) [`crate::min_registers`] then moves nodes
//! between stages to hold the fewest register bits at that latency and budget, and the
//! result is timed bit by bit again before it is used. Constants (and nodes computed from
//! constants only) are stage-free: they are never registered.

use crate::delay::{latest, op_delay_ps, profile, Calibration, Profile};
use crate::min_registers;
use crate::split::{self, Splits};
use crate::Error;
use hwmodel::config::PipelineSchedule;
use hwmodel::Resolved;
use ir::{Netlist, NodeId, Op};
use std::borrow::Cow;

/// A clock target one op alone does not fit in.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "pipeline.clock_ps = {clock_ps} cannot be met on {library}: the slowest op of the \
     config's units is the {op} `{node}` in block `{block}` of the {unit} unit, \
     {delay_ps:.0} ps by the delay model, plus {clk_to_q_ps:.0} ps of clock-to-Q, \
     {setup_ps:.0} ps of setup and the {guard_pct:.0}% guard band; adders and \
     multipliers are split across stages down to {min_add}-bit and {min_mul}-bit pieces, \
     no other op is, so the fastest clock the config can meet is {need_ps} ps",
    min_add = split::MIN_ADD_BITS,
    min_mul = split::MIN_MUL_BITS
)]
pub struct OpTooSlow {
    pub clock_ps: u32,
    pub library: String,
    pub unit: hwmodel::Unit,
    pub op: &'static str,
    pub node: String,
    pub block: String,
    pub delay_ps: f64,
    pub clk_to_q_ps: f64,
    pub setup_ps: f64,
    pub guard_pct: f64,
    /// The floor: every op of every unit fits a stage at this clock, so a placement exists.
    pub need_ps: u32,
}

/// Where the registers go.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    /// Stage of every node.
    pub stage: Vec<u32>,
    /// Nodes that are constants or computed from constants only: never registered.
    pub stage_free: Vec<bool>,
    /// Register stages from inputs to outputs.
    pub latency: u32,
    /// The clock target, if one was given.
    pub clock_ps: Option<u32>,
    /// Model arrival time of each node within its stage (ps, clock-to-Q included).
    pub arrival_ps: Vec<f64>,
    /// The model's worst stage delay: the longest register-bounded path (ps).
    pub stage_delay_ps: f64,
    /// The model's delay of the whole unit without registers (ps, from the inputs).
    pub unpipelined_ps: f64,
    /// The library fit the delays were read through.
    pub calibration: Calibration,
    /// How the stages were chosen (ASAP for a combinational unit).
    pub kind: PipelineSchedule,
    /// The register bits ASAP places at the same latency and budget, for comparison.
    pub asap_register_bits: u64,
    /// Why `min_registers` was asked for but ASAP's placement was kept, if it was.
    pub fallback: Option<String>,
    /// The adders and multipliers split across stages to meet the clock target.
    pub splits: Splits,
}

impl Schedule {
    /// No registers: every node in stage 0.
    pub fn combinational(net: &Netlist, cal: &Calibration) -> Schedule {
        let at: Vec<f64> = arrivals(net, cal).iter().map(|p| latest(p)).collect();
        let unpipelined_ps = net
            .outputs
            .iter()
            .map(|&(_, id)| at[id])
            .fold(0.0, f64::max);
        let arrival_ps: Vec<f64> = at.iter().map(|a| a + cal.clk_to_q_ps).collect();
        Schedule {
            stage: vec![0; net.nodes.len()],
            stage_free: stage_free(net),
            latency: 0,
            clock_ps: None,
            stage_delay_ps: latest(&arrival_ps),
            arrival_ps,
            unpipelined_ps,
            calibration: cal.clone(),
            kind: PipelineSchedule::Asap,
            asap_register_bits: 0,
            fallback: None,
            splits: Splits::default(),
        }
    }

    /// Register stages each node's value passes through before its last use.
    pub fn chain_length(&self, net: &Netlist, users: &[Vec<NodeId>], id: NodeId) -> u32 {
        if self.stage_free[id] {
            return 0;
        }
        let mut last = self.stage[id];
        for &u in &users[id] {
            last = last.max(self.stage[u]);
        }
        if net.outputs.iter().any(|&(_, o)| o == id) {
            last = last.max(self.latency);
        }
        last - self.stage[id]
    }

    /// Total pipeline register bits: every node's value held for its chain length.
    pub fn register_bits(&self, net: &Netlist) -> u64 {
        stage_register_bits(net, &self.stage, &self.stage_free, self.latency)
    }

    /// Register bits that carry input ports read by blocks of `kind` alone (inside or
    /// below them) to the stage that reads them: the normal mux's own inputs, `nt_*` and
    /// `bump`, which phong has no use for. Those registers sit in the top module.
    pub fn input_register_bits_for(&self, net: &Netlist, kind: &str) -> u64 {
        let of_kind: Vec<usize> = (0..net.blocks.len())
            .filter(|&a| net.blocks[a].kind == kind)
            .collect();
        let within = |b: usize| of_kind.iter().any(|&a| net.within(b, a));
        let users = users(net);
        (0..net.nodes.len())
            .filter(|&id| matches!(net.nodes[id].op, Op::Input(_)) && !users[id].is_empty())
            .filter(|&id| users[id].iter().all(|&u| within(net.nodes[u].block)))
            .map(|id| self.chain_length(net, &users, id) as u64 * net.nodes[id].fmt.width() as u64)
            .sum()
    }
}

/// Register bits of a placement: every live node's width times the stages it is held.
fn stage_register_bits(net: &Netlist, stage: &[u32], free: &[bool], latency: u32) -> u64 {
    let mut last: Vec<u32> = stage.to_vec();
    for (id, n) in net.nodes.iter().enumerate() {
        for o in n.op.operands() {
            last[o] = last[o].max(stage[id]);
        }
    }
    for &(_, o) in &net.outputs {
        last[o] = last[o].max(latency);
    }
    (0..net.nodes.len())
        .filter(|&id| !free[id])
        .map(|id| (last[id] - stage[id]) as u64 * net.nodes[id].fmt.width() as u64)
        .sum()
}

/// Each node's arrival (ps, latest bit) under a given placement: operands of the same
/// stage as computed, earlier ones from registers, constants at once. `Err` names the
/// first node past `budget_ps` and its latest same-stage operand.
pub(crate) fn timed(
    net: &Netlist,
    stage: &[u32],
    free: &[bool],
    budget_ps: f64,
    cal: &Calibration,
) -> Result<Vec<f64>, (NodeId, Option<NodeId>)> {
    let mut at: Vec<Profile> = Vec::with_capacity(net.nodes.len());
    for id in 0..net.nodes.len() {
        let node = &net.nodes[id];
        if matches!(node.op, Op::Input(_)) {
            at.push(vec![cal.clk_to_q_ps; node.fmt.width() as usize]);
            continue;
        }
        let operands = node.op.operands();
        let here: Vec<Profile> = operands
            .iter()
            .map(|&o| {
                if free[o] || stage[o] == stage[id] {
                    at[o].clone()
                } else {
                    vec![cal.clk_to_q_ps; net.nodes[o].fmt.width() as usize]
                }
            })
            .collect();
        let refs: Vec<&[f64]> = here.iter().map(|p| p.as_slice()).collect();
        let p = profile(net, id, &refs, cal);
        if !free[id] && latest(&p) > budget_ps {
            let culprit = operands
                .iter()
                .copied()
                .filter(|&o| !free[o] && stage[o] == stage[id])
                .max_by(|&x, &y| latest(&at[x]).total_cmp(&latest(&at[y])));
            return Err((id, culprit));
        }
        at.push(p);
    }
    Ok(at.iter().map(|p| latest(p)).collect())
}

/// The min-register placement at `latency` and `budget_ps`, timed bit by bit; a node the
/// timing finds late gets a constraint against its latest same-stage operand and the LP
/// is solved again (the delay model is max-plus, so this is a guard, not the method).
fn min_register_placement(
    net: &Netlist,
    latency: u32,
    budget_ps: f64,
    cal: &Calibration,
) -> Result<(Vec<u32>, Vec<f64>), String> {
    let free = stage_free(net);
    let users = users(net);
    let all = min_registers::timing_pairs(net, &free, &users, budget_ps, cal);
    let mut pairs = min_registers::prune(&users, &all);
    for _ in 0..8 {
        let stage = min_registers::solve(net, &free, latency, &pairs).map_err(|e| e.to_string())?;
        match timed(net, &stage, &free, budget_ps, cal) {
            Ok(at) => return Ok((stage, at)),
            Err((late, Some(op))) => pairs.push((op, late)),
            Err((late, None)) => {
                return Err(format!(
                    "node {late} is past the budget with its operands registered"
                ))
            }
        }
    }
    Err("the LP's placement still missed the budget after 8 timing rounds".into())
}

/// The users of every node.
pub fn users(net: &Netlist) -> Vec<Vec<NodeId>> {
    let mut users = vec![Vec::new(); net.nodes.len()];
    for (id, n) in net.nodes.iter().enumerate() {
        for o in n.op.operands() {
            users[o].push(id);
        }
    }
    users
}

fn stage_free(net: &Netlist) -> Vec<bool> {
    let mut free = vec![false; net.nodes.len()];
    for (id, n) in net.nodes.iter().enumerate() {
        free[id] = match n.op {
            Op::Const(_) => true,
            Op::Input(_) => false,
            _ => n.op.operands().iter().all(|&o| free[o]),
        };
    }
    free
}

/// Bit arrivals of every node from the inputs, without registers (ps, inputs at 0).
pub fn arrivals(net: &Netlist, cal: &Calibration) -> Vec<Profile> {
    let mut at: Vec<Profile> = Vec::with_capacity(net.nodes.len());
    for id in 0..net.nodes.len() {
        let ops: Vec<&[f64]> = net.nodes[id]
            .op
            .operands()
            .iter()
            .map(|&o| at[o].as_slice())
            .collect();
        let p = profile(net, id, &ops, cal);
        at.push(p);
    }
    at
}

/// Place registers for a budget of `clock_ps` per stage (clock-to-Q included).
fn place_for_clock(
    net: &Netlist,
    clock_ps: f64,
    cal: &Calibration,
) -> Result<(Vec<u32>, Vec<f64>), NodeId> {
    let free = stage_free(net);
    let n = net.nodes.len();
    let mut stage = vec![0u32; n];
    let mut at: Vec<Profile> = Vec::with_capacity(n);
    let registered = |o: NodeId| vec![cal.clk_to_q_ps; net.nodes[o].fmt.width() as usize];
    for id in 0..n {
        let node = &net.nodes[id];
        let operands = node.op.operands();
        let live: Vec<NodeId> = operands.iter().copied().filter(|&o| !free[o]).collect();
        if matches!(node.op, Op::Input(_)) {
            at.push(registered(id));
            continue;
        }
        let s0 = live.iter().map(|&o| stage[o]).max().unwrap_or(0);
        // Operands of the same stage arrive as computed; earlier ones from registers;
        // constants at once.
        let here: Vec<Profile> = operands
            .iter()
            .map(|&o| {
                if free[o] || stage[o] == s0 {
                    at[o].clone()
                } else {
                    registered(o)
                }
            })
            .collect();
        let refs: Vec<&[f64]> = here.iter().map(|p| p.as_slice()).collect();
        let p = profile(net, id, &refs, cal);
        if free[id] || live.is_empty() || latest(&p) <= clock_ps {
            stage[id] = s0;
            at.push(p);
            continue;
        }
        let regs: Vec<Profile> = operands
            .iter()
            .map(|&o| {
                if free[o] {
                    at[o].clone()
                } else {
                    registered(o)
                }
            })
            .collect();
        let refs: Vec<&[f64]> = regs.iter().map(|p| p.as_slice()).collect();
        let p = profile(net, id, &refs, cal);
        if latest(&p) > clock_ps {
            return Err(id);
        }
        stage[id] = s0 + 1;
        at.push(p);
    }
    Ok((stage, at.iter().map(|p| latest(p)).collect()))
}

fn latency_of(net: &Netlist, stage: &[u32]) -> u32 {
    net.outputs
        .iter()
        .map(|&(_, id)| stage[id])
        .max()
        .unwrap_or(0)
}

/// The unit's slowest op that placement can register around (not an input, not computed
/// from constants alone), with its delay alone (ps): registers are not placed inside one
/// op, so on `net` as it is it sets the fastest clock a placement can meet
/// ([`Calibration::clock_for`]); [`floor`] splits first.
pub fn slowest_op(net: &Netlist, cal: &Calibration) -> Option<(NodeId, f64)> {
    let free = stage_free(net);
    (0..net.nodes.len())
        .filter(|&id| !free[id] && !matches!(net.nodes[id].op, Op::Input(_)))
        .map(|id| (id, op_delay_ps(net, id, cal)))
        .fold(None, |best, (id, d)| match best {
            Some((_, b)) if b >= d => best,
            _ => Some((id, d)),
        })
}

/// The slowest op of a unit once its adders and multipliers are split as far as helps:
/// what sets the fastest clock a placement can meet.
pub struct Floor {
    /// The unit split for the floor (the op's node is in it).
    pub net: Netlist,
    pub node: NodeId,
    /// The op's delay alone (ps, its operands at 0).
    pub delay_ps: f64,
}

/// [`Floor`] of `net`, split for `budget_ps` or for the slowest op no split helps, where
/// that is slower (splitting further would not lower the floor, only take longer).
pub fn floor(net: &Netlist, budget_ps: f64, cal: &Calibration) -> Option<Floor> {
    let budget = budget_ps.max(unsplittable_ps(net, cal) + cal.clk_to_q_ps);
    let (net, _) = split::split(net, budget, cal);
    let (node, delay_ps) = slowest_op(&net, cal)?;
    Some(Floor {
        net,
        node,
        delay_ps,
    })
}

/// The slowest op alone that [`crate::split`] does not split (ps, its operands at 0).
fn unsplittable_ps(net: &Netlist, cal: &Calibration) -> f64 {
    let free = stage_free(net);
    (0..net.nodes.len())
        .filter(|&id| !free[id])
        .filter(|&id| {
            !matches!(
                net.nodes[id].op,
                Op::Input(_) | Op::Add(..) | Op::Sub(..) | Op::Mul(..)
            )
        })
        .map(|id| op_delay_ps(net, id, cal))
        .fold(0.0, f64::max)
}

/// The refusal of a clock target: named by the floor, the slowest op of every unit the
/// config builds, rather than by the first op placement met in this one, so that one
/// answer ends the search.
fn describe(
    cfg: &Resolved,
    net: &Netlist,
    failed: NodeId,
    clock_ps: u32,
    cal: &Calibration,
) -> Error {
    let built: Vec<Netlist> = cfg
        .units
        .iter()
        .filter_map(|&u| Netlist::build(cfg, u).ok())
        .collect();
    let floors: Vec<Floor> = built
        .iter()
        .filter_map(|n| floor(n, cal.budget_ps(clock_ps as f64), cal))
        .collect();
    let (net, id, delay_ps) = floors
        .iter()
        .map(|f| (&f.net, f.node, f.delay_ps))
        .fold(
            None,
            |best: Option<(&Netlist, NodeId, f64)>, x| match best {
                Some(b) if b.2 >= x.2 => Some(b),
                _ => Some(x),
            },
        )
        .unwrap_or((net, failed, op_delay_ps(net, failed, cal)));
    let n = &net.nodes[id];
    let node = net.node_name(id);
    Error::OpTooSlow(Box::new(OpTooSlow {
        clock_ps,
        library: cal.library.clone(),
        unit: net.unit,
        op: n.op.name(),
        node,
        block: net.blocks[n.block].name.clone(),
        delay_ps,
        clk_to_q_ps: cal.clk_to_q_ps,
        setup_ps: cal.setup_ps,
        guard_pct: cal.guard * 100.0,
        need_ps: cal.clock_for(delay_ps).ceil() as u32,
    }))
}

/// The unit's schedule for the config's `[pipeline]` section: a clock target, a stage
/// count, both (the stage count may pad the clock's placement, never shorten it), or
/// neither (combinational). Delays are read through `cal`, the fit to the library in use.
///
/// Under a clock target, adders and multipliers too slow for one stage are split first
/// ([`crate::split`]); the schedule is then of the split netlist, which is returned with
/// it (`net` itself where nothing was split). Print, time and price the unit from the
/// returned netlist.
pub fn schedule<'n>(
    cfg: &Resolved,
    net: &'n Netlist,
    cal: &Calibration,
) -> Result<(Cow<'n, Netlist>, Schedule), Error> {
    // Past an op no split helps, placement refuses whatever is split.
    if let Some(clock) = cfg
        .pipeline_clock_ps
        .filter(|&c| cal.clock_for(unsplittable_ps(net, cal)) <= c as f64)
    {
        let (cut, splits) = split::split(net, cal.budget_ps(clock as f64), cal);
        if splits.any() {
            let mut sched = schedule_net(cfg, &cut, cal)?;
            sched.splits = splits;
            return Ok((Cow::Owned(cut), sched));
        }
    }
    Ok((Cow::Borrowed(net), schedule_net(cfg, net, cal)?))
}

/// [`schedule`] of `net` as it is, no op split.
fn schedule_net(cfg: &Resolved, net: &Netlist, cal: &Calibration) -> Result<Schedule, Error> {
    let flat = Schedule::combinational(net, cal);
    let unpipelined_ps = flat.unpipelined_ps;
    let (stage, at, latency, budget) = match (cfg.pipeline_clock_ps, cfg.pipeline_stages) {
        (Some(clock), stages) => {
            let budget = cal.budget_ps(clock as f64);
            let (stage, at) = place_for_clock(net, budget, cal)
                .map_err(|id| describe(cfg, net, id, clock, cal))?;
            let needed = latency_of(net, &stage);
            let latency = match stages {
                Some(s) if s < needed => {
                    return Err(Error::Contradiction {
                        stages: s,
                        clock_ps: clock,
                        needed,
                        unit: net.unit,
                    })
                }
                Some(s) => s,
                None => needed,
            };
            (stage, at, latency, budget)
        }
        (None, None) | (None, Some(0)) => return Ok(flat),
        (None, Some(stages)) => {
            // The fastest clock that needs no more than `stages` stages (bisection on the
            // model), then pad at the outputs if the ops cannot be split that finely.
            let slowest_op = slowest_op(net, cal).map_or(0.0, |(_, d)| d);
            let cq = cal.clk_to_q_ps;
            let (mut lo, mut hi) = (slowest_op + cq, unpipelined_ps + cq);
            let fits = |c: f64| {
                place_for_clock(net, c, cal)
                    .ok()
                    .filter(|(st, _)| latency_of(net, st) <= stages)
            };
            let mut best = fits(hi).expect("the unpipelined clock needs no stage");
            let mut budget = hi;
            for _ in 0..40 {
                if hi - lo < 0.5 {
                    break;
                }
                let mid = (lo + hi) / 2.0;
                match fits(mid) {
                    Some(p) => {
                        best = p;
                        budget = mid;
                        hi = mid;
                    }
                    None => lo = mid,
                }
            }
            (best.0, best.1, stages, budget)
        }
    };
    let free = stage_free(net);
    let asap_register_bits = stage_register_bits(net, &stage, &free, latency);
    let kind = cfg.pipeline_schedule.unwrap_or(PipelineSchedule::Asap);
    let (stage, at, kind, fallback) = match kind {
        PipelineSchedule::Asap => (stage, at, kind, None),
        PipelineSchedule::MinRegisters => match min_register_placement(net, latency, budget, cal) {
            Ok((st, a)) if stage_register_bits(net, &st, &free, latency) <= asap_register_bits => {
                (st, a, kind, None)
            }
            Ok(_) => (
                stage,
                at,
                PipelineSchedule::Asap,
                Some("the LP's placement held more register bits than ASAP's".to_string()),
            ),
            Err(why) => (stage, at, PipelineSchedule::Asap, Some(why)),
        },
    };
    let stage_delay_ps = at.iter().copied().fold(0.0, f64::max);
    Ok(Schedule {
        stage,
        stage_free: free,
        latency,
        clock_ps: cfg.pipeline_clock_ps,
        arrival_ps: at,
        stage_delay_ps,
        unpipelined_ps,
        calibration: cal.clone(),
        kind,
        asap_register_bits,
        fallback,
        splits: Splits::default(),
    })
}

/// The model's arrival at the unit's outputs (ps, clock-to-Q included when the last stage
/// starts at a register): what it predicted for the paths that OpenSTA's register-to-output
/// (or, unpipelined, input-to-output) group times, so timing closure can read its error on
/// that group directly.
pub fn output_arrival_ps(net: &Netlist, sched: &Schedule) -> f64 {
    net.outputs
        .iter()
        .map(|&(_, id)| sched.arrival_ps[id])
        .fold(0.0, f64::max)
}

/// The delay model's longest register-bounded path inside block `b` alone, as ABC's
/// `stime` times the block's module: its inputs and register outputs at 0 (ps, no
/// clock-to-Q).
pub fn block_path_ps(net: &Netlist, sched: &Schedule, b: usize) -> f64 {
    let inside = |id: NodeId| net.within(net.nodes[id].block, b);
    let mut at: Vec<Option<Profile>> = vec![None; net.nodes.len()];
    let mut worst = 0.0f64;
    for id in 0..net.nodes.len() {
        if !inside(id) {
            continue;
        }
        let st = sched.stage[id];
        let ops: Vec<Profile> = net.nodes[id]
            .op
            .operands()
            .iter()
            .map(|&o| match &at[o] {
                Some(p) if sched.stage_free[o] || sched.stage[o] == st => p.clone(),
                _ => vec![0.0; net.nodes[o].fmt.width() as usize],
            })
            .collect();
        let refs: Vec<&[f64]> = ops.iter().map(|p| p.as_slice()).collect();
        let p = profile(net, id, &refs, &sched.calibration);
        worst = worst.max(latest(&p));
        at[id] = Some(p);
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::{schedule, timed, Schedule};
    use crate::delay::Calibration;
    use crate::min_registers;
    use hwmodel::config::{self, PipelineSchedule};
    use hwmodel::{Resolved, Unit};
    use ir::Netlist;

    fn at_clock(clock_ps: u32, kind: &str) -> Resolved {
        let base = config::built_in("default").unwrap();
        let text = base.replace(
            "[pipeline]\n",
            &format!("[pipeline]\nclock_ps = {clock_ps}\nschedule = \"{kind}\"\n"),
        );
        config::parse(&text, "default", "default").unwrap()
    }

    /// Every operand no later than its user, and the stage's arrivals within the budget.
    fn legal(net: &Netlist, s: &Schedule, budget: f64) -> Result<(), String> {
        for (id, n) in net.nodes.iter().enumerate() {
            for o in n.op.operands() {
                if !s.stage_free[o] && s.stage[o] > s.stage[id] {
                    return Err(format!("node {id} is before its operand {o}"));
                }
            }
            if !s.stage_free[id] && s.stage[id] > s.latency {
                return Err(format!("node {id} is past the latency"));
            }
        }
        timed(net, &s.stage, &s.stage_free, budget, &s.calibration)
            .map(|_| ())
            .map_err(|(late, _)| format!("node {late} misses the budget"))
    }

    /// At 1600 ps on the default config (the clock the issue was measured at), the LP keeps
    /// ASAP's latency, meets the same budget, and holds fewer register bits on every unit.
    #[test]
    fn min_registers_holds_fewer_bits_than_asap_at_the_same_latency() {
        let cal = Calibration::built_in();
        let lp = at_clock(1600, "min_registers");
        let asap = at_clock(1600, "asap");
        let budget = cal.budget_ps(1600.0);
        for &unit in &lp.units {
            let net = Netlist::build(&lp, unit).unwrap();
            let a = schedule(&asap, &net, &cal).unwrap().1;
            let m = schedule(&lp, &net, &cal).unwrap().1;
            assert_eq!(
                m.kind,
                PipelineSchedule::MinRegisters,
                "{unit}: {:?}",
                m.fallback
            );
            assert_eq!(a.kind, PipelineSchedule::Asap);
            assert_eq!(m.latency, a.latency, "{unit}");
            legal(&net, &a, budget).unwrap();
            legal(&net, &m, budget).unwrap();
            let (bm, ba) = (m.register_bits(&net), a.register_bits(&net));
            assert_eq!(m.asap_register_bits, ba, "{unit}");
            assert!(bm < ba, "{unit}: min_registers {bm} bits, ASAP {ba}");
        }
    }

    /// No single node moved one stage earlier or later gives a legal placement with fewer
    /// register bits: the LP's answer is at least a local optimum of the integer problem.
    #[test]
    fn no_single_move_improves_the_lp_placement() {
        let cal = Calibration::built_in();
        let cfg = at_clock(2500, "min_registers");
        let budget = cal.budget_ps(2500.0);
        let net = Netlist::build(&cfg, Unit::Phong).unwrap();
        let m = schedule(&cfg, &net, &cal).unwrap().1;
        let best = m.register_bits(&net);
        for id in 0..net.nodes.len() {
            if m.stage_free[id] || matches!(net.nodes[id].op, ir::Op::Input(_)) {
                continue;
            }
            for up in [false, true] {
                let mut s = m.clone();
                match (up, s.stage[id]) {
                    (false, 0) => continue,
                    (false, st) => s.stage[id] = st - 1,
                    (true, st) if st == s.latency => continue,
                    (true, st) => s.stage[id] = st + 1,
                }
                if legal(&net, &s, budget).is_ok() {
                    assert!(
                        s.register_bits(&net) >= best,
                        "moving node {id} {} saves bits",
                        if up { "later" } else { "earlier" }
                    );
                }
            }
        }
    }

    /// The LP over the pruned pairs finds a placement with as few register bits as the LP
    /// over every pair, and that placement keeps every pair apart, the dropped ones too.
    #[test]
    fn pruned_pairs_keep_the_optimum_and_every_pair() {
        let cal = Calibration::built_in();
        let cfg = at_clock(700, "min_registers");
        let net = Netlist::build(&cfg, Unit::Phong).unwrap();
        let (net, sched) = schedule(&cfg, &net, &cal).unwrap();
        let (free, users) = (super::stage_free(&net), super::users(&net));
        let all = min_registers::timing_pairs(&net, &free, &users, cal.budget_ps(700.0), &cal);
        let kept = min_registers::prune(&users, &all);
        assert!(kept.iter().all(|p| all.contains(p)));
        assert!(
            kept.len() * 4 < all.len(),
            "{} of {} pairs kept",
            kept.len(),
            all.len()
        );
        let bits = |stage: Vec<u32>| {
            let mut s = sched.clone();
            s.stage = stage;
            s.register_bits(&net)
        };
        let with_kept = min_registers::solve(&net, &free, sched.latency, &kept).unwrap();
        let with_all = min_registers::solve(&net, &free, sched.latency, &all).unwrap();
        for &(a, b) in &all {
            assert!(
                with_kept[b] > with_kept[a],
                "pair ({a}, {b}) shares a stage"
            );
        }
        assert_eq!(bits(with_kept), bits(with_all));
    }
}
