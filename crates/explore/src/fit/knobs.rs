//! The knobs `fit` turns: which keys of the config narrow (integer bits as `key#int`), one
//! step narrower of each, the comments written beside a choice, and the base switched
//! to each block's other method.

use super::*;

/// A config edit: keys and their values, for `edit::point_text`.
pub(super) type Settings = Vec<(String, String)>;

/// The integer-bit knob of a format key: one integer bit fewer, same fraction bits.
pub(super) const INT_SUFFIX: &str = "#int";

/// A narrowing step of one knob, as settings for `sweep::point_text`, or None at its floor.
/// `KEY#int` drops an integer bit, allowed only while the measured range still fits.
pub(super) fn narrower(
    doc: &toml_edit::DocumentMut,
    key: &str,
    ranges: &[KeyRange],
) -> Option<Vec<(String, String)>> {
    if let Some(base) = key.strip_suffix(INT_SUFFIX) {
        let r = ranges.iter().find(|r| r.key == base)?;
        let mut item = doc.as_item();
        for p in base.split('.') {
            item = item.as_table_like()?.get(p)?;
        }
        let t = item.as_table_like()?;
        let w = t.get("width")?.as_integer()?;
        let f = t.get("frac")?.as_integer()?;
        let signed = r.format.starts_with('s');
        return covers(signed, w - 1, f, r.lo, r.hi)
            .then(|| vec![(format!("{base}.width"), (w - 1).to_string())]);
    }
    let parts: Vec<&str> = key.split('.').collect();
    let mut item = doc.as_item();
    for p in &parts {
        item = item.as_table_like()?.get(p)?;
    }
    if let Some(t) = item.as_table_like() {
        let w = t.get("width")?.as_integer()?;
        let f = t.get("frac")?.as_integer()?;
        if w <= 3 || f <= 1 {
            return None;
        }
        return Some(vec![
            (format!("{key}.width"), (w - 1).to_string()),
            (format!("{key}.frac"), (f - 1).to_string()),
        ]);
    }
    let n = item.as_integer()?;
    let floor = match config::knob_of(key)?.kind {
        config::KnobKind::Count { floor, .. } => floor,
        _ => return None,
    };
    (n > floor).then(|| vec![(key.to_string(), (n - 1).to_string())])
}

/// The keys fit may narrow, for `unit`: every knob of [`config::KNOBS`] the config has
/// (a format's width and fraction together, a count by one), plus the integer bits of
/// each format with measured headroom (`KEY#int`).
pub(super) fn knob_keys(
    doc: &toml_edit::DocumentMut,
    unit: Unit,
    ranges: &[KeyRange],
) -> Vec<String> {
    let mut out = Vec::new();
    for k in config::KNOBS.iter().filter(|k| k.applies(unit)) {
        if value_text(doc, k.key) == "?" {
            continue;
        }
        if k.is_format()
            && ranges
                .iter()
                .any(|r| r.key == k.key && r.spare_int_bits > 0)
        {
            out.push(format!("{}{INT_SUFFIX}", k.key));
        }
        out.push(k.key.to_string());
    }
    out
}

pub(super) fn value_text(doc: &toml_edit::DocumentMut, key: &str) -> String {
    let mut item = doc.as_item();
    for p in key.split('.') {
        match item.as_table_like().and_then(|t| t.get(p)) {
            Some(i) => item = i,
            None => return "?".into(),
        }
    }
    item.as_value()
        .map(|v| v.to_string().trim().to_string())
        .unwrap_or_default()
}

/// Attach `# comment` after the value at `key`.
pub(super) fn annotate(doc: &mut toml_edit::DocumentMut, key: &str, comment: &str) {
    let parts: Vec<&str> = key.split('.').collect();
    let (last, path) = parts.split_last().expect("non-empty key");
    let mut item = doc.as_item_mut();
    for p in path {
        match item.as_table_like_mut().and_then(|t| t.get_mut(p)) {
            Some(i) => item = i,
            None => return,
        }
    }
    if let Some(v) = item
        .as_table_like_mut()
        .and_then(|t| t.get_mut(last))
        .and_then(|i| i.as_value_mut())
    {
        v.decor_mut().set_suffix(format!("   # {comment}"));
    }
}

/// The base switched to the other method of each block that has two (and of both), each
/// with the new method's own knobs wide enough to narrow from: (what changed, text).
/// Narrowing only narrows, so it cannot trade a Newton step for a larger table, nor the
/// log/exp tables for squarings; each method gets a fit of its own instead.
pub(super) fn alternatives(text: &str) -> Result<Vec<(String, String)>> {
    let doc: toml_edit::DocumentMut = text.parse()?;
    let get = |k: &str| -> Option<&toml_edit::Item> {
        let mut item = doc.as_item();
        for p in k.split('.') {
            item = item.as_table_like()?.get(p)?;
        }
        Some(item)
    };
    let int = |k: &str| get(k).and_then(|i| i.as_integer());
    let name = |k: &str| get(k).and_then(|i| i.as_str()).map(str::to_string);
    let set = |pairs: &[(&str, String)]| -> Vec<(String, String)> {
        pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect()
    };
    // (what, settings applied in turn)
    let mut blocks: Vec<(String, Vec<Settings>)> = Vec::new();
    match name("normalizer.method").as_deref() {
        // Two address bits more than the seed, so the chord's sag (3/L²) is near the
        // error of one Newton step from the seed; the position two bits finer still.
        Some("newton") => {
            let lut = int("normalizer.lut_bits").unwrap_or(8) + 2;
            blocks.push((
                "normalizer.method = \"linear\"".into(),
                vec![set(&[
                    ("normalizer.method", "linear".into()),
                    ("normalizer.newton_steps", "0".into()),
                    ("normalizer.lut_bits", lut.to_string()),
                    ("normalizer.interp_bits", (lut + 2).to_string()),
                ])],
            ));
        }
        Some("linear") => blocks.push((
            "normalizer.method = \"newton\"".into(),
            vec![set(&[
                ("normalizer.method", "newton".into()),
                ("normalizer.interp_bits", "0".into()),
                ("normalizer.newton_steps", "2".into()),
            ])],
        )),
        _ => {}
    }
    if get("features.specular").and_then(|i| i.as_bool()) == Some(true) {
        match name("specular.method").as_deref() {
            Some("logexp") => blocks.push((
                "specular.method = \"squaring\"".into(),
                vec![set(&[("specular.method", "squaring".into())])],
            )),
            // `point_text` brings a log format; then wide.toml's tables where the dot
            // product's mantissa holds their address and position bits, and a log with
            // wide.toml's fraction bits and two integer bits more than -log2 needs.
            Some("squaring") => {
                let dot = int("dot.format.width").unwrap_or(15);
                let mant = (dot - 1).max(2);
                let lut = 8.min(mant / 2);
                let interp = 10.min(mant - lut);
                let int_bits = 64 - (dot as u64).leading_zeros() as i64 + 2;
                blocks.push((
                    "specular.method = \"logexp\"".into(),
                    vec![
                        set(&[("specular.method", "logexp".into())]),
                        set(&[
                            ("specular.lut_bits", lut.to_string()),
                            ("specular.interp_bits", interp.to_string()),
                            ("specular.log.width", (int_bits + 20).to_string()),
                            ("specular.log.frac", "20".into()),
                        ]),
                    ],
                ));
            }
            _ => {}
        }
    }
    if blocks.len() == 2 {
        let (a, b) = (&blocks[0], &blocks[1]);
        let both = (
            format!("{} and {}", a.0, b.0),
            a.1.iter().chain(&b.1).cloned().collect(),
        );
        blocks.push(both);
    }
    let mut out = Vec::new();
    for (what, steps) in blocks {
        let mut t = text.to_string();
        for s in &steps {
            t = crate::sweep::point_text(&t, s)?;
        }
        out.push((what, t));
    }
    Ok(out)
}
