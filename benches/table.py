#!/usr/bin/env python3
"""Markdown tables of the criterion medians under target/criterion (run the benches first):
solver time per method against N for each pair policy, then every other benchmark.

Usage: cargo bench -p handeye-benches && python3 benches/table.py > out/bench.md
"""

import json
import pathlib
import sys

root = pathlib.Path(__file__).resolve().parent.parent / "target" / "criterion"
rows = []
for meta in sorted(root.glob("**/new/benchmark.json")):
    info = json.loads(meta.read_text())
    median = json.loads((meta.parent / "estimates.json").read_text())["median"]["point_estimate"]
    rows.append((info["group_id"], info.get("function_id"), info.get("value_str"), median))
if not rows:
    sys.exit(f"no criterion results under {root}: run `cargo bench -p handeye-benches` first")


def duration(ns):
    """A median with its unit, three significant digits."""
    for unit, scale in (("s", 1e9), ("ms", 1e6), ("us", 1e3)):
        if ns >= scale:
            return f"{ns / scale:.3g} {unit}"
    return f"{ns:.3g} ns"


closed = [r for r in rows if r[0].startswith("closed-form/")]
for group in sorted({r[0] for r in closed}):
    sizes = sorted({int(r[2]) for r in closed if r[0] == group})
    print(f"\nSolver time per call, median, `{group}` (N stations):\n")
    print("| method | " + " | ".join(f"N = {n}" for n in sizes) + " |")
    print("|---|" + "---:|" * len(sizes))
    methods = []
    for r in closed:
        if r[0] == group and r[1] not in methods:
            methods.append(r[1])
    for m in methods:
        cells = {int(r[2]): r[3] for r in closed if r[0] == group and r[1] == m}
        print(f"| {m} | " + " | ".join(duration(cells[n]) if n in cells else "-" for n in sizes) + " |")
print("\nOther benchmarks, median:\n")
print("| benchmark | median |")
print("|---|---:|")
for group, function, value, median in rows:
    if group.startswith("closed-form/"):
        continue
    name = "/".join(x for x in (group, function, value) if x)
    print(f"| {name} | {duration(median)} |")
