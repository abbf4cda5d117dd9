//! Fuzz target: every wire decoder (each message kind), then the networks a decoded snapshot holds.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| trgail::fuzz::wire(data));
