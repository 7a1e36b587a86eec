#![no_main]
// The body and its oracle: versor::fuzzing::op_json.
libfuzzer_sys::fuzz_target!(|data: &[u8]| versor::fuzzing::op_json(data));
