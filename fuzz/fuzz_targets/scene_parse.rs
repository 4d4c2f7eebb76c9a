#![no_main]
//! libFuzzer target: see `fuzzing::scene_parse`.
libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzzing::scene_parse(data));
