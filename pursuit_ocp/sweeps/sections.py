"""The varied sections of a sweep file: ``grid``, ``cases`` and ``random``.

Each reader takes the section's data and ``fail(key_path, reason)`` (which
raises) and returns ``(keys, configurations, singles)``: the dotted keys it
varies, its configurations (``{key: value}`` each; ``[{}]`` for a missing
section) and ``(where, key, value)`` for every value alone, so that a bad
value can be named exactly. See :mod:`pursuit_ocp.sweeps.spec` for the file.
"""

from __future__ import annotations

import difflib
import itertools
import json
import math
import random
import re
from collections.abc import Callable, Mapping, Sequence
from typing import Any, NoReturn

from ..scenario.checks import show_value

__all__ = ["read_grid", "read_cases", "read_random", "known_keys", "dotted_key", "value_list"]

_RANDOM = ("n", "seed", "ranges")

#: ``fail(key_path, reason)``: raises the sweep file's error.
Fail = Callable[[str, str], NoReturn]
#: ``(keys, configurations, singles)`` of a section (see the module docstring).
Section = tuple[list[str], list[dict[str, Any]], list[tuple[str, str, Any]]]


def known_keys(data: Mapping[Any, Any], path: str, allowed: Sequence[str], fail: Fail) -> None:
    """``fail(path.key, reason)`` for the first key of ``data`` not in ``allowed`` (with a
    close match as a hint)."""
    for key in data:
        if key not in allowed:
            hint = difflib.get_close_matches(str(key), allowed, n=1)
            tip = f"; did you mean {hint[0]!r}?" if hint else ""
            fail(
                f"{path}.{key}" if path else str(key),
                f"unknown key{tip} (allowed: {', '.join(allowed)})",
            )


_KEY = re.compile(r"[^.\s][^.]*(\.[^.\s][^.]*)*")


def dotted_key(key: Any, path: str, fail: Fail) -> str:
    """``key`` if it is a dotted scenario key such as ``'weights.w_d'``, else ``fail``."""
    if not isinstance(key, str) or not _KEY.fullmatch(key) or key != key.strip():
        fail(path, f"expected a dotted scenario key such as 'weights.w_d', got {show_value(key)}")
    return key


def value_list(value: Any, path: str, fail: Fail) -> list[Any]:
    """``value`` as a list if it is a non-empty list without duplicates, else ``fail``."""
    if not isinstance(value, (list, tuple)) or not value:
        fail(path, f"expected a non-empty list of values, got {show_value(value)}")
    texts = [json.dumps(v, sort_keys=True, default=str) for v in value]
    for i, text in enumerate(texts):
        if text in texts[:i]:
            fail(
                f"{path}[{i}]",
                f"duplicate value {show_value(value[i])} (also {path}[{texts.index(text)}])",
            )
    return list(value)


def read_grid(grid: Any, fail: Fail) -> Section:
    """(keys, configurations, singles) of the grid: the product of every key's values;
    singles are ``(where, key, value)`` for each value."""
    if grid is None:
        return [], [{}], []
    if not isinstance(grid, Mapping) or not grid:
        fail("grid", f"expected a mapping {{dotted key: [values]}}, got {show_value(grid)}")
    keys = [dotted_key(k, f"grid.{k}", fail) for k in grid]
    lists = [value_list(grid[k], f"grid.{k}", fail) for k in keys]
    singles = [
        (f"grid.{k}[{i}]", k, v) for k, values in zip(keys, lists) for i, v in enumerate(values)
    ]
    return keys, [dict(zip(keys, combo)) for combo in itertools.product(*lists)], singles


def read_cases(cases: Any, fail: Fail) -> Section:
    """(keys, configurations, singles): explicit configurations, all with the same keys."""
    if cases is None:
        return [], [{}], []
    if not isinstance(cases, (list, tuple)) or not cases:
        fail(
            "cases",
            f"expected a non-empty list of {{dotted key: value}} mappings, got {show_value(cases)}",
        )
    keys: list[str] = []
    for i, case in enumerate(cases):
        if not isinstance(case, Mapping) or not case:
            fail(f"cases[{i}]", f"expected a mapping {{dotted key: value}}, got {show_value(case)}")
        mine = [dotted_key(k, f"cases[{i}].{k}", fail) for k in case]
        if i == 0:
            keys = mine
        elif set(mine) != set(keys):
            fail(
                f"cases[{i}]",
                f"sets {', '.join(mine)} but cases[0] sets "
                f"{', '.join(keys)}: every case must set the same keys",
            )
    texts = [json.dumps({k: c[k] for k in keys}, sort_keys=True, default=str) for c in cases]
    for i, text in enumerate(texts):
        if text in texts[:i]:
            fail(f"cases[{i}]", f"duplicate case (same as cases[{texts.index(text)}])")
    configs = [{k: c[k] for k in keys} for c in cases]
    return (
        keys,
        configs,
        [(f"cases[{i}].{k}", k, c[k]) for i, c in enumerate(configs) for k in keys],
    )


def read_random(spec: Any, fail: Fail) -> Section:
    """(keys, samples, singles): ``n`` draws, uniform in each range (integers when both
    ends are); the singles are both ends of every range."""
    if spec is None:
        return [], [{}], []
    if not isinstance(spec, Mapping):
        fail("random", f"expected a mapping with keys n, seed, ranges, got {show_value(spec)}")
    known_keys(spec, "random", _RANDOM, fail)
    for key, lo in (("n", 1), ("seed", 0)):
        if key in spec and (
            isinstance(spec[key], bool) or not isinstance(spec[key], int) or spec[key] < lo
        ):
            fail(f"random.{key}", f"expected an integer >= {lo}, got {show_value(spec[key])}")
    for key in ("n", "ranges"):
        if key not in spec:
            fail(f"random.{key}", "missing required key")
    ranges = spec["ranges"]
    if not isinstance(ranges, Mapping) or not ranges:
        fail(
            "random.ranges",
            f"expected a mapping {{dotted key: [lo, hi]}}, got {show_value(ranges)}",
        )
    keys = [dotted_key(k, f"random.ranges.{k}", fail) for k in ranges]
    for key in keys:
        r = ranges[key]
        ok = (
            isinstance(r, (list, tuple))
            and len(r) == 2
            and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
                for x in r
            )
        )
        if not ok or not r[0] < r[1]:
            fail(
                f"random.ranges.{key}",
                f"expected [lo, hi], two finite numbers with lo < hi, got {show_value(r)}",
            )
    rng = random.Random(spec.get("seed", 0))  # stable across Python versions
    samples = []
    for _ in range(spec["n"]):
        sample: dict[str, Any] = {}
        for key in keys:
            lo, hi = ranges[key]
            sample[key] = (
                rng.randint(lo, hi)
                if isinstance(lo, int) and isinstance(hi, int)
                else lo + (hi - lo) * rng.random()
            )
        samples.append(sample)
    return (
        keys,
        samples,
        [(f"random.ranges.{k}[{j}]", k, ranges[k][j]) for k in keys for j in (0, 1)],
    )
