"""Field terms aggregated onto the root joint equal the per-link forces, moved link by link."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

# Appendix A masses [kg] and densities [kg/m³] with the bundled counts
PARTS = {
    "bottom plate": (1, 0.25, 970.0),
    "side plate": (2, 0.5, 970.0),
    "top plate": (4, 0.1, 970.0),
    "fairing + foam": (4, 0.148, 288.0),
    "electronics enclosure": (1, 3.2573, 925.0),
    "battery enclosure": (1, 1.654, 830.0),
    "ballast": (5, 0.2, 11340.0),
    "lumen": (4, 0.05, 1000.0),
    "thruster": (6, 0.3603, 1880.0),
}


def test_bluerov2_mass_volume_and_buoyancy_from_appendix_a(bluerov2_urbl):
    mass = sum(n * m for n, m, _ in PARTS.values())
    volume = sum(n * m / rho for n, m, rho in PARTS.values())
    assert bluerov2_urbl.mass == pytest.approx(mass, rel=1e-12)  # 10.5151 kg, rotors massless
    assert bluerov2_urbl.volume == pytest.approx(volume, rel=1e-12)
    assert bluerov2_urbl.net_buoyancy == pytest.approx((1000.0 * volume - mass) * 9.81, rel=1e-12)
    assert 0.15 < bluerov2_urbl.net_buoyancy / 9.81 < 0.25  # slightly positive: +0.19 kg
    assert bluerov2_urbl.cb[2] - bluerov2_urbl.cg[2] > 0.01  # CB well above CG


def test_damping_matrix_is_symmetric_positive_semidefinite(bluerov2):
    D = bluerov2.params("field").damping
    np.testing.assert_allclose(D, D.T, atol=1e-15)
    assert np.linalg.eigvalsh(D).min() >= -1e-12
    rng = np.random.default_rng(3)
    for _ in range(50):
        nu = rng.normal(size=6)
        assert nu @ D @ nu >= 0.0  # drag never adds energy


def test_aggregate_equals_links_moved_one_by_one_with_pinocchio_spatial_algebra(bluerov2):
    """An independent path: each link's force at its own point, moved by pin.SE3.act."""
    rng = np.random.default_rng(11)
    for _ in range(10):
        nu = rng.normal(size=6)
        up = rng.normal(size=3)
        up /= np.linalg.norm(up)
        twist = pin.Motion(nu[:3], nu[3:])
        total = pin.Force.Zero()
        for link in bluerov2.links:
            at_com = pin.SE3(np.eye(3), link.com)
            velocity = at_com.actInv(twist).linear  # velocity of the centre of mass
            drag = pin.Force(-link.drag @ velocity, -link.rotational_drag * nu[3:])
            total += at_com.act(drag)
            lift = bluerov2.fluid_density * link.volume * bluerov2.gravity * up
            total += pin.SE3(np.eye(3), link.cob).act(pin.Force(lift, np.zeros(3)))
        expected = np.r_[total.linear, total.angular]
        got = bluerov2.params("field").buoyancy @ up - bluerov2.params("field").damping @ nu
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)


def test_direction_dependent_drag_areas_rotate_with_the_link(tmp_path):
    """Paper 5.2.1: areas [A_x, A_y, A_z] of a link yawed 90° act on the root's y, x, z."""
    from builders import box_inertia, link_xml, write_vehicle

    from urblc.compile.vehicle import compile_path

    urdf = (
        '<robot name="r"><link name="base_link"/>'
        + link_xml("plate", 1.0, box_inertia(1.0, 0.5, 0.1, 0.3))
        + '<joint name="plate_joint" type="fixed"><parent link="base_link"/>'
        '<child link="plate"/><origin xyz="0 0 0" rpy="0 0 1.5707963267948966"/></joint>'
        + "</robot>"
    )
    overlay = {"links": {"plate": {"density": 1000.0, "drag_coefficient": 10.0,
                                   "drag_area": [0.01, 0.2, 0.05]}}}  # fmt: skip
    vehicle = compile_path(write_vehicle(tmp_path, urdf, overlay, "plate"))
    # the link's x is the root's y: moving along the root's x meets the link's A_y
    np.testing.assert_allclose(
        np.diag(vehicle.params("field").damping)[:3], [2.0, 0.1, 0.5], atol=1e-12
    )
    D = vehicle.params("field").damping
    np.testing.assert_allclose(D, D.T, atol=1e-15)
    assert np.linalg.eigvalsh(D).min() >= -1e-12
    with pytest.raises(Exception, match="expected 3 numbers"):
        overlay["links"]["plate"]["drag_area"] = [0.1, 0.2]
        compile_path(write_vehicle(tmp_path, urdf, overlay, "plate"))


def test_links_keep_their_urdf_poses_after_pinocchio_merges_them(bluerov2_urbl):
    """Centres of mass in the root frame: the URDF joint origins (the parts' centroids)."""
    import xml.etree.ElementTree as ET

    from builders import BLUEROV2_URDF

    origins = {}
    for joint in ET.parse(BLUEROV2_URDF).getroot().iter("joint"):
        xyz = [float(c) for c in joint.find("origin").get("xyz").split()]
        origins[joint.find("child").get("link")] = np.array(xyz)
    for link in bluerov2_urbl.links:
        np.testing.assert_allclose(link.com, origins[link.name], atol=1e-12)
    cg = sum(link.mass * link.com for link in bluerov2_urbl.links) / bluerov2_urbl.mass
    np.testing.assert_allclose(bluerov2_urbl.cg, cg, atol=1e-12)
