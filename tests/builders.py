"""Small test vehicles written to a temp folder: a URDF of primitive links + an overlay."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import yaml

from urblc.compile.vehicle import CompiledVehicle, compile_path

REPO = Path(__file__).resolve().parents[1]
BLUEROV2_URDF = REPO / "urdf" / "bluerov2.urdf"


def box_inertia(m: float, a: float, b: float, c: float) -> tuple[float, float, float]:
    """Solid box a×b×c about its centroid."""
    return (m * (b * b + c * c) / 12, m * (a * a + c * c) / 12, m * (a * a + b * b) / 12)


def link_xml(name: str, mass: float, inertia: tuple[float, float, float], com=(0, 0, 0)) -> str:
    ixx, iyy, izz = inertia
    cx, cy, cz = com
    return (
        f'<link name="{name}"><inertial><origin xyz="{cx} {cy} {cz}"/><mass value="{mass}"/>'
        f'<inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="0" ixz="0" iyz="0"/></inertial></link>'
    )


def joint_xml(name: str, parent: str, child: str, xyz=(0, 0, 0)) -> str:
    x, y, z = xyz
    return (
        f'<joint name="{name}" type="fixed"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{x} {y} {z}"/></joint>'
    )


def write_vehicle(tmp: Path, urdf: str, overlay: dict, name: str = "test") -> Path:
    """Write ``name.urdf`` and ``name.yaml`` (urdf key filled in); return the overlay path."""
    tmp.mkdir(parents=True, exist_ok=True)
    (tmp / f"{name}.urdf").write_text(urdf)
    data = {"name": name, "urdf": f"{name}.urdf", **overlay}
    path = tmp / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def single_body(
    tmp: Path,
    mass: float,
    inertia: tuple[float, float, float],
    hydro: dict,
    water: dict | None = None,
    com=(0, 0, 0),
) -> CompiledVehicle:
    """One rigid link (``body``) under a massless root, no thrusters."""
    urdf = (
        '<robot name="one"><link name="base_link"/>'
        + link_xml("body", mass, inertia, com)
        + joint_xml("body_joint", "base_link", "body")
        + "</robot>"
    )
    overlay = {"water": water or {"density": 1000.0, "gravity": 9.81}, "links": {"body": hydro}}
    return compile_path(write_vehicle(tmp, urdf, overlay, "one"))


def cube(
    tmp: Path, side: float, density: float, drag: float, water: dict, rotational_drag: float = 0.01
) -> CompiledVehicle:
    """A solid cube (one link) of ``density`` with linear drag ν A = ``drag`` [N·s/m]."""
    m = density * side**3
    hydro = {
        "density": density,
        "drag_area": side * side,
        "drag_coefficient": drag / (side * side),
        "rotational_drag": rotational_drag,
    }
    return single_body(tmp, m, box_inertia(m, side, side, side), hydro, water=water)


def bluerov2_subset(tmp: Path, links: list[str], overlay_links: dict, extra: dict | None = None):
    """A URDF with only some BlueROV2 parts (their fixed joints to base_link kept)."""
    tree = ET.parse(BLUEROV2_URDF)
    root = tree.getroot()
    keep = {"base_link", *links}
    for el in list(root):
        if el.tag == "link" and el.get("name") not in keep:
            root.remove(el)
        if el.tag == "joint" and el.find("child").get("link") not in keep:
            root.remove(el)
    urdf = ET.tostring(root, encoding="unicode")
    overlay = {"links": overlay_links, **(extra or {})}
    return compile_path(write_vehicle(tmp, urdf, overlay, "subset"))


T200_URBL = {  # URBL's original T200 record (facts page), stiff: rotor J = 1e-6, L = 0.077
    "direction": 1,
    "motor": {"resistance": 0.18, "inductance": 0.077, "constant": 1.0},
    "propeller": {"k_m": 0.1, "k_r": 1.0, "k_loss": 1.0, "efficiency": 0.4},
    "rotor": {"inertia": 1.0e-6, "damping": 0.1},
    "supply": {"voltage": 14.8, "lag": 0.1},
}


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / math.sqrt(float(v @ v))


KEEP = object()


def with_water(vehicle, surface=KEEP, floor=KEEP, current=KEEP, fossen=KEEP):
    """The vehicle in other water: a surface or floor height [m] (None: none; a surface
    moves one the vehicle was compiled with, whose shapes it keeps), a current
    [m/s] ((3,) or rows [t, vx, vy, vz]; None: still), Fossen ``Params`` (None: none)."""
    import dataclasses

    from urblc.models import current as current_model
    from urblc.models import registered, seabed
    from urblc.models.base import CompiledModel

    present = {m.name: m.params for m in vehicle.models}
    if surface is not KEEP:
        old_surface = present.get("surface")
        assert surface is None or old_surface is not None, "compile it with a surface first"
        present["surface"] = (
            None if surface is None else old_surface._replace(level=np.array(float(surface)))
        )
    if floor is not KEEP:
        old = present.get("seabed")
        assert floor is None or old is not None, "no contact points to put on a floor"
        present["seabed"] = (
            None
            if floor is None
            else seabed.seabed_params(old.points, vehicle.mass, vehicle.gravity, floor)
        )
    if current is not KEEP:
        present["current"] = (
            None if current is None else current_model.Params(np.asarray(current, dtype=float))
        )
    if fossen is not KEEP:
        present["fossen"] = fossen
    models = tuple(
        CompiledModel(m, present[m.name]) for m in registered() if present.get(m.name) is not None
    )
    return dataclasses.replace(vehicle, models=models)


def replace_params(vehicle, name: str, params):
    """The vehicle with the force model ``name``'s arrays replaced."""
    import dataclasses

    models = tuple(
        dataclasses.replace(m, params=params) if m.name == name else m for m in vehicle.models
    )
    return dataclasses.replace(vehicle, models=models)


def replace_once(text: str, old: str, new: str) -> str:
    """``text`` with the one occurrence of ``old`` replaced (fails if there is not exactly one)."""
    assert text.count(old) == 1, f"{old!r} occurs {text.count(old)} times"
    return text.replace(old, new)


def line_with(text: str, marker: str) -> int:
    """The 1-based number of the one line of ``text`` containing ``marker``."""
    hits = [i for i, line in enumerate(text.splitlines(), 1) if marker in line]
    assert len(hits) == 1, f"marker {marker!r} is on lines {hits}"
    return hits[0]
