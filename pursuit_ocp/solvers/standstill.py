"""The standstill active set of the Newton path (:mod:`pursuit_ocp.solvers.newton`).

The condensed problem's variables are the interior nodes ``p_1 .. p_N-1``
(2 each), its Hessian a symmetric band of half-width 3 (2x2 blocks on and
next to the diagonal; 5 with the turn term, blocks two nodes apart too), in LAPACK's
lower band storage ``ab[i - j, j] = H[i, j]``.
A *standing* interval k forces ``p_k+1 = p_k``: consecutive nodes joined by
standing intervals move as one (a *group*), and nodes joined to an end point
(``p_0`` or ``p_N``) do not move at all. :class:`Grouping` maps the problem to
the groups' variables (one 2-vector per free group) and back; the reduced
Hessian ``E^T H E`` has the same band again, so the same band solver applies.

The rest changes the set: :func:`merged` makes intervals stand,
:func:`releases` finds the standing ones that would rather move (the
subgradient test of the kink of ``|p_k+1 - p_k|`` at 0) and :func:`split`
releases one; :func:`standing_multipliers` and :func:`headings` complete a
solution on its standing intervals. Node arrays are ``X`` (2, N+1), m;
``standing`` is a bool array (N,).
"""

from __future__ import annotations

import numpy as np

__all__ = ["Grouping", "runs", "merged", "releases", "split", "standing_multipliers", "headings"]

_R, _C = np.array([0, 0, 1, 1]), np.array([0, 1, 0, 1])  # the entries (r, c) of a 2x2 block


class Grouping:
    """Nodes merged along standing intervals.

    Parameters
    ----------
    standing : array_like of bool, shape (N,)
        Interval k stands still (``p_k+1 = p_k``).

    Attributes
    ----------
    group : ndarray of int, shape (N-1,)
        Group of each interior node, -1 when it is tied to an end point.
    n_groups : int
        Free groups (the reduced problem has ``2 * n_groups`` variables).
    """

    def __init__(self, standing):
        standing = np.asarray(standing, dtype=bool)
        # Node i (0..N) starts a new run unless interval i-1 stands.
        run = np.cumsum(np.concatenate([[True], ~standing]))  # run id of nodes 0..N
        run_of_interior = run[1:-1]
        tied = (run_of_interior == run[0]) | (run_of_interior == run[-1])
        ids, group = np.unique(np.where(tied, -1, run_of_interior), return_inverse=True)
        offset = 1 if ids.size and ids[0] == -1 else 0
        self.group = np.where(tied, -1, group - offset)
        self.n_groups = int(ids.size - offset)
        self.standing = standing
        free = self.group >= 0
        self._free_nodes = np.flatnonzero(free)
        # Free nodes are consecutive within a group: the first of each, for reduceat.
        g = self.group[free]
        self._starts = np.flatnonzero(np.concatenate([[True], g[1:] != g[:-1]]))
        self._plans: dict[tuple[int, ...], tuple] = {}  # reduce_band's, by band shape

    def reduce(self, v: np.ndarray) -> np.ndarray:
        """``E^T v``: per-node 2-vectors (2(N-1),) summed per group, (2 n_groups,)."""
        nodes = v.reshape(-1, 2)[self._free_nodes]
        return np.add.reduceat(nodes, self._starts, axis=0).ravel() if nodes.size else np.zeros(0)

    def expand(self, z: np.ndarray) -> np.ndarray:
        """``E z``: each free node moves with its group; tied nodes do not move."""
        out = np.zeros((self.group.size, 2))
        out[self._free_nodes] = z.reshape(-1, 2)[self.group[self._free_nodes]]
        return out.ravel()

    def reduce_band(self, band: np.ndarray) -> np.ndarray:
        """``E^T H E`` in lower band storage, the shape of ``band``'s rows: (4, 2 n_groups)
        for a block tridiagonal H, (6, 2 n_groups) for a block pentadiagonal one (groups
        are runs of consecutive nodes, so the reduced matrix keeps the band)."""
        plan = self._plans.get(band.shape)
        if plan is None:  # once per band shape: every Newton step of a set reuses it
            plan = self._plans[band.shape] = self._reduction(band.shape)
        src, dst, shape = plan
        size = shape[0] * shape[1]
        return np.bincount(dst, weights=band.ravel()[src], minlength=size).reshape(shape)

    def _reduction(self, shape: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray, tuple]:
        """``E^T H E`` as a sum: the entries ``src`` of a band of ``shape`` that add up
        into the entries ``dst`` of the reduced band (its shape the third item).

        Block ``H[node a+j, node a]`` (entries ``(r, c)``) adds into the reduced block
        ``q = group(a+j) - group(a)`` below the diagonal of ``group(a)``; a group's own
        block (q = 0) also gets the transpose of its off-diagonal ones (j > 0), and keeps
        only its lower triangle."""
        levels, n, k = shape[0] // 2, shape[1] // 2, self.n_groups
        cols = shape[1]
        src, dst = [], []
        for j in range(levels):
            ga, gb = self.group[: n - j], self.group[j:]
            a = np.flatnonzero((ga >= 0) & (gb >= 0))
            q, g = gb[a] - ga[a], 2 * ga[a]
            if j == 0:  # a node's own block, its stored lower triangle: (0,0), (1,0), (1,1)
                lower = np.array([0, 1, 0])[:, None]  # r - c
                c = np.array([0, 0, 1])[:, None]
                src.append((lower * cols + c + 2 * a).ravel())
                dst.append((lower * 2 * k + c + g).ravel())
                continue
            r, c = _R[:, None], _C[:, None]  # the entries (r, c) of H[node a+j, node a]
            entries = (2 * j + r - c) * cols + c + 2 * a  # at H[2(a+j)+r, 2a+c]
            own = q == 0  # into the group's own block: the lower of (r, c) and (c, r)
            hi, lo = np.maximum(r, c), np.minimum(r, c)
            into = np.where(own, (hi - lo) * 2 * k + lo + g, (2 * q + r - c) * 2 * k + c + g)
            src += [entries.ravel(), entries[::3, own].ravel()]  # diagonal entries twice
            dst += [into.ravel(), into[::3, own].ravel()]
        return np.concatenate(src), np.concatenate(dst), (shape[0], 2 * k)


def runs(standing: np.ndarray) -> list[tuple[int, int]]:
    """Maximal runs ``(first, last)`` of standing intervals."""
    edges = np.diff(np.concatenate([[0], standing.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1))


def merged(X: np.ndarray, standing: np.ndarray) -> np.ndarray:
    """Nodes joined by standing intervals put on one point (an end point if tied to one)."""
    if not standing.any():
        return X
    X = X.copy()
    N = X.shape[1] - 1
    for first, last in runs(standing):
        nodes = slice(first, last + 2)
        if first == 0:
            X[:, nodes] = X[:, [0]]
        elif last == N - 1:
            X[:, nodes] = X[:, [N]]
        else:
            X[:, nodes] = X[:, nodes].mean(axis=1, keepdims=True)
    return X


def releases(grad: np.ndarray, standing: np.ndarray, threshold: float, per_run: int = 3) -> list:
    """Standing intervals that would rather move: ``(k, unit direction)``, ascending k.

    Splitting run ``first..last`` at interval k moves the nodes after it
    (before it, when the run ends at p_N) by δ: the rest of the cost changes
    by ``G . δ`` (G the sum of their gradients), the interval's velocity
    barrier by ``w_v |δ| / v_max``. It pays to move when ``|G| > w_v / v_max``.
    At most ``per_run`` intervals of a run, the most violated, are listed.
    """
    if not standing.any():
        return []
    g = np.vstack([np.zeros(2), grad.reshape(-1, 2), np.zeros(2)])  # nodes 0..N
    N = standing.size
    out = []
    for first, last in runs(standing):
        if first == 0 and last == N - 1:
            continue
        if last < N - 1:  # nodes k+1..last+1 move
            G = np.cumsum(g[first + 1 : last + 2][::-1], axis=0)[::-1]
            ks = np.arange(first, last + 1)
            sign = 1.0
        else:  # tied to p_N: nodes first..k move
            G = np.cumsum(g[first : last + 1], axis=0)
            ks = np.arange(first, last + 1)
            sign = -1.0
        size = np.hypot(*G.T)
        violated = np.flatnonzero(size > threshold * (1 + 1e-6))
        # The most violated few: releasing a whole long run at once sends many intervals
        # crawling, and a crawling interval is made to stand again.
        for j in sorted(violated[np.argsort(-size[violated])][:per_run]):
            out.append((int(ks[j]), -G[j] / size[j] * sign))
    return out


def split(X: np.ndarray, standing: np.ndarray, k: int, delta: np.ndarray) -> np.ndarray:
    """Release interval k: move the nodes on its free side (see :func:`releases`) by δ.

    ``delta`` is the displacement of p_k+1 relative to p_k. Several releases of
    one round are applied one after the other with the same ``standing``
    (the round's, before any of them): each then opens its interval by its own δ.
    """
    X = X.copy()
    N = standing.size
    last = k
    while last + 1 < N and standing[last + 1]:
        last += 1
    first = k
    while first > 0 and standing[first - 1]:
        first -= 1
    if last < N - 1:
        X[:, k + 1 : last + 2] += delta[:, None]
    else:
        X[:, first : k + 1] -= delta[:, None]
    return X


def standing_multipliers(lam, dl_dmid, standing, h) -> np.ndarray:
    """Dynamics multipliers on standing intervals, where the closed form of moving ones
    does not hold (the bound v >= 0 is active): from stationarity in the nodes,
    ``lam_k = lam_k-1 + h dl_k/dmid``, forwards from a moving interval, else backwards."""
    lam = lam.copy()
    known = ~standing
    for k in range(1, standing.size):
        if standing[k] and known[k - 1]:
            lam[:, k] = lam[:, k - 1] + h * dl_dmid[:, k]
            known[k] = True
    for k in range(standing.size - 2, -1, -1):
        if not known[k] and known[k + 1]:
            lam[:, k] = lam[:, k + 1] - h * dl_dmid[:, k + 1]
            known[k] = True
    return lam


def headings(dX: np.ndarray, standing: np.ndarray) -> np.ndarray:
    """Headings of the intervals; a standing one faces where the motion goes next."""
    theta = np.arctan2(dX[1], dX[0])
    if standing.any() and not standing.all():
        idx = np.where(~standing, np.arange(standing.size), standing.size)
        nxt = np.minimum.accumulate(idx[::-1])[::-1]  # next moving interval
        prev = np.maximum.accumulate(np.where(~standing, np.arange(standing.size), -1))
        nxt = np.where(nxt < standing.size, nxt, prev)  # none ahead: the last one
        theta = theta[nxt]
    # np.unwrap's result (jumps over pi taken out), at a fraction of its cost.
    theta[1:] -= 2 * np.pi * np.cumsum(np.round(np.diff(theta) / (2 * np.pi)))
    return theta
