//! The TOML width config: parsing (unknown keys are errors), validation with the key and
//! line of every problem, and resolution into the per-block parameters the datapath reads.

use crate::datapath::{Probe, Quantizer, Table};
use crate::fixed::{Format, Overflow, Quant, MAX_CONFIG_WIDTH};
use crate::tables;
use crate::units::{self, Unit};
use crate::Error;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::Path;
use std::sync::Arc;

mod validate;
use validate::Validator;

/// Largest LUT address width accepted; larger tables are refused as unreasonable hardware.
/// Tables up to this many address bits are built without asking.
pub const MAX_LUT_BITS: u32 = 16;
/// The hard limit on a table's address bits, even with `allow_large`.
pub const HARD_LUT_BITS: u32 = 24;

/// Size limits on what a config may ask for. The defaults refuse tables past
/// [`MAX_LUT_BITS`] address bits; `allow_large` (the CLI's `--allow-large`) lifts that to
/// [`HARD_LUT_BITS`].
#[derive(Debug, Clone, Copy, Default)]
pub struct Limits {
    pub allow_large: bool,
}

/// A format as written in the config: `{ width = 12, frac = 10 }`, optionally with its own
/// `quant` and `overflow`. Signedness follows from the node's role.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FormatSpec {
    pub width: i64,
    pub frac: i64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quant: Option<Quant>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub overflow: Option<Overflow>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Defaults {
    pub quant: Quant,
    pub overflow: Overflow,
}

impl Default for Defaults {
    fn default() -> Self {
        Defaults {
            quant: Quant::Rnd,
            overflow: Overflow::Sat,
        }
    }
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct UnitsCfg {
    #[serde(default)]
    pub phong: bool,
    #[serde(default)]
    pub proposed: bool,
    #[serde(default)]
    pub classic: bool,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq, Hash)]
#[serde(rename_all = "lowercase")]
pub enum Filter {
    Nearest,
    Bilinear,
    Trilinear,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FeaturesCfg {
    /// Build the H path and the specular power block.
    pub specular: bool,
    /// Texture filter for normal-map (and gradient) texels.
    pub filter: Filter,
    /// What the texture unit hands the shading unit: `raw` texels and blend fractions,
    /// filtered inside the unit (the default), or the `filtered` value, as the paper's
    /// architecture shares the texture unit's filter with colour texturing.
    #[serde(default)]
    pub texel: TexelForm,
}

/// `[features] texel`: where the normal-map (and gradient) filter runs.
#[derive(Debug, Clone, Copy, Default, Deserialize, Serialize, PartialEq, Eq, Hash)]
#[serde(rename_all = "lowercase")]
pub enum TexelForm {
    /// Texels and blend fractions are ports; the unit holds the texture filter.
    #[default]
    Raw,
    /// The texture unit filters; the unit's port is the filtered value, in the format
    /// the unit's own filter would have given it.
    Filtered,
}

impl TexelForm {
    pub fn name(self) -> &'static str {
        match self {
            TexelForm::Raw => "raw",
            TexelForm::Filtered => "filtered",
        }
    }
    pub fn is_raw(&self) -> bool {
        *self == TexelForm::Raw
    }
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct InterpolatorCfg {
    /// Barycentric weight fraction bits; weights are u(weight_bits+1, weight_bits) so 1.0 fits.
    pub weight_bits: i64,
    /// Per-vertex N, L, H components (signed).
    pub vertex: FormatSpec,
    /// Interpolated N, L, H components (signed); also the normal mux's format.
    pub output: FormatSpec,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TextureCfg {
    /// Stored normal-map texel components (signed).
    pub texel: FormatSpec,
    /// Fraction bits of the bilinear and trilinear blend weights.
    pub blend_bits: i64,
    /// Format of each filter stage's result (signed).
    pub filtered: FormatSpec,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq, Hash)]
#[serde(rename_all = "lowercase")]
pub enum RsqrtMethod {
    /// LUT seed refined by Newton-Raphson steps.
    Newton,
    /// Piecewise-linear interpolation between LUT entries.
    Linear,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct NormalizerCfg {
    pub method: RsqrtMethod,
    /// LUT address bits taken from the range-reduced |v|².
    pub lut_bits: i64,
    #[serde(default)]
    pub newton_steps: i64,
    /// Bits below the address used to interpolate (linear method).
    #[serde(default)]
    pub interp_bits: i64,
    /// rsqrt seed and Newton working format (unsigned, at least 2 integer bits).
    pub rsqrt: FormatSpec,
    /// Normalized vector components (signed).
    pub output: FormatSpec,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DotCfg {
    /// Clamped dot products N·L, N·H (unsigned, at least one integer bit so 1.0 fits).
    pub format: FormatSpec,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq, Hash)]
#[serde(rename_all = "lowercase")]
pub enum SpecularMethod {
    /// x^(2^k) by k repeated squarings, k chosen per fragment.
    Squaring,
    /// exp2(n · log2 x) with piecewise-linear tables, any integer n.
    Logexp,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SpecularCfg {
    pub method: SpecularMethod,
    pub max_exponent: i64,
    /// log/exp LUT address bits (logexp).
    #[serde(default)]
    pub lut_bits: i64,
    /// Bits below the address used to interpolate (logexp).
    #[serde(default)]
    pub interp_bits: i64,
    /// -log2(x) and n·(-log2 x) format (unsigned; logexp).
    #[serde(default)]
    pub log: Option<FormatSpec>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CombineCfg {
    /// ka, kd, ks per colour channel (unsigned).
    pub coef: FormatSpec,
    /// Output colour bits per channel.
    pub output_bits: i64,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ClassicCfg {
    /// Per-vertex Pu, Pv components (signed, wide: they are unbounded).
    pub tangent_vertex: FormatSpec,
    /// Interpolated Pu, Pv.
    pub tangent: FormatSpec,
    /// Stored gradient texels Fu, Fv (signed).
    pub gradient: FormatSpec,
    /// Filtered Fu, Fv.
    pub gradient_filtered: FormatSpec,
    /// N × Pv and Pu × N.
    pub cross: FormatSpec,
    /// N + Fu(N × Pv) + Fv(Pu × N), the perturbed normal's normalizer input.
    pub perturbed: FormatSpec,
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PipelineCfg {
    /// Register stages inserted by rtlgen (0: combinational).
    #[serde(default)]
    pub stages: Option<i64>,
    /// A clock target in the cell library's delay unit (ps): rtlgen places registers,
    /// inside blocks too, so that no stage's path (clock-to-Q included) is longer.
    #[serde(default)]
    pub clock_ps: Option<i64>,
    /// Where registers go once the stage count is known: `min_registers` (the fewest
    /// register bits at the same latency and clock, the default) or `asap` (every op as
    /// early as its operands and the clock allow).
    #[serde(default)]
    pub schedule: Option<PipelineSchedule>,
}

/// `[pipeline] schedule`: how registers are placed.
#[derive(Debug, Clone, Copy, Default, Deserialize, Serialize, PartialEq, Eq, Hash)]
#[serde(rename_all = "snake_case")]
pub enum PipelineSchedule {
    /// The fewest register bits (each value's width times the stages it is held) at the
    /// latency and clock ASAP needs, solved exactly as a linear program.
    #[default]
    MinRegisters,
    /// Every op in the earliest stage its operands and the clock budget allow.
    Asap,
}

impl PipelineSchedule {
    pub fn name(self) -> &'static str {
        match self {
            PipelineSchedule::MinRegisters => "min_registers",
            PipelineSchedule::Asap => "asap",
        }
    }
}

/// The config file as written.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    #[serde(default)]
    pub defaults: Defaults,
    pub units: UnitsCfg,
    pub features: FeaturesCfg,
    pub interpolator: InterpolatorCfg,
    pub texture: TextureCfg,
    pub normalizer: NormalizerCfg,
    pub dot: DotCfg,
    #[serde(default)]
    pub specular: Option<SpecularCfg>,
    pub combine: CombineCfg,
    #[serde(default)]
    pub classic: Option<ClassicCfg>,
    #[serde(default)]
    pub pipeline: PipelineCfg,
}

// ---------------------------------------------------------------------------------------
// Resolved parameters, as the blocks read them.

#[derive(Debug, Clone, Serialize)]
pub struct InterpParams {
    pub weight: Format,
    pub vertex: Format,
    pub out: Quantizer,
}

#[derive(Debug, Clone, Serialize)]
pub struct TextureParams {
    pub filter: Filter,
    /// Raw texels (the default, absent from the hash) or the filtered value as the port.
    #[serde(skip_serializing_if = "TexelForm::is_raw")]
    pub form: TexelForm,
    pub texel: Format,
    pub blend: Format,
    pub filtered: Quantizer,
}

#[derive(Debug, Clone, Serialize)]
pub struct NormalizerParams {
    pub method: RsqrtMethod,
    pub lut_bits: u32,
    pub newton_steps: u32,
    pub interp_bits: u32,
    pub rsqrt: Quantizer,
    pub out: Quantizer,
    /// Newton: the seed table. Linear: the base table.
    #[serde(skip)]
    pub table: Arc<Table>,
    /// Linear: the per-segment drop table.
    #[serde(skip)]
    pub slope: Option<Arc<Table>>,
}

#[derive(Debug, Clone, Serialize)]
pub struct SpecularParams {
    pub method: SpecularMethod,
    pub max_exponent: u32,
    /// Format of the per-fragment exponent input (k for squaring, n for logexp).
    pub exponent: Format,
    pub lut_bits: u32,
    pub interp_bits: u32,
    pub log: Quantizer,
    #[serde(skip)]
    pub log_tables: Option<(Arc<Table>, Arc<Table>)>,
    #[serde(skip)]
    pub exp_tables: Option<(Arc<Table>, Arc<Table>)>,
}

#[derive(Debug, Clone, Serialize)]
pub struct CombineParams {
    pub coef: Format,
    pub out: Quantizer,
}

#[derive(Debug, Clone, Serialize)]
pub struct ClassicParams {
    pub tangent_vertex: Format,
    pub tangent: Quantizer,
    pub gradient: Format,
    pub gradient_filtered: Quantizer,
    pub cross: Quantizer,
    pub perturbed: Quantizer,
}

/// A validated config: every block's parameters, with the tables built.
#[derive(Debug, Clone, Serialize)]
pub struct Resolved {
    /// The file stem, e.g. `default`.
    pub name: String,
    pub units: Vec<Unit>,
    pub specular: Option<SpecularParams>,
    pub interp: InterpParams,
    pub texture: TextureParams,
    pub normalizer: NormalizerParams,
    pub dot: Quantizer,
    pub combine: CombineParams,
    pub classic: Option<ClassicParams>,
    /// `[pipeline] stages`, when given.
    pub pipeline_stages: Option<u32>,
    /// `[pipeline] clock_ps`, when given.
    pub pipeline_clock_ps: Option<u32>,
    /// `[pipeline] schedule` (its default filled in) when the unit is pipelined at all;
    /// absent from a combinational config, whose hash it does not change.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pipeline_schedule: Option<PipelineSchedule>,
}

impl Resolved {
    /// A stable hash of everything that determines the hardware (not the file's comments).
    pub fn hash(&self) -> String {
        let mut canon = self.clone();
        canon.name = String::new();
        let json = serde_json::to_string(&canon).expect("resolved config serializes");
        let digest = Sha256::digest(json.as_bytes());
        digest.iter().take(8).map(|b| format!("{b:02x}")).collect()
    }
    pub fn has(&self, unit: Unit) -> bool {
        self.units.contains(&unit)
    }

    /// The format a `{ width, frac }` knob resolved to, if this config has it.
    pub fn format_of(&self, key: &str) -> Option<Format> {
        let c = self.classic.as_ref();
        Some(match key {
            "interpolator.vertex" => self.interp.vertex,
            "interpolator.output" => self.interp.out.fmt,
            "texture.texel" => self.texture.texel,
            "texture.filtered" => self.texture.filtered.fmt,
            "normalizer.rsqrt" => self.normalizer.rsqrt.fmt,
            "normalizer.output" => self.normalizer.out.fmt,
            DOT_FORMAT => self.dot.fmt,
            "combine.coef" => self.combine.coef,
            "specular.log" => {
                let s = self.specular.as_ref()?;
                s.log_tables.as_ref()?;
                s.log.fmt
            }
            "classic.tangent_vertex" => c?.tangent_vertex,
            "classic.tangent" => c?.tangent.fmt,
            "classic.gradient" => c?.gradient,
            "classic.gradient_filtered" => c?.gradient_filtered.fmt,
            "classic.cross" => c?.cross.fmt,
            "classic.perturbed" => c?.perturbed.fmt,
            _ => return None,
        })
    }

    /// Every `{ width, frac }` knob of the config with the format it resolved to. The
    /// combine output is not a knob: it is the display's format.
    pub fn format_keys(&self) -> Vec<FormatKey> {
        KNOBS
            .iter()
            .filter_map(|k| {
                let requantized = match k.kind {
                    KnobKind::Requantized => true,
                    KnobKind::Input => false,
                    KnobKind::Count { .. } => return None,
                };
                Some(FormatKey {
                    key: k.key,
                    fmt: self.format_of(k.key)?,
                    requantized,
                })
            })
            .collect()
    }
}

/// One format key of a config: see `Resolved::format_keys`.
#[derive(Debug, Clone, Copy)]
pub struct FormatKey {
    pub key: &'static str,
    pub fmt: Format,
    /// The datapath requantizes into it (else it is the format of input ports).
    pub requantized: bool,
}

// ---------------------------------------------------------------------------------------
// The knobs: the config keys that size the hardware.

/// The dot-product format's key; repeated squaring and the log/exp path requantize to it
/// inside `specular_power` too.
pub const DOT_FORMAT: &str = "dot.format";

/// What kind of choice a knob is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KnobKind {
    /// A `{ width, frac }` format the datapath requantizes into. Its requantizations carry
    /// the key into the netlist (`Quantizer::key`), and so do tables that hold its values.
    Requantized,
    /// A `{ width, frac }` format of input ports; the ports carry the key
    /// (`InputSource::keyed_input`).
    Input,
    /// A count: table address bits, Newton steps, weight or blend bits. `floor` is the
    /// least it may be narrowed to; `widen` the step that buys accuracy (None: a bit step
    /// like a format's).
    Count { floor: i64, widen: Option<i64> },
}

/// One knob: a config key that sizes the hardware, the units that have it, and its kind.
/// [`KNOBS`] is the one list `fit` narrows, `attribute` widens, and range measurement
/// reads the netlist by.
#[derive(Debug, Clone, Copy)]
pub struct Knob {
    pub key: &'static str,
    pub kind: KnobKind,
    pub units: &'static [Unit],
}

impl Knob {
    pub fn is_format(&self) -> bool {
        !matches!(self.kind, KnobKind::Count { .. })
    }
    pub fn applies(&self, unit: Unit) -> bool {
        self.units.contains(&unit)
    }
}

const ALL: &[Unit] = &[Unit::Phong, Unit::Proposed, Unit::Classic];
const TEXTURED: &[Unit] = &[Unit::Proposed, Unit::Classic];
const PROPOSED: &[Unit] = &[Unit::Proposed];
const CLASSIC: &[Unit] = &[Unit::Classic];

const fn knob(key: &'static str, kind: KnobKind, units: &'static [Unit]) -> Knob {
    Knob { key, kind, units }
}
const fn count(floor: i64, widen: Option<i64>) -> KnobKind {
    KnobKind::Count { floor, widen }
}

/// Every knob, in config-file order.
pub const KNOBS: &[Knob] = &[
    knob("interpolator.weight_bits", count(1, None), ALL),
    knob("interpolator.vertex", KnobKind::Input, ALL),
    knob("interpolator.output", KnobKind::Requantized, ALL),
    knob("texture.texel", KnobKind::Input, PROPOSED),
    knob("texture.blend_bits", count(1, None), TEXTURED),
    knob("texture.filtered", KnobKind::Requantized, PROPOSED),
    knob("normalizer.lut_bits", count(2, Some(2)), ALL),
    knob("normalizer.newton_steps", count(0, Some(1)), ALL),
    knob("normalizer.interp_bits", count(1, Some(2)), ALL),
    knob("normalizer.rsqrt", KnobKind::Requantized, ALL),
    knob("normalizer.output", KnobKind::Requantized, ALL),
    knob(DOT_FORMAT, KnobKind::Requantized, ALL),
    knob("specular.lut_bits", count(1, Some(2)), ALL),
    knob("specular.interp_bits", count(1, Some(2)), ALL),
    knob("specular.log", KnobKind::Requantized, ALL),
    knob("combine.coef", KnobKind::Input, ALL),
    knob("classic.tangent_vertex", KnobKind::Input, CLASSIC),
    knob("classic.tangent", KnobKind::Requantized, CLASSIC),
    knob("classic.gradient", KnobKind::Input, CLASSIC),
    knob("classic.gradient_filtered", KnobKind::Requantized, CLASSIC),
    knob("classic.cross", KnobKind::Requantized, CLASSIC),
    knob("classic.perturbed", KnobKind::Requantized, CLASSIC),
];

/// The knob of this key.
pub fn knob_of(key: &str) -> Option<&'static Knob> {
    KNOBS.iter().find(|k| k.key == key)
}

// ---------------------------------------------------------------------------------------
// Loading and validation.

pub fn load(path: &Path) -> Result<Resolved, Error> {
    load_with(path, Limits::default())
}

/// The configs shipped in `configs/`, built into the binary. A config argument that names
/// no file but one of these loads its built-in text, so an installed `bumpmux` needs no
/// source tree: `bumpmux gen default`, `bumpmux fit --base wide`.
pub const BUILT_IN: &[(&str, &str)] = &[
    ("default", include_str!("../../../../configs/default.toml")),
    ("wide", include_str!("../../../../configs/wide.toml")),
    ("minimal", include_str!("../../../../configs/minimal.toml")),
    (
        "pipelined",
        include_str!("../../../../configs/pipelined.toml"),
    ),
    ("texel8", include_str!("../../../../configs/texel8.toml")),
];

/// The built-in config of this name.
pub fn built_in(name: &str) -> Option<&'static str> {
    BUILT_IN.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// A config's source: its text, how messages show it, and the config's name.
#[derive(Debug, Clone)]
pub struct Source {
    pub text: String,
    pub shown: String,
    pub name: String,
}

/// Read a config: the file at `path`, or, when no such file exists and `path` is one of
/// [`BUILT_IN`]'s names, that built-in config.
pub fn read_source(path: &Path) -> Result<Source, Error> {
    let shown = path.display().to_string();
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    if !path.exists() {
        if let Some(text) = path.to_str().and_then(built_in) {
            return Ok(Source {
                text: text.to_string(),
                shown: format!("built-in config `{shown}`"),
                name,
            });
        }
    }
    let bytes = std::fs::read(path).map_err(|source| Error::Read {
        path: shown.clone(),
        source: source.into(),
    })?;
    let text = String::from_utf8(bytes).map_err(|_| Error::NotUtf8 {
        path: shown.clone(),
    })?;
    Ok(Source { text, shown, name })
}

/// [`load`] under explicit size limits.
pub fn load_with(path: &Path, limits: Limits) -> Result<Resolved, Error> {
    let s = read_source(path)?;
    parse_with(&s.text, &s.shown, &s.name, limits)
}

/// Parse and validate config text. `path` is used in messages, `name` names the config.
pub fn parse(text: &str, path: &str, name: &str) -> Result<Resolved, Error> {
    parse_with(text, path, name, Limits::default())
}

/// [`parse`] under explicit size limits.
pub fn parse_with(text: &str, path: &str, name: &str, limits: Limits) -> Result<Resolved, Error> {
    if text.trim().is_empty() {
        return Err(Error::Parse {
            path: path.into(),
            message:
                "the file is empty; a config needs [units], [features], [interpolator], [texture], \
                      [normalizer], [dot] and [combine]"
                    .into(),
        });
    }
    let cfg: Config = toml::from_str(text).map_err(|e| Error::Parse {
        path: path.into(),
        message: e.to_string().trim_end().to_string(),
    })?;
    let v = Validator { text, path, limits };
    v.resolve(&cfg, name)
}

/// The 1-based line on which a dotted key (`normalizer.lut_bits`) is written, found from
/// the parsed document's spans. Falls back to the nearest enclosing key that exists.
pub fn key_line(text: &str, dotted: &str) -> Option<usize> {
    let doc = toml_edit::ImDocument::parse(text.to_string()).ok()?;
    let mut best: Option<usize> = None;
    let mut table: &dyn toml_edit::TableLike = doc.as_table();
    for part in dotted.split('.') {
        let Some((key, item)) = table.get_key_value(part) else {
            break;
        };
        if let Some(span) = key.span().or_else(|| item.span()) {
            best = Some(span.start);
        }
        match item.as_table_like() {
            Some(t) => table = t,
            None => break,
        }
    }
    best.map(|off| text[..off].matches('\n').count() + 1)
}
