//! The calibration of a cell against its CAD, after the second seed paper (three-plane corner
//! features), made automatic and robust:
//!
//! 1. CAD faces and corners ([`super::planes`], [`super::corners`]); a unit check of the sizes.
//! 2. A start (guess, picked pairs or global registration), the scan cropped to the CAD around it,
//!    and a coarse staged point-to-plane ICP of the scan to the sampled CAD ([`super::coarse`]).
//! 3. Passes of: fit every corner in the scan around the moved CAD corner ([`super::scan_corner`]),
//!    solve the transform from the corner pairs with RANSAC and a residual test
//!    ([`super::corner_transform`]), narrow the bands to the fitted noise, until the step is below 1 µm.
//! 4. Optional dense point-to-plane refinement ([`super::dense`]); the report ([`super::report`]).

use super::coarse::{coarse_align, crop_to_cad, downsample, start_transform};
use super::corner_transform::{CornerPair, fit_corner_pairs, leave_one_out, residual};
use super::corners::{CadCorner, find_corners};
use super::dense::refine_dense;
use super::error::CadError;
use super::params::{CadParams, CadStart};
use super::planes::extract_planes;
use super::report::{CadCalibration, CadSummary, CornerResidual, CornerStatus, Stats};
use super::sample::sample_surface;
use super::scan_corner::{GatherParams, NotFound, ScanCorner, fit_scan_corner};
use super::unit_check::check_sizes;
use cellscan_cloud::{KdTree, PointCloud, TriMesh};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::time::Instant;

/// Calibrates the cell: the transform `scan_from_cad` that maps the CAD (metres) onto the scan (metres).
///
/// # Errors
/// [`CadError::NoUsableCorners`] (with the counts of faces and rejected triples),
/// [`CadError::TooFewCorners`] (with the reasons the others were not found), [`CadError::WrongUnit`],
/// [`CadError::Start`], [`CadError::Empty`], [`CadError::BadMesh`], [`CadError::InvalidParameter`].
pub fn calibrate_to_cad(
    cad: &TriMesh,
    scan: &PointCloud,
    start: CadStart,
    params: &CadParams,
) -> Result<CadCalibration, CadError> {
    let clock = Instant::now();
    params.validate()?;
    if scan.is_empty() {
        return Err(CadError::Empty { what: "scan" });
    }
    let planes = extract_planes(cad, &params.planes)?;
    let search = find_corners(cad, &planes, params.planes.min_area_m2, &params.corners)?;
    let corners = &search.corners;
    let cad_box = cad.aabb().ok_or(CadError::Empty { what: "CAD mesh" })?;
    let cad_diagonal = cad_box.extent().norm();
    if params.check_unit {
        let scan_diagonal = scan.aabb().map_or(0.0, |b| b.extent().norm());
        check_sizes(cad_diagonal, scan_diagonal)?;
    }
    let voxel = params
        .coarse_voxel_m
        .unwrap_or((cad_diagonal / 150.0).clamp(0.002, 0.01));
    let cad_samples = sample_surface(cad, voxel / 2.0, 400_000, params.seed);
    let start_name = match &start {
        CadStart::Init(_) => "init",
        CadStart::Pairs(_) => "pairs",
        CadStart::Global => "global",
    };
    let global_down = if start == CadStart::Global {
        downsample(scan.positions.clone(), 2.0 * voxel)?
    } else {
        PointCloud::default()
    };
    let (t0, global) = start_transform(
        &start,
        &cad_samples,
        &global_down,
        2.0 * voxel,
        params.pairs.with_scale,
    )?;
    let margin = 0.1 * cad_diagonal * t0.scale + 0.1;
    let cropped = crop_to_cad(scan, &cad_box, &t0, margin);
    if cropped.len() < 3 * params.min_points {
        return Err(CadError::TooFewCorners {
            found: 0,
            total: corners.len(),
            kept: 0,
            reasons: format!(
                "only {} scan points lie near the CAD placed by the start transform",
                cropped.len()
            ),
        });
    }
    let scan_down = downsample(cropped.clone(), voxel)?;
    let mut t = if params.coarse && scan_down.len() >= 10 {
        coarse_align(
            &cad_samples,
            &scan_down,
            &t0,
            voxel,
            params.coarse_max_offset_m,
            params.scanner_above,
        )?
    } else {
        t0
    };
    let index = KdTree::build(&cropped).map_err(|e| CadError::Start {
        reason: format!("indexing the scan: {e}"),
    })?;

    let mut band = params.initial_band_m;
    let mut noise = params.initial_band_m / 4.0;
    let mut step_m = params.initial_band_m;
    let mut iterations = 0;
    let mut fits: Vec<Result<ScanCorner, NotFound>>;
    let mut fit;
    loop {
        iterations += 1;
        let gather = |c: &CadCorner| GatherParams {
            band_m: band,
            margin_m: (3.0 * noise + step_m)
                .max(0.03 * c.feature_m * t.scale)
                .min(0.3 * c.feature_m * t.scale),
            min_points: params.min_points,
            max_tilt_rad: params.max_tilt_rad,
            min_angle_rad: params.corners.min_angle_rad,
            max_points: params.max_points_per_face,
        };
        fits = corners
            .par_iter()
            .enumerate()
            .map(|(i, c)| {
                fit_scan_corner(
                    c,
                    &cropped,
                    &index,
                    &t,
                    &gather(c),
                    params.seed ^ ((i as u64) << 8),
                )
            })
            .collect();
        let (pairs, ids) = pairs_of(corners, &fits);
        fit = match fit_corner_pairs(&pairs, &params.pairs, params.seed) {
            Some(f) if pairs.len() >= 3 => f,
            _ => return Err(too_few(corners.len(), &fits, pairs.len(), 0)),
        };
        let kept = fit.rejected.iter().filter(|r| r.is_none()).count();
        if kept < 3 {
            return Err(too_few(corners.len(), &fits, pairs.len(), kept));
        }
        let delta = t.iso.inverse() * fit.scan_from_cad.iso;
        let moved = corners
            .iter()
            .map(|c| (fit.scan_from_cad.apply(&c.position) - t.apply(&c.position)).norm())
            .fold(0.0, f64::max);
        let mut sigmas: Vec<f64> = ids
            .iter()
            .filter_map(|&i| fits[i].as_ref().ok())
            .flat_map(|s| s.planes.iter().map(|p| p.sigma_m))
            .collect();
        sigmas.sort_by(f64::total_cmp);
        noise = sigmas
            .get(sigmas.len() / 2)
            .copied()
            .unwrap_or(noise)
            .max(1e-6);
        t = fit.scan_from_cad;
        step_m = moved;
        band = (6.0 * noise + 2.0 * moved).clamp(3e-4, params.initial_band_m);
        let settled = moved < 1e-6 && delta.rotation.angle() < 1e-7;
        if (settled && iterations > 1) || iterations >= params.max_iterations {
            break;
        }
    }

    let (pairs, ids) = pairs_of(corners, &fits);
    let loo = leave_one_out(&pairs, &fit.rejected, params.pairs.with_scale);
    let corner_t = t;
    let mut result_t = t;
    let mut dense = None;
    let mut warnings = Vec::new();
    if params.dense {
        if params.pairs.with_scale {
            warnings
                .push("dense refinement skipped: it is rigid and the scale was estimated".into());
        } else {
            let fine = sample_surface(
                cad,
                (noise * 2.0).clamp(5e-4, voxel / 2.0),
                1_000_000,
                params.seed ^ 1,
            );
            let down = downsample(cropped.clone(), (voxel / 3.0).max(1e-3))?;
            let (d, summary) = refine_dense(&fine, &down, &corner_t, noise, params.dense_trim)?;
            result_t = d;
            dense = Some(summary);
        }
    }
    let mut report = Vec::with_capacity(corners.len());
    let (mut before, mut after, mut loo_used) = (Vec::new(), Vec::new(), Vec::new());
    for (i, c) in corners.iter().enumerate() {
        let mut r = CornerResidual {
            id: i,
            cad: c.position,
            convex: c.convex,
            min_angle_rad: c.min_angle_rad,
            status: CornerStatus::Used,
            scan: None,
            sigma_m: None,
            points: [0; 3],
            before_m: None,
            after_m: None,
            leave_one_out_m: None,
        };
        match &fits[i] {
            Err(why) => r.status = CornerStatus::NotFound(why.to_string()),
            Ok(s) => {
                let k = ids.iter().position(|&j| j == i).unwrap_or(0);
                let p = &pairs[k];
                r.scan = Some(s.position);
                r.sigma_m = Some(p.sigma_m);
                r.points = s.planes.map(|pl| pl.inliers);
                r.before_m = Some(residual(&t0, p));
                r.after_m = Some(residual(&result_t, p));
                r.leave_one_out_m = loo[k];
                match fit.rejected[k] {
                    Some(why) => r.status = CornerStatus::Rejected(why),
                    None => {
                        before.push(residual(&t0, p));
                        after.push(residual(&result_t, p));
                        if let Some(l) = loo[k] {
                            loo_used.push(l);
                        }
                    }
                }
            }
        }
        report.push(r);
    }
    let after_stats = Stats::of(&after);
    if after_stats.mean_m > 20.0 * noise.max(1e-4) {
        warnings.push(format!(
            "the corner residuals (mean {:.3} mm) are {:.0} times the scan noise ({:.3} mm): check the units, the start and how closely the cell matches its CAD",
            after_stats.mean_m * 1e3,
            after_stats.mean_m / noise.max(1e-9),
            noise * 1e3
        ));
    }
    if params.pairs.with_scale && (t.scale - 1.0).abs() > 0.05 {
        warnings.push(format!(
            "estimated scale {:.6}: the CAD and the scan are probably in different units",
            t.scale
        ));
    }
    if after.len() < 4 {
        warnings.push(format!(
            "only {} corners used: there is no redundancy to check the transform (leave-one-out needs 4)",
            after.len()
        ));
    }
    let summary = CadSummary {
        planes: search.planes,
        cad_corners: corners.len(),
        found: pairs.len(),
        used: after.len(),
        before: Stats::of(&before),
        after: after_stats,
        leave_one_out: Stats::of(&loo_used),
        noise_m: noise,
        iterations,
        scale: t.scale,
        start: start_name,
        global,
        dense,
        time_s: clock.elapsed().as_secs_f64(),
        warnings,
    };
    Ok(CadCalibration {
        scan_from_cad: result_t.iso,
        scale: result_t.scale,
        corner_scan_from_cad: corner_t.iso,
        start_scan_from_cad: t0.iso,
        corners: report,
        summary,
    })
}

/// The pairs of the found corners, and which corner each came from.
fn pairs_of(
    corners: &[CadCorner],
    fits: &[Result<ScanCorner, NotFound>],
) -> (Vec<CornerPair>, Vec<usize>) {
    let mut pairs = Vec::new();
    let mut ids = Vec::new();
    for (i, (c, f)) in corners.iter().zip(fits).enumerate() {
        if let Ok(s) = f {
            pairs.push(CornerPair {
                cad: c.position,
                scan: s.position,
                sigma_m: s.sigma_m(),
            });
            ids.push(i);
        }
    }
    (pairs, ids)
}

fn too_few(
    total: usize,
    fits: &[Result<ScanCorner, NotFound>],
    found: usize,
    kept: usize,
) -> CadError {
    let mut counts: BTreeMap<&'static str, usize> = BTreeMap::new();
    for f in fits {
        if let Err(why) = f {
            *counts.entry(why.kind()).or_default() += 1;
        }
    }
    let mut reasons: Vec<String> = counts
        .iter()
        .map(|(k, n)| format!("{n} with {k}"))
        .collect();
    if reasons.is_empty() {
        reasons.push("the found corners do not agree on one transform".into());
    }
    CadError::TooFewCorners {
        found,
        total,
        kept,
        reasons: format!("not found: {}", reasons.join(", ")),
    }
}
