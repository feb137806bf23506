//! cellscan-bag's robot pose log (time + pose per row, three-angle or quaternion rows, vendor
//! conventions) on arbitrary text.
#![no_main]

use cellscan_geom::LengthUnit;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Some(text) = cellscan_fuzz::text(data) else {
        return;
    };
    for convention in [None, Some("dobot"), Some("kuka")] {
        if let Ok(p) = cellscan_bag::RobotPoses::parse(text, convention, LengthUnit::Millimetre) {
            assert!(!p.poses.is_empty(), "a pose log was read with no rows");
            assert!(p.poses.len() == p.times_s.len() && p.poses.len() == p.lines.len());
            assert!(
                p.times_s.windows(2).all(|w| w[0] <= w[1]),
                "times are not sorted: {:?}",
                p.times_s
            );
        }
    }
});
