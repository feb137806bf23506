//! cellscan-calib's hand-eye station file (JSON or TOML) on arbitrary text.
#![no_main]

use cellscan_geom::LengthUnit;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Some(text) = cellscan_fuzz::text(data) else {
        return;
    };
    if let Ok(set) = cellscan_calib::parse_stations(text, "fuzz.json", LengthUnit::Metre) {
        assert_eq!(set.stations.len(), set.names.len(), "one name per station");
    }
});
