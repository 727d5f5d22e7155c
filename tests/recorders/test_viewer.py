"""The recorded .rrd in the real Rerun viewer (headless, software Vulkan): every view of
the embedded blueprint shows up without a view error, and each can be screenshot.

Needs a Vulkan driver (Debian: ``apt-get install mesa-vulkan-drivers libvulkan1``); the
test skips cleanly without one.  Set ``ROTFRAMES_SCREENSHOTS=DIR`` to keep the PNGs.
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
from rotframes.recorders.rrd import write_rrd

RERUN = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
_ICD_DIRS = ("/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d", "/usr/local/share/vulkan/icd.d")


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


def _png_pixels(path: Path) -> np.ndarray:
    import matplotlib.image as mpimg

    return np.asarray(mpimg.imread(path))


@pytest.fixture
def viewer():
    """A fresh viewer per test: a viewer that showed one rotframes recording keeps that
    one's cameras for the next (same application id), so its screenshots would mislead."""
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
        time.sleep(0.5)
    return state


@pytest.mark.parametrize("scenario", ["turntable-spiral", "turntable-flying-ant"])
def test_recording_opens_without_view_errors(viewer, scenario: str, tmp_path: Path) -> None:
    run = rotframes.simulate(scenario, steps=1001)
    path = tmp_path / f"{scenario}.rrd"
    write_rrd(run, path)
    viewer.open(str(path))
    state = _wait_for_views(viewer, expected=8)
    viewer.set_time("t", duration=0.6 * float(run.t[-1]))
    time.sleep(2.0)  # a few frames, so that every view has reported
    state = viewer.get_state()

    by_name = {v.name: v for v in state.views}
    assert "S (lab frame)" in by_name and "S' (rotating frame)" in by_name
    assert by_name["S' (rotating frame)"].origin == "/world/Sp"
    assert sum(v.view_class == "TimeSeries" for v in state.views) >= 6
    errors = [(v.name, r.summary) for v in state.views for r in v.reports
              if r.severity == "error"]
    assert not errors, errors

    keep = os.environ.get("ROTFRAMES_SCREENSHOTS")
    outdir = Path(keep) if keep else tmp_path
    outdir.mkdir(parents=True, exist_ok=True)
    for view in state.views:
        safe = "".join(c if c.isalnum() else "_" for c in view.name)[:48]
        png = outdir / f"{scenario}_{safe}.png"
        viewer.save_screenshot(str(png), view_id=view.view_id)
        pixels = _png_pixels(png)
        assert pixels.shape[0] > 50 and pixels.shape[1] > 50, view.name
        assert float(pixels[..., :3].std()) > 0.01, f"{view.name}: blank screenshot"
    viewer.save_screenshot(str(outdir / f"{scenario}_all.png"))
