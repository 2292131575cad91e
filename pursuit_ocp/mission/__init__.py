"""The closed loop: intent prediction, the robot interface, the shrinking-horizon loop."""
from .loop import MissionResult, run_mission, warm_guess

__all__ = ["MissionResult", "run_mission", "warm_guess"]
