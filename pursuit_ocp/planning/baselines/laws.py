"""The three reactive benchmark laws of the paper's Sec. 5.3 (Example 6, Fig. 9).

Each is a :class:`~pursuit_ocp.planning.baselines.reactive.ReactivePlanner`: a law
``Situation -> u`` (desired velocity, m/s) that the base class forward-simulates
over the horizon against the replan's intent predictions, with the shared safety
guard and terminal homing. Notation (all at the current time t, SI units):
``p`` pursuer, ``q``/``q_dot`` predicted target position/velocity, ``q_end``
the predicted target at T_int, ``t_go = T_int - t``, ``o_i``/``o_dot_i`` the
predicted obstacles, ``d_i`` their margins, ``lambda = atan2(q - p)`` the
line-of-sight (LOS) angle, ``rho_i = |p - o_i| - d_i`` the clearance beyond
the margin, ``rho0`` the region of influence.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .reactive import ReactivePlanner, Situation, nearest_admissible

__all__ = ["ArtificialPotentialField", "DeviatedPursuit", "RendezvousGuidance"]


@dataclass(frozen=True)
class ArtificialPotentialField(ReactivePlanner):
    """APF: the negative gradient of attractive plus repulsive potentials as velocity.

    After Khatib (1986), "Real-time obstacle avoidance for manipulators and
    mobile robots", Int. J. Robotics Research 5(1) (the paper's [41] family).
    With ``U_att = k_a |p - q|^2 / 2`` and, for ``rho_i <= rho0``,
    ``U_rep,i = k_r (1/rho_i - 1/rho0)^2 / 2``::

        u = -grad U = k_a (q - p) + sum_{rho_i <= rho0} k_r (1/rho_i - 1/rho0) / rho_i^2 * n_i,
        n_i = (p - o_i) / |p - o_i|

    with the attractive term saturated at ``v_max`` (the potential turns conic
    beyond ``|q - p| = v_max / k_a``, so far from the target the repulsion is
    weighed against a bounded pull, as in Khatib's velocity-limited form);
    then speed ``min(|u|, v_max)``, heading ``atan2(u)``. Inside the margin
    (``rho_i <= 0``) the repulsion is taken at ``rho_i = 1e-3`` m. Known
    behaviour: chattering where the two gradients nearly cancel, a local minimum
    when an obstacle sits on the line of sight (reported as ``stuck_time``).

    Parameters
    ----------
    k_att : float
        Attractive gain k_a, 1/s (default 1).
    k_rep : float
        Repulsive gain k_r, m^4/s (default 0.1: the full-speed pull balances
        the repulsion at a clearance of about ``(k_r / v_max)^(1/3)``).
    rho0 : float
        Region of influence rho0 (clearance beyond the margin), m (default 1).
    """

    k_att: float = 1.0
    k_rep: float = 0.1
    rho0: float = 1.0
    method = "apf"

    def velocity(self, s: Situation) -> np.ndarray:
        """``u = -grad U`` (attraction saturated at v_max), m/s."""
        u = self.k_att * (s.q - s.p)
        pull = math.hypot(u[0], u[1])
        if pull > s.v_max:
            u = u * (s.v_max / pull)
        for o, d in zip(s.obstacles, s.margins):
            r = s.p - o
            dist = math.hypot(r[0], r[1])
            rho = max(dist - d, 1e-3)
            if rho <= self.rho0 and dist > 1e-12:
                u = u + self.k_rep * (1 / rho - 1 / self.rho0) / rho**2 * (r / dist)
        return u


@dataclass(frozen=True)
class DeviatedPursuit(ReactivePlanner):
    """DP: heading on the line of sight plus a constant deviation, speed by time-to-go.

    Deviated pure pursuit (the paper's [42]; e.g. Shneydor (1998), *Missile
    Guidance and Pursuit*, Horwood, ch. 3)::

        theta = lambda + delta,      v = min(v_max, |q - p| / t_go)

    (delta = 0 is pure pursuit). Obstacles, by the switching rule of the
    DP literature in collision-cone form (Chakravarthy & Ghose 1998): when
    the velocity relative to an obstacle within the region of influence
    (``rho_i <= rho0``) lies inside its collision cone (half-angle
    ``alpha_i = asin((d_i + cone_buffer) / |p - o_i|)`` around the bearing of
    ``o_i``), the deviation switches -- in sign and magnitude -- to the
    nearest heading whose relative velocity runs along a cone edge
    (:func:`~pursuit_ocp.planning.baselines.reactive.nearest_admissible`).

    Parameters
    ----------
    delta : float
        Deviation angle, rad (default 0.3, about 17 deg).
    rho0 : float
        Region of influence, m (default 1).
    cone_buffer : float
        Added to d_i in the cone half-angle, m (default 0.1).
    """

    delta: float = 0.3
    rho0: float = 1.0
    cone_buffer: float = 0.1
    method = "deviated-pursuit"

    def velocity(self, s: Situation) -> np.ndarray:
        """Heading ``lambda + delta`` at ``|q - p| / t_go``, switched at collision cones, m/s."""
        los = s.q - s.p
        theta = math.atan2(los[1], los[0]) + self.delta
        speed = min(s.v_max, math.hypot(los[0], los[1]) / max(s.t_go, 1e-9))
        u = speed * np.array([math.cos(theta), math.sin(theta)])
        return nearest_admissible(s, u, self.rho0, self.cone_buffer, relative=True)[0]


@dataclass(frozen=True)
class RendezvousGuidance(ReactivePlanner):
    """RG: velocity towards the predicted rendezvous point with a time-to-go gain.

    Zero-effort-miss guidance for a velocity-controlled pursuer (the paper's
    [43]; cf. Zarchan, *Tactical and Strategic Missile Guidance*, AIAA, the
    ZEM / t_go form of proportional navigation). The rendezvous point is the
    predicted target at T_int, ``q_end``; the zero-effort miss is
    ``ZEM = q_end - p``. The law::

        u = N * ZEM / t_go - (N - 1) * q_dot   ( = q_dot + N (q - p) / t_go  for a
                                                 target at constant velocity)

    drives the relative position to zero as ``(t_go / t_go,0)^N`` and matches
    the target's velocity at T_int (a rendezvous); N = 1 is the straight line
    at constant speed to ``q_end``; larger N converges faster at a higher
    effort. Collision-cone avoidance (Chakravarthy & Ghose 1998): if the
    velocity relative to an obstacle within ``rho0`` lies in its collision
    cone (half-angle ``asin((d_i + cone_buffer) / |p - o_i|)``), the velocity
    of the same speed with the heading nearest to ``u``'s outside every cone is
    taken (:func:`~pursuit_ocp.planning.baselines.reactive.nearest_admissible`).

    Parameters
    ----------
    gain : float
        Navigation gain N (default 3).
    rho0 : float
        Region of influence, m (default 1).
    cone_buffer : float
        Added to d_i in the cone half-angle, m (default 0.1).
    """

    gain: float = 3.0
    rho0: float = 1.0
    cone_buffer: float = 0.1
    method = "rendezvous"

    def velocity(self, s: Situation) -> np.ndarray:
        """``N ZEM / t_go - (N - 1) q_dot`` clipped to v_max, then outside every cone, m/s."""
        n = self.gain
        u = n * (s.q_end - s.p) / max(s.t_go, 1e-9) - (n - 1) * s.q_dot
        speed = math.hypot(u[0], u[1])
        if speed > s.v_max:
            u = u * (s.v_max / speed)
        return nearest_admissible(s, u, self.rho0, self.cone_buffer, relative=True)[0]
