"""Pose I/O, synthetic eye-to-hand and eye-in-hand data and error metrics shared by the peer
comparisons.

Conventions as in handeye: `T_a_b` is the pose of frame b in frame a (4x4, metres); quaternions
are (w, x, y, z) with w >= 0. Eye-to-hand unknowns: X = T_ee_target, Y = T_base_cam, and every
station obeys T_base_ee_i @ X = Y @ T_cam_target_i. Eye-in-hand unknowns: T_ee_cam and
T_base_target, and every station obeys T_base_ee_i @ T_ee_cam @ T_cam_target_i = T_base_target.
"""

import json
import subprocess

import numpy as np

COLUMNS = ["px", "py", "pz", "qw", "qx", "qy", "qz"]


def rotation_from_vector(v):
    """Rotation matrix of the rotation vector v (axis * angle, radians)."""
    angle = np.linalg.norm(v)
    if angle < 1e-15:
        return np.eye(3)
    k = v / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


def pose(rotation, translation):
    """4x4 homogeneous transform from a 3x3 rotation and a 3-vector (metres)."""
    t = np.eye(4)
    t[:3, :3] = rotation
    t[:3, 3] = translation
    return t


def quaternion_wxyz(r):
    """Unit quaternion (w, x, y, z), w >= 0, of the rotation matrix r."""
    w = np.sqrt(max(0.0, 1 + r[0, 0] + r[1, 1] + r[2, 2])) / 2
    x = np.sqrt(max(0.0, 1 + r[0, 0] - r[1, 1] - r[2, 2])) / 2
    y = np.sqrt(max(0.0, 1 - r[0, 0] + r[1, 1] - r[2, 2])) / 2
    z = np.sqrt(max(0.0, 1 - r[0, 0] - r[1, 1] + r[2, 2])) / 2
    x = np.copysign(x, r[2, 1] - r[1, 2])
    y = np.copysign(y, r[0, 2] - r[2, 0])
    z = np.copysign(z, r[1, 0] - r[0, 1])
    q = np.array([w, x, y, z])
    return q / np.linalg.norm(q)


def look_at(eye, centre):
    """T_base_cam of a camera at `eye` whose optical axis (+z) points at `centre` (y down)."""
    z = centre - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return pose(np.column_stack([x, y, z]), eye)


def eye_to_hand_set(n, seed, rot_sigma_deg, trans_sigma_mm):
    """A synthetic eye-to-hand set of n stations with Gaussian per-axis pose noise on both
    streams (rotation as a right-multiplied rotation vector). Returns (truth X, truth Y, robot
    poses measured, camera poses measured), poses as lists of 4x4."""
    rng = np.random.default_rng(seed)
    y = look_at(np.array([1.2, 0.15, 0.6]), np.array([0.4, 0.0, 0.35]))
    x = pose(rotation_from_vector(np.radians([3.0, -2.0, 90.0])), [0.02, -0.03, 0.08])
    # A flange orientation that turns the board towards the camera, then random tilts.
    nominal = y[:3, :3] @ rotation_from_vector(np.radians([180.0, 0.0, 0.0])) @ x[:3, :3].T
    robot, camera = [], []
    for _ in range(n):
        tilt = rotation_from_vector(rng.normal(size=3) * np.radians(15.0))
        a = pose(nominal @ tilt, np.array([0.4, 0.0, 0.35]) + rng.uniform(-0.12, 0.12, 3))
        b = np.linalg.inv(y) @ a @ x
        robot.append(noisy(a, rng, rot_sigma_deg, trans_sigma_mm))
        camera.append(noisy(b, rng, rot_sigma_deg, trans_sigma_mm))
    return x, y, robot, camera


def eye_in_hand_set(n, seed, rot_sigma_deg, trans_sigma_mm):
    """A synthetic eye-in-hand set of n stations (the camera on the flange looks down at a board
    on the table from 0.35-0.6 m, from all sides and turned about its axis), with Gaussian
    per-axis pose noise on both streams as in `eye_to_hand_set`. Returns (truth T_ee_cam, truth
    T_base_target, robot poses measured, camera poses measured)."""
    rng = np.random.default_rng(seed)
    ee_cam = pose(rotation_from_vector(np.radians([2.0, -3.0, 88.0])), [0.06, -0.02, 0.09])
    centre = np.array([0.55, 0.05, 0.02])
    base_target = pose(rotation_from_vector(np.radians([1.0, 2.0, 30.0])), centre)
    robot, camera = [], []
    for _ in range(n):
        azimuth = rng.uniform(0.0, 2.0 * np.pi)
        eye = centre + np.array(
            [0.25 * np.cos(azimuth), 0.25 * np.sin(azimuth), rng.uniform(0.35, 0.6)]
        )
        roll = rotation_from_vector(np.array([0.0, 0.0, rng.uniform(-1.0, 1.0)]))
        cam = look_at(eye, centre + rng.uniform(-0.05, 0.05, 3)) @ pose(roll, np.zeros(3))
        a = cam @ np.linalg.inv(ee_cam)
        b = np.linalg.inv(cam) @ base_target
        robot.append(noisy(a, rng, rot_sigma_deg, trans_sigma_mm))
        camera.append(noisy(b, rng, rot_sigma_deg, trans_sigma_mm))
    return ee_cam, base_target, robot, camera


def noisy(t, rng, rot_sigma_deg, trans_sigma_mm):
    """t with Gaussian per-axis rotation (deg) and translation (mm) noise."""
    r = t[:3, :3] @ rotation_from_vector(rng.normal(size=3) * np.radians(rot_sigma_deg))
    return pose(r, t[:3, 3] + rng.normal(size=3) * trans_sigma_mm * 1e-3)


def write_merged_csv(path, robot, camera):
    """The merged pose CSV `handeye calibrate --poses` reads (base_ee_meas_*, cam_target_meas_*)."""
    header = ["frame", "t"] + [f"base_ee_meas_{c}" for c in COLUMNS]
    header += [f"cam_target_meas_{c}" for c in COLUMNS]
    with open(path, "w") as f:
        f.write(",".join(header) + "\n")
        for i, (a, b) in enumerate(zip(robot, camera)):
            cells = [str(i), f"{float(i):.1f}"]
            for t in (a, b):
                cells += [repr(float(v)) for v in t[:3, 3]]
                cells += [repr(float(v)) for v in quaternion_wxyz(t[:3, :3])]
            f.write(",".join(cells) + "\n")


def write_truth(path, x, y):
    """Ground truth in the fixtures' JSON layout (X_matrix = T_ee_target, Y_matrix = T_base_cam)."""
    with open(path, "w") as f:
        json.dump({"X_matrix": x.tolist(), "Y_matrix": y.tolist()}, f)


def errors(estimate, truth):
    """(rotation error deg, translation error mm) of a 4x4 estimate against the truth."""
    r = estimate[:3, :3].T @ truth[:3, :3]
    angle = np.degrees(np.arccos(np.clip((np.trace(r) - 1) / 2, -1.0, 1.0)))
    return angle, 1e3 * np.linalg.norm(estimate[:3, 3] - truth[:3, 3])


def handeye_json(binary, args):
    """Runs `handeye calibrate ARGS --output json` and returns the parsed object: exit 0 (a
    method solved) or 2 with the JSON written (every method refused the data, each result saying
    why); anything else raises with handeye's message."""
    out = subprocess.run(
        [binary, "calibrate", *args, "--output", "json"],
        capture_output=True,
        text=True,
    )
    if out.returncode not in (0, 2) or not out.stdout.strip():
        raise RuntimeError(f"handeye calibrate {' '.join(args)}: exit {out.returncode}: "
                           f"{out.stderr.strip()}")
    return json.loads(out.stdout)


def write_table(lines, path):
    """Writes the Markdown lines to `path` and prints them."""
    table = "\n".join(lines) + "\n"
    with open(path, "w") as f:
        f.write(table)
    print(table)


def ratio(a, b):
    """a / b printed with 2 decimals, '-' when either is missing."""
    if a is None or b is None or b == 0:
        return "-"
    return f"{a / b:.2f}"
