#!/usr/bin/env python3
"""Faulty and hostile external methods for the CLI tests, one per first argument: each reads
requests as the protocol says (or does not) and misbehaves in its own way; `identity` answers
correctly formed identity transforms; `stated-covariance` adds a covariance to its answers (1 mrad
and 1 mm per axis), `bad-covariance` an asymmetric one. The hostile ones answer, when they answer, with
examples/external/minimal.py's Park-Martin, so each answer can be held against handeye's
`park-martin` in the same trial. Each writes `pgid N` to stderr when it starts, so a test can
check that its process group is gone after the run."""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "examples" / "external"))
from minimal import calibrate  # noqa: E402  (after the path is set)

IDENTITY = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
SCALED = [[2.0, 0.0, 0.0, 0.0], [0.0, 2.0, 0.0, 0.0], [0.0, 0.0, 2.0, 0.0], [0.0, 0.0, 0.0, 1.0]]


def answer(base_from_cam, flange_from_target=IDENTITY):
    sys.stdout.write(json.dumps({"base_from_cam": base_from_cam,
                                 "flange_from_target": flange_from_target}) + "\n")
    sys.stdout.flush()


def inverse(m):
    """The inverse of a 4x4 rigid transform."""
    r = [[m[j][i] for j in range(3)] for i in range(3)]
    t = [-sum(r[i][k] * m[k][3] for k in range(3)) for i in range(3)]
    return [r[0] + [t[0]], r[1] + [t[1]], r[2] + [t[2]], [0.0, 0.0, 0.0, 1.0]]


def write(response):
    sys.stdout.write(json.dumps(response) + "\n")
    sys.stdout.flush()


def linger():
    """A child that keeps this process's stdin, stdout and stderr open for an hour."""
    subprocess.Popen([sys.executable, "-c", "import time; time.sleep(3600)"], close_fds=False)


def hostile(kind):
    if kind == "never-reads":
        time.sleep(3600)
    if kind in ("child-holds-pipes", "exits-child-holds-pipes"):
        linger()
    for line in sys.stdin:
        request = json.loads(line)
        trial = request["trial"]
        if kind == "exits-child-holds-pipes" and trial % 2 == 1:
            os._exit(4)
        if kind == "alternate-error" and trial % 2 == 0:
            write({"error": f"trial {trial}: this client solves odd trials only"})
            continue
        response = calibrate(request)
        if kind == "stated-covariance":
            # An isotropic 1-sigma of 1 mrad and 1 mm per axis on every block.
            response["covariance"] = [[1e-6 if i == j else 0.0 for j in range(12)]
                                      for i in range(12)]
        if kind == "bad-covariance":
            response["covariance"] = [[1e-6 if i == j else (1e-7 if i < j else 0.0)
                                       for j in range(12)] for i in range(12)]
        if kind == "inverted":
            response["base_from_cam"] = inverse(response["base_from_cam"])
        if kind == "wrong-trial":
            response["trial"] = trial + 1
        write(response)
        if kind == "extra-line":
            # A debug print that happens to be JSON, and a second answer to the same trial
            # (named, as the protocol recommends): scored on the next trial, it would be far off.
            write({"debug": f"trial {trial} done"})
            write({"trial": trial, "base_from_cam": IDENTITY, "flange_from_target": IDENTITY})


HOSTILE = ("never-reads", "child-holds-pipes", "exits-child-holds-pipes", "extra-line",
           "alternate-error", "inverted", "wrong-trial", "correct", "stated-covariance",
           "bad-covariance")


def main():
    kind = sys.argv[1]
    sys.stderr.write(f"pgid {os.getpgrp()} started\n")
    sys.stderr.flush()
    if kind in HOSTILE:
        hostile(kind)
        return
    if kind == "slow-start":
        time.sleep(0.5)
    for line in sys.stdin:
        request = json.loads(line)
        assert request["protocol"] == 1
        if kind == "crash":
            sys.exit(3)
        elif kind == "hang":
            time.sleep(3600)
        elif kind == "garbage":
            print("this is not JSON", flush=True)
        elif kind == "nan":
            sys.stdout.write('{"base_from_cam": [[NaN, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], '
                             '[0, 0, 0, 1]], "flange_from_target": ' + json.dumps(IDENTITY)
                             + "}\n")
            sys.stdout.flush()
        elif kind == "scaled":
            answer(SCALED)
        elif kind == "missing-key":
            print(json.dumps({"base_from_cam": IDENTITY}), flush=True)
        elif kind == "stderr":
            sys.stderr.write("x" * 200_000 + "\n")
            sys.stderr.flush()
            answer(IDENTITY)
        else:  # identity, slow-start
            answer(IDENTITY)


if __name__ == "__main__":
    main()
