"""Reactive baselines as planners: a law, forward-simulated over the horizon.

A reactive law maps the current situation -- where the pursuer is, where the
(predicted) target and obstacles are and how they move, how much time is left
-- to a desired velocity vector ``u`` (m/s). :class:`ReactivePlanner` turns any
such law into a :data:`~pursuit_ocp.planning.plan.Planner`: given the
:class:`~pursuit_ocp.model.problem.ProblemData` of one replan it simulates the
unicycle ``p' = v (cos theta, sin theta)`` under the law on a fine grid of
``[t0, T_int]`` (step ``h`` <= :attr:`ReactivePlanner.step`, 0.05 s), with the controls
held on each step, against the *predicted* target and obstacle trajectories of
that replan, and returns the result as a plan. The shrinking-horizon loop then
tracks it with the same robot and PID as the log-barrier plan, and re-runs
the law from the robot's pose at the next replan.

Two shared layers sit between the law and the step (both reported in
:class:`ReactiveDiagnostics`, the ``diagnostics`` of the :class:`ReactivePlan`):

* **Safety guard.** If the step would end closer than ``d_i + guard_buffer`` (5 cm)
  to a predicted obstacle, the heading nearest to the law's that does not is
  taken (5 deg candidates, then half speed, then a stop, then full speed); the
  loop rejects plans that enter a margin, so a law without it would fall back
  on old plans rather than show its own behaviour.
* **Terminal homing.** The loop needs every plan to end at the predicted
  target end ``e = q(T_int)`` at ``T_int`` (the fixed-time interception of
  eq. (2)). Once the law's next step would leave a required speed
  ``|e - p| / t_go >= homing_ratio * v_max`` (or at the last step), the plan
  switches to ``u = (e - p) / t_go`` for the rest of the horizon: a straight
  line at constant speed below ``v_max`` that lands on ``e`` exactly.

Speeds are clipped to ``SIGMA_MAX v_max`` (the barrier of eq. (4);
:data:`~pursuit_ocp.solvers.base.SIGMA_MAX`).

:class:`Situation`, :func:`collision_cones` and :func:`nearest_admissible` live in
:mod:`~pursuit_ocp.planning.baselines.geometry` and are re-exported here.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ...model.problem import ProblemData
from ...model.solution import PlanResult, SolverStats, Trajectory
from ...solvers.base import SIGMA_MAX
from .geometry import HEADING_OFFSETS, Situation, collision_cones, nearest_admissible

__all__ = [
    "Situation",
    "ReactivePlanner",
    "ReactivePlan",
    "ReactiveDiagnostics",
    "collision_cones",
    "nearest_admissible",
    "heading_reversals",
]


@dataclass(frozen=True)
class ReactiveDiagnostics:
    """How a reactive law behaved over one simulated plan.

    Attributes
    ----------
    guard_steps : int
        Steps on which the safety guard changed the law's velocity (before homing).
    homing_from : float or None
        Time the terminal homing took over, s (None: it never did).
    heading_reversals : int
        Reversals of the heading's turning direction while the law was in control
        (:func:`heading_reversals`).
    stuck_time : float
        Time spent in 1-s windows with less than 5 cm net motion while more than 0.5 m
        from the target, s.
    law_steps : int
        Steps the law was in control (before homing).
    oscillating : bool
        At least 3 heading reversals at more than 0.5 per second of law control.
    """

    guard_steps: int
    homing_from: Optional[float]
    heading_reversals: int
    stuck_time: float
    law_steps: int
    oscillating: bool


@dataclass(frozen=True, kw_only=True)
class ReactivePlan(PlanResult):
    """The :class:`~pursuit_ocp.model.solution.PlanResult` of a reactive law.

    Attributes
    ----------
    diagnostics : ReactiveDiagnostics
        How the law behaved over the plan.
    """

    diagnostics: ReactiveDiagnostics


def heading_reversals(t: np.ndarray, theta: np.ndarray, threshold: float = 0.1) -> int:
    """Sign changes of the turn rate ``d theta / dt`` among samples with ``|rate| > threshold``.

    Parameters
    ----------
    t, theta : ndarray, shape (n,)
        Times (s) and headings (rad; unwrapped here).
    threshold : float
        Turn rates at or below it (rad/s) are ignored (noise, straight running).
    """
    rate = np.diff(np.unwrap(np.asarray(theta, float))) / np.diff(np.asarray(t, float))
    sig = np.sign(rate[np.abs(rate) > threshold])
    return int(np.count_nonzero(sig[1:] != sig[:-1]))


def _guard(p, u, h, obstacles, margins, buffer, v_cap):
    """The step velocity nearest to ``u`` that ends outside every ``d_i + buffer``."""
    if not len(margins):
        return u, False
    need = margins + buffer
    nx, ny = float(p[0] + h * u[0]), float(p[1] + h * u[1])
    if all(
        math.hypot(nx - ox, ny - oy) >= r for (ox, oy), r in zip(obstacles.tolist(), need.tolist())
    ):
        return u, False  # the usual case, in plain floats

    def ok(cand):
        nxt = p + h * cand
        gaps = (
            np.hypot(
                nxt[:, None, 0] - obstacles[None, :, 0], nxt[:, None, 1] - obstacles[None, :, 1]
            )
            - need[None, :]
        )
        return np.all(gaps >= 0, axis=1), gaps.min(axis=1)

    speed = math.hypot(u[0], u[1])
    theta = (math.atan2(u[1], u[0]) if speed > 1e-12 else 0.0) + HEADING_OFFSETS
    ring = np.column_stack([np.cos(theta), np.sin(theta)])
    for v in (speed, 0.5 * speed, 0.0, v_cap):
        cand = v * ring if v > 0 else np.zeros((1, 2))
        good, gaps = ok(cand)
        if good.any():
            return cand[int(np.argmax(good))], True
    good, gaps = ok(v_cap * ring)  # nothing keeps the margin: flee (largest gap)
    return v_cap * ring[int(np.argmax(gaps))], True


@dataclass(frozen=True)
class ReactivePlanner:
    """Base of the reactive baselines: a law forward-simulated into a plan.

    Subclasses set :attr:`method` and implement :meth:`velocity`. An instance
    is a :data:`~pursuit_ocp.planning.plan.Planner`: ``planner(data,
    initial_guesses=None) -> PlanResult`` (the guesses are ignored).

    Parameters
    ----------
    step : float
        Largest simulation step h, s (default 0.05: a 20 Hz reactive controller).
    guard_buffer : float
        Clearance beyond the margin the safety guard keeps at every step, m
        (default 0.05, the hard-margin buffer of ICQO: room for the robot's
        tracking error and the prediction error).
    homing_ratio : float
        Terminal homing starts when the required speed reaches this fraction of v_max.
    reversal_threshold : float
        Turn rate below which a heading change is not counted as a reversal, rad/s.
    """

    step: float = 0.05
    guard_buffer: float = 0.05
    homing_ratio: float = 0.9
    reversal_threshold: float = 0.1
    method = "reactive"

    def velocity(self, s: Situation) -> np.ndarray:
        """The law: desired velocity vector (2,), m/s (its norm is clipped to v_max)."""
        raise NotImplementedError

    def __call__(self, data: ProblemData, initial_guesses=None) -> ReactivePlan:
        """Simulate the law over ``[data.t0, data.t_final]`` and return the plan.

        Returns
        -------
        ReactivePlan
            ``success`` True, ``status`` 'simulated', ``method`` the law's name,
            piecewise-constant controls on the simulation grid; ``cost`` is the
            plan's control effort ``sum v_k^2 h`` (a reactive law has no
            objective of its own); ``diagnostics`` (:class:`ReactiveDiagnostics`).
        """
        wall = time.perf_counter()
        t0, T = float(data.t0), float(data.t_final)
        K = max(2, int(math.ceil((T - t0) / self.step - 1e-9)))
        t = np.linspace(t0, T, K + 1)
        h = (T - t0) / K
        q = np.asarray(data.target(t), dtype=float)
        q_dot = np.gradient(q, t, axis=0)
        obs = data.obstacle_positions(t)
        obs_vel = np.gradient(obs, t, axis=1) if data.n_obstacles else obs
        e = data.target_end()
        d = np.asarray(data.margins, dtype=float)
        v_cap = SIGMA_MAX * data.v_max

        P = np.empty((K + 1, 2))
        P[0] = data.start
        V, TH = np.zeros(K), np.zeros(K)
        heading, homing_from, guarded = 0.0, None, 0
        for k in range(K):
            p = P[k]
            t_go = T - t[k]
            if homing_from is None:
                s = Situation(
                    t[k], t_go, p, q[k], q_dot[k], e, obs[:, k], obs_vel[:, k], d, data.v_max
                )
                u = np.asarray(self.velocity(s), dtype=float)
                u = u if math.isfinite(u[0]) and math.isfinite(u[1]) else np.zeros(2)
                u, hit = _guard(p, _clip(u, v_cap), h, obs[:, k + 1], d, self.guard_buffer, v_cap)
                gap = math.hypot(e[0] - p[0] - h * u[0], e[1] - p[1] - h * u[1])
                if k + 1 == K or gap >= self.homing_ratio * v_cap * (T - t[k + 1]):
                    homing_from = float(t[k])  # the law would leave too little time
                else:
                    guarded += hit
            if homing_from is not None:
                u, hit = _guard(
                    p, _clip((e - p) / t_go, v_cap), h, obs[:, k + 1], d, self.guard_buffer, v_cap
                )
                guarded += hit
            speed = math.hypot(u[0], u[1])
            if speed > 1e-12:
                heading = math.atan2(u[1], u[0])
            V[k], TH[k] = speed, heading
            P[k + 1] = p + h * u
        if np.hypot(*(P[-1] - e)) < 1e-9:
            P[-1] = e
        TH = np.unwrap(TH)
        traj = Trajectory(
            t=t,
            x=P[:, 0],
            y=P[:, 1],
            v=np.append(V, V[-1]),
            theta=np.append(TH, TH[-1]),
            piecewise_constant_controls=True,
        )
        found = self._diagnose(t, P, TH, q, homing_from, guarded, K)
        message = self._message(K, h, homing_from, guarded, found)
        elapsed = time.perf_counter() - wall
        return ReactivePlan(
            True,
            "simulated",
            message,
            self.method,
            traj,
            float(np.sum(V * V) * h),
            SolverStats(self.method, "simulated", K, elapsed, 0.0),
            diagnostics=found,
        )

    def _message(
        self,
        K: int,
        h: float,
        homing_from: Optional[float],
        guarded: int,
        found: ReactiveDiagnostics,
    ) -> str:
        """The plan's one-line message: steps, homing, guard, reversals, stuck time."""
        return (
            f"{self.method}: {K} steps of {h * 1e3:.0f} ms"
            + (f", homing from t = {homing_from:.2f} s" if homing_from is not None else "")
            + (f", guard active on {guarded} steps" if guarded else "")
            + (
                f", {found.heading_reversals} heading reversals"
                + (" (OSCILLATING)" if found.oscillating else "")
            )
            + (f", STUCK for {found.stuck_time:.1f} s" if found.stuck_time else "")
        )

    def _diagnose(self, t, P, TH, q, homing_from, guarded, K) -> ReactiveDiagnostics:
        """Oscillation and stuck detection on the simulated plan (see :meth:`__call__`)."""
        h = t[1] - t[0]
        n_law = K if homing_from is None else int(round((homing_from - t[0]) / h))
        rev = (
            heading_reversals(
                t[: n_law + 1],
                np.append(TH[:n_law], TH[max(n_law - 1, 0)]),
                self.reversal_threshold,
            )
            if n_law > 2
            else 0
        )
        w = max(1, int(round(1.0 / h)))
        stuck = 0.0
        if n_law > w:
            net = np.hypot(*(P[w : n_law + 1] - P[: n_law + 1 - w]).T)
            far = np.hypot(*(P[w : n_law + 1] - q[w : n_law + 1]).T) > 0.5
            stuck = float(np.count_nonzero((net < 0.05) & far) * h)
        duration = max(n_law * h, 1e-9)
        return ReactiveDiagnostics(
            guard_steps=int(guarded),
            homing_from=homing_from,
            heading_reversals=rev,
            stuck_time=stuck,
            law_steps=n_law,
            oscillating=bool(rev >= 3 and rev / duration > 0.5),
        )


def _clip(u: np.ndarray, v_cap: float) -> np.ndarray:
    """``u`` with its norm clipped to ``v_cap``."""
    n = math.hypot(u[0], u[1])
    return u * (v_cap / n) if n > v_cap else u
