"""`handeye.sweep` and `handeye.suite` with Python methods in every cell and track: the same
figures as the built-in method they reimplement, and as the same method through the protocol."""

import numpy as np

import handeye
from conftest import REPO

SWEEP = """name = "noise"
scenario = "base.toml"
trials = 4

[[axis]]
key = "analytic.pixel_sigma_px"
values = [0.1, 0.5]
"""

BASE = """name = "base"
seed = 3
observer = "analytic"
methods = ["park-martin"]
"""


def park(opencv_methods):
    return lambda request: opencv_methods.calibrate("park", request)


def test_a_sweep_runs_a_python_method_in_every_cell(tmp_path, opencv_methods):
    (tmp_path / "base.toml").write_text(BASE)
    (tmp_path / "noise.toml").write_text(SWEEP)
    result = handeye.sweep(tmp_path / "noise.toml", out=tmp_path / "out",
                           methods={"cv-park": park(opencv_methods)})
    assert result["dir"] == tmp_path / "out" / "noise"
    assert len(result["cells"]) == 2
    for cell in result["cells"]:
        by_name = {m["method"]: m for m in cell["methods"]}
        assert set(by_name) == {"park-martin", "cv-park"}
        theirs, mine = by_name["park-martin"]["metrics"], by_name["cv-park"]["metrics"]
        for metric, stats in theirs.items():
            assert abs(mine[metric]["median"] - stats["median"]) < 1e-9, metric
    assert result["files"]["report_md"].is_file()
    assert result["summary"]["schema_version"] == 1


def scores(board, method):
    """Every track's score of `method` in a leaderboard, by track."""
    out = {}
    for track in board["tracks"]:
        for row in track["methods"]:
            if row["method"] == method:
                out[track["name"]] = row
    return out


def test_the_suite_ranks_a_python_method_as_the_same_method_through_the_protocol(
        tmp_path, opencv_methods):
    result = handeye.suite(tier="smoke", files=[REPO / "scenarios" / "external" / "opencv.toml"],
                           only=["park-martin", "cv-park"], out=tmp_path / "suite",
                           methods={"cv-park-in-process": park(opencv_methods)})
    board = result["leaderboard"]
    ranked = {r["method"]: r for r in board["ranking"]}
    assert {"park-martin", "cv-park", "cv-park-in-process"} <= set(ranked)
    protocol, in_process = scores(board, "cv-park"), scores(board, "cv-park-in-process")
    assert protocol.keys() == in_process.keys() and len(protocol) >= 10
    for track, row in protocol.items():
        mine = dict(in_process[track], method="cv-park")
        mine.pop("median_solve_ms", None)
        theirs = dict(row)
        theirs.pop("median_solve_ms", None)
        assert mine == theirs, track
    assert ranked["cv-park"]["score"] == ranked["cv-park-in-process"]["score"]
    assert result["files"]["leaderboard_md"].is_file()
