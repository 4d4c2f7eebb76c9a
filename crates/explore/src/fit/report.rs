//! `fit`'s printed summary and the value-range table.

use super::*;

pub fn summary(o: &FitOpts, r: &FitResult) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "fitted {} unit -> {}: max {} LSB, PSNR {:.2} dB, {:.0} GE (default {:.0} GE: saves {:.0} GE, {:.1}%; the default gives {}), {} trials, {} vectors bit-exact in Verilator",
        r.unit,
        o.out.display(),
        r.max_lsb,
        r.psnr,
        r.ge,
        r.default_ge,
        r.default_ge - r.ge,
        100.0 * (r.default_ge - r.ge) / r.default_ge,
        r.default_verdict,
        r.trials,
        r.rtl_vectors
    );
    if let Some(c) = r.clock_ps {
        let _ = writeln!(
            s,
            "pipelined for a {c} ps clock: {} register stage(s), {:.0} ps a stage by the delay model (`bumpmux area` measures it on Yosys's netlists)",
            r.latency, r.model_stage_ps
        );
    }
    s += &ranges_markdown(r);
    s
}

/// The measured ranges: each format key, then each labelled node.
pub fn ranges_markdown(r: &FitResult) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "\n| format key | format | nodes | measured min | measured max | spare integer bits |"
    );
    let _ = writeln!(s, "|---|---|---:|---:|---:|---:|");
    for k in &r.ranges {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.5} | {:.5} | {} |",
            k.key, k.format, k.nodes, k.lo, k.hi, k.spare_int_bits
        );
    }
    let _ = writeln!(
        s,
        "\n| block | node | format | measured min | measured max |"
    );
    let _ = writeln!(s, "|---|---|---|---:|---:|");
    for n in &r.labelled {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.6} | {:.6} |",
            n.block, n.label, n.format, n.lo, n.hi
        );
    }
    s
}
