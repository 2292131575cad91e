"""The node margin bounds of the condensed Newton solver, as an active set.

With hard margins the lifted NLP bounds every node's margin,
``c_ik = |p_k - o_i(t_k)|^2 - d_i^2 - eps >= 0``, with no barrier (the barriers sit
at the interval midpoints). An optimum may press a node on such a bound. The
damped iteration (:func:`~pursuit_ocp.solvers.damped_newton.damped_newton`) keeps
those bounds as an active set held by :class:`NodeMargins`:

* the Newton step with active bounds solves the equality-constrained quadratic
  model (the KKT system of ``c_j = DELTA`` linearised) in range-space form on the
  banded Cholesky factor: ``H_L + sum_j rho_j a_j a_j^T`` (the Hessian of the
  Lagrangian ``J - mu^T c``, made definite along each normal ``a_j = dc_j/dp_k`` —
  exact, since the step keeps ``A d`` fixed) and the small Schur complement
  ``A H^-1 A^T`` of the active bounds (:meth:`NodeMargins.step`);
* a step that would carry an inactive node across its bound is cut exactly where
  it meets it (a quadratic in the step length, :meth:`NodeMargins.crossing`) and
  the bound joins the set;
* at a minimum with the set fixed, a bound whose multiplier is negative is
  released (:meth:`NodeMargins.release`).

Active bounds are held at ``c = DELTA`` (1e-10 m^2, a node 1e-10 m inside the
feasible side), so every iterate stays strictly in the domain the compiled
functions check. The circle ``c = 0`` is convex: a step along the linearised
boundary leaves it outwards (``c`` grows by ``|d_k|^2``), never inwards.

None of this runs while no bound is active and no step crosses one: the steps
of a plan away from its node bounds cost what they did.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg.lapack import dpbtrf, dpbtrs

from .condensed import CondensedFunctions, shifted_cholesky
from .standstill import Grouping

__all__ = ["NodeMargins", "DELTA"]

#: An active bound is held at c = DELTA, m^2 (strictly inside the domain).
DELTA = 1e-10
#: The normal penalties rho_j tried, in units of (4 mu_j + the Hessian's mean diagonal).
RHO_LEVELS = (1.0, 1e2, 1e4)


class NodeMargins:
    """The active node margin bounds of one solve (interior nodes only: the end
    points do not move).

    Parameters
    ----------
    fns : CondensedFunctions
        Its ``par`` holds the instance (margins and obstacle positions are read there).
    n_obstacles, nodes : int
        m and N.
    safety_epsilon : float
        ε of the bounds, m^2.

    Attributes
    ----------
    active : list of (int, int)
        ``(i, k)``: obstacle i's bound at interior node k (node ``k + 1`` of the grid).
    mu : ndarray, shape (len(active),)
        Their multipliers at the last step (cost units per m^2).
    """

    def __init__(self, fns: CondensedFunctions, n_obstacles: int, nodes: int, safety_epsilon):
        self.fns, self.m, self.N, self.eps = fns, n_obstacles, nodes, safety_epsilon
        self._ref = slice(
            8 + 2 * n_obstacles, 8 + 2 * n_obstacles + 2 * (1 + n_obstacles) * (2 * nodes + 1)
        )
        self.active: list[tuple[int, int]] = []
        self.mu = np.zeros(0)

    def reset(self) -> None:
        """Forget the active set (a new solve)."""
        self.active, self.mu = [], np.zeros(0)

    def _geometry(self, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``p - o`` (m, 2, N-1) m, and c (m, N-1) m^2, at interior nodes ``P``."""
        par = self.fns.par
        ref = par[self._ref].reshape(2 * (1 + self.m), 2 * self.N + 1, order="F")
        obs = ref[2:, 2 : 2 * self.N - 1 : 2].reshape(self.m, 2, self.N - 1)
        rel = P.reshape(2, -1, order="F")[None] - obs
        d = par[self.fns.margin_slots]
        return rel, np.sum(rel * rel, axis=1) - (d * d)[:, None] - self.eps

    def _at_active(self, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``p - o`` (n_a, 2) m and c (n_a,) m^2 of the active bounds at interior nodes P."""
        i = np.fromiter((b[0] for b in self.active), dtype=int, count=len(self.active))
        k = np.fromiter((b[1] for b in self.active), dtype=int, count=len(self.active))
        par = self.fns.par
        # ref[r, col] sits at par[ref.start + r + col * rows] (column-major).
        col = self._ref.start + 2 + 2 * i + 2 * (k + 1) * (2 * (1 + self.m))
        rel = np.column_stack([P[2 * k] - par[col], P[2 * k + 1] - par[col + 1]])
        d = par[self.fns.margin_slots.start + i]
        return rel, rel[:, 0] ** 2 + rel[:, 1] ** 2 - d * d - self.eps

    def values(self, P: np.ndarray) -> np.ndarray:
        """c (m, N-1) at interior nodes ``P`` (2(N-1),), m^2."""
        return self._geometry(P)[1]

    def _columns(self, groups: Grouping | None) -> list[int]:
        """The reduced variable pair (its first index / 2) of each active bound's node."""
        if groups is None:
            return [k for _, k in self.active]
        return [int(groups.group[k]) for _, k in self.active]

    def prune(self, P: np.ndarray, groups: Grouping | None) -> None:
        """Drop bounds whose node cannot move (tied to an end point by standing
        intervals) or that are no longer near (c > 1e3 DELTA + |c| 1e-6: moved off)."""
        if not self.active:
            return
        c = self._at_active(P)[1]
        cols = self._columns(groups)
        keep = [
            j
            for j in range(len(self.active))
            if cols[j] >= 0 and c[j] <= 1e-6 * (1.0 + self.eps) + DELTA
        ]
        self.active = [self.active[j] for j in keep]
        self.mu = self.mu[keep] if self.mu.size == len(cols) else np.zeros(len(keep))

    def step(
        self,
        band: np.ndarray,
        grad: np.ndarray,
        groups: Grouping | None,
        P: np.ndarray,
        shift: float,
    ) -> tuple[np.ndarray, float, np.ndarray, float] | None:
        """The Newton step with the active bounds held (range-space KKT on the band).

        Parameters
        ----------
        band : ndarray, shape (4, n)
            The Hessian (reduced to the standing groups) in lower band storage;
            modified in place.
        grad : ndarray, shape (n,)
            The gradient in the same variables.
        groups : Grouping or None
        P : ndarray, shape (2(N-1),)
            The interior nodes, m.
        shift : float
            The last Levenberg shift.

        Returns
        -------
        tuple or None
            As :func:`~pursuit_ocp.solvers.damped_newton.newton_step`, with the
            gradient of the Lagrangian in place of the gradient; :attr:`mu` is updated.
            None when no shift makes the matrix definite.
        """
        self.fns.evaluations.held += 1
        rel, c = self._at_active(P)
        cols = self._columns(groups)
        n_a, n = len(self.active), grad.size
        A = np.zeros((n, n_a))  # columns a_j (in the reduced variables)
        scale = max(float(np.abs(band[0]).mean()), 1e-12)
        if self.mu.size != n_a:
            self.mu = np.zeros(n_a)
        gap = c - DELTA
        base = np.maximum(4.0 * self.mu, 0.0) + scale  # rho_j |a_j|^2
        for j in range(n_a):
            v = 2 * cols[j]
            A[v : v + 2, j] = 2.0 * rel[j]
            # The Lagrangian's Hessian: J's minus mu_j times c_j's (2 I).
            band[0, v : v + 2] -= 2.0 * self.mu[j]
        # Plus rho_j a_j a_j^T along each normal (exact: A d = -gap is held, so
        # rho_j a_j a_j^T d = -rho_j gap_j a_j moves to the right side), raised until
        # the matrix is definite; a Levenberg shift only if that is not enough.
        for level in RHO_LEVELS:
            rho = level * base / np.maximum(4.0 * np.sum(rel * rel, axis=1), 1e-300)
            trial = band.copy()
            for j in range(n_a):
                v, a = 2 * cols[j], A[2 * cols[j] : 2 * cols[j] + 2, j]
                trial[0, v : v + 2] += rho[j] * a * a
                trial[1, v] += rho[j] * a[0] * a[1]
            factor, info = dpbtrf(trial, lower=1)
            self.fns.evaluations.factorizations += 1
            if info == 0:
                shift = 0.0
                break
        else:
            factor, shift = shifted_cholesky(trial, shift, self.fns.evaluations)
            if factor is None:
                return None
        rhs = -grad - A @ (rho * gap)
        sol, _ = dpbtrs(factor, np.column_stack([rhs, A]), lower=1)
        u, W = sol[:, 0], sol[:, 1:]
        S, r = A.T @ W, -gap - A.T @ u
        if n_a == 1:
            if not S[0, 0] > 0:
                return None
            mu = r / S[0, 0]
        else:
            try:
                mu = np.linalg.solve(S, r)
            except np.linalg.LinAlgError:
                return None
        self.mu = mu
        direction = u + W @ mu
        return direction, -float(grad @ direction), grad - A @ mu, shift

    def crossing(self, P: np.ndarray, direction: np.ndarray) -> tuple[float, list[tuple[int, int]]]:
        """Where the step ``P + alpha direction`` first meets an inactive node bound
        (``c = DELTA``), for ``alpha`` in (0, 1]: ``(alpha, the bounds met there)``;
        ``(inf, [])`` if it meets none. Both arrays are (2(N-1),), m."""
        rel, c = self._geometry(P)
        d = direction.reshape(2, -1, order="F")[None]
        b = 2.0 * np.sum(rel * d, axis=1)
        q = np.sum(d * d, axis=1)
        gap = c - DELTA
        disc = b * b - 4.0 * q * np.maximum(gap, 0.0)
        hits = (b < 0) & (disc >= 0)
        for i, k in self.active:
            hits[i, k] = False
        if not hits.any():
            return np.inf, []
        alpha = np.full(c.shape, np.inf)
        # The smaller root of q a^2 + b a + gap = 0, in its stable form.
        alpha[hits] = 2.0 * np.maximum(gap[hits], 0.0) / (-b[hits] + np.sqrt(disc[hits]))
        first = float(alpha.min())
        if first > 1.0:
            return np.inf, []
        met = np.argwhere(alpha <= first * (1 + 1e-9) + 1e-300)
        return first, [(int(i), int(k)) for i, k in met]

    def add(self, bounds: list[tuple[int, int]]) -> None:
        """Make ``bounds`` active (multiplier estimate 0)."""
        for ik in bounds:
            if ik not in self.active:
                self.active.append(ik)
                self.mu = np.append(self.mu, 0.0)

    def let_go(self, P: np.ndarray) -> None:
        """Release the bounds a step carried off (c above DELTA by more than 1e-9 m^2)
        whose multiplier is negative: the cost pulls those nodes away, and holding
        them would pull them back."""
        if not self.active or self.mu.min() >= 0:
            return
        c = self._at_active(P)[1]
        keep = [j for j in range(len(self.active)) if self.mu[j] >= 0 or c[j] - DELTA <= 1e-9]
        if len(keep) < len(self.active):
            self.active = [self.active[j] for j in keep]
            self.mu = self.mu[keep]

    def release(self, threshold: float) -> bool:
        """Release the bound with the most negative multiplier, if below ``-threshold``
        (scaled by its normal's length); True if one was released."""
        if not self.active or self.mu.min() >= -threshold:
            return False
        j = int(np.argmin(self.mu))
        del self.active[j]
        self.mu = np.delete(self.mu, j)
        return True
