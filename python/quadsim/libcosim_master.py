"""The SSP systems in libcosim (libcosimpy), recording a :class:`quadsim.runner.Table`.

libcosim steps the components of an SSP file with its fixed-step algorithm: every component
steps on the others' outputs of the previous step (Jacobi), in the calling thread when the
file's OSP annotation says ``numWorkerThreads="0"`` (both of the project's files do, with
``baseStepSize="0.002"``). It gives the same trajectories as the runner with
``scheme="jacobi"``, bit for bit (that scheme keeps libcosim's integer-nanosecond clock, so
both pass the FMUs the same step sizes), at about a third of the runner's CPU time per
step, which makes it the faster master for campaigns.

Example::

    from quadsim.libcosim_master import run_ssp
    t = run_ssp("target/fmu/QuadMission.ssp", t_end=150.0,
                parameters={"plant": {"battery.soe_init": 0.3}},
                record=["controller.mode", "plant.pos.z"])

Parameters are set as initial values (any variable, String ones included) over the SSP's
own parameter sets. libcosim gives no values before its first step, so the table starts
one sample interval after the start (the runner's also has a row at the start time).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Iterable, Mapping

import numpy as np

from .runner import Table

#: The communication step of the SSP files' OSP annotation, s.
SSP_STEP = 0.002


def run_ssp(ssp: str | os.PathLike, t_end: float, h: float = SSP_STEP,
            parameters: Mapping[str, Mapping[str, object]] | None = None,
            record: Iterable[str] = (), every: int = 1) -> Table:
    """Runs the SSP system to ``t_end`` and returns the recorded ``"component.variable"``
    signals, sampled after every ``every``-th step of ``h``.

    With ``h`` equal to the files' annotated step (2 ms) libcosim uses the file's algorithm
    (no worker threads); another ``h`` makes libcosim build a fixed-step algorithm with its
    default worker pool, which is correct but several times slower on these FMUs.
    """
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    ssp = Path(ssp)
    if not ssp.is_file():
        raise FileNotFoundError(f"{ssp} does not exist: build the FMUs first "
                                "(scripts/build-fmus.sh)")
    if not (0.0 < h and np.isfinite(h)):
        raise ValueError(f"h must be a positive step in seconds, not {h}")
    log_output_level(CosimLogLevel.WARNING)  # first: the default traces every FMI call
    step_ns = int(round(h * 1e9))
    if abs(h - SSP_STEP) < 1e-12:
        ex = CosimExecution.from_ssp_file(ssp_path=str(ssp))
    else:
        ex = CosimExecution.from_ssp_file(ssp_path=str(ssp), step_size=step_ns)
    obs = CosimObserver.create_last_value()
    ex.add_observer(observer=obs)
    idx = {i.name.decode(): i.index for i in ex.slave_infos()}
    var = {u: {v.name.decode(): (v.reference, v.type) for v in ex.slave_variables(i)}
           for u, i in idx.items()}
    T = CosimVariableType
    names = {T.REAL.value: "Real", T.INTEGER.value: "Integer", T.BOOLEAN.value: "Boolean",
             T.STRING.value: "String"}

    def lookup(what: str, unit: str, name: str):
        if unit not in idx:
            raise KeyError(f"{what} '{unit}.{name}': {ssp.name} has no component '{unit}' "
                           f"(it has {sorted(idx)})")
        if name not in var[unit]:
            raise KeyError(f"{what} '{unit}.{name}': component '{unit}' has no variable "
                           f"'{name}'")
        return var[unit][name]

    setters = {T.REAL.value: (ex.real_initial_value, float),
               T.INTEGER.value: (ex.integer_initial_value, int),
               T.BOOLEAN.value: (ex.boolean_initial_value, bool),
               T.STRING.value: (ex.string_initial_value, str)}
    for unit, values in (parameters or {}).items():
        for name, value in values.items():
            ref, ty = lookup("parameter", unit, name)
            setter, conv = setters[ty]
            if not setter(idx[unit], ref, conv(value)):
                raise ValueError(f"libcosim refused {unit}.{name} = {value!r}")
    record = list(record)
    readers = {T.REAL.value: obs.last_real_values, T.INTEGER.value: obs.last_integer_values,
               T.BOOLEAN.value: obs.last_boolean_values}
    groups: dict = {}  # (component, type) -> [(column, reference)]: one read per group
    types = {}
    for r in record:
        unit, _, name = r.partition(".")
        ref, ty = lookup("record", unit, name)
        if ty not in readers:
            raise ValueError(f"record '{r}': only Real, Integer and Boolean can be recorded")
        groups.setdefault((idx[unit], ty), []).append((r, ref))
        types[r] = names[ty]
    n = int(round(t_end / h)) // every
    if n < 1:
        raise ValueError(f"t_end = {t_end} s is shorter than one sample ({every} x {h} s)")
    times = np.arange(1, n + 1) * (every * step_ns) / 1e9
    data = {r: np.empty(n) for r in record}
    for k in range(n):
        if not ex.simulate_until(target_time=(k + 1) * every * step_ns):
            raise RuntimeError(f"libcosim stopped with an error at t = {times[k]:.3f} s "
                               "(the FMUs' log says why)")
        for (i, ty), items in groups.items():
            vals = readers[ty](slave_index=i, variable_references=[ref for _, ref in items])
            for (r, _), v in zip(items, vals):
                data[r][k] = v
    t = Table(time=times, types=types)
    t.update(data)
    return t
