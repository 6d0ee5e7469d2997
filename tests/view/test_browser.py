"""The HTML views in a real headless Chromium, opened from file:// with no network.

Each test runs ``chromium --headless=new`` once with ``--dump-dom`` (the page mirrors
``window.urblc`` as JSON in ``<pre id="urblc-state">``), ``--screenshot`` and the console on
stderr (``--enable-logging=stderr``). WebGL is SwiftShader (software), chosen explicitly with
``--use-angle=swiftshader --enable-unsafe-swiftshader``. The playback page opens paused at
``#t=<seconds>``. Screenshots are decoded with zlib (no Pillow needed) and kept in pytest's
temporary folder, or in $URBLC_VIEW_ARTIFACTS if set; their paths are printed (pytest -s).
"""

from __future__ import annotations

import html
import json
import os
import re
import shutil
import struct
import subprocess
import zlib
from pathlib import Path

import numpy as np
import pytest

from urblc.record.csv import write_csv
from urblc.resolve import find_profile
from urblc.runtime.commands import ConstantSource, ProfileSource
from urblc.runtime.simulate import simulate
from urblc.view.html import design_view, playback_view, write_html

CHROMIUM = Path("/usr/bin/chromium")
pytestmark = pytest.mark.skipif(
    not CHROMIUM.exists(),
    reason="needs Debian's Chromium at /usr/bin/chromium (apt-get install chromium; .ci/run does)",
)

SIZE = (1024, 768)
FLAGS = [
    "--headless=new",
    "--no-sandbox",  # runs as root in CI
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",  # software WebGL; without it Chromium warns and falls back
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-default-apps",
    "--disable-extensions",
    "--hide-scrollbars",
    "--mute-audio",
    f"--window-size={SIZE[0]},{SIZE[1]}",
    "--enable-logging=stderr",
    "--v=0",
]
# what the GPU driver (not the page) may say about software rendering; anything else that
# reaches the console (errors, warnings, logs, CSP violations) fails the test
DRIVER_NOTICE = "GL Driver Message"


def read_png(path: Path) -> np.ndarray:
    """An 8-bit, non-interlaced PNG (what Chromium writes) -> array (height, width, channels)."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    pos, idat, header = 8, [], None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind, body = data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
    assert header is not None
    width, height, depth, colour, _, _, interlace = header
    assert depth == 8 and interlace == 0 and colour in (0, 2, 4, 6), header
    bpp = {0: 1, 4: 2, 2: 3, 6: 4}[colour]
    raw = zlib.decompress(b"".join(idat))
    stride = width * bpp
    out = np.zeros((height, stride), dtype=np.uint8)
    prior = np.zeros(stride, dtype=np.int64)
    for y in range(height):
        start = y * (stride + 1)
        kind = raw[start]
        line = np.frombuffer(raw, np.uint8, stride, start + 1).astype(np.int64)
        if kind == 0:
            row = line
        elif kind == 1:  # Sub: a running sum per channel
            row = np.cumsum(line.reshape(width, bpp), axis=0).reshape(-1) % 256
        elif kind == 2:  # Up
            row = (line + prior) % 256
        else:  # Average, Paeth: sequential
            cur, filt, up = [0] * stride, line.tolist(), prior.tolist()
            for x in range(stride):
                a = cur[x - bpp] if x >= bpp else 0
                b = up[x]
                c = up[x - bpp] if x >= bpp else 0
                if kind == 3:
                    cur[x] = (filt[x] + (a + b) // 2) & 255
                else:
                    p = a + b - c
                    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                    pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                    cur[x] = (filt[x] + pred) & 255
            row = np.array(cur, dtype=np.int64)
        out[y] = row
        prior = row
    return out.reshape(height, width, bpp)


def open_page(page: Path, fragment: str, screenshot: Path, budget_ms: int = 4000) -> dict:
    """Load file://page#fragment; return the page's state, its console lines, the image."""
    profile = screenshot.parent / f".chromium-{screenshot.stem}"
    shutil.rmtree(profile, ignore_errors=True)
    url = page.resolve().as_uri() + (f"#{fragment}" if fragment else "")
    args = [
        str(CHROMIUM),
        *FLAGS,
        f"--user-data-dir={profile}",
        f"--virtual-time-budget={budget_ms}",
        f"--screenshot={screenshot}",
        "--dump-dom",
        url,
    ]
    try:
        run = subprocess.run(args, capture_output=True, text=True, timeout=120, check=False)
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    assert run.returncode == 0, run.stderr[-3000:]
    match = re.search(r'<pre id="urblc-state"[^>]*>(.*?)</pre>', run.stdout, re.DOTALL)
    assert match, "no state element in the DOM:\n" + run.stdout[:2000]
    console = [line for line in run.stderr.splitlines() if ":CONSOLE" in line]
    print(f"screenshot: {screenshot}")
    return {
        "state": json.loads(html.unescape(match.group(1))),
        "console": [line for line in console if DRIVER_NOTICE not in line],
        "image": read_png(screenshot),
        "dom": run.stdout,
    }


@pytest.fixture(scope="module")
def artefacts(tmp_path_factory) -> Path:
    folder = os.environ.get("URBLC_VIEW_ARTIFACTS")
    if folder:
        Path(folder).mkdir(parents=True, exist_ok=True)
        return Path(folder)
    return tmp_path_factory.mktemp("view-browser")


@pytest.fixture(scope="module")
def pages(bluerov2, artefacts):
    """The design page and the playback page of a 5 s yaw run of the bundled BlueROV2."""
    profile = find_profile(bluerov2, "yaw")
    source = ProfileSource(profile, bluerov2, bluerov2.run.control_period, 5.0)
    traj = simulate(bluerov2, source, 5.0)
    csv = artefacts / "yaw.csv"
    write_csv(bluerov2, traj, csv)
    design, playback = artefacts / "design.html", artefacts / "playback.html"
    write_html(design, design_view(bluerov2))
    write_html(playback, playback_view(bluerov2, csv))
    lines = [line for line in csv.read_text().splitlines() if not line.startswith("#")]
    return {
        "design": design,
        "playback": playback,
        "head": lines[0].split(","),
        "table": np.loadtxt(lines[1:], delimiter=","),
    }


def colours(image: np.ndarray) -> int:
    return len(np.unique(image[..., :3].reshape(-1, 3), axis=0))


def yellow_pixels(image: np.ndarray) -> int:
    """The BlueROV2's foam blocks (rgba 0.95 0.8 0.1): the vehicle is drawn, in colour."""
    r, g, b = (image[..., k].astype(int) for k in range(3))
    return int(np.sum((r > 140) & (g > 110) & (b < 80) & (r - b > 90)))


def test_design_view_renders_from_file_with_no_console_output(pages, artefacts):
    shot = artefacts / "design.png"
    result = open_page(pages["design"], "", shot)
    state = result["state"]
    assert result["console"] == []
    assert state["ready"] is True and state["errors"] == [] and state["kind"] == "design"
    image = result["image"]
    assert image.shape[:2] == (SIZE[1], SIZE[0])
    assert colours(image) > 200, "the canvas looks blank"
    assert yellow_pixels(image) > 500, "the vehicle's yellow foam is not visible"
    assert np.mean(np.all(image[..., :3] == image[0, 0, :3], axis=-1)) < 0.9  # not one colour


def test_playback_scrubber_moves_the_vehicle(pages, artefacts):
    head, table = pages["head"], pages["table"]
    cols = [head.index(c) for c in ("x [m]", "y [m]", "z [m]")]
    quat = [head.index(c) for c in ("qx [1]", "qy [1]", "qz [1]", "qw [1]")]
    early = open_page(pages["playback"], "t=0", artefacts / "playback-t0.png")
    late = open_page(pages["playback"], "t=2.5", artefacts / "playback-t2.5.png")
    for result in (early, late):
        assert result["console"] == []
        state = result["state"]
        assert state["ready"] is True and state["errors"] == [] and state["playing"] is False
        assert state["frames"] == len(table)
        assert colours(result["image"]) > 200
        assert yellow_pixels(result["image"]) > 300
    for result, t in ((early, 0.0), (late, 2.5)):
        state = result["state"]
        row = table[int(np.argmin(np.abs(table[:, 0] - t)))]
        assert state["time"] == pytest.approx(t)
        np.testing.assert_allclose(state["pose"]["position"], row[cols], atol=1e-6)
        q = np.array(state["pose"]["quaternion"])
        assert min(np.abs(q - row[quat]).max(), np.abs(q + row[quat]).max()) < 1e-6
    # the pose moved (the yaw profile spins the vehicle), and so did the picture
    assert (
        np.linalg.norm(
            np.subtract(late["state"]["pose"]["quaternion"], early["state"]["pose"]["quaternion"])
        )
        > 0.1
    )
    a, b = early["image"][..., :3].astype(int), late["image"][..., :3].astype(int)
    changed = np.mean(np.any(np.abs(a - b) > 24, axis=-1))
    assert changed > 0.01, f"only {changed:.2%} of the pixels changed"


def test_playback_interpolates_between_rows(pages, artefacts):
    head, table = pages["head"], pages["table"]
    x = head.index("x [m]")
    k = int(np.searchsorted(table[:, 0], 1.0))
    t = 0.5 * (table[k, 0] + table[k + 1, 0])
    state = open_page(pages["playback"], f"t={t}", artefacts / "playback-mid.png")["state"]
    assert state["time"] == pytest.approx(t)
    assert state["pose"]["position"][0] == pytest.approx(0.5 * (table[k, x] + table[k + 1, x]))
    roll, pitch, yaw = state["rpy"]
    q = np.array(state["pose"]["quaternion"])
    assert np.linalg.norm(q) == pytest.approx(1.0)
    yaw_rows = np.degrees(table[k : k + 2, head.index("yaw [rad]")])
    assert min(yaw_rows) - 1e-6 <= yaw <= max(yaw_rows) + 1e-6
    assert abs(roll) < 30 and abs(pitch) < 30


def test_a_time_past_the_end_is_clamped(pages, artefacts):
    state = open_page(pages["playback"], "t=1e9", artefacts / "playback-end.png")["state"]
    assert state["time"] == pytest.approx(pages["table"][-1, 0])


def test_playback_plays_on_open(pages, artefacts):
    """With no #t the page plays at once; #speed sets the speed (virtual time runs here)."""
    # a generous virtual-time budget: on a loaded machine the page may take most of 4 s to
    # load before it plays (seen once at 0.18 s of playback)
    shot = artefacts / "playback-playing.png"
    state = open_page(pages["playback"], "speed=4", shot, budget_ms=8000)["state"]
    assert state["speed"] == 4 and state["errors"] == []
    assert state["time"] > 0.5


def sand_pixels(image: np.ndarray) -> int:
    """The sea floor's colour (0xb89a64 at 55 % over the background: about 194 186 161),
    not the foam's yellow."""
    r, g, b = (image[..., k].astype(int) for k in range(3))
    return int(np.sum((r > g + 3) & (g > b + 15) & (r > 170) & (b > 120)))


def test_a_run_on_the_sea_floor_draws_the_floor_under_it(bluerov2, artefacts):
    """Driven down from 0.6 m over the floor: the floor is drawn under it, with its grid;
    the surface, 29 m up, out of the picture, has the only other grid."""
    u = bluerov2.allocation.demand_to_command(np.array([0.0, 0.0, -0.5, 0.0, 0.0, 0.0]))
    traj = simulate(bluerov2, ConstantSource(u), 4.0, position=np.array([0.0, 0.0, -29.4]))
    csv = artefacts / "floor.csv"
    write_csv(bluerov2, traj, csv)
    page = artefacts / "floor.html"
    write_html(page, playback_view(bluerov2, csv))
    result = open_page(page, "t=4", artefacts / "floor.png")
    assert result["console"] == [] and result["state"]["errors"] == []
    assert result["state"]["planes"] == ["water surface", "sea floor"]
    assert result["state"]["grids"] == [0, -30]
    assert sand_pixels(result["image"]) > 5000
    assert yellow_pixels(result["image"]) > 300


def thruster_pixels(image: np.ndarray) -> int:
    """The BlueROV2's thruster housings (rgba 0.05 0.1 0.35), lit, or behind a see-through
    plate: dark blue (not the brighter z axis)."""
    r, g, b = (image[..., k].astype(int) for k in range(3))
    return int(np.sum((b >= 35) & (b <= 130) & (b > r + 20) & (b > g + 18)))


def test_the_side_plates_do_not_hide_the_thrusters(pages, artefacts):
    """The design view with its see-through side plates shows far more of the thruster
    housings than the same page with the plates drawn solid."""
    page = pages["design"].read_text()
    assert '"see_through":true' in page
    solid = artefacts / "design-solid.html"
    solid.write_text(page.replace('"see_through":true', '"see_through":false'))
    through = open_page(pages["design"], "", artefacts / "design.png")
    hidden = open_page(solid, "", artefacts / "design-solid.png")
    assert through["console"] == hidden["console"] == []
    seen, unseen = thruster_pixels(through["image"]), thruster_pixels(hidden["image"])
    assert seen > 1.3 * unseen and seen - unseen > 1500, (seen, unseen)
    assert yellow_pixels(through["image"]) > 500  # the foam stays opaque
    assert (
        "drawn see-through so that the thrusters show: side_plate_left, side_plate_right"
        in (through["dom"])
    )


@pytest.fixture(scope="module")
def forward(bluerov2, artefacts):
    """A 20 s forward run (about 20 m long), interrupted, with the CSV's metadata."""
    from urblc.record.meta import header_lines, interrupted_line
    from urblc.view.html import page_data

    profile = find_profile(bluerov2, "forward")
    traj = simulate(bluerov2, ProfileSource(profile, bluerov2, 0.05, 20.0), 20.0)
    csv = artefacts / "forward.csv"
    write_csv(bluerov2, traj, csv)
    rows = "".join(line for line in csv.open() if not line.startswith("#"))
    csv.write_text("\n".join(header_lines(bluerov2)) + "\n" + rows + interrupted_line(20.0) + "\n")
    page = artefacts / "forward.html"
    write_html(page, playback_view(bluerov2, csv))
    return page, page_data(page.read_text())


def vehicle_pixels(image: np.ndarray) -> int:
    """The vehicle's dark plates and enclosures in the 3-D part of the picture (not under
    the panel, the legend or the controls)."""
    return int(np.sum(np.all(image[100:700, 430:, :3] < 70, axis=-1)))


def test_the_whole_path_keeps_the_vehicle_visible(forward, artefacts):
    """Framing a 20 m path would leave the 0.6 m vehicle a few pixels across: it is drawn
    scaled up to min_vehicle_pixels, by the factor the data predicts, and says so."""
    page, data = forward
    camera = data["camera"]
    path = np.reshape(data["trajectory"]["position"], (-1, 3))
    lo, hi = np.array(data["vehicle"]["bounds"]["min"]), np.array(data["vehicle"]["bounds"]["max"])
    size = np.linalg.norm(hi - lo)
    low, high = path.min(axis=0), path.max(axis=0)
    tan = np.tan(np.radians(camera["fov"]) / 2)
    distance = camera["margin"] * (np.linalg.norm(high - low) + 2 * size) / 2 / tan
    eye = (low + high) / 2 + distance * np.array(camera["direction"])
    k = int(np.searchsorted(data["trajectory"]["time"], 10.0))
    result = open_page(page, "t=10&view=path", artefacts / "forward-path.png")
    state = result["state"]
    assert result["console"] == [] and state["errors"] == []
    height = state["viewport"][1]  # the canvas's height in CSS pixels (not quite SIZE[1])
    assert 0.6 * SIZE[1] < height <= SIZE[1]
    pixels = size / (2 * np.linalg.norm(eye - path[k]) * tan) * height
    assert pixels < 20, "life size, the vehicle would be a dot"
    assert state["vehicleScale"] == pytest.approx(camera["min_vehicle_pixels"] / pixels, rel=1e-3)
    scale = state["vehicleScale"]
    readout = f"{float(f'{scale:.2g}'):g}\u00d7 life size, to stay visible"  # view.js's rounding
    assert f'<td id="readout-scale">{readout}</td>' in html.unescape(result["dom"])
    life = artefacts / "forward-life-size.html"
    life.write_text(page.read_text().replace('"min_vehicle_pixels":80', '"min_vehicle_pixels":0'))
    tiny = open_page(life, "t=10&view=path", artefacts / "forward-life-size.png")
    assert tiny["state"]["vehicleScale"] == 1
    scaled, dot = (vehicle_pixels(r["image"]) for r in (result, tiny))
    assert scaled > 400 and scaled > 10 * dot, (scaled, dot)
    # close up (following), life size
    near = open_page(page, "t=10", artefacts / "forward-t10.png")["state"]
    assert near["vehicleScale"] == 1


def test_an_interrupted_run_says_so_in_the_readout(forward, artefacts):
    page, data = forward
    assert data["trajectory"]["interrupted"] == 20.0
    result = open_page(page, "t=5", artefacts / "forward-t5.png")
    dom = html.unescape(result["dom"])
    assert '<td id="readout-interrupted">interrupted at 20 s</td>' in dom
    assert "forward.csv (interrupted at 20 s)</h1>" in dom
    assert '<td id="readout-time">5.00 s of 20.00 s</td>' in dom
