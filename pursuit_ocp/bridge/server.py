"""Robot side of the UDP bridge: the simulated unicycle as a real-time server.

:class:`RobotServer` runs a :class:`~pursuit_ocp.mission.plant.SimulatedUnicycle` in
real time (one step of ``robot.sim_step`` per tick, 50 Hz by default) behind
a :class:`~pursuit_ocp.bridge.protocol.RobotEndpoint`. It tracks the received PLAN
samples with the :class:`~pursuit_ocp.mission.robot.PIDTracker` (the paper's
"server", Sec. 4.2) and reports FEEDBACK every 40 ms to the address of the
last accepted datagram. Its watchdog runs on the monotonic clock: with no
valid plan for ``watchdog_timeout`` s, or once the plan runs out, it ramps
the speed down at ``stop_deceleration`` (turn rate 0) and stays at rest
until a fresh valid plan arrives.

Mission time on the robot: a plan's sample times are the client's mission
clock; the robot maps them onto its own monotonic clock by the smallest
``receive time - t_base`` seen in the session (the least-delayed datagram),
starting afresh with the first plan of each session.

The socket-free core (:meth:`RobotServer.handle`, :meth:`RobotServer.step`,
:meth:`RobotServer.feedback`) is what tests drive; :meth:`RobotServer.serve`
puts it on a UDP socket. Units: s, m, rad, m/s.
"""

from __future__ import annotations

import math
import select
import socket
import time
from dataclasses import dataclass
from typing import Callable, Optional, cast

import numpy as np

from ..scenario.config import RobotConfig
from ..scenario.motion import Static
from ..model.solution import FloatArray
from .messages import REASONS, Feedback, Mode, MsgType, Plan
from .protocol import RobotEndpoint
from ..mission.plant import BrakingUnicycle
from ..mission.robot import PIDTracker

__all__ = ["RobotServer", "RobotLog", "FEEDBACK_PERIOD", "SESSION_IDLE"]

#: Period of FEEDBACK datagrams, s.
FEEDBACK_PERIOD = 0.04
#: No FEEDBACK once the client has been silent this long, s.
SESSION_IDLE = 5.0
_REST = 1e-3  # m/s: at rest


@dataclass(frozen=True)
class RobotLog:
    """What the robot really did, one row per tick.

    Attributes
    ----------
    t_wall : ndarray
        Unix time of the tick, s.
    t_mission : ndarray
        The robot's estimate of the client's mission time, s (NaN before a plan).
    x, y, theta, v : ndarray
        True state: m, m, rad, m/s.
    mode : ndarray of int
        :class:`~pursuit_ocp.bridge.messages.Mode` values.
    rejects, accepted : dict
        Dropped datagrams by reason; accepted ones by message type.
    events : tuple of dict
        ``{'t_wall', 't_mission', 'text'}``: sessions, watchdog trips, resumptions.
    """

    t_wall: np.ndarray
    t_mission: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    v: np.ndarray
    mode: np.ndarray
    rejects: dict
    accepted: dict
    events: tuple

    def to_dict(self) -> dict:
        """JSON-ready (NaN becomes null)."""

        def arr(a):
            return [float(v) if math.isfinite(v) else None for v in np.asarray(a, float)]

        return {
            "t_wall": arr(self.t_wall),
            "t_mission": arr(self.t_mission),
            "x": arr(self.x),
            "y": arr(self.y),
            "theta": arr(self.theta),
            "v": arr(self.v),
            "mode": [int(m) for m in self.mode],
            "rejects": dict(self.rejects),
            "accepted": dict(self.accepted),
            "events": list(self.events),
        }


class RobotServer:
    """A simulated robot behind the authenticated UDP link.

    Parameters
    ----------
    key : bytes
        The 32-byte pre-shared key.
    config : RobotConfig, optional
        Plant, PID, watchdog and braking settings (default ``RobotConfig()``).
    start : (float, float), optional
        Initial position, m.
    heading : float, optional
        Initial heading, rad.
    clock, wall_clock : callable, optional
        Monotonic and Unix clocks, s (``time.monotonic``, ``time.time``).
    max_log : int, optional
        Most ticks kept in the log.
    """

    def __init__(
        self,
        key: bytes,
        *,
        config: Optional[RobotConfig] = None,
        start=(0.0, 0.0),
        heading: float = 0.0,
        clock: Callable[[], float] = time.monotonic,
        wall_clock: Callable[[], float] = time.time,
        max_log: int = 1_000_000,
    ):
        self.config = cfg = config if config is not None else RobotConfig()
        self.endpoint = RobotEndpoint(key)
        self.clock, self.wall_clock = clock, wall_clock
        self._wall_offset = wall_clock() - clock()
        self.plant = BrakingUnicycle(start, heading, cfg, Static(start=(0.0, 0.0)))
        self.plant.brake_deceleration = cfg.stop_deceleration
        self.pid = PIDTracker(cfg.pid, cfg.max_speed, cfg.max_turn_rate)
        self.mode = Mode.IDLE
        self.plan: Optional[Plan] = None  # protocol.Plan being tracked
        self._theta_unwrapped: Optional[FloatArray] = None
        self._offset = math.inf  # robot monotonic - client mission time, s
        self._new_clock = True  # the next plan sets the offset afresh
        self._last_plan = -math.inf  # monotonic time of the last accepted plan
        self._last_rx = -math.inf
        self._peer = None
        self._omega = self._e_along = self._e_lat = 0.0
        self.expired_plans = 0  # authentic plans that ended before arriving
        self._max_log = int(max_log)
        self._rows: list = []
        self._events: list = []
        self.sock: Optional[socket.socket] = None

    # -- socket-free core -------------------------------------------------------
    def mission_time(self, now: float) -> float:
        """The client's mission time at monotonic ``now``, s (NaN before any plan)."""
        return now - self._offset if math.isfinite(self._offset) else math.nan

    def _event(self, now: float, text: str) -> None:
        self._events.append(
            {
                "t_wall": now + self._wall_offset,
                "t_mission": _json_float(self.mission_time(now)),
                "text": text,
            }
        )

    def handle(self, data: bytes, addr, now: float, wall: float) -> list:
        """Process one datagram; returns the replies ``[(bytes, addr), ...]``."""
        rx = self.endpoint.open(data, now, wall)
        if rx is None:
            return []
        self._peer, self._last_rx = addr, now
        if rx.type == MsgType.HELLO:
            self._new_clock = True  # a new session may bring a new mission clock
            self._event(now, f"session {rx.session:#010x} from {addr}")
            return [(self.endpoint.ack(now), addr)]
        if rx.type == MsgType.STOP:
            if self.mode == Mode.TRACKING:
                self._event(now, "STOP received: ramping to rest")
                self.mode = Mode.STOPPING
            self.plan = None
            return []
        plan = cast(Plan, rx.message)  # a RobotEndpoint accepts only HELLO, PLAN, STOP
        offset = now - plan.t_base
        self._offset = offset if self._new_clock else min(self._offset, offset)
        self._new_clock = False
        if plan.samples[-1, 0] <= self.mission_time(now):
            self.expired_plans += 1
            return []
        if self.mode != Mode.TRACKING:
            self.pid.reset()
            self._event(
                now,
                f"tracking plan {plan.plan_id}" + ("" if self.mode == Mode.IDLE else " (resumed)"),
            )
        self.plan, self._last_plan, self.mode = plan, now, Mode.TRACKING
        self._theta_unwrapped = np.unwrap(plan.samples[:, 3])
        return []

    def _reference(self, tm: float) -> dict:
        assert self.plan is not None and self._theta_unwrapped is not None  # TRACKING
        s = self.plan.samples
        return {
            "x": np.interp(tm, s[:, 0], s[:, 1]),
            "y": np.interp(tm, s[:, 0], s[:, 2]),
            "theta": np.interp(tm, s[:, 0], self._theta_unwrapped),
            "v": np.interp(tm, s[:, 0], s[:, 4]),
        }

    def step(self, now: float, dt: float) -> None:
        """One control tick at monotonic ``now``: watchdog, command, plant step of ``dt`` s."""
        cfg, plant = self.config, self.plant
        tm = self.mission_time(now)
        if self.mode == Mode.TRACKING:
            assert self.plan is not None  # handle() sets it with TRACKING, STOP clears both
            if now - self._last_plan > cfg.watchdog_timeout:
                self._event(
                    now, f"watchdog: no valid plan for {cfg.watchdog_timeout:g} s, stopping"
                )
                self.mode = Mode.STOPPING
            elif not tm <= self.plan.samples[-1, 0]:
                self._event(now, "plan ran out, stopping")
                self.mode = Mode.STOPPING
        v_now = float(plant.true_state()[3])
        if self.mode == Mode.TRACKING:
            ref = self._reference(tm)
            x, y, th = plant.pose()
            dx, dy, thr = ref["x"] - x, ref["y"] - y, float(ref["theta"])
            self._e_along = math.cos(thr) * dx + math.sin(thr) * dy
            self._e_lat = -math.sin(thr) * dx + math.cos(thr) * dy
            v, w = self.pid(plant.pose(), ref, dt)
            assert self.plan is not None  # TRACKING (see above)
            v = min(v, self.plan.v_cap)
            plant.braking = False
        else:
            v, w = max(0.0, v_now - cfg.stop_deceleration * dt), 0.0
            plant.braking = True
            if self.mode == Mode.STOPPING and v_now <= _REST:
                self._event(now, "at rest")
                self.mode = Mode.STOPPED
        _, self._omega = plant.command(v, w)
        plant.advance(dt)
        plant.measurements()  # the plant's own camera is not used: discard
        if len(self._rows) < self._max_log:
            x, y, th, v = plant.true_state()
            self._rows.append((now + self._wall_offset, tm, x, y, th, v, int(self.mode)))

    def feedback(self, now: float) -> Optional[tuple]:
        """The FEEDBACK datagram and its address, or None (no session, client silent)."""
        ep = self.endpoint
        if not ep.session or self._peer is None or now - self._last_rx > SESSION_IDLE:
            return None
        x, y, th = self.plant.pose()
        tm = self.mission_time(now)
        fb = Feedback(
            t=tm if math.isfinite(tm) else -1.0,
            x=float(x),
            y=float(y),
            theta=float(th),
            v=float(self.plant.true_state()[3]),
            omega=self._omega,
            e_along=self._e_along,
            e_lat=self._e_lat,
            echo_time=ep.peer_send_time,
            echo_delay=now - ep.peer_recv_time,
            plan_id=self.plan.plan_id if self.plan is not None else 0,
            mode=int(self.mode),
            n_received=ep.session_received,
            rejects=tuple(ep.rejects[r] for r in REASONS),
        )
        return ep.seal(fb, now), self._peer

    def log(self) -> RobotLog:
        """Everything logged so far."""
        rows = np.array(self._rows, dtype=float).reshape(-1, 7)
        return RobotLog(
            t_wall=rows[:, 0],
            t_mission=rows[:, 1],
            x=rows[:, 2],
            y=rows[:, 3],
            theta=rows[:, 4],
            v=rows[:, 5],
            mode=rows[:, 6].astype(int),
            rejects={r: self.endpoint.rejects[r] for r in REASONS},
            accepted=dict(self.endpoint.accepted) | {"expired_plans": self.expired_plans},
            events=tuple(self._events),
        )

    # -- on a socket ------------------------------------------------------------
    def bind(self, host: str = "127.0.0.1", port: int = 0) -> tuple:
        """Open and bind the UDP socket; returns the bound ``(host, port)``."""
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((host, int(port)))
        self.sock.setblocking(False)
        return self.sock.getsockname()

    def _send(self, data: bytes, addr) -> None:
        assert self.sock is not None, "bind() first"
        try:
            self.sock.sendto(data, addr)
        except OSError:
            pass  # an unreachable peer must not stop the robot

    def serve(self, should_stop: Callable[[], bool], budget: int = 512) -> None:
        """Run in real time until ``should_stop()`` is true (checked at least every tick).

        At most ``budget`` datagrams are read between two looks at the clock, so
        a flood cannot starve the control loop.
        """
        assert self.sock is not None, "bind() first"
        dt = self.config.sim_step
        next_tick = next_fb = self.clock()
        while not should_stop():
            now = self.clock()
            if now < next_tick:
                select.select([self.sock], [], [], next_tick - now)
            for _ in range(budget):
                try:
                    data, addr = self.sock.recvfrom(4096)
                except (BlockingIOError, InterruptedError):
                    break
                except OSError:
                    continue  # e.g. ICMP port unreachable from a gone peer
                for reply, to in self.handle(data, addr, self.clock(), self.wall_clock()):
                    self._send(reply, to)
            now = self.clock()
            for _ in range(10):  # catch up at most 0.2 s, then resynchronise
                if next_tick > now:
                    break
                self.step(next_tick, dt)
                next_tick += dt
            next_tick = max(next_tick, now - dt)
            if now >= next_fb:
                out = self.feedback(now)
                if out is not None:
                    self._send(*out)
                next_fb = max(next_fb + FEEDBACK_PERIOD, now)

    def close(self) -> None:
        """Close the socket."""
        if self.sock is not None:
            self.sock.close()
            self.sock = None


def _json_float(x: float):
    return float(x) if math.isfinite(x) else None
