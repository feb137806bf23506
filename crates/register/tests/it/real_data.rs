//! Real data with ground truth: PCL's bun0 → bun4 (scored against the Stanford `bun.conf` transform,
//! not PCL's pinned local minimum) and the Open3D Feature pair moved by a known transform.

use crate::util::{centroid, errors, perturbed, shared_data};
use cellscan_geom::{Iso3, Mat4, Point3, Vec6, se3_exp};
use cellscan_io::{ReadOptions, read_cloud};
use cellscan_register::{AlignParams, CorrespondenceParams, Method, align, init_from_matrix};
use cellscan_sim::Rng;

/// `T_gt(bun0 → bun4)` from `../shared/data/pcl/README.md` (5 digits).
fn bunny_truth() -> Iso3 {
    #[rustfmt::skip]
    let m = Mat4::new(
        0.82635, 0.00414, -0.56314, 0.03684,
        -0.01060, 0.99991, -0.00821, -0.00026,
        0.56306, 0.01275, 0.82632, 0.03832,
        0.0, 0.0, 0.0, 1.0,
    );
    init_from_matrix(&m).unwrap()
}

/// PCL's pinned ICP answer, 6.5° from the truth.
fn pcl_pinned() -> Iso3 {
    #[rustfmt::skip]
    let m = Mat4::new(
        0.8806, 0.03648, -0.4724, 0.03453,
        -0.02354, 0.9992, 0.03326, -0.001519,
        0.4732, -0.01817, 0.8808, 0.04116,
        0.0, 0.0, 0.0, 1.0,
    );
    init_from_matrix(&m).unwrap()
}

#[test]
fn pcl_bunny_against_the_true_transform() {
    let (Some(p0), Some(p4)) = (shared_data("pcl/bun0.pcd"), shared_data("pcl/bun4.pcd")) else {
        return;
    };
    let source = read_cloud(&p0, &ReadOptions::default()).unwrap();
    let target = read_cloud(&p4, &ReadOptions::default()).unwrap();
    let truth = bunny_truth();
    let (pcl_rot, _) = errors(&pcl_pinned(), &truth);
    assert!(pcl_rot > 6.0);
    let mut rng = Rng::new(21);
    let center = truth * Point3::from(centroid(&source));
    let params = |method| AlignParams {
        method,
        correspondences: CorrespondenceParams {
            max_dist_m: 0.02,
            ..CorrespondenceParams::default()
        },
        estimate_attributes: true,
        ..AlignParams::default()
    };
    for method in [
        Method::Cellscan,
        Method::PointToPlane,
        Method::Symmetric,
        Method::Gicp,
    ] {
        for _ in 0..4 {
            let init = perturbed(&truth, 5f64.to_radians(), 0.01, center.coords, &mut rng);
            let r = align(&target, &source, init, &params(method)).unwrap();
            let (rot, trans) = errors(&r.target_from_source, &truth);
            println!(
                "bunny {method:?}: {rot:.3} deg {trans:.3} mm {:?} {}",
                r.stop, r.iterations
            );
            // The clouds are sparse (6 mm spacing): cellscan ICP and GICP must reach 1°; point-to-plane
            // may stop in a local minimum from here (it does, about 4°), so it is only printed.
            if matches!(method, Method::Cellscan | Method::Gicp) {
                assert!(
                    rot < 1.0 && trans < 2.0,
                    "{method:?}: {rot:.3} deg {trans:.3} mm"
                );
            }
        }
    }
    // From identity (PCL's own test start, 34° away): cellscan ICP must beat PCL's pinned answer.
    let r = align(
        &target,
        &source,
        Iso3::identity(),
        &params(Method::Cellscan),
    )
    .unwrap();
    let (rot, trans) = errors(&r.target_from_source, &truth);
    println!("bunny cellscan from identity: {rot:.3} deg {trans:.3} mm");
    assert!(rot < pcl_rot && rot < 2.0, "{rot:.3} deg {trans:.3} mm");
}

#[test]
fn open3d_feature_pair_moved_by_a_known_transform() {
    let (Some(p0), Some(p1)) = (
        shared_data("open3d/Feature/cloud_bin_0.pcd"),
        shared_data("open3d/Feature/cloud_bin_1.pcd"),
    ) else {
        return;
    };
    let target = read_cloud(&p0, &ReadOptions::default()).unwrap();
    let bin1 = read_cloud(&p1, &ReadOptions::default()).unwrap();
    // The pair is already in one frame (to within 0.8° / 29 mm): move the source by a known transform.
    let moved_from_bin1 = se3_exp(&Vec6::new(0.05, -0.08, 0.1, 0.15, -0.1, 0.05));
    let source = bin1.transformed(&moved_from_bin1);
    for method in [
        Method::Cellscan,
        Method::PointToPlane,
        Method::Symmetric,
        Method::Colored,
    ] {
        let params = AlignParams {
            method,
            correspondences: CorrespondenceParams {
                max_dist_m: 0.15,
                ..CorrespondenceParams::default()
            },
            ..AlignParams::default()
        };
        let reference = align(&target, &bin1, Iso3::identity(), &params)
            .unwrap()
            .target_from_source;
        let init =
            se3_exp(&Vec6::new(0.03, 0.02, -0.03, 0.03, -0.02, 0.02)) * moved_from_bin1.inverse();
        let r = align(&target, &source, init, &params).unwrap();
        // Recovering the known motion: the result composed with it is the unmoved pair's answer
        // (moving the cloud moves it on the voxel grid: other voxel means, other border points; at
        // the pair's 5 cm spacing cellscan ICP measured 0.87 mm without border rejection, 1.23 with)...
        let (rot, trans) = errors(&(r.target_from_source * moved_from_bin1), &reference);
        assert!(
            rot < 0.05 && trans < 1.5,
            "{method:?}: {rot:.4} deg {trans:.3} mm from the unmoved answer"
        );
        // ...and that answer is the README's "identity to within 0.8° / 29 mm".
        let (rot, trans) = errors(&reference, &Iso3::identity());
        assert!(
            rot < 1.5 && trans < 40.0,
            "{method:?}: {rot:.3} deg {trans:.1} mm from identity"
        );
    }
}
