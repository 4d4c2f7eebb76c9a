//! The knobs `fit` turns: which keys of the config narrow (integer bits as `key#int`), one
//! step narrower of each, the comments written beside a choice, and the base switched
//! to each block's other method.

use super::*;

/// A config edit: keys and their values, for `edit::point_text`.
pub(super) type Settings = Vec<(String, String)>;

/// An entry of [`config::KNOBS`], the one knob list: its index there.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub(super) struct KnobId(usize);

impl KnobId {
    /// Every knob of the list, in its order.
    pub(super) fn all() -> impl Iterator<Item = KnobId> {
        (0..config::KNOBS.len()).map(KnobId)
    }
    pub(super) fn entry(self) -> &'static config::Knob {
        &config::KNOBS[self.0]
    }
}

/// A knob fit turns: one entry of [`config::KNOBS`] (a format's width and fraction
/// together, a table's address bits, a count), or a format's integer bits alone.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub(super) struct Knob {
    id: KnobId,
    /// The integer bits of a format: one fewer keeps the fraction bits.
    pub(super) int_bits: bool,
}

impl Knob {
    /// The knob of a key of [`config::KNOBS`] (its whole format, for a format key).
    #[cfg(test)]
    pub(super) fn of(key: &str) -> Option<Knob> {
        KnobId::all()
            .find(|id| id.entry().key == key)
            .map(|id| Knob {
                id,
                int_bits: false,
            })
    }
    pub(super) fn entry(self) -> &'static config::Knob {
        self.id.entry()
    }
    /// Its config key (the format's, for integer bits).
    pub(super) fn key(self) -> &'static str {
        self.entry().key
    }
    /// The whole format's knob (width and fraction together).
    pub(super) fn whole(self) -> Knob {
        Knob {
            int_bits: false,
            ..self
        }
    }
    /// The integer-bit knob of the same format.
    pub(super) fn int(self) -> Knob {
        Knob {
            int_bits: true,
            ..self
        }
    }
    /// Why it stopped when no step narrower exists.
    pub(super) fn floor_reason(self) -> &'static str {
        if self.int_bits {
            "the measured range needs every one left"
        } else {
            "at its floor"
        }
    }
}

/// As the report and `--json` name it: the key, and `KEY#int` for integer bits.
impl std::fmt::Display for Knob {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.int_bits {
            write!(f, "{}#int", self.key())
        } else {
            f.write_str(self.key())
        }
    }
}

/// Which way a [`Step`] moves its knob.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Dir {
    /// One step narrower: a format's width and fraction together (or, for an integer-bit
    /// knob, one integer bit fewer while the measured range still fits), a count by one.
    Narrow,
    /// One step back towards the start the search narrowed from: the inverse of `Narrow`.
    Widen,
}

/// One step of one knob: what the search tries, labels its trials with and records.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Step {
    pub(super) knob: Knob,
    pub(super) dir: Dir,
}

/// A step with the config settings that make it.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Edit {
    pub(super) step: Step,
    pub(super) settings: Settings,
}

impl std::fmt::Display for Step {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.dir {
            Dir::Narrow => write!(f, "{} narrower", self.knob),
            Dir::Widen => write!(f, "{} back", self.knob),
        }
    }
}

impl Edit {
    /// `text` with the step made.
    pub(super) fn apply(&self, text: &str) -> Result<String> {
        crate::sweep::point_text(text, &self.settings)
    }
}

impl Step {
    /// One step narrower of `knob` in `doc`, or None at its floor. Integer bits drop only
    /// while the measured range (`ranges`) still fits.
    pub(super) fn narrow(
        knob: Knob,
        doc: &crate::edit::ConfigDoc,
        ranges: &[KeyRange],
    ) -> Option<Edit> {
        let step = Step {
            knob,
            dir: Dir::Narrow,
        };
        let edit = |settings| Some(Edit { step, settings });
        let key = knob.key();
        if knob.int_bits {
            let r = ranges.iter().find(|r| r.key == key)?;
            let (w, f) = doc.format(key)?;
            return if covers(r.signed, w - 1, f, r.lo, r.hi) {
                edit(vec![(format!("{key}.width"), (w - 1).to_string())])
            } else {
                None
            };
        }
        if let Some((w, f)) = doc.format(key) {
            if w <= 3 || f <= 1 {
                return None;
            }
            return edit(vec![
                (format!("{key}.width"), (w - 1).to_string()),
                (format!("{key}.frac"), (f - 1).to_string()),
            ]);
        }
        let n = doc.item(key)?.as_integer()?;
        let floor = match knob.entry().kind {
            config::KnobKind::Count { floor, .. } => floor,
            _ => return None,
        };
        if n > floor {
            edit(vec![(key.to_string(), (n - 1).to_string())])
        } else {
            None
        }
    }

    /// One step of `knob` in `doc` back towards `cap` (the start the search narrowed
    /// from): the inverse of [`Step::narrow`], or None where the knob is already at the
    /// start's value.
    pub(super) fn widen(
        knob: Knob,
        doc: &crate::edit::ConfigDoc,
        cap: &crate::edit::ConfigDoc,
    ) -> Option<Edit> {
        let step = Step {
            knob,
            dir: Dir::Widen,
        };
        let edit = |settings| Some(Edit { step, settings });
        let key = knob.key();
        if knob.int_bits {
            let (w, f) = doc.format(key)?;
            let (cw, cf) = cap.format(key)?;
            return if w - f < cw - cf {
                edit(vec![(format!("{key}.width"), (w + 1).to_string())])
            } else {
                None
            };
        }
        if let Some((w, f)) = doc.format(key) {
            let (_, cf) = cap.format(key)?;
            return if f < cf {
                edit(vec![
                    (format!("{key}.width"), (w + 1).to_string()),
                    (format!("{key}.frac"), (f + 1).to_string()),
                ])
            } else {
                None
            };
        }
        let (n, c) = (doc.item(key)?.as_integer()?, cap.item(key)?.as_integer()?);
        if n < c {
            edit(vec![(key.to_string(), (n + 1).to_string())])
        } else {
            None
        }
    }
}

/// The knobs fit may narrow, for `unit`: every knob of [`config::KNOBS`] the config has
/// (a format's width and fraction together, a count by one), plus the integer bits of
/// each format with measured headroom.
pub(super) fn knob_keys(
    doc: &crate::edit::ConfigDoc,
    unit: Unit,
    ranges: &[KeyRange],
) -> Vec<Knob> {
    let mut out = Vec::new();
    for id in KnobId::all() {
        let k = id.entry();
        if !k.applies(unit) || doc.item(k.key).is_none() {
            continue;
        }
        let knob = Knob {
            id,
            int_bits: false,
        };
        if k.is_format()
            && ranges
                .iter()
                .any(|r| r.key == k.key && r.spare_int_bits > 0)
        {
            out.push(knob.int());
        }
        out.push(knob);
    }
    out
}

/// The base switched to the other method of each block that has two (and of both), each
/// with the new method's own knobs wide enough to narrow from: (what changed, text).
/// Narrowing only narrows, so it cannot trade a Newton step for a larger table, nor the
/// log/exp tables for squarings; each method gets a fit of its own instead.
pub(super) fn alternatives(text: &str) -> Result<Vec<(String, String)>> {
    let doc: crate::edit::ConfigDoc = text.parse()?;
    let int = |k: &str| doc.integer(k);
    let name = |k: &str| doc.string(k).map(str::to_string);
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
    if doc.item("features.specular").and_then(|i| i.as_bool()) == Some(true) {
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
