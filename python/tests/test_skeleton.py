"""Skeletons, forward kinematics and the file readers/writers."""

import json
import os

import numpy as np
import pytest

from conftest import data_path, shared_path

# FK is a chain of rotations of offsets: bone lengths and rigid motions are
# kept to round-off of a few hundred mm (1e-9 mm is ~1e4 ulp of 100 mm).
LENGTH_TOLERANCE_MM = 1e-9


def random_pose(skeleton, rng):
    limits = skeleton.dof_limits_rad
    angles = rng.uniform(limits[:, 0], limits[:, 1])
    q = rng.normal(size=4)
    return rng.uniform(-100, 100, size=3), q / np.linalg.norm(q), angles


def rotation_wxyz(q):
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def test_load_json_names_and_limits(ceres_ik, hand):
    with open(data_path("hand.json")) as f:
        spec = json.load(f)
    assert hand.joint_names == [j["name"] for j in spec["joints"]]
    assert hand.num_joints == len(spec["joints"])
    assert len(hand.dof_names) == hand.num_dofs
    assert hand.dof_limits_rad.shape == (hand.num_dofs, 2)
    assert np.all(hand.dof_limits_rad[:, 0] <= hand.dof_limits_rad[:, 1])
    # The file's limits (degrees) in DOF order, read independently.
    expected = []
    for j in spec["joints"]:
        for d in j.get("dofs", []):
            expected.append(d["limits"] if "limits" in d else [d["lower"], d["upper"]])
    assert np.allclose(hand.dof_limits_rad, np.radians(expected), rtol=0, atol=1e-15)
    assert hand.parents[0] == -1
    assert hand.joint_index("index_tip") == hand.joint_names.index("index_tip")
    with pytest.raises(ValueError, match="unknown joint"):
        hand.joint_index("sixth_finger")


def test_forward_kinematics_keeps_bone_lengths_and_is_rigid(hand):
    rng = np.random.default_rng(1)
    zero_t, identity = np.zeros(3), np.array([1.0, 0, 0, 0])
    rest = hand.forward_kinematics(zero_t, identity, np.zeros(hand.num_dofs))
    parents = np.array(hand.parents)
    rest_bones = np.linalg.norm(rest[1:] - rest[parents[1:]], axis=1)
    for _ in range(5):
        t, q, angles = random_pose(hand, rng)
        x = hand.forward_kinematics(t, q, angles)
        assert x.shape == (hand.num_joints, 3)
        bones = np.linalg.norm(x[1:] - x[parents[1:]], axis=1)
        assert np.allclose(bones, rest_bones, rtol=0, atol=LENGTH_TOLERANCE_MM)
        # The root pose moves the whole hand rigidly: x = R x0 + t.
        x0 = hand.forward_kinematics(zero_t, identity, angles)
        assert np.allclose(x, x0 @ rotation_wxyz(q).T + t, rtol=0, atol=LENGTH_TOLERANCE_MM)
    # Batched FK equals the per-pose calls.
    poses = [random_pose(hand, rng) for _ in range(3)]
    batch = hand.forward_kinematics(*[np.array(p) for p in zip(*poses)])
    assert batch.shape == (3, hand.num_joints, 3)
    for k, p in enumerate(poses):
        assert np.array_equal(batch[k], hand.forward_kinematics(*p))


def test_forward_kinematics_rejects_bad_shapes(hand):
    with pytest.raises(ValueError, match="angles_rad"):
        hand.forward_kinematics(np.zeros(3), [1, 0, 0, 0], np.zeros(hand.num_dofs + 1))
    with pytest.raises(ValueError, match="root_rotation_wxyz"):
        hand.forward_kinematics(np.zeros(3), [1, 0, 0], np.zeros(hand.num_dofs))


def test_load_errors(ceres_ik, tmp_path):
    with pytest.raises(FileNotFoundError):
        ceres_ik.load_skeleton(str(tmp_path / "missing.json"))
    bad = tmp_path / "bad.json"
    bad.write_text('{"joints": [}')
    with pytest.raises(ValueError, match="bad.json"):
        ceres_ik.load_skeleton(str(bad))
    other = tmp_path / "hand.txt"
    other.write_text("x")
    with pytest.raises(ValueError, match="unknown skeleton file type"):
        ceres_ik.load_skeleton(str(other))


def test_bvh_export_round_trip(ceres_ik, hand, tmp_path):
    motion = ceres_ik.smooth_random_motion(hand, num_keys=3, frames_per_key=5, seed=4)
    assert motion.num_frames == 10
    path = str(tmp_path / "hand.bvh")
    ceres_ik.write_bvh(path, hand, motion)
    assert ceres_ik.format_bvh(hand, motion) == open(path).read()
    skeleton, back = ceres_ik.load_bvh(path)
    assert back.num_frames == motion.num_frames
    assert back.frame_time_s == pytest.approx(motion.frame_time_s, rel=1e-6)
    x = hand.forward_kinematics(
        motion.root_translation_mm, motion.root_rotation_wxyz, motion.angles_rad
    )
    y = skeleton.forward_kinematics(
        back.root_translation_mm, back.root_rotation_wxyz, back.angles_rad
    )
    # BVH import names End Sites "<parent>_end": compare by position order of
    # the joints both have (every hand joint has a BVH counterpart).
    index = [skeleton.joint_names.index(n) if n in skeleton.joint_names
             else skeleton.joint_names.index(hand.joint_names[hand.parents[j]] + "_end")
             for j, n in enumerate(hand.joint_names)]
    # The BVH text keeps ~6 significant digits of the angles: 1e-3 mm.
    assert np.allclose(x, y[:, index], rtol=0, atol=1e-3)


def test_motion_from_arrays_and_observations(ceres_ik, hand):
    motion = ceres_ik.smooth_random_motion(hand, num_keys=2, frames_per_key=4, seed=2)
    copy = ceres_ik.Motion(
        hand, motion.root_translation_mm, motion.root_rotation_wxyz, motion.angles_rad
    )
    frames = ceres_ik.motion_observations(hand, copy, observe="end")
    assert frames.shape == (4, hand.num_joints, 3)
    observed = ~np.isnan(frames[0, :, 0])
    assert list(np.flatnonzero(observed)) == sorted([0] + hand.end_effectors)
    x = hand.forward_kinematics(
        motion.root_translation_mm, motion.root_rotation_wxyz, motion.angles_rad
    )
    assert np.array_equal(frames[:, observed], x[:, observed])
    with pytest.raises(ValueError, match="observe"):
        ceres_ik.motion_observations(hand, copy, observe="some")


def test_observation_file_round_trip(ceres_ik, hand, tmp_path):
    positions, _ = ceres_ik.synthetic_observations(hand, seed=5, observe="end")
    frames = np.stack([positions, positions + 1.0])
    weights = np.where(np.isnan(frames[:, :, 0]), np.nan, 2.0)
    path = str(tmp_path / "obs.json")
    ceres_ik.save_observations(path, hand, frames, weights, frame_numbers=[7, 9])
    back, back_weights, numbers = ceres_ik.load_observations(path, hand)
    assert numbers == [7, 9]
    assert np.array_equal(np.isnan(back), np.isnan(frames))
    assert np.allclose(back[~np.isnan(back)], frames[~np.isnan(frames)], rtol=1e-15, atol=0)
    assert np.allclose(back_weights[~np.isnan(back_weights)], 2.0)


def test_cmu_asf_amc(ceres_ik):
    asf = shared_path("data", "cmu", "12.asf")
    amc = shared_path("data", "cmu", "02_01.amc")
    if not os.path.exists(amc):
        pytest.skip("%s absent (shared data)" % amc)
    skeleton = ceres_ik.load_skeleton(asf)
    motion = ceres_ik.load_amc(amc, skeleton)
    assert motion.num_frames == 343  # ../shared/data/README.md
    assert motion.angles_rad.shape == (343, skeleton.num_dofs)
    assert skeleton.num_dofs == 56
    limits = skeleton.dof_limits_rad
    clamped, report = ceres_ik.clamp_to_limits(skeleton, motion)
    a = clamped.angles_rad
    assert report["num_outside"] > 0
    assert np.all((a >= limits[:, 0]) & (a <= limits[:, 1]))
    # load_amc needs the ASF's own description, not a JSON copy.
    with pytest.raises(ValueError, match="asf"):
        ceres_ik.load_amc(amc, ceres_ik.load_skeleton(data_path("body.json")))


def test_urdf(ceres_ik):
    path = shared_path("data", "urdf", "panda.urdf")
    if not ceres_ik.have_urdf_support():
        pytest.skip("built without urdfdom")
    if not os.path.exists(path):
        pytest.skip("%s absent (shared data)" % path)
    with pytest.raises(ValueError, match="prismatic|mimic"):
        ceres_ik.load_skeleton(path)
    panda = ceres_ik.load_skeleton(path, skip_unsupported_joints=True)
    assert panda.num_dofs == 7 and panda.warnings
    # README: zero-pose link8 at (0.088, 0, 0.926) m.
    x = panda.forward_kinematics(np.zeros(3), [1, 0, 0, 0], np.zeros(7))
    assert np.allclose(x[panda.joint_index("panda_link8")], [88, 0, 926], atol=1e-6)
