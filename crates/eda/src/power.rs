//! Energy per fragment from simulated activity: a unit's gate-level netlist (mapped
//! blocks, RTL top) run in Icarus on a stream of vectors, one a clock with no bubbles, its
//! every net's edges counted from the VCD, and the energy taken from the one Liberty model:
//!
//! - switching: ½·C·V² per edge, C the input capacitances of the pins the net drives (a
//!   fan-out-of-four load on a unit output);
//! - internal: each cell pin's `internal_power` energy per rising and falling edge (the
//!   mean over the pin's groups), at the net's load and a one-level slew: a cell-driven
//!   net's slew is its driver's output transition at the nominal input slew;
//! - leakage: every cell's leakage over the stream's time at the clock.
//!
//! Icarus gives one VCD identifier to every name of a net (ports included), so a net is
//! an identifier: its load is the sum over the cell pins in scope under it. The top
//! module's pipeline registers are RTL: each bit is counted as the library's D flip-flop
//! (its clock pin on the clock, its data pin on the register's own value, which toggles
//! as its input did one cycle before).
//!
//! The simulation has zero delay, so glitches are not counted: this is the energy of the
//! functional activity, as OpenSTA's propagated activity is.

use crate::liberty::{internal_energy, Cell, Liberty};
use crate::tools::{self, Tool};
use crate::Error;
use rtlgen::testbench::Testbench;
use rtlgen::verilog::Rtl;
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

/// Power of one unit at a clock, and energy per fragment.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Power {
    /// The clock the power is at (ps): one fragment a cycle.
    pub clock_ps: f64,
    /// Cycles counted (one fragment each).
    pub cycles: u64,
    /// Energy per fragment (fJ), by kind.
    pub internal_fj: f64,
    pub switching_fj: f64,
    pub leakage_fj: f64,
    /// Of the switching and internal energy, what the clock net and the flip-flops'
    /// clock pins take (fJ per cycle).
    pub clock_fj: f64,
    /// Net edges counted over the window.
    pub toggles: u64,
    /// Energy per fragment by top-level block instance (fJ; `top` for the top module's
    /// registers and wiring), switching counted where the net is driven.
    pub by_block: BTreeMap<String, f64>,
}

impl Power {
    pub fn energy_fj(&self) -> f64 {
        self.internal_fj + self.switching_fj + self.leakage_fj
    }
    /// Power at the clock (µW): fJ per ps is mW, so × 1000.
    pub fn microwatts(&self, fj: f64) -> f64 {
        fj / self.clock_ps * 1000.0
    }
}

/// A net: its load and its edges.
#[derive(Default, Clone)]
struct Net {
    cap_ff: f64,
    rises: u64,
    falls: u64,
    width: usize,
    /// Whether the net is the clock.
    clock: bool,
    /// The block whose cell (or register) drives it.
    driver_block: Option<String>,
    /// Its first name in the VCD.
    name: String,
}

/// A pin of a cell instance, seen in the VCD.
struct PinRef {
    /// The instance's scope path, which groups its pins.
    inst: String,
    cell: usize,
    pin: String,
    output: bool,
    block: String,
    code: vcd::IdCode,
}

/// Each cell instance's type, from a mapped netlist's instance lines
/// (`sky130_fd_sc_hd__nand2_1 _123_ (`).
fn instances(netlist: &str, liberty: &Liberty) -> HashMap<String, String> {
    let mut m = HashMap::new();
    for l in netlist.lines() {
        let mut w = l.split_whitespace();
        let (Some(cell), Some(inst)) = (w.next(), w.next()) else {
            continue;
        };
        if liberty.cell(cell).is_some() {
            m.insert(inst.trim_start_matches('\\').to_string(), cell.to_string());
        }
    }
    m
}

/// Run the `vectors` vectors of `vec_dir` through `rtl` (the gate-level unit, cell models
/// included) in Icarus and measure its power at `clock_ps`, over the vectors after the
/// first `skip` (the extremes the vector files open with).
#[allow(clippy::too_many_arguments)]
pub fn measure(
    rtl: &Rtl,
    testbench: &Testbench,
    netlists: &BTreeMap<String, String>,
    liberty: &Liberty,
    vec_dir: &Path,
    vectors: u64,
    skip: u64,
    clock_ps: f64,
    dir: &Path,
) -> Result<Power, Error> {
    let iv = tools::find(Tool::Iverilog)?;
    let vvp = tools::find(Tool::Vvp)?;
    let mut files = rtl.files.clone();
    files.push(testbench.file.clone());
    let paths = crate::workdir::write_files(&files, dir)?;
    let names: Vec<String> = paths
        .iter()
        .map(|p| p.file_name().expect("file").to_string_lossy().into_owned())
        .collect();
    let tb = testbench.file.module.as_str();
    let param = format!("-P{tb}.N={vectors}");
    let mut args = vec![
        "-g2005",
        "-s",
        tb,
        "-o",
        "power.vvp",
        param.as_str(),
        "-DBUMPMUX_VCD",
    ];
    args.extend(names.iter().map(String::as_str));
    tools::run(&iv, &args, dir, "iverilog.log")?;
    let abs = |p: &Path| {
        std::fs::canonicalize(p)
            .unwrap_or_else(|_| p.to_path_buf())
            .display()
            .to_string()
    };
    // Vectors go in from cycle 3, one a cycle: count a window inside the stream, after
    // the skipped vectors have left the pipeline.
    let from = 8 + skip + rtl.latency as u64;
    let to = (vectors + 2).max(from + 1);
    let run = [
        "-n".to_string(),
        "power.vvp".into(),
        format!("+VEC={}", abs(&vec_dir.join("inputs.hex"))),
        format!("+EXP={}", abs(&vec_dir.join("expected.hex"))),
        "+BUBBLE=0".into(),
        "+RESET_AT=-1".into(),
        format!("+VCD_FROM={from}"),
        format!("+VCD_TO={to}"),
    ];
    let ra: Vec<&str> = run.iter().map(String::as_str).collect();
    let out = tools::run(&vvp, &ra, dir, "vvp.log")?;
    let text = String::from_utf8_lossy(&out.stdout);
    let passed = text
        .lines()
        .find_map(|l| l.strip_suffix(" failed"))
        .and_then(|l| l.split_whitespace().next())
        .and_then(|n| n.parse::<u64>().ok())
        .unwrap_or(0);
    if passed != vectors {
        return Err(Error::PowerMismatch {
            passed,
            vectors,
            log: dir.join("vvp.log").display().to_string(),
        });
    }
    let cycles = to - from;
    let design = Design {
        blocks: rtl
            .instances()
            .into_iter()
            .filter_map(|(module, inst)| {
                netlists.get(&module).map(|t| (inst, instances(t, liberty)))
            })
            .collect(),
        top: netlists
            .get(&rtl.top)
            .map(|t| instances(t, liberty))
            .unwrap_or_default(),
        outputs: rtl
            .top_module()
            .ports
            .iter()
            .filter(|p| p.dir == rtlgen::rtl::Dir::Out)
            .map(|p| p.name.clone())
            .collect(),
    };
    price(&dir.join("wave.vcd"), &design, liberty, cycles, clock_ps)
}

/// What the VCD's scopes are: under the design's scope (`dut`), each block instance's
/// cells (instance name to cell), the top module's own cells, and its output ports.
/// Registers of the top module's RTL are counted as the library's D flip-flop.
#[derive(Debug, Clone, Default)]
pub struct Design {
    pub blocks: HashMap<String, HashMap<String, String>>,
    pub top: HashMap<String, String>,
    pub outputs: Vec<String>,
}

impl Design {
    /// The cells of a netlist that is the whole design (a top module of cells).
    pub fn flat(netlist: &str, outputs: &[&str], liberty: &Liberty) -> Design {
        Design {
            blocks: HashMap::new(),
            top: instances(netlist, liberty),
            outputs: outputs.iter().map(|s| s.to_string()).collect(),
        }
    }
}

/// Price the edges of a VCD dumped over `cycles` clocks of `clock_ps` (from `$dumpvars` on,
/// the design as the second scope level): energy per cycle by kind.
pub fn price(
    vcd_path: &Path,
    design: &Design,
    liberty: &Liberty,
    cycles: u64,
    clock_ps: f64,
) -> Result<Power, Error> {
    let cells: Vec<&Cell> = liberty.cells.iter().collect();
    let cell_index: HashMap<&str, usize> = cells
        .iter()
        .enumerate()
        .map(|(k, c)| (c.name.as_str(), k))
        .collect();
    let top_cells = &design.top;
    let top_outputs = &design.outputs;
    let dff = liberty
        .flip_flops
        .iter()
        .filter_map(|f| liberty.cell(f))
        .filter(|c| c.inputs.len() == 2 && c.outputs.len() == 1)
        .min_by(|a, b| a.area.total_cmp(&b.area))
        .ok_or(Error::NoFlipFlop)?;

    let read_err = |why: String| Error::Unreadable {
        path: vcd_path.display().to_string(),
        why,
    };
    let f = std::fs::File::open(vcd_path).map_err(|e| read_err(e.to_string()))?;
    let mut parser = vcd::Parser::new(std::io::BufReader::new(f));
    let header = parser.parse_header().map_err(|e| read_err(e.to_string()))?;

    let mut nets: HashMap<vcd::IdCode, Net> = HashMap::new();
    let mut pins: Vec<PinRef> = Vec::new();
    // Top-module registers: (code, width).
    let mut top_regs: Vec<(vcd::IdCode, usize)> = Vec::new();
    let mut outputs_top: Vec<vcd::IdCode> = Vec::new();

    // Walk the scopes: tb > dut > (block instance > cell instance).
    fn walk<'a>(
        items: &'a [vcd::ScopeItem],
        path: &mut Vec<String>,
        f: &mut dyn FnMut(&[String], &'a vcd::Var),
    ) {
        for it in items {
            match it {
                vcd::ScopeItem::Scope(s) => {
                    path.push(s.identifier.trim_start_matches('\\').trim().to_string());
                    walk(&s.items, path, f);
                    path.pop();
                }
                vcd::ScopeItem::Var(v) => f(path, v),
                _ => {}
            }
        }
    }
    // The nets inside a cell model that join its primitives: the cell's own wiring, not
    // nets of the netlist (its output pin's edges are the cell's).
    let mut inside_cells: std::collections::HashSet<vcd::IdCode> = Default::default();
    let mut visit = |path: &[String], v: &vcd::Var| {
        let name = v.reference.trim_start_matches('\\').trim().to_string();
        let in_cell = path.len() >= 4 || (path.len() == 3 && top_cells.contains_key(&path[2]));
        if in_cell && name.starts_with(crate::cell_models::CELL_NET_PREFIX) {
            inside_cells.insert(v.code);
            return;
        }
        let net = nets.entry(v.code).or_default();
        if net.name.is_empty() {
            net.name = format!("{}.{name}", path.join("."));
        }
        net.width = net.width.max(v.size as usize);
        // path: [tb, dut, ...]
        match path.len() {
            3 if top_cells.contains_key(&path[2]) => {
                let c = cell_index[top_cells[&path[2]].as_str()];
                let cell = cells[c];
                let output = cell.outputs.iter().any(|o| o.name == name);
                if output || cell.input(&name).is_some() {
                    pins.push(PinRef {
                        inst: path[2].clone(),
                        cell: c,
                        pin: name,
                        output,
                        block: "top".into(),
                        code: v.code,
                    });
                }
            }
            2 => {
                if name == "clk" {
                    net.clock = true;
                }
                if v.var_type == vcd::VarType::Reg {
                    top_regs.push((v.code, v.size as usize));
                    net.driver_block.get_or_insert_with(|| "top".into());
                }
                if top_outputs.contains(&name) {
                    outputs_top.push(v.code);
                }
            }
            4 => {
                // The printer names a block's instance `u_<block>`.
                let (block, inst) = (&path[2], &path[3]);
                let block = design
                    .blocks
                    .get_key_value(block.as_str())
                    .or_else(|| design.blocks.get_key_value(block.trim_start_matches("u_")))
                    .map(|(k, _)| k)
                    .unwrap_or(block);
                let Some(cell) = design
                    .blocks
                    .get(block)
                    .and_then(|i| i.get(inst))
                    .and_then(|c| cell_index.get(c.as_str()).copied())
                else {
                    return;
                };
                let c = cells[cell];
                let output = c.outputs.iter().any(|o| o.name == name);
                if !output && c.input(&name).is_none() {
                    return;
                }
                pins.push(PinRef {
                    inst: format!("{block}.{inst}"),
                    cell,
                    pin: name,
                    output,
                    block: block.clone(),
                    code: v.code,
                });
            }
            _ => {}
        }
    };
    let mut path = Vec::new();
    walk(&header.items, &mut path, &mut visit);

    // Loads: every input pin under its net, a fan-out-of-four load on unit outputs, and
    // the top registers' clock and data pins.
    let cap = liberty.cap_unit_ff;
    let pin_cap = |c: &Cell, p: &str| c.input(p).map_or(0.0, |i| i.capacitance) * cap;
    let dff_clk = dff.inputs.iter().find(|p| p.clock).map(|p| p.name.clone());
    let dff_d = dff.inputs.iter().find(|p| !p.clock).map(|p| p.name.clone());
    for p in &pins {
        let c = cells[p.cell];
        let n = nets.get_mut(&p.code).expect("every var has a net");
        if p.output {
            n.driver_block = Some(p.block.clone());
        } else {
            n.cap_ff += pin_cap(c, &p.pin);
        }
    }
    let reg_bits: usize = top_regs.iter().map(|r| r.1).sum();
    if let Some(clk) = nets.values_mut().find(|n| n.clock) {
        clk.cap_ff += reg_bits as f64 * dff_clk.as_deref().map_or(0.0, |p| pin_cap(dff, p));
    }
    for &(code, w) in &top_regs {
        let n = nets.get_mut(&code).expect("register net");
        n.cap_ff +=
            dff_d.as_deref().map_or(0.0, |p| pin_cap(dff, p)) * (w as f64 / n.width.max(1) as f64);
    }
    let load = liberty.fo4_load() * cap;
    for code in &outputs_top {
        if let Some(n) = nets.get_mut(code) {
            n.cap_ff += load * n.width as f64;
        }
    }

    // Edges, per net, from the value changes.
    let mut last: HashMap<vcd::IdCode, Vec<vcd::Value>> = HashMap::new();
    fn count(
        last: &mut HashMap<vcd::IdCode, Vec<vcd::Value>>,
        code: vcd::IdCode,
        new: &[vcd::Value],
        nets: &mut HashMap<vcd::IdCode, Net>,
    ) {
        let prev = last.entry(code).or_insert_with(|| new.to_vec());
        if prev.len() != new.len() {
            *prev = new.to_vec();
            return;
        }
        let n = nets.entry(code).or_default();
        for (a, b) in prev.iter().zip(new) {
            match (a, b) {
                (vcd::Value::V0, vcd::Value::V1) => n.rises += 1,
                (vcd::Value::V1, vcd::Value::V0) => n.falls += 1,
                _ => {}
            }
        }
        prev.copy_from_slice(new);
    }
    let mut dumping = false;
    for cmd in parser {
        let cmd = cmd.map_err(|e| read_err(e.to_string()))?;
        match cmd {
            vcd::Command::Begin(vcd::SimulationCommand::Dumpvars) => dumping = true,
            vcd::Command::Begin(vcd::SimulationCommand::Dumpoff) => dumping = false,
            vcd::Command::End(vcd::SimulationCommand::Dumpvars) => dumping = false,
            vcd::Command::ChangeScalar(code, _) | vcd::Command::ChangeVector(code, _)
                if inside_cells.contains(&code) => {}
            vcd::Command::ChangeScalar(code, v) => {
                // The $dumpvars block sets the initial values; edges come after it.
                if dumping {
                    last.insert(code, vec![v]);
                } else {
                    count(&mut last, code, &[v], &mut nets);
                }
            }
            vcd::Command::ChangeVector(code, v) => {
                // The VCD drops leading zeros: widen to the net's width.
                let w = nets.get(&code).map_or(v.len(), |n| n.width);
                let mut bits: Vec<vcd::Value> = v.iter().collect();
                if bits.len() < w {
                    let pad = if bits.first() == Some(&vcd::Value::X) {
                        vcd::Value::X
                    } else {
                        vcd::Value::V0
                    };
                    let mut full = vec![pad; w - bits.len()];
                    full.extend(bits);
                    bits = full;
                }
                if dumping {
                    last.insert(code, bits);
                } else {
                    count(&mut last, code, &bits, &mut nets);
                }
            }
            _ => {}
        }
    }

    let v2 = liberty.voltage * liberty.voltage;
    let slew = liberty.nominal_slew();
    let per = cycles.max(1) as f64;
    let mut p = Power {
        clock_ps,
        cycles,
        ..Power::default()
    };
    let add_block = |b: &str, e: f64, p: &mut Power| {
        *p.by_block.entry(b.to_string()).or_insert(0.0) += e / per;
    };
    for n in nets.values() {
        let edges = n.rises + n.falls;
        p.toggles += edges;
        let e = 0.5 * n.cap_ff * v2 * edges as f64;
        p.switching_fj += e / per;
        if n.clock {
            p.clock_fj += e / per;
        }
        add_block(n.driver_block.as_deref().unwrap_or("top"), e, &mut p);
    }
    // Slews, one level deep: a cell-driven net's is its driver's output transition at the
    // nominal input slew and the net's load; an input's or a register's, the nominal.
    let mut net_slew: HashMap<vcd::IdCode, f64> = HashMap::new();
    for pr in pins.iter().filter(|p| p.output) {
        let c = cells[pr.cell];
        let l = nets[&pr.code].cap_ff / cap;
        let t = c
            .outputs
            .iter()
            .find(|o| o.name == pr.pin)
            .map(|o| {
                o.arcs
                    .iter()
                    .map(|a| a.transition(slew, l))
                    .fold(0.0, f64::max)
            })
            .filter(|t| *t > 0.0)
            .unwrap_or(slew);
        net_slew.insert(pr.code, t);
    }
    let slew_of = |code: &vcd::IdCode| net_slew.get(code).copied().unwrap_or(slew);
    // An output's energy tables are read at its cell's input slew: the mean of its inputs'.
    let mut in_slew: HashMap<&str, (f64, usize)> = HashMap::new();
    for pr in pins.iter().filter(|p| !p.output) {
        let e = in_slew.entry(pr.inst.as_str()).or_insert((0.0, 0));
        e.0 += slew_of(&pr.code);
        e.1 += 1;
    }
    // Internal energy of every cell pin's edges (table loads in the library's unit).
    for pr in &pins {
        let c = cells[pr.cell];
        let n = &nets[&pr.code];
        let slew = if pr.output {
            in_slew
                .get(pr.inst.as_str())
                .map_or(slew, |(t, k)| t / *k as f64)
        } else {
            slew_of(&pr.code)
        };
        let groups = if pr.output {
            c.outputs
                .iter()
                .find(|o| o.name == pr.pin)
                .map(|o| o.internal.as_slice())
        } else {
            c.input(&pr.pin).map(|i| i.internal.as_slice())
        }
        .unwrap_or(&[]);
        let l = n.cap_ff / cap;
        let e = (internal_energy(groups, true, slew, l) * n.rises as f64
            + internal_energy(groups, false, slew, l) * n.falls as f64)
            * cap;
        p.internal_fj += e / per;
        if n.clock {
            p.clock_fj += e / per;
        }
        add_block(&pr.block, e, &mut p);
    }
    // The top registers as flip-flops: clock pin edges, and output edges.
    let clk_net = nets.values().find(|n| n.clock).cloned().unwrap_or_default();
    if let Some(ck) = dff.inputs.iter().find(|p| p.clock) {
        let e = (internal_energy(&ck.internal, true, slew, 0.0) * clk_net.rises as f64
            + internal_energy(&ck.internal, false, slew, 0.0) * clk_net.falls as f64)
            * cap
            * reg_bits as f64;
        p.internal_fj += e / per;
        p.clock_fj += e / per;
        add_block("top", e, &mut p);
    }
    if let Some(q) = dff.outputs.first() {
        for (code, _) in &top_regs {
            let n = &nets[code];
            let l = n.cap_ff / cap / n.width.max(1) as f64;
            let e = (internal_energy(&q.internal, true, slew, l) * n.rises as f64
                + internal_energy(&q.internal, false, slew, l) * n.falls as f64)
                * cap;
            p.internal_fj += e / per;
            add_block("top", e, &mut p);
        }
    }
    // Leakage of every cell over one clock period.
    let leak_nw: f64 = design
        .blocks
        .values()
        .flat_map(|i| i.values())
        .chain(top_cells.values())
        .filter_map(|c| liberty.cell(c))
        .map(|c| c.leakage)
        .sum::<f64>()
        + reg_bits as f64 * dff.leakage;
    // nW × ps = 1e-21 J = 1e-6 fJ.
    p.leakage_fj = leak_nw * liberty.leakage_unit_nw * clock_ps * 1e-6;
    Ok(p)
}
