"""Writes fixtures/opencv-camera/camera.json: OpenCV's projections, Jacobians and undistortions
for each lens model, the reference for handeye's `camera` module (solver test
`opencv_projects_and_undistorts_every_lens`).

For each camera (intrinsics, an image size and a lens model in ROS's names: `none`,
`plumb_bob`, `rational_polynomial`, `equidistant`):
- `project`: 1000 camera-frame points (metres) whose images fall uniformly over the image,
  0.3-3 m deep, with `cv2.projectPoints` (`cv2.fisheye.projectPoints` for `equidistant`) at
  rvec = tvec = 0, and for the first 100 its Jacobian's focal, principal-point and
  distortion columns (`jacobian_camera`) and translation columns (`jacobian_point`: with rvec
  and tvec zero they are the point's);
- `undistort`: 1000 pixels uniform over the image, with `cv2.undistortPoints`
  (`cv2.fisheye.undistortPoints`) run to convergence (its default stops after 5 fixed-point
  steps, short of the root at strong distortion): normalised coordinates (x / z, y / z).

It also writes each camera as OpenCV's FileStorage writes it, `files/<name>.yaml` and
`files/<name>.xml` (`camera_matrix`, `distortion_coefficients`, `distortion_model`,
`image_width`, `image_height`; the plumb_bob cameras' coefficients as a 1-D array, which
FileStorage writes as an `opencv-nd-matrix`), for the camera file reader's test
(`opencv_camera_files_read_as_written`).

Usage: python peers/make_camera_fixtures.py --out fixtures/opencv-camera
"""

import argparse
import json
import os

import cv2
import numpy as np

CAMERAS = [
    {"name": "pinhole", "fx": 1200.0, "fy": 1200.0, "cx": 650.0, "cy": 480.0,
     "width": 1280, "height": 960, "distortion_model": "none", "coefficients": []},
    {"name": "plumb-bob-barrel", "fx": 1210.0, "fy": 1195.0, "cx": 641.5, "cy": 478.25,
     "width": 1280, "height": 960, "distortion_model": "plumb_bob",
     "coefficients": [-0.3, 0.12, 0.0012, -0.0008, -0.02]},
    {"name": "plumb-bob-pincushion", "fx": 900.0, "fy": 905.0, "cx": 322.0, "cy": 241.0,
     "width": 640, "height": 480, "distortion_model": "plumb_bob",
     "coefficients": [0.18, -0.35, -0.002, 0.0015, 0.25]},
    {"name": "rational", "fx": 1005.0, "fy": 1000.0, "cx": 960.5, "cy": 600.5,
     "width": 1920, "height": 1200, "distortion_model": "rational_polynomial",
     "coefficients": [2.5, 1.2, 0.0007, -0.0011, 0.05, 2.85, 1.9, 0.26]},
    {"name": "fisheye", "fx": 560.0, "fy": 557.0, "cx": 640.0, "cy": 480.0,
     "width": 1280, "height": 960, "distortion_model": "equidistant",
     "coefficients": [-0.012, 0.021, -0.0064, 0.0009]},
]
POINTS = 1000
# OpenCV's Jacobian is kept for the first JACOBIANS points (finite differences test the rest).
JACOBIANS = 100


def camera_matrix(c):
    return np.array([[c["fx"], 0.0, c["cx"]], [0.0, c["fy"], c["cy"]], [0.0, 0.0, 1.0]])


def coefficients(c):
    return np.array(c["coefficients"], dtype=float)


def project(c, points):
    """OpenCV's pixels and Jacobian (2N x (2 focal + 2 centre + k lens)) of camera-frame points."""
    k, d = camera_matrix(c), coefficients(c)
    zero = np.zeros(3)
    if c["distortion_model"] == "equidistant":
        pixels, jac = cv2.fisheye.projectPoints(points.reshape(-1, 1, 3), zero, zero, k, d)
        # Columns: f (2), c (2), k (4), rvec (3), tvec (3), alpha (1).
        return pixels.reshape(-1, 2), jac[:, 0:8], jac[:, 11:14]
    pixels, jac = cv2.projectPoints(points, zero, zero, k, d if len(d) else None)
    # Columns: rvec (3), tvec (3), f (2), c (2), then the distortion coefficients.
    lens = jac[:, 10:10 + len(d)]
    return pixels.reshape(-1, 2), np.hstack([jac[:, 6:10], lens]), jac[:, 3:6]


def undistort(c, pixels):
    """OpenCV's normalised coordinates of pixels, iterated to convergence."""
    k, d = camera_matrix(c), coefficients(c)
    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 10000, 1e-14)
    src = pixels.reshape(-1, 1, 2)
    if c["distortion_model"] == "equidistant":
        out = cv2.fisheye.undistortPoints(src, k, d, criteria=criteria)
    else:
        out = cv2.undistortPoints(src, k, d if len(d) else None, criteria=criteria)
    return out.reshape(-1, 2)


def uniform_pixels(c, rng, n):
    return np.column_stack([rng.uniform(-0.5, c["width"] - 0.5, n),
                            rng.uniform(-0.5, c["height"] - 0.5, n)])


def rows(a):
    return [[float(v) for v in row] for row in a]


def fixture(c, rng):
    # Points whose images cover the image: undistort uniform pixels, then scale by a depth.
    normalised = undistort(c, uniform_pixels(c, rng, POINTS))
    depth = rng.uniform(0.3, 3.0, POINTS)
    points = np.column_stack([normalised * depth[:, None], depth])
    pixels, jac_camera, jac_point = project(c, points)
    pixels_in = uniform_pixels(c, rng, POINTS)
    out = undistort(c, pixels_in)
    # OpenCV's own round trip: how far its undistortion is from a root, pixels.
    back, _, _ = project(c, np.column_stack([out, np.ones(POINTS)]))
    round_trip = float(np.max(np.abs(back - pixels_in)))
    print(f"{c['name']}: undistortion round trip {round_trip:.2e} px")
    assert round_trip < 1e-9, c["name"]
    return {
        "name": c["name"],
        "camera_matrix": rows(camera_matrix(c)),
        "distortion_model": c["distortion_model"],
        "distortion_coefficients": c["coefficients"],
        "width": c["width"],
        "height": c["height"],
        "project": {
            "points_m": rows(points),
            "pixels": rows(pixels),
            "jacobian_point": [rows(jac_point[2 * i:2 * i + 2]) for i in range(JACOBIANS)],
            "jacobian_camera": [rows(jac_camera[2 * i:2 * i + 2]) for i in range(JACOBIANS)],
        },
        "undistort": {"pixels": rows(pixels_in), "normalised": rows(out)},
    }


def write_files(c, folder):
    """The camera as cv2.FileStorage writes it, in YAML and in XML."""
    for ext in ("yaml", "xml"):
        fs = cv2.FileStorage(os.path.join(folder, f"{c['name']}.{ext}"), cv2.FILE_STORAGE_WRITE)
        fs.write("image_width", c["width"])
        fs.write("image_height", c["height"])
        fs.write("camera_matrix", camera_matrix(c))
        d = coefficients(c)
        fs.write("distortion_coefficients", d if c["distortion_model"] == "plumb_bob" else d.reshape(1, -1))
        fs.write("distortion_model", c["distortion_model"])
        fs.release()


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    rng = np.random.default_rng(2018)
    cameras = [fixture(c, rng) for c in CAMERAS]
    os.makedirs(os.path.join(args.out, "files"), exist_ok=True)
    for c in CAMERAS:
        write_files(c, os.path.join(args.out, "files"))
    with open(os.path.join(args.out, "camera.json"), "w") as f:
        json.dump({"opencv": cv2.__version__, "cameras": cameras}, f)
        f.write("\n")


if __name__ == "__main__":
    main()
