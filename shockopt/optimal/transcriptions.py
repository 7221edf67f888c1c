"""The transcriptions by name (``solver.transcription``): name -> class.

A new transcription implements :class:`shockopt.optimal.base.Transcription`
and is added here.
"""

from __future__ import annotations

from shockopt.optimal.base import Transcription
from shockopt.optimal.collocation import TimeCollocation
from shockopt.optimal.formulation import Formulation
from shockopt.optimal.profile import ProfileCollocation

TRANSCRIPTIONS: dict[str, type[Transcription]] = {
    "time": TimeCollocation,
    "profile": ProfileCollocation,
}


def transcribe(problem) -> Transcription:
    """The problem's formulation transcribed as its ``solver:`` block says."""
    return TRANSCRIPTIONS[problem.solver.transcription](Formulation.of(problem), problem.solver)
