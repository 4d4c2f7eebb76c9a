//! Reading a Liberty file through `liberty-db`: units, cells, pin functions, `ff` groups,
//! NLDM timing arcs and internal power, `dont_use`, with errors that name the line.

use super::*;
use crate::Error;

pub(super) fn read_internal(p: &liberty_db::Pin<DefaultCtx>) -> Vec<InternalPower> {
    p.internal_power
        .iter()
        .map(|ip| InternalPower {
            related: ip.related_pin.inner.iter().cloned().collect(),
            rise: ip
                .rise_power
                .as_ref()
                .or(ip.power.as_ref())
                .map(Table::from_lookup),
            fall: ip
                .fall_power
                .as_ref()
                .or(ip.power.as_ref())
                .map(Table::from_lookup),
        })
        .collect()
}

/// Read and check Liberty text; `path` is the file it came from.
pub fn parse(text: &str, path: &Path, dont_use: &[String]) -> Result<Liberty, Error> {
    let shown = path.display().to_string();
    let lib = Library::<DefaultCtx>::parse_lib(text, Some(path)).map_err(|e| {
        Error::LibraryParse {
            path: shown.clone(),
            // The crate counts lines from 0.
            reason: one_based_line(&e.to_string()),
        }
    })?;
    if lib.cell.is_empty() {
        return Err(Error::NoCells { path: shown });
    }
    // The crate falls back to 1 ns on a time unit it cannot read; say so instead.
    if let Some(v) = lib.attributes.get("time_unit") {
        return Err(Error::Units {
            path: shown,
            what: format!("time_unit {v:?} is not one of 1ps, 10ps, 100ps, 1ns"),
        });
    }
    // Units are decimal multiples; round away the float error of the crate's SI value.
    let nice = |x: f64| (x * 1e6).round() / 1e6;
    let time_unit_ps = nice(lib.time_unit.value() * 1e12);
    let cap_unit_ff = lib
        .capacitive_load_unit
        .as_ref()
        .map_or(1000.0, |u| nice(u.value() * 1e15));
    let leakage_unit_nw = lib
        .leakage_power_unit
        .as_ref()
        .map_or(1.0, |u| nice(u.value() * 1e9));
    let voltage = lib
        .nom_voltage
        .or_else(|| lib.operating_conditions.iter().next().map(|o| o.voltage))
        .unwrap_or(1.0)
        * lib.voltage_unit.value();

    let mut cells = Vec::new();
    let mut excluded = Vec::new();
    for c in &lib.cell {
        let cell = read_cell(c, &shown)?;
        let mut reason = None;
        if c.dont_use == Some(true) {
            reason = Some("dont_use in the library".to_string());
        }
        for (p, why) in DEFAULT_DONT_USE {
            if reason.is_none() && pattern_matches(p, &cell.name)? {
                reason = Some(format!("{why} (default pattern `{p}`)"));
            }
        }
        for p in dont_use {
            if reason.is_none() && pattern_matches(p, &cell.name)? {
                reason = Some(format!("--dont-use `{p}`"));
            }
        }
        if let Some(reason) = reason {
            excluded.push(Excluded {
                cell: cell.name.clone(),
                reason,
            });
        }
        cells.push(cell);
    }
    let usable = |c: &&Cell| !excluded.iter().any(|e| e.cell == c.name);
    let has_inverter = cells
        .iter()
        .filter(usable)
        .any(|c| c.truth_table() == Some(vec![true, false]));
    if !has_inverter {
        return Err(Error::LibraryMissing {
            path: shown,
            what: "inverter (a 1-input cell with function !A)",
            why: "ABC maps logic to the library's cells and needs an inverter",
        });
    }
    // Rows in input order: (A, B) = 00, 10, 01, 11 with the first input as bit 0.
    let nand2 = cells
        .iter()
        .filter(usable)
        .filter(|c| c.truth_table() == Some(vec![true, true, true, false]) && c.area > 0.0)
        .min_by(|a, b| a.area.total_cmp(&b.area));
    let Some(nand2) = nand2 else {
        return Err(Error::LibraryMissing {
            path: shown,
            what: "2-input NAND with an area (function !(A&B), `area : X;`)",
            why: "ABC needs it to map logic, and reported areas are in its gate equivalents",
        });
    };
    let (nand2_area, nand2_input_cap) = (nand2.area, nand2.inputs[0].capacitance);
    let rising_d = |c: &Cell| {
        c.ff.as_ref().is_some_and(|ff| {
            let pin = |e: &Expr| matches!(e, Expr::Variable(v) if c.input(v).is_some());
            pin(&ff.next_state) && pin(&ff.clocked_on)
        })
    };
    let flip_flops: Vec<String> = cells
        .iter()
        .filter(|c| c.ff.is_some())
        .map(|c| c.name.clone())
        .collect();
    if !cells.iter().filter(usable).any(rising_d) {
        return Err(Error::LibraryMissing {
            path: shown,
            what: "D flip-flop clocked on the rising edge (an `ff` group with next_state a pin and clocked_on a pin)",
            why: "pipeline registers map to it (`dfflibmap`)",
        });
    }
    let hash = digest(text);
    let cache = crate::workdir::cache_dir().join("liberty");
    let stem = path
        .file_name()
        .map(|f| {
            f.to_string_lossy()
                .trim_end_matches(".gz")
                .trim_end_matches(".lib")
                .to_string()
        })
        .unwrap_or_else(|| "library".into());
    let plain = path
        .extension()
        .is_some_and(|e| e == "lib" || e == "liberty");
    let text_path = if plain {
        path.to_path_buf()
    } else {
        write_cached(&cache, text, |t| format!("{stem}-{t}.lib"))?
    };
    let map_path = if excluded.is_empty() {
        text_path.clone()
    } else {
        let mut kept = lib.clone();
        kept.cell
            .retain(|c| !excluded.iter().any(|e| e.cell == c.name));
        // The crate writes a `**` banner first, which is not Liberty syntax.
        let written = kept.to_string();
        let body = written
            .split_once('\n')
            .filter(|(first, _)| first.starts_with("**"))
            .map_or(written.as_str(), |(_, rest)| rest);
        write_cached(&cache, body, |t| format!("{stem}-mapped-{hash}-{t}.lib"))?
    };
    Ok(Liberty {
        path: path.to_path_buf(),
        map_path,
        text_path,
        name: lib.name.first().cloned().unwrap_or_default(),
        cells: Arc::new(cells),
        nand2_area,
        nand2_input_cap,
        flip_flops,
        time_unit_ps,
        cap_unit_ff,
        voltage,
        leakage_unit_nw,
        excluded,
        hash,
        built_in: false,
    })
}

/// The crate's `line N` counts from 0; editors count from 1.
pub(super) fn one_based_line(msg: &str) -> String {
    let Some(i) = msg.find("line ") else {
        return msg.to_string();
    };
    let digits: String = msg[i + 5..]
        .chars()
        .take_while(char::is_ascii_digit)
        .collect();
    match digits.parse::<u64>() {
        Ok(n) => format!(
            "{}line {}{}",
            &msg[..i],
            n + 1,
            &msg[i + 5 + digits.len()..]
        ),
        Err(_) => msg.to_string(),
    }
}

pub(super) fn read_cell(c: &liberty_db::Cell<DefaultCtx>, path: &str) -> Result<Cell, Error> {
    let mut inputs = Vec::new();
    let mut outputs = Vec::new();
    for p in &c.pin {
        match p.direction {
            Some(Direction::Input) => {
                let setup = p
                    .timing
                    .iter()
                    .find(|t| t.timing_type == Some(TimingType::SETUP_RISING))
                    .and_then(|t| {
                        // The larger of the two constraints.
                        let r = t.rise_constraint.as_ref().map(Table::from_timing);
                        let f = t.fall_constraint.as_ref().map(Table::from_timing);
                        match (r, f) {
                            (Some(r), Some(f)) => Some(if f.at(0.0, 0.0) > r.at(0.0, 0.0) {
                                f
                            } else {
                                r
                            }),
                            (r, f) => r.or(f),
                        }
                    });
                inputs.push(InputPin {
                    name: p.name.clone(),
                    capacitance: p.capacitance.unwrap_or(0.0),
                    clock: p.clock == Some(true),
                    setup,
                    internal: read_internal(p),
                });
            }
            Some(Direction::Output) => {
                let arcs = p
                    .timing
                    .iter()
                    .filter(|t| {
                        matches!(
                            t.timing_type,
                            None | Some(TimingType::COMBINATIONAL) | Some(TimingType::RISING_EDGE)
                        )
                    })
                    .flat_map(|t| {
                        t.related_pin.inner.iter().map(move |from| TimingArc {
                            from: from.clone(),
                            clock_edge: t.timing_type == Some(TimingType::RISING_EDGE),
                            cell_rise: t.cell_rise.as_ref().map(Table::from_timing),
                            cell_fall: t.cell_fall.as_ref().map(Table::from_timing),
                            rise_transition: t.rise_transition.as_ref().map(Table::from_timing),
                            fall_transition: t.fall_transition.as_ref().map(Table::from_timing),
                        })
                    })
                    .collect();
                outputs.push(OutputPin {
                    name: p.name.clone(),
                    function: p.function.as_ref().map(|f| f.expr.clone()),
                    arcs,
                    internal: read_internal(p),
                });
            }
            _ => {}
        }
    }
    let ff = match c.ff.iter().next() {
        Some(ff) => {
            let (Some(next), Some(clk)) = (ff.next_state.as_ref(), ff.clocked_on.as_ref()) else {
                return Err(Error::Cell {
                    path: path.to_string(),
                    cell: c.name.clone(),
                    reason: "an ff group needs next_state and clocked_on".into(),
                });
            };
            Some(Ff {
                state: ff.variable1.clone(),
                state_n: ff.variable2.clone(),
                next_state: next.expr.clone(),
                clocked_on: clk.expr.clone(),
                clear: ff.clear.as_ref().map(|e| e.expr.clone()),
                preset: ff.preset.as_ref().map(|e| e.expr.clone()),
            })
        }
        None => None,
    };
    Ok(Cell {
        name: c.name.clone(),
        area: c.area.unwrap_or(0.0),
        inputs,
        outputs,
        other_state: ff.is_none()
            && (!c.latch.is_empty()
                || !c.ff_bank.is_empty()
                || !c.latch_bank.is_empty()
                || c.statetable.is_some()),
        ff,
        leakage: c.cell_leakage_power.unwrap_or(0.0),
    })
}
