//! `bumpmux gen` and `bumpmux verify`.

use anyhow::{bail, Context, Result};
use hwmodel::vectors::{self, Layout, Model};
use hwmodel::{Resolved, Unit};
use rtlgen::interp::Interpreter;
use rtlgen::ir::Netlist;
use rtlgen::sim::{self, SimJob, Simulator};
use rtlgen::{testbench, verilog};
use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A unit's RTL and the layout its testbench reads.
pub struct UnitRtl {
    pub net: Netlist,
    pub rtl: verilog::Rtl,
    pub testbench: verilog::RtlFile,
}

pub fn build(cfg: &Resolved, unit: Unit) -> Result<UnitRtl> {
    if !cfg.has(unit) {
        bail!("the {unit} unit is not enabled in config `{}` (its [units] section)", cfg.name);
    }
    let net = Netlist::build(cfg, unit).with_context(|| format!("tracing the {unit} datapath"))?;
    let rtl = verilog::emit(cfg, &net);
    let layout = Layout::new(&Model::new(cfg, unit), 0, 0, Vec::new());
    let testbench = testbench::emit(&layout, rtl.latency, &rtl.top);
    Ok(UnitRtl { net, rtl, testbench })
}

/// Write a unit's RTL, testbench and file list into `dir`; returns the files written.
pub fn write_unit(u: &UnitRtl, dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files = u.rtl.files.clone();
    files.push(u.testbench.clone());
    let mut paths = sim::write_files(&files, dir)?;
    let list: String = u.rtl.files.iter().map(|f| format!("{}.v\n", f.module)).collect();
    let fl = dir.join("files.f");
    hwmodel::outfile::write_atomic(&fl, list.as_bytes()).with_context(|| format!("writing {}", fl.display()))?;
    paths.push(fl);
    // Remove stale modules from an earlier config of the same unit.
    let keep: std::collections::BTreeSet<_> = paths.iter().cloned().collect();
    for e in std::fs::read_dir(dir)? {
        let p = e?.path();
        if p.extension().is_some_and(|x| x == "v") && !keep.contains(&p) {
            std::fs::remove_file(&p)?;
        }
    }
    Ok(paths)
}

pub fn cmd_gen(cfg: &Resolved, units: &[Unit], out: &Path) -> Result<()> {
    let mut report = String::new();
    for &unit in units {
        let u = build(cfg, unit)?;
        let dir = out.join(unit.name());
        let paths = write_unit(&u, &dir)?;
        report += &format!(
            "{} {unit}: {} modules, latency {} cycle(s), {} nodes -> {}\n",
            cfg.name,
            u.rtl.files.len(),
            u.rtl.latency,
            u.net.nodes.len(),
            dir.display()
        );
        let _ = paths;
    }
    crate::print_out(&report);
    Ok(())
}

/// Decode a testbench mismatch line into named port values.
fn explain_mismatch(line: &str, layout: &Layout) -> String {
    let words: Vec<&str> = line.split_whitespace().collect();
    let field = |key: &str| words.iter().position(|w| *w == key).and_then(|i| words.get(i + 1)).copied();
    let mut s = format!("  {line}\n");
    let fmts = |ports: &[vectors::PortLayout]| -> Vec<hwmodel::fixed::Format> {
        ports.iter().map(|p| hwmodel::fixed::Format::new(p.signed, p.width as i64, p.frac as i64, "port").expect("port format")).collect()
    };
    if let Some(v) = field("inputs").and_then(|h| vectors::unpack_hex(h, &fmts(&layout.inputs))) {
        s += "  inputs:";
        for (p, raw) in layout.inputs.iter().zip(v) {
            s += &format!(" {}={raw}", p.name);
        }
        s += "\n";
    }
    for (key, what) in [("expected", "expected"), ("got", "got")] {
        if let Some(v) = field(key).and_then(|h| vectors::unpack_hex(h, &fmts(&layout.outputs))) {
            s += &format!("  {what}:");
            for (p, raw) in layout.outputs.iter().zip(v) {
                s += &format!(" {}={raw}", p.name);
            }
            s += "\n";
        }
    }
    s
}

pub struct VerifyOptions<'a> {
    pub count: u64,
    pub seed: u64,
    pub sims: &'a [Simulator],
    pub work: &'a Path,
    pub vcd: bool,
    pub interp: bool,
}

/// Model vs IR interpreter over every vector of a set; returns (checked, first mismatch).
pub fn check_interpreter(net: &Netlist, dir: &Path, layout: &Layout) -> Result<(u64, Option<String>)> {
    let fmts: Vec<hwmodel::fixed::Format> = layout
        .inputs
        .iter()
        .map(|p| hwmodel::fixed::Format::new(p.signed, p.width as i64, p.frac as i64, "port").expect("port format"))
        .collect();
    let ofmts: Vec<hwmodel::fixed::Format> = layout
        .outputs
        .iter()
        .map(|p| hwmodel::fixed::Format::new(p.signed, p.width as i64, p.frac as i64, "port").expect("port format"))
        .collect();
    let open = |f: &str| -> Result<std::io::BufReader<std::fs::File>> {
        Ok(std::io::BufReader::new(std::fs::File::open(dir.join(f)).with_context(|| format!("opening {f}"))?))
    };
    let (ins, exp) = (open("inputs.hex")?, open("expected.hex")?);
    let mut interp = Interpreter::new(net);
    let mut batch = Vec::with_capacity(256);
    let mut want = Vec::with_capacity(256);
    let mut n = 0u64;
    let mut lines = ins.lines().zip(exp.lines());
    loop {
        batch.clear();
        want.clear();
        for (i, e) in lines.by_ref().take(256) {
            batch.push(vectors::unpack_hex(&i?, &fmts).context("malformed inputs.hex line")?);
            want.push(vectors::unpack_hex(&e?, &ofmts).context("malformed expected.hex line")?);
        }
        if batch.is_empty() {
            return Ok((n, None));
        }
        let got = interp.eval(&batch);
        for k in 0..batch.len() {
            if got[k] != want[k] {
                return Ok((n + k as u64, Some(format!("vector {}: inputs {:?} model {:?} interpreter {:?}", n + k as u64, batch[k], want[k], got[k]))));
            }
        }
        n += batch.len() as u64;
    }
}

pub fn cmd_verify(cfg: &Resolved, unit: Unit, o: &VerifyOptions) -> Result<bool> {
    let t_all = Instant::now();
    let u = build(cfg, unit)?;
    let vec_dir = o.work.join("vectors");
    let t = Instant::now();
    let pb = crate::progress(o.count, "vectors");
    let (layout, summary) = vectors::write_set(cfg, unit, o.count, o.seed, &vec_dir, &|n| pb.set_position(n))?;
    pb.finish_and_clear();
    let mut out = format!(
        "{} {unit}: {} vectors ({} extremes + {} random, seed {}), model {:.1} s; latency {} cycle(s)\n",
        cfg.name,
        layout.vectors,
        layout.extremes,
        o.count,
        o.seed,
        t.elapsed().as_secs_f64(),
        u.rtl.latency
    );
    out += &format!("  model vs f64 reference: max {} LSB, {:.2}% exact\n", summary.all.max_err_lsb, summary.all.exact_pct);
    let mut ok = true;
    if o.interp {
        let t = Instant::now();
        let (n, bad) = check_interpreter(&u.net, &vec_dir, &layout)?;
        match bad {
            None => out += &format!("  ir-interpreter: {n} passed, 0 failed ({:.1} s)\n", t.elapsed().as_secs_f64()),
            Some(m) => {
                ok = false;
                out += &format!("  ir-interpreter: MISMATCH at {m}\n");
            }
        }
    }
    let t = Instant::now();
    sim::lint(&u.rtl, &o.work.join("lint"))?;
    out += &format!("  verilator --lint-only -Wall: clean ({:.1} s)\n", t.elapsed().as_secs_f64());
    crate::print_out(&out);
    out.clear();
    for &s in o.sims {
        let job = SimJob {
            rtl: &u.rtl,
            testbench: &u.testbench,
            inputs_hex: &vec_dir.join("inputs.hex"),
            expected_hex: &vec_dir.join("expected.hex"),
            vectors: layout.vectors,
            work: o.work,
            vcd: None,
        };
        let r = sim::simulate(s, &job)?;
        let pass = r.failed == 0 && r.passed == layout.vectors;
        ok &= pass;
        out += &format!(
            "  {:<9} {} passed, {} failed  (build {:.1} s, run {:.1} s; {})\n",
            s.name(),
            r.passed,
            r.failed,
            r.build_secs,
            r.run_secs,
            r.version
        );
        if let Some(m) = &r.first_mismatch {
            out += "  first mismatch:\n";
            out += &explain_mismatch(m, &layout);
            out += &format!("  reproduce: {}\n", r.command);
            if o.vcd {
                let idx: u64 = m.split_whitespace().nth(2).and_then(|x| x.parse().ok()).unwrap_or(0);
                let cycle = idx + 2 + u.rtl.latency as u64;
                let job = SimJob {
                    vcd: Some((cycle.saturating_sub(16), cycle + 16)),
                    work: &o.work.join("vcd"),
                    ..job
                };
                if sim::simulate(Simulator::Icarus, &job).is_ok() {
                    out += &format!("  waveform around the first failure: {}\n", o.work.join("vcd/icarus/wave.vcd").display());
                }
            }
        }
        crate::print_out(&out);
        out.clear();
    }
    crate::print_out(&format!(
        "{}: {} in {:.1} s (work directory {})\n",
        unit,
        if ok { "PASS" } else { "FAIL" },
        t_all.elapsed().as_secs_f64(),
        o.work.display()
    ));
    Ok(ok)
}
