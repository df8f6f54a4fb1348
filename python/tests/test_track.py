"""track(): SequenceSolver on (T, J, 3) arrays, against ik_tool --sequence."""

import json

import numpy as np
import pytest

from conftest import ANGLE_TOLERANCE_RAD, angles_from_result_json, data_path, run_ik_tool

EXACT_FIT_MM = 0.01  # ik_bench's exact fit on the hand.


@pytest.fixture(scope="module")
def motion_frames(ceres_ik, hand):
    motion = ceres_ik.smooth_random_motion(hand, num_keys=5, frames_per_key=30, seed=21)
    return motion, ceres_ik.motion_observations(hand, motion)


def test_track_fits_a_noise_free_motion(ceres_ik, hand, motion_frames):
    motion, frames = motion_frames
    calls = []
    r = ceres_ik.track(hand, frames, progress=lambda done, n, s: calls.append((done, n)))
    n = frames.shape[0]
    assert r.angles_rad.shape == (n, hand.num_dofs)
    assert r.root_translation_mm.shape == (n, 3)
    assert r.root_rotation_wxyz.shape == (n, 4)
    assert r.joint_positions_mm.shape == (n, hand.num_joints, 3)
    assert np.all(r.cost_mm < EXACT_FIT_MM)
    assert np.abs(r.joint_positions_mm - frames).max() < EXACT_FIT_MM
    assert len(r.reports) == n and r.reports[0]["method"] == "sdp_ik"
    assert r.status[0] == "certified" and set(r.status[1:]) <= {"warm_started", "certified"}
    assert r.summary["num_frames"] == n and r.summary["num_failed"] == 0
    assert sorted(calls) == [(k, n) for k in range(1, n + 1)]
    rows = r.to_csv().splitlines()
    assert len(rows) == n + 1 and rows[0].startswith("frame,status,method")
    assert r.to_motion().num_frames == n


def test_track_options_and_errors(ceres_ik, hand, motion_frames):
    _, frames = motion_frames
    r = ceres_ik.track(hand, frames[:20], sdp_every_frame=True, chunk_size=5)
    assert {rep["method"] for rep in r.reports} == {"sdp_ik"}
    assert [rep["chunk"] for rep in r.reports] == [k // 5 for k in range(20)]
    with pytest.raises(ValueError, match="'chunk_size'"):
        ceres_ik.track(hand, frames, chunk_size=-1)
    with pytest.raises(ValueError, match=r"'local\.max_iterations'"):
        ceres_ik.track(hand, frames, local={"max_iterations": 0})
    with pytest.raises(ValueError, match=r"'sdp\.sdp\.bogus'"):
        ceres_ik.track(hand, frames, sdp={"sdp": {"bogus": 1}})
    with pytest.raises(ValueError, match="shape"):
        ceres_ik.track(hand, frames[0])

    def fail(done, n, s):
        raise RuntimeError("stop at %d" % done)

    with pytest.raises(RuntimeError, match="stop at 1"):
        ceres_ik.track(hand, frames[:5], progress=fail)


def test_unobserved_frame_fails_alone(ceres_ik, hand, motion_frames):
    _, frames = motion_frames
    frames = frames[:6].copy()
    frames[2] = np.nan
    r = ceres_ik.track(hand, frames)
    assert r.status[2] == "failure" and r.reports[2]["message"]
    assert np.isnan(r.joint_positions_mm[2]).all()
    assert r.status[3] in ("certified", "not_certified")  # SDP-IK restarts.
    assert r.summary["num_failed"] == 1


def test_track_equals_ik_tool_sequence(ceres_ik, hand, ik_tool, tmp_path, motion_frames):
    _, frames = motion_frames
    noisy = frames + np.random.default_rng(3).uniform(-2, 2, frames.shape)
    path = str(tmp_path / "obs.json")
    ceres_ik.save_observations(path, hand, noisy)
    frames, weights, numbers = ceres_ik.load_observations(path, hand)
    out = str(tmp_path / "tool.json")
    run_ik_tool(ik_tool, "--skeleton=" + data_path("hand.json"), "--observations=" + path,
                "--sequence", "--chunk_frames=50", "--noprogress", "--output=" + out)
    tool = json.load(open(out))["frames"]
    # ik_tool's sequence mode sets local.max_iterations from --max_iterations
    # (200) and chunk_size from --chunk_frames.
    r = ceres_ik.track(hand, frames, weights, chunk_size=50, local={"max_iterations": 200})
    assert r.status == [t["status"] for t in tool]
    expected = np.stack([angles_from_result_json(t) for t in tool])
    assert np.abs(r.angles_rad - expected).max() <= ANGLE_TOLERANCE_RAD
    mine = json.loads(r.to_json(frame_numbers=numbers))["frames"]
    assert [m["chunk"] for m in mine] == [t["chunk"] for t in tool]
    assert [m["reseeded"] for m in mine] == [t["reseeded"] for t in tool]
