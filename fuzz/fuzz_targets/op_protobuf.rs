#![no_main]
// The body and its oracle: versor::fuzzing::op_protobuf.
libfuzzer_sys::fuzz_target!(|data: &[u8]| versor::fuzzing::op_protobuf(data));
