"""Parameter campaigns: many missions over a grid or random draws, run on Dask.

Each task is one mission (controller + plant through :func:`quadsim.runner.run`, the
equal-names closed loop at h = 2 ms by default) with its own FMU instances, in its own
process: by default every task starts a fresh Python process from the Dask worker
(``isolate=True``), so an FMU that crashes or hangs costs one row (with its error and a
timeout), never a worker. Results are one table, one row per task: the task's parameters and
the mission's outcome (returns, recharges, landings on the pad, thrust loss at landing,
estimate error, crash, mission status, wall time), written as CSV and Parquet, with summary
plots (success rate and landing thrust loss against the discharge factor, per return policy).

Knobs of a task (any other ``unit.variable`` key is passed to that FMU as is):

=================== ===========================================================================
``discharge_factor`` plant ``battery.discharge_factor`` (1 nominal; 1.7 drains 70% faster)
``seed``             plant ``battery.seed``: the R0 noise of eq. (5)
``wind_x``, ``wind_y`` constant external force on the plant, N (``wind_force.x/.y``, NED)
``trajectory``       controller ``trajectory``: 0 circle, 1 lawnmower, 2 waypoints, 3 hover
``controller``       controller ``controller``: 0 pd, 1 pid, 2 mrac, 3 cmrac, 4 pmrac
``return_policy``    controller ``return_policy``: 0 thrust loss (the paper), 1 voltage
``soe_init``         plant ``battery.soe_init``: start partly discharged for short missions
``area``             ``near`` (default geometry) or ``far`` (tens of metres from the pad,
                     :mod:`quadsim.scenarios`) for the task's trajectory
``t_end``            simulated seconds (default of the campaign otherwise)
=================== ===========================================================================

Command line::

    python -m quadsim.campaign grid --discharge-factor 1 1.3 1.7 2.5 --return-policy 0 1 \\
        --t-end 700 --out out/campaign
    python -m quadsim.campaign random --n 50 --discharge-factor 1 3 --wind 0 0.5 --out out/rnd
    python -m quadsim.campaign grid ... --scheduler tcp://host:8786   # an existing cluster
"""

from __future__ import annotations

import itertools
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import numpy as np

from .cliutil import (CONTROLLERS, H_MAX, H_MIN, RETURN_POLICIES, TRAJECTORIES, Parser,
                      UsageError, claim_folder, code, codes, fail, integer, real, step)
from .scenarios import AREAS, area_parameters

#: Signals recorded for the summary (every ``every`` steps).
RECORD = [
    "controller.mode", "controller.return_count", "controller.mission_status",
    "controller.emergency", "controller.thrust_loss_est", "controller.t_gen",
    "plant.pos.x", "plant.pos.y", "plant.pos.z", "plant.thrust_loss", "plant.charge_count",
    "plant.crashed", "plant.on_ground", "plant.battery.soe",
]

#: Campaign knobs and the FMU variable each one sets.
KNOBS = {
    "discharge_factor": ("plant", "battery.discharge_factor"),
    "seed": ("plant", "battery.seed"),
    "wind_x": ("plant", "wind_force.x"),
    "wind_y": ("plant", "wind_force.y"),
    "trajectory": ("controller", "trajectory"),
    "controller": ("controller", "controller"),
    "return_policy": ("controller", "return_policy"),
    "soe_init": ("plant", "battery.soe_init"),
}
#: The ``area`` knob (``near`` or ``far``, :mod:`quadsim.scenarios`) sets the controller's
#: trajectory geometry for the task's trajectory.
INTEGER_KNOBS = {"seed", "trajectory", "controller", "return_policy"}

#: Defaults of a task: the README's mission (lawnmower, PMRAC, thrust-loss policy).
DEFAULTS = {"trajectory": 1, "controller": 4, "return_policy": 0}

#: Outcome columns that count something (integers; empty for a mission that did not run).
INTEGER_COLUMNS = {"task", "returns", "charges", "landings", "landings_on_pad",
                   "landings_off_pad", "mission_status", "seed", "trajectory", "controller",
                   "return_policy"}

#: What a campaign writes into its folder.
OUTPUTS = ("results.csv", "results.parquet", "summary.png", "policies.md")

#: Columns of the outcome, in table order (the parameters come first).
OUTCOME_COLUMNS = [
    "t_end", "returns", "t_first_return", "charges", "landings", "landings_on_pad", "landings_off_pad",
    "landing_thrust_loss_mean", "landing_thrust_loss_max", "return_thrust_loss_est_mean",
    "landing_soe_min", "landing_soe_max", "flight_time_first", "flight_time_mean",
    "est_error_tracking_mean", "est_error_tracking_p95", "min_soe", "min_soe_airborne",
    "t_gen_final",
    "crashed", "emergency", "mission_status", "success", "wall_s", "error",
]


# -- one mission --------------------------------------------------------------------------

def fmu_parameters(task: Mapping) -> dict:
    """The FMU parameters (``{"plant": {...}, "controller": {...}}``) of a task."""
    params: dict = {"controller": {}, "plant": {}}
    full = {**DEFAULTS, **task}
    for k, v in full.items():
        if k in ("task", "t_end", "h", "every"):
            continue
        if k == "area":
            params["controller"].update(area_parameters(int(full["trajectory"]), str(v)))
        elif k in KNOBS:
            unit, var = KNOBS[k]
            params[unit][var] = int(v) if k in INTEGER_KNOBS else float(v)
        elif "." in k:
            unit, _, var = k.partition(".")
            if unit not in params:
                raise KeyError(f"task key '{k}': no unit '{unit}' (controller or plant)")
            params[unit][var] = v
        else:
            raise KeyError(f"unknown task key '{k}': use one of {sorted(KNOBS)} or unit.variable")
    return params


def summarize(table: Mapping, pad=(0.0, 0.0), pad_radius: float = 0.3,
              start_time: float = 0.0) -> dict:
    """The outcome of a mission from its recorded signals (the names of :data:`RECORD`).

    - landings: the disarms after a landing (mode 3 -> 4), on the pad when the horizontal
      distance to it is at most ``pad_radius``; the thrust loss at landing is the true one
      (``plant.thrust_loss``) at the last sample before the disarm;
    - returns: increments of ``return_count``, with the estimate at each and the time of
      the first;
    - landing SOE: ``plant.battery.soe`` at the first sample after each disarm (smallest and largest);
    - flight time of a cycle: from its take-off (``start_time``, the mission's start, or
      the mode change 4 -> -1 after a recharge) to its landing (the disarm), s; the start
      is given, not read from the table, whose first row is the start in the runner's
      record and the first sample after it in libcosim's;
    - estimate error: ``|thrust_loss_est - thrust_loss|`` over the samples in tracking
      (mode 1);
    - ``min_soe_airborne``: the smallest SOE while not on the ground (``min_soe`` includes
      the ground after a landing off the pad, where the avionics go on draining the pack);
    - success: no crash, no emergency, every landing on the pad.
    """
    mode = np.asarray(table["controller.mode"], dtype=float)
    x = np.asarray(table["plant.pos.x"], dtype=float)
    y = np.asarray(table["plant.pos.y"], dtype=float)
    loss = np.asarray(table["plant.thrust_loss"], dtype=float)
    est = np.asarray(table["controller.thrust_loss_est"], dtype=float)
    rc = np.asarray(table["controller.return_count"], dtype=float)
    disarm = np.flatnonzero((mode[:-1] == 3) & (mode[1:] == 4))
    on_pad = [math.hypot(x[i + 1] - pad[0], y[i + 1] - pad[1]) <= pad_radius for i in disarm]
    land_loss = loss[disarm]
    ret = np.flatnonzero(np.diff(rc) > 0) + 1
    track = mode == 1
    err = np.abs(est - loss)[track]
    soe = np.asarray(table["plant.battery.soe"], dtype=float)
    t = np.asarray(table["time"], dtype=float)
    land_soe = soe[disarm + 1]
    takeoffs = np.concatenate([[start_time],
                               t[np.flatnonzero((mode[:-1] == 4) & (mode[1:] == -1)) + 1]])
    flight = np.array([t[i + 1] - takeoffs[takeoffs <= t[i + 1]].max() for i in disarm])
    airborne = np.asarray(table["plant.on_ground"]) == 0
    crashed = bool(np.any(np.asarray(table["plant.crashed"]) != 0))
    emergency = bool(np.any(np.asarray(table["controller.emergency"]) != 0))
    status = int(table["controller.mission_status"][-1])
    return {
        "t_end": round(float(table["time"][-1]), 6),
        "returns": int(rc[-1]),
        "t_first_return": round(float(table["time"][ret[0]]), 6) if len(ret) else math.nan,
        "charges": int(table["plant.charge_count"][-1]),
        "landings": int(len(disarm)),
        "landings_on_pad": int(sum(on_pad)),
        "landings_off_pad": int(len(on_pad) - sum(on_pad)),
        "landing_thrust_loss_mean": float(land_loss.mean()) if len(land_loss) else math.nan,
        "landing_thrust_loss_max": float(land_loss.max()) if len(land_loss) else math.nan,
        "return_thrust_loss_est_mean": float(est[ret].mean()) if len(ret) else math.nan,
        "landing_soe_max": float(land_soe.max()) if len(land_soe) else math.nan,
        "landing_soe_min": float(land_soe.min()) if len(land_soe) else math.nan,
        "flight_time_first": float(flight[0]) if len(flight) else math.nan,
        "flight_time_mean": float(flight.mean()) if len(flight) else math.nan,
        "est_error_tracking_mean": float(err.mean()) if len(err) else math.nan,
        "est_error_tracking_p95": float(np.percentile(err, 95)) if len(err) else math.nan,
        "min_soe": float(np.min(soe)),
        "min_soe_airborne": float(np.min(soe[airborne])) if airborne.any() else math.nan,
        "t_gen_final": float(table["controller.t_gen"][-1]),
        "crashed": crashed,
        "emergency": emergency,
        "mission_status": status,
        "success": (not crashed) and (not emergency) and status != 2 and all(on_pad),
    }


#: The masters a campaign can fly its missions with: the runner (fmpy) with Gauss-Seidel
#: (controller first) or Jacobi coupling, and libcosim on QuadMission.ssp (Jacobi; the same
#: rows as ``runner-jacobi``, bit for bit, at about a third of its CPU time).
MASTERS = ("runner", "runner-jacobi", "libcosim")

#: The master a campaign uses unless told otherwise. The runner's Gauss-Seidel rows are the
#: reference; libcosim's equal the ``runner-jacobi`` rows, not these (same outcome counts,
#: continuous columns apart by the one-step coupling delay), so it is not the default.
DEFAULT_MASTER = "runner"


def run_mission(task: Mapping, t_end: float = 700.0, h: float = 0.002, every: int = 25,
                fmu_dir: str | os.PathLike | None = None, master: str = DEFAULT_MASTER) -> dict:
    """One mission in this process; returns the task's row (parameters and outcome).

    ``master`` is one of :data:`MASTERS`. A mission that fails (an FMU error, a bad
    parameter) gives a row with ``error`` set and the outcome columns empty, so one bad task
    never loses the campaign.
    """
    from .runner import run

    if master not in MASTERS:
        raise ValueError(f"master must be one of {MASTERS}, not {master!r}")
    task = dict(task)
    t_end = float(task.get("t_end", t_end))
    h = float(task.get("h", h))
    every = int(task.get("every", every))
    d = Path(fmu_dir) if fmu_dir else None
    row = {k: v for k, v in task.items()}
    t0 = time.perf_counter()
    try:
        params = fmu_parameters(task)
        if master == "libcosim":
            from .libcosim_master import run_ssp

            ssp = (d if d else _fmu("QuadPlant").parent) / "QuadMission.ssp"
            table = run_ssp(ssp, t_end=t_end, h=h, parameters=params, record=RECORD,
                            every=every)
        else:
            fmus = {n: (d / f"{m}.fmu" if d else _fmu(m))
                    for n, m in (("controller", "QuadController"), ("plant", "QuadPlant"))}
            scheme = "jacobi" if master == "runner-jacobi" else "gauss-seidel"
            table = run(fmus, t_end=t_end, h=h, record=RECORD, every=every,
                        parameters=params, order=["controller", "plant"], scheme=scheme)
        pad = (float(params["plant"].get("pad.x", 0.0)), float(params["plant"].get("pad.y", 0.0)))
        row.update(summarize(table, pad, float(params["plant"].get("pad.radius", 0.3))))
        row["error"] = ""
    except Exception as e:  # the row says what went wrong
        row.update({c: None for c in OUTCOME_COLUMNS})
        row["error"] = f"{type(e).__name__}: {e}"
        row["success"] = False
    row["wall_s"] = time.perf_counter() - t0
    return row


def _fmu(model: str) -> Path:
    from .fmus import fmu_path

    return fmu_path(model)


def run_isolated(task: Mapping, t_end: float = 700.0, h: float = 0.002, every: int = 25,
                 fmu_dir: str | None = None, timeout: float | None = None,
                 master: str = DEFAULT_MASTER) -> dict:
    """:func:`run_mission` in a fresh Python process (``python -m quadsim.campaign one``).

    The task goes in as JSON on stdin and the row comes back as JSON on stdout. A process
    that dies (an FMU's segfault), fails or exceeds ``timeout`` seconds gives a row with
    ``error`` saying so.
    """
    payload = json.dumps({"task": dict(task), "t_end": t_end, "h": h, "every": every,
                          "fmu_dir": str(fmu_dir) if fmu_dir else None, "master": master})
    env = dict(os.environ)
    pkg_parent = str(Path(__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join([pkg_parent] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    t0 = time.perf_counter()
    error = None
    try:
        p = subprocess.run([sys.executable, "-m", "quadsim.campaign", "one"], input=payload,
                           capture_output=True, text=True, env=env, timeout=timeout)
        if p.returncode == 0:
            return json.loads(p.stdout.strip().splitlines()[-1])
        error = (f"the mission process exited with status {p.returncode}: "
                 f"{p.stderr.strip()[-500:]}")
    except subprocess.TimeoutExpired:
        error = f"the mission did not finish within the timeout of {timeout} s"
    row = dict(task)
    row.update({c: None for c in OUTCOME_COLUMNS})
    row.update(error=error, success=False, wall_s=time.perf_counter() - t0)
    return row


# -- task sets ----------------------------------------------------------------------------

def grid(**axes: Sequence) -> list[dict]:
    """The cartesian product of the axes: ``grid(discharge_factor=[1, 1.7], seed=[1, 2])``.
    A scalar is a fixed value."""
    names = list(axes)
    values = [v if isinstance(v, (list, tuple, np.ndarray)) else [v] for v in axes.values()]
    tasks = [dict(zip(names, combo)) for combo in itertools.product(*values)]
    for i, t in enumerate(tasks):
        t["task"] = i
    return tasks


def random_draws(n: int, draw_seed: int = 0, **axes) -> list[dict]:
    """``n`` tasks drawn at random: an axis given as ``(low, high)`` floats is uniform, a
    list is a choice among its values, a scalar is fixed. Integer knobs (seed, trajectory,
    controller, return_policy) given as ``(low, high)`` draw integers in [low, high].
    ``draw_seed`` seeds the draws (``seed`` is the R0-noise knob)."""
    rng = np.random.default_rng(draw_seed)
    tasks = []
    for i in range(n):
        t = {"task": i}
        for k, v in axes.items():
            if isinstance(v, tuple) and len(v) == 2:
                lo, hi = v
                t[k] = int(rng.integers(lo, hi + 1)) if k in INTEGER_KNOBS else float(rng.uniform(lo, hi))
            elif isinstance(v, list):
                t[k] = v[int(rng.integers(len(v)))]
            else:
                t[k] = v
        tasks.append(t)
    return tasks


# -- the campaign -------------------------------------------------------------------------

def _task(task, t_end, h, every, fmu_dir, isolate, timeout, master=DEFAULT_MASTER):
    if isolate:
        return run_isolated(task, t_end, h, every, fmu_dir, timeout, master)
    return run_mission(task, t_end, h, every, fmu_dir, master)


def run_campaign(tasks: Iterable[Mapping], *, t_end: float = 700.0, h: float = 0.002,
                 every: int = 25, scheduler: str | None = None, n_workers: int | None = None,
                 isolate: bool = True, timeout: float | None = None,
                 fmu_dir: str | os.PathLike | None = None, progress: bool = True,
                 out: str | os.PathLike | None = None, master: str = DEFAULT_MASTER):
    """Runs every task on Dask and returns the results as a pandas DataFrame, one row per
    task in task order.

    ``scheduler`` is the address of a running Dask scheduler (``tcp://host:8786``); without
    it a :class:`distributed.LocalCluster` with ``n_workers`` single-threaded worker
    processes (default: the number of CPUs) is started and closed. On a cluster the workers
    need this package importable and the FMUs at ``fmu_dir`` (default: the directory
    fmu_build writes, ``$QUADFMU_FMU_DIR``). ``master`` is one of :data:`MASTERS`
    (``libcosim`` needs QuadMission.ssp in ``fmu_dir``). With ``out``, writes
    ``results.csv``, ``results.parquet`` and the summary plots there.
    """
    if master not in MASTERS:
        raise ValueError(f"master must be one of {MASTERS}, not {master!r}")
    import pandas as pd
    from distributed import Client, LocalCluster, as_completed
    from tqdm.auto import tqdm

    tasks = [dict(t, task=t.get("task", i)) for i, t in enumerate(tasks)]
    ids = [t["task"] for t in tasks]
    if len(set(ids)) != len(ids):
        raise ValueError(f"task ids must be unique (they key the results): {sorted(ids)}")
    if fmu_dir is None:
        from .fmus import fmu_dir as default_dir

        fmu_dir = default_dir()
    fmu_dir = str(Path(fmu_dir).resolve())
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=n_workers or os.cpu_count(), threads_per_worker=1,
                               processes=True, dashboard_address=None)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    rows = []
    try:
        futures = [client.submit(_task, t, t_end, h, every, fmu_dir, isolate, timeout, master,
                                 pure=False, key=f"mission-{t['task']}") for t in tasks]
        bar = tqdm(total=len(futures), desc="missions", unit="mission", disable=not progress)
        for f in as_completed(futures):
            rows.append(f.result())
            bar.update(1)
        bar.close()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    df = pd.DataFrame(rows).sort_values("task").reset_index(drop=True)
    params = [c for c in df.columns if c not in OUTCOME_COLUMNS]
    df = df[params + [c for c in OUTCOME_COLUMNS if c in df.columns]]
    if out is not None:
        write_results(df, out)
    return df


def write_results(df, out) -> list[Path]:
    """``results.csv``, ``results.parquet``, the summary plots and the table by return
    policy and discharge factor (``policies.md``, :func:`policy_table`) in ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    csv_frame(df).to_csv(out / "results.csv", index=False, float_format="%.9g")
    df.to_parquet(out / "results.parquet", index=False)
    table = out / "policies.md"
    table.write_text(policy_table(df))
    return [out / "results.csv", out / "results.parquet"] + plot_summary(df, out) + [table]


def _span(values, digits: int) -> str:
    """``lo-hi`` (or one value) of the finite values, ``-`` without any."""
    v = [float(x) for x in values if x is not None and np.isfinite(float(x))]
    if not v:
        return "-"
    lo, hi = f"{min(v):.{digits}f}", f"{max(v):.{digits}f}"
    return lo if lo == hi else f"{lo}-{hi}"


def policy_table(df) -> str:
    """The missions by return policy and discharge factor, as a Markdown table: the
    landings on the pad of all landings, the SOE at the landings, the flight time of the
    first cycle and the mean over each mission's cycles, the time of the first return, the
    smallest SOE in flight, the missions that ended with an emergency landing off the pad
    (``mission_status`` 2) and the crashes. Ranges are over the missions of a row (the
    seeds); a mission that failed to run counts in ``missions`` only."""
    d = df.copy()
    if "discharge_factor" not in d:
        d["discharge_factor"] = 1.0
    if "return_policy" not in d:
        d["return_policy"] = DEFAULTS["return_policy"]
    names = {0: "thrust loss", 1: "voltage"}
    lines = ["| policy | factor | missions | on the pad / landings | SOE at landing | "
             "flight time, first cycle (s) | flight time per cycle, mean (s) | "
             "first return (s) | smallest SOE in flight | ended off the pad | crashes |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for (pol, f), g in d.groupby(["return_policy", "discharge_factor"]):
        ran = g[g["error"].astype(str) == ""] if "error" in g else g
        lines.append(
            f"| {names.get(int(pol), pol)} | {f:g} | {len(g)} | "
            f"{int(ran['landings_on_pad'].sum())} / {int(ran['landings'].sum())} | "
            f"{_span(ran['landing_soe_min'].tolist() + ran['landing_soe_max'].tolist(), 3)} | "
            f"{_span(ran['flight_time_first'], 1)} | {_span(ran['flight_time_mean'], 1)} | "
            f"{_span(ran['t_first_return'], 0)} | {_span(ran['min_soe_airborne'], 3)} | "
            f"{int((ran['mission_status'] == 2).sum())} | {int(ran['crashed'].astype(bool).sum())} |")
    return "\n".join(lines) + "\n"


def csv_frame(df):
    """The table as written to CSV: boolean columns (``crashed``, ``emergency``,
    ``success``; empty for a mission that did not run) as 0/1, integer columns that hold an
    empty value as integers with an empty cell, not as floats."""
    import pandas as pd

    d = df.copy()
    for c in d.columns:
        col = d[c]
        vals = col.dropna()
        if col.dtype == bool or (len(vals) and all(isinstance(v, (bool, np.bool_)) for v in vals)):
            d[c] = col.map(lambda v: "" if v is None or (isinstance(v, float) and math.isnan(v))
                           else int(bool(v)))
        elif col.dtype.kind == "f" and len(vals) and np.all(vals == np.round(vals)) \
                and c in INTEGER_COLUMNS:
            d[c] = col.astype(pd.Int64Dtype())
    return d


def plot_summary(df, out) -> list[Path]:
    """Success rate and landing thrust loss against the discharge factor, one line per
    return policy (``summary.png``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullLocator

    d = df.copy()
    if "discharge_factor" not in d:
        d["discharge_factor"] = 1.0
    if "return_policy" not in d:
        d["return_policy"] = DEFAULTS["return_policy"]
    names = {0: "thrust-loss policy", 1: "voltage policy"}
    # The first line is drawn wide and pale, the next ones narrower and dashed on top, so a
    # line that coincides with another stays visible.
    styles = [dict(color="tab:blue", marker="o", ls="-", lw=4.0, ms=9, alpha=0.55),
              dict(color="tab:orange", marker="s", ls="--", lw=1.6, ms=5, alpha=1.0),
              dict(color="tab:green", marker="^", ls=":", lw=1.2, ms=5, alpha=1.0)]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.8))
    factors = np.sort(d["discharge_factor"].unique())
    step = float(np.min(np.diff(factors))) if len(factors) > 1 else 1.0
    groups = list(d.groupby("return_policy"))
    per_point = []
    for k, (pol, g) in enumerate(groups):
        st = styles[k % len(styles)]
        label = names.get(int(pol), f"policy {pol}")
        by = g.groupby("discharge_factor")
        per_point.extend(by.size().tolist())
        sr = by["success"].mean()
        a1.plot(sr.index, sr.values, label=label, **st)
        ll = by["landing_thrust_loss_max"].agg(["mean", "min", "max"])
        dodge = (k - (len(groups) - 1) / 2) * 0.04 * step  # side by side, not on top
        a2.errorbar(ll.index + dodge, ll["mean"],
                    yerr=[ll["mean"] - ll["min"], ll["max"] - ll["mean"]], capsize=3,
                    label=label, **st)
    a1.set_xlabel("discharge factor (1 nominal)")
    a1.set_ylabel("success rate")
    a1.set_ylim(-0.05, 1.05)
    a1.set_title("Success rate", fontsize=11)
    a2.set_xlabel("discharge factor (1 nominal)")
    a2.set_ylabel("true thrust loss at the worst landing [-]")
    a2.set_title("Thrust loss at the worst landing of each mission", fontsize=11)
    if len(factors) > 1 and factors[0] > 0 and factors[-1] / factors[0] >= 4:
        # A sweep over a decade: a logarithmic axis keeps the fine steps near the nominal
        # discharge apart.
        ticks = [f for f in (1, 1.5, 2, 3, 5, 7, 10, 15, 20, 50, 100)
                 if factors[0] <= f <= factors[-1]]
        for a in (a1, a2):
            a.set_xscale("log")
            a.xaxis.set_minor_locator(NullLocator())
            a.set_xticks(ticks, [f"{t:g}" for t in ticks])
    for a in (a1, a2):
        a.grid(alpha=0.3)
        a.legend(fontsize=8, loc="best")
    n = (f"{min(per_point)}" if per_point and min(per_point) == max(per_point)
         else f"{min(per_point, default=0)}-{max(per_point, default=0)}")
    fig.text(0.01, 0.01, f"{len(d)} missions, {n} per point. Success: no crash, no emergency, "
             "every landing on the pad. Right: mean over the missions of a point, bars from "
             "the smallest to the largest.", fontsize=8, color="0.3")
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    path = Path(out) / "summary.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return [path]


# -- command line -------------------------------------------------------------------------

def _axis(values, integer=False):
    if values is None:
        return None
    return [int(v) if integer else float(v) for v in values]


def main(argv=None, prog: str | None = None) -> int:
    if argv is None:
        argv = sys.argv[1:]
    if argv[:1] == ["one"]:  # a task of run_isolated: JSON in, JSON out
        job = json.loads(sys.stdin.read())
        row = run_mission(job["task"], job["t_end"], job["h"], job["every"], job["fmu_dir"],
                          job.get("master", DEFAULT_MASTER))
        print(json.dumps(row, default=lambda o: o.item() if hasattr(o, "item") else str(o)))
        return 0
    ap = Parser(prog=prog or "python -m quadsim.campaign",
                description=__doc__.splitlines()[0],
                epilog="Each knob takes one value or several; without a knob the default "
                       "mission's value is used.")
    sub = ap.add_subparsers(dest="how", required=True, metavar="grid|random")
    g = sub.add_parser("grid", help="every combination of the values given",
                       description="Every combination of the values given.")
    r = sub.add_parser("random", help="random draws: two values are a range, more a choice",
                       description="Random draws: two values of a real knob are a uniform "
                                   "range, otherwise the values are a choice.")
    r.add_argument("--n", type=integer(1), required=True, help="number of missions")
    r.add_argument("--draw-seed", type=integer(0), default=0,
                   help="seed of the draws (default 0)")
    for p in (g, r):
        p.add_argument("--discharge-factor", nargs="+", type=real(0.0, None, lo_open=True),
                       metavar="F", help="battery drain speed-up: 1 nominal (default), 1.7 "
                                         "drains 70%% faster than the calibration expects")
        p.add_argument("--seed", nargs="+", type=integer(0), metavar="K",
                       help="seeds of the R0 noise of eq. (5) (default 1)")
        p.add_argument("--wind", nargs="+", type=real(), metavar="N",
                       help="constant wind force along north, N (default 0)")
        p.add_argument("--wind-y", nargs="+", type=real(), metavar="N",
                       help="constant wind force along east, N (default 0)")
        p.add_argument("--trajectory", nargs="+", type=code(TRAJECTORIES), metavar="CODE",
                       help=f"reference path: {codes(TRAJECTORIES, DEFAULTS['trajectory'])}")
        p.add_argument("--controller", nargs="+", type=code(CONTROLLERS), metavar="CODE",
                       help=f"position control law: {codes(CONTROLLERS, DEFAULTS['controller'])}")
        p.add_argument("--return-policy", nargs="+", type=code(RETURN_POLICIES), metavar="CODE",
                       help="when to fly home: 0 thrust-loss (the paper; default), "
                            "1 voltage (PX4-like)")
        p.add_argument("--soe-init", nargs="+", type=real(0.0, 1.0), metavar="SOE",
                       help="state of energy at the start, 0..1 (default 1: full)")
        p.add_argument("--area", nargs="+", choices=AREAS, metavar="AREA",
                       help="where the trajectory flies: near (next to the pad; default) or "
                            "far (a 60 m x 40 m survey 20 m away, a 20 m circle 40 m away)")
        p.add_argument("--t-end", type=real(0.0, None, "s", lo_open=True), default=700.0,
                       metavar="S", help="simulated seconds per mission (default 700)")
        p.add_argument("--h", type=step, default=0.002, metavar="S",
                       help=f"communication step, s, from {H_MIN:g} to {H_MAX:g} "
                            "(default 0.002)")
        p.add_argument("--scheduler", metavar="ADDRESS",
                       help="address of a Dask scheduler, tcp://host:8786 (default: a "
                            "LocalCluster on this machine)")
        p.add_argument("--workers", type=integer(1), metavar="N",
                       help="LocalCluster worker processes (default: one per CPU)")
        p.add_argument("--timeout", type=real(0.0, None, "s", lo_open=True), metavar="S",
                       help="wall seconds after which a mission is abandoned (default: none)")
        p.add_argument("--master", choices=MASTERS, default=DEFAULT_MASTER,
                       help="runner (fmpy, Gauss-Seidel; default), runner-jacobi, or libcosim "
                            "(QuadMission.ssp, Jacobi: the rows of runner-jacobi, about 3x "
                            "faster)")
        p.add_argument("--in-worker", action="store_true",
                       help="run missions in the worker processes instead of one process each")
        p.add_argument("--fmu-dir", metavar="DIR",
                       help="directory of the FMUs (default $QUADFMU_FMU_DIR or target/fmu)")
        p.add_argument("--out", type=Path, metavar="DIR",
                       help="result folder (default out/campaign-grid or out/campaign-random)")
        p.add_argument("--force", action="store_true",
                       help="overwrite the results of an earlier campaign in the folder")
        p.add_argument("--no-progress", action="store_true", help="no progress bar")
    a = ap.parse_args(argv)
    axes = {"discharge_factor": _axis(a.discharge_factor), "seed": _axis(a.seed, True),
            "wind_x": _axis(a.wind), "wind_y": _axis(a.wind_y),
            "trajectory": _axis(a.trajectory, True), "controller": _axis(a.controller, True),
            "return_policy": _axis(a.return_policy, True), "soe_init": _axis(a.soe_init),
            "area": a.area}
    axes = {k: v for k, v in axes.items() if v is not None}
    if a.how == "grid":
        tasks = grid(**axes)
    else:
        categorical = {"trajectory", "controller", "return_policy", "area"}

        def spec(k, v):
            if len(v) == 1:
                return v[0]
            if len(v) == 2 and k not in categorical:
                return (v[0], v[1])
            return list(v)

        tasks = random_draws(a.n, a.draw_seed, **{k: spec(k, v) for k, v in axes.items()})
    out = a.out if a.out is not None else Path("out") / f"campaign-{a.how}"
    try:
        claim_folder(out, OUTPUTS, a.force)
    except UsageError as e:
        return fail(ap.prog, str(e))
    t0 = time.perf_counter()
    df = run_campaign(tasks, t_end=a.t_end, h=a.h, scheduler=a.scheduler, n_workers=a.workers,
                      isolate=not a.in_worker, timeout=a.timeout, fmu_dir=a.fmu_dir,
                      progress=not a.no_progress, master=a.master)
    written = write_results(df, out)
    wall = time.perf_counter() - t0
    failed = int((df["error"].astype(str) != "").sum())
    print(f"{len(df)} missions in {wall:.1f} s wall: success rate {df['success'].mean():.2f}, "
          f"{failed} failed to run")
    for f in written:
        print(f"wrote {f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
