"""quadsim.campaign: missions over a parameter grid on Dask, one table of results.

Short missions: every task starts with the battery at SOE 0.25 (``soe_init``) and flies 90 s,
which covers take-off, tracking, the return, the landing on the pad and the 10 s recharge
(about 56 s to the return at the nominal discharge). The grid crosses two discharge factors
with the two return policies; a fifth task carries a parameter that does not exist, to show
that a failing task gives a row with its error instead of failing the campaign.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from conftest import ROOT
from quadsim import campaign
from quadsim.campaign import OUTCOME_COLUMNS, grid, random_draws, run_campaign, run_isolated, run_mission

T_END = 90.0


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign")
    tasks = grid(discharge_factor=[1.0, 1.6], return_policy=[0, 1], soe_init=0.25)
    tasks.append({"task": len(tasks), "soe_init": 0.25, "plant.no_such_parameter": 1.0})
    df = run_campaign(tasks, t_end=T_END, n_workers=2, progress=False, out=out)
    return tasks, df, out


def test_one_row_per_task_in_task_order_with_parameters_and_outcomes(results):
    tasks, df, _ = results
    assert len(df) == len(tasks) == 5
    assert list(df["task"]) == [0, 1, 2, 3, 4]
    for col in ("discharge_factor", "return_policy", "soe_init", *OUTCOME_COLUMNS):
        assert col in df.columns, col
    # Parameters as given, outcome columns after them.
    params = list(df.columns[: df.columns.get_loc("t_end")])
    assert set(params) >= {"task", "discharge_factor", "return_policy", "soe_init"}
    for t, (_, row) in zip(tasks[:4], df.iloc[:4].iterrows()):
        assert row["discharge_factor"] == t["discharge_factor"]
        assert row["return_policy"] == t["return_policy"]


def test_missions_completed_their_cycle(results):
    _, df, _ = results
    ok = df.iloc[:4]
    assert (ok["error"] == "").all(), ok["error"].tolist()
    assert (ok["t_end"] == T_END).all()
    assert (ok["returns"] >= 1).all() and (ok["charges"] >= 1).all()
    assert (ok["landings_on_pad"] == ok["landings"]).all() and ok["success"].all()
    assert ok["landing_thrust_loss_max"].between(0.15, 0.25).all()
    # A faster discharge returns sooner, with either policy.
    for pol in (0, 1):
        g = ok[ok["return_policy"] == pol].set_index("discharge_factor")
        assert g.loc[1.6, "t_first_return"] < g.loc[1.0, "t_first_return"] - 5.0


def test_a_failing_task_is_a_row_with_its_error(results):
    _, df, _ = results
    bad = df.iloc[4]
    assert "no_such_parameter" in bad["error"], bad["error"]
    assert bad["success"] == False  # noqa: E712 (a numpy bool)
    assert math.isnan(bad["returns"])


def test_rows_equal_single_runs_in_this_process(results):
    """The campaign's rows (a fresh process per task, on the Dask workers) are the missions
    run_mission gives here, to the last bit: each task has its own FMU instances."""
    tasks, df, _ = results
    for i in (0, 3):
        single = run_mission(tasks[i], t_end=T_END)
        row = df.iloc[i]
        for c in OUTCOME_COLUMNS:
            if c == "wall_s":
                continue
            a, b = single[c], row[c]
            if isinstance(a, float) and math.isnan(a):
                assert math.isnan(b), c
            else:
                assert a == b, f"task {i} {c}: campaign {b}, single run {a}"


def test_csv_parquet_and_plots_written(results):
    _, df, out = results
    pq = pd.read_parquet(out / "results.parquet")
    pd.testing.assert_frame_equal(pq, df, check_dtype=False)
    csv = pd.read_csv(out / "results.csv", keep_default_na=False, na_values=[""])
    assert list(csv.columns) == list(df.columns) and len(csv) == len(df)
    assert np.allclose(csv["landing_thrust_loss_max"][:4], df["landing_thrust_loss_max"][:4])
    png = out / "summary.png"
    assert png.is_file() and png.stat().st_size > 10_000


def test_a_mission_over_its_timeout_is_a_row_with_the_reason():
    row = run_isolated({"soe_init": 0.25}, t_end=600.0, timeout=1.0)
    assert "timeout" in row["error"] and row["success"] is False


def test_random_draws_and_parameter_mapping():
    tasks = random_draws(20, draw_seed=3, discharge_factor=(1.0, 2.0), seed=(1, 50),
                         return_policy=[0, 1], wind_x=0.2)
    assert len(tasks) == 20 and [t["task"] for t in tasks] == list(range(20))
    df = [t["discharge_factor"] for t in tasks]
    assert min(df) >= 1.0 and max(df) <= 2.0 and len(set(df)) == 20
    assert {t["return_policy"] for t in tasks} == {0, 1}
    assert all(isinstance(t["seed"], int) and 1 <= t["seed"] <= 50 for t in tasks)
    assert all(t["wind_x"] == 0.2 for t in tasks)
    assert tasks == random_draws(20, draw_seed=3, discharge_factor=(1.0, 2.0), seed=(1, 50),
                                 return_policy=[0, 1], wind_x=0.2)
    p = campaign.fmu_parameters({"task": 1, "discharge_factor": 1.7, "seed": 4, "wind_x": 0.2,
                                 "return_policy": 1, "controller.K_safety": 0.8})
    assert p["plant"] == {"battery.discharge_factor": 1.7, "battery.seed": 4,
                          "wind_force.x": 0.2}
    assert p["controller"] == {"trajectory": 1, "controller": 4, "return_policy": 1,
                               "K_safety": 0.8}
    with pytest.raises(KeyError, match="unknown task key 'windx'"):
        campaign.fmu_parameters({"windx": 1.0})


def test_command_line(tmp_path):
    """``python -m quadsim.campaign grid`` writes the table and the plots."""
    out = tmp_path / "cli"
    p = subprocess.run(
        [sys.executable, "-m", "quadsim.campaign", "grid", "--discharge-factor", "1", "2",
         "--t-end", "10", "--workers", "1", "--no-progress", "--out", str(out)],
        capture_output=True, text=True, cwd=ROOT, timeout=300,
        env={**os.environ, "PYTHONPATH": str(ROOT / "python")})
    assert p.returncode == 0, p.stderr[-2000:]
    assert "2 missions" in p.stdout, p.stdout
    df = pd.read_csv(out / "results.csv")
    assert list(df["discharge_factor"]) == [1.0, 2.0] and (df["t_end"] == 10.0).all()
    assert (out / "results.parquet").is_file() and (out / "summary.png").is_file()


def test_summary_counts_flight_time_per_cycle_and_landing_soe():
    """Two cycles by hand: take-off at 0, landing (3 -> 4) at 3 s, take-off after the
    recharge (4 -> -1) at 5 s, landing at 9 s; the SOE on the ground after the second
    landing is lower than anywhere in flight."""
    t = np.arange(12.0)
    mode = [-1, 1, 3, 4, 4, -1, 1, 1, 3, 4, 4, 4]
    soe = [1.0, 0.9, 0.8, 0.7, 1.0, 1.0, 0.9, 0.8, 0.6, 0.5, 0.4, 0.3]
    ground = [1, 0, 0, 1, 1, 1, 0, 0, 0, 1, 1, 1]
    table = {"time": t, "controller.mode": mode, "plant.battery.soe": soe,
             "plant.on_ground": ground, "plant.pos.x": [0.0] * 12, "plant.pos.y": [0.0] * 12,
             "plant.thrust_loss": [0.2] * 12, "controller.thrust_loss_est": [0.2] * 12,
             "controller.return_count": [0, 0, 1, 1, 1, 1, 1, 1, 2, 2, 2, 2],
             "controller.emergency": [0] * 12, "controller.mission_status": [0] * 12,
             "controller.t_gen": [0.0] * 12, "plant.crashed": [0] * 12,
             "plant.charge_count": [0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 2, 2]}
    s = campaign.summarize(table)
    assert s["landings"] == 2 and s["landings_on_pad"] == 2
    assert s["flight_time_first"] == 3.0 and s["flight_time_mean"] == 3.5
    assert (s["landing_soe_min"], s["landing_soe_max"]) == (0.5, 0.7)
    assert s["min_soe"] == 0.3 and s["min_soe_airborne"] == 0.6


def test_policy_table_by_policy_and_factor():
    rows = [dict(return_policy=p, discharge_factor=f, seed=k, error="", landings=2,
                 landings_on_pad=2 - p, landing_soe_min=0.1 + 0.01 * k, landing_soe_max=0.12,
                 flight_time_first=300.0 + k, flight_time_mean=290.0, t_first_return=280.0,
                 min_soe_airborne=0.09, mission_status=2 * p, crashed=False)
            for p in (0, 1) for f in (1.0, 2.0) for k in (1, 2)]
    text = campaign.policy_table(pd.DataFrame(rows))
    lines = text.splitlines()
    assert len(lines) == 2 + 4 and "flight time, first cycle (s)" in lines[0]
    assert lines[2] == ("| thrust loss | 1 | 2 | 4 / 4 | 0.110-0.120 | 301.0-302.0 | 290.0 | 280 "
                        "| 0.090 | 0 | 0 |")
    assert lines[-1].startswith("| voltage | 2 | 2 | 2 / 4 |") and lines[-1].endswith("| 2 | 0 |")
