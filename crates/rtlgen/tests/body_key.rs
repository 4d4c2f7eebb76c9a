//! Modules are shared by their structural key (`rtl::BodyKey`). This holds the key to the
//! printed reading: over every shipped config, at its own pipeline and at two clock
//! targets, two block modules of any units have equal keys exactly when their printed
//! bodies are equal once the module names and the units' prefixes are taken out.

use hwmodel::config;
use rtlgen::delay::Calibration;
use rtlgen::verilog::Rtl;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// A module's printed body and those of the modules below it, without comment lines,
/// with every module's own name and the unit's prefix replaced.
fn printed_body(rtl: &Rtl, module: &str) -> String {
    let mut key = String::new();
    for f in rtl.closure(module) {
        let body: Vec<&str> = f.text.lines().filter(|l| !l.starts_with("//")).collect();
        key += &body
            .join("\n")
            .replace(&f.module, "M")
            .replace(&format!("{}_", rtl.top), "U_");
        key.push('\n');
    }
    key
}

#[test]
fn equal_keys_are_exactly_equal_printed_bodies() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let cal = Calibration::built_in();
    let mut shared_across_units = 0;
    for name in ["default", "wide", "minimal", "pipelined", "texel8"] {
        let text = std::fs::read_to_string(root.join(format!("configs/{name}.toml"))).unwrap();
        for clock in [None, Some(2500), Some(1200)] {
            let text = match clock {
                None => text.clone(),
                Some(c) => {
                    let mut doc: toml_edit::DocumentMut = text.parse().unwrap();
                    doc["pipeline"] = toml_edit::table();
                    doc["pipeline"]["clock_ps"] = toml_edit::value(c as i64);
                    doc.to_string()
                }
            };
            let cfg = config::parse(&text, name, name).unwrap();
            // key -> printed body, and printed body -> key, over every unit of the config.
            let mut by_key: BTreeMap<String, (String, String)> = BTreeMap::new();
            let mut by_text: BTreeMap<String, String> = BTreeMap::new();
            for &unit in &cfg.units {
                let net = ir::Netlist::build(&cfg, unit).unwrap();
                let (_, rtl) = rtlgen::verilog::emit(&cfg, net, &cal).unwrap();
                for m in rtl.modules.iter().filter(|m| m.key.is_some()) {
                    let key = format!("{:?}", m.key.as_ref().unwrap());
                    let body = printed_body(&rtl, &m.name);
                    let at = format!("{name} at {clock:?}: {} ({unit})", m.name);
                    if let Some((other, first)) = by_key.get(&key) {
                        if let Some((k, (a, b))) = body
                            .lines()
                            .zip(other.lines())
                            .enumerate()
                            .find(|(_, (a, b))| a != b)
                        {
                            panic!(
                                "{at} has the key of {first} but prints another body; \
                                 line {}: `{a}` against `{b}`",
                                k + 1
                            );
                        }
                        assert_eq!(
                            body.len(),
                            other.len(),
                            "{at} and {first}: bodies differ in length"
                        );
                        shared_across_units += 1;
                    } else {
                        by_key.insert(key.clone(), (body.clone(), at.clone()));
                    }
                    if let Some(k) = by_text.insert(body, key.clone()) {
                        assert_eq!(k, key, "{at} prints the body of a module with another key");
                    }
                }
            }
        }
    }
    // The normalizers, the dot products and the specular power recur across units.
    assert!(
        shared_across_units > 20,
        "only {shared_across_units} modules shared"
    );
}
