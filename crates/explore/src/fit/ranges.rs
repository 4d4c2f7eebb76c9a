//! Step 2 of `fit`: the value range each format and named node holds over the scenes'
//! fragments, and whether a narrower format still covers it.

use super::*;

/// The value range one config key's nodes see over the scenes' fragments, in real terms.
/// For a requantized format it is the range of the values *before* requantization, so a
/// format that relies on saturation shows it.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct KeyRange {
    pub key: String,
    pub format: String,
    /// Whether the format is signed (the narrower candidate keeps it).
    #[serde(default)]
    pub signed: bool,
    pub nodes: usize,
    pub lo: f64,
    pub hi: f64,
    /// Integer bits the format has that the measured range never uses.
    pub spare_int_bits: u32,
}

/// A labelled node's measured range, e.g. the smallest |v|² a normalizer sees.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct NodeRange {
    pub block: String,
    pub label: String,
    pub format: String,
    pub lo: f64,
    pub hi: f64,
}

pub(super) fn real(raw: i128, frac: i32) -> f64 {
    raw as f64 * 2f64.powi(-frac)
}

/// Does a `width`-bit format with `frac` fraction bits hold [lo, hi] without saturating?
pub(super) fn covers(signed: bool, width: i64, frac: i64, lo: f64, hi: f64) -> bool {
    let Ok(f) = hwmodel::fixed::Format::new(signed, width, frac, "candidate") else {
        return false;
    };
    let scale = 2f64.powi(frac as i32);
    (lo * scale).floor() >= f.min_raw() as f64 && (hi * scale).ceil() <= f.max_raw() as f64
}

/// The nodes whose values a config key's format must hold, each with its fraction bits:
/// the operand of every requantization into the key's format, and every table lookup
/// and input port that carries the key. The trace records each node's key, so two keys
/// with equal formats in one block never share nodes.
pub(super) fn key_nodes(net: &ir::Netlist, key: &str) -> Vec<(usize, i32)> {
    net.nodes
        .iter()
        .enumerate()
        .filter(|(_, n)| n.key == Some(key))
        .map(|(id, n)| match n.op {
            ir::Op::Requant(x, _) => (x, net.nodes[x].fmt.frac()),
            _ => (id, n.fmt.frac()),
        })
        .collect()
}

/// Run the scenes' fragments through the unit's netlist, recording every node's range.
pub(super) fn measure_ranges(
    cfg: &Resolved,
    unit: Unit,
    scenes: &[scene::render::Staged],
) -> Result<(Vec<KeyRange>, Vec<NodeRange>)> {
    let net = ir::Netlist::build(cfg, unit)?;
    let mut interp = ir::compiled::Compiled::for_ranges(&net);
    let mut ranges = ir::compiled::Ranges::new(&net);
    for sc in scenes {
        let prep = sc.prepare(cfg)?;
        for chunk in prep.vectors(unit).chunks(8192) {
            interp.eval_ranges(chunk, &mut ranges);
        }
    }
    let mut keys = Vec::new();
    for fk in cfg.format_keys() {
        let (mut lo, mut hi, mut n) = (f64::INFINITY, f64::NEG_INFINITY, 0);
        for (src, frac) in key_nodes(&net, fk.key) {
            if let Some((a, b)) = ranges.0[src] {
                lo = lo.min(real(a, frac));
                hi = hi.max(real(b, frac));
                n += 1;
            }
        }
        if n == 0 {
            continue;
        }
        let (w, f) = (fk.fmt.width() as i64, fk.fmt.frac() as i64);
        let mut spare = 0;
        while w - spare > 1 && covers(fk.fmt.signed, w - spare - 1, f, lo, hi) {
            spare += 1;
        }
        keys.push(KeyRange {
            key: fk.key.to_string(),
            format: fk.fmt.to_string(),
            signed: fk.fmt.signed,
            nodes: n,
            lo,
            hi,
            spare_int_bits: spare as u32,
        });
    }
    let mut labelled: Vec<NodeRange> = Vec::new();
    for (id, node) in net.nodes.iter().enumerate() {
        let (Some(label), Some((a, b))) = (&node.label, ranges.0[id]) else {
            continue;
        };
        let block = net.blocks[node.block].kind.to_string();
        let (lo, hi) = (real(a, node.fmt.frac()), real(b, node.fmt.frac()));
        // Instances of one block (three normalizers) share a row.
        match labelled
            .iter_mut()
            .find(|r| r.block == block && &r.label == label)
        {
            Some(r) => {
                r.lo = r.lo.min(lo);
                r.hi = r.hi.max(hi);
            }
            None => labelled.push(NodeRange {
                block,
                label: label.clone(),
                format: node.fmt.to_string(),
                lo,
                hi,
            }),
        }
    }
    Ok((keys, labelled))
}
