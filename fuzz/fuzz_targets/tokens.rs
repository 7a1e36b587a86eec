#![no_main]
// The body and its oracle: versor::fuzzing::tokens.
libfuzzer_sys::fuzz_target!(|data: &[u8]| versor::fuzzing::tokens(data));
