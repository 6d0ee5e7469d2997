"""Consolidated bodies (the paper's section 5.2.2): the whole vehicle as one rigid body.

Pinocchio already merges the URDF's fixed links into the root body when it loads a URDF,
and the field's buoyancy and linear drag are already folded into one 6×3 matrix K and one
6×6 matrix D (``urblc.models.field``; exact, they are linear in e and ν). What is left of
the multibody are the rotors. ``lump`` merges them too: their mass and inertia join the
body (``pin.buildReducedModel`` locks their joints), and their spin stays a state of its
own, coupled to the body through the constant mass matrix of the full model,

    M = [[M_b, M_br], [M_rb, diag(J)]],   M_br[:, j] = [0; J_j n_j]

(a rotor is a disc spinning about an axis through its centre, so M does not depend on its
angle). The equations of motion of the lumped vehicle, with p = (M v)[:6] the momentum of
body and rotors, are then in closed form (no multibody algorithm):

    M v̇ = [τ_b + G e − ν ×* p ; τ_r],   ν ×* p = [ω × p_1 ; ω × p_2 + v × p_1]

with gravity folded like buoyancy, G = −m g [I; [c]×] (c the centre of gravity). This is
the full model's dynamics rewritten, not an approximation: the tests fly both and compare.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from urblc.compile.vehicle import CompiledVehicle, LumpedBody
from urblc.rotations import skew


def gravity_matrix(mass: float, cg: np.ndarray, gravity: float) -> np.ndarray:
    """6×3 G such that the weight's wrench at the root origin is G e."""
    G = np.zeros((6, 3))
    G[:3] = -mass * gravity * np.eye(3)
    G[3:] = -mass * gravity * skew(cg)
    return G


def lump(vehicle: CompiledVehicle) -> CompiledVehicle:
    """The same vehicle with one rigid body (rotors merged; their spin kept as states)."""
    import pinocchio as pin

    if vehicle.lumped is not None:
        return vehicle
    model = vehicle.model
    data = model.createData()
    q0 = pin.neutral(model)
    M = pin.crba(model, data, q0)
    M = np.triu(M) + np.triu(M, 1).T
    rotors = [model.getJointId(f"{name}_rotor") for name in vehicle.thruster_names]
    body = pin.buildReducedModel(model, rotors, q0)
    body.gravity = model.gravity
    return dataclasses.replace(
        vehicle,
        model=body,
        lumped=LumpedBody(
            mass_matrix=M, gravity=gravity_matrix(vehicle.mass, vehicle.cg, vehicle.gravity)
        ),
    )
