//! Coarse-to-fine: clouds prepared once (points, the attributes a method needs, a kd-tree), a voxel
//! pyramid of them (cellscan ICP walks it coarse to fine with a shrinking correspondence distance).

use crate::{Denoised, Error};
use cellscan_cloud::{Attributes, KdTree, KnnLists, PointCloud};
use cellscan_filter::{
    CovarianceRegularization, CovariancesParams, Neighborhood, NormalOrientation, NormalsParams,
    VoxelAnchor, VoxelDownsampleParams, estimate_covariances, estimate_normals,
    estimate_normals_from_lists, voxel_downsample,
};
use cellscan_geom::Point3;
use std::sync::OnceLock;

/// How missing normals and covariances are estimated when a method needs them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrepareParams {
    /// Neighbours per estimate (the point included; capped at the cloud size). Default 20.
    pub knn: usize,
    /// Neighbours per estimate on the finest level of a [`Pyramid`] (`None`: `knn`). Default `None`;
    /// [`crate::CellscanParams::low_noise`] 40: a wider plane fit there averages the points' noise out of the normals.
    pub finest_knn: Option<usize>,
    /// Also keep the finest level of a [`Pyramid`] projected onto its local planes
    /// ([`Level::denoised`], cellscan ICP's finest stage). Default `false`; cellscan ICP's default `true`.
    pub denoise_finest: bool,
    /// Normals point towards this viewpoint (the cloud frame's origin, i.e. the sensor, by default).
    pub viewpoint: Point3,
    /// GICP covariances: `U diag(1, 1, ε) Uᵀ`. Default ε = 1e-3.
    pub covariance_epsilon: f64,
}

impl Default for PrepareParams {
    fn default() -> Self {
        Self {
            knn: 20,
            finest_knn: None,
            denoise_finest: false,
            viewpoint: Point3::origin(),
            covariance_epsilon: 1e-3,
        }
    }
}

/// A cloud ready to register: its points with the attributes a method needs, and a kd-tree over them.
/// Build it once and reuse it across calls (the tree is never rebuilt inside a registration).
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The points and attributes.
    pub cloud: PointCloud,
    /// A kd-tree over `cloud.positions`.
    pub index: KdTree,
}

impl Prepared {
    /// Builds the index of `cloud` as it is.
    ///
    /// # Errors
    /// [`Error::Cloud`] when the index cannot be built.
    pub fn new(cloud: PointCloud) -> Result<Self, Error> {
        let index = KdTree::build(&cloud.positions)?;
        Ok(Self { cloud, index })
    }

    /// Builds the index and estimates the attributes of `needs` that `cloud` lacks
    /// (`recompute`: estimate them even when present).
    ///
    /// # Errors
    /// [`Error::Cloud`] when the index or an estimate fails (e.g. too few points).
    pub fn with_attributes(
        cloud: PointCloud,
        needs: Attributes,
        recompute: bool,
        params: &PrepareParams,
    ) -> Result<Self, Error> {
        let mut prepared = Self::new(cloud)?;
        let k = params.knn.min(prepared.cloud.len()).max(1);
        if needs.normals && (recompute || prepared.cloud.normals.is_none()) {
            let p = NormalsParams {
                neighborhood: Neighborhood::Knn { k },
                orientation: NormalOrientation::TowardsViewpoint(params.viewpoint),
            };
            estimate_normals(&mut prepared.cloud, &prepared.index, &p)?;
        }
        if needs.covariances && (recompute || prepared.cloud.covariances.is_none()) {
            let p = CovariancesParams {
                neighborhood: Neighborhood::Knn { k },
                regularization: CovarianceRegularization::PlaneLike {
                    epsilon: params.covariance_epsilon,
                },
            };
            estimate_covariances(&mut prepared.cloud, &prepared.index, &p)?;
        }
        Ok(prepared)
    }

    /// [`Prepared::with_attributes`] recomputing every attribute asked for, the normals from one
    /// k-nearest search of every point, returned for other estimates of the same cloud (points ×
    /// `knn` entries: for clouds whose lists [`KnnLists::fit`]).
    ///
    /// # Errors
    /// As [`Prepared::with_attributes`].
    pub fn with_listed_attributes(
        cloud: PointCloud,
        needs: Attributes,
        params: &PrepareParams,
    ) -> Result<(Self, KnnLists), Error> {
        let normals = Attributes {
            normals: false,
            ..needs
        };
        let mut prepared = Self::with_attributes(cloud, normals, true, params)?;
        let k = params.knn.min(prepared.cloud.len()).max(1);
        let lists = KnnLists::build(&prepared.cloud.positions, &prepared.index, k);
        if needs.normals {
            let orientation = NormalOrientation::TowardsViewpoint(params.viewpoint);
            estimate_normals_from_lists(&mut prepared.cloud, &lists, k, &orientation)?;
        }
        Ok((prepared, lists))
    }
}

/// One level of a pyramid: the cloud at one voxel size.
#[derive(Debug, Clone)]
pub struct Level {
    /// The voxel edge it was downsampled with, metres (0: not downsampled).
    pub voxel_m: f64,
    /// The prepared cloud.
    pub prepared: Prepared,
    /// The same points projected onto their local planes, with the noise that removed (built on the
    /// finest level with [`PrepareParams::denoise_finest`]; cellscan ICP builds it itself otherwise).
    pub denoised: Option<Denoised>,
    /// Each point's one-sidedness for a neighbourhood size, measured on first use: a pyramid built
    /// once per view is the target of many pairs (multi-view reconstruction), and the border test
    /// of cellscan ICP's finest stage would otherwise redo the k-nearest search for each of them.
    one_sided: OnceLock<(usize, Vec<f32>)>,
    /// The points projected onto `k`-neighbour plane fits, made on first use ([`Level::model_fit`]).
    model_fit: OnceLock<(usize, Prepared)>,
}

impl Level {
    /// A level of `prepared` downsampled with `voxel_m` (0: as it is), with its denoised analysis.
    pub fn new(voxel_m: f64, prepared: Prepared, denoised: Option<Denoised>) -> Self {
        Self {
            voxel_m,
            prepared,
            denoised,
            one_sided: OnceLock::new(),
            model_fit: OnceLock::new(),
        }
    }

    /// The level's points projected onto the planes fitted to their `k` nearest neighbours, normals
    /// from the same fits: what cellscan ICP's finest stage runs on for a noisy scan against a
    /// noise-free model (step 4b of `cellscan_icp.md`). Made on first use and kept for this `k` (a scan
    /// registered to several models, or preprocessing done ahead of the registration).
    ///
    /// # Errors
    /// [`Error::MissingAttribute`] without normals; [`Error::Cloud`] when the index fails.
    pub fn model_fit(&self, k: usize) -> Result<std::borrow::Cow<'_, Prepared>, Error> {
        loop {
            match self.model_fit.get() {
                Some((kept_k, p)) if *kept_k == k => return Ok(std::borrow::Cow::Borrowed(p)),
                Some(_) => {
                    let p = crate::denoise::project_onto_fits(&self.prepared, k)?;
                    return Ok(std::borrow::Cow::Owned(p));
                }
                None => {
                    let p = crate::denoise::project_onto_fits(&self.prepared, k)?;
                    // Another thread may have set it first: then that one is read back.
                    let _ = self.model_fit.set((k, p));
                }
            }
        }
    }

    /// The one-sidedness of every point over its `k` nearest neighbours (see `border.rs`), from the
    /// denoised analysis when there is one, else measured once and kept for this `k`.
    pub(crate) fn one_sidedness(&self, k: usize) -> std::borrow::Cow<'_, [f32]> {
        if let Some(d) = &self.denoised {
            return std::borrow::Cow::Borrowed(&d.one_sided);
        }
        let (kept_k, ratios) = self
            .one_sided
            .get_or_init(|| (k, crate::border::one_sidedness(&self.prepared, k)));
        if *kept_k == k {
            std::borrow::Cow::Borrowed(ratios)
        } else {
            std::borrow::Cow::Owned(crate::border::one_sidedness(&self.prepared, k))
        }
    }
}

/// How to build a [`Pyramid`].
#[derive(Debug, Clone, PartialEq)]
pub struct PyramidParams {
    /// Voxel edges, coarse to fine, metres (0 keeps the cloud as it is).
    pub voxels_m: Vec<f64>,
    /// Attributes to estimate at every level (recomputed from each level's own points).
    pub needs: Attributes,
    /// How they are estimated.
    pub prepare: PrepareParams,
}

/// Prepared clouds at several voxel sizes, coarse first.
#[derive(Debug, Clone)]
pub struct Pyramid {
    /// The levels, coarse to fine.
    pub levels: Vec<Level>,
}

impl Pyramid {
    /// Downsamples `cloud` (voxel averages on the frame-origin grid) at each voxel size and prepares each level.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for no levels or a negative voxel, [`Error::Cloud`] when a level fails.
    pub fn build(cloud: &PointCloud, params: &PyramidParams) -> Result<Self, Error> {
        if params.voxels_m.is_empty() {
            return Err(Error::InvalidParameter {
                name: "voxels_m",
                reason: "no levels".into(),
            });
        }
        let mut levels = Vec::with_capacity(params.voxels_m.len());
        let last = params.voxels_m.len() - 1;
        for (l, &voxel_m) in params.voxels_m.iter().enumerate() {
            if !(voxel_m.is_finite() && voxel_m >= 0.0) {
                return Err(Error::InvalidParameter {
                    name: "voxels_m",
                    reason: format!("{voxel_m} m"),
                });
            }
            let level = if voxel_m > 0.0 {
                let p = VoxelDownsampleParams {
                    voxel_size_m: voxel_m,
                    anchor: VoxelAnchor::FrameOrigin,
                };
                voxel_downsample(cloud, &p)?
            } else {
                cloud.clone()
            };
            let prepare = match params.prepare.finest_knn {
                Some(k) if l == last => PrepareParams {
                    knn: k,
                    ..params.prepare
                },
                _ => params.prepare,
            };
            // The finest level's normals and its denoised analysis read one k-nearest search (when
            // its lists fit in memory).
            let finest_denoised = l == last && prepare.denoise_finest && params.needs.normals;
            let (prepared, denoised) = if finest_denoised && KnnLists::fit(level.len(), prepare.knn)
            {
                let (prepared, lists) =
                    Prepared::with_listed_attributes(level, params.needs, &prepare)?;
                let denoised = Denoised::from_lists(&prepared, &lists)?;
                (prepared, Some(denoised))
            } else {
                let prepared = Prepared::with_attributes(level, params.needs, true, &prepare)?;
                let denoised = if finest_denoised {
                    Some(Denoised::new(&prepared, prepare.knn)?)
                } else {
                    None
                };
                (prepared, denoised)
            };
            levels.push(Level::new(voxel_m, prepared, denoised));
        }
        Ok(Self { levels })
    }

    /// The finest level.
    pub fn finest(&self) -> Option<&Level> {
        self.levels.last()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cellscan_sim::{PanelSampling, sample_panel};

    #[test]
    fn pyramid_levels_shrink_and_carry_attributes() {
        let cloud = sample_panel(&PanelSampling {
            points: 5000,
            ..PanelSampling::default()
        });
        let needs = Attributes {
            normals: true,
            covariances: true,
            ..Attributes::default()
        };
        let params = PyramidParams {
            voxels_m: vec![0.02, 0.005, 0.0],
            needs,
            prepare: PrepareParams::default(),
        };
        let p = Pyramid::build(&cloud, &params).unwrap();
        let sizes: Vec<usize> = p.levels.iter().map(|l| l.prepared.cloud.len()).collect();
        assert!(
            sizes[0] < sizes[1] && sizes[1] < sizes[2] && sizes[2] == 5000,
            "{sizes:?}"
        );
        for l in &p.levels {
            assert!(l.prepared.cloud.covariances.is_some() && l.prepared.cloud.normals.is_some());
        }
        let bad = PyramidParams {
            voxels_m: vec![],
            ..params
        };
        assert!(matches!(
            Pyramid::build(&cloud, &bad),
            Err(Error::InvalidParameter { .. })
        ));
    }
}
