//! `[features] texel = "filtered"` moves the texture filter out of the unit into the
//! texture unit in front of it (the paper's architecture). The unit's output must not
//! change: for every fragment, the filtered form's codes equal the raw form's, because the
//! texture unit runs the same filter on the same quantized texels. The ports must change:
//! no texel or fraction port is left, and the filtered value arrives in the format the
//! unit's own filter gave it.

use hwmodel::config::{self, Resolved, TexelForm};
use hwmodel::units::Unit;
use hwmodel::vectors::{extremes, random_chunk, random_fragment, Model};
use rand::SeedableRng;

fn filtered(text: &str) -> String {
    assert!(
        text.contains("[features]\n"),
        "a config with a [features] table"
    );
    text.replacen("[features]\n", "[features]\ntexel = \"filtered\"\n", 1)
}

fn both(name: &str, text: &str) -> (Resolved, Resolved) {
    let raw = config::parse(text, name, name).unwrap();
    let fil = config::parse(&filtered(text), name, name).unwrap();
    assert_eq!(raw.texture.form, TexelForm::Raw);
    assert_eq!(fil.texture.form, TexelForm::Filtered);
    (raw, fil)
}

/// The raw form's codes against the filtered form's on the same real-valued stimulus:
/// the first mismatch is printed with its fragment index and both input vectors.
fn same_outputs(raw: &Resolved, fil: &Resolved, unit: Unit, n: usize, seed: u64) -> usize {
    let mut mr = Model::new(raw, unit);
    let mut mf = Model::new(fil, unit);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut bumped = 0;
    for k in 0..n {
        let f = random_fragment(raw, unit, &mut rng);
        let (a, b) = (mr.quantize(&f), mf.quantize(&f));
        let (ya, yb) = (mr.eval(&a), mf.eval(&b));
        assert_eq!(
            ya, yb,
            "{} {unit}: fragment {k} (seed {seed}) gives {ya:?} raw and {yb:?} filtered\n\
             raw inputs {a:?}\nfiltered inputs {b:?}",
            raw.name
        );
        bumped += usize::from(f.bump == Some(1.0) || f.gradient.is_some());
    }
    bumped
}

#[test]
fn the_filtered_form_gives_the_raw_form_s_codes_on_every_shipped_config() {
    let seed = std::env::var("BUMPMUX_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20261221u64);
    for name in ["default", "texel8", "minimal", "wide"] {
        let (raw, fil) = both(name, config::built_in(name).unwrap());
        for unit in [Unit::Proposed, Unit::Classic] {
            if !raw.has(unit) {
                continue;
            }
            let bumped = same_outputs(&raw, &fil, unit, 3000, seed);
            // The comparison means something only if the texel path was used.
            assert!(bumped > 1000, "{name} {unit}: {bumped} of 3000 bump-mapped");
        }
        // Phong has no texel path: the form does not change it at all.
        if raw.has(Unit::Phong) {
            assert_eq!(
                Model::new(&raw, Unit::Phong).ports.inputs,
                Model::new(&fil, Unit::Phong).ports.inputs
            );
        }
    }
}

#[test]
fn random_configs_agree_in_both_forms() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x7e7e1);
    let mut tried = 0;
    while tried < 40 {
        let (text, raw) = hwmodel::random_config::random_valid(&mut rng, "random");
        let text = text
            .replace("texel = \"filtered\"\n", "")
            .replace("texel = \"raw\"\n", "");
        let Ok(raw_cfg) = config::parse(&text, "random", "random") else {
            continue;
        };
        let fil = config::parse(&filtered(&text), "random", "random").unwrap_or_else(|e| {
            panic!("the filtered form of a valid config is valid: {e}\n{text}")
        });
        let _ = raw;
        for unit in [Unit::Proposed, Unit::Classic] {
            if raw_cfg.has(unit) {
                same_outputs(&raw_cfg, &fil, unit, 200, tried as u64);
            }
        }
        tried += 1;
    }
}

#[test]
fn the_filtered_ports_replace_the_texels_and_fractions() {
    let (raw, fil) = both("default", config::built_in("default").unwrap());
    for unit in [Unit::Proposed, Unit::Classic] {
        let r = Model::new(&raw, unit).ports.inputs;
        let f = Model::new(&fil, unit).ports.inputs;
        let texel_path = |n: &str| {
            n.starts_with('t') && n.as_bytes().get(1).is_some_and(u8::is_ascii_digit)
                || n.starts_with('g') && n.as_bytes().get(1).is_some_and(u8::is_ascii_digit)
                || n.starts_with("fu")
                || n.starts_with("fv")
                || n == "lod"
        };
        assert!(
            r.iter().any(|(n, _)| texel_path(n)),
            "{unit}: raw form has texels"
        );
        assert!(
            !f.iter().any(|(n, _)| texel_path(n)),
            "{unit}: filtered form still has a texel port: {f:?}"
        );
        let (names, want): (Vec<&str>, _) = match unit {
            Unit::Proposed => (vec!["nt_x", "nt_y", "nt_z"], fil.interp.out.fmt),
            _ => (
                vec!["g_u", "g_v"],
                fil.classic.as_ref().unwrap().gradient_filtered.fmt,
            ),
        };
        for n in names {
            let port = f.iter().find(|(p, _)| p == n);
            assert_eq!(port.map(|p| p.1), Some(want), "{unit}: port {n}");
        }
        // Everything else is the same, in the same order.
        let rest = |v: &[(String, hwmodel::fixed::Format)]| -> Vec<String> {
            v.iter()
                .map(|(n, _)| n.clone())
                .filter(|n| !texel_path(n) && !n.starts_with("nt_") && !n.starts_with("g_"))
                .collect()
        };
        assert_eq!(rest(&r), rest(&f), "{unit}");
    }
}

#[test]
fn the_form_is_in_the_hash_only_when_filtered() {
    let text = config::built_in("default").unwrap();
    let raw = config::parse(text, "default", "default").unwrap();
    let explicit = text.replacen("[features]\n", "[features]\ntexel = \"raw\"\n", 1);
    let raw2 = config::parse(&explicit, "default", "default").unwrap();
    let fil = config::parse(&filtered(text), "default", "default").unwrap();
    assert_eq!(
        raw.hash(),
        raw2.hash(),
        "the default form leaves the hash alone"
    );
    assert_ne!(
        raw.hash(),
        fil.hash(),
        "the filtered form is different hardware"
    );
}

#[test]
fn extremes_and_random_streams_cover_the_filtered_ports() {
    let (_, fil) = both("texel8", config::built_in("texel8").unwrap());
    let m = Model::new(&fil, Unit::Proposed);
    let n = m.ports.inputs.len();
    for e in extremes(&m) {
        assert_eq!(e.raws.len(), n, "{}", e.label);
    }
    let chunk = random_chunk(&m, 5, 0, 64);
    let nt = m
        .ports
        .inputs
        .iter()
        .position(|(p, _)| p == "nt_z")
        .unwrap();
    // The filtered normal's z is the texture filter's output of texels near +z: not zero.
    assert!(chunk.iter().filter(|v| v[nt] != 0).count() > 32);
}
