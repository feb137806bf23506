//! The PLY reader on arbitrary bytes.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    cellscan_fuzz::read_and_check("fuzz.ply", data);
});
