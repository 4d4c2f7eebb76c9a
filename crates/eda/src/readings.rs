//! One comparison of a unit's readings on one vector set. The model (`Eval`, the
//! definition), the compiled netlist reading, the RTL in Icarus or Verilator and the mapped
//! netlist at gate level each read the same `inputs.hex`, and each is held to
//! `expected.hex`. A disagreement is a typed [`Mismatch`]: which reading, which vector, and
//! the inputs, the expected outputs and the reading's own, each decoded by port.

use crate::sim::{self, SimFlags, SimJob, SimResult, Simulator, Stimulus};
use crate::Error;
use hwmodel::fixed::Format;
use hwmodel::vectors::{self, Layout, Model, PortLayout};
use hwmodel::{Resolved, Unit};
use ir::compiled::Compiled;
use ir::Netlist;
use rtlgen::testbench::Testbench;
use rtlgen::verilog::Rtl;
use std::io::BufRead as _;
use std::path::Path;

/// One way of computing a unit's outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reading {
    /// The model, `Eval`: the definition.
    Model,
    /// The netlist IR as a flat program (`ir::compiled`).
    Compiled,
    /// The emitted RTL in a simulator.
    Rtl(Simulator),
    /// The mapped netlist in a simulator, with the library's cell models.
    GateLevel(Simulator),
}

impl std::fmt::Display for Reading {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Reading::Model => write!(f, "model"),
            Reading::Compiled => write!(f, "compiled reading"),
            Reading::Rtl(s) => write!(f, "{}", s.name()),
            Reading::GateLevel(s) => write!(f, "gate-level {}", s.name()),
        }
    }
}

/// Values by port name, in port order.
pub type Ports = Vec<(String, i128)>;

/// The first vector on which a reading departs from the expected outputs.
#[derive(Debug, Clone, PartialEq)]
pub struct Mismatch {
    pub reading: Reading,
    /// The vector's index in the set (0 is the first line of `inputs.hex`).
    pub vector: u64,
    /// What a simulator's testbench said beside the values: the cycle, and why (an X, a
    /// stale valid, a value that differs).
    pub detail: Option<String>,
    pub inputs: Ports,
    pub expected: Ports,
    /// The reading's outputs; empty where it gave none that decode (an X in a simulator).
    pub actual: Ports,
}

/// `raws` by the names of `ports`.
pub(crate) fn named(ports: &[PortLayout], raws: &[i128]) -> Ports {
    ports
        .iter()
        .zip(raws)
        .map(|(p, &r)| (p.name.clone(), r))
        .collect()
}

fn show(ports: &Ports) -> String {
    if ports.is_empty() {
        return "(no value)".into();
    }
    ports
        .iter()
        .map(|(n, r)| format!("{n}={r}"))
        .collect::<Vec<_>>()
        .join(" ")
}

impl std::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "vector {}", self.vector)?;
        if let Some(d) = &self.detail {
            write!(f, " ({d})")?;
        }
        write!(
            f,
            ": inputs {}; expected {}; {} {}",
            show(&self.inputs),
            show(&self.expected),
            self.reading,
            show(&self.actual)
        )
    }
}

impl Mismatch {
    /// The testbench's (or the Verilator harness's) first-mismatch line, `MISMATCH vector
    /// V cycle C: why; inputs HEX expected HEX got HEX`, read through the set's layout.
    /// `None` if the line is not of that shape.
    pub fn from_sim_line(reading: Reading, line: &str, layout: &Layout) -> Option<Mismatch> {
        let rest = line.trim().strip_prefix("MISMATCH vector ")?;
        let (head, values) = rest.split_once("; inputs ")?;
        let (vector, detail) = head.split_once(' ').unwrap_or((head, ""));
        let vector = vector.trim_end_matches(':').parse().ok()?;
        let words: Vec<&str> = values.split_whitespace().collect();
        let (hin, hexp, hgot) = match words.as_slice() {
            [i, "expected", e, "got", g] => (*i, *e, *g),
            _ => return None,
        };
        let ins = port_formats(&layout.inputs);
        let outs = port_formats(&layout.outputs);
        let decode = |h: &str, f: &[Format], p: &[PortLayout]| {
            vectors::unpack_hex(h, f).map(|v| named(p, &v))
        };
        Some(Mismatch {
            reading,
            vector,
            detail: Some(detail.trim().to_string()).filter(|d| !d.is_empty()),
            inputs: decode(hin, &ins, &layout.inputs)?,
            expected: decode(hexp, &outs, &layout.outputs)?,
            // An X or Z in the output does not decode.
            actual: decode(hgot, &outs, &layout.outputs).unwrap_or_default(),
        })
    }
}

/// The formats of a layout's ports.
pub fn port_formats(ports: &[PortLayout]) -> Vec<Format> {
    ports
        .iter()
        .map(|p| {
            Format::new(p.signed, p.width as i64, p.frac as i64, "port")
                .expect("layout formats are valid")
        })
        .collect()
}

/// A vector set on disk (`inputs.hex`, `expected.hex`) and its layout.
#[derive(Debug, Clone, Copy)]
pub struct VectorSet<'a> {
    pub dir: &'a Path,
    pub layout: &'a Layout,
}

/// What a check of one reading found.
#[derive(Debug, Clone)]
pub struct Checked {
    pub reading: Reading,
    /// Vectors that agreed: for the model and the compiled reading, those before the first
    /// mismatch (they stop there); for a simulator, its testbench's passed count.
    pub agreed: u64,
    /// Vectors compared in all: the whole set, or every `every`-th for a sampled model.
    pub compared: u64,
    pub first: Option<Mismatch>,
    /// A simulator's run, for its version, times and reproduction command.
    pub sim: Option<SimResult>,
}

impl Checked {
    /// Every compared vector agreed, and a simulator compared every vector of the set.
    pub fn passed(&self) -> bool {
        let all = match &self.sim {
            Some(r) => r.passed_all(self.compared),
            None => self.agreed == self.compared,
        };
        all && self.first.is_none()
    }
}

/// What the readings are read from, beside the vector set.
pub struct Subject<'a> {
    pub cfg: &'a Resolved,
    pub unit: Unit,
    /// The netlist the RTL was printed from (the compiled reading runs it).
    pub net: &'a Netlist,
    pub rtl: &'a Rtl,
    /// The RTL with every block replaced by its mapped netlist and the cell models
    /// (`gates::gate_level_rtl`), for the gate-level readings.
    pub gate_rtl: Option<&'a Rtl>,
    pub testbench: &'a Testbench,
    /// The simulators' working directory (one folder per reading).
    pub work: &'a Path,
    pub stimulus: Stimulus,
    pub flags: SimFlags,
}

/// Check each of `readings` against the set's expected outputs: the model on every
/// `model_every`-th vector (1: all), the others on every vector. The first mismatch of
/// each is returned, typed; an error is a reading that could not run at all.
pub fn check_readings(
    subject: &Subject,
    set: VectorSet,
    readings: &[Reading],
    model_every: u64,
) -> Result<Vec<Checked>, Error> {
    readings
        .iter()
        .map(|&r| check_one(subject, set, r, model_every))
        .collect()
}

fn check_one(s: &Subject, set: VectorSet, r: Reading, model_every: u64) -> Result<Checked, Error> {
    let sw = |agreed: u64, compared: u64, first: Option<Mismatch>| Checked {
        reading: r,
        agreed,
        compared,
        first,
        sim: None,
    };
    match r {
        Reading::Model => {
            let every = model_every.max(1);
            let (agreed, first) = check_model_sample(s.cfg, s.unit, set, every)?;
            Ok(sw(agreed, set.layout.vectors.div_ceil(every), first))
        }
        Reading::Compiled => {
            let (agreed, first) = check_compiled(s.net, set)?;
            Ok(sw(agreed, set.layout.vectors, first))
        }
        Reading::Rtl(sim) | Reading::GateLevel(sim) => {
            let (rtl, dir) = match r {
                Reading::Rtl(_) => (s.rtl, s.work.to_path_buf()),
                _ => (
                    s.gate_rtl.ok_or(Error::NoGateLevel { unit: s.unit })?,
                    s.work.join("gate_level"),
                ),
            };
            let job = SimJob {
                rtl,
                testbench: s.testbench,
                inputs_hex: &set.dir.join("inputs.hex"),
                expected_hex: &set.dir.join("expected.hex"),
                vectors: set.layout.vectors,
                work: &dir,
                vcd: None,
                stimulus: s.stimulus,
                flags: s.flags,
            };
            let res = sim::simulate(sim, &job)?;
            // A line whose values do not decode (an X in the inputs) keeps its vector and
            // its text; one that names no vector gives no typed mismatch (the counts
            // still fail the check).
            let first = res.first_mismatch.as_deref().and_then(|line| {
                Mismatch::from_sim_line(r, line, set.layout).or_else(|| {
                    let v = line.strip_prefix("MISMATCH vector ")?;
                    Some(Mismatch {
                        reading: r,
                        vector: v.split_whitespace().next()?.parse().ok()?,
                        detail: Some(line.to_string()),
                        inputs: Vec::new(),
                        expected: Vec::new(),
                        actual: Vec::new(),
                    })
                })
            });
            Ok(Checked {
                reading: r,
                agreed: res.passed,
                compared: set.layout.vectors,
                first,
                sim: Some(res),
            })
        }
    }
}

/// The compiled netlist reading against a vector set's expected outputs, on every vector
/// (the sets `write_set` writes come from the model): (agreed, first mismatch).
pub fn check_compiled(net: &Netlist, set: VectorSet) -> Result<(u64, Option<Mismatch>), Error> {
    let mut compiled = Compiled::new(net);
    compare_file(set, 1, Reading::Compiled, &mut |batch| compiled.eval(batch))
}

/// The model (`Eval`, the definition) against a vector set's expected outputs on every
/// `every`-th vector: the check for sets whose expected outputs came from the compiled
/// reading (`flow::write_vectors`). (agreed, first mismatch).
pub fn check_model_sample(
    cfg: &Resolved,
    unit: Unit,
    set: VectorSet,
    every: u64,
) -> Result<(u64, Option<Mismatch>), Error> {
    let mut model = Model::new(cfg, unit);
    compare_file(set, every.max(1), Reading::Model, &mut |batch| {
        batch.iter().map(|v| model.eval(v).to_vec()).collect()
    })
}

/// A reading of a batch of input rows: each row's outputs.
type BatchFn<'a> = dyn FnMut(&[Vec<i128>]) -> Vec<Vec<i128>> + 'a;

/// Read a vector set in batches of 256 (keeping every `every`-th vector) and compare each
/// with `reading`'s outputs.
fn compare_file(
    set: VectorSet,
    every: u64,
    name: Reading,
    reading: &mut BatchFn,
) -> Result<(u64, Option<Mismatch>), Error> {
    let layout = set.layout;
    let fmts = port_formats(&layout.inputs);
    let ofmts = port_formats(&layout.outputs);
    let open = |f: &str| -> Result<std::io::BufReader<std::fs::File>, Error> {
        let p = set.dir.join(f);
        Ok(std::io::BufReader::new(
            std::fs::File::open(&p).map_err(Error::read(&p))?,
        ))
    };
    let (ins, exp) = (open("inputs.hex")?, open("expected.hex")?);
    let mut batch = Vec::with_capacity(256);
    let mut want = Vec::with_capacity(256);
    let mut index = Vec::with_capacity(256);
    let mut checked = 0u64;
    let mut lines = ins.lines().zip(exp.lines()).enumerate();
    loop {
        batch.clear();
        want.clear();
        index.clear();
        for (k, (i, e)) in lines.by_ref() {
            let k = k as u64;
            let bad = |f: &str| Error::Malformed {
                path: set.dir.join(f).display().to_string(),
                line: k + 1,
            };
            let i = i.map_err(Error::read(set.dir))?;
            let e = e.map_err(Error::read(set.dir))?;
            if !k.is_multiple_of(every) {
                continue;
            }
            batch.push(vectors::unpack_hex(&i, &fmts).ok_or_else(|| bad("inputs.hex"))?);
            want.push(vectors::unpack_hex(&e, &ofmts).ok_or_else(|| bad("expected.hex"))?);
            index.push(k);
            if batch.len() == 256 {
                break;
            }
        }
        if batch.is_empty() {
            return Ok((checked, None));
        }
        let got = reading(&batch);
        for k in 0..batch.len() {
            if got[k] != want[k] {
                return Ok((
                    checked + k as u64,
                    Some(Mismatch {
                        reading: name,
                        vector: index[k],
                        detail: None,
                        inputs: named(&layout.inputs, &batch[k]),
                        expected: named(&layout.outputs, &want[k]),
                        actual: named(&layout.outputs, &got[k]),
                    }),
                ));
            }
        }
        checked += batch.len() as u64;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout() -> Layout {
        let text = hwmodel::config::built_in("minimal").unwrap();
        let cfg = hwmodel::config::parse(text, "minimal", "minimal").unwrap();
        Layout::new(&Model::new(&cfg, Unit::Phong), 0, 1, Vec::new())
    }

    #[test]
    fn a_simulator_line_reads_by_port() {
        let l = layout();
        let hex = |bits: u32, last: &str| {
            let n = bits.div_ceil(4) as usize;
            "0".repeat(n - last.len()) + last
        };
        let line = format!(
            "MISMATCH vector 1029 cycle 11: output differs; inputs {} expected {} got {}",
            hex(l.input_bits, "0"),
            hex(l.output_bits, "1"),
            hex(l.output_bits, "0")
        );
        let m = Mismatch::from_sim_line(Reading::Rtl(Simulator::Icarus), &line, &l).unwrap();
        assert_eq!(m.vector, 1029);
        assert_eq!(m.detail.as_deref(), Some("cycle 11: output differs"));
        let names: Vec<&str> = m.inputs.iter().map(|p| p.0.as_str()).collect();
        let want: Vec<&str> = l.inputs.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, want);
        assert!(m.inputs.iter().all(|p| p.1 == 0));
        // The lowest hex digit is the last output port's low bits.
        assert_eq!(m.expected.last().unwrap().1, 1, "{m}");
        assert_eq!(m.actual.last().unwrap().1, 0, "{m}");

        // An X in the output: the values that decode are kept, the reading's are empty.
        let x = line.replace(&format!("got {}", hex(l.output_bits, "0")), "got xx");
        let m = Mismatch::from_sim_line(Reading::Rtl(Simulator::Icarus), &x, &l).unwrap();
        assert!(m.actual.is_empty() && !m.expected.is_empty(), "{m}");
        assert!(m.to_string().contains("icarus (no value)"), "{m}");

        for bad in [
            "TIMEOUT: 3 of 9 outputs seen",
            "MISMATCH vector x cycle 2: X; inputs 0 expected 0 got 0",
            "MISMATCH vector 3 cycle 2: no values",
        ] {
            assert!(
                Mismatch::from_sim_line(Reading::Rtl(Simulator::Icarus), bad, &l).is_none(),
                "{bad}"
            );
        }
    }
}
