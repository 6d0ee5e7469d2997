"""``compile_vehicle``: a validated overlay + its URDF -> an immutable ``CompiledVehicle``.

Rotors are added here as revolute joints (child of the housing's joint, at the rotor
centre, about the thrust axis), not read from the URDF: a URDF then describes the rigid
vehicle only, as CAD exports and Gazebo models usually do, and the overlay says where the
rotors spin.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from urblc.compile.thrusters import Allocation, allocation
from urblc.errors import UrblcError
from urblc.models.base import CompileContext, CompiledModel, LinkField, centre_of_buoyancy
from urblc.models.propeller.params import TABLE_ROTOR_INERTIA, ThrusterParams, thruster_params

if TYPE_CHECKING:  # the schema (pydantic models) is not needed to run an artifact
    from urblc.models.propeller.kernels import Propeller
    from urblc.schema.vehicle import LoadedVehicle


@dataclass(frozen=True)
class LumpedBody:
    """The constant terms of a lumped vehicle (body axes, root origin; ``urblc.compile.lumped``)."""

    mass_matrix: np.ndarray  # (6+n)×(6+n) M of body and rotor spins
    gravity: np.ndarray  # 6×3 G: weight wrench at the root = G e (e = world up, body frame)


@dataclass(frozen=True)
class RunDefaults:
    """How a run of this vehicle is timed and where it starts.

    The overlay's `simulation` and `initial`; ``urblc.runtime.simulate.Timing`` takes the
    command line's overrides.
    """

    step: float  # [s] largest integrator step
    control_period: float  # [s]
    output_period: float  # [s]
    tolerance: float  # local error per step (0: fixed steps)
    initial_position: np.ndarray  # [m]
    initial_rpy: np.ndarray  # [rad]


@dataclass(frozen=True)
class CompiledVehicle:
    """Everything a run needs; serialisable (see ``urblc.compile.artifact``).

    The body (Pinocchio model, mass, centre of gravity, links), the thrusters (layout,
    constants, allocation), the run's defaults (``run``), and the compiled force models
    (``models``: field, surface, sea floor, current, Fossen, ... as registered in
    ``urblc.models``, each with its own arrays).
    """

    name: str
    description: str
    model: Any  # pinocchio.Model: free-flyer root + one revolute joint per rotor
    fluid_density: float  # [kg/m³]
    gravity: float  # [m/s²]
    links: list[LinkField]
    unmodelled_links: list[str]  # links with mass but no hydrodynamics entry
    mass: float  # [kg] including rotors
    cg: np.ndarray  # [m] centre of gravity, root frame
    thruster_names: list[str]
    thrusters: ThrusterParams
    thruster_axes: np.ndarray  # n×3 unit thrust axes, root frame
    thruster_positions: np.ndarray  # n×3 rotor centres, root frame [m]
    run: RunDefaults  # timing and start pose of a run, unless the command line says other
    urdf_text: str
    source: str  # overlay path, for messages
    profiles_dir: str
    # resolved joystick section (``JoystickSpec.mapping()``), plain JSON-able data that
    # ``urblc.runtime.joystick.JoystickMap`` reads
    joystick: dict[str, Any]
    models: tuple[CompiledModel, ...] = ()  # the force models present, in registry order
    # one rigid body with rotor spins as states (``urblc.compile.lumped``); None: the
    # multibody model (root + one revolute joint per rotor)
    lumped: LumpedBody | None = None
    # the overlay's ArduSub motor map (``ArduSubSpec.mapping``) for motor-log replay; None
    ardusub: dict[str, Any] | None = None
    allocation: Allocation = field(init=False)

    def __post_init__(self) -> None:
        try:
            alloc = allocation(self.thrusters, self.thruster_axes, self.thruster_positions, self.cg)
        except UrblcError as err:  # name the overlay the layout came from
            raise UrblcError(f"{self.source}: {err}" if self.source else str(err)) from None
        object.__setattr__(self, "allocation", alloc)

    def params(self, name: str) -> Any:
        """The arrays of the force model ``name``, or None if this vehicle has none."""
        for m in self.models:
            if m.name == name:
                return m.params
        return None

    @property
    def volume(self) -> float:
        """Total displaced volume [m³]."""
        return float(sum(link.volume for link in self.links))

    @property
    def cb(self) -> np.ndarray:
        """Centre of buoyancy [m], root frame."""
        return centre_of_buoyancy(self.links)

    @functools.cached_property
    def propeller(self) -> Propeller:
        """The thrusters as the runtime's arrays (``kernels.propeller``), made once."""
        from urblc.models.propeller.kernels import propeller

        return propeller(self.thrusters, self.thruster_axes, self.thruster_positions)

    @property
    def net_buoyancy(self) -> float:
        """Buoyancy minus weight [N]; positive floats up."""
        return (self.fluid_density * self.volume - self.mass) * self.gravity


def _area_tensor(area, rotation: np.ndarray) -> np.ndarray:
    """A drag area as a root-frame tensor: a number acts alike in every direction."""
    if isinstance(area, tuple):
        return rotation @ np.diag(area) @ rotation.T
    return float(area) * np.eye(3)


def _links(loaded: LoadedVehicle, info, placement) -> list[LinkField]:
    """Each modelled link's mass, volume, centres and drag in the root frame."""
    links: list[LinkField] = []
    for name, hydro in loaded.spec.links.items():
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
    return links


def _add_rotors(model, spec, placement) -> tuple[np.ndarray, np.ndarray]:
    """One revolute joint per thruster (a thin disc about its axis); their axes, centres."""
    import pinocchio as pin

    axes = np.zeros((len(spec.thrusters), 3))
    positions = np.zeros((len(spec.thrusters), 3))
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
    return axes, positions


def compile_models(ctx: CompileContext) -> tuple[CompiledModel, ...]:
    """Every registered force model's compile step; those the overlay asks for."""
    from urblc.models import registered

    out = []
    for model in registered():
        params = model.compile(ctx)
        if params is not None:
            out.append(CompiledModel(model, params))
    return tuple(out)


def compile_vehicle(loaded: LoadedVehicle, urdf: tuple[Any, Any] | None = None) -> CompiledVehicle:
    """Validate the overlay against the URDF and build the model and its force models.

    ``urdf``: the overlay's URDF as already read (``UrdfInfo``) and its Pinocchio model
    (``build_model``'s, before rotors), reused instead of reading it again (variants).
    """
    import pinocchio as pin

    from urblc.compile.urdf import build_model, link_placement, read_urdf

    spec, lines = loaded.spec, loaded.lines
    if urdf is None:
        info = read_urdf(loaded.urdf_path)
        model = build_model(info, spec.water.gravity)
    else:
        info, model = urdf[0], urdf[1].copy()
        model.gravity.linear = np.array([0.0, 0.0, -spec.water.gravity])

    def placement(link: str, loc: tuple):
        return link_placement(
            model, info.path, link, ".".join(map(str, loc)), lines.line_of(loc), loaded.path
        )

    links = _links(loaded, info, placement)
    unmodelled = [
        name
        for name, inertial in info.links.items()
        if inertial.mass > 0 and name not in spec.links
    ]
    axes, positions = _add_rotors(model, spec, placement)
    data = model.createData()
    cg = np.array(pin.centerOfMass(model, data, pin.neutral(model)))
    mass = float(data.mass[0])
    water = spec.water
    ctx = CompileContext(
        loaded, model, info, links, mass, cg, water.density, water.gravity, loaded.sections
    )
    sim = spec.simulation
    return CompiledVehicle(
        name=spec.name,
        description=spec.description,
        model=model,
        fluid_density=water.density,
        gravity=water.gravity,
        links=links,
        unmodelled_links=unmodelled,
        mass=mass,
        cg=cg,
        thruster_names=list(spec.thrusters),
        thrusters=thruster_params(list(spec.thrusters.values())),
        thruster_axes=axes,
        thruster_positions=positions,
        run=RunDefaults(
            step=sim.step,
            control_period=sim.control_period,
            output_period=sim.output_period,
            tolerance=sim.tolerance,
            initial_position=np.array(spec.initial.position),
            initial_rpy=np.array(spec.initial.rpy),
        ),
        urdf_text=info.text,
        source=str(loaded.path),
        profiles_dir=str(loaded.profiles_dir),
        joystick=spec.joystick.mapping(),
        models=compile_models(ctx),
        ardusub=None if spec.ardusub is None else spec.ardusub.mapping(list(spec.thrusters)),
    )


def compile_path(path: Path | str) -> CompiledVehicle:
    """Load an overlay file and compile it."""
    from urblc.schema.vehicle import load_vehicle

    return compile_vehicle(load_vehicle(path))
