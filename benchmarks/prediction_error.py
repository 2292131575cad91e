"""Prediction error vs look-ahead of the intent predictors on noisy arcs.

Usage: ``python benchmarks/prediction_error.py [--trials 300] [--noise 0.01] [--seed 0]``

Each trial draws an arc (speed 0.1-0.6 m/s, turn rate 0-30 deg/s either way,
random start and heading), samples it every 0.4 s (the camera period) up to a
random "now" between 2 and 8 s with Gaussian noise of std ``--noise`` per axis
(the default camera noise), predicts with every predictor configuration, and
records the error |prediction - truth| at several look-aheads past the newest
sample. Prints the median and 90th percentile per configuration and look-ahead.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from pursuit_ocp.scenario.config import IntentConfig
from pursuit_ocp.mission.intent import predict
from pursuit_ocp.scenario.motion import Arc

LOOKAHEADS = (0.4, 0.8, 1.6, 3.2, 6.4, 12.8)
CONFIGS = {
    "neville d1 w2": IntentConfig("neville", degree=1, window=2),
    "neville d1 w4": IntentConfig("neville", degree=1, window=4),
    "neville d2 w4 (default)": IntentConfig("neville", degree=2, window=4),
    "neville d2 w4 no guard": IntentConfig("neville", degree=2, window=4, horizon=1e9),
    "neville d2 w8": IntentConfig("neville", degree=2, window=8),
    "neville d3 w8": IntentConfig("neville", degree=3, window=8),
    "least-squares d1 w6": IntentConfig("least-squares", degree=1, window=6),
    "least-squares d2 w8": IntentConfig("least-squares", degree=2, window=8),
    "kalman q=0.05": IntentConfig("kalman", process_noise=0.05),
    "kalman q=0.5": IntentConfig("kalman", process_noise=0.5),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=300)
    ap.add_argument("--noise", type=float, default=0.01, help="camera noise std, m")
    ap.add_argument("--period", type=float, default=0.4, help="camera period, s")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    errors = {name: [] for name in CONFIGS}
    for _ in range(args.trials):
        law = Arc(
            start=tuple(rng.uniform(-2, 2, 2)),
            speed=float(rng.uniform(0.1, 0.6)),
            heading=float(rng.uniform(0, 2 * math.pi)),
            turn_rate=float(np.radians(rng.uniform(-30, 30))),
        )
        now = float(rng.uniform(2, 8))
        t = np.arange(0.0, now + 1e-9, args.period)
        z = law.position(t) + rng.normal(0, args.noise, (t.size, 2))
        tq = t[-1] + np.array(LOOKAHEADS)
        truth = law.position(tq)
        for name, cfg in CONFIGS.items():
            pred = predict(t, z, cfg)(tq)
            errors[name].append(np.hypot(*(pred - truth).T))
    head = " ".join(f"{h:>12.1f}" for h in LOOKAHEADS)
    print(
        f"prediction error [m], median / 90th percentile, {args.trials} noisy arcs "
        f"(noise {args.noise:g} m, period {args.period:g} s)"
    )
    print(f"{'look-ahead [s]':<26}{head}")
    for name, errs in errors.items():
        e = np.array(errs)
        cells = " ".join(
            f"{np.median(e[:, j]):5.3f}/{np.percentile(e[:, j], 90):6.3f}"
            for j in range(len(LOOKAHEADS))
        )
        print(f"{name:<26}{cells}")


if __name__ == "__main__":
    main()
