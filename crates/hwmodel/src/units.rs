//! The three units, composed from the blocks: `phong`, `proposed` (phong plus the normal
//! mux and the normal-map texel path) and `classic` (phong plus Blinn's perturbation).
//!
//! [`read_inputs`] is the one place that defines a unit's ports and their order;
//! [`FragmentInputs::each`] walks the same fields in the same order (a test checks it).

use crate::blocks::{self, Fetch, Level};
use crate::config::{Filter, Resolved, TexelForm};
use crate::datapath::{Datapath, InputSource};
use crate::fixed::Format;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Unit {
    Phong,
    Proposed,
    Classic,
}

impl Unit {
    pub const ALL: [Unit; 3] = [Unit::Phong, Unit::Proposed, Unit::Classic];
    pub fn name(self) -> &'static str {
        match self {
            Unit::Phong => "phong",
            Unit::Proposed => "proposed",
            Unit::Classic => "classic",
        }
    }
    pub fn parse(s: &str) -> Option<Unit> {
        Unit::ALL.into_iter().find(|u| u.name() == s)
    }
}

impl std::str::FromStr for Unit {
    type Err = String;
    fn from_str(s: &str) -> Result<Unit, String> {
        Unit::parse(s)
            .ok_or_else(|| format!("unknown unit `{s}`; expected phong, proposed or classic"))
    }
}

impl std::fmt::Display for Unit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

pub type Tri<T> = [[T; 3]; 3];

/// Everything one fragment feeds a unit. Optional parts exist only for the units and
/// features that use them.
#[derive(Debug, Clone, PartialEq)]
pub struct FragmentInputs<T> {
    pub w1: T,
    pub w2: T,
    /// Vertex normals, light and half-way vectors (tangent space for `proposed`).
    pub n: Tri<T>,
    pub l: Tri<T>,
    pub h: Option<Tri<T>>,
    pub ka: [T; 3],
    pub kd: [T; 3],
    pub ks: Option<[T; 3]>,
    /// Specular exponent: k with n = 2^k (squaring) or n itself (logexp).
    pub exponent: Option<T>,
    /// `proposed`: the mode bit and the normal-map fetch (`texel = "raw"`), or the
    /// texture unit's filtered normal in its place (`texel = "filtered"`).
    pub bump: Option<T>,
    pub normal_map: Option<Fetch<T, 3>>,
    pub filtered_normal: Option<[T; 3]>,
    /// `classic`: vertex surface derivatives and the gradient (Fu, Fv) fetch, or the
    /// filtered gradient in its place.
    pub pu: Option<Tri<T>>,
    pub pv: Option<Tri<T>>,
    pub gradient: Option<Fetch<T, 2>>,
    pub filtered_gradient: Option<[T; 2]>,
}

const AXES: [&str; 3] = ["x", "y", "z"];
const RGB: [&str; 3] = ["r", "g", "b"];
const CORNERS: [&str; 4] = ["00", "10", "01", "11"];

fn tri<S: InputSource>(src: &mut S, name: &str, fmt: Format, key: &'static str) -> Tri<S::Sig> {
    std::array::from_fn(|v| {
        std::array::from_fn(|c| src.keyed_input(format_args!("{name}{v}_{}", AXES[c]), fmt, key))
    })
}

fn rgb<S: InputSource>(src: &mut S, name: &str, fmt: Format, key: &'static str) -> [S::Sig; 3] {
    std::array::from_fn(|c| src.keyed_input(format_args!("{name}_{}", RGB[c]), fmt, key))
}

fn fetch<S: InputSource, const C: usize>(
    src: &mut S,
    prefix: &str,
    comps: [&str; C],
    filter: Filter,
    texel: (Format, &'static str),
    blend: Format,
) -> Fetch<S::Sig, C> {
    let (levels, corners) = match filter {
        Filter::Nearest => (1, 1),
        Filter::Bilinear => (1, 4),
        Filter::Trilinear => (2, 4),
    };
    let levels = (0..levels)
        .map(|l| {
            let texels = (0..corners)
                .map(|t| {
                    std::array::from_fn(|c| {
                        src.keyed_input(
                            format_args!("{prefix}{l}_{}_{}", CORNERS[t], comps[c]),
                            texel.0,
                            texel.1,
                        )
                    })
                })
                .collect();
            let (fu, fv) = if corners == 4 {
                (
                    Some(src.input(format_args!("fu{l}"), blend)),
                    Some(src.input(format_args!("fv{l}"), blend)),
                )
            } else {
                (None, None)
            };
            Level { texels, fu, fv }
        })
        .collect();
    let lod = (filter == Filter::Trilinear).then(|| src.input(format_args!("lod"), blend));
    Fetch { levels, lod }
}

/// Read a unit's inputs in port order. This defines the port list of the unit.
pub fn read_inputs<S: InputSource>(
    src: &mut S,
    cfg: &Resolved,
    unit: Unit,
) -> FragmentInputs<S::Sig> {
    read_inputs_as(src, cfg, unit, cfg.texture.form)
}

/// [`read_inputs`] with the texel path in the given form: stimulus is made in the `raw`
/// form (texels and fractions) whatever the unit's ports, and the texture unit
/// ([`crate::vectors::Model`]) filters it for a `filtered` unit.
pub fn read_inputs_as<S: InputSource>(
    src: &mut S,
    cfg: &Resolved,
    unit: Unit,
    form: TexelForm,
) -> FragmentInputs<S::Sig> {
    let filtered = form == TexelForm::Filtered;
    let ip = &cfg.interp;
    let w1 = src.input(format_args!("w1"), ip.weight);
    let w2 = src.input(format_args!("w2"), ip.weight);
    let vertex = "interpolator.vertex";
    let n = tri(src, "n", ip.vertex, vertex);
    let l = tri(src, "l", ip.vertex, vertex);
    let h = cfg
        .specular
        .as_ref()
        .map(|_| tri(src, "h", ip.vertex, vertex));
    let coef = cfg.combine.coef;
    let ka = rgb(src, "ka", coef, "combine.coef");
    let kd = rgb(src, "kd", coef, "combine.coef");
    let ks = cfg
        .specular
        .as_ref()
        .map(|_| rgb(src, "ks", coef, "combine.coef"));
    let exponent = cfg
        .specular
        .as_ref()
        .map(|s| src.input(format_args!("exponent"), s.exponent));
    let tex = &cfg.texture;
    let (mut normal_map, mut filtered_normal) = (None, None);
    let bump = if unit == Unit::Proposed {
        let bump = src.input(format_args!("bump"), Format::bool());
        if filtered {
            // In the format the unit's own filter gives: the interpolated N's, the mux's.
            filtered_normal = Some(std::array::from_fn(|c| {
                src.keyed_input(
                    format_args!("nt_{}", AXES[c]),
                    ip.out.fmt,
                    "interpolator.output",
                )
            }));
        } else {
            normal_map = Some(fetch(
                src,
                "t",
                AXES,
                tex.filter,
                (tex.texel, "texture.texel"),
                tex.blend,
            ));
        }
        Some(bump)
    } else {
        None
    };
    let (mut gradient, mut filtered_gradient) = (None, None);
    let (pu, pv) = match (unit, &cfg.classic) {
        (Unit::Classic, Some(c)) => {
            let pu = tri(src, "pu", c.tangent_vertex, "classic.tangent_vertex");
            let pv = tri(src, "pv", c.tangent_vertex, "classic.tangent_vertex");
            if filtered {
                filtered_gradient = Some(std::array::from_fn(|c2| {
                    src.keyed_input(
                        format_args!("g_{}", ["u", "v"][c2]),
                        c.gradient_filtered.fmt,
                        "classic.gradient_filtered",
                    )
                }));
            } else {
                gradient = Some(fetch(
                    src,
                    "g",
                    ["u", "v"],
                    tex.filter,
                    (c.gradient, "classic.gradient"),
                    tex.blend,
                ));
            }
            (Some(pu), Some(pv))
        }
        _ => (None, None),
    };
    FragmentInputs {
        w1,
        w2,
        n,
        l,
        h,
        ka,
        kd,
        ks,
        exponent,
        bump,
        normal_map,
        filtered_normal,
        pu,
        pv,
        gradient,
        filtered_gradient,
    }
}

impl<T> FragmentInputs<T> {
    /// Visit every field in port order (the order of [`read_inputs`]).
    pub fn each(&self, mut f: impl FnMut(&T)) {
        fn tri<T>(t: &Tri<T>, f: &mut impl FnMut(&T)) {
            t.iter().flatten().for_each(f);
        }
        fn fetch<T, const C: usize>(x: &Fetch<T, C>, f: &mut impl FnMut(&T)) {
            for lv in &x.levels {
                lv.texels.iter().flatten().for_each(&mut *f);
                lv.fu.iter().for_each(&mut *f);
                lv.fv.iter().for_each(&mut *f);
            }
            x.lod.iter().for_each(f);
        }
        f(&self.w1);
        f(&self.w2);
        tri(&self.n, &mut f);
        tri(&self.l, &mut f);
        if let Some(h) = &self.h {
            tri(h, &mut f);
        }
        self.ka.iter().for_each(&mut f);
        self.kd.iter().for_each(&mut f);
        self.ks.iter().flatten().for_each(&mut f);
        self.exponent.iter().for_each(&mut f);
        self.bump.iter().for_each(&mut f);
        if let Some(x) = &self.normal_map {
            fetch(x, &mut f);
        }
        self.filtered_normal.iter().flatten().for_each(&mut f);
        if let Some(t) = &self.pu {
            tri(t, &mut f);
        }
        if let Some(t) = &self.pv {
            tri(t, &mut f);
        }
        if let Some(x) = &self.gradient {
            fetch(x, &mut f);
        }
        self.filtered_gradient.iter().flatten().for_each(&mut f);
    }
}

/// The unit's datapath: reads its inputs, writes `r`, `g`, `b`.
/// The observed names of the shading normal's components (see `Datapath::observe`).
pub const SHADING_NORMAL: [&str; 3] = ["shading_normal_x", "shading_normal_y", "shading_normal_z"];

pub fn shade<D: Datapath>(d: &mut D, cfg: &Resolved, unit: Unit) {
    let ins = read_inputs(d, cfg, unit);
    let rgb = d.block(unit.name(), |d| shade_inputs(d, cfg, unit, &ins));
    for (c, name) in rgb.iter().zip(RGB) {
        d.output(name, c);
    }
}

/// The unit-length shading normal: the interpolated N (phong), the normal mux's choice
/// of filtered normal-map texel or N (proposed), or Blinn's perturbed N (classic), through
/// the N normalizer. [`shade_inputs`] calls it, so it is the same datapath the unit runs.
pub fn shading_normal<D: Datapath>(
    d: &mut D,
    cfg: &Resolved,
    unit: Unit,
    ins: &FragmentInputs<D::Sig>,
) -> [D::Sig; 3] {
    let ip = &cfg.interp;
    let n_interp = blocks::interpolator(d, &ins.n, &ins.w1, &ins.w2, ip.out);
    let n_src = match unit {
        Unit::Phong => n_interp,
        Unit::Proposed => {
            let n_tex = match &ins.filtered_normal {
                Some(n) => n.clone(),
                None => normal_map_filter(d, cfg, ins),
            };
            let bump = ins.bump.as_ref().expect("proposed reads bump");
            blocks::normal_mux(d, bump, &n_tex, &n_interp)
        }
        Unit::Classic => {
            let c = cfg.classic.as_ref().expect("classic config validated");
            let pu =
                blocks::interpolator(d, ins.pu.as_ref().expect("pu"), &ins.w1, &ins.w2, c.tangent);
            let pv =
                blocks::interpolator(d, ins.pv.as_ref().expect("pv"), &ins.w1, &ins.w2, c.tangent);
            let g = match &ins.filtered_gradient {
                Some(g) => g.clone(),
                None => gradient_filter(d, cfg, ins),
            };
            blocks::classic_perturb(d, &n_interp, &pu, &pv, &g[0], &g[1], c)
        }
    };
    blocks::normalizer(d, &n_src, &cfg.normalizer)
}

/// The proposed unit's texture filter over the normal-map fetch: inside the unit for
/// `texel = "raw"`, in the texture unit for `texel = "filtered"` (the same datapath).
pub fn normal_map_filter<D: Datapath>(
    d: &mut D,
    cfg: &Resolved,
    ins: &FragmentInputs<D::Sig>,
) -> [D::Sig; 3] {
    let fetch = ins
        .normal_map
        .as_ref()
        .expect("proposed reads a normal map");
    blocks::texture_filter(
        d,
        fetch,
        cfg.texture.filter,
        cfg.texture.filtered,
        cfg.interp.out,
    )
}

/// The classic unit's texture filter over the gradient fetch (see [`normal_map_filter`]).
pub fn gradient_filter<D: Datapath>(
    d: &mut D,
    cfg: &Resolved,
    ins: &FragmentInputs<D::Sig>,
) -> [D::Sig; 2] {
    let c = cfg.classic.as_ref().expect("classic config validated");
    let fetch = ins.gradient.as_ref().expect("classic reads a gradient map");
    blocks::texture_filter(
        d,
        fetch,
        cfg.texture.filter,
        c.gradient_filtered,
        c.gradient_filtered,
    )
}

fn shade_inputs<D: Datapath>(
    d: &mut D,
    cfg: &Resolved,
    unit: Unit,
    ins: &FragmentInputs<D::Sig>,
) -> [D::Sig; 3] {
    let ip = &cfg.interp;
    let n = shading_normal(d, cfg, unit, ins);
    for (c, name) in n.iter().zip(SHADING_NORMAL) {
        d.observe(name, c);
    }
    let l_interp = blocks::interpolator(d, &ins.l, &ins.w1, &ins.w2, ip.out);
    let l = blocks::normalizer(d, &l_interp, &cfg.normalizer);
    let diffuse = blocks::dot(d, &n, &l, cfg.dot);
    let specular = match (&cfg.specular, &ins.h, &ins.exponent) {
        (Some(sp), Some(h), Some(e)) => {
            let h_interp = blocks::interpolator(d, h, &ins.w1, &ins.w2, ip.out);
            let h = blocks::normalizer(d, &h_interp, &cfg.normalizer);
            let nh = blocks::dot(d, &n, &h, cfg.dot);
            Some(blocks::specular_power(d, &nh, e, sp))
        }
        _ => None,
    };
    blocks::combine(
        d,
        &ins.ka,
        &ins.kd,
        ins.ks.as_ref(),
        &diffuse,
        specular.as_ref(),
        cfg.combine.out,
    )
}

/// A unit's ports, in order, with their formats.
#[derive(Debug, Clone, Serialize)]
pub struct Ports {
    pub inputs: Vec<(String, Format)>,
    pub outputs: Vec<(String, Format)>,
}

impl Ports {
    pub fn of(cfg: &Resolved, unit: Unit) -> Ports {
        let mut p = crate::datapath::Probe::new();
        shade(&mut p, cfg, unit);
        Ports {
            inputs: p.inputs,
            outputs: p.outputs,
        }
    }
    pub fn input_bits(&self) -> u32 {
        self.inputs.iter().map(|(_, f)| f.width()).sum()
    }
    pub fn output_bits(&self) -> u32 {
        self.outputs.iter().map(|(_, f)| f.width()).sum()
    }
}
