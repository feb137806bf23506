//! Corner features: points where three planar CAD faces meet (convex and concave).
//!
//! Candidate triples are faces whose bounding boxes touch pairwise. A triple is kept when its normals
//! are well conditioned (the smallest angle between two of them at least `min_angle_rad`) and the
//! planes' intersection lies on all three faces. For each face the corner also records which of the
//! four sectors cut by the other two planes the face occupies near the corner (a box corner has one
//! sector per face, a re-entrant notch up to three), and every CAD face within the gathering ball as
//! a patch of triangles, so that a scan point is given to a face only when that face is the nearest
//! CAD surface to it: neighbouring parts, coplanar faces of other objects and the hidden sides of
//! thin plates then do not leak into a corner's fit, and the ball can be large.

use super::error::CadError;
use super::geometry::{closest_on_triangle, intersect_planes, min_normal_angle, normal_matrix};
use super::planes::CadPlane;
use cellscan_cloud::TriMesh;
use cellscan_geom::{Point3, Vec3};

/// How corners are chosen. Lengths in metres, angles in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CornerParams {
    /// Smallest angle between two of the three normals. Default 25°.
    pub min_angle_rad: f64,
    /// Largest distance of the intersection from each face. Default `None`: 1e-5 of the mesh diagonal + 1 µm.
    pub on_mesh_tolerance_m: Option<f64>,
    /// The gathering radius around a corner. Default 0.15 m.
    pub max_radius_m: f64,
    /// A corner's feature size (how close to its edges scan points are trusted, where its sectors are
    /// probed) is this share of the distance to the nearest other corner, at most the radius. Default 0.45.
    pub radius_share: f64,
}

impl Default for CornerParams {
    fn default() -> Self {
        Self {
            min_angle_rad: 25f64.to_radians(),
            on_mesh_tolerance_m: None,
            max_radius_m: 0.15,
            radius_share: 0.45,
        }
    }
}

/// A three-plane corner of the CAD, in the CAD frame.
#[derive(Debug, Clone, PartialEq)]
pub struct CadCorner {
    /// The intersection point, metres.
    pub position: Point3,
    /// Indices of the three faces in the plane list.
    pub planes: [usize; 3],
    /// Their outward unit normals.
    pub normals: [Vec3; 3],
    /// Their offsets (`n · x = d`), metres.
    pub offsets: [f64; 3],
    /// Smallest angle between two of the normals, radians.
    pub min_angle_rad: f64,
    /// Whether the solid is convex there (a box corner) rather than re-entrant.
    pub convex: bool,
    /// For face `i`, the sectors `(sign of distance to plane j, to plane k)` (j < k, the other two) it
    /// occupies near the corner, as bits `1 << (2 * (sj > 0) + (sk > 0))`.
    pub sectors: [u8; 3],
    /// The radius within which scan points are gathered, metres.
    pub radius_m: f64,
    /// The feature size: `radius_share` times the distance to the nearest other corner, metres.
    pub feature_m: f64,
    /// Every CAD face within `radius_m` (the corner's own three first, in slot order).
    pub nearby: Vec<FacePatch>,
}

/// The triangles of one CAD face that lie within a corner's gathering ball.
#[derive(Debug, Clone, PartialEq)]
pub struct FacePatch {
    /// Index of the face in the plane list.
    pub plane: usize,
    /// The face's outward unit normal.
    pub normal: Vec3,
    /// Its offset (`normal · x = offset_m`), metres.
    pub offset_m: f64,
    /// Its triangles' vertices, CAD frame, metres.
    pub triangles: Vec<[Point3; 3]>,
}

impl FacePatch {
    /// Distance from `p` to the face's plane, metres: never more than [`Self::distance`].
    pub fn plane_distance(&self, p: &Point3) -> f64 {
        (self.normal.dot(&p.coords) - self.offset_m).abs()
    }

    /// Distance from `p` to the patch, metres.
    pub fn distance(&self, p: &Point3) -> f64 {
        self.triangles
            .iter()
            .map(|[a, b, c]| (closest_on_triangle(p, a, b, c) - p).norm())
            .fold(f64::INFINITY, f64::min)
    }
}

impl CadCorner {
    /// The other two face slots of slot `i`, in order.
    pub fn others(i: usize) -> (usize, usize) {
        match i {
            0 => (1, 2),
            1 => (0, 2),
            _ => (0, 1),
        }
    }
}

/// What the corner search found and rejected (for the error message and the report).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CornerSearch {
    /// The usable corners.
    pub corners: Vec<CadCorner>,
    /// Faces used.
    pub planes: usize,
    /// Faces too small to use.
    pub small_planes: usize,
    /// Triples of neighbouring faces looked at.
    pub candidates: usize,
    /// Triples rejected as near-parallel.
    pub ill_conditioned: usize,
    /// Triples whose intersection is not on the three faces.
    pub off_mesh: usize,
}

/// Finds the corners of `mesh` from its faces (as [`super::planes::extract_planes`] returns them).
///
/// # Errors
/// [`CadError::NoUsableCorners`] (with the counts) when none is found.
pub fn find_corners(
    mesh: &TriMesh,
    planes: &[CadPlane],
    min_area_m2: f64,
    params: &CornerParams,
) -> Result<CornerSearch, CadError> {
    let diagonal = mesh.aabb().map_or(0.0, |b| b.extent().norm());
    let tol = params.on_mesh_tolerance_m.unwrap_or(1e-5 * diagonal + 1e-6);
    let used: Vec<usize> = (0..planes.len())
        .filter(|&i| planes[i].area_m2 >= min_area_m2)
        .collect();
    let mut search = CornerSearch {
        planes: planes.len(),
        small_planes: planes.len() - used.len(),
        ..CornerSearch::default()
    };
    let touches = |a: &CadPlane, b: &CadPlane| {
        (0..3).all(|k| a.min[k] <= b.max[k] + tol && b.min[k] <= a.max[k] + tol)
    };
    let mut found: Vec<CadCorner> = Vec::new();
    for (x, &i) in used.iter().enumerate() {
        for (y, &j) in used.iter().enumerate().skip(x + 1) {
            if !touches(&planes[i], &planes[j]) {
                continue;
            }
            for &k in used.iter().skip(y + 1) {
                if !touches(&planes[i], &planes[k]) || !touches(&planes[j], &planes[k]) {
                    continue;
                }
                search.candidates += 1;
                let ids = [i, j, k];
                let normals = ids.map(|p| planes[p].normal);
                let offsets = ids.map(|p| planes[p].offset_m);
                let angle = min_normal_angle(&normals);
                if angle < params.min_angle_rad {
                    search.ill_conditioned += 1;
                    continue;
                }
                let Some(position) = intersect_planes(&normals, &offsets) else {
                    search.ill_conditioned += 1;
                    continue;
                };
                if ids
                    .iter()
                    .any(|&p| planes[p].distance_to_face(mesh, &position) > tol)
                {
                    search.off_mesh += 1;
                    continue;
                }
                let corner = CadCorner {
                    position,
                    planes: ids,
                    normals,
                    offsets,
                    min_angle_rad: angle,
                    convex: true,
                    sectors: [0; 3],
                    radius_m: params.max_radius_m,
                    feature_m: params.max_radius_m,
                    nearby: Vec::new(),
                };
                // Several triples can meet at one point (a box standing on a table: its bottom and the
                // table top): keep the best conditioned, then the one with the largest faces (the
                // table top, which a scan sees, rather than the hidden bottom).
                let area = |ids: &[usize; 3]| ids.iter().map(|&p| planes[p].area_m2).sum::<f64>();
                match found
                    .iter_mut()
                    .find(|c| (c.position - position).norm() < 10.0 * tol)
                {
                    Some(c)
                        if angle > c.min_angle_rad + 1e-9
                            || (angle > c.min_angle_rad - 1e-9 && area(&ids) > area(&c.planes)) =>
                    {
                        *c = corner;
                    }
                    Some(_) => {}
                    None => found.push(corner),
                }
            }
        }
    }
    if found.is_empty() {
        return Err(CadError::NoUsableCorners {
            planes: search.planes,
            small: search.small_planes,
            min_area_m2,
            candidates: search.candidates,
            ill_conditioned: search.ill_conditioned,
            off_mesh: search.off_mesh,
            min_angle_deg: params.min_angle_rad.to_degrees(),
        });
    }
    let positions: Vec<Point3> = found.iter().map(|c| c.position).collect();
    for (n, c) in found.iter_mut().enumerate() {
        let nearest = positions
            .iter()
            .enumerate()
            .filter(|&(m, _)| m != n)
            .map(|(_, p)| (p - c.position).norm())
            .fold(f64::INFINITY, f64::min);
        c.feature_m = (params.radius_share * nearest).min(params.max_radius_m);
        classify(mesh, planes, c, tol);
        c.nearby = nearby_patches(mesh, planes, c);
    }
    search.corners = found;
    Ok(search)
}

/// The faces (any size: small ones occlude too) with triangles within the corner's ball, its own three first.
fn nearby_patches(mesh: &TriMesh, planes: &[CadPlane], c: &CadCorner) -> Vec<FacePatch> {
    let r = c.radius_m;
    let near_box = |min: &Point3, max: &Point3| {
        let d = Vec3::from_fn(|k, _| {
            (min[k] - c.position[k])
                .max(c.position[k] - max[k])
                .max(0.0)
        });
        d.norm() <= r
    };
    let order = c
        .planes
        .iter()
        .copied()
        .chain((0..planes.len()).filter(|p| !c.planes.contains(p)));
    let mut patches = Vec::new();
    for p in order {
        let plane = &planes[p];
        if !near_box(&plane.min, &plane.max) {
            continue;
        }
        let triangles: Vec<[Point3; 3]> = plane
            .triangles
            .iter()
            .map(|&t| mesh.triangle(t as usize).map(|v| v.cast::<f64>()))
            .filter(|tri| {
                let min = Point3::from(Vec3::from_fn(|k, _| {
                    tri.iter().map(|v| v[k]).fold(f64::INFINITY, f64::min)
                }));
                let max = Point3::from(Vec3::from_fn(|k, _| {
                    tri.iter().map(|v| v[k]).fold(f64::NEG_INFINITY, f64::max)
                }));
                near_box(&min, &max)
            })
            .collect();
        if !triangles.is_empty() || c.planes.contains(&p) {
            patches.push(FacePatch {
                plane: p,
                normal: plane.normal,
                offset_m: plane.offset_m,
                triangles,
            });
        }
    }
    patches
}

/// Fills the sectors each face occupies near the corner and whether the corner is convex.
fn classify(mesh: &TriMesh, planes: &[CadPlane], c: &mut CadCorner, tol: f64) {
    let n = normal_matrix(&c.normals);
    let mut inward = 0.0;
    for i in 0..3 {
        let (j, k) = CadCorner::others(i);
        let mut bits = 0u8;
        for sj in [-1.0, 1.0] {
            for sk in [-1.0, 1.0] {
                let mut rhs = Vec3::zeros();
                rhs[j] = sj;
                rhs[k] = sk;
                let Some(inv) = n.try_inverse() else { continue };
                let dir = inv * rhs;
                let hit = [0.1, 0.3].iter().any(|&f| {
                    let q = c.position + dir * (f * c.feature_m / dir.norm().max(1e-12));
                    planes[c.planes[i]].distance_to_face(mesh, &q) <= tol.max(1e-3 * c.feature_m)
                });
                if hit {
                    bits |= 1 << (2 * usize::from(sj > 0.0) + usize::from(sk > 0.0));
                    // A face of a convex corner lies behind the other two planes.
                    inward += sj + sk;
                }
            }
        }
        c.sectors[i] = bits;
    }
    c.convex = inward < 0.0;
}

#[cfg(test)]
mod tests {
    use super::super::planes::{PlaneParams, extract_planes};
    use super::*;
    use cellscan_geom::Point3f;

    fn cube(size: f32) -> TriMesh {
        let v = |x: f32, y: f32, z: f32| Point3f::new(x * size, y * size, z * size);
        let vertices = vec![
            v(0., 0., 0.),
            v(1., 0., 0.),
            v(1., 1., 0.),
            v(0., 1., 0.),
            v(0., 0., 1.),
            v(1., 0., 1.),
            v(1., 1., 1.),
            v(0., 1., 1.),
        ];
        let triangles = vec![
            [0, 2, 1],
            [0, 3, 2],
            [4, 5, 6],
            [4, 6, 7],
            [0, 1, 5],
            [0, 5, 4],
            [3, 7, 6],
            [3, 6, 2],
            [0, 4, 7],
            [0, 7, 3],
            [1, 2, 6],
            [1, 6, 5],
        ];
        TriMesh {
            vertices,
            triangles,
            ..TriMesh::default()
        }
    }

    #[test]
    fn a_cube_has_eight_convex_corners_one_sector_each() {
        let mesh = cube(0.2);
        let planes = extract_planes(&mesh, &PlaneParams::default()).unwrap();
        let s = find_corners(&mesh, &planes, 1e-5, &CornerParams::default()).unwrap();
        assert_eq!(s.corners.len(), 8);
        // Opposite faces do not touch, so the only candidates are the eight corners.
        assert_eq!(s.candidates, 8);
        assert_eq!(s.ill_conditioned, 0);
        for c in &s.corners {
            assert!(c.convex);
            assert!(
                c.sectors.iter().all(|b| b.count_ones() == 1),
                "{:?}",
                c.sectors
            );
            assert!((c.feature_m - 0.09).abs() < 1e-6);
            assert!((c.radius_m - 0.15).abs() < 1e-12);
            // The three own faces, nothing else: the opposite faces are 0.2 m away.
            assert_eq!(c.nearby.len(), 3);
            assert_eq!(
                c.nearby.iter().map(|p| p.plane).collect::<Vec<_>>(),
                c.planes
            );
            for k in 0..3 {
                let v = c.position[k] as f32;
                assert!(v.abs() < 1e-6 || (v - 0.2).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn parallel_slabs_have_no_corner_and_say_why() {
        // Two coplanar-ish horizontal squares stacked: no three non-parallel faces.
        let mut mesh = TriMesh::default();
        for z in [0.0f32, 0.01] {
            let b = mesh.vertices.len() as u32;
            mesh.vertices.extend([
                Point3f::new(0.0, 0.0, z),
                Point3f::new(0.1, 0.0, z),
                Point3f::new(0.1, 0.1, z),
                Point3f::new(0.0, 0.1, z),
            ]);
            mesh.triangles
                .extend([[b, b + 1, b + 2], [b, b + 2, b + 3]]);
        }
        let planes = extract_planes(&mesh, &PlaneParams::default()).unwrap();
        let err = find_corners(&mesh, &planes, 1e-5, &CornerParams::default()).unwrap_err();
        let text = err.to_string();
        assert!(text.contains("2 planar faces"), "{text}");
    }
}
