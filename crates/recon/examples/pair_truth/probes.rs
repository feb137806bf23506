//! Probes of one pair: the true normals, the stickiness and stiffness of the re-associated
//! objective, the finest residual's RMS.

use cellscan_cloud::{KdTree, PointCloud, SpatialIndex};
use cellscan_geom::{Iso3, Mat6, Vec6, se3_exp};
use cellscan_register::{
    Clouds, CorrespondenceParams, IcpProblem, PointToPlane, Prepared, Problem, Pyramid,
};

/// Every finest-level point of `noisy` takes the normal of its nearest point in `clean` (the same
/// view without noise): the true surface's normal at the noisy points.
pub(crate) fn true_normals(noisy: &mut Pyramid, clean: &Pyramid) {
    let (Some(n), Some(c)) = (noisy.levels.last_mut(), clean.levels.last()) else {
        return;
    };
    let cn = c.prepared.cloud.normals.as_deref().unwrap_or(&[]);
    let normals: Vec<_> = n
        .prepared
        .cloud
        .positions
        .iter()
        .map(|p| {
            let hit = c.prepared.index.nearest_within(p, f32::INFINITY);
            hit.map_or(cellscan_geom::Vec3f::z(), |h| cn[h.index as usize])
        })
        .collect();
    let old = n.prepared.cloud.normals.as_deref().unwrap_or(&[]);
    let tilt: f64 = normals
        .iter()
        .zip(old)
        .map(|(a, b)| f64::from(a.dot(b).abs().min(1.0)).acos().to_degrees())
        .sum::<f64>()
        / old.len().max(1) as f64;
    eprintln!("true normals: mean tilt of the estimated ones {tilt:.2} deg");
    *n = cellscan_register::Level::new(
        n.voxel_m,
        cellscan_register::Prepared {
            cloud: PointCloud {
                normals: Some(normals),
                ..n.prepared.cloud.clone()
            },
            index: n.prepared.index.clone(),
        },
        None,
    );
}

/// Point-to-plane with re-association of `s` to `t` within `d`, linearised at `pose`: the problem,
/// its `H`, and the probe steps of 0.3 mm along the eigen-directions of `H` (rotations scaled by the
/// source radius), from the weakest to the stiffest.
fn probe_steps<'a>(
    t: &'a Prepared,
    s: &'a Prepared,
    pose: &Iso3,
    d: f64,
) -> (
    IcpProblem<'a, KdTree, KdTree, PointToPlane>,
    Mat6,
    Vec<Vec6>,
) {
    let clouds = Clouds::new(&t.cloud, &s.cloud);
    let params = CorrespondenceParams {
        max_dist_m: d,
        ..CorrespondenceParams::default()
    };
    let mut problem = IcpProblem::new(clouds, &t.index, None::<&KdTree>, PointToPlane, params);
    let l = problem.length_scale_m();
    let h = problem.linearize(pose).h;
    let scale = Vec6::new(1.0 / l, 1.0 / l, 1.0 / l, 1.0, 1.0, 1.0);
    let eig = Mat6::from_fn(|a, b| h[(a, b)] * scale[a] * scale[b]).symmetric_eigen();
    let mut order: Vec<usize> = (0..6).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let steps = order
        .iter()
        .map(|&k| {
            eig.eigenvectors
                .column(k)
                .into_owned()
                .component_mul(&scale)
                * 3e-4
        })
        .collect();
    (problem, h, steps)
}

/// `1 − δᵀ(b(+δ) − b(−δ)) / (2 δᵀ H δ)` for point-to-plane at `pose` with re-association, along
/// the stiffest and the weakest direction of `H` (rotations scaled by the source radius), each moved
/// by 0.3 mm: 0 when the matches stay put, towards 1 when they follow the source (the restoring
/// force of the re-associated objective is that fraction weaker than its Gauss-Newton model).
pub(crate) fn stickiness(t: &Prepared, s: &Prepared, pose: &Iso3, d: f64) -> (f64, f64) {
    let (mut problem, h, steps) = probe_steps(t, s, pose, d);
    let mut along = |dir: &Vec6| {
        let plus = problem.linearize(&(pose * se3_exp(dir))).b;
        let minus = problem.linearize(&(pose * se3_exp(&-dir))).b;
        1.0 - dir.dot(&(plus - minus)) / (2.0 * dir.dot(&(h * dir)))
    };
    (along(&steps[5]), along(&steps[0]))
}

/// The effective stiffness `K = ∂b/∂δ` of point-to-plane at `pose` with re-association (central
/// differences of ±0.3 mm along each eigen-direction of `H`), symmetrised, and `H`.
pub(crate) fn stiffness(t: &Prepared, s: &Prepared, pose: &Iso3, d: f64) -> (Mat6, Mat6) {
    let (mut problem, h, steps) = probe_steps(t, s, pose, d);
    let (mut dirs, mut db) = (Mat6::zeros(), Mat6::zeros());
    for (k, dir) in steps.iter().enumerate() {
        let plus = problem.linearize(&(pose * se3_exp(dir))).b;
        let minus = problem.linearize(&(pose * se3_exp(&-dir))).b;
        dirs.set_column(k, dir);
        db.set_column(k, &((plus - minus) * 0.5));
    }
    let k = db * dirs.try_inverse().unwrap_or_else(Mat6::zeros);
    ((k + k.transpose()) * 0.5, h)
}

/// RMS of the point-to-plane residual (target normals) of the finest level at `t`, within `d`.
pub(crate) fn residual_rms(t: &Pyramid, s: &Pyramid, pose: &Iso3, d: f64) -> f64 {
    let (tl, sl) = (&t.levels[t.levels.len() - 1], &s.levels[s.levels.len() - 1]);
    let normals = tl.prepared.cloud.normals.as_deref().unwrap_or(&[]);
    let (mut sum, mut n) = (0.0, 0usize);
    for p in &sl.prepared.cloud.positions {
        let q = pose * p.cast::<f64>();
        if let Some(hit) = tl.prepared.index.nearest_within(&q.cast(), d as f32) {
            let y = tl.prepared.cloud.positions[hit.index as usize].cast::<f64>();
            let r = normals[hit.index as usize].cast::<f64>().dot(&(q - y));
            sum += r * r;
            n += 1;
        }
    }
    (sum / n.max(1) as f64).sqrt()
}
