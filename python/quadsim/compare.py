"""The controller comparison of docs/controllers.md: PD, MRAC, CMRAC and PMRAC on the same
runs through fmpy.

``quadsim compare`` (or ``python -m quadsim.compare``) flies, for each controller, the
hover over the pad at z_traj (controller ``trajectory = 3``, ``mission_enabled = false``,
h = 2 ms, Gauss-Seidel) through four disturbances and writes into ``--out``
(``out/compare``):

- ``comparison.csv`` and ``comparison.md``: one row per (scenario, controller) with the peak
  position error, the settling time, the estimate's overshoot and its error;
- ``compare_<scenario>.png``: position error and estimate against the truth over time.

``--gate`` measures instead whether the adaptation gate ``adapt.max_axis_error`` is still
needed: the far lawnmower for 150 s with and without it, for several attitude gains and
rate limits (``gate.md``).

The adaptive laws run with their default gains: ``gamma_theta = 0`` derives each law's gain
for the same dominant estimation time constant ``adapt.tau`` = 1 s (crates/quad_control/src/tuning.rs),
with the same position gains.

Scenarios (each starts from a hover with the estimate converged, battery.soe_init = 0.9):

- ``drop``: a sudden 10% drop of thrust effectiveness (the plant's ``thrust.extra_loss``);
- ``battery``: the gradual loss of one battery cycle, from SOE 0.9 down to a 30% loss,
  compressed in time by ``battery.discharge_factor`` (the loss versus SOE is unchanged);
- ``r0_noise``: the internal resistance process of eq. (5) with 20 times the default
  diffusion (``battery.r0_sigma``), so the thrust loss wanders randomly;
- ``gust``: a discrete gust (:func:`gust_velocity`) through the plant's ``wind_force`` input.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .cliutil import Parser, claim_folder, fail, real
from .fmus import fmu_path
from .runner import CoSimulation

H = 0.002
CONTROLLERS = {0: "pd", 2: "mrac", 3: "cmrac", 4: "pmrac"}
ADAPTIVE = (2, 3, 4)
SCENARIOS = ("drop", "battery", "r0_noise", "gust")

#: Position error band for the settling time (m), and the estimate band (normalized loss).
POS_BAND = 0.01
EST_BAND = 0.01

RECORD = ["plant.pos.x", "plant.pos.y", "plant.pos.z", "plant.thrust_loss",
          "plant.battery.soe", "plant.crashed", "controller.ref.pos.x",
          "controller.ref.pos.y", "controller.ref.pos.z", "controller.theta_hat",
          "controller.thrust_loss_est", "controller.mode", "controller.thrust_cmd"]

# --------------------------------------------------------------------------------------
# Gust model
# --------------------------------------------------------------------------------------

#: ISA sea-level density (kg/m^3) and the troposphere constants of crates/quad_physics/src/plant/atmosphere.rs.
RHO0, T0, LAPSE, DENSITY_EXPONENT = 1.225, 288.15, 0.0065, 4.255876


def density(h: float) -> float:
    """Air density at ``h`` m above the ground, the plant's formula (atmosphere.rs)."""
    h = min(max(h, 0.0), 11000.0)
    return RHO0 * (1.0 - LAPSE * h / T0) ** DENSITY_EXPONENT


@dataclass(frozen=True)
class Gust:
    """A discrete gust of the MIL-F-8785C shape, in time for a hovering vehicle.

    Each component rises as ``(v_m / 2) (1 - cos(pi (t - start) / rise))`` to its peak
    ``v_m`` over ``rise`` seconds (MIL-F-8785C's gust length d_m crossed at the gust's
    convection speed V: rise = d_m / V), holds ``hold`` seconds, and decays along the
    mirrored 1-cosine over ``rise`` seconds. The force on the airframe is the quasi-steady
    drag of the wind relative to the vehicle at rest, ``F = 0.5 rho C_D A |w| w``, with
    ``C_D A`` per axis (``drag_area``: horizontal, ``drag_area_z``: vertical)."""

    speed: tuple = (8.0, 0.0, 4.0)     # peak wind velocity, NED (m/s): north and down
    start: float = 2.0                 # s after the disturbance time
    rise: float = 1.0                  # s
    hold: float = 2.0                  # s
    drag_area: float = 0.01            # m^2, the plant's power.drag_area
    drag_area_z: float = 0.04          # m^2, seen from above (frame and rotor disks)

    def shape(self, t: float) -> float:
        """0 .. 1: the gust's profile at time ``t`` (s, from the disturbance time)."""
        s = t - self.start
        if s <= 0.0:
            return 0.0
        if s < self.rise:
            return 0.5 * (1.0 - math.cos(math.pi * s / self.rise))
        s -= self.rise
        if s <= self.hold:
            return 1.0
        s -= self.hold
        if s < self.rise:
            return 0.5 * (1.0 + math.cos(math.pi * s / self.rise))
        return 0.0

    def velocity(self, t: float) -> np.ndarray:
        return np.asarray(self.speed, dtype=float) * self.shape(t)

    def force(self, t: float, altitude: float) -> np.ndarray:
        """Drag force (N, NED) at time ``t`` and ``altitude`` m above the ground."""
        w = self.velocity(t)
        area = np.array([self.drag_area, self.drag_area, self.drag_area_z])
        return 0.5 * density(altitude) * area * np.abs(w) * w

    @property
    def duration(self) -> float:
        return self.start + 2.0 * self.rise + self.hold


def gust_velocity(t: float, gust: Gust | None = None) -> np.ndarray:
    """The default gust's wind velocity (m/s, NED) at ``t``."""
    return (gust or Gust()).velocity(t)


# --------------------------------------------------------------------------------------
# Runs
# --------------------------------------------------------------------------------------

@dataclass
class Lengths:
    """Durations (s) of the phases of the runs; :data:`SHORT` for the tests."""

    settle: float = 25.0       # hover before the disturbance (estimate converged)
    after: float = 20.0        # after the drop / the gust
    battery: float = 200.0     # at most, for the compressed battery cycle
    discharge: float = 4.0    # battery.discharge_factor during it
    noise: float = 40.0        # the R0-noise hover


FULL = Lengths()
SHORT = Lengths(settle=14.0, after=10.0, battery=60.0, discharge=10.0, noise=20.0)

SOE_INIT = 0.9
DROP = 0.10
R0_SIGMA_FACTOR = 20.0
R0_SEED = 3
#: The battery run ends at this true thrust loss.
BATTERY_END = 0.30


@dataclass
class Run:
    scenario: str
    code: int
    t0: float                  # disturbance time
    r: dict = field(repr=False)

    @property
    def name(self) -> str:
        return CONTROLLERS[self.code]


def _sim(code: int, plant: dict | None = None) -> CoSimulation:
    return CoSimulation(
        {"controller": fmu_path("QuadController"), "plant": fmu_path("QuadPlant")},
        parameters={"controller": {"trajectory": 3, "controller": code,
                                   "mission_enabled": False},
                    "plant": {"battery.soe_init": SOE_INIT, **(plant or {})}},
        order=["controller", "plant"])


def _join(a, b) -> dict:
    return {k: np.concatenate([a[k], b[k][1:]]) for k in a}


def fly(scenario: str, code: int, lengths: Lengths = FULL, gust: Gust | None = None) -> Run:
    """One run of ``scenario`` with controller ``code``; records every 10 ms."""
    every = 5
    if scenario == "drop":
        with _sim(code) as sim:
            a = sim.run(lengths.settle, H, RECORD, every=every)
            sim.units["plant"].set({"thrust.extra_loss": DROP})
            b = sim.run(lengths.settle + lengths.after, H, RECORD, every=every)
        return Run(scenario, code, lengths.settle, _join(a, b))
    if scenario == "battery":
        with _sim(code) as sim:
            a = sim.run(lengths.settle, H, RECORD, every=every)
            sim.units["plant"].set({"battery.discharge_factor": lengths.discharge})
            # Until the true loss reaches BATTERY_END (the mission's dT_crit is 0.35), in
            # pieces of 0.25 s, at most lengths.battery seconds.
            t_end = lengths.settle + lengths.battery
            pieces = [a]
            while sim.time < t_end - 1e-9:
                b = sim.run(min(sim.time + 0.25, t_end), H, RECORD, every=every)
                pieces.append({k: v[1:] for k, v in b.items()})
                if b["plant.thrust_loss"][-1] >= BATTERY_END:
                    break
        r = {k: np.concatenate([p[k] for p in pieces]) for k in a}
        return Run(scenario, code, lengths.settle, r)
    if scenario == "r0_noise":
        sigma = R0_SIGMA_FACTOR * 1e-4
        with _sim(code, {"battery.r0_sigma": sigma, "battery.seed": R0_SEED}) as sim:
            r = sim.run(lengths.settle + lengths.noise, H, RECORD, every=every)
        return Run(scenario, code, lengths.settle, dict(r))
    if scenario == "gust":
        g = gust or Gust()
        with _sim(code) as sim:
            a = sim.run(lengths.settle, H, RECORD, every=every)
            plant = sim.units["plant"]
            t0 = lengths.settle

            def blow(s):
                f = g.force(s.time - t0, -plant.get("pos.z"))
                plant.set({"wind_force.x": f[0], "wind_force.y": f[1], "wind_force.z": f[2]})

            blow(sim)
            b = sim.run(lengths.settle + max(lengths.after, g.duration + 5.0), H, RECORD,
                        every=every, callback=blow)
        return Run(scenario, code, t0, _join(a, b))
    raise ValueError(f"scenario '{scenario}' is not one of {', '.join(SCENARIOS)}")


# --------------------------------------------------------------------------------------
# Figures of merit
# --------------------------------------------------------------------------------------

def settle_time(t, err, band, t0) -> float:
    """Time after ``t0`` from which ``|err| < band`` to the end; inf if never."""
    w = t >= t0
    tw, ew = t[w], np.abs(err[w])
    bad = np.nonzero(ew >= band)[0]
    if len(bad) == 0:
        return 0.0
    if bad[-1] + 1 >= len(tw):
        return math.inf
    return float(tw[bad[-1] + 1] - t0)


def position_error(r: dict) -> np.ndarray:
    """|p - p_r| (m), the distance to the reference point."""
    return np.sqrt(sum((r[f"plant.pos.{a}"] - r[f"controller.ref.pos.{a}"]) ** 2
                       for a in "xyz"))


def metrics(run: Run) -> dict:
    """Peak position error, settling time, estimate overshoot and estimate error after the
    disturbance time.

    - ``peak_pos``: max |p - p_r| (m);
    - ``settle``: time until |p - p_r| < 1 cm for good (s; drop and gust only);
    - ``est_overshoot``: how far the estimate goes past the true loss in the direction of
      the change, as a fraction of the change (drop, gust: the step of the true loss; the
      gust changes no loss, so there it is the largest false loss, as a loss fraction);
    - ``est_settle``: time until |thrust_loss_est - thrust_loss| < 0.01 for good (s; not
      for the battery cycle, whose loss keeps moving);
    - ``est_rms``, ``est_max``: RMS and max |thrust_loss_est - thrust_loss| after the
      disturbance (after ``est_settle`` is not excluded: the whole window counts).
    """
    r, t = run.r, run.r["time"]
    w = t >= run.t0
    e = position_error(r)
    loss, est = r["plant.thrust_loss"], r["controller.thrust_loss_est"]
    err = est - loss
    out = dict(scenario=run.scenario, controller=run.name,
               peak_pos=float(e[w].max()),
               rms_pos=float(np.sqrt(np.mean(e[w] ** 2))),
               settle=(settle_time(t, e, POS_BAND, run.t0)
                       if run.scenario in ("drop", "gust") else math.nan),
               crashed=bool(np.any(r["plant.crashed"])))
    if run.code not in ADAPTIVE:
        out.update(est_overshoot=math.nan, est_settle=math.nan, est_rms=math.nan,
                   est_max=math.nan)
        return out
    if run.scenario == "drop":
        before = loss[t < run.t0][-1]
        step = loss[-1] - before
        out["est_overshoot"] = max(0.0, float(np.max(err[w]))) / step
    elif run.scenario == "gust":
        out["est_overshoot"] = float(np.max(np.abs(err[w])))
    else:
        out["est_overshoot"] = math.nan
    # A settling time exists where the truth stops moving: not in the battery cycle.
    out["est_settle"] = (settle_time(t, err, EST_BAND, run.t0)
                         if run.scenario != "battery" else math.nan)
    out["est_rms"] = float(np.sqrt(np.mean(err[w] ** 2)))
    out["est_max"] = float(np.max(np.abs(err[w])))
    return out


COLUMNS = [("scenario", "scenario", "{}"), ("controller", "controller", "{}"),
           ("peak_pos", "peak |p - p_r| (mm)", "{:.1f}"),
           ("rms_pos", "RMS |p - p_r| (mm)", "{:.2f}"),
           ("settle", "settle to 1 cm (s)", "{:.2f}"),
           ("est_overshoot", "estimate overshoot", "{:.3f}"),
           ("est_settle", "estimate to 0.01 (s)", "{:.2f}"),
           ("est_rms", "RMS est. error", "{:.4f}"),
           ("est_max", "max est. error", "{:.4f}")]
_MM = {"peak_pos", "rms_pos"}


def _cell(key, fmt, value) -> str:
    if isinstance(value, float):
        if math.isnan(value):
            return "-"
        if math.isinf(value):
            return "never"
        if key in _MM:
            value *= 1e3
    return fmt.format(value)


def markdown_table(rows: list[dict]) -> str:
    head = "| " + " | ".join(c[1] for c in COLUMNS) + " |"
    sep = "|" + "|".join("---" for _ in COLUMNS) + "|"
    lines = [head, sep]
    for m in rows:
        lines.append("| " + " | ".join(_cell(k, f, m[k]) for k, _, f in COLUMNS) + " |")
    return "\n".join(lines) + "\n"


def compare(scenarios=SCENARIOS, codes=tuple(CONTROLLERS), lengths: Lengths = FULL):
    """Flies every (scenario, controller); returns ``(runs, rows)``."""
    runs, rows = [], []
    for s in scenarios:
        for c in codes:
            run = fly(s, c, lengths)
            runs.append(run)
            rows.append(metrics(run))
    return runs, rows


# --------------------------------------------------------------------------------------
# Figures and files
# --------------------------------------------------------------------------------------

TITLES = {"drop": "sudden 10% thrust drop", "battery": "gradual loss of a battery cycle "
          "(time compressed)", "r0_noise": "R0 noise (20x diffusion)",
          "gust": "discrete gust (8 m/s north, 4 m/s down)"}
COLORS = {"pd": "0.5", "mrac": "tab:blue", "cmrac": "tab:orange", "pmrac": "tab:green"}


def figure(runs: list[Run], scenario: str, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sel = [r for r in runs if r.scenario == scenario]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    lo = -5.0 if scenario in ("drop", "gust") else -2.0
    for run in sel:
        t = run.r["time"] - run.t0
        w = t >= lo
        ax1.plot(t[w], position_error(run.r)[w] * 1e3, color=COLORS[run.name],
                 label=run.name)
        if run.code in ADAPTIVE:
            ax2.plot(t[w], run.r["controller.thrust_loss_est"][w], color=COLORS[run.name],
                     label=f"{run.name} estimate")
    truth = sel[0].r
    t = truth["time"] - sel[0].t0
    ax2.plot(t[t >= lo], truth["plant.thrust_loss"][t >= lo], "k--", lw=1, label="true loss")
    ax1.set_xlim(lo, t[-1])
    ax1.set_ylabel("|p - p_r| (mm)")
    ax1.set_title(f"Hover, {TITLES[scenario]}: position error")
    ax1.legend(loc="upper right")
    ax1.grid(alpha=0.3)
    ax2.set_ylabel("thrust loss")
    ax2.set_xlabel("time from the disturbance (s)")
    ax2.set_title("thrust_loss_est against the plant's thrust_loss")
    ax2.legend(loc="best", fontsize=8)
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write(runs, rows, out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    files = []
    with open(out / "comparison.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=[c[0] for c in COLUMNS] + ["crashed"])
        w.writeheader()
        for m in rows:
            w.writerow({k: m[k] for k in w.fieldnames})
    files.append(out / "comparison.csv")
    (out / "comparison.md").write_text(markdown_table(rows))
    files.append(out / "comparison.md")
    for s in sorted({r.scenario for r in runs}, key=SCENARIOS.index):
        p = out / f"compare_{s}.png"
        figure(runs, s, p)
        files.append(p)
    return files


# --------------------------------------------------------------------------------------
# Is the adaptation gate needed?
# --------------------------------------------------------------------------------------

#: (controller code, att.k, omega_max, adapt.max_axis_error) of the gate measurement.
#: The defaults: att.k = 38 1/s (time-scale separation), the gate sqrt(0.02) = 0.14 rad; 10 rad
#: is no gate. The earlier attitude gain 12 1/s and a faster rate limit for comparison.
GATE_CASES = [(c, 38.0, 3.5, gate) for c in ADAPTIVE for gate in (0.14, 10.0)] + [
    (c, 12.0, 3.5, 10.0) for c in ADAPTIVE] + [(2, 38.0, 10.0, 10.0)]
GATE_RECORD = ["plant.thrust_loss", "plant.crashed", "controller.thrust_loss_est",
               "controller.mode", "controller.tracking_error"]


def gate_run(code: int, att_k: float, omega_max: float, gate: float,
             t_end: float = 150.0) -> dict:
    """The far lawnmower (:mod:`quadsim.scenarios`, soe_init 0.9) with the given attitude
    gain, rate limit and adaptation gate (10 rad: no gate); the estimate error after take-off
    (t > 5 s) and whether the plant crashed."""
    from .scenarios import area_parameters

    with CoSimulation(
            {"controller": fmu_path("QuadController"), "plant": fmu_path("QuadPlant")},
            parameters={"controller": {"controller": code, "trajectory": 1, "att.k": att_k,
                                       "omega_max": omega_max,
                                       "adapt.max_axis_error": gate,
                                       **area_parameters(1, "far")},
                        "plant": {"battery.soe_init": SOE_INIT}},
            order=["controller", "plant"]) as sim:
        r = sim.run(t_end, H, GATE_RECORD, every=5)
    t = r["time"]
    err = np.abs(r["controller.thrust_loss_est"] - r["plant.thrust_loss"])[t > 5.0]
    crashed = np.nonzero(r["plant.crashed"])[0]
    return dict(controller=CONTROLLERS[code], att_k=att_k, omega_max=omega_max, gate=gate,
                est_max=float(err.max()), est_p95=float(np.percentile(err, 95)),
                crash_time=float(t[crashed[0]]) if len(crashed) else math.nan)


def gate_table(rows: list[dict]) -> str:
    lines = ["| controller | att.k (1/s) | omega_max (rad/s) | adapt.max_axis_error (rad) | "
             "max est. error | 95th pct | crash at (s) |", "|---|---|---|---|---|---|---|"]
    for g in rows:
        crash = "-" if math.isnan(g["crash_time"]) else f"{g['crash_time']:.1f}"
        lines.append(f"| {g['controller']} | {g['att_k']:g} | {g['omega_max']:g} | "
                     f"{g['gate']:g} | {g['est_max']:.4f} | {g['est_p95']:.4f} | {crash} |")
    return "\n".join(lines) + "\n"


def output_files(scenarios) -> list[str]:
    return ["comparison.csv", "comparison.md"] + [f"compare_{s}.png" for s in scenarios]


def main(argv=None, prog="quadsim compare") -> int:
    ap = Parser(prog=prog, description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("out/compare"),
                    help="folder for the table and the figures (default out/compare)")
    ap.add_argument("--scenario", action="append", choices=SCENARIOS,
                    help="only this scenario (repeatable; default all)")
    ap.add_argument("--short", action="store_true",
                    help="the shorter runs of the tests (tests/python/"
                         "test_controller_comparison.py)")
    ap.add_argument("--force", action="store_true", help="overwrite an existing result")
    ap.add_argument("--gate", action="store_true",
                    help="instead: is the adaptation gate needed? The far lawnmower with and "
                         "without adapt.max_axis_error (writes gate.md)")
    a = ap.parse_args(argv)
    if a.gate:
        try:
            claim_folder(a.out, ["gate.md"], a.force)
            text = gate_table([gate_run(*case) for case in GATE_CASES])
        except Exception as e:  # noqa: BLE001
            return fail(prog, str(e), 1)
        (a.out / "gate.md").write_text(text)
        print(f"wrote {a.out / 'gate.md'}\n{text}")
        return 0
    scenarios = tuple(a.scenario or SCENARIOS)
    try:
        claim_folder(a.out, output_files(scenarios), a.force)
        runs, rows = compare(scenarios, lengths=SHORT if a.short else FULL)
    except Exception as e:  # noqa: BLE001 (one clear line for the user)
        return fail(prog, str(e), 1)
    for p in write(runs, rows, a.out):
        print(f"wrote {p}")
    print(markdown_table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
