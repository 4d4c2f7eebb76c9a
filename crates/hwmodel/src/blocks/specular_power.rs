//! `max(0, N·H)^n`, two ways.
//!
//! * `squaring`: x, x², x⁴, … x^(2^K) by K squarings, each requantized to the dot format,
//!   then a mux picks x^(2^k) for the fragment's k (k > K gives x^(2^K)). Error: each
//!   squaring adds 1/2 LSB and doubles the relative error before it, so the bound grows
//!   as about 2^j/2 LSB after j squarings (less near 0 and 1).
//! * `logexp`: `exp2(-n · (-log2 x))` with range reduction by leading zeros and
//!   piecewise-linear log2 and exp2 tables. Any integer n up to max_exponent. Error:
//!   the log's error is multiplied by n, so wide `log` fraction bits pay off at high n.

use crate::config::{SpecularMethod, SpecularParams};
use crate::datapath::{CmpOp, Datapath, Quantizer, Table};
use crate::fixed::Format;
use std::sync::Arc;

pub fn specular_power<D: Datapath>(
    d: &mut D,
    x: &D::Sig,
    exponent: &D::Sig,
    p: &SpecularParams,
) -> D::Sig {
    d.block("specular_power", |d| {
        let x = &d.port(x.clone(), format_args!("n_dot_h"));
        let exponent = &d.port(exponent.clone(), format_args!("exponent"));
        let r = match p.method {
            SpecularMethod::Squaring => squaring(d, x, exponent, p),
            SpecularMethod::Logexp => logexp(d, x, exponent, p),
        };
        d.port(r, format_args!("specular"))
    })
}

fn squaring<D: Datapath>(d: &mut D, x: &D::Sig, k: &D::Sig, p: &SpecularParams) -> D::Sig {
    // p.log is the dot format for squaring (config key dot.format).
    let q = Quantizer {
        fmt: d.fmt(x),
        ..p.log
    };
    let k_max = p.max_exponent.trailing_zeros();
    let mut powers = vec![x.clone()];
    for j in 1..=k_max {
        let prev = &powers[j as usize - 1];
        let sq = d.mul(prev, prev);
        powers.push(d.requant(&sq, q));
    }
    let kf = d.fmt(k);
    let mut r = powers[k_max as usize].clone();
    for j in (0..k_max).rev() {
        let jc = d.constant(j as i128, kf);
        let hit = d.cmp(CmpOp::Eq, k, &jc);
        r = d.select(&hit, &powers[j as usize], &r);
    }
    d.label(r, "specular")
}

/// A piecewise-linear table lookup: the address is the `lut_bits` bits of the operand from
/// bit `hi` down, the interpolation fraction the `interp_bits` below them.
struct Pwl<'a> {
    hi: u32,
    lut_bits: u32,
    interp_bits: u32,
    tables: &'a (Arc<Table>, Arc<Table>),
    rising: bool,
}

/// `base[a] ± delta[a] · d`, requantized by `q`.
fn piecewise_linear<D: Datapath>(d: &mut D, x: &D::Sig, p: Pwl, q: Quantizer) -> D::Sig {
    let Pwl {
        hi,
        lut_bits,
        interp_bits,
        tables,
        rising,
    } = p;
    let addr = d.slice(x, hi, hi + 1 - lut_bits);
    let base = d.lut(&addr, &tables.0);
    if interp_bits == 0 {
        return d.requant(&base, q);
    }
    let delta = d.lut(&addr, &tables.1);
    let bits = d.slice(x, hi - lut_bits, hi + 1 - lut_bits - interp_bits);
    let frac = d.scale(&bits, -(interp_bits as i32));
    let t = d.mul(&delta, &frac);
    let y = if rising {
        d.add(&base, &t)
    } else {
        d.sub(&base, &t)
    };
    d.requant(&y, q)
}

fn logexp<D: Datapath>(d: &mut D, x: &D::Sig, n: &D::Sig, p: &SpecularParams) -> D::Sig {
    let fx = d.fmt(x);
    let w = fx.width();
    let q_dot = Quantizer::new(fx, p.log.quant, p.log.overflow).keyed(crate::config::DOT_FORMAT);
    // x = xn · 2^-z with xn's leading one at bit w-1: log2 x = (w-1-F) - z + log2(1 + f).
    let z = d.lzc(x);
    let xn = d.shl(x, &z);
    let g = piecewise_linear(
        d,
        &xn,
        Pwl {
            hi: w - 2,
            lut_bits: p.lut_bits,
            interp_bits: p.interp_bits,
            tables: p.log_tables.as_ref().expect("logexp log tables"),
            rising: true,
        },
        p.log,
    );
    let c0 = (w as i32 - 1 - fx.frac()) as i128;
    let z_less = if c0 > 0 {
        let c = d.constant(c0, Format::uint_for(c0 as u64));
        d.sub(&z, &c)
    } else {
        z.clone()
    };
    let neg_log = d.sub(&z_less, &g);
    let neg_log = d.requant(&neg_log, p.log);
    let neg_log = d.label(neg_log, "neg_log2");
    let t = d.mul(n, &neg_log);
    let t = d.requant(&t, p.log);
    let t = d.label(t, "n_neg_log2");
    let lf = p.log.fmt;
    let int_part = d.slice(&t, lf.width() - 1, lf.frac() as u32);
    let e = piecewise_linear(
        d,
        &t,
        Pwl {
            hi: lf.frac() as u32 - 1,
            lut_bits: p.lut_bits,
            interp_bits: p.interp_bits,
            tables: p.exp_tables.as_ref().expect("logexp exp tables"),
            rising: false,
        },
        q_dot,
    );
    let r = d.shr(&e, &int_part);
    d.label(r, "specular")
}
