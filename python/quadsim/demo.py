"""The README's main command: the default mission through fmpy, with CSV and plots.

``python -m quadsim.demo --out out`` couples QuadController.fmu and QuadPlant.fmu (equal
names, Gauss-Seidel, h = 2 ms), flies the lawnmower surveillance pattern for several battery
cycles (return, land on the pad, recharge, take off, resume at the interruption point) and
writes, in the manner of the paper's Figures 8 to 10:

- ``mission.csv``: every recorded signal;
- ``path.png``: the path in the north-east plane with interruption and resume points;
- ``tgen_mode.png``: generalized time and mode over time;
- ``thrust_loss.png``: estimated and true thrust loss over consecutive missions.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from .fmus import fmu_path
from .runner import run

RECORD = [
    "plant.pos.x", "plant.pos.y", "plant.pos.z", "plant.thrust_loss", "plant.battery.soe",
    "plant.battery.voltage", "plant.power", "plant.on_ground", "plant.charge_count",
    "plant.crashed", "controller.mode", "controller.emergency", "controller.t_gen",
    "controller.thrust_loss_est", "controller.dT_M", "controller.ref.pos.x",
    "controller.ref.pos.y", "controller.ref.pos.z", "controller.tracking_error",
    "controller.return_count", "controller.mission_status", "controller.armed",
]


def fly(t_end: float, h: float, controller_params: dict | None = None,
        plant_params: dict | None = None, every: int = 25):
    """The closed loop controller + plant; returns the recorded table."""
    return run(
        {"controller": fmu_path("QuadController"), "plant": fmu_path("QuadPlant")},
        t_end=t_end, h=h, record=RECORD, every=every,
        parameters={"controller": controller_params or {}, "plant": plant_params or {}},
        order=["controller", "plant"],
    )


def segments(mode: np.ndarray):
    """(start, end) indices of the runs of mode == 1 (trajectory tracking)."""
    on = np.concatenate([[False], mode == 1, [False]])
    d = np.diff(on.astype(int))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1))


def plot(table, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = table["time"]
    mode = table["controller.mode"]
    x, y = table["plant.pos.x"], table["plant.pos.y"]
    fig, ax = plt.subplots(figsize=(7, 6))
    ax.plot(table["controller.ref.pos.y"], table["controller.ref.pos.x"], color="0.8", lw=3,
            label="reference p_r(t_gen)")
    ax.plot(y, x, lw=0.8, label="vehicle")
    segs = segments(mode)
    for k, (a, b) in enumerate(segs):
        if b < len(mode) - 1:  # the last run may just be where the record ends
            ax.plot(y[b], x[b], "rx", ms=9, label="interruption" if k == 0 else None)
        if k > 0:
            ax.plot(y[a], x[a], "go", mfc="none", ms=9, label="resume" if k == 1 else None)
    ax.plot(0, 0, "ks", ms=10, label="charging pad")
    ax.set_xlabel("east y [m]")
    ax.set_ylabel("north x [m]")
    ax.set_aspect("equal")
    ax.legend(loc="best", fontsize=8)
    ax.set_title("Path with interruptions and resumes (cf. Fig. 8)")
    fig.tight_layout()
    fig.savefig(out / "path.png", dpi=120)
    plt.close(fig)

    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(9, 5))
    a1.plot(t, table["controller.t_gen"])
    a1.set_ylabel("t_gen [s]")
    a2.step(t, mode, where="post")
    a2.set_ylabel("mode q")
    a2.set_yticks([-1, 0, 1, 2, 3, 4])
    a2.set_xlabel("time [s]")
    a1.set_title("Generalized time and active mode (cf. Fig. 9)")
    fig.tight_layout()
    fig.savefig(out / "tgen_mode.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(t, table["plant.thrust_loss"], label="true thrust loss 1 - lambda")
    ax.plot(t, table["controller.thrust_loss_est"], label="estimate theta_hat / (m g + theta_hat)")
    ax.plot(t, table["controller.dT_M"], "--", lw=0.8, label="return threshold dT_M")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("thrust loss [-]")
    ax.legend(fontsize=8)
    ax.set_title("Estimated and true thrust loss over consecutive missions (cf. Fig. 10)")
    fig.tight_layout()
    fig.savefig(out / "thrust_loss.png", dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out"))
    ap.add_argument("--t-end", type=float, default=2400.0, help="simulated seconds")
    ap.add_argument("--h", type=float, default=0.002, help="communication step [s]")
    ap.add_argument("--trajectory", type=int, default=1, help="0 circle, 1 lawnmower")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    table = fly(args.t_end, args.h, {"trajectory": args.trajectory})
    table.to_csv(args.out / "mission.csv")
    plot(table, args.out)
    charges = int(table["plant.charge_count"][-1])
    returns = int(table["controller.return_count"][-1])
    print(f"simulated {args.t_end:.0f} s: {returns} returns, {charges} recharges, "
          f"crashed: {bool(table['plant.crashed'][-1])}; wrote {args.out}/mission.csv and plots")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
