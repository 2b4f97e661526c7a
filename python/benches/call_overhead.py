#!/usr/bin/env python3
"""What a Python method pays per trial to be called: the reference set-up's requests (analytic
observer), each handed to a method that answers the identity at once, in process (as
`handeye.run(..., methods={...})` calls it: the request as a dict with numpy arrays, the answer
read and checked) and through the protocol (an external process, `constant_client.py`: the
request written as JSON, read by `json.loads`, the answer's line read and checked), each path in
its own loop over the same requests, the loops in turn for a few rounds, in one run. Prints the
medians and their ratio.

    python python/benches/call_overhead.py [--trials N] [--rounds R]
"""

import argparse
import os
import statistics
import sys
from pathlib import Path

# numpy's OpenBLAS threads wait for work by spinning, and on a small machine they take the
# cores the measured calls run on; nothing here uses BLAS.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from handeye import _handeye  # noqa: E402

HERE = Path(__file__).resolve().parent
IDENTITY = np.eye(4)


def constant(request):
    return {"base_from_cam": IDENTITY, "flange_from_target": IDENTITY}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    client = [sys.executable, str(HERE / "constant_client.py")]
    timings, stations = _handeye.call_overhead(constant, client, (args.trials, args.rounds))
    built, mine, converted, theirs = (statistics.median(t) for t in timings)
    print(f"reference set-up: {args.trials} requests of {stations} stations, {args.rounds} rounds")
    print(f"median request built (board poses; either way):  {built * 1e6:8.1f} us")
    print(f"median call in process:                          {mine * 1e6:8.1f} us")
    print(f"  of which the request made Python objects:      {converted * 1e6:8.1f} us")
    print(f"median round trip through the protocol:          {theirs * 1e6:8.1f} us")
    print(f"protocol / in process:                           {theirs / mine:8.1f}x")


if __name__ == "__main__":
    main()
