//! Which vector unit the batch readings may use, probed once. The batch loops (the
//! compiled netlist reading, the input quantizers) are compiled for AVX-512 and AVX2 as
//! well as the baseline and picked at run time, so one binary runs on any x86-64 and uses
//! what the machine has. `BUMPMUX_NO_SIMD` (any value) forces the baseline, to compare.

/// The vector level: 2 with AVX-512 (F, DQ, VL, BW), 1 with AVX2, 0 otherwise.
pub fn level() -> u8 {
    static LEVEL: std::sync::OnceLock<u8> = std::sync::OnceLock::new();
    *LEVEL.get_or_init(probe)
}

#[cfg(target_arch = "x86_64")]
fn probe() -> u8 {
    if std::env::var_os("BUMPMUX_NO_SIMD").is_some() {
        0
    } else if is_x86_feature_detected!("avx512f")
        && is_x86_feature_detected!("avx512dq")
        && is_x86_feature_detected!("avx512vl")
        && is_x86_feature_detected!("avx512bw")
    {
        2
    } else if is_x86_feature_detected!("avx2") {
        1
    } else {
        0
    }
}

#[cfg(not(target_arch = "x86_64"))]
fn probe() -> u8 {
    0
}

/// The name of the level in use, for reports.
pub fn name() -> &'static str {
    match level() {
        2 => "AVX-512",
        1 => "AVX2",
        _ => "baseline",
    }
}
