//! Sign-off timing by OpenSTA: a unit's mapped netlist (each block's Yosys netlist and the
//! top module mapped with the blocks as black boxes) timed against the library's NLDM
//! tables, setup and clock-to-Q, under an SDC written from the config: the clock at the
//! target, input and output delays of zero against it, the library's nominal slew on the
//! inputs and a fan-out-of-four load on the outputs.
//!
//! The result is what decides whether a clock target is met: WNS >= 0, with no tolerance.
//! Paths are reported by group (input to register, register to register, register to
//! output, input to output), in ps.

use crate::liberty::Liberty;
use crate::tools::{self, Tool};
use crate::Error;
use rtlgen::verilog::Rtl;
use std::fmt::Write as _;
use std::path::Path;

/// The worst path of one group.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StaPath {
    pub startpoint: String,
    pub endpoint: String,
    /// Data arrival time at the endpoint (ps), from the clock edge or the input.
    pub arrival_ps: f64,
    /// Slack against the clock (ps); negative is a violation.
    pub slack_ps: f64,
    /// Cells on the path.
    pub cells: u64,
}

/// OpenSTA's verdict on one unit.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SignOff {
    /// The clock the unit was timed at (ps); without a target, a period no path reaches.
    pub clock_ps: f64,
    pub constrained: bool,
    pub wns_ps: f64,
    pub tns_ps: f64,
    pub in_to_reg: Option<StaPath>,
    pub reg_to_reg: Option<StaPath>,
    pub reg_to_out: Option<StaPath>,
    pub in_to_out: Option<StaPath>,
    /// The longest register-bounded path: the stage delay the clock must cover.
    pub stage_ps: f64,
    pub version: String,
    /// The top module as mapped for timing (its blocks instantiated by name).
    #[serde(skip)]
    pub top_netlist: String,
}

impl SignOff {
    /// Met by the sign-off rule: no negative slack anywhere.
    pub fn met(&self) -> bool {
        self.wns_ps >= 0.0
    }
    /// The worst path over every group, by slack.
    pub fn worst(&self) -> Option<(&'static str, &StaPath)> {
        [
            ("input to register", &self.in_to_reg),
            ("register to register", &self.reg_to_reg),
            ("register to output", &self.reg_to_out),
            ("input to output", &self.in_to_out),
        ]
        .into_iter()
        .filter_map(|(g, p)| p.as_ref().map(|p| (g, p)))
        .min_by(|a, b| a.1.slack_ps.total_cmp(&b.1.slack_ps))
    }
}

/// The period used when the config sets no clock: long enough that no path reaches it,
/// so slacks are positive and only arrivals are read.
const UNCONSTRAINED_PS: f64 = 1.0e7;

/// The Yosys script that maps a unit's top module with its blocks as black boxes.
fn top_script(lib: &str, top: &str, blocks: &[String]) -> String {
    let mut s = format!("read_liberty -lib {lib}\n");
    for b in blocks {
        let _ = writeln!(s, "read_verilog -lib {b}.v");
    }
    let _ = write!(
        s,
        "read_verilog {top}.v\n\
         hierarchy -top {top}\n\
         synth -top {top}\n\
         dfflibmap -liberty {lib}\n\
         abc -liberty {lib} -script map.abc\n\
         opt_clean\n\
         setundef -zero\n\
         write_verilog -noattr -noexpr -selected {top}_mapped.v\n"
    );
    s
}

/// Time one unit's mapped netlist with OpenSTA at `clock_ps` (none: unconstrained).
/// `netlists` holds each block's mapped netlist by its module name in `rtl`.
pub fn sign_off(
    rtl: &Rtl,
    netlists: &std::collections::BTreeMap<String, String>,
    liberty: &Liberty,
    clock_ps: Option<f64>,
    dir: &Path,
) -> Result<SignOff, Error> {
    let yosys = tools::find(Tool::Yosys)?;
    let sta = tools::find(Tool::Sta)?;
    std::fs::create_dir_all(dir).map_err(Error::write(dir))?;
    let write = |name: &str, text: &str| -> Result<(), Error> {
        let p = dir.join(name);
        hwmodel::outfile::write_atomic(&p, text.as_bytes()).map_err(Error::write(&p))
    };
    // The blocks' netlists, each under its unit module name, and their RTL headers.
    let mut blocks: Vec<String> = Vec::new();
    for (module, _) in rtl.instances() {
        if blocks.contains(&module) {
            continue;
        }
        let text = netlists
            .get(&module)
            .filter(|t| !t.is_empty())
            .ok_or_else(|| Error::NoNetlist(module.clone()))?;
        write(&format!("{module}_gates.v"), text)?;
        let rtl_file = rtl
            .module_file(&module)
            .ok_or_else(|| Error::NoNetlist(module.clone()))?;
        write(&format!("{module}.v"), &rtl_file.text)?;
        blocks.push(module);
    }
    let top = &rtl.top;
    let top_file = rtl
        .module_file(top)
        .expect("a unit's RTL has its top module");
    write(&format!("{top}.v"), &top_file.text)?;
    write("map.abc", crate::synth::abc_script(liberty))?;
    let lib = std::fs::canonicalize(&liberty.map_path)
        .map_err(Error::read(&liberty.map_path))?
        .display()
        .to_string();
    write("top.ys", &top_script(&lib, top, &blocks))?;
    tools::run(
        &yosys,
        &["-q", "-l", "top.log", "-s", "top.ys"],
        dir,
        "top.out",
    )?;

    let unit = liberty.time_unit_ps;
    let period_ps = clock_ps.unwrap_or(UNCONSTRAINED_PS);
    let period = period_ps / unit;
    let has_clk = rtl.top_module().port("clk").is_some();
    let full_lib = std::fs::canonicalize(&liberty.text_path)
        .map_err(Error::read(&liberty.text_path))?
        .display()
        .to_string();
    let mut tcl = format!("read_liberty {full_lib}\nread_verilog {top}_mapped.v\n");
    for b in &blocks {
        let _ = writeln!(tcl, "read_verilog {b}_gates.v");
    }
    let _ = writeln!(tcl, "link_design {top}");
    let inputs = if has_clk {
        let _ = writeln!(
            tcl,
            "create_clock -name clk -period {period} [get_ports clk]"
        );
        "[delete_from_list [all_inputs] [get_ports clk]]"
    } else {
        let _ = writeln!(tcl, "create_clock -name clk -period {period}");
        "[all_inputs]"
    };
    io_constraints(&mut tcl, inputs, liberty);
    let groups = [
        (
            "in_to_reg",
            format!("-from {inputs} -to [all_registers -data_pins]"),
        ),
        (
            "reg_to_reg",
            "-from [all_registers -clock_pins] -to [all_registers -data_pins]".into(),
        ),
        (
            "reg_to_out",
            "-from [all_registers -clock_pins] -to [all_outputs]".into(),
        ),
        ("in_to_out", format!("-from {inputs} -to [all_outputs]")),
    ];
    for (g, sel) in &groups {
        let _ = writeln!(tcl, "puts \"@@group {g}\"");
        if *g != "in_to_out" && !has_clk {
            let _ = writeln!(tcl, "puts \"No paths found.\"");
            continue;
        }
        let _ = writeln!(tcl, "report_checks -path_delay max {sel} -digits 6");
    }
    let _ = writeln!(
        tcl,
        "puts \"@@wns\"\nreport_wns -digits 6\nputs \"@@tns\"\nreport_tns -digits 6"
    );
    write("sta.tcl", &tcl)?;
    let out = tools::run(&sta, &["-no_splash", "-exit", "sta.tcl"], dir, "sta.log")?;
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let log = dir.join("sta.log").display().to_string();
    let parse = |what: &str| Error::StaOutput {
        top: top.clone(),
        what: what.to_string(),
        log: log.clone(),
    };
    let section = |name: &str| -> &str {
        let key = format!("@@{name}");
        text.split_once(&key)
            .map(|(_, rest)| rest.split("@@").next().unwrap_or(""))
            .unwrap_or("")
    };
    let mut paths = std::collections::BTreeMap::new();
    for (g, _) in &groups {
        let s = section(&format!("group {g}"));
        // No registers (or no path between the two sets) gives an empty object list.
        let p = if s.contains("No paths found") || s.contains("no valid objects") {
            None
        } else {
            Some(read_path(s, unit, liberty).ok_or_else(|| parse(&format!("a path for {g}")))?)
        };
        paths.insert(*g, p);
    }
    let last_number = |s: &str| -> Option<f64> {
        s.split_whitespace()
            .filter_map(|w| w.parse::<f64>().ok())
            .next_back()
    };
    let wns_ps = last_number(section("wns")).ok_or_else(|| parse("report_wns"))? * unit;
    let tns_ps = last_number(section("tns")).ok_or_else(|| parse("report_tns"))? * unit;
    let mut take = |g: &str| paths.remove(g).flatten();
    let (in_to_reg, reg_to_reg, reg_to_out, in_to_out) = (
        take("in_to_reg"),
        take("reg_to_reg"),
        take("reg_to_out"),
        take("in_to_out"),
    );
    // A register-bounded path's demand on the clock is the period less its slack.
    let stage_ps = [&in_to_reg, &reg_to_reg, &reg_to_out, &in_to_out]
        .into_iter()
        .flatten()
        .map(|p| period_ps - p.slack_ps)
        .fold(0.0, f64::max);
    Ok(SignOff {
        clock_ps: period_ps,
        constrained: clock_ps.is_some(),
        wns_ps: wns_ps.min(0.0),
        tns_ps: tns_ps.min(0.0),
        in_to_reg,
        reg_to_reg,
        reg_to_out,
        in_to_out,
        stage_ps,
        version: sta.version.clone(),
        top_netlist: std::fs::read_to_string(dir.join(format!("{top}_mapped.v")))
            .unwrap_or_default(),
    })
}

/// One `report_checks` path: its start and end, arrival, slack and cell count.
fn read_path(s: &str, unit_ps: f64, liberty: &Liberty) -> Option<StaPath> {
    let after = |key: &str| -> Option<String> {
        s.lines()
            .find_map(|l| l.trim().strip_prefix(key))
            .map(|r| r.split_whitespace().next().unwrap_or("").to_string())
    };
    let number_before = |key: &str| -> Option<f64> {
        s.lines()
            .find(|l| l.contains(key))
            .and_then(|l| l.split_whitespace().next())
            .and_then(|w| w.parse::<f64>().ok())
    };
    let startpoint = after("Startpoint:")?;
    let endpoint = after("Endpoint:")?;
    let arrival = number_before("data arrival time")?;
    let slack = number_before("slack (")?;
    // Path lines name a pin and its cell: `... ^ _123_/Y (sky130_fd_sc_hd__nand2_1)`.
    let data = s.split("data arrival time").next().unwrap_or("");
    let cells = data
        .lines()
        .filter_map(|l| {
            let l = l.trim_end();
            let open = l.rfind('(')?;
            l.ends_with(')').then(|| &l[open + 1..l.len() - 1])
        })
        .filter(|c| liberty.cell(c).is_some_and(|c| !c.outputs.is_empty()))
        .count() as u64;
    Some(StaPath {
        startpoint,
        endpoint,
        arrival_ps: arrival * unit_ps,
        slack_ps: slack * unit_ps,
        // The report shows one line per cell: its output pin.
        cells,
    })
}

/// The SDC lines every run shares: inputs and outputs at zero delay against `clk`, the
/// library's nominal slew on the inputs and a fan-out-of-four load on the outputs.
fn io_constraints(tcl: &mut String, inputs: &str, liberty: &Liberty) {
    let _ = write!(
        tcl,
        "set_input_delay 0 -clock clk {inputs}\n\
         set_output_delay 0 -clock clk [all_outputs]\n\
         set_input_transition {slew} {inputs}\n\
         set_load {load} [all_outputs]\n",
        slew = liberty.nominal_slew(),
        load = liberty.fo4_load(),
    );
}

/// The longest input-to-output path of each combinational module, timed by OpenSTA in one
/// session (ps, under the constraints of [`sign_off`]). `modules` holds each module's
/// name and its mapped netlist.
pub fn combinational_delays(
    modules: &[(String, String)],
    liberty: &Liberty,
    dir: &Path,
) -> Result<Vec<f64>, Error> {
    let sta = tools::find(Tool::Sta)?;
    std::fs::create_dir_all(dir).map_err(Error::write(dir))?;
    let full_lib = std::fs::canonicalize(&liberty.text_path)
        .map_err(Error::read(&liberty.text_path))?
        .display()
        .to_string();
    let mut tcl = format!("read_liberty {full_lib}\n");
    for (k, (module, text)) in modules.iter().enumerate() {
        let file = format!("m{k:03}_{module}.v");
        let p = dir.join(&file);
        hwmodel::outfile::write_atomic(&p, text.as_bytes()).map_err(Error::write(&p))?;
        let _ = writeln!(
            tcl,
            "read_verilog {file}\nlink_design {module}\n\
             create_clock -name clk -period {period}",
            period = UNCONSTRAINED_PS / liberty.time_unit_ps
        );
        io_constraints(&mut tcl, "[all_inputs]", liberty);
        let _ = writeln!(
            tcl,
            "puts \"@@module {k}\"\nreport_checks -path_delay max -digits 6"
        );
    }
    let p = dir.join("delays.tcl");
    hwmodel::outfile::write_atomic(&p, tcl.as_bytes()).map_err(Error::write(&p))?;
    let out = tools::run(
        &sta,
        &["-no_splash", "-exit", "delays.tcl"],
        dir,
        "delays.log",
    )?;
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let log = dir.join("delays.log").display().to_string();
    let mut sections = text.split("@@module ").skip(1);
    modules
        .iter()
        .map(|(module, _)| {
            let parse = || Error::StaOutput {
                top: module.clone(),
                what: "a path from an input to an output".into(),
                log: log.clone(),
            };
            let s = sections.next().ok_or_else(parse)?;
            // A block with no logic between its ports (constant outputs, say) has no path.
            if s.contains("No paths found") {
                return Ok(0.0);
            }
            read_path(s, liberty.time_unit_ps, liberty)
                .map(|p| p.arrival_ps)
                .ok_or_else(parse)
        })
        .collect()
}

/// A register's timing as OpenSTA reads it from the library: clock-to-Q into a
/// fan-out-of-four load, and setup at the nominal slew (ps). `netlist` maps `module`, a
/// bank of D flip-flops from input `d` to output `q` clocked by `clk`.
pub fn register_timing(
    module: &str,
    netlist: &str,
    liberty: &Liberty,
    dir: &Path,
) -> Result<(f64, f64), Error> {
    let sta = tools::find(Tool::Sta)?;
    std::fs::create_dir_all(dir).map_err(Error::write(dir))?;
    let p = dir.join(format!("{module}.v"));
    hwmodel::outfile::write_atomic(&p, netlist.as_bytes()).map_err(Error::write(&p))?;
    let full_lib = std::fs::canonicalize(&liberty.text_path)
        .map_err(Error::read(&liberty.text_path))?
        .display()
        .to_string();
    let period_ps = 1.0e5;
    let mut tcl = format!(
        "read_liberty {full_lib}\nread_verilog {module}.v\nlink_design {module}\n\
         create_clock -name clk -period {} [get_ports clk]\n",
        period_ps / liberty.time_unit_ps
    );
    let inputs = "[delete_from_list [all_inputs] [get_ports clk]]";
    io_constraints(&mut tcl, inputs, liberty);
    let _ = write!(
        tcl,
        "puts \"@@group in\"\n\
         report_checks -path_delay max -from {inputs} -to [all_registers -data_pins] -digits 6\n\
         puts \"@@group out\"\n\
         report_checks -path_delay max -from [all_registers -clock_pins] -to [all_outputs] -digits 6\n"
    );
    let t = dir.join("register.tcl");
    hwmodel::outfile::write_atomic(&t, tcl.as_bytes()).map_err(Error::write(&t))?;
    let out = tools::run(
        &sta,
        &["-no_splash", "-exit", "register.tcl"],
        dir,
        "register.log",
    )?;
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let parse = |what: &str| Error::StaOutput {
        top: module.to_string(),
        what: what.to_string(),
        log: dir.join("register.log").display().to_string(),
    };
    let group = |g: &str| {
        text.split_once(&format!("@@group {g}"))
            .map(|(_, r)| r.split("@@").next().unwrap_or(""))
            .and_then(|s| read_path(s, liberty.time_unit_ps, liberty))
    };
    let d = group("in").ok_or_else(|| parse("an input-to-register path"))?;
    let q = group("out").ok_or_else(|| parse("a register-to-output path"))?;
    // Slack = period - setup - arrival at D.
    let setup_ps = (period_ps - d.slack_ps - d.arrival_ps).max(0.0);
    Ok((q.arrival_ps, setup_ps))
}

/// OpenSTA's power report of a mapped design (W): its own propagated activity from the
/// inputs' `activity` (edges per clock) at a `clock_ps` clock on port `clk`, or a virtual
/// clock when there is none.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct StaPower {
    pub internal_w: f64,
    pub switching_w: f64,
    pub leakage_w: f64,
    pub total_w: f64,
}

pub fn report_power(
    files: &[(String, String)],
    top: &str,
    liberty: &Liberty,
    clock_ps: f64,
    activity: f64,
    dir: &Path,
) -> Result<StaPower, Error> {
    let sta = tools::find(Tool::Sta)?;
    std::fs::create_dir_all(dir).map_err(Error::write(dir))?;
    let full_lib = std::fs::canonicalize(&liberty.text_path)
        .map_err(Error::read(&liberty.text_path))?
        .display()
        .to_string();
    let mut tcl = format!("read_liberty {full_lib}\n");
    for (name, text) in files {
        let p = dir.join(format!("{name}.v"));
        hwmodel::outfile::write_atomic(&p, text.as_bytes()).map_err(Error::write(&p))?;
        let _ = writeln!(tcl, "read_verilog {name}.v");
    }
    let has_clk = files.iter().any(|(_, t)| t.contains(" clk"));
    let period = clock_ps / liberty.time_unit_ps;
    let _ = writeln!(tcl, "link_design {top}");
    let inputs = if has_clk {
        let _ = writeln!(
            tcl,
            "create_clock -name clk -period {period} [get_ports clk]"
        );
        "[delete_from_list [all_inputs] [get_ports clk]]"
    } else {
        let _ = writeln!(tcl, "create_clock -name clk -period {period}");
        "[all_inputs]"
    };
    io_constraints(&mut tcl, inputs, liberty);
    let _ = writeln!(
        tcl,
        "set_power_activity -input -activity {activity}\nputs \"@@power\"\nreport_power -digits 6"
    );
    let p = dir.join("power.tcl");
    hwmodel::outfile::write_atomic(&p, tcl.as_bytes()).map_err(Error::write(&p))?;
    let out = tools::run(
        &sta,
        &["-no_splash", "-exit", "power.tcl"],
        dir,
        "power.log",
    )?;
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let total = text
        .split("@@power")
        .nth(1)
        .and_then(|s| s.lines().find(|l| l.trim_start().starts_with("Total")))
        .map(|l| {
            l.split_whitespace()
                .filter_map(|w| w.parse::<f64>().ok())
                .collect::<Vec<_>>()
        })
        .filter(|v| v.len() >= 4)
        .ok_or_else(|| Error::StaOutput {
            top: top.to_string(),
            what: "a Total line in report_power".into(),
            log: dir.join("power.log").display().to_string(),
        })?;
    Ok(StaPower {
        internal_w: total[0],
        switching_w: total[1],
        leakage_w: total[2],
        total_w: total[3],
    })
}
