//! Area, transistors and timing of whole units: area summed from the synthesis of each
//! block instance's module (one synthesis per distinct body), plus the top module's
//! pipeline registers at the library's DFF area. Timing is OpenSTA's sign-off of the
//! mapped unit ([`crate::sta`]), which decides whether a clock target is met; the mapped
//! netlists stitched through the hierarchy ([`crate::timing`]) give a fast estimate
//! beside it.

use crate::flow::UnitRtl;
use crate::synth::{self, ModuleCost};
use crate::timing::{self, UnitTiming};
use crate::Error;
use hwmodel::Unit;
use std::collections::BTreeMap;
use std::path::Path;

pub use rtlgen::analytic::DFF_GE;

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct BlockArea {
    /// Instance name in the top module (`normalizer_2`).
    pub instance: String,
    /// Block kind (`normalizer`).
    pub kind: String,
    /// The block's module in this unit's RTL (`proposed_normalizer`); `cost.module` names
    /// the module that was synthesized, which may be an equal body of another unit.
    pub module: String,
    pub cost: ModuleCost,
    /// The analytic model's estimate (`rtlgen::analytic`), beside Yosys's figure.
    pub analytic_ge: f64,
    /// The delay model's longest path in the block, beside ABC's `cost.delay_ps`.
    pub model_delay_ps: f64,
    /// OpenSTA's longest input-to-output path of the block's netlist alone, at nominal
    /// slew and a fan-out-of-four load (ps); for blocks without registers.
    #[serde(default)]
    pub sta_delay_ps: Option<f64>,
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct UnitArea {
    pub unit: Unit,
    pub blocks: Vec<BlockArea>,
    /// Pipeline register bits in the top module, and their area at the DFF's.
    pub register_bits: u64,
    pub register_ge: f64,
    /// Register bits inside the blocks (mapped by Yosys, in the blocks' GE).
    pub block_register_bits: u64,
    /// How the registers were placed (`min_registers` or `asap`), and the register bits,
    /// valid chain included, that ASAP places at the same latency and clock.
    #[serde(default)]
    pub schedule: String,
    #[serde(default)]
    pub asap_register_bits: u64,
    /// Top-module register bits that carry the normal mux's own input ports (`nt_*`,
    /// `bump`) to its stage: with the mux block's GE, what the proposed unit adds to phong.
    #[serde(default)]
    pub mux_input_register_bits: u64,
    pub area_ge: f64,
    /// Analytic estimate of the whole unit, registers included.
    pub analytic_ge: f64,
    pub cells: u64,
    pub transistors: u64,
    /// The unit's critical path across the hierarchy: cells on it and its delay (ps,
    /// logic only, as ABC's `stime` counts it).
    pub depth: u64,
    pub delay_ps: f64,
    /// Register stages, the clock target and the timing of the mapped netlists.
    pub latency: u32,
    pub clock_ps: Option<u32>,
    /// The stitched estimate: arcs at nominal slew and load, no setup.
    pub timing: UnitTiming,
    /// OpenSTA's sign-off timing of the mapped unit at the clock target.
    #[serde(default)]
    pub sign_off: crate::sta::SignOff,
    /// The delay model's figures for the same schedule (clock-to-Q included).
    pub model_stage_ps: f64,
    pub model_unpipelined_ps: f64,
}

impl UnitArea {
    /// Total GE of the blocks of one kind.
    pub fn kind_ge(&self, kind: &str) -> f64 {
        self.blocks
            .iter()
            .filter(|b| b.kind == kind)
            .map(|b| b.cost.area_ge)
            .sum()
    }
    /// The stage delay the clock target needs, when OpenSTA finds it missed (WNS < 0).
    pub fn misses_clock(&self) -> Option<f64> {
        self.clock_ps?;
        (!self.sign_off.met()).then_some(self.sign_off.stage_ps)
    }
    /// Fragments per second at the fastest clock OpenSTA passes (one per clock).
    pub fn fragments_per_second(&self) -> f64 {
        1e12 / self.sign_off.stage_ps.max(1.0)
    }
}

/// Synthesize the distinct modules of several units (two at a time), sum each unit's
/// area and time it.
pub fn units_area(
    units: &[&UnitRtl],
    liberty: &crate::liberty::Liberty,
    work: &Path,
) -> Result<Vec<UnitArea>, Error> {
    // Distinct bodies across all units (by structural key), each synthesized once, in the
    // order first met.
    type Key = std::sync::Arc<rtlgen::rtl::BodyKey>;
    let mut jobs: Vec<(Key, String, Vec<rtlgen::verilog::RtlFile>)> = Vec::new();
    let mut seen: std::collections::HashSet<Key> = Default::default();
    for rtl in units.iter().map(|u| &u.rtl) {
        for (module, _) in rtl.instances() {
            let key = synth::body_key(rtl, &module);
            if seen.insert(key.clone()) {
                jobs.push((key, module.clone(), rtl.closure(&module)));
            }
        }
    }
    let results = crate::parallel::each(&jobs, |_, (_, module, files)| {
        synth::synthesize(files, module, liberty, &work.join(module))
    });
    let mut costs: Vec<(Key, ModuleCost)> = Vec::new();
    for ((k, _, _), r) in jobs.iter().zip(results) {
        costs.push((k.clone(), r?));
    }
    let cost_of: std::collections::HashMap<&Key, &ModuleCost> =
        costs.iter().map(|(k, c)| (k, c)).collect();
    // Combinational blocks timed alone by OpenSTA, one session for all.
    let comb: Vec<(&Key, &ModuleCost)> = costs
        .iter()
        .filter(|(_, c)| c.flip_flops == 0)
        .map(|(k, c)| (k, c))
        .collect();
    let renamed: Vec<(String, String)> = comb
        .iter()
        .enumerate()
        .map(|(k, (_, c))| {
            let name = format!("block{k:03}");
            let text = c.netlist.named(&name);
            (name, text)
        })
        .collect();
    let sta_delays: std::collections::HashMap<&Key, f64> = if renamed.is_empty() {
        Default::default()
    } else {
        comb.iter()
            .map(|(k, _)| *k)
            .zip(crate::sta::combinational_delays(
                &renamed,
                liberty,
                &work.join("sta_blocks"),
            )?)
            .collect()
    };
    let cells = timing::library(liberty);
    let mut out = Vec::new();
    for u in units {
        let rtl = &u.rtl;
        let regs: BTreeMap<String, f64> =
            rtlgen::analytic::block_register_ge(&u.net, &rtl.schedule)
                .into_iter()
                .collect();
        let analytic: BTreeMap<String, f64> = rtlgen::analytic::block_ge(&u.net)
            .into_iter()
            .map(|(b, g)| {
                let r = regs.get(&b).copied().unwrap_or(0.0);
                (b, g + r)
            })
            .collect();
        let scope = u.net.children(0).first().copied().expect("unit scope");
        let block_of: BTreeMap<String, usize> = u
            .net
            .children(scope)
            .into_iter()
            .map(|b| (u.net.blocks[b].name.clone(), b))
            .collect();
        let mut blocks = Vec::new();
        let mut netlists = BTreeMap::new();
        for (module, instance) in rtl.instances() {
            let key = synth::body_key(rtl, &module);
            let cost = cost_of[&key].clone();
            let b = block_of[&instance];
            let kind = u.net.blocks[b].kind.to_string();
            let analytic_ge = analytic.get(&instance).copied().unwrap_or(0.0);
            netlists.insert(module.clone(), cost.netlist.named(&module));
            blocks.push(BlockArea {
                model_delay_ps: rtlgen::pipeline::block_path_ps(&u.net, &rtl.schedule, b),
                sta_delay_ps: sta_delays.get(&key).copied(),
                instance,
                kind,
                module,
                cost,
                analytic_ge,
            });
        }
        let timing = timing::unit_timing(rtl, &netlists, &cells)?;
        let bits = rtl.top_module().register_bits();
        let reg_ge = bits as f64 * DFF_GE;
        let mut unit_area = UnitArea {
            unit: u.net.unit,
            area_ge: blocks.iter().map(|b| b.cost.area_ge).sum::<f64>() + reg_ge,
            analytic_ge: blocks.iter().map(|b| b.analytic_ge).sum::<f64>() + reg_ge,
            cells: blocks.iter().map(|b| b.cost.cells).sum::<u64>() + bits,
            transistors: blocks.iter().map(|b| b.cost.transistors).sum(),
            depth: timing.critical.cells,
            delay_ps: timing.critical.delay_ps,
            register_bits: bits,
            register_ge: reg_ge,
            block_register_bits: rtl.register_bits() - bits,
            schedule: rtl.schedule.kind.name().to_string(),
            // The schedule counts data bits; the RTL adds the valid chain, one per stage.
            asap_register_bits: rtl.schedule.asap_register_bits + rtl.latency as u64,
            mux_input_register_bits: rtl.schedule.input_register_bits_for(&u.net, "normal_mux"),
            latency: rtl.latency,
            clock_ps: rtl.schedule.clock_ps,
            model_stage_ps: rtl.schedule.stage_delay_ps,
            model_unpipelined_ps: rtl.schedule.unpipelined_ps,
            timing,
            sign_off: crate::sta::SignOff::default(),
            blocks,
        };
        unit_area.sign_off = crate::sta::sign_off(
            rtl,
            &netlists,
            liberty,
            rtl.schedule.clock_ps.map(f64::from),
            &work.join(format!("sta_{}", u.net.unit)),
        )?;
        out.push(unit_area);
    }
    Ok(out)
}

/// The whole unit synthesized flattened (one Yosys run, ABC across block boundaries):
/// the cross-check of [`units_area`]'s stitched timing.
pub fn flat_synthesis(
    u: &UnitRtl,
    liberty: &crate::liberty::Liberty,
    work: &Path,
) -> Result<ModuleCost, Error> {
    synth::synthesize(&u.rtl.files, &u.rtl.top, liberty, work)
}
