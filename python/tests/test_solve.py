"""solve(), SdpIkProblem and their options, against ik_tool on the same input."""

import json
import threading
import time

import numpy as np
import pytest

from conftest import (
    ANGLE_TOLERANCE_RAD,
    angles_from_result_json,
    data_path,
    run_ik_tool,
    without_timings,
)

# Noise-free SDP-IK fits are exact to round-off of the refinement (the
# library's tests use 1e-6 mm as well).
EXACT_FIT_MM = 1e-6


def test_noise_free_fit_is_certified_and_exact(ceres_ik, hand):
    positions, truth = ceres_ik.synthetic_observations(hand, seed=3)
    r = ceres_ik.solve(hand, positions)
    assert r.status == "certified_global_optimum" and r.certified
    assert r.cost_mm < EXACT_FIT_MM
    assert r.lower_bound_mm2 >= 0.0 and r.lower_bound_mm2 <= r.objective_f_mm2 + 1e-12
    assert r.angles_rad.shape == (hand.num_dofs,)
    assert r.root_translation_mm.shape == (3,)
    assert np.linalg.norm(r.root_rotation_wxyz) == pytest.approx(1.0, abs=1e-12)
    assert np.abs(r.joint_positions_mm - positions).max() < EXACT_FIT_MM
    x = hand.forward_kinematics(r.root_translation_mm, r.root_rotation_wxyz, r.angles_rad)
    assert np.array_equal(x, r.joint_positions_mm)
    assert set(r.timings_ms) == {"relaxation", "sdp", "rounding", "refinement", "total"}
    assert r.details["gap_mm2"] <= r.details["gap_tolerance_mm2"]
    limits = hand.dof_limits_rad
    assert np.all((r.angles_rad >= limits[:, 0]) & (r.angles_rad <= limits[:, 1]))


def test_nan_rows_are_unobserved(ceres_ik, hand):
    positions, _ = ceres_ik.synthetic_observations(hand, seed=8, observe="end")
    observed = ~np.isnan(positions[:, 0])
    assert 0 < observed.sum() < hand.num_joints
    r = ceres_ik.solve(hand, positions)
    assert r.cost_mm < 1e-3
    assert np.abs(r.joint_positions_mm[observed] - positions[observed]).max() < 1e-3
    assert not np.isnan(r.joint_positions_mm).any()
    # The result file lists observed_mm only for the observed joints.
    joints = json.loads(r.to_json())["joints"]
    assert [("observed_mm" in j) for j in joints] == list(observed)


def test_weights(ceres_ik, hand):
    positions, _ = ceres_ik.synthetic_observations(hand, seed=2, noise_mm=10.0)
    weights = np.ones(hand.num_joints)
    weights[hand.joint_index("index_tip")] = 1000.0
    plain = ceres_ik.solve(hand, positions)
    weighted = ceres_ik.solve(hand, positions, weights)
    tip = hand.joint_index("index_tip")
    err = lambda r: np.linalg.norm(r.joint_positions_mm[tip] - positions[tip])
    assert err(weighted) < err(plain)
    with pytest.raises(ValueError, match="weight"):
        ceres_ik.solve(hand, positions, -weights)


def test_bad_positions(ceres_ik, hand):
    positions, _ = ceres_ik.synthetic_observations(hand, seed=1)
    with pytest.raises(ValueError, match="shape"):
        ceres_ik.solve(hand, positions[:-1])
    partial = positions.copy()
    partial[4, 1] = np.nan
    with pytest.raises(ValueError, match="thumb_tip"):
        ceres_ik.solve(hand, partial)
    with pytest.raises(ValueError, match="invalid observations"):
        ceres_ik.solve(hand, np.full_like(positions, np.nan))
    infinite = positions.copy()
    infinite[2, 0] = np.inf
    with pytest.raises(ValueError, match="invalid observations"):
        ceres_ik.solve(hand, infinite)
    with pytest.raises(ValueError, match="method"):
        ceres_ik.solve(hand, positions, method="csdp")


@pytest.mark.parametrize(
    "options, name",
    [
        ({"no_such_option": 1}, "no_such_option"),
        ({"sdp": {"no_such_option": 1}}, "sdp.no_such_option"),
        ({"limit_weight": -1.0}, "limit_weight"),
        ({"limit_weight": "heavy"}, "limit_weight"),
        ({"fallback_random_starts": 2.5}, "fallback_random_starts"),
        ({"warm_start": 1}, "warm_start"),
        ({"early_stop_iterations": [8, 4]}, "early_stop_iterations"),
        ({"relaxation": {"rotation_cuts": "some"}}, "relaxation.rotation_cuts"),
        ({"relaxation": 3}, "relaxation"),
        ({"sdp": {"max_time_seconds": -1.0}}, "sdp.max_time_seconds"),
        ({"gap_tolerance_relative": float("nan")}, "gap_tolerance_relative"),
    ],
)
def test_bad_sdp_ik_option_names_it(ceres_ik, hand, options, name):
    positions, _ = ceres_ik.synthetic_observations(hand, seed=1)
    with pytest.raises(ValueError, match="'%s'" % name.replace(".", r"\.")):
        ceres_ik.solve(hand, positions, **options)


@pytest.mark.parametrize(
    "options, name",
    [
        ({"method": "lm"}, "method"),  # The minimiser is local_method.
        ({"local_method": "newton"}, "local_method"),
        ({"num_starts": 0}, "num_starts"),
        ({"max_iterations": -3}, "max_iterations"),
    ],
)
def test_bad_local_option_names_it(ceres_ik, hand, options, name):
    positions, _ = ceres_ik.synthetic_observations(hand, seed=1)
    kwargs = dict(options)
    if "method" in kwargs:  # Passed as a local option, it is solve()'s own.
        with pytest.raises(ValueError, match="method"):
            ceres_ik.solve(hand, positions, method="lm")
        return
    with pytest.raises(ValueError, match="'%s'" % name):
        ceres_ik.solve(hand, positions, method="local", **kwargs)


def test_options_are_applied(ceres_ik, hand):
    resolved = ceres_ik.options("sdp_ik", limit_weight=7.0, sdp={"max_iterations": 12},
                                early_stop_iterations=None)
    assert resolved["limit_weight"] == 7.0
    assert resolved["sdp"]["max_iterations"] == 12
    assert resolved["early_stop_iterations"] == []
    defaults = ceres_ik.options("sdp_ik")
    assert defaults["limit_weight"] == 100.0 and defaults["early_stop_iterations"]
    # An option changes the solve: with no early stop and 2 SDP iterations
    # the SDP cannot converge.
    positions, _ = ceres_ik.synthetic_observations(hand, seed=3)
    r = ceres_ik.solve(hand, positions, early_stop_iterations=[], sdp={"max_iterations": 2})
    assert r.details["sdp_converged"] is False
    assert r.details["sdp_early_stop_iterations"] == -1
    # A line-search minimiser takes no bounds: it needs the eq. (16) penalty
    # (hard_limits=False, ik_tool's --limits=penalty).
    local = ceres_ik.options("local", num_starts=4, local_method="lbfgs", hard_limits=False)
    assert local["num_starts"] == 4 and local["local_method"] == "lbfgs"
    assert local["hard_limits"] is False
    # The whole set is checked: the order of the keywords does not matter.
    assert ceres_ik.options("local", hard_limits=False, local_method="lbfgs", num_starts=4) == local
    with pytest.raises(ValueError, match="hard_limits"):
        ceres_ik.options("local", local_method="lbfgs")
    r = ceres_ik.solve(hand, positions, method="local", num_starts=4)
    assert r.details["num_starts"] == 4 and r.status in ("converged", "no_convergence")


def synthetic_file(ceres_ik, hand, tmp_path, seeds, observe, noise_mm):
    frames = np.stack(
        [ceres_ik.synthetic_observations(hand, s, observe, noise_mm)[0] for s in seeds]
    )
    path = str(tmp_path / "obs.json")
    ceres_ik.save_observations(path, hand, frames)
    # The file stores 17 digits: read it back so both sides fit the same
    # numbers.
    frames, weights, _ = ceres_ik.load_observations(path, hand)
    return path, frames, weights


# Noisy fits with every joint observed run the SDP to convergence, where its
# wall-clock limit (1 s) would make the result depend on the machine's load:
# both sides then cap the SDP's iterations instead.
DETERMINISTIC_SDP_FLAGS = ["--sdp_max_time_s=1000", "--sdp_max_iterations=150"]
DETERMINISTIC_SDP = {"sdp": {"max_time_seconds": 1000.0, "max_iterations": 150}}


@pytest.mark.parametrize(
    "observe, noise_mm, capped", [("all", 0.0, False), ("end", 0.0, False), ("all", 10.0, True)]
)
def test_sdp_ik_equals_ik_tool(ceres_ik, hand, ik_tool, tmp_path, observe, noise_mm, capped):
    path, frames, _ = synthetic_file(ceres_ik, hand, tmp_path, [11], observe, noise_mm)
    out = str(tmp_path / "tool.json")
    run_ik_tool(ik_tool, "--skeleton=" + data_path("hand.json"), "--observations=" + path,
                "--output=" + out, *(DETERMINISTIC_SDP_FLAGS if capped else []))
    tool = json.load(open(out))
    r = ceres_ik.solve(hand, frames[0], **(DETERMINISTIC_SDP if capped else {}))
    assert r.status == tool["status"]
    assert np.abs(r.angles_rad - angles_from_result_json(tool)).max() <= ANGLE_TOLERANCE_RAD
    assert r.cost_mm == pytest.approx(tool["cost_mm"], rel=1e-12, abs=1e-15)
    mine = json.loads(r.to_json())
    assert without_timings(mine) == without_timings(tool)


def test_sdp_ik_problem_equals_ik_tool_on_a_multi_frame_file(ceres_ik, hand, ik_tool, tmp_path):
    # ik_tool solves a file's frames with one SdpIkProblem (SDP warm start
    # from frame to frame); ceres_ik.SdpIkProblem does the same.
    path, frames, weights = synthetic_file(ceres_ik, hand, tmp_path, [1, 2, 3], "end", 5.0)
    out = str(tmp_path / "tool.json")
    run_ik_tool(ik_tool, "--skeleton=" + data_path("hand.json"), "--observations=" + path,
                "--output=" + out)
    tool = json.load(open(out))
    problem = ceres_ik.SdpIkProblem(hand)
    results = [problem.solve(frames[f], weights[f]) for f in range(3)]
    for r, t in zip(results, tool["frames"]):
        assert r.status == t["status"]
        assert np.abs(r.angles_rad - angles_from_result_json(t)).max() <= ANGLE_TOLERANCE_RAD
    mine = json.loads(ceres_ik.results_to_json(hand, results, frame_numbers=[0, 1, 2]))
    assert without_timings(mine) == without_timings(tool)


def test_local_equals_ik_tool(ceres_ik, hand, ik_tool, tmp_path):
    path, frames, _ = synthetic_file(ceres_ik, hand, tmp_path, [4], "end", 0.0)
    out = str(tmp_path / "tool.json")
    run_ik_tool(ik_tool, "--skeleton=" + data_path("hand.json"), "--observations=" + path,
                "--method=local", "--num_starts=5", "--seed=3", "--output=" + out)
    tool = json.load(open(out))
    r = ceres_ik.solve(hand, frames[0], method="local", num_starts=5, seed=3)
    assert r.status == tool["status"]
    assert np.abs(r.angles_rad - angles_from_result_json(tool)).max() <= ANGLE_TOLERANCE_RAD
    assert without_timings(json.loads(r.to_json())) == without_timings(tool)


def test_solves_release_the_gil(ceres_ik, hand):
    # _active_solves() counts solves running with the GIL released; the main
    # thread can only see it non-zero while another thread is inside one if
    # that thread really let go of the GIL.
    motion = ceres_ik.smooth_random_motion(hand, num_keys=6, frames_per_key=40, seed=9)
    frames = ceres_ik.motion_observations(hand, motion)
    seen = []
    worker = threading.Thread(
        target=lambda: ceres_ik.track(hand, frames, sdp_every_frame=True)
    )
    assert ceres_ik._active_solves() == 0
    worker.start()
    while worker.is_alive() and not seen:
        if ceres_ik._active_solves() > 0:
            seen.append(True)
        time.sleep(0.0005)
    worker.join()
    assert seen, "never saw a solve running without the GIL"
    assert ceres_ik._active_solves() == 0


def test_solve_does_not_depend_on_earlier_calls(ceres_ik, hand):
    # solve() reuses its thread's SdpIkProblem for the same skeleton and
    # options (warm start reset): the result must equal a fresh
    # SdpIkProblem's bit for bit, after calls on other joints and options.
    # Noise-free: the SDP stops early, far from its wall-clock limit, so two
    # solves of the same input are comparable bit for bit.
    a, _ = ceres_ik.synthetic_observations(hand, seed=31)
    b, _ = ceres_ik.synthetic_observations(hand, seed=32, observe="end")
    c, _ = ceres_ik.synthetic_observations(hand, seed=33)
    for positions in (a, b, a, c, c):
        fresh = ceres_ik.SdpIkProblem(hand).solve(positions)
        reused = ceres_ik.solve(hand, positions)
        assert np.array_equal(reused.angles_rad, fresh.angles_rad)
        assert np.array_equal(reused.root_rotation_wxyz, fresh.root_rotation_wxyz)
        assert reused.status == fresh.status
        assert reused.lower_bound_mm2 == fresh.lower_bound_mm2
    capped = ceres_ik.solve(hand, c, early_stop_iterations=[], **DETERMINISTIC_SDP)
    fresh = ceres_ik.SdpIkProblem(hand, early_stop_iterations=[], **DETERMINISTIC_SDP).solve(c)
    assert capped.details["sdp_early_stop_iterations"] == -1
    assert np.array_equal(capped.angles_rad, fresh.angles_rad)
    assert capped.details == fresh.details
