"""The structured mission log: every entry is ``{t, kind, text, ...data}``.

The loop and its parts report what happened as :class:`Note` s (a kind from
:data:`LOG_KINDS`, the human line, and optional data); the loop stamps each with
the mission time into a :class:`LogEntry`. ``text`` is the line the log had
before it was structured, so a reader can still print it; ``kind`` lets a
program select entries without parsing text. Every kind the mission can log is
listed once, here.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

__all__ = ["LOG_KINDS", "Note", "LogEntry"]

#: Every kind of mission log entry and what it records.
LOG_KINDS: dict[str, str] = {
    "replan": "a replan's plan was adopted (iterations, solve time, cost, horizon)",
    "rejected": "one attempt of a replan produced no acceptable plan, and why",
    "fallback": "no plan was adopted: the previous plan is kept, or the robot holds",
    "skipped": "a replan was not attempted (the predicted target end is out of reach)",
    "adjust": "a setting of this replan's problem was adjusted (speed barrier, terminal point)",
    "rules": "an encounter rule's decision (controller.adaptive_rules)",
    "early-replan": "the extra replan at the first camera frame after the first plan's",
    "final": "too little horizon left to replan: the last plan is followed to the end",
    "stale": "an object has had no new measurement for longer than controller.stale_after",
    "seen-again": "a stale object was measured again",
    "roi-enter": "an object entered the region of interest",
    "roi-exit": "an object left the region of interest",
    "recovery": "the robot is inside a predicted margin: plans may not bring it closer",
    "intervention": "the safety layer replaced the tracked command (start and end of each)",
    "deadline": "a replan ran out of its time budget",
    "retry": "a replan out of its budget without a converged plan is retried at the next frame",
    "unconverged": "a replan out of its budget adopted a feasible iterate not yet converged",
    "class-switch": "an adopted plan passes an obstacle on the other side from the plan before",
    "intercepted": "the pursuer reached the true target's interception ball",
    "end": "the mission reached T_int",
    "outcome": "the mission's outcome, final miss and fallback count",
}


@dataclass(frozen=True)
class Note:
    """One event before it is time-stamped.

    Attributes
    ----------
    kind : str
        One of :data:`LOG_KINDS`.
    text : str
        The human-readable line (without the time stamp).
    data : mapping
        Extra JSON-ready values (numbers in SI units, names, lists).
    """

    kind: str
    text: str
    data: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.kind not in LOG_KINDS:
            raise ValueError(f"kind must be one of {sorted(LOG_KINDS)}, got {self.kind!r}")


@dataclass(frozen=True)
class LogEntry:
    """One time-stamped entry of a mission's ``log``.

    Attributes
    ----------
    t : float
        Mission time, s.
    kind : str
        One of :data:`LOG_KINDS`.
    text : str
        The human-readable line (without the time stamp).
    data : mapping
        Extra JSON-ready values of this kind of entry.
    """

    t: float
    kind: str
    text: str
    data: Mapping[str, Any] = field(default_factory=dict)

    @classmethod
    def stamp(cls, t: float, note: Note) -> "LogEntry":
        """The entry of ``note`` at mission time ``t`` (s)."""
        return cls(float(t), note.kind, note.text, dict(note.data))

    def to_dict(self) -> dict[str, Any]:
        """``{t, kind, text, **data}``, the entry's JSON object."""
        return {"t": self.t, "kind": self.kind, "text": self.text, **self.data}

    def __str__(self) -> str:
        return f"t={self.t:7.3f} {self.text}"
