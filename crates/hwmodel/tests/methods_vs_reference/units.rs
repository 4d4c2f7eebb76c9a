//! The units against the f64 reference: phong and proposed under every method config, on
//! the model's readings and on the vector files decoded by port name, and the classic
//! unit on the shipped configs, each within bounds derived from its formats.

use super::*;

fn interp(t: &Tri<f64>, w1: f64, w2: f64) -> DVec3 {
    let v = |i: usize| DVec3::from_array(t[i]);
    v(0) + w1 * (v(1) - v(0)) + w2 * (v(2) - v(0))
}

fn in_range(v: DVec3, f: Format) -> bool {
    v.to_array()
        .iter()
        .all(|&x| x >= f.min_value() && x <= f.max_value())
}

/// The bound on one normalized direction: the vector before the normalizer is within
/// `e_in` per component of the exact `v`, so |n - v/|v|| <= normalizer bound +
/// 2 sqrt(3) e_in / |v| per component (derived/mod.rs); the 2-norm is sqrt(3) times it.
fn direction(c: &Resolved, v: DVec3, e_in: f64) -> f64 {
    normalizer_bound(&c.normalizer) + direction_bound(3f64.sqrt() * e_in, v.length())
}

/// A unit against `reference::shade` on the same input codes: the shading normal per
/// component, and each output code, within a per-vector bound propagated from the block
/// bounds. Returns (vectors checked, worst normal error in normalizer LSBs, worst code
/// error). Vectors whose exact interpolation leaves the interpolator's output format (the
/// extremes' weights sum past 1) saturate by design and are skipped.
fn check_unit(c: &Resolved, unit: Unit, raws: &[i128], model: &mut Model) -> Option<(f64, i128)> {
    let ins = read_inputs(&mut RealSource::new(raws), c, unit);
    let b = unit_bound(c, unit, &ins)?;
    let got_n = DVec3::from(model.eval_normal(raws));
    let nlsb = c.normalizer.out.fmt.lsb();
    let mut worst_n: f64 = 0.0;
    for k in 0..3 {
        let e = (got_n[k] - b.want.normal[k]).abs();
        worst_n = worst_n.max(e / nlsb);
        assert!(
            e <= b.normal + 1e-15,
            "{} {unit}: shading normal component {k} {} vs reference {}: {e:e} > derived {:e}\n{raws:?}",
            c.name,
            got_n[k],
            b.want.normal[k],
            b.normal
        );
    }
    let got = model.eval(raws);
    let worst_c = check_codes(c, unit, &b, got, &format!("{raws:?}"));
    Some((worst_n, worst_c))
}

/// What the reference says of one fragment, and how far a bit-true unit may stray.
struct UnitBound {
    want: reference::Shaded,
    /// Per component of the shading normal.
    normal: f64,
    /// Per output channel, in output LSBs.
    codes: [i128; 3],
}

/// Each output code of `got` within its derived bound of the reference's code; the worst
/// error in LSBs.
fn check_codes(c: &Resolved, unit: Unit, b: &UnitBound, got: [i128; 3], what: &str) -> i128 {
    let want_codes = reference::output_codes(c, &b.want);
    let mut worst_c = 0;
    for k in 0..3 {
        let e = (got[k] - want_codes[k]).abs();
        worst_c = worst_c.max(e);
        assert!(
            e <= b.codes[k],
            "{} {unit}: channel {k} code {} vs reference {}: {e} > derived {} LSB\n{what}",
            c.name,
            got[k],
            want_codes[k],
            b.codes[k]
        );
    }
    worst_c
}

/// The classic unit's vector before its normalizer: eq. 4, v = N + Fu (N x Pv) +
/// Fv (Pu x N), on the exact interpolated N, Pu, Pv and the exact blend of the gradient
/// texels, and the per-component bound of the unit's v against it. N, Pu and Pv are each
/// within one rounding of their interpolator's format (e_n, e_t), Fu and Fv within the
/// filter bound (e_g). A cross product's component a_j b_k - a_k b_j is then within
/// e_a (|b_j| + |b_k|) + e_b (|a_j| + |a_k|) + 2 e_a e_b, plus its rounding into `cross`
/// (E_c in all); a product F c within e_g (|c| + E_c) + |F| E_c; the products and N are
/// summed exactly and rounded once into `perturbed`. None when an exact intermediate
/// comes within its bound of its format's end, where saturation is by design.
fn classic_before_normalizer(c: &Resolved, ins: &FragmentInputs<f64>) -> Option<(DVec3, f64)> {
    let p = c.classic.as_ref().expect("classic");
    let (w1, w2) = (ins.w1, ins.w2);
    let n = interp(&ins.n, w1, w2);
    let pu = interp(ins.pu.as_ref().expect("pu"), w1, w2);
    let pv = interp(ins.pv.as_ref().expect("pv"), w1, w2);
    let [fu, fv] = blend(ins.gradient.as_ref().expect("gradient"), c.texture.filter);
    let (e_n, e_t) = (r(c.interp.out), r(p.tangent));
    let gf = p.gradient_filtered;
    let e_g = filter_bound(c.texture.filter, p.gradient, gf, gf);
    let inside = |x: f64, f: Format, m: f64| x - m >= f.min_value() && x + m <= f.max_value();
    let all_inside = |v: DVec3, f: Format, m: DVec3| (0..3).all(|i| inside(v[i], f, m[i]));
    let (nf, tf) = (c.interp.out.fmt, p.tangent.fmt);
    if !all_inside(n, nf, DVec3::splat(e_n))
        || !all_inside(pu, tf, DVec3::splat(e_t))
        || !all_inside(pv, tf, DVec3::splat(e_t))
        || !inside(fu, gf.fmt, e_g)
        || !inside(fv, gf.fmt, e_g)
    {
        return None;
    }
    let cross_err = |a: DVec3, ea: f64, b: DVec3, eb: f64| {
        DVec3::from_array(std::array::from_fn(|i| {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            ea * (b[j].abs() + b[k].abs())
                + eb * (a[j].abs() + a[k].abs())
                + 2.0 * ea * eb
                + r(p.cross)
        }))
    };
    let (c1, c2) = (n.cross(pv), pu.cross(n));
    let (e1, e2) = (cross_err(n, e_n, pv, e_t), cross_err(pu, e_t, n, e_n));
    if !all_inside(c1, p.cross.fmt, e1) || !all_inside(c2, p.cross.fmt, e2) {
        return None;
    }
    let v = n + fu * c1 + fv * c2;
    let e = (0..3)
        .map(|i| {
            e_n + e_g * (c1[i].abs() + e1[i])
                + fu.abs() * e1[i]
                + e_g * (c2[i].abs() + e2[i])
                + fv.abs() * e2[i]
                + r(p.perturbed)
        })
        .fold(0.0, f64::max);
    all_inside(v, p.perturbed.fmt, DVec3::splat(e)).then_some((v, e))
}

/// The reference's shading of `ins` and the bounds propagated from the block bounds, or
/// None when the exact interpolation leaves the interpolator's output format.
fn unit_bound(c: &Resolved, unit: Unit, ins: &FragmentInputs<f64>) -> Option<UnitBound> {
    let (w1, w2) = (ins.w1, ins.w2);
    let ip = c.interp.out;
    let bump = unit == Unit::Proposed && ins.bump == Some(1.0);
    let (v, e_v, v_fmt) = if bump {
        let f = ins.normal_map.as_ref().expect("proposed fetch");
        let t = &c.texture;
        (
            DVec3::from_array(blend(f, t.filter)),
            filter_bound(t.filter, t.texel, t.filtered, ip),
            ip.fmt,
        )
    } else if unit == Unit::Classic {
        let (v, e) = classic_before_normalizer(c, ins)?;
        (v, e, c.classic.as_ref().expect("classic").perturbed.fmt)
    } else {
        (interp(&ins.n, w1, w2), r(ip), ip.fmt)
    };
    let l = interp(&ins.l, w1, w2);
    let h = ins.h.as_ref().map(|h| interp(h, w1, w2));
    if !in_range(v, v_fmt) || !in_range(l, ip.fmt) || !h.is_none_or(|h| in_range(h, ip.fmt)) {
        return None;
    }
    let want = reference::shade_inputs(c, unit, ins);
    let s3 = 3f64.sqrt();
    // A zero N or texel stays exactly zero through phong's and proposed's datapath; the
    // classic unit's v is a sum of rounded products, so it has no such case.
    let en = if v.length() > 0.0 || unit == Unit::Classic {
        direction(c, v, e_v)
    } else {
        0.0
    };
    // Propagate to the output: |n_b·l_b - n·l| <= Δn (1 + Δl) + Δl, plus the dot's
    // rounding; the clamps are 1-Lipschitz.
    let two = 2.0 + s3 * normalizer_bound(&c.normalizer);
    let dn = (s3 * en).min(two);
    let dl = (s3 * direction(c, l, r(ip))).min(two);
    let ddiff = dn * (1.0 + dl) + dl + r(c.dot);
    let dspec = match (&c.specular, h, ins.exponent) {
        (Some(sp), Some(h), Some(e)) => {
            let dh = (s3 * direction(c, h, r(ip))).min(two);
            let x = want.normal.dot(h.normalize_or_zero()).clamp(0.0, 1.0);
            let dx = dn * (1.0 + dh) + dh + r(c.dot);
            let x_max = (x + dx).min(1.0);
            let (method, n) = specular_bound(sp, c.dot, e, x_max);
            // |x_b^n - x^n| <= n·Δx·max(x_b, x)^(n-1) for n >= 1 (mean value theorem).
            let lip = if n >= 1.0 {
                n * dx * x_max.powf(n - 1.0)
            } else {
                0.0
            };
            lip.min(1.0) + method
        }
        _ => 0.0,
    };
    let lsb = c.combine.out.fmt.lsb();
    let ks = ins.ks.unwrap_or([0.0; 3]);
    // Two monotone quantizations of values dc apart differ by at most floor(dc) + 1.
    let codes = std::array::from_fn(|k| {
        let dc = ins.kd[k] * ddiff + ks[k] * dspec;
        (dc / lsb).floor() as i128 + 1
    });
    Some(UnitBound {
        want,
        normal: en,
        codes,
    })
}

/// `check_unit` over the extremes and `count` random vectors of stream `seed`: per set,
/// its name, the vectors checked, the vectors in it, and the worst normal and code errors.
fn check_sets(
    c: &Resolved,
    unit: Unit,
    seed: u64,
    count: usize,
) -> Vec<(&'static str, usize, usize, f64, i128)> {
    let mut model = Model::new(c, unit);
    let extremes: Vec<Vec<i128>> = vectors::extremes(&model)
        .into_iter()
        .map(|e| e.raws)
        .collect();
    let random = vectors::random_chunk(&model, seed, 0, count);
    let mut out = Vec::new();
    for (set, vs) in [("extremes", &extremes), ("random", &random)] {
        let (mut n, mut wn, mut wc) = (0, 0.0f64, 0);
        for raws in vs {
            if let Some((a, b)) = check_unit(c, unit, raws, &mut model) {
                n += 1;
                wn = wn.max(a);
                wc = wc.max(b);
            }
        }
        out.push((set, n, vs.len(), wn, wc));
    }
    out
}

#[test]
fn units_agree_with_the_f64_reference_within_derived_bounds() {
    for (name, c) in matrix() {
        for unit in [Unit::Phong, Unit::Proposed] {
            let mut line = format!("unit {name} {unit}:");
            for (set, n, len, wn, wc) in check_sets(&c, unit, 31, 8192) {
                assert!(
                    n * 10 >= len * 9,
                    "{name} {unit}: only {n} of {len} {set} vectors checked"
                );
                line += &format!(" {set} {n}, worst normal {wn:.2} LSB, code {wc} LSB;");
            }
            eprintln!("{line}");
        }
    }
}

// ---------------------------------------------------------------------------------------
// Vector files read by port name.

/// One port of `layout.json`, read here with serde_json rather than through the model's
/// `Layout`, so that the test shares no decoding with the model.
struct Port {
    name: String,
    width: u32,
    signed: bool,
    frac: u32,
    lsb: u32,
}

fn ports(layout: &serde_json::Value, key: &str) -> Vec<Port> {
    layout[key]
        .as_array()
        .unwrap_or_else(|| panic!("layout.json has no `{key}`"))
        .iter()
        .map(|p| Port {
            name: p["name"].as_str().unwrap().to_string(),
            width: p["width"].as_u64().unwrap() as u32,
            signed: p["signed"].as_bool().unwrap(),
            frac: p["frac"].as_u64().unwrap() as u32,
            lsb: p["lsb"].as_u64().unwrap() as u32,
        })
        .collect()
}

/// Each port's integer code in one line of a hex vector file: the line's last digit holds
/// bits 0..4, and a signed port is two's complement.
fn decode_line(line: &str, ports: &[Port]) -> std::collections::HashMap<String, (i64, u32)> {
    let bits: Vec<bool> = line
        .trim()
        .chars()
        .rev()
        .flat_map(|ch| {
            let d = ch.to_digit(16).unwrap_or_else(|| panic!("not hex: {line}"));
            (0..4).map(move |b| (d >> b) & 1 == 1)
        })
        .collect();
    ports
        .iter()
        .map(|p| {
            let mut v: i64 = 0;
            for i in (0..p.width).rev() {
                v = (v << 1) | i64::from(bits[(p.lsb + i) as usize]);
            }
            if p.signed && v >> (p.width - 1) & 1 == 1 {
                v -= 1 << p.width;
            }
            (p.name.clone(), (v, p.frac))
        })
        .collect()
}

/// Port values taken by name, each once.
struct ByName(std::collections::HashMap<String, (i64, u32)>);

impl ByName {
    fn take(&mut self, name: String) -> f64 {
        let (v, frac) = self
            .0
            .remove(&name)
            .unwrap_or_else(|| panic!("no port `{name}` in layout.json"));
        v as f64 / f64::powi(2.0, frac as i32)
    }
    fn tri(&mut self, prefix: &str) -> Tri<f64> {
        std::array::from_fn(|v| ["x", "y", "z"].map(|a| self.take(format!("{prefix}{v}_{a}"))))
    }
    fn rgb(&mut self, prefix: &str) -> [f64; 3] {
        ["r", "g", "b"].map(|ch| self.take(format!("{prefix}_{ch}")))
    }
    fn fetch<const C: usize>(
        &mut self,
        prefix: &str,
        comps: [&str; C],
        filter: Filter,
    ) -> Fetch<f64, C> {
        let (levels, corners) = match filter {
            Filter::Nearest => (1, 1),
            Filter::Bilinear => (1, 4),
            Filter::Trilinear => (2, 4),
        };
        let levels = (0..levels)
            .map(|l| Level {
                texels: ["00", "10", "01", "11"][..corners]
                    .iter()
                    .map(|t| comps.map(|c| self.take(format!("{prefix}{l}_{t}_{c}"))))
                    .collect(),
                fu: (corners == 4).then(|| self.take(format!("fu{l}"))),
                fv: (corners == 4).then(|| self.take(format!("fv{l}"))),
            })
            .collect();
        let lod = (filter == Filter::Trilinear).then(|| self.take("lod".into()));
        Fetch { levels, lod }
    }
}

/// A fragment's inputs from its ports by name, as the paper names the quantities: the
/// barycentric weights, the vertex normals, light and half vectors, the material, and the
/// unit's texture fetch. Every port of the layout must be used.
fn inputs_by_name(
    c: &Resolved,
    unit: Unit,
    ports: std::collections::HashMap<String, (i64, u32)>,
) -> FragmentInputs<f64> {
    let mut p = ByName(ports);
    let specular = c.specular.is_some();
    let filter = c.texture.filter;
    let raw = c.texture.form == hwmodel::config::TexelForm::Raw;
    let ins = FragmentInputs {
        w1: p.take("w1".into()),
        w2: p.take("w2".into()),
        n: p.tri("n"),
        l: p.tri("l"),
        h: specular.then(|| p.tri("h")),
        ka: p.rgb("ka"),
        kd: p.rgb("kd"),
        ks: specular.then(|| p.rgb("ks")),
        exponent: specular.then(|| p.take("exponent".into())),
        bump: (unit == Unit::Proposed).then(|| p.take("bump".into())),
        normal_map: (unit == Unit::Proposed && raw).then(|| p.fetch("t", ["x", "y", "z"], filter)),
        filtered_normal: (unit == Unit::Proposed && !raw)
            .then(|| ["x", "y", "z"].map(|c| p.take(format!("nt_{c}")))),
        pu: (unit == Unit::Classic).then(|| p.tri("pu")),
        pv: (unit == Unit::Classic).then(|| p.tri("pv")),
        gradient: (unit == Unit::Classic && raw).then(|| p.fetch("g", ["u", "v"], filter)),
        filtered_gradient: (unit == Unit::Classic && !raw)
            .then(|| ["u", "v"].map(|c| p.take(format!("g_{c}")))),
    };
    let mut left: Vec<&String> = p.0.keys().collect();
    left.sort();
    assert!(left.is_empty(), "{unit}: ports no quantity reads: {left:?}");
    ins
}

/// One vector file set as written for the simulators, read back by port name.
struct VectorFiles {
    inputs: Vec<Port>,
    outputs: Vec<Port>,
    lines: Vec<(String, String)>,
}

fn vector_files(c: &Resolved, unit: Unit, count: u64, seed: u64) -> VectorFiles {
    let dir = tempfile::tempdir().unwrap();
    vectors::write_set(c, unit, count, seed, dir.path(), &|_| {}).unwrap();
    let read = |f: &str| std::fs::read_to_string(dir.path().join(f)).unwrap();
    let layout: serde_json::Value = serde_json::from_str(&read("layout.json")).unwrap();
    let (inputs, outputs) = (ports(&layout, "inputs"), ports(&layout, "outputs"));
    // The fields tile the line: no gap, no overlap.
    for (ps, key) in [(&inputs, "input_bits"), (&outputs, "output_bits")] {
        let mut spans: Vec<(u32, u32)> = ps.iter().map(|p| (p.lsb, p.lsb + p.width)).collect();
        spans.sort();
        let mut end = 0;
        for (lo, hi) in spans {
            assert_eq!(lo, end, "{unit}: {key} not tiled by its ports");
            end = hi;
        }
        assert_eq!(
            u64::from(end),
            layout[key].as_u64().unwrap(),
            "{unit}: {key}"
        );
    }
    let (i, e) = (read("inputs.hex"), read("expected.hex"));
    let lines: Vec<(String, String)> = i
        .lines()
        .zip(e.lines())
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect();
    assert_eq!(lines.len() as u64, layout["vectors"].as_u64().unwrap());
    VectorFiles {
        inputs,
        outputs,
        lines,
    }
}

fn rgb_codes(line: &str, outputs: &[Port]) -> [i128; 3] {
    let mut o = decode_line(line, outputs);
    ["r", "g", "b"].map(|ch| i128::from(o.remove(ch).expect("an r, g, b output").0))
}

/// The vector files the simulators read, decoded by port name from `layout.json` with a
/// decoder of this test's own, and shaded by the reference: a port-order, naming or
/// decoding fault in `read_inputs` would be shared by the model, the RTL and the compiled
/// reading, which all read through it, but not by this reading. Every expected code is
/// within the derived bound of the reference's.
#[test]
fn vector_files_read_by_port_name_agree_with_the_reference() {
    for (name, c) in matrix() {
        for unit in [Unit::Phong, Unit::Proposed] {
            let f = vector_files(&c, unit, 3000, 41);
            let (mut n, mut worst) = (0, 0);
            for (k, (i, e)) in f.lines.iter().enumerate() {
                let ins = inputs_by_name(&c, unit, decode_line(i, &f.inputs));
                if let Some(b) = unit_bound(&c, unit, &ins) {
                    n += 1;
                    let got = rgb_codes(e, &f.outputs);
                    let what = format!("vector {k}: inputs {i} expected {e}");
                    worst = worst.max(check_codes(&c, unit, &b, got, &what));
                }
            }
            assert!(
                n * 10 >= f.lines.len() * 9,
                "{name} {unit}: only {n} of {} vectors checked",
                f.lines.len()
            );
            eprintln!("files {name} {unit}: {n} vectors by port name, worst code {worst} LSB");
        }
    }
}

/// Vectors of `unit` that leave their bounds when the ports of the vertex quantities `a`
/// and `b` are read the wrong way round, as `read_inputs` itself could do unseen, and the
/// vectors checked.
fn swapped_out_of_bounds(c: &Resolved, unit: Unit, a: &str, b: &str) -> (usize, usize) {
    let f = vector_files(c, unit, 500, 43);
    let (mut n, mut out) = (0, 0);
    for (i, e) in &f.lines {
        let mut ports = decode_line(i, &f.inputs);
        for v in 0..3 {
            for axis in ["x", "y", "z"] {
                let (pa, pb) = (format!("{a}{v}_{axis}"), format!("{b}{v}_{axis}"));
                let (va, vb) = (ports[&pa], ports[&pb]);
                ports.insert(pa, vb);
                ports.insert(pb, va);
            }
        }
        let ins = inputs_by_name(c, unit, ports);
        if let Some(bound) = unit_bound(c, unit, &ins) {
            n += 1;
            let want = reference::output_codes(c, &bound.want);
            let got = rgb_codes(e, &f.outputs);
            out += usize::from((0..3).any(|k| (got[k] - want[k]).abs() > bound.codes[k]));
        }
    }
    (out, n)
}

/// The readings above have teeth: with the light and half vectors swapped (phong), or
/// the surface derivatives Pu and Pv (classic), over a third of the vectors leave
/// their bounds (measured 442 of 518 and 265 of 515).
#[test]
fn a_swapped_port_pair_leaves_the_bounds() {
    let (_, large) = matrix().swap_remove(5);
    for (c, unit, a, b) in [
        (large, Unit::Phong, "l", "h"),
        (shipped("default"), Unit::Classic, "pu", "pv"),
    ] {
        let (out, n) = swapped_out_of_bounds(&c, unit, a, b);
        eprintln!(
            "{} {unit}, {a} and {b} swapped: {out} of {n} vectors out of bounds",
            c.name
        );
        assert!(
            n >= 400 && out * 3 > n,
            "{unit}: {out} of {n} vectors out of bounds"
        );
    }
}

fn shipped(name: &str) -> Resolved {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs");
    config::load(std::path::Path::new(&format!("{root}/{name}.toml")))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// The classic unit against `reference::shade` with bounds derived from its formats
/// (`classic_before_normalizer`, then the normalizer and the rest as for the others), on
/// the shipped configs that build it: the model's readings, and the vector files by port
/// name.
#[test]
fn classic_unit_agrees_with_the_f64_reference_within_derived_bounds() {
    for (name, median_at_most) in [
        ("minimal", None),
        ("default", Some(4)),
        ("wide", Some(8)),
        ("texel8", Some(4)),
    ] {
        let c = shipped(name);
        let random = vectors::random_chunk(&Model::new(&c, Unit::Classic), 37, 0, 8192);
        let mut line = format!("classic {name}:");
        for (set, n, len, wn, wc) in check_sets(&c, Unit::Classic, 37, 8192) {
            line += &format!(" {set} {n} of {len}, worst normal {wn:.2} LSB, code {wc} LSB;");
        }
        // The bounds bite: the median vector's widest channel bound, in output LSBs
        // (measured 3, 6 and 3). At minimal (4-bit colour from 6-bit vectors) the
        // propagated bound is wider than the output range (median 53 LSB of 15), so there
        // only the measured threshold of model_bounds.rs holds the unit.
        let mut widest: Vec<i128> = random
            .iter()
            .filter_map(|raws| {
                let ins = read_inputs(&mut RealSource::new(raws), &c, Unit::Classic);
                unit_bound(&c, Unit::Classic, &ins).map(|b| b.codes.into_iter().max().unwrap())
            })
            .collect();
        widest.sort();
        let median = widest[widest.len() / 2];
        line += &format!(" median bound {median} LSB;");
        if let Some(most) = median_at_most {
            assert!(median <= most, "{line}");
        }
        let f = vector_files(&c, Unit::Classic, 2000, 47);
        let mut n = 0;
        for (k, (i, e)) in f.lines.iter().enumerate() {
            let ins = inputs_by_name(&c, Unit::Classic, decode_line(i, &f.inputs));
            if let Some(b) = unit_bound(&c, Unit::Classic, &ins) {
                n += 1;
                let got = rgb_codes(e, &f.outputs);
                check_codes(
                    &c,
                    Unit::Classic,
                    &b,
                    got,
                    &format!("vector {k}: inputs {i}"),
                );
            }
        }
        line += &format!(" files {n} of {}", f.lines.len());
        eprintln!("{line}");
    }
}
