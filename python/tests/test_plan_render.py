"""`handeye.plan` and `handeye.render` against the commands' own files."""

import json
import subprocess

import cv2
import numpy as np
import pytest

import handeye
from conftest import plain

SCENARIO = {"name": "small", "protocol": {"plan_candidates": 80, "spread_stations": 8}}


def test_render_gives_the_commands_images_and_truth(handeye_bin, tmp_path):
    (tmp_path / "small.toml").write_text('name = "small"\n[image_noise]\nread_noise_dn = 1.0\n')
    mine = handeye.render(tmp_path / "small.toml", station=3, seed=7)
    subprocess.run([str(handeye_bin), "render", str(tmp_path / "small.toml"), "--station", "3",
                    "--seed", "7", "--out", str(tmp_path / "cli")], check=True,
                   capture_output=True)
    for side in ["left", "right"]:
        theirs = cv2.imread(str(tmp_path / "cli" / f"{side}.png"), cv2.IMREAD_UNCHANGED)
        assert mine[side].dtype == np.uint8 and mine[side].shape == (960, 1280)
        assert np.array_equal(mine[side], theirs), side
    truth = json.loads((tmp_path / "cli" / "truth.json").read_text())
    assert plain(mine["truth"]) == truth
    assert mine["bit_depth"] == 8


def test_render_one_camera_sixteen_bits():
    mine = handeye.render({"name": "mono", "rig": {"cameras": 1}}, station=0, bit_depth=16)
    assert mine["right"] is None
    assert mine["left"].dtype == np.uint16 and mine["bit_depth"] == 16
    assert mine["left"].max() > 255


def test_plan_writes_the_commands_plan(handeye_bin, tmp_path):
    (tmp_path / "small.toml").write_text(
        'name = "small"\n[protocol]\nplan_candidates = 80\nspread_stations = 8\n')
    mine = handeye.plan(tmp_path / "small.toml", stations=6, out=tmp_path / "py")
    subprocess.run([str(handeye_bin), "plan", str(tmp_path / "small.toml"), "--stations", "6",
                    "--out", str(tmp_path / "cli")], check=True, capture_output=True)
    theirs = json.loads((tmp_path / "cli" / "plan.json").read_text())
    assert mine["reached"]
    assert plain(mine["plan"]) == theirs
    assert mine["files"]["stations_csv"].is_file()


def test_an_unreachable_target_is_not_reached(tmp_path):
    result = handeye.plan(SCENARIO, target_mm=1e-6, stations=10, out=tmp_path)
    assert not result["reached"]


@pytest.mark.parametrize("call, message", [
    (lambda: handeye.render({"name": "x", "rig": {"cameras": 3}}), "rig.cameras"),
    (lambda: handeye.render(station=10_000), "station"),
    (lambda: handeye.render(read_noise_dn=-1.0), "read_noise_dn"),
    (lambda: handeye.plan(SCENARIO, objective="speed"), "objective: expected"),
])
def test_bad_input_is_named(call, message):
    with pytest.raises(handeye.HandeyeError) as error:
        call()
    assert message in str(error.value)
