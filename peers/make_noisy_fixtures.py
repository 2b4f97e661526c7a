"""Writes the noisy OpenCV reference fixtures (fixtures/opencv-noisy): eye-to-hand pose sets of
N = 3, 5, 20, 50, 200 stations at three noise levels (0.01 deg / 0.1 mm, 0.1 deg / 0.5 mm,
1 deg / 5 mm per axis on both streams) and two seeds, each with OpenCV's answer for every
hand-eye method it implements and the independent Shiu-Ahmad of peers/shiu_ahmad.py.

OpenCV is called as the fixtures' README (fixtures/opencv/README.md) describes: calibrateHandEye
with the inverted robot poses, calibrateRobotWorldHandEye with T_cam_target as world2cam and
T_base_ee as base2gripper. A method's answer is marked `sound: false` where it is not a rotation
within 20 deg of the truth (OpenCV's Tsai returns the identity when fewer than two motions rotate
between 17 and 116 deg; Park divides by a zero eigenvalue when the axes span a plane); the test
compares handeye with OpenCV on the sound ones to 1e-9.

Usage: python peers/make_noisy_fixtures.py --out fixtures/opencv-noisy
"""

import argparse
import json
import os

import cv2
import numpy as np

from common import errors, eye_to_hand_set
from opencv_compare import HAND_EYE, ROBOT_WORLD, opencv_call, opencv_transforms
from shiu_ahmad import shiu_ahmad

STATIONS = [3, 5, 20, 50, 200]
NOISE = [(0.01, 0.1), (0.1, 0.5), (1.0, 5.0)]
SEEDS = [1, 2]
OPENCV_NAMES = {
    "tsai-lenz": "cv_TSAI",
    "park-martin": "cv_PARK",
    "horaud-dornaika": "cv_HORAUD",
    "andreff": "cv_ANDREFF",
    "daniilidis": "cv_DANIILIDIS",
    "shah": "cv_RW_SHAH",
    "li": "cv_RW_LI",
}


def rows(t):
    """A 4x4 matrix as nested lists of floats (repr round-trips them exactly)."""
    return [[float(v) for v in row] for row in t]


def sound(t, truth):
    """Whether a 4x4 answer is a finite rotation within 20 deg of the truth."""
    r = t[:3, :3]
    if not np.all(np.isfinite(t)) or abs(np.linalg.det(r) - 1) > 1e-6:
        return False
    if np.abs(r.T @ r - np.eye(3)).max() > 1e-6:
        return False
    return bool(errors(t, truth)[0] < 20.0)


def one_set(n, rot_deg, trans_mm, seed):
    x, y, robot, camera = eye_to_hand_set(n, 1000 * n + seed, rot_deg, trans_mm)
    methods = {}
    for method in [*HAND_EYE, *ROBOT_WORLD]:
        output = opencv_call(method, robot, camera)()
        base_cam, ee_target = opencv_transforms(method, output, robot, camera)
        entry = {"T_base_cam": rows(base_cam), "sound": sound(base_cam, y)}
        if method in ROBOT_WORLD:
            entry["T_ee_target"] = rows(ee_target)
        methods[OPENCV_NAMES[method]] = entry
    ours = shiu_ahmad(robot, camera)
    methods["py_SHIU_AHMAD"] = {"T_base_cam": rows(ours), "sound": sound(ours, y)}
    return {
        "schema_version": 1,
        "generator": "peers/make_noisy_fixtures.py",
        "opencv_version": cv2.__version__,
        "stations": n,
        "rotation_noise_deg": rot_deg,
        "translation_noise_mm": trans_mm,
        "seed": seed,
        "truth": {"T_base_cam": rows(y), "T_ee_target": rows(x)},
        "T_base_ee": [rows(a) for a in robot],
        "T_cam_target": [rows(b) for b in camera],
        "methods": methods,
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="fixtures/opencv-noisy")
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    for n in STATIONS:
        for rot_deg, trans_mm in NOISE:
            for seed in SEEDS:
                data = one_set(n, rot_deg, trans_mm, seed)
                stem = f"e2h_n{n}_r{rot_deg:g}_t{trans_mm:g}_s{seed}"
                with open(os.path.join(args.out, f"{stem}.json"), "w") as f:
                    json.dump(data, f, separators=(",", ":"))
                unsound = [m for m, e in data["methods"].items() if not e["sound"]]
                print(f"{stem}: unsound {unsound or 'none'}")


if __name__ == "__main__":
    main()
