//! cellscan-calib's OpenCV FileStorage YAML reader, and the hand-eye pair files built on it.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Some(text) = cellscan_fuzz::text(data) else {
        return;
    };
    let _ = cellscan_calib::parse_opencv_yaml(text, "fuzz.yml");
    let _ = cellscan_calib::parse_camodocal_stations(text, "fuzz.yml");
});
