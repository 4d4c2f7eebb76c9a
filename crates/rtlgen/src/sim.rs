//! Writing a unit's RTL to disk, linting it, and simulating it against vector files in
//! Icarus Verilog or Verilator.

use crate::tools::{self, Found, Tool, ToolError};
use crate::verilog::{Rtl, RtlFile};
use std::path::{Path, PathBuf};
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

#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Tool(#[from] ToolError),
    #[error("cannot write `{path}`")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error(
        "{sim}: the testbench did not print its `N passed, N failed` line; output was:\n{output}"
    )]
    NoVerdict { sim: &'static str, output: String },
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
    /// Reproduction: the command that reruns the simulation.
    pub command: String,
}

/// Write files into `dir` (each through a temporary name), returning their paths in order.
pub fn write_files(files: &[RtlFile], dir: &Path) -> Result<Vec<PathBuf>, SimError> {
    let io = |p: &Path| {
        let path = p.display().to_string();
        move |source| SimError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let mut paths = Vec::new();
    for f in files {
        let p = dir.join(format!("{}.v", f.module));
        hwmodel::outfile::write_atomic(&p, f.text.as_bytes()).map_err(io(&p))?;
        paths.push(p);
    }
    Ok(paths)
}

/// `verilator --lint-only -Wall` on a unit's RTL (no waivers).
pub fn lint(rtl: &Rtl, dir: &Path) -> Result<(), SimError> {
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

fn verdict(sim: Simulator, text: &str) -> Result<(u64, u64, Option<String>), SimError> {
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
    Err(SimError::NoVerdict {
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

static FAST_BUILDS: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Compile Verilator models at C++ -O0 from now on: about 40% quicker to build, slower
/// to run, which pays for runs of a few thousand vectors (`bumpmux soak`). It changes no
/// simulated value.
pub fn set_fast_builds(on: bool) {
    FAST_BUILDS.store(on, std::sync::atomic::Ordering::Relaxed);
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

/// Simulation inputs: the RTL and testbench files, the vector files and the count.
pub struct SimJob<'a> {
    pub rtl: &'a Rtl,
    pub testbench: &'a RtlFile,
    pub inputs_hex: &'a Path,
    pub expected_hex: &'a Path,
    pub vectors: u64,
    /// Working directory; kept for reproduction.
    pub work: &'a Path,
    /// Dump `wave.vcd` over this window of cycles (Icarus).
    pub vcd: Option<(u64, u64)>,
}

/// [`simulate`] over a vector directory written by `hwmodel::vectors::write_vectors`.
pub fn simulate_vectors(
    sim: Simulator,
    rtl: &Rtl,
    testbench: &RtlFile,
    vec_dir: &Path,
    vectors: u64,
    work: &Path,
) -> Result<SimResult, SimError> {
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
        },
    )
}

pub fn simulate(sim: Simulator, job: &SimJob) -> Result<SimResult, SimError> {
    let dir = job.work.join(sim.name());
    let mut files = job.rtl.files.clone();
    files.push(job.testbench.clone());
    let paths = write_files(&files, &dir)?;
    // Tools run inside `dir`, so every path handed to them must be absolute.
    let dir = std::fs::canonicalize(&dir).map_err(|source| SimError::Io {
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
    let tb = job.testbench.module.as_str();
    let t0 = Instant::now();
    let (version, out, command, build_secs) = match sim {
        Simulator::Icarus => {
            let iv = tools::find(Tool::Iverilog)?;
            let vvp = tools::find(Tool::Vvp)?;
            let param = format!("-P{tb}.N={}", job.vectors);
            let mut args = vec!["-g2005", "-Wall", "-s", tb, "-o", "sim.vvp", param.as_str()];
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
            if let Some((from, to)) = job.vcd {
                run_args.push(format!("+VCD_FROM={from}"));
                run_args.push(format!("+VCD_TO={to}"));
            }
            let ra: Vec<&str> = run_args.iter().map(String::as_str).collect();
            let out = tools::run(&vvp, &ra, &dir, "vvp.log")?;
            let cmd = format!("cd {} && vvp {}", dir.display(), run_args.join(" "));
            (iv.version, out, cmd, build)
        }
        Simulator::Verilator => {
            let v = tools::find(Tool::Verilator)?;
            let param = format!("-GN={}", job.vectors);
            let mut args = vec![
                "--binary",
                "-j",
                "2",
                "--top-module",
                tb,
                "-Mdir",
                "obj",
                "-o",
                "sim",
                "-Wno-fatal",
                "-O1",
                // Verilator 5.006's bit-op-tree constant folding mis-simulates mapped
                // gate-level netlists (XOR/adder trees; cf. verilator#4709 and #4842):
                // 876 of 2019 minimal phong vectors wrong with it, none without.
                "-fno-const-bit-op-tree",
                param.as_str(),
            ];
            // ccache, when present, keeps Verilator's runtime library and unchanged
            // modules compiled across builds: a build drops from about 5 s to under 3 s.
            if ccache_present() {
                args.extend(["-MAKEFLAGS", "OBJCACHE=ccache"]);
            }
            if FAST_BUILDS.load(std::sync::atomic::Ordering::Relaxed) {
                args.extend(["-MAKEFLAGS", "OPT_FAST=-O0"]);
            }
            args.extend(names.iter().map(String::as_str));
            tools::run(&v, &args, &dir, "verilator.log")?;
            let build = t0.elapsed().as_secs_f64();
            let sim_bin = dir.join("obj").join("sim");
            let bin = Found {
                tool: Tool::Verilator,
                path: sim_bin.clone(),
                version: v.version.clone(),
            };
            let out = tools::run(&bin, &[vec_arg.as_str(), exp_arg.as_str()], &dir, "run.log")?;
            let cmd = format!("cd {} && obj/sim {vec_arg} {exp_arg}", dir.display());
            (v.version, out, cmd, build)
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
        command,
    })
}
