"""The one reader of YAML files: every reading problem is one line naming the file.

:func:`read_yaml` is used for scenario files (:func:`.loader.load_scenario`)
and sweep files (:mod:`pursuit_ocp.sweeps.spec`) alike. It loads with a safe
loader that also rejects duplicate mapping keys, which plain YAML would
silently resolve to the last one.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Optional, Union

import yaml

from ..errors import ScenarioError
from .checks import Invalid, join

__all__ = ["read_yaml"]

PathLike = Union[str, Path]


class _UniqueKeyLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that rejects duplicate mapping keys (with their key path)."""

    def construct_document(self, node):
        _check_duplicates(node, "", set())
        return super().construct_document(node)


def _check_duplicates(node, path: str, seen: set) -> None:
    if id(node) in seen:  # aliases share (or loop back to) nodes
        return
    seen.add(id(node))
    if isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _check_duplicates(item, f"{path}[{i}]", seen)
    elif isinstance(node, yaml.MappingNode):
        first: dict = {}
        for key, value in node.value:
            scalar = isinstance(key, yaml.ScalarNode)
            sub = join(path, key.value) if scalar else path
            if scalar and key.tag != "tag:yaml.org,2002:merge":
                line = key.start_mark.line + 1
                if (key.tag, key.value) in first:
                    raise Invalid(
                        sub,
                        f"duplicate key {key.value!r} (line {line}; "
                        f"first at line {first[key.tag, key.value]})",
                    )
                first[key.tag, key.value] = line
            _check_duplicates(value, sub, seen)


def read_yaml(
    path: PathLike, what: str, content: Optional[str] = None, error: type = ScenarioError
) -> Any:
    """The YAML document of a file, every reading problem a one-line ``error``.

    Duplicate mapping keys are an error (naming their key path and lines),
    as are files that are missing, not UTF-8, not YAML (with the position)
    or empty.

    Parameters
    ----------
    path : str or Path
    what : str
        What the file should be, for messages (``'a YAML sweep file'``).
    content : str, optional
        What an empty file should have held (default: ``what``).
    error : type
        :class:`ScenarioError` or a subclass, raised as ``error(path, key_path, reason)``.

    Returns
    -------
    Any
        The parsed document (not None).
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise error(path, "", f"not UTF-8 text (byte {exc.start}); expected {what}") from None
    except OSError as exc:
        reason = {
            FileNotFoundError: "no such file",
            IsADirectoryError: f"is a directory, expected {what}",
        }
        raise error(
            path, "", reason.get(type(exc), f"cannot read the file: {exc.strerror or exc}")
        ) from None
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 (a SafeLoader)
    except Invalid as exc:  # a duplicate key
        raise error(path, exc.path, exc.reason) from None
    except yaml.YAMLError as exc:
        raise error(path, "", _yaml_problem(exc)) from None
    if data is None:
        raise error(path, "", f"the file is empty; expected {content or what}")
    return data


def _yaml_problem(exc: yaml.YAMLError) -> str:
    """'not valid YAML at line L, column C: problem (context at line K)'."""
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    if mark is None:
        return f"not valid YAML: {exc}"
    text = (
        f"not valid YAML at line {mark.line + 1}, column {mark.column + 1}: "
        f"{getattr(exc, 'problem', None) or exc}"
    )
    context, cmark = getattr(exc, "context", None), getattr(exc, "context_mark", None)
    if context and cmark is not None and cmark is not mark:
        text += f" ({context} at line {cmark.line + 1})"
    return text
