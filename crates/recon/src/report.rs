//! The refined poses and the report as JSON (lengths in millimetres, angles in degrees in the report).

use crate::{EdgeStatus, Reconstruction};
use cellscan_geom::Iso3;
use serde_json::{Value, json};

fn matrix(a_from_b: &Iso3) -> Value {
    let m = a_from_b.to_homogeneous();
    Value::Array(
        (0..4)
            .map(|i| json!([m[(i, 0)], m[(i, 1)], m[(i, 2)], m[(i, 3)]]))
            .collect(),
    )
}

fn mm(m: f64) -> Value {
    if m.is_finite() {
        json!(m * 1e3)
    } else {
        Value::Null
    }
}

impl Reconstruction {
    /// `{"views": [{"name": ..., "world_from_camera": {"matrix": ..., "unit": "m"}}, ...]}` in the view
    /// order, metres (each pose is a pose object `cellscan_geom::parse_pose` reads).
    pub fn poses_json(&self) -> Value {
        let views: Vec<Value> = self
            .views
            .iter()
            .map(|v| json!({"name": v.name, "world_from_camera": {"matrix": matrix(&v.world_from_camera), "unit": "m"}}))
            .collect();
        json!({ "views": views })
    }

    /// Per view its correction, fit to the model and whether it was isolated; per edge its fitness,
    /// RMSE and status; overall the model's points and the graph's cost. No wall times (they are in
    /// [`Reconstruction::timing`]): the same views give the same bytes.
    pub fn report_json(&self) -> Value {
        let views: Vec<Value> = self
            .views
            .iter()
            .map(|v| {
                json!({
                    "name": v.name,
                    "points": v.points,
                    "correction_deg": v.correction_rad.to_degrees(),
                    "correction_mm": v.correction_m * 1e3,
                    "fitness": v.fitness,
                    "rmse_mm": mm(v.rmse_m),
                    "isolated": v.isolated,
                })
            })
            .collect();
        let edges: Vec<Value> = self
            .edges
            .iter()
            .map(|e| {
                let (status, reason) = match &e.status {
                    EdgeStatus::Kept => ("kept", None),
                    EdgeStatus::LowFitness => ("low_fitness", None),
                    EdgeStatus::Failed(r) => ("failed", Some(r.clone())),
                    EdgeStatus::Pruned => ("pruned", None),
                };
                json!({
                    "i": self.views[e.i].name, "j": self.views[e.j].name, "overlap": e.overlap,
                    "fitness": e.fitness, "rmse_mm": mm(e.rmse_m), "iterations": e.iterations,
                    "status": status, "reason": reason,
                })
            })
            .collect();
        json!({
            "model_points": self.model.len(),
            "views": views,
            "edges": edges,
            "graph": {
                "initial_cost": self.graph.initial_cost, "final_cost": self.graph.final_cost,
                "iterations": self.graph.iterations,
            },
        })
    }
}
