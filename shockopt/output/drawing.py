"""The core shaft as the workshop needs it: a DXF drawing of its outline (ezdxf).

Units are millimetres ($INSUNITS = 4).  The x axis is the axial position along the
land, from the datum: the shaft's station that sits in the orifice at impact (stroke
s = 0); the stroke runs in +x (the direction the orifice travels along the shaft while
the blocks close).  The outline is the diameter d(s) = 2 (R_p - h(s)), drawn as both
flanks about the centre line; the datum and the stroke direction are marked, and a
title block names the part, the problem and the source of the drawing.  The profile
is drawn point by point as designed (no smoothing); the machining table of the report
gives the stations and the tolerance.  The file is reproducible: the same profile and
title give the same bytes."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def shaft_dxf(path: Path, stroke_m, diameter_m, title: list[str]) -> None:
    """Write the outline of the shaft d(s) to ``path`` (DXF R2010)."""
    import ezdxf

    fixed = ezdxf.options.write_fixed_meta_data_for_testing
    ezdxf.options.write_fixed_meta_data_for_testing = True  # no clock, no random GUIDs:
    try:  # the same profile gives the same file (its hash is in the report)
        _draw(ezdxf, path, stroke_m, diameter_m, title)
    finally:
        ezdxf.options.write_fixed_meta_data_for_testing = fixed


def _draw(ezdxf, path, stroke_m, diameter_m, title):
    s = np.asarray(stroke_m, float) * 1e3
    r = np.asarray(diameter_m, float) * 1e3 / 2
    doc = ezdxf.new("R2010", setup=True)  # setup: the standard linetypes (CENTER)
    doc.header["$INSUNITS"] = 4  # mm
    doc.layers.add("OUTLINE", color=7)
    doc.layers.add("CENTER", color=1, linetype="CENTER")
    doc.layers.add("NOTES", color=3)
    msp = doc.modelspace()
    msp.add_lwpolyline(list(zip(s, r, strict=True)), dxfattribs={"layer": "OUTLINE"})
    msp.add_lwpolyline(list(zip(s, -r, strict=True)), dxfattribs={"layer": "OUTLINE"})
    for x in (s[0], s[-1]):  # the ends of the drawn land
        msp.add_line((x, -r[0 if x == s[0] else -1]), (x, r[0 if x == s[0] else -1]),
                     dxfattribs={"layer": "OUTLINE"})  # fmt: skip
    span = s[-1] - s[0]
    h = max(span, 2 * r.max()) / 60  # text height
    msp.add_line((s[0] - 0.05 * span, 0), (s[-1] + 0.05 * span, 0), dxfattribs={"layer": "CENTER"})
    top = r.max() + 3 * h
    msp.add_line((s[0], -top), (s[0], top), dxfattribs={"layer": "NOTES"})
    msp.add_text("DATUM A: s = 0, the station in the orifice at impact", height=h,
                 dxfattribs={"layer": "NOTES"}).set_placement((s[0], top + h))  # fmt: skip
    y = -top - 2 * h
    msp.add_line((s[0], y), (s[0] + 0.3 * span, y), dxfattribs={"layer": "NOTES"})
    tip = s[0] + 0.3 * span
    msp.add_lwpolyline([(tip - 2 * h, y + h), (tip, y), (tip - 2 * h, y - h)],
                       dxfattribs={"layer": "NOTES"})  # fmt: skip
    msp.add_text("STROKE DIRECTION (+s)", height=h,
                 dxfattribs={"layer": "NOTES"}).set_placement((tip + h, y - h / 2))  # fmt: skip
    for k, line in enumerate(title):
        msp.add_text(line, height=h, dxfattribs={"layer": "NOTES"}).set_placement(
            (s[0], y - (4 + 1.6 * k) * h)
        )
    doc.saveas(path)
