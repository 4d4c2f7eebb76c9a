//! The one error type of the `eda` crate: every tool run, file, cell library, mapped
//! netlist, simulation, proof and timing report that can go wrong, each with what a user
//! needs to act on it (the path, the cell, the command and its last lines of output).

use hwmodel::Unit;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    // Tools.
    #[error("`{program}` was not found (set {env} to its path, or install it: `apt-get install -y {package}`)")]
    ToolMissing {
        program: &'static str,
        env: &'static str,
        package: &'static str,
    },
    #[error("{program} failed ({status}) in {workdir}\n  command: {command}\n  last lines of its output:\n{tail}")]
    ToolFailed {
        program: &'static str,
        status: String,
        command: String,
        workdir: String,
        tail: String,
    },
    #[error("cannot run {program}")]
    Spawn {
        program: &'static str,
        #[source]
        source: std::io::Error,
    },

    // Files.
    #[error("cannot write `{path}`")]
    Write {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot read `{path}`")]
    Read {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("`{path}`")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot read `{path}`: {why}")]
    Unreadable { path: String, why: String },

    // Cell libraries.
    #[error("cannot read cell library `{path}`")]
    LibraryRead {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("cell library `{path}` does not parse: {reason}")]
    LibraryParse { path: String, reason: String },
    #[error(
        "cell library `{path}` has no cell groups (`cell (NAME) {{ ... }}`); is it a Liberty file?"
    )]
    NoCells { path: String },
    #[error("cell library `{path}` has no {what}, which the synthesis flow needs: {why}")]
    LibraryMissing {
        path: String,
        what: &'static str,
        why: &'static str,
    },
    #[error("cell library `{path}`: {what}")]
    Units { path: String, what: String },
    #[error("cell library `{path}`, cell `{cell}`: {reason}")]
    Cell {
        path: String,
        cell: String,
        reason: String,
    },
    #[error("--dont-use `{pattern}` is not a valid glob: {reason}")]
    Pattern { pattern: String, reason: String },
    #[error("the library has no D flip-flop for the top module's registers")]
    NoFlipFlop,

    // Tool output.
    #[error("yosys output for `{module}` lacks {what}; see {log}")]
    YosysOutput {
        module: String,
        what: &'static str,
        log: String,
    },
    #[error("OpenSTA's report for `{top}` lacks {what}; see {log}")]
    StaOutput {
        top: String,
        what: String,
        log: String,
    },
    #[error(
        "{sim}: the testbench did not print its `N passed, N failed` line; output was:\n{output}"
    )]
    NoVerdict { sim: &'static str, output: String },
    #[error("block `{0}` has no mapped netlist; synthesize it first")]
    NoNetlist(String),
    #[error("equivalence check: {0}")]
    Proof(String),
    #[error(
        "the gate-level run for power failed its own check ({passed} of {vectors} vectors \
         matched the model); see {log}"
    )]
    PowerMismatch {
        passed: u64,
        vectors: u64,
        log: String,
    },

    // Mapped netlists and their timing graph.
    #[error("mapped netlist of `{module}`: {reason}")]
    Netlist { module: String, reason: String },
    #[error("mapped netlist of `{module}` uses cell `{cell}`, which the library lacks")]
    UnknownCell { module: String, cell: String },
    #[error("the timing graph of `{0}` has a combinational loop")]
    Loop(String),

    // Calibrations.
    #[error("cannot read the calibration `{path}`: {why}")]
    CalibrationRead { path: String, why: String },
    #[error(
        "the calibration `{path}` is for library `{library}` (hash {found}), not for `{want_name}` \
         (hash {want}); run `bumpmux calibrate --liberty` on this library, or pass its own file"
    )]
    WrongLibrary {
        path: String,
        library: String,
        found: String,
        want_name: String,
        want: String,
    },

    // A unit's flow.
    #[error("the {unit} unit is not enabled in config `{config}` (its [units] section)")]
    UnitNotEnabled { unit: Unit, config: String },
    #[error("tracing the {unit} datapath: {source}")]
    Trace {
        unit: Unit,
        #[source]
        source: hwmodel::Error,
    },
    #[error("internal error: the {unit} unit's {pass} breaks an invariant: {what}")]
    Invariant {
        unit: Unit,
        pass: &'static str,
        what: String,
    },
    #[error("placing the {unit} unit's pipeline registers: {source}")]
    Pipeline {
        unit: Unit,
        #[source]
        source: rtlgen::Error,
    },
    #[error("`{path}` line {line} is not a vector of this layout")]
    Malformed { path: String, line: u64 },
    #[error(transparent)]
    Model(#[from] hwmodel::Error),
    #[error("internal error: the {unit} unit's compiled netlist reading disagrees with the model on {mismatch} (the model is the expected side; vectors counted from the extremes set)")]
    Disagree {
        unit: Unit,
        /// The typed mismatch (`readings::Mismatch`) as text: this module sits below
        /// `readings`.
        mismatch: String,
    },
    #[error("the {unit} unit has no gate-level RTL to read: synthesize it first")]
    NoGateLevel { unit: Unit },
}

impl Error {
    /// An error of rtlgen's passes for `unit`: a broken invariant as one, anything else
    /// as the placement of its registers.
    pub fn rtl(unit: Unit, e: rtlgen::Error) -> Error {
        match e {
            rtlgen::Error::Invariant { pass, what } => Error::Invariant { unit, pass, what },
            source => Error::Pipeline { unit, source },
        }
    }

    /// For `map_err` on reading `p`.
    pub(crate) fn read(p: &std::path::Path) -> impl FnOnce(std::io::Error) -> Error {
        let path = p.display().to_string();
        move |source| Error::Read { path, source }
    }
    /// For `map_err` on writing `p` (or creating a directory).
    pub(crate) fn write(p: &std::path::Path) -> impl FnOnce(std::io::Error) -> Error {
        let path = p.display().to_string();
        move |source| Error::Write { path, source }
    }
    /// For `map_err` on a file operation on `p` that both reads and writes.
    pub(crate) fn io(p: &std::path::Path) -> impl FnOnce(std::io::Error) -> Error {
        let path = p.display().to_string();
        move |source| Error::Io { path, source }
    }
}
