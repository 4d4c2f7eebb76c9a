//! Calibration runs of the delay model: each case of [`rtlgen::delay`] synthesized alone
//! and timed by ABC, beside the model's delay for it. The model itself is data in
//! `rtlgen`; only the measurement needs the tools.

use rtlgen::delay::{Case, Measured};

/// Synthesize each case alone (two at a time) and time it with ABC's `stime`, beside the
/// model's delay for it.
pub fn measure(
    cases: &[Case],
    cfg: &hwmodel::Resolved,
    liberty: &crate::liberty::Liberty,
    work: &std::path::Path,
) -> Result<Vec<Measured>, crate::synth::SynthError> {
    let queue = std::sync::Mutex::new((0..cases.len()).collect::<Vec<_>>());
    let out = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| loop {
                let Some(k) = queue.lock().expect("queue").pop() else {
                    break;
                };
                let c = &cases[k];
                let sched = rtlgen::pipeline::Schedule::combinational(&c.net);
                let rtl = rtlgen::verilog::emit_scheduled(cfg, &c.net, sched.clone());
                let r = crate::synth::synthesize(
                    &rtl.files,
                    &rtl.top,
                    liberty,
                    &work.join(format!("case{k:03}")),
                )
                .map(|cost| Measured {
                    name: c.name.clone(),
                    model_ps: sched.unpipelined_ps,
                    abc_ps: cost.delay_ps,
                });
                out.lock().expect("results").push((k, r));
            });
        }
    });
    let mut v = out.into_inner().expect("results");
    v.sort_by_key(|(k, _)| *k);
    v.into_iter().map(|(_, r)| r).collect()
}
