"""Screenshot of ``mantagrid replay`` on a ``mantagrid demo`` run folder, in headless Chromium.

Usage::

    python scripts/replay_screenshot.py [RUN_DIR] [--out docs/viewer/replay-demo.png]
        [--at 6.0] [--port 8093] [--chromium /usr/bin/chromium]

Without RUN_DIR it runs ``mantagrid demo`` first (into a temporary runs folder). It starts
``mantagrid replay RUN_DIR`` as a child process, opens the page in headless Chromium
(Playwright, with the system's Chromium and software WebGL), waits for the 3D canvas and the
page's controls, presses Play for a moment and Pause, types the time ``--at`` into the
timeline, waits for the scene, and saves the screenshot. Needs ``pip install playwright`` and
the ``view`` extra. Prints what it did and the PNG's size.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CHROMIUM_ARGS = ["--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "mantagrid.cli", *args]


def demo_run(runs: Path) -> Path:
    """Run ``mantagrid demo`` into ``runs`` and return its run folder."""
    done = subprocess.run(
        _cli("demo", "--runs-dir", str(runs), "--json"),
        capture_output=True,
        text=True,
        timeout=900,
        check=False,
    )
    folders = sorted(p for p in runs.iterdir() if p.is_dir())
    if not folders:
        sys.exit(f"mantagrid demo wrote no run folder: {done.stderr.strip()[-500:]}")
    return folders[-1]


def wait_for_server(url: str, proc: subprocess.Popen[str], timeout_s: float = 60.0) -> None:
    import urllib.request

    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            sys.exit(f"mantagrid replay exited with {proc.returncode}")
        try:
            with urllib.request.urlopen(url, timeout=2.0):
                return
        except OSError:
            time.sleep(0.3)
    sys.exit(f"no page at {url} after {timeout_s:.0f} s")


def screenshot(url: str, out: Path, chromium: str, at_s: float) -> None:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, headless=True, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1280, "height": 800})
        page.goto(url)
        page.wait_for_selector("canvas", timeout=60_000)
        page.get_by_text("time (s)").first.wait_for(timeout=60_000)
        page.wait_for_timeout(4000)  # the scene's meshes arrive over the websocket
        notice = page.get_by_text("Software WebGL rendering detected")
        if notice.count():  # Mantine's notice about swiftshader: close it for the picture
            notice.first.locator("xpath=../..").locator("button").first.click()
        play = page.get_by_role("button", name="Play")
        if play.count():
            play.first.click()
            page.wait_for_timeout(1500)
            page.get_by_role("button", name="Pause").first.click()
            print("pressed Play, then Pause")
            page.wait_for_timeout(1500)  # the last updates of the playing timeline arrive
        box = page.locator("input.mantine-NumberInput-input").first  # the slider's own box
        box.fill(f"{at_s:g}")
        box.press("Enter")
        box.press("Tab")  # the box sends its value when it loses the focus
        page.wait_for_timeout(2500)
        shown = page.get_by_text("object(s)").first.inner_text().split("\n")[-1]
        print(f"typed {at_s:g} s into the timeline; the page says: {shown}")
        out.parent.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(out))
        browser.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", nargs="?", type=Path)
    parser.add_argument("--out", type=Path, default=Path("docs/viewer/replay-demo.png"))
    parser.add_argument("--at", type=float, default=6.0, help="replay time to open at (s)")
    parser.add_argument("--port", type=int, default=8093)
    parser.add_argument("--chromium", default="/usr/bin/chromium")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        run_dir = args.run_dir or demo_run(Path(tmp) / "runs")
        print(f"run folder: {run_dir}")
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        proc = subprocess.Popen(
            _cli("replay", str(run_dir), "--port", str(args.port)),
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=env,
        )
        try:
            url = f"http://127.0.0.1:{args.port}"
            wait_for_server(url, proc)
            screenshot(url, args.out, args.chromium, args.at)
        finally:
            proc.terminate()
            output, _ = proc.communicate(timeout=30)
        print(output.strip())
    print(f"wrote {args.out} ({args.out.stat().st_size / 1024:.0f} KiB)")


if __name__ == "__main__":
    main()
