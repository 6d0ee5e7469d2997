"""``compile_vehicle``: a validated overlay + its URDF -> an immutable ``CompiledVehicle``.

Rotors are added here as revolute joints (child of the housing's joint, at the rotor
centre, about the thrust axis), not read from the URDF: a URDF then describes the rigid
vehicle only, as CAD exports and Gazebo models usually do, and the overlay says where the
rotors spin.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from urblc.compile.fossen import FossenTerms, fossen_terms
from urblc.compile.hydro import LinkField, buoyancy_matrix, centre_of_buoyancy, damping_matrix
from urblc.compile.lumped import LumpedBody
from urblc.compile.thrusters import Allocation, ThrusterParams, ThrusterTable, allocation
from urblc.errors import SpecError

if TYPE_CHECKING:  # the schema (pydantic models) is not needed to run an artifact
    from urblc.schema.vehicle import LoadedVehicle, Thruster


@dataclass(frozen=True)
class CompiledVehicle:
    """Everything a run needs; serialisable (see ``urblc.compile.artifact``)."""

    name: str
    description: str
    model: Any  # pinocchio.Model: free-flyer root + one revolute joint per rotor
    fluid_density: float  # [kg/m³]
    gravity: float  # [m/s²]
    current: np.ndarray  # [m/s] water velocity, world frame: (3,), or rows [t, vx, vy, vz]
    surface: float | None  # [m] height of the free surface (None: deep water)
    links: list[LinkField]
    unmodelled_links: list[str]  # links with mass but no hydrodynamics entry
    damping: np.ndarray  # 6×6, field drag wrench at the root = −D ν
    buoyancy: np.ndarray  # 6×3, buoyancy wrench at the root = K e
    mass: float  # [kg] including rotors
    cg: np.ndarray  # [m] centre of gravity, root frame
    thruster_names: list[str]
    thrusters: ThrusterParams
    thruster_axes: np.ndarray  # n×3 unit thrust axes, root frame
    thruster_positions: np.ndarray  # n×3 rotor centres, root frame [m]
    step: float  # [s] largest integrator step
    control_period: float  # [s]
    output_period: float  # [s]
    tolerance: float  # local error per step (0: fixed steps)
    initial_position: np.ndarray  # [m]
    initial_rpy: np.ndarray  # [rad]
    urdf_text: str
    source: str  # overlay path, for messages
    profiles_dir: str
    # resolved joystick section (``JoystickSpec.mapping()``), plain JSON-able data that
    # ``urblc.runtime.joystick.JoystickMap`` reads
    joystick: dict[str, Any]
    fossen: FossenTerms | None = None  # added mass, Coriolis, damping (None: field only)
    # one rigid body with rotor spins as states (``urblc.compile.lumped``); None: the
    # multibody model (root + one revolute joint per rotor)
    lumped: LumpedBody | None = None
    floor: float | None = None  # [m] height of the sea floor (None: no floor)
    # points where the vehicle can touch the floor, root frame [m] (``contact_points``)
    contact_points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    allocation: Allocation = field(init=False)

    def __post_init__(self) -> None:
        alloc = allocation(self.thrusters, self.thruster_axes, self.thruster_positions, self.cg)
        object.__setattr__(self, "allocation", alloc)

    def current_at(self, t: float | np.ndarray) -> np.ndarray:
        """Water velocity in the world at time(s) t [m/s]: shape (3,) or (len(t), 3)."""
        t = np.asarray(t, dtype=float)
        if self.current.ndim == 1:
            return np.broadcast_to(self.current, (*t.shape, 3)).copy()
        times = self.current[:, 0]
        return np.stack([np.interp(t, times, self.current[:, i]) for i in (1, 2, 3)], axis=-1)

    @property
    def volume(self) -> float:
        """Total displaced volume [m³]."""
        return float(sum(link.volume for link in self.links))

    @property
    def cb(self) -> np.ndarray:
        """Centre of buoyancy [m], root frame."""
        return centre_of_buoyancy(self.links)

    @property
    def net_buoyancy(self) -> float:
        """Buoyancy minus weight [N]; positive floats up."""
        return (self.fluid_density * self.volume - self.mass) * self.gravity


TABLE_ROTOR_INERTIA = 1e-6  # [kg·m²] a table thruster's idle rotor, if none is given


def _thruster_params(thrusters: list[Thruster]) -> ThrusterParams:
    """Per-thruster arrays; a table thruster gets inert motor/propeller constants."""

    def col(get, table_value: float) -> np.ndarray:
        return np.array(
            [float(table_value if t.model == "table" else get(t)) for t in thrusters], dtype=float
        )

    tables = tuple(
        ThrusterTable(
            np.array(t.table.command, dtype=float),
            np.array(t.table.thrust, dtype=float),
            np.array(
                t.table.torque if t.table.torque is not None else [0.0] * len(t.table.command),
                dtype=float,
            ),
        )
        if t.table is not None
        else None
        for t in thrusters
    )
    return ThrusterParams(
        resistance=col(lambda t: t.motor.resistance, 0.0),
        inductance=col(lambda t: t.motor.inductance, 1.0),
        constant=col(lambda t: t.motor.constant, 0.0),
        k_m=col(lambda t: t.propeller.k_m, 0.0),
        k_r=col(lambda t: t.propeller.k_r, 1.0),
        k_loss=col(lambda t: t.propeller.k_loss, 0.0),
        efficiency=col(lambda t: t.propeller.efficiency, 1.0),
        inertia=np.array(
            [t.rotor.inertia if t.rotor is not None else TABLE_ROTOR_INERTIA for t in thrusters],
            dtype=float,
        ),
        damping=col(lambda t: t.rotor.damping, 0.0),
        voltage=np.array([float(t.supply.voltage) for t in thrusters], dtype=float),
        lag=np.array([float(t.supply.lag) for t in thrusters], dtype=float),
        direction=np.array([float(t.direction) for t in thrusters], dtype=float),
        k_q=col(lambda t: t.propeller.k_q, 0.0),
        reverse=col(lambda t: t.propeller.reverse, 1.0),
        symmetric=col(lambda t: t.propeller.advance_torque == "symmetric", False),
        dead_band=np.array([float(t.supply.dead_band) for t in thrusters], dtype=float),
        gain=np.array([float(t.supply.gain) for t in thrusters], dtype=float),
        tables=tables if any(t is not None for t in tables) else (),
    )


def _area_tensor(area, rotation: np.ndarray) -> np.ndarray:
    """A drag area as a root-frame tensor: a number acts alike in every direction."""
    if isinstance(area, tuple):
        return rotation @ np.diag(area) @ rotation.T
    return float(area) * np.eye(3)


def contact_points(model, info, links: list[LinkField]) -> np.ndarray:
    """Where the vehicle can touch a floor, root frame [m].

    The points of every link's URDF collision shapes (``urblc.compile.urdf.shape_points``);
    a modelled link without such shapes stands on the corners of the cube of its volume
    around its centre of buoyancy, the body the free surface sees.
    """
    import pinocchio as pin

    points = []
    for name, local in info.collisions.items():
        X = model.frames[model.getFrameId(name, pin.FrameType.BODY)].placement
        points.append(local @ X.rotation.T + X.translation)
    for link in links:
        if link.name not in info.collisions and link.volume > 0:
            corners = np.array(list(itertools.product((-0.5, 0.5), repeat=3)))
            points.append(link.cob + np.cbrt(link.volume) * corners)
    return np.vstack(points) if points else np.zeros((0, 3))


def compile_vehicle(loaded: LoadedVehicle) -> CompiledVehicle:
    """Validate the overlay against the URDF and build the model and its force terms."""
    import pinocchio as pin

    from urblc.compile.urdf import build_model, link_placement, read_urdf

    spec, lines = loaded.spec, loaded.lines
    info = read_urdf(loaded.urdf_path)
    model = build_model(info, spec.water.gravity)

    def placement(link: str, loc: tuple):
        return link_placement(
            model, info.path, link, ".".join(map(str, loc)), lines.line_of(loc), loaded.path
        )

    links: list[LinkField] = []
    for name, hydro in spec.links.items():
        X = placement(name, ("links", name))
        inertial = info.links[name]
        com = X.act(inertial.com)
        if hydro.volume is not None:
            volume = hydro.volume
        else:
            assert hydro.density is not None  # the schema asks for exactly one
            volume = inertial.mass / hydro.density
        cob = com if hydro.center_of_buoyancy is None else X.act(np.array(hydro.center_of_buoyancy))
        links.append(
            LinkField(
                name=name,
                mass=inertial.mass,
                volume=float(volume),
                com=np.array(com),
                cob=np.array(cob),
                drag=hydro.drag_coefficient * _area_tensor(hydro.drag_area, X.rotation),
                rotational_drag=hydro.rotational_drag,
            )
        )
    unmodelled = [
        name
        for name, inertial in info.links.items()
        if inertial.mass > 0 and name not in spec.links
    ]

    names = list(spec.thrusters)
    axes = np.zeros((len(names), 3))
    positions = np.zeros((len(names), 3))
    for j, (name, thruster) in enumerate(spec.thrusters.items()):
        X = placement(thruster.link, ("thrusters", name, "link"))
        axes[j] = X.rotation @ np.array(thruster.axis)
        positions[j] = X.act(np.array(thruster.position))
        n = axes[j]
        J = thruster.rotor.inertia if thruster.rotor is not None else TABLE_ROTOR_INERTIA
        inertia = J * np.outer(n, n) + 0.5 * J * (np.eye(3) - np.outer(n, n))  # a thin disc
        jid = model.addJoint(
            1, pin.JointModelRevoluteUnaligned(n), pin.SE3(np.eye(3), positions[j]), f"{name}_rotor"
        )
        model.appendBodyToJoint(jid, pin.Inertia(0.0, np.zeros(3), inertia), pin.SE3.Identity())
        model.addJointFrame(jid)
    data = model.createData()
    q0 = pin.neutral(model)
    cg = np.array(pin.centerOfMass(model, data, q0))
    mass = float(data.mass[0])

    floor, contacts = None, np.zeros((0, 3))
    if spec.water.depth is not None:
        contacts = contact_points(model, info, links)
        assert spec.water.surface is not None  # the schema asks for both
        floor = spec.water.surface - spec.water.depth
        start = spec.initial.position[2]
        if start < floor:
            raise SpecError(
                loaded.path,
                "initial.position",
                f"the run would start at z = {start:g} m, under the sea floor at z = "
                f"{floor:g} m (water.surface − water.depth); start higher or give a larger "
                "water.depth",
                lines.line_of(("initial", "position")),
            )

    sim = spec.simulation
    return CompiledVehicle(
        name=spec.name,
        description=spec.description,
        model=model,
        fluid_density=spec.water.density,
        gravity=spec.water.gravity,
        current=np.array(spec.water.current, dtype=float).reshape(-1)
        if isinstance(spec.water.current, tuple)
        else np.array(spec.water.current, dtype=float).reshape(-1, 4),
        surface=spec.water.surface,
        links=links,
        unmodelled_links=unmodelled,
        damping=damping_matrix(links),
        buoyancy=buoyancy_matrix(links, spec.water.density, spec.water.gravity),
        mass=mass,
        cg=cg,
        thruster_names=names,
        thrusters=_thruster_params(list(spec.thrusters.values())),
        thruster_axes=axes,
        thruster_positions=positions,
        step=sim.step,
        control_period=sim.control_period,
        output_period=sim.output_period,
        tolerance=sim.tolerance,
        initial_position=np.array(spec.initial.position),
        initial_rpy=np.array(spec.initial.rpy),
        urdf_text=info.text,
        source=str(loaded.path),
        profiles_dir=str(loaded.profiles_dir),
        joystick=spec.joystick.mapping(),
        fossen=fossen_terms(spec.fossen) if spec.fossen is not None else None,
        floor=floor,
        contact_points=contacts,
    )


def compile_path(path: Path | str) -> CompiledVehicle:
    """Load an overlay file and compile it."""
    from urblc.schema.vehicle import load_vehicle

    return compile_vehicle(load_vehicle(path))
