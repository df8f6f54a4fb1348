"""ceres_ik: globally optimal inverse kinematics of tree skeletons (SDP-IK).

A thin layer over the C++ library (docs/python.md). Lengths are mm, angles
rad, quaternions (w, x, y, z); joints and DOFs are in the skeleton's order and
an unobserved joint is a NaN row.

    import numpy as np, ceres_ik
    hand = ceres_ik.load_skeleton("data/hand.json")
    result = ceres_ik.solve(hand, positions)          # positions: (J, 3)
    result.angles_rad, result.cost_mm, result.certified
    track = ceres_ik.track(hand, frames)              # frames: (T, J, 3)

Batch fitting of many files on Dask: ``python3 -m ceres_ik.batch --help``.
"""

from ._ceres_ik import _active_solves  # noqa: F401 (for the tests)
from ._ceres_ik import (  # noqa: F401
    Motion,
    SdpIkProblem,
    Skeleton,
    SolveResult,
    TrackResult,
    clamp_to_limits,
    options,
    format_bvh,
    have_urdf_support,
    load_amc,
    load_bvh,
    load_observations,
    load_skeleton,
    motion_observations,
    results_to_json,
    save_observations,
    smooth_random_motion,
    solve,
    synthetic_observations,
    track,
    write_bvh,
)

__all__ = [
    "Motion",
    "SdpIkProblem",
    "Skeleton",
    "SolveResult",
    "TrackResult",
    "clamp_to_limits",
    "options",
    "format_bvh",
    "have_urdf_support",
    "load_amc",
    "load_bvh",
    "load_observations",
    "load_skeleton",
    "motion_observations",
    "results_to_json",
    "save_observations",
    "smooth_random_motion",
    "solve",
    "synthetic_observations",
    "track",
    "write_bvh",
]
