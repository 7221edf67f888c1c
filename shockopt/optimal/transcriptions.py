"""The transcriptions by name: the rows of
:data:`shockopt.config.transcription_kinds.TRANSCRIPTION_KINDS`, their classes.

A new transcription implements :class:`shockopt.optimal.base.Transcription` in its
own module and adds its row there; nothing here changes.
"""

from __future__ import annotations

import importlib
from functools import cache

from shockopt.config.transcription_kinds import TRANSCRIPTION_KINDS
from shockopt.optimal.base import Transcription
from shockopt.optimal.formulation import Formulation


@cache
def transcription_class(name: str) -> type[Transcription]:
    """The class of the transcription ``name`` (its row's ``implementation``)."""
    module, cls = TRANSCRIPTION_KINDS[name].implementation.split(":")
    return getattr(importlib.import_module(module), cls)


def transcribe(problem, name: str | None = None) -> Transcription:
    """The problem's formulation transcribed as its ``solver:`` block says (or by the
    transcription ``name``)."""
    cls = transcription_class(name or problem.solver.transcription)
    return cls(Formulation.of(problem), problem.solver)
