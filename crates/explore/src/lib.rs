//! Design-space exploration over bumpmux's core: what the CLI's `sweep`, `fit`,
//! `attribute`, `soak`, `clocks`, `area`, `bench` and the report commands compute.
//!
//! Everything here takes its options as values (the size [`Limits`], the chart drawer, an
//! output callback) and returns typed, serde-able results; the `bumpmux` binary only
//! parses arguments, prints and draws. So each piece is testable without the binary.

pub mod area;
pub mod attribute;
pub mod bench;
pub mod clocks;
pub mod edit;
pub mod fit;
pub mod reliability;
pub mod silicon;
pub mod soak;
pub mod sweep;
pub mod tradeoff;

use anyhow::Result;
use hwmodel::config::{self, Limits};
use hwmodel::{Resolved, Unit};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::Path;

/// What every exploration shares with the command line: the size limits and the cell
/// library synthesis maps to. Passed by value. (One process-wide switch remains:
/// `soak` turns on `eda::sim::set_fast_builds` for its Verilator builds.)
#[derive(Debug, Clone)]
pub struct Setup {
    pub limits: Limits,
    /// The cell library Yosys maps to and gate-level simulation models.
    pub liberty: eda::liberty::Liberty,
}

/// The environment variable naming a Liberty file, as `--liberty` does.
pub const LIBERTY_ENV: &str = "BUMPMUX_LIBERTY";

impl Setup {
    /// Size bounds on, and the cell library `liberty` names, else `$BUMPMUX_LIBERTY`,
    /// else the built-in one. A user's library is checked for the cells the flow needs
    /// now, before any synthesis starts.
    ///
    /// `dont_use` adds glob patterns of cells synthesis may not map to, beside the
    /// library's own `dont_use` cells and the default name patterns
    /// ([`eda::liberty::DEFAULT_DONT_USE`]).
    pub fn new(limits: Limits, liberty: Option<&Path>, dont_use: &[String]) -> Result<Setup> {
        let env = std::env::var_os(LIBERTY_ENV).filter(|v| !v.is_empty());
        let liberty = match liberty.or(env.as_deref().map(Path::new)) {
            Some(p) => eda::liberty::read(p, dont_use)?,
            None => eda::liberty::built_in()?,
        };
        Ok(Setup { limits, liberty })
    }
    /// Parse a config's text with these limits.
    pub fn parse(&self, text: &str, path: &str, name: &str) -> Result<Resolved> {
        Ok(config::parse_with(text, path, name, self.limits)?)
    }
    /// Load a scene file with these limits.
    pub fn scene(&self, path: &Path) -> Result<scene::Scene> {
        Ok(scene::format::load_with(path, self.limits.allow_large)?)
    }
}

/// Draws a report's charts. The CLI draws with plotters; [`NoCharts`] draws none (the
/// report then has only its tables), for tests and headless callers.
pub trait Charts {
    /// A Pareto chart as (SVG, PNG).
    fn pareto(&self, chart: &sweep::ParetoChart) -> Result<Option<(String, Vec<u8>)>>;
    /// GE per block kind, one bar per unit (SVG).
    fn area_blocks(&self, run: &area::AreaRun) -> Result<Option<String>>;
    /// Total GE per unit against vector width (SVG).
    fn area_series(&self, series: &[(i64, area::AreaRun)]) -> Result<Option<String>>;
}

/// No charts.
pub struct NoCharts;

impl Charts for NoCharts {
    fn pareto(&self, _: &sweep::ParetoChart) -> Result<Option<(String, Vec<u8>)>> {
        Ok(None)
    }
    fn area_blocks(&self, _: &area::AreaRun) -> Result<Option<String>> {
        Ok(None)
    }
    fn area_series(&self, _: &[(i64, area::AreaRun)]) -> Result<Option<String>> {
        Ok(None)
    }
}

/// The analytic GE of a config's unit, its pipeline registers included (the estimate the
/// size bound, `fit` and `attribute` use).
pub fn unit_ge(cfg: &Resolved, unit: Unit) -> Result<f64> {
    let net = ir::Netlist::build(cfg, unit)?;
    let sched = rtlgen::pipeline::schedule(cfg, &net)?;
    Ok(rtlgen::analytic::pipelined_unit_ge(&net, &sched))
}

/// A unit estimated past this many gate equivalents is refused without `allow_large`.
pub const MAX_UNIT_GE: f64 = 1.0e6;

/// A progress bar on stderr for `total` steps; hidden for short runs.
pub fn progress(total: u64, what: &str) -> ProgressBar {
    if total < 200_000 {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(total);
    pb.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({per_sec}, eta {eta})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    pb.set_message(what.to_string());
    pb
}

/// Load a config file, refusing a pipeline no unit can meet and (unless
/// `limits.allow_large`) a unit past [`MAX_UNIT_GE`].
pub fn load(path: &Path, limits: Limits) -> Result<Resolved> {
    let cfg = config::load_with(path, limits)?;
    check_pipeline(&cfg, path)?;
    if !limits.allow_large {
        for &unit in &cfg.units {
            let ge = unit_ge(&cfg, unit)?;
            if ge > MAX_UNIT_GE {
                anyhow::bail!(
                    "{}: the {unit} unit would be about {:.1}M GE (the analytic estimate; \
                     the default config's is about 0.2M), past the {:.0}M GE bound; \
                     narrow its widths, or pass --allow-large to build it anyway",
                    path.display(),
                    ge / 1e6,
                    MAX_UNIT_GE / 1e6
                );
            }
        }
    }
    Ok(cfg)
}

/// Refuse a `[pipeline]` section no unit can meet, naming the key and its line.
pub fn check_pipeline(cfg: &Resolved, path: &Path) -> Result<()> {
    for &unit in &cfg.units {
        let net = ir::Netlist::build(cfg, unit)?;
        if let Err(e) = rtlgen::pipeline::schedule(cfg, &net) {
            let key = match e {
                rtlgen::pipeline::PipelineError::OpTooSlow { .. } => "pipeline.clock_ps",
                rtlgen::pipeline::PipelineError::Contradiction { .. } => "pipeline.stages",
            };
            let text = config::read_source(path)
                .map(|s| s.text)
                .unwrap_or_default();
            let line = config::key_line(&text, key)
                .map(|l| l.to_string())
                .unwrap_or_else(|| "?".into());
            anyhow::bail!("{}:{line}: key `{key}`: {e}", path.display());
        }
    }
    Ok(())
}

/// The quantized fragments of a scene, as vectors for `unit`.
pub fn scene_vectors(
    path: &Path,
    cfg: &Resolved,
    unit: Unit,
    limits: Limits,
) -> Result<Vec<Vec<i128>>> {
    let sc = scene::format::load_with(path, limits.allow_large)?;
    let prep = scene::render::prepare(&sc, cfg)?;
    Ok(prep.vectors(unit))
}
