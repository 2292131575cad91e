"""A shipped scenario with overrides, for the tests (one definition, imported by name)."""

from pathlib import Path

import yaml

from pursuit_ocp import scenario_from_dict

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def ex3a(**controller):
    """``ex3a-closed-loop-12`` (v_max 1.2 m/s, closed loop) with ``controller`` keys set."""
    raw = yaml.safe_load((SCENARIOS / "ex3a-closed-loop-12.yaml").read_text())
    raw["controller"] = {**raw["controller"], **controller}
    return scenario_from_dict(raw)
