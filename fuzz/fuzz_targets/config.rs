#![no_main]
// The body and its oracle: versor::fuzzing::config.
libfuzzer_sys::fuzz_target!(|data: &[u8]| versor::fuzzing::config(data));
