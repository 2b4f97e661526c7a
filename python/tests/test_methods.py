"""Python functions as methods in process: what they are given, what their answers and
failures become, and OpenCV's Park-Martin equal to handeye's in process and through the
protocol."""

import json
import subprocess
import sys

import numpy as np
import pytest

import handeye
from conftest import REPO, plain

BASE = {"name": "in-process", "trials": 8, "observer": "analytic", "seed": 12,
        "methods": ["park-martin"], "analytic": {"pixel_sigma_px": 0.1}}


def test_opencv_park_in_process_equals_park_martin_and_the_protocol(opencv_methods):
    protocol = {
        **BASE,
        "methods": ["park-martin", "cv-park-protocol"],
        "external": [{
            "name": "cv-park-protocol",
            "command": [sys.executable, str(REPO / "examples" / "external" / "opencv.py"),
                        "park"],
        }],
    }
    result = handeye.run(protocol, methods={"cv-park": lambda r: opencv_methods.calibrate("park", r)})
    assert result.methods == ["park-martin", "cv-park-protocol", "cv-park"]
    for metric, theirs in result.metrics["park-martin"].items():
        mine = result.metrics["cv-park"][metric]
        assert np.all(np.isfinite(mine)), metric
        assert np.abs(mine - theirs).max() < 1e-9, metric
        # The protocol's JSON carries every number exactly: the same answers bit for bit.
        assert np.array_equal(mine, result.metrics["cv-park-protocol"][metric]), metric


def test_the_request_is_the_protocols_with_numpy_arrays():
    seen = {}

    def look(request):
        seen[request["trial"]] = request
        return {"error": "only looking"}

    result = handeye.run({**BASE, "trials": 2}, methods={"look": look})
    assert result.errors["look"] == ["the method failed: only looking"] * 2
    request = seen[1]
    assert request["protocol"] == 1 and request["method"] == "look"
    assert request["board"]["points_m"].shape[1] == 3
    assert request["cameras"][0]["camera_matrix"].shape == (3, 3)
    station = request["stations"][0]
    assert station["base_from_flange"].shape == (4, 4)
    assert station["cam_from_target"].shape == (4, 4)
    points = station["points"]
    m = len(points["id"])
    assert points["id"].dtype == np.int64
    assert points["left_px"].shape == (m, 2) and points["right_px"].shape == (m, 2)
    assert "seed_roles" not in request


def test_a_seed_method_gets_the_seed_protocol_and_its_roles():
    seen = []

    def look(request):
        seen.append(request)
        return {"error": "only looking"}

    handeye.run({**BASE, "trials": 1}, methods={"look": handeye.Method(look, stations="seed")})
    roles = seen[0]["seed_roles"]
    assert roles["home"] == 0
    assert len(seen[0]["stations"]) == 1 + len(roles["translations"]) + len(roles["rotations"])


def test_one_camera_and_eye_in_hand_requests_say_so():
    seen = []

    def look(request):
        seen.append(request)
        return {"error": "only looking"}

    handeye.run({**BASE, "trials": 1, "setup": "eye-in-hand", "rig": {"cameras": 1}},
                methods={"look": look})
    request = seen[0]
    assert request["setup"] == "eye-in-hand"
    assert len(request["cameras"]) == 1
    assert "right_px" not in request["stations"][0]["points"]


def raises(request):
    raise ValueError("no idea")


def wrong_trial(request):
    return {"trial": request["trial"] + 1, "error": "x"}


def not_a_rotation(request):
    return {"base_from_cam": np.eye(4) * 2, "flange_from_target": np.eye(4)}


def no_answer(request):
    return None


def nan(request):
    m = np.eye(4)
    m[0, 3] = np.nan
    return {"base_from_cam": m, "flange_from_target": np.eye(4)}


@pytest.mark.parametrize("function, message", [
    (raises, "the method raised ValueError: no idea"),
    (wrong_trial, "trial"),
    (not_a_rotation, "base_from_cam"),
    (no_answer, "the response has no 4x4 `base_from_cam`"),
    (nan, "`base_from_cam`[0][3] is not a finite number"),
])
def test_a_broken_method_fails_its_trials_with_the_reason(function, message):
    result = handeye.run({**BASE, "trials": 2}, methods={"broken": function})
    assert all(message in e for e in result.errors["broken"]), result.errors["broken"]
    assert np.all(np.isnan(result.metric("broken", "base_cam_rot_deg")))
    assert np.all(np.isfinite(result.metric("park-martin", "base_cam_rot_deg")))


def protocol_form(request):
    """A request as the protocol's JSON has it: each station's table of points as a list of
    points, each covariance as its rows."""
    plain_request = plain(request)
    for station in plain_request["stations"]:
        table = station["points"]
        station["points"] = [dict(zip(table, row)) for row in zip(*table.values())]
    return plain_request


def test_a_request_equals_the_protocols_bit_for_bit(handeye_bin, tmp_path):
    scenario = tmp_path / "rendered.toml"
    scenario.write_text('name = "rendered"\ntrials = 2\nobserver = "rendered"\n'
                        'methods = ["park-martin"]\n[protocol]\nspread_stations = 6\n')
    seen = {}

    def look(request):
        seen[request["trial"]] = request
        return {"error": "only looking"}

    handeye.run(scenario, methods={"look": look})
    subprocess.run([str(handeye_bin), "export", str(scenario), "--method", "look", "--out",
                    str(tmp_path / "export")], check=True, capture_output=True)
    lines = (tmp_path / "export" / "rendered" / "requests.jsonl").read_text().splitlines()
    exported = [json.loads(line) for line in lines]
    assert len(exported) == 2
    for theirs in exported:
        mine = seen[theirs["trial"]]
        points = mine["stations"][0]["points"]
        assert points["left_cov_px"].shape == (len(points["id"]), 2, 2)
        assert protocol_form(mine) == theirs
