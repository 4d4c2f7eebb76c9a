//! One chart drawn twice: as SVG (for the Markdown reports) and as PNG (for viewers and
//! slides that do not take SVG). A chart is a `Figure`, generic over the plotters backend,
//! so both files come from the same drawing code.
//!
//! plotters renders and measures text itself, so the font is built in (Lato, OFL-1.1, in
//! `assets/fonts/`): the pictures are the same on every machine, fonts installed or not.

use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

/// A chart that can draw itself on any plotters backend.
pub trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static;
}

/// The chart as SVG text.
pub fn svg(fig: &impl Figure) -> Result<String> {
    register_font();
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, fig.size()).into_drawing_area();
        fig.draw(&root)?;
        root.present().map_err(|e| anyhow!("drawing SVG: {e}"))?;
    }
    Ok(s)
}

/// Make the built-in font the `sans-serif` family; every backend measures text with it.
pub fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../assets/fonts/Lato-Regular.ttf");
        // The font is a fixed, valid file; a failure here is a build defect.
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .unwrap_or_else(|_| panic!("the built-in font does not load"));
    });
}

/// The chart as PNG bytes.
pub fn png(fig: &impl Figure) -> Result<Vec<u8>> {
    register_font();
    let (w, h) = fig.size();
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        fig.draw(&root)?;
        root.present().map_err(|e| anyhow!("drawing PNG: {e}"))?;
    }
    let img = image::RgbImage::from_raw(w, h, rgb).ok_or_else(|| anyhow!("PNG buffer size"))?;
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png)?;
    Ok(out.into_inner())
}

/// A plotters error, as anyhow (the backend's error type varies).
pub fn err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("drawing a chart: {e}")
}
