//! `bumpmux area`: cells, GE, transistors and depth per unit and per block, from Yosys, and
//! the headline proposed − phong against classic − phong.

use anyhow::Result;
use hwmodel::{Resolved, Unit};
use rtlgen::area::{self, UnitArea};
use std::fmt::Write as _;
use std::path::Path;

#[derive(serde::Serialize)]
pub struct Headline {
    /// proposed − phong with the texture filter shared with colour texturing (the paper's
    /// assumption), and counted in full.
    pub proposed_minus_phong_shared: f64,
    pub proposed_minus_phong_full: f64,
    pub classic_minus_phong_shared: f64,
    pub classic_minus_phong_full: f64,
    pub normal_mux_ge: f64,
}

fn headline(units: &[UnitArea]) -> Option<Headline> {
    let get = |u: Unit| units.iter().find(|a| a.unit == u);
    let (ph, pr, cl) = (get(Unit::Phong)?, get(Unit::Proposed)?, get(Unit::Classic)?);
    let tf = |a: &UnitArea| a.kind_ge("texture_filter");
    Some(Headline {
        proposed_minus_phong_full: pr.area_ge - ph.area_ge,
        proposed_minus_phong_shared: pr.area_ge - tf(pr) - ph.area_ge,
        classic_minus_phong_full: cl.area_ge - ph.area_ge,
        classic_minus_phong_shared: cl.area_ge - tf(cl) - ph.area_ge,
        normal_mux_ge: pr.kind_ge("normal_mux"),
    })
}

pub fn cmd_area(cfg: &Resolved, units: &[Unit], format: &str, work: &Path) -> Result<()> {
    let t = std::time::Instant::now();
    let mut built = Vec::new();
    for &u in units {
        built.push((u, rtlgen::flow::build(cfg, u)?));
    }
    let rtls: Vec<(Unit, &rtlgen::verilog::Rtl)> =
        built.iter().map(|(u, b)| (*u, &b.rtl)).collect();
    let lib = rtlgen::synth::default_liberty();
    let areas = area::units_area(&rtls, &lib, work)?;
    let secs = t.elapsed().as_secs_f64();
    let head = headline(&areas);
    let yosys = rtlgen::tools::find(rtlgen::tools::Tool::Yosys)?.version;
    let mut o = String::new();
    match format {
        "json" => {
            let v = serde_json::json!({
                "config": cfg.name, "config_hash": cfg.hash(), "yosys": yosys,
                "library": "lib/bumpmux_ge.lib", "units": areas, "headline": head, "synthesis_seconds": secs,
            });
            o = serde_json::to_string_pretty(&v)? + "\n";
        }
        "csv" => {
            o += "unit,instance,kind,module,cells,area_ge,transistors,flip_flops,depth,delay_ps\n";
            for a in &areas {
                for b in &a.blocks {
                    let c = &b.cost;
                    let _ = writeln!(
                        o,
                        "{},{},{},{},{},{:.2},{},{},{},{:.0}",
                        a.unit,
                        b.instance,
                        b.kind,
                        c.module,
                        c.cells,
                        c.area_ge,
                        c.transistors,
                        c.flip_flops,
                        c.depth,
                        c.delay_ps
                    );
                }
                let _ = writeln!(
                    o,
                    "{},registers,registers,,{},{:.2},,{},,",
                    a.unit, a.register_bits, a.register_ge, a.register_bits
                );
            }
        }
        _ => {
            let _ = writeln!(o, "# Area of config `{}` (hash {})\n", cfg.name, cfg.hash());
            let _ = writeln!(
                o,
                "Synthesized per block with {yosys} to `lib/bumpmux_ge.lib` (NanGate-45 relative areas in NAND2 gate\nequivalents, GE) in {secs:.0} s. Cells, GE, depth (`ltp -noff`, cells) and delay (ABC `stime`) are from\nYosys; transistors from `stat -tech cmos` on generic gates (flip-flops not counted). Pipeline\nregisters are counted analytically at the DFF area ({:.2} GE a bit).\n",
                area::DFF_GE
            );
            for a in &areas {
                let _ = writeln!(o, "## {}\n\n| block | module | cells | GE | transistors | depth | delay ps |\n|---|---|---:|---:|---:|---:|---:|", a.unit);
                for b in &a.blocks {
                    let c = &b.cost;
                    let _ = writeln!(
                        o,
                        "| {} | {} | {} | {:.1} | {} | {} | {:.0} |",
                        b.instance,
                        c.module,
                        c.cells,
                        c.area_ge,
                        c.transistors,
                        c.depth,
                        c.delay_ps
                    );
                }
                if a.register_bits > 0 {
                    let _ = writeln!(
                        o,
                        "| pipeline registers ({} bits, analytic) | | {} | {:.1} | | | |",
                        a.register_bits, a.register_bits, a.register_ge
                    );
                }
                let _ = writeln!(
                    o,
                    "| **total** | | **{}** | **{:.1}** | **{}** | {} (deepest block) | {:.0} |\n",
                    a.cells, a.area_ge, a.transistors, a.depth, a.delay_ps
                );
            }
            if let Some(h) = &head {
                let _ = writeln!(o, "## Headline\n\n| difference | texture filter shared (paper) | texture filter in full |\n|---|---:|---:|");
                let _ = writeln!(
                    o,
                    "| proposed − phong | {:.1} GE | {:.1} GE |",
                    h.proposed_minus_phong_shared, h.proposed_minus_phong_full
                );
                let _ = writeln!(
                    o,
                    "| classic − phong | {:.1} GE | {:.1} GE |",
                    h.classic_minus_phong_shared, h.classic_minus_phong_full
                );
                let ratio = |a: f64, b: f64| {
                    if a.abs() > 0.0 {
                        format!("{:.1}x", b / a)
                    } else {
                        "n/a".into()
                    }
                };
                let _ = writeln!(
                    o,
                    "| (classic − phong) / (proposed − phong) | {} | {} |\n",
                    ratio(h.proposed_minus_phong_shared, h.classic_minus_phong_shared),
                    ratio(h.proposed_minus_phong_full, h.classic_minus_phong_full)
                );
                let _ = writeln!(o, "The normal mux alone: {:.1} GE.", h.normal_mux_ge);
            }
        }
    }
    crate::print_out(&o);
    Ok(())
}
