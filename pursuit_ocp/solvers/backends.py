"""The back ends of the direct method, by name, built once and cached.

:func:`get_transcription` is the one place that builds a solver of the direct
transcription: an NLP back end (:class:`~pursuit_ocp.solvers.transcription.DirectTranscription`
with one of :data:`~pursuit_ocp.solvers.transcription.SOLVERS`) or the condensed
Newton fast path (:class:`~pursuit_ocp.solvers.newton.CondensedNewton`); both offer
:class:`~pursuit_ocp.solvers.base.DirectSolver`.
"""

from __future__ import annotations

from ..scenario import registry
from .base import DirectSolver, cached_build
from .newton import CondensedNewton
from .transcription import SOLVERS, DirectTranscription

__all__ = [
    "get_transcription",
    "clear_transcriptions",
    "BACKENDS",
    "AUTO_BACKEND",
    "MARGIN_CONSTRAINTS",
    "TURN_RATE",
]

#: Every back end: the condensed Newton fast path and the NLP solvers.
BACKENDS = ("newton", *SOLVERS)
#: The back end ``backend='auto'`` uses: Newton on the condensed problem
#: (:mod:`pursuit_ocp.solvers.newton`) is 5-20x faster than IPOPT from the same guesses
#: (benchmarks/replan_speed.py) and reaches the same optimum; a guess it cannot
#: take (a standstill, a stall) is solved by IPOPT. fatrop, also faster than
#: IPOPT, was seen to never return from some cold random guesses.
AUTO_BACKEND = "newton"
registry.register("solver.backend", ("auto", *BACKENDS))
#: ``solver.margin_constraints``: the margins as hard node bounds and barriers (``hard``),
#: or the barriers only (``barrier-only``, the paper's formulation).
MARGIN_CONSTRAINTS = ("hard", "barrier-only")
registry.register("solver.margin_constraints", MARGIN_CONSTRAINTS)
#: ``solver.turn_rate``'s names (it also takes a number, rad/s): the turn term of
#: :meth:`~pursuit_ocp.model.problem.PursuitProblem.turn_cost`, which every back end
#: built with ``turn=True`` handles (:func:`~pursuit_ocp.model.problem.turn_limit_of`).
TURN_RATE = ("auto", "off")
registry.register("solver.turn_rate", TURN_RATE)


@cached_build(maxsize=32)
def _build(
    n_obstacles: int,
    nodes: int,
    safety_epsilon: float,
    tolerance: float,
    solver: str,
    hard_margins: bool,
    interruptible: bool,
    turn: bool,
) -> DirectSolver:
    if solver == "newton":
        return CondensedNewton(
            n_obstacles,
            nodes,
            safety_epsilon=safety_epsilon,
            tolerance=tolerance,
            hard_margins=hard_margins,
            turn=turn,
        )
    return DirectTranscription(
        n_obstacles,
        nodes,
        safety_epsilon=safety_epsilon,
        tolerance=tolerance,
        solver=solver,
        hard_margins=hard_margins,
        interruptible=interruptible,
        turn=turn,
    )


def get_transcription(
    n_obstacles: int,
    nodes: int,
    *,
    safety_epsilon: float = 1e-4,
    tolerance: float = 1e-8,
    solver: str = "ipopt",
    hard_margins: bool = True,
    interruptible: bool = False,
    turn: bool = False,
) -> tuple[DirectSolver, float]:
    """A built solver of the transcription, from the cache when one exists.

    Parameters
    ----------
    n_obstacles, nodes : int
        m and N.
    safety_epsilon, tolerance : float
        See :class:`~pursuit_ocp.solvers.transcription.DirectTranscription`.
    solver : {'ipopt', 'fatrop', 'sqp', 'newton'}
        An NLP back end of :data:`~pursuit_ocp.solvers.transcription.SOLVERS`, or
        'newton' for the condensed fast path
        (:class:`~pursuit_ocp.solvers.newton.CondensedNewton`, same ``solve``).
    hard_margins : bool, optional
        False for ``solver.margin_constraints: barrier-only``: no node margin bounds.
    interruptible : bool, optional
        IPOPT with an iteration callback, whose ``solve`` takes a ``stop`` (a deadline;
        a separate build from the plain one, which stays as it was). Ignored for 'newton'.
    turn : bool, optional
        With the turn term (``data.turn`` not None); its limits are parameters.

    Returns
    -------
    transcription : DirectTranscription or CondensedNewton
    build_time_s : float
        Time spent building for this call: 0 when it came from the cache.
    """
    return _build(
        int(n_obstacles),
        int(nodes),
        float(safety_epsilon),
        float(tolerance),
        solver,
        bool(hard_margins),
        bool(interruptible) and solver != "newton",
        bool(turn),
    )


def clear_transcriptions() -> None:
    """Forget every built solver, so the next :func:`get_transcription` builds again
    (e.g. to time building from scratch)."""
    _build.cache_clear()
