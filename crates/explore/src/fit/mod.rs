//! `bumpmux fit`: the smallest config a set of scenes needs.
//!
//! 1. What the scenes use decides the unit and its features: bump mapping or not (the
//!    proposed or the phong unit; classic is never fitted), specular or not and the
//!    largest exponent, the texture filter the scenes declare, checked against the LOD
//!    range the rasterizer measures.
//! 2. From a base config that meets the bound, every width is narrowed one bit at a time
//!    (a format's width and fraction together, a table by one address bit, one Newton step
//!    fewer) for as long as every frame of every scene stays within `--max-lsb` of the f64
//!    reference (and above `--min-psnr`). Passes repeat until nothing narrows; each pass
//!    tries the knobs in order of the analytic GE a bit saves. The same narrowing runs
//!    from the base switched to each block's other method (the linear rsqrt for Newton's,
//!    squaring for log/exp), since narrowing alone never switches one. From the smallest
//!    result, each narrowed knob in turn steps back one bit while the rest narrow again,
//!    kept where the GE falls: greedy narrowing otherwise stops where its first knobs
//!    spent the error budget that later ones needed more. Narrowing the base is one of
//!    the results, so the search is never larger than it.
//! 3. The result is re-rendered, run through Verilator on the scenes' fragments, and
//!    written with a comment on each choice.
//!
//! By job: `features` (step 1 and its comments), `knobs` (the knob list's entries, typed
//! steps, the other methods' starts), `search` (trials, narrowing, stepping back),
//! `ranges` (what each format holds over the scenes), `verify` (the RTL in Verilator) and
//! `report` (the summary and the range table); `run` here strings them together and
//! writes the config.

use crate::error::{bail, Context, Result};
use hwmodel::{config, Resolved, Unit};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

mod features;
mod knobs;
mod ranges;
mod report;
mod search;
mod verify;

use knobs::*;
use ranges::*;
pub use ranges::{KeyRange, NodeRange};
pub use report::{ranges_markdown, summary};
use search::*;

pub struct FitOpts<'a> {
    pub scenes: &'a [PathBuf],
    pub base: &'a Path,
    pub max_lsb: u64,
    pub min_psnr: Option<f64>,
    /// Colour bits of the display the scenes are for: the LSB the bound is in.
    pub output_bits: u32,
    pub out: &'a Path,
    /// Verilator run on this many scene fragments (0: none).
    pub rtl_vectors: u64,
    pub work: &'a Path,
    /// Fit this unit instead of the one the scenes imply (classic, for a comparison at
    /// the same bound).
    pub unit: Option<Unit>,
    /// A clock target the fitted config must also meet (`pipeline.clock_ps`): every
    /// trial is pipelined for it, and its registers count in its GE.
    pub clock_ps: Option<u32>,
    pub setup: &'a crate::Setup,
}

/// One start of the search: what it switched from the base, the GE it narrowed to, and
/// the GE after stepping back (None: not stepped back, its narrowed GE already beaten).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct FitStart {
    pub start: String,
    pub narrowed_ge: f64,
    pub stepped_back_ge: Option<f64>,
}

#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub struct FitResult {
    pub scenes: Vec<String>,
    pub config: String,
    pub config_hash: String,
    pub unit: Unit,
    pub ge: f64,
    pub default_ge: f64,
    /// configs/default.toml's error on the scenes, or why it cannot shade them.
    pub default_max_lsb: Option<u64>,
    pub default_psnr: Option<f64>,
    pub default_verdict: String,
    pub max_lsb: u64,
    pub psnr: f64,
    pub trials: usize,
    pub rtl_vectors: u64,
    /// Each format key's measured range in the fitted config.
    pub ranges: Vec<KeyRange>,
    /// Each labelled node's measured range (the smallest |v|² a normalizer sees...).
    pub labelled: Vec<NodeRange>,
    /// The config keys narrowed, with their base values.
    pub narrowed: Vec<(String, String)>,
    /// The starts the search narrowed from, in the order it stepped back from them.
    #[serde(default)]
    pub starts: Vec<FitStart>,
    /// Starts that could not be fitted, and why.
    #[serde(default)]
    pub starts_skipped: Vec<String>,
    /// The clock target, the fitted unit's register stages and the delay model's stage
    /// delay for it (ps, clock-to-Q included).
    #[serde(default)]
    pub clock_ps: Option<u32>,
    #[serde(default)]
    pub latency: u32,
    #[serde(default)]
    pub model_stage_ps: f64,
}

pub fn run(o: &FitOpts) -> Result<FitResult> {
    if o.scenes.is_empty() {
        bail!("give at least one --scene");
    }
    let scenes: Vec<scene::Scene> = o
        .scenes
        .iter()
        .map(|p| o.setup.scene(p))
        .collect::<Result<_, _>>()?;
    // What no config changes (surface, height field, raster) is built once per scene and
    // shared by every trial.
    let staged: Vec<scene::render::Staged> = scenes
        .iter()
        .map(|s| scene::render::Staged::new(s).with_context(|| format!("preparing {}", s.path)))
        .collect::<Result<_>>()?;
    let base_src = config::read_source(o.base)?;
    let base_cfg = o.setup.parse(&base_src.text, &base_src.shown, "base")?;
    let base_text = base_src.text;

    // 1. What the scenes use.
    let needs = features::needs(o, &scenes, &staged, &base_cfg, &base_text)?;
    let unit = needs.unit;
    let text = crate::sweep::point_text(&base_text, &needs.start)?;
    let parse = |t: &str| o.setup.parse(t, "fit", "fitted");
    let cfg0 = parse(&text).context("the base config with the scenes' features")?;
    let ok = |s: &Score| s.max_lsb <= o.max_lsb && o.min_psnr.is_none_or(|p| s.psnr >= p);
    let s0 = score(&cfg0, unit, &staged)?;
    if !ok(&s0) {
        bail!(
            "the base config {} misses the bound on these scenes: max {} LSB, PSNR {:.2} dB \
             (the bound is --max-lsb {}{}); fit only narrows, so start from a wider --base, \
             e.g. configs/wide.toml",
            o.base.display(),
            s0.max_lsb,
            s0.psnr,
            o.max_lsb,
            o.min_psnr
                .map(|p| format!(", --min-psnr {p}"))
                .unwrap_or_default()
        );
    }

    // What each format holds over the base: the integer bits it never uses may go.
    let (ranges0, _) = measure_ranges(&cfg0, unit, &staged)?;
    // Starts that could not be fitted, and why.
    let mut fits_skipped: Vec<String> = Vec::new();

    // 2. Narrow from the base, and from the base with each other method a block has, with
    // every step checked on the scenes; keep the smallest.
    let pb = indicatif::ProgressBar::new_spinner();
    if !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        pb.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let mut t = Trials {
        o,
        scenes: &staged,
        unit,
        order: (0..staged.len()).collect(),
        count: 0,
        pb,
        kept: Default::default(),
    };
    let base_doc: crate::edit::ConfigDoc = text.parse()?;
    let mut starts = vec![(String::new(), text.clone())];
    starts.extend(alternatives(&text)?);
    // Each start narrowed: (what it switched, its text, its ranges, the narrowed point).
    let mut fits: Vec<(String, String, Vec<KeyRange>, Point)> = Vec::new();
    for (what, start) in starts {
        let c = match t.parse(&start)? {
            Ok(c) => c,
            Err(e) => {
                fits_skipped.push(format!("{what}: refused: {}", e.chain()));
                continue;
            }
        };
        let s = if what.is_empty() {
            s0
        } else {
            match t.run(&c, &what)? {
                Ok(s) => s,
                Err(m) => {
                    fits_skipped.push(format!(
                        "{what}: misses the bound before any narrowing (max {} LSB, {:.2} dB on {})",
                        m.score.max_lsb, m.score.psnr, m.scene
                    ));
                    continue;
                }
            }
        };
        // A switched method holds other values (the linear rsqrt stays below 2).
        let ranges = if what.is_empty() {
            ranges0.clone()
        } else {
            measure_ranges(&c.cfg, unit, &staged)?.0
        };
        let p = Point {
            text: start.clone(),
            score: s,
            ge: t.ge(&c)?,
            stopped: Default::default(),
        };
        let p = narrow(&mut t, p, &ranges, &[])?;
        fits.push((what, start, ranges, p));
    }
    if fits.is_empty() {
        bail!("no start could be fitted: {}", fits_skipped.join("; "));
    }
    // Step back from the smallest narrowed start first. A start that narrowed to more than
    // the best point stepped back so far is left there: on the shipped scenes stepping back
    // took 0.2-3.2% off each start while the two rsqrt methods narrowed 11% apart, and a
    // step-back costs about as long as a narrowing.
    fits.sort_by(|a, b| a.3.ge.partial_cmp(&b.3.ge).expect("finite"));
    let mut searched: Vec<FitStart> = Vec::new();
    let mut won: Option<(String, String, Point)> = None;
    for (what, start, ranges, p) in fits {
        let narrowed_ge = p.ge;
        let beaten = won.as_ref().is_some_and(|w| w.2.ge <= p.ge);
        let p = if beaten {
            None
        } else {
            Some(step_back(&mut t, p, &ranges, &start.parse()?)?)
        };
        searched.push(FitStart {
            start: if what.is_empty() {
                "the base".into()
            } else {
                what.clone()
            },
            narrowed_ge,
            stepped_back_ge: p.as_ref().map(|p| p.ge),
        });
        if let Some(p) = p {
            if won.as_ref().is_none_or(|w| p.ge < w.2.ge) {
                won = Some((what, start, p));
            }
        }
    }
    t.pb.finish_and_clear();
    let trials = t.count;
    let (won, start_text, p) = won.expect("the first start is stepped back");
    let search = searched
        .iter()
        .map(|f| match f.stepped_back_ge {
            Some(g) => format!("{}: {:.0} GE, stepped back {g:.0}", f.start, f.narrowed_ge),
            None => format!("{}: {:.0} GE", f.start, f.narrowed_ge),
        })
        .chain(fits_skipped.iter().cloned())
        .collect::<Vec<_>>()
        .join("; ");
    let text = p.text;
    let best = p.score;
    let ge = p.ge;
    let stopped = p.stopped;
    let start_doc: crate::edit::ConfigDoc = start_text.parse()?;
    // The knobs narrowed, with their values at the winning start: a format's fraction bits
    // as the knob, its integer bits as the knob's integer-bit one.
    let mut narrowed: Vec<(Knob, String)> = Vec::new();
    {
        let doc: crate::edit::ConfigDoc = text.parse()?;
        for k in knob_keys(&doc, unit, &[]) {
            let from = start_doc.value_text(k.key());
            match (doc.format(k.key()), start_doc.format(k.key())) {
                (Some((w, f)), Some((sw, sf))) => {
                    if f < sf {
                        narrowed.push((k, from.clone()));
                    }
                    if w - f < sw - sf {
                        narrowed.push((k.int(), from));
                    }
                }
                _ if doc.value_text(k.key()) != from => narrowed.push((k, from)),
                _ => {}
            }
        }
    }
    let cfg = parse(&text)?;

    // 3. The RTL on the scenes' fragments.
    let rtl_vectors = verify::rtl_on_fragments(o, &cfg, unit, &staged)?;
    // The default config's same unit, for the saving.
    let default_text = config::built_in("default").expect("default is built in");
    let (default_ge, default_score) = match config::parse(default_text, "default", "default") {
        Ok(d) if d.has(unit) => (
            crate::unit_ge_with(&d, unit, &o.setup.calibration_for(&d)?)?,
            score(&d, unit, &staged).map_err(|e| e.chain()),
        ),
        _ => (
            f64::NAN,
            Err("configs/default.toml has no such unit".into()),
        ),
    };
    // Whether the default itself meets the bound: a negative saving means it does not.
    let default_verdict = match &default_score {
        Ok(d) if ok(d) => format!("max {} LSB, {:.2} dB: meets the bound", d.max_lsb, d.psnr),
        Ok(d) => format!("max {} LSB, {:.2} dB: misses the bound", d.max_lsb, d.psnr),
        Err(e) => format!("cannot shade the scenes: {e}"),
    };

    // Comments on each choice.
    let mut doc: crate::edit::ConfigDoc = text.parse()?;
    let names: Vec<String> = scenes.iter().map(|s| s.name.clone()).collect();
    features::annotate(&mut doc, &needs, o);
    for key in ["normalizer.method", "specular.method"] {
        let from = base_doc.value_text(key);
        if start_doc.value_text(key) != from {
            doc.annotate(
                key,
                &format!(
                    "fit: the base has {from}; each method was fitted and this one is the smallest"
                ),
            );
        }
    }
    // The fitted config's own ranges, for the comments and the report.
    let (ranges, labelled) = measure_ranges(&cfg, unit, &staged)?;
    let mut commented: Vec<&str> = Vec::new();
    for (knob, _) in &narrowed {
        if !commented.contains(&knob.key()) {
            commented.push(knob.key());
        }
    }
    for r in &ranges {
        if !commented.contains(&r.key.as_str()) {
            commented.push(&r.key);
        }
    }
    for base in commented {
        let mut parts = Vec::new();
        if let Some((knob, from)) = narrowed.iter().find(|(k, _)| k.key() == base) {
            parts.push(format!("narrowed from {from}"));
            let whole = knob.whole();
            if let Some(why) = stopped.get(&whole) {
                parts.push(format!("bits: {why}"));
            }
            if let Some(why) = stopped.get(&whole.int()) {
                parts.push(format!("integer bits: {why}"));
            }
        }
        if let Some(r) = ranges.iter().find(|r| r.key == base) {
            parts.push(format!("holds {:.4}..{:.4} over the scenes", r.lo, r.hi));
        }
        doc.annotate(base, &format!("fit: {}", parts.join("; ")));
    }
    let header = format!(
        "# bumpmux fit: the {unit} unit for scene(s) {} within {} LSB of the f64 reference{}.\n\
         # Fitted from {}{} in {trials} trials: worst max {} LSB, worst PSNR {:.2} dB over every frame.\n\
         # Narrowed from each start (the base and each other method), then stepped back: {search}.\n\
         # Analytic area {:.0} GE; configs/default.toml's {unit} unit is {:.0} GE (saves {:.0} GE, {:.1}%)\n\
         # and on these scenes gives {default_verdict}.\n\
         # Verified: re-rendered{}.\n\
         # Config hash {} (bumpmux's hash of the resolved config; comments do not change it).\n\n",
        names.join(", "),
        o.max_lsb,
        o.min_psnr
            .map(|p| format!(" and PSNR at least {p} dB"))
            .unwrap_or_default(),
        o.base.display(),
        if won.is_empty() {
            String::new()
        } else {
            format!(" with {won}")
        },
        best.max_lsb,
        best.psnr,
        ge,
        default_ge,
        default_ge - ge,
        100.0 * (default_ge - ge) / default_ge,
        if rtl_vectors > 0 {
            format!(", and {rtl_vectors} scene fragments plus the extremes bit-exact in Verilator")
        } else {
            " (the RTL was not run: --rtl-vectors 0)".into()
        },
        cfg.hash()
    );
    // The base's own header comment gives way to the fit's.
    let body = doc.to_string();
    let first_table = body
        .match_indices('\n')
        .map(|(i, _)| i + 1)
        .chain([0])
        .filter(|&i| body[i..].starts_with('['))
        .min()
        .unwrap_or(0);
    let text = header + &body[first_table..];
    // The written text must itself be the fitted config.
    let check = parse(&text).context("the fitted config does not parse back")?;
    if check.hash() != cfg.hash() {
        bail!("internal error: the annotated config differs from the fitted one");
    }
    hwmodel::outfile::write_atomic(o.out, text.as_bytes())
        .with_context(|| format!("writing {}", o.out.display()))?;
    let net = ir::Netlist::build(&cfg, unit)?;
    let (_, sched) = rtlgen::pipeline::schedule(&cfg, &net, &o.setup.calibration_for(&cfg)?)?;
    Ok(FitResult {
        clock_ps: o.clock_ps,
        latency: sched.latency,
        model_stage_ps: sched.stage_delay_ps,
        scenes: names,
        config: o.out.display().to_string(),
        config_hash: cfg.hash(),
        unit,
        ge,
        default_ge,
        default_max_lsb: default_score.as_ref().ok().map(|d| d.max_lsb),
        default_psnr: default_score.as_ref().ok().map(|d| d.psnr),
        default_verdict,
        max_lsb: best.max_lsb,
        psnr: best.psnr,
        trials,
        rtl_vectors,
        ranges,
        labelled,
        narrowed: narrowed
            .iter()
            .map(|(k, from)| (k.to_string(), from.clone()))
            .collect(),
        starts: searched,
        starts_skipped: fits_skipped,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each format key finds its requantizations in every shipped config and unit that
    /// uses it, and no requantization is claimed by two keys.
    #[test]
    fn every_requantized_key_finds_its_nodes_and_only_its_own() {
        for name in ["default", "wide", "minimal"] {
            let path =
                Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../configs/{name}.toml"));
            let cfg = config::load(&path).unwrap();
            for &unit in &cfg.units {
                let net = ir::Netlist::build(&cfg, unit).unwrap();
                let mut claimed: std::collections::BTreeMap<usize, &str> = Default::default();
                for fk in cfg.format_keys().iter().filter(|k| k.requantized) {
                    let used = match fk.key.split('.').next().unwrap() {
                        "classic" => unit == Unit::Classic,
                        // The classic unit filters its gradient map in classic formats.
                        "texture" => unit == Unit::Proposed,
                        "specular" => cfg.specular.is_some(),
                        _ => true,
                    };
                    let nodes = key_nodes(&net, fk.key);
                    assert_eq!(!nodes.is_empty(), used, "{name} {unit} {}", fk.key);
                    for (src, _) in nodes {
                        if let Some(other) = claimed.insert(src, fk.key) {
                            panic!("{name} {unit}: node {src} is both {other} and {}", fk.key);
                        }
                    }
                }
            }
        }
    }

    /// Two keys with one format in one block: `classic.tangent` set to
    /// `interpolator.output`'s format, both requantized in the interpolator. Each keeps its
    /// own nodes and measured range, so each narrows on its own evidence: the normals are
    /// 3 vectors × 3 components, the tangents Pu and Pv × 3.
    #[test]
    fn two_keys_with_one_format_in_one_block_stay_apart() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let text = std::fs::read_to_string(root.join("configs/default.toml")).unwrap();
        let set = |w: &str, f: &str| {
            vec![
                ("classic.tangent.width".to_string(), w.to_string()),
                ("classic.tangent.frac".to_string(), f.to_string()),
            ]
        };
        let apart = config::parse(&text, "default", "apart").unwrap();
        let out = apart.format_of("interpolator.output").unwrap();
        let (w, f) = (out.width().to_string(), out.frac().to_string());
        let same = crate::edit::point_text(&text, &set(&w, &f)).unwrap();
        let together = config::parse(&same, "same", "together").unwrap();
        assert_eq!(
            together.format_of("classic.tangent"),
            together.format_of("interpolator.output")
        );
        assert_ne!(
            apart.format_of("classic.tangent"),
            apart.format_of("interpolator.output")
        );
        let sc = scene::format::load(&root.join("configs/scenes/brick_wall.toml")).unwrap();
        let scenes = [scene::render::Staged::new(&sc).unwrap()];
        let scenes = &scenes[..];
        let (ka, _) = measure_ranges(&apart, Unit::Classic, scenes).unwrap();
        let (kt, _) = measure_ranges(&together, Unit::Classic, scenes).unwrap();
        let get = |v: &[KeyRange], k: &str| v.iter().find(|r| r.key == k).unwrap().clone();
        for (key, nodes) in [("interpolator.output", 9), ("classic.tangent", 6)] {
            let (a, t) = (get(&ka, key), get(&kt, key));
            assert_eq!((a.nodes, t.nodes), (nodes, nodes), "{key}");
            assert_eq!((a.lo, a.hi), (t.lo, t.hi), "{key}: the range is its own");
        }
        // The integer-bit knob follows each key's own range.
        let doc: crate::edit::ConfigDoc = same.parse().unwrap();
        let keys = knob_keys(&doc, Unit::Classic, &kt);
        for r in &kt {
            let int_knob = Knob::of(&r.key).unwrap().int();
            assert_eq!(keys.contains(&int_knob), r.spare_int_bits > 0, "{}", r.key);
        }
    }

    #[test]
    fn covers_is_the_format_range_after_rounding() {
        // s10.9 reaches 511/512: 0.998 fits, 1.0 does not.
        assert!(covers(true, 10, 9, -0.5, 0.998));
        assert!(!covers(true, 10, 9, -0.5, 1.0));
        assert!(covers(true, 11, 9, -1.0, 1.0));
        assert!(!covers(true, 11, 9, -2.01, 1.0));
        // Unsigned formats hold no negative value.
        assert!(covers(false, 12, 12, 0.04, 0.75));
        assert!(!covers(false, 12, 12, -0.1, 0.5));
    }

    #[test]
    fn a_step_back_undoes_one_narrowing_and_stops_at_the_start() {
        let cap: crate::edit::ConfigDoc =
            "[dot]\nformat = { width = 21, frac = 20 }\n[normalizer]\nlut_bits = 8\n"
                .parse()
                .unwrap();
        let doc: crate::edit::ConfigDoc =
            "[dot]\nformat = { width = 16, frac = 15 }\n[normalizer]\nlut_bits = 8\n"
                .parse()
                .unwrap();
        assert_eq!(
            Step::widen(Knob::of("dot.format").unwrap(), &doc, &cap).map(|e| e.settings),
            Some(vec![
                ("dot.format.width".into(), "17".into()),
                ("dot.format.frac".into(), "16".into())
            ])
        );
        // At the start's value, and the integer bit never went.
        assert_eq!(
            Step::widen(Knob::of("normalizer.lut_bits").unwrap(), &doc, &cap).map(|e| e.settings),
            None
        );
        assert_eq!(
            Step::widen(Knob::of("dot.format").unwrap().int(), &doc, &cap).map(|e| e.settings),
            None
        );
    }

    /// From configs/wide.toml (Newton, log/exp) the search also starts from the linear
    /// rsqrt, from squaring and from both, and every one of those starts validates.
    #[test]
    fn the_other_methods_are_valid_starts() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/wide.toml");
        let text = std::fs::read_to_string(path).unwrap();
        let alts = alternatives(&text).unwrap();
        let names: Vec<&str> = alts.iter().map(|(w, _)| w.as_str()).collect();
        assert_eq!(
            names,
            [
                "normalizer.method = \"linear\"",
                "specular.method = \"squaring\"",
                "normalizer.method = \"linear\" and specular.method = \"squaring\""
            ]
        );
        for (what, t) in &alts {
            let c = config::parse(t, "alt", "alt").unwrap_or_else(|e| panic!("{what}: {e}"));
            if what.contains("linear") {
                assert_eq!((c.normalizer.lut_bits, c.normalizer.interp_bits), (10, 12));
            }
        }
        // And back: from the linear start, Newton's is a start too.
        let back = alternatives(&alts[0].1).unwrap();
        assert_eq!(back[0].0, "normalizer.method = \"newton\"");
        config::parse(&back[0].1, "alt", "alt").unwrap();
        // From configs/texel8.toml (squaring, a u15.14 dot product), log/exp with tables
        // its 14 mantissa bits can address.
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/texel8.toml");
        let alts = alternatives(&std::fs::read_to_string(path).unwrap()).unwrap();
        let (what, t) = &alts[1];
        assert_eq!(what, "specular.method = \"logexp\"");
        let s = config::parse(t, "alt", "alt").unwrap().specular.unwrap();
        assert_eq!((s.lut_bits, s.interp_bits, s.log.fmt.frac()), (7, 7, 20));
    }

    #[test]
    fn an_integer_bit_goes_only_while_the_range_fits() {
        let range = |lo, hi| KeyRange {
            key: "combine.coef".into(),
            format: "u17.16".into(),
            signed: false,
            nodes: 1,
            lo,
            hi,
            spare_int_bits: 1,
        };
        let doc: crate::edit::ConfigDoc = "[combine]\ncoef = { width = 17, frac = 16 }\n"
            .parse()
            .unwrap();
        let key = Knob::of("combine.coef").unwrap().int();
        assert_eq!(
            Step::narrow(key, &doc, &[range(0.04, 0.75)]).map(|e| e.settings),
            Some(vec![("combine.coef.width".into(), "16".into())])
        );
        // A coefficient of 1.0 needs the integer bit.
        assert_eq!(
            Step::narrow(key, &doc, &[range(0.04, 1.0)]).map(|e| e.settings),
            None
        );
        // No measurement, no pruning.
        assert_eq!(Step::narrow(key, &doc, &[]).map(|e| e.settings), None);
    }
}
