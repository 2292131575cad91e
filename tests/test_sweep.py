"""Weight sweeps: sweep files, the SQLite store, resume after kill -9, workers, CSV, Dask."""

import csv
import json
import os
import signal
import socket
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from pursuit_ocp.sweeps.spec import load_sweep
from pursuit_ocp import StoreError
from pursuit_ocp.cli.sweep import main
from pursuit_ocp.sweeps.runner import run_sweep
from pursuit_ocp.sweeps.worker import run_point
from pursuit_ocp.sweeps.export import metric_columns, pareto_front, sweep_rows
from pursuit_ocp.sweeps.store import MAX_ATTEMPTS, ResultStore

ROOT = Path(__file__).resolve().parents[1]
EX2A = ROOT / "scenarios" / "ex2a-transverse.yaml"  # open loop, ~10 ms a point
EX6 = ROOT / "scenarios" / "ex6-strategy-comparison.yaml"


def write(path: Path, data) -> Path:
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def closed_base(tmp_path_factory) -> Path:
    """Example 6 flown closed loop (about 0.5-1 s a mission)."""
    data = yaml.safe_load(EX6.read_text())
    data.update(name="ex6-closed", controller={"mode": "shrinking"})
    data["pursuer"]["heading_deg"] = 45
    return write(tmp_path_factory.mktemp("base") / "ex6-closed.yaml", data)


def open_sweep(tmp_path: Path, name="small", **grid) -> Path:
    grid = grid or {"weights.w_d": [0.1, 0.2, 0.8], "obstacles.crosser.w_b": [0.4, 1.2]}
    return write(tmp_path / f"{name}.yaml", {"name": name, "base": str(EX2A), "grid": grid})


def by_key(store: Path) -> dict:
    db = sqlite3.connect(store)
    try:
        return {
            k: (s, a, json.loads(m) if m else None, b)
            for k, s, a, m, b in db.execute(
                "SELECT key, status, attempts, metrics, build_time_s FROM points"
            )
        }
    finally:
        db.close()


def same_metrics(a: dict, b: dict) -> None:
    for name in ("rmste", "ce", "pv", "final_miss"):
        assert a[name] == pytest.approx(b[name], rel=1e-9, abs=1e-12), name
    assert a["msm"] == pytest.approx(b["msm"], rel=1e-9)
    assert a["intercepted"] == b["intercepted"]


# ----------------------------------------------------------------- sweep files

BAD = [
    ("base: nowhere.yaml\ngrid: {weights.w_d: [0.1]}\n", "base: no such file"),
    ("base: {EX2A}\ngird: {weights.w_d: [0.1]}\n", "gird: unknown key; did you mean 'grid'"),
    (
        "base: {EX2A}\ngrid: {weights.w_v: [1.0, -1]}\n",
        "grid.weights.w_v[1]: -1 makes the base scenario",
    ),
    ("base: {EX2A}\ngrid: {weights.w_dd: [1.0]}\n", "weights.w_dd: unknown key; did you mean"),
    ("base: {EX2A}\ngrid: {obstacles.nobody.w_b: [1.0]}\n", "no obstacle named 'nobody'"),
    ("base: {EX2A}\ngrid: {weights.w_d: 0.2}\n", "expected a non-empty list of values"),
    ("base: {EX2A}\ngrid: {weights.w_d: [0.2, 0.2]}\n", "grid.weights.w_d[1]: duplicate value"),
    ("base: {EX2A}\ngrid: {pursuer.v_max: [2.0, 1.0]}\n", "target out of reach"),
    ("base: {EX2A}\ngrid: {solver.nodes: [20, 50]}\n", "changes solver.nodes"),
    (
        "base: {EX2A}\nrandom: {n: 4, ranges: {weights.w_d: [1.0, 0.5]}}\n",
        "random.ranges.weights.w_d: expected [lo, hi]",
    ),
    (
        "base: {EX2A}\ngrid: {weights.w_d: [0.1]}\nrandom: {n: 2, ranges: "
        "{weights.w_d: [0.5, 1]}}\n",
        "varied twice",
    ),
    (
        "base: {EX2A}\ncases: [{weights.w_d: 0.1}, {weights.w_v: 1.0}]\n",
        "every case must set the same keys",
    ),
    ("base: {EX2A}\ngrid:\n  weights.w_d: [1]\n  weights.w_d: [2]\n", "duplicate key"),
    ("base: {EX2A}\ngrid: {weights.w_d: [1]\n", "not valid YAML at line"),
    ("base: {EX2A}\n", "nothing to vary"),
]


@pytest.mark.parametrize("text, expected", BAD, ids=[e for _, e in BAD])
def test_bad_sweep_file_is_one_line_exit_2(text, expected, tmp_path, capsys):
    sweep = write(tmp_path / "bad.yaml", text.replace("{EX2A}", str(EX2A)))
    assert main([str(sweep), "--store", str(tmp_path / "s.sqlite"), "-q"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"pursuit-sweep: {sweep}: ") and expected in err, err
    assert not (tmp_path / "s.sqlite").exists()  # diagnosed before anything runs


def test_bad_usage_is_exit_2(tmp_path, capsys):
    sweep = open_sweep(tmp_path)
    store = str(tmp_path / "s.sqlite")
    assert main([str(sweep), "--store", store, "--workers", "0"]) == 2
    assert (
        main([str(sweep), "--store", store, "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"])
        == 2
    )
    assert main([str(sweep), "--store", store, "--scheduler", "127.0.0.1:8786"]) == 2
    (tmp_path / "junk.sqlite").write_text("not a database, " * 100)
    assert main([str(sweep), "--store", str(tmp_path / "junk.sqlite"), "-q"]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 4 and "not a usable sweep store" in lines[-1]


def test_a_store_lost_after_the_run_is_one_line_exit_2(tmp_path, capsys, monkeypatch):
    """A StoreError while reading the results back (after the run) is reported like any."""
    from pursuit_ocp.cli import sweep as sweep_cli

    sweep = open_sweep(tmp_path, **{"weights.w_d": [0.1]})
    store = tmp_path / "lost.sqlite"

    def run_then_lose_the_store(*args, **kwargs):
        run = run_sweep(*args, **kwargs)
        store.unlink()
        return run

    monkeypatch.setattr(sweep_cli, "run_sweep", run_then_lose_the_store)
    assert main([str(sweep), "--store", str(store), "--workers", "1", "-q"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "lost.sqlite: no such file" in err


def test_shipped_sweeps_load():
    for path in sorted((ROOT / "sweeps").glob("*.yaml")):
        sweep = load_sweep(path)
        assert sweep.points and all(set(p.params) == set(sweep.keys) for p in sweep.points)


def test_points_grid_cases_random_and_stable_keys(tmp_path):
    body = {
        "base": str(EX2A),
        "grid": {"weights.w_d": [0.1, 0.2]},
        "cases": [
            {"pursuer.v_max": 1.6, "weights.w_v": 1.0},
            {"pursuer.v_max": 2.0, "weights.w_v": 2.0},
        ],
        "random": {
            "n": 3,
            "seed": 7,
            "ranges": {"obstacles.crosser.w_b": [0.2, 2.0], "robot.seed": [0, 9]},
        },
    }
    sweep = load_sweep(write(tmp_path / "mix.yaml", body))
    assert sweep.name == "mix" and len(sweep.points) == 2 * 2 * 3
    assert sweep.keys == (
        "weights.w_d",
        "pursuer.v_max",
        "weights.w_v",
        "obstacles.crosser.w_b",
        "robot.seed",
    )
    assert all(isinstance(p.params["robot.seed"], int) for p in sweep.points)
    again = load_sweep(tmp_path / "mix.yaml")
    assert [p.key for p in again.points] == [p.key for p in sweep.points]
    scenario = sweep.scenario(sweep.points[-1])
    assert scenario.obstacles[0].w_b == sweep.points[-1].params["obstacles.crosser.w_b"]
    # The key depends on the base scenario's content, not on its file name.
    base = yaml.safe_load(EX2A.read_text())
    write(tmp_path / "copy.yaml", base)
    moved = load_sweep(write(tmp_path / "mix.yaml", {**body, "base": "copy.yaml"}))
    assert [p.key for p in moved.points] == [p.key for p in sweep.points]
    base["mission"]["intercept_radius"] = 0.3
    write(tmp_path / "copy.yaml", base)
    changed = load_sweep(tmp_path / "mix.yaml")
    assert not {p.key for p in changed.points} & {p.key for p in sweep.points}


# ------------------------------------------------------------------- running


def test_one_and_two_workers_give_the_same_metrics_csv_and_plots(tmp_path, capsys):
    sweep_path = open_sweep(tmp_path)
    sweep = load_sweep(sweep_path)
    one = run_sweep(sweep, tmp_path / "one.sqlite", workers=1)
    assert (one.total, one.done, one.ran, one.workers) == (6, 6, 6, "local:1")
    out = tmp_path / "two.csv"
    code = main(
        [
            str(sweep_path),
            "--store",
            str(tmp_path / "two.sqlite"),
            "--workers",
            "2",
            "--csv",
            str(out),
            "--plot",
            str(tmp_path / "fig.png"),
        ]
    )
    captured = capsys.readouterr()
    assert code == 0 and "6 points, 6 done, 0 failed" in captured.out
    assert "6/6" in captured.err and "pt/s" in captured.err  # the progress bar
    a, b = by_key(tmp_path / "one.sqlite"), by_key(tmp_path / "two.sqlite")
    assert a.keys() == b.keys() == {p.key for p in sweep.points}
    for key in a:
        assert a[key][0] == b[key][0] == "done" and a[key][1] == 1
        same_metrics(a[key][2], b[key][2])
    # Solvers are built in each worker's initializer: no point builds one.
    assert sum(v[3] > 0 for v in a.values()) <= 1
    with out.open() as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == ["weights.w_d", "obstacles.crosser.w_b"] + metric_columns(["crosser"])
    assert [(float(r["weights.w_d"]), float(r["obstacles.crosser.w_b"])) for r in rows] == [
        tuple(p.params.values()) for p in sweep.points
    ]
    assert all(r["outcome"] and float(r["rmste"]) > 0 and r["status"] == "done" for r in rows)
    assert (tmp_path / "fig.png").stat().st_size > 0 and (tmp_path / "fig-pareto.png").exists()
    front = pareto_front(sweep_rows(sweep, tmp_path / "one.sqlite"))
    assert front and all(x["ce"] > y["ce"] for x, y in zip(front, front[1:]))
    # A second run finds everything done and runs nothing.
    again = run_sweep(sweep, tmp_path / "one.sqlite", workers=2)
    assert (again.ran, again.skipped, again.done) == (0, 6, 6)


def test_interrupted_point_is_redone_once_then_given_up(tmp_path):
    sweep = load_sweep(open_sweep(tmp_path, **{"weights.w_d": [0.1, 0.2, 0.4]}))
    store = tmp_path / "s.sqlite"
    with ResultStore(store) as db:  # as a dead run would leave it
        db.add(sweep)
        for point, attempts in zip(sweep.points, (1, MAX_ATTEMPTS)):
            for _ in range(attempts):
                db.mark_running(point.key, "dead:1")
        with pytest.raises(StoreError, match="in use by another pursuit-sweep run"):
            run_sweep(sweep, store, workers=1)
    run = run_sweep(sweep, store, workers=1)
    assert (run.redone, run.given_up, run.done, run.failed, run.ran) == (1, 1, 2, 1, 2)
    rows = by_key(store)
    assert rows[sweep.points[0].key][:2] == ("done", 2)
    assert rows[sweep.points[1].key][:2] == ("failed", MAX_ATTEMPTS)
    assert main([str(tmp_path / "small.yaml"), "--store", str(store), "-q"]) == 1
    run = run_sweep(sweep, store, workers=1, retry_failed=True)
    assert (run.done, run.ran) == (3, 1)


def test_point_timeout_is_a_failure_not_a_hang(closed_base):
    data = yaml.safe_load(closed_base.read_text())
    result = run_point(data, timeout=0.05)
    assert result["status"] == "failed" and result["error"].startswith("timeout")
    assert run_point({"name": "x"})["error"].startswith("ScenarioError")


def _children(pid: int) -> list[int]:
    kids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                kids.append(int(entry.name))
    return kids


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc (Linux)")
def test_resume_after_sigkill(closed_base, tmp_path):
    grid = {"weights.w_d": [0.1, 0.2, 0.4, 0.8], "obstacles.accelerating.w_b": [0.4, 1.2]}
    sweep_path = write(tmp_path / "cl.yaml", {"base": str(closed_base), "grid": grid})
    sweep = load_sweep(sweep_path)
    n = len(sweep.points)
    full = run_sweep(sweep, tmp_path / "full.sqlite", workers=1)
    assert full.done == n

    store = tmp_path / "killed.sqlite"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "pursuit_ocp.cli.sweep",
            str(sweep_path),
            "--store",
            str(store),
            "--workers",
            "1",
            "-q",
        ],
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        done, deadline = 0, time.monotonic() + 300
        while done < n // 2 and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
            if store.exists():
                try:
                    with sqlite3.connect(store) as db:
                        done = db.execute(
                            "SELECT count(*) FROM points WHERE status = 'done'"
                        ).fetchone()[0]
                except sqlite3.OperationalError:  # schema being created
                    pass
        assert proc.poll() is None and n // 2 <= done < n, "could not interrupt the run"
        workers = _children(proc.pid)
        os.kill(proc.pid, signal.SIGKILL)  # the run's parent only: workers orphaned
        proc.wait()
        deadline = time.monotonic() + 15
        while any(map(_alive, workers)) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not any(map(_alive, workers)), "workers outlived their parent"
    finally:
        if proc.poll() is None:
            proc.kill()
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # anything left of the group we started
        except (ProcessLookupError, PermissionError):
            pass

    resumed = run_sweep(sweep, store, workers=1)
    assert resumed.done == n and resumed.redone >= 1 and resumed.ran <= n - done
    with sqlite3.connect(store) as db:
        assert db.execute("SELECT count(*), count(DISTINCT key) FROM points").fetchone() == (n, n)
    # resumed.ran above counts the work; wall time is not compared (another process on the
    # two cores makes a shorter resume take longer than a full run)
    a, b = by_key(tmp_path / "full.sqlite"), by_key(store)
    for key in a:
        assert b[key][0] == "done"
        same_metrics(a[key][2], b[key][2])


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc (Linux)")
def test_a_worker_that_dies_is_replaced_and_its_points_redone(closed_base, tmp_path):
    grid = {"weights.w_d": [0.1, 0.4], "obstacles.accelerating.w_b": [0.4, 1.2]}
    sweep = load_sweep(write(tmp_path / "cl.yaml", {"base": str(closed_base), "grid": grid}))
    killed = []

    def progress(state):
        if state.last is not None and not killed:  # after the first point: kill a worker
            workers = [
                pid
                for pid in _children(os.getpid())
                if b"spawn_main" in Path(f"/proc/{pid}/cmdline").read_bytes()
            ]
            os.kill(workers[0], signal.SIGKILL)
            killed.append(workers[0])

    run = run_sweep(sweep, tmp_path / "s.sqlite", workers=2, progress=progress)
    assert killed and (run.done, run.failed, run.pending) == (4, 0, 0)
    attempts = sorted(v[1] for v in by_key(tmp_path / "s.sqlite").values())
    assert attempts[0] == 1 and attempts[-1] == 2  # the lost points ran twice


# ------------------------------------------------------------------- Dask


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_dask_scheduler_runs_the_sweep(tmp_path, capsys):
    pytest.importorskip(
        "distributed",
        reason="Dask is the optional 'distributed' extra: pip install '.[distributed]'",
    )
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = [sys.executable, "-m", "dask"]
    procs = [
        subprocess.Popen(
            dask + ["scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
            start_new_session=True,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    ]
    try:
        procs.append(
            subprocess.Popen(
                dask
                + [
                    "worker",
                    address,
                    "--nthreads",
                    "1",
                    "--nworkers",
                    "1",
                    "--no-dashboard",
                    "--host",
                    "127.0.0.1",
                ],
                start_new_session=True,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )
        sweep_path = open_sweep(tmp_path, **{"weights.w_d": [0.1, 0.4], "weights.w_v": [1.0, 2.0]})
        store = tmp_path / "dask.sqlite"
        deadline = time.monotonic() + 60
        while True:  # the scheduler may still be starting
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            assert time.monotonic() < deadline, "the Dask scheduler did not start"
            time.sleep(0.2)
        code = main([str(sweep_path), "--store", str(store), "--scheduler", address, "-q"])
        out = capsys.readouterr().out
        assert code == 0 and "4 points, 4 done" in out and address in out
        rows = by_key(store)
        assert len(rows) == 4 and all(v[0] == "done" and v[2]["rmste"] > 0 for v in rows.values())
        with sqlite3.connect(store) as db:
            workers = {w for (w,) in db.execute("SELECT worker FROM points")}
        assert workers and f":{os.getpid()}" not in " ".join(workers)  # ran elsewhere
    finally:
        for proc in reversed(procs):
            try:
                os.killpg(proc.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        for proc in procs:
            try:
                proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
