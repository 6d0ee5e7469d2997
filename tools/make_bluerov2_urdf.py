#!/usr/bin/env python3
"""Generate ``urdf/bluerov2.urdf`` and ``urdf/bluerov2_ballasted.urdf``: a standard
(non-Heavy) BlueROV2, vectored frame, as one fixed link per physical part, each a solid
homogeneous primitive.

``bluerov2.urdf`` holds the paper's parts (Appendix A, five 0.2 kg lead weights).
``bluerov2_ballasted.urdf`` is the kit as it is flown: the same parts with foam and lead
trimmed to Blue Robotics' figures (staff, on their forum): the foam
blocks sized so that the vehicle without ballast is 1.4 kgf buoyant, and seven 0.2 kg lead
weights on the bottom plate, which leave it slightly buoyant (+0.12 kgf) at 11.0 kg.

Sources
-------
* Masses and densities: "Developing a Framework for Modeling Underwater
  Vehicles in Modelica", Appendix A (BlueROV2 component table).
* Thruster positions and numbering: the paper's Figure 9 (ArduSub vectored
  frame) with positions taken from the public Gazebo BlueROV2 models.
* Free dimensions (plate outlines, tube radii, ...) are approximate; the one
  remaining dimension of every part is solved so that the primitive's volume
  equals mass / density exactly.

Conventions: SI units, body frame FLU (x forward, y left, z up) with origin at
the frame centre. ``base_link`` carries no inertia; every part link is attached
by a ``fixed`` joint ``<link>_joint`` with rpy = 0 and sits at the part's
centroid. Cylinders whose axis is not z get a rotated visual/collision/inertial
origin; the inertia written is the tensor expressed in the LINK frame.

Usage: python3 tools/make_bluerov2_urdf.py [output_folder]
Pure stdlib + numpy; the output is deterministic (byte-identical reruns).
"""

import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

MATERIALS = {  # name -> rgba
    "hdpe": (0.1, 0.1, 0.1, 1.0),
    "foam": (0.95, 0.8, 0.1, 1.0),
    "tube": (0.7, 0.7, 0.75, 0.5),
    "battery": (0.2, 0.2, 0.2, 1.0),
    "lead": (0.45, 0.45, 0.5, 1.0),
    "lumen": (1.0, 1.0, 1.0, 1.0),
    "thruster": (0.05, 0.1, 0.35, 1.0),
}

RHO_HDPE, RHO_LEAD = 970.0, 11340.0
S2 = 1.0 / math.sqrt(2.0)


def box_thickness(mass, rho, a, b):
    """Third box edge so that a*b*t == mass/rho."""
    return mass / rho / (a * b)


def cyl_length(mass, rho, r):
    """Cylinder length so that pi r^2 L == mass/rho."""
    return mass / rho / (math.pi * r * r)


def rpy_z_to(axis):
    """rpy (URDF: R = Rz(yaw) Ry(pitch) Rx(roll)) mapping local +z onto unit `axis`."""
    x, y, z = axis
    return (0.0, math.atan2(math.hypot(x, y), z), math.atan2(y, x) if (x or y) else 0.0)


def rot(rpy):
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


# The ballasted kit (Blue Robotics staff: about 1.4 kgf buoyant without ballast, 11-12 kg
# in air with ballast and battery): foam of the paper's density (288 kg/m³) in blocks of
# 0.178 kg (the paper's 0.148 kg gives 1.11 kgf without ballast), seven lead weights.
KIT_FAIRING_MASS = 0.178
KIT_BALLAST_X = (-0.15, -0.10, -0.05, 0.0, 0.05, 0.10, 0.15)
PAPER_FAIRING_MASS = 0.148
PAPER_BALLAST_X = (-0.10, -0.05, 0.0, 0.05, 0.10)


def parts(kit=False):
    """Yield (name, material, mass, rho, shape, xyz, rpy); ``kit``: the ballasted kit.

    shape = ('box', sx, sy, sz) | ('cylinder', r, L).
    """
    fairing_mass = KIT_FAIRING_MASS if kit else PAPER_FAIRING_MASS
    ballast_x = KIT_BALLAST_X if kit else PAPER_BALLAST_X
    # Bottom plate (HDPE), 0.40 x 0.22 x t, bottom face at z = -0.127.
    t_bot = box_thickness(0.25, RHO_HDPE, 0.40, 0.22)
    yield (
        "bottom_plate",
        "hdpe",
        0.25,
        RHO_HDPE,
        ("box", 0.40, 0.22, t_bot),
        (0.0, 0.0, -0.127 + t_bot / 2),
        None,
    )
    # Side plates (HDPE), 0.457 x t x 0.24, outer face at |y| = 0.169.
    t_side = box_thickness(0.5, RHO_HDPE, 0.457, 0.24)
    for side, s in (("left", 1), ("right", -1)):
        yield (
            f"side_plate_{side}",
            "hdpe",
            0.5,
            RHO_HDPE,
            ("box", 0.457, t_side, 0.24),
            (0.0, s * (0.169 - t_side / 2), 0.0),
            None,
        )
    # Top plates (HDPE) 0.14 x 0.09 x t, top face at z = 0.127; foam fairing block under each.
    t_top = box_thickness(0.1, RHO_HDPE, 0.14, 0.09)
    h_fair = box_thickness(fairing_mass, 288.0, 0.14, 0.09)
    corners = [
        (fb, lr, sx * 0.12, sy * 0.10)
        for fb, sx in (("front", 1), ("rear", -1))
        for lr, sy in (("left", 1), ("right", -1))
    ]
    for fb, lr, x, y in corners:
        yield (
            f"top_plate_{fb}_{lr}",
            "hdpe",
            0.1,
            RHO_HDPE,
            ("box", 0.14, 0.09, t_top),
            (x, y, 0.127 - t_top / 2),
            None,
        )
    for fb, lr, x, y in corners:
        yield (
            f"fairing_{fb}_{lr}",
            "foam",
            fairing_mass,
            288.0,
            ("box", 0.14, 0.09, h_fair),
            (x, y, 0.127 - t_top - h_fair / 2),
            None,
        )
    # Enclosures: solid cylinders along x.
    along_x = rpy_z_to((1.0, 0.0, 0.0))
    yield (
        "electronics_enclosure",
        "tube",
        3.2573,
        925.0,
        ("cylinder", 0.0572, cyl_length(3.2573, 925.0, 0.0572)),
        (0.0, 0.0, 0.045),
        along_x,
    )
    yield (
        "battery_enclosure",
        "battery",
        1.654,
        830.0,
        ("cylinder", 0.0445, cyl_length(1.654, 830.0, 0.0445)),
        (-0.02, 0.0, -0.06),
        along_x,
    )
    # Lead ballast 0.05 x 0.03 x t resting on the bottom plate.
    t_lead = box_thickness(0.2, RHO_LEAD, 0.05, 0.03)
    for i, x in enumerate(ballast_x, 1):
        yield (
            f"ballast_{i}",
            "lead",
            0.2,
            RHO_LEAD,
            ("box", 0.05, 0.03, t_lead),
            (x, 0.0, -0.127 + t_bot + t_lead / 2),
            None,
        )
    # Lumen lights: cylinders along x.
    for i, (y, z) in enumerate(((0.07, 0.06), (-0.07, 0.06), (0.07, -0.06), (-0.07, -0.06)), 1):
        yield (
            f"lumen_{i}",
            "lumen",
            0.05,
            1000.0,
            ("cylinder", 0.02, cyl_length(0.05, 1000.0, 0.02)),
            (0.205, y, z),
            along_x,
        )
    # T200 thruster housings: cylinder axis along the thrust axis.
    # Horizontal axes as in the paper's Figure 12 (the X of the vectored frame: diagonal
    # thrusters 1/4 and 2/3 parallel), positions from the Gazebo models.
    thrusters = [
        ((0.14, -0.092, 0.0), (S2, S2, 0.0)),
        ((0.14, 0.092, 0.0), (S2, -S2, 0.0)),
        ((-0.15, -0.092, 0.0), (S2, -S2, 0.0)),
        ((-0.15, 0.092, 0.0), (S2, S2, 0.0)),
        ((0.0, -0.109, 0.077), (0.0, 0.0, 1.0)),
        ((0.0, 0.109, 0.077), (0.0, 0.0, 1.0)),
    ]
    for i, (xyz, axis) in enumerate(thrusters, 1):
        yield (
            f"thruster_{i}",
            "thruster",
            0.3603,
            1880.0,
            ("cylinder", 0.045, cyl_length(0.3603, 1880.0, 0.045)),
            xyz,
            rpy_z_to(axis) if axis != (0.0, 0.0, 1.0) else None,
        )


def shape_inertia(mass, shape):
    """Solid-primitive inertia about the centroid, in the primitive's own frame."""
    if shape[0] == "box":
        _, a, b, c = shape
        return np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) * mass / 12.0
    _, r, L = shape
    i_perp = mass * (3 * r * r + L * L) / 12.0
    return np.diag([i_perp, i_perp, mass * r * r / 2.0])


def f(v):
    """Shortest round-trip float text; tiny rotation noise snapped to 0."""
    v = float(v)
    return "0" if abs(v) < 1e-15 else repr(v)


def vec(v):
    return " ".join(f(x) for x in v)


def link_xml(name, material, mass, shape, xyz, rpy):
    rpy = rpy or (0.0, 0.0, 0.0)
    inertia = rot(rpy) @ shape_inertia(mass, shape) @ rot(rpy).T  # link-frame tensor
    inertia = (inertia + inertia.T) / 2
    origin = f'<origin xyz="0 0 0" rpy="{vec(rpy)}"/>'
    geom = (
        f'<box size="{vec(shape[1:])}"/>'
        if shape[0] == "box"
        else f'<cylinder radius="{f(shape[1])}" length="{f(shape[2])}"/>'
    )
    (ixx, ixy, ixz), (_, iyy, iyz), (_, _, izz) = inertia
    return f"""  <link name="{name}">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="{f(mass)}"/>
      <inertia ixx="{f(ixx)}" ixy="{f(ixy)}" ixz="{f(ixz)}" \
iyy="{f(iyy)}" iyz="{f(iyz)}" izz="{f(izz)}"/>
    </inertial>
    <visual>
      {origin}
      <geometry>{geom}</geometry>
      <material name="{material}"/>
    </visual>
    <collision>
      {origin}
      <geometry>{geom}</geometry>
    </collision>
  </link>
  <joint name="{name}_joint" type="fixed">
    <parent link="base_link"/>
    <child link="{name}"/>
    <origin xyz="{vec(xyz)}" rpy="0 0 0"/>
  </joint>
"""


KIT_LINE = """
    * the ballasted kit: foam blocks of 0.178 kg (1.4 kgf buoyant without
      ballast) and seven 0.2 kg lead weights (Blue Robotics staff, forum);"""


def build(kit=False):
    out = [
        '<?xml version="1.0"?>\n',
        """<!--
  GENERATED by tools/make_bluerov2_urdf.py - do not edit by hand.
  Sources:
    * masses and densities: "Developing a Framework for Modeling Underwater
      Vehicles in Modelica", Appendix A;{kit_line}
    * thruster numbering: the paper's Figure 9 (ArduSub vectored frame);
      thruster positions: public Gazebo BlueROV2 models.
  Each part is a solid homogeneous primitive whose volume equals mass/density.
  Inertias are about the link origin (part centroid) in the link frame.
  Frame: SI units, FLU body axes, origin at the frame centre.
-->
""".format(kit_line=KIT_LINE if kit else ""),
        '<robot name="bluerov2">\n',
    ]
    out += [
        f'  <material name="{n}"><color rgba="{vec(c)}"/></material>\n'
        for n, c in MATERIALS.items()
    ]
    out.append('  <link name="base_link"/>\n')
    for name, material, mass, _rho, shape, xyz, rpy in parts(kit):
        out.append(link_xml(name, material, mass, shape, xyz, rpy))
    out.append("</robot>\n")
    return "".join(out)


if __name__ == "__main__":
    folder = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "urdf"
    for kit, name in ((False, "bluerov2.urdf"), (True, "bluerov2_ballasted.urdf")):
        path = folder / name
        path.write_text(build(kit))
        print(f"wrote {path}")
