//! The part of a prepared scene that no config changes, built once and shared by every
//! config a search shades the scene under: the surface, its height field and raster, the
//! maps per gradient range, and each frame's f64 reference per `ReferenceKey`
//! (`Staged::metrics`, in [`crate::render`], fills and reads them). Nothing here shades.

use crate::format::{FilterNeed, Scene, SceneError};
use crate::height::HeightField;
use crate::maps::{self, Maps};
use crate::raster::{self, Raster};
use crate::surface::{self, Geometry, Mesh};
use hwmodel::config::{Filter, Resolved};
use hwmodel::units::Unit;
use std::sync::Arc;

/// The part of a prepared scene that no config changes: the tessellated surface, its
/// height field and the raster, with the scene's own faults (geometry, light, height map)
/// checked. The maps depend on the config only through the classic gradient's range, and
/// are kept for each range asked for.
pub struct Staged<'a> {
    scene: &'a Scene,
    geometry: Geometry<'a>,
    mesh: Arc<Mesh>,
    height: Option<Arc<HeightField>>,
    raster: Arc<Raster>,
    /// Maps built so far, by the bits of the gradient range they were built for.
    maps: std::sync::Mutex<Vec<(u64, Arc<Maps>)>>,
    /// The f64 references of frames shaded so far, by what they read of a config.
    pub(crate) references: std::sync::Mutex<Vec<(ReferenceKey, Arc<Vec<Pixel>>)>>,
}

/// One pixel of a frame's f64 reference: its output codes and shading normal.
pub type Pixel = ([i128; 3], glam::DVec3);

/// Everything of a config that a frame's f64 reference reads (`render::shade_reference`, or the reference beside a bit-true pass): the
/// fragments' exact inputs read the unit, the texture filter, the specular feature, the
/// scene's exponent as the config reads it (log2 n for squaring, n for log/exp) and the maps (by identity: a `Staged` keeps
/// one per gradient range); the shading reads the specular method and the exponent
/// cap, and the codes the output quantizer. No width of the datapath enters, so the
/// trials of a fit share one reference per frame and start.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ReferenceKey {
    pub(crate) unit: Unit,
    pub(crate) frame: u32,
    pub(crate) filter: hwmodel::config::Filter,
    pub(crate) specular: Option<(hwmodel::config::SpecularMethod, u32)>,
    pub(crate) exponent: Option<u64>,
    pub(crate) maps: Option<usize>,
    pub(crate) out: hwmodel::datapath::Quantizer,
}

impl<'a> Staged<'a> {
    pub fn new(scene: &'a Scene) -> Result<Staged<'a>, SceneError> {
        Self::with_height(scene, None)
    }

    pub(crate) fn with_height(
        scene: &'a Scene,
        given: Option<HeightField>,
    ) -> Result<Staged<'a>, SceneError> {
        let geometry = Geometry::new(&scene.surface);
        let mesh = surface::tessellate(&geometry);
        check_light(scene, &mesh)?;
        let height = match (&scene.bump, given) {
            (Some(_), Some(h)) => Some(h),
            (Some(b), None) => Some(HeightField::from_bump(b, &scene.dir)?),
            (None, _) => None,
        };
        let map_size = scene
            .bump
            .as_ref()
            .map(|b| b.map_size as f64)
            .unwrap_or(1.0);
        let raster = raster::rasterize(scene, &mesh, map_size);
        Ok(Staged {
            references: Default::default(),
            scene,
            geometry,
            mesh: Arc::new(mesh),
            height: height.map(Arc::new),
            raster: Arc::new(raster),
            maps: Default::default(),
        })
    }

    pub fn scene(&self) -> &'a Scene {
        self.scene
    }

    /// Whether `p` was prepared by this `Staged` (the same scene and raster), so that its
    /// maps are among the ones this `Staged` keeps alive.
    pub fn prepared_here(&self, p: &Prepared) -> bool {
        std::ptr::eq(p.scene, self.scene) && Arc::ptr_eq(&p.raster, &self.raster)
    }

    /// How many frame references [`Staged::metrics`] keeps.
    pub fn references_kept(&self) -> usize {
        self.references
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .len()
    }

    /// The scene prepared for `cfg`: its fit to the config checked, its maps built for the
    /// config's gradient range (or reused), its exponent read in the config's format.
    pub fn prepare<'c>(&self, cfg: &'c Resolved) -> Result<Prepared<'c>, SceneError>
    where
        'a: 'c,
    {
        let scene = self.scene;
        if let Some(b) = &scene.bump {
            if filter_rank(cfg.texture.filter) < b.filter {
                return Err(SceneError::Filter {
                    scene: scene.name.clone(),
                    config: cfg.name.clone(),
                    need: b.filter,
                    has: cfg.texture.filter,
                });
            }
        }
        let exponent = raster::exponent_input(cfg, scene.material.exponent)?;
        let maps = match (&scene.bump, &self.height) {
            (Some(b), Some(h)) => {
                let gmax = cfg
                    .classic
                    .as_ref()
                    .map(|c| c.gradient.max_value())
                    .unwrap_or(1.0);
                let mut built = self.maps.lock().unwrap_or_else(|e| e.into_inner());
                let m = match built.iter().find(|(k, _)| *k == gmax.to_bits()) {
                    Some((_, m)) => m.clone(),
                    None => {
                        let m = Arc::new(maps::build(&self.geometry, h, b, gmax));
                        built.push((gmax.to_bits(), m.clone()));
                        m
                    }
                };
                Some(m)
            }
            _ => None,
        };
        Ok(Prepared {
            scene,
            cfg,
            mesh: self.mesh.clone(),
            maps,
            height: self.height.clone(),
            raster: self.raster.clone(),
            exponent,
        })
    }
}

/// A point light on the surface has no direction there (L = 0): refuse the scene.
fn check_light(scene: &Scene, mesh: &surface::Mesh) -> Result<(), SceneError> {
    if scene.light.kind != crate::format::LightKind::Point {
        return Ok(());
    }
    let (lo, hi) = mesh.frames.iter().fold(
        (glam::DVec3::splat(f64::MAX), glam::DVec3::splat(f64::MIN)),
        |(lo, hi), f| (lo.min(f.p), hi.max(f.p)),
    );
    let tol = 1e-6 * (hi - lo).length().max(1e-9);
    for frame in 0..scene.image.frames {
        let l = raster::light_position(scene, frame);
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|i| mesh.frames[i].p);
            let d = surface::point_triangle_distance(l, a, b, c);
            if d <= tol {
                return Err(scene
                    .invalid(
                        "light.position",
                        format!(
                            "the point light lies on the surface at frame {frame} (at [{:.3}, {:.3}, {:.3}], \
                             {d:.1e} from it), where the light direction is undefined; move it off the surface",
                            l.x, l.y, l.z
                        ),
                    ));
            }
        }
    }
    Ok(())
}

/// A prepared scene: geometry, maps and raster, shared by every unit and frame.
///
/// The heavy parts are shared (`Arc`) with the [`Staged`] scene they came from, so a search
/// that renders one scene under many configs (`fit`) builds them once.
pub struct Prepared<'a> {
    pub scene: &'a Scene,
    pub cfg: &'a Resolved,
    pub mesh: Arc<Mesh>,
    pub maps: Option<Arc<Maps>>,
    pub height: Option<Arc<HeightField>>,
    pub raster: Arc<Raster>,
    pub exponent: Option<f64>,
}

fn filter_rank(f: Filter) -> FilterNeed {
    match f {
        Filter::Nearest => FilterNeed::Nearest,
        Filter::Bilinear => FilterNeed::Bilinear,
        Filter::Trilinear => FilterNeed::Trilinear,
    }
}
