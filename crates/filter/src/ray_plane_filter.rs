//! Ray-plane filter: each point of a depth camera's cloud moved along its own viewing ray onto the
//! plane fitted to its angular neighbours (the points seen in the nearest directions from the sensor).
//!
//! Why, for a stereo or time-of-flight camera: its noise is along the ray (D435i: σ = 0.01 z², 2.7 mm
//! at 0.52 m), and at a few millimetres it is as large as a downsampling voxel. A voxel grid then
//! does not average it out: the noisy points of one surface patch fall into two or three voxels
//! stacked along the ray, and each voxel's mean is one slice of the noise, so the downsampled surface
//! is as thick as before, in layers (measured on the door cell at 848x480 and a 3 mm voxel: noise
//! across the surface 1.44 mm after the voxel grid, 0.7 mm with this filter first at 25
//! neighbours).
//!
//! The neighbours are chosen by direction, not by 3D distance: a direction does not move with the
//! noise along the ray, so a point's neighbourhood is the same whatever its own noise (a 3D search
//! prefers the points whose noise is like the query's, and the plane then follows the query). The
//! plane is fitted to them by PCA, refitted without those beyond 3 robust sigmas of the first fit (the
//! other side of a depth edge), and the point moves along its ray onto it: the direction the noise
//! moved it. A point beyond 5 such sigmas itself (on another surface than most of its neighbours),
//! seen at over `max_incidence_deg` from the plane's normal, or at the sensor itself (an invalid
//! pixel written as the origin), stays where it is. With `cell_m`, the points of one patch of
//! directions share one plane, fitted at their mean direction to at least all of them.

use crate::pca::{Shape, local_pca};
use crate::{Error, check};
use cellscan_cloud::{KdTree, Neighbor, PointCloud, SpatialIndex};
use cellscan_geom::Point3f;
use nalgebra::Vector3;
use rayon::prelude::*;

const STEP: &str = "ray_plane_filter";

/// Parameters of [`ray_plane_filter`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayPlaneParams {
    /// The sensor's position in the cloud's frame (the origin for a cloud in its camera frame).
    pub sensor_in_cloud: Point3f,
    /// Angular neighbours per plane, at most, the point included (at least 5). Default 25 (5 x 5
    /// pixels of a depth image).
    pub k: usize,
    /// Only the neighbours whose direction is within this distance of the point's, at its range,
    /// metres (the plane's support: a point with fewer than 5 is left alone, and so is the whole
    /// cloud when most of an even sample of its points are). Default infinite.
    pub max_radius_m: f64,
    /// The points whose directions fall in one cell this wide at the cloud's median range share one
    /// plane, fitted at their mean direction (the cost is then per cell, not per point), metres.
    /// Default `None`: a plane per point.
    pub cell_m: Option<f64>,
    /// Points whose ray meets the plane at more than this from its normal are left alone, degrees
    /// (along a grazing ray a small tilt of the plane is a long move). Default 75.
    pub max_incidence_deg: f64,
}

impl Default for RayPlaneParams {
    fn default() -> Self {
        Self {
            sensor_in_cloud: Point3f::origin(),
            k: 25,
            max_radius_m: f64::INFINITY,
            cell_m: None,
            max_incidence_deg: 75.0,
        }
    }
}

/// What [`ray_plane_filter`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayPlaneReport {
    /// Points moved onto their plane.
    pub moved: usize,
    /// Points left where they were (an outlier to their neighbours' plane, a grazing ray, too few
    /// neighbours on one plane, a point at the sensor; all of them when `skipped_sparse`).
    pub kept: usize,
    /// Whether the whole pass was skipped because most of an even sample of the points have fewer
    /// than 5 neighbours within `max_radius_m`.
    pub skipped_sparse: bool,
    /// Median distance the moved points went, metres.
    pub median_move_m: f64,
}

/// Moves every point along its ray from `params.sensor_in_cloud` onto the plane of its `k` angular
/// neighbours (module doc). All moves are computed from the input positions, so the result does not
/// depend on the thread count. Normals, covariances and curvatures are left as they were: estimate
/// them again.
///
/// # Errors
/// [`Error::EmptyCloud`], [`Error::NonFinite`], [`Error::InvalidParameter`] for `k < 5`, a sensor
/// position that is not finite, a radius that is not positive, a cell width that is not positive
/// and finite, an incidence outside (0, 90) degrees; [`Error::NotEnoughPoints`] when the cloud has
/// fewer than `k` points.
pub fn ray_plane_filter(
    cloud: &mut PointCloud,
    params: &RayPlaneParams,
) -> Result<RayPlaneReport, Error> {
    check::cloud(cloud, STEP)?;
    let invalid = |name, value: f64, reason| Error::InvalidParameter {
        step: STEP,
        name,
        value,
        reason,
    };
    if params.k < 5 {
        return Err(invalid("k", params.k as f64, "at least 5 neighbours"));
    }
    if let Some(c) = params.sensor_in_cloud.iter().find(|c| !c.is_finite()) {
        return Err(invalid(
            "sensor_in_cloud",
            f64::from(*c),
            "finite coordinates",
        ));
    }
    if params.max_radius_m.is_nan() || params.max_radius_m <= 0.0 {
        return Err(invalid(
            "max_radius_m",
            params.max_radius_m,
            "a positive distance",
        ));
    }
    if let Some(c) = params.cell_m
        && !(c > 0.0 && c.is_finite())
    {
        return Err(invalid("cell_m", c, "a positive, finite width"));
    }
    if !(params.max_incidence_deg > 0.0 && params.max_incidence_deg < 90.0) {
        return Err(invalid(
            "max_incidence_deg",
            params.max_incidence_deg,
            "between 0 and 90 degrees",
        ));
    }
    if params.k > cloud.len() {
        return Err(Error::NotEnoughPoints {
            step: STEP,
            needed: params.k,
            got: cloud.len(),
        });
    }
    let sensor = params.sensor_in_cloud.coords.cast::<f64>();
    let rays: Vec<Vector3<f64>> = cloud
        .positions
        .iter()
        .map(|p| p.coords.cast::<f64>() - sensor)
        .collect();
    // Unit directions as points: the chord between two is their angle, to first order. A point at
    // the sensor has none: NaN, which the tree never returns and the cells leave out.
    let directions: Vec<Point3f> = rays
        .iter()
        .map(|r| Point3f::from((r / r.norm()).cast::<f32>()))
        .collect();
    let tree = KdTree::build(&directions).map_err(|source| Error::Cloud { step: STEP, source })?;
    if too_sparse(&tree, &directions, &rays, params.max_radius_m) {
        return Ok(RayPlaneReport {
            moved: 0,
            kept: cloud.len(),
            median_move_m: 0.0,
            skipped_sparse: true,
        });
    }
    let cos_limit = params.max_incidence_deg.to_radians().cos();
    // The plane of a group of points: fitted at their mean direction and range to at least as many
    // neighbours as there are members, so that no member's plane is extrapolated.
    let plane_of = |members: &[usize], found: &mut Vec<Neighbor>, kept: &mut Vec<Neighbor>| {
        let mean_dir: Vector3<f64> = members
            .iter()
            .map(|&i| directions[i].coords.cast::<f64>())
            .sum();
        let range = members.iter().map(|&i| rays[i].norm()).sum::<f64>() / members.len() as f64;
        let centre = Point3f::from((mean_dir.normalize() * range + sensor).cast::<f32>());
        let dir = Point3f::from(mean_dir.normalize().cast::<f32>());
        let chord = (params.max_radius_m / range).min(2.0) as f32;
        tree.knn_within(&dir, params.k.max(members.len()), chord, found);
        fit_plane(&cloud.positions, &centre, sensor, found, kept)
    };
    let has_direction = |i: usize| directions[i].x.is_finite();
    let buffers = || (Vec::new(), Vec::new());
    let moves: Vec<Option<f64>> = match params.cell_m {
        // A plane per point, nothing stored per point but its move.
        None => (0..cloud.len())
            .into_par_iter()
            .map_init(buffers, |(found, kept), i| {
                let plane = has_direction(i).then(|| plane_of(&[i], found, kept))??;
                plane.move_onto(&rays[i], sensor, cos_limit)
            })
            .collect(),
        Some(cell_m) => {
            let (order, starts) = cells(&directions, &rays, cell_m);
            let planes: Vec<Option<RayPlane>> = starts
                .par_windows(2)
                .map_init(buffers, |(found, kept), w| {
                    plane_of(&order[w[0]..w[1]], found, kept)
                })
                .collect();
            let mut group_of = vec![usize::MAX; cloud.len()];
            for (g, w) in starts.windows(2).enumerate() {
                for &i in &order[w[0]..w[1]] {
                    group_of[i] = g;
                }
            }
            group_of
                .par_iter()
                .zip(&rays)
                .map(|(&g, ray)| planes.get(g)?.as_ref()?.move_onto(ray, sensor, cos_limit))
                .collect()
        }
    };
    let mut moved_by = Vec::new();
    for ((p, ray), t) in cloud.positions.iter_mut().zip(&rays).zip(&moves) {
        if let Some(t) = *t {
            *p = Point3f::from((sensor + ray * t).cast::<f32>());
            moved_by.push(((t - 1.0) * ray.norm()).abs());
        }
    }
    let moved = moved_by.len();
    let median_move_m = if moved_by.is_empty() {
        0.0
    } else {
        let mid = moved_by.len() / 2;
        *moved_by.select_nth_unstable_by(mid, f64::total_cmp).1
    };
    Ok(RayPlaneReport {
        moved,
        kept: cloud.len() - moved,
        median_move_m,
        skipped_sparse: false,
    })
}

/// The median of `values` (reordered; not empty), and 1.4826 x their median absolute deviation
/// from it: the standard deviation, were they Gaussian.
fn median_and_sigma(values: &mut [f64]) -> (f64, f64) {
    let mid = values.len() / 2;
    let median = *values.select_nth_unstable_by(mid, f64::total_cmp).1;
    for v in values.iter_mut() {
        *v = (*v - median).abs();
    }
    (
        median,
        1.4826 * *values.select_nth_unstable_by(mid, f64::total_cmp).1,
    )
}

/// Whether most of an even sample of 1000 points have fewer than 5 neighbours within the support
/// radius: then few planes could be fitted, and the whole pass is skipped (it would cost as much as
/// on a dense cloud and move next to nothing; a thinned view at a fine voxel is such a cloud).
fn too_sparse(tree: &KdTree, directions: &[Point3f], rays: &[Vector3<f64>], radius_m: f64) -> bool {
    if radius_m.is_infinite() {
        return false;
    }
    let step = directions.len().div_ceil(1000).max(1);
    let mut found = Vec::new();
    let (mut sampled, mut dense) = (0usize, 0usize);
    for (d, ray) in directions.iter().zip(rays).step_by(step) {
        let chord = (radius_m / ray.norm()).min(2.0) as f32;
        tree.knn_within(d, 5, chord, &mut found);
        sampled += 1;
        dense += usize::from(found.len() >= 5);
    }
    2 * dense < sampled
}

/// The points with a direction, ordered so that those whose directions share a cell (width `cell_m`
/// at the median range) are contiguous, and where each cell's run starts (with the end last).
fn cells(directions: &[Point3f], rays: &[Vector3<f64>], cell_m: f64) -> (Vec<usize>, Vec<usize>) {
    let mut ranges: Vec<f64> = rays.iter().map(|r| r.norm()).filter(|&r| r > 0.0).collect();
    if ranges.is_empty() {
        return (Vec::new(), vec![0]);
    }
    let (median_range, _) = median_and_sigma(&mut ranges);
    let width = cell_m / median_range;
    let key = |d: &Point3f| {
        let c = d.coords.cast::<f64>() / width;
        [c.x.floor() as i64, c.y.floor() as i64, c.z.floor() as i64]
    };
    let mut order: Vec<usize> = (0..directions.len())
        .filter(|&i| directions[i].x.is_finite())
        .collect();
    order.sort_by_key(|&i| (key(&directions[i]), i));
    let mut starts = vec![0];
    starts.extend(
        (1..order.len()).filter(|&k| key(&directions[order[k]]) != key(&directions[order[k - 1]])),
    );
    starts.push(order.len());
    (order, starts)
}

/// A fitted plane: centroid, unit normal, and the robust sigma of its points' offsets.
#[derive(Clone, Copy)]
struct RayPlane {
    centroid: Vector3<f64>,
    normal: Vector3<f64>,
    sigma: f64,
}

impl RayPlane {
    /// The factor `t` that puts the point `sensor + ray` on the plane, as `sensor + t ray`; `None`
    /// to leave it: a point far off the plane is on another surface (behind a depth edge); 5
    /// sigmas, not 3, so that the noisiest points of the surface itself, which most need the move,
    /// get it. Rays at over the incidence limit are left too.
    fn move_onto(&self, ray: &Vector3<f64>, sensor: Vector3<f64>, cos_limit: f64) -> Option<f64> {
        let along = self.normal.dot(ray);
        let off = (sensor + ray - self.centroid).dot(&self.normal);
        if along.abs() < cos_limit * ray.norm() || off.abs() > 5.0 * self.sigma {
            return None;
        }
        let t = self.normal.dot(&(self.centroid - sensor)) / along;
        // A plane behind the sensor (possible only with noise of the order of the range).
        (t > 0.0 && t.is_finite()).then_some(t)
    }
}

/// The plane of `found`: the neighbours are first kept within 3 robust sigmas of their median
/// range (so that a surface behind a depth edge, seen by a minority of them, is left out), then
/// within 3 robust sigmas of their plane, which is then fitted again.
fn fit_plane(
    points: &[Point3f],
    centre: &Point3f,
    sensor: Vector3<f64>,
    found: &[Neighbor],
    kept: &mut Vec<Neighbor>,
) -> Option<RayPlane> {
    if found.len() < 5 {
        return None;
    }
    let at = |nb: &Neighbor| points[nb.index as usize].coords.cast::<f64>();
    let fit = |nbs: &[Neighbor]| {
        let pca = local_pca(points, centre, nbs);
        (pca.shape == Shape::Regular && nbs.len() >= 5)
            .then(|| (pca.centroid, pca.eigen.vectors[0]))
    };
    let range = |nb: &Neighbor| (at(nb) - sensor).norm();
    let (median, sigma) = median_and_sigma(&mut found.iter().map(range).collect::<Vec<_>>());
    kept.clear();
    kept.extend(
        found
            .iter()
            .filter(|nb| (range(nb) - median).abs() <= 3.0 * sigma),
    );
    let (c, n) = fit(kept)?;
    let offset = |p: Vector3<f64>| (p - c).dot(&n);
    let (_, sigma) =
        median_and_sigma(&mut kept.iter().map(|nb| offset(at(nb))).collect::<Vec<_>>());
    kept.retain(|nb| offset(at(nb)).abs() <= 3.0 * sigma);
    let (centroid, normal) = fit(kept)?;
    // `sigma` stays the first fit's: the refit's offsets were cut at 3 sigmas, so their spread
    // would understate the noise that `move_onto` judges a point by.
    Some(RayPlane {
        centroid,
        normal,
        sigma,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// A standard normal draw (Box-Muller).
    fn normal(rng: &mut SplitMix64) -> f64 {
        let mut u = || ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
        let (a, b) = (u(), u());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }

    /// A plane z = 0.5 + 0.2 x seen from the origin on a 60 x 60 pixel grid, depth noise `sigma`
    /// along each ray.
    fn tilted_plane(sigma: f64, seed: u64) -> PointCloud {
        let mut rng = SplitMix64::new(seed);
        let mut pts = Vec::new();
        for i in 0..60 {
            for j in 0..60 {
                let dir = Vector3::new(i as f64 * 0.004 - 0.12, j as f64 * 0.004 - 0.12, 1.0);
                // On the plane: z = 0.5 + 0.2 x  =>  t (dz - 0.2 dx) = 0.5.
                let t = 0.5 / (dir.z - 0.2 * dir.x);
                let noisy = t * (1.0 + sigma * normal(&mut rng) / (t * dir.norm()));
                pts.push(Point3f::from((dir * noisy).cast::<f32>()));
            }
        }
        PointCloud::from_positions(pts)
    }

    /// RMS distance to the plane of the points at least 3 pixels inside the grid's border (a border
    /// point's neighbours are one-sided, so its plane is extrapolated: about 3x the noise).
    fn rms_off_plane(cloud: &PointCloud) -> f64 {
        let n = Vector3::new(-0.2, 0.0, 1.0).normalize();
        let inside = |k: usize| (3..57).contains(&(k / 60)) && (3..57).contains(&(k % 60));
        let d: Vec<f64> = cloud
            .positions
            .iter()
            .enumerate()
            .filter(|(k, _)| inside(*k))
            .map(|(_, p)| n.dot(&p.coords.cast::<f64>()) - 0.5 * n.z)
            .collect();
        (d.iter().map(|d| d * d).sum::<f64>() / d.len() as f64).sqrt()
    }

    #[test]
    fn noise_along_the_rays_is_removed_and_the_points_stay_on_their_rays() {
        let mut cloud = tilted_plane(0.002, 1);
        let before = rms_off_plane(&cloud);
        let rays: Vec<Vector3<f64>> = cloud
            .positions
            .iter()
            .map(|p| p.coords.cast::<f64>().normalize())
            .collect();
        let report = ray_plane_filter(&mut cloud, &RayPlaneParams::default()).unwrap();
        let after = rms_off_plane(&cloud);
        // 25 neighbours: the plane's noise is about sigma / 5 (measured 1.99 -> 0.45 mm).
        assert!(
            before > 0.0015 && after < before / 3.5,
            "{before} -> {after}"
        );
        assert!(report.moved > cloud.len() * 9 / 10, "{report:?}");
        for (p, r) in cloud.positions.iter().zip(&rays) {
            let d = p.coords.cast::<f64>();
            assert!((d.normalize() - r).norm() < 1e-6, "moved off its ray");
        }
    }

    #[test]
    fn planes_shared_by_cells_remove_the_noise_too() {
        // Cells 6 mm wide at 0.5 m hold 3 x 3 rays; 49 neighbours around each cell's centre.
        let mut cloud = tilted_plane(0.002, 5);
        let before = rms_off_plane(&cloud);
        let p = RayPlaneParams {
            k: 49,
            cell_m: Some(0.006),
            ..RayPlaneParams::default()
        };
        ray_plane_filter(&mut cloud, &p).unwrap();
        let after = rms_off_plane(&cloud);
        assert!(after < before / 3.5, "{before} -> {after}");
        let bad = RayPlaneParams {
            cell_m: Some(0.0),
            ..p
        };
        assert!(matches!(
            ray_plane_filter(&mut cloud, &bad),
            Err(Error::InvalidParameter { name: "cell_m", .. })
        ));
    }

    #[test]
    fn a_depth_edge_is_not_smoothed_across() {
        // The left half at 0.5 m, the right half at 0.6 m, 1 mm of noise along the rays: points
        // are moved (the noise goes) but none ends between the two surfaces.
        let mut rng = SplitMix64::new(6);
        let mut pts = Vec::new();
        for i in 0..40 {
            for j in 0..40 {
                let z = if i < 20 { 0.5 } else { 0.6 };
                let dir = Vector3::new(i as f64 * 0.004 - 0.08, j as f64 * 0.004 - 0.08, 1.0);
                let t = z + 0.001 * normal(&mut rng) / dir.norm();
                pts.push(Point3f::from((dir * t).cast::<f32>()));
            }
        }
        let cloud = PointCloud::from_positions(pts);
        for cell_m in [None, Some(0.006)] {
            let mut c = cloud.clone();
            let p = RayPlaneParams {
                cell_m,
                ..RayPlaneParams::default()
            };
            let report = ray_plane_filter(&mut c, &p).unwrap();
            assert!(report.moved > c.len() * 9 / 10, "{report:?}");
            for p in &c.positions {
                let z = f64::from(p.z);
                assert!(
                    (z - 0.5).abs() < 0.02 || (z - 0.6).abs() < 0.02,
                    "a point at z = {z} ({cell_m:?})"
                );
            }
        }
    }

    /// The tilted plane with every `thin`-th column of rays beyond column `dense_cols` kept only.
    fn partly_dense(dense_cols: usize, thin: usize) -> PointCloud {
        let cloud = tilted_plane(0.002, 4);
        let keep: Vec<u32> = (0..cloud.len() as u32)
            .filter(|&k| {
                let col = k as usize / 60;
                col < dense_cols || col.is_multiple_of(thin)
            })
            .collect();
        cloud.select(&keep).unwrap()
    }

    #[test]
    fn a_cloud_mostly_sparser_than_the_radius_is_left_alone() {
        // Rays 0.004 rad apart at 0.5 m: points 2 mm apart. With a 3 mm support the dense part
        // has 5 neighbours and more, a column kept of every 4 has 2.
        let p = RayPlaneParams {
            max_radius_m: 0.003,
            ..RayPlaneParams::default()
        };
        let mut mostly_sparse = partly_dense(6, 4);
        let before = mostly_sparse.positions.clone();
        let report = ray_plane_filter(&mut mostly_sparse, &p).unwrap();
        assert!(report.skipped_sparse && report.moved == 0, "{report:?}");
        assert_eq!(mostly_sparse.positions, before);
        let mut mostly_dense = partly_dense(45, 4);
        let report = ray_plane_filter(&mut mostly_dense, &p).unwrap();
        assert!(!report.skipped_sparse && report.moved > 0, "{report:?}");
    }

    #[test]
    fn the_result_does_not_depend_on_the_thread_count() {
        let cloud = tilted_plane(0.002, 2);
        for p in [
            RayPlaneParams::default(),
            RayPlaneParams {
                k: 49,
                max_radius_m: 0.006,
                cell_m: Some(0.003),
                ..RayPlaneParams::default()
            },
        ] {
            let run = |threads| {
                crate::testing::with_threads(threads, || {
                    let mut c = cloud.clone();
                    ray_plane_filter(&mut c, &p).unwrap();
                    c.positions
                })
            };
            assert_eq!(run(1), run(2), "{p:?}");
        }
    }

    #[test]
    fn a_point_at_the_sensor_stays_and_the_others_move() {
        let mut cloud = tilted_plane(0.002, 7);
        cloud.positions[7] = Point3f::origin();
        for cell_m in [None, Some(0.004)] {
            let mut c = cloud.clone();
            let p = RayPlaneParams {
                cell_m,
                ..RayPlaneParams::default()
            };
            let report = ray_plane_filter(&mut c, &p).unwrap();
            assert_eq!(c.positions[7], Point3f::origin());
            assert!(report.moved > c.len() * 9 / 10, "{report:?}");
        }
    }

    #[test]
    fn bad_parameters_and_clouds_are_errors() {
        let cloud = tilted_plane(0.0, 3);
        let mut c = cloud.clone();
        let p = RayPlaneParams {
            k: 4,
            ..RayPlaneParams::default()
        };
        assert!(matches!(
            ray_plane_filter(&mut c, &p),
            Err(Error::InvalidParameter { name: "k", .. })
        ));
        let p = RayPlaneParams {
            max_radius_m: 0.0,
            ..RayPlaneParams::default()
        };
        assert!(matches!(
            ray_plane_filter(&mut c, &p),
            Err(Error::InvalidParameter {
                name: "max_radius_m",
                ..
            })
        ));
        let p = RayPlaneParams {
            max_incidence_deg: 90.0,
            ..RayPlaneParams::default()
        };
        assert!(matches!(
            ray_plane_filter(&mut c, &p),
            Err(Error::InvalidParameter {
                name: "max_incidence_deg",
                ..
            })
        ));
        let p = RayPlaneParams {
            sensor_in_cloud: Point3f::new(0.0, f32::NAN, 0.0),
            ..RayPlaneParams::default()
        };
        assert!(matches!(
            ray_plane_filter(&mut c, &p),
            Err(Error::InvalidParameter {
                name: "sensor_in_cloud",
                ..
            })
        ));
        let mut few = PointCloud::from_positions(cloud.positions[..10].to_vec());
        assert!(matches!(
            ray_plane_filter(&mut few, &RayPlaneParams::default()),
            Err(Error::NotEnoughPoints { .. })
        ));
        let mut empty = PointCloud::from_positions(Vec::new());
        assert!(matches!(
            ray_plane_filter(&mut empty, &RayPlaneParams::default()),
            Err(Error::EmptyCloud { .. })
        ));
    }
}
