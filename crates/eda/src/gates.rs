//! Gate-level re-verification: a unit's RTL with every block replaced by its mapped
//! netlist (simulated with the cell models of [`crate::cell_models`]), and a Yosys formal
//! equivalence check between a block's RTL and its mapped netlist.

use crate::area::UnitArea;
use crate::cell_models::{cell_models, cells_used};
use crate::tools::{self, Tool};
use crate::Error;
use rtlgen::verilog::{Rtl, RtlFile};
use std::path::Path;

/// Each block module's mapped netlist, renamed to the unit's module name.
pub fn block_netlists(
    area: &UnitArea,
) -> Result<std::collections::BTreeMap<String, String>, Error> {
    let mut m = std::collections::BTreeMap::new();
    for b in &area.blocks {
        if m.contains_key(&b.module) {
            continue;
        }
        if b.cost.netlist.is_empty() {
            return Err(Error::NoNetlist(b.instance.clone()));
        }
        m.insert(b.module.clone(), b.cost.netlist.named(&b.module));
    }
    Ok(m)
}

/// A unit's RTL with each top-level block replaced by its mapped netlist (renamed to the
/// unit's module name), and the cell models added. The top module, with its pipeline
/// registers and wiring, stays RTL.
pub fn gate_level_rtl(rtl: &Rtl, area: &UnitArea, cells: &RtlFile) -> Result<Rtl, Error> {
    let mut files = vec![rtl
        .files
        .iter()
        .find(|f| f.module == rtl.top)
        .expect("top module")
        .clone()];
    for (module, text) in block_netlists(area)? {
        files.push(RtlFile {
            text: format!("// Mapped netlist of `{module}` from Yosys.\n{text}"),
            module,
        });
    }
    files.push(cells.clone());
    Ok(Rtl {
        files,
        ..rtl.clone()
    })
}

/// The verdict of a formal equivalence check.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Verdict {
    /// No input makes RTL and netlist differ, on any output bit.
    Proved,
    /// ABC found an input on which they differ.
    Differs,
    /// The prover gave up or ran out of time.
    Undecided,
}

/// Result of running vectors through one unit's gate-level netlist.
#[derive(Debug, Clone)]
pub struct GateCheck {
    pub unit: hwmodel::Unit,
    pub sim: crate::sim::Simulator,
    pub vectors: u64,
    /// Mismatching vectors, plus any the simulator never reported on.
    pub failed: u64,
    /// The first vector that failed, typed (inputs, expected and actual by port).
    pub first_mismatch: Option<crate::readings::Mismatch>,
    pub command: String,
}

impl GateCheck {
    /// The index of the first vector that failed, when the testbench named one.
    pub fn first_failing_vector(&self) -> Option<u64> {
        self.first_mismatch.as_ref().map(|m| m.vector)
    }
}

/// Run the extremes plus `count` random vectors (stream `seed`) through every unit's
/// gate-level netlist (mapped blocks, RTL top) in each simulator of `sims`.
pub fn verify_gate_level(
    liberty: &crate::liberty::Liberty,
    cfg: &hwmodel::Resolved,
    built: &[crate::flow::UnitRtl],
    areas: &[UnitArea],
    sims: &[(crate::sim::Simulator, u64)],
    seed: u64,
    work: &Path,
) -> Result<Vec<GateCheck>, Error> {
    verify_gate_level_with(
        liberty,
        cfg,
        built,
        areas,
        sims,
        seed,
        work,
        // A mapped netlist's C++ builds far quicker unoptimized, and its vectors still run
        // in seconds ([`crate::sim::SimFlags::fast_build`]).
        crate::sim::SimFlags {
            fast_build: true,
            ..Default::default()
        },
    )
}

/// [`verify_gate_level`] with other simulator flags.
#[allow(clippy::too_many_arguments)]
pub fn verify_gate_level_with(
    liberty: &crate::liberty::Liberty,
    cfg: &hwmodel::Resolved,
    built: &[crate::flow::UnitRtl],
    areas: &[UnitArea],
    sims: &[(crate::sim::Simulator, u64)],
    seed: u64,
    work: &Path,
    flags: crate::sim::SimFlags,
) -> Result<Vec<GateCheck>, Error> {
    let used = cells_used(
        areas
            .iter()
            .flat_map(|a| a.blocks.iter().map(|b| b.cost.netlist.text())),
        liberty,
    );
    let cells = cell_models(liberty, &used)?;
    let rtls = built
        .iter()
        .zip(areas)
        .map(|(u, a)| gate_level_rtl(&u.rtl, a, &cells))
        .collect::<Result<Vec<_>, _>>()?;
    // Every (unit, simulator) run is independent, and an Icarus run is one process of
    // minutes: two at a time, results and the first error in the order asked for.
    let jobs: Vec<(usize, crate::sim::Simulator, u64)> = (0..built.len())
        .flat_map(|k| sims.iter().map(move |&(s, n)| (k, s, n)))
        .collect();
    crate::parallel::each(&jobs, |_, &(k, s, count)| {
        let (u, a) = (&built[k], &areas[k]);
        let dir = work.join(format!("gates_{}_{}", a.unit, s.name()));
        let vec_dir = dir.join("vectors");
        let (layout, _) = hwmodel::vectors::write_set(cfg, a.unit, count, seed, &vec_dir, &|_| {})?;
        gate_run(cfg, &rtls[k], u, s, &vec_dir, layout.vectors, &dir, flags)
    })
    .into_iter()
    .collect()
}

/// A second run of one unit's netlist in `sim`, on the first `keep` vectors of the set in
/// `vec_dir` (one written by [`verify_gate_level_with`]). Icarus takes seconds a vector on
/// the larger mapped netlists, so a second opinion on another simulator's failure reads
/// only the vectors up to the first one that failed.
#[allow(clippy::too_many_arguments)]
pub fn verify_gate_level_prefix(
    liberty: &crate::liberty::Liberty,
    cfg: &hwmodel::Resolved,
    built: &crate::flow::UnitRtl,
    area: &UnitArea,
    sim: crate::sim::Simulator,
    vec_dir: &Path,
    keep: u64,
    work: &Path,
    flags: crate::sim::SimFlags,
) -> Result<GateCheck, Error> {
    let used = cells_used(area.blocks.iter().map(|b| b.cost.netlist.text()), liberty);
    let cells = cell_models(liberty, &used)?;
    let rtl = gate_level_rtl(&built.rtl, area, &cells)?;
    let dir = work.join(format!("gates_{}_{}_first{keep}", area.unit, sim.name()));
    let prefix_dir = dir.join("vectors");
    let mut kept = 0;
    for name in ["inputs.hex", "expected.hex"] {
        let (from, to) = (vec_dir.join(name), prefix_dir.join(name));
        let text = std::fs::read_to_string(&from).map_err(Error::io(&from))?;
        let lines: Vec<&str> = text
            .lines()
            .filter(|l| !l.trim().is_empty())
            .take(keep as usize)
            .collect();
        kept = lines.len() as u64;
        std::fs::create_dir_all(&prefix_dir).map_err(Error::io(&prefix_dir))?;
        hwmodel::outfile::write_atomic(&to, (lines.join("\n") + "\n").as_bytes())
            .map_err(Error::io(&to))?;
    }
    gate_run(cfg, &rtl, built, sim, &prefix_dir, kept, &dir, flags)
}

/// One simulation of a gate-level `rtl` on the first `vectors` of the set in `vec_dir`,
/// as the gate-level reading of [`crate::readings::check_readings`] (run in
/// `dir/gate_level/<simulator>`).
#[allow(clippy::too_many_arguments)]
fn gate_run(
    cfg: &hwmodel::Resolved,
    rtl: &Rtl,
    u: &crate::flow::UnitRtl,
    s: crate::sim::Simulator,
    vec_dir: &Path,
    vectors: u64,
    dir: &Path,
    flags: crate::sim::SimFlags,
) -> Result<GateCheck, Error> {
    use crate::readings::{check_readings, Reading, Subject, VectorSet};
    let unit = u.net.unit;
    // The ports' layout is the unit's; the count is the prefix's.
    let model = hwmodel::vectors::Model::new(cfg, unit);
    let layout = hwmodel::vectors::Layout::new(&model, 0, vectors, Vec::new());
    let subject = Subject {
        gate_rtl: Some(rtl),
        flags,
        ..u.subject(cfg, dir)
    };
    let set = VectorSet {
        dir: vec_dir,
        layout: &layout,
    };
    let c = check_readings(&subject, set, &[Reading::GateLevel(s)], 1)?.remove(0);
    let r = c.sim.expect("a simulator reading keeps its run");
    eprintln!(
        "{} {unit} gate-level in {}: {} passed, {} failed (build {:.1} s, run {:.1} s)",
        cfg.name,
        s.name(),
        r.passed,
        r.failed,
        r.build_secs,
        r.run_secs
    );
    Ok(GateCheck {
        unit,
        sim: s,
        vectors,
        failed: r.not_passed(vectors),
        first_mismatch: c.first,
        command: r.command,
    })
}

/// The register stages an equivalence check of `module` must unroll: none for a
/// combinational block, else the unit's latency, which bounds every block's.
pub fn stages_to_unroll(rtl: &Rtl, module: &str) -> u32 {
    let registered = rtl.closure(module).iter().any(|f| {
        rtl.module(&f.module)
            .is_some_and(|m| !m.registers.is_empty())
    });
    if registered {
        rtl.latency
    } else {
        0
    }
}

/// The number after `key` (`and =`, `lat =`) on the last line of ABC's `print_stats`
/// output that has it.
fn last_stat(text: &str, key: &str) -> Option<u64> {
    stats(text, key).last().copied()
}

/// The number after `key` on every line of ABC's output that has it, in order.
fn stats(text: &str, key: &str) -> Vec<u64> {
    text.lines()
        .filter_map(|l| {
            let i = l.find(key)?;
            l[i + key.len()..].split_whitespace().next()?.parse().ok()
        })
        .collect()
}

/// What a formal equivalence check of one block proved.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Equivalence {
    pub module: String,
    pub verdict: Verdict,
    /// Taken from the proof cache: an earlier run decided the same RTL against the same
    /// netlist with the same tools and scripts (`seconds` is that run's).
    pub cached: bool,
    /// How it was decided: `cec of two AIGs` or `miter unrolled N frames`.
    pub method: String,
    /// And-inverter graph nodes proved: both sides' for `cec`, the unrolled miter cone's
    /// otherwise.
    pub miter_nodes: u64,
    pub seconds: f64,
}

/// Prove a block's mapped netlist equal to its RTL.
///
/// The gold side is the RTL through `synth -flatten -noabc`, the generic netlist the area
/// flow hands ABC, so both sides' multipliers share their structure and SAT sweeping finds
/// the internal equivalences. What stays unproved is Yosys's own lowering of the RTL to
/// that generic netlist.
///
/// A combinational block (`latency` 0) is proved by ABC's `cec` on two AIGs, one per side.
/// The gold AIG is the one `synthesis` wrote of that generic netlist
/// ([`crate::synth::ModuleCost::generic_aig`]), so the proof does not lower the RTL a
/// second time. Yosys writes `synthesis`'s mapped netlist (cells read from the Liberty
/// functions) as the other, and `cec` matches inputs and outputs by name and decides them
/// by fraiging. This closes where a Yosys miter decided by `iprove` does not: the wide
/// config's classic normalizer (144,307 AIG nodes as one miter) stayed undecided after
/// 600 s that way and proves in about 5 minutes this way, and building the two AIGs costs
/// less than building the miter.
///
/// A block with register stages (`latency` > 0) is checked as an unrolled miter. Its data
/// registers have no reset, and synthesis may store a register inverted or fold one whose
/// input is constant, so the two sides have no common initial state to compare from (nor
/// registers that `cec` could pair by name). A block's registers only feed forward,
/// though: `latency` cycles after any state, its outputs are a function of the inputs of
/// those cycles alone. Yosys builds the miter (`miter -equiv -flatten`); ABC unrolls it
/// `latency + 2` frames and proves the last frame's output cone, which reaches no initial
/// state, combinationally with `iprove`: equal in every cycle once the pipeline has filled.
pub fn equivalence(
    rtl_files: &[RtlFile],
    module: &str,
    synthesis: &crate::synth::ModuleCost,
    liberty: &crate::liberty::Liberty,
    dir: &Path,
    latency: u32,
    opts: ProofOptions,
) -> Result<Equivalence, Error> {
    let limit = opts.limit;
    let (netlist, generic_aig) = (&synthesis.netlist, &synthesis.generic_aig[..]);
    let yosys = tools::find(Tool::Yosys)?;
    let abc = tools::find(Tool::YosysAbc)?;
    let gate_text = netlist.named("gate");
    let lib = std::fs::canonicalize(&liberty.map_path)
        .map_err(Error::read(&liberty.map_path))?
        .display()
        .to_string();
    let names: Vec<String> = rtl_files
        .iter()
        .map(|f| format!("{}.v", f.module))
        .collect();
    let files = names.join(" ");
    let gold_script = format!(
        "read_verilog {files}\n\
         synth -flatten -noabc -top {module}\n\
         opt_clean\n"
    );
    let gate_script = format!(
        "read_liberty -ignore_miss_func {lib}\n\
         read_verilog -noblackbox gate.v\n\
         hierarchy -top gate\n\
         flatten\n"
    );
    // ABC's script, with the time limit as a parameter: the verdicts kept in the cache
    // (proved or differs) do not depend on it.
    let abc_script = |limit: u64| {
        if latency == 0 {
            // `cec` takes a runtime limit of its own (`-T`, 20 s unless told) for its
            // fraiging; rather than depend on how ABC applies it, it gets the whole limit,
            // which the loop below enforces as well.
            format!(
                "read_aiger generic.aig; strash; print_stats; read_aiger gate.aig; strash; \
                 print_stats; cec -T {limit} generic.aig gate.aig"
            )
        } else {
            format!(
                "read_aiger miter.aig; strash; print_stats; frames -F {frames}; \
                 cone -O {last}; strash; print_stats; iprove",
                frames = latency + 2,
                last = latency + 1
            )
        }
    };
    let method = if latency == 0 {
        "cec of two AIGs".to_string()
    } else {
        format!("miter unrolled {} frames", latency + 2)
    };
    let key = proof_key(
        [&yosys, &abc],
        &[&gold_script, &gate_script, &abc_script(0)],
        &lib,
        rtl_files,
        &[gate_text.as_bytes(), generic_aig],
        liberty,
    );
    let store = crate::cache::Store::open("equiv", PROOF_ENTRIES);
    let reused = store.as_ref().filter(|_| opts.reuse_cached);
    if let Some(hit) = reused.and_then(|s| s.get(&key)).and_then(|e| {
        let text = std::fs::read_to_string(e.join(PROOF_FILE)).ok()?;
        serde_json::from_str::<CachedProof>(&text).ok()
    }) {
        return Ok(Equivalence {
            module: module.to_string(),
            verdict: hit.verdict,
            cached: true,
            method,
            miter_nodes: hit.miter_nodes,
            seconds: hit.seconds,
        });
    }
    // The inputs are written only for a proof that runs.
    std::fs::create_dir_all(dir).map_err(Error::write(dir))?;
    for f in rtl_files {
        let p = dir.join(format!("{}.v", f.module));
        hwmodel::outfile::write_atomic(&p, f.text.as_bytes()).map_err(Error::write(&p))?;
    }
    let gate = dir.join("gate.v");
    hwmodel::outfile::write_atomic(&gate, gate_text.as_bytes()).map_err(Error::write(&gate))?;
    let t = std::time::Instant::now();
    let write = |name: &str, text: &str| -> Result<(), Error> {
        let p = dir.join(name);
        hwmodel::outfile::write_atomic(&p, text.as_bytes()).map_err(Error::write(&p))
    };
    if latency == 0 {
        // The gold side as the synthesis wrote it; the mapped side to an AIG with its port
        // names.
        if generic_aig.is_empty() {
            return Err(Error::Proof(format!(
                "{module}: the synthesis wrote no generic netlist (generic.aig) to prove against"
            )));
        }
        let gold = dir.join("generic.aig");
        hwmodel::outfile::write_atomic(&gold, generic_aig).map_err(Error::write(&gold))?;
        write(
            "gate.ys",
            &format!("{gate_script}aigmap\nwrite_aiger -symbols gate.aig\n"),
        )?;
        tools::run(
            &yosys,
            &["-q", "-l", "gate.log", "-s", "gate.ys"],
            dir,
            "gate.out",
        )?;
    } else {
        write(
            "miter.ys",
            &format!(
                "{gold_script}rename {module} gold\n\
                 design -stash gold\n\
                 {gate_script}design -stash gate\n\
                 design -copy-from gold -as gold gold\n\
                 design -copy-from gate -as gate gate\n\
                 miter -equiv -flatten gold gate miter\n\
                 hierarchy -top miter\n\
                 flatten\n\
                 techmap\n\
                 opt -fast\n\
                 dffunmap\n\
                 aigmap\n\
                 write_aiger -zinit miter.aig\n"
            ),
        )?;
        tools::run(
            &yosys,
            &["-q", "-l", "miter.log", "-s", "miter.ys"],
            dir,
            "miter.out",
        )?;
    }
    let log = dir.join("abc.log");
    let out_file = std::fs::File::create(&log).map_err(Error::write(&log))?;
    let abc_script = abc_script(limit.as_secs().max(1));
    let mut child = std::process::Command::new(&abc.path)
        .args(["-c", &abc_script])
        .current_dir(dir)
        .stdout(out_file.try_clone().map_err(Error::io(&log))?)
        .stderr(out_file)
        .spawn()
        .map_err(|source| Error::Spawn {
            program: "yosys-abc",
            source,
        })?;
    let finished = loop {
        if child.try_wait().map_err(Error::io(&log))?.is_some() {
            break true;
        }
        if t.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            break false;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    let seconds = t.elapsed().as_secs_f64();
    let text = std::fs::read_to_string(&log).unwrap_or_default();
    let lower = text.to_lowercase();
    let verdict = if !finished {
        Verdict::Undecided
    } else if latency == 0 {
        // `cec`'s own verdict line; anything else (ports that do not pair up by name, an
        // unreadable AIG) is a failure of the check, not a verdict on the block.
        if lower.contains("networks are equivalent") {
            Verdict::Proved
        } else if lower.contains("networks are not equivalent") {
            Verdict::Differs
        } else if lower.contains("networks are undecided") {
            Verdict::Undecided
        } else {
            return Err(Error::Proof(format!(
                "{}: ABC `cec` gave no verdict on {module}:\n{}",
                log.display(),
                tools::tail(&text, 12)
            )));
        }
    } else if text.contains("UNSATISFIABLE") {
        Verdict::Proved
    } else if text.contains("SATISFIABLE") {
        Verdict::Differs
    } else {
        Verdict::Undecided
    };
    // The AIG as proved: both sides' nodes for `cec`, the unrolled cone of the miter
    // otherwise (the last statistics line).
    let miter_nodes = if latency == 0 {
        stats(&text, "and =").iter().rev().take(2).sum()
    } else {
        last_stat(&text, "and =").unwrap_or(0)
    };
    // An unrolled cone must hold no latch: one would mean it reached an initial state.
    if latency > 0 && verdict == Verdict::Proved {
        let cone_latches = last_stat(&text, "lat =");
        if cone_latches != Some(0) {
            return Err(Error::Proof(format!(
                "{}: the unrolled cone of {module} still holds latches ({cone_latches:?})",
                log.display()
            )));
        }
    }
    // A decided proof is kept; an undecided one is not, since more time may decide it.
    if verdict != Verdict::Undecided {
        if let Some(store) = &store {
            let entry = CachedProof {
                verdict,
                miter_nodes,
                seconds,
            };
            let _ = store.put(&key, |d| {
                std::fs::write(
                    d.join(PROOF_FILE),
                    serde_json::to_string_pretty(&entry).unwrap_or_default(),
                )?;
                std::fs::copy(&log, d.join("abc.log")).map(|_| ())
            });
        }
    }
    Ok(Equivalence {
        module: module.to_string(),
        verdict,
        cached: false,
        method,
        miter_nodes,
        seconds,
    })
}

/// How [`equivalence`] may spend its effort.
#[derive(Debug, Clone, Copy)]
pub struct ProofOptions {
    /// Undecided after this long.
    pub limit: std::time::Duration,
    /// Take a decided proof from the cache when one is kept for the same inputs. Off, the
    /// prover runs whatever the cache holds (and still stores what it decides): a check
    /// of the prover itself must not read its own earlier answer.
    pub reuse_cached: bool,
}

/// Decided proofs kept in the cache: a config's blocks many times over.
const PROOF_ENTRIES: usize = 400;
const PROOF_FILE: &str = "proof.json";

/// A decided proof as the cache keeps it, beside ABC's log.
#[derive(serde::Serialize, serde::Deserialize)]
struct CachedProof {
    verdict: Verdict,
    miter_nodes: u64,
    seconds: f64,
}

/// The proof cache's key: everything that decides a verdict. The tools (version and
/// path), the Yosys and ABC scripts (the library's path as `LIB`), the library's content,
/// the RTL sources, the mapped netlist (renamed `gate`, as proved) and the generic one's
/// AIG.
fn proof_key(
    tools: [&tools::Found; 2],
    scripts: &[&str],
    lib: &str,
    rtl_files: &[RtlFile],
    netlists: &[&[u8]],
    liberty: &crate::liberty::Liberty,
) -> String {
    let mut h = crate::cache::Fnv128::new();
    h.field(b"bumpmux equivalence 2");
    for t in tools {
        h.field(t.version.as_bytes());
        h.field(t.path.as_os_str().as_encoded_bytes());
    }
    for s in scripts {
        h.field(s.replace(lib, "LIB").as_bytes());
    }
    h.field(liberty.hash.as_bytes());
    for f in rtl_files {
        h.field(f.module.as_bytes());
        h.field(f.text.as_bytes());
    }
    for n in netlists {
        h.field(n);
    }
    h.key()
}

#[cfg(test)]
mod tests {
    /// ABC's statistics lines as `print_stats` writes them (with the colour codes it
    /// puts around the name): the last line that has the key counts.
    #[test]
    fn last_stat_reads_the_last_statistics_line() {
        let log = "\u{1b}[1;37mmiter                         :\u{1b}[0m i/o =  221/    1  lat =  137  and =  41722  lev =208\n\
                   \u{1b}[1;37mmiter_4_frames_po0_03         :\u{1b}[0m i/o =   84/    1  lat =    0  and =  41292  lev =389\n\
                   UNSATISFIABLE  Time =    18.57 sec\n";
        assert_eq!(super::last_stat(log, "and ="), Some(41292));
        assert_eq!(super::last_stat(log, "lat ="), Some(0));
        assert_eq!(super::last_stat("Error: no network", "and ="), None);
        assert_eq!(super::stats(log, "and ="), vec![41722, 41292]);
    }
}
