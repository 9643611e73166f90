"""Memory: valgrind memcheck on full life cycles of each FMU, and no growth of the heap,
the resident set or the open file descriptors over thousands of instantiate/free cycles.

Both run `tests/harness/cycle.c`, a small C master compiled here with gcc, which
dlopens the FMU's binary and drives it through the bare C API (valgrind on the Python
interpreter is too noisy to read). Each cycle instantiates, initializes, steps, gets,
serializes, deserializes and restores the FMU state (and checks that the restored run
repeats bit for bit), makes a few refused calls (a wrong-state call, truncated and
corrupted state bytes, a null state, an unknown value reference, a step in the error
state), resets, initializes again, terminates and frees.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "harness"))
import fmi2raw as F  # noqa: E402

import scenarios  # noqa: E402
from conftest import FMUS  # noqa: E402

HARNESS = Path(__file__).resolve().parents[1] / "harness" / "cycle.c"


def _apt_install(package: str) -> None:
    """Installs a Debian package (as root): the test needs it and may install it."""
    if os.geteuid() != 0:
        pytest.fail(f"{package} is not installed and the tests do not run as root to "
                    f"install it (apt-get install -y {package})")
    cmd = ["apt-get", "install", "-y", "-q", package]
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    if subprocess.run(cmd, env=env, capture_output=True).returncode != 0:
        subprocess.run(["apt-get", "update", "-q"], env=env, capture_output=True, check=True)
        subprocess.run(cmd, env=env, capture_output=True, check=True)


@pytest.fixture(scope="module")
def valgrind() -> str:
    if shutil.which("valgrind") is None:
        _apt_install("valgrind")
    path = shutil.which("valgrind")
    assert path, "valgrind is still missing after apt-get install"
    return path


@pytest.fixture(scope="module")
def harness(tmp_path_factory) -> Path:
    if shutil.which("gcc") is None:
        _apt_install("gcc")
    exe = tmp_path_factory.mktemp("harness") / "cycle"
    p = subprocess.run(["gcc", "-O2", "-g", "-Wall", "-Wextra", "-Werror", "-pthread",
                        "-o", str(exe), str(HARNESS), "-ldl", "-lm"],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return exe


@pytest.fixture(scope="module")
def extracted(fmus, tmp_path_factory) -> dict:
    return {n: F.extract(fmus[n], tmp_path_factory.mktemp(f"{n}-mem")) for n in FMUS}


def harness_args(fmu: F.Fmu, mode: str, n: int, steps: int) -> list[str]:
    """The harness command line: the scenario's inputs, every Real output, every String."""
    args = [str(fmu.so), fmu.guid, fmu.resource_uri, mode, str(n), str(steps)]
    for k, x in scenarios.inputs(fmu.name, 0.0).items():
        v = fmu.var(k)
        if v.type == "Real":
            args += ["-r", f"{v.vr}={x!r}"]
        elif v.type == "Boolean":
            args += ["-b", f"{v.vr}={int(bool(x))}"]
    for v in fmu.of("Real", "output"):
        args += ["-o", str(v.vr)]
    for v in fmu.of("String"):
        args += ["-s", str(v.vr)]
    return args


def memcheck(valgrind, harness, fmu, mode, n, steps):
    p = subprocess.run([valgrind, "--error-exitcode=99", "--leak-check=full",
                        "--show-leak-kinds=definite", "--errors-for-leak-kinds=definite",
                        "--track-origins=yes", str(harness), *harness_args(fmu, mode, n, steps)],
                       capture_output=True, text=True, timeout=300)
    report = p.stderr
    assert p.returncode == 0, f"exit code {p.returncode}:\n{report[-3000:]}"
    assert "ERROR SUMMARY: 0 errors from 0 contexts" in report, report[-3000:]
    assert ("definitely lost: 0 bytes in 0 blocks" in report
            or "All heap blocks were freed" in report), report[-3000:]
    return p.stdout


@pytest.mark.parametrize("name", FMUS)
def test_memcheck_life_cycles_report_no_errors_and_nothing_definitely_lost(
        valgrind, harness, extracted, name):
    """Three full life cycles of 40 steps each under memcheck: no invalid read or write,
    no use of uninitialized memory, no definitely lost block, and the cycles ran to the
    end with identical outputs."""
    out = memcheck(valgrind, harness, extracted[name], "cycle", 3, 40)
    assert re.search(r"hash=[0-9a-f]{16} cycles=3", out), out


def test_memcheck_instances_in_threads(valgrind, harness, extracted):
    """Three plant instances stepped in three threads at once under memcheck."""
    out = memcheck(valgrind, harness, extracted["QuadPlant"], "threads", 3, 40)
    assert "threads identical" in out, out


def parse_growth(out: str) -> dict:
    vals = {}
    for line in out.splitlines():
        m = re.match(r"(warm|end) rss_kib=(\d+) heap_bytes=(\d+) fds=(\d+)", line)
        if m:
            vals[m[1]] = tuple(int(x) for x in m.groups()[1:])
    assert set(vals) == {"warm", "end"}, out
    return vals


@pytest.mark.parametrize("name", FMUS)
def test_thousands_of_cycles_leave_no_growth(harness, extracted, name):
    """3000 life cycles in one process. After a warm-up of 300 cycles the C heap in use is
    exactly the same at the end (malloc's thread cache is off, so every byte the library
    holds is counted), the resident set grows by less than 256 KiB (a leak of 100 bytes a
    cycle would be 260 KiB), and no file descriptor is left open (the controller reads
    its calibration file at every initialization)."""
    env = {**os.environ, "GLIBC_TUNABLES": "glibc.malloc.tcache_count=0"}
    p = subprocess.run([str(harness), *harness_args(extracted[name], "cycle", 3000, 5)],
                       capture_output=True, text=True, timeout=300, env=env)
    assert p.returncode == 0, p.stderr[-2000:]
    g = parse_growth(p.stdout)
    (rss0, heap0, fd0), (rss1, heap1, fd1) = g["warm"], g["end"]
    assert heap1 == heap0, f"heap grew by {heap1 - heap0} bytes over 2700 cycles"
    assert fd1 == fd0, f"{fd1 - fd0} file descriptors left open"
    assert rss1 - rss0 < 256, f"RSS grew by {rss1 - rss0} KiB"
