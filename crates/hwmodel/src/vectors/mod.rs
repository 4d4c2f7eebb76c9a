//! Test vectors: random fragments and the extremes set, their bit-true outputs, the hex
//! files the Verilog testbench reads with `$readmemh`, and the error summary against the
//! f64 reference.
//!
//! File format (one vector per line, `$readmemh`-compatible):
//! * `inputs.hex`: all input ports of one vector concatenated as in Verilog's `{a, b, c}`,
//!   the first port in the most significant bits; each field is the port's raw two's
//!   complement code in its width. Written as hex digits, zero-padded to the full width.
//! * `expected.hex`: the output ports `r`, `g`, `b` concatenated the same way.
//! * `layout.json`: the ports in order with width, signedness, fraction bits and the bit
//!   offset of each field's LSB; the unit, config name and hash; the extremes' labels.
//! * `summary.json`: the error against the f64 reference per channel.

use crate::config::{Resolved, SpecularMethod, TexelForm};
use crate::datapath::Eval;
use crate::fixed::{Format, Overflow, Quant};
use crate::reference;
use crate::units::{shade, FragmentInputs, Ports, Unit};
use crate::Error;
use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

pub use crate::blocks::{Fetch, Level};

mod extremes;
pub use extremes::{extremes, Extreme};

/// A unit ready to evaluate: config, port list and a reusable evaluator.
#[derive(Clone)]
pub struct Model<'a> {
    pub cfg: &'a Resolved,
    pub unit: Unit,
    pub ports: Ports,
    eval: Eval,
    /// Each input port's quantizer, resolved once.
    quantizers: Vec<crate::fixed::RealQuantizer>,
    /// `texel = "filtered"`: the texture unit in front of the unit's ports.
    texture: Option<TextureUnit>,
}

/// The texture unit of a `texel = "filtered"` config: it quantizes the raw-form stimulus
/// (texels and blend fractions, at their own formats) and runs the unit's own texture
/// filter on it, so the filtered port carries exactly what the `raw` unit's filter
/// computes inside, and both forms give the same output codes.
#[derive(Clone)]
struct TextureUnit {
    /// The raw form's input ports' quantizers.
    quantizers: Vec<crate::fixed::RealQuantizer>,
}

fn real_quantizers(ports: &[(String, Format)]) -> Vec<crate::fixed::RealQuantizer> {
    ports
        .iter()
        .map(|&(_, f)| crate::fixed::RealQuantizer::new(f, Quant::Rnd, Overflow::Sat))
        .collect()
}

impl<'a> Model<'a> {
    pub fn new(cfg: &'a Resolved, unit: Unit) -> Self {
        let ports = Ports::of(cfg, unit);
        let quantizers = real_quantizers(&ports.inputs);
        let texture = (cfg.texture.form == TexelForm::Filtered).then(|| {
            let mut p = crate::datapath::Probe::new();
            crate::units::read_inputs_as(&mut p, cfg, unit, TexelForm::Raw);
            TextureUnit {
                quantizers: real_quantizers(&p.inputs),
            }
        });
        Model {
            cfg,
            unit,
            ports,
            eval: Eval::new(),
            quantizers,
            texture,
        }
    }
    /// The inputs as the unit's ports take them. Stimulus is made in the raw form
    /// (texels and fractions); for a `texel = "filtered"` unit the texture unit filters
    /// them here, bit-true, and the filtered value takes their place (exactly
    /// representable, so it quantizes to the filter's own code).
    pub fn port_form<'i>(
        &self,
        ins: &'i FragmentInputs<f64>,
    ) -> std::borrow::Cow<'i, FragmentInputs<f64>> {
        let Some(tex) = &self.texture else {
            return std::borrow::Cow::Borrowed(ins);
        };
        if ins.normal_map.is_none() && ins.gradient.is_none() {
            return std::borrow::Cow::Borrowed(ins);
        }
        let mut raws = Vec::with_capacity(tex.quantizers.len());
        ins.each(|x| {
            raws.push(tex.quantizers[raws.len()].code(*x));
        });
        let mut eval = Eval::new();
        eval.load(&raws);
        let fx = crate::units::read_inputs_as(&mut eval, self.cfg, self.unit, TexelForm::Raw);
        let mut out = ins.clone();
        if fx.normal_map.is_some() {
            let n = crate::units::normal_map_filter(&mut eval, self.cfg, &fx);
            out.normal_map = None;
            out.filtered_normal = Some(n.map(|x| x.to_f64()));
        }
        if fx.gradient.is_some() {
            let g = crate::units::gradient_filter(&mut eval, self.cfg, &fx);
            out.gradient = None;
            out.filtered_gradient = Some(g.map(|x| x.to_f64()));
        }
        std::borrow::Cow::Owned(out)
    }
    /// The bit-true output codes for one vector of input codes.
    pub fn eval(&mut self, raws: &[i128]) -> [i128; 3] {
        self.eval.load(raws);
        shade(&mut self.eval, self.cfg, self.unit);
        let o = self.eval.outputs();
        [o[0], o[1], o[2]]
    }
    /// The bit-true unit-length shading normal (the N normalizer's output) for one vector.
    pub fn eval_normal(&mut self, raws: &[i128]) -> [f64; 3] {
        self.eval.load(raws);
        let ins = crate::units::read_inputs(&mut self.eval, self.cfg, self.unit);
        let n = crate::units::shading_normal(&mut self.eval, self.cfg, self.unit, &ins);
        n.map(|x| x.to_f64())
    }
    /// Quantize real-valued inputs into codes, in port order (round to nearest, saturate).
    pub fn quantize(&self, ins: &FragmentInputs<f64>) -> Vec<i128> {
        let mut raws = Vec::with_capacity(self.ports.inputs.len());
        self.quantize_each(ins, |_, code| raws.push(code));
        raws
    }
    /// Input port `port`'s quantizer.
    pub fn quantizer(&self, port: usize) -> &crate::fixed::RealQuantizer {
        &self.quantizers[port]
    }
    /// [`Model::quantize`], handing each port's code to `put(port, code)` in port order,
    /// so a batch reading can take them straight into its columns.
    pub fn quantize_each(&self, ins: &FragmentInputs<f64>, mut put: impl FnMut(usize, i128)) {
        let ins = self.port_form(ins);
        let mut i = 0;
        ins.each(|x| {
            put(i, self.quantizers[i].code(*x));
            i += 1;
        });
        debug_assert_eq!(i, self.ports.inputs.len());
    }
}

// ---------------------------------------------------------------------------------------
// Fragment generation.

fn unit_vec(rng: &mut ChaCha8Rng) -> DVec3 {
    loop {
        let v = DVec3::new(
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
        );
        let l = v.length_squared();
        if l > 1e-4 && l <= 1.0 {
            return v / l.sqrt();
        }
    }
}

fn upper(rng: &mut ChaCha8Rng, min_z: f64) -> DVec3 {
    loop {
        let v = unit_vec(rng);
        if v.z >= min_z {
            return v;
        }
    }
}

fn near(rng: &mut ChaCha8Rng, base: DVec3, spread: f64, len: (f64, f64)) -> [f64; 3] {
    let v = (base + spread * unit_vec(rng)).normalize_or_zero();
    (v * rng.gen_range(len.0..=len.1)).to_array()
}

fn fetch<const C: usize>(
    rng: &mut ChaCha8Rng,
    like: &Fetch<f64, C>,
    mut texel: impl FnMut(&mut ChaCha8Rng) -> [f64; C],
) -> Fetch<f64, C> {
    Fetch {
        levels: like
            .levels
            .iter()
            .map(|lv| Level {
                texels: lv.texels.iter().map(|_| texel(rng)).collect(),
                fu: lv.fu.map(|_| rng.gen_range(0.0..1.0)),
                fv: lv.fv.map(|_| rng.gen_range(0.0..1.0)),
            })
            .collect(),
        lod: like.lod.map(|_| rng.gen_range(0.0..1.0)),
    }
}

/// The shape of a unit's inputs (which optional parts exist), with zeros.
/// Always in the raw form: stimulus carries texels and fractions, which the texture unit
/// of a `texel = "filtered"` config filters ([`Model::port_form`]).
pub fn zero_fragment(cfg: &Resolved, unit: Unit) -> FragmentInputs<f64> {
    let mut zeros = ZeroSource;
    crate::units::read_inputs_as(&mut zeros, cfg, unit, TexelForm::Raw)
}

struct ZeroSource;
impl crate::datapath::InputSource for ZeroSource {
    type Sig = f64;
    fn input(&mut self, _name: std::fmt::Arguments, _fmt: Format) -> f64 {
        0.0
    }
}

/// A random fragment as a scene would produce it: unit-ish vertex normals around a common
/// direction, light and half-way vectors mostly facing it, weights inside the triangle.
pub fn random_fragment(cfg: &Resolved, unit: Unit, rng: &mut ChaCha8Rng) -> FragmentInputs<f64> {
    let mut f = zero_fragment(cfg, unit);
    let mut w1: f64 = rng.gen_range(0.0..1.0);
    let mut w2: f64 = rng.gen_range(0.0..1.0);
    if w1 + w2 > 1.0 {
        (w1, w2) = (1.0 - w1, 1.0 - w2);
    }
    f.w1 = w1;
    f.w2 = w2;
    let nb = upper(rng, 0.0);
    f.n = std::array::from_fn(|_| near(rng, nb, 0.3, (0.6, 1.0)));
    let lb = if rng.gen_bool(0.85) {
        (nb + unit_vec(rng)).normalize_or_zero()
    } else {
        unit_vec(rng)
    };
    let lb = if lb == DVec3::ZERO { nb } else { lb };
    f.l = std::array::from_fn(|_| near(rng, lb, 0.1, (0.7, 1.0)));
    if f.h.is_some() {
        let view = upper(rng, 0.5);
        let hb = (lb + view).normalize_or_zero();
        let hb = if hb == DVec3::ZERO { nb } else { hb };
        f.h = Some(std::array::from_fn(|_| near(rng, hb, 0.05, (0.7, 1.0))));
    }
    f.ka = std::array::from_fn(|_| rng.gen_range(0.0..0.25));
    f.kd = std::array::from_fn(|_| rng.gen_range(0.2..0.9));
    if f.ks.is_some() {
        f.ks = Some(std::array::from_fn(|_| rng.gen_range(0.0..0.6)));
    }
    if let Some(sp) = &cfg.specular {
        f.exponent = Some(match sp.method {
            SpecularMethod::Squaring => rng.gen_range(0..=sp.max_exponent.trailing_zeros()) as f64,
            SpecularMethod::Logexp => {
                // Log-uniform over 1..=max, so high exponents are as common as low ones.
                let max = sp.max_exponent as f64;
                (rng.gen_range(0.0..=max.log2()))
                    .exp2()
                    .round()
                    .clamp(1.0, max)
            }
        });
    }
    if let Some(like) = &f.normal_map {
        f.bump = Some(rng.gen_bool(0.5) as u8 as f64);
        let axis = upper(rng, 0.3);
        f.normal_map = Some(fetch(rng, like, |r| near(r, axis, 0.15, (0.9, 1.0))));
    }
    if f.pu.is_some() {
        // Pu, Pv roughly in the tangent plane of N, unbounded in length.
        let t = nb.any_orthonormal_vector();
        let b = nb.cross(t);
        let ku: f64 = rng.gen_range(0.25..4.0);
        let kv: f64 = rng.gen_range(0.25..4.0);
        f.pu = Some(std::array::from_fn(|_| near(rng, t, 0.05, (ku * 0.95, ku))));
        f.pv = Some(std::array::from_fn(|_| near(rng, b, 0.05, (kv * 0.95, kv))));
        let like = f.gradient.clone().expect("classic has a gradient fetch");
        let g = rng.gen_range(0.0..0.5) / ku.max(kv);
        f.gradient = Some(fetch(rng, &like, |r| {
            [r.gen_range(-g..=g), r.gen_range(-g..=g)]
        }));
    }
    f
}

/// A reproducible random stream: vector `i` depends only on the seed and `i / CHUNK`.
pub const CHUNK: usize = 4096;

pub fn chunk_rng(seed: u64, chunk: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(chunk);
    r
}

/// Random vectors `[chunk·CHUNK, chunk·CHUNK + len)` for a seed.
pub fn random_chunk(model: &Model, seed: u64, chunk: u64, len: usize) -> Vec<Vec<i128>> {
    let mut rng = chunk_rng(seed, chunk);
    (0..len)
        .map(|_| model.quantize(&random_fragment(model.cfg, model.unit, &mut rng)))
        .collect()
}

// ---------------------------------------------------------------------------------------
// Hex packing.

/// Pack fields MSB-first (first field in the top bits) as zero-padded hex.
pub fn pack_hex(fields: impl IntoIterator<Item = (i128, u32)>, total_bits: u32, out: &mut String) {
    let words = (total_bits as usize).div_ceil(64);
    let mut acc = vec![0u64; words];
    let mut pos = total_bits;
    for (raw, w) in fields {
        pos -= w;
        put_bits(&mut acc, pos as usize, w, raw as u128);
    }
    const HEX: &[u8; 16] = b"0123456789abcdef";
    let digits = (total_bits as usize).div_ceil(4);
    out.reserve(digits);
    for d in (0..digits).rev() {
        let nib = (acc[d / 16] >> ((d % 16) * 4)) & 0xf;
        out.push(HEX[nib as usize] as char);
    }
}

/// The low `w` bits of `bits` into the bit string `acc` at `pos` (bit 0 = LSB of word 0),
/// a word at a time.
fn put_bits(acc: &mut [u64], pos: usize, w: u32, bits: u128) {
    let mut done = 0u32;
    while done < w {
        let p = pos + done as usize;
        let off = (p % 64) as u32;
        let take = (64 - off).min(w - done);
        let chunk = (bits >> done) as u64 & low_mask(take);
        acc[p / 64] |= chunk << off;
        done += take;
    }
}

/// `w` bits of the bit string `acc` from `pos`.
fn get_bits(acc: &[u64], pos: usize, w: u32) -> u128 {
    let (mut v, mut done) = (0u128, 0u32);
    while done < w {
        let p = pos + done as usize;
        let off = (p % 64) as u32;
        let take = (64 - off).min(w - done);
        v |= (((acc[p / 64] >> off) & low_mask(take)) as u128) << done;
        done += take;
    }
    v
}

fn low_mask(bits: u32) -> u64 {
    if bits >= 64 {
        u64::MAX
    } else {
        (1u64 << bits) - 1
    }
}

/// Unpack a line written by [`pack_hex`] into raw codes for the given formats.
pub fn unpack_hex(line: &str, fmts: &[Format]) -> Option<Vec<i128>> {
    let total: u32 = fmts.iter().map(|f| f.width()).sum();
    let line = line.trim().as_bytes();
    if line.len() != (total as usize).div_ceil(4) {
        return None;
    }
    let mut acc = vec![0u64; line.len().div_ceil(16)];
    for (d, &ch) in line.iter().rev().enumerate() {
        let v = (ch as char).to_digit(16)? as u64;
        acc[d / 16] |= v << ((d % 16) * 4);
    }
    let mut pos = total;
    let mut out = Vec::with_capacity(fmts.len());
    for f in fmts {
        pos -= f.width();
        let raw = get_bits(&acc, pos as usize, f.width()) as i128;
        out.push(crate::fixed::wrap(raw, *f));
    }
    Some(out)
}

// ---------------------------------------------------------------------------------------
// Error statistics against the reference.

#[derive(Debug, Clone, Default, Serialize)]
pub struct ChannelStats {
    pub max_err_lsb: u64,
    pub mean_err_lsb: f64,
    pub exact_pct: f64,
    #[serde(skip)]
    sum: u128,
    #[serde(skip)]
    exact: u64,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct Stats {
    pub vectors: u64,
    pub channels: [ChannelStats; 3],
    /// Largest error over all channels, in output LSBs.
    pub max_err_lsb: u64,
    pub exact_pct: f64,
}

impl Stats {
    pub fn add(&mut self, got: &[i128; 3], want: &[i128; 3]) {
        self.vectors += 1;
        for c in 0..3 {
            let e = (got[c] - want[c]).unsigned_abs() as u64;
            let ch = &mut self.channels[c];
            ch.max_err_lsb = ch.max_err_lsb.max(e);
            ch.sum += e as u128;
            ch.exact += (e == 0) as u64;
        }
    }
    pub fn merge(&mut self, o: &Stats) {
        self.vectors += o.vectors;
        for c in 0..3 {
            let (a, b) = (&mut self.channels[c], &o.channels[c]);
            a.max_err_lsb = a.max_err_lsb.max(b.max_err_lsb);
            a.sum += b.sum;
            a.exact += b.exact;
        }
    }
    /// Fill in the derived figures.
    pub fn finish(&mut self) {
        let n = self.vectors.max(1) as f64;
        let mut exact = 0;
        for ch in &mut self.channels {
            ch.mean_err_lsb = ch.sum as f64 / n;
            ch.exact_pct = 100.0 * ch.exact as f64 / n;
            exact += ch.exact;
        }
        self.max_err_lsb = self
            .channels
            .iter()
            .map(|c| c.max_err_lsb)
            .max()
            .unwrap_or(0);
        self.exact_pct = 100.0 * exact as f64 / (3.0 * n);
    }
}

/// The error of one extreme vector.
#[derive(Debug, Clone, Serialize)]
pub struct ExtremeResult {
    pub index: usize,
    pub label: String,
    pub got: [i128; 3],
    pub reference: [i128; 3],
    pub err_lsb: u64,
}

/// Evaluate a vector against the reference.
pub fn evaluate(model: &mut Model, raws: &[i128]) -> ([i128; 3], [i128; 3]) {
    let got = model.eval(raws);
    let want = reference::output_codes(model.cfg, &reference::shade(model.cfg, model.unit, raws));
    (got, want)
}

// ---------------------------------------------------------------------------------------
// Writing a vector set.

/// One port in `layout.json`.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct PortLayout {
    pub name: String,
    pub width: u32,
    pub signed: bool,
    pub frac: i32,
    /// Bit offset of the field's LSB within the line.
    pub lsb: u32,
}

/// `layout.json`: how to read `inputs.hex` and `expected.hex`.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct Layout {
    pub unit: String,
    pub config: String,
    pub config_hash: String,
    pub seed: u64,
    pub vectors: u64,
    pub extremes: u64,
    pub input_bits: u32,
    pub output_bits: u32,
    pub inputs: Vec<PortLayout>,
    pub outputs: Vec<PortLayout>,
    /// Labels of the extremes, which come first in the files.
    pub extreme_labels: Vec<String>,
}

impl Layout {
    pub fn new(model: &Model, seed: u64, vectors: u64, labels: Vec<String>) -> Layout {
        let place = |ports: &[(String, Format)]| {
            let total: u32 = ports.iter().map(|(_, f)| f.width()).sum();
            let mut pos = total;
            ports
                .iter()
                .map(|(name, f)| {
                    pos -= f.width();
                    PortLayout {
                        name: name.clone(),
                        width: f.width(),
                        signed: f.signed,
                        frac: f.frac(),
                        lsb: pos,
                    }
                })
                .collect::<Vec<_>>()
        };
        Layout {
            unit: model.unit.name().into(),
            config: model.cfg.name.clone(),
            config_hash: model.cfg.hash(),
            seed,
            vectors,
            extremes: labels.len() as u64,
            input_bits: model.ports.input_bits(),
            output_bits: model.ports.output_bits(),
            inputs: place(&model.ports.inputs),
            outputs: place(&model.ports.outputs),
            extreme_labels: labels,
        }
    }
}

/// `summary.json`: the error of the bit-true unit against the f64 reference.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub unit: String,
    pub config: String,
    pub config_hash: String,
    pub seed: u64,
    pub output_bits: u32,
    /// All vectors, extremes included.
    pub all: Stats,
    pub random: Stats,
    pub extremes: Stats,
    /// Each extreme with its error, so that an out-of-bound one is named.
    pub extreme_results: Vec<ExtremeResult>,
}

/// One chunk of random vectors with their bit-true outputs, and its error statistics.
/// One chunk of random vectors packed as the lines of `inputs.hex` and `expected.hex`,
/// its vector count, and its error statistics.
type EvaluatedChunk = (String, String, u64, Stats);

/// Generate, evaluate and write `count` random vectors after the extremes set, streaming
/// in chunks so memory stays flat for any count. `progress` is told how many vectors are
/// done. Vector `i` depends only on the config, unit, seed and `i`, not on thread count.
pub fn write_set(
    cfg: &Resolved,
    unit: Unit,
    count: u64,
    seed: u64,
    dir: &std::path::Path,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<(Layout, Summary), Error> {
    write_vectors(cfg, unit, Stream::Random { count, seed }, dir, progress)
}

/// What follows the extremes set in a vector file.
pub enum Stream<'a> {
    /// `count` seeded random fragments.
    Random { count: u64, seed: u64 },
    /// Given input codes, in order: for example a scene's fragments.
    Given(&'a [Vec<i128>]),
}

/// A reading that evaluates many fragments at once (the compiled netlist in rtlgen): one
/// per worker thread, made by the factory [`write_vectors_with`] is given.
pub trait BatchReading {
    /// The output codes of each row of input codes, in order.
    fn eval_batch(&mut self, rows: &[Vec<i128>]) -> Vec<[i128; 3]>;
}

impl BatchReading for Model<'_> {
    fn eval_batch(&mut self, rows: &[Vec<i128>]) -> Vec<[i128; 3]> {
        rows.iter().map(|r| self.eval(r)).collect()
    }
}

/// Makes one [`BatchReading`] per worker thread.
pub type ReadingFactory<'a> = dyn Fn() -> Box<dyn BatchReading + 'a> + Sync + 'a;

/// [`write_set`] for any [`Stream`], with the model as the reading.
pub fn write_vectors(
    cfg: &Resolved,
    unit: Unit,
    stream: Stream,
    dir: &std::path::Path,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<(Layout, Summary), Error> {
    write_vectors_with(cfg, unit, stream, dir, progress, &|| {
        Box::new(Model::new(cfg, unit))
    })
}

/// [`write_vectors`] with the expected outputs from another reading of the unit (which
/// must be bit-identical to the model: the caller checks it). The extremes always come
/// from the model itself.
pub fn write_vectors_with(
    cfg: &Resolved,
    unit: Unit,
    stream: Stream,
    dir: &std::path::Path,
    progress: &(dyn Fn(u64) + Sync),
    reading: &ReadingFactory,
) -> Result<(Layout, Summary), Error> {
    let (count, seed, given) = match stream {
        Stream::Random { count, seed } => (count, seed, None),
        Stream::Given(rows) => (rows.len() as u64, 0, Some(rows)),
    };
    use rayon::prelude::*;
    use std::io::Write;
    if !cfg.has(unit) {
        return Err(Error::UnitNotEnabled {
            unit,
            config: cfg.name.clone(),
        });
    }
    let io = |path: &std::path::Path| {
        let path = path.display().to_string();
        move |source| Error::Write {
            path,
            source: std::sync::Arc::new(source),
        }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let mut model = Model::new(cfg, unit);
    let ext = extremes(&model);
    let in_bits = model.ports.input_bits();
    let out_bits = model.ports.output_bits();
    let out_w: Vec<u32> = model.ports.outputs.iter().map(|(_, f)| f.width()).collect();
    let in_w: Vec<u32> = model.ports.inputs.iter().map(|(_, f)| f.width()).collect();

    let in_path = dir.join("inputs.hex");
    let exp_path = dir.join("expected.hex");
    let mut fin = crate::outfile::AtomicFile::create(&in_path).map_err(io(&in_path))?;
    let mut fexp = crate::outfile::AtomicFile::create(&exp_path).map_err(io(&exp_path))?;
    let mut line = String::new();
    let mut emit = |raws: &[i128],
                    got: &[i128; 3],
                    fin: &mut crate::outfile::AtomicFile,
                    fexp: &mut crate::outfile::AtomicFile| {
        line.clear();
        pack_hex(
            raws.iter().copied().zip(in_w.iter().copied()),
            in_bits,
            &mut line,
        );
        line.push('\n');
        fin.write_all(line.as_bytes())?;
        line.clear();
        pack_hex(
            got.iter().copied().zip(out_w.iter().copied()),
            out_bits,
            &mut line,
        );
        line.push('\n');
        fexp.write_all(line.as_bytes())
    };

    let mut ext_stats = Stats::default();
    let mut ext_results = Vec::new();
    for (i, e) in ext.iter().enumerate() {
        let (got, want) = evaluate(&mut model, &e.raws);
        ext_stats.add(&got, &want);
        ext_results.push(ExtremeResult {
            index: i,
            label: e.label.clone(),
            got,
            reference: want,
            err_lsb: (0..3)
                .map(|c| (got[c] - want[c]).unsigned_abs() as u64)
                .max()
                .unwrap_or(0),
        });
        emit(&e.raws, &got, &mut fin, &mut fexp).map_err(io(&in_path))?;
    }

    // Random vectors: batches of chunks evaluated in parallel, written in order.
    let mut rand_stats = Stats::default();
    let chunks = count.div_ceil(CHUNK as u64);
    let batch = (rayon::current_num_threads() as u64 * 4).max(1);
    let mut done = 0u64;
    let mut c0 = 0u64;
    while c0 < chunks {
        let c1 = (c0 + batch).min(chunks);
        let results: Vec<EvaluatedChunk> = (c0..c1)
            .into_par_iter()
            .map_init(
                || (Model::new(cfg, unit), reading()),
                |(m, r), c| {
                    let len = (count - c * CHUNK as u64).min(CHUNK as u64) as usize;
                    let mut st = Stats::default();
                    let raws = match given {
                        Some(g) => {
                            let at = (c * CHUNK as u64) as usize;
                            g[at..at + len].to_vec()
                        }
                        None => random_chunk(m, seed, c, len),
                    };
                    let got = r.eval_batch(&raws);
                    // Packed here, in parallel: the main thread only writes.
                    let (mut tin, mut texp) = (String::new(), String::new());
                    for (raws, got) in raws.iter().zip(&got) {
                        let want = reference::output_codes(cfg, &reference::shade(cfg, unit, raws));
                        st.add(got, &want);
                        pack_hex(
                            raws.iter().copied().zip(in_w.iter().copied()),
                            in_bits,
                            &mut tin,
                        );
                        tin.push('\n');
                        pack_hex(
                            got.iter().copied().zip(out_w.iter().copied()),
                            out_bits,
                            &mut texp,
                        );
                        texp.push('\n');
                    }
                    (tin, texp, raws.len() as u64, st)
                },
            )
            .collect();
        for (tin, texp, n, st) in results {
            fin.write_all(tin.as_bytes()).map_err(io(&in_path))?;
            fexp.write_all(texp.as_bytes()).map_err(io(&exp_path))?;
            done += n;
            rand_stats.merge(&st);
        }
        progress(done);
        c0 = c1;
    }
    let mut all = ext_stats.clone();
    all.merge(&rand_stats);
    for s in [&mut all, &mut rand_stats, &mut ext_stats] {
        s.finish();
    }
    let labels = ext.iter().map(|e| e.label.clone()).collect();
    let layout = Layout::new(&model, seed, ext.len() as u64 + count, labels);
    let summary = Summary {
        unit: unit.name().into(),
        config: cfg.name.clone(),
        config_hash: cfg.hash(),
        seed,
        output_bits: cfg.combine.out.fmt.width(),
        all,
        random: rand_stats,
        extremes: ext_stats,
        extreme_results: ext_results,
    };
    fin.commit().map_err(io(&in_path))?;
    fexp.commit().map_err(io(&exp_path))?;
    let lp = dir.join("layout.json");
    let json = serde_json::to_string_pretty(&layout).expect("layout serializes") + "\n";
    crate::outfile::write_atomic(&lp, json.as_bytes()).map_err(io(&lp))?;
    let sp = dir.join("summary.json");
    let json = serde_json::to_string_pretty(&summary).expect("summary serializes") + "\n";
    crate::outfile::write_atomic(&sp, json.as_bytes()).map_err(io(&sp))?;
    Ok((layout, summary))
}
