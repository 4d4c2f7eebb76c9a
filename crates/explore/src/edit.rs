//! Config editing: every way exploration derives one config's text from another, in one
//! place. A sweep point's settings, the width series, the clock target, and switching the
//! specular method all edit the TOML text with `toml_edit`, so comments and layout survive
//! and the result is the config a user would write by hand.

use crate::error::{bail, Context, Result};

pub const VECTOR_WIDTH: &str = "vector.width";
/// The same series named by its vectors' fraction bits: `vector.frac = F` is W = F + 2
/// (the interpolated and normalized vectors are sW.(W-2)).
pub const VECTOR_FRAC: &str = "vector.frac";

fn toml_value(v: &str) -> toml_edit::Value {
    if let Ok(i) = v.parse::<i64>() {
        i.into()
    } else if let Ok(b) = v.parse::<bool>() {
        b.into()
    } else if let Ok(f) = v.parse::<f64>() {
        f.into()
    } else {
        v.into()
    }
}

/// The base config's text with a point's settings applied.
pub fn point_text(base: &str, settings: &[(String, String)]) -> Result<String> {
    let mut text = base.to_string();
    let series: Vec<&(String, String)> = settings
        .iter()
        .filter(|(k, _)| k == VECTOR_WIDTH || k == VECTOR_FRAC)
        .collect();
    if series.len() > 1 {
        bail!("--vary: give {VECTOR_WIDTH} or {VECTOR_FRAC}, not both: they name one series");
    }
    if let Some((k, v)) = series.first() {
        let n: i64 = v
            .parse()
            .with_context(|| format!("{k} = `{v}` is not an integer"))?;
        let w = if k == VECTOR_FRAC { n + 2 } else { n };
        text = width_variant(&text, w)?;
    }
    let mut doc: ConfigDoc = text.parse().context("parsing the base config")?;
    for (key, v) in settings
        .iter()
        .filter(|(k, _)| k != VECTOR_WIDTH && k != VECTOR_FRAC)
    {
        doc.set(key, v)?;
    }
    let mut doc = doc.0;
    let given = |k: &str| settings.iter().any(|(s, _)| s == k);
    if let Some((_, m)) = settings.iter().find(|(k, _)| k == "specular.method") {
        specular_method_keys(&mut doc, m, &given);
    }
    normalizer_method_keys(&mut doc, &given);
    Ok(doc.to_string())
}

/// The normalizer's method follows the keys a point sets, as the specular method does:
/// setting `normalizer.newton_steps` (`rsqrt.newton`) without a method means Newton, and
/// each method drops the other's key (`interp_bits` is the linear method's; Newton steps
/// on the linear method must be 0). Keys the point sets itself are left alone.
fn normalizer_method_keys(doc: &mut toml_edit::DocumentMut, given: &dyn Fn(&str) -> bool) {
    let Some(n) = doc
        .get_mut("normalizer")
        .and_then(|s| s.as_table_like_mut())
    else {
        return;
    };
    if given("normalizer.newton_steps") && !given("normalizer.method") {
        n.insert("method", toml_edit::value("newton"));
    }
    if !given("normalizer.method") && !given("normalizer.newton_steps") {
        return;
    }
    match n.get("method").and_then(|m| m.as_str()) {
        Some("newton") if !given("normalizer.interp_bits") => {
            n.remove("interp_bits");
        }
        Some("linear") if !given("normalizer.newton_steps") => {
            n.insert("newton_steps", toml_edit::value(0));
        }
        _ => {}
    }
}

/// Switching `specular.method` in a sweep brings the keys each method needs, so
/// `specular.method=squaring|logexp` works from either kind of base. Squaring drops the
/// log/exp keys and rounds `max_exponent` up to a power of two; logexp, where the base has
/// none, gets 6 + 6 table bits and a log format with the integer bits that -log2 of the
/// smallest dot product needs. Keys the point sets itself are left alone.
fn specular_method_keys(
    doc: &mut toml_edit::DocumentMut,
    method: &str,
    given: &dyn Fn(&str) -> bool,
) {
    let dot_width = doc
        .get("dot")
        .and_then(|d| d.get("format"))
        .and_then(|f| f.get("width"))
        .and_then(|w| w.as_integer())
        .unwrap_or(15);
    let Some(sp) = doc.get_mut("specular").and_then(|s| s.as_table_like_mut()) else {
        return;
    };
    match method {
        "squaring" => {
            for k in ["lut_bits", "interp_bits", "log"] {
                if !given(&format!("specular.{k}")) {
                    sp.remove(k);
                }
            }
            if !given("specular.max_exponent") {
                if let Some(m) = sp.get("max_exponent").and_then(|m| m.as_integer()) {
                    let up = (m.max(1) as u64).next_power_of_two() as i64;
                    sp.insert("max_exponent", toml_edit::value(up));
                }
            }
        }
        "logexp" => {
            // The mantissa below the dot product's leading one has width - 1 bits.
            let mant = (dot_width - 1).max(2);
            let lut = 6.min(mant / 2);
            let interp = 6.min(mant - lut);
            let int_bits = 64 - (dot_width as u64).leading_zeros() as i64;
            let frac = lut + interp;
            for (k, v) in [("lut_bits", lut), ("interp_bits", interp)] {
                if !given(&format!("specular.{k}")) && sp.get(k).is_none() {
                    sp.insert(k, toml_edit::value(v));
                }
            }
            if !given("specular.log") && sp.get("log").is_none() {
                let mut t = toml_edit::InlineTable::new();
                t.insert("width", (int_bits + frac).into());
                t.insert("frac", frac.into());
                sp.insert("log", toml_edit::value(t));
            }
        }
        _ => {}
    }
}

/// The width-series variant of a config: vector width `w` for the interpolated and
/// normalized vectors, with the formats around them scaled to keep the proportions of
/// `configs/texel8.toml` (w = 14 is that config exactly).
pub fn width_variant(base_text: &str, w: i64) -> Result<String> {
    let mut doc: toml_edit::DocumentMut = base_text.parse().context("parsing the base config")?;
    let set = |doc: &mut toml_edit::DocumentMut, table: &str, key: &str, width: i64, frac: i64| {
        let mut t = toml_edit::InlineTable::new();
        t.insert("width", width.into());
        t.insert("frac", frac.into());
        doc[table][key] = toml_edit::value(t);
    };
    set(&mut doc, "interpolator", "vertex", w - 2, w - 4);
    set(&mut doc, "interpolator", "output", w, w - 2);
    set(&mut doc, "texture", "filtered", w - 2, w - 4);
    set(&mut doc, "normalizer", "rsqrt", w + 2, w);
    set(&mut doc, "normalizer", "output", w, w - 2);
    set(&mut doc, "dot", "format", w + 1, w);
    if doc.get("classic").is_some() {
        set(&mut doc, "classic", "cross", w + 10, w);
        set(&mut doc, "classic", "perturbed", w + 4, w);
    }
    // Log/exp specular tables address the dot product's w mantissa bits: a narrower dot
    // format takes interpolation bits first, then table bits.
    if let Some(sp) = doc.get_mut("specular").and_then(|s| s.as_table_like_mut()) {
        let get = |sp: &dyn toml_edit::TableLike, k: &str| sp.get(k).and_then(|v| v.as_integer());
        if let (Some(lut), Some(interp)) = (get(&*sp, "lut_bits"), get(&*sp, "interp_bits")) {
            let lut2 = lut.min(w);
            let interp2 = interp.min(w - lut2);
            if (lut2, interp2) != (lut, interp) {
                sp.insert("lut_bits", toml_edit::value(lut2));
                sp.insert("interp_bits", toml_edit::value(interp2));
            }
        }
    }
    Ok(doc.to_string())
}

/// A config's text with its `[pipeline]` section set to a clock target (or none).
pub fn with_clock(base: &str, clock_ps: Option<u32>) -> Result<String> {
    let mut doc: toml_edit::DocumentMut = base.parse().context("parsing the base config")?;
    // The base's choice of schedule survives a clock target; without one nothing is placed.
    let schedule = doc.get("pipeline").and_then(|p| p.get("schedule")).cloned();
    let mut t = toml_edit::Table::new();
    if let Some(c) = clock_ps {
        t.insert("clock_ps", toml_edit::value(c as i64));
        if let Some(s) = schedule {
            t.insert("schedule", s);
        }
    }
    doc.insert("pipeline", toml_edit::Item::Table(t));
    Ok(doc.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(base: &str, kv: &[(&str, &str)]) -> String {
        let s: Vec<(String, String)> = kv
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        point_text(base, &s).unwrap()
    }

    #[test]
    fn newton_steps_switch_a_linear_normalizer_to_newton() {
        let base = "[normalizer]\nmethod = \"linear\"\nnewton_steps = 0\ninterp_bits = 10\n";
        let t = set(base, &[("normalizer.newton_steps", "2")]);
        assert!(
            t.contains("method = \"newton\"") && !t.contains("interp_bits"),
            "{t}"
        );
        // A method the point names wins, and keeps its own keys.
        let t = set(
            base,
            &[
                ("normalizer.newton_steps", "0"),
                ("normalizer.method", "linear"),
            ],
        );
        assert!(
            t.contains("\"linear\"") && t.contains("interp_bits = 10"),
            "{t}"
        );
        let newton = "[normalizer]\nmethod = \"newton\"\nnewton_steps = 2\n";
        let t = set(newton, &[("normalizer.method", "linear")]);
        assert!(t.contains("newton_steps = 0"), "{t}");
        // Untouched when the point sets neither key.
        let t = set(base, &[("normalizer.lut_bits", "8")]);
        assert!(
            t.contains("\"linear\"") && t.contains("interp_bits = 10"),
            "{t}"
        );
    }
}

/// A config as a TOML document, comments and layout kept: the one place explore reads a
/// config's values by key, and annotates them, without resolving it. Keys are the dotted
/// names of [`hwmodel::config::KNOBS`] (`normalizer.rsqrt`, `dot.format`).
#[derive(Debug, Clone)]
pub struct ConfigDoc(toml_edit::DocumentMut);

impl std::str::FromStr for ConfigDoc {
    type Err = crate::Error;
    fn from_str(text: &str) -> Result<ConfigDoc> {
        Ok(ConfigDoc(text.parse()?))
    }
}

impl std::fmt::Display for ConfigDoc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl ConfigDoc {
    /// The item at a dotted key.
    pub fn item(&self, key: &str) -> Option<&toml_edit::Item> {
        let mut item = self.0.as_item();
        for p in key.split('.') {
            item = item.as_table_like()?.get(p)?;
        }
        Some(item)
    }
    /// The width and fraction bits of the `{ width, frac }` format at `key`.
    pub fn format(&self, key: &str) -> Option<(i64, i64)> {
        let t = self.item(key)?.as_table_like()?;
        Some((t.get("width")?.as_integer()?, t.get("frac")?.as_integer()?))
    }
    /// The integer at `key`.
    pub fn integer(&self, key: &str) -> Option<i64> {
        self.item(key)?.as_integer()
    }
    /// The string at `key`.
    pub fn string(&self, key: &str) -> Option<&str> {
        self.item(key)?.as_str()
    }
    /// The value at `key` as the config writes it (`?` where there is none).
    pub fn value_text(&self, key: &str) -> String {
        match self.item(key) {
            None => "?".into(),
            Some(item) => item
                .as_value()
                .map(|v| v.to_string().trim().to_string())
                .unwrap_or_default(),
        }
    }
    /// Set the value at `key` (`none`, or a zero `pipeline.clock_ps`, removes a pipeline
    /// key); every table on the way must exist.
    pub fn set(&mut self, key: &str, v: &str) -> Result<()> {
        let parts: Vec<&str> = key.split('.').collect();
        let (last, path) = parts.split_last().expect("split gives one part");
        let mut item = self.0.as_item_mut();
        for p in path {
            let t = item.as_table_like_mut().with_context(|| {
                format!("--vary `{key}`: `{p}` is not a table in the base config")
            })?;
            if t.get(p).is_none() {
                bail!("--vary `{key}`: the base config has no `{p}`");
            }
            item = t.get_mut(p).expect("checked above");
        }
        let t = item
            .as_table_like_mut()
            .with_context(|| format!("--vary `{key}`: its parent is not a table"))?;
        if key.starts_with("pipeline.") && (v == "0" && key == "pipeline.clock_ps" || v == "none") {
            t.remove(last);
            return Ok(());
        }
        t.insert(last, toml_edit::Item::Value(toml_value(v)));
        Ok(())
    }
    /// Attach `# comment` after the value at `key` (nothing where there is none).
    pub fn annotate(&mut self, key: &str, comment: &str) {
        let parts: Vec<&str> = key.split('.').collect();
        let (last, path) = parts.split_last().expect("split gives one part");
        let mut item = self.0.as_item_mut();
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
}
