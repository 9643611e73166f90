"""The endurance-test calibration of the mission manager against any plant FMU.

The return threshold of the mission manager (eq. (44) of the paper: dT_M =
min(dT_M_max, dT_fun(K (T_batt - T_land - |Psi_perp| / v_M)))) rests on an endurance test:
hover at ``z_traj`` from a full battery until the thrust-loss estimate saturates, record
``thrust_loss_est(t)``, fit dT_fun (three cubic pieces) and read T_batt, the hover time at
which the fitted loss reaches 30 %. ``fmu_build`` does this natively for the default plant
and ships the result in ``QuadController.fmu`` (``resources/calibration.json``). A user
with another vehicle or battery (another plant FMU, other plant parameters, a third-party
battery FMU coupled to the plant) runs the same test through fmpy with this module:

1. :func:`endurance_record` flies QuadController.fmu (``trajectory = 3`` hover over the pad,
   ``mission_enabled = false``, ``controller = 4`` PMRAC) with the given plant FMU, coupled by
   equal names (:mod:`quadsim.runner`, Gauss-Seidel, controller first), and stops by the
   criteria of the native test (``crates/quad_models/src/calibration.rs``), checked after every communication
   step: the estimate reached 99.9 % of its projection bound ``theta_max / (m g +
   theta_max)``; or, once the vehicle has reached ``z_traj`` (within 0.1 m), it sank more
   than 0.5 m below it; or the plant's ``battery.soe`` reached 0 (when the plant has that
   output); or ``t_max``. It samples ``thrust_loss_est`` every ``sample`` seconds (the first
   sample one interval after the start, as natively).
2. :func:`write_record_csv` writes the record as CSV ``time,thrust_loss_est`` (header line,
   then one sample a line).
3. :func:`fit_record` fits it with the project's Rust fit (the same code that made the
   shipped calibration) by running, in the project directory::

       cargo run --release -q -p fmu_build -- calibrate --record FILE --out OUT.json

   and returns the path of the calibration JSON. The controller uses it through its
   ``calibration_file`` parameter (an absolute path, or relative to its resources).

:func:`calibrate` does the three steps. Example::

    from quadsim.calibration import calibrate
    cal_json = calibrate("my/QuadPlant.fmu", "out/calibration.json",
                         plant_parameters={"battery.energy": 30.0})
    # then: parameters={"controller": {"calibration_file": str(cal_json)}, ...}

Through fmpy a 2 ms step costs about 60 us, so the default endurance test (about 640 s of
hover) takes some 20-40 s of wall time; the fit needs a Rust toolchain (the first
``cargo run`` builds ``fmu_build``).
"""

from __future__ import annotations

import ctypes
import json
import os
import subprocess
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Mapping

import numpy as np

from .fmus import ROOT, fmu_path
from .runner import CoSimulation

#: The controller setup of the endurance test (as in crates/quad_models/src/calibration.rs).
HOVER_SETUP = {"trajectory": 3, "mission_enabled": False, "controller": 4}


@dataclass
class EnduranceRecord:
    """One endurance flight: sample times (s from the start), the controller's
    ``thrust_loss_est`` and the plant's true ``thrust_loss`` (when it has one), and why the
    flight ended."""

    times: np.ndarray
    losses: np.ndarray
    true_losses: np.ndarray | None
    end: str
    parameters: dict = field(default_factory=dict)


class _RealReader:
    """Reads Real variables of one unit with one raw fmi2GetReal call (fast per step)."""

    def __init__(self, unit, names: Iterable[str]):
        names = list(names)
        self.n = len(names)
        self.vr = (ctypes.c_uint * self.n)(*[unit.vr(v) for v in names])
        self.val = (ctypes.c_double * self.n)()
        self.fun = unit.slave.dll.fmi2GetReal
        self.component = unit.slave.component

    def __call__(self):
        status = self.fun(self.component, self.vr, self.n, self.val)
        if status > 1:
            raise RuntimeError(f"fmi2GetReal returned status {status}")
        return self.val


def endurance_record(plant_fmu: str | os.PathLike, controller_fmu: str | os.PathLike | None = None,
                     plant_parameters: Mapping[str, object] | None = None,
                     controller_parameters: Mapping[str, object] | None = None,
                     h: float = 0.002, t_max: float = 3600.0, sample: float = 0.1,
                     extra_fmus: Mapping[str, str | os.PathLike] | None = None,
                     extra_parameters: Mapping[str, Mapping[str, object]] | None = None,
                     connections: Iterable[tuple] = ()) -> EnduranceRecord:
    """Flies the endurance test (see the module documentation) and returns its record.

    ``extra_fmus`` (name -> path) and ``connections`` (``(src, out, dst, in)`` beyond equal
    names) couple more units, for example a battery FMU feeding the plant's
    ``ext_battery.*`` inputs (then set the plant's ``battery_source = 1``); they step after
    the controller and before the plant.
    """
    controller_fmu = controller_fmu or fmu_path("QuadController")
    fmus = {"controller": controller_fmu}
    fmus.update(extra_fmus or {})
    fmus["plant"] = plant_fmu
    cparams = dict(HOVER_SETUP)
    cparams.update(controller_parameters or {})
    params = {"controller": cparams, "plant": dict(plant_parameters or {})}
    params.update({k: dict(v) for k, v in (extra_parameters or {}).items()})
    every = max(1, int(round(sample / h)))
    times, losses, true_losses = [], [], []
    with CoSimulation(fmus, parameters=params, connections=connections,
                      order=list(fmus)) as sim:
        c, p = sim.units["controller"], sim.units["plant"]
        z_traj = float(c.get("z_traj"))
        theta_max, mass, g = (float(c.get(n)) for n in ("theta_max", "mass", "g"))
        est_max = theta_max / (mass * g + theta_max)
        has_soe = "battery.soe" in p.variables
        has_loss = "thrust_loss" in p.variables
        read_c = _RealReader(c, ["thrust_loss_est"])
        plant_vars = ["pos.z"] + (["battery.soe"] if has_soe else []) + \
            (["thrust_loss"] if has_loss else [])
        read_p = _RealReader(p, plant_vars)
        i_soe = plant_vars.index("battery.soe") if has_soe else None
        i_loss = plant_vars.index("thrust_loss") if has_loss else None
        n_max = int(round(t_max / h))
        airborne = False
        end = f"reached t_max = {t_max} s"
        for k in range(1, n_max + 1):
            sim.step(h)
            est = read_c()[0]
            pv = read_p()
            z = pv[0]
            if not airborne and abs(z - z_traj) < 0.1:
                airborne = True
            if k % every == 0:
                times.append(sim.time)
                losses.append(est)
                if has_loss:
                    true_losses.append(pv[i_loss])
            if est >= 0.999 * est_max:
                end = f"the estimate saturated at t = {sim.time:.1f} s"
                break
            if airborne and z - z_traj > 0.5:
                end = f"the vehicle could no longer hold altitude at t = {sim.time:.1f} s"
                break
            if has_soe and pv[i_soe] <= 0.0:
                end = f"the battery was empty at t = {sim.time:.1f} s"
                break
    return EnduranceRecord(np.asarray(times), np.asarray(losses),
                           np.asarray(true_losses) if has_loss else None, end, params)


def write_record_csv(record: EnduranceRecord, path: str | os.PathLike) -> Path:
    """Writes ``time,thrust_loss_est`` (header, then one sample a line; full precision)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as f:
        f.write("time,thrust_loss_est\n")
        for t, l in zip(record.times, record.losses):
            f.write(f"{float(t)!r},{float(l)!r}\n")
    return path


def fit_record(record_csv: str | os.PathLike, out_json: str | os.PathLike,
               project_dir: str | os.PathLike = ROOT, cargo: str = "cargo") -> Path:
    """Fits a ``time,thrust_loss_est`` CSV with the project's Rust fit::

        cargo run --release -q -p fmu_build -- calibrate --record FILE --out OUT.json

    run in ``project_dir``; returns the absolute path of the calibration JSON. Raises
    RuntimeError with cargo's output when the fit fails (for example a record whose loss
    never reaches 0.30)."""
    record_csv = Path(record_csv).resolve()
    out_json = Path(out_json).resolve()
    out_json.parent.mkdir(parents=True, exist_ok=True)
    cmd = [cargo, "run", "--release", "-q", "-p", "fmu_build", "--", "calibrate",
           "--record", str(record_csv), "--out", str(out_json)]
    r = subprocess.run(cmd, cwd=project_dir, capture_output=True, text=True)
    if r.returncode != 0 or not out_json.is_file():
        raise RuntimeError(f"{' '.join(cmd)} failed ({r.returncode}):\n{r.stdout}\n{r.stderr}")
    return out_json


def read_calibration(path: str | os.PathLike) -> dict:
    """The calibration JSON as a dict (``t_batt``, ``curve``, ``max_loss``, ...)."""
    return json.loads(Path(path).read_text())


def calibrate(plant_fmu: str | os.PathLike, out_json: str | os.PathLike,
              record_csv: str | os.PathLike | None = None, **kwargs) -> Path:
    """Endurance test with ``plant_fmu`` (keyword arguments as :func:`endurance_record`),
    record written to ``record_csv`` (default: ``out_json`` with the suffix ``.csv``), fit by
    :func:`fit_record`; returns the path of the calibration JSON."""
    out_json = Path(out_json)
    record_csv = Path(record_csv) if record_csv else out_json.with_suffix(".csv")
    rec = endurance_record(plant_fmu, **kwargs)
    write_record_csv(rec, record_csv)
    return fit_record(record_csv, out_json)


# -- command line -------------------------------------------------------------------------

def _assignment(text: str) -> tuple[str, object]:
    """``NAME=VALUE`` with VALUE a number, true/false or text."""
    import argparse

    name, eq, value = text.partition("=")
    if not eq or not name:
        raise argparse.ArgumentTypeError(f"{text!r} is not NAME=VALUE")
    v = value.strip()
    if v.lower() in ("true", "false"):
        return name, v.lower() == "true"
    for conv in (int, float):
        try:
            return name, conv(v)
        except ValueError:
            pass
    return name, v


def main(argv=None, prog: str | None = None) -> int:
    from .cliutil import H_MAX, H_MIN, Parser, UsageError, claim_folder, fail, real, step
    from .runner import FmuError

    ap = Parser(prog=prog or "python -m quadsim.calibration",
                description="Fly the endurance test with a plant FMU through fmpy and fit "
                            "the return threshold's loss curve and T_batt (eq. 44).")
    ap.add_argument("--plant", type=Path, metavar="FMU",
                    help="the plant FMU (default: target/fmu/QuadPlant.fmu)")
    ap.add_argument("--plant-param", type=_assignment, action="append", default=[],
                    metavar="NAME=VALUE", help="a plant parameter, e.g. battery.energy=33.3 "
                                               "(repeatable)")
    ap.add_argument("--controller-param", type=_assignment, action="append", default=[],
                    metavar="NAME=VALUE", help="a controller parameter, e.g. mass=1.2; give "
                                               "it the plant's mass and g (repeatable)")
    ap.add_argument("--record", type=Path, metavar="CSV",
                    help="fit this record 'time,thrust_loss_est' instead of flying")
    ap.add_argument("--h", type=step, default=0.002, metavar="S",
                    help=f"communication step, s, from {H_MIN:g} to {H_MAX:g} (default 0.002)")
    ap.add_argument("--t-max", type=real(0.0, None, "s", lo_open=True), default=3600.0,
                    metavar="S", help="longest hover, simulated s (default 3600)")
    ap.add_argument("--out", type=Path, default=Path("out/calibration"), metavar="DIR",
                    help="result folder: calibration.json and record.csv "
                         "(default out/calibration)")
    ap.add_argument("--force", action="store_true",
                    help="overwrite the results of an earlier calibration in the folder")
    a = ap.parse_args(argv)
    out_json = a.out / "calibration.json"
    try:
        if a.record is not None:
            if not a.record.is_file():
                raise UsageError(f"--record {a.record}: no such file")
            claim_folder(a.out, ["calibration.json"], a.force)
            written = [fit_record(a.record, out_json)]
        else:
            claim_folder(a.out, ["calibration.json", "record.csv"], a.force)
            plant = a.plant or fmu_path("QuadPlant")
            if not Path(plant).is_file():
                raise UsageError(f"--plant {plant}: no such file")
            rec = endurance_record(plant, plant_parameters=dict(a.plant_param),
                                   controller_parameters=dict(a.controller_param),
                                   h=a.h, t_max=a.t_max)
            print(f"endurance test: {rec.end}")
            csv = write_record_csv(rec, a.out / "record.csv")
            written = [csv, fit_record(csv, out_json)]
    except (UsageError, FileNotFoundError, FmuError, KeyError) as e:
        return fail(ap.prog, str(e).strip("'\""))
    except RuntimeError as e:
        return fail(ap.prog, " ".join(str(e).split()), 1)
    cal = read_calibration(out_json)
    print(f"T_batt = {cal.get('t_batt', float('nan')):.2f} s")
    for f in written:
        print(f"wrote {f}")
    print(f"use it with the controller parameter calibration_file={out_json.resolve()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
