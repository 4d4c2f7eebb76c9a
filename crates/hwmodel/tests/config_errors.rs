//! Every bad config gets an error that names the key and its line, never a panic.

use hwmodel::config;

fn default_text() -> String {
    std::fs::read_to_string(format!(
        "{}/../../configs/texel8.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle in text")
        + 1
}

/// (replace this, with this, the message must contain these, the line holding this).
const CASES: &[(&str, &str, &[&str], &str)] = &[
    (
        "lut_bits = 7",
        "lut_bitz = 7",
        &["unknown field `lut_bitz`"],
        "lut_bitz",
    ),
    (
        "lut_bits = 7",
        "lut_bits = 17",
        &["normalizer.lut_bits", "need --allow-large"],
        "lut_bits = 17",
    ),
    (
        "lut_bits = 7",
        "lut_bits = 25",
        &["normalizer.lut_bits", "outside 2..=24"],
        "lut_bits = 25",
    ),
    (
        "lut_bits = 7",
        "lut_bits = 1",
        &["normalizer.lut_bits"],
        "lut_bits = 1",
    ),
    (
        "rsqrt = { width = 16, frac = 14 }",
        "rsqrt = { width = 16, frac = 17 }",
        &["normalizer.rsqrt.frac", "do not fit"],
        "rsqrt =",
    ),
    (
        "rsqrt = { width = 16, frac = 14 }",
        "rsqrt = { width = 16, frac = 15 }",
        &["normalizer.rsqrt", "integer bits"],
        "rsqrt =",
    ),
    (
        "cross = { width = 24, frac = 14 }",
        "cross = { width = 65, frac = 14 }",
        &["classic.cross.width", "1..=64"],
        "cross =",
    ),
    (
        "cross = { width = 24, frac = 14 }",
        "cross = { width = 0, frac = 0 }",
        &["classic.cross.width"],
        "cross =",
    ),
    (
        "cross = { width = 24, frac = 14 }",
        "cross = { width = -4, frac = 0 }",
        &["classic.cross.width"],
        "cross =",
    ),
    (
        "cross = { width = 24, frac = 14 }",
        "cross = { width = 24, frac = -1 }",
        &["classic.cross.frac"],
        "cross =",
    ),
    (
        "weight_bits = 12",
        "weight_bits = 40",
        &["interpolator.weight_bits"],
        "weight_bits",
    ),
    (
        "weight_bits = 12",
        "weight_bits = \"twelve\"",
        &["invalid type", "line"],
        "weight_bits",
    ),
    (
        "max_exponent = 128",
        "max_exponent = 100",
        &["specular.max_exponent", "power of two"],
        "max_exponent",
    ),
    (
        "max_exponent = 128",
        "max_exponent = 0",
        &["specular.max_exponent"],
        "max_exponent",
    ),
    (
        "quant = \"RND\"  ",
        "quant = \"ROUND\"  ",
        &["unknown variant `ROUND`"],
        "ROUND",
    ),
    (
        "overflow = \"SAT\" ",
        "overflow = \"CLAMP\" ",
        &["unknown variant `CLAMP`"],
        "CLAMP",
    ),
    (
        "filter = \"trilinear\"",
        "filter = \"anisotropic\"",
        &["unknown variant `anisotropic`"],
        "anisotropic",
    ),
    (
        "method = \"squaring\"",
        "method = \"table\"",
        &["unknown variant `table`"],
        "method = \"table\"",
    ),
    (
        "format = { width = 15, frac = 14 }",
        "format = { width = 15, frac = 15 }",
        &["dot.format", "integer bits"],
        "format = { width = 15",
    ),
    (
        "format = { width = 15, frac = 14 }",
        "format = { width = 15, frac = 14, overflow = \"WRAP\" }",
        &["dot.format.overflow", "SAT"],
        "format = { width = 15",
    ),
    (
        "format = { width = 15, frac = 14 }",
        "format = { width = 15, frac = 14, signed = true }",
        &["unknown field `signed`"],
        "format = { width = 15",
    ),
    (
        "output_bits = 8",
        "output_bits = 17",
        &["combine.output_bits"],
        "output_bits",
    ),
    (
        "newton_steps = 1",
        "newton_steps = 1\ninterp_bits = 4",
        &["normalizer.interp_bits", "linear"],
        "interp_bits = 4",
    ),
    (
        "# clock_ps = 3500",
        "clock_ps = 5",
        &["pipeline.clock_ps", "outside 16..=10000000"],
        "clock_ps = 5",
    ),
    (
        "# clock_ps = 3500",
        "target_depth = 40",
        &["unknown field `target_depth`", "clock_ps"],
        "target_depth",
    ),
    (
        "# stages = 4",
        "stages = 65",
        &["pipeline.stages"],
        "stages = 65",
    ),
    (
        "[units]\nphong = true\nproposed = true\nclassic = true",
        "[units]",
        &["units", "no unit is enabled"],
        "[units]",
    ),
    (
        "[combine]",
        "[combine]\nextra = 1",
        &["unknown field `extra`"],
        "extra = 1",
    ),
    (
        "[dot]",
        "[dot]\n[dot] # again",
        &["duplicate", "line"],
        "# again",
    ),
    (
        "vertex = { width = 12, frac = 10 }",
        "vertex = { width = 1, frac = 0 }",
        &["interpolator.vertex.width", "signed"],
        "vertex =",
    ),
];

#[test]
fn bad_configs_name_key_and_line() {
    let base = default_text();
    for (from, to, wants, at) in CASES {
        assert!(
            base.contains(from),
            "case source `{from}` not in texel8.toml"
        );
        let text = base.replacen(from, to, 1);
        let err = match config::parse(&text, "bad.toml", "bad") {
            Ok(_) => panic!("`{to}` was accepted"),
            Err(e) => e.to_string(),
        };
        for w in *wants {
            assert!(err.contains(w), "`{to}`: message lacks `{w}`:\n{err}");
        }
        let line = line_of(&text, at);
        let located =
            err.contains(&format!("bad.toml:{line}:")) || err.contains(&format!("line {line}"));
        assert!(located, "`{to}`: message does not name line {line}:\n{err}");
    }
}

#[test]
fn missing_sections_and_files() {
    let base = default_text();
    let no_specular = base.replacen(
        "[specular]\nmethod = \"squaring\"            # squaring | logexp\nmax_exponent = 128\n",
        "",
        1,
    );
    let e = config::parse(&no_specular, "x.toml", "x")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("features.specular") && e.contains("[specular]"),
        "{e}"
    );
    let no_classic = base.replacen("[classic]", "[classic_unused]", 1);
    let e = config::parse(&no_classic, "x.toml", "x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("classic_unused"), "{e}");
    let e = config::load(std::path::Path::new("/nonexistent/bumpmux.toml")).unwrap_err();
    assert!(
        e.to_string()
            .contains("cannot read config `/nonexistent/bumpmux.toml`"),
        "{e}"
    );
    let dir = tempfile::tempdir().unwrap();
    let bin = dir.path().join("garbage.toml");
    std::fs::write(&bin, [0xff, 0xfe, 0x00, 0x81]).unwrap();
    assert!(config::load(&bin)
        .unwrap_err()
        .to_string()
        .contains("not UTF-8"));
    assert!(config::parse("", "e.toml", "e")
        .unwrap_err()
        .to_string()
        .contains("empty"));
}

#[test]
fn features_prune_the_datapath() {
    let base = default_text();
    let lean = base
        .replacen("specular = true", "specular = false", 1)
        .replacen("classic = true", "classic = false", 1)
        .replacen("filter = \"trilinear\"", "filter = \"nearest\"", 1);
    let c = config::parse(&lean, "lean.toml", "lean").unwrap();
    assert!(c.specular.is_none() && c.classic.is_none());
    let full = config::parse(&base, "d.toml", "d").unwrap();
    let ports = |c: &config::Resolved| hwmodel::units::Ports::of(c, hwmodel::Unit::Proposed);
    let (p_lean, p_full) = (ports(&c), ports(&full));
    assert!(!p_lean
        .inputs
        .iter()
        .any(|(n, _)| n.starts_with("h0") || n == "exponent" || n == "lod"));
    assert!(p_lean.inputs.len() < p_full.inputs.len());
    let nodes = |c: &config::Resolved| {
        let mut p = hwmodel::datapath::Probe::new();
        hwmodel::units::shade(&mut p, c, hwmodel::Unit::Proposed);
        p.nodes.len()
    };
    assert!(
        nodes(&c) * 2 < nodes(&full),
        "pruning removes the H path, specular power and filter"
    );
}

#[test]
fn config_hash_ignores_comments_and_follows_widths() {
    let base = default_text();
    let a = config::parse(&base, "a.toml", "a").unwrap().hash();
    let b = config::parse(&format!("# another comment\n{base}"), "b.toml", "b")
        .unwrap()
        .hash();
    let c = config::parse(
        &base.replacen("lut_bits = 7", "lut_bits = 8", 1),
        "c.toml",
        "c",
    )
    .unwrap()
    .hash();
    assert_eq!(a, b);
    assert_ne!(a, c);
}
