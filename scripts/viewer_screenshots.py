"""The live viewer in a real browser: start ``mantagrid view``'s session on the demo scene,
open the page in headless Chromium, click a target on the sheet, save screenshots.

    python scripts/viewer_screenshots.py [--backend fabric] [--out docs/viewer]
        [--chromium /usr/bin/chromium]

Needs the ``view`` extra and playwright (``pip install playwright``; the browser is the
system's Chromium, not playwright's download). Not run by CI. What it checks on the way:
the page connects, the click in the 3D view reaches the server as a target for the sphere
(the session's executor then plans a route to it), and the page shows the achieved
real-time factor. It prints each step and the factor the page showed; it exits non-zero
when a check fails.
"""

from __future__ import annotations

import argparse
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from mantagrid.commands.reach import demo_target
from mantagrid.layout import Layout
from mantagrid.objects import CATALOGUE
from mantagrid.platform.base import PlacedObject
from mantagrid.platform.registry import create_platform
from mantagrid.runtime.tuning import platform_reach_config
from mantagrid.viewer.frames import ViewerFrame
from mantagrid.viewer.live import LiveViewer
from mantagrid.viewer.page_commands import TargetCommand
from mantagrid.viewer.server import start_server, url_of
from mantagrid.viewer.session import ViewSession

WEBGL_FLAGS = ["--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]
SIZE = {"width": 1120, "height": 680}


def project(camera: Any, point: np.ndarray, width: float, height: float) -> tuple[float, float]:
    """The pixel (from the canvas' top left) where the page's camera shows ``point``."""
    position = np.asarray(camera.position, dtype=float)
    forward = np.asarray(camera.look_at, dtype=float) - position
    forward /= np.linalg.norm(forward)
    up = np.asarray(camera.up_direction, dtype=float)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    true_up = np.cross(right, forward)
    d = point - position
    depth = float(d @ forward)
    tan = np.tan(camera.fov / 2.0)
    ndc_x = float(d @ right) / (depth * tan * (width / height))
    ndc_y = float(d @ true_up) / (depth * tan)
    return ((ndc_x + 1.0) / 2.0 * width, (1.0 - ndc_y) / 2.0 * height)


def _frame(viewer: LiveViewer) -> ViewerFrame:
    """The scene's latest frame (the run has started, so there is one)."""
    frame = viewer.scene.frame
    if frame is None:
        raise RuntimeError("the viewer has shown no frame yet")
    return frame


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--backend", default="fabric")
    parser.add_argument("--grid", default="2x2")
    parser.add_argument("--out", type=Path, default=Path("docs/viewer"))
    parser.add_argument("--chromium", default="/usr/bin/chromium")
    args = parser.parse_args()
    from playwright.sync_api import sync_playwright

    layout = Layout.from_grid(args.grid)
    sphere = CATALOGUE["sphere"]
    server = start_server("127.0.0.1", 0)
    url = url_of(server)
    args.out.mkdir(parents=True, exist_ok=True)
    failures: list[str] = []
    with create_platform(args.backend, layout) as platform:
        viewer = LiveViewer(server, platform, [sphere], interactive=True, speed=1.0)
        session = ViewSession(platform, viewer, platform_reach_config(platform))
        session.start([PlacedObject(sphere, *layout.module_center(0))])
        session.send("sphere", demo_target(layout))
        runner = threading.Thread(target=session.run, args=(45.0,), daemon=True)
        print(f"viewer at {url}; {args.backend} {args.grid}; the sphere sent to the demo target")
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=args.chromium, args=WEBGL_FLAGS)
            page = browser.new_page(viewport={"width": SIZE["width"], "height": SIZE["height"]})
            page.goto(url)
            page.wait_for_selector("canvas", timeout=30000)
            deadline = time.monotonic() + 30
            while not server.get_clients() and time.monotonic() < deadline:
                time.sleep(0.1)
            runner.start()  # the run starts once the page is there
            try:  # hide the toast that says WebGL runs in software (swiftshader)
                notice = page.locator("[role=alert]").filter(has_text="Software WebGL")
                notice.first.wait_for(timeout=10000)
                notice.first.evaluate("e => { e.style.display = 'none'; }")
            except Exception as err:  # a screenshot with the toast is still one
                print(f"(the WebGL notice stays: {str(err).splitlines()[0]})")
            time.sleep(8.0)  # the sphere on its way (real time)
            page.screenshot(path=str(args.out / "viewer-demo.png"))
            print(f"page shows: {viewer.pacer.describe()}  (t={_frame(viewer).time_s:.1f} s)")
            shown = page.inner_text("body")
            if "real-time factor" not in shown:
                failures.append("the page does not show the real-time factor")
            client = next(iter(server.get_clients().values()))
            box = page.locator("canvas").first.bounding_box()
            assert box is not None
            goal = np.array([*layout.module_center(2), platform.limits.rest_height_m])
            x, y = project(client.camera, goal, box["width"], box["height"])
            print(f"clicking M2's centre at pixel ({x:.0f}, {y:.0f}) of the canvas")
            seen_before = len(viewer.scene.events)
            page.mouse.click(box["x"] + x, box["y"] + y)
            deadline = time.monotonic() + 10
            clicked: list[TargetCommand] = []
            while time.monotonic() < deadline and not clicked:
                targets = [e for e in viewer.scene.events[seen_before:] if e.kind == "target"]
                if targets:
                    print(f"server got: {targets[0].message}")
                    clicked.append(TargetCommand("sphere", (0.0, 0.0)))
                time.sleep(0.1)
            if not clicked:
                failures.append("the click did not reach the server as a target")
            time.sleep(3.0)
            page.screenshot(path=str(args.out / "viewer-target.png"))
            time.sleep(9.0)
            page.screenshot(path=str(args.out / "viewer-reached.png"))
            frame = _frame(viewer)
            print(f"page shows: {viewer.pacer.describe()}  (t={frame.time_s:.1f} s)")
            where = frame.objects["sphere"].position
            print(
                f"sphere at ({where[0]:+.3f}, {where[1]:+.3f}), in M{layout.module_at(*where[:2])}"
            )
            browser.close()
        viewer.close()
        runner.join(timeout=30)
    server.stop()
    for failure in failures:
        print(f"FAILED: {failure}", file=sys.stderr)
    print(f"screenshots in {args.out}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
