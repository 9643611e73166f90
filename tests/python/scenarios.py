"""Input sequences that exercise each FMU alone (used by the FMI-layer tests)."""

import math

#: Parameters that make each FMU's stand-alone run eventful.
PARAMS = {
    "RintBattery": {"battery.r0_sigma": 2e-4},
    "QuadPlant": {"battery.r0_sigma": 2e-4},
    "QuadController": {},
}


def inputs(name: str, t: float) -> dict:
    """Inputs of FMU `name` at time t: deterministic, varying, physically sensible."""
    if name == "RintBattery":
        return {"power": 110.0 + 40.0 * math.sin(0.7 * t)}
    if name == "QuadPlant":
        # Armed, a thrust a little above hover for a climb, then below, small rates.
        return {
            "armed": True,
            "thrust_cmd": 8.6 + 0.8 * math.sin(0.9 * t),
            "omega_cmd.x": 0.05 * math.sin(1.3 * t),
            "omega_cmd.y": 0.04 * math.cos(1.1 * t),
            "omega_cmd.z": 0.02,
        }
    if name == "QuadController":
        # A vehicle hovering around 1.5 m with a slow drift.
        return {
            "pos.x": 0.1 * math.sin(0.3 * t),
            "pos.y": 0.05 * t,
            "pos.z": -1.5 + 0.1 * math.sin(0.5 * t),
            "vel.x": 0.03 * math.cos(0.3 * t),
            "vel.y": 0.05,
            "vel.z": 0.05 * math.cos(0.5 * t),
            "att.w": 1.0,
            "on_ground": False,
            "battery.voltage": 15.5,
        }
    raise KeyError(name)
