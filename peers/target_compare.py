"""handeye's dot, chessboard and ChArUco detectors against OpenCV's on the same rendered views.

`handeye render --stations N` renders N spread stations of a one-camera scenario with the board
(`--board chessboard`: 9 x 6 inner corners of 30 mm squares; `--board charuco`: 10 x 7 squares
of 30 mm, 22 mm markers of `DICT_5X5_100`; `--board dots`: 11 x 8 dots at 30 mm pitch, 7.5 mm
dots, the same field) at the image noise and tilts below,
with each view's true corner pixels (`K_truth.json`); `handeye detect` finds the board in each
`K_left.png`, and OpenCV in the same images, timed in this process: `findChessboardCornersSB`
with `CALIB_CB_ACCURACY` (and `CALIB_CB_NORMALIZE_IMAGE`, its default) for a chessboard,
`cv2.aruco.CharucoDetector` (its default parameters) for a ChArUco board, `findCirclesGrid`
(symmetric grid) for the dots. Both are scored
against the truth of the corners the view shows: the detection rate (images with the board
found, corners found of those visible), the RMS distance to the truth per image coordinate,
and the mislabelled corners (by id; OpenCV's chessboard corners and dot centres are matched to
the nearest true point, its ordering left aside, while its ChArUco ids are OpenCV's and
handeye's alike), overall and by tilt. Prints Markdown tables; --json writes the figures.

    python peers/target_compare.py --handeye target/release/handeye [--board dots|chessboard|charuco]
"""

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

SCENARIO = """name = "target-views"
seed = {seed}
trials = 1
observer = "rendered"
methods = ["park-martin"]

[rig]
cameras = 1

[board]
{board}
[image_noise]
read_noise_dn = {read_noise_dn}
blur_sigma_px = {blur_px}
bit_depth = 8

[protocol]
spread_min_angle_deg = 5
spread_max_angle_deg = {max_tilt_deg}
home_in_camera_mm = [75.0, 0.0, {distance_mm}]
"""


def run(args, **kw):
    out = subprocess.run(args, capture_output=True, text=True, **kw)
    if out.returncode != 0:
        sys.exit(f"{' '.join(map(str, args))} failed ({out.returncode}):\n{out.stderr}")
    return out


def score(found, truth):
    """Distances (px) of found corners {id: (x, y)} from the truth, and mislabelled ids."""
    errors, wrong = [], 0
    for pid, (x, y) in found.items():
        t = truth.get(pid)
        if t is None or np.hypot(x - t[0], y - t[1]) > 1.0:
            wrong += 1
            continue
        errors.append(np.hypot(x - t[0], y - t[1]))
    return errors, wrong


def nearest(corners, truth):
    """OpenCV's corners matched to the nearest true corner (its order aside): {id: (x, y)}."""
    ids = list(truth)
    t = np.array([truth[i] for i in ids])
    out = {}
    for x, y in corners:
        k = int(np.argmin(np.hypot(t[:, 0] - x, t[:, 1] - y)))
        out[ids[k]] = (float(x), float(y))
    return out


def board_table(a):
    """The scenario's `[board]` keys for --board (a dot board: (cols + 2) x (rows + 2) dots at
    the square as pitch, the reference radii scaled, so its field is the chessboard's)."""
    if a.board == "dots":
        scale = a.square_mm / 30.0
        return (
            f'kind = "dots"\ncols = {a.cols + 2}\nrows = {a.rows + 2}\npitch_mm = {a.square_mm}\n'
            f'dot_radius_mm = {7.5 * scale}\nmarker_radius_mm = {10.5 * scale}\n'
        )
    if a.board == "chessboard":
        return f'kind = "chessboard"\ncols = {a.cols}\nrows = {a.rows}\nsquare_mm = {a.square_mm}\n'
    return (
        f'kind = "charuco"\nsquares_x = {a.cols + 1}\nsquares_y = {a.rows + 1}\n'
        f'square_mm = {a.square_mm}\nmarker_mm = {a.marker_mm}\ndictionary = "{a.dictionary}"\n'
    )


def opencv_detector(a):
    """OpenCV's detector for --board: a function of a gray image giving {id: (x, y)} (ids
    OpenCV's, or None to match by the nearest true corner) or None where no board is found."""
    if a.board == "dots":
        def dots(gray):
            ok, centres = cv2.findCirclesGrid(
                gray, (a.cols + 2, a.rows + 2), flags=cv2.CALIB_CB_SYMMETRIC_GRID
            )
            return (None, centres.reshape(-1, 2)) if ok else None
        return dots
    if a.board == "chessboard":
        def chessboard(gray):
            ok, corners = cv2.findChessboardCornersSB(
                gray, (a.cols, a.rows), flags=cv2.CALIB_CB_ACCURACY + cv2.CALIB_CB_NORMALIZE_IMAGE
            )
            return (None, corners.reshape(-1, 2)) if ok else None
        return chessboard
    dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, a.dictionary))
    board = cv2.aruco.CharucoBoard(
        (a.cols + 1, a.rows + 1), a.square_mm, a.marker_mm, dictionary
    )
    detector = cv2.aruco.CharucoDetector(board)

    def charuco(gray):
        corners, ids, _, _ = detector.detectBoard(gray)
        if ids is None or len(ids) == 0:
            return None
        return (ids.reshape(-1).tolist(), corners.reshape(-1, 2))
    return charuco


def score_group(views_in, visible, row):
    """Each detector's points found and RMS per coordinate over the views `views_in` (of
    `visible` visible points), into `row`; the table's cells."""
    cells = []
    for name in ("handeye", "opencv"):
        e = np.array([x for v in views_in for x in v[name]])
        rms = float(np.sqrt((e**2).mean() / 2)) if len(e) else float("nan")
        row[name] = {"found": len(e), "rms_px_per_coordinate": rms}
        cells += [f"{len(e)}/{visible}", f"{rms:.4f}"]
    return cells


def square_px(truth_doc, a):
    """A square's (or a dot pitch's) image in a view, pixels: the median distance between
    true neighbouring points along a row, the view's foreshortening included."""
    cols = a.cols + 2 if a.board == "dots" else a.cols
    at = {pt["id"]: pt["left_px"] for pt in truth_doc["points"]}
    steps = [
        float(np.hypot(at[i + 1][0] - at[i][0], at[i + 1][1] - at[i][1]))
        for i in at
        if i + 1 in at and (i + 1) % cols != 0
    ]
    return statistics.median(steps) if steps else float("nan")


def score_views(a, tmp, distance_mm, opencv, tally, tilts, per_view):
    """Renders --views views of --board with its home station `distance_mm` from the camera
    into `tmp`, detects the board in each with handeye and with `opencv`, adds the scores to
    `tally`, the tilts to `tilts` and each view to `per_view`; returns the points visible."""
    scenario = tmp / "views.toml"
    scenario.write_text(
        SCENARIO.format(
            seed=a.seed,
            board=board_table(a),
            read_noise_dn=a.read_noise_dn,
            blur_px=a.blur_px,
            max_tilt_deg=a.max_tilt_deg,
            distance_mm=distance_mm,
        )
    )
    views = tmp / "views"
    run([a.handeye, "render", scenario, "--stations", str(a.views), "--out", views])
    visible_total = 0
    for k in range(a.views):
        truth_doc = json.loads((views / f"{k}_truth.json").read_text())
        truth = {
            pt["id"]: pt["left_px"] for pt in truth_doc["points"] if pt["visible_left"]
        }
        visible_total += len(truth)
        normal = np.array(truth_doc["cam_from_target"])[:3, 2]
        tilts.append(float(np.degrees(np.arccos(abs(normal[2])))))
        image = views / f"{k}_left.png"
        detection = tmp / f"{k}_detection.json"
        out = subprocess.run(
            [
                a.handeye,
                "detect",
                image,
                "--board",
                views / "board.toml",
                "--rig",
                views / "rig.toml",
                "--out",
                detection,
            ],
            capture_output=True,
            text=True,
        )
        view = {
            "distance_mm": distance_mm,
            "square_px": square_px(truth_doc, a),
            "tilt": tilts[-1],
            "visible": len(truth),
            "handeye": [],
            "opencv": [],
        }
        per_view.append(view)
        h = tally["handeye"]
        if out.returncode == 0:
            d = json.loads(detection.read_text())
            found = {pt["id"]: pt["left_px"] for pt in d["points"]}
            errors, wrong = score(found, truth)
            h["found"] += 1
            h["corners"] += len(found) - wrong
            h["errors"] += errors
            h["wrong"] += wrong
            h["ms"].append(d["detect_ms"])
            view["handeye"] = errors
        gray = cv2.imread(str(image), cv2.IMREAD_GRAYSCALE)
        started = time.perf_counter()
        answer = opencv(gray)
        o = tally["opencv"]
        o["ms"].append((time.perf_counter() - started) * 1e3)
        if answer is not None:
            ids, corners = answer
            found = (
                nearest(corners, truth)
                if ids is None
                else {i: (float(x), float(y)) for i, (x, y) in zip(ids, corners)}
            )
            errors, wrong = score(found, truth)
            o["found"] += 1
            o["corners"] += len(errors)
            o["errors"] += errors
            o["wrong"] += wrong
            view["opencv"] = errors
    return visible_total


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--handeye", default="target/release/handeye")
    p.add_argument("--board", choices=["dots", "chessboard", "charuco"], default="chessboard")
    p.add_argument("--views", type=int, default=40)
    p.add_argument("--seed", type=int, default=44)
    p.add_argument("--cols", type=int, default=9, help="inner corners per row")
    p.add_argument("--rows", type=int, default=6, help="rows of inner corners")
    p.add_argument("--square-mm", type=float, default=30.0)
    p.add_argument("--marker-mm", type=float, default=22.0, help="a ChArUco board's markers")
    p.add_argument("--dictionary", default="DICT_5X5_100", help="a ChArUco board's markers")
    p.add_argument("--read-noise-dn", type=float, default=2.0)
    p.add_argument("--blur-px", type=float, default=0.8)
    p.add_argument("--max-tilt-deg", type=float, default=60.0)
    p.add_argument(
        "--distances-mm",
        default="800",
        help="the board's distance at home from the camera, comma-separated: --views views at "
        "each (the stations follow the home station), and a table by distance where several",
    )
    p.add_argument("--json", type=Path)
    a = p.parse_args()
    cols, rows = a.cols, a.rows
    distances = [float(d) for d in a.distances_mm.split(",")]
    tally = {
        "handeye": {"found": 0, "corners": 0, "errors": [], "wrong": 0, "ms": []},
        "opencv": {"found": 0, "corners": 0, "errors": [], "wrong": 0, "ms": []},
    }
    visible_total, tilts = 0, []
    # Per view: its distance and tilt, its visible points, and per detector the points found
    # and their errors.
    per_view = []
    opencv = opencv_detector(a)
    for distance_mm in distances:
        with tempfile.TemporaryDirectory() as tmp:
            visible_total += score_views(a, Path(tmp), distance_mm, opencv, tally, tilts, per_view)
    views_total = a.views * len(distances)
    figures = {
        "views": views_total,
        "distances_mm": distances,
        "tilt_deg_max": max(tilts),
        "tilt_deg_median": statistics.median(tilts),
        "visible_corners": visible_total,
    }
    what = {
        "dots": f"a {cols + 2} x {rows + 2} dot board ({a.square_mm} mm pitch)",
        "chessboard": f"a {cols} x {rows} chessboard ({a.square_mm} mm squares)",
        "charuco": f"a {cols + 1} x {rows + 1} ChArUco board ({a.square_mm} mm squares, "
        f"{a.marker_mm} mm {a.dictionary} markers)",
    }[a.board]
    at = ", ".join(f"{d:.0f}" for d in distances)
    print(
        f"{views_total} one-camera views of {what} at {at} mm, "
        f"{a.read_noise_dn} DN read noise, {a.blur_px} px blur, tilts {min(tilts):.0f}-"
        f"{max(tilts):.0f} deg (median {statistics.median(tilts):.0f}):\n"
    )
    print("| detector | images with the board | corners found | RMS per coordinate (px) | max (px) | mislabelled | median time (ms) |")
    print("|---|---|---|---|---|---|---|")
    for name, t in tally.items():
        e = np.array(t["errors"])
        rms = float(np.sqrt((e**2).mean() / 2)) if len(e) else float("nan")
        row = {
            "images_found": t["found"],
            "corners_found": t["corners"],
            "rms_px_per_coordinate": rms,
            "max_px": float(e.max()) if len(e) else float("nan"),
            "mislabelled": t["wrong"],
            "median_ms": statistics.median(t["ms"]) if t["ms"] else float("nan"),
        }
        figures[name] = row
        label = {
            ("handeye", "dots"): "handeye (blobs, conic-corrected centres)",
            ("opencv", "dots"): f"OpenCV {cv2.__version__} findCirclesGrid (symmetric)",
            ("handeye", "chessboard"): "handeye (ChESS + saddle point, calib-targets grid)",
            ("handeye", "charuco"): "handeye (ChESS + saddle point, calib-targets ChArUco)",
            ("opencv", "chessboard"): f"OpenCV {cv2.__version__} findChessboardCornersSB (ACCURACY)",
            ("opencv", "charuco"): f"OpenCV {cv2.__version__} CharucoDetector",
        }[(name, a.board)]
        print(
            f"| {label} | {t['found']}/{views_total} | {t['corners']}/{visible_total} | {rms:.4f} "
            f"| {row['max_px']:.3f} | {t['wrong']} | {row['median_ms']:.1f} |"
        )
    h, o = figures["handeye"], figures["opencv"]
    print(
        f"\nhandeye / OpenCV: RMS {h['rms_px_per_coordinate'] / o['rms_px_per_coordinate']:.2f}x, "
        f"time {h['median_ms'] / o['median_ms']:.3f}x (handeye's time inside `detect`, PnP "
        "included; OpenCV's in this process)"
    )
    print("\nBy tilt (points found of those visible, RMS per coordinate):\n")
    print("| tilt (deg) | views | handeye found | handeye RMS (px) | OpenCV found | OpenCV RMS (px) |")
    print("|---|---|---|---|---|---|")
    figures["by_tilt"] = []
    for lo, hi in [(0, 20), (20, 40), (40, 90)]:
        views_in = [v for v in per_view if lo <= v["tilt"] < hi]
        if not views_in:
            continue
        visible = sum(v["visible"] for v in views_in)
        row = {"tilt_deg": [lo, hi], "views": len(views_in), "visible": visible}
        cells = score_group(views_in, visible, row)
        figures["by_tilt"].append(row)
        print(f"| {lo}-{hi} | {len(views_in)} | " + " | ".join(cells) + " |")
    if len(distances) > 1:
        print("\nBy distance (the home station's board centre from the camera; points found of")
        print("those visible, RMS per coordinate, median pixels per square):\n")
        print(
            "| distance (mm) | views | px per square | handeye found | handeye RMS (px) "
            "| OpenCV found | OpenCV RMS (px) |"
        )
        print("|---|---|---|---|---|---|---|")
        figures["by_distance"] = []
        for d in distances:
            views_in = [v for v in per_view if v["distance_mm"] == d]
            visible = sum(v["visible"] for v in views_in)
            square_px = statistics.median(v["square_px"] for v in views_in)
            row = {"distance_mm": d, "views": len(views_in), "visible": visible,
                   "square_px_median": square_px}
            cells = score_group(views_in, visible, row)
            figures["by_distance"].append(row)
            print(f"| {d:.0f} | {len(views_in)} | {square_px:.1f} | " + " | ".join(cells) + " |")
    if a.json:
        a.json.write_text(json.dumps(figures, indent=2))


if __name__ == "__main__":
    main()
