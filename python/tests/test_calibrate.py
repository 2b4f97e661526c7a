"""`handeye.calibrate` on numpy arrays against `handeye calibrate` on the files."""

import json

import numpy as np
import pytest

import handeye
from conftest import REPO, cli_json, plain

OPENCV = REPO / "fixtures" / "opencv"
EYE_IN_HAND = REPO / "fixtures" / "opencv-eye-in-hand"
POSE_COLUMNS = ["px", "py", "pz", "qw", "qx", "qy", "qz"]


def read_merged(path):
    """The measured poses of a merged pose CSV as two (N, 7) arrays, read by numpy."""
    with open(path) as f:
        header = f.readline().strip().split(",")
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    columns = lambda prefix: table[:, [header.index(f"{prefix}_{c}") for c in POSE_COLUMNS]]
    return columns("base_ee_meas"), columns("cam_target_meas")


def matrices(rows):
    """(N, 7) pose rows as (N, 4, 4) matrices."""
    out = np.tile(np.eye(4), (len(rows), 1, 1))
    for m, r in zip(out, rows):
        w, x, y, z = r[3:]
        m[:3, :3] = [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
        m[:3, 3] = r[:3]
    return out


def without_timing(answer):
    answer = plain(answer)
    for r in answer["results"]:
        r.pop("runtime_us")
    return answer


@pytest.mark.parametrize("stem", ["e2h_n20_s1001", "e2h_n20_s1002", "e2h_n20_s1003"])
def test_eye_to_hand_equals_the_command_bit_for_bit(handeye_bin, stem):
    path = OPENCV / f"{stem}.csv"
    robot, camera = read_merged(path)
    mine = handeye.calibrate(robot, camera, uncertainty_draws=50)
    theirs = cli_json(handeye_bin, "calibrate", "--poses", path, "--uncertainty-draws", "50")
    assert without_timing(mine) == without_timing(theirs)
    assert len(mine["results"]) >= 10
    assert all(r["status"] == "ok" for r in mine["results"])


def test_eye_in_hand_with_truth_equals_the_command_bit_for_bit(handeye_bin):
    path = EYE_IN_HAND / "eih_n20_r0.1_t0.5_s1.csv"
    truth = EYE_IN_HAND / "eih_n20_r0.1_t0.5_s1_groundtruth.json"
    robot, camera = read_merged(path)
    mine = handeye.calibrate(robot, camera, setup="eye-in-hand", truth=truth, robust=True,
                             methods=["tsai-lenz", "park-martin", "shah"])
    theirs = cli_json(handeye_bin, "calibrate", "--poses", path, "--setup", "eye-in-hand",
                      "--truth", truth, "--robust", "--method", "tsai-lenz", "--method",
                      "park-martin", "--method", "shah")
    assert without_timing(mine) == without_timing(theirs)
    assert mine["setup"] == "eye-in-hand"
    park = next(r for r in mine["results"] if r["method"] == "park-martin")
    assert park["flange_from_cam"].shape == (4, 4)
    assert park["errors"]["flange_cam_rot_deg"] < 0.2


def test_matrices_give_the_answer_of_their_quaternions():
    robot, camera = read_merged(OPENCV / "e2h_n20_s1002.csv")
    from_rows = handeye.calibrate(robot, camera, methods=["park-martin"])
    from_matrices = handeye.calibrate(matrices(robot), matrices(camera), methods=["park-martin"])
    a = from_rows["results"][0]["base_from_cam"]
    b = from_matrices["results"][0]["base_from_cam"]
    assert np.abs(a - b).max() < 1e-12


def test_the_noise_free_set_recovers_the_truth():
    robot, camera = read_merged(OPENCV / "e2h_n20_s1001.csv")
    truth = json.loads((OPENCV / "e2h_n20_s1001.json").read_text())
    answer = handeye.calibrate(robot, camera, methods=["tsai-lenz"])
    assert np.abs(answer["results"][0]["base_from_cam"] - truth["Y_matrix"]).max() < 1e-9


@pytest.mark.parametrize("change, message", [
    (lambda r, c: (r[:, :6], c), "robot_poses: expected an (N, 4, 4) array of poses or (N, 7)"),
    (lambda r, c: (r, c[:-1]), "robot_poses has 20 poses and camera_poses 19"),
    (lambda r, c: (r[:3], c[:3]), "only 3 pose pairs; need at least 4"),
    (lambda r, c: (r * [1, 1, 1, 2, 1, 1, 1], c), "robot_poses[0]: the quaternion has norm"),
    (lambda r, c: (matrices(r) * 2, matrices(c)), "robot_poses[0]"),
])
def test_bad_poses_are_named(change, message):
    robot, camera = change(*read_merged(OPENCV / "e2h_n20_s1002.csv"))
    with pytest.raises(handeye.HandeyeError) as error:
        handeye.calibrate(robot, camera)
    assert message in str(error.value)


@pytest.mark.parametrize("option, message", [
    ({"methods": ["tsai"]}, "tsai"),
    ({"setup": "eye-on-hand"}, "eye-on-hand"),
    ({"pairs": "some"}, "pairs: expected \"all\" or \"consecutive\""),
    ({"truth": "/nonexistent/truth.json"}, "/nonexistent/truth.json"),
])
def test_bad_options_are_named(option, message):
    robot, camera = read_merged(OPENCV / "e2h_n20_s1002.csv")
    with pytest.raises(handeye.HandeyeError) as error:
        handeye.calibrate(robot, camera, **option)
    assert message in str(error.value)
