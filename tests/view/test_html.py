"""The HTML views without a browser: self-contained, the compiled vehicle, the data round trip."""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest
from lxml import etree

from urblc.compile.artifact import load, save
from urblc.errors import UrblcError
from urblc.record.csv import write_csv
from urblc.resolve import find_profile
from urblc.runtime.commands import ProfileSource
from urblc.runtime.simulate import simulate
from urblc.view.html import design_view, page_data, playback_view, write_html
from urblc.view.scene import link_placements, matrix_quaternion, rpy_matrix

# The only http(s) text allowed outside the licence comment: XML namespace names inside
# three.js (document.createElementNS), identifiers that are never fetched.
NAMESPACES = {"http://www.w3.org/1999/xhtml"}


@pytest.fixture(scope="module")
def yaw_run(bluerov2_urbl, tmp_path_factory):
    """A short run of the bundled BlueROV2 (yaw profile, 5 s): the trajectory and its CSV."""
    profile = find_profile(bluerov2_urbl, "yaw")
    source = ProfileSource(profile, bluerov2_urbl, bluerov2_urbl.run.control_period, 5.0)
    traj = simulate(bluerov2_urbl, source, 5.0)
    path = tmp_path_factory.mktemp("view") / "yaw.csv"
    write_csv(bluerov2_urbl, traj, path)
    return traj, path


@pytest.fixture(scope="module")
def design(bluerov2_urbl):
    return design_view(bluerov2_urbl)


@pytest.fixture(scope="module")
def playback(bluerov2_urbl, yaw_run):
    return playback_view(bluerov2_urbl, yaw_run[1])


def read_table(path):
    with open(path) as stream:
        head = stream.readline().strip().split(",")
    return head, np.loadtxt(path, delimiter=",", skiprows=1)


def urdf_links(vehicle):
    root = etree.fromstring(vehicle.urdf_text.encode())
    return root, [link.get("name") for link in root.iter("link")]


# ------------------------------------------------------------------ self-contained


@pytest.mark.parametrize("which", ["design", "playback"])
def test_page_is_self_contained(which, request):
    page = request.getfixturevalue(which)
    assert page.startswith("<!DOCTYPE html>")
    licence = re.search(r"<!-- three\.js .*?-->", page, re.DOTALL)
    assert licence and "MIT License" in licence.group(0)
    outside = page.replace(licence.group(0), "")
    urls = set(re.findall(r"https?://[^\s\"'`)<>]*", outside))
    assert urls <= NAMESPACES, f"network references in the page: {urls - NAMESPACES}"
    # nothing loaded by an element: no src/href attributes, no imports, no fetches
    assert not re.search(r"<(script|link|img|iframe|source|object)\b[^>]*\b(src|href)=", page)
    own = page[page.index("const OrbitControls=") :]  # the controls and the viewer's code
    assert not re.search(r"\b(fetch|import|XMLHttpRequest|WebSocket|EventSource)\b", own)
    # and the page forbids itself to load anything
    csp = re.search(r'http-equiv="Content-Security-Policy" content="([^"]*)"', page)
    assert csp and "default-src 'none'" in csp.group(1) and "connect-src" not in csp.group(1)
    # three.js and the controls are inlined as classic scripts
    assert "const THREE=(function(){" in page and "WebGLRenderer:" in page
    assert "const OrbitControls=(function(){" in page and "from 'three'" not in page
    assert '<script type="module"' not in page
    # every <script> closes where it should: no stray '</script' inside the inlined code
    assert page.count("<script") == page.count("</script>") == 4


def test_page_is_well_formed_html(design):
    parser = etree.HTMLParser(recover=False)
    tree = etree.fromstring(design.encode(), parser)
    assert tree.find(".//pre[@id='urblc-state']") is not None
    assert tree.find(".//script[@id='urblc-data']").get("type") == "application/json"


def test_write_html_is_atomic_and_complete(bluerov2, tmp_path, design):
    target = tmp_path / "design.html"
    write_html(target, design)
    assert target.read_text(encoding="utf-8") == design
    assert [p.name for p in tmp_path.iterdir()] == ["design.html"]
    with pytest.raises(UrblcError, match="cannot write"):
        write_html(tmp_path / "missing" / "x.html", design)


# ------------------------------------------------------------------ the compiled vehicle


def test_every_link_and_visual_is_in_the_page(bluerov2_urbl, design):
    data = page_data(design)
    root, names = urdf_links(bluerov2_urbl)
    assert [link["name"] for link in data["vehicle"]["links"]] == names
    for link, element in zip(data["vehicle"]["links"], root.iter("link"), strict=True):
        assert len(link["visuals"]) == len(element.findall("visual")), link["name"]
    shapes = [v["shape"] for link in data["vehicle"]["links"] for v in link["visuals"]]
    tags = [v.find("geometry")[0].tag for v in root.iter("visual")]
    assert shapes == tags and len(shapes) == 28  # 16 boxes, 12 cylinders
    assert data["vehicle"]["root"] == "base_link"
    assert data["vehicle"]["water"] == {"surface": 0.0, "floor": -30.0}
    assert data["notes"] == []


def test_colours_are_the_urdf_materials(design):
    visuals = {link["name"]: link["visuals"] for link in page_data(design)["vehicle"]["links"]}
    assert visuals["fairing_front_left"][0]["color"] == [0.95, 0.8, 0.1, 1.0]  # foam
    assert visuals["electronics_enclosure"][0]["color"] == [0.7, 0.7, 0.75, 0.5]  # tube
    assert visuals["thruster_3"][0]["color"] == [0.05, 0.1, 0.35, 1.0]


def test_links_are_placed_as_pinocchio_places_them(bluerov2, design):
    """Our fixed-joint chain gives the frames Pinocchio merged into the root joint."""
    import pinocchio as pin

    model = bluerov2.model
    _, placements = link_placements(bluerov2.urdf_text)
    for name, X in placements.items():
        frame = model.frames[model.getFrameId(name, pin.FrameType.BODY)]
        assert frame.parentJoint == 1
        np.testing.assert_allclose(X[:3, 3], frame.placement.translation, atol=1e-12)
        np.testing.assert_allclose(X[:3, :3], frame.placement.rotation, atol=1e-12)
    visuals = {link["name"]: link["visuals"] for link in page_data(design)["vehicle"]["links"]}
    bottom = visuals["bottom_plate"][0]
    np.testing.assert_allclose(bottom["position"], [0, 0, -0.125536], atol=1e-6)
    # the enclosure cylinder is turned onto x by its visual origin rpy (0, pi/2, 0)
    tube = visuals["electronics_enclosure"][0]
    s = math.sqrt(0.5)
    np.testing.assert_allclose(tube["quaternion"], [0, s, 0, s], atol=1e-9)
    np.testing.assert_allclose(tube["position"], [0, 0, 0.045], atol=1e-9)


def test_centres_and_thrusters_are_the_compiled_ones(bluerov2_urbl, design):
    vehicle = page_data(design)["vehicle"]
    np.testing.assert_allclose(vehicle["cg"], bluerov2_urbl.cg, atol=1e-6)
    np.testing.assert_allclose(vehicle["cb"], bluerov2_urbl.cb, atol=1e-6)
    assert vehicle["mass"] == pytest.approx(bluerov2_urbl.mass)
    assert vehicle["net_buoyancy"] == pytest.approx(bluerov2_urbl.net_buoyancy)
    assert len(vehicle["thrusters"]) == len(bluerov2_urbl.thruster_names) == 6
    assert [t["name"] for t in vehicle["thrusters"]] == bluerov2_urbl.thruster_names
    for t, axis, pos in zip(
        vehicle["thrusters"],
        bluerov2_urbl.thruster_axes,
        bluerov2_urbl.thruster_positions,
        strict=True,
    ):
        np.testing.assert_allclose(t["axis"], axis, atol=1e-9)
        np.testing.assert_allclose(t["position"], pos, atol=1e-6)


def test_an_artifact_views_the_same_vehicle_as_its_overlay(bluerov2_urbl, tmp_path, design):
    path = tmp_path / "rov.urblc"
    save(bluerov2_urbl, path)
    assert page_data(design_view(load(path))) == page_data(design)


def test_text_from_the_vehicle_cannot_break_out_of_the_data_block(bluerov2):
    name = "</script><script>alert(1)</script> & <!--"
    page = design_view(dataclasses.replace(bluerov2, name=name))
    assert "<script>alert(1)" not in page and "<!-- <" not in page
    assert page_data(page)["vehicle"]["name"] == name
    assert "<title>&lt;/script&gt;" in page


def test_rotation_helpers():
    rng = np.random.default_rng(4)
    for rpy in rng.uniform(-3, 3, size=(20, 3)):
        R = rpy_matrix(rpy)
        x, y, z, w = matrix_quaternion(R)
        Q = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ]
        )
        np.testing.assert_allclose(Q, R, atol=1e-12)
    # URDF rpy is roll about x, then pitch about y, then yaw about z (fixed axes)
    np.testing.assert_allclose(rpy_matrix([0, 0, math.pi / 2]) @ [1, 0, 0], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(rpy_matrix([0, math.pi / 2, 0]) @ [0, 0, 1], [1, 0, 0], atol=1e-12)


# ------------------------------------------------------------------ meshes and other shapes


def _with_visuals(vehicle, visuals_xml: str):
    """The vehicle with extra links carrying the given <visual> elements."""
    extra = "".join(
        f'<link name="extra_{k}">{xml}</link>'
        f'<joint name="extra_{k}_joint" type="fixed"><parent link="base_link"/>'
        f'<child link="extra_{k}"/><origin xyz="0 0 {0.5 + k}" rpy="0 0 0"/></joint>'
        for k, xml in enumerate(visuals_xml)
    )
    text = vehicle.urdf_text.replace("</robot>", extra + "</robot>")
    return dataclasses.replace(vehicle, urdf_text=text)


def test_meshes_spheres_and_missing_files(bluerov2, tmp_path):
    import trimesh

    (tmp_path / "meshes").mkdir()
    trimesh.creation.box(extents=[0.2, 0.1, 0.05]).export(tmp_path / "meshes" / "hull.stl")
    trimesh.creation.icosphere(subdivisions=1).export(tmp_path / "meshes" / "dome.obj")
    pkg = tmp_path / "my_rov_description" / "meshes"
    pkg.mkdir(parents=True)
    trimesh.creation.box(extents=[1, 1, 1]).export(pkg / "frame.stl")
    trimesh.creation.box(extents=[0.1, 0.2, 0.3]).export(tmp_path / "meshes" / "part.ply")
    visual = '<visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry>{}</geometry>{}</visual>'
    vehicle = _with_visuals(
        bluerov2,
        [
            visual.format('<mesh filename="meshes/hull.stl"/>', '<material name="foam"/>'),
            visual.format(
                '<mesh filename="meshes/dome.obj" scale="2 2 2"/>',
                '<material name="red"><color rgba="1 0 0 1"/></material>',
            ),
            visual.format('<mesh filename="package://my_rov_description/meshes/frame.stl"/>', ""),
            visual.format('<mesh filename="meshes/absent.stl"/>', ""),
            visual.format('<mesh filename="meshes/part.ply"/>', ""),
            visual.format('<sphere radius="0.03"/>', ""),
        ],
    )
    data = page_data(design_view(vehicle, urdf_dir=tmp_path))
    links = {link["name"]: link["visuals"] for link in data["vehicle"]["links"]}
    hull = links["extra_0"][0]
    assert hull["shape"] == "mesh" and hull["color"] == [0.95, 0.8, 0.1, 1.0]
    assert len(hull["faces"]) == 12 * 3 and len(hull["vertices"]) == 8 * 3
    assert max(hull["vertices"]) == pytest.approx(0.1)
    assert hull["position"] == [0, 0, 0.5]
    dome = links["extra_1"][0]
    assert dome["shape"] == "mesh" and dome["color"] == [1, 0, 0, 1]
    assert max(dome["vertices"]) == pytest.approx(2.0, rel=1e-3)  # scaled
    assert links["extra_2"][0]["shape"] == "mesh"  # package:// found above the URDF folder
    missing = links["extra_3"][0]
    assert missing["shape"] == "box" and "absent.stl" in missing["label"]
    boxed = links["extra_4"][0]  # not STL/OBJ: its bounding box, with a note
    assert boxed["shape"] == "box" and boxed["size"] == pytest.approx([0.1, 0.2, 0.3])
    assert links["extra_5"][0] == {
        "shape": "sphere",
        "radius": 0.03,
        "position": [0, 0, 5.5],
        "quaternion": [0, 0, 0, 1],
        "color": [0.6, 0.6, 0.6, 1.0],
    }
    assert len(data["notes"]) == 2
    assert "absent.stl file not found" in data["notes"][0]
    assert "part.ply (.ply is not STL/OBJ) is drawn as its bounding box" in data["notes"][1]
    # from another folder the relative names are not found: boxes and notes, never an error
    # (package:// is still found: it is looked for in every folder above)
    data = page_data(design_view(vehicle, urdf_dir=tmp_path / "elsewhere"))
    assert len(data["notes"]) == 4
    assert all("file not found" in note for note in data["notes"])


def test_the_urdf_folder_comes_from_the_overlay(bluerov2, tmp_path):
    """A mesh next to the bundled URDF is found with no urdf_dir (overlay's `urdf:` key)."""
    from urblc.view.scene import _urdf_dir

    folder = _urdf_dir(bluerov2)
    assert folder is not None and (folder / "bluerov2.urdf").is_file()
    assert _urdf_dir(dataclasses.replace(bluerov2, source=str(tmp_path / "gone.yaml"))) is None


# ------------------------------------------------------------------ playback data


def test_csv_round_trip(bluerov2, yaw_run, playback):
    head, table = read_table(yaw_run[1])
    traj = page_data(playback)["trajectory"]
    n = len(table)
    assert traj["source"] == "yaw.csv"
    assert traj["time"] == table[:, 0].tolist()
    pose = [head.index(c) for c in ("x [m]", "y [m]", "z [m]")]
    quat = [head.index(c) for c in ("qx [1]", "qy [1]", "qz [1]", "qw [1]")]
    assert np.array_equal(np.reshape(traj["position"], (n, 3)), table[:, pose])
    assert np.array_equal(np.reshape(traj["quaternion"], (n, 4)), table[:, quat])
    assert traj["thrusters"] == bluerov2.thruster_names
    for name, column in zip(traj["thrusters"], traj["thrust"], strict=True):
        assert np.array_equal(column, table[:, head.index(f"{name}_thrust [N]")])
    assert page_data(playback)["kind"] == "playback"


def test_a_trajectory_object_gives_the_csv_data(bluerov2, yaw_run, playback):
    from_traj = page_data(playback_view(bluerov2, yaw_run[0]))["trajectory"]
    from_csv = page_data(playback)["trajectory"]
    for key in ("time", "position", "quaternion", "thrust"):
        assert from_traj[key] == from_csv[key], key


def test_arrays_without_thrust(bluerov2):
    t = np.linspace(0, 2, 21)
    position = np.column_stack((t, 0 * t, -3 + 0 * t))
    quaternion = np.tile([0, 0, 0, 1.0], (21, 1))
    data = page_data(
        playback_view(bluerov2, {"time": t, "position": position, "quaternion": quaternion})
    )
    assert data["trajectory"]["thrust"] is None
    assert data["trajectory"]["position"][-3:] == [2.0, 0.0, -3.0]


def test_a_csv_of_another_vehicle_or_no_trajectory_is_refused(bluerov2, yaw_run, tmp_path):
    head, table = read_table(yaw_run[1])
    other = tmp_path / "other.csv"
    other.write_text(
        ",".join(h.replace("t6_", "t7_") for h in head)
        + "\n"
        + "\n".join(",".join(map(str, row)) for row in table)
    )
    with pytest.raises(UrblcError, match=r"t7.*not those of vehicle bluerov2"):
        playback_view(bluerov2, other)
    no_pose = tmp_path / "no_pose.csv"
    no_pose.write_text("time [s],x [m]\n0,1\n")
    with pytest.raises(UrblcError, match=r"no column 'y \[m\]'"):
        playback_view(bluerov2, no_pose)
    with pytest.raises(UrblcError, match="not found"):
        playback_view(bluerov2, tmp_path / "absent.csv")
    garbage = tmp_path / "garbage.csv"
    garbage.write_text("time [s],x [m]\n0,abc\n")
    with pytest.raises(UrblcError, match="not a urblc trajectory CSV"):
        playback_view(bluerov2, garbage)
    t = np.array([0.0, 1.0, 1.0])
    arrays = {"time": t, "position": np.zeros((3, 3)), "quaternion": np.tile([0, 0, 0, 1], (3, 1))}
    with pytest.raises(UrblcError, match="times must increase"):
        playback_view(bluerov2, arrays)
    arrays["time"] = np.array([0.0, 1.0, 2.0])
    arrays["position"] = np.array([[0, 0, 0], [0, np.nan, 0], [0, 0, 0]])
    with pytest.raises(UrblcError, match="position has values that are not finite"):
        playback_view(bluerov2, arrays)
