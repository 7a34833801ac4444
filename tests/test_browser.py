"""The replay page rendered in headless Chromium: the standalone ``replay.html`` of the
paper's run and the live server page show the robot, the circle, the force arrows and the
trail, with WebGL, and the animation moves the robot.

Needs the Debian packages ``chromium`` and ``chromium-driver`` (``/usr/bin/chromium``,
``/usr/bin/chromedriver``) and ``selenium``; skipped otherwise. Checks are made on the
page's own three.js scene (``viewer.scene``, polled until its mesh count is stable) and on
pixel statistics of screenshots taken on a plain black background with meshcat's grid,
axes and control panel hidden, the camera 1.4 m above the scene's centre (the paper's arm
has 4 cm thick links: from the default distance it lights only ~0.4 % of the pixels).
"""

from __future__ import annotations

import io
import os
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")

if not (CHROMIUM.exists() and CHROMEDRIVER.exists()):
    if os.environ.get("CI"):  # CI installs them (.ci/run): missing there is a failure
        raise RuntimeError("CI must provide /usr/bin/chromium and /usr/bin/chromedriver")
    pytest.skip(
        "headless browser tests need /usr/bin/chromium and /usr/bin/chromedriver: "
        "apt-get install -y chromium chromium-driver",
        allow_module_level=True,
    )
webdriver = pytest.importorskip("selenium.webdriver", reason="pip install selenium")
Image = pytest.importorskip("PIL.Image")

from selenium.webdriver.chrome.options import Options  # noqa: E402
from selenium.webdriver.chrome.service import Service  # noqa: E402

from motionforce.apps import paper  # noqa: E402
from motionforce.viz import Scene, replay, write_replay_html  # noqa: E402

WIDTH, HEIGHT = 800, 600
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-unsafe-swiftshader",
]
BASE = ["meshcat", "motionforce"]
ROBOT_NODES = ["link1_0", "link2_0"]

_SCENE_JS = """
if (typeof viewer === 'undefined' || !viewer.scene) { return null; }
let meshes = 0; const names = [];
viewer.scene.traverse(o => {
  if (o.isMesh || o.isLine) { meshes += 1; }
  if (o.name) { names.push(o.name); }
});
return [meshes, names];
"""
_PLAIN_JS = """
viewer.set_property(['Grid'], 'visible', false);
viewer.set_property(['Axes'], 'visible', false);
viewer.set_property(['Background'], 'top_color', [0, 0, 0]);
viewer.set_property(['Background'], 'bottom_color', [0, 0, 0]);
document.querySelectorAll('.dg.ac').forEach(e => { e.style.display = 'none'; });
viewer.set_property(['Cameras', 'default', 'rotated', '<object>'], 'position', [0, 1.4, 0.1]);
"""
_WEBGL_JS = """
const gl = viewer.renderer.getContext();
return !!gl && (gl instanceof WebGLRenderingContext || gl instanceof WebGL2RenderingContext);
"""


def _visible_js(path: list[str], visible: bool) -> str:
    return f"viewer.scene_tree.find({path!r}).object.visible = {'true' if visible else 'false'};"


@pytest.fixture(scope="module")
def driver(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Any]:
    options = Options()
    options.binary_location = str(CHROMIUM)
    for flag in [*FLAGS, f"--user-data-dir={tmp_path_factory.mktemp('chromium-profile')}"]:
        options.add_argument(flag)
    drv = webdriver.Chrome(service=Service(executable_path=str(CHROMEDRIVER)), options=options)
    drv.set_script_timeout(10)
    drv.set_page_load_timeout(30)
    drv.execute_cdp_cmd(
        "Emulation.setDeviceMetricsOverride",
        {"width": WIDTH, "height": HEIGHT, "deviceScaleFactor": 1, "mobile": False},
    )
    yield drv
    drv.quit()


@pytest.fixture(scope="module")
def paper_run() -> tuple[Any, Any, Any]:
    """A 2 s run of the paper's task (Section 5): ``(plant, constraint, log)``."""
    config = paper.PaperConfig(t_final=2.0, decoupling=False, mismatch=False, moving_study=False)
    plant, _ = paper.build_robots(config)
    return plant, paper.make_constraint(config), paper.simulate(config)


def _load(drv: Any, url: str, timeout: float = 30.0) -> tuple[int, set[str]]:
    """Open ``url`` and wait until the scene's mesh count is non-zero and stable."""
    drv.get(url)
    deadline = time.monotonic() + timeout
    last = None
    stable = 0
    while time.monotonic() < deadline:
        found = drv.execute_script(_SCENE_JS)
        if found and found[0] > 0 and last is not None and found[0] == last[0]:
            stable += 1
            if stable >= 3:
                return int(found[0]), set(found[1])
        else:
            stable = 0
        last = found
        time.sleep(0.2)
    raise AssertionError(f"the scene at {url} did not settle within {timeout} s: {last!r}")


def _frame(drv: Any) -> np.ndarray:
    """A screenshot (H, W, 3) ints after the viewer has drawn two more frames."""
    drv.execute_script("viewer.set_dirty();")
    drv.execute_async_script(
        "const done = arguments[arguments.length - 1];"
        "requestAnimationFrame(() => requestAnimationFrame(() => done(true)));"
    )
    png = drv.get_screenshot_as_png()
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=int)


def _lit(img: np.ndarray) -> float:
    return float((img.max(axis=2) > 40).mean())


def _red(img: np.ndarray) -> int:
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return int(((r > 150) & (g < 80) & (b < 80)).sum())


def _changed(a: np.ndarray, b: np.ndarray) -> float:
    return float((np.abs(a - b).sum(axis=2) > 30).mean())


def _check_page(drv: Any, url: str) -> None:
    meshes, names = _load(drv, url)
    for name in [*ROBOT_NODES, "circle_0", "measured", "desired", "shaft", "head", "trail"]:
        assert name in names, f"node {name!r} missing from the page ({sorted(names)})"
    assert any(n.isdigit() for n in names), "no trail segment nodes"
    assert meshes >= 2 + 1 + 4 + 10
    assert drv.execute_script(_WEBGL_JS), "no WebGL context"
    drv.execute_script(_PLAIN_JS)
    full = _frame(drv)
    assert _lit(full) > 0.02, f"only {_lit(full):.2%} of the pixels are lit"
    for node in ROBOT_NODES:
        drv.execute_script(_visible_js([*BASE, "robot", "visuals", node], False))
    no_robot = _frame(drv)
    for node in ROBOT_NODES:
        drv.execute_script(_visible_js([*BASE, "robot", "visuals", node], True))
    robot_share = _lit(full) - _lit(no_robot)
    assert robot_share > 0.008, f"the robot lights only {robot_share:.2%} of the pixels"
    # the measured arrow, red, seen without the green sleeve of the desired one
    drv.execute_script(_visible_js([*BASE, "arrows", "desired"], False))
    assert _red(_frame(drv)) > 50
    drv.execute_script(_visible_js([*BASE, "arrows", "desired"], True))
    # the animation: seek needs a first play()
    drv.execute_script(
        "viewer.animator.play(); viewer.animator.pause(); viewer.animator.seek(0.1);"
    )
    early = _frame(drv)
    drv.execute_script("viewer.animator.seek(1.9);")
    late = _frame(drv)
    assert _changed(early, late) > 0.005, f"seek changed {_changed(early, late):.2%} of pixels"


def test_standalone_replay_html(driver: Any, paper_run: Any, tmp_path: Path) -> None:
    plant, constraint, log = paper_run
    path = write_replay_html(plant, constraint, log, tmp_path / "replay.html")
    _check_page(driver, path.resolve().as_uri())


def test_live_server_page(driver: Any, paper_run: Any) -> None:
    plant, constraint, log = paper_run
    with Scene(plant, constraint, points=log.position, times=log.t, trail=False) as scene:
        replay(log, scene)
        assert scene.url.startswith("http://127.0.0.1:")
        _check_page(driver, scene.url)
