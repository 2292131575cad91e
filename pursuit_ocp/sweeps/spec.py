"""Weight sweeps: the sweep file, its grid points and their validation.

A sweep file (YAML) names a base scenario and the keys to vary::

    name: ex2a-weights                    # optional, default: the file name
    description: free text                # optional
    base: ../scenarios/ex2a-transverse.yaml   # required, relative to the sweep file
    grid:                                 # dotted key -> values; the grid is their product
      weights.w_d: [0.1, 0.2, 0.4]
      obstacles.crosser.w_b: [0.4, 0.8]
    cases:                                # optional explicit configurations (Table III)
      - {pursuer.v_max: 1.2, obstacles.o1.w_b: 2.0}
      - {pursuer.v_max: 1.8, obstacles.o1.w_b: 0.2}
    random:                               # optional random sampling of ranges
      n: 100                              # samples
      seed: 0                             # optional, default 0
      ranges: {weights.w_v: [0.5, 2.0], robot.seed: [0, 999]}   # ints: integers, inclusive

The points are every case x every grid combination x every random sample (a
missing section counts as one empty configuration). A dotted key walks the
base scenario's mappings; ``obstacles.<name>`` picks the obstacle of that
name and a number indexes any other list (``pursuer.start.0``). Every value is
applied to the base scenario's data and re-validated by
:func:`~pursuit_ocp.scenario.loader.scenario_from_dict`, so a bad value gets the
loader's reason, here prefixed with the sweep file and the sweep key.

Each point's :attr:`SweepPoint.key` is a stable hash of its parameters and the
base scenario's content: the store (:mod:`pursuit_ocp.sweeps.store`) uses it to
resume. All points share the obstacle count and the solver settings, so the
solvers built once per worker serve every point.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
from collections.abc import Mapping, MutableMapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, NoReturn, Optional, Union

from ..scenario.config import Scenario

# Sweep files read and report exactly like scenario files (duplicate keys, YAML positions,
# short renderings of found values).
from ..errors import ScenarioError, SweepError
from ..scenario.checks import show_value
from ..scenario.examples import resolve_example
from ..scenario.loader import scenario_from_dict
from ..scenario.yaml_io import read_yaml
from .sections import Fail, Section, known_keys, read_cases, read_grid, read_random

__all__ = ["Sweep", "SweepPoint", "load_sweep", "sweep_from_dict", "MAX_POINTS"]

PathLike = Union[str, Path]

#: Most points one sweep may have.
MAX_POINTS = 10_000
_SECTIONS = ("name", "description", "base", "grid", "cases", "random")
#: Solver settings every point must share with the base (one built solver per worker).
_STRUCTURE = ("nodes", "safety_epsilon", "tolerance", "backend")


@dataclass(frozen=True)
class SweepPoint:
    """One point of a sweep.

    Attributes
    ----------
    index : int
        Position in the sweep (cases, then grid, then random samples vary fastest).
    key : str
        Hex digest of the parameters and the base scenario's content.
    params : Mapping[str, Any]
        Dotted key -> value, in the order of the sweep file (read-only).
    """

    index: int
    key: str
    params: Mapping[str, Any]


@dataclass(frozen=True)
class Sweep:
    """A validated sweep.

    Attributes
    ----------
    name : str
    description : str
    source : Path or None
        The sweep file.
    base_path : Path
        The base scenario file.
    base : Scenario
        The base scenario, validated.
    keys : tuple of str
        Every varied dotted key, as written in the sweep file (grid, cases, random).
    points : tuple of SweepPoint
        Unique points (a point drawn twice is run once).
    """

    name: str
    description: str
    source: Optional[Path]
    base_path: Path
    base: Scenario
    keys: tuple[str, ...]
    points: tuple[SweepPoint, ...]
    _base_json: str = field(repr=False, compare=False, default="{}")

    @property
    def obstacle_names(self) -> tuple[str, ...]:
        """Obstacle names of the base scenario (shared by every point)."""
        return tuple(o.name for o in self.base.obstacles)

    def scenario_data(self, point: SweepPoint) -> dict[str, Any]:
        """The point's scenario as plain data (a fresh copy of the base with its values)."""
        data: dict[str, Any] = json.loads(self._base_json)
        for key, value in point.params.items():
            _assign(data, key, value)
        return data

    def scenario(self, point: SweepPoint) -> Scenario:
        """The point's validated :class:`~pursuit_ocp.scenario.config.Scenario`."""
        return scenario_from_dict(self.scenario_data(point), source=self.base_path)


# ------------------------------------------------------------------ reading


def load_sweep(path: PathLike) -> Sweep:
    """Read and validate a sweep file and its base scenario.

    Parameters
    ----------
    path : str or Path
        A sweep file, or ``example:NAME`` for a shipped one (``ex2a-weights``, ...).

    Returns
    -------
    Sweep

    Raises
    ------
    ScenarioError
        A :class:`SweepError` naming the sweep file for a problem of the sweep
        file or of a point; a ScenarioError naming the base file for a base
        scenario that is invalid by itself.
    """
    path = resolve_example(path, "sweeps")
    return sweep_from_dict(read_yaml(path, "a YAML sweep file", error=SweepError), source=path)


def sweep_from_dict(
    data: Any, source: Optional[PathLike] = None, base_dir: Optional[PathLike] = None
) -> Sweep:
    """Validate a sweep given as plain data (e.g. parsed YAML).

    Parameters
    ----------
    data : Mapping
        The keys of a sweep file (see the module docstring).
    source : str or Path, optional
        The sweep file, for messages; ``base`` is relative to its folder.
    base_dir : str or Path, optional
        Folder ``base`` is relative to when ``source`` is None (default: the
        current directory).

    Returns
    -------
    Sweep

    Raises
    ------
    ScenarioError
        See :func:`load_sweep`.
    """

    def fail(path: str, reason: str) -> NoReturn:
        raise SweepError(source, path, reason)

    name, description = _read_header(data, source, fail)
    base_path, base, base_json = _read_base(data, source, base_dir, fail)
    sections = {
        "grid": read_grid(data.get("grid"), fail),
        "cases": read_cases(data.get("cases"), fail),
        "random": read_random(data.get("random"), fail),
    }
    keys = _varied_keys(sections, fail)
    checker = _Checker(base, base_path, base_json, fail)
    for _, _, singles in sections.values():  # every value alone: a bad one named exactly
        for where, key, value in singles:
            checker.check({key: value}, where, key)
    points = _points(sections, keys, checker, base_json)
    return Sweep(
        name=name,
        description=description,
        source=None if source in (None, "") else Path(source),
        base_path=base_path,
        base=base,
        keys=tuple(keys),
        points=tuple(points),
        _base_json=base_json,
    )


def _read_header(data: Any, source: Optional[PathLike], fail: Fail) -> tuple[str, str]:
    """``(name, description)``, after checking that ``data`` is a mapping of known keys."""
    if not isinstance(data, Mapping):
        fail("", f"expected a mapping with keys {', '.join(_SECTIONS)}, got {show_value(data)}")
    known_keys(data, "", _SECTIONS, fail)
    name = data.get("name", _default_name(source))
    if not isinstance(name, str) or not re.fullmatch(r"[a-z0-9_-]+", name):
        fail("name", f"expected a name matching [a-z0-9_-]+, got {show_value(name)}")
    description = data.get("description", "")
    if not isinstance(description, str):
        fail("description", f"expected a string, got {show_value(description)}")
    return name, description


def _read_base(
    data: Mapping[str, Any], source: Optional[PathLike], base_dir: Optional[PathLike], fail: Fail
) -> tuple[Path, Scenario, str]:
    """The base scenario: its file, the validated scenario and its data as canonical JSON."""
    if "base" not in data:
        fail(
            "base",
            "missing required key, expected the base scenario file (relative to the sweep file)",
        )
    if not isinstance(data["base"], str) or not data["base"].strip():
        fail("base", f"expected a file name, got {show_value(data['base'])}")
    folder = Path(source).parent if source not in (None, "") else Path(base_dir or ".")
    base_path = folder / data["base"]
    if not base_path.is_file():
        fail("base", f"no such file: {base_path}")
    base_data = read_yaml(base_path, "a YAML scenario file", "a mapping of scenario keys")
    base = scenario_from_dict(base_data, source=base_path)
    base_json = json.dumps(base_data, sort_keys=True, separators=(",", ":"), default=str)

    if base.closed_loop and base.robot.kind != "unicycle":
        fail(
            "base",
            f"the base scenario flies robot.kind {base.robot.kind!r}; a sweep runs "
            "the simulated robot (unicycle)",
        )
    return base_path, base, base_json


def _varied_keys(sections: dict[str, Section], fail: Fail) -> list[str]:
    """Every varied key once (grid, cases, random), and the point count within bounds."""
    keys: list[str] = []
    for section, (section_keys, _, _) in sections.items():
        for key in section_keys:
            if key in keys:
                where = {"grid": "grid", "cases": "cases[0]", "random": "random.ranges"}
                fail(
                    f"{where[section]}.{key}",
                    "this key is varied twice (in two of grid, cases, random)",
                )
            keys.append(key)
    if not keys:
        fail("grid", "nothing to vary: give grid, cases or random")
    count = math.prod(len(configs) for _, configs, _ in sections.values())
    if count > MAX_POINTS:
        fail("grid", f"{count} points, more than the {MAX_POINTS} a sweep may have")
    return keys


def _points(
    sections: dict[str, Section], keys: list[str], checker: "_Checker", base_json: str
) -> list[SweepPoint]:
    """The unique points: every case x grid combination x random sample, checked."""
    points: list[SweepPoint] = []
    seen: set[str] = set()
    for combo in itertools.product(*(configs for _, configs, _ in sections.values())):
        params = {k: v for part in combo for k, v in part.items()}
        params = {k: params[k] for k in keys}
        if len(keys) > 1 or sections["random"][0]:  # combinations (v_max x t_int), draws
            checker.check(params, f"point {len(points)}")
        digest = _digest(base_json, params)
        if digest not in seen:
            seen.add(digest)
            points.append(SweepPoint(len(points), digest, MappingProxyType(params)))
    return points


def _default_name(source: Optional[PathLike]) -> str:
    stem = Path(source).stem.lower() if source not in (None, "") else "sweep"
    return re.sub(r"[^a-z0-9_-]+", "-", stem) or "sweep"


# ----------------------------------------------------------- dotted keys


class _KeyProblem(Exception):
    """A dotted key that does not fit the base scenario's data."""


def _assign(data: dict[str, Any], key: str, value: Any) -> None:
    """Set ``key`` in ``data`` (in place); missing mappings on the way are created."""
    node: Any = data
    parts = key.split(".")
    walked: list[str] = []
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        where = ".".join(walked) or "the scenario"
        if isinstance(node, MutableMapping):  # JSON data: dicts
            if last:
                node[part] = value
            else:
                node = node.setdefault(part, {})
        elif isinstance(node, list):
            if walked == ["obstacles"]:
                names = [o.get("name") for o in node if isinstance(o, Mapping)]
                if part not in names:
                    raise _KeyProblem(
                        f"no obstacle named {part!r} in the base scenario "
                        f"(obstacles: {', '.join(map(str, names)) or 'none'})"
                    )
                index = names.index(part)
            else:
                if not re.fullmatch(r"\d+", part) or int(part) >= len(node):
                    raise _KeyProblem(
                        f"{where} is a list of {len(node)} in the base scenario: "
                        f"expected an index 0..{len(node) - 1}, got {part!r}"
                    )
                index = int(part)
            if last:
                node[index] = value
            else:
                node = node[index]
        else:
            raise _KeyProblem(
                f"{where} is {show_value(node)} in the base scenario, not a mapping "
                f"or list, so it has no {part!r}"
            )
        walked.append(part)


def _digest(base_json: str, params: Mapping[str, Any]) -> str:
    text = json.dumps(
        {"base": base_json, "params": params}, sort_keys=True, separators=(",", ":"), default=str
    )
    return hashlib.sha256(text.encode()).hexdigest()[:32]


class _Checker:
    """Applies values to the base and re-validates, translating errors to the sweep file."""

    def __init__(self, base: Scenario, base_path: Path, base_json: str, fail: Fail):
        self.base_path, self.base_json, self.fail = base_path, base_json, fail
        self.shape = _shape(base)

    def check(self, params: Mapping[str, Any], where: str, key: Optional[str] = None) -> None:
        data = json.loads(self.base_json)
        try:
            for k, value in params.items():
                _assign(data, k, value)
        except _KeyProblem as exc:
            self.fail(where, str(exc))
        what = (
            f"{show_value(params[key])}"
            if key is not None
            else "{" + ", ".join(f"{k}: {show_value(v)}" for k, v in params.items()) + "}"
        )
        try:
            scenario = scenario_from_dict(data)
        except ScenarioError as exc:
            at = f"{exc.key_path}: " if exc.key_path else ""
            self.fail(
                where,
                f"{what} makes the base scenario ({self.base_path}) invalid: {at}{exc.reason}",
            )
        names = ("obstacles", *(f"solver.{s}" for s in _STRUCTURE), "robot.kind")
        for name, mine, theirs in zip(names, _shape(scenario), self.shape):
            if mine != theirs:
                self.fail(
                    where,
                    f"{what} changes {name} ({theirs} -> {mine}); every point "
                    "of a sweep shares the obstacles and the solver settings "
                    "(one built solver per worker) and runs the simulated robot",
                )


def _shape(scenario: Scenario) -> tuple[Any, ...]:
    kind = scenario.robot.kind if scenario.closed_loop else "unicycle"
    return (
        tuple(o.name for o in scenario.obstacles),
        *(getattr(scenario.solver, s) for s in _STRUCTURE),
        kind,
    )
