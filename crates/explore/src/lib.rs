//! Design-space exploration over bumpmux's core: what the CLI's `sweep`, `fit`,
//! `attribute`, `soak`, `clocks`, `area`, `bench` and the report commands compute.
//!
//! Everything here takes its options as values (the size [`Limits`], the chart drawer, an
//! output callback) and returns typed, serde-able results; the `bumpmux` binary only
//! parses arguments, prints and draws. So each piece is testable without the binary.

pub mod area;
mod area_report;
pub mod attribute;
pub mod bench;
pub mod clocks;
pub mod edit;
pub mod energy;
pub mod equiv;
pub mod error;
pub mod fit;
pub mod reliability;
pub mod silicon;
pub mod soak;
pub mod sweep;
pub mod synthesis;
pub mod tradeoff;

pub use crate::error::{Error, Result};
use hwmodel::config::{self, Limits};
use hwmodel::{Resolved, Unit};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::Path;

/// What every exploration shares with the command line: the size limits and the cell
/// library synthesis maps to. Passed by value.
#[derive(Debug, Clone)]
pub struct Setup {
    pub limits: Limits,
    /// The cell library Yosys maps to and gate-level simulation models.
    pub liberty: eda::liberty::Liberty,
    /// A calibration file that pins the delay model's fit (`--calibration`).
    pub calibration_file: Option<std::path::PathBuf>,
    /// The delay model's fit to `liberty`, read or fitted on first use.
    calibration: std::sync::Arc<std::sync::OnceLock<rtlgen::delay::Calibration>>,
    /// Register placements timing closure may try per unit (`--placements`).
    pub placements: usize,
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
        Ok(Setup {
            limits,
            liberty,
            calibration_file: None,
            calibration: Default::default(),
            placements: synthesis::MAX_PLACEMENTS,
        })
    }
    /// The same setup with timing closure held to `n` placements per unit (at least one).
    pub fn with_placements(mut self, n: usize) -> Setup {
        self.placements = n.max(1);
        self
    }
    /// The same setup with this calibration in use.
    pub fn with_fixed_calibration(mut self, cal: rtlgen::delay::Calibration) -> Setup {
        self.calibration = std::sync::Arc::new(std::sync::OnceLock::from(cal));
        self
    }
    /// The same setup with the delay calibration pinned to a file.
    pub fn with_calibration_file(mut self, file: Option<&Path>) -> Setup {
        self.calibration_file = file.map(Path::to_path_buf);
        self.calibration = Default::default();
        self
    }
    /// The delay model's fit to the library in use: the file given, the shipped fit of the
    /// built-in library, the cached fit, or a new one (minutes of synthesis, with a
    /// progress bar). What `clock_ps` is read through.
    pub fn calibration(&self) -> Result<rtlgen::delay::Calibration> {
        if let Some(c) = self.calibration_at_hand()? {
            return Ok(c);
        }
        let cached = eda::calibrate::cache_path(&self.liberty);
        eprintln!(
            "calibrating the delay model to {} (once; cached in {})",
            self.liberty.label(),
            cached.display()
        );
        let fit = self.fit_calibration()?;
        eda::calibrate::save(&fit, &cached)?;
        Ok(self.calibration.get_or_init(|| fit.calibration).clone())
    }
    /// The library's fit when one is at hand without fitting: the file given, the shipped
    /// fit of the built-in library, or the cached fit. `None` when the cache has none.
    fn calibration_at_hand(&self) -> Result<Option<rtlgen::delay::Calibration>> {
        if let Some(c) = self.calibration.get() {
            return Ok(Some(c.clone()));
        }
        let cal = match &self.calibration_file {
            Some(f) => eda::calibrate::read(f, &self.liberty)?,
            None if self.liberty.built_in => rtlgen::delay::Calibration::built_in(),
            None => match eda::calibrate::read(
                &eda::calibrate::cache_path(&self.liberty),
                &self.liberty,
            ) {
                Ok(c) => c,
                Err(_) => return Ok(None),
            },
        };
        Ok(Some(self.calibration.get_or_init(|| cal).clone()))
    }
    /// The calibration a config's registers are placed by: the library's when the config
    /// pipelines (a clock target is in the library's ps, fitted on first use). Unpipelined
    /// it places nothing, so no fit is made for it: the library's is used when one is at
    /// hand (a `--calibration` file or the cache), so that the model's delay columns are
    /// in the library's ps, and otherwise the built-in one.
    pub fn calibration_for(&self, cfg: &Resolved) -> Result<rtlgen::delay::Calibration> {
        if cfg.pipeline_clock_ps.is_some() || cfg.pipeline_stages.is_some_and(|s| s > 0) {
            return self.calibration();
        }
        Ok(self
            .calibration_at_hand()?
            .unwrap_or_else(rtlgen::delay::Calibration::built_in))
    }
    /// Fit the delay model to the library in use now, with a progress bar.
    pub fn fit_calibration(&self) -> Result<eda::calibrate::Fit> {
        let work = tempfile::tempdir()?;
        let pb = ProgressBar::new(1);
        pb.set_style(
            ProgressStyle::with_template("calibrating [{bar:40}] {pos}/{len} cases ({eta})")
                .expect("valid template")
                .progress_chars("=> "),
        );
        let fit = eda::calibrate::fit(&self.liberty, work.path(), &|k, n| {
            pb.set_length(n as u64);
            pb.set_position(k as u64);
        });
        pb.finish_and_clear();
        Ok(fit?)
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

/// A drawer's own failure, whatever its plotting library reports.
pub type ChartError = Box<dyn std::error::Error + Send + Sync>;

/// Draws a report's charts. The CLI draws with plotters; [`NoCharts`] draws none (the
/// report then has only its tables), for tests and headless callers.
pub trait Charts {
    /// A Pareto chart as (SVG, PNG).
    fn pareto(&self, chart: &sweep::ParetoChart) -> Result<Option<(String, Vec<u8>)>, ChartError>;
    /// GE per block kind, one bar per unit (SVG).
    fn area_blocks(&self, run: &area::AreaRun) -> Result<Option<String>, ChartError>;
    /// Total GE per unit against vector width (SVG).
    fn area_series(&self, series: &[(i64, area::AreaRun)]) -> Result<Option<String>, ChartError>;
}

/// No charts.
pub struct NoCharts;

impl Charts for NoCharts {
    fn pareto(&self, _: &sweep::ParetoChart) -> Result<Option<(String, Vec<u8>)>, ChartError> {
        Ok(None)
    }
    fn area_blocks(&self, _: &area::AreaRun) -> Result<Option<String>, ChartError> {
        Ok(None)
    }
    fn area_series(&self, _: &[(i64, area::AreaRun)]) -> Result<Option<String>, ChartError> {
        Ok(None)
    }
}

/// The analytic GE of a config's unit, its pipeline registers included (the estimate the
/// size bound, `fit` and `attribute` use).
/// Registers are placed by the built-in library's calibration; [`unit_ge_with`] takes
/// another.
pub fn unit_ge(cfg: &Resolved, unit: Unit) -> Result<f64> {
    unit_ge_with(cfg, unit, &rtlgen::delay::Calibration::built_in())
}

/// [`unit_ge`] with registers placed by the calibration `cal`.
pub fn unit_ge_with(cfg: &Resolved, unit: Unit, cal: &rtlgen::delay::Calibration) -> Result<f64> {
    netlist_ge(cfg, &ir::Netlist::build(cfg, unit)?, cal)
}

/// [`unit_ge_with`] of a unit traced already (`net`, from `cfg`).
pub fn netlist_ge(
    cfg: &Resolved,
    net: &ir::Netlist,
    cal: &rtlgen::delay::Calibration,
) -> Result<f64> {
    let (net, sched) = rtlgen::pipeline::schedule(cfg, net, cal)?;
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

/// Load a config file, refusing a pipeline no unit can meet in the library of `setup` and
/// (unless `limits.allow_large`) a unit past [`MAX_UNIT_GE`].
pub fn load(path: &Path, setup: &Setup) -> Result<Resolved> {
    let limits = setup.limits;
    let cfg = config::load_with(path, limits)?;
    let cal = setup.calibration_for(&cfg)?;
    // Both checks place registers ASAP: whether a placement exists does not depend on
    // the schedule, and ASAP holds at least the min-register schedule's bits, so the
    // size bound errs on the safe side without an LP solve per unit (seconds, for a
    // clock that splits many ops).
    let quick = Resolved {
        pipeline_schedule: Some(config::PipelineSchedule::Asap),
        ..cfg.clone()
    };
    check_pipeline(&quick, path, &cal)?;
    if !limits.allow_large {
        for &unit in &cfg.units {
            let ge = unit_ge_with(&quick, unit, &cal)?;
            if ge > MAX_UNIT_GE {
                crate::error::bail!(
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
pub fn check_pipeline(cfg: &Resolved, path: &Path, cal: &rtlgen::delay::Calibration) -> Result<()> {
    for &unit in &cfg.units {
        let net = ir::Netlist::build(cfg, unit)?;
        if let Err(e) = rtlgen::pipeline::schedule(cfg, &net, cal) {
            let key = match e {
                rtlgen::Error::OpTooSlow(_) => "pipeline.clock_ps",
                rtlgen::Error::Contradiction { .. } => "pipeline.stages",
                // A verifier's breach is a bug, and an LP failure falls back to ASAP
                // inside `schedule`: neither is a fault of the config's keys.
                rtlgen::Error::Invariant { .. }
                | rtlgen::Error::LpSolver(_)
                | rtlgen::Error::LpFractional { .. } => return Err(e.into()),
            };
            let text = config::read_source(path)
                .map(|s| s.text)
                .unwrap_or_default();
            let line = config::key_line(&text, key)
                .map(|l| l.to_string())
                .unwrap_or_else(|| "?".into());
            crate::error::bail!("{}:{line}: key `{key}`: {e}", path.display());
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
