"""Every shipped closed-loop scenario flown over ROS 2 against the in-process simulation.

Usage: ``python benchmarks/ros_comparison.py [--json OUT.json]`` (needs the ``ros`` extra)

For each ``scenarios/*.yaml`` with ``controller: {mode: shrinking}``:

* in process: :func:`pursuit_ocp.run_mission` on the simulated unicycle (``robot.kind``
  set to ``unicycle``);
* over ROS 2: ``pursuit-robot-sim --ros --scenario S`` and ``pursuit-solve S --robot
  ros:/NS`` as two processes, on a ROS_DOMAIN_ID of their own with localhost-only
  discovery; the outcome and RMSTE are judged on the robot's own log against the ground
  truth (:func:`pursuit_ocp.ros.judge_log`), and the planner's own outcome is reported too.

The two runs share the plant, camera and seed but not the timing (replans happen in real
time over ROS), so the trajectories differ a little: the note is the RMSTE difference.
Exit 0 when every scenario ends with the same outcome both ways, 1 otherwise.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

from pursuit_ocp import load_scenario, run_mission
from pursuit_ocp.ros import cmd_timing, judge_log

ROOT = Path(__file__).resolve().parents[1]
SOLVE = "from pursuit_ocp.cli.solve import entry_point; entry_point()"
SIM = "from pursuit_ocp.cli.robot_sim import entry_point; entry_point()"


def closed_loop_scenarios() -> list[Path]:
    """The shipped scenarios flown closed loop."""
    return [p for p in sorted((ROOT / "scenarios").glob("*.yaml")) if load_scenario(p).closed_loop]


def in_process(path: Path) -> dict:
    """Outcome and RMSTE of the in-process mission (m)."""
    sc = load_scenario(path)
    sc = dataclasses.replace(sc, robot=dataclasses.replace(sc.robot, kind="unicycle"))
    m = run_mission(sc)
    return {"outcome": m.outcome, "rmste": m.metrics.rmste, "final_miss": m.metrics.final_miss}


def over_ros(path: Path, domain: int, workdir: Path) -> dict:
    """Outcome and RMSTE judged on the robot's log, the planner's outcome, cmd_vel timing."""
    env = dict(
        os.environ,
        ROS_DOMAIN_ID=str(domain),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        PYTHONUNBUFFERED="1",
    )
    ns, log, out = f"/bench_{domain}", workdir / f"{path.stem}.log.json", workdir / "r.json"
    sim = planner = None
    try:
        sim = subprocess.Popen(
            [
                sys.executable,
                "-c",
                SIM,
                "--ros",
                "--namespace",
                ns,
                "--scenario",
                str(path),
                "--log",
                str(log),
            ],
            env=env,
            stdout=subprocess.PIPE,
            text=True,
        )
        sim.stdout.readline()  # up
        planner = subprocess.run(
            [sys.executable, "-c", SOLVE, str(path), "--robot", f"ros:{ns}", "--json", str(out)],
            env=env,
            capture_output=True,
            text=True,
            timeout=180,
        )
        sim.send_signal(signal.SIGINT)
        sim.wait(timeout=30)
    finally:
        for p in (sim,):
            if p is not None and p.poll() is None:
                p.kill()
                p.wait()
    if planner.returncode not in (0, 1, 3):
        raise SystemExit(
            f"{path.name}: pursuit-solve exited {planner.returncode}: {planner.stderr.strip()}"
        )
    robot = json.loads(log.read_text())
    sc = load_scenario(path)
    _, metrics, outcome = judge_log(sc, robot)
    rate, gap = cmd_timing(robot, sc.mission.t_int)
    return {
        "outcome": outcome,
        "rmste": metrics.rmste,
        "final_miss": metrics.final_miss,
        "planner_outcome": json.loads(out.read_text())["outcome"],
        "cmd_rate_hz": rate,
        "cmd_max_gap_s": gap,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", metavar="OUT.json", help="write the table here")
    args = ap.parse_args()
    rows, same = [], True
    with tempfile.TemporaryDirectory() as tmp:
        for k, path in enumerate(closed_loop_scenarios()):
            a = in_process(path)
            b = over_ros(path, 30 + (os.getpid() + k) % 60, Path(tmp))
            ok = a["outcome"] == b["outcome"] == b["planner_outcome"]
            same &= ok
            rows.append({"scenario": path.stem, "in_process": a, "ros": b, "same": ok})
            print(
                f"{path.stem:24s} in-process {a['outcome']:8s} RMSTE {a['rmste']:.3f} m | "
                f"ROS {b['outcome']:8s} (planner: {b['planner_outcome']}) RMSTE "
                f"{b['rmste']:.3f} m | dRMSTE {b['rmste'] - a['rmste']:+.3f} m | cmd_vel "
                f"{b['cmd_rate_hz']:.1f} Hz, max gap {b['cmd_max_gap_s'] * 1e3:.0f} ms",
                flush=True,
            )
    print("same outcome everywhere" if same else "OUTCOMES DIFFER")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
