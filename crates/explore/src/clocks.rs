//! Speed: `bumpmux clocks` (phong, proposed and classic pipelined to one clock target
//! after another, synthesized, and compared at equal clock) and `bumpmux calibrate`
//! (the delay model fitted to a library and held to OpenSTA, the page
//! docs/delay-model.md is made of).

pub use crate::edit::with_clock;
use crate::error::Result;
use eda::area::{self, UnitArea};
use hwmodel::{Resolved, Unit};
use rtlgen::delay;
use std::fmt::Write as _;
use std::path::Path;

/// The `--liberty FILE` a page's command line shows (none for the built-in library).
fn liberty_arg(lib: &eda::liberty::Liberty) -> String {
    if lib.built_in {
        return String::new();
    }
    let file = lib
        .path
        .file_name()
        .map(|f| f.to_string_lossy())
        .unwrap_or_default();
    format!(" --liberty {file}")
}

/// The fastest clock the delay model allows for a unit: its slowest op once adders and
/// multipliers are split across stages, plus clock-to-Q and setup, within the guard band.
pub fn fastest_clock(cfg: &Resolved, unit: Unit, cal: &delay::Calibration) -> Result<f64> {
    let net = ir::Netlist::build(cfg, unit)?;
    let slowest = rtlgen::pipeline::floor(&net, 0.0, cal).map_or(0.0, |f| f.delay_ps);
    Ok(cal.clock_for(slowest))
}

/// The config's fastest clock with no op split and with adders and multipliers split,
/// each with the op that sets it (`the mul `…` in block `dot` of the phong unit`).
pub fn floors(cfg: &Resolved, cal: &delay::Calibration) -> Result<[(f64, String); 2]> {
    let describe = |net: &ir::Netlist, id: ir::NodeId, d: f64| {
        let n = &net.nodes[id];
        let label = net.node_name(id);
        (
            // Rounded up, as the refusal rounds the floor it names.
            cal.clock_for(d).ceil(),
            format!(
                "the {} `{label}` in block `{}` of the {} unit, {d:.0} ps",
                n.op.name(),
                net.blocks[n.block].name,
                net.unit
            ),
        )
    };
    let mut out = [(0.0, String::new()), (0.0, String::new())];
    for &u in &cfg.units {
        let net = ir::Netlist::build(cfg, u)?;
        if let Some((id, d)) = rtlgen::pipeline::slowest_op(&net, cal) {
            if cal.clock_for(d) > out[0].0 {
                out[0] = describe(&net, id, d);
            }
        }
        if let Some(f) = rtlgen::pipeline::floor(&net, 0.0, cal) {
            if cal.clock_for(f.delay_ps) > out[1].0 {
                out[1] = describe(&f.net, f.node, f.delay_ps);
            }
        }
    }
    Ok(out)
}

/// One clock target's synthesis of every unit.
pub struct ClockPoint {
    pub clock_ps: Option<u32>,
    pub areas: Vec<UnitArea>,
    /// How each unit's target was closed (placements tried).
    pub closure: Vec<crate::area::Closure>,
    /// Added after the series because a faster target missed (see [`run`]'s `floor`).
    pub floor_search: bool,
    /// The units with a texel path (proposed, classic) again in the paper's architecture,
    /// `texel = "filtered"`, when the config's own form is `raw` (phong has no texel path,
    /// so its row serves both forms).
    pub filtered: Vec<UnitArea>,
    pub filtered_closure: Vec<crate::area::Closure>,
}

impl ClockPoint {
    /// Whether every unit, in both texel forms, meets the target (the unpipelined point
    /// has none to meet).
    pub fn all_met(&self) -> bool {
        self.clock_ps.is_none()
            || self
                .areas
                .iter()
                .chain(&self.filtered)
                .all(|a| a.sign_off.met())
    }
}

/// Slower targets tried, 10% apart, when a series' fastest one misses.
pub const FLOOR_STEPS: usize = 3;

impl ClockPoint {
    fn unit(&self, u: Unit) -> Option<&UnitArea> {
        self.areas.iter().find(|a| a.unit == u)
    }
    /// Register GE: the top module's at the DFF's area, the blocks' inside their GE.
    fn register_ge(a: &UnitArea) -> f64 {
        (a.register_bits + a.block_register_bits) as f64 * area::DFF_GE
    }
    /// Flip-flops outside the texture filter (Yosys's, plus the top module's), the ones
    /// the shared-filter headline counts.
    fn registers_outside_filter(a: &UnitArea) -> i64 {
        let blocks: u64 = a
            .blocks
            .iter()
            .filter(|b| b.kind != "texture_filter")
            .map(|b| b.cost.flip_flops)
            .sum();
        (a.register_bits + blocks) as i64
    }
}

/// How far above the floor the default series' fastest target sits: at the floor the
/// slowest op that no split helps fills a stage alone, and any error of the delay model on
/// it misses the clock (the default config at its floor of 567 ps misses by 6 to 60 ps
/// through timing closure).
pub const FLOOR_MARGIN: f64 = 1.2;

/// The default series: unpipelined, then clock targets spaced evenly on a log scale from
/// a third of the slowest unit's unpipelined delay down to the fastest the library
/// allows, rounded to 50 ps; the last of them is [`FLOOR_MARGIN`] above that floor.
pub fn default_series(cfg: &Resolved, cal: &delay::Calibration) -> Result<Vec<Option<u32>>> {
    let mut fastest: f64 = 0.0;
    let mut slowest: f64 = 0.0;
    for &u in &cfg.units {
        fastest = fastest.max(fastest_clock(cfg, u, cal)?);
        let net = ir::Netlist::build(cfg, u)?;
        slowest = slowest.max(rtlgen::pipeline::Schedule::combinational(&net, cal).stage_delay_ps);
    }
    let top = (slowest / 3.0).max(fastest * 1.2);
    // Round to 50 ps on a fast library, to whole ns on a slow one.
    let step = if fastest > 5000.0 { 1000.0 } else { 50.0 };
    let n = 4;
    let mut v = vec![None];
    for i in 0..n {
        let f = i as f64 / (n - 1) as f64;
        let c = top * (fastest / top).powf(f);
        let c = if i == n - 1 {
            (c * FLOOR_MARGIN).min(top)
        } else {
            c
        };
        // Round up, so the fastest point stays feasible.
        let c = ((c / step).ceil() * step) as u32;
        if !v.contains(&Some(c)) {
            v.push(Some(c));
        }
    }
    Ok(v)
}

/// Synthesize every unit of `base` at each clock target. With `floor`, when the last
/// target misses for some unit (a path the delay model underestimates more than the guard
/// band and closure can absorb), up to [`FLOOR_STEPS`] targets 10% slower each follow it,
/// until one closes for every unit: the series then reaches down to the fastest clock that
/// closes, and the miss stays in the report beside it.
pub fn run(
    setup: &crate::Setup,
    base_text: &str,
    name: &str,
    units: &[Unit],
    clocks: &[Option<u32>],
    floor: bool,
    work: &Path,
) -> Result<Vec<ClockPoint>> {
    let mut out = Vec::new();
    let pb = crate::progress(clocks.len() as u64, "clock targets");
    let point = |c: Option<u32>, floor_search: bool| -> Result<ClockPoint> {
        let text = with_clock(base_text, c)?;
        let cfg = setup.parse(&text, name, name)?;
        let tag = c.map(|c| c.to_string()).unwrap_or_else(|| "none".into());
        let run = crate::area::synthesize(setup, &cfg, units, &work.join(format!("clock_{tag}")))?;
        eprintln!(
            "{}: synthesized and timed in {:.0} s",
            clock_label(c),
            run.seconds
        );
        // The paper's architecture beside it.
        let (filtered, filtered_closure) = match crate::synthesis::synthesize_filtered(
            setup,
            &cfg,
            units,
            &work.join(format!("clock_{tag}_filtered")),
        )? {
            Some(run) => {
                eprintln!(
                    "{}, texel = \"filtered\": synthesized and timed in {:.0} s",
                    clock_label(c),
                    run.seconds
                );
                (run.areas, run.closure)
            }
            None => (Vec::new(), Vec::new()),
        };
        Ok(ClockPoint {
            clock_ps: c,
            areas: run.areas,
            closure: run.closure,
            floor_search,
            filtered,
            filtered_closure,
        })
    };
    for &c in clocks {
        out.push(point(c, false)?);
        pb.inc(1);
    }
    if floor {
        for _ in 0..FLOOR_STEPS {
            let Some(last) = out.last().filter(|p| !p.all_met()) else {
                break;
            };
            let Some(c) = last.clock_ps else { break };
            let step = if c > 5000 { 1000.0 } else { 50.0 };
            let slower = ((c as f64 * 1.1 / step).ceil() * step) as u32;
            pb.inc_length(1);
            out.push(point(Some(slower), true)?);
            pb.inc(1);
        }
    }
    pb.finish_and_clear();
    Ok(out)
}

fn clock_label(c: Option<u32>) -> String {
    c.map(|c| format!("{c} ps"))
        .unwrap_or_else(|| "unpipelined".into())
}

/// The equal-clock report: per clock target and unit, stages, register bits, GE with the
/// registers, achieved stage delay and throughput; the headline ratio at each clock.
///
/// `given` is the series when `--clocks` named it (the default series otherwise): the
/// command line in the header then names it, and the header says where its fastest
/// target stands against the floor rather than where the default series puts it.
pub fn markdown(
    cfg: &Resolved,
    yosys: &str,
    setup: &crate::Setup,
    pts: &[ClockPoint],
    given: Option<&[Option<u32>]>,
) -> Result<String> {
    let (cfg_name, hash) = (cfg.name.as_str(), cfg.hash());
    let cal = setup.calibration()?;
    let [(unsplit_ps, unsplit_op), (split_ps, split_op)] = floors(cfg, &cal)?;
    let lib = &setup.liberty;
    let mut args = String::new();
    if let Some(series) = given {
        let list: Vec<String> = series.iter().map(|c| c.unwrap_or(0).to_string()).collect();
        args += &format!(" --clocks {}", list.join(","));
    }
    if let Some(f) = &setup.calibration_file {
        args += &format!(" --calibration {}", f.display());
    }
    let fastest_sentence = match given.map(|s| s.iter().flatten().min()) {
        Some(Some(&fastest)) => format!(
            "This series was given (`--clocks`): its fastest target, {fastest} ps, is {:.0}% above\n\
             that floor; the default series would reach down to {:.0}% above it.",
            (fastest as f64 / split_ps - 1.0) * 100.0,
            (FLOOR_MARGIN - 1.0) * 100.0
        ),
        Some(None) => "This series was given (`--clocks`): the unpipelined point alone.".into(),
        None => format!(
            "The series' fastest target is {:.0}% above\n\
             that floor, where the op that sets it no longer fills a stage alone.",
            (FLOOR_MARGIN - 1.0) * 100.0
        ),
    };
    let mut o = String::new();
    let _ = writeln!(
        o,
        "# The three units at equal clock (config `{cfg_name}`, hash {hash})\n\n\
         Generated by `bumpmux{lib_arg} clocks --config configs/{cfg_name}.toml{args} --out {out}`\n\
         (`scripts/gen-reports.sh {script}`). For each clock target, `[pipeline] clock_ps` is set and\n\
         rtlgen places registers at node granularity, inside the blocks too, by the delay model\n\
         fitted to the library (`docs/delay-model.md`), with the schedule the config names\n\
         (`min_registers` by default: the fewest register bits at ASAP's latency, solved as an\n\
         LP; **ASAP's register bits** is what as-soon-as-possible placement holds at the same\n\
         clock, valid chain included, as in **register bits**). Each unit is then synthesized per block\n\
         with {yosys} to {libname}, flip-flops mapped to the library's DFF, and timed by OpenSTA.\n\
         **Achieved** is that timing: the worst register-bounded path with the DFF's {cq:.0} ps\n\
         clock-to-Q and {setup:.0} ps setup; **met** is WNS ≥ 0. Throughput is one fragment a\n\
         clock at the achieved clock. Registers are first placed for {guard:.0}% less than the\n\
         target (the calibration's guard band); where OpenSTA finds a target missed, timing\n\
         closure places them again for a budget shrunk by the overshoot (**placements**).\n\n\
         An adder or multiplier too slow for one stage is split across stages (a low part and\n\
         a high part that takes its carry; two partial products and their sum), down to\n\
         {min_add}-bit adders and {min_mul}-bit multiplier operands; no other op is split. With no\n\
         op split the fastest clock would be {unsplit_ps:.0} ps, set by {unsplit_op}; split, it is\n\
         {split_ps:.0} ps, set by {split_op}. {fastest_sentence}\n",
        min_add = rtlgen::split::MIN_ADD_BITS,
        min_mul = rtlgen::split::MIN_MUL_BITS,
        lib_arg = liberty_arg(lib),
        out = if lib.built_in {
            "reports/clocks.md"
        } else {
            "reports/clocks-sky130.md"
        },
        script = if lib.built_in { "clocks" } else { "silicon" },
        libname = if lib.built_in {
            format!("`{}`", lib.label())
        } else {
            format!("`{}`", cal.library)
        },
        cq = cal.clk_to_q_ps,
        setup = cal.setup_ps,
        guard = cal.guard * 100.0
    );
    let _ = writeln!(
        o,
        "| clock target | unit | stages | register bits | ASAP's register bits | register GE | GE with registers | {unit} | achieved ps | WNS ps | met | placements | M fragments/s |\n\
         |---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|",
        unit = if lib.built_in { "library area" } else { "µm²" }
    );
    for p in pts {
        let rows = p.areas.iter().map(|a| (a, &p.closure, "")).chain(
            p.filtered
                .iter()
                .map(|a| (a, &p.filtered_closure, ", filtered")),
        );
        for (a, closure, form) in rows {
            let met = match p.clock_ps {
                None => "–".to_string(),
                Some(_) if a.sign_off.met() => "yes".into(),
                Some(_) => format!("**no** (WNS {:.0} ps)", a.sign_off.wns_ps),
            };
            let placements = closure
                .iter()
                .find(|c| c.unit == Some(a.unit))
                .map(|c| c.tries.len())
                .unwrap_or(1);
            let _ = writeln!(
                o,
                "| {} | {}{form} | {} | {} | {} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {met} | {placements} | {:.1} |",
                clock_label(p.clock_ps),
                a.unit,
                a.latency,
                a.register_bits + a.block_register_bits,
                if a.latency == 0 {
                    "–".to_string()
                } else {
                    a.asap_register_bits.to_string()
                },
                ClockPoint::register_ge(a),
                a.area_ge,
                a.area_ge * lib.nand2_area,
                a.sign_off.stage_ps,
                a.sign_off.wns_ps,
                a.fragments_per_second() / 1e6
            );
        }
    }
    if pts.iter().any(|p| !p.filtered.is_empty()) {
        let _ = writeln!(
            o,
            "\nRows marked **filtered** are the same widths in the paper's architecture,\n\
             `[features] texel = \"filtered\"`: the texture unit filters the normal map (and the\n\
             gradient map), so those units take the filtered value and hold no texture filter.\n\
             Phong has no texel path, and its row serves both forms."
        );
    }
    if let Some(k) = pts.iter().position(|p| p.floor_search) {
        let missed = &pts[k - 1];
        let units: Vec<String> = missed
            .areas
            .iter()
            .filter(|a| !a.sign_off.met())
            .map(|a| a.unit.to_string())
            .collect();
        let fastest = pts[k..]
            .iter()
            .find(|p| p.all_met())
            .and_then(|p| p.clock_ps);
        let _ = writeln!(
            o,
            "\nThe series' fastest target, {}, misses for {} even after closure: a path there is\n\
             slower in the library than the delay model and its band allow. Targets 10% slower\n\
             each followed it; {}.",
            clock_label(missed.clock_ps),
            units.join(" and "),
            match fastest {
                Some(c) => format!("the fastest clock that closes for every unit is {c} ps"),
                None => format!("none of the {} tried closed", pts.len() - k),
            }
        );
    }
    let _ = writeln!(
        o,
        "\n## The paper's claim at equal clock, texture filter in the unit (`texel = \"raw\"`)\n\n\
         The headline is (classic − phong) / (proposed − phong), registers counted, with the\n\
         texture filter shared with colour texturing (the paper's assumption) and counted in\n\
         full. The proposed unit's extra registers are those that delay its texel path and\n\
         the bump flag to the normal mux's stage, beside phong's.\n\n\
         | clock target | proposed − phong (shared) | normal mux block, its registers included | flip-flops outside the filter, proposed − phong | classic − phong (shared) | ratio (shared) | ratio (full) |\n\
         |---|---:|---:|---:|---:|---:|---:|"
    );
    let mut holds = Vec::new();
    for p in pts {
        let (Some(ph), Some(pr), Some(cl)) = (
            p.unit(Unit::Phong),
            p.unit(Unit::Proposed),
            p.unit(Unit::Classic),
        ) else {
            continue;
        };
        let tf = |a: &UnitArea| a.kind_ge("texture_filter");
        let ps = pr.area_ge - tf(pr) - ph.area_ge;
        let cs = cl.area_ge - tf(cl) - ph.area_ge;
        let pf = pr.area_ge - ph.area_ge;
        let cf = cl.area_ge - ph.area_ge;
        let regs =
            ClockPoint::registers_outside_filter(pr) - ClockPoint::registers_outside_filter(ph);
        let reg_ge = regs as f64 * area::DFF_GE;
        let mux = pr.kind_ge("normal_mux");
        let ratio = |a: f64, b: f64| {
            if b.abs() > 0.0 {
                format!("{:.1}x", a / b)
            } else {
                "n/a".into()
            }
        };
        let _ = writeln!(
            o,
            "| {} | {ps:.0} GE | {mux:.0} GE | {regs} bits, {reg_ge:.0} GE | {cs:.0} GE | {} | {} |",
            clock_label(p.clock_ps),
            ratio(cs, ps),
            ratio(cf, pf),
        );
        holds.push((p.clock_ps, ps, cs, mux, reg_ge));
    }
    if !holds.is_empty() {
        // The claim: classic's extra hardware dwarfs proposed's at every clock.
        let dwarfs = holds.iter().all(|&(_, ps, cs, _, _)| cs >= 10.0 * ps.abs());
        let (worst_clock, worst_ps, worst_cs, _, _) = holds
            .iter()
            .copied()
            .max_by(|a, b| (a.1.abs() / a.2).total_cmp(&(b.1.abs() / b.2)))
            .expect("a point");
        let (_, _, _, mux0, _) = holds[0];
        let _ = writeln!(
            o,
            "\n**{}** Unpipelined, proposed − phong is exactly the normal mux ({mux0:.0} GE). At \
             equal clock the proposed unit also pays for the registers that carry its texels, \
             fractions and bump flag to the mux's stage, and its later blocks' cuts fall \
             elsewhere than phong's (its N path is longer by the filter and the mux), which \
             moves their synthesized GE either way; the rest of the difference is that. The \
             closest the two differences come is at {} ({worst_ps:.0} GE against classic's \
             {worst_cs:.0} GE, {:.0}x). So bump mapping by the proposed unit stays nearly free \
             beside the classic unit's, but at equal clock it is no longer exactly one \
             multiplexer.",
            if dwarfs {
                "The paper's comparison holds at equal clock:"
            } else {
                "The paper's comparison does not hold at every clock:"
            },
            clock_label(worst_clock),
            worst_cs / worst_ps.abs().max(1.0)
        );
    }
    filtered_headline(&mut o, pts);
    Ok(o)
}

/// The headline in the paper's architecture (`texel = "filtered"`): proposed − phong held
/// to the normal mux block (its registers included) plus the top-module flip-flops that
/// carry the mux's own inputs to its stage, at every clock.
fn filtered_headline(o: &mut String, pts: &[ClockPoint]) {
    let rows: Vec<_> = pts
        .iter()
        .filter_map(|p| {
            let ph = p.unit(Unit::Phong)?;
            let pr = p.filtered.iter().find(|a| a.unit == Unit::Proposed)?;
            let cl = p.filtered.iter().find(|a| a.unit == Unit::Classic);
            Some((p.clock_ps, ph, pr, cl))
        })
        .collect();
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(
        o,
        "\n## The paper's architecture at equal clock (`texel = \"filtered\"`)\n\n\
         The texture unit's filter is shared with colour texturing, so the filtered normal\n\
         reaches the shading unit as a port, beside the interpolated N, and the normal mux picks\n\
         one. The bound is the normal mux block (its own registers included: where a cut falls\n\
         after it, the selected N is held in it as phong holds the interpolated N) plus the\n\
         flip-flops that carry its own inputs (`nt_x`, `nt_y`, `nt_z` and `bump`) to its stage.\n\n\
         | clock target | proposed − phong | normal mux block | its input flip-flops | bound | within | classic − phong | ratio |\n\
         |---|---:|---:|---:|---:|---|---:|---:|"
    );
    let mut within_all = true;
    let mut worst: Option<(Option<u32>, f64)> = None;
    for &(c, ph, pr, cl) in &rows {
        let d = pr.area_ge - ph.area_ge;
        let mux = pr.kind_ge("normal_mux");
        let ff = pr.mux_input_register_bits as f64 * area::DFF_GE;
        let bound = mux + ff;
        // GE are sums of cell areas to a 1e-3 GE print; a difference at that level is equal.
        let within = d <= bound + 1e-6;
        within_all &= within;
        if worst.is_none_or(|(_, w)| d - bound > w) {
            worst = Some((c, d - bound));
        }
        let (cd, r) = match cl {
            Some(cl) => {
                let cd = cl.area_ge - ph.area_ge;
                let r = if d.abs() > 0.0 {
                    format!("{:.1}x", cd / d)
                } else {
                    "n/a".into()
                };
                (format!("{cd:.0} GE"), r)
            }
            None => ("–".into(), "–".into()),
        };
        let _ = writeln!(
            o,
            "| {} | {d:.0} GE | {mux:.0} GE | {} bits, {ff:.0} GE | {bound:.0} GE | {} | {cd} | {r} |",
            clock_label(c),
            pr.mux_input_register_bits,
            if within { "yes" } else { "**no**" },
        );
    }
    let (wc, margin) = worst.expect("a row");
    let _ = writeln!(
        o,
        "\n**{}** {}",
        if within_all {
            "In the paper's architecture, proposed − phong is the normal mux and its own \
             flip-flops at every clock."
        } else {
            "In the paper's architecture, proposed − phong exceeds the normal mux and its own \
             flip-flops at some clock."
        },
        if margin <= 0.0 {
            format!(
                "It comes closest to the bound at {} ({:.0} GE under it): the rest of the \
                 unit is phong's, cut where phong is cut.",
                clock_label(wc),
                // `+ 0.0`: a margin of exactly 0 would print as "-0".
                -margin + 0.0
            )
        } else {
            format!(
                "The worst is {} ({margin:.0} GE over): the mux's delay moves a later \
                 block's cut, and that block's synthesized GE with it.",
                clock_label(wc)
            )
        }
    );
}

/// The delay-model calibration page for one library: the fit, each op alone and the
/// chains blocks are made of, and every distinct block of the given configs, the
/// calibrated model's delay against OpenSTA's.
pub fn calibration_markdown(
    fit: &eda::calibrate::Fit,
    blocks: &[(String, String, delay::Measured)],
    units: &[(String, delay::Measured)],
    lib: &eda::liberty::Liberty,
) -> String {
    let cal = &fit.calibration;
    let worst = |v: &mut dyn Iterator<Item = f64>| v.map(|r| (r - 1.0).abs()).fold(0.0, f64::max);
    let mut o = String::new();
    let _ = writeln!(
        o,
        "# The delay model calibrated to {name}\n\n\
         Generated by `bumpmux{lib_arg} calibrate` ({yosys}, OpenSTA {sta}); library mapping hash {hash}.\n\n\
         rtlgen places pipeline registers by a per-op delay model (`crates/rtlgen/src/delay.rs`).\n\
         It works per bit: each node's result is a vector of bit arrival times, so a\n\
         ripple-carry adder fed by a multiplier starts on the product's early low bits, as the\n\
         mapped netlist does. Its constants were measured on the built-in library; a library's\n\
         calibration scales each class of op to it, each scale the geometric mean of OpenSTA's\n\
         delay over the model's on that class's cases (every case one op alone, synthesized with\n\
         the area flow's script and timed by OpenSTA at the library's nominal slew into a\n\
         fan-out-of-four load).\n\n\
         | op class | scale |\n|---|---:|",
        name = cal.library,
        lib_arg = liberty_arg(lib),
        yosys = fit.yosys,
        sta = fit.sta,
        hash = cal.library_hash,
    );
    for c in delay::CLASSES {
        let _ = writeln!(o, "| {c} | {:.3} |", cal.scale.get(c));
    }
    let _ = writeln!(
        o,
        "\nA flip-flop bank gives clock-to-Q {:.1} ps and setup {:.1} ps. The guard band, {:.1}%,\n\
         is the fitted model's mean underestimate on the chains plus 3% (5% to 20%); a stage's\n\
         budget is the clock less the band and the setup. Timing closure widens it for a unit\n\
         whose target OpenSTA still finds missed.\n",
        cal.clk_to_q_ps,
        cal.setup_ps,
        cal.guard * 100.0
    );
    let scaled = |m: &delay::Measured| {
        let k = m.class.as_deref().map(|c| cal.scale.get(c)).unwrap_or(1.0);
        delay::Measured {
            model_ps: m.model_ps * k,
            ..m.clone()
        }
    };
    let table = |o: &mut String, title: &str, rows: &[delay::Measured]| {
        let _ = writeln!(
            o,
            "\n## {title}\n\nWorst |model / OpenSTA − 1|: {:.1}%.\n\n| case | model ps | OpenSTA ps | model / OpenSTA |\n|---|---:|---:|---:|",
            100.0 * worst(&mut rows.iter().map(|m| m.ratio()))
        );
        for m in rows {
            let _ = writeln!(
                o,
                "| {} | {:.0} | {:.0} | {:.2} |",
                m.name,
                m.model_ps,
                m.timed_ps,
                m.ratio()
            );
        }
    };
    let ops: Vec<delay::Measured> = fit.cases.iter().map(scaled).collect();
    table(&mut o, "Each op alone, calibrated", &ops);
    table(&mut o, "Chains of ops, calibrated", &fit.chains);
    if !blocks.is_empty() {
        let _ = writeln!(
            o,
            "\n## Every block of the configs\n\nEach distinct block module once (identical bodies share a module), unpipelined, timed\nalone by OpenSTA. Worst |model / OpenSTA − 1|: {:.1}%.\n\n| config | module | model ps | OpenSTA ps | model / OpenSTA |\n|---|---|---:|---:|---:|",
            100.0 * worst(&mut blocks.iter().map(|b| b.2.ratio()))
        );
        for (c, m, b) in blocks {
            let _ = writeln!(
                o,
                "| {c} | {m} | {:.0} | {:.0} | {:.2} |",
                b.model_ps,
                b.timed_ps,
                b.ratio()
            );
        }
    }
    if !units.is_empty() {
        let _ = writeln!(
            o,
            "\n## Whole units, unpipelined\n\nThe model's critical path against OpenSTA's input-to-output path of the mapped unit.\nWorst |model / OpenSTA − 1|: {:.1}%.\n\n| config and unit | model ps | OpenSTA ps | model / OpenSTA |\n|---|---:|---:|---:|",
            100.0 * worst(&mut units.iter().map(|u| u.1.ratio()))
        );
        for (n, m) in units {
            let _ = writeln!(
                o,
                "| {n} | {:.0} | {:.0} | {:.2} |",
                m.model_ps,
                m.timed_ps,
                m.ratio()
            );
        }
    }
    o
}

/// `bumpmux calibrate`: fit the delay model to the library in use, save the fit in the
/// cache (and at `save`), and hold the fit to every distinct block of `configs`
/// (unpipelined). Returns the page.
pub fn calibrate(
    setup: &crate::Setup,
    configs: &[std::path::PathBuf],
    save: Option<&Path>,
    work: &Path,
) -> Result<String> {
    let lib = setup.liberty.clone();
    let fit = setup.fit_calibration()?;
    eda::calibrate::save(&fit, &eda::calibrate::cache_path(&lib))?;
    if let Some(p) = save {
        eda::calibrate::save(&fit, p)?;
    }
    let cal = fit.calibration.clone();
    let setup = setup.clone().with_fixed_calibration(cal.clone());
    let mut blocks = Vec::new();
    let mut units = Vec::new();
    for path in configs {
        let cfg = crate::load(path, &setup)?;
        // Unpipelined, as the model's block figures are.
        let text = with_clock(&hwmodel::config::read_source(path)?.text, None)?;
        let cfg = setup.parse(&text, &cfg.name, &cfg.name)?;
        let built = cfg
            .units
            .iter()
            .map(|&u| eda::flow::build_with(&cfg, u, &cal))
            .collect::<Result<Vec<_>, _>>()?;
        let refs: Vec<&eda::flow::UnitRtl> = built.iter().collect();
        let areas = area::units_area(&refs, &lib, &work.join(&cfg.name))?;
        let mut seen = std::collections::BTreeSet::new();
        for a in &areas {
            for b in &a.blocks {
                let Some(timed_ps) = b.sta_delay_ps else {
                    continue;
                };
                if seen.insert(b.cost.module.clone()) {
                    blocks.push((
                        cfg.name.clone(),
                        b.cost.module.clone(),
                        delay::Measured {
                            name: b.instance.clone(),
                            class: None,
                            model_ps: b.model_delay_ps,
                            timed_ps,
                        },
                    ));
                }
            }
            if let Some(p) = &a.sign_off.in_to_out {
                units.push((
                    format!("{} {}", cfg.name, a.unit),
                    delay::Measured {
                        name: a.unit.to_string(),
                        class: None,
                        model_ps: a.model_unpipelined_ps,
                        timed_ps: p.arrival_ps,
                    },
                ));
            }
        }
    }
    Ok(calibration_markdown(&fit, &blocks, &units, &lib))
}
