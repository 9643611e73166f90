"""libcosim as the campaign master: the same rows as the runner with Jacobi coupling (the
coupling libcosim's fixed-step algorithm uses), bit for bit, the same outcome as the default
Gauss-Seidel runner, and clear errors."""

from __future__ import annotations

import math

import pytest

from quadsim.campaign import OUTCOME_COLUMNS, run_mission

TASKS = [
    {"task": 0, "soe_init": 0.3, "t_end": 150.0},
    {"task": 1, "soe_init": 0.3, "t_end": 120.0, "discharge_factor": 1.7, "return_policy": 1,
     "trajectory": 0, "seed": 3},
]
EXACT = ("returns", "charges", "landings", "landings_on_pad", "landings_off_pad", "crashed",
         "emergency", "mission_status", "success", "error")


@pytest.mark.parametrize("task", TASKS, ids=["lawnmower", "circle-voltage-df1.7"])
def test_libcosim_rows_equal_the_runner_jacobi_rows(task):
    lc = run_mission(task, master="libcosim")
    rj = run_mission(task, master="runner-jacobi")
    gs = run_mission(task, master="runner")
    assert lc["error"] == "" and lc["returns"] >= 1 and lc["charges"] >= 1, lc
    for c in OUTCOME_COLUMNS:
        if c == "wall_s":
            continue
        a, b = lc[c], rj[c]
        if c in EXACT:
            assert a == b, f"{c}: libcosim {a!r}, runner-jacobi {b!r}"
        elif isinstance(b, float) and math.isnan(b):
            assert math.isnan(a), c
        else:  # the runner's Jacobi scheme keeps libcosim's clock: the same steps exactly
            assert a == b, f"{c}: libcosim {a!r}, runner-jacobi {b!r}"
        if c in EXACT:  # Gauss-Seidel differs by a step's delay, not in the outcome
            assert gs[c] == b, f"{c}: runner (Gauss-Seidel) {gs[c]!r}, jacobi {b!r}"


def test_libcosim_bad_parameter_is_a_row_naming_it():
    row = run_mission({"plant.no_such_thing": 1.0, "t_end": 1.0}, master="libcosim")
    assert "no variable 'no_such_thing'" in row["error"] and row["success"] is False


def test_unknown_master_is_refused():
    with pytest.raises(ValueError, match="master must be one of"):
        run_mission({"t_end": 1.0}, master="fmusim")
