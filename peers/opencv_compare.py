"""The same eye-to-hand pose data through handeye and OpenCV, timed side by side.

For each station count N, one synthetic set (noise 0.1 deg / 0.5 mm per axis on both streams,
as the s1002 fixture) is written as a merged pose CSV. handeye calibrates it with
`handeye calibrate --repeat R --output json` (median solver time, in process, all N(N-1)/2
station pairs as OpenCV forms them); OpenCV's `calibrateHandEye` and
`calibrateRobotWorldHandEye` get the same poses from Python (median of R calls, including
Python's conversion of the pose lists, which is what a Python user pays). The two sides take
turns, one method at a time, in up to nine rounds, and each side's time is the median of its
round medians: a burst of load on the machine then slows one round of both, not one side. Up
to N = 100 handeye makes 100 times as many calls per round as OpenCV, so that both sides'
medians span a similar stretch of wall time. Both
sides' errors
against the truth are printed next to each other, the time ratio is OpenCV / handeye, and the
last column is the largest difference of a `T_base_cam` entry between the two answers (rotation
entries, translation in millimetres): handeye's baselines are OpenCV's algorithms, so it is at
rounding level wherever OpenCV's answer is sound.

Usage: python peers/opencv_compare.py --handeye target/release/handeye --out out/peers
"""

import argparse
import os
import statistics
import time

import cv2
import numpy as np

from common import (
    errors,
    eye_to_hand_set,
    handeye_json,
    pose,
    ratio,
    write_merged_csv,
    write_table,
    write_truth,
)

HAND_EYE = {
    "tsai-lenz": cv2.CALIB_HAND_EYE_TSAI,
    "park-martin": cv2.CALIB_HAND_EYE_PARK,
    "horaud-dornaika": cv2.CALIB_HAND_EYE_HORAUD,
    "andreff": cv2.CALIB_HAND_EYE_ANDREFF,
    "daniilidis": cv2.CALIB_HAND_EYE_DANIILIDIS,
}
ROBOT_WORLD = {
    "shah": cv2.CALIB_ROBOT_WORLD_HAND_EYE_SHAH,
    "li": cv2.CALIB_ROBOT_WORLD_HAND_EYE_LI,
}


def chordal_mean(poses):
    """Mean of 4x4 poses: averaged translation, rotation projected back onto SO(3)."""
    u, _, vt = np.linalg.svd(sum(p[:3, :3] for p in poses))
    r = u @ np.diag([1, 1, np.linalg.det(u @ vt)]) @ vt
    return pose(r, np.mean([p[:3, 3] for p in poses], axis=0))


def opencv_call(method, robot, camera):
    """The bare OpenCV call for `method` on these poses, as a function of no arguments, with its
    inputs prepared as the fixtures' README describes (preparation is not timed)."""
    column = lambda t: np.ascontiguousarray(t[:3, 3].reshape(3, 1))
    rotation = lambda t: np.ascontiguousarray(t[:3, :3])
    if method in HAND_EYE:
        inverted = [np.linalg.inv(a) for a in robot]
        r_g, t_g = [rotation(a) for a in inverted], [column(a) for a in inverted]
        r_c, t_c = [rotation(b) for b in camera], [column(b) for b in camera]
        return lambda: cv2.calibrateHandEye(r_g, t_g, r_c, t_c, method=HAND_EYE[method])
    r_w, t_w = [rotation(b) for b in camera], [column(b) for b in camera]
    r_b, t_b = [rotation(a) for a in robot], [column(a) for a in robot]
    return lambda: cv2.calibrateRobotWorldHandEye(r_w, t_w, r_b, t_b, method=ROBOT_WORLD[method])


def opencv_transforms(method, output, robot, camera):
    """(T_base_cam, T_ee_target) from OpenCV's output; calibrateHandEye gives no T_ee_target,
    so it is the chordal mean of inv(T_base_ee_i) T_base_cam T_cam_target_i."""
    if method in HAND_EYE:
        y = pose(output[0], output[1].ravel())
        x = chordal_mean([np.linalg.inv(a) @ y @ b for a, b in zip(robot, camera)])
        return y, x
    # World = target and gripper = base in OpenCV's naming: base2world is inv(X), gripper2cam
    # is inv(Y).
    r_bw, t_bw, r_gc, t_gc = output
    return np.linalg.inv(pose(r_gc, t_gc.ravel())), np.linalg.inv(pose(r_bw, t_bw.ravel()))


def opencv_eye_in_hand(method, robot, camera):
    """(T_ee_cam, T_base_target) from OpenCV on eye-in-hand poses, each called in its own
    eye-in-hand form: calibrateHandEye with T_base_ee as gripper-to-base and T_cam_target as
    target-to-camera (cam-to-gripper is T_ee_cam; T_base_target is the chordal mean of
    T_base_ee_i T_ee_cam T_cam_target_i), calibrateRobotWorldHandEye with T_cam_target as
    world-to-camera and inv(T_base_ee) as base-to-gripper (base-to-world is inv(T_base_target),
    gripper-to-camera inv(T_ee_cam))."""
    column = lambda t: np.ascontiguousarray(t[:3, 3].reshape(3, 1))
    rotation = lambda t: np.ascontiguousarray(t[:3, :3])
    r_c, t_c = [rotation(b) for b in camera], [column(b) for b in camera]
    if method in HAND_EYE:
        r_g, t_g = [rotation(a) for a in robot], [column(a) for a in robot]
        r, t = cv2.calibrateHandEye(r_g, t_g, r_c, t_c, method=HAND_EYE[method])
        ee_cam = pose(r, t.ravel())
        return ee_cam, chordal_mean([a @ ee_cam @ b for a, b in zip(robot, camera)])
    inverted = [np.linalg.inv(a) for a in robot]
    r_b, t_b = [rotation(a) for a in inverted], [column(a) for a in inverted]
    r_bw, t_bw, r_gc, t_gc = cv2.calibrateRobotWorldHandEye(
        r_c, t_c, r_b, t_b, method=ROBOT_WORLD[method]
    )
    return np.linalg.inv(pose(r_gc, t_gc.ravel())), np.linalg.inv(pose(r_bw, t_bw.ravel()))


def timed(f, repeat):
    """Median wall time of f() over `repeat` calls, microseconds, and f's last result."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter_ns()
        result = f()
        times.append((time.perf_counter_ns() - start) / 1e3)
    return statistics.median(times), result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--handeye", required=True, help="path of the handeye binary")
    parser.add_argument("--out", default="out/peers", help="folder for data and the table")
    parser.add_argument("--stations", default="10,20,30,100,300,1000")
    parser.add_argument("--seed", type=int, default=2018)
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    rows = []
    for n in [int(s) for s in args.stations.split(",")]:
        # Many calls where each is short, so that a burst of load on the machine moves neither
        # median.
        repeat = 501 if n <= 30 else (51 if n <= 100 else (11 if n <= 300 else 3))
        x, y, robot, camera = eye_to_hand_set(n, args.seed + n, 0.1, 0.5)
        data = os.path.join(args.out, f"opencv_n{n}.csv")
        truth = os.path.join(args.out, f"opencv_n{n}_truth.json")
        write_merged_csv(data, robot, camera)
        write_truth(truth, x, y)
        rounds = 9 if n <= 30 else (5 if n <= 100 else 1)
        for method in [*HAND_EYE, *ROBOT_WORLD]:
            ours_us, cv_us = [], []
            for _ in range(rounds):
                ours = handeye_json(
                    args.handeye,
                    ["--poses", data, "--truth", truth, "--pairs", "all",
                     "--repeat", str(repeat * (100 if n <= 100 else 1)), "--method", method],
                )
                mine = ours["results"][0]
                ours_us.append(mine["runtime_us"])
                us, output = timed(opencv_call(method, robot, camera), repeat)
                cv_us.append(us)
            ours_median, us = statistics.median(ours_us), statistics.median(cv_us)
            cv_y, _ = opencv_transforms(method, output, robot, camera)
            e = mine.get("errors") or {}
            cv_rot, cv_trans = errors(cv_y, y)
            diff = np.abs(np.array(mine["base_from_cam"]) - cv_y)
            rows.append(
                (n, method, ours_median, us, e.get("base_cam_rot_deg"),
                 cv_rot, e.get("base_cam_trans_mm"), cv_trans,
                 diff[:3, :3].max(), 1e3 * diff[:3, 3].max())
            )
            print(f"N={n} {method}: handeye {ours_median:.1f} us, OpenCV {us:.1f} us")
    lines = [
        "| N | method | handeye (us) | OpenCV (us) | OpenCV / handeye | rot err handeye (deg) "
        "| rot err OpenCV (deg) | trans err handeye (mm) | trans err OpenCV (mm) "
        "| largest difference from OpenCV (rotation entry / mm) |",
        "|---:|---|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for n, m, ours_us, cv_us, rot, cv_rot, trans, cv_trans, d_rot, d_mm in rows:
        lines.append(
            f"| {n} | {m} | {ours_us:.1f} | {cv_us:.1f} | {ratio(cv_us, ours_us)} | {rot:.4f} "
            f"| {cv_rot:.4f} | {trans:.3f} | {cv_trans:.3f} | {d_rot:.1e} / {d_mm:.1e} |"
        )
    write_table(lines, os.path.join(args.out, "opencv.md"))


if __name__ == "__main__":
    main()
