//! Parameters of the calibration against CAD and the coarse start.

use super::corner_transform::PairParams;
use super::corners::CornerParams;
use super::error::CadError;
use super::planes::PlaneParams;
use cellscan_geom::{Iso3, Point3};

/// Where the search starts.
#[derive(Debug, Clone, PartialEq)]
pub enum CadStart {
    /// A guess of `scan_from_cad` (metres), e.g. the nominal placement (`--init`); identity when the
    /// CAD is drawn in the scan's frame. The coarse alignment takes it from up to ~75 mm and 5° off.
    Init(Iso3),
    /// Three or more picked point pairs `(in CAD, in scan)`, metres (`--pairs`).
    Pairs(Vec<(Point3, Point3)>),
    /// Global registration (FPFH + RANSAC) of the scan to points sampled on the CAD (`--global`).
    Global,
}

/// Everything [`crate::calibrate_to_cad`] takes. Lengths in metres, angles in radians.
#[derive(Debug, Clone, PartialEq)]
pub struct CadParams {
    /// Planar faces of the CAD.
    pub planes: PlaneParams,
    /// Which intersections are corners and how far around them to gather scan points.
    pub corners: CornerParams,
    /// The corner-pair outlier tests (and `with_scale`, `--scale`).
    pub pairs: PairParams,
    /// Fewest scan points per face of a corner. Default 30.
    pub min_points: usize,
    /// Most scan points fitted per face (thinned evenly above). Default 20000.
    pub max_points_per_face: usize,
    /// Band around a predicted face on the first pass (it narrows to the fitted noise). Default 5 mm.
    pub initial_band_m: f64,
    /// Largest tilt of a fitted face from the CAD face in the estimate. Default 10°.
    pub max_tilt_rad: f64,
    /// Re-gathering passes at most. Default 10.
    pub max_iterations: u32,
    /// Run the coarse alignment (staged point-to-plane ICP of the scan to the sampled CAD) before the
    /// corners. Default `true`.
    pub coarse: bool,
    /// The largest start error the coarse alignment should take: its first correspondence bound. Default 0.1 m.
    pub coarse_max_offset_m: f64,
    /// The scan frame has z up and the scanners look down on the cell (a levelled tripod), so CAD faces
    /// pointing down are left out of the coarse alignment. Default `true`.
    pub scanner_above: bool,
    /// Finest voxel of the coarse alignment. Default `None`: 1/150 of the CAD diagonal, in [2 mm, 10 mm].
    pub coarse_voxel_m: Option<f64>,
    /// Refine with dense point-to-plane alignment of the scan to the CAD surface. Default `false`
    /// (the corners alone meet the accuracy goal; dense also fits clutter that touches the CAD).
    pub dense: bool,
    /// Dense refinement keeps this quantile of the pair distances. Default 0.8.
    pub dense_trim: f64,
    /// Check the CAD's and the scan's sizes for a unit mix-up. Default `true`.
    pub check_unit: bool,
    /// Seed of every random choice. Default 0.
    pub seed: u64,
}

impl Default for CadParams {
    fn default() -> Self {
        Self {
            planes: PlaneParams::default(),
            corners: CornerParams::default(),
            pairs: PairParams::default(),
            min_points: 30,
            max_points_per_face: 20_000,
            initial_band_m: 0.005,
            max_tilt_rad: 10f64.to_radians(),
            max_iterations: 10,
            coarse: true,
            coarse_max_offset_m: 0.1,
            scanner_above: true,
            coarse_voxel_m: None,
            dense: false,
            dense_trim: 0.8,
            check_unit: true,
            seed: 0,
        }
    }
}

impl CadParams {
    /// Checks the ranges.
    ///
    /// # Errors
    /// [`CadError::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), CadError> {
        let positive = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(CadError::InvalidParameter {
                    name,
                    reason: format!("{v} must be positive"),
                })
            }
        };
        positive("initial_band_m", self.initial_band_m)?;
        positive("max_tilt_rad", self.max_tilt_rad)?;
        positive("corners.max_radius_m", self.corners.max_radius_m)?;
        positive("corners.min_angle_rad", self.corners.min_angle_rad)?;
        positive("pairs.ransac_threshold_m", self.pairs.ransac_threshold_m)?;
        positive("coarse_max_offset_m", self.coarse_max_offset_m)?;
        if let Some(v) = self.coarse_voxel_m {
            positive("coarse_voxel_m", v)?;
        }
        if self.min_points < 3 {
            return Err(CadError::InvalidParameter {
                name: "min_points",
                reason: format!("{} is below 3", self.min_points),
            });
        }
        if self.max_points_per_face < self.min_points {
            return Err(CadError::InvalidParameter {
                name: "max_points_per_face",
                reason: "must be at least min_points".into(),
            });
        }
        if !(self.dense_trim > 0.0 && self.dense_trim <= 1.0) {
            return Err(CadError::InvalidParameter {
                name: "dense_trim",
                reason: format!("{} is not in (0, 1]", self.dense_trim),
            });
        }
        Ok(())
    }
}
