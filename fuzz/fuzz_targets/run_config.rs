//! Fuzz target: the run-config TOML parser and its validation.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| trgail::fuzz::run_config(data));
