//! `bumpmux soak`: large-scale differential testing. Random valid configs (written as TOML
//! text, so the parser and validator are exercised too) go through every reading of the
//! datapath: the bit-true model, the compiled netlist reading, the emitted RTL in Verilator, and on a
//! subset Icarus Verilog and the synthesized gate-level netlist. Any disagreement is
//! reported with the command that reproduces it.

use crate::error::{Context, Result};
use eda::flow::{self, UnitRtl};
use eda::readings::{check_readings, Reading, Subject, VectorSet};
use eda::sim::{self, Simulator};
use hwmodel::random_config::random_valid;
use hwmodel::{vectors, Resolved};
use rand::SeedableRng;
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

pub struct SoakOpts {
    pub configs: u64,
    /// Index of the first config (configs are numbered; `--first k --configs 1` reruns one).
    pub first: u64,
    pub vectors: u64,
    pub seed: u64,
    pub jobs: usize,
    /// Icarus on every k-th config (0: never).
    pub icarus_every: u64,
    /// Synthesis plus gate-level Verilator on every k-th config (0: never).
    pub gate_every: u64,
    /// Also synthesize and run at gate level, for the texture filters, specular methods
    /// and normalizer methods that the gate-level set would otherwise miss, the configs of
    /// the soak (or of the next 200 of its stream) of least total analytic GE that have
    /// them.
    pub gate_cover: bool,
    /// Skip the simulators: model against the compiled netlist reading only.
    pub no_sim: bool,
    pub work: PathBuf,
    pub keep: bool,
    pub json: Option<PathBuf>,
    /// A fault planted before simulating, to show that a disagreement is caught and
    /// reported (tests/soak.rs).
    pub inject_fault: Option<Fault>,
    pub setup: crate::Setup,
}

/// The soak's Verilator builds: C++ at -O0, quicker to build for its short runs.
const FAST: sim::SimFlags = sim::SimFlags {
    x_seed: None,
    o3: false,
    const_bit_op_tree: false,
    sv2012: false,
    fast_build: true,
};

/// Vectors of a gate-level second opinion in Icarus when the failing run named no vector.
const SECOND_OPINION_VECTORS: u64 = 32;

/// A fault the soak can plant in each simulated unit, to check the checker.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// One expected output's lowest bit flipped.
    Expected,
    /// One operator of the RTL flipped: the first adder of the colour combine (or of the
    /// first block that has one) made an XOR, so the Verilog no longer computes the model.
    Rtl,
}

/// What one config went through.
#[derive(Debug, Default, Serialize)]
struct ConfigResult {
    index: u64,
    units: Vec<String>,
    interp_vectors: u64,
    verilator_vectors: u64,
    icarus_vectors: u64,
    gate_vectors: u64,
    gate_methods: Vec<String>,
    failures: Vec<String>,
    /// Units whose clock target split adders or multipliers across stages.
    split_units: u64,
}

/// The soak's totals; `bumpmux soak --json` writes this for the reliability report.
#[derive(Debug, Default, Serialize, serde::Deserialize)]
pub struct SoakSummary {
    pub seed: u64,
    pub first: u64,
    pub configs: u64,
    pub units: u64,
    pub vectors_per_config: u64,
    pub interp_vectors: u64,
    pub verilator_configs: u64,
    pub verilator_vectors: u64,
    pub icarus_configs: u64,
    pub icarus_vectors: u64,
    pub gate_configs: u64,
    pub gate_vectors: u64,
    /// The methods whose blocks were synthesized and run at gate level, and those the
    /// soak had no config for.
    pub gate_coverage: Vec<String>,
    pub gate_uncovered: Vec<String>,
    pub disagreements: Vec<String>,
    /// Units whose clock target split adders or multipliers across stages.
    #[serde(default)]
    pub split_units: u64,
    pub tools: Vec<String>,
    pub seconds: f64,
}

/// Config `k` of a soak with `seed`: its own random stream, so any one config can be
/// regenerated alone. A config whose `[pipeline]` clock target no unit can meet is
/// drawn again from the same stream.
pub fn soak_config(seed: u64, k: u64) -> (String, Resolved) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(k);
    loop {
        let (text, cfg) = random_valid(&mut rng, &format!("soak{k:05}"));
        let schedulable = cfg.units.iter().all(|&u| {
            ir::Netlist::build(&cfg, u).ok().is_some_and(|net| {
                // Soak runs on the built-in library.
                rtlgen::pipeline::schedule(&cfg, &net, &rtlgen::delay::Calibration::built_in())
                    .is_ok()
            })
        });
        if schedulable {
            return (text, cfg);
        }
    }
}

/// The unit config `k` simulates (they rotate through the config's units).
fn sim_unit(cfg: &Resolved, k: u64) -> hwmodel::Unit {
    cfg.units[(k as usize) % cfg.units.len()]
}

/// The methods a unit's gate-level run exercises.
fn methods(cfg: &Resolved, unit: hwmodel::Unit) -> Vec<String> {
    let mut m = vec![format!("normalizer {:?}", cfg.normalizer.method).to_lowercase()];
    if let Some(s) = &cfg.specular {
        m.push(format!("specular {:?}", s.method).to_lowercase());
    }
    if unit != hwmodel::Unit::Phong {
        m.push(format!("filter {:?}", cfg.texture.filter).to_lowercase());
    }
    m
}

/// Every method a gate-level run should cover.
const ALL_METHODS: [&str; 7] = [
    "filter nearest",
    "filter bilinear",
    "filter trilinear",
    "specular squaring",
    "specular logexp",
    "normalizer newton",
    "normalizer linear",
];

/// The configs to synthesize: every `gate_every`-th, plus with `gate_cover` the set of
/// configs of least total analytic GE (the cost of synthesizing and building them) that
/// brings every method the others miss. Returns the set and the methods no config in reach
/// has.
fn gate_plan(o: &SoakOpts) -> (std::collections::BTreeSet<u64>, Vec<String>) {
    let every: std::collections::BTreeSet<u64> = (o.first..o.first + o.configs)
        .filter(|k| o.gate_every > 0 && k.is_multiple_of(o.gate_every))
        .collect();
    if !o.gate_cover {
        return (every, Vec::new());
    }
    cheapest_cover(&cover_pool(o.seed, o.first, o.configs + 200), every)
}

/// A config of the cover's pool: its index, its methods and its unit's analytic GE.
type Candidate = (u64, Vec<String>, f64);

/// Configs `first..first + n` of `seed`'s stream as the cover sees them.
fn cover_pool(seed: u64, first: u64, n: u64) -> Vec<Candidate> {
    (first..first + n)
        .into_par_iter()
        .map(|k| {
            let (_, cfg) = soak_config(seed, k);
            let u = sim_unit(&cfg, k);
            // A config whose size the model cannot give is the last resort, not excluded.
            let ge = crate::unit_ge(&cfg, u).unwrap_or(f64::INFINITY).min(1e12);
            (k, methods(&cfg, u), ge)
        })
        .collect()
}

/// `set` plus the configs of `pool` of least total GE that bring every method in reach.
fn cheapest_cover(
    pool: &[Candidate],
    mut set: std::collections::BTreeSet<u64>,
) -> (std::collections::BTreeSet<u64>, Vec<String>) {
    let mask = |m: &[String]| -> usize {
        ALL_METHODS
            .iter()
            .enumerate()
            .filter(|(_, want)| m.iter().any(|x| x == *want))
            .fold(0, |acc, (i, _)| acc | 1 << i)
    };
    let candidates: Vec<(u64, usize, f64)> =
        pool.iter().map(|(k, m, ge)| (*k, mask(m), *ge)).collect();
    let start = candidates
        .iter()
        .filter(|(k, _, _)| set.contains(k))
        .fold(0, |acc, (_, m, _)| acc | m);
    let reach = candidates.iter().fold(start, |acc, (_, m, _)| acc | m);
    // Weighted set cover, exactly: the cheapest configs reaching each subset of the
    // methods (2^7 subsets). Ties keep the earlier configs, so the plan is deterministic.
    let mut best: Vec<Option<(f64, Vec<u64>)>> = vec![None; 1 << ALL_METHODS.len()];
    best[start] = Some((0.0, Vec::new()));
    for &(k, m, ge) in &candidates {
        for from in 0..best.len() {
            let Some((cost, picked)) = &best[from] else {
                continue;
            };
            let (to, cost) = (from | m, cost + ge);
            if to == from || best[to].as_ref().is_some_and(|(c, _)| cost >= *c) {
                continue;
            }
            let mut picked = picked.clone();
            picked.push(k);
            best[to] = Some((cost, picked));
        }
    }
    if let Some((_, picked)) = &best[reach] {
        set.extend(picked.iter().copied());
    }
    let missing = ALL_METHODS
        .iter()
        .enumerate()
        .filter(|(i, _)| reach & (1 << i) == 0)
        .map(|(_, m)| m.to_string())
        .collect();
    (set, missing)
}

fn reproduce(o: &SoakOpts, k: u64) -> String {
    format!(
        "bumpmux soak --seed {} --first {k} --configs 1 --vectors {} --icarus-every 1 --gate-every 1 --keep",
        o.seed, o.vectors
    )
}

/// Each of `readings` against the vector set (every vector): one failure line per
/// reading that disagrees, with its typed first mismatch.
fn check(
    u: &UnitRtl,
    cfg: &Resolved,
    vec_dir: &Path,
    layout: &vectors::Layout,
    work: &Path,
    readings: &[Reading],
) -> Result<Vec<(Reading, Option<String>)>> {
    let subject = Subject {
        // Each config's bubbles, idle data and reset point follow its seed, so that a
        // soak varies them and `--seed` replays them.
        stimulus: sim::Stimulus::from_seed(layout.seed),
        flags: FAST,
        ..u.subject(cfg, work)
    };
    let set = VectorSet {
        dir: vec_dir,
        layout,
    };
    Ok(check_readings(&subject, set, readings, 1)?
        .into_iter()
        .map(|c| {
            let first = c
                .first
                .as_ref()
                .map_or_else(|| "none".to_string(), |m| m.to_string());
            let failure = (!c.passed()).then(|| match (&c.sim, &c.first) {
                (Some(r), _) => format!(
                    "{}: {} passed, {} failed of {}; first mismatch: {first}\n    rerun the simulation: {}",
                    c.reading, r.passed, r.failed, layout.vectors, r.command
                ),
                (None, Some(m)) => format!("{} disagrees with the model at {m}", c.reading),
                (None, None) => format!(
                    "{} checked {} of {} vectors",
                    c.reading, c.agreed, c.compared
                ),
            });
            (c.reading, failure)
        })
        .collect())
}

/// Flip the lowest bit of the third expected output.
fn corrupt_expected(path: &Path) -> Result<()> {
    let text = std::fs::read_to_string(path)?;
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let l = lines
        .get_mut(2)
        .context("expected.hex has fewer than 3 vectors")?;
    let last = l.pop().context("empty line")?;
    let flipped = u8::from_str_radix(&last.to_string(), 16)? ^ 1;
    l.push(char::from_digit(flipped as u32, 16).context("hex digit")?);
    hwmodel::outfile::write_atomic(path, (lines.join("\n") + "\n").as_bytes())?;
    Ok(())
}

/// Turn the first `+` of the colour combine's RTL (else of the first block with one) into
/// `^`: the same widths, so the RTL still lints and builds, but not the model's sum.
fn flip_an_adder(rtl: &mut rtlgen::verilog::Rtl) -> Result<()> {
    let adder = |t: &str| {
        t.lines()
            .find(|l| l.trim_start().starts_with("v_") && l.contains(" + "))
            .map(str::to_string)
    };
    let (k, line) = rtl
        .files
        .iter()
        .enumerate()
        .filter(|(_, f)| f.module.ends_with("_combine"))
        .chain(rtl.files.iter().enumerate())
        .find_map(|(k, f)| adder(&f.text).map(|l| (k, l)))
        .context("no adder in the RTL to flip")?;
    let f = &mut rtl.files[k];
    f.text = f.text.replacen(&line, &line.replacen(" + ", " ^ ", 1), 1);
    Ok(())
}

fn soak_one(o: &SoakOpts, k: u64, gate: bool) -> ConfigResult {
    let mut res = ConfigResult {
        index: k,
        ..Default::default()
    };
    let dir = o.work.join(format!("{k:05}"));
    let outcome = (|| -> Result<()> {
        let (text, cfg) = soak_config(o.seed, k);
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        hwmodel::outfile::write_atomic(&dir.join("config.toml"), text.as_bytes())
            .with_context(|| format!("writing {}", dir.display()))?;
        let sim_unit = sim_unit(&cfg, k);
        for &unit in &cfg.units {
            res.units.push(unit.name().to_string());
            let u = flow::build(&cfg, unit)?;
            res.split_units += u.rtl.schedule.splits.any() as u64;
            let vec_dir = dir.join(unit.name()).join("vectors");
            let (layout, _) = vectors::write_set(&cfg, unit, o.vectors, o.seed, &vec_dir, &|_| {})?;
            let compiled = check(&u, &cfg, &vec_dir, &layout, &dir, &[Reading::Compiled])?;
            if let Some(f) = compiled.into_iter().find_map(|(_, f)| f) {
                res.failures.push(format!("{unit}: {f}"));
                continue;
            }
            res.interp_vectors += layout.vectors;
            if o.no_sim || unit != sim_unit {
                continue;
            }
            let w = dir.join(unit.name());
            let mut u = u;
            match o.inject_fault {
                Some(Fault::Expected) => corrupt_expected(&vec_dir.join("expected.hex"))?,
                Some(Fault::Rtl) => flip_an_adder(&mut u.rtl)?,
                None => {}
            }
            sim::lint(&u.rtl, &w.join("lint")).with_context(|| format!("{unit}: lint"))?;
            let mut sims = vec![Reading::Rtl(Simulator::Verilator)];
            if o.icarus_every > 0 && k.is_multiple_of(o.icarus_every) {
                sims.push(Reading::Rtl(Simulator::Icarus));
            }
            // One reading at a time: a simulator that cannot run keeps the lines of those
            // before it.
            for r in sims {
                let (r, failure) = check(&u, &cfg, &vec_dir, &layout, &w, &[r])?.remove(0);
                match failure {
                    Some(f) => res.failures.push(format!("{unit}: {f}")),
                    None if r == Reading::Rtl(Simulator::Verilator) => {
                        res.verilator_vectors += layout.vectors
                    }
                    None => res.icarus_vectors += layout.vectors,
                }
            }
            if gate {
                let lib = &o.setup.liberty;
                let areas = eda::area::units_area(&[&u], lib, &w.join("synth"))?;
                let checks = eda::gates::verify_gate_level_with(
                    lib,
                    &cfg,
                    std::slice::from_ref(&u),
                    &areas,
                    &[(Simulator::Verilator, o.vectors)],
                    o.seed,
                    &w,
                    FAST,
                )?;
                for c in checks {
                    if c.failed > 0 {
                        // Verilator 5.006 has mis-simulated correct netlists in three of its
                        // passes (docs/verification.md), so the same netlist goes through
                        // Icarus too, on the vectors up to Verilator's first failure (Icarus
                        // is slow on netlists): the verdict stays a disagreement either way,
                        // and the line says whose it most likely is.
                        let keep = c
                            .first_failing_vector()
                            .map_or(SECOND_OPINION_VECTORS, |k| k + 1)
                            .min(c.vectors);
                        let icarus = eda::gates::verify_gate_level_prefix(
                            lib,
                            &cfg,
                            &u,
                            &areas[0],
                            Simulator::Icarus,
                            &w.join(format!("gates_{unit}_verilator")).join("vectors"),
                            keep,
                            &w,
                            FAST,
                        );
                        let second = match icarus {
                            Ok(i) if i.failed == 0 => format!(
                                "the same netlist passes its first {} vectors in Icarus, Verilator's first failure included: most likely a Verilator defect (docs/verification.md lists the ones met so far)",
                                i.vectors
                            ),
                            Ok(i) => format!(
                                "the same netlist in Icarus: {} of its first {} vectors wrong too: the netlist is wrong",
                                i.failed, i.vectors
                            ),
                            Err(e) => format!("the same netlist in Icarus: {e}"),
                        };
                        res.failures.push(format!(
                            "{unit}: gate-level netlist in {}: {} of {} vectors wrong; first: {}\n    rerun: {}\n    {second}",
                            c.sim.name(),
                            c.failed,
                            c.vectors,
                            c.first_mismatch.as_ref().map_or_else(|| "none".into(), |m| m.to_string()),
                            c.command
                        ));
                    } else {
                        res.gate_vectors += c.vectors;
                        res.gate_methods = methods(&cfg, unit);
                    }
                }
            }
        }
        Ok(())
    })();
    if let Err(e) = outcome {
        res.failures.push(e.chain());
    }
    if !res.failures.is_empty() {
        let head = format!(
            "config {k} (work directory kept: {}; config {}/config.toml)\n    reproduce: {}",
            dir.display(),
            dir.display(),
            reproduce(o, k)
        );
        res.failures = res
            .failures
            .iter()
            .map(|f| format!("{head}\n    {f}"))
            .collect();
    } else if !o.keep {
        let _ = std::fs::remove_dir_all(&dir);
    }
    res
}

pub fn run(o: &SoakOpts) -> Result<SoakSummary> {
    if o.configs == 0 {
        crate::error::bail!("--configs must be at least 1");
    }
    let mut tools = Vec::new();
    if !o.no_sim {
        use eda::tools::{find, Tool};
        let mut need = vec![Tool::Verilator];
        if o.icarus_every > 0 {
            need.extend([Tool::Iverilog, Tool::Vvp]);
        }
        if o.gate_every > 0 || o.gate_cover {
            need.push(Tool::Yosys);
        }
        for t in need {
            let f = find(t)?;
            tools.push(format!("{}: {}", t.program(), f.version));
        }
    }
    let start = Instant::now();
    let pb = indicatif::ProgressBar::new(o.configs);
    // Unattended runs (a log file, a batch job) get a line per 5% instead of a bar.
    let tty = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let done = std::sync::atomic::AtomicU64::new(0);
    pb.set_style(
        indicatif::ProgressStyle::with_template(
            "soak [{bar:40}] {pos}/{len} configs, {msg} ({elapsed}, eta {eta})",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    pb.set_message("0 disagreements");
    let failures = Mutex::new(0usize);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(o.jobs.max(1))
        .build()
        .context("starting the worker threads")?;
    let (gate_set, uncovered) = gate_plan(o);
    // Configs past the soak's range that the method coverage brought in.
    let extra: Vec<u64> = gate_set
        .iter()
        .copied()
        .filter(|&k| k >= o.first + o.configs)
        .collect();
    let all: Vec<u64> = (o.first..o.first + o.configs)
        .chain(extra.iter().copied())
        .collect();
    let total = all.len() as u64;
    pb.set_length(total);
    let results: Vec<ConfigResult> = pool.install(|| {
        all.par_iter()
            .map(|&k| {
                let r = soak_one(o, k, gate_set.contains(&k));
                if !r.failures.is_empty() {
                    let mut n = failures.lock().expect("count");
                    *n += r.failures.len();
                    pb.set_message(format!("{n} disagreements"));
                    pb.suspend(|| {
                        for f in &r.failures {
                            eprintln!("DISAGREEMENT: {f}");
                        }
                    });
                }
                pb.inc(1);
                let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                if !tty && (n * 20 / total) != ((n - 1) * 20 / total) {
                    let t = start.elapsed().as_secs_f64();
                    eprintln!(
                        "soak: {n}/{total} configs, {} disagreements, {:.0} s, eta {:.0} s",
                        failures.lock().expect("count"),
                        t,
                        t / n as f64 * (total - n) as f64
                    );
                }
                r
            })
            .collect()
    });
    pb.finish_and_clear();
    let mut s = SoakSummary {
        seed: o.seed,
        first: o.first,
        configs: total,
        vectors_per_config: o.vectors,
        gate_uncovered: uncovered,
        tools,
        ..Default::default()
    };
    for r in &results {
        s.units += r.units.len() as u64;
        s.interp_vectors += r.interp_vectors;
        s.verilator_vectors += r.verilator_vectors;
        s.verilator_configs += (r.verilator_vectors > 0) as u64;
        s.icarus_vectors += r.icarus_vectors;
        s.icarus_configs += (r.icarus_vectors > 0) as u64;
        s.gate_vectors += r.gate_vectors;
        s.gate_configs += (r.gate_vectors > 0) as u64;
        for m in &r.gate_methods {
            if !s.gate_coverage.contains(m) {
                s.gate_coverage.push(m.clone());
            }
        }
        s.disagreements.extend(r.failures.iter().cloned());
        s.split_units += r.split_units;
    }
    s.seconds = start.elapsed().as_secs_f64();
    if let Some(p) = &o.json {
        let text = serde_json::to_string_pretty(&s)? + "\n";
        hwmodel::outfile::write_atomic(p, text.as_bytes())
            .with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(s)
}

/// The summary as text.
pub fn summary_text(s: &SoakSummary) -> String {
    let mut t = format!(
        "soak: {} configs (seed {}, configs {}..{}), {} units, {} vectors per unit, {:.0} s\n",
        s.configs,
        s.seed,
        s.first,
        s.first + s.configs,
        s.units,
        s.vectors_per_config,
        s.seconds
    );
    for tool in &s.tools {
        t += &format!("  {tool}\n");
    }
    t += &format!(
        "  model vs compiled netlist reading: {} vectors over {} units ({} with adders or multipliers split across stages)\n  verilator: {} vectors over {} configs\n  icarus: {} vectors over {} configs\n  gate-level netlist (verilator): {} vectors over {} configs\n  disagreements: {}\n",
        s.interp_vectors,
        s.units,
        s.split_units,
        s.verilator_vectors,
        s.verilator_configs,
        s.icarus_vectors,
        s.icarus_configs,
        s.gate_vectors,
        s.gate_configs,
        s.disagreements.len()
    );
    if !s.gate_coverage.is_empty() {
        let mut c = s.gate_coverage.clone();
        c.sort();
        t += &format!("  methods run at gate level: {}\n", c.join(", "));
    }
    if !s.gate_uncovered.is_empty() {
        t += &format!(
            "  methods no config of the soak had: {}\n",
            s.gate_uncovered.join(", ")
        );
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cover brings every method in reach, no config of it is spare, and it costs no
    /// more than taking the smallest config for each missing method in turn (the rule it
    /// replaced, which took five configs where three do).
    #[test]
    fn the_gate_cover_is_complete_minimal_and_no_dearer_than_greedy() {
        let seed = 20261214;
        // Every config in the cover's reach of an 8-config soak.
        let pool = cover_pool(seed, 0, 208);
        let (set, missing) = cheapest_cover(&pool, Default::default());
        assert!(missing.is_empty(), "seed {seed}: {missing:?}");
        let of = |ks: &[u64]| -> std::collections::BTreeSet<&str> {
            ks.iter()
                .flat_map(|&k| pool[k as usize].1.iter().map(String::as_str))
                .collect()
        };
        let cost = |ks: &[u64]| ks.iter().map(|&k| pool[k as usize].2).sum::<f64>();
        let picked: Vec<u64> = set.iter().copied().collect();
        for want in ALL_METHODS {
            assert!(
                of(&picked).contains(want),
                "seed {seed}: {want} not covered"
            );
        }
        for &k in &picked {
            let rest: Vec<u64> = picked.iter().copied().filter(|&j| j != k).collect();
            assert!(
                ALL_METHODS.iter().any(|m| !of(&rest).contains(*m)),
                "seed {seed}: config {k} is spare in {picked:?}"
            );
        }
        let mut greedy: Vec<u64> = Vec::new();
        for want in ALL_METHODS {
            if of(&greedy).contains(want) {
                continue;
            }
            let k = (0..pool.len())
                .filter(|&k| pool[k].1.iter().any(|x| x == want))
                .min_by(|&a, &b| pool[a].2.total_cmp(&pool[b].2))
                .unwrap();
            greedy.push(k as u64);
        }
        eprintln!(
            "seed {seed}: cover {picked:?} ({:.0} GE), greedy {greedy:?} ({:.0} GE)",
            cost(&picked),
            cost(&greedy)
        );
        assert!(
            cost(&picked) <= cost(&greedy) + 1e-6,
            "seed {seed}: cover {picked:?} dearer than greedy {greedy:?}"
        );
    }
}
