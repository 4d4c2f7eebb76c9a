//! The scene format: TOML, parsed with serde, unknown keys rejected, every error naming the
//! scene file, the key and its line.

use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Every error of the scene crate: reading and checking a scene, matching it to a config,
/// and writing its pictures.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("cannot read scene `{path}`")]
    Read {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("scene `{path}` is not UTF-8 text")]
    NotUtf8 { path: String },
    #[error("{path}: {message}")]
    Parse { path: String, message: String },
    #[error("{path}:{}: key `{key}`: {message}", line.map(|l| l.to_string()).unwrap_or_else(|| "?".into()))]
    Invalid {
        path: String,
        key: String,
        line: Option<usize>,
        message: String,
    },
    #[error("height map `{path}`: {reason}")]
    HeightMap { path: String, reason: String },
    #[error("cannot write `{path}`")]
    Write {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("the scene's specular exponent {n} is not a power of two, which the config's squaring specular power needs (use specular.method = \"logexp\", or a power-of-two exponent)")]
    NotPowerOfTwo { n: f64 },
    #[error(
        "the scene's specular exponent {n} exceeds the config's specular.max_exponent = {max}"
    )]
    ExponentTooLarge { n: f64, max: u32 },
    #[error("scene `{scene}` needs at least {need:?} texture filtering; config `{config}` has {has:?} (its [features] filter)")]
    Filter {
        scene: String,
        config: String,
        need: FilterNeed,
        has: hwmodel::config::Filter,
    },
    #[error("config `{0}` enables none of phong, proposed and classic")]
    NoUnits(String),
    #[error("cannot encode `{path}`: {reason}")]
    Encode { path: String, reason: String },
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// One line that says what the scene shows.
    #[serde(default)]
    pub description: String,
    pub image: ImageSpec,
    pub camera: Camera,
    pub surface: Surface,
    pub material: Material,
    pub light: Light,
    pub bump: Option<Bump>,
    /// Set by [`load`]: the scene file's directory, for relative height-map paths.
    #[serde(skip)]
    pub dir: PathBuf,
    #[serde(skip)]
    pub name: String,
    /// Where the scene was read from and its text, for messages that name a key's line.
    #[serde(skip)]
    pub path: String,
    #[serde(skip)]
    pub source: String,
}

impl Scene {
    /// An error on `key`, found after parsing (for example while preparing geometry).
    pub fn invalid(&self, key: &str, message: String) -> SceneError {
        SceneError::Invalid {
            path: self.path.clone(),
            key: key.into(),
            line: line_of(&self.source, key),
            message,
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImageSpec {
    pub width: u32,
    pub height: u32,
    /// Frames of a moving light (the light orbits by `light.orbit_deg` over them).
    #[serde(default = "one")]
    pub frames: u32,
}

fn one() -> u32 {
    1
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "lowercase")]
pub enum Projection {
    Perspective,
    Orthographic,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    pub projection: Projection,
    pub eye: [f64; 3],
    pub target: [f64; 3],
    #[serde(default = "up")]
    pub up: [f64; 3],
    /// Vertical field of view (perspective).
    #[serde(default = "fov")]
    pub fov_deg: f64,
    /// Height of the view volume (orthographic).
    #[serde(default = "two")]
    pub height: f64,
}

fn up() -> [f64; 3] {
    [0.0, 1.0, 0.0]
}
fn fov() -> f64 {
    40.0
}
fn two() -> f64 {
    2.0
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "lowercase")]
pub enum SurfaceKind {
    /// A rectangle `size[0]` × `size[1]` in the xy plane, facing +z.
    Plane,
    Sphere,
    Torus,
    /// A profile curve (r, z) revolved about the z axis.
    Revolution,
    /// A non-square curved patch: `size[0]` × `size[1]`, bent by `bend` along x.
    Patch,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Surface {
    pub kind: SurfaceKind,
    #[serde(default = "unit_size")]
    pub size: [f64; 2],
    #[serde(default = "one_f")]
    pub radius: f64,
    #[serde(default = "one_f")]
    pub major_radius: f64,
    #[serde(default = "minor")]
    pub minor_radius: f64,
    /// (r, z) points of the profile, for `revolution`.
    #[serde(default)]
    pub profile: Vec<[f64; 2]>,
    #[serde(default)]
    pub bend: f64,
    /// Quads along u and v.
    pub tessellation: [u32; 2],
    /// Rotation of the object about x, then y, in degrees.
    #[serde(default)]
    pub rotate_deg: [f64; 2],
}

fn unit_size() -> [f64; 2] {
    [2.0, 2.0]
}
fn one_f() -> f64 {
    1.0
}
fn minor() -> f64 {
    0.35
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    pub ka: [f64; 3],
    pub kd: [f64; 3],
    #[serde(default)]
    pub ks: [f64; 3],
    /// Specular exponent n (a power of two for the squaring method).
    #[serde(default = "exp")]
    pub exponent: f64,
}

fn exp() -> f64 {
    16.0
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "lowercase")]
pub enum LightKind {
    /// `direction` points from the surface towards the light.
    Directional,
    Point,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Light {
    pub kind: LightKind,
    #[serde(default)]
    pub direction: [f64; 3],
    #[serde(default)]
    pub position: [f64; 3],
    /// Total rotation about the camera's up axis over the frames.
    #[serde(default)]
    pub orbit_deg: f64,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "lowercase")]
pub enum HeightKind {
    Bricks,
    Dimples,
    Noise,
    Png,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "lowercase")]
pub enum MapKind {
    /// Eq. 9: needs the surface's Pu and Pv.
    General,
    /// Eq. 11: assumes |Pu| = |Pv| and Pu ⊥ Pv; depends on the height map alone.
    Square,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "lowercase")]
pub enum Space {
    Tangent,
    Object,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, PartialOrd)]
#[serde(rename_all = "lowercase")]
pub enum FilterNeed {
    Nearest,
    Bilinear,
    Trilinear,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bump {
    pub height: HeightKind,
    /// Greyscale PNG, relative to the scene file (for `height = "png"`).
    pub path: Option<String>,
    /// Bump height: world units per unit of the height field.
    pub k: f64,
    /// How often the height field repeats across the surface, along u and v.
    #[serde(default = "repeat")]
    pub repeat: [f64; 2],
    /// Normal-map size (texels along u and v, a power of two).
    #[serde(default = "map_size")]
    pub map_size: u32,
    #[serde(default = "general")]
    pub map: MapKind,
    #[serde(default = "tangent")]
    pub space: Space,
    /// The weakest texture filter this scene looks right with.
    #[serde(default = "bilinear")]
    pub filter: FilterNeed,
    /// Seed of procedural noise.
    #[serde(default)]
    pub seed: u64,
}

fn repeat() -> [f64; 2] {
    [1.0, 1.0]
}
fn map_size() -> u32 {
    256
}
fn general() -> MapKind {
    MapKind::General
}
fn tangent() -> Space {
    Space::Tangent
}
fn bilinear() -> FilterNeed {
    FilterNeed::Bilinear
}

/// Largest image side and map size accepted (a 4096² render is 16 M fragments).
pub const MAX_IMAGE: u32 = 4096;
pub const MAX_MAP: u32 = 4096;

fn line_of(text: &str, key: &str) -> Option<usize> {
    hwmodel::config::key_line(text, key)
}

/// Frames × pixels shaded without asking; past it a scene needs `allow_large`.
pub const MAX_FRAGMENTS: u64 = 1 << 24;

pub fn load(path: &Path) -> Result<Scene, SceneError> {
    load_with(path, false)
}

/// [`load`]; `allow_large` lifts the [`MAX_FRAGMENTS`] bound (the CLI's `--allow-large`).
pub fn load_with(path: &Path, allow_large: bool) -> Result<Scene, SceneError> {
    let shown = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| SceneError::Read {
        path: shown.clone(),
        source,
    })?;
    let text = String::from_utf8(bytes).map_err(|_| SceneError::NotUtf8 {
        path: shown.clone(),
    })?;
    let mut s = parse(&text, &shown)?;
    let pixels = s.image.width as u64 * s.image.height as u64 * s.image.frames as u64;
    if pixels > MAX_FRAGMENTS && !allow_large {
        // Each pixel of each frame keeps reference and bit-true colours per unit and an
        // error map: about 100 bytes with three units.
        return Err(SceneError::Invalid {
            path: shown,
            key: "image".into(),
            line: line_of(&text, "image"),
            message: format!(
                "{} x {} x {} frames = {:.1} M pixels to shade (about {:.1} GB of frame buffers); \
                 more than {} M needs --allow-large",
                s.image.width,
                s.image.height,
                s.image.frames,
                pixels as f64 / 1e6,
                pixels as f64 * 100.0 / 1e9,
                MAX_FRAGMENTS >> 20
            ),
        });
    }
    s.dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    s.path = shown;
    s.source = text;
    s.name = path
        .file_stem()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scene".into());
    Ok(s)
}

/// Parse and validate scene text; `path` is used in messages.
pub fn parse(text: &str, path: &str) -> Result<Scene, SceneError> {
    let s: Scene = toml::from_str(text).map_err(|e| SceneError::Parse {
        path: path.to_string(),
        message: e.to_string().trim_end().to_string(),
    })?;
    let bad = |key: &str, message: String| SceneError::Invalid {
        path: path.to_string(),
        key: key.to_string(),
        line: line_of(text, key),
        message,
    };
    let finite3 = |key: &str, v: &[f64]| {
        if v.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(bad(key, "every component must be a finite number".into()))
        }
    };
    for (k, w) in [
        ("image.width", s.image.width),
        ("image.height", s.image.height),
    ] {
        if w == 0 || w > MAX_IMAGE {
            return Err(bad(k, format!("{w} is outside 1..={MAX_IMAGE}")));
        }
    }
    if s.image.frames == 0 || s.image.frames > 360 {
        return Err(bad(
            "image.frames",
            format!("{} is outside 1..=360", s.image.frames),
        ));
    }
    let c = &s.camera;
    finite3("camera.eye", &c.eye)?;
    finite3("camera.target", &c.target)?;
    finite3("camera.up", &c.up)?;
    let view = glam::DVec3::from(c.target) - glam::DVec3::from(c.eye);
    if view.length() < 1e-9 {
        return Err(bad(
            "camera.target",
            "the camera's eye and target coincide".into(),
        ));
    }
    if view.cross(glam::DVec3::from(c.up)).length() < 1e-9 {
        return Err(bad(
            "camera.up",
            "the up vector is parallel to the view direction".into(),
        ));
    }
    if c.projection == Projection::Perspective && !(1.0..=170.0).contains(&c.fov_deg) {
        return Err(bad(
            "camera.fov_deg",
            format!("{} is outside 1..=170 degrees", c.fov_deg),
        ));
    }
    if c.projection == Projection::Orthographic && !(c.height > 0.0 && c.height.is_finite()) {
        return Err(bad("camera.height", "must be a positive number".into()));
    }
    let f = &s.surface;
    let [tu, tv] = f.tessellation;
    if !(1..=1024).contains(&tu) || !(1..=1024).contains(&tv) {
        return Err(bad(
            "surface.tessellation",
            format!("[{tu}, {tv}]: each must be in 1..=1024"),
        ));
    }
    let positive = |key: &str, x: f64| {
        if x > 0.0 && x.is_finite() {
            Ok(())
        } else {
            Err(bad(
                key,
                format!("{x} must be a positive number (zero gives a degenerate surface)"),
            ))
        }
    };
    match f.kind {
        SurfaceKind::Plane | SurfaceKind::Patch => {
            positive("surface.size", f.size[0])?;
            positive("surface.size", f.size[1])?;
        }
        SurfaceKind::Sphere => positive("surface.radius", f.radius)?,
        SurfaceKind::Torus => {
            positive("surface.major_radius", f.major_radius)?;
            positive("surface.minor_radius", f.minor_radius)?;
            if f.minor_radius >= f.major_radius {
                return Err(bad(
                    "surface.minor_radius",
                    "must be smaller than major_radius (a self-intersecting torus)".into(),
                ));
            }
        }
        SurfaceKind::Revolution => {
            if f.profile.len() < 2 {
                return Err(bad(
                    "surface.profile",
                    "needs at least two (r, z) points".into(),
                ));
            }
            if f.profile.iter().any(|p| {
                p[0].partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
                    || !p[1].is_finite()
                    || !p[0].is_finite()
            }) {
                return Err(bad(
                    "surface.profile",
                    "every radius must be positive (r = 0 has no normal)".into(),
                ));
            }
            if f.profile
                .windows(2)
                .any(|w| (w[0][0] - w[1][0]).hypot(w[0][1] - w[1][1]) < 1e-9)
            {
                return Err(bad(
                    "surface.profile",
                    "two consecutive points coincide (a zero-length segment)".into(),
                ));
            }
        }
    }
    let m = &s.material;
    for (k, v) in [
        ("material.ka", m.ka),
        ("material.kd", m.kd),
        ("material.ks", m.ks),
    ] {
        if v.iter().any(|x| !(0.0..=1.0).contains(x)) {
            return Err(bad(k, "each coefficient must be in 0..=1".into()));
        }
    }
    if !(m.exponent >= 1.0 && m.exponent <= 65536.0) {
        return Err(bad(
            "material.exponent",
            format!("{} is outside 1..=65536", m.exponent),
        ));
    }
    let l = &s.light;
    match l.kind {
        LightKind::Directional => {
            finite3("light.direction", &l.direction)?;
            if glam::DVec3::from(l.direction).length() < 1e-9 {
                return Err(bad(
                    "light.direction",
                    "a zero-length light direction".into(),
                ));
            }
        }
        LightKind::Point => finite3("light.position", &l.position)?,
    }
    if let Some(b) = &s.bump {
        if !(b.k.is_finite() && b.k >= 0.0 && b.k <= 10.0) {
            return Err(bad("bump.k", format!("{} is outside 0..=10", b.k)));
        }
        if !b.map_size.is_power_of_two() || !(4..=MAX_MAP).contains(&b.map_size) {
            return Err(bad(
                "bump.map_size",
                format!("{} must be a power of two in 4..={MAX_MAP}", b.map_size),
            ));
        }
        if b.repeat.iter().any(|r| !(*r > 0.0 && r.is_finite())) {
            return Err(bad("bump.repeat", "must be positive".into()));
        }
        match (b.height, &b.path) {
            (HeightKind::Png, None) => {
                return Err(bad(
                    "bump.height",
                    "height = \"png\" needs bump.path".into(),
                ))
            }
            (HeightKind::Png, Some(_)) => {}
            (_, Some(_)) => {
                return Err(bad(
                    "bump.path",
                    "a path is only read with height = \"png\"".into(),
                ))
            }
            _ => {}
        }
    }
    Ok(s)
}
