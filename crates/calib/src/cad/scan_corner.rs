//! The scan side of one corner: gather the scan points around the CAD corner moved by the current
//! estimate, give each to the CAD face nearest to it in the estimate when that is one of the corner's
//! three and the point is within the band of it (and clear of the edges), fit each plane robustly
//! and intersect them. The corner's covariance comes from the three offset variances
//! at the intersection through the normals: `Σ = N⁻¹ diag(var_i) N⁻ᵀ`.

use super::corners::CadCorner;
use super::geometry::{intersect_planes, min_normal_angle, normal_matrix};
use super::plane_fit::{ScanPlane, fit_plane};
use super::similarity::Similarity;
use cellscan_cloud::{KdTree, Neighbor, SpatialIndex};
use cellscan_geom::{Mat3, Point3, Point3f, Vec3};

/// How scan points are gathered and fitted around a corner. Lengths in scan metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GatherParams {
    /// Points farther than this from a predicted face plane are not assigned to it.
    pub band_m: f64,
    /// Points closer than this to one of the other two planes (the edges) are left out, and points
    /// not this much closer to their face than to any other CAD face near the corner.
    pub margin_m: f64,
    /// Fewest inliers a face needs.
    pub min_points: usize,
    /// Largest tilt of a fitted face from its predicted normal, radians.
    pub max_tilt_rad: f64,
    /// Smallest angle between the fitted normals, radians.
    pub min_angle_rad: f64,
    /// At most this many points per face are fitted (evenly thinned above it).
    pub max_points: usize,
}

/// A corner fitted in the scan.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanCorner {
    /// The intersection of the three fitted planes, scan frame, metres.
    pub position: Point3,
    /// Its covariance, m².
    pub covariance: Mat3,
    /// The three fitted faces, in the CAD corner's order.
    pub planes: [ScanPlane; 3],
}

impl ScanCorner {
    /// RMS of the covariance's standard deviations, metres: `sqrt(tr Σ / 3)`.
    pub fn sigma_m(&self) -> f64 {
        (self.covariance.trace() / 3.0).max(0.0).sqrt()
    }
}

/// Why a corner was not found in the scan.
#[derive(Debug, Clone, PartialEq)]
pub enum NotFound {
    /// A face had too few scan points near it (not scanned, occluded, or the estimate is far off).
    TooFewPoints {
        /// Slot of the face (0..3).
        face: usize,
        /// Points assigned.
        got: usize,
        /// Points needed.
        needed: usize,
    },
    /// A face's points hold no plane close to the predicted one.
    NoPlane {
        /// Slot of the face.
        face: usize,
    },
    /// The fitted planes are nearly parallel.
    IllConditioned {
        /// Smallest angle between the fitted normals, radians.
        angle_rad: f64,
    },
    /// The fitted corner is outside the gathering ball.
    TooFar {
        /// Distance from the predicted corner, metres.
        distance_m: f64,
    },
}

impl NotFound {
    /// A short reason, the same for every corner rejected the same way (for counting).
    pub fn kind(&self) -> &'static str {
        match self {
            Self::TooFewPoints { .. } => "a face with too few scan points",
            Self::NoPlane { .. } => "no plane near the predicted one",
            Self::IllConditioned { .. } => "fitted planes near-parallel",
            Self::TooFar { .. } => "fitted corner outside the search ball",
        }
    }
}

impl std::fmt::Display for NotFound {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::TooFewPoints { face, got, needed } => {
                write!(f, "face {face}: {got} scan points, {needed} needed")
            }
            Self::NoPlane { face } => write!(f, "face {face}: no plane near the predicted one"),
            Self::IllConditioned { angle_rad } => write!(
                f,
                "fitted planes near-parallel ({:.1}°)",
                angle_rad.to_degrees()
            ),
            Self::TooFar { distance_m } => write!(
                f,
                "fitted corner {:.1} mm from the prediction",
                distance_m * 1e3
            ),
        }
    }
}

/// The slot of the corner face that `p` (CAD frame) belongs to: within `band` of that face's own
/// triangles, at least `margin` from the other two planes, and no other CAD face near the corner
/// closer to it. Lengths in CAD metres.
fn owning_face(corner: &CadCorner, p: &Point3, band: f64, margin: f64) -> Option<usize> {
    let d: [f64; 3] = std::array::from_fn(|i| corner.nearby[i].plane_distance(p));
    let slot = (0..3)
        .filter(|&i| {
            let (j, k) = CadCorner::others(i);
            d[i] < band && d[j] > margin && d[k] > margin
        })
        .min_by(|&a, &b| d[a].total_cmp(&d[b]))?;
    let own = corner.nearby[slot].distance(p);
    if own >= band {
        return None;
    }
    // The plane distance bounds the face distance from below: it rules out most faces alone.
    let clear =
        corner.nearby.iter().enumerate().all(|(n, patch)| {
            n == slot || patch.plane_distance(p) >= own || patch.distance(p) >= own
        });
    clear.then_some(slot)
}

/// Fits `corner` in the scan (`points`, indexed by `index`) around `scan_from_cad · corner`.
///
/// # Errors
/// [`NotFound`] saying why.
pub fn fit_scan_corner(
    corner: &CadCorner,
    points: &[Point3f],
    index: &KdTree,
    scan_from_cad: &Similarity,
    params: &GatherParams,
    seed: u64,
) -> Result<ScanCorner, NotFound> {
    let predicted = scan_from_cad.apply(&corner.position);
    let radius = corner.radius_m * scan_from_cad.scale;
    let mut near: Vec<Neighbor> = Vec::new();
    index.within(&predicted.cast::<f32>(), radius as f32, &mut near);
    let s = scan_from_cad.scale;
    let mut faces: [Vec<Point3>; 3] = Default::default();
    for nb in &near {
        let q = points[nb.index as usize].cast::<f64>();
        let p = scan_from_cad.apply_inverse(&q);
        if let Some(i) = owning_face(corner, &p, params.band_m / s, params.margin_m / s) {
            faces[i].push(q);
        }
    }
    let mut planes = Vec::with_capacity(3);
    for (i, pts) in faces.iter_mut().enumerate() {
        if pts.len() < params.min_points {
            return Err(NotFound::TooFewPoints {
                face: i,
                got: pts.len(),
                needed: params.min_points,
            });
        }
        if pts.len() > params.max_points {
            let step = pts.len().div_ceil(params.max_points);
            *pts = pts.iter().step_by(step).copied().collect();
        }
        let normal = scan_from_cad.rotate(&corner.normals[i]);
        let plane = fit_plane(
            pts,
            &normal,
            params.band_m,
            params.max_tilt_rad,
            params.min_points,
            seed.wrapping_add(i as u64),
        )
        .ok_or(NotFound::NoPlane { face: i })?;
        planes.push(plane);
    }
    let planes: [ScanPlane; 3] = [planes[0], planes[1], planes[2]];
    let normals: [Vec3; 3] = planes.map(|p| p.normal);
    let angle = min_normal_angle(&normals);
    if angle < params.min_angle_rad {
        return Err(NotFound::IllConditioned { angle_rad: angle });
    }
    let position = intersect_planes(&normals, &planes.map(|p| p.offset_m))
        .ok_or(NotFound::IllConditioned { angle_rad: angle })?;
    let distance_m = (position - predicted).norm();
    if distance_m > radius {
        return Err(NotFound::TooFar { distance_m });
    }
    let n_inv = normal_matrix(&normals)
        .try_inverse()
        .ok_or(NotFound::IllConditioned { angle_rad: angle })?;
    let var = Mat3::from_diagonal(&Vec3::from_fn(|i, _| {
        planes[i].offset_variance_at(&position)
    }));
    let covariance = n_inv * var * n_inv.transpose();
    Ok(ScanCorner {
        position,
        covariance,
        planes,
    })
}
