"""The transcriptions a design can be solved with: one row each (issue 30).

A row names the class that implements :class:`shockopt.optimal.base.Transcription`
(imported only by :mod:`shockopt.optimal.transcriptions`, so that the problem-file
schema and the simulation layer can read what a transcription designs without the
optimizer) and what the rest of shockopt needs to know of it.  A new transcription
is its module and one row here; ``solver.transcription`` accepts the selectable ones.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal


@dataclass(frozen=True)
class TranscriptionKind:
    """What a transcription designs, and what a problem may ask of it."""

    name: str
    implementation: str  # "module:Class"
    designs: Literal["h(t)", "h(s)"]  # a gap schedule mapped to a part, or the part itself
    selectable: bool  # by solver.transcription (else used by the strategy only)
    free_end_time: bool  # design.end_time: free
    scenarios: bool  # one part shared by scenarios
    summary: str  # one line for the problem's echo and the docs


TRANSCRIPTION_KINDS: dict[str, TranscriptionKind] = {
    k.name: k
    for k in (
        TranscriptionKind(
            "time",
            "shockopt.optimal.collocation:TimeCollocation",
            designs="h(t)",
            selectable=True,
            free_end_time=True,
            scenarios=False,
            summary="direct collocation in time of the gap schedule h(t), mapped to h(s)",
        ),
        TranscriptionKind(
            "profile",
            "shockopt.optimal.profile:ProfileCollocation",
            designs="h(s)",
            selectable=True,
            free_end_time=False,
            scenarios=True,
            summary="the part h(s) as a B-spline, every scenario collocated in time",
        ),
        TranscriptionKind(
            "shooting",
            "shockopt.optimal.shooting:ProfileShooting",
            designs="h(s)",
            selectable=False,
            free_end_time=False,
            scenarios=True,
            summary="the part h(s) shared by scenarios, each one CVODES run (single shooting)",
        ),
    )
}

#: the names ``solver.transcription`` accepts
SELECTABLE = tuple(name for name, k in TRANSCRIPTION_KINDS.items() if k.selectable)


def kind_of(name: str) -> TranscriptionKind:
    return TRANSCRIPTION_KINDS[name]
