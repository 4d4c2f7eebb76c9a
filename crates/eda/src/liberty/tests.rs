use super::*;

fn lib(cells: &str) -> String {
    format!("library (t) {{\n  time_unit : \"1ns\";\n  capacitive_load_unit (1, pf);\n{cells}}}\n")
}
const INV: &str = "cell (I) { area : 0.5; pin (A) { direction : input; capacitance : 0.002; } pin (Y) { direction : output; function : \"A'\"; } }\n";
const NAND: &str = "cell (ND2) { area : 0.8;\n pin (A) { direction : input; capacitance : 0.003; }\n pin (B) { direction : input; }\n pin (Y) { direction : output; function : \"(A B)'\"; } }\n";
const BIG_NAND: &str = "cell (ND2X4) { area : 2.4; pin (A) { direction : input; } pin (B) { direction : input; } pin (Y) { direction : output; function : \"!(A&B)\"; } }\n";
const DFF: &str = "cell (FD) { area : 4.5;\n ff (IQ, IQN) {\n next_state : \"D\";\n clocked_on : \"CK\";\n }\n pin (D) { direction : input; }\n pin (CK) { direction : input; clock : true; }\n pin (Q) { direction : output; function : \"IQ\"; } }\n";

#[test]
fn the_built_in_library_has_every_cell_the_flow_needs() {
    let l = parse(BUILT_IN_TEXT, Path::new("bumpmux_ge.lib"), &[]).unwrap();
    assert_eq!(l.name, "bumpmux_ge");
    assert_eq!(l.nand2_area, 1.0);
    assert_eq!(l.flip_flops, ["DFF", "DFFR"]);
    assert_eq!(l.time_unit_ps, 1000.0);
    assert_eq!(l.cap_unit_ff, 1000.0);
    assert!(l.excluded.is_empty(), "{:?}", l.excluded);
}

#[test]
fn cells_are_known_by_function_not_name() {
    let l = parse(
        &lib(&[INV, BIG_NAND, NAND, DFF].concat()),
        Path::new("x.lib"),
        &[],
    )
    .unwrap();
    // The smallest NAND2 is the gate equivalent, and its input the fan-out unit.
    assert_eq!(l.nand2_area, 0.8);
    assert_eq!(l.nand2_input_cap, 0.003);
    assert_eq!(l.flip_flops, ["FD"]);
    assert_eq!(l.cells.len(), 4);
}

#[test]
fn a_missing_cell_is_named() {
    let p = Path::new("user.lib");
    let e = parse(&lib(&[NAND, DFF].concat()), p, &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("user.lib") && e.contains("inverter"), "{e}");
    let e = parse(&lib(&[INV, DFF].concat()), p, &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("2-input NAND"), "{e}");
    let e = parse(&lib(&[INV, NAND].concat()), p, &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("D flip-flop"), "{e}");
    let e = parse("library (t) { }", p, &[]).unwrap_err().to_string();
    assert!(e.contains("no cell groups"), "{e}");
}

#[test]
fn a_parse_error_names_the_file_and_its_line() {
    let text = "library (t) {\n  time_unit : \"1ns\";\n  cell (I) {\n    area 1;\n  }\n}\n";
    let e = parse(text, Path::new("bad.lib"), &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("bad.lib") && e.contains("line 4"), "{e}");
    let e = parse(&lib("").replace("1ns", "1GE"), Path::new("u.lib"), &[]);
    assert!(e.is_err());
}

#[test]
fn dont_use_removes_cells_from_mapping_and_says_why() {
    let extra = INV.replace("cell (I)", "cell (X_lpflow_inv)");
    let text = lib(&[INV, NAND, DFF, extra.as_str()].concat());
    let l = parse(&text, Path::new("d.lib"), &["ND2*".to_string()]);
    // ND2 was the only NAND2: refused, by name of what is missing.
    let e = l.unwrap_err().to_string();
    assert!(e.contains("2-input NAND"), "{e}");
    let l = parse(&text, Path::new("d.lib"), &["F?".to_string()]);
    assert!(l.unwrap_err().to_string().contains("D flip-flop"));
    let l = parse(&text, Path::new("d.lib"), &[]).unwrap();
    assert_eq!(l.excluded.len(), 1);
    assert_eq!(l.excluded[0].cell, "X_lpflow_inv");
    assert!(l.excluded[0].reason.contains("isolation"));
    let mapped = std::fs::read_to_string(&l.map_path).unwrap();
    assert!(!mapped.contains("X_lpflow_inv") && mapped.contains("ND2"));
    assert!(parse(&text, Path::new("d.lib"), &["[".to_string()]).is_err());
}

#[test]
fn tables_interpolate_and_extrapolate() {
    let t = Table {
        index_1: vec![0.0, 1.0],
        index_2: vec![0.0, 2.0],
        values: vec![1.0, 3.0, 2.0, 4.0],
    };
    assert_eq!(t.at(0.0, 0.0), 1.0);
    assert_eq!(t.at(1.0, 2.0), 4.0);
    assert_eq!(t.at(0.5, 1.0), 2.5);
    // Past the last index, the last segment's slope continues.
    assert_eq!(t.at(2.0, 0.0), 3.0);
    let s = Table {
        values: vec![7.0],
        ..Table::default()
    };
    assert_eq!(s.at(5.0, 5.0), 7.0);
}

#[test]
fn functions_read_as_liberty_writes_them() {
    let nand = Some(vec![true, true, true, false]);
    for f in ["!(A&B)", "(A*B)'", "!(A B)", "!A+!B", "A'|B'"] {
        let c = NAND.replace("(A B)'", f);
        let l = parse(
            &lib(&[INV, c.as_str(), DFF].concat()),
            Path::new("f.lib"),
            &[],
        )
        .unwrap();
        assert_eq!(l.cell("ND2").unwrap().truth_table(), nand, "{f}");
    }
    let x = NAND.replace("(A B)'", "A^B");
    let l = parse(
        &lib(&[INV, NAND, DFF, x.replace("ND2", "X2").as_str()].concat()),
        Path::new("f.lib"),
        &[],
    )
    .unwrap();
    assert_eq!(
        l.cell("X2").unwrap().truth_table(),
        Some(vec![false, true, true, false])
    );
}
