"""small_gicp GICP on the exact clouds a peer_bench.py --dump holds (scan0->CAD, two stages), against
the dumped *_coarse.ply / *_down.ply that cellscan registers; peer_bench.py itself feeds small_gicp its
own preprocess_points downsampling of the raw clouds. Covariances from 20 neighbours, 20 mm then 3 mm,
50 iterations per stage, 2 threads, 3 reps (the last printed).

    /work/venv-peers/bin/python crates/register/benches/sg_same_points.py DUMP_DIR
"""
import json, numpy as np, open3d as o3d, small_gicp as sg, sys, time
d = sys.argv[1]
def pose(n):
    j = json.load(open(f"{d}/{n}"))
    m = j["matrix"] if isinstance(j, dict) and "matrix" in j else j
    return np.array(m, dtype=float).reshape(4, 4)
def load(n):
    return np.asarray(o3d.io.read_point_cloud(f"{d}/{n}").points)
src_c, tgt_c = load("view0_coarse.ply"), load("cad_coarse.ply")
src_f, tgt_f = load("view0_down.ply"), load("cad_down.ply")
init, gt = pose("init_view0_to_cad.json"), pose("gt_view0_to_cad.json")
def prep(p):
    c = sg.PointCloud(p); tr = sg.KdTree(c, num_threads=2); sg.estimate_covariances(c, tr, num_neighbors=20, num_threads=2); return c, tr
(sc, _), (tc, ttc) = prep(src_c), prep(tgt_c)
(sf, _), (tf, ttf) = prep(src_f), prep(tgt_f)
for rep in range(3):
    t0 = time.perf_counter()
    r1 = sg.align(tc, sc, ttc, init_T_target_source=init, registration_type="GICP", max_correspondence_distance=20.0, num_threads=2, max_iterations=50)
    t1 = time.perf_counter()
    r2 = sg.align(tf, sf, ttf, init_T_target_source=r1.T_target_source, registration_type="GICP", max_correspondence_distance=3.0, num_threads=2, max_iterations=50)
    t2 = time.perf_counter()
E = r2.T_target_source @ np.linalg.inv(gt)
rot = np.degrees(np.arccos(np.clip((np.trace(E[:3,:3]) - 1) / 2, -1, 1)))
print(f"sg GICP on dumped clouds: {len(src_c)}/{len(tgt_c)} coarse pts, it {r1.iterations}+{r2.iterations}, ms {1e3*(t1-t0):.1f}+{1e3*(t2-t1):.1f}, rot {rot:.4f}")
