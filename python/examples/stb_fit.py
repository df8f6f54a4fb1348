"""Worked example of docs/python.md: fit data/hand.json to real STB hand
keypoints from numpy, and plot the per-joint errors with matplotlib.

    PYTHONPATH=build/python /usr/bin/python3 python/examples/stb_fit.py \
        ../shared/data/hand_stb/stb_test_joints_mm.txt stb_errors.png
"""

import sys

import matplotlib

matplotlib.use("Agg")  # Files only, no display needed.
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import ceres_ik  # noqa: E402


def main(stb_path, figure_path, num_frames=1500):
    hand = ceres_ik.load_skeleton("data/hand.json")
    # 63 numbers per line: 21 joints x (x, y, z) in mm, in STB's joint order,
    # which is data/hand.json's (wrist, then thumb .. little from the MCP).
    rows = np.loadtxt(stb_path, comments="#")  # (3000, 63)
    frames = rows[:num_frames].reshape(-1, 21, 3)

    # One frame: initialisation-free SDP-IK, with its certificate.
    first = ceres_ik.solve(hand, frames[0])
    print(first.brief_report)

    # The whole first sequence: SDP-IK on frame 0, warm-started tracking after.
    fit = ceres_ik.track(hand, frames)
    print(fit.brief_report)
    errors = np.linalg.norm(fit.joint_positions_mm - frames, axis=2)  # (T, 21)
    print("mean per-joint error %.2f mm, max %.2f mm" % (errors.mean(), errors.max()))

    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    left.bar(range(hand.num_joints), errors.mean(axis=0))
    left.set_xticks(range(hand.num_joints), hand.joint_names, rotation=90, fontsize=7)
    left.set_ylabel("mean error (mm)")
    left.set_title("per joint, %d STB frames" % len(frames))
    right.plot(errors.mean(axis=1), lw=0.8)
    right.set_xlabel("frame")
    right.set_ylabel("mean over joints (mm)")
    right.set_title("per frame")
    fig.tight_layout()
    fig.savefig(figure_path, dpi=100)
    return errors


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
