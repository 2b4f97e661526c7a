"""handeye against KinHEC's own solvers on a real KinHEC smoke-tier export.

Generates the smoke tier (`kinhec generate --tier smoke`), runs KinHEC's benchmark on it, exports
every synchronous eye-to-hand sequence (`kinhec export --format csv`) and calibrates each export
with `handeye calibrate --robot --camera --truth --output json`, once with all station pairs and
once with consecutive pairs (KinHEC's AX=XB solvers use consecutive motions). KinHEC's X is
T_ee_target and its Y is T_base_cam (the AX=XB solvers report X only), so the table sets
handeye's T_ee_target errors against KinHEC's X errors for the methods both have. On continuous
trajectories KinHEC keeps only keyframes (fewer motions than stations - 1): those rows are
marked and left out of the same-data medians.

The eye-in-hand sequences (synchronous, unscaled) go through `handeye calibrate --setup
eye-in-hand` (KinHEC's eye-in-hand X is T_ee_cam and its Y T_base_target, which is how handeye
reads an eye-in-hand truth file), and the second table sets handeye's T_ee_cam errors against
KinHEC's X errors for Shah, the closed form both implement, and the AX=XB methods. KinHEC's
benchmark keeps keyframes, so the third table calls KinHEC's own `shah` on every exported frame
and compares its answer with handeye's: the same rotation, and a translation that differs only
by the arrangement of its least squares (KinHEC's in the base frame, `T_base_ee T_ee_cam =
T_base_target T_target_cam`; OpenCV's, which handeye follows, in the camera frame, `T_cam_target
T_target_base = T_cam_ee T_ee_base`), shown by KinHEC's translation step run in OpenCV's
arrangement, which gives handeye's answer.

Usage: python peers/kinhec_compare.py --handeye target/release/handeye --out out/peers
"""

import argparse
import csv
import json
import os
import statistics
import subprocess

import numpy as np

from common import handeye_json, write_table

# handeye method -> KinHEC solver.
SOLVERS = {
    "tsai-lenz": "tsai_lenz",
    "park-martin": "park_martin",
    "horaud-dornaika": "horaud_dornaika",
    "daniilidis": "daniilidis",
    "andreff": "andreff",
    "shah": "shah",
    "li": "li_kronecker",
}


def kinhec(*args):
    """Runs the kinhec command line, failing loudly."""
    subprocess.run(["kinhec", *args], check=True, stdout=subprocess.DEVNULL)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--handeye", required=True, help="path of the handeye binary")
    parser.add_argument("--out", default="out/peers", help="folder for data and the table")
    parser.add_argument("--workers", default="2")
    args = parser.parse_args()
    data = os.path.join(args.out, "kinhec-smoke")
    bench = os.path.join(args.out, "kinhec-bench")
    if not os.path.exists(os.path.join(data, "sequences.csv")):
        kinhec("generate", "--tier", "smoke", "--out", data, "--workers", args.workers,
               "--work-dir", os.path.join(args.out, "kinhec-work"))
    if not os.path.exists(os.path.join(bench, "results.csv")):
        kinhec("benchmark", data, "--out", bench, "--workers", args.workers, "--no-card",
               "--sync", "oracle")
    theirs = {}
    with open(os.path.join(bench, "results.csv")) as f:
        for row in csv.DictReader(f):
            if row["ok"] == "True":
                theirs[(row["sequence_id"], row["solver"])] = row
    with open(os.path.join(data, "sequences.csv")) as f:
        every = [
            r for r in csv.DictReader(f)
            if r["sync"] == "synchronous" and float(r["scale"]) == 1.0
        ]
    sequences = [r for r in every if r["configuration"] == "eye_to_hand"]
    lines = [
        "| sequence | track | robot | pairs | KinHEC motions | method | rot err handeye all / "
        "consecutive (deg) | rot err KinHEC (deg) | trans err handeye all / consecutive (mm) "
        "| trans err KinHEC (mm) |",
        "|---|---|---|---:|---:|---|---:|---:|---:|---:|",
    ]
    # Per method: ratios (all pairs rot, trans, consecutive rot, trans) on the same frames.
    ratios = {m: ([], [], [], []) for m in SOLVERS}
    for seq in sequences:
        sid = seq["sequence_id"]
        folder = os.path.join(args.out, "kinhec-export", sid)
        kinhec("export", data, sid, "--format", "csv", "--out", folder)
        inputs = [
            "--robot", os.path.join(folder, f"{sid}_robot.csv"),
            "--camera", os.path.join(folder, f"{sid}_camera.csv"),
            "--truth", os.path.join(folder, f"{sid}_groundtruth.json"),
        ] + [a for m in SOLVERS for a in ("--method", m)]
        runs = [
            handeye_json(args.handeye, inputs + ["--pairs", policy])
            for policy in ("all", "consecutive")
        ]
        pairs = runs[0]["inputs"]["pairs"]
        by_method = [{r["method"]: r for r in run["results"]} for run in runs]
        for method, solver in SOLVERS.items():
            row = theirs.get((sid, solver))
            results = [b.get(method) for b in by_method]
            if row is None or any(r is None or r["status"] != "ok" for r in results):
                continue
            errors = [(r["errors"]["flange_target_rot_deg"], r["errors"]["flange_target_trans_mm"])
                      for r in results]
            k_rot, k_trans = float(row["X_rot_err_deg"]), float(row["X_trans_err_mm"])
            motions = int(row["n_motions"])
            keyframes = motions < pairs - 1
            if not keyframes:
                for k, v in enumerate([errors[0][0] / k_rot, errors[0][1] / k_trans,
                                       errors[1][0] / k_rot, errors[1][1] / k_trans]):
                    ratios[method][k].append(v)
            lines.append(
                f"| {sid} | {seq['track']} | {seq['robot']} | {pairs} "
                f"| {motions}{' (keyframes)' if keyframes else ''} | {method} "
                f"| {errors[0][0]:.4f} / {errors[1][0]:.4f} | {k_rot:.4f} "
                f"| {errors[0][1]:.3f} / {errors[1][1]:.3f} | {k_trans:.3f} |"
            )
    lines += [
        "",
        "| method | sequences (same frames) | rot ratio all pairs | trans ratio all pairs "
        "| rot ratio consecutive | trans ratio consecutive |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for method, r in ratios.items():
        if r[0]:
            lines.append(
                f"| {method} | {len(r[0])} | "
                + " | ".join(f"{statistics.median(v):.3f}" for v in r)
                + " |"
            )
    lines += ["", *eye_in_hand_table(args, data, theirs,
                                     [r for r in every if r["configuration"] == "eye_in_hand"])]
    write_table(lines, os.path.join(args.out, "kinhec.md"))


def eye_in_hand_table(args, data, theirs, sequences):
    """The eye-in-hand sequences through `calibrate --setup eye-in-hand` (consecutive pairs, as
    KinHEC's AX=XB solvers): per sequence and method handeye's and KinHEC's T_ee_cam errors, and
    per method the largest ratio over the sequences where both used every frame."""
    lines = [
        "| eye-in-hand sequence | track | robot | pairs | method | rot err handeye / KinHEC "
        "(deg) | trans err handeye / KinHEC (mm) | ratio rot / trans |",
        "|---|---|---|---:|---|---:|---:|---:|",
    ]
    worst = {m: [0, 0.0] for m in SOLVERS}
    refusals = {m: 0 for m in SOLVERS}
    for seq in sequences:
        sid = seq["sequence_id"]
        folder = os.path.join(args.out, "kinhec-export", sid)
        kinhec("export", data, sid, "--format", "csv", "--out", folder)
        run = handeye_json(args.handeye, [
            "--robot", os.path.join(folder, f"{sid}_robot.csv"),
            "--camera", os.path.join(folder, f"{sid}_camera.csv"),
            "--truth", os.path.join(folder, f"{sid}_groundtruth.json"),
            "--setup", "eye-in-hand", "--pairs", "consecutive",
        ] + [a for m in SOLVERS for a in ("--method", m)])
        pairs = run["inputs"]["pairs"]
        for r in run["results"]:
            row = theirs.get((sid, SOLVERS[r["method"]]))
            if row is None:
                continue
            if r["status"] != "ok":
                # handeye refuses the data (a typed error); KinHEC answered anyway.
                refusals[r["method"]] += 1
                lines.append(
                    f"| {sid} | {seq['track']} | {seq['robot']} | {pairs} | {r['method']} "
                    f"| refused / {float(row['X_rot_err_deg']):.4f} "
                    f"| refused / {float(row['X_trans_err_mm']):.3f} "
                    f"| {r['message'].split(':')[0]} |"
                )
                continue
            rot, trans = r["errors"]["flange_cam_rot_deg"], r["errors"]["flange_cam_trans_mm"]
            k_rot, k_trans = float(row["X_rot_err_deg"]), float(row["X_trans_err_mm"])
            same = int(row["n_motions"]) >= pairs - 1
            ratio = (rot / k_rot, trans / k_trans)
            if same:
                worst[r["method"]][0] += 1
                worst[r["method"]][1] = max(worst[r["method"]][1], *ratio)
            lines.append(
                f"| {sid} | {seq['track']} | {seq['robot']} | {pairs} | {r['method']} "
                f"| {rot:.4f} / {k_rot:.4f} | {trans:.3f} / {k_trans:.3f} "
                f"| {ratio[0]:.3f} / {ratio[1]:.3f}{'' if same else ' (keyframes)'} |"
            )
    lines += [
        "",
        "| method | eye-in-hand sequences (same frames) | largest ratio (rot or trans) "
        "| refused by handeye |",
        "|---|---:|---:|---:|",
    ]
    lines += [f"| {m} | {n} | {w:.3f} | {refusals[m]} |" for m, (n, w) in worst.items() if n]
    return lines + ["", *shah_same_frames_table(args, sequences)]


def exported_poses(path, prefix):
    """The 4x4 poses of a KinHEC export's columns PREFIX_p{x,y,z}, PREFIX_q{w,x,y,z}."""
    from kinhec import se3
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return np.array([
        se3.make_transform(
            se3.quat_to_matrix(np.array([float(r[f"{prefix}_q{a}"]) for a in "wxyz"])),
            np.array([float(r[f"{prefix}_p{a}"]) for a in "xyz"]),
        )
        for r in rows
    ])


def shah_same_frames_table(args, sequences):
    """KinHEC's `shah` on every exported frame of each eye-in-hand sequence against handeye's
    `shah` on the same file: rotation gap, the two T_ee_cam errors and their ratio, and the gap
    between handeye's translation and KinHEC's translation step run in OpenCV's arrangement."""
    from kinhec import se3
    from kinhec.solvers import axyb
    lines = [
        "| eye-in-hand sequence | pairs | rotation gap | trans err handeye / KinHEC shah, "
        "every frame (mm) | ratio | gap to KinHEC's step in OpenCV's arrangement (mm) |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    ratios, arrangement_gaps = [], []
    for seq in sequences:
        sid = seq["sequence_id"]
        folder = os.path.join(args.out, "kinhec-export", sid)
        robot = exported_poses(os.path.join(folder, f"{sid}_robot.csv"), "base_ee_meas")
        cam_from_target = exported_poses(os.path.join(folder, f"{sid}_camera.csv"),
                                         "cam_target_meas")
        with open(os.path.join(folder, f"{sid}_groundtruth.json")) as f:
            truth = np.array(json.load(f)["X_matrix"])
        run = handeye_json(args.handeye, [
            "--robot", os.path.join(folder, f"{sid}_robot.csv"),
            "--camera", os.path.join(folder, f"{sid}_camera.csv"),
            "--setup", "eye-in-hand", "--method", "shah",
        ])
        ours = run["results"][0]
        if ours["status"] != "ok" or len(robot) != len(cam_from_target):
            lines.append(f"| {sid} | {len(robot)} | handeye: {ours.get('message', 'unpaired').split(':')[0]} "
                         "| | | |")
            continue
        ee_cam = np.array(ours["flange_from_cam"])
        x, y = axyb.shah(robot, se3.inverse(cam_from_target))
        # KinHEC's translation step on cam_from_target * target_from_base = cam_from_ee *
        # ee_from_base, with KinHEC's rotations.
        _, t_cam_ee = axyb.solve_translations(cam_from_target, se3.inverse(robot),
                                              y[:3, :3].T, x[:3, :3].T)
        arrangement = 1e3 * np.linalg.norm(ee_cam[:3, 3] + x[:3, :3] @ t_cam_ee)
        rot_gap = np.abs(ee_cam[:3, :3] - x[:3, :3]).max()
        errors = [1e3 * np.linalg.norm(t[:3, 3] - truth[:3, 3]) for t in (ee_cam, x)]
        ratios.append(errors[0] / errors[1])
        arrangement_gaps.append(arrangement)
        lines.append(f"| {sid} | {len(robot)} | {rot_gap:.1e} | {errors[0]:.3f} / {errors[1]:.3f} "
                     f"| {ratios[-1]:.3f} | {arrangement:.1e} |")
    if ratios:
        lines += ["", f"shah, every frame, {len(ratios)} sequences: T_ee_cam translation error "
                      f"ratio handeye / KinHEC median {statistics.median(ratios):.3f}, range "
                      f"{min(ratios):.3f}-{max(ratios):.3f}; handeye's translation equals KinHEC's "
                      f"step in OpenCV's arrangement to {max(arrangement_gaps):.1e} mm"]
    return lines


if __name__ == "__main__":
    main()
