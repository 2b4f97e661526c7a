"""Writes the noisy OpenCV reference fixtures (fixtures/opencv-noisy): eye-to-hand pose sets of
N = 3, 5, 20, 50, 200 stations at three noise levels (0.01 deg / 0.1 mm, 0.1 deg / 0.5 mm,
1 deg / 5 mm per axis on both streams) and two seeds (ten for N = 20 at 0.1 deg / 0.5 mm), each with OpenCV's answer for every
hand-eye method it implements and the independent Shiu-Ahmad of peers/shiu_ahmad.py.

OpenCV is called as the fixtures' README (fixtures/opencv/README.md) describes: calibrateHandEye
with the inverted robot poses, calibrateRobotWorldHandEye with T_cam_target as world2cam and
T_base_ee as base2gripper. A method's answer is marked `sound: false` where it is not a rotation
within 20 deg of the truth (OpenCV's Tsai returns the identity when fewer than two motions rotate
between 17 and 116 deg; Park divides by a zero eigenvalue when the axes span a plane); the test
compares handeye with OpenCV on the sound ones to 1e-9.

Eye-in-hand sets (N = 5, 20, 50 at the same noise levels, one seed) go to --out-eye-in-hand
with OpenCV called in its eye-in-hand form (`opencv_compare.opencv_eye_in_hand`), and
Shiu-Ahmad as peers/shiu_ahmad.py on the eye-to-hand form of the data (the robot poses
inverted: T_ee_base_i T_base_target = T_ee_cam T_cam_target_i).

Usage: python peers/make_noisy_fixtures.py --out fixtures/opencv-noisy \
           --out-eye-in-hand fixtures/opencv-eye-in-hand
"""

import argparse
import json
import os

import cv2
import numpy as np

from common import errors, eye_in_hand_set, eye_to_hand_set, write_merged_csv
from opencv_compare import (
    HAND_EYE,
    ROBOT_WORLD,
    opencv_call,
    opencv_eye_in_hand,
    opencv_transforms,
)
from shiu_ahmad import shiu_ahmad

STATIONS = [3, 5, 20, 50, 200]
EYE_IN_HAND_STATIONS = [5, 20, 50]
NOISE = [(0.01, 0.1), (0.1, 0.5), (1.0, 5.0)]
SEEDS = [1, 2]
# One size at one noise level gets ten seeds: `calibrate`'s stated uncertainty is tested against
# the spread of the answers over them.
SPREAD_SET = (20, 0.1, 0.5)
SPREAD_SEEDS = list(range(1, 11))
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


def one_eye_in_hand_set(n, rot_deg, trans_mm, seed):
    ee_cam, base_target, robot, camera = eye_in_hand_set(n, 1000 * n + seed, rot_deg, trans_mm)
    methods = {}
    for method in [*HAND_EYE, *ROBOT_WORLD]:
        theirs_ee_cam, theirs_base_target = opencv_eye_in_hand(method, robot, camera)
        entry = {"T_ee_cam": rows(theirs_ee_cam), "sound": sound(theirs_ee_cam, ee_cam)}
        if method in ROBOT_WORLD:
            entry["T_base_target"] = rows(theirs_base_target)
        methods[OPENCV_NAMES[method]] = entry
    ours = shiu_ahmad([np.linalg.inv(a) for a in robot], camera)
    methods["py_SHIU_AHMAD"] = {"T_ee_cam": rows(ours), "sound": sound(ours, ee_cam)}
    return {
        "schema_version": 1,
        "generator": "peers/make_noisy_fixtures.py",
        "opencv_version": cv2.__version__,
        "setup": "eye-in-hand",
        "stations": n,
        "rotation_noise_deg": rot_deg,
        "translation_noise_mm": trans_mm,
        "seed": seed,
        "truth": {"T_ee_cam": rows(ee_cam), "T_base_target": rows(base_target)},
        "T_base_ee": [rows(a) for a in robot],
        "T_cam_target": [rows(b) for b in camera],
        "methods": methods,
    }


def write(out, stem, data):
    with open(os.path.join(out, f"{stem}.json"), "w") as f:
        json.dump(data, f, separators=(",", ":"))
    unsound = [m for m, e in data["methods"].items() if not e["sound"]]
    print(f"{stem}: unsound {unsound or 'none'}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="fixtures/opencv-noisy")
    parser.add_argument("--out-eye-in-hand", default="fixtures/opencv-eye-in-hand")
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    os.makedirs(args.out_eye_in_hand, exist_ok=True)
    for n in STATIONS:
        for rot_deg, trans_mm in NOISE:
            seeds = SPREAD_SEEDS if (n, rot_deg, trans_mm) == SPREAD_SET else SEEDS
            for seed in seeds:
                stem = f"e2h_n{n}_r{rot_deg:g}_t{trans_mm:g}_s{seed}"
                write(args.out, stem, one_set(n, rot_deg, trans_mm, seed))
    for n in EYE_IN_HAND_STATIONS:
        for rot_deg, trans_mm in NOISE:
            stem = f"eih_n{n}_r{rot_deg:g}_t{trans_mm:g}_s1"
            data = one_eye_in_hand_set(n, rot_deg, trans_mm, 1)
            write(args.out_eye_in_hand, stem, data)
            if (n, rot_deg) == (20, 0.1):
                # One set as `handeye calibrate --setup eye-in-hand` reads it: the merged pose
                # CSV and KinHEC's truth layout (X = T_ee_cam, Y = T_base_target).
                robot = [np.array(a) for a in data["T_base_ee"]]
                camera = [np.array(b) for b in data["T_cam_target"]]
                write_merged_csv(os.path.join(args.out_eye_in_hand, f"{stem}.csv"), robot, camera)
                truth = {"X_matrix": data["truth"]["T_ee_cam"], "Y_matrix": data["truth"]["T_base_target"]}
                with open(os.path.join(args.out_eye_in_hand, f"{stem}_groundtruth.json"), "w") as f:
                    json.dump(truth, f)


if __name__ == "__main__":
    main()
