"""Writes fixtures/opencv-pnp/pnp.json: board poses from one view by OpenCV's solvePnP, the
reference for handeye's `pnp::board_pose` (solver test `opencv_solve_pnp_agrees`).

24 views of the reference dot board (11 x 8 points, 30 mm pitch, centred on the target origin;
some views use a corner of it) by the reference rig's left camera (f = 1200 px, c = (650, 480)),
0.4-1.5 m away, tilted 0-60 deg, with 0.3 px of Gaussian noise on every coordinate. For each:
the truth, SOLVEPNP_ITERATIVE's pose from SOLVEPNP_IPPE's (useExtrinsicGuess), and
solvePnPRefineLM's from that, called again from its own answer until it stops moving
(ITERATIVE stops a few steps short in some views, and one RefineLM call in a flat valley); handeye's refined pose must equal the converged one to 1e-6 (radians, metres) and reach
a residual no larger than ITERATIVE's.

Usage: python peers/make_pnp_fixtures.py --out fixtures/opencv-pnp
"""

import argparse
import json
import os

import cv2
import numpy as np

FOCAL, CX, CY = 1200.0, 650.0, 480.0


def board(cols=11, rows=8, pitch=0.03):
    """The grid's points in the target frame (z = 0), centred on the origin, ids row-major."""
    return np.array(
        [[(c - (cols - 1) / 2) * pitch, (r - (rows - 1) / 2) * pitch, 0.0]
         for r in range(rows) for c in range(cols)])


def rotation(axis_angle):
    return cv2.Rodrigues(np.asarray(axis_angle, dtype=float))[0]


def pose_rows(r, t):
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = r, np.ravel(t)
    return [[float(v) for v in row] for row in m]


def rms(points, pixels, camera, rvec, tvec):
    """RMS reprojection residual over the points and both coordinates, pixels."""
    projected, _ = cv2.projectPoints(points, rvec, tvec, camera, None)
    return float(np.sqrt(np.mean((projected.reshape(-1, 2) - pixels) ** 2)))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    rng = np.random.default_rng(2018)
    camera = np.array([[FOCAL, 0, CX], [0, FOCAL, CY], [0, 0, 1]])
    cases = []
    for k in range(24):
        points = board()
        if k % 4 == 3:
            points = points[[i for i in range(88) if i % 11 < 5 and i // 11 < 4]]
        distance = rng.uniform(0.4, 1.5)
        tilt = np.radians(rng.uniform(0.0, 60.0))
        axis = rng.uniform(0, 2 * np.pi)
        spin = rng.uniform(-np.pi, np.pi)
        # Facing the camera (the board's z away from it), tilted about an axis in its plane.
        facing = rotation([np.pi, 0, 0]) @ rotation([0, 0, spin])
        r = rotation(tilt * np.array([np.cos(axis), np.sin(axis), 0.0])) @ facing
        t = np.array([rng.uniform(-0.1, 0.1) * distance, rng.uniform(-0.1, 0.1) * distance, distance])
        cam = points @ r.T + t
        pixels = np.c_[CX + FOCAL * cam[:, 0] / cam[:, 2], CY + FOCAL * cam[:, 1] / cam[:, 2]]
        noisy = pixels + rng.normal(0.0, 0.3, pixels.shape)
        ok, rvec, tvec = cv2.solvePnP(points, noisy, camera, None, flags=cv2.SOLVEPNP_IPPE)
        assert ok
        ok, rvec, tvec = cv2.solvePnP(points, noisy, camera, None, rvec.copy(), tvec.copy(),
                                      useExtrinsicGuess=True, flags=cv2.SOLVEPNP_ITERATIVE)
        assert ok
        # SOLVEPNP_ITERATIVE stops after a few Levenberg-Marquardt steps, short of the minimum
        # in some views (by up to 4e-5 rad), and so does one solvePnPRefineLM call in a flat
        # valley; solvePnPRefineLM called again from its own answer until that stops moving is
        # OpenCV's least-squares pose.
        refined = (rvec.copy(), tvec.copy())
        for _ in range(100):
            step = cv2.solvePnPRefineLM(points, noisy, camera, None, refined[0].copy(),
                                        refined[1].copy(),
                                        criteria=(cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT,
                                                  1000, 1e-15))
            moved = np.linalg.norm(step[0] - refined[0]) + np.linalg.norm(step[1] - refined[1])
            refined = step
            if moved < 1e-13:
                break
        cases.append({
            "board_m": points.tolist(),
            "pixels": noisy.tolist(),
            "truth": pose_rows(r, t),
            "iterative": pose_rows(rotation(rvec.ravel()), tvec.ravel()),
            "iterative_rms_px": rms(points, noisy, camera, rvec, tvec),
            "refined": pose_rows(rotation(refined[0].ravel()), refined[1].ravel()),
            "refined_rms_px": rms(points, noisy, camera, *refined),
        })
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "pnp.json"), "w") as f:
        json.dump({
            "opencv": cv2.__version__,
            "camera": {"focal_px": FOCAL, "cx_px": CX, "cy_px": CY},
            "noise_px": 0.3,
            "cases": cases,
        }, f)
        f.write("\n")


if __name__ == "__main__":
    main()
