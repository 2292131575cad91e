"""The shipped examples by name: ``example:NAME`` on the command line or in the library.

The scenarios and sweeps of :mod:`pursuit_ocp.examples` are package data, so they are
there in an installed wheel as in a checkout. ``example:ex2a-transverse`` names
``examples/scenarios/ex2a-transverse.yaml``; for sweeps, ``example:ex2a-weights`` names
``examples/sweeps/ex2a-weights.yaml``, whose relative ``base`` path resolves inside the
package like any other file's.
"""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Literal, Union

from ..errors import ScenarioError

__all__ = ["EXAMPLE_PREFIX", "EXAMPLES_DIR", "example_names", "resolve_example"]

#: What marks a name as a shipped example instead of a file path.
EXAMPLE_PREFIX = "example:"
#: Where the shipped examples are (inside the installed package).
EXAMPLES_DIR = Path(__file__).resolve().parent.parent / "examples"

Kind = Literal["scenarios", "sweeps"]


def example_names(kind: Kind = "scenarios") -> tuple[str, ...]:
    """The names of the shipped examples of one kind, sorted.

    Parameters
    ----------
    kind : {'scenarios', 'sweeps'}

    Returns
    -------
    tuple of str
        File names without ``.yaml``, e.g. ``('ex1-static-obstacle', ...)``.
    """
    return tuple(sorted(p.stem for p in (EXAMPLES_DIR / kind).glob("*.yaml")))


def resolve_example(source: Union[str, Path], kind: Kind = "scenarios") -> Union[str, Path]:
    """The file a source names: ``example:NAME`` resolved, any other path as it is.

    Parameters
    ----------
    source : str or Path
        A file path, or ``example:NAME`` (a name of :func:`example_names`).
    kind : {'scenarios', 'sweeps'}
        Which examples ``NAME`` is one of.

    Returns
    -------
    str or Path
        ``source`` itself unless it is ``example:NAME`` (so messages show the path
        as the user wrote it), else the example's file.

    Raises
    ------
    ScenarioError
        For ``example:NAME`` with an unknown name (one line, with the closest name).
    """
    text = str(source)
    if not text.startswith(EXAMPLE_PREFIX):
        return source
    name = text[len(EXAMPLE_PREFIX) :]
    names = example_names(kind)
    if name not in names:
        hint = difflib.get_close_matches(name, names, n=1)
        tip = f"; did you mean {EXAMPLE_PREFIX}{hint[0]}?" if hint else ""
        where = (
            "see pursuit-solve --list-examples"
            if kind == "scenarios"
            else f"shipped {kind}: {', '.join(names)}"
        )
        raise ScenarioError(text, "", f"no shipped example of that name{tip} ({where})")
    return EXAMPLES_DIR / kind / f"{name}.yaml"
