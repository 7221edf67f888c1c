"""The core shaft as the workshop needs it: a dimensioned DXF drawing (ezdxf).

Units are millimetres ($INSUNITS = 4).  The x axis is the axial position along the
land, from datum A: the shaft's station that sits in the orifice at impact (stroke
s = 0); the stroke runs in +x (the direction the orifice travels along the shaft while
the blocks close).  The outline is the diameter d(s) = 2 (R_p - h(s)), drawn as both
flanks about the centre line, point by point as designed (no smoothing).

At every station of the machining table (output/machining.py, the same rows as the
report's) the drawing carries the diameter as a linear dimension, with the diameter's
tolerance band of the part's tolerance analysis where there is one, and the station's
position as an ordinate dimension from datum A.  The title block names the part, the
problem, the date, shockopt's version and the profile's SHA-256, and states the units.
The file is reproducible: the same profile and title give the same bytes."""

from __future__ import annotations

from pathlib import Path

import numpy as np

DIMSTYLE = "EZDXF"  # ezdxf's standard style (setup=True), metric


def shaft_dxf(path: Path, stroke_m, diameter_m, title: list[str], stations=(), band=None):
    """Write the drawing to ``path`` (DXF R2010).  ``stations``: (s [m], d [m]) pairs to
    dimension; ``band``: the diameter's tolerance (lower, upper) [m] or None."""
    import ezdxf

    fixed = ezdxf.options.write_fixed_meta_data_for_testing
    ezdxf.options.write_fixed_meta_data_for_testing = True  # no clock, no random GUIDs:
    try:  # the same profile gives the same file (its hash is in the report)
        _draw(ezdxf, path, stroke_m, diameter_m, title, stations, band)
    finally:
        ezdxf.options.write_fixed_meta_data_for_testing = fixed


def _draw(ezdxf, path, stroke_m, diameter_m, title, stations, band):
    s = np.asarray(stroke_m, float) * 1e3
    r = np.asarray(diameter_m, float) * 1e3 / 2
    doc = ezdxf.new("R2010", setup=True)  # setup: the standard linetypes and dimstyles
    doc.header["$INSUNITS"] = 4  # mm
    doc.header["$MEASUREMENT"] = 1  # metric
    for name, color in (("OUTLINE", 7), ("NOTES", 3), ("DIMENSIONS", 4), ("TITLE", 7)):
        doc.layers.add(name, color=color)
    doc.layers.add("CENTER", color=1, linetype="CENTER")
    msp = doc.modelspace()
    msp.add_lwpolyline(list(zip(s, r, strict=True)), dxfattribs={"layer": "OUTLINE"})
    msp.add_lwpolyline(list(zip(s, -r, strict=True)), dxfattribs={"layer": "OUTLINE"})
    for x, rx in ((s[0], r[0]), (s[-1], r[-1])):  # the ends of the drawn land
        msp.add_line((x, -rx), (x, rx), dxfattribs={"layer": "OUTLINE"})
    span = s[-1] - s[0]
    h = max(span, 2 * r.max()) / 60  # text height
    msp.add_line((s[0] - 0.05 * span, 0), (s[-1] + 0.05 * span, 0), dxfattribs={"layer": "CENTER"})
    top = r.max() + 3 * h
    msp.add_line((s[0], -top), (s[0], top), dxfattribs={"layer": "NOTES"})
    msp.add_text(
        "DATUM A: s = 0, the station in the orifice at impact",
        height=h,
        dxfattribs={"layer": "NOTES"},
    ).set_placement((s[0], top + 6 * h))
    _dimensions(msp, stations, band, r.max(), h)
    y = -top - 2 * h
    msp.add_line((s[0], y), (s[0] + 0.3 * span, y), dxfattribs={"layer": "NOTES"})
    tip = s[0] + 0.3 * span
    msp.add_lwpolyline(
        [(tip - 2 * h, y + h), (tip, y), (tip - 2 * h, y - h)], dxfattribs={"layer": "NOTES"}
    )
    msp.add_text("STROKE DIRECTION (+s)", height=h, dxfattribs={"layer": "NOTES"}).set_placement(
        (tip + h, y - h / 2)
    )
    _title_block(msp, title, band, (s[0], y - 4 * h), h, span)
    doc.saveas(path)


def _dimensions(msp, stations, band, r_max, h):
    """A diameter dimension (with the tolerance band) and an ordinate dimension of its
    position from datum A at every station."""
    attribs = {"layer": "DIMENSIONS"}
    override = {"dimtxt": h * 0.6, "dimasz": h * 0.5, "dimdec": 3, "dimtdec": 3}
    for s_m, d_m in stations:
        x, rx = s_m * 1e3, d_m * 1e3 / 2
        dim = msp.add_linear_dim(
            base=(x, 0.0),
            p1=(x, -rx),
            p2=(x, rx),
            angle=90,
            dimstyle=DIMSTYLE,
            override=override,
            dxfattribs=attribs,
        )
        if band is not None:  # the tolerance on d: upper +, lower as a positive number
            dim.set_tolerance(band[1] * 1e3, -band[0] * 1e3, hfactor=0.7, dec=3)
        dim.render()
        msp.add_ordinate_x_dim(
            feature_location=(x, rx),
            offset=(0.0, r_max - rx + 3 * h),
            origin=(0.0, 0.0),
            dimstyle=DIMSTYLE,
            override={**override, "dimdec": 3},
            dxfattribs=attribs,
        ).render()


def _title_block(msp, title, band, origin, h, span):
    """The title block: a frame with the part's lines, its tolerance and the units."""
    lines = [*title]
    lines.append(
        f"TOLERANCE ON d: {band[0] * 1e3:+.3f} / {band[1] * 1e3:+.3f} mm (tolerance analysis)"
        if band is not None
        else "TOLERANCE ON d: none given (no tolerance analysis of this part)"
    )
    lines.append("UNITS: mm; diameters d(s) = 2 (R_p - h(s)); true scale")
    x0, y0 = origin
    width = max(0.9 * span, 60 * h * 0.6)
    height = (1.6 * len(lines) + 1) * h
    msp.add_lwpolyline(
        [(x0, y0), (x0 + width, y0), (x0 + width, y0 - height), (x0, y0 - height)],
        close=True,
        dxfattribs={"layer": "TITLE"},
    )
    for k, line in enumerate(lines):
        msp.add_text(line, height=h * 0.8, dxfattribs={"layer": "TITLE"}).set_placement(
            (x0 + h * 0.5, y0 - (1.4 + 1.6 * k) * h)
        )
