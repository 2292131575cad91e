"""Polynomial arithmetic of the predictors (:mod:`pursuit_ocp.mission.intent`).

* :func:`neville` -- Neville--Aitken's scheme: the interpolating polynomial through
  nodes, and its derivative, at query times;
* :func:`horner` -- polynomials from their coefficients, as numpy's ``polyval``;
* :func:`clamp` -- ``np.clip``'s values without its dispatch.

A prediction is evaluated thousands of times a mission, on arrays of 1-400 times: these
are written for that. Units: whatever the arguments carry (s, m).
"""

from __future__ import annotations

from typing import Literal, Union, overload

import numpy as np
import numpy.typing as npt

from ..model.solution import FloatArray

__all__ = ["neville", "horner", "clamp"]


@overload
def neville(
    t_nodes: npt.ArrayLike,
    y_nodes: npt.ArrayLike,
    t: npt.ArrayLike,
    *,
    derivative: Literal[False] = ...,
) -> FloatArray: ...
@overload
def neville(
    t_nodes: npt.ArrayLike, y_nodes: npt.ArrayLike, t: npt.ArrayLike, *, derivative: Literal[True]
) -> tuple[FloatArray, FloatArray]: ...
@overload
def neville(
    t_nodes: npt.ArrayLike, y_nodes: npt.ArrayLike, t: npt.ArrayLike, *, derivative: bool
) -> Union[FloatArray, tuple[FloatArray, FloatArray]]: ...
def neville(
    t_nodes: npt.ArrayLike, y_nodes: npt.ArrayLike, t: npt.ArrayLike, *, derivative: bool = False
) -> Union[FloatArray, tuple[FloatArray, FloatArray]]:
    """Evaluate the interpolating polynomial through the nodes by Neville's scheme.

    ``P[i, i+j](t) = ((t - t_{i+j}) P[i, i+j-1](t) + (t_i - t) P[i+1, i+j](t))
    / (t_i - t_{i+j})``, vectorised over the query times; with ``derivative``
    the same recursion differentiated gives ``dP/dt``.

    Parameters
    ----------
    t_nodes : array_like, shape (k,)
        Distinct node times, s.
    y_nodes : array_like, shape (k, d)
        Node values (e.g. d = 2 positions, m).
    t : array_like, shape (n,)
        Query times, s.
    derivative : bool
        Also return the time derivative.

    Returns
    -------
    values : ndarray, shape (n, d)
    rates : ndarray, shape (n, d)
        Only with ``derivative``; units of ``y`` per second.
    """
    tn = np.asarray(t_nodes, dtype=float)
    y = np.asarray(y_nodes, dtype=float)
    tq = np.asarray(t, dtype=float)[None, :, None]  # (1, n, 1)
    P = np.broadcast_to(y[:, None, :], (tn.size, tq.shape[1], y.shape[1])).copy()
    D = np.zeros_like(P)
    for j in range(1, tn.size):
        lo, hi = tn[:-j, None, None], tn[j:, None, None]  # t_i, t_{i+j}
        a, b = tq - hi, lo - tq
        if derivative:
            D = (P[:-1] - P[1:] + a * D[:-1] + b * D[1:]) / (lo - hi)
        P = (a * P[:-1] + b * P[1:]) / (lo - hi)
    return (P[0], D[0]) if derivative else P[0]


def clamp(t: FloatArray, lo: float, hi: float) -> FloatArray:
    """``t`` clipped to ``[lo, hi]``: ``np.clip``'s values, without its dispatch (a
    prediction is evaluated thousands of times a mission, on arrays of 1-400 times)."""
    return np.minimum(np.maximum(t, lo), hi)


def horner(s: FloatArray, coef: FloatArray) -> FloatArray:
    """The polynomials with coefficients ``coef`` (k, d), lowest degree first, at ``s``
    (n,): shape (n, d). ``numpy.polynomial.polynomial.polyval(s, coef).T`` computed in
    the same order (the same values, bit for bit), without its argument handling."""
    c = coef[:, :, None]  # (k, d, 1)
    out: FloatArray = c[-1] + s * 0.0
    for i in range(2, c.shape[0] + 1):
        out = c[-i] + out * s
    transposed: FloatArray = out.T
    return transposed
