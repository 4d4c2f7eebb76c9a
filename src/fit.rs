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
//!    tries the knobs in order of the analytic GE a bit saves.
//! 3. The result is re-rendered, run through Verilator on the scenes' fragments, and
//!    written with a comment on each choice.

use anyhow::{bail, Context, Result};
use hwmodel::{config, Resolved, Unit};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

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
}

/// How one config does on the scenes: worst max LSB, worst PSNR.
#[derive(Debug, Clone, Copy)]
struct Score {
    max_lsb: u64,
    psnr: f64,
}

fn score(cfg: &Resolved, unit: Unit, scenes: &[scene::Scene]) -> Result<Score> {
    let mut s = Score {
        max_lsb: 0,
        psnr: f64::INFINITY,
    };
    for sc in scenes {
        let prep =
            scene::render::prepare(sc, cfg).with_context(|| format!("preparing {}", sc.path))?;
        let m = scene::render::scene_metrics(&prep, unit);
        s.max_lsb = s.max_lsb.max(m.max_abs_lsb);
        s.psnr = s.psnr.min(m.psnr_db);
    }
    Ok(s)
}

/// A narrowing step of one knob, as settings for `sweep::point_text`, or None at its floor.
fn narrower(doc: &toml_edit::DocumentMut, key: &str) -> Option<Vec<(String, String)>> {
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
    let floor = match key {
        "normalizer.newton_steps" => 0,
        "normalizer.lut_bits" => 2,
        _ => 1,
    };
    (n > floor).then(|| vec![(key.to_string(), (n - 1).to_string())])
}

/// The keys fit may narrow, for `unit`.
fn knob_keys(doc: &toml_edit::DocumentMut, unit: Unit) -> Vec<String> {
    let mut out = Vec::new();
    for (section, item) in doc.iter() {
        if matches!(
            section,
            "defaults" | "units" | "features" | "pipeline" | "classic"
        ) {
            continue;
        }
        if unit == Unit::Phong && section == "texture" {
            continue;
        }
        let Some(t) = item.as_table_like() else {
            continue;
        };
        for (key, v) in t.iter() {
            let full = format!("{section}.{key}");
            let is_format = v
                .as_table_like()
                .is_some_and(|f| f.get("width").is_some() && f.get("frac").is_some());
            let is_knob = matches!(
                full.as_str(),
                "normalizer.lut_bits"
                    | "normalizer.newton_steps"
                    | "interpolator.weight_bits"
                    | "texture.blend_bits"
                    | "specular.lut_bits"
                    | "specular.interp_bits"
            );
            if is_format || is_knob {
                out.push(full);
            }
        }
    }
    out
}

fn value_text(doc: &toml_edit::DocumentMut, key: &str) -> String {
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
fn annotate(doc: &mut toml_edit::DocumentMut, key: &str, comment: &str) {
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

pub struct FitResult {
    pub unit: Unit,
    pub ge: f64,
    pub default_ge: f64,
    pub max_lsb: u64,
    pub psnr: f64,
    pub trials: usize,
    pub rtl_vectors: u64,
}

pub fn run(o: &FitOpts) -> Result<FitResult> {
    if o.scenes.is_empty() {
        bail!("give at least one --scene");
    }
    let scenes: Vec<scene::Scene> = o
        .scenes
        .iter()
        .map(|p| scene::format::load_with(p, crate::allow_large()))
        .collect::<Result<_, _>>()?;
    let base_text = std::fs::read_to_string(o.base)
        .with_context(|| format!("cannot read config `{}`", o.base.display()))?;
    let base_cfg = config::parse_with(
        &base_text,
        &o.base.display().to_string(),
        "base",
        crate::limits(),
    )?;

    // 1. What the scenes use.
    let bump = scenes.iter().any(|s| s.bump.is_some());
    let specular = scenes
        .iter()
        .any(|s| s.material.ks.iter().any(|&k| k > 0.0));
    let max_exp = scenes
        .iter()
        .map(|s| s.material.exponent)
        .fold(1.0f64, f64::max);
    let need = scenes
        .iter()
        .filter_map(|s| s.bump.as_ref().map(|b| b.filter))
        .fold(scene::format::FilterNeed::Nearest, |a, b| {
            if b > a {
                b
            } else {
                a
            }
        });
    let spaces: Vec<&str> = scenes
        .iter()
        .filter_map(|s| s.bump.as_ref())
        .map(|b| match b.space {
            scene::format::Space::Tangent => "tangent",
            scene::format::Space::Object => "object",
        })
        .collect();
    let unit = if bump { Unit::Proposed } else { Unit::Phong };
    // The LOD range the rasterizer measures (with the base config).
    let (mut lod_lo, mut lod_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &scenes {
        let prep = scene::render::prepare(s, &base_cfg)
            .with_context(|| format!("preparing {} with the base config", s.path))?;
        for smp in prep.raster.samples.iter().flatten() {
            lod_lo = lod_lo.min(smp.lod);
            lod_hi = lod_hi.max(smp.lod);
        }
    }
    let filter = match need {
        scene::format::FilterNeed::Nearest => "nearest",
        scene::format::FilterNeed::Bilinear => "bilinear",
        scene::format::FilterNeed::Trilinear => "trilinear",
    };
    let squaring = matches!(
        base_cfg.specular.as_ref().map(|s| s.method),
        Some(config::SpecularMethod::Squaring)
    );
    let exp_cap = if squaring {
        (max_exp.ceil() as u64).next_power_of_two()
    } else {
        max_exp.ceil() as u64
    };
    let mut start = vec![
        ("units.phong".to_string(), (!bump).to_string()),
        ("units.proposed".to_string(), bump.to_string()),
        ("units.classic".to_string(), "false".to_string()),
        ("features.specular".to_string(), specular.to_string()),
        ("features.filter".to_string(), filter.to_string()),
        ("combine.output_bits".to_string(), o.output_bits.to_string()),
    ];
    if specular && base_cfg.specular.is_some() {
        start.push(("specular.max_exponent".into(), exp_cap.to_string()));
    }
    let mut text = crate::sweep::point_text(&base_text, &start)?;
    let parse = |t: &str| config::parse_with(t, "fit", "fitted", crate::limits());
    let cfg0 = parse(&text).context("the base config with the scenes' features")?;
    let ok = |s: &Score| s.max_lsb <= o.max_lsb && o.min_psnr.is_none_or(|p| s.psnr >= p);
    let s0 = score(&cfg0, unit, &scenes)?;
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

    // 2. Narrow one bit at a time while the bound holds.
    let pb = indicatif::ProgressBar::new_spinner();
    if !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        pb.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let mut best = s0;
    let mut ge = crate::unit_ge(&cfg0, unit)?;
    let mut trials = 0;
    let start_doc: toml_edit::DocumentMut = text.parse()?;
    let mut narrowed: Vec<(String, String)> = Vec::new();
    // Why each knob stopped where it did.
    let mut stopped: std::collections::BTreeMap<String, String> = Default::default();
    loop {
        let doc: toml_edit::DocumentMut = text.parse()?;
        // Knobs ordered by the GE one bit saves, largest first.
        // (key, GE one step saves)
        let mut order: Vec<(String, f64)> = Vec::new();
        for k in knob_keys(&doc, unit) {
            if let Some(set) = narrower(&doc, &k) {
                let t = crate::sweep::point_text(&text, &set)?;
                if let Ok(c) = parse(&t) {
                    order.push((k, ge - crate::unit_ge(&c, unit)?));
                }
            }
        }
        order.sort_by(|a, b| b.1.partial_cmp(&a.1).expect("finite"));
        let mut changed = false;
        for (key, _) in order {
            loop {
                let doc: toml_edit::DocumentMut = text.parse()?;
                let Some(set) = narrower(&doc, &key) else {
                    stopped.insert(key.clone(), "at its floor".into());
                    break;
                };
                let t = crate::sweep::point_text(&text, &set)?;
                let Ok(c) = parse(&t) else {
                    stopped.insert(
                        key.clone(),
                        "one step narrower is refused by validation".into(),
                    );
                    break;
                };
                trials += 1;
                pb.set_message(format!("trial {trials}: {key} -> {:?}", set));
                pb.tick();
                let s = score(&c, unit, &scenes)?;
                if !ok(&s) {
                    stopped.insert(
                        key.clone(),
                        format!(
                            "one step narrower gives max {} LSB, {:.2} dB",
                            s.max_lsb, s.psnr
                        ),
                    );
                    break;
                }
                text = t;
                best = s;
                ge = crate::unit_ge(&c, unit)?;
                changed = true;
                if !narrowed.iter().any(|(k, _)| k == &key) {
                    narrowed.push((key.clone(), value_text(&start_doc, &key)));
                }
            }
        }
        if !changed {
            break;
        }
    }
    pb.finish_and_clear();
    let cfg = parse(&text)?;

    // 3. The RTL on the scenes' fragments.
    let mut rtl_vectors = 0;
    if o.rtl_vectors > 0 {
        let mut frags = Vec::new();
        for s in &scenes {
            let prep = scene::render::prepare(s, &cfg)?;
            frags.extend(prep.vectors(unit));
        }
        frags.truncate(o.rtl_vectors as usize);
        let u = rtlgen::flow::build(&cfg, unit)?;
        let vec_dir = o.work.join("vectors");
        let (layout, _) = hwmodel::vectors::write_vectors(
            &cfg,
            unit,
            hwmodel::vectors::Stream::Given(&frags),
            &vec_dir,
            &|_| {},
        )?;
        let r = rtlgen::sim::simulate_vectors(
            rtlgen::sim::Simulator::Verilator,
            &u.rtl,
            &u.testbench,
            &vec_dir,
            layout.vectors,
            o.work,
        )?;
        if r.failed != 0 || r.passed != layout.vectors {
            bail!(
                "the fitted RTL disagrees with the model in Verilator: {} of {} failed; first: {}\nreproduce: {}",
                r.failed,
                layout.vectors,
                r.first_mismatch.unwrap_or_default(),
                r.command
            );
        }
        rtl_vectors = r.passed;
    }

    // The default config's same unit, for the saving.
    let default_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/default.toml");
    let default_ge = match config::load(&default_path) {
        Ok(d) if d.has(unit) => crate::unit_ge(&d, unit)?,
        _ => f64::NAN,
    };

    // Comments on each choice.
    let mut doc: toml_edit::DocumentMut = text.parse()?;
    let names: Vec<String> = scenes.iter().map(|s| s.name.clone()).collect();
    annotate(
        &mut doc,
        if bump {
            "units.proposed"
        } else {
            "units.phong"
        },
        &if bump {
            format!(
                "fit: the scenes bump-map ({} space): the proposed unit",
                spaces.join(", ")
            )
        } else {
            "fit: no scene bump-maps: the phong unit".into()
        },
    );
    annotate(
        &mut doc,
        "units.classic",
        "fit: the classic unit is the comparison, not a fit",
    );
    annotate(
        &mut doc,
        "features.specular",
        &if specular {
            format!("fit: a scene has ks > 0; largest exponent {max_exp}")
        } else {
            "fit: no scene has a specular term".into()
        },
    );
    annotate(
        &mut doc,
        "features.filter",
        &format!("fit: the scenes declare {filter}; measured LOD {lod_lo:.2}..{lod_hi:.2}"),
    );
    annotate(
        &mut doc,
        "combine.output_bits",
        "fit: the display's colour bits (--output-bits); the bound is in these LSBs",
    );
    if specular {
        annotate(
            &mut doc,
            "specular.max_exponent",
            &format!("fit: covers exponent {max_exp}"),
        );
    }
    for (key, from) in &narrowed {
        annotate(
            &mut doc,
            key,
            &format!(
                "fit: narrowed from {from}; {}",
                stopped.get(key).map(String::as_str).unwrap_or("")
            ),
        );
    }
    let header = format!(
        "# bumpmux fit: the {unit} unit for scene(s) {} within {} LSB of the f64 reference{}.\n\
         # Fitted from {} in {trials} trials: worst max {} LSB, worst PSNR {:.2} dB over every frame.\n\
         # Analytic area {:.0} GE; configs/default.toml's {unit} unit is {:.0} GE (saves {:.0} GE, {:.1}%).\n\
         # Verified: re-rendered{}.\n\n",
        names.join(", "),
        o.max_lsb,
        o.min_psnr
            .map(|p| format!(" and PSNR at least {p} dB"))
            .unwrap_or_default(),
        o.base.display(),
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
        }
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
    Ok(FitResult {
        unit,
        ge,
        default_ge,
        max_lsb: best.max_lsb,
        psnr: best.psnr,
        trials,
        rtl_vectors,
    })
}

pub fn summary(o: &FitOpts, r: &FitResult) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "fitted {} unit -> {}: max {} LSB, PSNR {:.2} dB, {:.0} GE (default {:.0} GE: saves {:.0} GE, {:.1}%), {} trials, {} vectors bit-exact in Verilator",
        r.unit,
        o.out.display(),
        r.max_lsb,
        r.psnr,
        r.ge,
        r.default_ge,
        r.default_ge - r.ge,
        100.0 * (r.default_ge - r.ge) / r.default_ge,
        r.trials,
        r.rtl_vectors
    );
    s
}
