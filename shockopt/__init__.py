"""shockopt: optimal-control design of the throttle core shaft of a hydraulic shock wave
simulator.

Modules by role: ``model`` (the equations, once, in CasADi), ``problem`` (YAML problem
files), ``simulate`` (CVODES forward simulation), ``ocp`` (collocation NLP), ``design``
and ``reverse`` (the two design methods), ``sweep`` (parameter studies), ``report``,
``outputs`` and ``plots`` (results), ``cli`` (the ``shockopt`` command).
"""

__version__ = "0.1.0"
