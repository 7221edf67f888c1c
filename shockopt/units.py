"""Units at the boundary: problem-file values with units become SI floats.

Inside shockopt every quantity is SI.  Problem files may give plain numbers
(read as SI) or strings such as ``"100 mm"``, ``"15 m/s"`` or
``"0.55 Pa*s^0.9"``, converted here with pint.  Reports convert back to
engineering units with :data:`ENGINEERING`.
"""

from __future__ import annotations

import math
from functools import cache

#: Display units of the reports: SI value * factor = value in the unit.
ENGINEERING = {
    "time": ("ms", 1e3),
    "force": ("MN", 1e-6),
    "length": ("mm", 1e3),
    "gap": ("mm", 1e3),
    "pressure": ("MPa", 1e-6),
    "impulse": ("kN s", 1e-3),
    "velocity": ("m/s", 1.0),
}


@cache
def _registry():
    import pint  # imported lazily: creating a registry costs ~0.3 s

    return pint.UnitRegistry()


def to_si(value, unit: str) -> float:
    """Convert a number (already SI) or a quantity string to a float in ``unit``.

    Raises ValueError with a message that says what is allowed.
    """
    if isinstance(value, bool):
        raise ValueError(f"expected a number or a quantity in {unit}, got {value!r}")
    if isinstance(value, int | float):
        out = float(value)
    elif isinstance(value, str):
        try:
            out = float(value)
        except ValueError:
            out = _parse(value, unit)
    else:
        raise ValueError(f"expected a number or a quantity in {unit}, got {value!r}")
    if not math.isfinite(out):
        raise ValueError(f"must be a finite number (in {unit}), got {value!r}")
    return out


def _parse(text: str, unit: str) -> float:
    import pint

    ureg = _registry()
    try:
        q = ureg.Quantity(text)
    except (pint.errors.PintError, ValueError, TypeError, AttributeError, SyntaxError):
        raise ValueError(f"cannot read {text!r} as a quantity in {unit}") from None
    try:
        return float(q.to(unit).magnitude)
    except pint.errors.DimensionalityError:
        raise ValueError(
            f"{text!r} is not a quantity in {unit} (its dimension is {q.dimensionality})"
        ) from None
