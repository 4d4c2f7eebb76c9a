//! The bodies of bumpmux's fuzz targets. Each takes arbitrary bytes and panics only on a
//! real fault: a panic inside bumpmux, or two readings of the datapath that disagree.
//! `fuzz/` drives them with libFuzzer (cargo-fuzz); `tests/proptest_fuzz.rs` drives them
//! with proptest where no nightly toolchain is available, and replays every saved crash.

use hwmodel::random_config::random_valid;
use hwmodel::vectors::Model;
use rand::SeedableRng;

/// Config text through parse and validation. A config that validates must also trace,
/// hash and emit Verilog for every unit it enables: validation promises that.
pub fn config_parse(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(cfg) = hwmodel::config::parse(text, "fuzz.toml", "fuzz") else {
        return;
    };
    let _ = cfg.hash();
    for &unit in &cfg.units {
        let net = ir::Netlist::build(&cfg, unit)
            .unwrap_or_else(|e| panic!("a validated config fails to trace {unit}: {e}"));
        let _ = rtlgen::verilog::emit(&cfg, net, &rtlgen::delay::Calibration::built_in());
    }
}

/// Scene text through parse and validation. A small valid scene must also prepare
/// (tessellated, its maps built and rasterized) against a config that accepts every
/// feature a scene can ask for (`accepting.toml`), so that the one refusal left is the
/// scene's own fault that only geometry reveals: a point light on the surface. A
/// prepared scene's maps must be finite and of the size it asked for.
pub fn scene_parse(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(mut s) = scene::format::parse(text, "fuzz.toml") else {
        return;
    };
    let small = s.image.width * s.image.height <= 64 * 64
        && s.image.frames <= 2
        && s.surface.tessellation[0] * s.surface.tessellation[1] <= 32 * 32
        && s.bump
            .as_ref()
            .is_none_or(|b| b.map_size <= 64 && b.height != scene::format::HeightKind::Png);
    if !small {
        return;
    }
    s.name = "fuzz".into();
    s.path = "fuzz.toml".into();
    s.source = text.to_string();
    static CFG: std::sync::OnceLock<hwmodel::Resolved> = std::sync::OnceLock::new();
    let cfg = CFG.get_or_init(|| {
        hwmodel::config::parse(
            include_str!("accepting.toml"),
            "accepting.toml",
            "accepting",
        )
        .expect("the fuzz target's accepting config is valid")
    });
    match scene::render::prepare(&s, cfg) {
        Ok(p) => {
            assert_eq!(
                p.maps.is_some(),
                s.bump.is_some(),
                "a bumped scene has maps, an unbumped one none"
            );
            assert_eq!(
                p.raster.samples.len(),
                (s.image.width * s.image.height) as usize,
                "one sample slot per pixel"
            );
            if let (Some(m), Some(b)) = (&p.maps, &s.bump) {
                assert_eq!(m.normal[0].size, b.map_size as usize, "map size");
                for t in &m.normal[0].texels {
                    let len = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
                    assert!(
                        t.iter().all(|x| x.is_finite()) && len <= 1.0 + 1e-9,
                        "a level-0 normal texel {t:?} is not a unit (or zero) vector"
                    );
                }
            }
        }
        Err(scene::SceneError::Invalid { key, .. }) if key == "light.position" => {}
        Err(e) => panic!("a small valid scene failed to prepare: {e}\n{text}"),
    }
}

/// Bit `i` of the input stream, little-endian within bytes.
struct Bits<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Bits<'_> {
    fn take(&mut self, n: u32) -> i128 {
        let mut v: i128 = 0;
        for k in 0..n {
            let byte = self.data.get(self.pos / 8).copied().unwrap_or(0);
            v |= (((byte >> (self.pos % 8)) & 1) as i128) << k;
            self.pos += 1;
        }
        v
    }
}

/// A random valid config (from the first 8 bytes) and one input vector (from the rest,
/// any bit pattern, as the RTL's ports accept) through the bit-true model and the compiled
/// netlist reading of every unit; they must agree bit for bit.
pub fn model_vs_interp(data: &[u8]) {
    if data.len() < 8 {
        return;
    }
    let seed = u64::from_le_bytes(data[..8].try_into().expect("8 bytes"));
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let (text, cfg) = random_valid(&mut rng, "fuzz");
    for &unit in &cfg.units {
        let mut model = Model::new(&cfg, unit);
        let mut bits = Bits {
            data: &data[8..],
            pos: 0,
        };
        let raws: Vec<i128> = model
            .ports
            .inputs
            .iter()
            .map(|(_, f)| {
                let w = f.width();
                let v = bits.take(w);
                if f.min_raw() < 0 && (v >> (w - 1)) & 1 == 1 {
                    v - (1i128 << w)
                } else {
                    v
                }
            })
            .collect();
        let want = model.eval(&raws).to_vec();
        let net = ir::Netlist::build(&cfg, unit).expect("a valid config traces");
        let got = ir::compiled::Compiled::new(&net).eval(std::slice::from_ref(&raws));
        assert_eq!(
            got[0], want,
            "{unit}: the compiled netlist reading disagrees with the model on inputs {raws:?}\nconfig (seed {seed}):\n{text}"
        );
    }
}
