#!/usr/bin/env python3
"""Faulty external detectors for the CLI tests, one per first argument (the detector protocol,
docs/external.md): `crash` exits at its first request, `hang` never answers, `garbage` answers a
line that is not JSON, `bad-id` an id the board does not have, `twice` one id twice,
`off-image` a pixel off the image, `misaddressed` an answer to another station, `refuses` the
protocol's {"error": ...}; `record DIR` keeps each request (`DIR/requests.jsonl`) and a copy of
its image (`DIR/<n>.png`) and answers no points. Each answers with the request's address where
it answers at all."""

import json
import shutil
import sys
import time
from pathlib import Path


def main():
    kind = sys.argv[1]
    for line in sys.stdin:
        request = json.loads(line)
        address = {k: request[k] for k in ("trial", "station", "camera")}
        point = {"id": 0, "pixel": [10.0, 10.0]}
        if kind == "crash":
            sys.exit(3)
        if kind == "hang":
            time.sleep(3600)
        if kind == "record":
            folder = Path(sys.argv[2])
            folder.mkdir(parents=True, exist_ok=True)
            with open(folder / "requests.jsonl", "a") as f:
                f.write(line if line.endswith("\n") else line + "\n")
                count = sum(1 for _ in open(folder / "requests.jsonl"))
            shutil.copy(request["image"], folder / f"{count - 1}.png")
            answer = json.dumps({**address, "points": []})
        elif kind == "garbage":
            answer = "this is not JSON"
        elif kind == "bad-id":
            answer = json.dumps({**address, "points": [{"id": 100000, "pixel": [10.0, 10.0]}]})
        elif kind == "twice":
            answer = json.dumps({**address, "points": [point, point]})
        elif kind == "off-image":
            answer = json.dumps({**address, "points": [{"id": 0, "pixel": [-5.0, 10.0]}]})
        elif kind == "misaddressed":
            answer = json.dumps({**address, "station": address["station"] + 1, "points": []})
        elif kind == "refuses":
            answer = json.dumps({**address, "error": "no board here"})
        else:
            sys.exit(f"unknown kind {kind}")
        sys.stdout.write(answer + "\n")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
