#![no_main]
// The body and its oracle: versor::fuzzing::npz.
libfuzzer_sys::fuzz_target!(|data: &[u8]| versor::fuzzing::npz(data));
