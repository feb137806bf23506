//! cellscan ICP's finest-level analysis: every point moved along its normal onto the plane of its
//! `k` nearest neighbours (`p ← p + n nᵀ (c − p)`, `c` their centroid), the clouds' noise
//! estimated from those moves, and where the cloud ends (`border.rs`).

use crate::correspondence::quantile;
use crate::{Error, Prepared};
use cellscan_cloud::{KnnLists, Neighbor, PointCloud, SpatialIndex};
use cellscan_filter::{
    MeanFilterMode, MeanFilterParams, Neighborhood, mean_filter, mean_filter_from_lists,
};
use cellscan_geom::{Mat3, Point3f, Vec3, Vec3f};
use rayon::prelude::*;

/// The smallest `k` whose lists hold the noise test's second neighbourhood, `(k / 4).max(5)`.
const MIN_LISTED_K: usize = 5;

/// A cloud's points projected onto their local planes, with the noise that removed.
#[derive(Debug, Clone)]
pub struct Denoised {
    /// The projected points (normals of the original), with their own kd-tree.
    pub prepared: Prepared,
    /// `σ̂ = 1.4826 · median |move|`: the original points' noise across the surface, metres.
    pub noise_m: f64,
    /// `σ̂_k / σ̂_{k/4}` on a sample of the points: about 1 when the moves are noise (a plane fit
    /// removes the same noise at any size), well above 1 when they are the surface's curvature
    /// (the fit's sag grows with the neighbourhood's area).
    pub growth: f64,
    /// Each original point's one-sidedness (the module doc of `border.rs`): above about 0.3 on the
    /// cloud's border, near 0 inside it.
    pub one_sided: Vec<f32>,
}

impl Denoised {
    /// Projects `prepared` (normals needed) with `k` neighbours per plane.
    ///
    /// # Errors
    /// [`Error::Cloud`] when the filter or the index fails (no normals, an empty cloud).
    pub fn new(prepared: &Prepared, k: usize) -> Result<Self, Error> {
        if k >= MIN_LISTED_K && KnnLists::fit(prepared.cloud.len(), k) {
            let lists = KnnLists::build(&prepared.cloud.positions, &prepared.index, k);
            Self::from_lists(prepared, &lists)
        } else {
            Self::searched(prepared, k)
        }
    }

    /// [`Denoised::new`] for clouds too big to keep their lists: each estimate searches again.
    fn searched(prepared: &Prepared, k: usize) -> Result<Self, Error> {
        let k = k.min(prepared.cloud.len()).max(1);
        let search = |p: &Point3f, k: usize, out: &mut Vec<Neighbor>| {
            prepared.index.knn_within(p, k, f32::INFINITY, out)
        };
        let growth = sample_sigma(prepared, |_, p, out| search(p, k, out))
            / sample_sigma(prepared, |_, p, out| search(p, (k / 4).max(5), out)).max(1e-12);
        let one_sided = crate::border::one_sidedness(prepared, k);
        let mut cloud = prepared.cloud.clone();
        let params = MeanFilterParams {
            neighborhood: Neighborhood::Knn { k },
            mode: MeanFilterMode::AlongNormal,
        };
        mean_filter(&mut cloud, &prepared.index, &params)?;
        let (prepared, noise_m) = projected(prepared, cloud)?;
        Ok(Self {
            prepared,
            noise_m,
            growth,
            one_sided,
        })
    }

    /// [`Denoised::new`] with each point's `lists.k()` nearest neighbours searched before
    /// (`lists` built from `prepared`, as its normals may have been).
    ///
    /// # Errors
    /// As [`Denoised::new`], and for lists of another cloud.
    pub fn from_lists(prepared: &Prepared, lists: &KnnLists) -> Result<Self, Error> {
        let k = lists.k();
        if k < MIN_LISTED_K {
            // The noise test compares k with (k / 4).max(5) neighbours: lists this short lack them.
            return Self::searched(prepared, k);
        }
        let listed = |k: usize| {
            move |i: usize, _: &Point3f, out: &mut Vec<Neighbor>| {
                out.clear();
                out.extend_from_slice(lists.of(i, k));
            }
        };
        let growth = sample_sigma(prepared, listed(k))
            / sample_sigma(prepared, listed((k / 4).max(5))).max(1e-12);
        let one_sided = crate::border::one_sidedness_from_lists(prepared, lists, k);
        let (prepared, noise_m) = along_normal(prepared, lists)?;
        Ok(Self {
            prepared,
            noise_m,
            growth,
            one_sided,
        })
    }
}

/// `1.4826 · median |nᵀ (c − p)|` over at most ~2000 evenly spaced points, `c` the centroid of the
/// `k` nearest (0 without normals).
fn sample_sigma(
    prepared: &Prepared,
    neighbours: impl Fn(usize, &Point3f, &mut Vec<Neighbor>),
) -> f64 {
    let (cloud, normals) = (
        &prepared.cloud,
        prepared.cloud.normals.as_deref().unwrap_or(&[]),
    );
    let stride = cloud.len().div_ceil(2000).max(1);
    let mut out = Vec::new();
    let moves: Vec<f64> = (0..normals.len().min(cloud.len()))
        .step_by(stride)
        .filter_map(|i| {
            let p = &cloud.positions[i];
            neighbours(i, p, &mut out);
            if out.is_empty() {
                return None;
            }
            let c = out
                .iter()
                .map(|n| cloud.positions[n.index as usize].coords.cast::<f64>())
                .sum::<cellscan_geom::Vec3>()
                / out.len() as f64;
            Some(
                normals[i]
                    .cast::<f64>()
                    .dot(&(c - p.coords.cast::<f64>()))
                    .abs(),
            )
        })
        .collect();
    if moves.is_empty() {
        0.0
    } else {
        1.4826 * quantile(moves, 0.5)
    }
}

/// A prepared cloud's points projected onto their local planes (normals kept, index rebuilt), and
/// the noise `σ̂ = 1.4826 · median |move|` (metres) of the original points across the surface.
///
/// # Errors
/// [`Error::Cloud`] when the filter or the index fails (no normals, fewer than `k` points).
pub(crate) fn along_normal(
    prepared: &Prepared,
    lists: &KnnLists,
) -> Result<(Prepared, f64), Error> {
    let mut cloud = prepared.cloud.clone();
    mean_filter_from_lists(&mut cloud, lists, lists.k(), MeanFilterMode::AlongNormal)?;
    projected(prepared, cloud)
}

/// `cloud` (the points of `prepared` moved) as a prepared cloud, with the noise `σ̂` of the moves.
fn projected(prepared: &Prepared, cloud: PointCloud) -> Result<(Prepared, f64), Error> {
    let moves: Vec<f64> = cloud
        .positions
        .iter()
        .zip(&prepared.cloud.positions)
        .map(|(a, b)| f64::from((a - b).norm()))
        .collect();
    let sigma = if moves.is_empty() {
        0.0
    } else {
        1.4826 * quantile(moves, 0.5)
    };
    Ok((Prepared::new(cloud)?, sigma))
}

/// A prepared cloud (normals needed) with every point projected onto the plane fitted to its `k`
/// nearest neighbours (`p ← p + n nᵀ (c − p)`, `c` their centroid, `n` the smallest eigenvector of
/// their covariance, signed as the point's normal), its normals replaced by those fits' normals, and
/// its index rebuilt: one `k`-nearest search per point for both. A point whose neighbours do not
/// define a plane (fewer than 3, or collinear) is kept with its normal.
///
/// # Errors
/// [`Error::MissingAttribute`] without source normals; [`Error::Cloud`] when the index fails.
pub(crate) fn project_onto_fits(prepared: &Prepared, k: usize) -> Result<Prepared, Error> {
    let cloud = &prepared.cloud;
    let Some(normals) = cloud.normals.as_deref().filter(|n| n.len() == cloud.len()) else {
        return Err(Error::MissingAttribute {
            cloud: "source",
            attribute: "normals",
        });
    };
    let k = k.min(cloud.len()).max(1);
    let fits: Vec<(Point3f, Vec3f)> = (0..cloud.len())
        .into_par_iter()
        .map_init(Vec::new, |out, i| {
            let (p, n0) = (&cloud.positions[i], normals[i]);
            prepared.index.knn_within(p, k, f32::INFINITY, out);
            plane_fit(&cloud.positions, out)
                .map(|(c, n)| {
                    let n = if n.dot(&n0.cast::<f64>()) < 0.0 {
                        -n
                    } else {
                        n
                    };
                    let q = p.coords.cast::<f64>();
                    let q = q + n * n.dot(&(c - q));
                    (Point3f::from(q.cast::<f32>()), n.cast::<f32>())
                })
                .unwrap_or((*p, n0))
        })
        .collect();
    let mut out = cloud.clone();
    (out.positions, out.normals) = {
        let (p, n): (Vec<_>, Vec<_>) = fits.into_iter().unzip();
        (p, Some(n))
    };
    Prepared::new(out)
}

/// The centroid and unit normal of the neighbours `nb` of `points` (`None`: fewer than 3, or no
/// plane: the two smallest spreads within 1e-6 of each other and of zero).
fn plane_fit(points: &[Point3f], nb: &[Neighbor]) -> Option<(Vec3, Vec3)> {
    if nb.len() < 3 {
        return None;
    }
    let m = nb.len() as f64;
    let c = nb
        .iter()
        .map(|n| points[n.index as usize].coords.cast::<f64>())
        .sum::<Vec3>()
        / m;
    let cov = nb
        .iter()
        .map(|n| {
            let d = points[n.index as usize].coords.cast::<f64>() - c;
            d * d.transpose()
        })
        .sum::<Mat3>()
        / m;
    let e = cov.symmetric_eigen();
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| e.eigenvalues[a].total_cmp(&e.eigenvalues[b]));
    let (l0, l1) = (e.eigenvalues[order[0]], e.eigenvalues[order[1]]);
    // A line (or a point) has no plane: its two smallest spreads vanish together.
    if l1 <= 1e-6 * e.eigenvalues[order[2]].max(f64::MIN_POSITIVE) || !l0.is_finite() {
        return None;
    }
    let n = e.eigenvectors.column(order[0]).into_owned();
    let norm = n.norm();
    (norm > 0.0).then(|| (c, n / norm))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use cellscan_cloud::{Attributes, PointCloud};

    fn lists(p: &Prepared, k: usize) -> KnnLists {
        KnnLists::build(&p.cloud.positions, &p.index, k)
    }

    #[test]
    fn searched_and_listed_analyses_agree() {
        let noisy = plane(0.0007);
        let listed = Denoised::from_lists(&noisy, &lists(&noisy, 24)).unwrap();
        let searched = Denoised::searched(&noisy, 24).unwrap();
        assert_eq!(
            listed.prepared.cloud.positions,
            searched.prepared.cloud.positions
        );
        assert_eq!(listed.one_sided, searched.one_sided);
        assert_eq!(
            (listed.noise_m, listed.growth),
            (searched.noise_m, searched.growth)
        );
        assert!(listed.noise_m > 1e-4, "{}", listed.noise_m);
    }

    /// A 60 × 60 grid on z = 0 with 1 mm spacing, z with seeded Gaussian noise of σ = `amp`.
    fn plane(amp: f32) -> Prepared {
        noisy_plane(amp, 7)
    }

    /// [`plane`] with noise from `seed` (also the fixture of `cellscan_fine`'s tests).
    pub(crate) fn noisy_plane(amp: f32, seed: u64) -> Prepared {
        let mut rng = cellscan_sim::Rng::new(seed);
        let pts = (0..3600)
            .map(|i| {
                let (x, y) = ((i % 60) as f32 * 1e-3, (i / 60) as f32 * 1e-3);
                Point3f::new(x, y, amp * rng.normal() as f32)
            })
            .collect();
        let needs = Attributes {
            normals: true,
            ..Attributes::default()
        };
        Prepared::with_attributes(
            PointCloud::from_positions(pts),
            needs,
            true,
            &crate::PrepareParams::default(),
        )
        .unwrap()
    }

    #[test]
    fn curvature_is_told_from_noise() {
        // A clean sphere of radius 20 mm sampled at ~1 mm: the moves are the plane fit's sag.
        let pts: Vec<Point3f> = (0..4000)
            .map(|i| {
                let z = 1.0 - 2.0 * (i as f32 + 0.5) / 4000.0;
                let (r, a) = ((1.0 - z * z).sqrt(), i as f32 * 2.399_963);
                Point3f::new(r * a.cos(), r * a.sin(), z) * 0.02
            })
            .collect();
        let needs = Attributes {
            normals: true,
            ..Attributes::default()
        };
        let p = crate::PrepareParams::default();
        let sphere =
            Prepared::with_attributes(PointCloud::from_positions(pts), needs, true, &p).unwrap();
        let d = Denoised::new(&sphere, 40).unwrap();
        assert!(d.growth > 2.5, "{}", d.growth);
    }

    #[test]
    fn noise_is_measured_and_removed_across_the_surface() {
        let clean = plane(0.0);
        let (clean, s0) = along_normal(&clean, &lists(&clean, 40)).unwrap();
        assert!(s0 < 1e-7, "{s0}");
        assert_eq!(clean.cloud.len(), 3600);
        let noisy = plane(5e-4);
        let (den, s) = along_normal(&noisy, &lists(&noisy, 40)).unwrap();
        assert!(s > 2e-4 && s < 8e-4, "{s}");
        let d = Denoised::new(&noisy, 40).unwrap();
        assert!(
            d.growth < 1.5 && (d.noise_m - s).abs() < 1e-12,
            "{}",
            d.growth
        );
        let rms = |p: &Prepared| {
            (p.cloud.positions.iter().map(|q| q.z * q.z).sum::<f32>() / 3600.0).sqrt()
        };
        assert!(
            rms(&den) < 0.3 * rms(&noisy),
            "{} vs {}",
            rms(&den),
            rms(&noisy)
        );
        // The moves are across the surface (along z), hardly along it.
        let (mut along, mut across) = (0.0f32, 0.0f32);
        for (a, b) in den.cloud.positions.iter().zip(&noisy.cloud.positions) {
            along += (a.xy() - b.xy()).norm();
            across += (a.z - b.z).abs();
        }
        assert!(along < 0.2 * across, "{along} vs {across}");
    }

    #[test]
    fn plane_fits_remove_the_noise_and_steady_the_normals() {
        let noisy = plane(5e-4);
        let fit = project_onto_fits(&noisy, 40).unwrap();
        assert_eq!(fit.cloud.len(), noisy.cloud.len());
        let rms = |p: &Prepared| {
            (p.cloud.positions.iter().map(|q| q.z * q.z).sum::<f32>() / 3600.0).sqrt()
        };
        assert!(
            rms(&fit) < 0.3 * rms(&noisy),
            "{} vs {}",
            rms(&fit),
            rms(&noisy)
        );
        // The 40-point fits tilt less than the 20-point normals, and keep their side.
        let tilt = |p: &Prepared| {
            let n = p.cloud.normals.as_deref().unwrap();
            n.iter().map(|n| n.z.abs().min(1.0).acos()).sum::<f32>() / n.len() as f32
        };
        assert!(
            tilt(&fit) < 0.8 * tilt(&noisy),
            "{} vs {}",
            tilt(&fit),
            tilt(&noisy)
        );
        let (a, b) = (noisy.cloud.normals.unwrap(), fit.cloud.normals.unwrap());
        assert!(a.iter().zip(&b).all(|(a, b)| a.dot(b) > 0.0));
        let bare = Prepared::new(PointCloud::from_positions(noisy.cloud.positions)).unwrap();
        assert!(matches!(
            project_onto_fits(&bare, 40),
            Err(Error::MissingAttribute { .. })
        ));
    }
}
