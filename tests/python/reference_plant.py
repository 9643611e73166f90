"""An independent numpy/scipy re-implementation of the QuadPlant continuous dynamics.

Written from docs/equations.md ("QuadPlant", "Conventions", corrections 1-5) and the module docs
of `crates/quad_physics/src/plant/mod.rs`, not from the Rust sources. It covers the airborne vehicle with
`rate_time_constant = 0` (omega = omega_cmd), the internal Rint battery with a deterministic
R0 (`r0_sigma = r0_drift = 0`, so R0 = r0_init), the soe_spline thrust model and the
momentum-theory power model. No ground contact, no charger (the scenarios stay airborne).

State vector y (12): p (3, NED), v (3, NED), q = (w, x, y, z) body to NED (4), SOE, SOC.
Inputs over a piece (held constant): thrust_cmd, omega_cmd (3), armed, wind_force (3).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import make_lsq_spline

# --------------------------------------------------------------------------- parameters


def fmu_defaults(model_description_xml: str) -> dict:
    """Parameter start values of a modelDescription.xml (the FMU's defaults), by name.

    `model_description_xml` is a path, or the XML text itself (starting with '<')."""
    if model_description_xml.lstrip().startswith("<"):
        root = ET.fromstring(model_description_xml)
    else:
        root = ET.parse(model_description_xml).getroot()
    out = {}
    for sv in root.iter("ScalarVariable"):
        if sv.get("causality") != "parameter":
            continue
        for child in sv:
            s = child.get("start")
            if s is None:
                continue
            if child.tag == "Real":
                out[sv.get("name")] = float(s)
            elif child.tag == "Integer":
                out[sv.get("name")] = int(s)
            elif child.tag == "Boolean":
                out[sv.get("name")] = s == "true"
            else:
                out[sv.get("name")] = s
    return out


# The default SOE -> loss table of the docs: the reference curve sampled at these SOE.
TABLE_SOE = np.array([0.0, 0.025, 0.05, 0.075, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8,
                      0.9, 0.925, 0.95, 0.975, 1.0])
SPLINE_INTERIOR_KNOTS = (0.1, 0.9)
MAX_LOSS = 0.999


def reference_loss_curve(soe):
    """The piecewise-cubic reference curve the default table samples (mod.rs docs)."""
    soe = np.asarray(soe, dtype=float)
    tau = 0.1 - soe
    t = soe - 0.9
    return np.where(soe < 0.1, 0.20 + 0.125 * tau + 587.5 * tau ** 3,
                    np.where(soe <= 0.9, 0.10 + 0.125 * (0.9 - soe),
                             0.10 - 0.125 * t - 87.5 * t ** 3))


def fit_loss_spline(soe=TABLE_SOE, loss=None):
    """Least-squares cubic spline, clamped basis, boundary knots at the table range,
    interior knots 0.1 and 0.9, unweighted (scipy.interpolate.make_lsq_spline)."""
    soe = np.asarray(soe, dtype=float)
    loss = reference_loss_curve(soe) if loss is None else np.asarray(loss, dtype=float)
    a, b = soe.min(), soe.max()
    knots = np.r_[[a] * 4, SPLINE_INTERIOR_KNOTS, [b] * 4]
    return make_lsq_spline(soe, loss, knots, k=3)


@dataclass
class PlantParams:
    mass: float = 0.8
    g: float = 9.81
    thrust_max: float = 16.0
    rotor_count: int = 4
    rotor_radius: float = 0.0635
    tip_speed: float = 120.0
    figure_of_merit: float = 0.68
    efficiency: float = 0.85
    profile_fraction: float = 0.10
    drag_area: float = 0.01
    avionics: float = 5.0
    capacity: float = 1.5      # Ah
    energy: float = 22.2       # Wh
    v_L: float = 14.4
    k_soe: float = 2.4
    lambda_b: float = -2.4
    gamma: float = 10.0
    r0: float = 0.04           # deterministic: r0_sigma = r0_drift = 0
    discharge_factor: float = 1.0
    spline: object = field(default=None, repr=False)

    @classmethod
    def from_fmu(cls, defaults: dict, overrides: dict | None = None) -> "PlantParams":
        d = dict(defaults)
        d.update(overrides or {})
        assert d.get("rate_time_constant", 0.0) == 0.0, "reference assumes omega = omega_cmd"
        assert d.get("thrust_model", 0) == 0, "reference implements the soe_spline model"
        assert d.get("battery_source", 0) == 0, "reference implements the internal battery"
        assert d.get("battery.r0_sigma", 0.0) == 0.0 and d.get("battery.r0_drift", 0.0) == 0.0, \
            "reference needs a deterministic R0"
        assert d.get("thrust.loss_table", "") == "", "reference fits the default table"
        assert d.get("thrust.extra_loss", 0.0) == 0.0, "reference has no extra thrust loss"
        return cls(mass=d["mass"], g=d["g"], thrust_max=d["thrust_max"],
                   rotor_count=d["rotor.count"], rotor_radius=d["rotor.radius"],
                   tip_speed=d["rotor.tip_speed"], figure_of_merit=d["power.figure_of_merit"],
                   efficiency=d["power.efficiency"], profile_fraction=d["power.profile_fraction"],
                   drag_area=d["power.drag_area"], avionics=d["power.avionics"],
                   capacity=d["battery.capacity"], energy=d["battery.energy"],
                   v_L=d["battery.v_L"], k_soe=d["battery.k_soe"],
                   lambda_b=d["battery.lambda_b"], gamma=d["battery.gamma"],
                   r0=d["battery.r0_init"], discharge_factor=d["battery.discharge_factor"])

    def __post_init__(self):
        if self.spline is None:
            self.spline = fit_loss_spline()


# --------------------------------------------------------------------------- algebra


def rho_isa(h: float) -> float:
    """ISA troposphere density at altitude h (clamped to [0, 11000] m)."""
    h = min(max(h, 0.0), 11000.0)
    return 1.225 * (1.0 - 0.0065 * h / 288.15) ** 4.255876


def body_z_axis(q) -> np.ndarray:
    """b3 = R e3 for q = (w, x, y, z) body to NED (normalised by |q|^2)."""
    w, x, y, z = q
    n2 = w * w + x * x + y * y + z * z
    return np.array([2 * (x * z + w * y), 2 * (y * z - w * x), w * w - x * x - y * y + z * z]) / n2


def induced_velocity(v_h: float, v_perp: float, v_par: float) -> float:
    """Positive root v_i of v_i = v_h^2 / sqrt(V_par^2 + (V_perp + v_i)^2), Newton on u."""
    if v_perp < 0.0 and -v_perp * v_par >= v_h * v_h:
        return -v_perp
    u = max(0.0, v_perp) + v_h
    for _ in range(50):
        s = math.sqrt(v_par * v_par + u * u)
        f = (u - v_perp) * s - v_h * v_h
        fp = s + (u - v_perp) * u / s
        du = f / fp
        u -= du
        if abs(du) <= 1e-12 * (1.0 + abs(u)):
            break
    return max(u, max(0.0, v_perp)) - v_perp


def power_demand(p: PlantParams, thrust: float, vel, n_axis, rho: float) -> float:
    """Electrical power for delivered thrust `thrust` at NED velocity `vel`, thrust axis n."""
    if thrust <= 0.0:
        return p.avionics
    vel = np.asarray(vel, dtype=float)
    area = p.rotor_count * math.pi * p.rotor_radius ** 2
    v_h = math.sqrt(thrust / (2.0 * rho * area))
    v_perp = float(vel @ n_axis)
    v_par = float(np.linalg.norm(vel - v_perp * n_axis))
    v_i = induced_velocity(v_h, v_perp, v_par)
    p_i = max(0.0, thrust * (v_i + v_perp) / p.figure_of_merit)
    p_0 = p.profile_fraction * thrust * v_h * (1.0 + 4.65 * (v_par / p.tip_speed) ** 2)
    p_par = 0.5 * rho * p.drag_area * float(np.linalg.norm(vel)) ** 3
    return max((p_i + p_0 + p_par) / p.efficiency + p.avionics, p.avionics)


def hover_power(p: PlantParams, h: float = 0.0) -> float:
    """P(m g) in still air at altitude h, level attitude."""
    return power_demand(p, p.mass * p.g, np.zeros(3), np.array([0.0, 0.0, -1.0]), rho_isa(h))


def ocv(p: PlantParams, soe: float) -> float:
    s = min(max(soe, 0.0), 1.0)
    return p.v_L + p.k_soe * s + p.lambda_b * math.exp(-p.gamma * s)


def operating_point(p: PlantParams, soe: float, power: float, r0: float | None = None):
    """(I, U_L, P_delivered, limited) of the Rint battery for demand `power` (eq. 8 + errata)."""
    r0 = p.r0 if r0 is None else r0
    u_oc = ocv(p, soe)
    if soe <= 0.0 and power > 0.0:
        return 0.0, 0.0, 0.0, True
    disc = u_oc * u_oc - 4.0 * r0 * power
    if disc < 0.0:
        return u_oc / (2.0 * r0), u_oc / 2.0, u_oc * u_oc / (4.0 * r0), True
    i = 2.0 * power / (u_oc + math.sqrt(disc))
    return i, u_oc - i * r0, power, False


def loss(p: PlantParams, soe: float) -> float:
    return min(max(float(p.spline(min(max(soe, 0.0), 1.0))), 0.0), MAX_LOSS)


@dataclass
class Inputs:
    thrust_cmd: float = 0.0
    omega_cmd: tuple = (0.0, 0.0, 0.0)
    armed: bool = True
    wind_force: tuple = (0.0, 0.0, 0.0)

    def fmu(self) -> dict:
        """The same inputs as a QuadPlant input dict."""
        return {"thrust_cmd": self.thrust_cmd, "armed": self.armed,
                "omega_cmd.x": self.omega_cmd[0], "omega_cmd.y": self.omega_cmd[1],
                "omega_cmd.z": self.omega_cmd[2], "wind_force.x": self.wind_force[0],
                "wind_force.y": self.wind_force[1], "wind_force.z": self.wind_force[2]}


def algebraic(p: PlantParams, y, u: Inputs) -> dict:
    """Algebraic outputs at state y under inputs u (mod.rs "Algebraic part", internal battery)."""
    pos, vel, q, soe = y[0:3], y[3:6], y[6:10], y[10]
    t_req = min(max(u.thrust_cmd, 0.0), p.thrust_max) if u.armed else 0.0
    b3 = body_z_axis(q)
    n_axis = -b3
    rho = rho_isa(-pos[2])
    lam_c = 1.0 - loss(p, soe)
    power = power_demand(p, lam_c * t_req, vel, n_axis, rho)
    i, u_l, p_del, limited = operating_point(p, soe, power)
    beta = 1.0
    if limited:
        av = p.avionics
        beta = min(1.0, ((p_del - av) / (power - av)) ** (2.0 / 3.0)) \
            if (power > av and p_del > av) else 0.0
    lam = lam_c * beta
    return dict(thrust=lam * t_req, lam=lam, power=power, p_del=p_del, current=i,
                voltage=u_l, ocv=ocv(p, soe), limited=limited, b3=b3)


def rhs(p: PlantParams, y, u: Inputs) -> np.ndarray:
    a = algebraic(p, y, u)
    vel, q = y[3:6], y[6:10]
    wx, wy, wz = u.omega_cmd
    qw, qx, qy, qz = q
    dv = np.array([0.0, 0.0, p.g]) - (a["thrust"] / p.mass) * a["b3"] \
        + np.asarray(u.wind_force, dtype=float) / p.mass
    dq = 0.5 * np.array([-(qx * wx + qy * wy + qz * wz),
                         qw * wx + qy * wz - qz * wy,
                         qw * wy + qz * wx - qx * wz,
                         qw * wz + qx * wy - qy * wx])
    df = p.discharge_factor
    dsoe = -df * (a["p_del"] + a["current"] ** 2 * p.r0) / (3600.0 * p.energy)
    dsoc = -df * a["current"] / (3600.0 * p.capacity)
    return np.concatenate([vel, dv, dq, [dsoe, dsoc]])


def initial_state(pos=(0.0, 0.0, -2.0), soe=1.0) -> np.ndarray:
    return np.array([*pos, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, soe, soe], dtype=float)


def integrate_piece(p: PlantParams, y0, u: Inputs, t0: float, t1: float,
                    method: str = "DOP853", rtol: float = 1e-10, atol: float = 1e-12):
    """solve_ivp over one piece of constant inputs; returns the OdeResult (dense output)."""
    sol = solve_ivp(lambda t, y: rhs(p, y, u), (t0, t1), np.asarray(y0, dtype=float),
                    method=method, rtol=rtol, atol=atol, dense_output=True)
    if not sol.success:
        raise RuntimeError(sol.message)
    return sol
