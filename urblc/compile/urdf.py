"""Read a URDF: per-link inertials with yourdfpy, the multibody with Pinocchio.

urblc models rigid vehicles: every URDF joint must be ``fixed`` (Pinocchio merges them
into the free-flyer root); thruster rotors are added by the compiler from the overlay.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from urblc.errors import SpecError
from urblc.schema.yamlio import read_text


@dataclass(frozen=True)
class LinkInertial:
    """Mass properties of one URDF link, in that link's frame."""

    mass: float  # [kg]
    com: np.ndarray  # [m] centre of mass in the link frame


@dataclass(frozen=True)
class CollisionShape:
    """One URDF <collision> primitive, posed in its link's frame."""

    kind: str  # "box", "cylinder" or "sphere"
    size: tuple[float, ...]  # box: its 3 edges; cylinder: (radius, length); sphere: (radius,)
    pose: np.ndarray  # 4×4 placement in the link frame (a cylinder's axis is its local z)


@dataclass(frozen=True)
class UrdfInfo:
    """What the compiler needs from the URDF text."""

    path: Path
    text: str
    robot_name: str
    root_link: str
    links: dict[str, LinkInertial]
    # per link, points of its <collision> shapes in the link frame [m] (see ``shape_points``)
    collisions: dict[str, np.ndarray] = field(default_factory=dict)
    # per link, its <collision> primitives (meshes left out: their shapes need the mesh files)
    shapes: dict[str, list[CollisionShape]] = field(default_factory=dict)


RING = 8  # points on each end circle of a cylinder


def shape_points(geometry) -> np.ndarray | None:
    """Points that bound one collision shape, in its own frame: where it can touch a floor.

    A box's 8 corners; a cylinder's two end circles, RING points each (a flat floor meets
    it at a rim point: within r (1 − cos(π/RING)) = 8 % of r); a sphere's 6 poles. None
    for a mesh (its bounds need the mesh file).
    """
    if geometry.box is not None:
        half = 0.5 * np.asarray(geometry.box.size, dtype=float)
        return np.array(list(itertools.product(*[(-h, h) for h in half])))
    if geometry.cylinder is not None:
        r, end = float(geometry.cylinder.radius), 0.5 * float(geometry.cylinder.length)
        angle = 2 * np.pi * np.arange(RING) / RING
        ring = np.column_stack((r * np.cos(angle), r * np.sin(angle)))
        return np.vstack([np.column_stack((ring, np.full(RING, z))) for z in (-end, end)])
    if geometry.sphere is not None:
        r = float(geometry.sphere.radius)
        return np.vstack((r * np.eye(3), -r * np.eye(3)))
    return None


def collision_shape(geometry, pose: np.ndarray) -> CollisionShape | None:
    """The primitive of one <collision> geometry; None for a mesh."""
    if geometry.box is not None:
        return CollisionShape("box", tuple(float(x) for x in geometry.box.size), pose)
    if geometry.cylinder is not None:
        size = (float(geometry.cylinder.radius), float(geometry.cylinder.length))
        return CollisionShape("cylinder", size, pose)
    if geometry.sphere is not None:
        return CollisionShape("sphere", (float(geometry.sphere.radius),), pose)
    return None


def read_urdf(path: Path) -> UrdfInfo:
    """Parse and check a URDF; raise ``SpecError`` naming the file on any problem."""
    import logging

    import yourdfpy  # lazy: pulls trimesh (~0.7 s)
    from lxml import etree  # yourdfpy's own XML parser

    try:
        missing = not path.exists()
    except (OSError, ValueError):  # a name too long, say: read_text says what is wrong
        missing = False
    if missing:
        raise SpecError(path, None, "URDF file not found")
    text = read_text(path)
    try:  # XML errors first, with their line (yourdfpy would hide them)
        root = etree.fromstring(text.encode("utf-8"))
    except etree.XMLSyntaxError as err:
        line = err.lineno if err.lineno else None
        raise SpecError(path, None, f"not a valid URDF (XML: {err.msg})", line) from None
    if root.tag != "robot":
        raise SpecError(
            path,
            None,
            f"not a valid URDF (root element <{root.tag}>, expected <robot>)",
            root.sourceline,
        )
    _check_structure(path, root)
    log = logging.getLogger("yourdfpy")
    level = log.level
    log.setLevel(logging.CRITICAL)  # it logs parse problems itself; we report them once
    try:
        urdf = yourdfpy.URDF.load(
            str(path),
            build_scene_graph=False,
            build_collision_scene_graph=False,
            load_meshes=False,
            load_collision_meshes=False,
        )
    except Exception as err:  # yourdfpy raises many kinds; all mean "not a URDF"
        detail = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise SpecError(path, None, f"not a valid URDF ({detail})") from None
    finally:
        log.setLevel(level)
    robot = urdf.robot
    if not robot.links:
        raise SpecError(path, None, "URDF has no links")
    if not any(link.inertial is not None and link.inertial.mass > 0 for link in robot.links):
        raise SpecError(
            path,
            None,
            "the vehicle has no mass: every link's <inertial> <mass> is 0 or missing",
        )
    for joint in robot.joints:
        if joint.type != "fixed":
            raise SpecError(
                path,
                f"joint {joint.name}",
                f"type '{joint.type}' is not supported; urblc vehicles are rigid (every joint "
                "fixed) and thruster rotors are added from the overlay",
            )
    children = {j.child for j in robot.joints}
    roots = [link.name for link in robot.links if link.name not in children]
    if len(roots) != 1:
        raise SpecError(path, None, f"URDF must have exactly one root link, found {roots}")
    links: dict[str, LinkInertial] = {}
    collisions: dict[str, np.ndarray] = {}
    shapes: dict[str, list[CollisionShape]] = {}
    for link in robot.links:
        if link.inertial is None:
            links[link.name] = LinkInertial(0.0, np.zeros(3))
        else:
            origin = np.eye(4) if link.inertial.origin is None else link.inertial.origin
            links[link.name] = LinkInertial(float(link.inertial.mass), np.array(origin[:3, 3]))
        points = []
        for collision in link.collisions:
            pose = np.eye(4) if collision.origin is None else np.asarray(collision.origin)
            local = shape_points(collision.geometry)
            if local is not None:
                points.append(local @ pose[:3, :3].T + pose[:3, 3])
            shape = collision_shape(collision.geometry, pose)
            if shape is not None:
                shapes.setdefault(link.name, []).append(shape)
        if points:
            collisions[link.name] = np.vstack(points)
    return UrdfInfo(path, text, robot.name, roots[0], links, collisions, shapes)


LIMIT = 1e9  # the largest magnitude of a URDF number (lengths [m], masses [kg], inertias)
ANGLE_LIMIT = 1e3  # [rad] the largest magnitude of an <origin> angle
INERTIA_TOLERANCE = 1e-4  # of the largest principal moment: round-off of printed inertias

# (element, attribute) -> (how many numbers, what they must be): every number urblc reads
_NUMBERS = {
    ("origin", "xyz"): (3, "3 finite numbers [m], each at most 1e9 in magnitude"),
    ("origin", "rpy"): (3, "3 finite angles [rad], each at most 1000 in magnitude"),
    ("axis", "xyz"): (3, "3 finite numbers, each at most 1e9 in magnitude"),
    ("box", "size"): (3, "3 non-negative numbers [m], each at most 1e9"),
    ("cylinder", "radius"): (1, "a non-negative number [m], at most 1e9"),
    ("cylinder", "length"): (1, "a non-negative number [m], at most 1e9"),
    ("sphere", "radius"): (1, "a non-negative number [m], at most 1e9"),
    ("mesh", "scale"): (3, "3 finite numbers, each at most 1e9 in magnitude"),
    **{
        ("inertia", name): (1, "a finite number [kg·m²], at most 1e9 in magnitude")
        for name in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    },
}
_NON_NEGATIVE = {"box", "cylinder", "sphere"}


def _numbers_ok(tag: str, attr: str, text: str, count: int) -> bool:
    parts = text.split()
    try:
        values = [float(part) for part in parts]
    except ValueError:
        return False
    limit = ANGLE_LIMIT if attr == "rpy" else LIMIT
    low = 0.0 if tag in _NON_NEGATIVE else -limit
    return len(values) == count and all(low <= v <= limit for v in values)  # NaN fails


def _check_numbers(path: Path, element, key: str) -> None:
    """Every number urblc reads under a <link> or <joint>: finite, in range, with its line."""
    for child in element.iter():
        for attr, text in child.attrib.items():
            expected = _NUMBERS.get((child.tag, attr))
            if expected is not None and not _numbers_ok(child.tag, attr, text, expected[0]):
                raise SpecError(
                    path,
                    key,
                    f"<{child.tag}> {attr} must be {expected[1]}, got {text!r}",
                    child.sourceline,
                )


def _check_inertia(path: Path, inertia, key: str) -> None:
    """A rigid body's inertia: positive semi-definite, its principal moments a triangle.

    (Each principal moment at most the sum of the other two, within round-off.)
    """
    get = {
        name: float(inertia.get(name, "0")) for name in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    }
    matrix = np.array(
        [
            [get["ixx"], get["ixy"], get["ixz"]],
            [get["ixy"], get["iyy"], get["iyz"]],
            [get["ixz"], get["iyz"], get["izz"]],
        ]
    )
    moments = np.linalg.eigvalsh(matrix)  # ascending
    tol = INERTIA_TOLERANCE * max(abs(moments[-1]), abs(moments[0]))
    text = ", ".join(f"{m:.6g}" for m in moments)
    if moments[0] < -tol:
        raise SpecError(
            path,
            key,
            f"<inertia> is not positive semi-definite: its principal moments are ({text}) "
            "kg·m², and a rigid body has none below 0",
            inertia.sourceline,
        )
    if moments[2] > moments[0] + moments[1] + tol:
        raise SpecError(
            path,
            key,
            f"<inertia> has principal moments ({text}) kg·m²: the largest exceeds the sum of "
            "the other two, which no rigid body does (triangle inequality)",
            inertia.sourceline,
        )


def _check_structure(path: Path, root) -> None:
    """What yourdfpy and urdfdom report badly (or on stderr): names, links, masses, numbers."""
    links: dict[str, int] = {}
    for link in root.findall("link"):  # <robot>'s own children (not <transmission>'s)
        name = link.get("name")
        if not name:
            raise SpecError(path, None, "not a valid URDF (a <link> has no name)", link.sourceline)
        if name in links:
            raise SpecError(
                path,
                f"link {name}",
                f"defined twice (lines {links[name]} and {link.sourceline})",
                link.sourceline,
            )
        links[name] = link.sourceline
        mass = link.find("inertial/mass")
        if mass is not None:
            text = mass.get("value")
            if text is None:
                raise SpecError(
                    path, f"link {name}", "<mass> has no value attribute", mass.sourceline
                )
            try:
                value = float(text)
            except ValueError:
                value = float("nan")
            if not value >= 0 or value == float("inf"):
                raise SpecError(
                    path,
                    f"link {name}",
                    f"mass must be a non-negative number of kg, got {text!r}",
                    mass.sourceline,
                )
            if value > LIMIT:
                raise SpecError(
                    path,
                    f"link {name}",
                    f"mass must be at most 1e9 kg, got {text!r}",
                    mass.sourceline,
                )
        _check_numbers(path, link, f"link {name}")
        inertia = link.find("inertial/inertia")
        if inertia is not None:
            _check_inertia(path, inertia, f"link {name}")
    joints: dict[str, int] = {}
    parents: dict[str, str] = {}
    for joint in root.findall("joint"):
        name = joint.get("name")
        if not name:
            raise SpecError(
                path, None, "not a valid URDF (a <joint> has no name)", joint.sourceline
            )
        if name in joints:
            raise SpecError(
                path,
                f"joint {name}",
                f"defined twice (lines {joints[name]} and {joint.sourceline})",
                joint.sourceline,
            )
        joints[name] = joint.sourceline
        _check_numbers(path, joint, f"joint {name}")
        for end in ("parent", "child"):
            element = joint.find(end)
            target = element.get("link") if element is not None else None
            if not target:
                raise SpecError(path, f"joint {name}", f"has no <{end} link=...>", joint.sourceline)
            if target not in links:
                raise SpecError(
                    path,
                    f"joint {name}",
                    f"{end} link '{target}' is not defined; links are: {', '.join(sorted(links))}",
                    element.sourceline,
                )
        child = joint.find("child").get("link")  # checked above
        if child in parents:
            raise SpecError(
                path,
                f"joint {name}",
                f"link '{child}' already has a parent (joint {parents[child]}); a URDF is a tree",
                joint.sourceline,
            )
        parents[child] = name


def build_model(info: UrdfInfo, gravity: float):  # -> pin.Model
    """The Pinocchio model: free-flyer root, fixed joints merged, gravity along −z."""
    import pinocchio as pin

    try:
        model = pin.buildModelFromXML(info.text, pin.JointModelFreeFlyer())
    except Exception as err:  # urdfdom reports through a generic C++ exception
        detail = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise SpecError(info.path, None, f"Pinocchio cannot build the URDF ({detail})") from None
    model.gravity.linear = np.array([0.0, 0.0, -gravity])
    return model


def link_placement(model, path: Path, link: str, key: str, line: int | None, overlay: Path):
    """Placement of a URDF link in the root joint frame (a ``pin.SE3``)."""
    import pinocchio as pin

    if not model.existFrame(link, pin.FrameType.BODY):
        names = sorted(f.name for f in model.frames if f.type == pin.FrameType.BODY)
        shown = key if key.isprintable() else repr(key)  # a message is one line
        raise SpecError(
            overlay, shown, f"no link {link!r} in {path.name}; links are: {', '.join(names)}", line
        )
    frame = model.frames[model.getFrameId(link, pin.FrameType.BODY)]
    return frame.placement
