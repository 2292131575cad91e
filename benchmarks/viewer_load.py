"""Viewer page size and load time in headless Chromium (target: ready in < 2 s).

Usage: ``python benchmarks/viewer_load.py [--scenario scenarios/ex3c-multiphase.yaml]
[--runs 5]``

Writes the scenario's page with ``pursuit-solve --html`` (Ex. 3c: 25 replans), then
opens it ``--runs`` times in a fresh page of the Debian ``chromium``
(``/usr/bin/chromium``, through Playwright) and reports the page size and the time
from navigation until ``window.pursuitViewer.ready`` (median and max), and that no
request but the page itself was made. Needs the ``viewer`` extra.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from contextlib import redirect_stdout
from io import StringIO
from pathlib import Path

from playwright.sync_api import sync_playwright

from pursuit_ocp.cli.solve import main as solve_main

ROOT = Path(__file__).resolve().parents[1]
ARGS = [
    "--no-sandbox",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-gpu",
]


def load_times(page_path: Path, runs: int) -> tuple[list, list]:
    """Seconds from navigation to ``pursuitViewer.ready`` per run; every request seen."""
    times, requests = [], []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=ARGS)
        for _ in range(runs):
            page = browser.new_page(viewport={"width": 1300, "height": 900})
            page.on("request", lambda r: requests.append(r.url))
            start = time.perf_counter()
            page.goto(page_path.as_uri())
            page.wait_for_function("window.pursuitViewer && window.pursuitViewer.ready === true")
            times.append(time.perf_counter() - start)
            page.close()
        browser.close()
    return times, requests


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "ex3c-multiphase.yaml"))
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        page = Path(tmp) / "page.html"
        with redirect_stdout(StringIO()):
            solve_main([args.scenario, "--html", str(page)])
        size = page.stat().st_size
        times, requests = load_times(page.resolve(), args.runs)
        own = {page.resolve().as_uri()}
    print(
        f"{Path(args.scenario).name}: page {size / 1e6:.2f} MB "
        f"({'within' if size <= 5 * 1024 * 1024 else 'OVER'} 5 MB)"
    )
    print(
        f"  navigation -> ready: median {statistics.median(times) * 1e3:.0f} ms, "
        f"max {max(times) * 1e3:.0f} ms over {len(times)} loads (target < 2000 ms)"
    )
    print(f"  requests other than the page: {len([r for r in requests if r not in own])}")


if __name__ == "__main__":
    main()
