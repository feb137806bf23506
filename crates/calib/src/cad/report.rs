//! The result and its report: per corner, the distance between CAD and scan before and after (the
//! seed paper's Table 1), the leave-one-out error, rejected corners and why; Markdown and JSON.

use super::coarse::GlobalStart;
use super::corner_transform::Rejection;
use super::dense::DenseSummary;
use cellscan_geom::{Iso3, LengthUnit, Point3};
use serde_json::{Value, json};
use std::fmt::Write as _;

/// What became of one CAD corner.
#[derive(Debug, Clone, PartialEq)]
pub enum CornerStatus {
    /// Found and used in the transform.
    Used,
    /// Found, then left out by an outlier test.
    Rejected(Rejection),
    /// Not found in the scan, with the reason.
    NotFound(String),
}

/// One corner of the report. Lengths in metres.
#[derive(Debug, Clone, PartialEq)]
pub struct CornerResidual {
    /// Index among the CAD corners.
    pub id: usize,
    /// The CAD corner, CAD frame.
    pub cad: Point3,
    /// Convex (a box corner) or re-entrant.
    pub convex: bool,
    /// Smallest angle between its CAD normals, radians.
    pub min_angle_rad: f64,
    /// Used, rejected or not found.
    pub status: CornerStatus,
    /// The scan corner, scan frame (when found).
    pub scan: Option<Point3>,
    /// Its RMS standard deviation from the plane fits.
    pub sigma_m: Option<f64>,
    /// Scan points fitted per face.
    pub points: [usize; 3],
    /// Distance between the scan corner and the CAD corner under the start transform.
    pub before_m: Option<f64>,
    /// ... under the result.
    pub after_m: Option<f64>,
    /// ... under the transform fitted without this corner.
    pub leave_one_out_m: Option<f64>,
}

/// Mean, largest and standard deviation of some distances, metres.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stats {
    /// How many.
    pub count: usize,
    /// Mean.
    pub mean_m: f64,
    /// Largest.
    pub max_m: f64,
    /// Standard deviation (population).
    pub std_m: f64,
}

impl Stats {
    /// The statistics of `values` (zeros when empty).
    pub fn of(values: &[f64]) -> Self {
        if values.is_empty() {
            return Self::default();
        }
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
        Self {
            count: values.len(),
            mean_m: mean,
            max_m: values.iter().copied().fold(0.0, f64::max),
            std_m: var.sqrt(),
        }
    }

    fn json(&self, k: f64) -> Value {
        json!({"count": self.count, "mean": self.mean_m * k, "max": self.max_m * k, "std": self.std_m * k})
    }
}

/// The summary of a calibration.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CadSummary {
    /// Planar CAD faces (all, small ones included).
    pub planes: usize,
    /// CAD corners usable.
    pub cad_corners: usize,
    /// Corners found in the scan.
    pub found: usize,
    /// Corners used in the transform.
    pub used: usize,
    /// Distances of the used corners under the start transform.
    pub before: Stats,
    /// ... under the result.
    pub after: Stats,
    /// Leave-one-out errors of the used corners.
    pub leave_one_out: Stats,
    /// Median robust standard deviation of the scan's face fits, metres (the scan noise).
    pub noise_m: f64,
    /// Re-gathering passes.
    pub iterations: u32,
    /// The scale (1 unless estimated).
    pub scale: f64,
    /// How the start was given: `init`, `pairs` or `global`.
    pub start: &'static str,
    /// The global start's quality, when used.
    pub global: Option<GlobalStart>,
    /// The dense refinement, when run.
    pub dense: Option<DenseSummary>,
    /// Wall time, seconds.
    pub time_s: f64,
    /// Anything the user should know (a suspicious unit, few corners, ...).
    pub warnings: Vec<String>,
}

/// The calibration of a cell to its CAD.
#[derive(Debug, Clone, PartialEq)]
pub struct CadCalibration {
    /// Maps CAD points into the scan frame (metres); with an estimated scale, `x = s R p + t`.
    pub scan_from_cad: Iso3,
    /// The scale `s` (1 unless `--scale`).
    pub scale: f64,
    /// The transform from the corners alone (equal to `scan_from_cad` without dense refinement).
    pub corner_scan_from_cad: Iso3,
    /// The start transform.
    pub start_scan_from_cad: Iso3,
    /// Every CAD corner, in order.
    pub corners: Vec<CornerResidual>,
    /// The summary.
    pub summary: CadSummary,
}

fn matrix(iso: &Iso3, scale: f64, k: f64) -> Value {
    let m = iso.to_homogeneous();
    let rows: Vec<Value> = (0..4)
        .map(|r| {
            let row: Vec<f64> = (0..4)
                .map(|c| match (r, c) {
                    (3, _) => m[(r, c)],
                    (_, 3) => m[(r, c)] * k,
                    _ => m[(r, c)] * scale,
                })
                .collect();
            json!(row)
        })
        .collect();
    Value::Array(rows)
}

fn status_text(s: &CornerStatus) -> String {
    match s {
        CornerStatus::Used => "used".into(),
        CornerStatus::Rejected(Rejection::Ransac) => "rejected: not in the RANSAC consensus".into(),
        CornerStatus::Rejected(Rejection::Residual) => "rejected: residual test".into(),
        CornerStatus::NotFound(why) => format!("not found: {why}"),
    }
}

impl CadCalibration {
    /// The JSON report: `scan_from_cad` as `{"matrix", "unit"}` in `unit` (the scan's; metres when
    /// `None`), every corner with its residuals, and the summary. Lengths in `unit`. No wall time
    /// (it is in the summary's `time_s`): the same scan and CAD give the same bytes.
    pub fn to_json(&self, unit: Option<LengthUnit>) -> Value {
        let k = 1.0 / unit.map_or(1.0, LengthUnit::metres);
        let sym = unit.map_or("m", LengthUnit::symbol);
        let pt = |p: &Point3| json!([p.x * k, p.y * k, p.z * k]);
        let opt = |v: Option<f64>| v.map_or(Value::Null, |v| json!(v * k));
        let s = &self.summary;
        let corners: Vec<Value> = self
            .corners
            .iter()
            .map(|c| {
                json!({
                    "id": c.id,
                    "cad": pt(&c.cad),
                    "convex": c.convex,
                    "min_angle_deg": c.min_angle_rad.to_degrees(),
                    "status": status_text(&c.status),
                    "scan": c.scan.as_ref().map_or(Value::Null, pt),
                    "sigma": opt(c.sigma_m),
                    "points": c.points,
                    "before": opt(c.before_m),
                    "after": opt(c.after_m),
                    "leave_one_out": opt(c.leave_one_out_m),
                })
            })
            .collect();
        json!({
            "scan_from_cad": {"matrix": matrix(&self.scan_from_cad, self.scale, k), "unit": sym},
            "corner_scan_from_cad": {"matrix": matrix(&self.corner_scan_from_cad, self.scale, k), "unit": sym},
            "start_scan_from_cad": {"matrix": matrix(&self.start_scan_from_cad, 1.0, k), "unit": sym},
            "scale": self.scale,
            "unit": sym,
            "corners": corners,
            "summary": {
                "planes": s.planes,
                "cad_corners": s.cad_corners,
                "found": s.found,
                "used": s.used,
                "before": s.before.json(k),
                "after": s.after.json(k),
                "leave_one_out": s.leave_one_out.json(k),
                "noise": s.noise_m * k,
                "iterations": s.iterations,
                "start": s.start,
                "global": s.global.map(|g| json!({"fitness": g.fitness, "inlier_rmse": g.inlier_rmse_m * k})),
                "dense": s.dense.map(|d| json!({
                    "points": d.points, "inliers": d.inliers, "rmse": d.rmse_m * k,
                    "iterations": d.iterations, "moved": d.moved_m * k, "rotated_deg": d.rotated_rad.to_degrees(),
                })),
                "warnings": s.warnings,
            },
        })
    }

    /// The Markdown report: the per-corner table (the paper's Table 1 with more columns) and the summary.
    pub fn to_markdown(&self, unit: Option<LengthUnit>) -> String {
        let k = 1.0 / unit.map_or(1.0, LengthUnit::metres);
        let sym = unit.map_or("m", LengthUnit::symbol);
        let digits = if k >= 1000.0 { 3 } else { 6 };
        let f = |v: f64| format!("{:.*}", digits, v * k);
        let p = |q: &Point3| format!("{}, {}, {}", f(q.x), f(q.y), f(q.z));
        let o = |v: Option<f64>| v.map_or_else(|| "-".into(), f);
        let s = &self.summary;
        let mut md = String::from("# Cell calibration against CAD\n\n");
        let _ = writeln!(
            md,
            "{} of {} CAD corners found in the scan, {} used; start: {}; {} passes. Lengths in {sym}.\n",
            s.found, s.cad_corners, s.used, s.start, s.iterations
        );
        md.push_str("| No. | corner | CAD (x, y, z) | scan (x, y, z) | before | after | leave-one-out | σ | status |\n");
        md.push_str("|---:|---|---|---|---:|---:|---:|---:|---|\n");
        for c in &self.corners {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                c.id + 1,
                if c.convex { "convex" } else { "concave" },
                p(&c.cad),
                c.scan.as_ref().map_or_else(|| "-".into(), p),
                o(c.before_m),
                o(c.after_m),
                o(c.leave_one_out_m),
                o(c.sigma_m),
                status_text(&c.status)
            );
        }
        for (name, st) in [("mean", 0), ("max", 1), ("std", 2)] {
            let pick = |x: &Stats| match st {
                0 => x.mean_m,
                1 => x.max_m,
                _ => x.std_m,
            };
            let _ = writeln!(
                md,
                "| **{name}** | | | | {} | {} | {} | | |",
                f(pick(&s.before)),
                f(pick(&s.after)),
                f(pick(&s.leave_one_out))
            );
        }
        let _ = writeln!(
            md,
            "\nScan noise (median robust σ of the face fits): {}.",
            f(s.noise_m)
        );
        if (self.scale - 1.0).abs() > 0.0 {
            let _ = writeln!(md, "Scale: {:.6}.", self.scale);
        }
        if let Some(d) = &s.dense {
            let _ = writeln!(
                md,
                "Dense refinement: {} points, RMS {}, moved the corner estimate by {} and {:.4}°.",
                d.points,
                f(d.rmse_m),
                f(d.moved_m),
                d.rotated_rad.to_degrees()
            );
        }
        let m = matrix(&self.scan_from_cad, self.scale, k);
        let _ = writeln!(
            md,
            "\n`scan_from_cad` ({sym}):\n\n```\n{}\n```",
            rows_text(&m)
        );
        for w in &s.warnings {
            let _ = writeln!(md, "\n**Warning:** {w}");
        }
        md
    }
}

fn rows_text(m: &Value) -> String {
    m.as_array()
        .map(|rows| {
            rows.iter()
                .map(|r| {
                    r.as_array()
                        .map(|v| {
                            v.iter()
                                .map(|x| format!("{:>14.8}", x.as_f64().unwrap_or(f64::NAN)))
                                .collect::<Vec<_>>()
                                .join(" ")
                        })
                        .unwrap_or_default()
                })
                .collect::<Vec<_>>()
                .join("\n")
        })
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_are_population_statistics() {
        let s = Stats::of(&[1.0, 3.0]);
        assert_eq!((s.count, s.mean_m, s.max_m, s.std_m), (2, 2.0, 3.0, 1.0));
        assert_eq!(Stats::of(&[]).count, 0);
    }
}
