//! Spatial index benchmark: build + 1M nearest-neighbour queries on 1M surface points, ours beside kiddo.
//!
//! Data: a 1000 x 1000 scan of a wavy height field (2 m x 2 m, ±10 cm waves), stored in scan order as a
//! scanner writes it. Queries: the same surface sampled again with a 0.7 mm offset and jitter (what ICP
//! asks after a small motion), in scan order (spatially coherent) and shuffled (random order).
//! Every query is single-threaded, one after another, so the figure is the per-query cost.
//!
//! Criterion times each case; then `ratios` runs ours and kiddo (`ImmutableKdTree`, `nearest_one`)
//! interleaved, 5 rounds, and prints the median ratio ours / kiddo, the figure that counts on a noisy
//! machine. Run: `cargo bench -p cellscan-cloud --bench spatial_index`.

use cellscan_cloud::{KdTree, SpatialIndex, VoxelHash};
use cellscan_geom::Point3f;
use criterion::{BenchmarkId, Criterion, Throughput};
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use std::hint::black_box;
use std::time::{Duration, Instant};

const SIDE: usize = 1000;

/// SplitMix64, seeded: the same data every run.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
}

fn height(x: f32, y: f32) -> f32 {
    0.1 * (3.0 * x).sin() * (2.0 * y).cos() + 0.02 * (11.0 * x + 7.0 * y).sin()
}

/// A scan of the height field on a `SIDE x SIDE` grid with `offset` and jitter, in row-major order.
fn surface(rng: &mut Rng, offset: f32, jitter: f32) -> Vec<Point3f> {
    let step = 2.0 / SIDE as f32;
    let mut pts = Vec::with_capacity(SIDE * SIDE);
    for r in 0..SIDE {
        for c in 0..SIDE {
            let x = c as f32 * step + offset + jitter * (rng.unit() - 0.5);
            let y = r as f32 * step + offset + jitter * (rng.unit() - 0.5);
            pts.push(Point3f::new(
                x,
                y,
                height(x, y) + jitter * (rng.unit() - 0.5),
            ));
        }
    }
    pts
}

struct Data {
    points: Vec<Point3f>,
    arrays: Vec<[f32; 3]>,
    scan: Vec<Point3f>,
    random: Vec<Point3f>,
}

fn data() -> Data {
    let mut rng = Rng(2024);
    let points = surface(&mut rng, 0.0, 0.0005);
    let scan = surface(&mut rng, 0.0007, 0.001);
    let mut random = scan.clone();
    for i in (1..random.len()).rev() {
        let j = (rng.next_u64() % (i as u64 + 1)) as usize;
        random.swap(i, j);
    }
    let arrays = points.iter().map(|p| [p.x, p.y, p.z]).collect();
    Data {
        points,
        arrays,
        scan,
        random,
    }
}

type Kiddo = ImmutableKdTree<f32, 3>;

fn ours_queries(tree: &KdTree, queries: &[Point3f], max_dist: f32) -> u64 {
    let mut sum = 0u64;
    for q in queries {
        if let Some(n) = tree.nearest_within(q, max_dist) {
            sum += u64::from(n.index);
        }
    }
    sum
}

fn voxel_queries(grid: &VoxelHash, queries: &[Point3f], max_dist: f32) -> u64 {
    let mut sum = 0u64;
    for q in queries {
        if let Some(n) = grid.nearest_within(q, max_dist) {
            sum += u64::from(n.index);
        }
    }
    sum
}

fn kiddo_queries(tree: &Kiddo, queries: &[Point3f]) -> u64 {
    let mut sum = 0u64;
    for q in queries {
        let r = tree
            .query(&[q.x, q.y, q.z])
            .nearest_one::<SquaredEuclidean<f32>>()
            .execute();
        sum += u64::from(r.item);
    }
    sum
}

/// k nearest of every 4th query (k = 20, as normals and ICP preparation ask).
const KNN_K: usize = 20;

fn ours_knn(tree: &KdTree, queries: &[Point3f]) -> u64 {
    let (mut sum, mut out) = (0u64, Vec::new());
    for q in queries.iter().step_by(4) {
        tree.knn_within(q, KNN_K, f32::INFINITY, &mut out);
        sum += out.iter().map(|n| u64::from(n.index)).sum::<u64>();
    }
    sum
}

fn kiddo_knn(tree: &Kiddo, queries: &[Point3f]) -> u64 {
    let k = std::num::NonZeroUsize::new(KNN_K).expect("k > 0");
    let mut sum = 0u64;
    for q in queries.iter().step_by(4) {
        let r = tree
            .query(&[q.x, q.y, q.z])
            .nearest_n::<SquaredEuclidean<f32>>(k)
            .execute();
        sum += r.iter().map(|n| u64::from(n.item)).sum::<u64>();
    }
    sum
}

fn build_kiddo(arrays: &[[f32; 3]]) -> Kiddo {
    Kiddo::new_from_slice(arrays).expect("kiddo builds the benchmark cloud")
}

fn benches(c: &mut Criterion) {
    let d = data();
    let ours = KdTree::build(&d.points).expect("benchmark cloud has < 2^32 points");
    let theirs = build_kiddo(&d.arrays);
    // Same answers before timing anything (distances up to rounding; indices may differ on exact ties).
    for q in d.random.iter().step_by(997) {
        let a = ours.nearest_within(q, f32::INFINITY).map(|n| n.dist_sq);
        let b = theirs
            .query(&[q.x, q.y, q.z])
            .nearest_one::<SquaredEuclidean<f32>>()
            .execute()
            .distance;
        let a = a.expect("an unbounded search finds a point");
        assert!(
            (a - b).abs() <= 1e-6 * b + 1e-12,
            "ours and kiddo disagree at {q:?}: {a} vs {b}"
        );
    }

    let mut g = c.benchmark_group("build_1M");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    g.throughput(Throughput::Elements(d.points.len() as u64));
    g.bench_function("ours_kd_tree", |b| {
        b.iter(|| KdTree::build(black_box(&d.points)))
    });
    g.bench_function("kiddo_immutable", |b| {
        b.iter(|| build_kiddo(black_box(&d.arrays)))
    });
    g.bench_function("ours_voxel_hash_5mm", |b| {
        b.iter(|| VoxelHash::build(black_box(&d.points), 0.005))
    });
    g.finish();

    let grid = VoxelHash::build(&d.points, 0.005).expect("5 mm cells fit the 2 m cloud");
    let mut g = c.benchmark_group("nearest_1M");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    g.throughput(Throughput::Elements(d.scan.len() as u64));
    for (order, queries) in [("scan", &d.scan), ("random", &d.random)] {
        g.bench_with_input(BenchmarkId::new("ours_kd_tree", order), queries, |b, q| {
            b.iter(|| ours_queries(&ours, q, f32::INFINITY))
        });
        g.bench_with_input(
            BenchmarkId::new("kiddo_immutable", order),
            queries,
            |b, q| b.iter(|| kiddo_queries(&theirs, q)),
        );
    }
    // Bounded searches, as ICP runs them (scan order only, to keep the run short).
    g.bench_with_input(
        BenchmarkId::new("ours_kd_tree_5mm", "scan"),
        &d.scan,
        |b, q| b.iter(|| ours_queries(&ours, q, 0.005)),
    );
    g.bench_with_input(
        BenchmarkId::new("ours_voxel_hash_5mm", "scan"),
        &d.scan,
        |b, q| b.iter(|| voxel_queries(&grid, q, 0.005)),
    );
    g.finish();
}

/// Seconds one call of `f` takes.
fn time<R>(f: impl FnOnce() -> R) -> f64 {
    let t = Instant::now();
    black_box(f());
    t.elapsed().as_secs_f64()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Ours and kiddo interleaved, 5 rounds; prints the median time of each and the ratio ours / kiddo.
fn ratios() {
    let d = data();
    let ours = KdTree::build(&d.points).expect("benchmark cloud has < 2^32 points");
    let theirs = build_kiddo(&d.arrays);
    let mut rows: Vec<(&str, Vec<f64>, Vec<f64>)> = Vec::new();
    let mut run = |name: &'static str, a: &dyn Fn() -> f64, b: &dyn Fn() -> f64| {
        let (mut ta, mut tb) = (Vec::new(), Vec::new());
        for _ in 0..5 {
            ta.push(a());
            tb.push(b());
        }
        rows.push((name, ta, tb));
    };
    run("build 1M", &|| time(|| KdTree::build(&d.points)), &|| {
        time(|| build_kiddo(&d.arrays))
    });
    run(
        "1M nearest, scan order",
        &|| time(|| ours_queries(&ours, &d.scan, f32::INFINITY)),
        &|| time(|| kiddo_queries(&theirs, &d.scan)),
    );
    run(
        "1M nearest, random order",
        &|| time(|| ours_queries(&ours, &d.random, f32::INFINITY)),
        &|| time(|| kiddo_queries(&theirs, &d.random)),
    );
    run(
        "250k x 20 nearest, scan",
        &|| time(|| ours_knn(&ours, &d.scan)),
        &|| time(|| kiddo_knn(&theirs, &d.scan)),
    );
    println!("\nours (KdTree) vs kiddo 6 ImmutableKdTree, interleaved, median of 5:");
    println!(
        "{:<28} {:>10} {:>10} {:>8}",
        "case", "ours ms", "kiddo ms", "ratio"
    );
    for (name, ta, tb) in rows {
        let (a, b) = (median(ta), median(tb));
        println!(
            "{name:<28} {:>10.1} {:>10.1} {:>8.2}",
            a * 1e3,
            b * 1e3,
            a / b
        );
    }
    println!("(ratio < 1: ours is faster)");
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    benches(&mut c);
    ratios();
    c.final_summary();
}
