#!/usr/bin/env python3
"""A protocol version 1 client that reads each request (json.loads, as any Python client must)
and answers with the identity: the protocol's round trip with no method inside, for
call_overhead.py."""

import json
import sys

IDENTITY = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]

for line in sys.stdin:
    request = json.loads(line)
    answer = {"trial": request["trial"], "base_from_cam": IDENTITY, "flange_from_target": IDENTITY}
    sys.stdout.write(json.dumps(answer) + "\n")
    sys.stdout.flush()
