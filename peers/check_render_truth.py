"""Checks a rendered station with OpenCV, the peer that reads it: every board point that a camera
sees, its `target_m` projected through that camera of `truth.json`'s `cameras` by
`cv2.projectPoints` (`cv2.fisheye.projectPoints` for `equidistant`), against the truth's exact
pixels; and the told cameras' ROS calibration files (`left_camera_info.yaml`,
`right_camera_info.yaml`) read by `cv2.FileStorage` against the truth's told rig.

Usage: check_render_truth.py RENDER_DIR [TOLERANCE_PX]. Prints the largest reprojection
difference of each camera; exit 1 past the tolerance (default 1e-8 px) or on a mismatch.
"""

import json
import pathlib
import sys

import cv2
import numpy as np


def project(camera, points):
    pose = np.array(camera["cam_from_target"], dtype=float)
    rvec, _ = cv2.Rodrigues(pose[:3, :3])
    tvec = pose[:3, 3]
    k = np.array(camera["camera_matrix"], dtype=float)
    d = np.array(camera["distortion_coefficients"], dtype=float)
    if camera["distortion_model"] == "equidistant":
        px, _ = cv2.fisheye.projectPoints(points.reshape(-1, 1, 3), rvec, tvec, k, d)
    else:
        px, _ = cv2.projectPoints(points, rvec, tvec, k, d if d.size else np.zeros(5))
    return px.reshape(-1, 2)


def camera_info(path):
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    if not fs.isOpened():
        sys.exit(f"{path}: OpenCV cannot read it")

    def data(key):
        node = fs.getNode(key).getNode("data")
        return [node.at(i).real() for i in range(node.size())]

    return {
        "width": int(fs.getNode("image_width").real()),
        "height": int(fs.getNode("image_height").real()),
        "model": fs.getNode("distortion_model").string(),
        "k": data("camera_matrix"),
        "d": data("distortion_coefficients"),
        "p": data("projection_matrix"),
    }


def main():
    folder = pathlib.Path(sys.argv[1])
    tolerance = float(sys.argv[2]) if len(sys.argv) > 2 else 1e-8
    truth = json.loads((folder / "truth.json").read_text())
    points = truth["points"]
    worst = 0.0
    for camera in truth["cameras"]:
        name = camera["name"]
        seen = [p for p in points if p[f"visible_{name}"]]
        model = np.array([p["target_m"] for p in seen], dtype=float)
        exact = np.array([p[f"{name}_px"] for p in seen], dtype=float)
        error = np.abs(project(camera, model) - exact).max()
        print(f"{name}: {len(seen)} points, {camera['distortion_model']}, largest "
              f"reprojection difference {error:.2e} px")
        worst = max(worst, error)
    rig = truth["rig"]
    f, b = rig["focal_px"], rig["baseline_m"]
    for name, cx, tx in [("left", rig["left_cx_px"], 0.0), ("right", rig["right_cx_px"], -f * b)]:
        info = camera_info(folder / f"{name}_camera_info.yaml")
        expected = {
            "width": rig["width_px"],
            "height": rig["height_px"],
            "model": "plumb_bob",
            "k": [f, 0.0, cx, 0.0, f, rig["cy_px"], 0.0, 0.0, 1.0],
            "d": [0.0] * 5,
            "p": [f, 0.0, cx, tx, 0.0, f, rig["cy_px"], 0.0, 0.0, 0.0, 1.0, 0.0],
        }
        if info != expected:
            sys.exit(f"{name}_camera_info.yaml as OpenCV reads it: {info}, expected {expected}")
        print(f"{name}_camera_info.yaml: OpenCV reads the told camera")
    if worst > tolerance:
        sys.exit(f"reprojection differs by {worst:.2e} px (tolerance {tolerance:.0e})")


if __name__ == "__main__":
    main()
