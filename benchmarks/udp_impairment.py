"""Acceptance run of the UDP robot bridge over an impaired loopback link.

Usage: ``python benchmarks/udp_impairment.py [--scenario scenarios/ex2a-transverse.yaml]
[--seed 7] [--json OUT.json]``

Three flights of the scenario (copied with ``controller: {mode: shrinking}``),
each with a fresh ``pursuit-robot-sim`` process and a fresh impairment proxy
process between it and ``pursuit-solve --robot``:

1. ``impaired``: 20 % random loss each way, 5 % duplicates, 10 % reordered
   (held back 20-80 ms), 1 % with one bit flipped, and 2 % of the time an old
   datagram (>= 0.5 s, possibly of another session) replayed from another port.
2. ``outage``: the same, plus a 2.5 s total outage starting 1 s after the
   first PLAN. Accepted when the robot's own log shows it at rest
   (|v| <= 0.05 m/s) within 1.5 s of the outage starting and moving again
   after it, with the mission flown to its end.
3. ``flood``: the same impairments, plus 20,000 random datagrams (random
   bytes, well-formed headers with random bodies and MACs) sent straight at
   the robot's port over 3 s during the flight.

Interception and margins are judged on the robot's log (what it really did)
against the scenario's ground truth, and also reported as the client saw them.
The proxy is deliberately independent of the package (stdlib only; it reads
nothing but the type byte, to time the outage). All traffic is on 127.0.0.1,
every process is bounded in time and every stream in count. Exit 0 when
every check passes, 1 otherwise.
"""

from __future__ import annotations

import argparse
import heapq
import json
import math
import os
import random
import select
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter, deque
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LOOPBACK = "127.0.0.1"
BIN = Path(sys.executable).parent


# ------------------------------------------------------------------ the proxy process


class _Proxy:
    """The relay's state: its sockets, the impairment draws and the per-direction counters.

    Parameters
    ----------
    a : argparse.Namespace
        The proxy's options (``--seed``, ``--loss``, ``--outage`` ...).
    """

    def __init__(self, a):
        self.a, self.rng = a, random.Random(a.seed)
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind((LOOPBACK, 0))
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.back.bind((LOOPBACK, 0))
        self.spoof = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)  # replays come from here
        self.spoof.bind((LOOPBACK, 0))
        self.robot, self.client = (LOOPBACK, a.robot_port), None
        self.stats = {d: Counter() for d in ("up", "down")}
        self.history = {d: deque(maxlen=3000) for d in ("up", "down")}
        self.delayed, self.window, self.n = [], None, 0

    @staticmethod
    def send(sock, data, dest):
        """Send, ignoring errors (a peer not up yet)."""
        try:
            sock.sendto(data, dest)
        except OSError:
            pass

    def relay(self, direction, data):
        """One datagram through the impairments: outage, loss, bit flip, duplicates,
        reordering, and now and then an old datagram replayed from the spoof port."""
        a, rng = self.a, self.rng
        now, st = time.time(), self.stats[direction]
        st["in"] += 1
        sock, dest = (self.back, self.robot) if direction == "up" else (self.front, self.client)
        if (
            direction == "up"
            and self.window is None
            and a.outage > 0
            and len(data) > 5
            and data[5] == 3
        ):  # the first PLAN
            self.window = (now + a.outage_at, now + a.outage_at + a.outage)
        self.history[direction].append((now, data))
        if self.window is not None and self.window[0] <= now < self.window[1]:
            st["outage"] += 1
            return
        if rng.random() < a.loss:
            st["lost"] += 1
            return
        if rng.random() < a.corrupt and data:
            buf = bytearray(data)
            bit = rng.randrange(8 * len(buf))
            buf[bit // 8] ^= 1 << (bit % 8)
            data = bytes(buf)
            st["corrupted"] += 1
        self.forward(sock, data, dest, st, now)
        if rng.random() < a.replay:
            old = [d for t, d in self.history[direction] if now - t >= 0.5]
            if old:
                self.send(self.spoof, rng.choice(old), dest)
                st["replayed"] += 1

    def forward(self, sock, data, dest, st, now):
        """Send one datagram, perhaps twice, each copy perhaps held back 20-80 ms."""
        rng = self.rng
        copies = 2 if rng.random() < self.a.dup else 1
        st["duplicated"] += copies - 1
        for _ in range(copies):
            if rng.random() < self.a.reorder:
                self.n += 1
                heapq.heappush(
                    self.delayed, (now + rng.uniform(0.02, 0.08), self.n, sock, data, dest)
                )
                st["reordered"] += 1
            else:
                self.send(sock, data, dest)
            st["out"] += 1

    def serve(self, stop, deadline):
        """Relay until ``stop`` is non-empty, ``deadline`` (Unix s) or ``--max-datagrams``."""
        front, back, delayed = self.front, self.back, self.delayed
        while (
            not stop
            and time.time() < deadline
            and sum(s["in"] for s in self.stats.values()) < self.a.max_datagrams
        ):
            timeout = 0.05 if not delayed else max(0.0, min(0.05, delayed[0][0] - time.time()))
            ready, _, _ = select.select([front, back, self.spoof], [], [], timeout)
            for sock in ready:
                try:
                    data, addr = sock.recvfrom(65536)
                except OSError:
                    continue
                if sock is front:
                    self.client = addr
                    self.relay("up", data)
                elif sock is back and self.client is not None:
                    self.relay("down", data)
            while delayed and delayed[0][0] <= time.time():
                _, _, sock, data, dest = heapq.heappop(delayed)
                self.send(sock, data, dest)


def run_proxy(a) -> int:
    """Relay client <-> robot with impairments until SIGINT/SIGTERM or ``--duration``."""
    proxy = _Proxy(a)
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(1))
    print(f"proxy on {proxy.front.getsockname()[1]}", flush=True)
    proxy.serve(stop, time.time() + a.duration)
    with open(a.stats, "w", encoding="utf-8") as fh:
        json.dump(
            {"up": proxy.stats["up"], "down": proxy.stats["down"], "outage_window": proxy.window},
            fh,
        )
    return 0


# ------------------------------------------------------------------ the flood


def flood(port: int, count: int, seconds: float, seed: int) -> Counter:
    """Random datagrams at the robot's port, paced over ``seconds``; returns what was sent."""
    rng, sent = random.Random(seed), Counter()
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        t0 = time.time()
        for i in range(count):
            kind = rng.choice(("bytes", "header", "hello"))
            if kind == "bytes":
                data = rng.randbytes(rng.randrange(0, 1500))
            else:
                mtype, length = (
                    (1, 24) if kind == "hello" else (rng.randrange(256), rng.randrange(0, 1400))
                )
                head = b"POCP" + bytes([1, mtype]) + rng.randbytes(20) + length.to_bytes(2, "big")
                data = head + rng.randbytes(length + 32)
            try:
                sock.sendto(data, (LOOPBACK, port))
                sent[kind] += 1
            except OSError:
                sent["error"] += 1
            ahead = t0 + seconds * (i + 1) / count - time.time()
            if ahead > 0:
                time.sleep(ahead)
    return sent


# ------------------------------------------------------------------ one flight


def _command(script: str, module: str) -> list:
    exe = BIN / script
    return [str(exe)] if exe.exists() else [sys.executable, "-m", module]


def _started(proc, prefix: str, timeout: float = 30.0) -> int:
    """The port a child announces on its first line."""
    ready, _, _ = select.select([proc.stdout], [], [], timeout)
    line = proc.stdout.readline() if ready else ""
    if not line.startswith(prefix):
        proc.kill()
        raise SystemExit(f"udp_impairment: child did not start: {line!r}")
    return int(line.rsplit(":", 1)[-1].split()[-1])


def _stop(proc, timeout: float = 10.0) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def flight(
    name: str,
    scenario: Path,
    key: Path,
    tmp: Path,
    seed: int,
    outage: float = 0.0,
    flood_count: int = 0,
) -> dict:
    log, stats, out = tmp / f"{name}-robot.json", tmp / f"{name}-proxy.json", tmp / f"{name}.json"
    robot = subprocess.Popen(
        _command("pursuit-robot-sim", "pursuit_ocp.cli.robot_sim")
        + [
            "--listen",
            f"{LOOPBACK}:0",
            "--key-file",
            str(key),
            "--scenario",
            str(scenario),
            "--log",
            str(log),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        robot_port = _started(robot, "pursuit-robot-sim: listening")
        proxy = subprocess.Popen(
            [
                sys.executable,
                __file__,
                "--proxy",
                "--robot-port",
                str(robot_port),
                "--seed",
                str(seed),
                "--outage",
                str(outage),
                "--stats",
                str(stats),
            ],
            stdout=subprocess.PIPE,
            text=True,
        )
        try:
            proxy_port = _started(proxy, "proxy on")
            flooder, sent = None, Counter()
            if flood_count:

                def run_flood():
                    time.sleep(1.5)
                    sent.update(flood(robot_port, flood_count, 3.0, seed))

                flooder = threading.Thread(target=run_flood, daemon=True)
                flooder.start()
            wall = time.time()
            client = subprocess.run(
                _command("pursuit-solve", "pursuit_ocp")
                + [
                    str(scenario),
                    "--robot",
                    f"udp://{LOOPBACK}:{proxy_port}",
                    "--key-file",
                    str(key),
                    "--json",
                    str(out),
                ],
                capture_output=True,
                text=True,
                timeout=120,
            )
            wall = time.time() - wall
            if flooder is not None:
                flooder.join(10)
        finally:
            _stop(proxy)
    finally:
        _stop(robot)
    return {
        "name": name,
        "rc": client.returncode,
        "stdout": client.stdout,
        "stderr": client.stderr,
        "wall_s": wall,
        "flood_sent": dict(sent),
        "robot": json.loads(log.read_text()),
        "proxy": json.loads(stats.read_text()),
        "client": json.loads(out.read_text()) if out.exists() else None,
    }


# ------------------------------------------------------------------ judging


def judge(run: dict, scenario) -> dict:
    """Interception, margins and (outage) stop time from the robot's own log."""
    import numpy as np

    r = run["robot"]
    nan = float("nan")
    arr = {
        k: np.array([nan if v is None else v for v in r[k]])
        for k in ("t_wall", "t_mission", "x", "y", "v")
    }
    client = run["client"] or {}
    t_end = client.get("executed", {}).get("t", [nan])[-1] if client.get("executed") else nan
    ok = np.isfinite(arr["t_mission"]) & (arr["t_mission"] <= t_end + 1e-9)
    tm = arr["t_mission"][ok]
    p = np.column_stack([arr["x"][ok], arr["y"][ok]])
    res = {
        "outcome_client": client.get("outcome"),
        "rc": run["rc"],
        "wall_s": run["wall_s"],
        "t_end": t_end,
    }
    if tm.size:
        end = np.array([np.interp(t_end, tm, p[:, 0]), np.interp(t_end, tm, p[:, 1])])
        res["miss_true"] = float(np.hypot(*(end - scenario.target.motion.position(t_end))))
        res["intercepted_true"] = res["miss_true"] <= scenario.mission.intercept_radius
        res["msm_true"] = {
            o.name: float(np.min(np.hypot(*(p - o.motion.position(tm)).T)))
            for o in scenario.obstacles
        }
        res["margins_kept_true"] = all(
            res["msm_true"][o.name] >= o.margin for o in scenario.obstacles
        )
    m = client.get("metrics") or {}
    res["miss_client"], res["msm_client"] = m.get("final_miss"), m.get("msm")
    res["robot_rejects"] = {k: v for k, v in r["rejects"].items() if v}
    res["robot_accepted"] = r["accepted"]
    res["proxy"] = run["proxy"]
    res["link_line"] = next(
        (ln.strip() for ln in run["stdout"].splitlines() if ln.strip().startswith("link")), ""
    )
    window = run["proxy"].get("outage_window")
    if window:
        start, stop = window
        dark = (arr["t_wall"] >= start) & (arr["t_wall"] < stop)
        rest = arr["t_wall"][dark & (np.abs(arr["v"]) <= 0.05)]
        res["v_at_outage_start"] = float(np.interp(start, arr["t_wall"], arr["v"]))
        res["stopped_after_s"] = float(rest[0] - start) if rest.size else None
        after = arr["t_wall"] >= stop
        res["v_max_after_outage"] = float(np.max(arr["v"][after])) if after.any() else 0.0
        res["resumed"] = any("(resumed)" in e["text"] for e in r["events"])
    if run["flood_sent"]:
        res["flood_sent"] = sum(run["flood_sent"].values())
    return res


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "ex2a-transverse.yaml"))
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--json", help="write the judged numbers here")
    ap.add_argument("--proxy", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--robot-port", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--stats", help=argparse.SUPPRESS)
    ap.add_argument("--loss", type=float, default=0.20, help=argparse.SUPPRESS)
    ap.add_argument("--dup", type=float, default=0.05, help=argparse.SUPPRESS)
    ap.add_argument("--reorder", type=float, default=0.10, help=argparse.SUPPRESS)
    ap.add_argument("--corrupt", type=float, default=0.01, help=argparse.SUPPRESS)
    ap.add_argument("--replay", type=float, default=0.02, help=argparse.SUPPRESS)
    ap.add_argument("--outage", type=float, default=0.0, help=argparse.SUPPRESS)
    ap.add_argument("--outage-at", type=float, default=1.0, help=argparse.SUPPRESS)
    ap.add_argument("--duration", type=float, default=90.0, help=argparse.SUPPRESS)
    ap.add_argument("--max-datagrams", type=int, default=200_000, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.proxy:
        return run_proxy(a)

    import yaml

    from pursuit_ocp.scenario.loader import load_scenario

    with tempfile.TemporaryDirectory() as td:
        tmp = Path(td)
        key = tmp / "robot.key"
        key.write_bytes(os.urandom(32))
        data = yaml.safe_load(Path(a.scenario).read_text())
        data.setdefault("controller", {})["mode"] = "shrinking"
        scenario_file = tmp / "scenario.yaml"
        scenario_file.write_text(yaml.safe_dump(data))
        scenario = load_scenario(scenario_file)
        runs = [
            flight("impaired", scenario_file, key, tmp, a.seed),
            flight("outage", scenario_file, key, tmp, a.seed + 1, outage=2.5),
            flight("flood", scenario_file, key, tmp, a.seed + 2, flood_count=20_000),
        ]
        results = {r["name"]: judge(r, scenario) for r in runs}
    checks = {}
    for name, res in results.items():
        if name != "outage":  # a 2.5 s outage in a 5 s mission may cost the interception
            checks[f"{name}: intercepted (robot log)"] = bool(res.get("intercepted_true"))
        checks[f"{name}: margins kept (robot log)"] = bool(res.get("margins_kept_true"))
    o = results["outage"]
    checks["outage: at rest within 1.5 s"] = (
        o.get("stopped_after_s") is not None and o["stopped_after_s"] <= 1.5
    )
    checks["outage: moving again after it, mission flown on"] = (
        bool(o.get("resumed"))
        and o.get("v_max_after_outage", 0) > 0.3
        and o["t_end"] >= 0.8 * scenario.mission.t_int
    )
    f = results["flood"]
    checks["flood: every flood datagram rejected, mission undisturbed"] = sum(
        f["robot_rejects"].values()
    ) >= f.get("flood_sent", 0) and bool(f.get("intercepted_true"))
    for name, res in results.items():
        print(
            f"{name:9s} client {res['outcome_client']} (rc {res['rc']}, {res['wall_s']:.1f} s) "
            f"t_end {res['t_end']:.2f} s | robot log: miss {res.get('miss_true', math.nan):.3f}"
            f" m, msm {res.get('msm_true')} | client: miss {res['miss_client']}, msm "
            f"{res['msm_client']}"
        )
        print(f"          {res['link_line']}")
        print(f"          robot rejected {res['robot_rejects']}; accepted {res['robot_accepted']}")
        print(f"          proxy up {dict(res['proxy']['up'])}")
        print(f"          proxy down {dict(res['proxy']['down'])}")
    print(
        f"outage    v at start {o.get('v_at_outage_start', math.nan):.2f} m/s, at rest after "
        f"{o.get('stopped_after_s')} s, v max after {o.get('v_max_after_outage'):.2f} m/s"
    )
    print(
        f"flood     {f.get('flood_sent')} datagrams sent at the robot; it rejected "
        f"{sum(f['robot_rejects'].values())} in all (flood and link impairments)"
    )
    for text, passed in checks.items():
        print(f"  [{'PASS' if passed else 'FAIL'}] {text}")
    if a.json:
        Path(a.json).write_text(
            json.dumps({"results": results, "checks": checks}, indent=1, default=str)
        )
    return 0 if all(checks.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
