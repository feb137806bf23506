//! The E57 reader on arbitrary bytes, and on the same bytes with valid pages (length, page size
//! and checksums fixed up), so mutations of the XML and the binary sections reach the parser.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    cellscan_fuzz::read_and_check("fuzz.e57", data);
    if let Some(fixed) = cellscan_fuzz::e57_fix_pages(data) {
        cellscan_fuzz::read_and_check("fuzz.e57", &fixed);
    }
});
