//! Writing a unit's RTL to disk, linting it, and simulating it against vector files in
//! Icarus Verilog (the Verilog testbench) or Verilator (its C++ twin,
//! [`rtlgen::verilator_main`], whose compiled simulator is cached by content).

use crate::tools::{self, Found, Tool};
use crate::workdir::write_files;
use crate::Error;
use rtlgen::testbench::Testbench;
use rtlgen::verilog::{Rtl, RtlFile};
use std::path::Path;
use std::time::Instant;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Simulator {
    Icarus,
    Verilator,
}

impl Simulator {
    pub fn name(self) -> &'static str {
        match self {
            Simulator::Icarus => "icarus",
            Simulator::Verilator => "verilator",
        }
    }
}

/// Result of one simulation run.
#[derive(Debug, Clone)]
pub struct SimResult {
    pub sim: Simulator,
    pub version: String,
    pub passed: u64,
    pub failed: u64,
    /// The testbench's line for the first mismatch, if any.
    pub first_mismatch: Option<String>,
    pub build_secs: f64,
    pub run_secs: f64,
    /// The compiled simulator came from the build cache (Verilator): `build_secs` is then
    /// the time to find and copy it.
    pub cached: bool,
    /// Reproduction: the command that reruns the simulation.
    pub command: String,
}

impl SimResult {
    /// The verdict, the one place it is decided: every one of `vectors` compared and
    /// passed (a run that stops early, or passes fewer than it was given, fails).
    pub fn passed_all(&self, vectors: u64) -> bool {
        self.failed == 0 && self.passed == vectors
    }
    /// Vectors that did not pass: the failed ones plus any never compared.
    pub fn not_passed(&self, vectors: u64) -> u64 {
        vectors.saturating_sub(self.passed)
    }
}

/// `verilator --lint-only -Wall` on a unit's RTL (no waivers).
pub fn lint(rtl: &Rtl, dir: &Path) -> Result<(), Error> {
    let v = tools::find(Tool::Verilator)?;
    let paths = write_files(&rtl.files, dir)?;
    let mut args = vec!["--lint-only", "-Wall", "--top-module", rtl.top.as_str()];
    let names: Vec<String> = paths
        .iter()
        .map(|p| p.file_name().expect("file").to_string_lossy().into_owned())
        .collect();
    args.extend(names.iter().map(String::as_str));
    tools::run(&v, &args, dir, "lint.log")?;
    Ok(())
}

fn verdict(sim: Simulator, text: &str) -> Result<(u64, u64, Option<String>), Error> {
    let mismatch = text
        .lines()
        .find(|l| l.starts_with("MISMATCH"))
        .map(str::to_string);
    for line in text.lines().rev() {
        let words: Vec<&str> = line.split_whitespace().collect();
        if let [p, "passed,", f, "failed"] = words.as_slice() {
            if let (Ok(p), Ok(f)) = (p.parse(), f.parse()) {
                return Ok((p, f, mismatch));
            }
        }
    }
    Err(Error::NoVerdict {
        sim: sim.name(),
        output: text
            .lines()
            .rev()
            .take(20)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect::<Vec<_>>()
            .join("\n"),
    })
}

fn ccache_present() -> bool {
    static PRESENT: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *PRESENT.get_or_init(|| {
        std::process::Command::new("ccache")
            .arg("--version")
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    })
}

/// The testbench's stimulus noise: the xorshift seed that draws bubbles and the data seen
/// while `in_valid` is low, the bubble rate, and where the mid-stream reset falls. Both
/// simulators read it as plusargs, so one stimulus replays in either.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stimulus {
    /// The xorshift32 state (never 0, which would stick).
    pub seed: u32,
    /// A bubble before a vector with probability `bubble` / 256.
    pub bubble: u32,
    /// The first mid-stream reset after this many thousandths of the vectors are out, as a
    /// vector enters (500: halfway; 1000 or more: no mid-stream reset, only the one at the
    /// start).
    pub reset_permille: u32,
    /// Mid-stream resets in all, and the thousandths of the vectors between two of them.
    pub resets: u32,
    pub reset_gap_permille: u32,
}

impl Default for Stimulus {
    /// The testbench's own defaults.
    fn default() -> Self {
        Stimulus {
            seed: 0x2545_f491,
            bubble: 32,
            reset_permille: 500,
            resets: 1,
            reset_gap_permille: 125,
        }
    }
}

/// The run's seed, `BUMPMUX_SEED` (which `scripts/test.sh` draws fresh every run), if set.
pub fn env_seed() -> Option<u64> {
    std::env::var("BUMPMUX_SEED")
        .ok()
        .and_then(|s| s.trim().parse::<u64>().ok())
}

impl Stimulus {
    /// A stimulus drawn from `seed`: another xorshift state, a bubble rate from 1 in 32 to
    /// 3 in 8, the first reset anywhere from the first vector to the last, and one to four
    /// resets up to a quarter of the stream apart (none apart: back to back).
    pub fn from_seed(seed: u64) -> Stimulus {
        // splitmix64, so that nearby seeds give unrelated stimuli.
        let mut z = seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut next = || {
            z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut x = z;
            x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            x ^ (x >> 31)
        };
        Stimulus {
            seed: (next() as u32).max(1),
            bubble: 8 + (next() % 89) as u32,
            reset_permille: (next() % 1000) as u32,
            resets: 1 + (next() % 4) as u32,
            reset_gap_permille: (next() % 251) as u32,
        }
    }
    /// The stimulus of `BUMPMUX_SEED` when it is set (how `scripts/test.sh` varies every
    /// run), else the testbench's defaults.
    pub fn from_env() -> Stimulus {
        match env_seed() {
            Some(seed) => Stimulus::from_seed(seed),
            None => Stimulus::default(),
        }
    }
    /// The plusargs for `vectors` vectors.
    pub fn plusargs(&self, vectors: u64) -> Vec<String> {
        vec![
            format!("+SEED={}", self.seed),
            format!("+BUBBLE={}", self.bubble),
            if self.reset_permille >= 1000 {
                "+RESET_AT=-1".to_string()
            } else {
                format!("+RESET_AT={}", vectors * self.reset_permille as u64 / 1000)
            },
            format!("+RESETS={}", self.resets),
            format!(
                "+RESET_GAP={}",
                vectors * self.reset_gap_permille as u64 / 1000
            ),
        ]
    }
}

/// Simulator settings beyond the defaults, which every run uses unless a test asks for
/// more: Verilator two-state at `-O1` with its three workarounds (no bit-op-tree folding,
/// no DFG optimizer, no gate pass), Icarus `-g2005`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SimFlags {
    /// Verilator four-state-like: every X a random value (`--x-assign unique
    /// --x-initial unique`), drawn at run time from `+verilator+seed+N` with
    /// `+verilator+rand+reset+2`, so that an output that depends on an uninitialized
    /// register or an X differs from run to run and from the model.
    pub x_seed: Option<u32>,
    /// Verilator at `-O3` instead of `-O1`.
    pub o3: bool,
    /// Verilator without `-fno-const-bit-op-tree` (the workaround for mapped netlists).
    pub const_bit_op_tree: bool,
    /// Icarus `-g2012` instead of `-g2005`.
    pub sv2012: bool,
    /// Verilator's C++ at -O0 (fast, slow and global classes alike): g++ spends most of a
    /// mapped netlist's build optimizing its huge evaluation functions, about 7 times
    /// longer at Verilator's -Os than at -O0 on the default config's, while 20,000
    /// vectors run in seconds either way. So gate-level runs (`verify_gate_level`) and
    /// `bumpmux soak` build this way. It changes no simulated value.
    pub fast_build: bool,
}

/// Verilator takes `+verilator+seed+N` only for 0 < N < 2^31; any u32 maps into that range,
/// distinct seeds below 2^31 staying distinct.
fn verilator_seed(seed: u32) -> u32 {
    (seed & 0x7fff_ffff).max(1)
}

/// Simulation inputs: the RTL and testbench files, the vector files and the count.
pub struct SimJob<'a> {
    pub rtl: &'a Rtl,
    pub testbench: &'a Testbench,
    pub inputs_hex: &'a Path,
    pub expected_hex: &'a Path,
    pub vectors: u64,
    /// Working directory; kept for reproduction.
    pub work: &'a Path,
    /// Dump `wave.vcd` over this window of cycles (Icarus).
    pub vcd: Option<(u64, u64)>,
    /// Bubbles, idle data and the reset.
    pub stimulus: Stimulus,
    pub flags: SimFlags,
}

/// [`simulate`] over a vector directory written by `hwmodel::vectors::write_vectors`, with
/// the stimulus of `BUMPMUX_SEED` ([`Stimulus::from_env`]).
pub fn simulate_vectors(
    sim: Simulator,
    rtl: &Rtl,
    testbench: &Testbench,
    vec_dir: &Path,
    vectors: u64,
    work: &Path,
) -> Result<SimResult, Error> {
    simulate_vectors_with(
        sim,
        rtl,
        testbench,
        vec_dir,
        vectors,
        work,
        Stimulus::from_env(),
        SimFlags::default(),
    )
}

/// [`simulate_vectors`] with a given stimulus and flags.
#[allow(clippy::too_many_arguments)]
pub fn simulate_vectors_with(
    sim: Simulator,
    rtl: &Rtl,
    testbench: &Testbench,
    vec_dir: &Path,
    vectors: u64,
    work: &Path,
    stimulus: Stimulus,
    flags: SimFlags,
) -> Result<SimResult, Error> {
    let (inputs_hex, expected_hex) = (vec_dir.join("inputs.hex"), vec_dir.join("expected.hex"));
    simulate(
        sim,
        &SimJob {
            rtl,
            testbench,
            inputs_hex: &inputs_hex,
            expected_hex: &expected_hex,
            vectors,
            work,
            vcd: None,
            stimulus,
            flags,
        },
    )
}

pub fn simulate(sim: Simulator, job: &SimJob) -> Result<SimResult, Error> {
    let dir = job.work.join(sim.name());
    let mut files = job.rtl.files.clone();
    match sim {
        Simulator::Icarus => files.push(job.testbench.file.clone()),
        // The harness drives the top directly; the testbench is not compiled.
        Simulator::Verilator => {}
    }
    let paths = write_files(&files, &dir)?;
    // Tools run inside `dir`, so every path handed to them must be absolute.
    let dir = std::fs::canonicalize(&dir).map_err(|source| Error::Write {
        path: dir.display().to_string(),
        source,
    })?;
    let names: Vec<String> = paths
        .iter()
        .map(|p| p.file_name().expect("file").to_string_lossy().into_owned())
        .collect();
    let abs = |p: &Path| {
        std::fs::canonicalize(p)
            .unwrap_or_else(|_| p.to_path_buf())
            .display()
            .to_string()
    };
    let vec_arg = format!("+VEC={}", abs(job.inputs_hex));
    let exp_arg = format!("+EXP={}", abs(job.expected_hex));
    let noise = job.stimulus.plusargs(job.vectors);
    let tb = job.testbench.file.module.as_str();
    let t0 = Instant::now();
    let (version, out, command, build_secs, cached) = match sim {
        Simulator::Icarus => {
            let iv = tools::find(Tool::Iverilog)?;
            let vvp = tools::find(Tool::Vvp)?;
            let param = format!("-P{tb}.N={}", job.vectors);
            let generation = if job.flags.sv2012 { "-g2012" } else { "-g2005" };
            let mut args = vec![
                generation,
                "-Wall",
                "-s",
                tb,
                "-o",
                "sim.vvp",
                param.as_str(),
            ];
            if job.vcd.is_some() {
                args.push("-DBUMPMUX_VCD");
            }
            args.extend(names.iter().map(String::as_str));
            tools::run(&iv, &args, &dir, "iverilog.log")?;
            let build = t0.elapsed().as_secs_f64();
            let mut run_args = vec![
                "-n".to_string(),
                "sim.vvp".into(),
                vec_arg.clone(),
                exp_arg.clone(),
            ];
            run_args.extend(noise.iter().cloned());
            if let Some((from, to)) = job.vcd {
                run_args.push(format!("+VCD_FROM={from}"));
                run_args.push(format!("+VCD_TO={to}"));
            }
            let ra: Vec<&str> = run_args.iter().map(String::as_str).collect();
            let out = tools::run(&vvp, &ra, &dir, "vvp.log")?;
            let cmd = format!("cd {} && vvp {}", dir.display(), run_args.join(" "));
            (iv.version, out, cmd, build, false)
        }
        Simulator::Verilator => {
            let v = tools::find(Tool::Verilator)?;
            let harness = &job.testbench.harness;
            let main_cpp = harness.main_cpp();
            let main_path = dir.join(HARNESS_FILE);
            hwmodel::outfile::write_atomic(&main_path, main_cpp.as_bytes()).map_err(|source| {
                Error::Write {
                    path: main_path.display().to_string(),
                    source,
                }
            })?;
            let cached = verilator_binary(
                &v,
                &harness.top,
                &files,
                &main_cpp,
                &names,
                &dir,
                &job.flags,
            )?;
            let build = t0.elapsed().as_secs_f64();
            let bin = Found {
                tool: Tool::Verilator,
                path: dir.join(VERILATOR_BIN),
                version: v.version.clone(),
            };
            let n_arg = format!("+N={}", job.vectors);
            let mut args = vec![vec_arg.as_str(), exp_arg.as_str(), n_arg.as_str()];
            args.extend(noise.iter().map(String::as_str));
            let x_args: Vec<String> = job
                .flags
                .x_seed
                .map(|seed| {
                    vec![
                        "+verilator+rand+reset+2".to_string(),
                        format!("+verilator+seed+{}", verilator_seed(seed)),
                    ]
                })
                .unwrap_or_default();
            args.extend(x_args.iter().map(String::as_str));
            let out = tools::run(&bin, &args, &dir, "run.log")?;
            let cmd = format!("cd {} && {VERILATOR_BIN} {}", dir.display(), args.join(" "));
            (v.version, out, cmd, build, cached)
        }
    };
    let run_secs = t0.elapsed().as_secs_f64() - build_secs;
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    let (passed, failed, first_mismatch) = verdict(sim, &text)?;
    Ok(SimResult {
        sim,
        version,
        passed,
        failed,
        first_mismatch,
        build_secs,
        run_secs,
        cached,
        command,
    })
}

/// The harness's source, beside the RTL in the Verilator work directory.
const HARNESS_FILE: &str = "main.cpp";
/// The compiled simulator, relative to the Verilator work directory.
const VERILATOR_BIN: &str = "obj/sim";
/// Compiled simulators kept in the cache; the least recently used go first.
const CACHE_ENTRIES: usize = 32;

/// Verilator's arguments, less the source files.
fn verilator_flags(top: &str, flags: &SimFlags) -> Vec<String> {
    let mut args: Vec<String> = [
        "--cc",
        "--exe",
        "--build",
        "-j",
        "2",
        "--top-module",
        top,
        "-Mdir",
        "obj",
        "-o",
        "sim",
        "-Wno-fatal",
    ]
    .map(String::from)
    .into();
    args.push(if flags.o3 { "-O3" } else { "-O1" }.into());
    if !flags.const_bit_op_tree {
        // Verilator 5.006's bit-op-tree constant folding mis-simulates mapped
        // gate-level netlists (XOR/adder trees of cells; verilator#4059, #4842): 1,852
        // of 2,019 minimal classic vectors wrong with it, none without
        // (docs/verification.md; tests/gate_level.rs shows it).
        args.push("-fno-const-bit-op-tree".into());
    }
    // No -fno-dfg or -fno-gate: the DFG optimizer and the gate pass once mis-simulated
    // mapped netlists that held a vector assigned from itself, which Verilator took for a
    // combinational loop; synthesis splits nets since, and the netlists that showed it pass
    // with both passes on (tests/gate_level.rs, docs/verification.md).
    if flags.x_seed.is_some() {
        args.extend(["--x-assign", "unique", "--x-initial", "unique"].map(String::from));
    }
    // ccache, when present, keeps Verilator's runtime library and unchanged
    // modules compiled across builds: a build drops from about 5 s to under 3 s.
    if ccache_present() {
        args.extend(["-MAKEFLAGS".into(), "OBJCACHE=ccache".into()]);
    }
    if flags.fast_build {
        for opt in ["OPT_FAST=-O0", "OPT_SLOW=-O0", "OPT_GLOBAL=-O0"] {
            args.extend(["-MAKEFLAGS".into(), opt.into()]);
        }
    }
    args
}

/// Put the compiled simulator for these sources at `dir/obj/sim`: copied from the cache
/// when an identical build is there, else built in `dir` and then published to the cache.
/// Returns whether it came from the cache.
fn verilator_binary(
    v: &Found,
    top: &str,
    files: &[RtlFile],
    main_cpp: &str,
    names: &[String],
    dir: &Path,
    sim_flags: &SimFlags,
) -> Result<bool, Error> {
    let flags = verilator_flags(top, sim_flags);
    let key = cache_key(v, &flags, files, main_cpp);
    let bin = dir.join(VERILATOR_BIN);
    let store = crate::cache::Store::open("verilator", CACHE_ENTRIES);
    if let Some(entry) = store.as_ref().and_then(|s| s.get(&key)) {
        let cached = entry.join("sim");
        let placed = std::fs::create_dir_all(bin.parent().expect("obj/sim has a parent"))
            .and_then(|()| crate::cache::copy_into_place(&cached, &bin));
        // An entry evicted by another run under us: build instead.
        if placed.is_ok() {
            return Ok(true);
        }
    }
    // A stale binary from an earlier build must not pass for this one.
    match std::fs::remove_file(&bin) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(Error::write(&bin)(e)),
        _ => {}
    }
    let mut args: Vec<&str> = flags.iter().map(String::as_str).collect();
    args.push(HARNESS_FILE);
    args.extend(names.iter().map(String::as_str));
    tools::run(v, &args, dir, "verilator.log")?;
    if let Some(store) = &store {
        let _ = store.put(&key, |d| std::fs::copy(&bin, d.join("sim")).map(|_| ()));
    }
    Ok(false)
}

/// The key of a build: everything that goes into the binary. ccache's presence only
/// changes how fast the same binary is made, so it is left out.
fn cache_key(v: &Found, flags: &[String], files: &[RtlFile], main_cpp: &str) -> String {
    let mut h = crate::cache::Fnv128::new();
    h.field(b"bumpmux verilator harness 1");
    h.field(v.version.as_bytes());
    h.field(v.path.as_os_str().as_encoded_bytes());
    for f in flags.iter().filter(|f| !f.starts_with("OBJCACHE=")) {
        h.field(f.as_bytes());
    }
    // The compiler and make settings Verilator's makefile reads from the environment.
    for k in [
        "CXX",
        "CXXFLAGS",
        "CPPFLAGS",
        "LDFLAGS",
        "LDLIBS",
        "MAKEFLAGS",
        "VERILATOR_ROOT",
    ] {
        let val = std::env::var_os(k).unwrap_or_default();
        h.field(k.as_bytes());
        h.field(val.as_encoded_bytes());
    }
    for f in files {
        h.field(f.module.as_bytes());
        h.field(f.text.as_bytes());
    }
    h.field(main_cpp.as_bytes());
    h.key()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_x_seed_is_one_verilator_accepts() {
        for seed in [0, 1, 0x7fff_ffff, 0x8000_0000, 0x9d8c_7a4e, u32::MAX] {
            let v = verilator_seed(seed);
            assert!(v > 0 && v < 1 << 31, "{seed:#x} -> {v}");
        }
        assert_eq!(verilator_seed(12345), 12345);
    }

    /// A seed gives one stimulus every time, nearby seeds unrelated ones, and every field
    /// stays inside what the testbench reads.
    #[test]
    fn a_seed_replays_its_stimulus() {
        let all: Vec<Stimulus> = (0..200).map(Stimulus::from_seed).collect();
        assert_eq!(Stimulus::from_seed(12345), Stimulus::from_seed(12345));
        for w in all.windows(2) {
            assert_ne!(w[0], w[1]);
        }
        for s in &all {
            assert!(s.seed != 0 && (8..=96).contains(&s.bubble) && s.reset_permille < 1000);
            assert!((1..=4).contains(&s.resets) && s.reset_gap_permille <= 250);
            let a = s.plusargs(1000);
            assert_eq!(a[2], format!("+RESET_AT={}", s.reset_permille));
            assert_eq!(a[3], format!("+RESETS={}", s.resets));
            assert_eq!(a[4], format!("+RESET_GAP={}", s.reset_gap_permille));
        }
        let resets: std::collections::BTreeSet<u32> =
            all.iter().map(|s| s.reset_permille / 100).collect();
        assert_eq!(resets.len(), 10, "the reset falls anywhere in the stream");
        let counts: std::collections::BTreeSet<u32> = all.iter().map(|s| s.resets).collect();
        assert_eq!(counts.len(), 4, "one to four resets");
        let d = Stimulus::default().plusargs(80);
        assert_eq!(
            d,
            [
                "+SEED=625341585",
                "+BUBBLE=32",
                "+RESET_AT=40",
                "+RESETS=1",
                "+RESET_GAP=10"
            ]
        );
    }
}
