"""A free surface: each link's buoyancy scales with the fraction of it under water.

Each link is taken as a cube of its own volume (height h = V^(1/3)) centred on its centre
of buoyancy, level with the water: the submerged fraction of a link whose centre of
buoyancy is at world height z is clip((z_s − z)/h + 1/2, 0, 1). So a buoyant vehicle
surfaces and floats at the waterline where the submerged volume's buoyancy equals its
weight, instead of rising forever. The centre of buoyancy of each link stays where it is
(the paper's point model); drag and propellers are unchanged above the surface.

The field's K keeps the buoyancy of the whole vehicle submerged; this model adds what the
links above water lose, −ρ V_i g (1 − fraction_i) at b_i, and costs nothing while the
vehicle is out of the surface's reach (every link's cube under water).
"""

from __future__ import annotations

import numpy as np

from urblc.compile.vehicle import CompiledVehicle


class FreeSurface:
    """Buoyancy of the links of one vehicle under a water surface at world height z_s."""

    name = "surface"

    def __init__(self, vehicle: CompiledVehicle, surface: float) -> None:
        links = [link for link in vehicle.links if link.volume > 0]
        volumes = np.array([link.volume for link in links])
        self.level = float(surface)
        self.lift = vehicle.fluid_density * vehicle.gravity * volumes  # fully submerged [N]
        self.cob = np.array([link.cob for link in links]).reshape(len(links), 3)
        self.height = np.cbrt(volumes)  # [m]
        # the root deeper than this under the surface leaves every link under water
        self.reach = float(
            np.max(np.linalg.norm(self.cob, axis=1) + 0.5 * self.height, initial=0.0)
        )

    def fractions(self, height: float, up: np.ndarray) -> np.ndarray:
        """Submerged fraction of each link with the root at world height ``height`` [m]."""
        z = height + self.cob @ up  # world height of each centre of buoyancy
        return np.clip((self.level - z) / self.height + 0.5, 0.0, 1.0)

    def wrench(self, height: float, up: np.ndarray) -> np.ndarray | None:
        """The buoyancy lost above water: a wrench at the root origin, body axes.

        ``up`` is e, world up in the body frame. None while every link is under water.
        """
        if height + self.reach <= self.level:
            return None
        lift = self.lift * (self.fractions(height, up) - 1.0)  # ≤ 0
        total = float(lift.sum())
        mx, my, mz = (lift @ self.cob).tolist()  # Σ f_i b_i: the torque is m × e
        ex, ey, ez = up.tolist()
        return np.array(
            [
                total * ex,
                total * ey,
                total * ez,
                my * ez - mz * ey,
                mz * ex - mx * ez,
                mx * ey - my * ex,
            ]
        )
