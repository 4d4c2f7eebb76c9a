//! Nearest, bilinear and trilinear filtering of C-component texels, as the existing
//! texture unit does it. Texel fetch and addressing are outside the pixel unit: the
//! inputs are the fetched texels and the blend fractions.
//!
//! Error: each lerp `a + f·(b - a)` is exact before one requantization to `stage`, and
//! with f in [0, 1] the errors of its operands pass through the blend no larger. So a
//! bilinear result is within 2 roundings of `stage` of the exact blend of the stored
//! texels (the rows, then the column: 1 LSB of `stage` with a rounding mode, and reached),
//! trilinear within 3 (two bilinear results, then the LOD blend), nearest within one
//! (none if `stage` keeps the texel's fraction bits); plus the final requantization to
//! `out` (none if `out` keeps the stage's fraction bits). The derivation is
//! `filter_bound` in `tests/derived/mod.rs`, checked in `tests/methods_vs_reference.rs`.

use crate::config::Filter;
use crate::datapath::{Datapath, Quantizer};

/// One mip level's fetch: 1 texel (nearest) or 4 (t00, t10, t01, t11) with fractions.
#[derive(Debug, Clone, PartialEq)]
pub struct Level<T, const C: usize> {
    pub texels: Vec<[T; C]>,
    pub fu: Option<T>,
    pub fv: Option<T>,
}

/// The fetch for one fragment: one level, or two and the LOD fraction (trilinear).
#[derive(Debug, Clone, PartialEq)]
pub struct Fetch<T, const C: usize> {
    pub levels: Vec<Level<T, C>>,
    pub lod: Option<T>,
}

fn lerp<D: Datapath>(d: &mut D, a: &D::Sig, b: &D::Sig, f: &D::Sig, q: Quantizer) -> D::Sig {
    let diff = d.sub(b, a);
    let t = d.mul(f, &diff);
    let s = d.add(a, &t);
    d.requant(&s, q)
}

fn bilinear<D: Datapath, const C: usize>(
    d: &mut D,
    lv: &Level<D::Sig, C>,
    stage: Quantizer,
) -> [D::Sig; C] {
    let (fu, fv) = (
        lv.fu.as_ref().expect("bilinear fu"),
        lv.fv.as_ref().expect("bilinear fv"),
    );
    let t = &lv.texels;
    std::array::from_fn(|c| {
        let top = lerp(d, &t[0][c], &t[1][c], fu, stage);
        let bottom = lerp(d, &t[2][c], &t[3][c], fu, stage);
        lerp(d, &top, &bottom, fv, stage)
    })
}

pub fn texture_filter<D: Datapath, const C: usize>(
    d: &mut D,
    fetch: &Fetch<D::Sig, C>,
    filter: Filter,
    stage: Quantizer,
    out: Quantizer,
) -> [D::Sig; C] {
    d.block("texture_filter", |d| {
        let named;
        let fetch = if !d.names_ports() {
            fetch
        } else {
            named = Fetch {
                levels: fetch
                    .levels
                    .iter()
                    .enumerate()
                    .map(|(l, lv)| Level {
                        texels: lv
                            .texels
                            .iter()
                            .enumerate()
                            .map(|(k, t)| {
                                super::ports(d, t, || format!("texel_{l}{k}"), &super::XYZ)
                            })
                            .collect(),
                        fu: lv
                            .fu
                            .as_ref()
                            .map(|f| d.port(f.clone(), format_args!("frac_u_{l}"))),
                        fv: lv
                            .fv
                            .as_ref()
                            .map(|f| d.port(f.clone(), format_args!("frac_v_{l}"))),
                    })
                    .collect(),
                lod: fetch
                    .lod
                    .as_ref()
                    .map(|f| d.port(f.clone(), format_args!("lod"))),
            };
            &named
        };
        let blended: [D::Sig; C] = match filter {
            Filter::Nearest => {
                std::array::from_fn(|c| d.requant(&fetch.levels[0].texels[0][c], stage))
            }
            Filter::Bilinear => bilinear(d, &fetch.levels[0], stage),
            Filter::Trilinear => {
                let fine = bilinear(d, &fetch.levels[0], stage);
                let coarse = bilinear(d, &fetch.levels[1], stage);
                let lod = fetch.lod.as_ref().expect("trilinear lod");
                std::array::from_fn(|c| lerp(d, &fine[c], &coarse[c], lod, stage))
            }
        };
        std::array::from_fn(|c| {
            let r = d.requant(&blended[c], out);
            d.port(r, format_args!("filtered_{}", super::XYZ[c]))
        })
    })
}
