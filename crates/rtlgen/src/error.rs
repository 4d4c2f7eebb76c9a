//! The one error type of rtlgen: a clock or stage target that cannot be placed, the
//! register-minimizing LP failing (placement then keeps ASAP's), and a verifier's finding.

/// Everything rtlgen can fail on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    OpTooSlow(Box<crate::pipeline::OpTooSlow>),
    /// A verifier after a pass ([`crate::verify`]) found a breach: a bug, not bad input.
    /// `pass` names the checked result: "split netlist", "schedule" or "printed RTL".
    #[error("internal error: the {pass} breaks an invariant: {what}")]
    Invariant { pass: &'static str, what: String },
    #[error(
        "pipeline.stages = {stages} and pipeline.clock_ps = {clock_ps} contradict each other: \
         the clock target needs {needed} stages for the {unit} unit; give more stages, a \
         slower clock, or only one of the two"
    )]
    Contradiction {
        stages: u32,
        clock_ps: u32,
        needed: u32,
        unit: hwmodel::Unit,
    },
    /// The register-minimizing LP gave no schedule; placement keeps ASAP's
    /// (`Schedule::fallback`), so no caller of `schedule` sees these two.
    #[error("the register-minimizing LP has no solution: {0}")]
    LpSolver(String),
    #[error("the register-minimizing LP gave a fractional stage ({value}) for node {node}")]
    LpFractional { node: ir::NodeId, value: f64 },
}
