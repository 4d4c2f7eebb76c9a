//! Area, transistors and depth of whole units, summed from the synthesis of each block
//! instance's module (one synthesis per distinct body), plus the pipeline registers of the
//! top module (counted analytically at the library's DFF area).

use crate::flow::UnitRtl;
use crate::synth::{self, ModuleCost, SynthError};
use crate::verilog::Rtl;
use hwmodel::Unit;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Mutex;

pub use crate::analytic::DFF_GE;

#[derive(Debug, Clone, serde::Serialize)]
pub struct BlockArea {
    /// Instance name in the top module (`normalizer_2`).
    pub instance: String,
    /// Block kind (`normalizer`).
    pub kind: String,
    /// The block's module in this unit's RTL (`proposed_normalizer`); `cost.module` names
    /// the module that was synthesized, which may be an equal body of another unit.
    pub module: String,
    pub cost: ModuleCost,
    /// The analytic model's estimate (`crate::analytic`), beside Yosys's figure.
    pub analytic_ge: f64,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct UnitArea {
    pub unit: Unit,
    pub blocks: Vec<BlockArea>,
    /// Pipeline register bits in the top module, and their analytic area.
    pub register_bits: u64,
    pub register_ge: f64,
    pub area_ge: f64,
    /// Analytic estimate of the whole unit, registers included.
    pub analytic_ge: f64,
    pub cells: u64,
    pub transistors: u64,
    /// Deepest block (cells on its longest path) and its ABC delay estimate.
    pub depth: u64,
    pub delay_ps: f64,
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
}

fn top_text(rtl: &Rtl) -> &str {
    &rtl.files
        .iter()
        .find(|f| f.module == rtl.top)
        .expect("a unit's RTL has its top module")
        .text
}

/// The top-level block instances of a unit's top module: (module, instance).
pub fn instances(rtl: &Rtl) -> Vec<(String, String)> {
    top_text(rtl)
        .lines()
        .filter_map(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            match w.as_slice() {
                [m, inst, ..]
                    if inst.starts_with("u_")
                        && l.starts_with("    ")
                        && !l.starts_with("     ") =>
                {
                    Some((m.to_string(), inst.trim_start_matches("u_").to_string()))
                }
                _ => None,
            }
        })
        .collect()
}

fn register_bits(rtl: &Rtl) -> u64 {
    top_text(rtl)
        .lines()
        .filter_map(|l| {
            let l = l.trim();
            let rest = l.strip_prefix("reg")?.trim_start();
            let r = rest.strip_prefix('[')?;
            let hi: u64 = r.split(':').next()?.parse().ok()?;
            Some(hi + 1)
        })
        .sum()
}

/// Synthesize the distinct modules of several units (two at a time) and sum each unit.
pub fn units_area(
    units: &[&UnitRtl],
    liberty: &Path,
    work: &Path,
) -> Result<Vec<UnitArea>, SynthError> {
    // Distinct bodies across all units, each synthesized once.
    let mut jobs: BTreeMap<String, (String, Vec<crate::verilog::RtlFile>)> = BTreeMap::new();
    for rtl in units.iter().map(|u| &u.rtl) {
        for (module, _) in instances(rtl) {
            let key = synth::body_key(rtl, &module);
            jobs.entry(key)
                .or_insert_with(|| (module.clone(), synth::closure(rtl, &module)));
        }
    }
    let queue = Mutex::new(
        jobs.iter()
            .map(|(k, (m, f))| (k.clone(), m.clone(), f.clone()))
            .collect::<Vec<_>>(),
    );
    let done: Mutex<BTreeMap<String, Result<ModuleCost, SynthError>>> = Mutex::new(BTreeMap::new());
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| loop {
                let Some((key, module, files)) = queue.lock().expect("queue").pop() else {
                    break;
                };
                let r = synth::synthesize(&files, &module, liberty, &work.join(&module));
                done.lock().expect("results").insert(key, r);
            });
        }
    });
    let mut done = done.into_inner().expect("results");
    let mut costs: BTreeMap<String, ModuleCost> = BTreeMap::new();
    for (k, r) in std::mem::take(&mut done) {
        costs.insert(k, r?);
    }
    let mut out = Vec::new();
    for u in units {
        let rtl = &u.rtl;
        let analytic: BTreeMap<String, f64> =
            crate::analytic::block_ge(&u.net).into_iter().collect();
        let mut blocks = Vec::new();
        for (module, instance) in instances(rtl) {
            let cost = costs[&synth::body_key(rtl, &module)].clone();
            let kind = instance
                .trim_end_matches(|c: char| c.is_ascii_digit())
                .trim_end_matches('_')
                .to_string();
            let analytic_ge = analytic.get(&instance).copied().unwrap_or(0.0);
            blocks.push(BlockArea {
                instance,
                kind,
                module,
                cost,
                analytic_ge,
            });
        }
        let bits = register_bits(rtl);
        let reg_ge = bits as f64 * DFF_GE;
        out.push(UnitArea {
            unit: u.net.unit,
            area_ge: blocks.iter().map(|b| b.cost.area_ge).sum::<f64>() + reg_ge,
            analytic_ge: blocks.iter().map(|b| b.analytic_ge).sum::<f64>() + reg_ge,
            cells: blocks.iter().map(|b| b.cost.cells).sum::<u64>() + bits,
            transistors: blocks.iter().map(|b| b.cost.transistors).sum(),
            depth: blocks.iter().map(|b| b.cost.depth).max().unwrap_or(0),
            delay_ps: blocks.iter().map(|b| b.cost.delay_ps).fold(0.0, f64::max),
            register_bits: bits,
            register_ge: reg_ge,
            blocks,
        });
    }
    Ok(out)
}
