//! Why the published CamOdoCal answer and ours differ on ../shared/data/handeye_camodocal, in figures:
//! is it the data (a flat direction the two answers lie along) or the estimator?
//!
//! CamOdoCal's pipeline, reproduced: motions relative to station 0 (`A_i = T1_0⁻¹ T1_i`,
//! `B_i = T2_0⁻¹ T2_i`), Ceres on `½ Σ |log(dq(A_i)⁻¹ dq(X) dq(B_i) dq(X)⁻¹)|⁴`. Its logged start
//! ("Before refinement", ~98° from the answer) has the logged initial cost 13.67791 under these motions,
//! and minimising from there lands on the published answer (camodocal.rs checks the final cost). The
//! station model (ours) puts the published answer ~50 standard errors away, and the fourth-power cost's
//! minimum moves by degrees with the choice of the reference station: the data decide, the published
//! answer is the estimator's (one reference station, a fourth power, no outlier rejection).

use crate::camodocal::{
    camodocal_cost, camodocal_motions_from, input, minimise_camodocal, published,
};
use cellscan_calib::{
    HandEyeParams, Mount, calibrate, parse_camodocal_stations, parse_transform_pairs,
};
use cellscan_geom::{Iso3, Mat3, Quat, Vec6, pose_difference, so3_log};
use nalgebra::Translation3;

/// The terminal session's "# INFO: Before refinement: H_12" (CamOdoCal's Daniilidis start).
fn logged_start() -> Iso3 {
    let r = Mat3::new(
        -0.962926, -0.156063, 0.22004, -0.176531, 0.981315, -0.0765322, -0.203985, -0.112539,
        -0.972484,
    );
    Iso3::from_parts(
        Translation3::new(-0.00802514, 0.0242905, 0.0550756),
        Quat::from_matrix(&r),
    )
}

#[test]
fn camodocal_logged_start_has_the_logged_initial_cost_and_leads_to_the_published_answer() {
    let Some(text) = input() else { return };
    let pairs = parse_transform_pairs(&text, "TransformPairsInput.yml").unwrap();
    let motions = camodocal_motions_from(&pairs, 0, None);
    // "Ceres Solver Report: Iterations: 89, Initial cost: 1.367791e+01".
    let c = camodocal_cost(&motions, &logged_start());
    assert!((c - 13.67791).abs() < 1e-4, "{c}");
    let end = minimise_camodocal(&motions, logged_start());
    let d = pose_difference(&end, &published());
    println!(
        "camodocal from its logged start: {:.4} deg {:.3} mm from the published answer",
        d.rotation_rad.to_degrees(),
        d.translation_m * 1e3
    );
    assert!(
        d.rotation_rad.to_degrees() < 0.1 && d.translation_m < 0.0005,
        "{d:?}"
    );
}

#[test]
fn camodocal_data_decide_against_the_published_answer() {
    let Some(text) = input() else { return };
    let stations = parse_camodocal_stations(&text, "TransformPairsInput.yml").unwrap();
    let report = calibrate(&stations, Mount::EyeToHand, &HandEyeParams::default()).unwrap();
    let refined = report.refined.as_ref().unwrap();
    let y = report.hand_eye.target_transform(); // flange_from_target
    // Station 36 (a 23° marker-pose error) is rejected, every other station kept.
    let rejected: Vec<usize> = (0..stations.len())
        .filter(|&i| refined.weights[i] == 0.0)
        .collect();
    println!("camodocal: rejected stations {rejected:?}");
    assert!(
        rejected.contains(&36) && rejected.len() <= 3,
        "{rejected:?}"
    );
    // The standard errors of y (the refinement's covariance, right perturbation y exp(δ)).
    let cov = refined.covariance.unwrap();
    let cy = cov.fixed_view::<6, 6>(6, 6).into_owned();
    let p = published();
    let rel = y.inverse() * p;
    let r = so3_log(&rel.rotation);
    let t = rel.translation.vector;
    let delta = Vec6::new(r.x, r.y, r.z, t.x, t.y, t.z);
    let mahalanobis = (delta.transpose() * cy.try_inverse().unwrap() * delta)[(0, 0)].sqrt();
    let eig_r = cy
        .fixed_view::<3, 3>(0, 0)
        .into_owned()
        .symmetric_eigenvalues();
    let eig_t = cy
        .fixed_view::<3, 3>(3, 3)
        .into_owned()
        .symmetric_eigenvalues();
    let largest = |v: nalgebra::Vector3<f64>| v.max().max(0.0).sqrt();
    let d = pose_difference(&y, &p);
    println!(
        "camodocal: noise model {}, sigma {:.2} deg {:.2} mm; y's largest standard error {:.3} deg {:.3} mm; \
         published y is {:.2} deg {:.1} mm away = {mahalanobis:.1} standard errors",
        refined.noise.model.name(),
        refined.rotation_sigma_rad.to_degrees(),
        refined.translation_sigma_m * 1e3,
        largest(eig_r).to_degrees(),
        largest(eig_t) * 1e3,
        d.rotation_rad.to_degrees(),
        d.translation_m * 1e3
    );
    // No flat direction: y is known to a fraction of a degree, the published answer is far outside.
    assert!(largest(eig_r).to_degrees() < 0.5 && largest(eig_t) < 0.002);
    assert!(mahalanobis > 20.0, "{mahalanobis}");
}

#[test]
fn camodocal_answer_moves_with_its_reference_station() {
    let Some(text) = input() else { return };
    let pairs = parse_transform_pairs(&text, "TransformPairsInput.yml").unwrap();
    let start = published();
    let answers: Vec<Iso3> = [0, 1, 10, 20]
        .iter()
        .map(|&r| minimise_camodocal(&camodocal_motions_from(&pairs, r, None), start))
        .collect();
    let mut widest: f64 = 0.0;
    for (k, a) in answers.iter().enumerate() {
        let d = pose_difference(a, &answers[0]);
        println!(
            "camodocal cost relative to station {}: {:.2} deg {:.1} mm from the one relative to 0",
            [0, 1, 10, 20][k],
            d.rotation_rad.to_degrees(),
            d.translation_m * 1e3
        );
        widest = widest.max(d.rotation_rad.to_degrees());
    }
    // The same data, another reference station: an answer several degrees away.
    assert!(widest > 2.0, "{widest}");
}
