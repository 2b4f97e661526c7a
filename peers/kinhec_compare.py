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
KinHEC's X errors for Shah, the closed form both implement, and the AX=XB methods.

Usage: python peers/kinhec_compare.py --handeye target/release/handeye --out out/peers
"""

import argparse
import csv
import os
import statistics
import subprocess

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
            if row is None or r["status"] != "ok":
                continue
            rot, trans = r["errors"]["flange_cam_rot_deg"], r["errors"]["flange_cam_trans_mm"]
            k_rot, k_trans = float(row["X_rot_err_deg"]), float(row["X_trans_err_mm"])
            same = int(row["n_motions"]) >= pairs - 1 or r["method"] in ("shah", "li")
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
        "| method | eye-in-hand sequences (same frames) | largest ratio (rot or trans) |",
        "|---|---:|---:|",
    ]
    lines += [f"| {m} | {n} | {w:.3f} |" for m, (n, w) in worst.items() if n]
    return lines


if __name__ == "__main__":
    main()
