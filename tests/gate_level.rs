//! Gate-level re-verification: every block of every unit is synthesized by Yosys to the
//! shipped library, the mapped netlists replace the RTL blocks, and the same bit-true
//! vectors run through Icarus Verilog (with cell models read from the Liberty functions)
//! and Verilator. The minimal config runs here (Icarus simulates a default-config netlist
//! at about 3 vectors/s); `bumpmux area --report` re-verifies the default config. Formal equivalence of RTL and netlist is proved for the normal mux at
//! every shipped config and for the default config's normalizer and dot, and a netlist
//! with one gate changed must fail that proof.
//!
//! Under CI=true a missing tool fails these tests; elsewhere they are skipped.

use eda::area;
use eda::flow::build;
use eda::gates::{self, Verdict};
use eda::sim::Simulator;
use eda::synth;
use eda::tools::{self, Tool};
use hwmodel::{config, Resolved, Unit};
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn tools_here() -> bool {
    for t in [
        Tool::Iverilog,
        Tool::Vvp,
        Tool::Verilator,
        Tool::Yosys,
        Tool::YosysAbc,
    ] {
        if let Err(e) = tools::find(t) {
            if std::env::var("CI").is_ok_and(|v| v == "true") {
                panic!("CI=true and a tool is missing: {e}");
            }
            eprintln!("SKIPPED (not under CI): {e}");
            return false;
        }
    }
    true
}

fn load(name: &str) -> Resolved {
    config::load(&root().join(format!("configs/{name}.toml"))).unwrap()
}

/// Synthesize every unit of `cfg`, then run `icarus` and `verilator` vectors through
/// the gate-level netlists. Returns the first failure, if any.
fn gate_level(cfg: &Resolved, units: &[Unit], icarus: u64, verilator: u64) {
    let work = tempfile::tempdir().unwrap();
    let built: Vec<_> = units.iter().map(|&u| build(cfg, u).unwrap()).collect();
    let refs: Vec<_> = built.iter().collect();
    let lib = eda::liberty::built_in().unwrap();
    let areas = area::units_area(&refs, &lib, &work.path().join("synth")).unwrap();
    let sims = [
        (Simulator::Icarus, icarus),
        (Simulator::Verilator, verilator),
    ];
    // Verilator's C++ at -O0: the mapped netlists' C++ builds in much less time, and the
    // run is still seconds at these counts. It changes no simulated value.
    let flags = eda::sim::SimFlags {
        fast_build: true,
        ..Default::default()
    };
    let checks =
        gates::verify_gate_level_with(&lib, cfg, &built, &areas, &sims, 23, work.path(), flags)
            .unwrap();
    assert_eq!(
        checks.len(),
        2 * units.len(),
        "every unit in two simulators"
    );
    for c in checks {
        assert_eq!(
            c.failed,
            0,
            "{} {} gate-level netlist in {}: first mismatch: {}\nreproduce: {}",
            cfg.name,
            c.unit,
            c.sim.name(),
            c.first_mismatch
                .as_ref()
                .map_or_else(|| "none".into(), |m| m.to_string()),
            c.command
        );
        assert!(
            c.vectors
                > if c.sim == Simulator::Icarus {
                    icarus
                } else {
                    verilator
                }
        );
    }
}

#[test]
fn minimal_netlists_pass_the_model_vectors() {
    if !tools_here() {
        return;
    }
    // Icarus simulates a mapped netlist at about two vectors a second (the classic one:
    // 0.45 s a vector), so it checks the extremes and 30 random vectors of each netlist as
    // a second opinion, and Verilator all 100,000.
    gate_level(&load("minimal"), &Unit::ALL, 30, 100_000);
}

/// The minimal config pipelined for a clock target: the mapped netlists hold the
/// registers inside the blocks (DFF cells), and the testbench's bubbles and mid-stream
/// reset run through them.
#[test]
fn pipelined_minimal_netlists_pass_the_model_vectors() {
    if !tools_here() {
        return;
    }
    let text = std::fs::read_to_string(root().join("configs/minimal.toml"))
        .unwrap()
        .replace("# clock_ps = 3500", "clock_ps = 1200");
    let cfg = config::parse(&text, "minimal_pipelined", "minimal_pipelined").unwrap();
    for u in Unit::ALL {
        assert!(build(&cfg, u).unwrap().rtl.latency >= 2, "{u}");
    }
    gate_level(&cfg, &Unit::ALL, 20, 5_000);
}

/// Adders and multipliers split across stages (minimal at 550 ps, faster than its
/// multipliers allow unsplit): the mapped netlist of the low parts, carries and partial
/// products, registered between stages, holds the model's vectors.
#[test]
fn split_operator_netlists_pass_the_model_vectors() {
    if !tools_here() {
        return;
    }
    let text = std::fs::read_to_string(root().join("configs/minimal.toml"))
        .unwrap()
        .replace("# clock_ps = 3500", "clock_ps = 550");
    let cfg = config::parse(&text, "minimal_split", "minimal_split").unwrap();
    let u = build(&cfg, Unit::Phong).unwrap();
    let s = &u.rtl.schedule.splits;
    assert!(s.adders > 0 && s.multipliers > 0, "{s:?}");
    gate_level(&cfg, &[Unit::Phong], 10, 3_000);
}

/// The paper's architecture (`texel = "filtered"`: the texture unit filters, the unit
/// takes the filtered value) at gate level, pipelined: the proposed unit with the normal
/// mux fed straight from a port. Both units are checked to hold no texture filter; the
/// classic unit's filtered gradient port runs in both simulators at RTL
/// (`tests/rtl_cross.rs`), and its blocks at gate level in the raw form above.
#[test]
fn filtered_texel_netlists_pass_the_model_vectors() {
    if !tools_here() {
        return;
    }
    let text = std::fs::read_to_string(root().join("configs/minimal.toml"))
        .unwrap()
        .replace("# clock_ps = 3500", "clock_ps = 1200")
        .replacen("[features]\n", "[features]\ntexel = \"filtered\"\n", 1);
    let cfg = config::parse(&text, "minimal_filtered", "minimal_filtered").unwrap();
    assert_eq!(cfg.texture.form, config::TexelForm::Filtered);
    for u in [Unit::Proposed, Unit::Classic] {
        let b = build(&cfg, u).unwrap();
        assert!(b.rtl.latency >= 2, "{u}");
        assert!(
            b.rtl.module(&format!("{u}_texture_filter")).is_none(),
            "{u}: a filtered unit has no texture filter"
        );
    }
    gate_level(&cfg, &[Unit::Proposed], 20, 5_000);
}

/// Why every Verilator run passes `-fno-const-bit-op-tree`: Verilator 5.006's bit-op-tree
/// constant folding mis-simulates the mapped minimal classic netlist (XOR and adder trees of
/// cells; phong's and proposed's happen to pass), while the same netlist with the option
/// passes. The folding needs the gate pass on to go wrong here (with `-fno-gate` this
/// netlist passes with folding on), and the gate pass is on in every run. On another
/// Verilator version the test asks that the netlist pass either way, which says the
/// workaround can go.
#[test]
fn verilator_bit_op_tree_folding_breaks_mapped_netlists() {
    if !tools_here() {
        return;
    }
    let on = eda::sim::SimFlags {
        const_bit_op_tree: true,
        ..Default::default()
    };
    workaround_is_needed(&load("minimal"), Unit::Classic, "bit-op-tree folding", on);
}

/// Three mapped netlists that Verilator 5.006 once mis-simulated while Icarus passed
/// them, all for one cause: Yosys wrote a vector assigned from itself, which Verilator took
/// for a combinational loop. Synthesis now writes one wire per bit (`splitnets`), so each
/// passes with every Verilator pass on and shows Verilator no loop.
const SPLIT_NET_NETLISTS: [&str; 3] = [
    // A trilinear proposed unit that `bumpmux soak --seed 47347357` drew (config 153):
    // the DFG optimizer got 769 of 1,029 vectors wrong, and ABC proved every block of it
    // equal to its RTL; `-fno-dfg` cured it then.
    "verilator_dfg_netlist",
    // A pipelined bilinear proposed unit that `bumpmux soak --seed 2670355818` drew
    // (config 194): the gate pass got 622 of 1,029 vectors wrong (its second normalizer's
    // netlist was the trigger); `-fno-gate` cured it then.
    "verilator_gate_netlist",
    // A pipelined bilinear proposed unit that `bumpmux soak --seed 1320056702` drew
    // (config 76): ABC merged equal bits of its normalizers' reciprocal-square-root ROM
    // word, Verilator saw a loop (UNOPTFLAT) and got 4 of 1,029 vectors wrong with every
    // workaround flag on.
    "verilator_unoptflat_netlist",
];

/// The pinned netlists a run checks: `BUMPMUX_SPLIT_NETS` (`all`, or a comma list of
/// names), else one drawn from the run's seed. Each is a synthesis and a Verilator build
/// of a whole pipelined unit (30 s to 100 s), so a CI run checks one, another as the seed
/// changes (drawn apart from the closure test's unit), and `scripts/gen-reports.sh timing`
/// checks all three.
fn split_net_netlists() -> Vec<&'static str> {
    match std::env::var("BUMPMUX_SPLIT_NETS").ok().as_deref() {
        None | Some("") => {
            let seed = eda::sim::env_seed().unwrap_or(0);
            vec![SPLIT_NET_NETLISTS[((seed / 3) % 3) as usize]]
        }
        Some("all") => SPLIT_NET_NETLISTS.to_vec(),
        Some(list) => list
            .split(',')
            .map(|n| {
                *SPLIT_NET_NETLISTS
                    .iter()
                    .find(|k| **k == n.trim())
                    .unwrap_or_else(|| {
                        panic!("BUMPMUX_SPLIT_NETS: no pinned netlist `{n}`; there are {SPLIT_NET_NETLISTS:?}")
                    })
            })
            .collect(),
    }
}

#[test]
fn pinned_split_net_netlists_pass_with_every_verilator_pass_on() {
    if !tools_here() {
        return;
    }
    for data in split_net_netlists() {
        eprintln!(
            "{data} (BUMPMUX_SEED={}; BUMPMUX_SPLIT_NETS=all checks every one)",
            std::env::var("BUMPMUX_SEED").unwrap_or_default()
        );
        passes_with_no_loop(data);
    }
}

/// The proposed unit of `tests/data/{data}.toml`: its mapped netlist passes 2,000 vectors
/// in Verilator with the default flags (every pass on but bit-op-tree folding), and
/// Verilator's lint of the very files it simulated (netlists, cell models, top) finds no
/// combinational loop (UNOPTFLAT) in them.
fn passes_with_no_loop(data: &str) {
    let cfg = config::load(&root().join(format!("tests/data/{data}.toml"))).unwrap();
    let work = tempfile::tempdir().unwrap();
    let (lib, built, areas) = synthesized(&cfg, Unit::Proposed, work.path());
    let flags = eda::sim::SimFlags::default();
    let check = verilator_gate_run(&lib, &cfg, &built, &areas, flags, work.path());
    assert_eq!(
        check.failed, 0,
        "{} with {flags:?}: first mismatch {:?}\nreproduce: {}",
        cfg.name, check.first_mismatch, check.command
    );
    let dir = work
        .path()
        .join("gates_proposed_verilator/gate_level/verilator");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "v"))
        .collect();
    files.sort();
    assert!(files.len() > 2, "no netlists in {}", dir.display());
    let verilator = tools::find(Tool::Verilator).unwrap();
    let out = std::process::Command::new(&verilator.path)
        .args(["--lint-only", "-Wno-fatal", "--top-module", "proposed"])
        .args(&files)
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&out.stderr);
    let loops: Vec<&str> = log.lines().filter(|l| l.contains("UNOPTFLAT")).collect();
    assert!(
        loops.is_empty(),
        "{}: Verilator sees a combinational loop in a mapped netlist:\n{}",
        cfg.name,
        loops.join("\n")
    );
}

/// `unit` of `cfg` built and synthesized per block to the built-in library, under `work`.
fn synthesized(
    cfg: &Resolved,
    unit: Unit,
    work: &std::path::Path,
) -> (
    eda::liberty::Liberty,
    Vec<eda::flow::UnitRtl>,
    Vec<area::UnitArea>,
) {
    let built = vec![build(cfg, unit).unwrap()];
    let refs: Vec<_> = built.iter().collect();
    let lib = eda::liberty::built_in().unwrap();
    let areas = area::units_area(&refs, &lib, &work.join("synth")).unwrap();
    (lib, built, areas)
}

/// 2,000 vectors (seed 23) through the one unit's mapped netlist in Verilator with `flags`,
/// its C++ at -O0: quicker to build, and it changes no simulated value.
fn verilator_gate_run(
    lib: &eda::liberty::Liberty,
    cfg: &Resolved,
    built: &[eda::flow::UnitRtl],
    areas: &[area::UnitArea],
    flags: eda::sim::SimFlags,
    work: &std::path::Path,
) -> gates::GateCheck {
    let flags = eda::sim::SimFlags {
        fast_build: true,
        ..flags
    };
    gates::verify_gate_level_with(
        lib,
        cfg,
        built,
        areas,
        &[(Simulator::Verilator, 2000)],
        23,
        work,
        flags,
    )
    .unwrap()
    .remove(0)
}

/// The unit's netlist passes 2,000 vectors in Verilator with the default flags, and fails
/// some with `on` (a workaround turned off) on Verilator 5.006; on another version, it
/// must pass either way, which says the workaround can go.
fn workaround_is_needed(cfg: &Resolved, unit: Unit, what: &str, on: eda::sim::SimFlags) {
    let work = tempfile::tempdir().unwrap();
    let (lib, built, areas) = synthesized(cfg, unit, work.path());
    let run = |flags: eda::sim::SimFlags, dir: &str| {
        let check = verilator_gate_run(&lib, cfg, &built, &areas, flags, &work.path().join(dir));
        eprintln!("{what} {dir}: {} of {} wrong", check.failed, check.vectors);
        check.failed
    };
    let version = tools::find(Tool::Verilator).unwrap().version;
    assert_eq!(run(Default::default(), "off"), 0, "the workarounds hold");
    let wrong = run(on, "on");
    if version.contains("5.006") {
        assert!(wrong > 0, "{version}: {what} no longer breaks the netlist");
    } else {
        assert_eq!(
            wrong, 0,
            "{version} still mis-simulates the netlist with {what}"
        );
    }
}

/// A real gate-level bug: the first two-input gate becomes its complement (NAND2 into
/// AND2, XOR2 into XNOR2, ...), or, in a netlist of muxes only, the first MUX2 has its
/// data inputs swapped.
fn inject_bug(netlist: &str) -> String {
    const SWAP: [(&str, &str); 6] = [
        ("NAND2 ", "AND2 "),
        ("AND2 ", "NAND2 "),
        ("NOR2 ", "OR2 "),
        ("OR2 ", "NOR2 "),
        ("XOR2 ", "XNOR2 "),
        ("XNOR2 ", "XOR2 "),
    ];
    let lines: Vec<&str> = netlist.lines().collect();
    let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    for (k, l) in lines.iter().enumerate() {
        let t = l.trim_start();
        if let Some((from, to)) = SWAP.iter().find(|(f, _)| t.starts_with(f)) {
            out[k] = l.replacen(from, to, 1);
            return out.join("\n") + "\n";
        }
    }
    let k = lines
        .iter()
        .position(|l| l.trim_start().starts_with("MUX2 "))
        .expect("the netlist has a two-input gate or a MUX2 to change");
    for line in out.iter_mut().skip(k + 1).take(4) {
        if line.contains(".A(") {
            *line = line.replacen(".A(", ".B(", 1);
        } else if line.contains(".B(") {
            *line = line.replacen(".B(", ".A(", 1);
        }
    }
    out.join("\n") + "\n"
}

/// Formal equivalence of a block's RTL and its mapped netlist, and a netlist with one gate
/// changed must be told apart.
fn prove(cfg: &str, kind: &str, limit_s: u64) {
    let work = tempfile::tempdir().unwrap();
    let lib = eda::liberty::built_in().unwrap();
    let u = build(&load(cfg), Unit::Proposed).unwrap();
    let module = format!("proposed_{kind}");
    let files = synth::closure(&u.rtl, &module);
    let cost = synth::synthesize(&files, &module, &lib, &work.path().join("synth")).unwrap();
    // Fresh proofs: this checks the prover, so it must not read its own earlier answers.
    let limit = gates::ProofOptions {
        limit: std::time::Duration::from_secs(limit_s),
        reuse_cached: false,
    };
    let e = gates::equivalence(
        &files,
        &module,
        &cost,
        &lib,
        &work.path().join("eq"),
        gates::stages_to_unroll(&u.rtl, &module),
        limit,
    )
    .unwrap();
    eprintln!(
        "{cfg} {module}: {:?} by {} ({} AIG nodes) in {:.1} s",
        e.verdict, e.method, e.miter_nodes, e.seconds
    );
    assert_eq!(
        e.verdict,
        Verdict::Proved,
        "{cfg} {module}: RTL and netlist not proved equal"
    );
    let bad = gates::equivalence(
        &files,
        &module,
        &synth::ModuleCost {
            netlist: synth::MappedNetlist::new(inject_bug(cost.netlist.text()), &module).unwrap(),
            ..cost.clone()
        },
        &lib,
        &work.path().join("bug"),
        gates::stages_to_unroll(&u.rtl, &module),
        limit,
    )
    .unwrap();
    eprintln!(
        "{cfg} {module} with one gate changed: {:?} in {:.1} s",
        bad.verdict, bad.seconds
    );
    assert_eq!(
        bad.verdict,
        Verdict::Differs,
        "{cfg} {module}: a netlist with one gate changed was not told apart"
    );
    // A port that does not pair up with the RTL's is a failed check that names it, not a
    // verdict on the block.
    let text = cost.netlist.text();
    let header = &text[text.find(&format!("module {module}(")).unwrap()..];
    let first = header[header.find('(').unwrap() + 1..]
        .split([',', ')'])
        .next()
        .unwrap()
        .trim()
        .to_string();
    // (A block with register stages is a Yosys miter, which pairs ports itself.)
    if gates::stages_to_unroll(&u.rtl, &module) == 0 {
        let renamed =
            synth::MappedNetlist::new(rename_word(text, &first, "renamed_port"), &module).unwrap();
        let msg = gates::equivalence(
            &files,
            &module,
            &synth::ModuleCost {
                netlist: renamed,
                ..cost.clone()
            },
            &lib,
            &work.path().join("renamed"),
            0,
            limit,
        )
        .expect_err("a netlist with a renamed port gave a verdict")
        .to_string();
        assert!(
            msg.contains("no verdict") && msg.contains(&first),
            "{cfg} {module}: the error does not name the unpaired port `{first}`: {msg}"
        );
    }
}

/// `text` with every whole-identifier occurrence of `word` replaced.
fn rename_word(text: &str, word: &str, to: &str) -> String {
    let ident = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '$';
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(k) = rest.find(word) {
        let before = rest[..k].chars().last().or(out.chars().last());
        let after = rest[k + word.len()..].chars().next();
        out.push_str(&rest[..k]);
        if before.is_some_and(ident) || after.is_some_and(ident) {
            out.push_str(word);
        } else {
            out.push_str(to);
        }
        rest = &rest[k + word.len()..];
    }
    out.push_str(rest);
    out
}

#[test]
fn normal_mux_is_formally_equivalent_at_every_shipped_config() {
    if !tools_here() {
        return;
    }
    for cfg in ["minimal", "default", "wide"] {
        prove(cfg, "normal_mux", 60);
    }
}

/// `bumpmux equiv --config cfg --all` with `extra` arguments, which must succeed: its
/// output and the table's rows (block, method, ..., verdict).
fn equiv_all_table(cfg: &str, extra: &[&str]) -> (String, Vec<String>) {
    let work = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_bumpmux"))
        .args(["equiv", "--config", cfg, "--all", "--fresh"])
        .args(extra)
        .args(["--limit", "300", "--work"])
        .arg(work.path())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{text}{}\nreproduce: bumpmux equiv --config {cfg} --all --fresh {}",
        String::from_utf8_lossy(&out.stderr),
        extra.join(" ")
    );
    let rows = text
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| block"))
        .map(str::to_string)
        .collect();
    (text, rows)
}

/// A decided proof is kept in the cache and taken from it when the same block is proved
/// again, and says so; `--fresh` proves it again, and another block is never a hit.
#[test]
fn a_decided_proof_is_reused_and_marked_cached() {
    if !tools_here() {
        return;
    }
    let cache = tempfile::tempdir().unwrap();
    let work = tempfile::tempdir().unwrap();
    let run = |block: &str, extra: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_bumpmux"))
            .args(["equiv", "--config", "minimal", "--block", block])
            .args(extra)
            .arg("--work")
            .arg(work.path())
            .env("BUMPMUX_CACHE_DIR", cache.path())
            .env_remove("BUMPMUX_NO_CACHE")
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        assert!(
            out.status.success(),
            "{text}{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(text.contains(": Proved by "), "{text}");
        text.contains("(cached)")
    };
    assert!(!run("normal_mux", &[]), "a first proof is made, not cached");
    assert!(
        run("normal_mux", &[]),
        "the same block again is taken from the cache"
    );
    assert!(!run("normal_mux", &["--fresh"]), "--fresh proves it again");
    assert!(!run("dot", &[]), "another block is not a hit");
}

/// `bumpmux equiv --all` on `cfg`: every distinct block of its three units proved, and
/// the table says so block by block, each kind of block named.
fn every_block_is_proved_by_equiv_all(cfg: &str, kinds: &[&str]) {
    let (text, rows) = equiv_all_table(cfg, &[]);
    for kind in kinds {
        assert!(
            rows.iter()
                .any(|r| r.contains(&format!("_{kind} |")) && r.ends_with("| Proved |")),
            "no proved {kind} in:\n{text}"
        );
    }
    assert!(rows.iter().all(|r| r.ends_with("| Proved |")), "{text}");
}

const BLOCK_KINDS: [&str; 8] = [
    "interpolator",
    "normalizer",
    "dot",
    "specular_power",
    "combine",
    "normal_mux",
    "classic_perturb",
    "texture_filter",
];

#[test]
fn every_block_of_minimal_is_proved_by_equiv_all() {
    if !tools_here() {
        return;
    }
    every_block_is_proved_by_equiv_all("minimal", &BLOCK_KINDS);
}

/// The shipped default, the config a user copies: all 11 of its distinct blocks in every
/// run (127 s of wall time on 2 cores from a cold cache). `BUMPMUX_EQUIV_SHARD=i/n`
/// proves one shard (`equiv --all --shard i/n`) where a run has less time to spare. The
/// gold side is Yosys's own `synth -flatten -noabc` of the RTL, the netlist ABC was
/// handed (written by the same synthesis), so the multipliers have the same structure on both sides (a gold side from
/// `prep` and `techmap` left the normalizer undecided after 1,500 s).
#[test]
fn every_block_of_default_is_proved_by_equiv_all() {
    if !tools_here() {
        return;
    }
    let shard = std::env::var("BUMPMUX_EQUIV_SHARD")
        .ok()
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "0/1".to_string());
    eprintln!("default shard {shard} (BUMPMUX_EQUIV_SHARD=i/n proves one shard)");
    let (text, rows) = equiv_all_table("default", &["--shard", &shard]);
    let explore::equiv::Shard { i, n } = shard.parse().unwrap();
    // The shard holds every nth of the default's 11 distinct blocks from the ith.
    let want = (11 + n - 1 - i) / n;
    assert_eq!(rows.len(), want, "shard {shard}:\n{text}");
    assert!(
        text.contains(&format!("({want} of the 11 distinct blocks)")) || n == 1,
        "{text}"
    );
    assert!(rows.iter().all(|r| r.ends_with("| Proved |")), "{text}");
}

/// The method can fail where it matters: the default's dot product, a block of
/// multipliers and adders, is proved equal to its RTL, and the same netlist with one gate
/// changed is told apart.
#[test]
fn a_changed_gate_in_the_default_dot_is_told_apart() {
    if !tools_here() {
        return;
    }
    prove("default", "dot", 300);
}
