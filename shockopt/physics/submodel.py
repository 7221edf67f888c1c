"""A submodel: each effect beyond the paper's damper, as one object that owns its states.

The paper's damper (eq. 46) is one law of the gap, C(h) V^n.  Each effect this model
adds to it (the jet's kinetic loss, turbulent friction, a compressible oil column, the
oil's heating) is a :class:`Submodel`: it declares its field states, the parameter rows
it reads, when a machine uses it and how it changes the damper, and
:class:`~shockopt.physics.model.ShockModel` is assembled from the active ones, as
PyBaMM assembles a model from its submodels.  The consumers (the summaries, the
report's submodel table, the adequacy warnings, the reverse method's refusal, the
trajectories' state names, the initial state) iterate the submodels instead of naming
them.

How a submodel acts on the damper (all hooks optional):

``properties``  changes to the values the gap's laws read (the heating's consistency at
                the oil's temperature);
``drop``        a term of the gap's pressure drop dp(q, h), in series with the viscous
                law's (the kinetic loss, turbulent friction); with ``coefficients``,
                ``newton`` and ``asymptote`` the gap flow inverts the sum of the active
                terms;
``pressure``    the chamber pressure from the submodel's own states (the compressible
                column: the gap flow then follows from dp(q, h) = p); at most one;
``rates``       the rates of its states, given the damper's variables (q, p, the power
                the gap dissipates);
``outputs``     its figures of the flow function (stored energy, the column's stiffness
                and the stroke its compression takes);
``end_figures`` the verified run's figures it adds to summary.json (``verified``);
``warnings``    the adequacy sentences when a run leaves what the model holds (asked of
                the inactive submodels too: a missing effect is what it warns of).

A new effect is its file (a subclass), its entry in
:func:`shockopt.physics.submodels.registered`, and its keys in the file grammar
(docs/development.md).
"""

from __future__ import annotations

from dataclasses import dataclass

from shockopt.physics.states import State


@dataclass(frozen=True)
class Submodel:
    """An effect of the damper model; subclasses override what they change (the module
    docstring).  Frozen and hashable: a ShockModel of submodels is a cache key."""

    #: the name (summary.json, the report, ShockModel.names)
    name: str = ""
    #: its field states, after the bodies', in this order
    states: tuple[State, ...] = ()
    #: the parameter rows (model.<key>) that only this submodel reads
    keys: tuple[str, ...] = ()
    #: the problem file's switch (model.<switch>: true) that makes it active, if any
    switch: str | None = None
    #: whether it is part of the paper's idealized damper
    paper: bool = False
    #: the parameter vector's entries it derives from the machine (:meth:`derived`)
    derived_symbols: tuple[str, ...] = ()

    def active(self, machine) -> bool:
        """Whether a machine of these values has it (default: its switch is on)."""
        return bool(self.switch and getattr(machine, self.switch, False))

    def idealized(self, machine) -> bool:
        """Whether, active with these values, it leaves the damper the paper's."""
        return self.paper

    def describe(self, machine) -> str:
        """One line: the effect with its values (for a machine that has it)."""
        return self.name

    def how(self) -> str:
        """How a problem file turns it on."""
        return f"set model.{self.switch}: true" if self.switch else "the machine decides"

    def derived(self, machine) -> dict:
        """Entries of the parameter vector derived from the machine (symbol -> SI)."""
        return {}

    def initial(self, p: dict) -> dict:
        """Its states' values at impact, by name (default 0)."""
        return {}

    def properties(self, v: dict, p: dict) -> dict:
        """Values of ``p`` the gap's laws read, as they are at the states ``v``."""
        return {}

    def drop(self, q, v: dict, p: dict):
        """Its term of the gap's pressure drop at the flow q [Pa] (smooth and odd), or
        None."""
        return None

    def coefficients(self, v: dict, p: dict):
        """The term's coefficients at the gap and states ``v``, computed once for all the
        flow's Newton steps (each would otherwise add its own copy to the graph)."""
        raise NotImplementedError(f"{self.name}: a drop term needs coefficients()")

    def newton(self, w, c, p: dict):
        """(term, d term / d ln q) at q = exp(w) > 0 from the coefficients ``c``."""
        raise NotImplementedError(f"{self.name}: a drop term needs newton()")

    def asymptote(self, c, p: dict):
        """(c, e): a power c q^e that the term approaches and does not exceed much, for
        the Newton start (each term's own solution of c q^e = P bounds the flow)."""
        raise NotImplementedError(f"{self.name}: a drop term needs asymptote()")

    def pressure(self, v: dict, p: dict, unilateral: bool):
        """The chamber pressure from its states [Pa], or None."""
        return None

    def dissipation(self, v: dict, p: dict):
        """The power the gap dissipates [W] when it is not A_p q dp, or None."""
        return None

    def rates(self, v: dict, p: dict) -> dict:
        """d/dt of its states, by name; ``v`` holds the states and the damper's
        variables (``q``, ``P``, ``F_DM``, ``dissipation``, ``s``, ``V``, ``h``)."""
        return {}

    def outputs(self, v: dict, p: dict) -> dict:
        """Flow-function outputs it provides instead of the defaults (``stored``,
        ``stiffness``, ``compression``)."""
        return {}

    def end_figures(self, x, model, p) -> dict:
        """summary.json's ``verified`` figures it adds, from the run's states x (N, nx)."""
        return {}

    def warnings(self, problem, adequacy: dict) -> list[str]:
        """The adequacy sentences where the run leaves what the model holds."""
        return []
