"""Batch fitting of many motion or observation files on Dask.

    python3 -m ceres_ik.batch --skeleton=S --out=DIR INPUTS...

Each input is one task and gives ``DIR/<input name>.json`` (the input's file
name without its extension) in ik_tool's result format (docs/ik_tool.md):

* ``M.amc`` (needs an ASF skeleton) and ``M.bvh`` (skeleton from the file):
  the recorded motion's FK positions become the observations (``--observe``,
  ``--noise_mm``, ``--synthetic_seed``) and the frames are solved as a
  sequence, as ``ik_tool --motion=M [--skeleton=S.asf] --output=F``;
* ``O.json`` (an observation file): every frame by SDP-IK with one
  SdpIkProblem warm-starting from frame to frame, as ``ik_tool
  --skeleton=S --observations=O.json --output=F``, or as a sequence with
  ``--sequence``.

With ``--split_chunks`` a motion longer than the track option ``chunk_size``
(256 frames) is one task per chunk, joined into its one output: the chunks of
SequenceSolver share nothing, so the results are the same, and a few long
motions spread over more workers.

An input may name its own skeleton as ``INPUT@SKELETON`` (e.g. CMU motions of
several subjects: ``02_01.amc@12.asf``); ``--skeleton`` is the default.

The work runs on a ``distributed.LocalCluster`` (one single-threaded worker
process per core, ``--workers``) or on an existing cluster
(``--scheduler=ADDRESS``; the output folder must then be shared). Progress is
printed per finished input. Outputs are written to a temporary file in DIR and
renamed, so a killed worker never leaves a half file; a rerun skips inputs
whose output exists; failed inputs are listed with their error and make the
exit status 1.
"""

import argparse
import functools
import json
import os
import sys
import tempfile
import time

# Inputs by extension.
MOTION_EXTENSIONS = (".amc", ".bvh")
OBSERVATION_EXTENSIONS = (".json",)
TEMP_PREFIX = ".ceres_ik_batch-"
# ik_tool's sequence mode sets the tracking solve's iteration limit from its
# --max_iterations (200, SequenceSolver's own default is 50): the batch does
# the same, so its outputs are ik_tool's. --track_options override it.
IK_TOOL_TRACK_OPTIONS = {"local": {"max_iterations": 200}}


def merged(base, override):
    """`base` with `override`'s entries, nested dicts merged."""
    out = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merged(out[key], value)
        else:
            out[key] = value
    return out


class InputError(ValueError):
    """An input the batch cannot process (bad name, missing skeleton)."""


def output_name(path):
    """The output file name of an input: its base name without extension."""
    return os.path.splitext(os.path.basename(path))[0] + ".json"


def parse_input(text, default_skeleton):
    """(input path, skeleton path or None) of an INPUT[@SKELETON] argument."""
    path, skeleton = text, default_skeleton
    if "@" in text and not os.path.exists(text):
        path, skeleton = text.rsplit("@", 1)
    extension = os.path.splitext(path)[1].lower()
    if extension not in MOTION_EXTENSIONS + OBSERVATION_EXTENSIONS:
        raise InputError(
            "%s: unknown input type (use .amc, .bvh or observation .json)" % path
        )
    if extension == ".amc" and (skeleton is None or not skeleton.endswith(".asf")):
        raise InputError("%s: an .amc motion needs an .asf skeleton" % path)
    if extension == ".json" and skeleton is None:
        raise InputError("%s: an observation file needs --skeleton" % path)
    if extension == ".bvh":
        skeleton = None  # The skeleton comes from the file (as ik_tool).
    return path, skeleton


def write_atomically(path, text):
    """Writes `text` to `path` through a temporary file in the same folder and
    a rename: readers (and a rerun) see the whole file or none."""
    folder = os.path.dirname(os.path.abspath(path))
    fd, temp = tempfile.mkstemp(
        prefix=TEMP_PREFIX + os.path.basename(path) + ".", dir=folder
    )
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temp, 0o666 & ~umask)  # mkstemp's 0600 is not for results.
        with os.fdopen(fd, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(temp, path)
    except BaseException:
        try:
            os.unlink(temp)
        except OSError:
            pass
        raise


@functools.lru_cache(maxsize=16)
def _skeleton(path, bvh_mm_per_unit, limits):
    import ceres_ik

    return ceres_ik.load_skeleton(path, bvh_mm_per_unit=bvh_mm_per_unit, limits=limits)


def load_motion_frames(path, skeleton_path, settings):
    """(skeleton, motion, (T, J, 3) observations) of a motion input, as
    ik_tool --motion makes them."""
    import ceres_ik

    if os.path.splitext(path)[1].lower() == ".bvh":
        skeleton, motion = ceres_ik.load_bvh(
            path, mm_per_unit=settings["bvh_mm_per_unit"], limits=settings["limits"]
        )
    else:
        skeleton = _skeleton(skeleton_path, settings["bvh_mm_per_unit"], "")
        motion = ceres_ik.load_amc(path, skeleton)
    if motion.num_frames == 0:
        raise ValueError("%s: no frames" % path)
    if settings["clamp_motion_to_limits"]:
        motion, _ = ceres_ik.clamp_to_limits(skeleton, motion)
    frames = ceres_ik.motion_observations(
        skeleton,
        motion,
        observe=settings["observe"],
        noise_mm=settings["noise_mm"],
        seed=settings["synthetic_seed"],
    )
    return skeleton, motion, frames


def fit_to_json(path, skeleton_path, settings):
    """ik_tool's result JSON text of one input (see the module comment)."""
    import ceres_ik

    extension = os.path.splitext(path)[1].lower()
    if extension in MOTION_EXTENSIONS:
        skeleton, motion, frames = load_motion_frames(path, skeleton_path, settings)
        result = ceres_ik.track(skeleton, frames, **settings["track_options"])
        return result.to_json(frame_numbers=motion.frame_numbers)
    skeleton = _skeleton(skeleton_path, settings["bvh_mm_per_unit"], settings["limits"])
    positions, weights, numbers = ceres_ik.load_observations(path, skeleton)
    if settings["sequence"]:
        result = ceres_ik.track(skeleton, positions, weights, **settings["track_options"])
        return result.to_json(frame_numbers=numbers)
    problem = ceres_ik.SdpIkProblem(skeleton, **settings["solve_options"])
    results = []
    for f in range(positions.shape[0]):
        r = problem.solve(positions[f], weights[f])
        if r.status == "failure":
            raise ValueError("frame %d: %s" % (numbers[f], r.message))
        results.append(r)
    return ceres_ik.results_to_json(skeleton, results, frame_numbers=numbers)


# ---- --split_chunks: one task per SequenceSolver chunk of a motion ----------
#
# SequenceSolver's chunks share nothing (sequence_solver.h): chunk k of a
# motion, solved alone as a sequence of chunk_size frames, gives the same
# poses as inside the whole motion. So a long motion can be several tasks
# whose frames are joined into the one output; only each frame's "chunk"
# number is set back to its index in the whole motion.

HEADER_KEYS = ("format", "version", "skeleton", "method", "units")


def chunk_size_of(settings):
    import ceres_ik

    return ceres_ik.options("track", **settings["track_options"])["chunk_size"]


def fit_chunk(path, skeleton_path, settings, first, end):
    """Frames [first, end) of a motion, one chunk: (header, frame dicts)."""
    import ceres_ik

    skeleton, motion, frames = load_motion_frames(path, skeleton_path, settings)
    result = ceres_ik.track(skeleton, frames[first:end], **settings["track_options"])
    doc = json.loads(result.to_json(frame_numbers=motion.frame_numbers[first:end]))
    header = {k: doc[k] for k in HEADER_KEYS}
    if "frames" in doc:
        return header, doc["frames"]
    return header, [{k: v for k, v in doc.items() if k not in HEADER_KEYS}]


def fit_chunk_task(path, skeleton_path, settings, first, end):
    try:
        return {"ok": True, "part": fit_chunk(path, skeleton_path, settings, first, end)}
    except Exception as e:  # noqa: BLE001 -- reported by the join.
        return {"ok": False, "error": "%s: %s" % (type(e).__name__, e)}


def join_chunks_task(path, out_path, chunk_size, start_time, *parts):
    """Joins the chunks of one motion and writes the output atomically."""
    try:
        for part in parts:
            if not part["ok"]:
                raise RuntimeError(part["error"])
        header, frames = dict(parts[0]["part"][0]), []
        for k, part in enumerate(parts):
            for frame in part["part"][1]:
                frame["chunk"] = k  # As ik_tool writes it (an integer).
                frames.append(frame)
        doc = header
        if len(frames) == 1:
            doc.update(frames[0])
        else:
            doc["frames"] = frames
        write_atomically(out_path, json.dumps(doc, indent=2) + "\n")
        return {"input": path, "ok": True, "seconds": time.time() - start_time}
    except Exception as e:  # noqa: BLE001 -- every error is reported.
        return {"input": path, "ok": False, "error": "%s: %s" % (type(e).__name__, e)}


def fit_one(path, skeleton_path, out_path, settings):
    """One task: fits `path`, writes `out_path` atomically. Returns a dict
    with the outcome; an error in the input is returned, not raised (a
    retry on another worker would fail the same way)."""
    start = time.perf_counter()
    try:
        text = fit_to_json(path, skeleton_path, settings)
        write_atomically(out_path, text)
        return {"input": path, "ok": True, "seconds": time.perf_counter() - start}
    except Exception as e:  # noqa: BLE001 -- every error is reported.
        return {
            "input": path,
            "ok": False,
            "error": "%s: %s" % (type(e).__name__, e),
            "seconds": time.perf_counter() - start,
        }


def remove_stale_temp_files(out_dir, names):
    """Temporary files a killed worker left for these outputs."""
    removed = 0
    for entry in os.listdir(out_dir):
        for name in names:
            if entry.startswith(TEMP_PREFIX + name + "."):
                try:
                    os.unlink(os.path.join(out_dir, entry))
                    removed += 1
                except OSError:
                    pass
    return removed


def parse_args(argv):
    p = argparse.ArgumentParser(
        prog="python3 -m ceres_ik.batch",
        description="Fit many motion (AMC, BVH) or observation (JSON) files "
        "on Dask; one task and one DIR/<input name>.json (ik_tool's result "
        "format) per input.",
    )
    p.add_argument("inputs", nargs="+", metavar="INPUT[@SKELETON]")
    p.add_argument("--skeleton", help="skeleton of .amc (an .asf) and .json inputs")
    p.add_argument("--out", required=True, help="output folder (created)")
    p.add_argument(
        "--scheduler", help="address of a running Dask scheduler (default: a LocalCluster)"
    )
    p.add_argument(
        "--workers",
        type=int,
        default=0,
        help="LocalCluster worker processes (default: the number of cores)",
    )
    p.add_argument("--observe", default="all", help="motions: all or end (as ik_tool)")
    p.add_argument("--noise_mm", type=float, default=0.0, help="motions: noise r_max")
    p.add_argument("--synthetic_seed", type=int, default=0, help="motions: noise seed")
    p.add_argument(
        "--clamp_motion_to_limits",
        action="store_true",
        help="motions: clamp the recorded angles into the limits first",
    )
    p.add_argument("--bvh_mm_per_unit", type=float, default=1.0)
    p.add_argument("--limits", default="", help="limits file of .bvh / .json skeletons")
    p.add_argument(
        "--sequence",
        action="store_true",
        help="observation files: solve the frames as a sequence (track)",
    )
    p.add_argument(
        "--track_options",
        default="{}",
        help="JSON dict of track() options (SequenceSolver::Options names; "
        "default local.max_iterations 200 as ik_tool), "
        'e.g. \'{"sdp_every_frame": true, "sdp": {"sdp": {"max_time_seconds": 5}}}\'',
    )
    p.add_argument(
        "--solve_options",
        default="{}",
        help="JSON dict of SdpIkProblem options for observation files",
    )
    p.add_argument(
        "--split_chunks",
        action="store_true",
        help="motions: one task per SequenceSolver chunk (track option "
        "chunk_size, default 256 frames) instead of one per file; the same "
        "results, better balance for few long motions",
    )
    p.add_argument("--force", action="store_true", help="refit inputs whose output exists")
    return p.parse_args(argv)


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    import ceres_ik

    try:
        track_options = json.loads(args.track_options)
        solve_options = json.loads(args.solve_options)
        if not isinstance(track_options, dict) or not isinstance(solve_options, dict):
            raise ValueError("must be a JSON object")
        track_options = merged(IK_TOOL_TRACK_OPTIONS, track_options)
        # Checked here once rather than failing in every task.
        ceres_ik.options("track", **track_options)
        ceres_ik.options("sdp_ik", **solve_options)
    except ValueError as e:
        print("ceres_ik.batch: bad options: %s" % e, file=sys.stderr)
        return 2
    if args.observe not in ("all", "end"):
        print("ceres_ik.batch: --observe must be all or end", file=sys.stderr)
        return 2
    settings = {
        "observe": args.observe,
        "noise_mm": args.noise_mm,
        "synthetic_seed": args.synthetic_seed,
        "clamp_motion_to_limits": args.clamp_motion_to_limits,
        "bvh_mm_per_unit": args.bvh_mm_per_unit,
        "limits": args.limits,
        "sequence": args.sequence,
        "track_options": track_options,
        "solve_options": solve_options,
    }

    os.makedirs(args.out, exist_ok=True)
    tasks, failed, skipped, seen = [], [], [], {}
    for text in args.inputs:
        try:
            path, skeleton = parse_input(text, args.skeleton)
        except InputError as e:
            failed.append({"input": text, "ok": False, "error": str(e)})
            continue
        name = output_name(path)
        if name in seen:
            failed.append(
                {
                    "input": path,
                    "ok": False,
                    "error": "output %s also written by %s" % (name, seen[name]),
                }
            )
            continue
        seen[name] = path
        out_path = os.path.join(args.out, name)
        if os.path.exists(out_path) and not args.force:
            skipped.append(path)
            continue
        tasks.append((path, skeleton, out_path))
    removed = remove_stale_temp_files(args.out, [os.path.basename(t[2]) for t in tasks])
    print(
        "ceres_ik.batch: %d input(s): %d to fit, %d finished before (skipped), "
        "%d rejected%s"
        % (
            len(args.inputs),
            len(tasks),
            len(skipped),
            len(failed),
            ", removed %d stale temporary file(s)" % removed if removed else "",
        ),
        file=sys.stderr,
        flush=True,
    )

    start = time.perf_counter()
    done = fitted = 0
    if tasks:
        from distributed import Client, LocalCluster, as_completed

        # Largest first: the long inputs start early, the short ones fill in.
        def size(t):
            try:
                return os.path.getsize(t[0])
            except OSError:
                return 0

        tasks.sort(key=size, reverse=True)
        cluster = None
        if args.scheduler:
            client = Client(args.scheduler)
        else:
            workers = args.workers if args.workers > 0 else (os.cpu_count() or 1)
            cluster = LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
            )
            client = Client(cluster)
        try:
            print(
                "ceres_ik.batch: %d worker(s) at %s"
                % (len(client.scheduler_info()["workers"]), client.scheduler.address),
                file=sys.stderr,
                flush=True,
            )
            futures = {}
            chunk_size = chunk_size_of(settings) if args.split_chunks else 0
            for k, (path, skeleton, out_path) in enumerate(tasks):
                key = "%d-%s" % (k, os.path.basename(path))
                priority = len(tasks) - k
                is_motion = os.path.splitext(path)[1].lower() in MOTION_EXTENSIONS
                num_frames = 0
                if chunk_size > 0 and is_motion:
                    try:
                        num_frames = load_motion_frames(path, skeleton, settings)[1].num_frames
                    except Exception:  # noqa: BLE001 -- the one-task path reports it.
                        num_frames = 0
                if num_frames > chunk_size:
                    parts = [
                        client.submit(fit_chunk_task, path, skeleton, settings, first,
                                      min(first + chunk_size, num_frames),
                                      key="chunk-%s-%d" % (key, first), pure=False,
                                      priority=priority)
                        for first in range(0, num_frames, chunk_size)
                    ]
                    future = client.submit(join_chunks_task, path, out_path, chunk_size,
                                           time.time(), *parts, key="join-" + key,
                                           pure=False, priority=priority)
                else:
                    future = client.submit(fit_one, path, skeleton, out_path, settings,
                                           key="fit-" + key, pure=False, priority=priority)
                futures[future] = path
            for future in as_completed(futures):
                try:
                    outcome = future.result()
                except Exception as e:  # noqa: BLE001 -- e.g. KilledWorker.
                    outcome = {
                        "input": futures[future],
                        "ok": False,
                        "error": "%s: %s" % (type(e).__name__, e),
                    }
                done += 1
                if outcome["ok"]:
                    fitted += 1
                    status = "ok (%.1f s)" % outcome["seconds"]
                else:
                    status = "FAILED: %s" % outcome["error"]
                    failed.append(outcome)
                print(
                    "ceres_ik.batch: [%d/%d] %s: %s (%.1f s elapsed)"
                    % (done, len(tasks), outcome["input"], status, time.perf_counter() - start),
                    file=sys.stderr,
                    flush=True,
                )
        finally:
            client.close()
            if cluster is not None:
                cluster.close()

    print(
        "ceres_ik.batch: %d fitted, %d skipped, %d failed, wall %.2f s"
        % (fitted, len(skipped), len(failed), time.perf_counter() - start),
        file=sys.stderr,
    )
    for f in failed:
        print("ceres_ik.batch: failed: %s: %s" % (f["input"], f["error"]), file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
