//! Random valid width configs, written as TOML text (so they also exercise the parser and
//! the validator): random widths, quantization and overflow modes, rsqrt and specular
//! methods, filters, texel forms, feature sets, pipeline depths and schedules.

use crate::config::{self, Resolved};
use crate::fixed::{Overflow, Quant};
use rand::seq::SliceRandom;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::fmt::Write as _;

fn fmt_spec(rng: &mut ChaCha8Rng, w: i64, frac: i64, overrides: bool) -> String {
    let mut s = format!("{{ width = {w}, frac = {frac}");
    if overrides && rng.gen_bool(0.2) {
        let _ = write!(
            s,
            ", quant = \"{}\"",
            Quant::ALL.choose(rng).expect("modes").name()
        );
    }
    if overrides && rng.gen_bool(0.1) {
        let _ = write!(
            s,
            ", overflow = \"{}\"",
            Overflow::ALL.choose(rng).expect("modes").name()
        );
    }
    s + " }"
}

/// One random config's text; it may still be refused by validation (see [`random_valid`]).
pub fn random_text(rng: &mut ChaCha8Rng) -> String {
    let mut t = String::from("# random config\n[defaults]\n");
    let q = if rng.gen_bool(0.5) {
        Quant::Rnd
    } else {
        *Quant::ALL.choose(rng).expect("modes")
    };
    let o = if rng.gen_bool(0.7) {
        Overflow::Sat
    } else {
        *Overflow::ALL.choose(rng).expect("modes")
    };
    let _ = writeln!(t, "quant = \"{}\"\noverflow = \"{}\"", q.name(), o.name());
    let (mut ph, mut pr, mut cl) = (rng.gen_bool(0.6), rng.gen_bool(0.7), rng.gen_bool(0.5));
    if !(ph || pr || cl) {
        pr = true;
    }
    if rng.gen_bool(0.1) {
        (ph, cl) = (false, false);
    }
    let _ = writeln!(t, "[units]\nphong = {ph}\nproposed = {pr}\nclassic = {cl}");
    let specular = rng.gen_bool(0.75);
    let filter = ["nearest", "bilinear", "trilinear"]
        .choose(rng)
        .expect("filters");
    let _ = writeln!(
        t,
        "[features]\nspecular = {specular}\nfilter = \"{filter}\""
    );
    let vw = rng.gen_range(5..=16);
    let ow = rng.gen_range(vw..=vw + 4);
    let oi: i64 = rng.gen_range(2..=3);
    let _ = writeln!(
        t,
        "[interpolator]\nweight_bits = {}\nvertex = {}\noutput = {}",
        rng.gen_range(3..=14),
        fmt_spec(rng, vw, vw - 2, false),
        fmt_spec(rng, ow, ow - oi, true)
    );
    let tw = rng.gen_range(4..=12);
    let fw = rng.gen_range(tw..=tw + 4);
    let _ = writeln!(
        t,
        "[texture]\ntexel = {}\nblend_bits = {}\nfiltered = {}",
        fmt_spec(rng, tw, tw - 1, false),
        rng.gen_range(2..=8),
        fmt_spec(rng, fw, fw - 2, true)
    );
    let linear = rng.gen_bool(0.3);
    let lut = rng.gen_range(3..=8);
    let rw = rng.gen_range(6..=20);
    let nw = rng.gen_range(5..=16);
    let (ri, ni): (i64, i64) = (rng.gen_range(2..=3), rng.gen_range(1..=2));
    let _ = writeln!(
        t,
        "[normalizer]\nmethod = \"{}\"\nlut_bits = {lut}",
        if linear { "linear" } else { "newton" }
    );
    if linear {
        let _ = writeln!(t, "interp_bits = {}", rng.gen_range(1..=6));
    } else {
        let _ = writeln!(t, "newton_steps = {}", rng.gen_range(0..=2));
    }
    let _ = writeln!(
        t,
        "rsqrt = {}\noutput = {}",
        fmt_spec(rng, rw, rw - ri, true),
        fmt_spec(rng, nw, nw - ni, true)
    );
    let dw: i64 = rng.gen_range(5..=16);
    let _ = writeln!(t, "[dot]\nformat = {{ width = {dw}, frac = {} }}", dw - 1);
    if specular {
        if rng.gen_bool(0.6) {
            let _ = writeln!(
                t,
                "[specular]\nmethod = \"squaring\"\nmax_exponent = {}",
                1 << rng.gen_range(0..=7)
            );
        } else {
            let l = rng.gen_range(2..=6.min(dw - 2));
            let i = rng.gen_range(0..=(dw - 1 - l).min(6));
            let int = 64 - (dw as u64).leading_zeros() as i64 + rng.gen_range(0..=4);
            let frac = l + i + rng.gen_range(0..=6);
            let _ = writeln!(
                t,
                "[specular]\nmethod = \"logexp\"\nmax_exponent = {}\nlut_bits = {l}\ninterp_bits = {i}\nlog = {}",
                rng.gen_range(1..=300),
                fmt_spec(rng, int + frac, frac, true)
            );
        }
    }
    let cw = rng.gen_range(4..=12);
    let _ = writeln!(
        t,
        "[combine]\ncoef = {}\noutput_bits = {}",
        fmt_spec(rng, cw, cw - 1, false),
        rng.gen_range(3..=12)
    );
    if cl {
        let (tv, tg) = (rng.gen_range(8..=20), rng.gen_range(8..=20));
        let (g, gf) = (rng.gen_range(5..=12), rng.gen_range(6..=16));
        let (c, p) = (rng.gen_range(10..=28), rng.gen_range(8..=24));
        let _ = writeln!(
            t,
            "[classic]\ntangent_vertex = {}\ntangent = {}\ngradient = {}\ngradient_filtered = {}\ncross = {}\nperturbed = {}",
            fmt_spec(rng, tv, tv - 6, false),
            fmt_spec(rng, tg, tg - 6, true),
            fmt_spec(rng, g, g - 4, false),
            fmt_spec(rng, gf, gf - 4, true),
            fmt_spec(rng, c, c - 8, true),
            fmt_spec(rng, p, p - 4, true)
        );
    }
    let pipelined = if rng.gen_bool(0.3) {
        // A clock target from about two multipliers deep down to one wide multiplier, and
        // for a quarter of them half that, where adders and multipliers split across
        // stages. Halved by the text drawn so far, not from the stream, so that every
        // other draw is what earlier versions drew.
        let clock: u32 = rng.gen_range(1500..=4000);
        let halve = text_hash(&t).is_multiple_of(4);
        let _ = writeln!(
            t,
            "[pipeline]\nclock_ps = {}",
            if halve { clock / 2 } else { clock }
        );
        true
    } else {
        let stages = rng.gen_range(0..=4);
        let _ = writeln!(t, "[pipeline]\nstages = {stages}");
        stages > 0
    };
    // Both placements, and the default left unwritten.
    if pipelined {
        match rng.gen_range(0..3) {
            0 => t.push_str("schedule = \"asap\"\n"),
            1 => t.push_str("schedule = \"min_registers\"\n"),
            _ => {}
        }
    }
    // Both texel forms, and the default left unwritten. Chosen by the text drawn so far,
    // not from the stream, so that every other draw (and each retry of an invalid config)
    // is what earlier versions drew.
    let pick = text_hash(&t) % 3;
    match pick {
        0 => t = t.replacen("[features]\n", "[features]\ntexel = \"filtered\"\n", 1),
        1 => t = t.replacen("[features]\n", "[features]\ntexel = \"raw\"\n", 1),
        _ => {}
    }
    t
}

/// A random config that passes validation, with its text.
pub fn random_valid(rng: &mut ChaCha8Rng, name: &str) -> (String, Resolved) {
    loop {
        let text = random_text(rng);
        if let Ok(cfg) = config::parse(&text, name, name) {
            return (text, cfg);
        }
    }
}

/// FNV-1a of a config's text: a choice made from the text drawn so far takes nothing
/// from the random stream.
fn text_hash(t: &str) -> u64 {
    t.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}
