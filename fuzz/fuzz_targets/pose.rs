//! cellscan-geom's pose-file parser (JSON forms and the 4x4 text matrix) on arbitrary text.
#![no_main]

use cellscan_geom::LengthUnit;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Some(text) = cellscan_fuzz::text(data) else {
        return;
    };
    if let Ok(pose) = cellscan_geom::parse_pose(text) {
        let m = pose.in_metres(LengthUnit::Millimetre);
        assert!(
            m.translation.vector.iter().all(|c| c.is_finite()),
            "a pose was read with a non-finite translation: {m:?}"
        );
    }
});
