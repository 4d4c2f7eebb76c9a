//! Every external tool bumpmux runs, in one place: finding it (with an environment
//! override), reading its version, running it with every exit code checked, and errors
//! that name the package to install or show the tail of the tool's log.

use crate::Error;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tool {
    Iverilog,
    Vvp,
    Verilator,
    Yosys,
    /// The ABC build that ships with Yosys, for combinational equivalence proofs.
    YosysAbc,
    /// OpenSTA, the sign-off static timer.
    Sta,
}

impl Tool {
    pub fn program(self) -> &'static str {
        match self {
            Tool::Iverilog => "iverilog",
            Tool::Vvp => "vvp",
            Tool::Verilator => "verilator",
            Tool::Yosys => "yosys",
            Tool::YosysAbc => "yosys-abc",
            Tool::Sta => "sta",
        }
    }
    /// Environment variable that overrides the program's path.
    pub fn env_var(self) -> &'static str {
        match self {
            Tool::Iverilog => "BUMPMUX_IVERILOG",
            Tool::Vvp => "BUMPMUX_VVP",
            Tool::Verilator => "BUMPMUX_VERILATOR",
            Tool::Yosys => "BUMPMUX_YOSYS",
            Tool::YosysAbc => "BUMPMUX_YOSYS_ABC",
            Tool::Sta => "BUMPMUX_STA",
        }
    }
    /// The Debian package that provides it.
    pub fn package(self) -> &'static str {
        match self {
            Tool::Iverilog | Tool::Vvp => "iverilog",
            Tool::Verilator => "verilator",
            Tool::Yosys | Tool::YosysAbc => "yosys",
            Tool::Sta => "opensta",
        }
    }
    fn version_args(self) -> &'static [&'static str] {
        match self {
            Tool::Iverilog => &["-V"],
            Tool::Vvp => &["-V"],
            Tool::Verilator => &["--version"],
            Tool::Yosys => &["-V"],
            Tool::YosysAbc => &["-q", "version"],
            Tool::Sta => &["-version"],
        }
    }
}

/// A tool found on this machine.
#[derive(Debug, Clone)]
pub struct Found {
    pub tool: Tool,
    pub path: PathBuf,
    /// First line of its version output, e.g. `Icarus Verilog version 11.0 (stable) ()`.
    pub version: String,
}

pub fn find(tool: Tool) -> Result<Found, Error> {
    let path = std::env::var_os(tool.env_var())
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(tool.program()));
    let missing = || Error::ToolMissing {
        program: tool.program(),
        env: tool.env_var(),
        package: tool.package(),
    };
    let out = Command::new(&path)
        .args(tool.version_args())
        .output()
        .map_err(|_| missing())?;
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    // iverilog -V exits non-zero after printing its version when given no input file.
    let version = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty())
        .unwrap_or("unknown version")
        .to_string();
    if !out.status.success() && tool != Tool::Iverilog {
        return Err(missing());
    }
    Ok(Found {
        tool,
        path,
        version,
    })
}

/// Shell-quoted form of a command, for reproduction.
pub fn describe(cmd: &Command) -> String {
    let q = |s: &str| {
        if s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=+:,".contains(c))
        {
            s.to_string()
        } else {
            format!("'{}'", s.replace('\'', "'\\''"))
        }
    };
    let mut parts = vec![q(&cmd.get_program().to_string_lossy())];
    parts.extend(cmd.get_args().map(|a| q(&a.to_string_lossy())));
    let dir = cmd
        .get_current_dir()
        .map(|d| format!("cd {} && ", q(&d.to_string_lossy())))
        .unwrap_or_default();
    format!("{dir}{}", parts.join(" "))
}

/// The last `n` lines of a tool's output, for an error message.
pub fn tail(text: &str, n: usize) -> String {
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(n)..]
        .iter()
        .map(|l| format!("    {l}"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Run a tool in `workdir`, saving its output to `log`; a non-zero exit is an error that
/// shows the command and the tail of the output.
pub fn run(found: &Found, args: &[&str], workdir: &Path, log: &str) -> Result<Output, Error> {
    let mut cmd = Command::new(&found.path);
    cmd.args(args).current_dir(workdir);
    let out = cmd.output().map_err(|source| Error::Spawn {
        program: found.tool.program(),
        source,
    })?;
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    let _ = hwmodel::outfile::write_atomic(&workdir.join(log), text.as_bytes());
    if !out.status.success() {
        return Err(Error::ToolFailed {
            program: found.tool.program(),
            status: out.status.to_string(),
            command: describe(&cmd),
            workdir: workdir.display().to_string(),
            tail: tail(&text, 25),
        });
    }
    Ok(out)
}
