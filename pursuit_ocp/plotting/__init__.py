"""Figures of plans, closed-loop missions, method comparisons and sweeps, and replays.

The only package of :mod:`pursuit_ocp` that uses matplotlib. It imports it
lazily inside the functions, drawing on a bare :class:`matplotlib.figure.Figure`
with the Agg canvas: no pyplot state and no global backend switch, so importing
the package never needs a display.

* :mod:`.plan` -- :func:`plot_plan` (the paper's Fig. 4);
* :mod:`.mission` -- :func:`plot_mission` (Fig. 8) and :func:`animate_mission` (GIF);
* :mod:`.compare` -- :func:`plot_comparison` (Figs. 9-11);
* :mod:`.sweep` -- :func:`plot_sweep_guideline` (Fig. 3) and :func:`plot_pareto`;
* :mod:`.drawing` -- the colours and drawing steps they share.
"""

from .compare import plot_comparison
from .mission import animate_mission, plot_mission
from .plan import plot_plan
from .sweep import plot_pareto, plot_sweep_guideline

__all__ = [
    "plot_plan",
    "plot_mission",
    "animate_mission",
    "plot_comparison",
    "plot_sweep_guideline",
    "plot_pareto",
]
