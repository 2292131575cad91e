"""The safety layer between replans: a sampled control-barrier filter with backup manoeuvres.

At every control step :meth:`SafetyLayer.check` judges the tracked command
``(v, omega)`` against the latest predictions of the obstacles and their
uncertainty-inflated margins ``D_i(t)`` (:meth:`SafetyLayer.margins`). With
``h_i(t) = |p(t) - p_obs,i(t)| - D_i(t)`` obstacle ``i``'s clearance (m) and
``h = min_i h_i``, a command is *safe* when, held for :data:`COMMIT` s and followed
by at least one backup manoeuvre (constant ``(v, omega)`` from
:data:`BACKUP_SPEEDS` x :data:`BACKUP_TURNS`, including a stop), the unicycle's
rollout keeps every ``h_i >= min(0, h_i(0))`` up to ``controller.safety_lookahead``:
outside a margin it stays outside, and inside one (recovery) it gets no deeper into
that one, nor into any other on its way out. Each barrier keeps its own floor: with
one floor for all, ``min(0, h(0))``, a robot deep inside one margin could enter a
second as deep. This is the discrete-time, sampled form of a control-barrier-function
filter whose safe set is "a backup exists" (the invariant set of the backups).

With ``halts`` (``controller.halt_hypothesis``) each obstacle also has a second
hypothesis: it may have stopped since its newest measurement, and then stands, at
every time ``t`` of the look-ahead, somewhere on the stretch from where it was last
seen (at ``t_s``) to where it is predicted at ``t``: a segment whose margin grows
along it from the inflated margin of ``t_s`` to that of ``t`` (a stop at ``s`` leaves
it with the uncertainty of ``s``). The camera cannot show a halt before its next
frame, and a robot passing behind an obstacle on the prediction alone would drive
into one that stopped. The hypothesis depends on absolute time only, so what the
layer checks now for ``t`` is what it will hold at ``t``: a command vouched for is
not undone by the stretch having grown. It is a barrier of its own, with its own
floor, and ``h`` is the least clearance to both hypotheses.

A safe tracked command passes unchanged. Otherwise the layer takes the safe
command nearest to it (scaled distance in ``v`` and ``omega``) from a grid of
candidates; if none is safe, the nearest that keeps the margins inflated by half the
chance radius, then the nominal margins about the predicted positions (the chance
constraint relaxed toward the best estimate, :data:`RELAXATION`: an escape from an
inflated margin must not run into the obstacle itself); if none does, the
one whose best backup falls least below the floors, against the nominal margins
(the least-bad escape, e.g. a stop when everything else closes in). Rollouts use the
robot's limits (speed, turn rate, acceleration) with :data:`SUBSTEP` s Euler steps.

Units: s, m, m/s, rad, rad/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np
import numpy.typing as npt

from ..model.solution import FloatArray, Trajectory
from .intent import Prediction
from .uncertainty import Spread, chance_radius

__all__ = [
    "SafetyLayer",
    "Verdict",
    "COMMIT",
    "SUBSTEP",
    "BACKUP_SPEEDS",
    "BACKUP_TURNS",
    "RELAXATION",
    "unicycle_rollout",
]

#: How long a checked command is assumed held before a backup takes over, s.
COMMIT = 0.1
#: Euler step of the rollouts, s.
SUBSTEP = 0.05
#: Backup speeds, as shares of the robot's saturation speed (0: stop).
BACKUP_SPEEDS = (0.0, 0.5, 1.0)
#: Backup turn rates, as shares of the robot's turn-rate limit.
BACKUP_TURNS = (-1.0, -0.5, 0.0, 0.5, 1.0)
#: Shares of the chance radius tried in turn when no candidate keeps the whole of it.
RELAXATION = (1.0, 0.5, 0.0)
#: Candidate commands of the search: speeds and turn rates, as shares of the limits.
_CANDIDATE_SPEEDS = np.linspace(0.0, 1.0, 6)
_CANDIDATE_TURNS = np.linspace(-1.0, 1.0, 9)


@dataclass(frozen=True)
class Verdict:
    """What the safety layer decided for one control step.

    Attributes
    ----------
    command : tuple of float
        ``(v, omega)`` to apply, m/s and rad/s.
    intervened : bool
        Whether it differs from the tracked command.
    clearance : float
        ``h(0)``, the robot's clearance to the nearest inflated margin now, m.
    worst : float
        Of the applied command and its best backup, the least over the barriers of
        ``h_i`` over the lookahead minus its floor ``min(0, h_i(0))``, m: >= 0 when the
        command is safe (against the margins it was chosen with).
    obstacle : str
        The obstacle whose margin is nearest now ('' without obstacles).
    backup : int
        Index of the best backup manoeuvre after the applied command (:meth:`SafetyLayer.escape`).
    """

    command: tuple[float, float]
    intervened: bool
    clearance: float
    worst: float
    obstacle: str
    backup: int = 0


class SafetyLayer:
    """The safety filter of one robot (see the module).

    Parameters
    ----------
    max_speed, max_turn_rate, max_acceleration : float
        The robot's limits, m/s, rad/s, m/s^2.
    lookahead : float
        How far ahead a command and its backup are checked, s.
    risk : float or None
        Margins are inflated by the ``1 - risk`` chance radius of each obstacle's
        predicted position (None: not inflated).
    halts : bool
        Also keep clear of where each obstacle stands if it stopped since its newest
        measurement (see the module).
    """

    def __init__(
        self,
        max_speed: float,
        max_turn_rate: float,
        max_acceleration: float,
        lookahead: float,
        risk: Optional[float],
        halts: bool = False,
    ):
        self.v_lim, self.w_lim, self.a_lim = max_speed, max_turn_rate, max_acceleration
        self.risk, self.halts = risk, halts
        steps = max(int(round(lookahead / SUBSTEP)), 1)
        self.tau = SUBSTEP * np.arange(1, steps + 1)  # (J,)
        bv, bw = np.meshgrid(BACKUP_SPEEDS, BACKUP_TURNS, indexing="ij")
        self._backup = (bv.ravel() * max_speed, bw.ravel() * max_turn_rate)  # (B,)
        cv, cw = np.meshgrid(_CANDIDATE_SPEEDS, _CANDIDATE_TURNS, indexing="ij")
        self._candidates = np.column_stack([cv.ravel() * max_speed, cw.ravel() * max_turn_rate])

    def margins(
        self, t: FloatArray, nominal: Sequence[float], spreads: Sequence[Optional[Spread]]
    ) -> FloatArray:
        """``D_i(t)``: each obstacle's margin (m) plus its chance radius at times ``t`` (n,);
        shape (m, n)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        rows = []
        for d, s in zip(nominal, spreads):
            grow = chance_radius(s(t), self.risk) if (s is not None and self.risk) else 0.0
            rows.append(d + np.broadcast_to(grow, t.shape))
        return np.array(rows).reshape(len(rows), t.size)

    def check(
        self,
        t: float,
        state: Sequence[float],
        command: tuple[float, float],
        obstacles: Sequence[Prediction],
        margins: Sequence[float],
        spreads: Sequence[Optional[Spread]],
        names: Sequence[str] = (),
        seen: Optional[Sequence[Optional[npt.ArrayLike]]] = None,
    ) -> Verdict:
        """The command to apply at ``t`` from ``state = (x, y, theta, v)`` (see the module).

        Parameters
        ----------
        t : float
            Mission time, s.
        state : sequence of 4 floats
            Pose estimate and current speed, m, rad, m/s.
        command : (float, float)
            The tracked command ``(v, omega)``.
        obstacles : sequence of Prediction
            The latest predictions of the obstacles the plan accounts for.
        margins : sequence of float
            Their margins, m (before the uncertainty inflation).
        spreads : sequence of Spread or None
            Their position uncertainty (None: exact).
        names : sequence of str
            Their names, for the verdict.
        seen : sequence of (x, y) or None, optional
            Their newest measured positions, m: where the halt hypothesis starts (None,
            or a None entry: the prediction at its newest sample).

        Returns
        -------
        Verdict
        """
        if not obstacles:
            return Verdict(tuple(command), False, np.inf, np.inf, "")  # type: ignore[arg-type]
        times = t + np.concatenate([[0.0], self.tau])
        obs = np.stack([np.asarray(o(times)) for o in obstacles])  # (m, J+1, 2)
        wall = self.margins(times, margins, spreads)  # (m, J+1)
        halts = self._halts(t, obstacles, margins, spreads, seen)
        here = np.asarray(state[:2], dtype=float).reshape(1, 1, 2)
        gap0 = _gaps(here, obs[:, :1], wall[:, :1], halts)[0, :, 0]  # (C,)
        h0, nearest = float(np.min(gap0)), int(np.argmin(gap0)) % len(obstacles)
        name = names[nearest] if nearest < len(names) else ""
        worst, which = self._best_backup(
            state, np.array([command], dtype=float), obs[:, 1:], wall, halts, _floors(gap0)
        )
        if worst[0] >= 0.0:
            return Verdict(tuple(command), False, h0, float(worst[0]), name, int(which[0]))  # type: ignore[arg-type]
        dist = ((self._candidates[:, 0] - command[0]) / self.v_lim) ** 2 + (
            (self._candidates[:, 1] - command[1]) / self.w_lim
        ) ** 2
        # the inflated margins first; if no candidate keeps them, less of the inflation, down
        # to the nominal margins about the predicted positions (the best estimate)
        nominal = np.asarray(margins, dtype=float)[:, None]
        for share in RELAXATION:
            walls = nominal + share * (wall - nominal)
            stops = _relaxed(halts, nominal[:, 0], share)
            gap = _gaps(here, obs[:, :1], walls[:, :1], stops)[0, :, 0]
            scores, which = self._best_backup(
                state, self._candidates, obs[:, 1:], walls, stops, _floors(gap)
            )
            safe = scores >= 0.0
            if np.any(safe):
                k = int(np.argmin(np.where(safe, dist, np.inf)))
                break
        else:
            k = int(np.argmax(scores))  # none keeps even the nominal margins: the least bad
        chosen = (float(self._candidates[k, 0]), float(self._candidates[k, 1]))
        return Verdict(chosen, True, h0, float(scores[k]), name, int(which[k]))

    def backup_command(self, index: int) -> list[float]:
        """``[v, omega]`` of backup manoeuvre ``index`` (:attr:`Verdict.backup`), m/s, rad/s."""
        return [float(self._backup[0][index]), float(self._backup[1][index])]

    def escape(
        self, t: float, state: Sequence[float], verdict: Verdict, t_end: float
    ) -> Trajectory:
        """The manoeuvre a verdict vouches for, as a plan a robot that tracks plans itself can
        follow: the applied command for :data:`COMMIT` s, its best backup to the look-ahead,
        then braking to a stop (at the acceleration limit) and standing until ``t_end`` (s).

        Parameters
        ----------
        t : float
            Now, s.
        state : sequence of 4 floats
            ``(x, y, theta, v)``, m, rad, m/s.
        verdict : Verdict
            From :meth:`check` at ``t`` and ``state``.
        t_end : float
            The plan's end (T_int), s.

        Returns
        -------
        Trajectory
            Samples every :data:`SUBSTEP` s from ``t``.
        """
        v_b, w_b = self._backup[0][verdict.backup], self._backup[1][verdict.backup]
        x, y, th, v = (float(s) for s in state)
        dv = self.a_lim * SUBSTEP
        rows = [(t, x, y, v, th)]
        tau = 0.0
        while t + tau < t_end - 1e-9 and (tau < self.tau[-1] or v > 1e-9):
            held = tau < COMMIT - 1e-9
            looking = tau < self.tau[-1]
            v_cmd = verdict.command[0] if held else (v_b if looking else 0.0)
            w_cmd = verdict.command[1] if held else (w_b if looking else 0.0)
            step = min(SUBSTEP, t_end - t - tau)
            v_new = v + float(np.clip(v_cmd - v, -dv, dv))
            th_mid = th + 0.5 * w_cmd * step
            x += 0.5 * (v + v_new) * step * math.cos(th_mid)
            y += 0.5 * (v + v_new) * step * math.sin(th_mid)
            th, v, tau = th + w_cmd * step, v_new, tau + step
            rows.append((t + tau, x, y, v, th))
        if rows[-1][0] < t_end - 1e-9:
            rows.append((t_end, x, y, 0.0, th))
        a = np.array(rows)
        return Trajectory(t=a[:, 0], x=a[:, 1], y=a[:, 2], v=a[:, 3], theta=a[:, 4])

    def _halts(
        self,
        t: float,
        obstacles: Sequence[Prediction],
        margins: Sequence[float],
        spreads: Sequence[Optional[Spread]],
        seen: Optional[Sequence[Optional[npt.ArrayLike]]],
    ) -> Optional[tuple[FloatArray, FloatArray]]:
        """Where each obstacle that stopped unseen starts its stretch: its newest position
        (m, 2; the prediction at its newest sample when ``seen`` has no entry) and its
        inflated margin at that sample's time (m,), m; None without ``halts``."""
        if not self.halts:
            return None
        seen = [None] * len(obstacles) if seen is None else list(seen)
        when = [min(o.t_last, t) for o in obstacles]
        start = [
            np.asarray(o(np.array([s])))[0] if p is None else np.asarray(p, dtype=float)
            for o, p, s in zip(obstacles, seen, when)
        ]
        wall = [
            self.margins(np.array([s]), [d], [sp])[0, 0] for s, d, sp in zip(when, margins, spreads)
        ]
        return np.stack(start), np.array(wall)

    def _best_backup(
        self,
        state: Sequence[float],
        commands: FloatArray,
        obs: FloatArray,
        wall: FloatArray,
        halts: Optional[tuple[FloatArray, FloatArray]],
        floors: FloatArray,
    ) -> tuple[FloatArray, FloatArray]:
        """For each command (K, 2): of its best backup, the least over the barriers of
        ``h_i`` over the look-ahead minus ``floors`` (C,), and that backup's index.
        ``obs`` (m, J, 2) on the look-ahead, ``wall`` (m, J+1) from now."""
        K, B = commands.shape[0], self._backup[0].size
        held = (self.tau <= COMMIT + 1e-9)[None, None, :]  # the command, then a backup
        v_cmd = np.where(held, commands[:, 0, None, None], self._backup[0][None, :, None])
        w_cmd = np.where(held, commands[:, 1, None, None], self._backup[1][None, :, None])
        path = unicycle_rollout(state, v_cmd, w_cmd, SUBSTEP, self.a_lim)  # (K, B, J, 2)
        points = path.reshape(-1, self.tau.size, 2)  # (K B, J, 2)
        gaps = _gaps(points, obs, wall[:, 1:], halts)  # (K B, C, J)
        h = np.min(np.min(gaps, axis=2) - floors[None, :], axis=1).reshape(K, B)
        return np.max(h, axis=1), np.argmax(h, axis=1)


def unicycle_rollout(
    state: Sequence[float], v_cmd: FloatArray, w_cmd: FloatArray, dt: float, a_lim: float
) -> FloatArray:
    """Positions of unicycles flown from one ``state = (x, y, theta, v)`` (m, rad, m/s)
    under commands ``v_cmd``, ``w_cmd`` (m/s, rad/s; shape (..., J), one per step of
    ``dt`` s): shape (..., J, 2), m, after each step.

    The simulated robot's step (:class:`~pursuit_ocp.mission.plant.SimulatedUnicycle`): the
    speed moves toward its command by at most ``a_lim dt``, the position by the mean of the
    two speeds along the mid-step heading.
    """
    shape = np.broadcast_shapes(np.shape(v_cmd), np.shape(w_cmd))
    v_cmd, w_cmd = np.broadcast_to(v_cmd, shape), np.broadcast_to(w_cmd, shape)
    x, y, th, v = (np.full(shape[:-1], float(s)) for s in state)
    path = np.empty(shape + (2,))
    dv = a_lim * dt
    for j in range(shape[-1]):
        v_new = v + np.clip(v_cmd[..., j] - v, -dv, dv)
        th_mid = th + 0.5 * w_cmd[..., j] * dt
        x = x + 0.5 * (v + v_new) * dt * np.cos(th_mid)
        y = y + 0.5 * (v + v_new) * dt * np.sin(th_mid)
        th, v = th + w_cmd[..., j] * dt, v_new
        path[..., j, 0], path[..., j, 1] = x, y
    return path


def _relaxed(
    halts: Optional[tuple[FloatArray, FloatArray]], nominal: FloatArray, share: float
) -> Optional[tuple[FloatArray, FloatArray]]:
    """``halts`` with its start margins keeping ``share`` of their inflation over
    ``nominal`` (m,), as the walls do in the relaxation."""
    if halts is None:
        return None
    return halts[0], nominal + share * (halts[1] - nominal)


def _floors(gap0: FloatArray) -> FloatArray:
    """Each barrier's floor from its clearance now (C,): 0 outside its margin, else no
    deeper than now (less a rounding tolerance), m."""
    return np.minimum(gap0, 0.0) - 1e-9


def _gaps(
    points: FloatArray,
    obs: FloatArray,
    wall: FloatArray,
    halts: Optional[tuple[FloatArray, FloatArray]],
) -> FloatArray:
    """Clearances of rollouts ``points`` (R, J, 2) to obstacles ``obs`` (m, J, 2) with
    margins ``wall`` (m, J), and to the ``halts`` stretches (:meth:`SafetyLayer._halts`:
    from each start to ``obs`` at each time, the margin growing along it from the
    start's to ``wall``): shape (R, C, J), one barrier per obstacle and hypothesis (C = m
    without halts, 2 m with them), m. The stretch's clearance is taken at the point
    nearest the rollout, with the margin there."""
    dx = points[:, None, :, 0] - obs[None, :, :, 0]  # (R, m, J)
    dy = points[:, None, :, 1] - obs[None, :, :, 1]
    gaps = np.hypot(dx, dy) - wall[None]
    if halts is None:
        return gaps
    start, start_wall = halts  # (m, 2), (m,)
    ab = obs - start[:, None, :]  # (m, J, 2)
    length2 = np.maximum(np.sum(ab**2, axis=2), 1e-12)  # (m, J)
    rel = points[:, None, :, :] - start[None, :, None, :]  # (R, m, J, 2)
    share = np.clip(np.einsum("rmjk,mjk->rmj", rel, ab) / length2[None], 0.0, 1.0)
    off = rel - share[..., None] * ab[None]
    grown = start_wall[None, :, None] + share * (wall[None] - start_wall[None, :, None])
    stopped = np.hypot(off[..., 0], off[..., 1]) - grown
    return np.concatenate([gaps, stopped], axis=1)
