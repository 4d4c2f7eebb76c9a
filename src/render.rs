//! `bumpmux render`: PNGs of the f64 reference and the bit-true units over a scene, error
//! maps, a labelled contact sheet, the normal and height maps, and metrics as JSON and
//! Markdown. Files are written atomically; the metrics carry no timings, so the same
//! scene and config give byte-identical outputs.

use anyhow::{Context, Result};
use hwmodel::{Resolved, Unit};
use scene::render::{self, Metrics, Shaded};
use std::fmt::Write as _;
use std::path::Path;

pub struct RenderOpts<'a> {
    pub out: &'a Path,
    pub units: Vec<Unit>,
    /// Error-map amplification: one output LSB shows as `gain` grey levels.
    pub gain: f64,
}

#[derive(serde::Serialize)]
struct MetricsFile<'a> {
    scene: &'a str,
    config: &'a str,
    config_hash: String,
    width: u32,
    height: u32,
    frames: u32,
    map: Option<String>,
    units: &'a [Metrics],
}

pub fn cmd_render(
    setup: &explore::Setup,
    scene_path: &Path,
    cfg: &Resolved,
    o: &RenderOpts,
) -> Result<Vec<Metrics>> {
    let sc = setup.scene(scene_path)?;
    let prep = render::prepare(&sc, cfg)
        .with_context(|| format!("preparing scene {}", scene_path.display()))?;
    std::fs::create_dir_all(o.out).with_context(|| format!("creating {}", o.out.display()))?;
    let units: Vec<Unit> = if o.units.is_empty() {
        cfg.units.clone()
    } else {
        o.units.clone()
    };
    let covered = prep.raster.samples.iter().filter(|s| s.is_some()).count() as u64;
    let frames = sc.image.frames;
    let total = covered * units.len() as u64 * frames as u64;
    let pb = explore::progress(total, "render");
    let done = std::sync::atomic::AtomicU64::new(0);
    let peak = cfg.combine.out.fmt.max_raw() as f64;
    let (w, h) = (sc.image.width as usize, sc.image.height as usize);
    let mut all_metrics = Vec::new();
    let mut frame0: Vec<(Unit, Shaded)> = Vec::new();
    let mut timing = Vec::new();
    for &u in &units {
        let mut shaded = Vec::new();
        let mut t = render::Timing::default();
        for f in 0..frames {
            let (s, tf) = render::shade(&prep, u, f, &|n| {
                let d = done.fetch_add(n * w as u64, std::sync::atomic::Ordering::Relaxed);
                pb.set_position((d + n * w as u64).min(total));
            });
            t.setup_s += tf.setup_s;
            t.reference_s += tf.reference_s;
            t.bit_true_s += tf.bit_true_s;
            if f > 0 {
                let img = render::image_of(&s.codes, w, h, peak);
                render::write_png(&img, &o.out.join(format!("{u}_frame{f}.png")))?;
            }
            shaded.push(s);
        }
        all_metrics.push(render::metrics(u, &shaded, peak));
        timing.push((u, t));
        frame0.push((u, shaded.swap_remove(0)));
    }
    pb.finish_and_clear();
    // Frame-0 images, error maps and the contact sheet.
    let mut top = Vec::new();
    let mut bottom = Vec::new();
    let mut imgs = Vec::new();
    for (u, s) in &frame0 {
        let img = render::image_of(&s.codes, w, h, peak);
        let reference = render::image_of(&s.reference, w, h, peak);
        let err = render::error_image(s, o.gain);
        render::write_png(&img, &o.out.join(format!("{u}.png")))?;
        render::write_png(&reference, &o.out.join(format!("{u}_reference.png")))?;
        render::write_png(&err, &o.out.join(format!("{u}_error.png")))?;
        imgs.push((*u, img, reference, err));
    }
    let main_ref = imgs
        .iter()
        .find(|x| x.0 == Unit::Proposed)
        .or(imgs.first())
        .map(|x| (x.0, x.2.clone()));
    if let Some((u, r)) = &main_ref {
        render::write_png(r, &o.out.join("reference.png"))?;
        top.push((format!("f64 reference ({u})"), Some(r)));
        bottom.push((format!("error x{}", o.gain), None));
    }
    for (u, img, _, err) in &imgs {
        top.push((format!("bit-true {u}"), Some(img)));
        bottom.push((format!("{u} |error| x{}", o.gain), Some(err)));
    }
    let sheet = render::contact_sheet(&[top, bottom], w as u32, h as u32);
    render::write_png(&sheet, &o.out.join("contact_sheet.png"))?;
    if let (Some(m), Some(hf), Some(b)) = (&prep.maps, &prep.height, &sc.bump) {
        render::write_png(&render::normal_map_image(m), &o.out.join("normal_map.png"))?;
        render::write_png(
            &render::mip_chain_image(m),
            &o.out.join("normal_map_mips.png"),
        )?;
        render::write_png(&render::height_image(hf, b), &o.out.join("height_map.png"))?;
    }
    let file = MetricsFile {
        scene: &sc.name,
        config: &cfg.name,
        config_hash: cfg.hash(),
        width: sc.image.width,
        height: sc.image.height,
        frames,
        map: sc
            .bump
            .as_ref()
            .map(|b| format!("{:?} ({:?} space)", b.map, b.space).to_lowercase()),
        units: &all_metrics,
    };
    let json = serde_json::to_string_pretty(&file)? + "\n";
    hwmodel::outfile::write_atomic(&o.out.join("metrics.json"), json.as_bytes())?;
    let md = metrics_markdown(&sc, cfg, &all_metrics);
    hwmodel::outfile::write_atomic(&o.out.join("metrics.md"), md.as_bytes())?;
    let mut text = md;
    let _ = writeln!(
        text,
        "\nThroughput ({} threads; pixels = {w}x{h} per frame, {covered} covered; each step's \
         thread time / threads; fragment setup is shared by both shadings):",
        rayon::current_num_threads()
    );
    for (u, t) in &timing {
        let px = (w * h) as f64 * frames as f64;
        let _ = writeln!(
            text,
            "  {u}: bit-true {:.2} Mpixel/s, f64 reference {:.2} Mpixel/s (bit-true / reference = {:.3}); fragment setup {:.2} Mpixel/s",
            px / t.bit_true_s / 1e6,
            px / t.reference_s / 1e6,
            t.reference_s / t.bit_true_s,
            px / t.setup_s / 1e6
        );
    }
    let _ = writeln!(text, "wrote {}", o.out.display());
    crate::print_out(&text);
    Ok(all_metrics)
}

fn metrics_markdown(sc: &scene::Scene, cfg: &Resolved, m: &[Metrics]) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "# Scene `{}` with config `{}` (hash {})\n\n{}\n\n{}x{}, {} frame(s). Each bit-true unit is compared with its own f64 reference (the same\nmathematics on the exact, unquantized inputs). Angles are between the bit-true and the reference\nshading normal.\n\n| unit | fragments | PSNR dB | max abs LSB | exact % | mean angle deg | max angle deg |\n|---|---:|---:|---:|---:|---:|---:|",
        sc.name,
        cfg.name,
        cfg.hash(),
        sc.description,
        sc.image.width,
        sc.image.height,
        sc.image.frames
    );
    for x in m {
        let _ = writeln!(
            o,
            "| {} | {} | {} | {} | {:.2} | {:.3} | {:.3} |",
            x.unit,
            x.fragments,
            // metrics.json holds 999 for an exact image (JSON has no infinity).
            if x.psnr_db >= 999.0 {
                "inf (exact)".to_string()
            } else {
                format!("{:.2}", x.psnr_db)
            },
            x.max_abs_lsb,
            x.pct_exact,
            x.mean_angle_deg,
            x.max_angle_deg
        );
    }
    o
}
