"""Hydrostatics and field drag aggregated onto the root joint (paper section 2.2, Appendix B).

Per link i (mass m_i, volume V_i, centre of mass c_i, centre of buoyancy b_i, all in the
root frame after Pinocchio merged the fixed joints):

* buoyancy  f = ρ V_i g e, e the world "up" seen in the body frame, acting at b_i;
* linear drag  f = −ν_i A_i (v + ω × c_i), acting at c_i (A_i a number, or the
  tensor R diag(A_x, A_y, A_z) Rᵀ of the link's per-axis areas, paper 5.2.1);
* rotational drag  τ = −k_i ω.

Moved to the root origin (τ += r × f, exactly as Appendix B does) these are linear in the
body twist ν = [v; ω] and in e, so they aggregate exactly into one 6×6 damping matrix D
(wrench = −D ν) and one 6×3 buoyancy matrix K (wrench = K e).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def skew(r: np.ndarray) -> np.ndarray:
    """[r]× such that [r]× a = r × a."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


@dataclass(frozen=True)
class LinkField:
    """Field terms of one link, resolved in the root frame."""

    name: str
    mass: float  # [kg]
    volume: float  # [m³]
    com: np.ndarray  # [m] centre of mass, root frame
    cob: np.ndarray  # [m] centre of buoyancy, root frame
    drag: np.ndarray  # 3×3 ν A in the root frame [N·s/m]: f = −drag · v (A per axis)
    rotational_drag: float  # k [N·m·s/rad]


def damping_matrix(links: list[LinkField]) -> np.ndarray:
    """6×6 D such that the field drag wrench at the root origin is −D ν."""
    D = np.zeros((6, 6))
    for link in links:
        S = skew(link.com)
        A = link.drag  # f = −A (v − S ω), τ = S f − k ω
        D[:3, :3] += A
        D[:3, 3:] += -A @ S
        D[3:, :3] += S @ A
        D[3:, 3:] += S.T @ A @ S + link.rotational_drag * np.eye(3)
    return D


def buoyancy_matrix(links: list[LinkField], fluid_density: float, gravity: float) -> np.ndarray:
    """6×3 K such that the buoyancy wrench at the root origin is K e (e = world up, body frame)."""
    K = np.zeros((6, 3))
    for link in links:
        b = fluid_density * link.volume * gravity
        K[:3, :] += b * np.eye(3)
        K[3:, :] += b * skew(link.cob)
    return K


def centre_of_buoyancy(links: list[LinkField]) -> np.ndarray:
    """Volume-weighted centre of buoyancy [m] (root frame); zeros if nothing displaces water."""
    volume = sum(link.volume for link in links)
    if volume <= 0:
        return np.zeros(3)
    return sum((link.volume * link.cob for link in links), np.zeros(3)) / volume
