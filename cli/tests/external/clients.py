#!/usr/bin/env python3
"""Faulty external methods for the CLI tests, one per first argument: each reads requests as
the protocol says and misbehaves in its own way (or, for `identity`, answers correctly with
identity transforms)."""

import json
import sys
import time

IDENTITY = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
SCALED = [[2.0, 0.0, 0.0, 0.0], [0.0, 2.0, 0.0, 0.0], [0.0, 0.0, 2.0, 0.0], [0.0, 0.0, 0.0, 1.0]]


def answer(base_from_cam, flange_from_target=IDENTITY):
    sys.stdout.write(json.dumps({"base_from_cam": base_from_cam,
                                 "flange_from_target": flange_from_target}) + "\n")
    sys.stdout.flush()


def main():
    kind = sys.argv[1]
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
