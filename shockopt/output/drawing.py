"""The core shaft as the workshop needs it: a dimensioned DXF drawing (ezdxf) that reads
at A3.

Model space is in millimetres ($INSUNITS = 4) at true size; the sheet is an A3 frame
(420 x 297 mm) at a standard scale 1:N chosen so that the views fit, and every text is
sized for the plotted sheet (3.5 mm notes, 2.5 mm dimensions and table).  The x axis is
the axial position along the land from datum A, the shaft's station that sits in the
orifice at impact (stroke s = 0); the stroke runs in +x.  The outline is the diameter
d(s) = 2 (R_p - h(s)), both flanks about the centre line, point by point as designed.

What a lathe program needs, and nothing over another:
- the main view: the outline, the diameter at the entry and on the land, and the
  position from datum A of every key station (the entry, every turn of the diameter,
  the start of the land, the stroke limit), their texts spread apart on jogged leaders;
- a detail view at a larger scale (k:1) of the features shorter than DETAIL_FEATURE:
  the top flank, each key station's position and diameter in it;
- the station table: every row of the machining table (output/machining.py), station
  and diameter, to the table's decimals;
- the title block: the part, the problem, the date, shockopt's version, the profile's
  SHA-256, the tolerance on d, the units and the scales.

Every dimension uses the project's own style SHOCKOPT (mm, DIMLFAC 1; a detail view's
dimensions measure its magnified geometry and carry DIMLFAC 1/k), so the text a CAD
viewer draws is the value.  The file is reproducible: the same profile and title give
the same bytes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

DIMSTYLE = "SHOCKOPT"
SHEET = (420.0, 297.0)  # A3 landscape [mm]
SCALES = (1, 2, 2.5, 5, 10, 20)  # the sheet at 1:N
DETAIL_SCALES = (50, 20, 10, 5, 2)  # a detail view at k:1 (the largest that fits)
NOTE, SMALL = 3.5, 2.5  # text heights on the plotted sheet [mm]
GAP = 1.6  # between two texts, as a multiple of their height
DETAIL_FEATURE = 5e-3  # a feature shorter than this [m] is shown in the detail view
DETAIL_BOX = (165.0, 105.0)  # the detail view's room on the sheet [mm]
MAIN_BOX = (175.0, 215.0)  # the main view's room, its dimensions included [mm]
TITLE_HEIGHT = 7 * NOTE * 0.8 * GAP + 4  # the title block's seven lines [mm]


def shaft_dxf(path: Path, stroke_m, diameter_m, title: list[str], stations, key=(), band=None):
    """Write the drawing to ``path`` (DXF R2010).  ``stations``: the machining table's
    (s [m], d [m]) rows; ``key``: the stations [m] a lathe program needs (dimensioned in
    the views); ``band``: the diameter's tolerance (lower, upper) [m] or None."""
    import ezdxf

    fixed = ezdxf.options.write_fixed_meta_data_for_testing
    ezdxf.options.write_fixed_meta_data_for_testing = True  # no clock, no random GUIDs:
    try:  # the same profile gives the same file (its hash is in the report)
        sheet = Sheet(stroke_m, diameter_m, stations, key, band)
        sheet.draw(ezdxf, title).saveas(path)
    finally:
        ezdxf.options.write_fixed_meta_data_for_testing = fixed


def spread(x, gap: float) -> np.ndarray:
    """Positions nearest to x (sorted; least squares) with at least ``gap`` between
    neighbours (labels on jogged leaders): with y_i = x_i - i gap, the non-decreasing
    sequence nearest to y (pool adjacent violators), plus i gap."""
    y = np.asarray(x, dtype=float) - gap * np.arange(len(x))
    blocks: list[list[float]] = []  # [mean, count]
    for v in y:
        blocks.append([v, 1.0])
        while len(blocks) > 1 and blocks[-2][0] > blocks[-1][0]:
            m2, n2 = blocks.pop()
            m1, n1 = blocks.pop()
            blocks.append([(m1 * n1 + m2 * n2) / (n1 + n2), n1 + n2])
    z = np.concatenate([np.full(int(n), m) for m, n in blocks]) if blocks else y
    return z + gap * np.arange(len(x))


class Sheet:
    """The sheet's geometry: the scale, where each view goes, which stations it shows."""

    def __init__(self, stroke_m, diameter_m, stations, key, band):
        self.s = np.asarray(stroke_m, float) * 1e3
        self.r = np.asarray(diameter_m, float) * 1e3 / 2
        self.rows = [(float(a) * 1e3, float(b) * 1e3) for a, b in stations]
        self.key = sorted({round(float(k) * 1e3, 3) for k in key})
        self.band = band
        length, dia = self.s[-1] - self.s[0], 2 * self.r.max()
        room_x, room_y = MAIN_BOX[0] - 45, MAIN_BOX[1] - 50  # the dimensions' room
        self.N = next((n for n in SCALES if length / n <= room_x and dia / n <= room_y), SCALES[-1])
        self.detail = self._detail_window()

    def paper(self, mm: float) -> float:
        """A size on the plotted sheet in model units."""
        return mm * self.N

    def _detail_window(self):
        """(s_lo, s_hi, k) of the detail view [mm], or None: the key stations' features
        shorter than DETAIL_FEATURE, at the largest k:1 that fits its room and keeps
        its station texts apart."""
        k = np.asarray(self.key)
        short = np.diff(k) < DETAIL_FEATURE * 1e3
        if not short.any():
            return None
        first = int(np.argmax(short))  # the first run of short features
        last = first
        while last + 1 < len(short) and short[last + 1]:
            last += 1
        lo, hi = k[first], k[last + 1]
        lo, hi = max(self.s[0], lo - 0.25 * (hi - lo)), min(self.s[-1], hi + 0.25 * (hi - lo))
        inside = (self.s >= lo) & (self.s <= hi)
        dr = np.ptp(self.r[inside]) if inside.any() else 1.0
        for scale in DETAIL_SCALES:
            if (hi - lo) * scale <= DETAIL_BOX[0] - 50 and max(dr, 0.1) * scale <= DETAIL_BOX[
                1
            ] - 45:
                return lo, hi, scale
        return lo, hi, DETAIL_SCALES[-1]

    # ----------------------------------------------------------------- drawing
    def draw(self, ezdxf, title):
        doc = ezdxf.new("R2010", setup=True)  # the standard linetypes, fonts and arrows
        doc.header["$INSUNITS"] = 4  # mm
        doc.header["$MEASUREMENT"] = 1  # metric
        style = doc.dimstyles.duplicate_entry("EZDXF", DIMSTYLE)
        style.dxf.dimlfac = 1.0  # ezdxf's EZDXF style measures metres in cm (x100)
        style.dxf.dimdec = 3
        style.dxf.dimtdec = 3
        style.dxf.dimtxt = SMALL
        style.dxf.dimasz = SMALL * 0.8
        style.dxf.dimscale = self.N
        style.dxf.dimtad = 1  # the text above the dimension line
        style.dxf.dimzin = 0  # keep the trailing zeros: 43.000, the table's decimals
        for name, color in (("OUTLINE", 7), ("NOTES", 3), ("DIMENSIONS", 4), ("TITLE", 7)):
            doc.layers.add(name, color=color)
        doc.layers.add("CENTER", color=1, linetype="CENTER")
        msp = doc.modelspace()
        self._frame(msp)
        self._main_view(msp)
        if self.detail is not None:
            self._detail_view(msp)
        self._table(msp)
        self._title_block(msp, title)
        return doc

    def _text(self, msp, text, x, y, height=NOTE, layer="NOTES", align=None):
        t = msp.add_text(text, height=self.paper(height), dxfattribs={"layer": layer})
        t.set_placement((x, y), align=align)
        return t

    def _frame(self, msp):
        w, h = self.paper(SHEET[0]), self.paper(SHEET[1])
        m = self.paper(10)
        self.origin = np.array([-self.paper(40), -self.paper(SHEET[1] / 2 + 10)])
        x0, y0 = self.origin
        msp.add_lwpolyline(
            [(x0, y0), (x0 + w, y0), (x0 + w, y0 + h), (x0, y0 + h)],
            close=True,
            dxfattribs={"layer": "TITLE"},
        )
        self.inner = (x0 + m, y0 + m, x0 + w - m, y0 + h - m)

    def _main_view(self, msp):
        s, r, p = self.s, self.r, self.paper
        out = {"layer": "OUTLINE"}
        msp.add_lwpolyline(list(zip(s, r, strict=True)), dxfattribs=out)
        msp.add_lwpolyline(list(zip(s, -r, strict=True)), dxfattribs=out)
        for x, rx in ((s[0], r[0]), (s[-1], r[-1])):  # the ends of the drawn land
            msp.add_line((x, -rx), (x, rx), dxfattribs=out)
        msp.add_line((s[0] - p(8), 0), (s[-1] + p(8), 0), dxfattribs={"layer": "CENTER"})
        top = r.max()
        self._text(msp, "A", s[0] - p(2), -top - p(9), NOTE, align=None)
        msp.add_line((s[0], -top - p(2)), (s[0], -top - p(5)), dxfattribs={"layer": "NOTES"})
        tip, y = s[0] + p(28), -top - p(14)
        msp.add_line((s[0], y), (tip, y), dxfattribs={"layer": "NOTES"})
        msp.add_lwpolyline(
            [(tip - p(3), y + p(1.2)), (tip, y), (tip - p(3), y - p(1.2))],
            dxfattribs={"layer": "NOTES"},
        )
        self._text(msp, "STROKE DIRECTION +s", tip + p(2), y - p(NOTE / 2))
        self._text(
            msp,
            f"DATUM A: s = 0, the station in the orifice at impact (1:{self.N:g})",
            s[0] - p(25),
            top + p(34),
        )
        self._diameter(msp, self.key[0], s[0] - p(14))
        self._diameter(msp, self.key[-1], s[-1] + p(14))
        self._positions(msp, self.key, top + p(8), lambda x: (x, float(np.interp(x, s, r))), 1.0)

    def _diameter(self, msp, station, x_line):
        """A linear diameter dimension of the station, its line at x_line (outside)."""
        rx = float(np.interp(station, self.s, self.r))
        dim = msp.add_linear_dim(
            base=(x_line, 0.0),
            p1=(station, -rx),
            p2=(station, rx),
            angle=90,
            dimstyle=DIMSTYLE,
            override={"dimpost": "%%c<>"},
            dxfattribs={"layer": "DIMENSIONS"},
        )
        if self.band is not None:  # the tolerance on d: upper +, lower as a positive number
            dim.set_tolerance(self.band[1] * 1e3, -self.band[0] * 1e3, hfactor=0.7, dec=3)
        dim.render()

    def _positions(self, msp, stations, y_text, where, k):
        """Ordinate dimensions from datum A of the stations, their texts at y_text spread
        apart; ``where`` maps a station [mm] to its drawn point, ``k`` the view's scale."""
        points = [where(x) for x in stations]
        xs = spread([pt[0] for pt in points], self.paper(SMALL * GAP))
        for (x, y), xt in zip(points, xs, strict=True):
            msp.add_ordinate_x_dim(
                feature_location=(x, y),
                offset=(xt - x, y_text - y),
                origin=(where(0.0)[0], 0.0),
                dimstyle=DIMSTYLE,
                override={"dimlfac": 1.0 / k},
                dxfattribs={"layer": "DIMENSIONS"},
            ).render()

    def _detail_view(self, msp):
        """The top flank over the detail window at k:1, its key stations' positions and
        diameters (ordinates from datum A and from the axis, DIMLFAC 1/k), laid out from
        the top of its room down: the title, the positions' texts, the flank."""
        lo, hi, k = self.detail
        p = self.paper
        x_box = self.inner[2] - p(DETAIL_BOX[0])
        top_box = self.inner[3]
        inside = (self.s >= lo) & (self.s <= hi)
        s = np.concatenate([[lo], self.s[inside], [hi]])
        r = np.interp(s, self.s, self.r)
        scale = k * self.N  # model units of the detail per true mm
        r_top = float(r.max())
        x0 = x_box + p(8) - (lo - self.s[0]) * scale
        y_texts = top_box - p(12)  # the positions' texts hang below this
        y_flank_top = y_texts - p(14)

        def at(station):  # the detail's point of a station on the flank
            rr = float(np.interp(station, self.s, self.r))
            return (x0 + (station - self.s[0]) * scale, y_flank_top + (rr - r_top) * scale)

        pts = [at(x) for x in s]
        msp.add_lwpolyline(pts, dxfattribs={"layer": "OUTLINE"})
        base = min(py for _, py in pts) - p(6)
        msp.add_line((pts[0][0], base), (pts[-1][0], base), dxfattribs={"layer": "CENTER"})
        for px, py in (pts[0], pts[-1]):  # the window's break lines
            msp.add_line((px, base), (px, py + p(3)), dxfattribs={"layer": "NOTES"})
        title = f"DETAIL B ({k:g}:1): s = {lo:.3f} to {hi:.3f} mm, top flank"
        self._text(msp, title, x_box + p(2), top_box - p(5))
        keys = [x for x in self.key if lo <= x <= hi]
        self._positions(msp, keys, y_texts - p(10), at, scale)
        self._detail_diameters(msp, keys, at, scale, r_top, y_flank_top)

    def _detail_diameters(self, msp, keys, at, scale, r_top, y_top):
        """Each key station's diameter as an ordinate from the (virtual) axis, texts to
        the right of the view, spread apart."""
        axis = y_top - r_top * scale  # where the axis would be at the detail's scale
        points = sorted((at(x) for x in keys), key=lambda pt: pt[1])  # bottom up
        ys = spread([py for _, py in points], self.paper(SMALL * GAP))
        x_text = max(px for px, _ in points) + self.paper(18)
        for (px, py), yt in zip(points, ys, strict=True):
            msp.add_ordinate_y_dim(
                feature_location=(px, py),
                offset=(x_text - px, yt - py),
                origin=(px, axis),
                dimstyle=DIMSTYLE,
                override={"dimlfac": 2.0 / scale, "dimpost": "%%c<>"},
                dxfattribs={"layer": "DIMENSIONS"},
            ).render()

    def _table(self, msp):
        """Every row of the machining table: station and diameter, in columns from the
        main view rightwards, each from its top (below the detail view where it would
        run into it) down to the title block."""
        p, right = self.paper, ezdxf_align("right")
        row_h, width = SMALL * GAP, 44.0
        x_left, y_top = self.inner[0] + p(MAIN_BOX[0] + 8), self.inner[3] - p(8)
        detail_left = self.inner[2] - p(DETAIL_BOX[0] + 6) if self.detail else self.inner[2]
        title_top = self.inner[1] + p(TITLE_HEIGHT + 4)
        self._text(msp, "STATION TABLE [mm]", x_left, y_top + p(6))
        self._text(msp, "s from datum A, d diameter", x_left, y_top + p(1.5), SMALL)
        rows, column = list(self.rows), 0
        while rows:
            x = x_left + p(width) * column
            y = y_top - p(row_h * 1.2)
            if x + p(width) > detail_left:  # beside the detail view: below it
                y = self.inner[3] - p(DETAIL_BOX[1] + 4)
            n = max(int((y - p(row_h) - title_top) // p(row_h)), 1)
            self._text(msp, "s", x + p(18), y, SMALL, align=right)
            self._text(msp, "d", x + p(40), y, SMALL, align=right)
            for i, (st, d) in enumerate(rows[:n]):
                yy = y - p(row_h) * (i + 1)
                self._text(msp, f"{st:.3f}", x + p(18), yy, SMALL, align=right)
                self._text(msp, f"{d:.3f}", x + p(40), yy, SMALL, align=right)
            rows, column = rows[n:], column + 1

    def _title_block(self, msp, title):
        p = self.paper
        band = self.band
        lines = [*title]
        lines.append(
            f"TOLERANCE ON d: {band[0] * 1e3:+.3f} / {band[1] * 1e3:+.3f} mm (tolerance analysis)"
            if band is not None
            else "TOLERANCE ON d: none given (no tolerance analysis of this part)"
        )
        scales = f"1:{self.N:g}" + (f", detail B {self.detail[2]:g}:1" if self.detail else "")
        lines.append(f"UNITS: mm; d(s) = 2 (R_p - h(s)); sheet A3 at {scales}")
        width, line_h = 190.0, NOTE * 0.8 * GAP
        x0, y0 = self.inner[2] - p(width), self.inner[1]
        height = TITLE_HEIGHT
        msp.add_lwpolyline(
            [(x0, y0), (x0 + p(width), y0), (x0 + p(width), y0 + p(height)), (x0, y0 + p(height))],
            close=True,
            dxfattribs={"layer": "TITLE"},
        )
        for i, line in enumerate(lines):
            yy = y0 + p(height - 2 - line_h * (i + 1) + 1)
            self._text(msp, line, x0 + p(2), yy, NOTE * 0.7, layer="TITLE")


def ezdxf_align(name: str):
    from ezdxf.enums import TextEntityAlignment

    return {"right": TextEntityAlignment.RIGHT, "left": TextEntityAlignment.LEFT}[name]
