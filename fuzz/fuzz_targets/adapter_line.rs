#![no_main]
// The body and its oracle: versor::fuzzing::adapter_line.
libfuzzer_sys::fuzz_target!(|data: &[u8]| versor::fuzzing::adapter_line(data));
