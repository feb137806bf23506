//! Normals by PCA over a neighbourhood, oriented towards a viewpoint; curvature as surface variation.

use crate::neighborhood::{Listed, Neighbours, Searched};
use crate::pca::{Shape, local_pca, normal_and_curvature};
use crate::{Error, Neighborhood, check};
use cellscan_cloud::{KnnLists, PointCloud, SpatialIndex};
use cellscan_geom::{Point3, Point3f, Vec3f};
use rayon::prelude::*;

const STEP: &str = "estimate_normals";

/// How the sign of each normal is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NormalOrientation {
    /// Keep the sign the eigen solver gives (arbitrary; Open3D's default without prior normals).
    Unoriented,
    /// Flip each normal so it faces this point (metres, cloud frame): `n · (viewpoint - p) >= 0`.
    /// For a camera-frame view the sensor is the frame origin, hence the default.
    TowardsViewpoint(Point3),
}

/// Parameters of [`estimate_normals`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalsParams {
    /// Neighbourhood of each point (the point included). Default `Knn { k: 20 }`.
    pub neighborhood: Neighborhood,
    /// Sign choice. Default `TowardsViewpoint(origin)`: the sensor of a camera-frame view.
    pub orientation: NormalOrientation,
}

impl Default for NormalsParams {
    fn default() -> Self {
        Self {
            neighborhood: Neighborhood::Knn { k: 20 },
            orientation: NormalOrientation::TowardsViewpoint(Point3::origin()),
        }
    }
}

/// Points whose neighbourhood did not define a normal well.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct NormalsReport {
    /// Fewer than 3 neighbours, or all of them at one place. Their normal is a fallback (towards the
    /// viewpoint, or +z when unoriented, as Open3D) and their curvature 0: never NaN.
    pub degenerate: Vec<u32>,
    /// Collinear neighbourhoods (`λ1 <= 1e-6 λ2`): the normal is perpendicular to the line but its
    /// rotation about the line is arbitrary.
    pub collinear: Vec<u32>,
}

impl NormalsReport {
    /// Number of points flagged, degenerate or collinear.
    pub fn flagged(&self) -> usize {
        self.degenerate.len() + self.collinear.len()
    }
}

/// Sets `cloud.normals` and `cloud.curvatures` from PCA of each point's neighbourhood.
///
/// The normal is the eigenvector of the smallest eigenvalue of the neighbourhood's covariance
/// `Σ = Σᵢ (pᵢ - c)(pᵢ - c)ᵀ / n` (`f64` sums, closed-form eigen solver); the curvature is the surface
/// variation `λ0 / (λ0 + λ1 + λ2)`. `index` must be built from `cloud.positions`.
///
/// # Errors
/// [`Error::EmptyCloud`], [`Error::NonFinite`], [`Error::IndexMismatch`], [`Error::InvalidParameter`],
/// [`Error::NotEnoughPoints`] when a `Knn` asks for more points than the cloud has.
pub fn estimate_normals(
    cloud: &mut PointCloud,
    index: &impl SpatialIndex,
    params: &NormalsParams,
) -> Result<NormalsReport, Error> {
    check::cloud_and_index(cloud, index, STEP)?;
    params.neighborhood.validate(STEP)?;
    if let Neighborhood::Knn { k } = params.neighborhood
        && k > cloud.len()
    {
        return Err(Error::NotEnoughPoints {
            step: STEP,
            needed: k,
            got: cloud.len(),
        });
    }
    let search = Searched {
        index,
        neighborhood: params.neighborhood,
    };
    Ok(normals_from(cloud, &search, &params.orientation))
}

/// [`estimate_normals`] from each point's first `k` neighbours in `lists` (built from `cloud`),
/// which other estimates of the same cloud may read too.
///
/// # Errors
/// [`Error::EmptyCloud`], [`Error::NonFinite`], [`Error::IndexMismatch`] for lists of another
/// cloud, [`Error::InvalidParameter`] for `k == 0`, [`Error::NotEnoughPoints`] when the lists
/// hold fewer than `k`.
pub fn estimate_normals_from_lists(
    cloud: &mut PointCloud,
    lists: &KnnLists,
    k: usize,
    orientation: &NormalOrientation,
) -> Result<NormalsReport, Error> {
    let listed = Listed::new(cloud, lists, k, STEP)?;
    Ok(normals_from(cloud, &listed, orientation))
}

fn normals_from(
    cloud: &mut PointCloud,
    neighbours: &impl Neighbours,
    orientation: &NormalOrientation,
) -> NormalsReport {
    let points = &cloud.positions;
    let results: Vec<(Vec3f, f32, Shape)> = points
        .par_iter()
        .enumerate()
        .map_init(Vec::new, |buf, (i, p)| {
            let found = neighbours.of(i, p, buf);
            let pca = local_pca(points, p, found);
            let (n, curvature) = match pca.shape {
                Shape::Degenerate => (fallback(p, orientation), 0.0),
                _ => {
                    let (n, c) = normal_and_curvature(&pca);
                    (orient(n, p, orientation), c)
                }
            };
            (n, curvature, pca.shape)
        })
        .collect();
    let mut report = NormalsReport::default();
    for (i, r) in results.iter().enumerate() {
        match r.2 {
            Shape::Degenerate => report.degenerate.push(i as u32),
            Shape::Collinear => report.collinear.push(i as u32),
            Shape::Regular => {}
        }
    }
    cloud.normals = Some(results.iter().map(|r| r.0).collect());
    cloud.curvatures = Some(results.iter().map(|r| r.1).collect());
    report
}

/// Flips `n` to face the viewpoint when asked to.
pub(crate) fn orient(n: Vec3f, p: &Point3f, orientation: &NormalOrientation) -> Vec3f {
    match orientation {
        NormalOrientation::Unoriented => n,
        NormalOrientation::TowardsViewpoint(v) => {
            let to_view = v.coords - p.coords.cast::<f64>();
            if n.cast::<f64>().dot(&to_view) < 0.0 {
                -n
            } else {
                n
            }
        }
    }
}

/// The normal given to a point without a defined one.
fn fallback(p: &Point3f, orientation: &NormalOrientation) -> Vec3f {
    if let NormalOrientation::TowardsViewpoint(v) = orientation {
        let to_view = v.coords - p.coords.cast::<f64>();
        let len = to_view.norm();
        if len > 0.0 && len.is_finite() {
            return (to_view / len).cast::<f32>();
        }
    }
    Vec3f::z()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{grid, tree, with_threads};

    fn normals_of(cloud: &mut PointCloud, params: &NormalsParams) -> NormalsReport {
        let index = tree(cloud.positions.clone());
        estimate_normals(cloud, &index, params).unwrap()
    }

    #[test]
    fn lists_give_the_searched_normals_and_are_checked() {
        let points: Vec<Point3f> = grid(30, 20, 0.01)
            .into_iter()
            .enumerate()
            .map(|(i, p)| Point3f::new(p.x, p.y, 0.002 * ((i * 7919) % 13) as f32))
            .collect();
        let index = tree(points.clone());
        let lists = KnnLists::build(&points, &index, 16);
        let orientation = NormalOrientation::TowardsViewpoint(Point3::new(0.0, 0.0, 1.0));
        let mut searched = PointCloud::from_positions(points.clone());
        let params = NormalsParams {
            neighborhood: Neighborhood::Knn { k: 12 },
            orientation,
        };
        estimate_normals(&mut searched, &index, &params).unwrap();
        let mut listed = PointCloud::from_positions(points.clone());
        estimate_normals_from_lists(&mut listed, &lists, 12, &orientation).unwrap();
        assert_eq!(searched.normals, listed.normals);
        assert_eq!(searched.curvatures, listed.curvatures);
        assert!(matches!(
            estimate_normals_from_lists(&mut listed, &lists, 17, &orientation),
            Err(Error::NotEnoughPoints { .. })
        ));
        let mut other = PointCloud::from_positions(points[..10].to_vec());
        assert!(matches!(
            estimate_normals_from_lists(&mut other, &lists, 12, &orientation),
            Err(Error::IndexMismatch { .. })
        ));
    }

    #[test]
    fn plane_gets_its_normal_towards_the_viewpoint() {
        // The plane z = 1 seen from the origin: normals are -z, curvature 0.
        let pts = grid(8, 8, 0.01).iter().map(|p| p + Vec3f::z()).collect();
        let mut cloud = PointCloud::from_positions(pts);
        let report = normals_of(&mut cloud, &NormalsParams::default());
        assert_eq!(report.flagged(), 0);
        for (n, c) in cloud
            .normals
            .as_ref()
            .unwrap()
            .iter()
            .zip(cloud.curvatures.as_ref().unwrap())
        {
            assert!((n - (-Vec3f::z())).norm() < 1e-6, "{n}");
            assert!(c.abs() < 1e-6);
        }
        let params = NormalsParams {
            orientation: NormalOrientation::TowardsViewpoint(Point3::new(0.0, 0.0, 5.0)),
            neighborhood: Neighborhood::Hybrid {
                radius_m: 0.025,
                max_nn: 30,
            },
        };
        normals_of(&mut cloud, &params);
        assert!(
            cloud
                .normals
                .as_ref()
                .unwrap()
                .iter()
                .all(|n| (n - Vec3f::z()).norm() < 1e-6)
        );
    }

    #[test]
    fn tilted_plane_and_curvature_of_a_corner() {
        // Plane x + y + z = 1, radius neighbourhood.
        let n_true = Vec3f::new(1.0, 1.0, 1.0).normalize();
        let (u, v) = (
            Vec3f::new(1.0, -1.0, 0.0).normalize(),
            n_true.cross(&Vec3f::new(1.0, -1.0, 0.0).normalize()),
        );
        let pts: Vec<Point3f> = grid(10, 10, 0.01)
            .iter()
            .map(|p| Point3f::from(n_true / 3f32.sqrt()) + u * p.x + v * p.y)
            .collect();
        let mut cloud = PointCloud::from_positions(pts);
        let params = NormalsParams {
            neighborhood: Neighborhood::Radius { radius_m: 0.021 },
            orientation: NormalOrientation::Unoriented,
        };
        normals_of(&mut cloud, &params);
        for n in cloud.normals.as_ref().unwrap() {
            assert!(n.dot(&n_true).abs() > 1.0 - 1e-6);
        }
        // Cube corner: the origin, the unit axis points (twice each) and the face diagonals
        // (1,1,0), (0,1,1), (1,0,1). By hand: mean 0.4 per axis, var 0.24, cov -0.06, so the
        // eigenvalues are 0.24 - 2·0.06 = 0.12 along (1,1,1) and 0.30 twice: curvature 0.12/0.72 = 1/6.
        let mut corner = vec![Point3f::origin()];
        for &(a, b) in &[(1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
            corner.push(Point3f::new(a, b, 0.0));
            corner.push(Point3f::new(0.0, a, b));
            corner.push(Point3f::new(b, 0.0, a));
        }
        let mut c = PointCloud::from_positions(corner);
        normals_of(
            &mut c,
            &NormalsParams {
                neighborhood: Neighborhood::Knn { k: 10 },
                ..Default::default()
            },
        );
        assert!((c.curvatures.as_ref().unwrap()[0] - 1.0 / 6.0).abs() < 1e-6);
        assert!((c.normals.as_ref().unwrap()[0].dot(&n_true).abs() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn collinear_and_degenerate_points_are_flagged_not_nan() {
        let pts: Vec<Point3f> = (0..6)
            .map(|i| Point3f::new(i as f32 * 0.1, 0.2 * i as f32, 1.0))
            .collect();
        let mut cloud = PointCloud::from_positions(pts);
        let report = normals_of(
            &mut cloud,
            &NormalsParams {
                neighborhood: Neighborhood::Knn { k: 4 },
                ..Default::default()
            },
        );
        assert_eq!(report.collinear.len(), 6);
        assert!(
            cloud
                .normals
                .as_ref()
                .unwrap()
                .iter()
                .all(|n| n.iter().all(|v| v.is_finite()))
        );
        // Radius so small that each point is alone: degenerate, normal towards the viewpoint.
        let report = normals_of(
            &mut cloud,
            &NormalsParams {
                neighborhood: Neighborhood::Radius { radius_m: 0.01 },
                ..Default::default()
            },
        );
        assert_eq!(report.degenerate.len(), 6);
        let n0 = cloud.normals.as_ref().unwrap()[0];
        assert!((n0 - (-Vec3f::z())).norm() < 1e-6);
        assert_eq!(cloud.curvatures.as_ref().unwrap()[3], 0.0);
    }

    #[test]
    fn bad_input_is_an_error() {
        let mut cloud = PointCloud::from_positions(grid(2, 2, 1.0));
        let index = tree(cloud.positions.clone());
        let p = NormalsParams {
            neighborhood: Neighborhood::Knn { k: 5 },
            ..Default::default()
        };
        assert!(matches!(
            estimate_normals(&mut cloud, &index, &p),
            Err(Error::NotEnoughPoints {
                needed: 5,
                got: 4,
                ..
            })
        ));
        let p = NormalsParams {
            neighborhood: Neighborhood::Radius { radius_m: -1.0 },
            ..Default::default()
        };
        assert!(matches!(
            estimate_normals(&mut cloud, &index, &p),
            Err(Error::InvalidParameter { .. })
        ));
        let other = tree(grid(3, 3, 1.0));
        assert!(matches!(
            estimate_normals(&mut cloud, &other, &NormalsParams::default()),
            Err(Error::IndexMismatch { .. })
        ));
        let mut empty = PointCloud::default();
        assert!(matches!(
            estimate_normals(&mut empty, &tree(vec![]), &NormalsParams::default()),
            Err(Error::EmptyCloud { .. })
        ));
    }

    #[test]
    fn same_output_for_one_and_two_threads() {
        let mut g = crate::rng::SplitMix64::new(9);
        let mut f = || (g.next_u64() >> 40) as f32 / (1u64 << 24) as f32;
        let pts: Vec<Point3f> = (0..3000)
            .map(|_| Point3f::new(f(), f(), 0.1 * f()))
            .collect();
        let index = tree(pts.clone());
        let run = |t| {
            with_threads(t, || {
                let mut c = PointCloud::from_positions(pts.clone());
                estimate_normals(&mut c, &index, &NormalsParams::default()).unwrap();
                c
            })
        };
        assert_eq!(run(1), run(2));
    }
}
