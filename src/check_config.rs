//! `bumpmux check-config`: the resolved format of every node, grouped by block.

use anyhow::Result;
use hwmodel::datapath::Probe;
use hwmodel::{units, Resolved};
use std::fmt::Write as _;

pub fn run(cfg: &Resolved, all: bool) -> Result<()> {
    let mut o = String::new();
    writeln!(o, "config `{}` is valid (hash {})", cfg.name, cfg.hash())?;
    writeln!(
        o,
        "units: {}",
        cfg.units
            .iter()
            .map(|u| u.name())
            .collect::<Vec<_>>()
            .join(", ")
    )?;
    for &unit in &cfg.units {
        let mut p = Probe::new();
        units::shade(&mut p, cfg, unit);
        let ge = explore::unit_ge(cfg, unit)?;
        writeln!(
            o,
            "\n== {unit}: {} inputs, {} nodes, {} LUT bits, about {:.0} GE (analytic estimate)",
            p.inputs.len(),
            p.nodes.len(),
            p.table_bits(),
            ge
        )?;
        writeln!(o, "inputs:")?;
        let mut i = 0;
        while i < p.inputs.len() {
            // Group consecutive ports of one format: `n0_x..n2_z  s12.10`.
            let f = p.inputs[i].1;
            let mut j = i;
            while j + 1 < p.inputs.len() && p.inputs[j + 1].1 == f {
                j += 1;
            }
            let names = if i == j {
                p.inputs[i].0.clone()
            } else {
                format!("{} .. {} ({})", p.inputs[i].0, p.inputs[j].0, j - i + 1)
            };
            writeln!(o, "  {f:<9} {names}")?;
            i = j + 1;
        }
        writeln!(o, "outputs:")?;
        for (n, f) in &p.outputs {
            writeln!(o, "  {f:<9} {n}")?;
        }
        writeln!(o, "nodes (block, op, format, label):")?;
        let mut k = 0;
        while k < p.nodes.len() {
            let n = &p.nodes[k];
            let mut run = 1;
            if !all {
                while k + run < p.nodes.len() {
                    let m = &p.nodes[k + run];
                    if m.block == n.block && m.op == n.op && m.fmt == n.fmt && m.label == n.label {
                        run += 1;
                    } else {
                        break;
                    }
                }
            }
            let count = if run > 1 {
                format!(" x{run}")
            } else {
                String::new()
            };
            let label = n
                .label
                .as_deref()
                .map(|l| format!("  `{l}`"))
                .unwrap_or_default();
            writeln!(
                o,
                "  {:<44} {:<8} {:<9}{count}{label}",
                n.block,
                n.op,
                n.fmt.to_string()
            )?;
            k += run;
        }
        writeln!(o, "tables:")?;
        for (path, t) in &p.tables {
            writeln!(
                o,
                "  {:<44} {:<11} {} entries of {} ({} bits)",
                path,
                t.name,
                t.values.len(),
                t.fmt,
                t.bits()
            )?;
        }
    }
    crate::print_out(&o);
    Ok(())
}
