"""The closed loop: intent prediction, the robot interface, the shrinking-horizon loop.

:mod:`.intent` (predictions from measurements), :mod:`.rules` (encounter rules),
:mod:`.robot` (the Robot interface, PIDTracker), :mod:`.camera` (SimulatedCamera),
:mod:`.plant` (SimulatedUnicycle, BrakingUnicycle), :mod:`.history` (measurement history),
:mod:`.replan` (one replan and the replan policy), :mod:`.plans` (the acceptance check, the
warm start, the tracking reference), :mod:`.details` (its viewer details),
:mod:`.replan_setup` (the replan problem from history), :mod:`.sensing` (the region
of interest), :mod:`.loop` (run_mission),
:mod:`.sources` (the measurement-source interface the loop reads from), :mod:`.events`
(the structured log), :mod:`.foresight` (every object's prediction and its
uncertainty, the predictor chosen on the object's own innovations).
"""

from .camera import SimulatedCamera
from .events import LOG_KINDS, LogEntry, Note
from .foresight import Foresight, candidates
from .history import MeasurementHistory
from .intent import PREDICTORS, Prediction, predict
from .loop import MODES, MissionResult, run_mission
from .plant import BrakingUnicycle, SimulatedUnicycle
from .replan import (
    MARGIN_TOLERANCE,
    Replanner,
    check_plan,
    hold_plan,
    replan_problem,
    tracking_reference,
    warm_guess,
)
from .robot import Measurement, PIDTracker, Robot, wrap_angle
from .sources import MeasurementSource, RobotCamera
from .rules import Encounter, Settings, adapt_settings, classify_encounter, scheduled_settings

__all__ = [
    "Foresight",
    "candidates",
    "SimulatedCamera",
    "LOG_KINDS",
    "LogEntry",
    "Note",
    "MeasurementHistory",
    "PREDICTORS",
    "Prediction",
    "predict",
    "MODES",
    "MissionResult",
    "run_mission",
    "SimulatedUnicycle",
    "BrakingUnicycle",
    "MARGIN_TOLERANCE",
    "Replanner",
    "check_plan",
    "hold_plan",
    "replan_problem",
    "tracking_reference",
    "warm_guess",
    "Measurement",
    "PIDTracker",
    "Robot",
    "wrap_angle",
    "Encounter",
    "Settings",
    "adapt_settings",
    "classify_encounter",
    "scheduled_settings",
    "MeasurementSource",
    "RobotCamera",
]
