//! scene: the part of the pipeline before the pixel unit, in f64. A TOML scene format,
//! parametric surfaces and their tessellation (the vertex processor), normal-map
//! precomputation (paper eq. 9 and eq. 11) with mip chains, a rasterizer that produces the
//! exact inputs of each unit's datapath, and the renderer that runs the bit-true units and
//! the f64 reference over them.
//!
//! Flow: `format::load` -> `surface::tessellate` -> `maps::build` -> `raster::rasterize`
//! -> `render::shade` (per unit, per frame) -> images and `render::metrics`. `analytic`
//! holds the exact normals of closed-form surfaces and fields that the maps are checked
//! against.

pub mod analytic;
pub mod format;
pub mod height;
pub mod maps;
pub mod raster;
pub mod render;
pub mod staged;
pub mod surface;

pub use format::{load, Scene, SceneError};
