"""Every scenario's recording in the real Rerun viewer (headless, software Vulkan): the
blueprint's views show up without a view error, and each 3D view's screenshot is neither
empty nor flooded.

The measure (:func:`screen_measure`): the background is the most common colour of the
screenshot (RGB quantised to 16 levels); a pixel is *away* from it when one channel differs
by more than 0.15.  A view passes when its background is the viewer's dark one (every
channel below 0.2) and 0.2% <= away <= 35%: an empty view (nothing drawn but the faint grid)
has ~0%, a view drowned in giant polygons has a bright background (the S view scales used to draw
Foucault's S' view 43% purple and cyan polygons).  Measured on the views of the 21 scenarios:
0.35% (a straight path seen from above, a thin line) to 6% (the globe of the Earth scenarios).

One viewer serves every scenario: after each file is opened its blueprint is reset to the
file's default (a viewer keeps the blueprint, cameras included, of the previous recording
with the same application id otherwise).  ~4 s per scenario at 240 steps; six scenarios,
one of each family, by default, all of them with ``ROTFRAMES_VIEWER_SWEEP=1``.

Needs a Vulkan driver (Debian: ``apt-get install mesa-vulkan-drivers libvulkan1``); the
tests skip cleanly without one.  ``ROTFRAMES_SCREENSHOTS=DIR`` keeps the PNGs.
"""

from __future__ import annotations

import ctypes.util
import glob
import os
import shutil
import socket
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import rotframes
from rotframes.recorders import write_rrd
from rotframes.scenarios import all_scenarios

RERUN = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
_ICD_DIRS = ("/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d", "/usr/local/share/vulkan/icd.d")
STEPS = 240
#: Thresholds of :func:`screen_measure` (see the module docstring).
MIN_AWAY, MAX_AWAY, DARK = 0.002, 0.35, 0.2
#: One of each family by default (~25 s); ``ROTFRAMES_VIEWER_SWEEP=1`` (``make test-viewer``,
#: for CI) sweeps all 21 scenarios (~100 s on 2 shared cores).
QUICK = ("foucault", "earth-surface", "dumbbell-satellite", "heavy-top", "turntable-spiral",
         "simple-pendulum")
SCENARIOS = ([s.name for s in all_scenarios()] if os.environ.get("ROTFRAMES_VIEWER_SWEEP")
             else list(QUICK))


def _have_vulkan() -> bool:
    if not ctypes.util.find_library("vulkan"):
        return False
    return any(glob.glob(os.path.join(d, "*.json")) for d in _ICD_DIRS)


pytestmark = [
    pytest.mark.skipif(not _have_vulkan(), reason="no Vulkan driver (mesa-vulkan-drivers)"),
    pytest.mark.skipif(not os.path.exists(RERUN), reason="no rerun viewer executable"),
]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def screen_measure(path: Path) -> tuple[np.ndarray, float]:
    """Background colour (3,) in [0, 1] and the fraction of pixels away from it."""
    import matplotlib.image as mpimg

    px = np.asarray(mpimg.imread(path), dtype=np.float64)[..., :3]
    if px.max() > 1.0:
        px = px / 255.0
    q = np.round(px * 15).astype(np.int64)
    key = (q[..., 0] * 16 + q[..., 1]) * 16 + q[..., 2]
    values, counts = np.unique(key, return_counts=True)
    mode = int(values[counts.argmax()])
    bg = np.array([mode // 256, (mode // 16) % 16, mode % 16]) / 15.0
    away = np.abs(px - bg).max(axis=2) > 0.15
    return bg, float(away.mean())


@pytest.fixture(scope="module")
def viewer():
    from rerun.experimental import ViewerClient

    client = ViewerClient.spawn(headless=True, port=_free_port(), executable_path=RERUN,
                                hide_welcome_screen=True)
    try:
        yield client
    finally:
        client.quit()


def _wait_for_views(client, expected: int, timeout: float = 60.0):
    deadline = time.monotonic() + timeout
    state = client.get_state()
    while time.monotonic() < deadline:
        state = client.get_state()
        if not state.loading and len(state.views) >= expected:
            break
        time.sleep(0.3)
    return state


def _outdir(tmp_path: Path) -> Path:
    keep = os.environ.get("ROTFRAMES_SCREENSHOTS")
    out = Path(keep) if keep else tmp_path
    out.mkdir(parents=True, exist_ok=True)
    return out


def _check_views(client, run, label: str, outdir: Path) -> dict[str, float]:
    """No view reports an error; every 3D view's screenshot passes the measure."""
    state = _wait_for_views(client, expected=6)
    client.set_time("t", duration=0.6 * float(run.t[-1]))
    time.sleep(0.5)  # a few frames, so that every view has reported
    state = client.get_state()
    errors = [(v.name, r.summary) for v in state.views for r in v.reports
              if r.severity == "error"]
    assert not errors, errors
    by_name = {v.name: v for v in state.views}
    assert any(n.startswith("S (") for n in by_name) and any(n.startswith("S' (")
                                                              for n in by_name), by_name
    assert sum(v.view_class == "TimeSeries" for v in state.views) >= 4
    measured = {}
    for view in state.views:
        if view.view_class != "3D":
            continue
        safe = "".join(c if c.isalnum() else "_" for c in view.name)[:40]
        png = outdir / f"{label}_{safe}.png"
        client.save_screenshot(str(png), view_id=view.view_id)
        bg, away = screen_measure(png)
        assert bg.max() < DARK, f"{label} {view.name}: flooded (background {bg.round(2)})"
        assert MIN_AWAY <= away <= MAX_AWAY, f"{label} {view.name}: {away:.4f} of the pixels"
        measured[view.name] = away
    assert len(measured) >= 2
    return measured


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_every_scenario_shows_its_views(viewer, scenario: str, tmp_path: Path) -> None:
    run = rotframes.simulate(scenario, steps=STEPS)
    path = tmp_path / f"{scenario}.rrd"
    write_rrd(run, path)
    if viewer.get_state().recordings:
        viewer.close("all")
    viewer.open(str(path))
    viewer.run_command("recording.reset_blueprint_to_default")
    _check_views(viewer, run, scenario, _outdir(tmp_path))


def test_view_command_sends_an_mcap_with_the_full_blueprint(viewer, tmp_path: Path) -> None:
    """``rotframes view FILE.mcap``: the log, loaded into a Run, reaches the viewer with the
    same views as the .rrd (raw ``rerun FILE.mcap`` shows none of them)."""
    from rotframes.recorders import write_mcap
    from rotframes.recorders.viewer import view

    run = rotframes.simulate("dumbbell-satellite", steps=STEPS)
    path = tmp_path / "d.mcap"
    write_mcap(run, path)
    if viewer.get_state().recordings:
        viewer.close("all")
    view(rotframes.load(path), path, connect=viewer.url)
    state = _wait_for_views(viewer, expected=6)
    names = {v.name for v in state.views}
    assert "libration angles of the dumbbell [deg]" in names, names
    _check_views(viewer, run, "mcap_dumbbell-satellite", _outdir(tmp_path))


def test_the_measure_tells_empty_and_flooded_from_a_picture(tmp_path: Path) -> None:
    """Synthetic screenshots: the viewer's dark background with a few lines passes; the
    background alone (empty) and a view half covered by one bright colour (flooded) fail."""
    import matplotlib.image as mpimg

    dark = np.full((200, 300, 3), 0.07)
    picture = dark.copy()
    picture[100, 20:280] = picture[40:160, 150] = (1.0, 0.8, 0.3)  # two lines, ~0.6%
    flooded = dark.copy()
    flooded[:, :170] = (0.67, 0.47, 0.93)
    for name, img in (("picture", picture), ("empty", dark), ("flooded", flooded)):
        mpimg.imsave(tmp_path / f"{name}.png", img)
    bg, away = screen_measure(tmp_path / "picture.png")
    assert bg.max() < DARK and MIN_AWAY <= away <= MAX_AWAY
    assert screen_measure(tmp_path / "empty.png")[1] < MIN_AWAY
    bg, away = screen_measure(tmp_path / "flooded.png")
    assert bg.max() >= DARK and away > MAX_AWAY
