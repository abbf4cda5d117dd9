//! Fuzz target: the MCAP log reader: scan, metadata, every message decoded.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| trgail::fuzz::mcap_log(data));
