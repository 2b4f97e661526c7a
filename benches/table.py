#!/usr/bin/env python3
"""Print the README's solver-speed table from criterion's results (run `cargo bench -p
handeye-benches` first). Medians, in microseconds, as criterion measured them on this machine."""
import json
import pathlib
import sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target/criterion")
METHODS = ["tsai-lenz", "shiu-ahmad", "park-martin", "horaud-dornaika", "daniilidis",
           "andreff", "shah", "li"]
SIZES = [10, 20, 50, 100]


def median_us(*parts):
    path = root.joinpath(*parts, "new", "estimates.json")
    if not path.exists():
        return None
    return json.loads(path.read_text())["median"]["point_estimate"] / 1e3


def cell(v):
    return "-" if v is None else (f"{v:.1f}" if v < 1000 else f"{v:,.0f}")


print("| method | " + " | ".join(f"N={n} all" for n in SIZES) + " | "
      + " | ".join(f"N={n} consecutive" for n in SIZES) + " |")
print("|---|" + "---:|" * (2 * len(SIZES)))
for m in METHODS:
    row = [median_us("closed-form_all", m, str(n)) for n in SIZES]
    row += [median_us("closed-form_consecutive", m, str(n)) for n in SIZES]
    print(f"| {m} | " + " | ".join(cell(v) for v in row) + " |")
print()
print("| reference rig, 13 stations, 0.3 px | median (us) |")
print("|---|---:|")
for m in ["xie-peng", "xie-peng-ls", "ml-refine"]:
    print(f"| {m} | {cell(median_us('reference-rig', m))} |")
