//! Bad input is an error naming the place, or a warning naming the station; degenerate motions too.

use crate::synth::{BENCH_NOISE, Noise, eye_in_hand};
use cellscan_calib::{
    CalibError, HandEyeParams, Mount, Station, Warning, calibrate, parse_stations,
};
use cellscan_geom::{Iso3, LengthUnit, Quat, Vec3, format_pose_json, pose_difference};
use nalgebra::{Quaternion, Translation3, Unit};

const EXACT: Noise = Noise {
    rot_deg: 0.0,
    trans_m: 0.0,
};

/// Stations whose flange rotations are `rotations` (about the base), for a fixed X and target.
fn stations_with(rotations: &[Quat]) -> Vec<Station> {
    let x = Iso3::new(Vec3::new(0.02, -0.03, 0.1), Vec3::new(0.2, -0.1, 0.3));
    let y = Iso3::translation(0.7, 0.0, 0.0);
    rotations
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let t = Translation3::new(0.4 + 0.05 * i as f64, 0.1 * (i as f64).sin(), 0.5);
            let base_from_flange = Iso3::from_parts(t, *r);
            Station {
                base_from_flange,
                camera_from_target: (base_from_flange * x).inverse() * y,
            }
        })
        .collect()
}

#[test]
fn fewer_than_two_stations_is_an_error() {
    let s = eye_in_hand(1, 1, EXACT);
    let e = calibrate(&s.stations, Mount::EyeInHand, &HandEyeParams::default()).unwrap_err();
    assert!(
        matches!(e, CalibError::TooFewStations { needed: 2, got: 1 }),
        "{e}"
    );
    // Identical stations are dropped with a warning each, and then too few remain.
    let same = vec![s.stations[0]; 4];
    let e = calibrate(&same, Mount::EyeInHand, &HandEyeParams::default()).unwrap_err();
    assert!(
        matches!(e, CalibError::TooFewStations { got: 1, .. }),
        "{e}"
    );
}

#[test]
fn duplicate_stations_are_dropped_with_a_warning() {
    let mut s = eye_in_hand(2, 8, EXACT).stations;
    s.push(s[3]);
    let r = calibrate(&s, Mount::EyeInHand, &HandEyeParams::default()).unwrap();
    assert!(r.warnings.contains(&Warning::DuplicateStation {
        index: 8,
        duplicate_of: 3
    }));
    assert_eq!(r.stations.len(), 8);
}

#[test]
fn a_non_unit_rotation_is_not_rigid() {
    let mut s = eye_in_hand(3, 6, EXACT).stations;
    s[2].camera_from_target.rotation = Unit::new_unchecked(Quaternion::new(1.2, 0.0, 0.0, 0.0));
    let e = calibrate(&s, Mount::EyeInHand, &HandEyeParams::default()).unwrap_err();
    assert!(
        matches!(
            e,
            CalibError::NotRigid {
                station: 2,
                field: "camera_from_target",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn rotations_about_one_axis_are_an_error_and_nearly_parallel_ones_a_warning() {
    let about_z: Vec<Quat> = (0..6)
        .map(|i| Quat::from_axis_angle(&Vec3::z_axis(), 0.4 * i as f64))
        .collect();
    let e = calibrate(
        &stations_with(&about_z),
        Mount::EyeInHand,
        &HandEyeParams::default(),
    )
    .unwrap_err();
    assert!(
        matches!(e, CalibError::Degenerate { .. }) && e.to_string().contains("one axis"),
        "{e}"
    );
    // Two stations: a single motion, a single axis.
    let e = calibrate(
        &stations_with(&about_z[..2]),
        Mount::EyeInHand,
        &HandEyeParams::default(),
    )
    .unwrap_err();
    assert!(matches!(e, CalibError::Degenerate { .. }), "{e}");
    // Axes within about a degree of z: solvable, but warned.
    let near_z: Vec<Quat> = (0..6)
        .map(|i| {
            let tilt = Vec3::new(0.02 * (i as f64).cos(), 0.02 * (i as f64).sin(), 1.0);
            Quat::from_axis_angle(&Unit::new_normalize(tilt), 0.4 * i as f64)
        })
        .collect();
    let r = calibrate(
        &stations_with(&near_z),
        Mount::EyeInHand,
        &HandEyeParams::default(),
    )
    .unwrap();
    assert!(
        r.warnings
            .iter()
            .any(|w| matches!(w, Warning::NearlyParallelAxes { .. })),
        "{:?}",
        r.warnings
    );
}

#[test]
fn small_rotations_and_few_stations_are_warned() {
    let small: Vec<Quat> = [Vec3::x(), Vec3::y(), Vec3::z()]
        .iter()
        .map(|a| Quat::from_scaled_axis(a * 3f64.to_radians()))
        .collect();
    let r = calibrate(
        &stations_with(&small),
        Mount::EyeInHand,
        &HandEyeParams::default(),
    )
    .unwrap();
    assert!(
        r.warnings
            .iter()
            .any(|w| matches!(w, Warning::SmallRotation { .. })),
        "{:?}",
        r.warnings
    );
    assert!(r.warnings.contains(&Warning::FewStations { got: 3 }));
}

#[test]
fn an_outlier_station_is_named_and_does_not_spoil_the_answer() {
    let mut s = eye_in_hand(11, 15, BENCH_NOISE);
    let bad = &mut s.stations[7].camera_from_target;
    bad.rotation = Quat::from_scaled_axis(Vec3::new(0.0, 3f64.to_radians(), 0.0)) * bad.rotation;
    bad.translation.vector.x += 0.01;
    let r = calibrate(&s.stations, Mount::EyeInHand, &HandEyeParams::default()).unwrap();
    let outliers: Vec<usize> = r
        .warnings
        .iter()
        .filter_map(|w| match w {
            Warning::OutlierStation { index, .. } => Some(*index),
            _ => None,
        })
        .collect();
    assert_eq!(outliers, vec![7], "{:?}", r.warnings);
    let d = pose_difference(&r.hand_eye.camera_transform(), &s.x);
    assert!(
        d.rotation_rad.to_degrees() < 0.25 && d.translation_m < 0.002,
        "{d:?}"
    );
    assert!(r.stations[7].weight < 0.5);
}

#[test]
fn station_files_name_the_bad_place() {
    let good = format_pose_json(&Iso3::translation(0.1, 0.0, 0.0), None);
    let scaled = r#"{"matrix": [[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}"#;
    let text = format!(
        r#"{{"stations": [{{"base_from_flange": {good}, "camera_from_target": {good}}},
                         {{"base_from_flange": {good}, "camera_from_target": {scaled}}}]}}"#
    );
    let e = parse_stations(&text, "pairs.json", LengthUnit::Metre).unwrap_err();
    assert!(
        e.to_string()
            .contains("pairs.json: stations[1].camera_from_target"),
        "{e}"
    );
    let e = parse_stations(
        "{\"stations\": [\n  {\"base_from_flange\": }\n]}",
        "p.json",
        LengthUnit::Metre,
    )
    .unwrap_err();
    assert!(matches!(e, CalibError::Syntax { line: 2, .. }), "{e}");
    let e =
        parse_stations("unit = \"mm\"\n[[stations]\n", "p.toml", LengthUnit::Metre).unwrap_err();
    assert!(matches!(e, CalibError::Syntax { line: 2, .. }), "{e}");
    let e = parse_stations(
        "{\"stations\": [{\"camera_from_target\": {}}]}",
        "p.json",
        LengthUnit::Metre,
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("stations[0].base_from_flange"),
        "{e}"
    );
    let e = parse_stations(
        "{\"unit\": \"furlong\", \"stations\": []}",
        "p.json",
        LengthUnit::Metre,
    )
    .unwrap_err();
    assert!(e.to_string().contains("unit"), "{e}");
}

#[test]
fn a_weakly_determined_direction_is_warned_and_named() {
    // Rotations within about 6 degrees of z, with the benchmark's noise on the target poses: X's
    // translation along z is poorly determined.
    let near_z: Vec<Quat> = (0..12)
        .map(|i| {
            let tilt = Vec3::new(0.1 * (i as f64).cos(), 0.1 * (i as f64).sin(), 1.0);
            Quat::from_axis_angle(&Unit::new_normalize(tilt), 0.25 * i as f64 - 1.2)
        })
        .collect();
    let mut rng = crate::synth::Rng::new(5);
    let noisy: Vec<Station> = stations_with(&near_z)
        .into_iter()
        .map(|s| {
            let r = Quat::from_scaled_axis(rng.normal3(BENCH_NOISE.rot_deg.to_radians()));
            let t = rng.normal3(BENCH_NOISE.trans_m);
            let c = s.camera_from_target;
            Station {
                camera_from_target: Iso3::from_parts(
                    Translation3::from(c.translation.vector + t),
                    r * c.rotation,
                ),
                ..s
            }
        })
        .collect();
    let r = calibrate(&noisy, Mount::EyeInHand, &HandEyeParams::default()).unwrap();
    let weak = r.warnings.iter().find_map(|w| match w {
        Warning::WeakDirection {
            translation_mm,
            translation_axis,
            ..
        } => Some((*translation_mm, *translation_axis)),
        _ => None,
    });
    let Some((mm, axis)) = weak else {
        panic!("{:?}", r.warnings)
    };
    println!("weak direction: {mm:.2} mm along {axis:?}");
    assert!(mm > 1.0 && axis[2].abs() > 0.9, "{mm} {axis:?}");
    // Well-spread rotations with the same noise: no warning.
    let s = eye_in_hand(7, 15, BENCH_NOISE);
    let r = calibrate(&s.stations, Mount::EyeInHand, &HandEyeParams::default()).unwrap();
    assert!(
        !r.warnings
            .iter()
            .any(|w| matches!(w, Warning::WeakDirection { .. })),
        "{:?}",
        r.warnings
    );
}
