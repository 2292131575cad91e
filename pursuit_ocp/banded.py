"""Merging nodes of a block-tridiagonal problem: the standstill active set of the Newton path.

The condensed problem's variables are the interior nodes ``p_1 .. p_N-1``
(2 each), its Hessian a symmetric band of half-width 3 (2x2 blocks on and
next to the diagonal), in LAPACK's lower band storage ``ab[i - j, j] = H[i, j]``.
A *standing* interval k forces ``p_k+1 = p_k``: consecutive nodes joined by
standing intervals move as one (a *group*), and nodes joined to an end point
(``p_0`` or ``p_N``) do not move at all. :class:`Grouping` maps the problem to
the groups' variables (one 2-vector per free group) and back; the reduced
Hessian ``E^T H E`` is block tridiagonal again, so the same band solver applies.
"""
from __future__ import annotations

import numpy as np

__all__ = ["Grouping"]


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
        N = standing.size
        # Node i (0..N) starts a new run unless interval i-1 stands.
        run = np.cumsum(np.concatenate([[True], ~standing]))    # run id of nodes 0..N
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
        # Pairs (a, a+1) of free nodes in the same group, and in consecutive groups.
        a = np.arange(N - 2)
        ga, gb = self.group[:-1], self.group[1:]
        self._inner = a[(ga >= 0) & (ga == gb)]
        self._across = a[(ga >= 0) & (gb == ga + 1)]

    def reduce(self, v: np.ndarray) -> np.ndarray:
        """``E^T v``: per-node 2-vectors (2(N-1),) summed per group, (2 n_groups,)."""
        nodes = v.reshape(-1, 2)[self._free_nodes]
        return np.add.reduceat(nodes, self._starts, axis=0).ravel() if nodes.size else \
            np.zeros(0)

    def expand(self, z: np.ndarray) -> np.ndarray:
        """``E z``: each free node moves with its group; tied nodes do not move."""
        out = np.zeros((self.group.size, 2))
        out[self._free_nodes] = z.reshape(-1, 2)[self.group[self._free_nodes]]
        return out.ravel()

    def reduce_band(self, band: np.ndarray) -> np.ndarray:
        """``E^T H E`` in lower band storage, shape (4, 2 n_groups)."""
        n = band.shape[1] // 2
        D = np.empty((n, 2, 2))                  # node diagonal blocks
        D[:, 0, 0], D[:, 1, 1] = band[0, 0::2], band[0, 1::2]
        D[:, 1, 0] = D[:, 0, 1] = band[1, 0::2]
        C = np.empty((n - 1, 2, 2))              # C[a] = H[node a+1, node a]
        C[:, 0, 0], C[:, 0, 1] = band[2, 0:-2:2], band[1, 1:-2:2]
        C[:, 1, 0], C[:, 1, 1] = band[3, 0:-2:2], band[2, 1:-2:2]
        k = self.n_groups
        Dg = np.zeros((k, 2, 2))
        free = self._free_nodes
        np.add.at(Dg, self.group[free], D[free])
        inner = self._inner
        np.add.at(Dg, self.group[inner], C[inner] + C[inner].transpose(0, 2, 1))
        Cg = np.zeros((max(k - 1, 0), 2, 2))
        across = self._across
        Cg[self.group[across]] = C[across]
        out = np.zeros((4, 2 * k))
        out[0, 0::2], out[0, 1::2], out[1, 0::2] = Dg[:, 0, 0], Dg[:, 1, 1], Dg[:, 1, 0]
        if k > 1:
            out[2, 0:-2:2], out[1, 1:-2:2] = Cg[:, 0, 0], Cg[:, 0, 1]
            out[3, 0:-2:2], out[2, 1:-2:2] = Cg[:, 1, 0], Cg[:, 1, 1]
        return out
