//! The one error type of the model's library: a format that cannot be formed, a config
//! that cannot be read or resolved, and a vector set that cannot be written.

use crate::fixed::{Format, MAX_WIDTH};
use crate::Unit;
use std::sync::Arc;

/// Everything `hwmodel` can fail on. It is `Clone` (an I/O cause is shared), so a trace
/// can keep its first failure and report it later.
#[derive(Debug, Clone, thiserror::Error)]
pub enum Error {
    // A format that cannot hold a value.
    #[error("width {width} is outside 1..={MAX_WIDTH} bits (needed by {what})")]
    Width { width: i64, what: &'static str },
    #[error("fraction bits {frac} are out of range (needed by {what})")]
    Frac { frac: i64, what: &'static str },
    #[error("{what}: formats differ ({a} vs {b})")]
    Mismatch {
        what: &'static str,
        a: Format,
        b: Format,
    },
    #[error("{what}: operand must be {need}, got {got}")]
    Operand {
        what: &'static str,
        need: &'static str,
        got: Format,
    },

    // A config, located in its file where possible.
    #[error("cannot read config `{path}` (the built-in configs are default, wide, minimal, pipelined and texel8)")]
    Read {
        path: String,
        #[source]
        source: Arc<std::io::Error>,
    },
    #[error("config `{path}` is not UTF-8 text")]
    NotUtf8 { path: String },
    #[error("{path}: {message}")]
    Parse { path: String, message: String },
    #[error("{path}:{}: key `{key}`: {message}", line.map(|l| l.to_string()).unwrap_or_else(|| "?".into()))]
    Invalid {
        path: String,
        key: String,
        line: Option<usize>,
        message: String,
    },
    #[error("{path}: the {unit} datapath cannot be built with these widths:\n  {}", errors.join("\n  "))]
    Datapath {
        path: String,
        unit: &'static str,
        errors: Vec<String>,
    },

    // A vector set.
    #[error("the {unit} unit is not enabled in config `{config}` (its [units] section)")]
    UnitNotEnabled { unit: Unit, config: String },
    #[error("cannot write `{path}`")]
    Write {
        path: String,
        #[source]
        source: Arc<std::io::Error>,
    },
}
