"""Coverage of the uncertainty-inflated margins (issue 13).

Usage: ``python benchmarks/uncertainty_coverage.py [--n 200] [--seed0 0] [--step 0.1]``

For each hard mission (:func:`pursuit_ocp.testing.hard_mission`, seeds ``seed0 ..
seed0 + n - 1``) the mission's own camera (:class:`pursuit_ocp.mission.SimulatedCamera`,
its noise, period and latency) measures every obstacle, and the mission's estimator
(:class:`pursuit_ocp.mission.foresight.Foresight`: the predictions and their
:class:`~pursuit_ocp.mission.uncertainty.Spread`) runs on what has been delivered. At every
replan time ``t = 0, T_u, 2 T_u, ...`` (``T_u = controller.replan_period``), each
obstacle's prediction is compared with its true position at the look-aheads
``t, t + step, ...`` up to ``controller.uncertainty_horizon`` past its newest sample (and
T_int): a true position is *covered* when it lies within the chance radius
(``controller.risk``) of the prediction. Prints the coverage against the nominal
``1 - risk`` in all, per motion class and per look-ahead band, and the mean radius.
Nothing here depends on the robot's path, so no mission is flown.
"""

from __future__ import annotations

import argparse
from collections import defaultdict

import numpy as np

from pursuit_ocp.mission import MeasurementHistory, SimulatedCamera
from pursuit_ocp.mission.foresight import Foresight
from pursuit_ocp.mission.uncertainty import chance_radius
from pursuit_ocp.testing import hard_mission


def mission_coverage(seed: int, step: float) -> list[tuple[str, float, bool, float]]:
    """``(motion class, look-ahead past the newest sample, covered, radius)`` rows."""
    sc = hard_mission(seed)
    ctl = sc.controller
    history = MeasurementHistory([o.name for o in sc.obstacles])
    foresight = Foresight(sc, history)
    camera = SimulatedCamera.from_scenario(sc)
    rows = []
    for t in np.arange(0.0, sc.mission.t_int - 1e-9, ctl.replan_period):
        history.collect(camera.take(float(t)))
        _, predictions = foresight.predictions()
        for o, pred, spread in zip(sc.obstacles, predictions, foresight.spreads()):
            end = min(sc.mission.t_int, pred.t_last + ctl.uncertainty_horizon)
            tq = np.arange(t, end + 1e-9, step)
            if tq.size == 0:
                continue
            err = np.hypot(*(pred(tq) - np.asarray(o.motion.position(tq))).T)
            radius = chance_radius(spread(tq), ctl.risk)
            kind = type(o.motion).__name__
            rows += [
                (kind, float(a), bool(e <= r), float(r))
                for a, e, r in zip(tq - pred.t_last, err, radius)
            ]
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=200, help="number of missions")
    ap.add_argument("--seed0", type=int, default=0, help="first mission seed")
    ap.add_argument("--step", type=float, default=0.1, help="look-ahead step, s")
    args = ap.parse_args()
    seeds = range(args.seed0, args.seed0 + args.n)
    rows = [r for seed in seeds for r in mission_coverage(seed, args.step)]
    risk = hard_mission(args.seed0).controller.risk
    covered = np.array([r[2] for r in rows])
    print(f"missions {args.n} (seeds {seeds[0]}-{seeds[-1]}), {covered.size} true positions")
    print(
        f"coverage {100 * covered.mean():.1f} % (nominal {100 * (1 - risk):.1f} %), "
        f"mean radius {np.mean([r[3] for r in rows]):.3f} m"
    )
    by_kind = defaultdict(list)
    for kind, _, ok, _ in rows:
        by_kind[kind].append(ok)
    for kind, oks in sorted(by_kind.items()):
        print(f"  {kind:<10} {100 * np.mean(oks):5.1f} % of {len(oks)}")
    for lo, hi in ((0.0, 0.5), (0.5, 1.0), (1.0, 1.6), (1.6, 99.0)):
        sel = [ok for _, a, ok, _ in rows if lo <= a < hi]
        rad = [r for _, a, _, r in rows if lo <= a < hi]
        if sel:
            print(
                f"  look-ahead {lo:.1f}-{hi:.1f} s: {100 * np.mean(sel):5.1f} % of {len(sel)}, "
                f"mean radius {np.mean(rad):.3f} m"
            )


if __name__ == "__main__":
    main()
