"""The design problem as the inner layers read it: frozen sets of SI values.

A problem file's grammar (:mod:`shockopt.config`, pydantic) validates what a user
wrote and stops at ``api`` and ``jobs``: :meth:`Problem.to_domain
<shockopt.config.schema.Problem.to_domain>` turns it into a :class:`DesignProblem`,
which the transcriptions, the simulator, the verification and the reports read.
Variants (a mesh's intervals, held parameters, a scenario's values) are
``dataclasses.replace`` of it, never a re-validated copy of the file.

Modules: :mod:`~shockopt.domain.machine` (the machine's values), :mod:`~shockopt.domain.settings`
(the design's, solver's and simulation's settings), :mod:`~shockopt.domain.problem` (the
problem, its scenarios and cases).
"""
