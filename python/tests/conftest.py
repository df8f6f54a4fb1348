"""Shared fixtures of the Python tests (run by ctest as python_tests, or by
hand: PYTHONPATH=build/python /usr/bin/python3 -m pytest python/tests)."""

import os
import subprocess

import numpy as np
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE_DIR = os.environ.get("CERES_IK_SOURCE_DIR", os.path.dirname(os.path.dirname(HERE)))
BINARY_DIR = os.environ.get("CERES_IK_BINARY_DIR", os.path.join(SOURCE_DIR, "build"))
SHARED_DIR = os.environ.get(
    "CERES_IK_SHARED_DIR", os.path.join(os.path.dirname(SOURCE_DIR), "shared")
)

# Round-off of the ik_tool comparisons: its result file stores degrees with
# 17 significant digits, so a radian read back differs by a few ulp of the
# degree value (|angle| <= 360 deg: ~1e-13 rad); 1e-12 is the bar.
ANGLE_TOLERANCE_RAD = 1e-12


def data_path(name):
    return os.path.join(SOURCE_DIR, "data", name)


def shared_path(*parts):
    return os.path.join(SHARED_DIR, *parts)


@pytest.fixture(scope="session")
def ceres_ik():
    import ceres_ik as module

    return module


@pytest.fixture(scope="session")
def hand(ceres_ik):
    return ceres_ik.load_skeleton(data_path("hand.json"))


@pytest.fixture(scope="session")
def ik_tool():
    path = os.path.join(BINARY_DIR, "tools", "ik_tool")
    if not os.path.exists(path):
        pytest.skip("ik_tool not built at %s" % path)
    return path


def run_ik_tool(ik_tool, *args):
    """Runs ik_tool; returns its stdout, failing the test on a non-zero exit."""
    run = subprocess.run([ik_tool, *args], capture_output=True, text=True)
    assert run.returncode == 0, "ik_tool %s\n%s%s" % (" ".join(args), run.stdout, run.stderr)
    return run.stdout


def angles_from_result_json(frame):
    """Radians of one frame of ik_tool's result file (stored in degrees)."""
    return np.radians([d["angle_deg"] for d in frame["dofs"]])


def without_timings(value):
    """A result file's JSON without its wall-clock fields."""
    if isinstance(value, dict):
        return {k: without_timings(v) for k, v in value.items() if k != "timings_ms"}
    if isinstance(value, list):
        return [without_timings(v) for v in value]
    return value
