"""Waypoints far outside any mission, and what a master sees on its stderr.

Waypoints at +-1e308 m overflow the path geometry into NaN. They are refused at
fmi2ExitInitializationMode (coordinates must be finite and within +-1e6 m,
docs/reliability.md), with fmi2Error and the reason in the FMU's log. Nothing is printed
on the master's stderr, not even with RUST_BACKTRACE=1: any panic caught inside an FMU
call goes to the FMU's logger only (the panic hook of crates/fmi2_export/src/lib.rs).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

HARNESS = Path(__file__).resolve().parents[1] / "harness"
sys.path.insert(0, str(HARNESS))
import fmi2raw as F  # noqa: E402

MISSIONS = {
    "overflow": {"waypoints": [[1e308, 0, -2], [-1e308, 0, -2], [0, 1e308, -2]]},
    "overflow-open": {"waypoints": [[0, 0, -2], [1e308, 1e308, -2], [-1e308, 0, -2]],
                      "loop": False},
    "far": {"waypoints": [[0, 0, -2], [2e6, 0, -2], [2e6, 5, -2]]},
}


@pytest.fixture(scope="module")
def controller(fmus, tmp_path_factory):
    return F.extract(fmus["QuadController"], tmp_path_factory.mktemp("QuadController-wp"))


def run(controller, mission_file: Path) -> tuple[dict, str]:
    job = {"dir": str(controller.directory), "steps": 50, "logging_on": False,
           "params": {"trajectory": 2, "mission_file": str(mission_file)}}
    env = {**os.environ, "RUST_BACKTRACE": "1"}
    p = subprocess.run([sys.executable, str(HARNESS / "fmi2child.py")],
                       input=json.dumps(job), capture_output=True, text=True,
                       timeout=60, env=env)
    assert p.returncode == 0, p.stderr[-2000:]
    return json.loads(p.stdout), p.stderr


@pytest.mark.parametrize("mission", sorted(MISSIONS))
def test_hostile_waypoints_are_refused_in_the_log_and_nothing_reaches_stderr(
        controller, tmp_path, mission):
    f = tmp_path / f"{mission}.json"
    f.write_text(json.dumps(MISSIONS[mission]))
    report, stderr = run(controller, f)
    assert stderr == "", f"the FMU wrote to the master's stderr:\n{stderr}"
    assert report["exit"] == F.ERROR, report
    errors = [m for s, _, m in report["messages"] if s >= F.ERROR]
    assert any(str(f) in m and "must be finite and within +-1000000 m" in m
               for m in errors), errors
