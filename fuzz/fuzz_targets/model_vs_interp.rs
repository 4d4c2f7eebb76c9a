#![no_main]
//! libFuzzer target: see `fuzzing::model_vs_interp`.
libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzzing::model_vs_interp(data));
