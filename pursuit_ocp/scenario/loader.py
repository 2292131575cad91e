"""Read and validate scenario files (contract section 1).

The only module that reads scenario files. :func:`load_scenario` parses YAML
(:func:`.yaml_io.read_yaml`); :func:`scenario_from_dict` is the single
validation path (also for scenarios built in code) and ends with
:func:`check_feasible`. Every problem is a :class:`ScenarioError` naming the
file, the key path and what was expected. Sections are validated from small
tables (:mod:`.key_tables`: ``_MISSION``, ``_SOLVER``, ... up to :data:`SCENARIO_KEYS`)
of the checkers of :mod:`.checks`, motion laws from :data:`.laws.LAWS`: adding a key
is one line there, plus the field of the config dataclass, and the JSON
Schema (:mod:`.schema`) follows by itself.
"""

from __future__ import annotations

import difflib
import math
from pathlib import Path
from typing import Any, NoReturn, Optional, Union

import numpy as np
import numpy.typing as npt

from ..errors import ScenarioError
from .checks import Invalid, fields, join
from .config import Scenario
from .camera import check_camera_names
from .key_tables import SCENARIO_KEYS
from .obstacles import obstacle_from_fields
from .motion import MotionLaw
from .examples import resolve_example
from .yaml_io import read_yaml

__all__ = ["load_scenario", "scenario_from_dict", "check_feasible", "SCENARIO_KEYS"]

PathLike = Union[str, Path]


def load_scenario(path: PathLike) -> Scenario:
    """Read, validate and check a scenario file.

    Parameters
    ----------
    path : str or Path
        A YAML file following contract section 1, or ``example:NAME`` for a
        shipped example (:func:`~pursuit_ocp.scenario.examples.example_names`).

    Returns
    -------
    Scenario
        With ``source = Path(path)`` (the example's file for ``example:NAME``).

    Raises
    ------
    ScenarioError
        If the file is missing, unreadable, empty or not YAML, or its
        content is invalid or infeasible (see :func:`scenario_from_dict`),
        or ``example:NAME`` names no shipped example.
    """
    path = resolve_example(path, "scenarios")
    return scenario_from_dict(
        read_yaml(path, "a YAML scenario file", "a mapping of scenario keys"), source=path
    )


# ---------------------------------------------------------- section tables


# ---------------------------------------------------------- whole scenario


def scenario_from_dict(data: Any, source: Optional[PathLike] = None) -> Scenario:
    """Validate a scenario given as plain data (e.g. parsed YAML).

    Parameters
    ----------
    data : Mapping
        Keys as in contract section 1 (and 1.2 for closed loop).
    source : str or Path, optional
        The file ``data`` came from, for messages (``'<scenario>'`` if None).

    Returns
    -------
    Scenario
        Angles in radians, each obstacle's ``w_b`` resolved (``weights.w_b``
        unless given), a shaped obstacle's circle, margin and centre law
        resolved (:func:`.obstacles.obstacle_from_fields`), checked by
        :func:`check_feasible`.

    Raises
    ------
    ScenarioError
        On an unknown or missing key, a wrong type or value, or an
        infeasible scenario.
    """
    try:
        values = fields(data, "", SCENARIO_KEYS)
        w_b, r_pursuer = values["weights"].w_b, values["pursuer"].radius
        values["obstacles"] = tuple(
            obstacle_from_fields(obstacle, f"obstacles[{i}]", w_b, r_pursuer)
            for i, obstacle in enumerate(values.get("obstacles", ()))
        )
    except Invalid as exc:
        raise ScenarioError(source, exc.path, exc.reason) from None
    scenario = Scenario(**values, source=None if source in (None, "") else Path(source))
    _check_closed_loop(scenario)
    check_feasible(scenario)
    return scenario


def _check_closed_loop(scenario: Scenario) -> None:
    """Cross-section checks of ``controller``, ``robot`` and ``camera``: schedule names and
    times, steps, marked obstacle names."""
    ctl, names = scenario.controller, [o.name for o in scenario.obstacles]

    def fail(path: str, reason: str) -> NoReturn:
        raise ScenarioError(scenario.source, path, reason)

    for i, entry in enumerate(ctl.schedule):
        if entry.t >= scenario.mission.t_int:
            fail(
                f"controller.schedule[{i}].t",
                f"expected t < mission.t_int ({scenario.mission.t_int:g}), got {entry.t:g}",
            )
        for name, _ in entry.w_b:
            if name not in names:
                hint = difflib.get_close_matches(name, names, n=1)
                tip = f"; did you mean {hint[0]!r}?" if hint else ""
                fail(
                    join(f"controller.schedule[{i}].w_b", name),
                    f"unknown obstacle name{tip} (obstacles: {', '.join(names) or 'none'})",
                )
    bad = check_camera_names(scenario.camera, names)
    if bad is not None:
        fail(*bad)
    step = scenario.robot.sim_step
    for key in ("replan_period", "sample_period"):
        if step > getattr(ctl, key):
            fail(
                "robot.sim_step",
                f"expected sim_step <= controller.{key} ({getattr(ctl, key):g}), got {step:g}",
            )


def check_feasible(scenario: Scenario) -> None:
    """Reject a scenario that cannot have a solution, before any solve.

    Parameters
    ----------
    scenario : Scenario

    Raises
    ------
    ScenarioError
        At ``pursuer.start`` if the start is within (centre distance <=
        margin) an obstacle's margin at t = 0; at ``obstacles[i].margin`` if
        the target at T_int is within obstacle i's margin at T_int; at
        ``target.motion`` if the target at T_int is ``v_max * T_int`` or
        farther from the start.
    """
    t_int, v_max = scenario.mission.t_int, scenario.pursuer.v_max
    start = scenario.pursuer.start

    def fail(path: str, reason: str) -> NoReturn:
        raise ScenarioError(scenario.source, path, reason)

    def where(law: MotionLaw, t: float, path: str) -> npt.NDArray[np.float64]:
        with np.errstate(all="ignore"):
            p = np.asarray(law.position(t), dtype=float)
        if not np.all(np.isfinite(p)):
            fail(path, f"the position at t = {t:g} s is not a finite number (overflow)")
        return p

    goal = where(scenario.target.motion, t_int, "target.motion")
    for i, obs in enumerate(scenario.obstacles):
        at = f"obstacles[{i}].motion"
        d0 = math.hypot(*(where(obs.motion, 0.0, at) - start))
        if d0 <= obs.margin:
            fail(
                "pursuer.start",
                f"the start is inside the margin of obstacle {obs.name!r} "
                f"(obstacles[{i}]) at t = 0: centre distance {d0:.3g} m "
                f"<= margin {obs.margin:g} m",
            )
        d1 = math.hypot(*(where(obs.motion, t_int, at) - goal))
        if d1 <= obs.margin:
            fail(
                f"obstacles[{i}].margin",
                f"the target at T_int = {t_int:g} s is inside the "
                f"margin of obstacle {obs.name!r}: centre distance "
                f"{d1:.3g} m <= margin {obs.margin:g} m",
            )
    dist = math.hypot(*(goal - start))
    if dist >= v_max * t_int:
        fail(
            "target.motion",
            f"target out of reach: needs {dist / t_int:.3g} m/s average "
            f"({dist:.3g} m in {t_int:g} s), v_max is {v_max:g} m/s",
        )
