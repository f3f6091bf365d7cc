#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| umbra_fuzz::pddl_domain(data));
