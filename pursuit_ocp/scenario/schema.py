"""The scenario format as a JSON Schema (draft 2020-12), generated from the loader's tables.

Nothing here is written by hand: the sections come from the key tables of
:mod:`.loader` (:data:`.loader.SCENARIO_KEYS` and the sections it nests), each
key from its checker's ``schema()`` fragment (:mod:`.checks`), the motion
laws from :data:`.laws.LAWS`, and the names of back ends, predictors, modes
and robot kinds from :mod:`.registry` when the schema is made. ``pursuit-solve
--schema`` prints it, for editors (the YAML language server) to validate and
complete scenario files.

The schema accepts a superset of what the loader accepts: rules between
values (increasing times, unique obstacle names, ``window > degree``,
feasibility) and the loader's rejection of integral floats (``nodes: 40.0``)
are only checked by the loader.
"""

from __future__ import annotations

from .checks import fields_schema
from .laws import law_schema
from .key_tables import SCENARIO_KEYS

__all__ = ["SCHEMA_ID", "scenario_schema"]

#: The ``$id`` of the schema; its last part is the SCENARIO-SPEC version.
SCHEMA_ID = "urn:pursuit-ocp:scenario:1"


def scenario_schema() -> dict:
    """The JSON Schema of a scenario file (SCENARIO-SPEC v1).

    Returns
    -------
    dict
        A draft 2020-12 schema, JSON-serialisable: every section with its
        keys (``additionalProperties: false``, ``required``), each key with
        its type and bounds and, as ``description``, the text the loader's
        messages use; motion laws in ``$defs`` (``motion``, and
        ``segment_motion`` for the segments of ``phases``).

    Raises
    ------
    LookupError
        If a list of allowed names is still empty (import :mod:`pursuit_ocp`
        first, which registers them all).
    """
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": SCHEMA_ID,
        "title": "pursuit-ocp scenario",
        "description": "A scenario of pursuit_ocp (SCENARIO-SPEC v1): mission, pursuer, "
        "weights, target and obstacles with their motion laws, and optional "
        "solver, controller and robot sections.",
        **fields_schema(SCENARIO_KEYS),
        "$defs": {"motion": law_schema(segment=False), "segment_motion": law_schema(segment=True)},
    }
