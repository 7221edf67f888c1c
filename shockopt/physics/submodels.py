"""The registry of submodels (:class:`~shockopt.physics.submodel.Submodel`): the
package's own, in the order their states and terms are assembled, and any a user or a
test registers after them."""

from __future__ import annotations

from shockopt.physics.submodel import Submodel

_extra: list[Submodel] = []


def registered() -> tuple[Submodel, ...]:
    """Every submodel, in the order their states and terms are assembled."""
    from shockopt.physics.column import COLUMN
    from shockopt.physics.damper import KINETIC_LOSS
    from shockopt.physics.heating import HEATING
    from shockopt.physics.turbulence import TURBULENT_GAP

    return (KINETIC_LOSS, TURBULENT_GAP, COLUMN, HEATING, *_extra)


def register(sub: Submodel) -> None:
    """Add a submodel after the package's own (a test's, a user's); undo with
    :func:`unregister`."""
    if any(s.name == sub.name for s in registered()):
        raise ValueError(f"a submodel named {sub.name!r} is registered already")
    _extra.append(sub)


def unregister(sub: Submodel) -> None:
    _extra.remove(sub)


def switches() -> tuple[str, ...]:
    """The problem file's switches (model.<switch>: true) of the registered submodels."""
    return tuple(s.switch for s in registered() if s.switch)
