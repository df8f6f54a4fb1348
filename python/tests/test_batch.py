"""python3 -m ceres_ik.batch: outputs equal ik_tool's, reruns skip finished
inputs, failures are listed, and killed workers leave no partial output."""

import json
import os
import signal
import subprocess
import sys
import threading
import time

import pytest

from conftest import data_path, run_ik_tool, without_timings

pytest.importorskip("distributed", reason="python3-distributed not installed")

import ceres_ik.batch as batch  # noqa: E402

# Deterministic solves (no wall-clock limit reached): the same input gives
# the same numbers in every run, so reruns can be compared field by field.
DETERMINISTIC = json.dumps({"sdp": {"sdp": {"max_time_seconds": 1000.0}}})


def write_motions(ceres_ik, hand, folder, count, frames_per_key, prefix="m"):
    paths = []
    for k in range(count):
        motion = ceres_ik.smooth_random_motion(hand, 3, frames_per_key, seed=100 + k)
        path = os.path.join(folder, "%s%d.bvh" % (prefix, k))
        ceres_ik.write_bvh(path, hand, motion)
        paths.append(path)
    return paths


def run_batch(*args, **popen):
    command = [sys.executable, "-m", "ceres_ik.batch", *args]
    if popen:
        return subprocess.Popen(command, stderr=subprocess.PIPE, text=True, **popen)
    return subprocess.run(command, capture_output=True, text=True)


def load_outputs(folder):
    """{name: parsed JSON} of every output; a partial file fails json.load."""
    out = {}
    for name in sorted(os.listdir(folder)):
        if name.endswith(".json") and not name.startswith("."):
            with open(os.path.join(folder, name)) as f:
                out[name] = json.load(f)
    return out


def test_batch_outputs_equal_ik_tool_and_failures_are_listed(ceres_ik, hand, ik_tool, tmp_path):
    inputs = tmp_path / "in"
    inputs.mkdir()
    bvh = write_motions(ceres_ik, hand, str(inputs), 2, 20)
    frames = ceres_ik.motion_observations(
        hand, ceres_ik.smooth_random_motion(hand, 2, 3, seed=5), observe="end"
    )
    observations = str(inputs / "obs.json")
    ceres_ik.save_observations(observations, hand, frames)
    broken = inputs / "broken.bvh"
    broken.write_text("HIERARCHY\nROOT x {\n")
    out = str(tmp_path / "out")
    args = ["--workers=2", "--skeleton=" + data_path("hand.json"), "--out=" + out,
            *bvh, observations, str(broken), str(inputs / "walk.amc")]
    run = run_batch(*args)
    assert run.returncode == 1, run.stderr
    assert "failed: %s: ValueError: " % broken in run.stderr
    assert "walk.amc: an .amc motion needs an .asf skeleton" in run.stderr
    outputs = load_outputs(out)
    assert sorted(outputs) == ["m0.json", "m1.json", "obs.json"]
    assert not [n for n in os.listdir(out) if n.startswith(batch.TEMP_PREFIX)]

    # ik_tool on the same inputs writes the same result files.
    tool = str(tmp_path / "tool.json")
    run_ik_tool(ik_tool, "--motion=" + bvh[0], "--noprogress", "--output=" + tool)
    assert without_timings(outputs["m0.json"]) == without_timings(json.load(open(tool)))
    run_ik_tool(ik_tool, "--skeleton=" + data_path("hand.json"),
                "--observations=" + observations, "--output=" + tool)
    assert without_timings(outputs["obs.json"]) == without_timings(json.load(open(tool)))

    # A rerun fits nothing that is finished, and lists the failures again.
    mtimes = {n: os.stat(os.path.join(out, n)).st_mtime_ns for n in outputs}
    rerun = run_batch(*args)
    assert rerun.returncode == 1
    assert "0 to fit, 3 finished before (skipped), 2 rejected" in rerun.stderr or (
        "1 to fit, 3 finished before (skipped), 1 rejected" in rerun.stderr
    ), rerun.stderr
    assert {n: os.stat(os.path.join(out, n)).st_mtime_ns for n in outputs} == mtimes


def test_split_chunks_equal_ik_tool(ceres_ik, hand, ik_tool, tmp_path):
    # 30 frames in chunks of 20: two tasks joined into one output, equal to
    # ik_tool's run over the whole motion.
    path = write_motions(ceres_ik, hand, str(tmp_path), 1, 15, prefix="long")[0]
    out = str(tmp_path / "out")
    options = json.dumps({"chunk_size": 20})
    run = run_batch("--workers=2", "--split_chunks", "--track_options=" + options,
                    "--out=" + out, path)
    assert run.returncode == 0, run.stderr
    tool = str(tmp_path / "tool.json")
    run_ik_tool(ik_tool, "--motion=" + path, "--chunk_frames=20", "--noprogress",
                "--output=" + tool)
    mine = load_outputs(out)["long0.json"]
    # ik_tool writes the chunk index as a JSON integer.
    chunks = [f["chunk"] for f in mine["frames"]]
    assert chunks == [0] * 20 + [1] * 10 and all(type(c) is int for c in chunks)
    assert open(os.path.join(out, "long0.json")).read().count("\"chunk\": 1,") == 10
    assert without_timings(mine) == without_timings(json.load(open(tool)))


def test_bad_options_are_rejected_before_any_work(tmp_path):
    run = run_batch("--out=" + str(tmp_path), "--track_options={\"chunk_size\": -2}",
                    data_path("hand.json"))
    assert run.returncode == 2 and "'chunk_size'" in run.stderr


def test_write_atomically_leaves_nothing_on_failure(tmp_path, monkeypatch):
    target = str(tmp_path / "r.json")
    batch.write_atomically(target, "{}\n")
    assert open(target).read() == "{}\n"

    def broken_replace(a, b):
        raise OSError("disk gone")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError):
        batch.write_atomically(str(tmp_path / "s.json"), "{}\n")
    assert sorted(os.listdir(tmp_path)) == ["r.json"]


class StderrReader:
    """Collects a process's stderr lines on a thread."""

    def __init__(self, process):
        self.lines = []
        self.thread = threading.Thread(target=self._read, args=(process,), daemon=True)
        self.thread.start()

    def _read(self, process):
        for line in process.stderr:
            self.lines.append(line)

    def wait_for(self, text, timeout):
        end = time.time() + timeout
        while time.time() < end:
            if any(text in line for line in self.lines):
                return True
            time.sleep(0.05)
        return False

    def text(self):
        self.thread.join(timeout=60)
        return "".join(self.lines)


def worker_processes(pid):
    import psutil

    workers = []
    for child in psutil.Process(pid).children(recursive=True):
        try:
            cmdline = " ".join(child.cmdline())
        except psutil.Error:
            continue
        if "spawn_main" in cmdline and "resource_tracker" not in cmdline:
            workers.append(child)
    return workers


def test_killed_worker_and_killed_run_leave_no_partial_output(ceres_ik, hand, tmp_path):
    pytest.importorskip("psutil", reason="python3-psutil not installed")
    inputs = tmp_path / "in"
    inputs.mkdir()
    # Six inputs of a few seconds each (SDP-IK on every frame), so that a
    # kill lands while tasks run.
    paths = write_motions(ceres_ik, hand, str(inputs), 6, 150)
    options = json.dumps({"sdp_every_frame": True, **json.loads(DETERMINISTIC)})
    common = ["--workers=2", "--track_options=" + options]

    reference = str(tmp_path / "reference")
    run = run_batch(*common, "--out=" + reference, *paths)
    assert run.returncode == 0, run.stderr
    expected = {n: without_timings(v) for n, v in load_outputs(reference).items()}
    assert len(expected) == 6

    # 1. One worker killed while both compute: the scheduler reruns its task
    # (or, after repeated deaths, lists the input as failed); every output
    # present is whole.
    out = str(tmp_path / "out")
    process = run_batch(*common, "--out=" + out, *paths, start_new_session=True)
    reader = StderrReader(process)
    assert reader.wait_for("worker(s) at", 120), reader.text()
    time.sleep(1.0)
    workers = worker_processes(process.pid)
    assert len(workers) == 2, [w.cmdline() for w in workers]
    workers[0].send_signal(signal.SIGKILL)
    process.wait(timeout=600)
    log = reader.text()
    assert process.returncode in (0, 1), log
    for name, value in load_outputs(out).items():
        assert without_timings(value) == expected[name], name

    # 2. The whole run killed after its first output: what is there is whole,
    # and the rerun completes the set with the same results.
    out2 = str(tmp_path / "out2")
    process = run_batch(*common, "--out=" + out2, *paths, start_new_session=True)
    reader = StderrReader(process)
    assert reader.wait_for("[1/6]", 300), reader.text()
    os.killpg(process.pid, signal.SIGKILL)
    process.wait(timeout=60)
    partial = load_outputs(out2)
    assert 1 <= len(partial) < 6, sorted(partial)
    for name, value in partial.items():
        assert without_timings(value) == expected[name], name
    for folder in (out, out2):
        rerun = run_batch(*common, "--out=" + folder, *paths)
        assert rerun.returncode == 0, rerun.stderr
        outputs = {n: without_timings(v) for n, v in load_outputs(folder).items()}
        assert outputs == expected
        assert not [n for n in os.listdir(folder) if n.startswith(batch.TEMP_PREFIX)]
    print("killed-worker run:\n" + log)
