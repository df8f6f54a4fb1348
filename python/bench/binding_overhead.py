"""Binding overhead of ceres_ik.solve() and ceres_ik.track() against the C++
tool ik_bench on the same inputs (issue 20, "Done when"; docs/python.md).

    PYTHONPATH=build/python /usr/bin/python3 python/bench/binding_overhead.py \
        --ik_bench=build/tools/ik_bench --rounds=5

solve: the 100 noise-free hand poses with every joint observed that
``ik_bench --skeletons=hand --observe=all --noise=0 --seed=1`` draws (pose p
from Random(1000003 + p)), each timed around the Python call (wall, with the
array conversions, a fresh SdpIkProblem, the result's arrays) and, as
ik_bench reuses one SdpIkProblem without warm start, also through
ceres_ik.SdpIkProblem(warm_start=False); and against the same Solve called
from C++ in this process, alternating pose by pose. ik_bench's figure is the median of
the library's own total_ms. track: the 2000-frame smooth hand motion of
``ik_bench --tracking_frames=2000`` (21 keys, Random(7919 seed + 17)), one
chunk, reseed at the hand's 0.01 mm; the Python rate is frames over the wall
time of the whole track() call, ik_bench's the tracked frames over their solve
time. Rounds alternate Python and ik_bench so both see the same machine load.
"""

import argparse
import re
import statistics
import subprocess
import time

import numpy as np

import ceres_ik


def solve_round(hand, frames):
    wall, inside, reuse_wall = [], [], []
    for positions in frames:
        start = time.perf_counter()
        r = ceres_ik.solve(hand, positions)
        wall.append((time.perf_counter() - start) * 1e3)
        inside.append(r.timings_ms["total"])
        assert r.certified
    problem = ceres_ik.SdpIkProblem(hand, warm_start=False)
    for positions in frames:
        start = time.perf_counter()
        problem.solve(positions)
        reuse_wall.append((time.perf_counter() - start) * 1e3)
    return statistics.median(wall), statistics.median(inside), statistics.median(reuse_wall)


def interleaved_solve_round(hand, frames):
    """Per pose: solve() from Python, then the same Solve from C++ in this
    process (ceres_ik._ceres_ik._CppSolveBench: ik_bench's pattern, timed
    around Solve only). Same process, same load, alternating call by call."""
    from ceres_ik import _ceres_ik

    bench = _ceres_ik._CppSolveBench(hand)
    py, cpp = [], []
    for positions in frames:
        start = time.perf_counter()
        ceres_ik.solve(hand, positions)
        py.append((time.perf_counter() - start) * 1e3)
        cpp.append(bench.solve_ms(positions))
    return statistics.median(py), statistics.median(cpp)


def interleaved_track_round(hand, frames, options):
    from ceres_ik import _ceres_ik

    start = time.perf_counter()
    ceres_ik.track(hand, frames, **options)
    py = time.perf_counter() - start
    cpp = _ceres_ik._cpp_track_seconds(hand, frames, **options)
    return frames.shape[0] / py, frames.shape[0] / cpp


def track_round(hand, frames):
    start = time.perf_counter()
    r = ceres_ik.track(hand, frames, chunk_size=0, exact_fit_tolerance_mm=0.01,
                       reseed_absolute_mm=0.01)
    wall = time.perf_counter() - start
    assert r.summary["num_exact"] == frames.shape[0], r.brief_report
    return frames.shape[0] / wall, r.summary["tracking_frames_per_second"]


def thread_pool_round(hand, frames, threads):
    """Wall time of solve() over `frames` on a pool of `threads` threads."""
    from concurrent.futures import ThreadPoolExecutor

    start = time.perf_counter()
    with ThreadPoolExecutor(threads) as pool:
        list(pool.map(lambda p: ceres_ik.solve(hand, p), frames))
    return time.perf_counter() - start


def ik_bench_round(path, tracking):
    args = [path, "--data_dir=" + DATA, "--skeletons=hand", "--observe=all", "--noise=0",
            "--methods=sdp_ik", "--seed=1"]
    if tracking:
        args += ["--poses=1", "--tracking_frames=2000", "--tracking_runs=1"]
    else:
        args += ["--poses=100"]
    out = subprocess.run(args, capture_output=True, text=True, check=True).stdout
    if tracking:
        return float(re.search(r"Tracking \S+: \d+ frames, (\d+) tracked frames/s", out).group(1))
    return float(re.search(r"SDP-IK: median total ([0-9.]+) ms", out).group(1))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--ik_bench", default="build/tools/ik_bench")
    p.add_argument("--data", default="data")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--pool_rounds", type=int, default=3,
                   help="rounds of the thread-pool scaling check (1 vs 2 threads)")
    args = p.parse_args()
    global DATA
    DATA = args.data
    hand = ceres_ik.load_skeleton(args.data + "/hand.json")
    frames = np.stack(
        [ceres_ik.synthetic_observations(hand, 1000003 + k, "all", 0.0)[0] for k in range(100)]
    )
    motion = ceres_ik.smooth_random_motion(hand, 21, 100, seed=7919 * 1 + 17)
    sequence = ceres_ik.motion_observations(hand, motion, "all", 0.0, seed=1)
    solve_round(hand, frames[:10])  # Warm-up (page faults, first-use costs).

    rows = []
    for k in range(args.rounds):
        py_wall, py_inside, py_reuse = solve_round(hand, frames)
        cpp = ik_bench_round(args.ik_bench, tracking=False)
        py_rate, py_inside_rate = track_round(hand, sequence)
        cpp_rate = ik_bench_round(args.ik_bench, tracking=True)
        rows.append((py_wall, py_reuse, py_inside, cpp, py_rate, py_inside_rate, cpp_rate))
        print("round %d: solve median ms: python %.3f (SdpIkProblem reused %.3f, library "
              "total_ms %.3f), ik_bench %.3f | track frames/s: python %.0f (library %.0f), "
              "ik_bench %.0f" % ((k,) + rows[-1]), flush=True)
    # Same process, alternating call by call (the load moves less between
    # two calls than between two processes).
    track_options = dict(chunk_size=0, exact_fit_tolerance_mm=0.01, reseed_absolute_mm=0.01)
    inter = []
    for k in range(args.rounds):
        s_py, s_cpp = interleaved_solve_round(hand, frames)
        t_py, t_cpp = interleaved_track_round(hand, sequence, track_options)
        inter.append((s_py, s_cpp, t_py, t_cpp))
        print("interleaved round %d: solve median ms python %.3f, C++ %.3f (%.3f) | track "
              "frames/s python %.0f, C++ %.0f (%.3f)"
              % (k, s_py, s_cpp, s_py / s_cpp, t_py, t_cpp, t_py / t_cpp), flush=True)
    im = [statistics.median(c) for c in zip(*inter)]
    print("interleaved, median of %d rounds: solve python %.3f ms, C++ %.3f ms (python/C++ "
          "%.3f); track python %.0f frames/s, C++ %.0f (python/C++ rate %.3f)"
          % (args.rounds, im[0], im[1], im[0] / im[1], im[2], im[3], im[2] / im[3]))
    m = [statistics.median(c) for c in zip(*rows)]
    print("median of %d rounds: solve python %.3f ms, reused %.3f ms, library %.3f ms, "
          "ik_bench %.3f ms: python/ik_bench %.3f, reused/ik_bench %.3f" %
          (args.rounds, m[0], m[1], m[2], m[3], m[0] / m[3], m[1] / m[3]))
    print("track python %.0f frames/s (library %.0f), ik_bench %.0f: python/ik_bench rate %.3f"
          % (m[4], m[5], m[6], m[4] / m[6]))
    # Thread pool: 100 noisy hand poses (end observed, 10 mm), 1 vs 2 threads.
    noisy = [ceres_ik.synthetic_observations(hand, 5000 + k, "end", 10.0)[0] for k in range(100)]
    for k in range(args.pool_rounds):
        one = thread_pool_round(hand, noisy, 1)
        two = thread_pool_round(hand, noisy, 2)
        print("thread pool round %d: 1 thread %.2f s, 2 threads %.2f s: speed-up %.2f"
              % (k, one, two, one / two), flush=True)


if __name__ == "__main__":
    main()
