"""IPOPT's iteration callback that ends a solve on request: how a budget
(:mod:`pursuit_ocp.planning.budget`) stops an IPOPT solve of
:class:`~pursuit_ocp.solvers.transcription.DirectTranscription` built with
``interruptible=True`` (status ``User_Requested_Stop``, the iterate so far returned).
"""

from __future__ import annotations

from typing import Any, Callable

import casadi as ca

__all__ = ["StopCallback"]


class StopCallback(ca.Callback):
    """IPOPT's iteration callback: ``stop(k)`` (set per solve, ``k`` counting from 1)
    True ends the solve (``User_Requested_Stop``); without ``stop`` it never does."""

    def __init__(self, nx: int, ng: int, np_: int):
        ca.Callback.__init__(self)
        self._sizes = {"x": nx, "lam_x": nx, "g": ng, "lam_g": ng, "lam_p": np_, "f": 1}
        self.stop: Callable[[int], bool] | None = None
        self.calls = 0
        self.construct("pursuit_stop", {})

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self._sizes[ca.nlpsol_out(i)])

    def eval(self, arg: Any) -> list[float]:
        self.calls += 1
        return [1.0 if self.stop is not None and self.stop(self.calls) else 0.0]
