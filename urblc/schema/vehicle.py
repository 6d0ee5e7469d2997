"""The vehicle overlay: water, per-link hydrodynamics, thrusters, simulation settings.

Every field carries its unit in its description; unknown keys are errors. The format is
documented for users in ``docs/vehicle-format.md``.
"""

from __future__ import annotations

import copy
import itertools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BeforeValidator, Field, field_validator, model_validator

from urblc.errors import SpecError
from urblc.schema.base import Frozen, NonNegative, Number, Positive
from urblc.schema.joystick import JoystickSpec
from urblc.schema.presets import apply_preset
from urblc.schema.yamlio import KeyPath, LineMap, load_yaml, validate


def _three_numbers(value: Any) -> Any:
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise ValueError("expected 3 numbers [x, y, z]")
    for item in value:
        if isinstance(item, bool) or not isinstance(item, int | float):
            raise ValueError("expected 3 numbers [x, y, z]")
    return value


def _area(value: Any) -> Any:
    """One area, or three (per axis): a list must be exactly three numbers."""
    if isinstance(value, list | tuple):
        return _three_numbers(value)
    return value


def _plus_minus_one(value: Any) -> Any:
    if isinstance(value, bool) or value not in (1, -1):
        raise ValueError("Input should be 1 or -1")
    return value


Vec3 = Annotated[tuple[float, float, float], BeforeValidator(_three_numbers)]


class Water(Frozen):
    """The fluid the vehicle is in."""

    density: Positive = Field(1000.0, description="fluid density [kg/m³]")
    gravity: Positive = Field(9.81, description="gravitational acceleration, along world −z [m/s²]")
    surface: Number | None = Field(
        None,
        description="height z of the free surface in the world [m]; buoyancy scales with "
        "each link's submerged fraction; null: deep water, always fully submerged",
    )
    current: Vec3 | list[tuple[Number, Number, Number, Number]] = Field(
        (0.0, 0.0, 0.0),
        description="uniform water velocity in the world (ENU) [m/s]: [vx, vy, vz], or a "
        "time series of rows [t, vx, vy, vz] ([s], [m/s]; linear between rows, held before "
        "the first and after the last, sampled once per control period); drag and "
        "propellers see the vehicle's velocity relative to it",
    )
    depth: Positive | None = Field(
        None,
        description="depth of the water under the surface [m]: the sea floor is at height "
        "surface − depth, and the vehicle rests on it where its collision shapes reach it "
        "(a stiff bed with friction); null: no floor",
    )

    @model_validator(mode="after")
    def _floor_under_a_surface(self) -> Water:
        if self.depth is not None and self.surface is None:
            raise ValueError(
                "'depth' is measured from the surface: give 'surface' (its height z [m]) too"
            )
        return self

    @field_validator("current")
    @classmethod
    def _times_increase(cls, current: Any) -> Any:
        if isinstance(current, list):
            if not current:
                raise ValueError("a current time series needs at least one [t, vx, vy, vz] row")
            times = [row[0] for row in current]
            if any(b <= a for a, b in itertools.pairwise(times)):
                raise ValueError("the times of a current time series must increase")
        return current


class LinkHydro(Frozen):
    """Field terms of one URDF link (paper eq. 1-3): buoyancy, linear and rotational drag."""

    density: Positive | None = Field(
        None, description="mean density of the link [kg/m³]; volume = mass / density"
    )
    volume: NonNegative | None = Field(None, description="displaced volume [m³]")
    center_of_buoyancy: Vec3 | None = Field(
        None,
        description="centre of buoyancy in the link frame [m]; default: the link's centre of mass",
    )
    drag_area: Annotated[
        NonNegative | tuple[NonNegative, NonNegative, NonNegative], BeforeValidator(_area)
    ] = Field(
        0.0,
        description="cross-sectional area A of eq. 2 [m²]: one number (any direction), or "
        "[A_x, A_y, A_z], the areas facing motion along the link's x, y and z (paper 5.2.1)",
    )
    drag_coefficient: NonNegative = Field(
        0.0, description="linear drag coefficient ν of eq. 2 [N·s/m³]: force = −ν A v"
    )
    rotational_drag: NonNegative = Field(
        0.0, description="rotational drag coefficient k of eq. 3 [N·m·s/rad]: torque = −k ω"
    )

    @model_validator(mode="after")
    def _one_of_density_volume(self) -> LinkHydro:
        if self.density is not None and self.volume is not None:
            raise ValueError("both 'density' and 'volume' are given; give exactly one")
        if self.density is None and self.volume is None:
            raise ValueError("neither 'density' [kg/m³] nor 'volume' [m³] is given; give one")
        return self


class Motor(Frozen):
    """DC motor driving a rotor (paper section 2.3)."""

    resistance: Positive = Field(description="armature resistance R [Ω]")
    inductance: Positive = Field(
        description="armature inductance L [H] (use a small value, e.g. 1e-5, to neglect it)"
    )
    constant: Positive = Field(description="motor constant k = k_t = k_e [N·m/A = V·s/rad]")


class Propeller(Frozen):
    """Propeller constants of eq. 8 and 10."""

    k_m: NonNegative = Field(description="thrust constant k_m [kg]")
    k_r: Positive = Field(description="rotor speed to axial speed ratio k_r [m/rad]")
    k_loss: NonNegative = Field(description="rotational loss coefficient k_loss [N·m·s/rad]")
    efficiency: Number = Field(gt=0, le=1, description="power-balance efficiency η [1]")
    k_q: NonNegative = Field(
        0.0,
        description="quadratic propeller torque k_q [N·m·s²/rad²]: the load torque gains "
        "−k_q ω|ω| (a real propeller's torque); 0 = the paper's form",
    )
    reverse: Positive = Field(
        1.0,
        description="thrust-coefficient factor for reverse rotation [1] (k_m ·= reverse when "
        "the rotor turns astern, in the thrust and the η power term); 1 = the paper's form",
    )
    advance_torque: Literal["urbl", "symmetric"] = Field(
        "urbl",
        description="the η power term of eq. 10: urbl = −(k_m/η) v_a (k_r ω − v_a) as the "
        "paper and URBL write it (astern while moving astern the water then drives the "
        "rotor); symmetric = −(k_m/η) |v_a| (k_r ω − v_a): eq. 9's power balance in both "
        "directions, the same windmilling either way",
    )


class Rotor(Frozen):
    """The spinning part, added by the compiler as a revolute joint."""

    inertia: Positive = Field(description="rotor inertia about its axis [kg·m²]")
    damping: NonNegative = Field(
        0.0, description="viscous damper between rotor and housing [N·m·s/rad]"
    )


class Supply(Frozen):
    """How a command u ∈ [−1, 1] becomes a motor voltage."""

    voltage: Positive = Field(
        description="supply (battery) voltage V_s [V]; the ESC's target is "
        "V_s · gain · sign(u) · max(0, |u| − dead_band) / (1 − dead_band)"
    )
    lag: Positive = Field(description="time constant of the first-order command lag [s]")
    dead_band: Annotated[Number, Field(ge=0, lt=1)] = Field(
        0.0,
        description="ESC dead band as a fraction of the command [1] (PWM = 1500 + 400 u µs: "
        "0.07 is ±28 µs); no voltage inside it",
    )
    gain: Positive = Field(
        1.0, description="ESC gain [1]: motor voltage at full command over the supply voltage"
    )


class ThrustTable(Frozen):
    """Steady thrust against command, from data (the table thruster model)."""

    command: list[Number] = Field(
        description="commands u [1], strictly increasing, within [−1, 1] (PWM = 1500 + 400 u µs)"
    )
    thrust: list[Number] = Field(description="thrust along the axis at each command [N]")
    torque: list[Number] | None = Field(
        None,
        description="reaction torque on the vehicle about the axis at each command [N·m]; "
        "default: none",
    )

    @model_validator(mode="after")
    def _shape(self) -> ThrustTable:
        if len(self.command) < 2:
            raise ValueError("a thrust table needs at least 2 commands")
        if any(b <= a for a, b in itertools.pairwise(self.command)):
            raise ValueError("table commands must be strictly increasing")
        if self.command[0] < -1 or self.command[-1] > 1:
            raise ValueError("table commands must lie within [-1, 1]")
        for key in ("thrust", "torque"):
            values = getattr(self, key)
            if values is not None and len(values) != len(self.command):
                raise ValueError(
                    f"table {key} has {len(values)} values for {len(self.command)} commands"
                )
        return self


class Thruster(Frozen):
    """One thruster: housing link, rotor pose, mounting direction and its constants."""

    link: str = Field(description="URDF link of the housing; thrust and reactions act on it")
    position: Vec3 = Field(
        (0.0, 0.0, 0.0), description="rotor centre in the housing link frame [m]"
    )
    axis: Vec3 = Field(
        description="thrust direction for a positive command, in the link frame [1] (normalised)"
    )
    direction: Annotated[Literal[1, -1], BeforeValidator(_plus_minus_one)] = Field(
        description="b_dir: +1 if the rotor spins about +axis for positive thrust, −1 if reversed"
    )
    preset: str | None = Field(
        None,
        description="named parameter set (docs/thrusters.md): t200, t200-urbl, t200-scaled, "
        "t200-table-16v; keys given here override the preset's",
    )
    model: Literal["propeller", "table"] = Field(
        "propeller",
        description="'propeller': the motor + propeller model (paper 2.3); 'table': thrust "
        "from `table` at the lagged command, no rotor or motor dynamics",
    )
    motor: Motor | None = Field(None, description="the DC motor (see `motor`); propeller model")
    propeller: Propeller | None = Field(
        None, description="propeller constants (see `propeller`); propeller model"
    )
    rotor: Rotor | None = Field(
        None,
        description="the rotor joint (see `rotor`); a table thruster's rotor only idles "
        "(default inertia 1e-6 kg·m²)",
    )
    supply: Supply = Field(description="command to voltage (see `supply`)")
    table: ThrustTable | None = Field(None, description="thrust table (see `table`); table model")

    @model_validator(mode="after")
    def _model_parts(self) -> Thruster:
        if self.model == "propeller":
            for key in ("motor", "propeller", "rotor"):
                if getattr(self, key) is None:
                    raise ValueError(
                        f"a propeller thruster needs '{key}' (or a preset, e.g. preset: t200)"
                    )
            if self.table is not None:
                raise ValueError("'table' is for model: table; this thruster is a propeller")
        else:
            if self.table is None:
                raise ValueError("a table thruster needs 'table: {command: [...], thrust: [...]}'")
            for key in ("motor", "propeller"):
                if getattr(self, key) is not None:
                    raise ValueError(f"a table thruster has no '{key}'; remove it")
        return self

    @field_validator("axis")
    @classmethod
    def _unit_axis(cls, axis: Vec3) -> Vec3:
        norm = math.sqrt(sum(c * c for c in axis))
        if norm < 1e-9:
            raise ValueError("axis must be a non-zero vector")
        return (axis[0] / norm, axis[1] / norm, axis[2] / norm)


def _six_or_matrix(value: Any) -> Any:
    """Six numbers (a diagonal) or a 6×6 matrix (six rows of six)."""

    def numbers(row: Any) -> bool:
        return isinstance(row, list | tuple) and all(
            not isinstance(x, bool) and isinstance(x, int | float) for x in row
        )

    if isinstance(value, list | tuple) and len(value) == 6:
        if numbers(value):
            return [[float(value[i]) if i == j else 0.0 for j in range(6)] for i in range(6)]
        if all(numbers(row) and len(row) == 6 for row in value):
            return [[float(x) for x in row] for row in value]
    raise ValueError("expected 6 numbers (the diagonal) or a 6×6 matrix (6 rows of 6 numbers)")


Matrix6 = Annotated[tuple[tuple[Number, ...], ...], BeforeValidator(_six_or_matrix)]
Six = tuple[NonNegative, NonNegative, NonNegative, NonNegative, NonNegative, NonNegative]

AXIS_NAMES = ("x", "y", "z", "roll", "pitch", "yaw")


def _symmetric(name: str, m: tuple[tuple[float, ...], ...]) -> None:
    for i in range(6):
        for j in range(i + 1, 6):
            if abs(m[i][j] - m[j][i]) > 1e-9 * max(1.0, abs(m[i][j]), abs(m[j][i])):
                raise ValueError(
                    f"{name} must be symmetric: [{i}][{j}] = {m[i][j]:g} but "
                    f"[{j}][{i}] = {m[j][i]:g}"
                )


def _lowest_eigenvalue(m: tuple[tuple[float, ...], ...]) -> float:
    import numpy as np

    a = np.array(m, dtype=float)
    return float(np.linalg.eigvalsh(0.5 * (a + a.T)).min())


class Fossen(Frozen):
    """Fossen's rigid-body hydrodynamics (Fossen 2011, ch. 6): M_A ν̇_r + C_A(ν_r) ν_r + D(ν_r) ν_r.

    ν_r = [u v w p q r] relative to the water, at ``point``. Matrices are the positive
    ones of the equation (M_A = −diag(X_u̇, …) in SNAME notation; damping likewise),
    in the frame named by ``frame``. Buoyancy and weight stay with the links (field).
    """

    frame: Literal["flu", "frd"] = Field(
        "flu",
        description="axes the matrices are written in: flu (x forward, y left, z up: "
        "ours) or frd (x forward, y starboard, z down: Fossen's/SNAME's, converted on build)",
    )
    point: Vec3 = Field(
        (0.0, 0.0, 0.0),
        description="where the coefficients are taken (e.g. the centre of gravity), in the "
        "root link frame [m]",
    )
    added_mass: Matrix6 = Field(
        ((0.0,) * 6,) * 6,
        description="added mass M_A: 6 numbers (diagonal) or 6×6 [kg, kg·m, kg·m²]; "
        "symmetric, positive semi-definite",
    )
    linear_damping: Matrix6 = Field(
        ((0.0,) * 6,) * 6,
        description="linear damping D_l: 6 numbers (diagonal) or 6×6 [N·s/m, N·s, N·m·s/rad]; "
        "wrench −D_l ν_r, must dissipate (symmetric part positive semi-definite)",
    )
    coriolis: bool = Field(
        True,
        description="include the added-mass Coriolis and centripetal term C_A(ν_r) ν_r (its "
        "Munk moment turns a body broadside to the flow); false: neglected",
    )
    quadratic_damping: Six = Field(
        (0.0,) * 6,
        description="quadratic damping per axis, ≥ 0 [N·s²/m², N·m·s²/rad²]: wrench "
        "component −d_i |ν_i| ν_i",
    )

    @field_validator("added_mass")
    @classmethod
    def _spd_mass(cls, m: Any) -> Any:
        _symmetric("added_mass", m)
        low = _lowest_eigenvalue(m)
        if low < -1e-9:
            raise ValueError(
                f"added_mass must be positive semi-definite; it has eigenvalue {low:g}"
            )
        return m

    @field_validator("linear_damping")
    @classmethod
    def _dissipative(cls, m: Any) -> Any:
        for i in range(6):
            if m[i][i] < 0:
                raise ValueError(
                    f"negative linear damping {m[i][i]:g} on {AXIS_NAMES[i]}: damping must "
                    "take energy out (give the magnitude, not SNAME's negative X_u)"
                )
        low = _lowest_eigenvalue(m)
        if low < -1e-9:
            raise ValueError(
                f"linear_damping would add energy: its symmetric part has eigenvalue {low:g} < 0"
            )
        return m


class Simulation(Frozen):
    """Default time steps and accuracy of a run (the CLI may override them)."""

    step: Positive = Field(0.1, description="largest integrator step [s]")
    control_period: Positive = Field(
        0.02, description="commands are sampled and held for this period [s]"
    )
    output_period: Positive = Field(
        0.1, description="one CSV row per this period [s]; a multiple of control_period"
    )
    tolerance: NonNegative = Field(
        1e-6,
        description="local error per step [m, rad, m/s, rad/s; voltage in units of the "
        "supply]; 0 = fixed steps of 'step'",
    )


class InitialPose(Frozen):
    """Where a run starts, at rest."""

    position: Vec3 = Field((0.0, 0.0, 0.0), description="position in the world (ENU) [m]")
    rpy: Vec3 = Field((0.0, 0.0, 0.0), description="roll, pitch, yaw (fixed axes x-y-z) [rad]")


class Defaults(Frozen):
    """Entries merged under every link / thruster before validation."""

    link: dict[str, Any] = Field(
        default_factory=dict, description="defaults of every links.* entry"
    )
    thruster: dict[str, Any] = Field(
        default_factory=dict, description="defaults of every thrusters.* entry"
    )


class VehicleSpec(Frozen):
    """A whole overlay file."""

    name: str = Field(description="vehicle name")
    description: str = Field("", description="free text")
    urdf: str = Field(description="path of the URDF, relative to this file")
    water: Water = Field(Water(), description="the fluid (see `water`)")
    defaults: Defaults = Field(
        Defaults(),
        description="entries merged under every link / thruster: keys `link`, `thruster`",
    )
    links: dict[str, LinkHydro] = Field(
        default_factory=dict, description="hydrodynamics per URDF link name"
    )
    thrusters: dict[str, Thruster] = Field(
        default_factory=dict, description="thrusters by name, in numbering order"
    )
    simulation: Simulation = Field(Simulation(), description="run sampling and accuracy")
    initial: InitialPose = Field(InitialPose(), description="start pose of a run (at rest)")
    profiles: str = Field(
        "profiles", description="folder of command profiles, relative to this file"
    )
    fossen: Fossen | None = Field(
        None,
        description="Fossen's added mass, Coriolis and damping on the root body (see `fossen`); "
        "null: the paper's field drag only",
    )
    joystick: JoystickSpec = Field(
        JoystickSpec(),
        description="how joystick axes and RC channels drive the demand axes (docs/joystick.md); "
        "default: the xbox preset",
    )


@dataclass(frozen=True)
class LoadedVehicle:
    """A validated overlay with where it came from (for resolving paths and pointing at lines)."""

    spec: VehicleSpec
    path: Path
    lines: LineMap

    @property
    def urdf_path(self) -> Path:
        """Absolute path of the URDF."""
        return (self.path.parent / self.spec.urdf).resolve()

    @property
    def profiles_dir(self) -> Path:
        """Absolute path of the profile folder."""
        return (self.path.parent / self.spec.profiles).resolve()


def _merge(defaults: Any, entry: Any, lines: LineMap, dloc: KeyPath, eloc: KeyPath) -> Any:
    """Deep-merge ``entry`` over ``defaults``; keys taken from defaults keep their lines."""
    if not isinstance(defaults, dict) or not isinstance(entry, dict):
        return copy.deepcopy(entry)
    out = dict(entry)
    for key, value in defaults.items():
        if key in entry:
            out[key] = _merge(value, entry[key], lines, (*dloc, key), (*eloc, key))
        else:
            out[key] = copy.deepcopy(value)
            for loc, line in list(lines.lines.items()):
                if loc[: len(dloc) + 1] == (*dloc, key):
                    lines.lines.setdefault((*eloc, *loc[len(dloc) :]), line)
    return out


def load_vehicle(path: Path | str) -> LoadedVehicle:
    """Read and validate a vehicle overlay."""
    path = Path(path)
    data, lines = load_yaml(path)
    if not isinstance(data, dict):
        raise SpecError(path, None, "expected a mapping of vehicle keys at the top level", 1)
    defaults = data.get("defaults", {})
    if isinstance(defaults, dict):
        for section, target in (("link", "links"), ("thruster", "thrusters")):
            base = defaults.get(section, {})
            entries = data.get(target)
            if isinstance(base, dict) and isinstance(entries, dict):
                data[target] = {
                    name: _merge(base, entry, lines, ("defaults", section), (target, name))
                    for name, entry in entries.items()
                }
    entries = data.get("thrusters")
    if isinstance(entries, dict):
        for name, entry in entries.items():
            if isinstance(entry, dict) and "preset" in entry:
                entries[name] = apply_preset(entry, lines, ("thrusters", name))
    spec = validate(VehicleSpec, data, lines)
    sim = spec.simulation
    ratio = sim.output_period / sim.control_period
    if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
        raise lines.error(
            ("simulation", "output_period"),
            f"output_period {sim.output_period} s must be a multiple of control_period "
            f"{sim.control_period} s",
        )
    return LoadedVehicle(spec, path, lines)
