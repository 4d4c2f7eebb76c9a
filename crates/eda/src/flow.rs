//! The whole flow for one unit: trace, emit RTL and testbench, write them, and check the
//! compiled netlist reading against the model's vector files.

use crate::Error;
use hwmodel::vectors::{self, Layout, Model};
use hwmodel::{Resolved, Unit};
use ir::compiled::Compiled;
use ir::Netlist;
use rtlgen::{testbench, verilog};
use std::path::{Path, PathBuf};

/// A unit's RTL and the layout its testbench reads.
pub struct UnitRtl {
    pub net: Netlist,
    pub rtl: verilog::Rtl,
    pub testbench: testbench::Testbench,
}

impl UnitRtl {
    /// What [`crate::readings::check_readings`] reads for this unit: its netlist, RTL and
    /// testbench, simulated in `work` with the stimulus of `BUMPMUX_SEED` and the default
    /// simulator flags (as `sim::simulate_vectors` runs them).
    pub fn subject<'a>(
        &'a self,
        cfg: &'a Resolved,
        work: &'a Path,
    ) -> crate::readings::Subject<'a> {
        crate::readings::Subject {
            cfg,
            unit: self.net.unit,
            net: &self.net,
            rtl: &self.rtl,
            gate_rtl: None,
            testbench: &self.testbench,
            work,
            stimulus: crate::sim::Stimulus::from_env(),
            flags: crate::sim::SimFlags::default(),
        }
    }
}

/// Trace a unit and emit its RTL, placing registers with the built-in library's delay
/// calibration (for a clock target in another library's ps, use [`build_with`]).
pub fn build(cfg: &Resolved, unit: Unit) -> Result<UnitRtl, Error> {
    build_with(cfg, unit, &rtlgen::delay::Calibration::built_in())
}

/// Trace a unit and emit its RTL, placing registers by the delay model's fit `cal` to the
/// library the clock target is in.
pub fn build_with(
    cfg: &Resolved,
    unit: Unit,
    cal: &rtlgen::delay::Calibration,
) -> Result<UnitRtl, Error> {
    if !cfg.has(unit) {
        return Err(Error::UnitNotEnabled {
            unit,
            config: cfg.name.clone(),
        });
    }
    let net = Netlist::build(cfg, unit).map_err(|source| Error::Trace { unit, source })?;
    // The netlist the RTL is printed from: the traced one, or it with ops split across
    // stages for the clock target; the compiled reading checks it against the model.
    let (net, rtl) = verilog::emit(cfg, net, cal).map_err(|e| Error::rtl(unit, e))?;
    let layout = Layout::new(&Model::new(cfg, unit), 0, 0, Vec::new());
    let testbench = testbench::emit(&layout, rtl.latency, &rtl.top);
    Ok(UnitRtl {
        net,
        rtl,
        testbench,
    })
}

/// Write a unit's RTL, testbench and file list into `dir`; returns the files written.
pub fn write_unit(u: &UnitRtl, dir: &Path) -> Result<Vec<PathBuf>, Error> {
    let mut files = u.rtl.files.clone();
    files.push(u.testbench.file.clone());
    let mut paths = crate::workdir::write_files(&files, dir)?;
    let list: String = u
        .rtl
        .files
        .iter()
        .map(|f| format!("{}.v\n", f.module))
        .collect();
    let fl = dir.join("files.f");
    hwmodel::outfile::write_atomic(&fl, list.as_bytes()).map_err(Error::io(&fl))?;
    paths.push(fl);
    // Remove stale modules from an earlier config of the same unit.
    let keep: std::collections::BTreeSet<_> = paths.iter().cloned().collect();
    for e in std::fs::read_dir(dir).map_err(Error::io(dir))? {
        let p = e.map_err(Error::io(dir))?.path();
        if p.extension().is_some_and(|x| x == "v") && !keep.contains(&p) {
            std::fs::remove_file(&p).map_err(Error::io(&p))?;
        }
    }
    Ok(paths)
}

/// The compiled reading as a [`vectors::BatchReading`] for [`write_vectors`].
struct CompiledReading {
    compiled: Compiled,
    flat: Vec<i128>,
}

impl vectors::BatchReading for CompiledReading {
    fn eval_batch(&mut self, rows: &[Vec<i128>]) -> Vec<[i128; 3]> {
        self.compiled.run(rows, &mut self.flat);
        self.flat.chunks(3).map(|o| [o[0], o[1], o[2]]).collect()
    }
}

/// `hwmodel::vectors::write_vectors` with the expected outputs from the compiled netlist
/// reading: the fast way to write a large set. Check it with
/// [`crate::readings::check_model_sample`].
pub fn write_vectors(
    cfg: &Resolved,
    unit: Unit,
    stream: vectors::Stream,
    dir: &Path,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<(Layout, vectors::Summary), Error> {
    if !cfg.has(unit) {
        return Err(Error::UnitNotEnabled {
            unit,
            config: cfg.name.clone(),
        });
    }
    let net = Netlist::build(cfg, unit).map_err(|source| Error::Trace { unit, source })?;
    let compiled = Compiled::new(&net);
    Ok(vectors::write_vectors_with(
        cfg,
        unit,
        stream,
        dir,
        progress,
        &|| {
            Box::new(CompiledReading {
                compiled: compiled.clone(),
                flat: Vec::new(),
            })
        },
    )?)
}

/// The error of the bit-true unit against the f64 reference over the extremes set and
/// `count` seeded random vectors (`vectors::random_chunk`), evaluated by the compiled
/// reading, with one vector in `model_every` re-evaluated by the model, which must agree.
pub fn error_stats(
    cfg: &Resolved,
    unit: Unit,
    count: u64,
    seed: u64,
    model_every: usize,
) -> Result<vectors::Stats, Error> {
    let net = Netlist::build(cfg, unit).map_err(|source| Error::Trace { unit, source })?;
    let mut compiled = Compiled::new(&net);
    let mut model = Model::new(cfg, unit);
    let mut stats = vectors::Stats::default();
    let mut flat = Vec::new();
    let mut rows: Vec<Vec<i128>> = vectors::extremes(&model)
        .into_iter()
        .map(|e| e.raws)
        .collect();
    let chunks = count.div_ceil(vectors::CHUNK as u64);
    let mut seen = 0usize;
    for c in 0..=chunks {
        if c > 0 {
            let len = (count - (c - 1) * vectors::CHUNK as u64).min(vectors::CHUNK as u64);
            rows = vectors::random_chunk(&model, seed, c - 1, len as usize);
        }
        compiled.run(&rows, &mut flat);
        for (k, raws) in rows.iter().enumerate() {
            let got = [flat[3 * k], flat[3 * k + 1], flat[3 * k + 2]];
            if seen.is_multiple_of(model_every.max(1)) {
                let want = model.eval(raws);
                if want != got {
                    let layout = Layout::new(&model, 0, 0, Vec::new());
                    return Err(Error::Disagree {
                        unit,
                        mismatch: crate::readings::Mismatch {
                            reading: crate::readings::Reading::Compiled,
                            vector: seen as u64,
                            detail: None,
                            inputs: crate::readings::named(&layout.inputs, raws),
                            expected: crate::readings::named(&layout.outputs, &want),
                            actual: crate::readings::named(&layout.outputs, &got),
                        }
                        .to_string(),
                    });
                }
            }
            seen += 1;
            let reference =
                hwmodel::reference::output_codes(cfg, &hwmodel::reference::shade(cfg, unit, raws));
            stats.add(&got, &reference);
        }
    }
    stats.finish();
    Ok(stats)
}
