"""The paper's claims of Sec. 5.2 (Ex. 3a, Table II; Ex. 3b, Table III) and its Ex. 2(a)
numbers, measured in both margin modes.

Every claim is measured on the open-loop plans of the shipped scenarios, as the paper's
Ex. 3a and 3b are, once with ``solver.margin_constraints: hard`` (the toolkit's default) and
once with ``barrier-only`` (the paper's formulation), and in closed loop where a shipped
scenario flies it (``ex3a-closed-loop-*``, ``ex3b-config3-closed-loop``). A "collision" in
the paper's sense is a breach of the MSM: an obstacle's ``msm`` below its margin.

The Example 2(a) search tries readings of the paper's geometry (the obstacle's heading
convention, the obstacle's clock shifted -- starting earlier or later --, the 'fast' v_max at
2 m/s, the MSM read between the bodies' surfaces) for one that reproduces its numbers:
w_b 0.2 at v_max 1.8 collides, w_b 0.8 keeps an MSM of 0.96 m, v_max 1.3 keeps 0.73 m.

Usage::

    python benchmarks/claims_sec52.py            # both tables, Markdown, ~3 min on 2 cores
    python benchmarks/claims_sec52.py --no-search
"""

from __future__ import annotations

import argparse
import copy
import itertools
import math
import sys
from pathlib import Path
from typing import Any

from pursuit_ocp.app import run_scenario
from pursuit_ocp.evaluation.metrics import compute_metrics
from pursuit_ocp.planning.plan import plan
from pursuit_ocp.scenario.loader import scenario_from_dict
from pursuit_ocp.scenario.yaml_io import read_yaml

ROOT = Path(__file__).resolve().parent.parent

MODES = ("hard", "barrier-only")


def scenario_data(name: str, mode: str) -> dict[str, Any]:
    """A shipped scenario's data with ``solver.margin_constraints`` set."""
    data = copy.deepcopy(read_yaml(ROOT / "scenarios" / f"{name}.yaml", "a scenario"))
    data.setdefault("solver", {})["margin_constraints"] = mode
    return data


def measure(data: dict[str, Any]) -> dict[str, Any]:
    """The metrics of a scenario's plan (open loop) or mission (closed loop)."""
    scenario = scenario_from_dict(data)
    if scenario.closed_loop:
        metrics = run_scenario(scenario).metrics
    else:
        result = plan(scenario)
        metrics = compute_metrics(result.trajectory, scenario)
    names = [o.name for o in scenario.obstacles]
    return {
        "rmste": metrics.rmste,
        "ce": metrics.ce,
        "msm": [metrics.msm[n] for n in names],
        "margin": [o.margin for o in scenario.obstacles],
        "t_ca": [metrics.closest_approach[n] for n in names],
        "breach": [metrics.msm[n] < o.margin for n, o in zip(names, scenario.obstacles)],
    }


def _msm(m: dict[str, Any]) -> str:
    return "/".join(f"{v:.3f}" for v in m["msm"])


def _verdict(checks: list[bool]) -> str:
    hits = sum(checks)
    return (
        "yes"
        if hits == len(checks)
        else ("no" if hits == 0 else f"partly ({hits} of {len(checks)})")
    )


def ex3a_rows(mode: str, closed: bool) -> list[tuple[str, str, str, str]]:
    """Table II's claims on ex3a (v_max 0.8, 1.2, 1.8; obstacles static, moving)."""
    stem = "ex3a-closed-loop" if closed else "ex3a-velocity-barrier"
    where = f"Ex. 3a, {'closed loop' if closed else 'open-loop plans'}, {mode}"
    m = {v: measure(scenario_data(f"{stem}-{v}", mode)) for v in ("08", "12", "18")}
    fast, mid, slow = m["18"], m["12"], m["08"]
    rows = [
        (
            "v_max +20 % (1.8 m/s) collides with the static obstacle at t = 2.78 s",
            where,
            f"msm static/moving {_msm(fast)} m (margins 0.2); closest to static at "
            f"{fast['t_ca'][0]:.2f} s",
            _verdict([fast["breach"][0]]),
        ),
        (
            "v_max 0.8 m/s collides with the moving obstacle at t = 4.4 s",
            where,
            f"msm {_msm(slow)} m; closest to moving at {slow['t_ca'][1]:.2f} s",
            _verdict([slow["breach"][1]]),
        ),
        (
            "v_max -20 % (1.2 m/s) avoids both obstacles",
            where,
            f"msm {_msm(mid)} m",
            _verdict([not any(mid["breach"])]),
        ),
    ]
    safe = sorted((float(k) / 10, v) for k, v in m.items() if not any(v["breach"]))
    if len(safe) >= 2:
        ordered_r = all(a[1]["rmste"] <= b[1]["rmste"] for a, b in zip(safe, safe[1:]))
        ordered_c = all(a[1]["ce"] <= b[1]["ce"] for a, b in zip(safe, safe[1:]))
        text = "; ".join(f"v_max {v:g}: RMSTE {x['rmste']:.3f}, CE {x['ce']:.2f}" for v, x in safe)
        rows.append(
            (
                "Without a collision, a lower barrier gives lower RMSTE and CE",
                where,
                text,
                _verdict([ordered_r, ordered_c]),
            )
        )
    else:
        rows.append(
            (
                "Without a collision, a lower barrier gives lower RMSTE and CE",
                where,
                "fewer than two collision-free barriers",
                "no",
            )
        )
    return rows


def ex3b_rows(mode: str) -> list[tuple[str, str, str, str]]:
    """Table III's orderings on the open-loop plans of ex3b-config1..7."""
    where = f"Ex. 3b, open-loop plans, {mode}"
    c = {k: measure(scenario_data(f"ex3b-config{k}", mode)) for k in range(1, 8)}

    def line(*ks: int) -> str:
        return "; ".join(
            f"{k}: RMSTE {c[k]['rmste']:.3f}, CE {c[k]['ce']:.2f}, msm {_msm(c[k])}" for k in ks
        )

    smaller = [a < b for a, b in zip(c[2]["msm"], c[1]["msm"])]
    larger = [a > b for a, b in zip(c[3]["msm"], c[2]["msm"])]
    return [
        (
            "Config 2 tracks better than 1 but with smaller margins",
            where,
            line(1, 2),
            _verdict([c[2]["rmste"] < c[1]["rmste"], all(smaller)]),
        ),
        (
            "Config 3: much lower RMSTE and larger margins than 2, at a higher CE",
            where,
            line(2, 3),
            _verdict([c[3]["rmste"] < 0.8 * c[2]["rmste"], all(larger), c[3]["ce"] > c[2]["ce"]]),
        ),
        (
            "Config 4 (equal high weights, v_max 1.8) is unsafe",
            where,
            line(4),
            _verdict([any(c[4]["breach"])]),
        ),
        (
            "Configs 5, 6: the lower barrier (6) has larger margins and lower CE, higher RMSTE",
            where,
            line(5, 6),
            _verdict(
                [
                    min(c[6]["msm"]) > min(c[5]["msm"]),
                    c[6]["ce"] < c[5]["ce"],
                    c[6]["rmste"] > c[5]["rmste"],
                ]
            ),
        ),
        ("Config 7 (both weights low) collides", where, line(7), _verdict([any(c[7]["breach"])])),
    ]


def closed_3b_rows(mode: str) -> list[tuple[str, str, str, str]]:
    """The one closed-loop flight of an Ex. 3b configuration."""
    m = measure(scenario_data("ex3b-config3-closed-loop", mode))
    return [
        (
            "Config 3 keeps both margins",
            f"Ex. 3b config 3, closed loop, {mode}",
            f"msm {_msm(m)} m, RMSTE {m['rmste']:.3f}, CE {m['ce']:.2f}",
            _verdict([not any(m["breach"])]),
        )
    ]


# ---------------------------------------------------------------- Ex. 2(a)

PAPER_2A = {"collide": None, "steer": 0.96, "slow": 0.73}


def ex2a_reading(heading: float, offset: float, v_fast: float) -> dict[str, Any]:
    """Ex. 2a with the obstacle heading ``heading`` deg (from +x), its clock shifted by
    ``offset`` s (> 0: it is that much further along its path at t = 0, as if it had
    started earlier; < 0: it stands ``-offset`` s before it moves), and the 'fast' barrier
    ``v_fast`` m/s: the three cases' msm (barrier-only), or an error's name."""
    base = scenario_data("ex2a-transverse", "barrier-only")
    h = math.radians(heading)
    start = [7.0 + 2.0 * max(offset, 0.0) * math.cos(h), 2.0 * max(offset, 0.0) * math.sin(h)]
    line = {"type": "linear", "speed": 2.0, "heading_deg": heading}
    base["obstacles"][0]["motion"] = (
        {**line, "start": start}
        if offset >= 0
        else {
            "type": "phases",
            "start": start,
            "segments": [
                {"duration": -offset, "motion": {"type": "static"}},
                {"duration": 10.0, "motion": line},
            ],
        }
    )
    out: dict[str, Any] = {}
    for case, (w_b, v_max) in {
        "collide": (0.2, v_fast),
        "steer": (0.8, v_fast),
        "slow": (0.2, 1.3),
    }.items():
        data = copy.deepcopy(base)
        data["weights"]["w_b"], data["pursuer"]["v_max"] = w_b, v_max
        try:
            out[case] = measure(data)["msm"][0]
        except Exception as exc:  # an infeasible reading (start inside a margin)
            out[case] = type(exc).__name__
    return out


#: The readings tried: (heading convention, clock offset); each at v_max 1.8 and 2 m/s.
READINGS = [(h, 0.0) for h in (135.0, 45.0, -135.0, -45.0)] + [
    (135.0, dt) for dt in (-1.0, 0.5, 1.0, 1.2, 1.25, 1.3, 1.5, 1.84, 2.0)
]


def ex2a_search() -> list[tuple[str, str, str, str, str]]:
    """Every reading: (reading, collide, steer, slow, fits?). Fits: the steering and the
    slow case within 0.1 m of 0.96 and 0.73 m (the centre MSM or, with the bodies' radii
    0.4 m taken off, the surface gap), 'yes' if the first case also breaches the 0.5 m
    margin, else 'partly'."""
    rows = []
    for (heading, offset), v_fast in itertools.product(READINGS, (1.8, 2.0)):
        r = ex2a_reading(heading, offset, v_fast)
        label = f"heading {heading:g} deg, clock offset {offset:+g} s, fast v_max {v_fast:g}"
        if not all(isinstance(v, float) for v in r.values()):
            rows.append(
                (
                    label,
                    *(
                        str(r[k]) if not isinstance(r[k], float) else f"{r[k]:.3f}"
                        for k in ("collide", "steer", "slow")
                    ),
                    "infeasible",
                )
            )
            continue
        fits = []
        for off, name in ((0.0, "centre MSM"), (0.4, "surface gap")):
            near = abs(r["steer"] - off - 0.96) < 0.1 and abs(r["slow"] - off - 0.73) < 0.1
            if near:
                fits.append(f"{'yes' if r['collide'] < 0.5 else 'partly (no collision)'}, {name}")
        rows.append(
            (
                label,
                f"{r['collide']:.3f}",
                f"{r['steer']:.3f}",
                f"{r['slow']:.3f}",
                "; ".join(fits) or "no",
            )
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-search", action="store_true", help="skip the Ex. 2(a) search")
    args = parser.parse_args(argv)
    rows = []
    for mode in MODES:
        rows += ex3a_rows(mode, closed=False) + ex3b_rows(mode)
    for mode in MODES:
        rows += ex3a_rows(mode, closed=True) + closed_3b_rows(mode)
    print("| # | Claim (paper Sec. 5.2) | Where | Measured | Reproduced? |")
    print("|---|---|---|---|---|")
    for i, (claim, where, measured, verdict) in enumerate(rows, 1):
        print(f"| {i} | {claim} | {where} | {measured} | {verdict} |")
    if not args.no_search:
        print(
            "\n| Ex. 2(a) reading (barrier-only) | w_b 0.2, fast: msm | w_b 0.8, fast: msm "
            "| w_b 0.2, v_max 1.3: msm | fits the paper? |"
        )
        print("|---|---|---|---|---|")
        for row in ex2a_search():
            print("| " + " | ".join(row) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
