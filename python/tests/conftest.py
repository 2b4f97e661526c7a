"""Shared set-up of the Python package's tests: the repository's paths, the `handeye` binary
the answers are compared with, and OpenCV's methods as Python functions."""

import importlib.util
import json
import os
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
HANDEYE = REPO / "target" / "release" / "handeye"

# Mesa's loader warns without a runtime directory; the rendered observer needs none here.
os.environ.setdefault("XDG_RUNTIME_DIR", tempfile.mkdtemp())


@pytest.fixture(scope="session")
def handeye_bin():
    """The command-line binary (built by the Rust tests or scripts/build)."""
    assert HANDEYE.is_file(), f"{HANDEYE} is missing: build it with scripts/build"
    return HANDEYE


def cli_json(binary, *args):
    """`handeye ARGS --output json`'s object."""
    done = subprocess.run([str(binary), *args, "--output", "json"], capture_output=True,
                          text=True, check=True)
    return json.loads(done.stdout)


@pytest.fixture(scope="session")
def opencv_methods():
    """examples/external/opencv.py as a module: its `calibrate(method, request)` is OpenCV's
    hand-eye methods on a protocol request."""
    path = REPO / "examples" / "external" / "opencv.py"
    spec = importlib.util.spec_from_file_location("opencv_methods", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def plain(value):
    """`value` with numpy arrays and numbers as the lists and floats JSON holds."""
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value
