"""The viewer pages: their data (fast, no browser), then in real headless Chromium.

The browser tests drive the Debian ``chromium`` (``/usr/bin/chromium``) through
Playwright's Python API (the ``viewer`` extra); they are skipped when either is
missing. Each page must load with no console error and no request but the
``file://`` page itself.
"""

from __future__ import annotations

import json
import re
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from pursuit_ocp.cli.compare import main as compare_main
from pursuit_ocp.cli.solve import main as solve_main
from pursuit_ocp.cli.sweep import main as sweep_main

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
CHROMIUM = "/usr/bin/chromium"
CLOSED = SCENARIOS / "ex3a-closed-loop-12.yaml"
MB = 1024 * 1024


def embedded(page: Path, element: str = "mission-data") -> dict:
    text = page.read_text()
    m = re.search(rf'<script type="application/json" id="{element}">(.*?)</script>', text, re.S)
    assert m and text.count(f'id="{element}"') == 1
    return json.loads(m.group(1))


@pytest.fixture(scope="module")
def closed_loop(tmp_path_factory):
    """Ex. 3a (12 m) closed loop: its JSON and its page, made by pursuit-solve."""
    out = tmp_path_factory.mktemp("closed")
    code = solve_main([str(CLOSED), "--json", str(out / "r.json"), "--html", str(out / "r.html")])
    assert code in (0, 1)
    return json.loads((out / "r.json").read_text()), out / "r.html"


# -- the pages' data (no browser) ----------------------------------------------------------
def test_closed_loop_page_embeds_the_result_json_once(closed_loop):
    result, page = closed_loop
    text = page.read_text()
    assert embedded(page) == result
    data = re.search(r'id="mission-data">(.*?)</script>', text, re.S).group(1)
    assert "NaN" not in data and "Infinity" not in data
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", text)  # nothing to fetch
    assert page.stat().st_size < 5 * MB


def test_replans_carry_plan_and_predictions(closed_loop):
    result, _ = closed_loop
    for r in result["replans"]:
        plan, pred = r["plan"], r["predicted"]
        assert set(plan) == {"t", "x", "y", "v", "theta"} and len(set(map(len, plan.values()))) == 1
        assert isinstance(r["adopted"], bool) and r["adopted"] == (not r["fallback"])
        assert set(pred["target"]) == {"t", "x", "y"}
        for track in pred["obstacles"].values():
            assert isinstance(track["margin"], float) and len(track["x"]) == len(track["t"])
        if r["adopted"]:
            assert pred["target"]["t"] == plan["t"] and r["rejected_plan"] is None


def test_compact_leaves_the_additions_out_and_nothing_else(closed_loop, tmp_path):
    result, _ = closed_loop
    assert solve_main([str(CLOSED), "--compact", "--json", str(tmp_path / "c.json")]) in (0, 1)
    compact = json.loads((tmp_path / "c.json").read_text())
    added = {"plan", "adopted", "rejected_plan", "predicted"}
    assert all(not added & set(r) for r in compact["replans"])

    def masked(value, key=None):  # timings vary between runs; every other value must not
        if key == "log":  # its lines quote solve times
            return None
        if isinstance(value, dict):
            return {k: masked(v, k) for k, v in value.items() if k not in added or key != "replan"}
        if isinstance(value, list):
            return [masked(v, "replan" if key == "replans" else key) for v in value]
        timed = ("solve_time_s", "build_time_s", "replan_time_s", "log")
        if isinstance(value, str):  # the log's lines quote solve times
            return re.sub(r"\d+ ms", "<ms>", value)
        return None if key in timed or str(key).startswith("replan_time_") else value

    assert masked(compact) == masked(result)


def test_write_result_json_writes_non_finite_numbers_as_null(tmp_path):
    import numpy as np

    from pursuit_ocp import write_result_json

    path = write_result_json(
        {
            "a": float("nan"),
            "b": [1.0, float("inf"), {"c": -np.inf}],
            "d": (np.float64("nan"), 2),
            "e": "NaN",
        },
        tmp_path / "x.json",
    )
    assert json.loads(path.read_text()) == {
        "a": None,
        "b": [1.0, None, {"c": None}],
        "d": [None, 2],
        "e": "NaN",
    }


def test_script_end_tags_in_the_data_are_escaped():
    from pursuit_ocp.viewer import embed_json

    text = embed_json({"log": ["</script><script>alert(1)</script>"], "x": float("nan")})
    assert "</" not in text and json.loads(text) == {
        "log": ["</script><script>alert(1)</script>"],
        "x": None,
    }


def test_ex3c_page_is_at_most_5_mb(tmp_path):
    page = tmp_path / "ex3c.html"
    assert solve_main([str(SCENARIOS / "ex3c-multiphase.yaml"), "--html", str(page)]) in (0, 1)
    assert len(embedded(page)["replans"]) >= 25
    assert page.stat().st_size <= 5 * MB


def test_unwritable_html_path_is_one_line_exit_2(tmp_path, capsys):
    code = solve_main(
        [
            str(SCENARIOS / "ex1-static-obstacle.yaml"),
            "--html",
            str(tmp_path / "no" / "such" / "dir" / "p.html"),
        ]
    )
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "cannot write output" in err


# -- in the browser ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def browser():
    sync_api = pytest.importorskip("playwright.sync_api")
    if not Path(CHROMIUM).exists():
        pytest.skip("no Debian chromium at /usr/bin/chromium")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(
            executable_path=CHROMIUM,
            args=[
                "--no-sandbox",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--no-first-run",
                "--disable-gpu",
            ],
        )
        yield b
        b.close()


def open_page(browser, path: Path, timeout_s: float = 15.0):
    """The page, ready; its console errors and requests so far (lists that keep filling)."""
    page = browser.new_page(viewport={"width": 1300, "height": 900})
    errors, requests = [], []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("request", lambda r: requests.append(r.url))
    start = time.perf_counter()
    page.goto(path.resolve().as_uri())
    page.wait_for_function(
        "window.pursuitViewer && window.pursuitViewer.ready === true", timeout=timeout_s * 1e3
    )
    assert time.perf_counter() - start < timeout_s
    return page, errors, requests


def set_time(page, t: float) -> None:
    page.eval_on_selector(
        "#time",
        "(el, t) => { el.value = String(t); "
        "el.dispatchEvent(new Event('input', {bubbles: true})); }",
        t,
    )


def distinct_colours(png: bytes) -> int:
    from PIL import Image
    import io

    image = Image.open(io.BytesIO(png)).convert("RGB")
    return len(image.getcolors(maxcolors=1 << 24) or ())


def coloured_share(png: bytes) -> float:
    """The share of pixels that are clearly coloured (max - min channel > 60): the drawn
    paths, margins and plans; a plot with only its axes, grid and labels (greys) has none."""
    from PIL import Image
    import io

    rgb = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=int)
    return float(np.mean(rgb.max(axis=2) - rgb.min(axis=2) > 60))


def test_mission_page_replays_every_replan(browser, closed_loop):
    result, path = closed_loop
    page, errors, requests = open_page(browser, path)
    replans = result["replans"]
    readouts = set()
    for k, r in enumerate(replans):
        for t in (
            r["t"],
            r["t"]
            + 0.5
            * (
                (replans[k + 1]["t"] if k + 1 < len(replans) else result["executed"]["t"][-1])
                - r["t"]
            ),
        ):
            set_time(page, t)
            readouts.add(page.text_content("#time-readout"))
            state = page.evaluate("window.pursuitViewer.state()")
            assert state["replan"] == k and abs(state["t"] - t) < 1e-9
            for axis in ("x", "y"):
                assert len(state["plan"][axis]) == len(r["plan"][axis])
                assert max(abs(a - b) for a, b in zip(state["plan"][axis], r["plan"][axis])) <= 1e-9
    assert len(readouts) == 2 * len(replans)  # the readout follows the slider
    assert f"replan {len(replans)}/{len(replans)}" in page.text_content("#time-readout")
    assert distinct_colours(page.screenshot()) > 50  # not a blank page
    # not a blank plot: the plan view shows coloured paths (an empty one would be grey only)
    assert coloured_share(page.locator("#plan").screenshot()) > 0.001  # ~0.005 drawn, 0 hidden
    page.click("#play")
    page.wait_for_timeout(300)
    page.click("#play")
    assert errors == [] and requests == [path.resolve().as_uri()]
    page.close()


def test_open_loop_and_compare_pages(browser, tmp_path):
    ex1 = SCENARIOS / "ex1-static-obstacle.yaml"
    assert solve_main([str(ex1), "--html", str(tmp_path / "open.html")]) == 0
    page, errors, requests = open_page(browser, tmp_path / "open.html")
    set_time(page, 1.0)
    plan = embedded(tmp_path / "open.html")["plan"]
    state = page.evaluate("window.pursuitViewer.state()")
    assert state["replan"] is None and state["plan"]["x"] == plan["x"]
    assert "open-loop plan" in page.text_content("#time-readout")
    assert errors == [] and len(requests) == 1
    page.close()

    code = compare_main(
        [str(CLOSED), "--methods", "log-barrier,apf", "--html", str(tmp_path / "cmp.html")]
    )
    assert code in (0, 1, 3)
    page, errors, requests = open_page(browser, tmp_path / "cmp.html")
    items = page.locator(".legend-item")
    assert items.count() == 2
    before = page.locator("#plan path.executed").count()
    items.nth(1).click()  # hide the second method
    assert page.locator(".legend-item.off").count() == 1
    assert page.locator("#plan path.executed").count() == before - 1
    page.select_option("#method", "1")
    set_time(page, 2.0)
    data = embedded(tmp_path / "cmp.html")["methods"]["apf"]
    state = page.evaluate("window.pursuitViewer.state()")
    assert (
        state["method"] == "apf"
        and state["plan"]["x"] == data["replans"][state["replan"]]["plan"]["x"]
    )
    assert errors == [] and len(requests) == 1
    page.close()


def test_sweep_page_hover_shows_the_weights(browser, tmp_path):
    base = yaml.safe_load((SCENARIOS / "ex2a-transverse.yaml").read_text())
    base["solver"] = {**base.get("solver", {}), "nodes": 20}
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(base))
    (tmp_path / "s.yaml").write_text(
        yaml.safe_dump(
            {
                "name": "tiny",
                "base": "base.yaml",
                "grid": {"weights.w_d": [0.1, 0.4], "weights.w_v": [0.5, 2.0]},
            }
        )
    )
    code = sweep_main(
        [
            str(tmp_path / "s.yaml"),
            "--store",
            str(tmp_path / "s.sqlite"),
            "--workers",
            "1",
            "-q",
            "--html",
            str(tmp_path / "sweep.html"),
        ]
    )
    assert code == 0
    page, errors, requests = open_page(browser, tmp_path / "sweep.html")
    points = page.locator("#pareto circle.pt")
    assert points.count() == 4
    points.nth(0).hover()
    tip = page.text_content("#tooltip")
    assert page.is_visible("#tooltip") and "weights.w_d = " in tip and "weights.w_v = " in tip
    points.nth(0).click()
    assert "rmste" in page.text_content("#row")
    assert errors == [] and len(requests) == 1
    page.close()


def test_a_rejected_replan_records_the_plan_kept_and_the_plan_rejected():
    import dataclasses

    from pursuit_ocp import load_scenario, run_mission
    from pursuit_ocp.planning.plan import default_planner

    sc = load_scenario(CLOSED)
    inner = default_planner(sc, sc.solver.nodes)

    def planner(data, initial_guesses=None):  # every solve in [2, 3) s "fails"
        result = inner(data, initial_guesses=initial_guesses)
        if 2.0 <= data.t0 < 3.0:
            result = dataclasses.replace(result, success=False, status="Injected")
        return result

    replans = run_mission(sc, planner=planner).replans
    failed = [k for k, r in enumerate(replans) if 2.0 <= r["t"] < 3.0]
    assert failed
    for k in failed:
        r, before = replans[k], replans[k - 1]
        assert r["fallback"] and not r["adopted"]
        assert r["plan"] == before["plan"]  # the plan that stayed in force
        assert (
            r["rejected_plan"]["t"][0] == r["t"]
            and r["predicted"]["target"]["t"] == r["rejected_plan"]["t"]
        )
    json.dumps(list(replans), allow_nan=False)
