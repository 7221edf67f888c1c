"""Every limit's extreme on the continuous run, not on its output samples.

The output grid (``simulation.output_step``) is for the CSVs and the plots.  A limit
is judged on the run itself: the reverse method's part locks the damper on its
0.2 mm land for about 2 us, and its 2.8 GPa lies between two 20 us samples.

Branch and bound over the run, with bounds the integrator computes under its own
error control:

* beside the states, CVODES integrates the total variation TV = int |dg/dt| dt of
  every limited signal g (chamber pressure, damper force, gap, closing speed,
  stroke, recoil travel: :data:`TV_SIGNALS`).  Between two samples g_k, g_k+1,
  ``max g <= (g_k + g_k+1 + TV_k) / 2``, with equality when g has one interior
  maximum there (and ``min g >= (g_k + g_k+1 - TV_k) / 2``);
* the gap rate |dh/dt| = |h'(s)| |V| of a machined profile jumps at the profile's
  points, so its bound is the steepest |h'| over the stroke the interval can span
  times the closing speed's bound; a schedule h(t)'s rate is its steepest segment
  in the run, exactly;
* every interval whose bound exceeds the best sampled value by more than
  :data:`EXTREME_RTOL` of the scale (the limit) is integrated again from its first
  state on :data:`SUBSTEPS` sub-steps, and so on, up to :data:`MAX_DEPTH` levels.

The value reported is the least upper bound found: within ``EXTREME_RTOL`` of the
supremum of the continuous run, whatever the output step (a test compares 1, 5, 20
and 100 us).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: the signals whose total variation CVODES integrates (quadratures), in this order;
#: the gap's comes from its table (:class:`GapTable`), exactly
TV_SIGNALS = ("pressure", "damper_force", "closing_speed", "stroke", "recoil")
#: an extreme is settled when its bound is within this fraction of its scale (the
#: limit, else the value) of a value the run reaches; 100 x the default CVODES rtol
EXTREME_RTOL = 1e-6
#: sub-steps of a refined interval, and the levels of refinement at most: 16^6 makes
#: a 20 us sample interval 1.2 ps, far below any time scale of the model
SUBSTEPS = 16
MAX_DEPTH = 6
#: the total variations are integrated without error control of their own (see
#: simulate._integrator), and so are taken this much larger: at the reverse part's lock
#: the unchecked TV of the pressure over a 1 us interval was 0.5 % short of the TV of
#: 4000 sub-samples, and its bound below the spike.  A looser bound only costs
#: refinement; the value is always a sample's
TV_MARGIN = 0.05
#: no stretch shorter than this is integrated again (its bound stands): 1 ns, 1/2000 of
#: the fastest transient of the model (the reverse part's 2 us lock), where CVODES,
#: restarted inside the lock, gave up (too much work) on a stretch of 19 ps
MIN_DURATION = 1e-9


@dataclass
class Stretch:
    """A stretch of the run on its samples: times, states and the signals there."""

    t: np.ndarray  # (N,)
    x: np.ndarray  # (N, nx + 1): the states and the time state
    tv: np.ndarray  # (N, len(TV_SIGNALS)): the cumulative total variations
    signals: dict  # name -> (N,) values: TV_SIGNALS, 'gap' and 'gap_rate' (|dh/dt|)
    gap: GapTable | None = None  # the gap's own total variation (None: constant)

    def variation(self, name: str) -> np.ndarray:
        """TV of one signal over each interval, (N - 1,), with its margin."""
        if name == "gap":
            return np.zeros(len(self.t) - 1) if self.gap is None else self.gap.variation(self)
        return (1 + TV_MARGIN) * np.maximum(np.diff(self.tv[:, TV_SIGNALS.index(name)]), 0.0)

    def stroke_range(self):
        """(lo, hi, monotone) of the stroke over each interval: wider where it may turn
        back (its TV, with the margin, above its change by more than the margin)."""
        s, ds = self.signals["stroke"], self.variation("stroke")
        change = np.abs(np.diff(s))
        monotone = ds <= (1 + TV_MARGIN) * change + 1e-15
        excess = np.where(monotone, 0.0, np.maximum(ds - change, 0.0) / 2)
        lo, hi = np.minimum(s[:-1], s[1:]) - excess, np.maximum(s[:-1], s[1:]) + excess
        return lo, hi, monotone


def tv_bound(stretch: Stretch, name: str, sign: float) -> np.ndarray:
    """Upper bound of sign * g over each interval (sign -1: a minimum's bound)."""
    g = sign * stretch.signals[name]
    return (g[:-1] + g[1:] + stretch.variation(name)) / 2


def _steepest(grid: np.ndarray, slopes: np.ndarray, lo: np.ndarray, hi: np.ndarray):
    """max |slope| of a piecewise-linear table over each argument range [lo, hi]
    (0 outside the table, where the gap is held)."""
    first = np.searchsorted(grid, lo, side="right") - 1
    last = np.searchsorted(grid, hi, side="left") - 1
    first, last = np.clip(first, 0, len(slopes) - 1), np.clip(last, 0, len(slopes) - 1)
    inside = (hi > grid[0]) & (lo < grid[-1])
    out = np.zeros(len(lo))
    for k in np.flatnonzero(inside):
        out[k] = slopes[first[k] : last[k] + 1].max()
    return out


def _cos_range(a: np.ndarray, b: np.ndarray):
    """(min, max) of cos over each [a, b]."""
    c_a, c_b = np.cos(a), np.cos(b)
    lo, hi = np.minimum(c_a, c_b), np.maximum(c_a, c_b)
    peak = np.floor(b / (2 * np.pi)) * 2 * np.pi  # the last 2 pi k <= b
    trough = np.floor((b - np.pi) / (2 * np.pi)) * 2 * np.pi + np.pi
    hi = np.where(peak >= a, 1.0, hi)
    lo = np.where(trough >= a, -1.0, lo)
    return lo, hi


class GapTable:
    """The gap's table (a profile h(s) with its machining error, or a schedule h(t)):
    its total variation and, for a profile, the bound of the gap rate |h'(s)| |V|."""

    def __init__(self, mode: str, table: np.ndarray, error=(0.0, 0.0, 0.0, 0.0)):
        self.mode = mode
        self.grid = table[:, 0]
        self.signed = np.diff(table[:, 1]) / np.diff(self.grid)
        self.slopes = np.abs(self.signed)
        self.cumulative = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(table[:, 1])))])
        self.amp, self.wavenumber, self.phase = error[1], error[2], error[3]

    def _argument(self, stretch: Stretch):
        if self.mode == "schedule":
            return stretch.t[:-1], stretch.t[1:], True
        return stretch.stroke_range()

    def variation(self, stretch: Stretch) -> np.ndarray:
        """TV of h over each interval: the table's between the arguments the run passes
        (twice that of the range it spans where the stroke turns back)."""
        lo, hi, monotone = self._argument(stretch)
        tv = np.interp(hi, self.grid, self.cumulative) - np.interp(lo, self.grid, self.cumulative)
        tv = tv + abs(self.amp) * self.wavenumber * (hi - lo)  # the waviness, held beyond
        return np.where(monotone, tv, 2 * tv)

    def points_between(self, a: float, b: float) -> np.ndarray:
        """A profile's points strictly between the strokes a and b."""
        if self.mode != "profile":
            return np.empty(0)
        lo, hi = min(a, b), max(a, b)
        return self.grid[(self.grid > lo) & (self.grid < hi)]

    def rate_at_point(self, s_point: float, V: float) -> float:
        """|dh/dt| as the piston passes the point: the steeper side's slope times |V|."""
        j = int(np.searchsorted(self.grid, s_point))
        sides = self.slopes[max(j - 1, 0) : j + 1]
        wave = abs(self.amp * self.wavenumber)
        return float((sides.max(initial=0.0) + wave) * abs(V))

    def bound(self, stretch: Stretch) -> np.ndarray:
        """Upper bound of a profile's |dh/dt| = |h'(s)| |V| over each interval."""
        lo, hi, _ = stretch.stroke_range()
        V = np.abs(stretch.signals["closing_speed"])
        speed = (V[:-1] + V[1:] + stretch.variation("closing_speed")) / 2
        wave = self.amp * self.wavenumber
        if wave == 0.0:
            return _steepest(self.grid, self.slopes, lo, hi) * speed
        # h' = m_j + a k cos(k s + phi): its range over [lo, hi] for the segments there
        k, phi = self.wavenumber, self.phase
        c_lo, c_hi = _cos_range(k * lo + phi, k * hi + phi)
        d_lo = np.minimum(wave * c_lo, wave * c_hi)
        d_hi = np.maximum(wave * c_lo, wave * c_hi)
        up = _steepest(self.grid, np.maximum(self.signed, 0.0), lo, hi) + d_hi
        down = _steepest(self.grid, np.maximum(-self.signed, 0.0), lo, hi) - d_lo
        return np.maximum(np.maximum(up, down), np.maximum(np.abs(d_lo), np.abs(d_hi))) * speed


def schedule_rate(table: np.ndarray, t_end: float) -> tuple[float, float]:
    """(max |dh/dt|, where) of a schedule h(t) over [0, t_end]: its steepest segment in
    the run, exactly (the gap is held beyond the table)."""
    t, h = table[:, 0], table[:, 1]
    slopes = np.abs(np.diff(h) / np.diff(t))
    inside = (t[:-1] < t_end) & (t[1:] > 0)
    if not inside.any():
        return 0.0, 0.0
    k = int(np.argmax(np.where(inside, slopes, -1.0)))
    return float(slopes[k]), float(max(t[k], 0.0))


@dataclass(frozen=True)
class Extreme:
    """One limited signal's extreme: the signal, max (+1) or min (-1), its scale."""

    name: str
    signal: str
    sign: float
    scale: float


def continuous_extremes(root: Stretch, extremes, refine, at_states):
    """name -> (value, time) of each :class:`Extreme` on the continuous run.

    ``refine(x0, duration, substeps)`` integrates again from the state x0 (with its
    time) and returns the :class:`Stretch` of its ``substeps`` sub-steps, or None when
    it cannot; ``at_states(X)`` the Stretch of the signals at given states.  The value
    is the largest the samples reach once every interval whose bound exceeds it by more
    than the tolerance is shorter than :data:`MIN_DURATION` (a smooth maximum is then
    within |g''| MIN_DURATION^2 / 8 of a sample); a profile point in such an interval,
    where the signals have a kink (the gap rate a jump), is evaluated on the state
    interpolated to it.  An interval still open after :data:`MAX_DEPTH` levels, or that
    could not be integrated again, adds its bound."""
    search = _Search(extremes, at_states)
    search.sample_best(root)
    nodes = [root]
    for depth in range(MAX_DEPTH + 1):
        flagged = search.flag(nodes)
        if not flagged:
            break
        if depth == MAX_DEPTH:
            for names in flagged.values():
                search.stand(names)
            break
        nodes = search.children(nodes, flagged, refine)
    out = {}
    for e in extremes:
        value, when = search.best[e.name]
        out[e.name] = (e.sign * max([value, *search.unsettled[e.name]]), when)
    return out


class _Search:
    """The branch and bound of :func:`continuous_extremes`: the best sample of each
    extreme so far, and the bounds that stand (not integrated again)."""

    def __init__(self, extremes, at_states):
        self.extremes, self.at_states = extremes, at_states
        self.best: dict = {}
        self.unsettled = {e.name: [] for e in extremes}
        self.tol: dict = {}

    def bounds(self, stretch, e):
        if e.signal == "gap_rate":
            return stretch.gap.bound(stretch)
        return tv_bound(stretch, e.signal, e.sign)

    def sample_best(self, stretch, names=None):
        for e in self.extremes:
            if names is not None and e not in names:
                continue
            g = e.sign * stretch.signals[e.signal]
            j = int(np.argmax(g))
            if e.name not in self.best or g[j] > self.best[e.name][0]:
                self.best[e.name] = (float(g[j]), float(stretch.t[j]))
        if not self.tol:
            self.tol = {
                e.name: EXTREME_RTOL * max(e.scale, abs(self.best[e.name][0]), 1e-300)
                for e in self.extremes
            }

    def at_points(self, st, k, names):
        """The profile's points inside a resolved interval, on the interpolated state."""
        if st.gap is None:
            return
        s = st.signals["stroke"]
        points = st.gap.points_between(s[k], s[k + 1])
        if not points.size:
            return
        f = (points - s[k]) / (s[k + 1] - s[k])
        X = st.x[k] + f[:, None] * (st.x[k + 1] - st.x[k])
        there = self.at_states(X)
        V = there.signals["closing_speed"]
        there.signals["gap_rate"] = np.array(
            [st.gap.rate_at_point(q, v) for q, v in zip(points, V, strict=True)]
        )
        self.sample_best(there, names)

    def flag(self, nodes) -> dict:
        """(node, interval) -> [(extreme, bound)] of the intervals to integrate again; the
        short ones among them are resolved at their profile points instead."""
        flagged, resolved = {}, {}
        for e in self.extremes:
            for i, st in enumerate(nodes):
                ub = self.bounds(st, e)
                for k in np.flatnonzero(ub > self.best[e.name][0] + self.tol[e.name]):
                    short = st.t[k + 1] - st.t[k] < MIN_DURATION
                    (resolved if short else flagged).setdefault((i, int(k)), []).append(
                        (e, float(ub[k]))
                    )
        for (i, k), names in resolved.items():
            self.at_points(nodes[i], k, [e for e, _ in names])
        return flagged

    def stand(self, names) -> None:
        for e, ub in names:
            self.unsettled[e.name].append(ub)

    def children(self, nodes, flagged, refine) -> list:
        """Each flagged interval integrated again in sub-steps (its bound stands where it
        cannot be)."""
        children = []
        for (i, k), names in flagged.items():
            st = nodes[i]
            child = refine(st.x[k], float(st.t[k + 1] - st.t[k]), SUBSTEPS)
            if child is None:
                self.stand(names)
                continue
            child.gap = st.gap
            self.sample_best(child)
            children.append(child)
        return children
