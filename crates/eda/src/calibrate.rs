//! Calibration of the delay model to one cell library: every case of
//! [`rtlgen::delay::calibration_cases`] synthesized alone with the area flow's script and
//! timed by OpenSTA, a bank of flip-flops for clock-to-Q and setup, and the model's op
//! classes scaled to fit. The model itself is data in `rtlgen`; only the measurement
//! needs the tools.
//!
//! A fit is cached under the library's mapping hash ([`mapping_hash`]), so each
//! library is calibrated once per machine; the built-in library's ships with the binary.

use crate::liberty::Liberty;
use crate::Error;
use rtlgen::delay::{self, Calibration, Case, Measured, Scales};
use rtlgen::verilog::RtlFile;
use std::path::{Path, PathBuf};

/// The library's content hash with the cells excluded from mapping and the ABC script
/// used: what a netlist mapped to it, and so a delay calibration, depends on.
pub fn mapping_hash(liberty: &Liberty) -> String {
    use sha2::{Digest, Sha256};
    let mut key = format!("{}\n{}", liberty.hash, crate::synth::abc_script(liberty));
    for e in &liberty.excluded {
        key.push('\n');
        key.push_str(&e.cell);
    }
    Sha256::digest(key.as_bytes())
        .iter()
        .take(6)
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// A fit and the measurements it was fitted to.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Fit {
    pub calibration: Calibration,
    /// Each op case: the built-in model's delay (before scaling) against OpenSTA's.
    pub cases: Vec<Measured>,
    /// The chains, with the fitted model: what the guard band is taken from.
    pub chains: Vec<Measured>,
    pub yosys: String,
    pub sta: String,
    pub seconds: f64,
}

/// Where a library's calibration is cached.
pub fn cache_path(liberty: &Liberty) -> PathBuf {
    crate::workdir::cache_dir()
        .join("calibration")
        .join(format!(
            "{}-{}.json",
            file_stem(liberty),
            mapping_hash(liberty)
        ))
}

fn file_stem(liberty: &Liberty) -> String {
    let n = if liberty.name.is_empty() {
        "library"
    } else {
        &liberty.name
    };
    n.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

/// Read a calibration file (a bare [`Calibration`] or a whole [`Fit`]) and check that it
/// belongs to `liberty`.
pub fn read(path: &Path, liberty: &Liberty) -> Result<Calibration, Error> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| Error::CalibrationRead {
        path: shown.clone(),
        why: e.to_string(),
    })?;
    let cal = serde_json::from_str::<Fit>(&text)
        .map(|f| f.calibration)
        .or_else(|_| serde_json::from_str::<Calibration>(&text))
        .map_err(|e| Error::CalibrationRead {
            path: shown.clone(),
            why: e.to_string(),
        })?;
    if cal.library_hash != mapping_hash(liberty) {
        return Err(Error::WrongLibrary {
            path: shown,
            library: cal.library,
            found: cal.library_hash,
            want_name: liberty.label(),
            want: mapping_hash(liberty),
        });
    }
    Ok(cal)
}

/// The calibration for `liberty`: the shipped one for the built-in library, else the cached
/// fit, else a new fit (minutes of synthesis; `progress` is told each case done).
pub fn for_library(
    liberty: &Liberty,
    work: &Path,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Calibration, Error> {
    if liberty.built_in {
        return Ok(Calibration::built_in());
    }
    let cached = cache_path(liberty);
    if cached.exists() {
        if let Ok(c) = read(&cached, liberty) {
            return Ok(c);
        }
    }
    let fit = fit(liberty, work, progress)?;
    save(&fit, &cached)?;
    Ok(fit.calibration)
}

/// Write a fit atomically.
pub fn save(fit: &Fit, path: &Path) -> Result<(), Error> {
    let write = |source| Error::Write {
        path: path.display().to_string(),
        source,
    };
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).map_err(write)?;
    }
    let text = serde_json::to_string_pretty(fit).expect("a fit serializes") + "\n";
    hwmodel::outfile::write_atomic(path, text.as_bytes()).map_err(write)
}

/// The register case: a bank of D flip-flops between ports.
const REGISTER_CASE: &str =
    "module calibration_register(input clk, input [7:0] d, output [7:0] q);\n\
    reg [7:0] r;\n\
    always @(posedge clk) r <= d;\n\
    assign q = r;\n\
    endmodule\n";

/// Synthesize every case with the area flow (two at a time) and return each mapped
/// netlist, renamed to a module of its own.
fn synthesize_cases(
    cases: &[Case],
    liberty: &Liberty,
    work: &Path,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<(String, String)>, Error> {
    // The config only names the cases' headers.
    let cfg = hwmodel::config::parse(
        hwmodel::config::built_in("minimal").expect("a built-in config"),
        "minimal",
        "minimal",
    )
    .expect("the built-in config parses");
    let cal = Calibration::built_in();
    let done = std::sync::atomic::AtomicUsize::new(0);
    crate::parallel::each(cases, |k, c| {
        let sched = rtlgen::pipeline::Schedule::combinational(&c.net, &cal);
        let rtl = rtlgen::verilog::emit_scheduled(&cfg, &c.net, sched)
            .map_err(|e| Error::rtl(c.net.unit, e))?;
        let r = crate::synth::synthesize(
            &rtl.files,
            &rtl.top,
            liberty,
            &work.join(format!("case{k:03}")),
        )
        .map(|cost| {
            let name = format!("calibration_case{k:03}");
            let text = cost.netlist.named(&name);
            (name, text)
        });
        progress(
            done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1,
            cases.len(),
        );
        r
    })
    .into_iter()
    .collect()
}

/// Time each case with OpenSTA beside the model's delay for it under `cal`.
pub fn measure(
    cases: &[Case],
    cal: &Calibration,
    liberty: &Liberty,
    work: &Path,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<Measured>, Error> {
    let netlists = synthesize_cases(cases, liberty, work, progress)?;
    let timed = crate::sta::combinational_delays(&netlists, liberty, &work.join("sta"))?;
    Ok(cases
        .iter()
        .zip(timed)
        .map(|(c, t)| Measured {
            name: c.name.clone(),
            class: delay::case_class(c).map(str::to_string),
            model_ps: rtlgen::pipeline::Schedule::combinational(&c.net, cal).unpipelined_ps,
            timed_ps: t,
        })
        .collect())
}

/// Fit the model to `liberty`: each op class's scale is the geometric mean of OpenSTA's
/// delay over the model's on that class's cases (so the relative error is balanced
/// between fast and slow cases); clock-to-Q and setup come from a flip-flop bank; the
/// guard band is the fitted model's mean underestimate on the chains plus 3%.
pub fn fit(
    liberty: &Liberty,
    work: &Path,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Fit, Error> {
    fit_with(
        liberty,
        delay::calibration_cases(),
        delay::chain_cases(),
        work,
        progress,
    )
}

/// [`fit`] over given op cases and chains (a class with no case keeps the scale 1).
pub fn fit_with(
    liberty: &Liberty,
    op_cases: Vec<Case>,
    chain_cases: Vec<Case>,
    work: &Path,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Fit, Error> {
    let t = std::time::Instant::now();
    let one = Calibration {
        library: if liberty.name.is_empty() {
            liberty.label()
        } else {
            liberty.name.clone()
        },
        library_hash: mapping_hash(liberty),
        scale: Scales::ONE,
        clk_to_q_ps: 0.0,
        setup_ps: 0.0,
        guard: 0.0,
    };
    let n = op_cases.len() + chain_cases.len();
    let n_ops = op_cases.len();
    let all: Vec<Case> = op_cases.into_iter().chain(chain_cases).collect();
    let measured = measure(&all, &one, liberty, work, &|k, _| progress(k, n + 1))?;
    let chain_nets: Vec<Case> = all.into_iter().skip(n_ops).collect();
    let mut measured = measured;
    let chains = measured.split_off(n_ops);
    let cases = measured;

    let mut scale = Scales::ONE;
    for class in delay::CLASSES {
        let logs: Vec<f64> = cases
            .iter()
            .filter(|m| m.class.as_deref() == Some(class) && m.model_ps > 0.0)
            .map(|m| (m.timed_ps / m.model_ps).ln())
            .collect();
        if !logs.is_empty() {
            scale.set(class, (logs.iter().sum::<f64>() / logs.len() as f64).exp());
        }
    }

    let reg = crate::synth::synthesize(
        &[RtlFile {
            module: "calibration_register".into(),
            text: REGISTER_CASE.into(),
        }],
        "calibration_register",
        liberty,
        &work.join("register"),
    )?;
    let (clk_to_q_ps, setup_ps) = crate::sta::register_timing(
        "calibration_register",
        reg.netlist.text(),
        liberty,
        &work.join("register"),
    )?;
    progress(n + 1, n + 1);

    let mut calibration = Calibration {
        scale,
        clk_to_q_ps,
        setup_ps,
        ..one
    };
    // The chains under the fitted model: the guard band covers their worst underestimate.
    let chains: Vec<Measured> = chains
        .into_iter()
        .zip(chain_nets)
        .map(|(m, c)| Measured {
            model_ps: rtlgen::pipeline::Schedule::combinational(&c.net, &calibration)
                .unpipelined_ps,
            ..m
        })
        .collect();
    // The mean underestimate, not the worst: one short chain's miss would otherwise set
    // the band for every stage, and timing closure widens it where a stage needs more.
    let under: f64 = chains
        .iter()
        .map(|m| (1.0 - m.ratio()).max(0.0))
        .sum::<f64>()
        / chains.len().max(1) as f64;
    calibration.guard = (under + 0.03).clamp(0.05, 0.2);
    Ok(Fit {
        calibration,
        cases,
        chains,
        yosys: crate::tools::find(crate::tools::Tool::Yosys)
            .map(|t| t.version)
            .unwrap_or_default(),
        sta: crate::tools::find(crate::tools::Tool::Sta)
            .map(|t| t.version)
            .unwrap_or_default(),
        seconds: t.elapsed().as_secs_f64(),
    })
}
