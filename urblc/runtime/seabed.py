"""The sea floor: a vehicle that reaches it rests on a stiff bed, with Coulomb friction.

The vehicle touches the floor at its contact points (``CompiledVehicle.contact_points``):
the corners of the URDF's collision boxes, the rims of its cylinders, the poles of its
spheres, and for a modelled link without collision shapes the corners of the cube of its
volume (``urblc.compile.vehicle.contact_points``). Each point p below the floor z_f by
d > 0 is pushed up by a spring and a damper, and held by regularised Coulomb friction:

    f_n = max(0, k d − c min(1, d/d_c) ṗ·e),     f_t = −μ f_n v_t / √(|v_t|² + v_s²)

with e world up (body axes), v_t the point's velocity along the floor and v_s a slip
speed that smooths Coulomb's law at rest (a body held by friction creeps at
v_s r/√(1 − r²) under a fraction r < 1 of μ f_n). k and c come from the vehicle itself:
standing on four points it would sink SINK under its whole weight in air, critically
damped in heave (a heave period of 0.2 s for SINK = 1 cm), so the bed is stiff next to the
vehicle's own motion and its rest depth is SINK × (its net weight in water) / (its weight
in air) × 4 / (points it stands on). The damper engages over the first d_c = SINK/10 of
depth, as Hunt and Crossley's does over all of it: a force that jumps at first touch
(c times the impact speed) would make every error-controlled step across it shrink to
nothing; this one grows from zero.

The friction and the damper are stiff (μ f_n / v_s per point), so the integrator's W
takes their ∂(wrench)/∂ν ≈ −Σ Hᵀ C H, H = [I, −[p]×], C = c e eᵀ + μ f_n/√(|v_t|² +
v_s²) (I − e eᵀ): exact where the points do not slide, and symmetric positive
semi-definite everywhere.
"""

from __future__ import annotations

import numpy as np

from urblc.compile.vehicle import CompiledVehicle

SINK = 0.01  # [m] the vehicle, on four points of the bed, sinks this far under its weight in air
FRICTION = 0.5  # Coulomb coefficient μ (plastic and metal on sand or concrete: 0.3–0.6)
SLIP = 1e-3  # [m/s] slip speed v_s of the regularised friction
ENGAGE = SINK / 10  # [m] depth d_c over which the damper engages


class Seabed:
    """Contact of one vehicle's points with a flat floor at world height z_f."""

    name = "seabed"

    def __init__(self, vehicle: CompiledVehicle, floor: float) -> None:
        self.level = float(floor)
        self.points = np.asarray(vehicle.contact_points, dtype=float).reshape(-1, 3)
        stiffness = vehicle.mass * vehicle.gravity / SINK  # [N/m] on four points
        self.stiffness = stiffness / 4.0  # [N/m] per point
        self.damping = 2.0 * np.sqrt(stiffness * vehicle.mass) / 4.0  # [N·s/m] per point
        # the root higher than this over the floor keeps every point off it
        self.reach = float(np.max(np.linalg.norm(self.points, axis=1), initial=0.0))

    def depths(self, height: float, up: np.ndarray) -> np.ndarray:
        """How far each contact point is below the floor [m] (negative: above it)."""
        return self.level - (height + self.points @ up)

    def touching(self, height: float, up: np.ndarray) -> bool:
        """Whether any point reaches the floor with the root at world height ``height``."""
        if height - self.reach >= self.level:
            return False
        return bool(len(self.points)) and float(self.depths(height, up).max()) > 0.0

    def contact(
        self, height: float, up: np.ndarray, nu: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """The bed's wrench at the root (body axes) and its 6×6 damping ≈ ∂(−wrench)/∂ν.

        ``nu`` is the body twist over ground (the floor does not move with the water).
        None where no point reaches the floor.
        """
        if height - self.reach >= self.level:
            return None
        depth = self.depths(height, up)
        touch = depth > 0.0
        if not touch.any():
            return None
        point = self.points[touch]
        velocity = nu[:3] + np.cross(nu[3:], point)
        normal_speed = velocity @ up
        d = depth[touch]
        damping = self.damping * np.minimum(d / ENGAGE, 1.0)
        normal = np.maximum(self.stiffness * d - damping * normal_speed, 0.0)
        sliding = velocity - np.outer(normal_speed, up)
        slip = FRICTION * normal / np.sqrt((sliding * sliding).sum(axis=1) + SLIP * SLIP)
        force = normal[:, None] * up - slip[:, None] * sliding
        wrench = np.concatenate((force.sum(axis=0), np.cross(point, force).sum(axis=0)))
        # C per point (a lifting point, f_n = 0, feels neither damper nor friction)
        vertical = np.outer(up, up)
        damper = np.where(normal > 0.0, damping, 0.0)
        C = damper[:, None, None] * vertical + slip[:, None, None] * (np.eye(3) - vertical)
        H = np.zeros((len(point), 3, 6))
        H[:, :, :3] = np.eye(3)
        x, y, z = point.T
        H[:, 0, 4], H[:, 0, 5] = z, -y  # −[p]×
        H[:, 1, 3], H[:, 1, 5] = -z, x
        H[:, 2, 3], H[:, 2, 4] = y, -x
        return wrench, np.einsum("kai,kab,kbj->ij", H, C, H)
