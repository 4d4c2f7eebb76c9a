#![no_main]
//! libFuzzer target: see `fuzzing::config_parse`.
libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzzing::config_parse(data));
