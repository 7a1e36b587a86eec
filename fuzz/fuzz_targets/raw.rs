#![no_main]
// The body and its oracle: versor::fuzzing::raw.
libfuzzer_sys::fuzz_target!(|data: &[u8]| versor::fuzzing::raw(data));
