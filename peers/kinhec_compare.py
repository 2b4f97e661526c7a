"""handeye against KinHEC's own solvers on a real KinHEC smoke-tier export.

Generates the smoke tier (`kinhec generate --tier smoke`), runs KinHEC's benchmark on it, exports
every synchronous eye-to-hand sequence (`kinhec export --format csv`) and calibrates each export
with `handeye calibrate --robot --camera --truth --output json`. KinHEC's X is T_ee_target and
its Y is T_base_cam (the AX=XB solvers report X only), so the table sets handeye's T_ee_target
errors against KinHEC's X errors for the methods both have, and the ratio of the two.

Usage: python peers/kinhec_compare.py --handeye target/release/handeye --out out/peers
"""

import argparse
import csv
import os
import statistics
import subprocess

from common import handeye_json, ratio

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
        kinhec("generate", "--tier", "smoke", "--out", data, "--workers", args.workers)
    if not os.path.exists(os.path.join(bench, "results.csv")):
        kinhec("benchmark", data, "--out", bench, "--workers", args.workers, "--no-card",
               "--sync", "oracle")
    theirs = {}
    with open(os.path.join(bench, "results.csv")) as f:
        for row in csv.DictReader(f):
            if row["ok"] == "True":
                theirs[(row["sequence_id"], row["solver"])] = row
    with open(os.path.join(data, "sequences.csv")) as f:
        sequences = [
            r for r in csv.DictReader(f)
            if r["configuration"] == "eye_to_hand" and r["sync"] == "synchronous"
            and float(r["scale"]) == 1.0
        ]
    lines = [
        "| sequence | track | robot | pairs | method | rot err handeye (deg) "
        "| rot err KinHEC (deg) | trans err handeye (mm) | trans err KinHEC (mm) |",
        "|---|---|---|---:|---|---:|---:|---:|---:|",
    ]
    ratios = {m: ([], []) for m in SOLVERS}
    for seq in sequences:
        sid = seq["sequence_id"]
        folder = os.path.join(args.out, "kinhec-export", sid)
        kinhec("export", data, sid, "--format", "csv", "--out", folder)
        ours = handeye_json(
            args.handeye,
            ["--robot", os.path.join(folder, f"{sid}_robot.csv"),
             "--camera", os.path.join(folder, f"{sid}_camera.csv"),
             "--truth", os.path.join(folder, f"{sid}_groundtruth.json")]
            + [a for m in SOLVERS for a in ("--method", m)],
        )
        for result in ours["results"]:
            method = result["method"]
            row = theirs.get((sid, SOLVERS[method]))
            if result["status"] != "ok" or row is None:
                continue
            e = result["errors"]
            rot, trans = e["ee_target_rot_deg"], e["ee_target_trans_mm"]
            k_rot, k_trans = float(row["X_rot_err_deg"]), float(row["X_trans_err_mm"])
            ratios[method][0].append(rot / k_rot)
            ratios[method][1].append(trans / k_trans)
            lines.append(
                f"| {sid} | {seq['track']} | {seq['robot']} | {ours['inputs']['pairs']} "
                f"| {method} | {rot:.4f} | {k_rot:.4f} | {trans:.3f} | {k_trans:.3f} |"
            )
    lines += [
        "",
        "| method | sequences | median rot ratio handeye / KinHEC | median trans ratio |",
        "|---|---:|---:|---:|",
    ]
    for method, (rot, trans) in ratios.items():
        if rot:
            lines.append(
                f"| {method} | {len(rot)} | {statistics.median(rot):.3f} "
                f"| {statistics.median(trans):.3f} |"
            )
    table = "\n".join(lines) + "\n"
    with open(os.path.join(args.out, "kinhec.md"), "w") as f:
        f.write(table)
    print(table)


if __name__ == "__main__":
    main()
