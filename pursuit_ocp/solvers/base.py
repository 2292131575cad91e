"""What every back end shares: the solution record, the speed cap, the sampled
reference and the cache of built solvers.

:class:`RawSolution` is one solve of the direct transcription (by an NLP back end
of :mod:`pursuit_ocp.solvers.transcription` or by the Newton fast path of
:mod:`pursuit_ocp.solvers.newton`); :class:`DirectPlan` is the
:class:`~pursuit_ocp.model.solution.PlanResult` the multi-start search
(:func:`~pursuit_ocp.planning.multistart.plan_direct`) makes of them.
:func:`cached_build` is the one cache of built solvers (CasADi functions are
expensive to build and cheap to call): the direct transcriptions
(:func:`~pursuit_ocp.solvers.backends.get_transcription`), the PMP systems
(:func:`~pursuit_ocp.solvers.pmp.pmp_system`) and the ICQO transcriptions.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Callable, Hashable, Optional, Protocol, TypeVar, cast

import numpy as np

from ..model.problem import ProblemData
from ..model.solution import PlanResult

__all__ = [
    "RawSolution",
    "DirectPlan",
    "DirectSolver",
    "SIGMA_MAX",
    "reference_samples",
    "cached_build",
]

#: The speed cap as a fraction of v_max, ``v <= SIGMA_MAX v_max``: the velocity barrier
#: ``-log(v_max - v)`` of eq. (4) stays finite on every admissible speed.
SIGMA_MAX = 1.0 - 1e-6


@dataclass(frozen=True)
class RawSolution:
    """One NLP solve. Arrays: ``X`` (2, N+1) m; ``V``, ``Theta`` (N,);
    ``S`` (m, N) m^2; ``lam_dyn`` (2, N), multipliers of the dynamics
    constraints ``p_{k+1} - p_k - h f_k = 0``; ``lam_g``, all constraint
    multipliers (for warm starts); ``failover``, when not empty, why the
    fast path handed this start to this solver; ``evaluations``, for the Newton
    back end, what it evaluated (:class:`~pursuit_ocp.solvers.work.Evaluations`:
    ``fgh, f, factorizations, held`` counts and ``units``, its work units), else None;
    ``interior``, for the Newton back end, whether ``X`` is strictly inside the true
    domain (every margin and speed bound of the problem holds, converged or not: its
    iterates never leave it once entered)."""

    X: np.ndarray
    V: np.ndarray
    Theta: np.ndarray
    S: np.ndarray
    cost: float
    lam_dyn: np.ndarray
    lam_g: np.ndarray
    status: str
    success: bool
    iterations: int
    solve_time_s: float
    solver: str = "ipopt"
    failover: str = ""
    evaluations: Optional[dict] = None
    interior: bool = False


@dataclass(frozen=True, kw_only=True)
class DirectPlan(PlanResult):
    """A :class:`~pursuit_ocp.model.solution.PlanResult` of the direct method
    (``method='direct'``), with the solves it was chosen from.

    Attributes
    ----------
    raw : RawSolution or None
        The chosen solve (node positions X (2, N+1) m, controls, NLP multipliers
        ``lam_dyn`` (2, N)); None when every solve produced non-finite values.
    starts : tuple of RawSolution
        Every solve of the search, in order, coarse-grid ones included, each with its
        ``solver`` and ``failover``.
    labels : tuple of str
        The labels of the guesses solved last (:class:`~pursuit_ocp.planning.initial.Guess`).
    deadline : str
        '' unless a budget stopped the search (:mod:`pursuit_ocp.planning.budget`): then
        how far it got (starts launched of those planned); the plan is the best so far.
    interior : bool
        With ``success`` False and a ``deadline``: the trajectory is the cheapest Newton
        iterate strictly inside the true domain (``raw.interior``): unconverged, but it
        keeps every margin and speed bound of the problem at its nodes and midpoints.
    """

    raw: Optional[RawSolution]
    starts: tuple[RawSolution, ...]
    labels: tuple[str, ...]
    deadline: str = ""
    interior: bool = False


class DirectSolver(Protocol):
    """What every back end of the direct transcription offers (NLP or Newton).

    Attributes
    ----------
    n_obstacles, nodes : int
        m and N of the built problem.
    solver : str
        The back end's name ('ipopt', 'fatrop', 'sqp', 'newton').
    build_time_s : float
        Seconds its construction took.
    """

    n_obstacles: int
    nodes: int
    solver: str
    build_time_s: float

    def reference(self, data: ProblemData) -> np.ndarray:
        """Target and obstacle positions on the half-grid, shape (2(1+m), 2N+1), m."""

    def solve(
        self,
        data: ProblemData,
        X0: np.ndarray,
        V0: np.ndarray,
        Theta0: np.ndarray,
        *,
        reference: Optional[np.ndarray] = None,
        lam_g: Optional[np.ndarray] = None,
    ) -> RawSolution:
        """Solve from a guess: positions X0 (2, N+1) m, speeds V0 (N,) m/s, headings
        Theta0 (N,) rad."""


def reference_samples(data: ProblemData, nodes: int) -> np.ndarray:
    """Target and obstacle positions on the half-grid ``t0 + j h / 2``, j = 0..2N.

    Returns
    -------
    ndarray, shape (2(1+m), 2N+1)
        Rows: target x, y, then obstacle i at rows 2+2i, 3+2i (m); even
        columns are the nodes, odd ones the interval midpoints.
    """
    tg = np.linspace(data.t0, data.t_final, 2 * nodes + 1)
    rows = [np.asarray(data.target(tg)).T]
    rows += [o.T for o in data.obstacle_positions(tg)]
    return np.vstack(rows)


class _HasBuildTime(Protocol):
    @property
    def build_time_s(self) -> float:
        """Seconds the object's construction took."""


Built = TypeVar("Built", bound=_HasBuildTime)
_Built_co = TypeVar("_Built_co", bound=_HasBuildTime, covariant=True)


class CachedBuilder(Protocol[_Built_co]):
    """What :func:`cached_build` makes of a builder: ``get(*args) -> (obj, build_time_s)``
    with ``cache_clear()``."""

    def __call__(self, *args: Hashable) -> tuple[_Built_co, float]: ...

    def cache_clear(self) -> None: ...


def cached_build(maxsize: int) -> Callable[[Callable[..., Built]], CachedBuilder[Built]]:
    """Decorate a builder so that it is cached and reports what building cost.

    The decorated ``build(*args)`` must return an object with a ``build_time_s``
    attribute (seconds); arguments must be hashable.

    Parameters
    ----------
    maxsize : int
        Most built objects kept (least recently used dropped first).

    Returns
    -------
    callable
        ``get(*args) -> (obj, build_time_s)``: ``build_time_s`` is the object's own
        build time when this call built it, 0 when it came from the cache. It has
        ``cache_clear()``.
    """

    def decorate(build: Callable[..., Built]) -> CachedBuilder[Built]:
        cached = functools.lru_cache(maxsize=maxsize)(build)

        @functools.wraps(build)
        def get(*args: Hashable) -> tuple[Built, float]:
            hits = cached.cache_info().hits
            built = cached(*args)
            return built, (0.0 if cached.cache_info().hits > hits else built.build_time_s)

        # A function carrying an attribute: mypy knows no such callable, hence the
        # ignore and the cast to the Protocol that describes it.
        get.cache_clear = cached.cache_clear  # type: ignore[attr-defined]
        return cast(CachedBuilder[Built], get)

    return decorate
