#![no_main]
// The body and its oracle: versor::fuzzing::npy.
libfuzzer_sys::fuzz_target!(|data: &[u8]| versor::fuzzing::npy(data));
