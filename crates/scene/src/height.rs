//! Height fields F(s, t), periodic over the unit square: procedural bricks, dimples and
//! value noise, or an 8- or 16-bit greyscale PNG. Values are in 0..=1.

use crate::format::{Bump, HeightKind, SceneError};
use std::path::Path;

#[derive(Debug, Clone)]
pub enum HeightField {
    Bricks,
    Dimples,
    Noise {
        seed: u64,
    },
    Image {
        w: usize,
        h: usize,
        texels: Vec<f64>,
    },
    /// F = (1 + sin 2πs · sin 2πt) / 2: smooth everywhere, with closed-form derivatives.
    /// Not a scene-file kind: [`crate::analytic`] builds maps from it to check them
    /// against exact normals.
    Waves,
}

fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

fn hash(seed: u64, x: i64, y: i64) -> f64 {
    // SplitMix64 over the lattice point: stable across platforms and runs.
    let mut z = seed
        .wrapping_add((x as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
        .wrapping_add((y as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

impl HeightField {
    pub fn from_bump(b: &Bump, dir: &Path) -> Result<HeightField, SceneError> {
        Ok(match b.height {
            HeightKind::Bricks => HeightField::Bricks,
            HeightKind::Dimples => HeightField::Dimples,
            HeightKind::Noise => HeightField::Noise { seed: b.seed },
            HeightKind::Png => {
                let rel = b.path.as_deref().unwrap_or_default();
                let p = dir.join(rel);
                read_png(&p)?
            }
        })
    }

    /// F at (s, t); the field repeats with period 1 in both.
    pub fn at(&self, s: f64, t: f64) -> f64 {
        let (s, t) = (s.rem_euclid(1.0), t.rem_euclid(1.0));
        match self {
            HeightField::Bricks => {
                // Four courses of two bricks per period, alternate courses offset by half a
                // brick; mortar joints with bevelled edges so the gradient stays finite.
                let rows = 4.0;
                let y = t * rows;
                let row = y.floor();
                let x = s * 2.0 + if row as i64 % 2 == 1 { 0.5 } else { 0.0 };
                let (fx, fy) = (x.fract(), y.fract());
                let edge = (fx.min(1.0 - fx) * 2.0).min(fy.min(1.0 - fy));
                smoothstep(0.04, 0.12, edge)
            }
            HeightField::Dimples => {
                let n = 4.0;
                let (fx, fy) = ((s * n).fract() - 0.5, (t * n).fract() - 0.5);
                let d2 = (fx * fx + fy * fy) / (0.38 * 0.38);
                if d2 < 1.0 {
                    1.0 - (1.0 - d2) * (1.0 - d2)
                } else {
                    1.0
                }
            }
            HeightField::Noise { seed } => {
                let mut v = 0.0;
                let mut amp = 0.6;
                for (o, cells) in [8i64, 16, 32].into_iter().enumerate() {
                    let (x, y) = (s * cells as f64, t * cells as f64);
                    let (x0, y0) = (x.floor(), y.floor());
                    let (fx, fy) = (x - x0, y - y0);
                    let (ux, uy) = (fx * fx * (3.0 - 2.0 * fx), fy * fy * (3.0 - 2.0 * fy));
                    let g = |i: i64, j: i64| {
                        hash(
                            *seed + o as u64,
                            (x0 as i64 + i).rem_euclid(cells),
                            (y0 as i64 + j).rem_euclid(cells),
                        )
                    };
                    let a = g(0, 0) + ux * (g(1, 0) - g(0, 0));
                    let b = g(0, 1) + ux * (g(1, 1) - g(0, 1));
                    v += amp * (a + uy * (b - a));
                    amp *= 0.5;
                }
                v / 1.05
            }
            HeightField::Waves => {
                let tau = 2.0 * std::f64::consts::PI;
                0.5 + 0.5 * (tau * s).sin() * (tau * t).sin()
            }
            HeightField::Image { w, h, texels } => {
                let (x, y) = (s * *w as f64 - 0.5, t * *h as f64 - 0.5);
                let (x0, y0) = (x.floor(), y.floor());
                let (fx, fy) = (x - x0, y - y0);
                let g = |i: i64, j: i64| {
                    let xi = (x0 as i64 + i).rem_euclid(*w as i64) as usize;
                    let yi = (y0 as i64 + j).rem_euclid(*h as i64) as usize;
                    texels[yi * w + xi]
                };
                let a = g(0, 0) + fx * (g(1, 0) - g(0, 0));
                let b = g(0, 1) + fx * (g(1, 1) - g(0, 1));
                a + fy * (b - a)
            }
        }
    }
}

fn read_png(p: &Path) -> Result<HeightField, SceneError> {
    let path = p.display().to_string();
    let err = |reason: String| SceneError::HeightMap {
        path: path.clone(),
        reason,
    };
    if !p.exists() {
        return Err(err("no such file".into()));
    }
    if p.is_dir() {
        return Err(err("is a directory, not a PNG file".into()));
    }
    if std::fs::metadata(p).is_ok_and(|m| m.len() == 0) {
        return Err(err("is empty (0 bytes), not a PNG file".into()));
    }
    let img = image::ImageReader::open(p)
        .map_err(|e| err(format!("cannot open: {e}")))?
        .with_guessed_format()
        .map_err(|e| err(format!("cannot read: {e}")))?;
    if img.format() != Some(image::ImageFormat::Png) {
        return Err(err("not a PNG file".into()));
    }
    // Read the header's size before decoding, so a huge image is refused unallocated.
    let (w, h) = image::ImageReader::open(p)
        .and_then(|r| r.with_guessed_format())
        .map_err(|e| err(format!("cannot read: {e}")))?
        .into_dimensions()
        .map_err(|e| err(format!("not a readable PNG: {e}")))?;
    if w == 0 || h == 0 || w > 8192 || h > 8192 {
        return Err(err(format!("{w}x{h} is outside 1..=8192 on a side")));
    }
    let img = img
        .decode()
        .map_err(|e| err(format!("not a readable PNG: {e}")))?;
    let (w, h) = (img.width() as usize, img.height() as usize);
    if w == 0 || h == 0 || w > 8192 || h > 8192 {
        return Err(err(format!("{w}x{h} is outside 1..=8192 on a side")));
    }
    let texels: Vec<f64> = match &img {
        image::DynamicImage::ImageLuma8(g) => g.pixels().map(|p| p.0[0] as f64 / 255.0).collect(),
        image::DynamicImage::ImageLuma16(g) => {
            g.pixels().map(|p| p.0[0] as f64 / 65535.0).collect()
        }
        other => {
            return Err(err(format!(
                "not greyscale (it is {:?}); save it as 8- or 16-bit greyscale",
                other.color()
            )))
        }
    };
    Ok(HeightField::Image { w, h, texels })
}
