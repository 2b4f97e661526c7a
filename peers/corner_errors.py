"""How a chessboard's corner errors hang together: `handeye render --stations N` of a one-camera
and of a stereo scenario (9 x 6 chessboard of 30 mm squares, 2 DN read noise, 0.8 px blur,
tilts to 60 deg), `handeye detect` on each view, and against the renderer's truth: the RMS
error per coordinate, the correlation of neighbouring corners' error vectors (and of corners
further apart), the share of a view's error a scale pattern (corners moved out from the
view's centre) and a homography of the true corners explain, the RMS error along the rows,
the columns and the diagonals of the grid, the median length of a view's mean error vector beside what
independent errors give, and for the pair the correlation of each corner's left and right
errors per coordinate. docs/suite.md and docs/targets.md quote it.

    target/peers-venv/bin/python peers/corner_errors.py --handeye target/release/handeye
"""

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

SCENARIO = """name = "corner-views"
seed = {seed}
trials = 1
observer = "rendered"
methods = ["park-martin"]

[rig]
cameras = {cameras}

[board]
kind = "chessboard"
cols = 9
rows = 6
square_mm = 30.0

[image_noise]
read_noise_dn = {read_noise_dn}
blur_sigma_px = 0.8
bit_depth = 8

[protocol]
spread_min_angle_deg = 5
spread_max_angle_deg = 60
"""
COLS = 9


def run(args):
    out = subprocess.run(args, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"{' '.join(map(str, args))} failed ({out.returncode}):\n{out.stderr}")


def views(a, tmp, cameras):
    """Renders and detects the views; yields (detection, truth) per view found."""
    scenario = tmp / f"views-{cameras}.toml"
    scenario.write_text(
        SCENARIO.format(seed=a.seed, cameras=cameras, read_noise_dn=a.read_noise_dn)
    )
    out = tmp / f"views-{cameras}"
    run([a.handeye, "render", scenario, "--stations", str(a.views), "--out", out])
    for k in range(a.views):
        images = [out / f"{k}_left.png"] + ([out / f"{k}_right.png"] if cameras == 2 else [])
        found = tmp / f"{cameras}-{k}.json"
        detect = subprocess.run(
            [a.handeye, "detect", *images, "--board", out / "board.toml", "--rig",
             out / "rig.toml", "--out", found],
            capture_output=True,
        )
        if detect.returncode == 0:
            truth = json.loads((out / f"{k}_truth.json").read_text())
            yield json.loads(found.read_text()), {p["id"]: p for p in truth["points"]}


def homography(src, dst):
    """The homography taking the points `src` to `dst` (DLT, least squares)."""
    rows = []
    for (x, y), (u, v) in zip(src, dst):
        rows.append([x, y, 1, 0, 0, 0, -u * x, -u * y, -u])
        rows.append([0, 0, 0, x, y, 1, -v * x, -v * y, -v])
    return np.linalg.svd(np.array(rows))[2][-1].reshape(3, 3)


def along_the_grid(e, truth, i):
    """The error `e` of corner `i` along its row, its column and the two diagonals (unit
    directions from the true neighbouring corners)."""
    r, c = divmod(i, COLS)
    def step(j, k):
        a, b = truth.get(j), truth.get(k)
        d = np.array(a["left_px"]) - truth[i]["left_px"] if a else np.array(truth[i]["left_px"]) - b["left_px"]
        return d / np.linalg.norm(d)
    u = step(i + 1 if c < COLS - 1 else None, i - 1)
    v = step(i + COLS if i + COLS in truth else None, i - COLS)
    d1, d2 = (u + v) / np.linalg.norm(u + v), (u - v) / np.linalg.norm(u - v)
    return [float(e @ w) for w in (u, v, d1, d2)]


def one_camera(a, tmp):
    near, far, means, scale_share, errors = [], [], [], [], []
    projective_share, directions = [], []
    for d, truth in views(a, tmp, 1):
        e = {p["id"]: np.array(p["left_px"]) - truth[p["id"]]["left_px"] for p in d["points"]}
        ids = sorted(e)
        E = np.array([e[i] for i in ids])
        P = np.array([truth[i]["left_px"] for i in ids])
        errors.append(E)
        means.append(np.linalg.norm(E.mean(0)))
        R = P - P.mean(0)
        s = (E * R).sum() / (R * R).sum()
        # The share of the view's error a homography of the true corners explains.
        scale = R.std()
        h = homography(R / scale, (P + E - P.mean(0)) / scale)
        moved = np.array([(h @ [x, y, 1.0])[:2] / (h @ [x, y, 1.0])[2] for x, y in R / scale])
        projective_share.append(np.sqrt(((moved * scale - R) ** 2).mean()) / np.sqrt((E**2).mean()))
        directions += [along_the_grid(e[i], truth, i) for i in ids]
        scale_share.append(np.sqrt(((s * R) ** 2).sum(1).mean() / 2) / np.sqrt((E**2).mean()))
        for x in ids:
            for y in ids:
                if y > x:
                    (rx, cx), (ry, cy) = divmod(x, COLS), divmod(y, COLS)
                    apart = max(abs(rx - ry), abs(cx - cy))
                    (near if apart == 1 else far).append(float(e[x] @ e[y]))
    E = np.concatenate(errors)
    variance = (E**2).sum(1).mean()
    print(f"one camera, {len(errors)} views, {len(E)} corners: RMS {np.sqrt((E**2).mean()):.4f} px "
          "per coordinate")
    print(f"  correlation of neighbouring corners' errors {np.mean(near) / variance:.2f}, "
          f"of corners further apart {np.mean(far) / variance:.2f}")
    print(f"  a scale pattern explains {np.median(scale_share):.2f} of a view's RMS (median), a "
          f"homography {np.median(projective_share):.2f} (independent errors: "
          f"{np.sqrt(8 / (2 * len(E) / len(errors))):.2f})")
    rms = np.sqrt((np.array(directions) ** 2).mean(0))
    print("  RMS along the rows, the columns and the diagonals: "
          + ", ".join(f"{x:.4f}" for x in rms) + " px")
    print(f"  a view's mean error vector {np.median(means):.4f} px (median), independent errors "
          f"give {np.sqrt(variance / (len(E) / len(errors))):.4f}")


def pair(a, tmp):
    left, right = [], []
    for d, truth in views(a, tmp, 2):
        for p in d["points"]:
            t = truth[p["id"]]
            left.append(np.array(p["left_px"]) - t["left_px"])
            right.append(np.array(p["right_px"]) - t["right_px"])
    left, right = np.array(left), np.array(right)
    for c, name in [(0, "x"), (1, "y")]:
        r = np.corrcoef(left[:, c], right[:, c])[0, 1]
        print(f"pair, {len(left)} corners: {name} left RMS {np.sqrt((left[:, c]**2).mean()):.4f} px, "
              f"right {np.sqrt((right[:, c]**2).mean()):.4f} px, left-right correlation {r:.2f}")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--handeye", default="target/release/handeye")
    p.add_argument("--views", type=int, default=30)
    p.add_argument("--seed", type=int, default=44)
    p.add_argument("--read-noise-dn", type=float, default=2.0)
    a = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        one_camera(a, Path(tmp))
        pair(a, Path(tmp))


if __name__ == "__main__":
    main()
