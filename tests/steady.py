"""Steady states of the paper's propeller model, solved by hand (independent of the runtime).

With the command lag settled (V = u·V_supply) and ds/dt = di/dt = 0, eliminating the
current from R i + k s = V leaves an equation linear in s for a given axial speed v_a:

    k (V − k s) / R − d s − (k_m/η) v_a (k_r s − v_a) − k_loss s = 0
"""

from __future__ import annotations

import numpy as np


def rotor_speed(p: dict, u: float, va: float) -> float:
    k, R = p["motor"]["constant"], p["motor"]["resistance"]
    km, kr = p["propeller"]["k_m"], p["propeller"]["k_r"]
    kl, eta = p["propeller"]["k_loss"], p["propeller"]["efficiency"]
    d = p["rotor"]["damping"]
    volt = u * p["supply"]["voltage"]
    return (k * volt / R + km / eta * va * va) / (k * k / R + d + kl + km / eta * kr * va)


def thrust(p: dict, s: float, va: float) -> float:
    return p["propeller"]["k_m"] * abs(s) * (p["propeller"]["k_r"] * s - va)


def current(p: dict, u: float, s: float) -> float:
    k, R = p["motor"]["constant"], p["motor"]["resistance"]
    return (u * p["supply"]["voltage"] - k * s) / R


def terminal_speed(p: dict, u: float, damping: float) -> float:
    """v with thrust(s(v), v) = damping · v (thrust along the motion)."""
    from scipy.optimize import brentq

    def residual(v: float) -> float:
        return thrust(p, rotor_speed(p, u, v), v) - damping * v

    hi = 1.0
    while residual(hi) > 0:
        hi *= 2
    return float(brentq(residual, 0.0, hi, xtol=1e-14, rtol=1e-14))


def preset(name: str) -> dict:
    """A preset of urblc/data/thrusters.yaml, read here with PyYAML (not urblc's loader)."""
    from pathlib import Path

    import yaml

    path = Path(__file__).resolve().parent.parent / "urblc" / "data" / "thrusters.yaml"
    return yaml.safe_load(path.read_text(encoding="utf-8"))[name]


def _merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for key, value in over.items():
        out[key] = _merge(base[key], value) if isinstance(value, dict) and key in base else value
    return out


def bluerov2_thruster() -> dict:
    import yaml

    from urblc.bundled import vehicle_path

    data = yaml.safe_load(vehicle_path().read_text())
    entry = data["defaults"]["thruster"]
    if "preset" in entry:
        entry = _merge(preset(entry["preset"]), {k: v for k, v in entry.items() if k != "preset"})
    return entry


__all__ = ["bluerov2_thruster", "current", "np", "rotor_speed", "terminal_speed", "thrust"]
