#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| umbra_fuzz::kb_file(data));
