//! The full calibration (solvers + refinement) on synthetic ground truth, both mounts.

use crate::synth::{BENCH_NOISE, setup, with_robot_rotation_noise};
use cellscan_calib::{Chain, HandEyeParams, Method, Mount, NoiseModel, RefineParams, calibrate};
use cellscan_geom::pose_difference;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn refinement_beats_the_closed_form_solvers_on_bench_noise() {
    for mount in [Mount::EyeInHand, Mount::EyeToHand] {
        let (mut rot, mut tra) = (Vec::new(), Vec::new());
        let (mut park_rot, mut park_tra) = (Vec::new(), Vec::new());
        for seed in 0..30 {
            let s = setup(mount, 1000 + seed, 15, BENCH_NOISE);
            let report = calibrate(&s.stations, mount, &HandEyeParams::default()).unwrap();
            let d = pose_difference(&report.hand_eye.camera_transform(), &s.x);
            rot.push(d.rotation_rad.to_degrees());
            tra.push(d.translation_m * 1e3);
            let (x, _) = Method::ParkMartin
                .solve(&Chain::new(mount, &s.stations))
                .unwrap();
            let p = pose_difference(&x, &s.x);
            park_rot.push(p.rotation_rad.to_degrees());
            park_tra.push(p.translation_m * 1e3);
            let dy = pose_difference(&report.hand_eye.target_transform(), &s.y);
            assert!(
                dy.rotation_rad.to_degrees() < 0.2 && dy.translation_m < 0.003,
                "{dy:?}"
            );
            assert!(report.refined.as_ref().unwrap().converged);
        }
        let (mr, mt, pr, pt) = (median(rot), median(tra), median(park_rot), median(park_tra));
        eprintln!("{mount:?}: refined {mr:.4} deg {mt:.3} mm, park {pr:.4} deg {pt:.3} mm");
        // The station cost is the ML estimate: clearly better in translation, on par in rotation.
        assert!(
            mr <= pr * 1.15 && mt <= pt,
            "{mount:?}: refined {mr} {mt} vs park {pr} {pt}"
        );
        assert!(mr < 0.1 && mt < 1.0);
    }
}

#[test]
fn iterated_noise_estimates_land_on_the_true_noise() {
    let params = HandEyeParams {
        refine: Some(RefineParams {
            sigma_rounds: 10,
            ..RefineParams::default()
        }),
        ..HandEyeParams::default()
    };
    let (mut rot, mut tra) = (0.0, 0.0);
    let seeds = 6;
    for seed in 0..seeds {
        let s = setup(Mount::EyeInHand, 2000 + seed, 60, BENCH_NOISE);
        let report = calibrate(&s.stations, Mount::EyeInHand, &params).unwrap();
        let r = report.refined.unwrap();
        rot += r.rotation_sigma_rad.to_degrees() / BENCH_NOISE.rot_deg / seeds as f64;
        tra += r.translation_sigma_m / BENCH_NOISE.trans_m / seeds as f64;
    }
    eprintln!("sigma estimated / true: rotation {rot:.3}, translation {tra:.3}");
    assert!(
        (0.85..1.15).contains(&rot) && (0.85..1.15).contains(&tra),
        "{rot} {tra}"
    );
}

#[test]
fn station_scores_are_6d_normal_norms_whatever_the_leverage() {
    // One geometry of 5 stations, 400 draws of the bench's noise on its true target poses, the true
    // noise given. A plain normalized residual of a fitted station has E|r|² = 6 (1 − h_i) with h_i its
    // share of the 12 unknowns (2.4 on average here, and more or less by station); studentized, every
    // station's score² averages 6.
    let given = HandEyeParams {
        refine: Some(RefineParams {
            rotation_sigma_rad: Some(0.1f64.to_radians()),
            translation_sigma_m: Some(0.0005),
            reject_score: None,
            ..RefineParams::default()
        }),
        ..HandEyeParams::default()
    };
    let exact = setup(
        Mount::EyeInHand,
        6000,
        5,
        crate::synth::Noise {
            rot_deg: 0.0,
            trans_m: 0.0,
        },
    );
    let draws = 400;
    let mut sums = vec![0.0; exact.stations.len()];
    let mut rng = crate::synth::Rng::new(6001);
    for _ in 0..draws {
        let stations: Vec<_> = exact
            .stations
            .iter()
            .map(|s| cellscan_calib::Station {
                camera_from_target: crate::synth::add_noise(
                    &mut rng,
                    &s.camera_from_target,
                    BENCH_NOISE,
                ),
                ..*s
            })
            .collect();
        let report = calibrate(&stations, Mount::EyeInHand, &given).unwrap();
        for (sum, st) in sums.iter_mut().zip(&report.stations) {
            *sum += st.score * st.score;
        }
    }
    for (i, sum) in sums.iter().enumerate() {
        let mean = sum / draws as f64;
        assert!((mean - 6.0).abs() < 0.6, "station {i}: mean score² {mean}");
    }
}

#[test]
fn the_outlier_test_seldom_rejects_a_station_of_pure_gaussian_noise() {
    // Scores are studentized and corrected for the fitted noise: 20 of these 600 trials lose a good
    // station; with plain normalized residuals 28 did (and 43 of peer_bench's 1000 at seeds 0-9, 19 now).
    let trials: usize = 600;
    let (mut rejected, mut reported) = (0, 0);
    for seed in 0..trials as u64 {
        let s = setup(Mount::EyeInHand, 5000 + seed, 8, BENCH_NOISE);
        let report = calibrate(&s.stations, Mount::EyeInHand, &HandEyeParams::default()).unwrap();
        let weights = &report.refined.as_ref().unwrap().weights;
        rejected += usize::from(weights.contains(&0.0));
        reported += usize::from(
            report
                .warnings
                .iter()
                .any(|w| matches!(w, cellscan_calib::Warning::OutlierStation { .. })),
        );
    }
    // A score of 5 under a noise estimated from 8 stations: about 0.35 % per station (an F tail, not
    // the χ² one of a known noise), 2.8 % per trial.
    assert!(rejected * 100 <= 4 * trials, "{rejected} of {trials}");
    assert!(reported * 100 <= 4 * trials, "{reported} of {trials}");
}

#[test]
fn a_robot_with_orientation_error_gets_its_lever_arms() {
    // 0.2° of flange orientation error on top of the bench's target noise. A single camera-frame
    // covariance cannot describe it (the error reaches the camera through each station's lever arm);
    // the with-robot model can.
    let isotropic = HandEyeParams {
        refine: Some(RefineParams {
            noise_model: Some(NoiseModel::Isotropic),
            ..RefineParams::default()
        }),
        ..HandEyeParams::default()
    };
    for mount in [Mount::EyeInHand, Mount::EyeToHand] {
        let (mut ours, mut iso, mut sigma) = ((0.0, 0.0), (0.0, 0.0), Vec::new());
        let mut chosen = 0;
        let seeds: usize = 30;
        for seed in 0..seeds as u64 {
            let s =
                with_robot_rotation_noise(setup(mount, 7000 + seed, 15, BENCH_NOISE), seed, 0.2);
            let error = |params: &HandEyeParams| {
                let r = calibrate(&s.stations, mount, params).unwrap();
                let d = pose_difference(&r.hand_eye.camera_transform(), &s.x);
                (
                    d.rotation_rad.to_degrees(),
                    d.translation_m * 1e3,
                    r.refined.unwrap().noise,
                )
            };
            let (r, t, noise) = error(&HandEyeParams::default());
            ours = (ours.0 + r, ours.1 + t);
            if let Some(s) = noise.robot_rotation_sigma_rad {
                chosen += 1;
                sigma.push(s.to_degrees());
            }
            let (r, t, _) = error(&isotropic);
            iso = (iso.0 + r, iso.1 + t);
        }
        let n = seeds as f64;
        let (ours, iso) = ((ours.0 / n, ours.1 / n), (iso.0 / n, iso.1 / n));
        let robot_sigma = median(sigma);
        eprintln!(
            "{mount:?}: mean error {ours:?} vs isotropic {iso:?}; with-robot chosen {chosen}/{seeds}, robot sigma {robot_sigma:.3} deg"
        );
        if mount == Mount::EyeInHand {
            // The flange-to-target lever arm is 0.35-0.6 m: measured 0.107° / 0.54 mm vs 0.163° / 1.16 mm.
            assert!(chosen * 10 >= seeds * 9, "{chosen}");
            assert!((robot_sigma / 0.2 - 1.0).abs() < 0.25, "{robot_sigma}");
            assert!(
                ours.0 < 0.8 * iso.0 && ours.1 < 0.6 * iso.1,
                "{ours:?} vs {iso:?}"
            );
        } else {
            // The target rides on the flange (lever arm about 0.1 m): the flange's error looks like
            // more target rotation noise, and the model is chosen only when the data tell.
            assert!(
                ours.0 < 1.02 * iso.0 && ours.1 < 1.02 * iso.1,
                "{ours:?} vs {iso:?}"
            );
        }
    }
}
