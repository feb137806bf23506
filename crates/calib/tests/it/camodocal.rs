//! Regression on the real pairs of `handeye_calib_camodocal` (../shared/data/handeye_camodocal).
//!
//! Frame directions found in the file: `T1_i` = `base_from_flange` (ee_link in base_link),
//! `T2_i` = `camera_from_target` (ar_marker in camera), and the set-up is eye-to-hand: the marker rides
//! on the arm tip (the published answer is `ArmTipToMarkerTagTransform` = `flange_from_target`), the
//! camera is fixed. Judged by one reading-independent residual (the file's `T2_i` against the one the
//! fit predicts), the readings fall in two classes: `T2_i = L · T1_i · R` (the documented reading, and
//! its twin eye-in-hand with `T2` = `target_from_camera`, which the data cannot tell apart: only the
//! names of L and R differ, R is the published matrix's place in both) fits to a 2.6 mm / 2.0° median;
//! every other (T1 or T1⁻¹, T2 or T2⁻¹, either mount) leaves 120-210 mm and about 20°. With the
//! rotation blocks read transposed (column-major), every reading leaves ≥ 19 mm or ≥ 5° (checked off-line
//! with OpenCV's five solvers and a robust fit); millimetres are out (a 0.6 m reach is metres).
//!
//! The published answer (`CalibratedTransform.yml`) is what CamOdoCal's own cost gives on that same reading:
//! `handeye_calib_camodocal` builds `A_i = T1_0⁻¹ T1_i`, `B_i = T2_0⁻¹ T2_i` (motions relative to
//! station 0) and `HandEyeCalibration::estimateHandEyeScrew` refines X of `A X = X B` with Ceres on
//! `r_i = |log(dq(A_i)⁻¹ · dq(X) dq(B_i) dq(X)⁻¹)|²` (a dual-quaternion log, radians and metres added
//! as equals). The residual is already a squared norm, so Ceres minimises `½ Σ |log|⁴`: a fourth power,
//! which the ~22° outlier station 36 dominates. Reimplemented below, that cost at the published X is
//! the log's final cost (6.0057e-4) and its minimum from our X is the published X; without station 36
//! the same cost moves 7° / 20 mm towards our answer, and a least-squares version of it (`½ Σ |log|²`,
//! still relative to station 0) lands 6.1° / 18.8 mm from the published X and 3.1° / 3.2 mm from ours.
//! So the frames are confirmed, and the 9° / 22 mm between the published answer and ours is the
//! estimator (fourth power, one reference station, no outlier handling), not a frame mix-up: the
//! issue's 0.5° / 2 mm agreement is reached only by CamOdoCal's own cost, which the test checks. (The
//! terminal session's matrix, used here, and `CalibratedTransform.yml` differ by 0.06° / 0.2 mm: two runs.)

use cellscan_calib::{
    CalibError, Chain, HandEyeParams, Mount, Station, Warning, calibrate, parse_camodocal_stations,
    parse_transform_pairs,
};
use cellscan_geom::{Iso3, Mat3, Quat, pose_difference};
use nalgebra::{Quaternion, Translation3};

pub(crate) fn input() -> Option<String> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/handeye_camodocal/TransformPairsInput.yml");
    match std::fs::read_to_string(&path) {
        Ok(text) => Some(text),
        Err(_) => {
            println!("skipped: {} is absent", path.display());
            None
        }
    }
}

/// `CalibratedTransform.yml`'s result (terminal_session.txt, "Result from /ee_link to /ar_marker_0").
pub(crate) fn published() -> Iso3 {
    let r = Mat3::new(
        -0.980558, 0.184959, 0.0655414, 0.0495028, -0.0900424, 0.994707, 0.189881, 0.978613,
        0.0791359,
    );
    Iso3::from_parts(
        Translation3::new(0.00771561, 0.0836796, -0.00867321),
        Quat::from_matrix(&r),
    )
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// A reading of the file: the mount, and whether `T2` is taken as `target_from_camera` (inverted).
#[derive(Debug, Clone, Copy)]
struct Reading {
    mount: Mount,
    t2_inverted: bool,
}

/// The stations of `reading` (`T1` as `base_from_flange`; a `T1` read as `flange_from_base` is the other
/// mount with the same chain, `hand_i = T1_i` or `T1_i⁻¹`, so the four readings cover all eight).
fn stations_of(pairs: &[(Iso3, Iso3)], reading: Reading) -> Vec<Station> {
    pairs
        .iter()
        .map(|(t1, t2)| Station {
            base_from_flange: *t1,
            camera_from_target: if reading.t2_inverted {
                t2.inverse()
            } else {
                *t2
            },
        })
        .collect()
}

/// Median over stations of how far the file's `T2_i` is from the one `(x, y)` predicts, mm and degrees:
/// the same quantity (the marker's measured pose, in the file's numbers) whatever the reading, unlike
/// residuals in `y`'s frame, which lever arms scale differently per reading.
fn t2_residual(pairs: &[(Iso3, Iso3)], reading: Reading, x: &Iso3, y: &Iso3) -> (f64, f64) {
    let chain = Chain::new(reading.mount, &stations_of(pairs, reading));
    let (mut t, mut r) = (Vec::new(), Vec::new());
    for (i, (_, t2)) in pairs.iter().enumerate() {
        let eye = x.inverse() * chain.hand[i].inverse() * y;
        let predicted = if reading.t2_inverted {
            eye.inverse()
        } else {
            eye
        };
        let d = pose_difference(&predicted, t2);
        t.push(d.translation_m * 1e3);
        r.push(d.rotation_rad.to_degrees());
    }
    (median(t), median(r))
}

/// The `x` that fits a fixed `y` best station by station (chordal mean rotation, median translation).
fn x_for_fixed_y(chain: &Chain, y: &Iso3) -> Iso3 {
    let xs: Vec<Iso3> = (0..chain.len())
        .map(|i| chain.hand[i].inverse() * y * chain.eye[i].inverse())
        .collect();
    let sum: Mat3 = xs
        .iter()
        .map(|x| x.rotation.to_rotation_matrix().into_inner())
        .sum();
    let svd = sum.svd(true, true);
    let (u, v_t) = (svd.u.unwrap(), svd.v_t.unwrap());
    let mut d = Mat3::identity();
    d[(2, 2)] = (u * v_t).determinant().signum();
    let rotation = Quat::from_matrix(&(u * d * v_t));
    let axis = |k: usize| median(xs.iter().map(|x| x.translation.vector[k]).collect());
    Iso3::from_parts(Translation3::new(axis(0), axis(1), axis(2)), rotation)
}

#[test]
fn camodocal_frames_are_base_from_flange_and_camera_from_target_eye_to_hand() {
    let Some(text) = input() else { return };
    let pairs = parse_transform_pairs(&text, "TransformPairsInput.yml").unwrap();
    assert_eq!(pairs.len(), 42);
    let documented = Reading {
        mount: Mount::EyeToHand,
        t2_inverted: false,
    };
    let fit = |reading: Reading| {
        let r = calibrate(
            &stations_of(&pairs, reading),
            reading.mount,
            &HandEyeParams::default(),
        )
        .unwrap();
        let (x, y) = (r.hand_eye.camera_transform(), r.hand_eye.target_transform());
        (t2_residual(&pairs, reading, &x, &y), x, y)
    };
    let ((right_mm, right_deg), _, flange_from_target) = fit(documented);
    println!(
        "camodocal, documented reading: T2 residual median {right_mm:.2} mm {right_deg:.3} deg"
    );
    assert!(
        right_mm < 4.0 && right_deg < 3.0,
        "{right_mm} mm {right_deg} deg"
    );
    // The data cannot tell the documented reading from its twin (eye-in-hand, T2 = target_from_camera):
    // both say T2_i = L · T1_i · R with constant L, R; only the names differ (R = flange_from_target
    // or flange_from_camera). The source (`lookupTransform(camera, marker)`, the marker on the arm
    // tip) decides for the documented one. The twin's R is the same matrix up to the estimator (its
    // residual is the camera's pose in the marker frame, where lever arms weigh the noise differently).
    let twin = Reading {
        mount: Mount::EyeInHand,
        t2_inverted: true,
    };
    let ((twin_mm, _), twin_r, _) = fit(twin);
    let same = pose_difference(&twin_r, &flange_from_target);
    println!(
        "camodocal, twin reading: {twin_mm:.2} mm; its R is {:.3} deg {:.2} mm from the documented one",
        same.rotation_rad.to_degrees(),
        same.translation_m * 1e3
    );
    assert!(twin_mm < 1.5 * right_mm, "{twin_mm} mm vs {right_mm} mm");
    assert!(
        same.rotation_rad.to_degrees() < 2.0 && same.translation_m < 0.01,
        "{same:?}"
    );
    for reading in [
        Reading {
            mount: Mount::EyeInHand,
            t2_inverted: false,
        },
        Reading {
            mount: Mount::EyeToHand,
            t2_inverted: true,
        },
    ] {
        let ((mm, deg), _, _) = fit(reading);
        println!("camodocal, {reading:?}: {mm:.1} mm {deg:.2} deg");
        assert!(
            mm > 10.0 * right_mm,
            "{reading:?}: {mm} mm vs {right_mm} mm"
        );
    }
    // The published answer in the documented frames, with the camera's place fitted to it: the
    // stations disagree with it several times more than with ours.
    let chain = Chain::new(documented.mount, &stations_of(&pairs, documented));
    let at = |y: &Iso3| t2_residual(&pairs, documented, &x_for_fixed_y(&chain, y), y);
    let (pub_mm, pub_deg) = at(&published());
    let (ours_mm, ours_deg) = at(&flange_from_target);
    println!(
        "camodocal, y fixed: published {pub_mm:.2} mm {pub_deg:.3} deg, ours {ours_mm:.2} mm {ours_deg:.3} deg"
    );
    assert!(pub_mm > 2.5 * ours_mm && pub_deg > 1.5 * ours_deg);
}

#[test]
fn camodocal_answer_fits_camodocal_equations_better_than_the_published_one() {
    let Some(text) = input() else { return };
    let pairs = parse_transform_pairs(&text, "TransformPairsInput.yml").unwrap();
    let stations = parse_camodocal_stations(&text, "TransformPairsInput.yml").unwrap();
    let report = calibrate(&stations, Mount::EyeToHand, &HandEyeParams::default()).unwrap();
    let ours = report.hand_eye.target_transform(); // flange_from_target
    let fit = |x: &Iso3| {
        let (mut t, mut r) = (Vec::new(), Vec::new());
        for p in &pairs[1..] {
            let a = pairs[0].0.inverse() * p.0;
            let b = pairs[0].1.inverse() * p.1;
            let d = pose_difference(&(a * x), &(x * b));
            t.push(d.translation_m * 1e3);
            r.push(d.rotation_rad.to_degrees());
        }
        (median(t), median(r))
    };
    let (ours_mm, ours_deg) = fit(&ours);
    let (pub_mm, pub_deg) = fit(&published());
    let d = pose_difference(&ours, &published());
    println!(
        "camodocal: ours vs published {:.3} deg {:.2} mm; AX-XB median ours {ours_mm:.2} mm {ours_deg:.3} deg, \
         published {pub_mm:.2} mm {pub_deg:.3} deg",
        d.rotation_rad.to_degrees(),
        d.translation_m * 1e3
    );
    assert!(ours_mm < pub_mm && ours_deg < pub_deg);
    // Same neighbourhood (a wrong frame direction lands 60-140 deg away).
    assert!(
        d.rotation_rad.to_degrees() < 12.0 && d.translation_m < 0.03,
        "{d:?}"
    );
    assert!(
        report
            .warnings
            .iter()
            .any(|w| matches!(w, Warning::OutlierStation { index: 36, .. })),
        "{:?}",
        report.warnings
    );
}

#[test]
fn camodocal_yaml_errors_name_the_place() {
    let Some(text) = input() else { return };
    // A count that disagrees with frameCount.
    let fewer = text.replace("frameCount: 42", "frameCount: 41");
    let e = parse_transform_pairs(&fewer, "f.yml").unwrap_err();
    assert!(
        matches!(e, CalibError::MismatchedCounts { first: 41, .. }),
        "{e}"
    );
    // A scaled rotation: not rigid, named by key and line.
    let scaled = text.replacen("6.3848318753984534e-01", "1.6384831875398453e+00", 1);
    let e = parse_transform_pairs(&scaled, "f.yml").unwrap_err();
    assert!(e.to_string().contains("T1_0 (line 3)"), "{e}");
    // A dropped T2 entry.
    let start = text.find("T2_5:").unwrap();
    let end = start + text[start..].find("T1_6:").unwrap();
    let e =
        parse_transform_pairs(&format!("{}{}", &text[..start], &text[end..]), "f.yml").unwrap_err();
    assert!(matches!(e, CalibError::MismatchedCounts { .. }), "{e}");
}

/// A dual quaternion `(real, dual)` as CamOdoCal's `DualQuaternion<T>`.
type Dq = (Quaternion<f64>, Quaternion<f64>);

/// The dual quaternion of `p`, real part with `w ≥ 0` as CamOdoCal's angle-axis conversion gives.
fn dq_of(p: &Iso3) -> Dq {
    let q = p.rotation.into_inner();
    let r = if q.w < 0.0 { -q } else { q };
    let t = p.translation.vector;
    (r, Quaternion::new(0.0, t.x, t.y, t.z) * r * 0.5)
}

fn dq_mul(a: &Dq, b: &Dq) -> Dq {
    (a.0 * b.0, a.0 * b.1 + a.1 * b.0)
}

fn dq_inv(a: &Dq) -> Dq {
    let l0 = a.0.norm_squared();
    let le = 2.0 * a.0.coords.dot(&a.1.coords);
    let (rc, dc) = (a.0.conjugate(), a.1.conjugate());
    (rc / l0, dc / l0 + rc * (-le / (l0 * l0)))
}

/// CamOdoCal's `PoseError` residual of one motion: `|log(dq1⁻¹ dq dq2 dq⁻¹)|²`.
fn camodocal_residual(a: &Iso3, b: &Iso3, x: &Iso3) -> f64 {
    let dq = dq_of(x);
    let diff = dq_mul(
        &dq_inv(&dq_of(a)),
        &dq_mul(&dq_mul(&dq, &dq_of(b)), &dq_inv(&dq)),
    );
    let n = diff.0.norm();
    let angle = (diff.0.w / n).clamp(-1.0, 1.0).acos();
    let v = diff.0.imag() / n;
    let real_vec = if angle == 0.0 {
        v * 0.0
    } else {
        v * (angle / angle.sin())
    };
    let dual = diff.0.conjugate() * diff.1 / diff.0.norm_squared();
    n.ln().powi(2) + real_vec.norm_squared() + dual.norm_squared()
}

/// CamOdoCal's motions `A_i = T1_0⁻¹ T1_i`, `B_i = T2_0⁻¹ T2_i`, leaving out `skip`.
fn camodocal_motions(pairs: &[(Iso3, Iso3)], skip: Option<usize>) -> Vec<(Iso3, Iso3)> {
    camodocal_motions_from(pairs, 0, skip)
}

/// CamOdoCal's motions with station `reference` in place of station 0, leaving out `skip`.
pub(crate) fn camodocal_motions_from(
    pairs: &[(Iso3, Iso3)],
    reference: usize,
    skip: Option<usize>,
) -> Vec<(Iso3, Iso3)> {
    let (r1, r2) = (pairs[reference].0.inverse(), pairs[reference].1.inverse());
    (0..pairs.len())
        .filter(|&i| i != reference && Some(i) != skip)
        .map(|i| (r1 * pairs[i].0, r2 * pairs[i].1))
        .collect()
}

/// Ceres' cost `½ Σ r_i²` of CamOdoCal's residuals.
pub(crate) fn camodocal_cost(motions: &[(Iso3, Iso3)], x: &Iso3) -> f64 {
    motions
        .iter()
        .map(|(a, b)| camodocal_residual(a, b, x).powi(2))
        .sum::<f64>()
        * 0.5
}

/// Minimises CamOdoCal's cost over X from `x0` (Levenberg-Marquardt, numeric Jacobian, right perturbation).
pub(crate) fn minimise_camodocal(motions: &[(Iso3, Iso3)], x0: Iso3) -> Iso3 {
    use cellscan_geom::{Vec6, se3_exp};
    let res = |x: &Iso3| -> Vec<f64> {
        motions
            .iter()
            .map(|(a, b)| camodocal_residual(a, b, x))
            .collect()
    };
    let (mut x, mut lambda) = (x0, 1e-3);
    for _ in 0..200 {
        let r0 = res(&x);
        let mut jac = nalgebra::DMatrix::<f64>::zeros(r0.len(), 6);
        for k in 0..6 {
            let mut d = Vec6::zeros();
            d[k] = 1e-7;
            let (rp, rm) = (res(&(x * se3_exp(&d))), res(&(x * se3_exp(&-d))));
            for i in 0..r0.len() {
                jac[(i, k)] = (rp[i] - rm[i]) / 2e-7;
            }
        }
        let jtj = jac.transpose() * &jac;
        let jtr = jac.transpose() * nalgebra::DVector::from_vec(r0);
        let current = camodocal_cost(motions, &x);
        let mut stepped = false;
        for _ in 0..20 {
            let mut a = jtj.clone();
            for k in 0..6 {
                a[(k, k)] *= 1.0 + lambda;
            }
            let Some(delta) = a.lu().solve(&(-&jtr)) else {
                break;
            };
            let next = x * se3_exp(&Vec6::from_iterator(delta.iter().copied()));
            if camodocal_cost(motions, &next) < current {
                x = next;
                lambda = (lambda * 0.3).max(1e-12);
                stepped = delta.norm() > 1e-12;
                break;
            }
            lambda *= 10.0;
        }
        if !stepped {
            break;
        }
    }
    x
}

#[test]
fn camodocal_own_cost_reproduces_the_published_answer_from_ours() {
    let Some(text) = input() else { return };
    let pairs = parse_transform_pairs(&text, "TransformPairsInput.yml").unwrap();
    let stations = parse_camodocal_stations(&text, "TransformPairsInput.yml").unwrap();
    let ours = calibrate(&stations, Mount::EyeToHand, &HandEyeParams::default())
        .unwrap()
        .hand_eye
        .target_transform();
    let all = camodocal_motions(&pairs, None);
    // The terminal session's "Final cost: 6.005694e-04" at its answer (printed to 6 digits).
    let at_published = camodocal_cost(&all, &published());
    assert!(
        (at_published - 6.005694e-4).abs() < 1e-6,
        "{at_published:e}"
    );
    let theirs = minimise_camodocal(&all, ours);
    let d = pose_difference(&theirs, &published());
    println!(
        "camodocal cost from our answer: {:.4} deg {:.3} mm from the published one",
        d.rotation_rad.to_degrees(),
        d.translation_m * 1e3
    );
    assert!(
        d.rotation_rad.to_degrees() < 0.5 && d.translation_m < 0.002,
        "{d:?}"
    );
    // Without the outlier station the same cost leaves the published answer for ours.
    let without = minimise_camodocal(&camodocal_motions(&pairs, Some(36)), ours);
    let (moved, near) = (
        pose_difference(&without, &published()),
        pose_difference(&without, &ours),
    );
    println!(
        "camodocal cost without station 36: {:.2} deg {:.1} mm from published, {:.2} deg {:.1} mm from ours",
        moved.rotation_rad.to_degrees(),
        moved.translation_m * 1e3,
        near.rotation_rad.to_degrees(),
        near.translation_m * 1e3
    );
    assert!(moved.rotation_rad.to_degrees() > 5.0, "{moved:?}");
    assert!(
        near.rotation_rad.to_degrees() < 3.0 && near.translation_m < 0.005,
        "{near:?}"
    );
}
