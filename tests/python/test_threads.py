"""One instance per thread, eight threads at once: the results are identical, bit for bit,
to the same runs made one after the other.

ctypes releases the GIL for the duration of every foreign call, so the eight instances run
inside the library concurrently; the C harness (tests/harness/cycle.c, threads mode)
repeats the check with plain pthreads and nothing else in between the calls.
"""

from __future__ import annotations

import math
import struct
import subprocess
import sys
import threading
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "harness"))
import fmi2raw as F  # noqa: E402
from fmi2raw import ERROR, OK, reals, vrs  # noqa: E402

import scenarios  # noqa: E402
from conftest import FMUS  # noqa: E402
from test_memory import harness, harness_args  # noqa: E402,F401  (fixture)

H = 0.002
THREADS = 8
STEPS = 1500


@pytest.fixture(scope="module")
def loaded(fmus, tmp_path_factory):
    return F.load_all({n: fmus[n] for n in FMUS}, tmp_path_factory.mktemp, "threads")


def workload(loaded, name: str, k: int, barrier: threading.Barrier | None = None):
    """Instance k of FMU `name`: the scenario's inputs shifted by k seconds, STEPS steps;
    returns every output after every step as raw bytes, and the instance's log."""
    fmu, lib = loaded[name]
    r = F.Raw(lib, fmu, instance_name=f"{name}#{k}")
    r.init(params=scenarios.PARAMS[name])
    if barrier is not None:
        barrier.wait()
    out = bytearray()
    t = 0.0
    for _ in range(STEPS):
        assert r.set(scenarios.inputs(name, t + k)) == OK, r.errors()
        assert r.step(t, H) == OK, r.errors()
        t += H
        for x in r.outputs():
            out += struct.pack("<d", x) if isinstance(x, float) else struct.pack("<i", x)
    # An error of this instance only: a NaN for its first input.
    v = next(v for v in fmu.variables if v.causality == "input" and v.type == "Real")
    assert r.call("fmi2SetReal", vrs([v.vr]), 1, reals([math.nan])) == ERROR
    messages = list(r.messages)
    r.free()
    return bytes(out), messages


def run_threads(loaded, jobs):
    """Runs `jobs` (name, k) in one thread each, started together; returns the results."""
    barrier = threading.Barrier(len(jobs))
    results, failures = {}, []

    def target(job):
        try:
            results[job] = workload(loaded, *job, barrier=barrier)
        except BaseException as e:  # noqa: BLE001 - reported below
            failures.append((job, repr(e)))
            barrier.abort()

    threads = [threading.Thread(target=target, args=(j,)) for j in jobs]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert not failures, failures
    return results


@pytest.mark.parametrize("name", FMUS)
def test_eight_threads_one_fmu_identical_to_sequential(loaded, name):
    jobs = [(name, k) for k in range(THREADS)]
    sequential = {j: workload(loaded, *j) for j in jobs}
    threaded = run_threads(loaded, jobs)
    for j in jobs:
        assert threaded[j][0] == sequential[j][0], f"instance {j} differs when threaded"
    # The instances really had different inputs (the comparison is not trivial).
    assert len({sequential[j][0] for j in jobs}) == THREADS


def test_eight_threads_across_the_three_fmus_and_their_logs(loaded):
    """Plants, controllers and batteries at once; each instance's error message reaches its
    own logger callback with its own name, never another instance's."""
    jobs = [(FMUS[k % 3], k) for k in range(THREADS)]
    sequential = {j: workload(loaded, *j) for j in jobs}
    threaded = run_threads(loaded, jobs)
    for j in jobs:
        assert threaded[j][0] == sequential[j][0], f"instance {j} differs when threaded"
        errors = [m for s, _, m in threaded[j][1] if s >= ERROR]
        assert len(errors) == 1 and "values must be finite" in errors[0], errors


@pytest.mark.parametrize("name", FMUS)
def test_eight_pthreads_in_c_identical_to_sequential(harness, loaded, name):  # noqa: F811
    fmu = loaded[name][0]
    p = subprocess.run([str(harness), *harness_args(fmu, "threads", THREADS, 4000)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0 and "threads identical" in p.stdout, p.stdout + p.stderr
    hashes = [line.split()[2] for line in p.stdout.splitlines() if line.startswith("instance")]
    assert len(hashes) == THREADS and len(set(hashes)) == THREADS, p.stdout
