"""Ctrl-C during `handeye.run` and `handeye.sweep`: the run stops after the trials (the sweep
after the cell) under way and raises KeyboardInterrupt, as a notebook's interrupt button or a
terminal's Ctrl-C expects; the interrupted sweep resumes."""

import json
import signal
import subprocess
import sys
import time

from conftest import REPO

# A child started in the background inherits SIGINT ignored (a shell does that to background
# jobs, and CI runs so); an interactive session has Python's own handler, which each child
# installs first.
CHILD = r"""
import signal, sys, time
signal.signal(signal.SIGINT, signal.default_int_handler)
import handeye
started = time.monotonic()
print("started", flush=True)
try:
    handeye.run({"name": "long", "trials": 100000, "observer": "analytic"},
                methods={"slow": lambda request: time.sleep(0.01) or {"error": "slow"}})
    print("finished", flush=True)
except KeyboardInterrupt:
    print(f"interrupted {time.monotonic() - started:.2f}", flush=True)
"""


SWEEP_CHILD = r"""
import signal, sys, time
signal.signal(signal.SIGINT, signal.default_int_handler)
import handeye
slow = lambda request: time.sleep(0.02) or {"error": "slow"}
print("started", flush=True)
try:
    handeye.sweep(sys.argv[1], out=sys.argv[2], methods={"slow": slow}, resume=len(sys.argv) > 3)
    print("finished", flush=True)
except KeyboardInterrupt:
    print("interrupted", flush=True)
"""


def interrupted(args, after_s):
    """Runs a child Python on `args`, sends it SIGINT `after_s` seconds after it starts, and
    returns its output and how long it took to stop."""
    child = subprocess.Popen([sys.executable, "-c", *args], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "started"
        time.sleep(after_s)
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        out, _ = child.communicate(timeout=120)
        return out, time.monotonic() - sent
    finally:
        # No child outlives the test, whatever it did.
        child.kill()
        child.wait()


def test_ctrl_c_stops_a_long_run_with_keyboard_interrupt():
    out, stopped_s = interrupted([CHILD], 2.0)
    assert out.startswith("interrupted"), out
    # 100000 trials at 10 ms each would take minutes; the run stops within a chunk of trials.
    assert stopped_s < 10, stopped_s
    print(f"run stopped {stopped_s:.2f} s after SIGINT")


def test_ctrl_c_stops_a_sweep_after_its_cell_and_it_resumes(tmp_path):
    sweep = tmp_path / "long.toml"
    base = REPO / "scenarios" / "studies" / "reference-analytic.toml"
    sweep.write_text(f'name = "long"\nscenario = "{base}"\ntrials = 20\n\n[[axis]]\n'
                     'key = "analytic.pixel_sigma_px"\n'
                     f'values = [{", ".join(str(0.1 + 0.01 * k) for k in range(30))}]\n')
    out_dir = tmp_path / "out"
    out, stopped_s = interrupted([SWEEP_CHILD, str(sweep), str(out_dir)], 2.0)
    assert out.strip().endswith("interrupted"), out
    assert stopped_s < 20, stopped_s
    journal = out_dir / "long" / "cells.jsonl"
    done = len(journal.read_text().splitlines())
    assert 0 < done < 30, done
    print(f"sweep stopped {stopped_s:.2f} s after SIGINT with {done} of 30 cells journaled")
    # resume=True finishes the cells it left.
    finished = subprocess.run([sys.executable, "-c", SWEEP_CHILD, str(sweep), str(out_dir), "r"],
                              capture_output=True, text=True, timeout=600)
    assert finished.stdout.strip().endswith("finished"), finished.stderr
    cells = [json.loads(line)["cell"] for line in journal.read_text().splitlines()]
    assert sorted(cells) == list(range(30))
