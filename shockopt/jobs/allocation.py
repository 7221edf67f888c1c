"""Tolerance allocation: for each input of ``tolerances.allocate.inputs``, the widest band
that keeps the part's yield at or above ``tolerances.allocate.yield``, the other inputs
at their declared spreads.

The yield is judged by its one-sided 95 % lower confidence bound (Clopper-Pearson) over
the analysis's samples, so that a band is bought with the Monte Carlo's confidence.  The
band is the declared spread scaled by a factor s: every sample keeps its random numbers
(common random numbers across the search) and only the allocated input's deviation from
its nominal value is scaled, so the yield's change between two bands is the bands', not
the draws'.  s is searched by doubling from the declared spread (s = 1) up to MAX_SCALE,
or from it down to 0, then by bisection to RESOLUTION.  When even s = 0 (the input held
at its nominal value) misses the floor, no band of it does, and the result says so.
"""

from __future__ import annotations

import numpy as np

from shockopt.config.tolerances import GAP_INPUTS

#: the widest band searched, times the declared one; the bisection's resolution in s
MAX_SCALE, RESOLUTION = 8.0, 1 / 32
#: the confidence of the yield's lower bound
CONFIDENCE = 0.95


def lower_bound(met: int, n: int, confidence: float = CONFIDENCE) -> float:
    """The one-sided Clopper-Pearson lower confidence bound of a share met/n."""
    from scipy.stats import beta

    return 0.0 if met == 0 else float(beta.ppf(1.0 - confidence, met, n - met + 1))


def scaled(values: dict, key: str, nominal: float, s: float) -> dict:
    """The samples with ``key``'s deviation from ``nominal`` scaled by s (the same random
    numbers: a uniform's z, a normal's z, the waviness's phase)."""
    out = dict(values)
    out[key] = nominal + s * (np.asarray(values[key]) - nominal)
    return out


def allocate(spec, model, evaluate, say=lambda text: None, declared_met=None) -> dict:
    """``allocation`` of summary.json: per input, the band, its yield and lower bound.

    ``evaluate(values)`` runs every sample of ``values`` (the draw's dict of arrays) and
    returns the number that meet; ``model`` the nominal values (a ModelSpec);
    ``declared_met``: the analysis's own count at the declared spreads (s = 1), when run."""
    floor = spec.allocate.yield_
    values = spec.draw(model)
    n = spec.samples
    out = {}
    for key in spec.allocate.inputs:
        nominal = 0.0 if key in GAP_INPUTS else float(getattr(model, key))
        cache = (
            {} if declared_met is None else {1.0: (declared_met / n, lower_bound(declared_met, n))}
        )

        def at(s, key=key, nominal=nominal, cache=cache):
            if s not in cache:
                say(f"allocation: {key} at {s:.3g} x its declared spread")
                met = evaluate(scaled(values, key, nominal, s))
                cache[s] = (met / n, lower_bound(met, n))
            return cache[s]

        def ok(s):
            return at(s)[1] >= floor

        if not ok(0.0):
            inside, outside = 0.0, None
        elif ok(1.0):
            inside, outside = 1.0, None
            while inside < MAX_SCALE:
                trial = min(2 * inside, MAX_SCALE)
                if not ok(trial):
                    outside = trial
                    break
                inside = trial
        else:
            inside, outside = 0.0, 1.0
        if outside is not None:
            while outside - inside > RESOLUTION:
                mid = 0.5 * (inside + outside)
                inside, outside = (mid, outside) if ok(mid) else (inside, mid)
        out[key] = _band(spec, key, nominal, inside, at(inside), floor, outside is None)
    return out


def _band(spec, key, nominal, s, at, floor, open_end) -> dict:
    """One input's allocation record (SI): its band in the declared form and as a
    half width (normal: 1.96 std, the band 95 % of the shots fall in)."""
    d = spec.inputs[key]
    width = s * d.width  # std or half width, SI or a fraction
    half = width * (1.96 if d.distribution == "normal" else 1.0)
    yield_, lower = at
    rec = {
        "distribution": d.distribution,
        "scale_of_declared": s,
        "declared": d.width,
        "yield": yield_,
        "yield_lower95": lower,
        "floor": floor,
        "met": bool(lower >= floor),
        # the search reached MAX_SCALE (or the declared spread alone) without failing
        "at_search_end": bool(open_end and s >= MAX_SCALE),
        "nominal": nominal,
    }
    if d.relative:
        rec["rel_half_width"] = half
        if d.distribution == "normal":
            rec["rel_std"] = width
    else:
        rec["half_width"] = half
        if d.distribution == "normal":
            rec["std"] = width
    return rec


def sentence(key: str, rec: dict) -> str:
    """A purchase specification: 'pad spring rate within +-4.1 % of 500 MN/m (...)'."""
    from shockopt.physics.parameters import BY_KEY

    p = BY_KEY.get(key)
    names = {
        "pad_stiffness": "pad spring rate",
        "oil_temperature": "oil temperature",
        "gap_offset": "shaft diameter (the machining tolerance, a uniform gap error)",
    }
    name = names.get(key, p.label if p else key.replace("_", " "))
    lo = f"yield {rec['yield'] * 100:.1f} %, lower 95 % bound {rec['yield_lower95'] * 100:.1f} %"
    if not rec["met"]:
        return (
            f"{name}: no band reaches a {rec['floor'] * 100:.3g} % yield: held at its nominal "
            f"value the part's yield is {rec['yield'] * 100:.1f} % (lower 95 % bound "
            f"{rec['yield_lower95'] * 100:.1f} %): the other inputs must be bought tighter"
        )
    if key == "oil_temperature":
        nominal = f"{rec['nominal'] - 273.15:.4g} degC"
        band = f"+-{rec['half_width']:.3g} K"
    elif p is not None and "rel_half_width" in rec:
        nominal = f"{rec['nominal'] * p.factor:.4g} {p.display}"
        band = f"+-{rec['rel_half_width'] * 100:.3g} %"
    elif p is not None:
        nominal = f"{rec['nominal'] * p.factor:.4g} {p.display}"
        band = f"+-{rec['half_width'] * p.factor:.3g} {p.display}"
    elif key == "gap_offset":  # the machining's uniform gap error: the shaft's diameter
        nominal = "the drawing"
        band = f"+-{2 * rec['half_width'] * 1e6:.3g} um"
    else:  # another machining error (SI metres)
        nominal = "the drawing"
        band = f"+-{rec['half_width'] * 1e6:.3g} um"
    of = "parts" if key in GAP_INPUTS else "shots"
    normal = f" (95 % of the {of}; normal)" if rec["distribution"] == "normal" else ""
    more = " (at least: the search's widest band)" if rec["at_search_end"] else ""
    return f"{name} within {band}{normal} of {nominal}{more}: {lo}"
