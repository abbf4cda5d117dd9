//! Fuzz target: the policy-file loader (safetensors + metadata), then the policy run once.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| trgail::fuzz::policy_file(data));
