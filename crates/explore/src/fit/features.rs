//! What the scenes use: the unit and its features, the LOD range the rasterizer measures,
//! the settings that give the base them, and the comments that say so in the written config.

use super::*;

/// What the scenes need of a unit.
pub(super) struct Needs {
    pub(super) unit: Unit,
    pub(super) bump: bool,
    pub(super) specular: bool,
    /// The largest exponent any scene asks for.
    pub(super) max_exp: f64,
    /// The texture filter the scenes declare, as the config names it.
    pub(super) filter: &'static str,
    /// The spaces of the bump maps.
    pub(super) spaces: Vec<&'static str>,
    /// The LOD range the rasterizer measures with the base config.
    pub(super) lod: (f64, f64),
    /// The settings that give the base the scenes' unit and features.
    pub(super) start: Settings,
}

pub(super) fn needs(
    o: &FitOpts,
    scenes: &[scene::Scene],
    staged: &[scene::render::Staged],
    base_cfg: &Resolved,
    base_text: &str,
) -> Result<Needs> {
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
    let unit = match o.unit {
        None if bump => Unit::Proposed,
        None => Unit::Phong,
        Some(Unit::Phong) if bump => {
            bail!("--unit phong cannot shade these scenes: they bump-map (use proposed or classic)")
        }
        Some(Unit::Classic) if !bump => {
            bail!("--unit classic needs a bump-mapped scene: the classic unit perturbs a normal by a height map")
        }
        Some(u) => u,
    };
    // The LOD range the rasterizer measures (with the base config).
    let (mut lod_lo, mut lod_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in staged {
        let prep = s
            .prepare(base_cfg)
            .with_context(|| format!("preparing {} with the base config", s.scene().path))?;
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
        ("units.phong".to_string(), (unit == Unit::Phong).to_string()),
        (
            "units.proposed".to_string(),
            (unit == Unit::Proposed).to_string(),
        ),
        (
            "units.classic".to_string(),
            (unit == Unit::Classic).to_string(),
        ),
        ("features.specular".to_string(), specular.to_string()),
        ("features.filter".to_string(), filter.to_string()),
        ("combine.output_bits".to_string(), o.output_bits.to_string()),
    ];
    if specular && base_cfg.specular.is_some() {
        start.push(("specular.max_exponent".into(), exp_cap.to_string()));
    }
    if let Some(c) = o.clock_ps {
        start.push(("pipeline.clock_ps".into(), c.to_string()));
        // A clock target replaces a stage count the base may give.
        let base_doc: crate::edit::ConfigDoc = base_text.parse()?;
        if base_doc.item("pipeline.stages").is_some() {
            start.push(("pipeline.stages".into(), "none".into()));
        }
    }
    Ok(Needs {
        unit,
        bump,
        specular,
        max_exp,
        filter,
        spaces,
        lod: (lod_lo, lod_hi),
        start,
    })
}

/// The comments on the unit and the features the scenes chose.
pub(super) fn annotate(doc: &mut crate::edit::ConfigDoc, n: &Needs, o: &FitOpts) {
    let Needs {
        unit,
        bump,
        specular,
        max_exp,
        filter,
        ref spaces,
        lod: (lod_lo, lod_hi),
        ..
    } = *n;
    let unit_key = format!("units.{unit}");
    doc.annotate(
        &unit_key,
        &match (bump, o.unit) {
            (true, Some(u)) => format!(
                "fit: the scenes bump-map ({} space); the {u} unit, as --unit asked",
                spaces.join(", ")
            ),
            (true, None) => format!(
                "fit: the scenes bump-map ({} space): the proposed unit",
                spaces.join(", ")
            ),
            (false, _) => format!("fit: no scene bump-maps: the {unit} unit"),
        },
    );
    doc.annotate(
        "features.specular",
        &if specular {
            format!("fit: a scene has ks > 0; largest exponent {max_exp}")
        } else {
            "fit: no scene has a specular term".into()
        },
    );
    doc.annotate(
        "features.filter",
        &format!("fit: the scenes declare {filter}; measured LOD {lod_lo:.2}..{lod_hi:.2}"),
    );
    doc.annotate(
        "combine.output_bits",
        "fit: the display's colour bits (--output-bits); the bound is in these LSBs",
    );
    if specular {
        doc.annotate(
            "specular.max_exponent",
            &format!("fit: covers exponent {max_exp}"),
        );
    }
}
