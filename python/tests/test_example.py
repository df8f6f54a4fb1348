"""The worked example of docs/python.md runs (on the first 200 STB frames)."""

import os
import sys

import numpy as np
import pytest

from conftest import SOURCE_DIR, shared_path

pytest.importorskip("matplotlib", reason="python3-matplotlib not installed")


def test_stb_example(tmp_path, monkeypatch):
    stb = shared_path("data", "hand_stb", "stb_test_joints_mm.txt")
    if not os.path.exists(stb):
        pytest.skip("%s absent (shared data)" % stb)
    sys.path.insert(0, os.path.join(SOURCE_DIR, "python", "examples"))
    import stb_fit

    monkeypatch.chdir(SOURCE_DIR)
    figure = str(tmp_path / "errors.png")
    errors = stb_fit.main(stb, figure, num_frames=200)
    assert errors.shape == (200, 21)
    # Real keypoints, uncalibrated skeleton: a few mm, far below a bone.
    assert 1.0 < errors.mean() < 20.0 and np.isfinite(errors).all()
    assert os.path.getsize(figure) > 10000
