"""The client's robot: a robot server reached over UDP, behind the Robot interface.

:class:`UdpRobot` is a :class:`~pursuit_ocp.mission.robot.Robot` whose pose comes
from the FEEDBACK of a robot server (``pursuit-robot-sim``, or a real robot
speaking :mod:`pursuit_ocp.bridge.protocol`), so the shrinking-horizon loop of
:mod:`pursuit_ocp.mission.loop` flies it unchanged, in real time:

* ``time`` is the mission clock: 0 when the first plan is handed over, then
  the monotonic clock; :meth:`UdpRobot.advance` services the link until wall
  time has caught up (it never runs ahead of it).
* every adopted plan goes to the robot (:meth:`UdpRobot.follow`); the current
  one is resent every ``robot.resend_period`` s (fresh sequence numbers), each
  datagram carrying the next ``robot.plan_window`` s of reference samples, so
  the robot rides through lost datagrams. Tracking happens on the robot.
* with no valid FEEDBACK for ``robot.link_timeout`` s (the paper's 1.2 s)
  the link is reset: a new handshake every 0.25 s until one is answered, while
  planning carries on from the best estimate -- the last feedback moved
  along the plan the robot is following until its watchdog would have
  tripped, then along a braking ramp (:func:`~pursuit_ocp.bridge.tracking.dead_reckon`;
  the PLAN pieces: :func:`~pursuit_ocp.bridge.tracking.plan_piece`).
* target and obstacles are measured here, by the overhead camera
  :class:`~pursuit_ocp.mission.camera.SimulatedCamera` of the scenario (as
  :class:`~pursuit_ocp.mission.plant.SimulatedUnicycle` has: period
  ``controller.sample_period``, noise ``robot.camera_std``, latency
  ``robot.camera_latency``, seed ``robot.seed``).

Nothing here prints; progress goes to a callback. Units: s, m, rad, m/s.
"""

from __future__ import annotations

import bisect
import ipaddress
import math
import select
import socket
import time
from collections import deque
from dataclasses import dataclass
from typing import Callable, Optional, cast

import numpy as np

from ..errors import LinkError
from ..mission.camera import SimulatedCamera
from ..mission.robot import Robot
from ..model.solution import Trajectory
from ..scenario import registry
from ..scenario.config import Scenario
from .messages import REASONS, Feedback, Mode, MsgType, Plan, Stop
from .protocol import ClientEndpoint
from .tracking import SAMPLE_SPACING, dead_reckon, plan_piece

__all__ = ["UdpRobot", "LinkStatus", "plan_piece", "HELLO_RETRY", "SAMPLE_SPACING"]

#: Handshake retry period while the link is down, s.
HELLO_RETRY = 0.25
registry.register("robot.kind", ("udp",))  # UdpRobot


@dataclass(frozen=True)
class LinkStatus:
    """How the link is doing.

    Attributes
    ----------
    t : float
        Mission time, s.
    distance : float
        Estimated pursuer position to the latest measured target position, m.
    loss_up, loss_down : float
        Fraction of client datagrams of this session the robot did not accept,
        and of FEEDBACK missing over the last 100 (NaN until known).
    rtt : float
        Median round-trip time over the latest 25 FEEDBACK, s (NaN until known).
    feedback_age : float
        Since the latest valid FEEDBACK, s.
    robot_mode : str
        :class:`~pursuit_ocp.bridge.messages.Mode` name reported by the robot.
    sessions : int
        Handshakes completed.
    rejects, robot_rejects : dict
        Datagrams dropped here, and by the robot (its latest report), by reason.
    """

    t: float
    distance: float
    loss_up: float
    loss_down: float
    rtt: float
    feedback_age: float
    robot_mode: str
    sessions: int
    rejects: dict
    robot_rejects: dict


class UdpRobot(Robot):
    """A robot server reached over UDP, driven through the Robot interface.

    Parameters
    ----------
    scenario : Scenario
        Gives the limits, the link settings (``robot`` section), the camera
        and the ground truth it measures.
    address : (str, int)
        The robot server's host and port.
    key : bytes
        The 32-byte pre-shared key.
    progress : callable, optional
        ``progress(LinkStatus)``, called every ``progress_period`` s of flight.
    progress_period : float, optional
        s.
    clock, wall_clock : callable, optional
        Monotonic and Unix clocks, s.
    """

    tracks_plans = True  # commands are recorded only: corrections go as plans

    def __init__(
        self,
        scenario: Scenario,
        address,
        key: bytes,
        *,
        progress: Optional[Callable[[LinkStatus], None]] = None,
        progress_period: float = 1.0,
        clock: Callable[[], float] = time.monotonic,
        wall_clock: Callable[[], float] = time.time,
    ):
        self.scenario, self.cfg = scenario, scenario.robot
        self.max_speed, self.max_turn_rate = self.cfg.max_speed, self.cfg.max_turn_rate
        self.endpoint = ClientEndpoint(key)
        self.clock, self.wall_clock = clock, wall_clock
        self._progress, self._progress_period = progress, float(progress_period)
        host, port = address
        try:
            ip = socket.gethostbyname(host)
        except OSError as exc:
            raise LinkError(f"cannot resolve robot host {host!r}: {exc}") from None
        self.address = (ip, int(port))
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1" if ipaddress.ip_address(ip).is_loopback else "0.0.0.0", 0))
        self.sock.setblocking(False)
        self._camera = SimulatedCamera.from_scenario(scenario)
        self._epoch: Optional[float] = None  # monotonic time of mission t = 0
        self._t = 0.0
        self._cmd = (0.0, 0.0)
        self._fb: Optional[Feedback] = None
        self._fb_mono = self._last_valid = -math.inf
        self._fb_seqs: deque = deque(maxlen=100)
        self._sent: list = []  # send times of this session's datagrams
        self._rtts: deque = deque(maxlen=25)  # round-trip times, s
        self._plans: dict[int, tuple[Trajectory, float]] = {}  # plan id -> (reference, v_cap)
        self._plan_id = 0
        self._next_resend = math.inf
        self._last_hello = -math.inf
        self._relinking = False
        self._next_progress = -math.inf
        self.sessions = 0
        self.events: list = []

    # -- link ---------------------------------------------------------------------
    def _note(self, text: str) -> None:
        self.events.append(f"t={self._t:7.3f} link: {text}")

    def _send(self, data: bytes, mono: float, counted: bool = True) -> None:
        try:
            self.sock.sendto(data, self.address)
        except OSError:
            return  # the next resend will try again
        if counted:
            self._sent.append(mono)

    def _service(self, budget: int = 256) -> None:
        """Read what has arrived (at most ``budget`` datagrams)."""
        for _ in range(budget):
            try:
                data, _ = self.sock.recvfrom(4096)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                continue  # ICMP unreachable while the robot is down
            mono = self.clock()
            rx = self.endpoint.open(data, mono)
            if rx is None:
                continue
            self._last_valid = mono
            if rx.type == MsgType.HELLO_ACK:
                self.sessions += 1
                self._sent, self._relinking = [], False
                self._fb_seqs.clear()
                self._note(f"session {rx.session:#010x} established")
                self._next_resend = mono  # the current plan goes out at once
            else:
                fb = cast(Feedback, rx.message)  # a ClientEndpoint accepts HELLO_ACK, FEEDBACK
                self._fb, self._fb_mono = fb, mono
                self._fb_seqs.append(rx.seq)
                if fb.echo_time > 0:
                    self._rtts.append(max(0.0, mono - fb.echo_time - fb.echo_delay))

    def _tick(self, mono: float) -> None:
        """Handshake when needed; resend the current plan when due."""
        ep = self.endpoint
        if ep.session and not self._relinking and mono - self._last_valid > self.cfg.link_timeout:
            self._relinking = True  # until a HELLO_ACK comes back
            self._note(f"no valid feedback for {self.cfg.link_timeout:g} s: re-handshaking")
        if (not ep.session or self._relinking) and mono - self._last_hello >= HELLO_RETRY:
            self._send(ep.hello(mono, self.wall_clock()), mono, counted=False)
            self._last_hello = mono
        if ep.session and self._plan_id in self._plans and mono >= self._next_resend:
            self._next_resend = max(self._next_resend + self.cfg.resend_period, mono)
            try:
                data = ep.seal(self._piece(mono), mono)
            except ValueError as exc:  # a plan the protocol cannot carry
                self._note(f"plan {self._plan_id} not sent: {exc}")
                return
            self._send(data, mono)

    def _piece(self, mono: float) -> Plan:
        """The current plan from just before now to ``plan_window`` s ahead."""
        ref, v_cap = self._plans[self._plan_id]
        return plan_piece(
            self._plan_id,
            ref,
            v_cap,
            self._mission(mono),
            window=self.cfg.plan_window,
            max_speed=self.max_speed,
        )

    def _mission(self, mono: float) -> float:
        return mono - self._epoch if self._epoch is not None else self._t

    def _poll(self, until: float) -> None:
        """Service the link until the monotonic time ``until``."""
        while True:
            mono = self.clock()
            self._service()
            self._tick(mono)
            if mono >= until:
                return
            wait = min(until - mono, HELLO_RETRY)
            if self.endpoint.session and self._plan_id in self._plans:
                wait = min(wait, self._next_resend - mono)
            select.select([self.sock], [], [], max(wait, 0.0))

    def connect(self, timeout: float = 5.0) -> None:
        """Handshake and wait for the first FEEDBACK (the start pose).

        Raises
        ------
        LinkError
            Nothing valid came back within ``timeout`` s.
        """
        deadline = self.clock() + timeout
        while self.clock() < deadline:
            self._poll(min(self.clock() + 0.05, deadline))
            if self.endpoint.session and self._fb is not None:
                return
        host, port = self.address
        raise LinkError(
            f"no valid answer from the robot at udp://{host}:{port} within "
            f"{timeout:g} s (is pursuit-robot-sim running there, with the same "
            f"key file?)"
        )

    def follow(self, reference: Trajectory, v_cap: float) -> None:
        """Hand a new plan to the robot (sent now, then resent); the first starts the clock.

        Parameters
        ----------
        reference : Trajectory
            The reference to track, in mission time.
        v_cap : float
            Its speed limit (velocity barrier), m/s.
        """
        if self._epoch is None:
            self._epoch = self.clock() - self._t
        self._plan_id += 1
        self._plans[self._plan_id] = (reference, float(v_cap))
        for old in [k for k in self._plans if k < self._plan_id - 8]:
            del self._plans[old]
        self._next_resend = self.clock()
        self._tick(self.clock())

    def stop(self, repeats: int = 5) -> None:
        """Ask the robot to ramp to a stop (a few STOP datagrams, 30 ms apart; should all
        be lost, the robot's watchdog stops it)."""
        self._plans.clear()
        for _ in range(repeats):
            if self.endpoint.session:
                self._send(self.endpoint.seal(Stop(), self.clock()), self.clock())
            self._poll(self.clock() + 0.03)

    def close(self) -> None:
        """Close the socket."""
        self.sock.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def status(self) -> LinkStatus:
        """The link as it stands now."""
        mono, fb = self.clock(), self._fb
        loss_up = loss_down = math.nan
        if fb is not None and self._sent:
            sent = 1 + bisect.bisect_right(self._sent, fb.echo_time)  # + the HELLO
            loss_up = min(max(1.0 - fb.n_received / sent, 0.0), 1.0)
        if len(self._fb_seqs) >= 2:
            loss_down = 1.0 - len(self._fb_seqs) / (self._fb_seqs[-1] - self._fb_seqs[0] + 1)
        target = self._camera.last_target
        dist = float(np.hypot(*(self.pose()[:2] - target))) if target is not None else math.nan
        return LinkStatus(
            t=self._t,
            distance=dist,
            loss_up=loss_up,
            loss_down=loss_down,
            rtt=float(np.median(self._rtts)) if self._rtts else math.nan,
            feedback_age=mono - self._fb_mono,
            robot_mode=Mode(fb.mode).name if fb is not None else "unknown",
            sessions=self.sessions,
            rejects={r: self.endpoint.rejects[r] for r in REASONS},
            robot_rejects=dict(zip(REASONS, fb.rejects)) if fb is not None else {},
        )

    # -- state estimate ------------------------------------------------------------
    def _estimate(self, t: float) -> np.ndarray:
        """``(x, y, theta, v)`` at mission time ``t`` from the latest FEEDBACK (see module)."""
        fb = self._fb
        if fb is None:
            sc = self.scenario.pursuer
            return np.array([*sc.start, sc.heading, 0.0])
        return dead_reckon(fb, t, self._plans, self._epoch, self.cfg)

    # -- Robot interface -------------------------------------------------------------
    @property
    def time(self) -> float:
        return self._t

    def pose(self) -> np.ndarray:
        return self._estimate(self._t)[:3]

    def true_state(self) -> np.ndarray:
        """The best estimate (the robot's own pose report, brought up to now)."""
        return self._estimate(self._t)

    def command(self, v: float, omega: float) -> tuple[float, float]:
        """Recorded only: the robot tracks the plan itself (see :meth:`follow`)."""
        self._cmd = self.saturate(v, omega)
        return self._cmd

    def advance(self, dt: float) -> None:
        """Service the link until the mission clock has moved on by ``dt`` s of wall time."""
        if self._epoch is None:
            self._epoch = self.clock() - self._t
        if dt > 0:
            self._poll(self._epoch + self._t + dt)
        self._t = max(self._t, self._mission(self.clock()))
        if self._progress is not None and self.clock() >= self._next_progress:
            self._next_progress = self.clock() + self._progress_period
            self._progress(self.status())

    def measurements(self) -> list:
        return self._camera.take(self._t)
