"""The value checkers the scenario loader is built from, each with its JSON Schema fragment.

A checker is a callable ``check(value, path) -> converted value`` that raises
:class:`Invalid` on a bad value, with two descriptions of what it accepts:
``check.expected``, the text of the error messages, and ``check.schema()``,
the same rule as a JSON Schema (draft 2020-12) fragment. Sections are tables
of :class:`Key` (``{key: Key(checker, required, attr)}``), validated by
:func:`fields` and described by :func:`fields_schema`; :mod:`.loader` and
:mod:`.laws` declare their tables from these pieces, and
:mod:`.schema` publishes them, so the messages and the schema cannot drift.
"""

from __future__ import annotations

import copy
import difflib
import math
import numbers
import re
import reprlib
from collections.abc import Iterable, Mapping
from typing import Any, Callable, NamedTuple, Optional, Protocol, cast

import numpy as np

from . import registry

__all__ = [
    "Invalid",
    "Checker",
    "Schema",
    "described",
    "join",
    "show_value",
    "checker",
    "real",
    "integer",
    "choice",
    "Registered",
    "text",
    "floats",
    "nonempty_list",
    "nullable",
    "mapping",
    "known",
    "require",
    "Key",
    "fields",
    "fields_schema",
    "section",
    "is_list",
    "POSITIVE",
    "NONNEG",
    "BOOL",
    "ANY_TEXT",
    "RADIANS",
    "RADIANS_POSITIVE",
    "RADIANS_NONNEG",
    "VEC2",
    "POINT",
    "ACCELERATION",
]


class Invalid(Exception):
    """Raised while validating; becomes a ScenarioError once the source is known.

    Parameters
    ----------
    path : str
        The key path of the bad value, e.g. ``'obstacles[0].margin'``.
    reason : str
        What was expected and what was found (one line).
    """

    def __init__(self, path: str, reason: str) -> None:
        super().__init__(path, reason)
        self.path, self.reason = path, reason


#: A JSON Schema fragment.
Schema = dict[str, Any]


class Checker(Protocol):
    """What every checker is: ``check(value, path) -> converted value``, raising
    :class:`Invalid`, with ``expected`` (message text) and ``schema()`` (JSON Schema)."""

    @property
    def expected(self) -> str:
        """What is accepted, as the error messages say it."""
        ...

    def schema(self) -> Schema:
        """The same rule as a JSON Schema fragment."""
        ...

    def __call__(self, value: Any, path: str) -> Any: ...


def described(
    expected: str, schema: Callable[[], Schema]
) -> Callable[[Callable[[Any, str], Any]], Checker]:
    """Decorator making a ``check(value, path)`` function a :class:`Checker`: it sets the
    function's ``expected`` and ``schema`` attributes and returns the function itself."""

    def attach(check: Callable[[Any, str], Any]) -> Checker:
        # Functions take attributes; the type system cannot express adding them, hence
        # setattr and the cast (the function now has what Checker declares).
        setattr(check, "expected", expected)
        setattr(check, "schema", schema)
        return cast(Checker, check)

    return attach


def join(path: str, key: Any) -> str:
    """The key path of ``key`` inside ``path`` (``'a.b'``); odd keys are quoted."""
    key = str(key) if re.fullmatch(r"[\w-]+", str(key)) else repr(key)
    return f"{path}.{key}" if path else key


_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxtuple, _REPR.maxdict = 2, 4, 4, 3
_REPR.maxstring, _REPR.maxother = 40, 40


def show_value(value: Any) -> str:
    """A short one-line rendering of a found value, for error messages."""
    if value is None or isinstance(value, (bool, np.bool_)):
        shown: dict[object, str] = {
            None: "null",
            True: "true (a boolean)",
            False: "false (a boolean)",
        }
        return shown[value]  # np.bool_ hashes and compares as bool
    text = _REPR.repr(value)  # bounded, even for alias-bombed structures
    text = text if len(text) <= 80 else text[:77] + "..."
    if isinstance(value, str) and re.fullmatch(r"\s*[-+]?\d+[eE][-+]?\d+\s*", value):
        text += " (text: YAML reads 1e3 as a string, write 1.0e3)"
    return text


def _finite(value: Any) -> bool:
    """A finite real number, not a bool (ints are accepted)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:  # an int too large for a float
        return False


def is_list(value: Any) -> bool:
    """A list, a tuple or a 1-D array."""
    return isinstance(value, (list, tuple)) or (isinstance(value, np.ndarray) and value.ndim == 1)


def checker(
    expected: str,
    ok: Callable[[Any], Any],
    convert: Callable[[Any], Any] = lambda v: v,
    options: tuple[str, ...] = (),
    schema: Optional[Schema] = None,
) -> Checker:
    """A checker accepting ``value`` when ``ok(value)``; ``options`` feed 'did you mean'.

    Parameters
    ----------
    expected : str
        What is accepted, for messages (``'a finite number > 0'``).
    ok : callable
        ``ok(value) -> truthy`` when the value is accepted.
    convert : callable, optional
        Applied to an accepted value (e.g. ``float``).
    options : tuple of str, optional
        The allowed strings, for the 'did you mean' hint.
    schema : dict, optional
        The JSON Schema fragment of the same rule (default: ``{}``, anything).
    """

    @described(expected, lambda: copy.deepcopy(schema or {}))
    def check(value: Any, path: str) -> Any:
        if ok(value):
            return convert(value)
        hint = difflib.get_close_matches(str(value), options, n=1) if options else []
        tip = f"; did you mean {hint[0]!r}?" if hint else ""
        raise Invalid(path, f"expected {expected}, got {show_value(value)}{tip}")

    return check


def real(op: str, bound: float) -> Checker:
    """A finite number ``op bound`` (``op`` is ``'>'`` or ``'>='``), as a float."""
    test = {">": lambda v: v > bound, ">=": lambda v: v >= bound}[op]
    limit = {">": "exclusiveMinimum", ">=": "minimum"}[op]
    return checker(
        f"a finite number {op} {bound:g}",
        lambda v: _finite(v) and test(v),
        float,
        schema={"type": "number", limit: bound},
    )


def integer(lo: int) -> Checker:
    """An integer ``>= lo`` (not a bool), as an int."""
    return checker(
        f"an integer >= {lo}",
        lambda v: (
            isinstance(v, numbers.Integral) and not isinstance(v, (bool, np.bool_)) and int(v) >= lo
        ),
        int,
        schema={"type": "integer", "minimum": lo},
    )


def choice(*options: str) -> Checker:
    """One of the strings ``options``."""
    return checker(
        "one of " + ", ".join(map(repr, options)),
        lambda v: isinstance(v, str) and v in options,
        options=options,
        schema={"type": "string", "enum": list(options)},
    )


class Registered:
    """Checker of a key whose values the implementing layer registers (:mod:`.registry`);
    the list is read at validation time, so it is complete once the package is imported.

    Parameters
    ----------
    key_path : str
        One of :data:`.registry.REGISTERED_KEYS`.
    number : Checker, optional
        Also accept a number, checked by this (e.g. :data:`POSITIVE`).
    """

    def __init__(self, key_path: str, number: Optional[Checker] = None) -> None:
        self.key_path, self.number = key_path, number

    @property
    def expected(self) -> str:
        """``"one of 'a', 'b'"`` over the names registered now (``"or ..."`` a number)."""
        names = "one of " + ", ".join(map(repr, registry.choices(self.key_path)))
        return names if self.number is None else f"{names}, or {self.number.expected}"

    def schema(self) -> Schema:
        """A string enum of the names registered now (or the number's schema)."""
        names = {"type": "string", "enum": list(registry.choices(self.key_path))}
        return names if self.number is None else {"anyOf": [names, self.number.schema()]}

    def __call__(self, value: Any, path: str) -> Any:
        names = registry.choices(self.key_path)
        if self.number is None:
            return choice(*names)(value, path)
        if isinstance(value, str):
            return checker(self.expected, lambda v: v in names, options=names)(value, path)
        try:
            return self.number(value, path)
        except Invalid:
            raise Invalid(path, f"expected {self.expected}, got {show_value(value)}") from None


def text(pattern: str, expected: str) -> Checker:
    """A string matching ``pattern`` in full (an ECMA-262-compatible regex)."""
    return checker(
        expected,
        lambda v: isinstance(v, str) and re.fullmatch(pattern, v),
        schema={"type": "string", "pattern": f"^{pattern}$"},
    )


def floats(n: int, expected: str, alone: bool = False) -> Checker:
    """n finite numbers as a tuple; with ``alone``, a single number is accepted too."""
    vector = {"type": "array", "items": {"type": "number"}, "minItems": n, "maxItems": n}
    return checker(
        expected,
        lambda v: (alone and _finite(v)) or (is_list(v) and len(v) == n and all(map(_finite, v))),
        lambda v: float(v) if _finite(v) else tuple(float(x) for x in v),
        schema={"anyOf": [{"type": "number"}, vector]} if alone else vector,
    )


def nonempty_list(items: str, item: Checker) -> Checker:
    """A non-empty list (returned as is) of ``items``, each later checked by ``item``.

    ``item`` only describes the entries in the schema; the caller checks
    them one by one, to report each entry's own key path.
    """
    check = checker(f"a non-empty list of {items}", lambda v: is_list(v) and len(v) > 0)
    return described(
        check.expected, lambda: {"type": "array", "minItems": 1, "items": item.schema()}
    )(check)


def nullable(check: Checker, meaning: str) -> Checker:
    """``check``, or null (YAML ``null``/``~``), which stands for ``meaning`` (returned as None)."""

    @described(
        f"{check.expected}, or null ({meaning})",
        lambda: {"anyOf": [check.schema(), {"type": "null"}]},
    )
    def check_or_null(value: Any, path: str) -> Any:
        if value is None:
            return None
        try:
            return check(value, path)
        except Invalid:
            raise Invalid(
                path, f"expected {check_or_null.expected}, got {show_value(value)}"
            ) from None

    return check_or_null


def _degrees(expected: str, ok: Callable[[Any], Any], schema: Schema) -> Checker:
    return checker(expected, ok, lambda v: math.radians(float(v)), schema=schema)


POSITIVE, NONNEG = real(">", 0.0), real(">=", 0.0)
BOOL = checker(
    "true or false", lambda v: isinstance(v, (bool, np.bool_)), bool, schema={"type": "boolean"}
)
ANY_TEXT = checker("a string", lambda v: isinstance(v, str), schema={"type": "string"})
RADIANS = _degrees("a finite angle in degrees", _finite, {"type": "number"})
RADIANS_POSITIVE = _degrees(
    "a finite number of degrees > 0",
    lambda v: _finite(v) and v > 0,
    {"type": "number", "exclusiveMinimum": 0},
)
RADIANS_NONNEG = _degrees(
    "a finite number of degrees >= 0",
    lambda v: _finite(v) and v >= 0,
    {"type": "number", "minimum": 0},
)
VEC2 = floats(2, "[x, y], a list of 2 finite numbers")
POINT = floats(3, "[t, x, y], a list of 3 finite numbers")
ACCELERATION = floats(
    2, "[ax, ay], or a finite number along the initial direction of motion", alone=True
)


def mapping(value: Any, path: str, expected: str) -> Mapping[Any, Any]:
    """``value`` if it is a mapping, else :class:`Invalid` saying ``expected``."""
    if not isinstance(value, Mapping):
        raise Invalid(path, f"expected {expected}, got {show_value(value)}")
    return value


def known(data: Mapping[Any, Any], path: str, allowed: Iterable[str]) -> None:
    """Reject keys not in ``allowed``, suggesting the closest allowed one."""
    allowed = list(allowed)
    for key in data:
        if key not in allowed:
            hint = difflib.get_close_matches(str(key), allowed, n=1)
            tip = f"; did you mean {hint[0]!r}?" if hint else ""
            raise Invalid(join(path, key), f"unknown key{tip} (allowed: {', '.join(allowed)})")


def require(data: Mapping[Any, Any], path: str, key: str, check: Checker) -> Any:
    """``check(data[key])``; a missing key is :class:`Invalid` saying what was expected."""
    if key not in data:
        raise Invalid(join(path, key), f"missing required key, expected {check.expected}")
    return check(data[key], join(path, key))


# ---------------------------------------------------------- section tables


class Key(NamedTuple):
    """One key of a section: its checker, whether required, the field it fills."""

    check: Checker
    required: bool = False
    attr: Optional[str] = None


def fields(data: Any, path: str, spec: Mapping[str, Key]) -> dict[str, Any]:
    """Validate a mapping against ``spec``; return the keys given, as field kwargs."""
    mapping(data, path, f"a mapping with keys {', '.join(spec)}")
    known(data, path, spec)
    return {
        k.attr or key: require(data, path, key, k.check)
        for key, k in spec.items()
        if k.required or key in data
    }


def fields_schema(spec: Mapping[str, Key]) -> Schema:
    """The JSON Schema of a mapping validated by :func:`fields` against ``spec``.

    Every key carries its checker's fragment and, as ``description``, its
    ``expected`` text; unknown keys are rejected (``additionalProperties: false``).
    """
    schema: Schema = {
        "type": "object",
        "properties": {
            key: {"description": k.check.expected, **k.check.schema()} for key, k in spec.items()
        },
        "additionalProperties": False,
    }
    required = [key for key, k in spec.items() if k.required]
    if required:
        schema["required"] = required
    return schema


def section(
    cls: Callable[..., Any],
    spec: Mapping[str, Key],
    post: Optional[Callable[[Any, str], None]] = None,
) -> Checker:
    """Checker building ``cls`` from a mapping validated against ``spec``.

    Parameters
    ----------
    cls : type
        A config dataclass, called with the field kwargs.
    spec : dict of str to Key
    post : callable, optional
        ``post(obj, path)``, a cross-key check raising :class:`Invalid`.
    """

    @described(f"a mapping with keys {', '.join(spec)}", lambda: fields_schema(spec))
    def check(value: Any, path: str) -> Any:
        obj = cls(**fields(value, path, spec))
        if post is not None:
            post(obj, path)
        return obj

    return check
