"""`handeye.run`: a scenario's trials from a file or a dict, their arrays, the report files,
and the errors of bad scenarios."""

import numpy as np
import pytest

import handeye
from conftest import REPO

SMALL = {"name": "small", "trials": 6, "observer": "analytic",
         "methods": ["tsai-lenz", "park-martin", "ml-refine"]}


def test_a_dict_scenario_gives_every_trial_as_arrays():
    result = handeye.run(SMALL)
    assert result.methods == ["tsai-lenz", "park-martin", "ml-refine"]
    assert result.trials == 6 and result.setup == "eye-to-hand" and result.passed
    rot = result.metric("ml-refine", "base_cam_rot_deg")
    assert rot.shape == (6,) and rot.dtype == np.float64
    assert np.all(np.isfinite(rot)) and np.median(rot) < 0.05
    assert result.errors["tsai-lenz"] == [None] * 6
    assert result.runtime_ms["park-martin"].shape == (6,)
    assert result.summary["trials"] == 6
    summary = {m["method"]: m for m in result.summary["methods"]}
    median = summary["ml-refine"]["metrics"]["base_cam_rot_deg"]["median"]
    assert median == pytest.approx(np.median(rot), rel=1e-12)
    assert result.report is None


def test_a_file_with_overrides_and_its_report(tmp_path):
    path = REPO / "scenarios" / "ci" / "one-camera.toml"
    result = handeye.run(path, trials=3, observer="analytic", seed=5, out=tmp_path)
    assert result.cameras == 1 and result.trials == 3 and result.seed == 5
    report = result.report
    assert report["dir"] == tmp_path / result.name
    for key in ["report_md", "summary_json", "trials_csv", "errors_svg", "timing_json"]:
        assert report[key].is_file(), key
    rows = report["trials_csv"].read_text().splitlines()
    assert len(rows) == 1 + 3 * len(result.methods)


def test_the_seed_decides_and_the_thread_count_does_not(opencv_methods):
    mine = {"cv-park": lambda request: opencv_methods.calibrate("park", request)}
    one = handeye.run(SMALL, threads=1, seed=3, methods=mine)
    two = handeye.run(SMALL, threads=2, seed=3, methods=mine)
    other = handeye.run(SMALL, threads=2, seed=4, methods=mine)
    assert "cv-park" in one.methods
    for method in one.methods:
        for metric, values in one.metrics[method].items():
            assert np.array_equal(values, two.metrics[method][metric], equal_nan=True)
    a = one.metric("tsai-lenz", "base_cam_rot_deg")
    assert not np.array_equal(a, other.metric("tsai-lenz", "base_cam_rot_deg"))


def test_to_pandas_has_a_row_per_method_and_trial():
    pandas = pytest.importorskip("pandas")
    frame = handeye.run(SMALL).to_pandas()
    assert isinstance(frame, pandas.DataFrame)
    assert len(frame) == 18
    assert {"method", "trial", "base_cam_rot_deg", "runtime_ms", "error"} <= set(frame.columns)


def test_metric_names_what_exists():
    result = handeye.run(SMALL)
    with pytest.raises(KeyError, match="the metrics are base_cam_rot_deg"):
        result.metric("tsai-lenz", "rotation")
    with pytest.raises(KeyError, match="the methods are tsai-lenz, park-martin"):
        result.metric("tsai", "base_cam_rot_deg")


@pytest.mark.parametrize("scenario, options, message", [
    ({**SMALL, "trails": 3}, {}, "trails"),
    ({**SMALL, "trials": 0}, {}, "trials"),
    ({**SMALL, "methods": ["tsai"]}, {}, "tsai"),
    (REPO / "no-such-scenario.toml", {}, "no-such-scenario.toml:1:1: -: cannot read the file"),
    (42, {}, "scenario: expected a path to a scenario file or a dict of its keys"),
    (SMALL, {"observer": "drawn"}, "observer: expected \"rendered\" or \"analytic\""),
    (SMALL, {"methods": {"Mine": lambda r: {}}}, "Mine"),
    (SMALL, {"methods": {"tsai-lenz": lambda r: {}}}, "tsai-lenz"),
    (SMALL, {"methods": {"mine": 3}}, "methods[\"mine\"] is not callable"),
    (SMALL, {"methods": {"mine": handeye.Method(lambda r: {}, stations="all")}},
     "stations: expected \"spread\" or \"seed\""),
])
def test_bad_input_is_a_handeye_error(scenario, options, message):
    with pytest.raises(handeye.HandeyeError) as error:
        handeye.run(scenario, **options)
    assert message in str(error.value)


def test_the_example_script_runs(tmp_path):
    import subprocess
    import sys

    done = subprocess.run([sys.executable, str(REPO / "examples" / "python" / "first_steps.py")],
                          cwd=REPO, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "refit-camera median rotation error" in done.stdout
