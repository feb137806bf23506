#!/usr/bin/env python3
"""OpenCV's hand-eye solvers on ../shared/data/handeye_camodocal, next to cellscan's answer and the
published one (CamOdoCal's), with the frame reading cellscan documents: T1_i = base_from_flange,
T2_i = camera_from_target, the marker on the flange (eye-to-hand), published = flange_from_target.

    cellscan handeye ../shared/data/handeye_camodocal/TransformPairsInput.yml --eye-to-hand --json > cam.json
    /path/to/venv/bin/python scripts/camodocal_opencv.py cam.json

OpenCV's calibrateHandEye solves base_from_gripper_i * gripper_from_cam * cam_from_target_i = const;
here that is base_from_flange_i * flange_from_target * target_from_camera_i = base_from_camera, so it gets
T1_i and T2_i^-1 and returns flange_from_target. Needs the peers' venv (../shared/bench/README.md).
"""
import json
import sys
from pathlib import Path

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

DATA = Path(__file__).resolve().parent.parent.parent / "shared/data/handeye_camodocal/TransformPairsInput.yml"
PUBLISHED = np.array([[-0.980558, 0.184959, 0.0655414, 0.00771561], [0.0495028, -0.0900424, 0.994707, 0.0836796],
                      [0.189881, 0.978613, 0.0791359, -0.00867321], [0, 0, 0, 1]])
METHODS = [("Tsai", cv2.CALIB_HAND_EYE_TSAI), ("Park", cv2.CALIB_HAND_EYE_PARK), ("Horaud", cv2.CALIB_HAND_EYE_HORAUD),
           ("Andreff", cv2.CALIB_HAND_EYE_ANDREFF), ("Daniilidis", cv2.CALIB_HAND_EYE_DANIILIDIS)]


def difference(a, b):
    return float(np.degrees(Rotation.from_matrix(a[:3, :3].T @ b[:3, :3]).magnitude())), 1e3 * float(np.linalg.norm(a[:3, 3] - b[:3, 3]))


def main():
    ours = np.array(json.load(open(sys.argv[1]))["result"]["flange_from_target"]["matrix"])
    fs = cv2.FileStorage(str(DATA), cv2.FILE_STORAGE_READ)
    n = int(fs.getNode("frameCount").real())
    t1 = [fs.getNode(f"T1_{i}").mat() for i in range(n)]
    t2 = [fs.getNode(f"T2_{i}").mat() for i in range(n)]
    print(f"cellscan vs published: {difference(ours, PUBLISHED)[0]:.2f} deg {difference(ours, PUBLISHED)[1]:.1f} mm")
    for skip in (None, 36):
        kept = [i for i in range(n) if i != skip]
        inv = [np.linalg.inv(t2[i]) for i in kept]
        for name, flag in METHODS:
            r, t = cv2.calibrateHandEye([t1[i][:3, :3] for i in kept], [t1[i][:3, 3] for i in kept],
                                        [m[:3, :3] for m in inv], [m[:3, 3] for m in inv], method=flag)
            x = np.eye(4)
            x[:3, :3], x[:3, 3] = r, t.ravel()
            (pr, pt), (cr, ct) = difference(x, PUBLISHED), difference(x, ours)
            label = "all stations" if skip is None else f"without station {skip}"
            print(f"OpenCV {name:10s} ({label}): {pr:6.2f} deg {pt:5.1f} mm from published, {cr:6.2f} deg {ct:5.1f} mm from cellscan")


if __name__ == "__main__":
    main()
