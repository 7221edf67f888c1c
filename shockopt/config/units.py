"""Units at the boundary: problem-file values with units become SI floats.

Inside shockopt every quantity is SI.  Problem files may give plain numbers
(read as SI) or strings such as ``"100 mm"``, ``"15 m/s"`` or
``"0.55 Pa*s^0.9"``, converted here with pint.  Reports convert back to
engineering units with :data:`ENGINEERING`.
"""

from __future__ import annotations

import math
import re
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


NUMBER = r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?"
_QUANTITY = re.compile(rf"^\s*({NUMBER})\s*(.*?)\s*$")
#: what a unit expression may contain: names, *, /, ^ or ** with a number, spaces, ( )
_UNIT = re.compile(
    r"^[A-Za-z_µ°Ω%][A-Za-z0-9_µ°Ω%]*(?:\s*(?:[*/]|\*\*|\^)?\s*[A-Za-z0-9_µ°Ω%.()+-]+)*$"
)


def short(value, width: int = 40) -> str:
    """repr(value) cut to ``width`` characters, for one-line messages."""
    r = repr(value)
    return r if len(r) <= width else r[: width - 3] + "..."


def to_si(value, unit: str) -> float:
    """Convert a number (already SI) or a quantity string to a float in ``unit``.

    A string is one number followed by a unit expression (``"1.5 mm"``,
    ``"0.55 Pa*s^0.9"``); anything else ("1.2.3 mm", "mm 3", "1.5 mm)") is
    rejected, never guessed.  Raises ValueError with a message that says what is
    allowed.
    """
    if isinstance(value, bool):
        raise ValueError(f"expected a number or a quantity in {unit}, got {value!r}")
    if isinstance(value, int | float):
        try:
            out = float(value)
        except OverflowError:
            raise ValueError(f"number too large (in {unit})") from None
    elif isinstance(value, str):
        out = _parse(value, unit)
    else:
        raise ValueError(f"expected a number or a quantity in {unit}, got {short(value)}")
    if not math.isfinite(out):
        raise ValueError(f"must be a finite number (in {unit}), got {short(value)}")
    return out


def _parse(text: str, unit: str) -> float:
    m = _QUANTITY.match(text)
    bad = f"cannot read {short(text)} as a quantity in {unit} (write e.g. '1.5 mm')"
    if m is None:
        raise ValueError(bad)
    number, units = m.groups()
    if not units:
        return float(number)
    if len(units) > 60 or not _UNIT.match(units) or units.count("(") != units.count(")"):
        raise ValueError(bad)
    ureg = _registry()
    try:  # pint's parser can fail in many ways (TokenError, AssertionError, ...)
        parsed = ureg.parse_units(units)
        q = float(number) * parsed
        return float(q.to(unit).magnitude)
    except Exception as e:  # noqa: BLE001 - every parser failure is the same bad input
        import pint

        if isinstance(e, pint.errors.DimensionalityError):
            raise ValueError(
                f"{short(text)} is not a quantity in {unit} "
                f"(its dimension is {(1 * parsed).dimensionality})"
            ) from None
        raise ValueError(bad) from None


#: temperature units a problem file may use (offset units: pint converts them as points
#: on a scale, not as factors)
_TEMPERATURE = {
    "K": "kelvin",
    "kelvin": "kelvin",
    "degC": "degC",
    "°C": "degC",
    "celsius": "degC",
    "degF": "degF",
    "°F": "degF",
}


def to_kelvin(value) -> float:
    """A temperature: a number (K) or ``"40 degC"``, ``"40 °C"``, ``"313.15 K"``,
    ``"104 degF"``; in K, above absolute zero."""
    if isinstance(value, str):
        m = _QUANTITY.match(value)
        unit = _TEMPERATURE.get(m.group(2)) if m else None
        if unit is None:
            raise ValueError(
                f"cannot read {short(value)} as a temperature (write e.g. '40 degC' or '313.15 K')"
            )
        out = float(_registry().Quantity(float(m.group(1)), unit).to("kelvin").magnitude)
    else:
        out = to_si(value, "K")
    if not out > 0:
        raise ValueError(f"must be above absolute zero, got {short(value)}")
    return out
