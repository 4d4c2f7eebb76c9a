//! `bumpmux equiv`: every block's mapped netlist proved equal to its RTL, one block or all
//! of a config's (the proof itself is `eda::gates::equivalence`).

use crate::error::{bail, Context, Result};
use eda::gates;
use hwmodel::{Resolved, Unit};
use std::fmt::Write as _;
use std::path::Path;

/// `bumpmux equiv`: prove one block's mapped netlist equal to its RTL.
/// Returns the verdict; an error (with the same line) unless proved.
pub fn equiv(
    setup: &crate::Setup,
    cfg: &Resolved,
    unit: Unit,
    kind: &str,
    opts: gates::ProofOptions,
    work: &Path,
) -> Result<String> {
    let limit = opts.limit.as_secs();
    let u = eda::flow::build_with(cfg, unit, &setup.calibration_for(cfg)?)?;
    let instances = u.rtl.instances();
    let Some((module, _)) = instances.iter().find(|(_, inst)| {
        inst.trim_end_matches(|c: char| c.is_ascii_digit())
            .trim_end_matches('_')
            == kind
    }) else {
        let kinds: std::collections::BTreeSet<String> = instances
            .iter()
            .map(|(_, i)| {
                i.trim_end_matches(|c: char| c.is_ascii_digit())
                    .trim_end_matches('_')
                    .to_string()
            })
            .collect();
        bail!(
            "unit `{unit}` of config `{}` has no block `{kind}`; its blocks are: {}",
            cfg.name,
            kinds.into_iter().collect::<Vec<_>>().join(", ")
        );
    };
    let block = synthesize_module(setup, cfg, &u.rtl, module, work)?;
    prove_synthesized(&u.rtl, module, &block, setup, opts).and_then(|p| match p.verdict {
        gates::Verdict::Proved => Ok(p.line),
        gates::Verdict::Differs => bail!("{}{module}: the netlist differs from the RTL", p.line),
        gates::Verdict::Undecided => bail!("{}{module}: undecided within {limit} s", p.line),
    })
}

/// One of N equal slices of a config's distinct blocks (`--shard i/n`, 0-based as in
/// `bumpmux sweep`): the blocks in table order, every nth from the ith.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub i: usize,
    pub n: usize,
}

impl Shard {
    /// Whether the block at `index` (from 0, in table order) is in this shard.
    pub fn holds(&self, index: usize) -> bool {
        index % self.n == self.i
    }
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Shard, String> {
        crate::sweep::parse_shard(s)
            .map(|(i, n)| Shard { i, n })
            .map_err(|e| e.chain())
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.i, self.n)
    }
}

/// The table `bumpmux equiv --all` prints, and the blocks it did not prove.
pub struct ProofTable {
    /// Markdown: a heading line, then block, method, cells, AIG nodes, seconds and verdict.
    pub text: String,
    /// `module: Verdict` of every block not proved (undecided or differing).
    pub not_proved: Vec<String>,
}

/// `bumpmux equiv --all`: every distinct block module of every unit of `cfg`, all
/// synthesized first, then proved `jobs` at a time, the most cells first (each proof is
/// two Yosys runs and one ABC process); a table of block,
/// method, seconds and verdict, in the units' order. The table is whole even when a block
/// is not proved (an undecided block says so), so a report can keep it; an error only
/// when a proof could not be run.
pub fn equiv_all(
    setup: &crate::Setup,
    cfg: &Resolved,
    opts: gates::ProofOptions,
    jobs: usize,
    shard: Option<Shard>,
    work: &Path,
) -> Result<ProofTable> {
    let limit = opts.limit.as_secs();
    use rayon::prelude::*;
    let t = std::time::Instant::now();
    let cal = setup.calibration_for(cfg)?;
    // Each structural key once: equal blocks of different units are one proof.
    let mut seen = std::collections::HashSet::new();
    let mut blocks = Vec::new();
    for &unit in &cfg.units {
        let u = std::sync::Arc::new(eda::flow::build_with(cfg, unit, &cal)?.rtl);
        for (module, _) in u.instances() {
            if seen.insert(eda::synth::body_key(&u, &module)) {
                blocks.push((u.clone(), module));
            }
        }
    }
    let all_blocks = blocks.len();
    if let Some(sh) = shard {
        blocks = blocks
            .into_iter()
            .enumerate()
            .filter(|(i, _)| sh.holds(*i))
            .map(|(_, b)| b)
            .collect();
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .context("starting the proof threads")?;
    // Every block synthesized first, so that the proofs can be ordered by size: the
    // largest first, each thread taking the next when it is free. Handed out in table
    // order, two large blocks could fall to one thread while the other idles.
    let synthesized: Vec<Result<Synthesized>> = pool.install(|| {
        blocks
            .par_iter()
            .map(|(rtl, module)| synthesize_module(setup, cfg, rtl, module, work))
            .collect()
    });
    let synthesized = synthesized.into_iter().collect::<Result<Vec<_>>>()?;
    let mut order: Vec<usize> = (0..synthesized.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(synthesized[i].cost.cells));
    let next = std::sync::atomic::AtomicUsize::new(0);
    let done = std::sync::Mutex::new(Vec::new());
    pool.scope(|s| {
        for _ in 0..jobs.max(1) {
            s.spawn(|_| loop {
                let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(&i) = order.get(k) else { break };
                let (rtl, module) = &blocks[i];
                let p = prove_synthesized(rtl, module, &synthesized[i], setup, opts);
                if let Ok(p) = &p {
                    eprintln!(
                        "{module}: {:?} by {} in {:.1} s",
                        p.verdict, p.method, p.seconds
                    );
                }
                done.lock().expect("no proof thread panicked").push((i, p));
            });
        }
    });
    let mut proofs = done.into_inner().expect("no proof thread panicked");
    proofs.sort_by_key(|(i, _)| *i);
    let proofs = proofs.into_iter().map(|(_, p)| p);
    let which = match shard {
        Some(sh) => format!(
            "Shard {sh} ({} of the {all_blocks} distinct blocks) of config",
            blocks.len()
        ),
        None => "Every block of config".to_string(),
    };
    let mut o = format!(
        "{which} `{}` (hash {}) against its RTL: the mapped netlist and the generic \
         netlist its synthesis handed ABC (Yosys's `synth -flatten -noabc` of the RTL), each \
         written as an AIG and decided by ABC `cec` (limit {limit} s each). A block with register stages is a Yosys miter of the two, \
         unrolled past the unit's latency, its last frame proved by ABC `iprove`. A proof \
         marked cached was made by an earlier run on the same RTL, netlist, tools and \
         scripts, and its seconds are that run's (`BUMPMUX_NO_CACHE=1` proves every block \
         again).\n\n\
         | block | method | cells | AIG nodes | seconds | verdict |\n|---|---|---:|---:|---:|---|\n",
        cfg.name,
        cfg.hash()
    );
    let mut bad = Vec::new();
    for ((_, module), p) in blocks.iter().zip(proofs) {
        let p = p?;
        let v = p.verdict;
        let _ = writeln!(
            o,
            "| {module} | {} | {} | {} | {:.1} | {v:?} |",
            p.method, p.cells, p.nodes, p.seconds
        );
        if v != gates::Verdict::Proved {
            bad.push(format!("{module}: {v:?}"));
        }
    }
    let _ = writeln!(
        o,
        "\n{} blocks, {} proved, in {:.0} s of wall time with {jobs} job(s) (synthesis included).",
        blocks.len(),
        blocks.len() - bad.len(),
        t.elapsed().as_secs_f64()
    );
    Ok(ProofTable {
        text: o,
        not_proved: bad,
    })
}

/// One block's proof.
struct Proof {
    verdict: gates::Verdict,
    method: String,
    cells: u64,
    nodes: u64,
    seconds: f64,
    line: String,
}

/// One block synthesized for its proof: its RTL files, the mapped netlist and where the
/// work lies.
struct Synthesized {
    files: Vec<rtlgen::verilog::RtlFile>,
    cost: eda::synth::ModuleCost,
    dir: std::path::PathBuf,
}

/// Synthesize one module for its proof.
fn synthesize_module(
    setup: &crate::Setup,
    cfg: &Resolved,
    rtl: &rtlgen::verilog::Rtl,
    module: &str,
    work: &Path,
) -> Result<Synthesized> {
    let files = eda::synth::closure(rtl, module);
    let dir = work.join(&cfg.name).join(module);
    let cost = eda::synth::synthesize(&files, module, &setup.liberty, &dir.join("synth"))?;
    Ok(Synthesized { files, cost, dir })
}

/// Prove a synthesized module's netlist equal to its RTL.
fn prove_synthesized(
    rtl: &rtlgen::verilog::Rtl,
    module: &str,
    block: &Synthesized,
    setup: &crate::Setup,
    opts: gates::ProofOptions,
) -> Result<Proof> {
    let limit = opts.limit.as_secs();
    let Synthesized { files, cost, dir } = block;
    let e = gates::equivalence(
        files,
        module,
        cost,
        &setup.liberty,
        &dir.join("miter"),
        gates::stages_to_unroll(rtl, module),
        opts,
    )?;
    // A proof from the cache says so, with the time the proof took when it was made.
    let method = if e.cached {
        format!("{} (cached)", e.method)
    } else {
        e.method.clone()
    };
    let line = format!(
        "{module} ({} cells, {:.1} GE) against its RTL: {:?} by {method} ({} AIG nodes, {:.1} s, limit {limit} s)\n  work directory: {}\n",
        cost.cells,
        cost.area_ge,
        e.verdict,
        e.miter_nodes,
        e.seconds,
        dir.display()
    );
    Ok(Proof {
        verdict: e.verdict,
        method,
        cells: cost.cells,
        nodes: e.miter_nodes,
        seconds: e.seconds,
        line,
    })
}

#[cfg(test)]
mod tests {
    use super::Shard;

    #[test]
    fn shards_split_the_blocks_into_disjoint_slices_that_cover_them_all() {
        let shards: Vec<Shard> = (0..3).map(|i| format!("{i}/3").parse().unwrap()).collect();
        for b in 0..11 {
            assert_eq!(shards.iter().filter(|s| s.holds(b)).count(), 1, "block {b}");
        }
        assert_eq!((0..11).filter(|&b| shards[2].holds(b)).count(), 3);
        assert_eq!("0/1".parse::<Shard>().unwrap().to_string(), "0/1");
        for bad in ["3/3", "1/0", "3", "a/b", ""] {
            let e = bad.parse::<Shard>().unwrap_err();
            assert!(e.contains("--shard"), "{bad}: {e}");
        }
    }
}
