//! `render`: the f64 reference and the bit-true units over a scene, error maps, a labelled
//! contact sheet and image metrics. Shading is parallel over tiles of rows with rayon.

use crate::format::{Scene, SceneError};
use crate::height::HeightField;
use crate::maps::Maps;
use crate::raster::{self, Inputs};
use hwmodel::config::Resolved;
use hwmodel::reference;
use hwmodel::units::Unit;
use hwmodel::vectors::Model;
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub use crate::staged::{Pixel, Prepared, Staged};

/// Rows per rayon task.
const TILE_ROWS: usize = 8;

impl Staged<'_> {
    /// [`scene_metrics_with`] of the scene prepared for `cfg`, each frame's f64 reference
    /// computed once for all configs that agree on what it reads (`staged::ReferenceKey`).
    /// A `p` prepared by another `Staged` (its maps are not this one's) is rendered from
    /// scratch.
    pub fn metrics(&self, p: &Prepared, unit: Unit, bit_true: &BitTrue) -> Metrics {
        if !self.prepared_here(p) {
            return scene_metrics_with(p, unit, bit_true);
        }
        let frames: Vec<Shaded> = (0..p.scene.image.frames)
            .map(|frame| {
                let key = crate::staged::ReferenceKey {
                    unit,
                    frame,
                    filter: p.cfg.texture.filter,
                    specular: p.cfg.specular.as_ref().map(|s| (s.method, s.max_exponent)),
                    exponent: p.exponent.map(f64::to_bits),
                    maps: p.maps.as_ref().map(|m| Arc::as_ptr(m) as usize),
                    out: p.cfg.combine.out,
                };
                let cached = {
                    let refs = self.references.lock().unwrap_or_else(|e| e.into_inner());
                    refs.iter().find(|(k, _)| *k == key).map(|(_, r)| r.clone())
                };
                if let Some(r) = cached {
                    return shade_frame(p, unit, frame, bit_true, Some(&r), &|_| {}).0;
                }
                // A miss shades the reference beside the bit-true pass, from the same
                // fragments, and keeps it.
                let (shaded, _, reference) = shade_frame(p, unit, frame, bit_true, None, &|_| {});
                let mut refs = self.references.lock().unwrap_or_else(|e| e.into_inner());
                refs.push((key, Arc::new(reference)));
                shaded
            })
            .collect();
        metrics(unit, &frames, p.cfg.combine.out.fmt.max_raw() as f64)
    }
}

pub fn prepare<'a>(scene: &'a Scene, cfg: &'a Resolved) -> Result<Prepared<'a>, SceneError> {
    Staged::new(scene)?.prepare(cfg)
}

/// [`prepare`] with `height` in place of the field the scene's `[bump]` names: for the
/// smooth fields of [`crate::analytic`], which are not scene-file kinds. A scene without
/// a `[bump]` ignores it.
pub fn prepare_with_height<'a>(
    scene: &'a Scene,
    cfg: &'a Resolved,
    height: HeightField,
) -> Result<Prepared<'a>, SceneError> {
    Staged::with_height(scene, Some(height))?.prepare(cfg)
}

impl Prepared<'_> {
    /// Everything constant over the render that each fragment's inputs need.
    pub fn inputs(&self) -> Inputs<'_> {
        Inputs {
            scene: self.scene,
            cfg: self.cfg,
            mesh: &self.mesh,
            maps: self.maps.as_deref(),
            exponent: self.exponent,
            zero: Default::default(),
        }
    }

    /// The exact inputs of every covered pixel of one frame, in pixel order.
    pub fn fragments(
        &self,
        unit: Unit,
        frame: u32,
    ) -> Vec<(usize, hwmodel::units::FragmentInputs<f64>)> {
        let vd = raster::vertex_data(self.scene, &self.mesh, frame);
        let inp = self.inputs();
        self.raster
            .samples
            .iter()
            .enumerate()
            .filter_map(|(k, s)| s.as_ref().map(|s| (k, inp.fragment(unit, &vd, s))))
            .collect()
    }

    /// Quantized input codes of every covered pixel of every frame: scene traffic for
    /// `vectors --scene`.
    pub fn vectors(&self, unit: Unit) -> Vec<Vec<i128>> {
        let model = Model::new(self.cfg, unit);
        (0..self.scene.image.frames)
            .flat_map(|f| self.fragments(unit, f))
            .map(|(_, ins)| model.quantize(&ins))
            .collect()
    }
}

/// One unit's shaded frame: output codes per pixel (background 0), reference codes, and
/// the shading normals.
pub struct Shaded {
    pub width: usize,
    pub height: usize,
    pub codes: Vec<[i128; 3]>,
    pub reference: Vec<[i128; 3]>,
    pub covered: Vec<bool>,
    /// Angle between the bit-true and the reference shading normal, degrees.
    pub angle: Vec<f64>,
}

/// The f64 reference of one frame: exact inputs, exact mathematics, then the output
/// quantizer. Codes and shading normals per pixel. ([`shade`] computes it beside the
/// bit-true unit from the same fragments.)
pub fn shade_reference(p: &Prepared, unit: Unit, frame: u32) -> Vec<([i128; 3], glam::DVec3)> {
    let vd = raster::vertex_data(p.scene, &p.mesh, frame);
    let inp = p.inputs();
    let w = p.raster.width;
    let mut out = vec![([0i128; 3], glam::DVec3::ZERO); p.raster.samples.len()];
    out.par_chunks_mut(w * TILE_ROWS)
        .enumerate()
        .for_each(|(tile, rows)| {
            for (i, px) in rows.iter_mut().enumerate() {
                if let Some(s) = &p.raster.samples[tile * w * TILE_ROWS + i] {
                    let ins = inp.fragment(unit, &vd, s);
                    let r = reference::shade_inputs(p.cfg, unit, &ins);
                    *px = (reference::output_codes(p.cfg, &r), r.normal);
                }
            }
        });
    out
}

/// Thread-seconds of [`shade`]'s three steps, divided by the thread count (so a step's
/// pixel rate is pixels / seconds): the fragments' inputs (rasterization, texture fetch;
/// shared by both shadings), the f64 reference shading, and the bit-true shading.
#[derive(Debug, Clone, Copy, Default)]
pub struct Timing {
    pub setup_s: f64,
    pub reference_s: f64,
    pub bit_true_s: f64,
}

/// The bit-true unit and its f64 reference over one frame. Each tile of rows computes
/// its fragments' inputs once, then shades them both ways, each step timed.
pub fn shade(
    p: &Prepared,
    unit: Unit,
    frame: u32,
    progress: &(dyn Fn(u64) + Sync),
) -> (Shaded, Timing) {
    shade_with(p, unit, frame, &BitTrue::new(p.cfg, unit), progress)
}

/// [`shade`] with the bit-true pass given (built for `p`'s config and `unit`).
pub fn shade_with(
    p: &Prepared,
    unit: Unit,
    frame: u32,
    bit_true: &BitTrue,
    progress: &(dyn Fn(u64) + Sync),
) -> (Shaded, Timing) {
    let (shaded, timing, _) = shade_frame(p, unit, frame, bit_true, None, progress);
    (shaded, timing)
}

/// [`shade_with`], with the frame's f64 reference given when it is known already (kept
/// from a config that agrees on what it reads); also returns the reference, given or
/// shaded.
fn shade_frame(
    p: &Prepared,
    unit: Unit,
    frame: u32,
    bit_true: &BitTrue,
    reference: Option<&[Pixel]>,
    progress: &(dyn Fn(u64) + Sync),
) -> (Shaded, Timing, Vec<Pixel>) {
    use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
    let vd = raster::vertex_data(p.scene, &p.mesh, frame);
    let inp = p.inputs();
    let (w, h) = (p.raster.width, p.raster.height);
    let nanos = [AtomicU64::new(0), AtomicU64::new(0), AtomicU64::new(0)];
    let lap = |k: usize, t: std::time::Instant| {
        nanos[k].fetch_add(t.elapsed().as_nanos() as u64, Relaxed);
    };
    let mut px: Vec<([i128; 3], glam::DVec3)> = vec![([0; 3], glam::DVec3::ZERO); w * h];
    let mut refs: Vec<Pixel> = match reference {
        Some(r) => r.to_vec(),
        None => vec![([0; 3], glam::DVec3::ZERO); w * h],
    };
    px.par_chunks_mut(w * TILE_ROWS)
        .zip(refs.par_chunks_mut(w * TILE_ROWS))
        .enumerate()
        .for_each_init(
            || (bit_true.tile(), Vec::new()),
            |(tile_state, frags), (tile, (rows, ref_rows))| {
                let at = tile * w * TILE_ROWS;
                let t = std::time::Instant::now();
                frags.clear();
                frags.extend((0..rows.len()).map(|i| {
                    p.raster.samples[at + i]
                        .as_ref()
                        .map(|s| inp.fragment(unit, &vd, s))
                }));
                lap(0, t);
                let t = std::time::Instant::now();
                for (out, ins) in ref_rows.iter_mut().zip(frags.iter()) {
                    if reference.is_some() {
                        break;
                    }
                    if let Some(ins) = ins {
                        let r = reference::shade_inputs(p.cfg, unit, ins);
                        *out = (reference::output_codes(p.cfg, &r), r.normal);
                    }
                }
                lap(1, t);
                let t = std::time::Instant::now();
                bit_true.shade_tile(tile_state, rows, frags);
                lap(2, t);
                progress(rows.len() as u64);
            },
        );
    let threads = rayon::current_num_threads() as f64;
    let secs = |k: usize| nanos[k].load(Relaxed) as f64 * 1e-9 / threads;
    let (setup_s, reference_s, bit_true_s) = (secs(0), secs(1), secs(2));
    let angle = px
        .iter()
        .zip(&refs)
        .map(|((_, n), (_, r))| {
            if n.length() > 0.0 && r.length() > 0.0 {
                n.normalize().dot(*r).clamp(-1.0, 1.0).acos().to_degrees()
            } else {
                0.0
            }
        })
        .collect();
    (
        Shaded {
            width: w,
            height: h,
            codes: px.iter().map(|x| x.0).collect(),
            reference: refs.iter().map(|x| x.0).collect(),
            covered: p.raster.samples.iter().map(Option::is_some).collect(),
            angle,
        },
        Timing {
            setup_s,
            reference_s,
            bit_true_s,
        },
        refs,
    )
}

/// The bit-true pass of a render: the unit's netlist compiled once, with the shading
/// normal as an extra output, so each fragment is evaluated once. Every
/// [`SAMPLE_EVERY`]th fragment is also run through the model (`Eval`, the definition) and
/// must agree bit for bit.
pub struct BitTrue<'a> {
    model: Model<'a>,
    compiled: ir::compiled::Compiled,
    normal_fmts: [hwmodel::fixed::Format; 3],
}

/// One fragment in this many is checked against the model in every render.
pub const SAMPLE_EVERY: usize = 1021;

/// Per-thread state of [`BitTrue::shade_tile`].
pub struct TileState<'a> {
    model: Model<'a>,
    compiled: ir::compiled::Compiled,
    out: Vec<i128>,
    at: Vec<usize>,
    /// Codes of the fragments checked against the model.
    sampled: Vec<i128>,
    /// Per input port, the batch's real-valued inputs.
    reals: Vec<[f64; ir::compiled::LANES]>,
}

impl<'a> BitTrue<'a> {
    pub fn new(cfg: &'a Resolved, unit: Unit) -> Self {
        // A config that resolved traces (the model itself runs the same datapath).
        let net = ir::Netlist::build(cfg, unit).expect("a resolved config traces");
        Self::with_netlist(cfg, unit, &net)
    }

    /// From the unit's netlist, traced from `cfg` already.
    pub fn with_netlist(cfg: &'a Resolved, unit: Unit, net: &ir::Netlist) -> Self {
        debug_assert_eq!(net.unit, unit, "the netlist is the unit's");
        let normal = hwmodel::units::SHADING_NORMAL.map(|n| {
            net.observed(n)
                .expect("every unit observes its shading normal")
        });
        let compiled = ir::compiled::Compiled::with_extra_outputs(net, &normal);
        let normal_fmts = normal.map(|id| net.nodes[id].fmt);
        BitTrue {
            model: Model::new(cfg, unit),
            compiled,
            normal_fmts,
        }
    }

    pub fn tile(&self) -> TileState<'a> {
        TileState {
            model: self.model.clone(),
            compiled: self.compiled.clone(),
            out: Vec::new(),
            at: Vec::new(),
            sampled: Vec::new(),
            reals: vec![[0.0; ir::compiled::LANES]; self.model.ports.inputs.len()],
        }
    }

    /// Shade the pixels of `rows` that have a fragment in `frags` (same index): output
    /// codes and the shading normal (pixels without one are left as they are).
    pub fn shade_tile(
        &self,
        t: &mut TileState,
        rows: &mut [([i128; 3], glam::DVec3)],
        frags: &[Option<hwmodel::units::FragmentInputs<f64>>],
    ) {
        let lanes = ir::compiled::LANES;
        let ports = t.model.ports.inputs.len();
        let mut next = 0;
        let mut checked = 0usize;
        while next < rows.len() {
            // Up to one batch of covered pixels: their real inputs port by port, then each
            // port's column quantized at once, straight into the batch.
            t.at.clear();
            while next < rows.len() && t.at.len() < lanes {
                if let Some(ins) = &frags[next] {
                    let ins = t.model.port_form(ins);
                    let lane = t.at.len();
                    let reals = &mut t.reals;
                    let mut p = 0;
                    ins.each(|x| {
                        reals[p][lane] = *x;
                        p += 1;
                    });
                    t.at.push(next);
                }
                next += 1;
            }
            let m = t.at.len();
            if m == 0 {
                break;
            }
            for p in 0..ports {
                let q = t.model.quantizer(p);
                if !t.compiled.reads_input(p) {
                    continue;
                }
                match t.compiled.input_lanes(p) {
                    Some(col) => q.codes(&t.reals[p][..m], &mut col[..m]),
                    None => {
                        for lane in 0..m {
                            let code = q.code(t.reals[p][lane]);
                            t.compiled.set_input(lane, p, code);
                        }
                    }
                }
            }
            // The fragments checked against the model, quantized by the scalar path.
            t.sampled.clear();
            for k in 0..m {
                if (checked + k).is_multiple_of(SAMPLE_EVERY) {
                    for p in 0..ports {
                        t.sampled.push(t.model.quantizer(p).code(t.reals[p][k]));
                    }
                }
            }
            t.out.clear();
            t.compiled.run_lanes(m, &mut t.out);
            let n = t.compiled.output_count();
            let mut sample = t.sampled.chunks(ports);
            for (k, &i) in t.at.iter().enumerate() {
                let o = &t.out[k * n..k * n + n];
                let codes = [o[0], o[1], o[2]];
                let normal: [f64; 3] =
                    std::array::from_fn(|c| self.normal_fmts[c].to_f64(o[3 + c]));
                if (checked + k).is_multiple_of(SAMPLE_EVERY) {
                    let raws = sample.next().expect("a sampled fragment's codes");
                    let (want, want_n) = (t.model.eval(raws), t.model.eval_normal(raws));
                    assert!(
                        want == codes && want_n == normal,
                        "internal error: the compiled netlist reading disagrees with the model on \
                         inputs {raws:?}: model {want:?} {want_n:?}, compiled {codes:?} {normal:?}"
                    );
                }
                rows[i] = (codes, glam::DVec3::from(normal));
            }
            checked += m;
        }
    }
}

#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct Metrics {
    pub unit: String,
    pub fragments: u64,
    /// Over covered pixels, all three channels, peak = the largest output code.
    pub psnr_db: f64,
    pub max_abs_lsb: u64,
    pub pct_exact: f64,
    pub mean_angle_deg: f64,
    pub max_angle_deg: f64,
}

/// Shade every frame of a prepared scene and measure the unit against its reference: the
/// figures of `render`'s metrics.json, without the images.
pub fn scene_metrics(p: &Prepared, unit: Unit) -> Metrics {
    scene_metrics_with(p, unit, &BitTrue::new(p.cfg, unit))
}

/// [`scene_metrics`] with the unit's compiled netlist given: one trace serves every frame
/// and every scene a config is shaded on.
pub fn scene_metrics_with(p: &Prepared, unit: Unit, bit_true: &BitTrue) -> Metrics {
    let frames: Vec<Shaded> = (0..p.scene.image.frames)
        .map(|f| shade_with(p, unit, f, bit_true, &|_| {}).0)
        .collect();
    metrics(unit, &frames, p.cfg.combine.out.fmt.max_raw() as f64)
}

pub fn metrics(unit: Unit, frames: &[Shaded], peak: f64) -> Metrics {
    let (mut n, mut se, mut max, mut exact, mut asum, mut amax) =
        (0u64, 0f64, 0u64, 0u64, 0f64, 0f64);
    for s in frames {
        for k in 0..s.codes.len() {
            if !s.covered[k] {
                continue;
            }
            n += 1;
            let mut all = true;
            for c in 0..3 {
                let d = (s.codes[k][c] - s.reference[k][c]).unsigned_abs() as u64;
                se += (d * d) as f64;
                max = max.max(d);
                all &= d == 0;
            }
            exact += all as u64;
            asum += s.angle[k];
            amax = amax.max(s.angle[k]);
        }
    }
    let mse = se / (3 * n.max(1)) as f64;
    let psnr = if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (peak * peak / mse).log10()
    };
    let round = |x: f64, d: i32| {
        let m = 10f64.powi(d);
        (x * m).round() / m
    };
    Metrics {
        unit: unit.name().into(),
        fragments: n,
        psnr_db: if psnr.is_finite() {
            round(psnr, 3)
        } else {
            999.0
        },
        max_abs_lsb: max,
        pct_exact: round(100.0 * exact as f64 / n.max(1) as f64, 3),
        mean_angle_deg: round(asum / n.max(1) as f64, 5),
        max_angle_deg: round(amax, 5),
    }
}

// ---------------------------------------------------------------------------------------
// Images.

pub type Rgb = image::RgbImage;

fn to8(code: i128, peak: f64) -> u8 {
    ((code.max(0) as f64) * 255.0 / peak)
        .round()
        .clamp(0.0, 255.0) as u8
}

pub fn image_of(codes: &[[i128; 3]], w: usize, h: usize, peak: f64) -> Rgb {
    Rgb::from_fn(w as u32, h as u32, |x, y| {
        let c = codes[y as usize * w + x as usize];
        image::Rgb([to8(c[0], peak), to8(c[1], peak), to8(c[2], peak)])
    })
}

/// |bit-true − reference| per channel, amplified `gain` times (in output LSBs).
pub fn error_image(s: &Shaded, gain: f64) -> Rgb {
    Rgb::from_fn(s.width as u32, s.height as u32, |x, y| {
        let k = y as usize * s.width + x as usize;
        let d = |c: usize| {
            ((s.codes[k][c] - s.reference[k][c]).unsigned_abs() as f64 * gain).min(255.0) as u8
        };
        image::Rgb([d(0), d(1), d(2)])
    })
}

fn draw_text(img: &mut Rgb, x0: u32, y0: u32, text: &str, scale: u32) {
    use font8x8::UnicodeFonts;
    let mut x = x0;
    for ch in text.chars() {
        let glyph = font8x8::BASIC_FONTS.get(ch).unwrap_or([0; 8]);
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                if bits >> col & 1 == 1 {
                    for dy in 0..scale {
                        for dx in 0..scale {
                            let (px, py) = (x + col * scale + dx, y0 + row as u32 * scale + dy);
                            if px < img.width() && py < img.height() {
                                img.put_pixel(px, py, image::Rgb([255, 255, 255]));
                            }
                        }
                    }
                }
            }
        }
        x += 8 * scale;
    }
}

/// Tiles in a grid with a label strip above each.
pub fn contact_sheet(rows: &[Vec<(String, Option<&Rgb>)>], w: u32, h: u32) -> Rgb {
    let label = 22;
    let pad = 4;
    let cols = rows.iter().map(|r| r.len()).max().unwrap_or(1) as u32;
    let mut sheet = Rgb::from_pixel(
        cols * (w + pad) + pad,
        rows.len() as u32 * (h + label + pad) + pad,
        image::Rgb([32, 32, 40]),
    );
    let longest = rows
        .iter()
        .flatten()
        .map(|(n, _)| n.len() as u32)
        .max()
        .unwrap_or(0);
    let scale = if longest * 16 <= w { 2 } else { 1 };
    for (r, row) in rows.iter().enumerate() {
        for (c, (name, img)) in row.iter().enumerate() {
            let (x0, y0) = (
                pad + c as u32 * (w + pad),
                pad + r as u32 * (h + label + pad),
            );
            draw_text(&mut sheet, x0 + 2, y0 + 3, name, scale);
            if let Some(img) = img {
                image::imageops::overlay(&mut sheet, *img, x0 as i64, (y0 + label) as i64);
            }
        }
    }
    sheet
}

pub fn write_png(img: &Rgb, path: &Path) -> Result<(), SceneError> {
    let mut bytes = Vec::new();
    img.write_with_encoder(image::codecs::png::PngEncoder::new(&mut bytes))
        .map_err(|e| SceneError::Encode {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
    hwmodel::outfile::write_atomic(path, &bytes).map_err(|source| SceneError::Write {
        path: path.display().to_string(),
        source,
    })
}

/// The normal map's level 0 as a picture: (n + 1) / 2 in RGB.
pub fn normal_map_image(m: &Maps) -> Rgb {
    let l = &m.normal[0];
    Rgb::from_fn(l.size as u32, l.size as u32, |x, y| {
        // Row 0 of the picture is v = 1, so the map reads the way the surface does.
        let t = l.texels[(l.size - 1 - y as usize) * l.size + x as usize];
        let c = |v: f64| ((v + 1.0) * 127.5).round().clamp(0.0, 255.0) as u8;
        image::Rgb([c(t[0]), c(t[1]), c(t[2])])
    })
}

/// Every mip level of the normal map side by side (level 0 at the left), each texel
/// shown as (n + 1) / 2 without renormalizing, as the texture unit stores it.
pub fn mip_chain_image(m: &Maps) -> Rgb {
    let size0 = m.normal[0].size as u32;
    let width: u32 = m.normal.iter().map(|l| l.size as u32 + 2).sum();
    let mut img = Rgb::from_pixel(width, size0, image::Rgb([32, 32, 40]));
    let mut x0 = 0;
    for l in &m.normal {
        let s = l.size;
        for y in 0..s {
            for x in 0..s {
                let t = l.texels[(s - 1 - y) * s + x];
                let c = |v: f64| ((v + 1.0) * 127.5).round().clamp(0.0, 255.0) as u8;
                img.put_pixel(
                    x0 + x as u32,
                    y as u32,
                    image::Rgb([c(t[0]), c(t[1]), c(t[2])]),
                );
            }
        }
        x0 += s as u32 + 2;
    }
    img
}

pub fn height_image(h: &HeightField, b: &crate::format::Bump) -> Rgb {
    let m = b.map_size;
    Rgb::from_fn(m, m, |x, y| {
        let (u, v) = (
            (x as f64 + 0.5) / m as f64,
            1.0 - (y as f64 + 0.5) / m as f64,
        );
        let g = (h.at(u * b.repeat[0], v * b.repeat[1]) * 255.0)
            .round()
            .clamp(0.0, 255.0) as u8;
        image::Rgb([g, g, g])
    })
}

/// Where render writes each file.
pub fn out_path(dir: &Path, name: &str) -> PathBuf {
    dir.join(name)
}
