"""The machined part as a smooth function of the stroke: ln(h(s) / 1 mm) as a cubic B-spline.

``ln(h / H_SCALE) = sum_k c_k B(u(s) - k + 1)``, B the cardinal cubic B-spline
(support [-2, 2], C2), u(s) = span log(1 + s / S0) / log(1 + s_max / S0) in
[0, span]: uniform knots in log(1 + s / S0), dense near s = 0, where the first
millisecond of the event happens within a millimetre of stroke
(robust-notes.md, pitfall 8).  ``n = span + 3`` coefficients; at u in the knot
span [j, j + 1] only c_j .. c_{j+3} act.

The basis is written out (CasADi's parametric interpolants have no derivative in
their coefficients, pitfall 1) and evaluated on a *window* of coefficients, so
that a collocation point depends on the few coefficients around its stroke
(pitfall 3).  The numpy twins sample the part, its taper dh/ds and its curvature
d2h/ds2 exactly, and fit coefficients to a given profile.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

H_SCALE = 1e-3  # [m]: the spline is ln(h / H_SCALE)
S0 = 1e-3  # [m]: the knots are uniform in log(1 + s / S0)


def _basis(t):
    """The cardinal cubic B-spline B(t) (CasADi)."""
    a = ca.fabs(t)
    return ca.if_else(a < 1, (4 - 6 * a**2 + 3 * a**3) / 6, ca.if_else(a < 2, (2 - a) ** 3 / 6, 0))


def _basis_np(t, order: int = 0):
    """B(t) and its first two derivatives (numpy)."""
    a, sg = np.abs(t), np.sign(t)
    inner = [(4 - 6 * a**2 + 3 * a**3) / 6, sg * (-2 * a + 1.5 * a**2), -2 + 3 * a]
    outer = [(2 - a) ** 3 / 6, -sg * (2 - a) ** 2 / 2, 2 - a]
    return np.where(a < 1, inner[order], np.where(a < 2, outer[order], 0.0))


class StrokeSpline:
    """The spline's geometry: knots, basis windows, sampling."""

    def __init__(self, n_coef: int, s_max: float):
        self.n, self.s_max = int(n_coef), float(s_max)
        self.span = self.n - 3
        self._a = self.span / np.log1p(self.s_max / S0)

    # ---------------------------------------------------------------- u(s)
    def u(self, s):
        """Knot coordinate u(s) in [0, span] (numpy or CasADi; s clamped to the part)."""
        if isinstance(s, np.ndarray | float | int):
            return self._a * np.log1p(np.clip(s, 0.0, self.s_max) / S0)
        return self._a * ca.log(1 + ca.fmin(ca.fmax(s, 0), self.s_max) / S0)

    def s_of_u(self, u):
        return S0 * np.expm1(np.asarray(u, dtype=float) / self._a)

    def knots(self) -> np.ndarray:
        """The knots' strokes [m], 0 .. s_max."""
        return self.s_of_u(np.arange(self.span + 1))

    # ---------------------------------------------------------------- CasADi
    def window_value(self, s, cw, k0):
        """ln(h / H_SCALE) at stroke s from the coefficients c[k0 : k0 + len(cw)]
        (exact while u(s) lies in [k0, k0 + len(cw) - 3])."""
        u = self.u(s)
        return sum(cw[m] * _basis(u - k0 - m + 1) for m in range(cw.numel()))

    def machined_gap(self, s, c, hp):
        """h(s) [m] from every coefficient c, as machined with the error hp
        (:func:`shockopt.simulation.simulate.machined`)."""
        from shockopt.simulation.simulate import machined

        return machined(ca.exp(self.window_value(s, c, 0)) * H_SCALE, s, hp)

    # ---------------------------------------------------------------- numpy
    def design_matrix(self, s, order: int = 0) -> np.ndarray:
        """(len(s), n): d^order/ds^order of the basis at the strokes s [m]."""
        s = np.asarray(s, dtype=float)
        t = self.u(s)[:, None] - np.arange(self.n)[None, :] + 1
        sc = np.clip(s, 0, self.s_max)[:, None]
        du = self._a / (S0 + sc)  # du/ds
        if order == 0:
            return _basis_np(t)
        if order == 1:
            return _basis_np(t, 1) * du
        return _basis_np(t, 2) * du**2 - _basis_np(t, 1) * du**2 / self._a  # d2u/ds2 = -du^2/a

    def gap(self, s, c) -> np.ndarray:
        return np.exp(self.design_matrix(s) @ c) * H_SCALE

    def taper(self, s, c) -> np.ndarray:
        """dh/ds [-] at the strokes s."""
        return self.gap(s, c) * (self.design_matrix(s, 1) @ c)

    def curvature(self, s, c) -> np.ndarray:
        """d2h/ds2 [1/m] at the strokes s: h ((ln h)'^2 + (ln h)'')."""
        d1 = self.design_matrix(s, 1) @ c
        return self.gap(s, c) * (d1**2 + self.design_matrix(s, 2) @ c)

    def samples(self, per_span: int) -> np.ndarray:
        """Strokes [m] at ``per_span`` points in every knot span, 0 and s_max included."""
        s = self.s_of_u(np.linspace(0, self.span, self.span * per_span + 1))
        s[-1] = self.s_max
        return s

    def fit(self, s, h, lo: float, hi: float) -> np.ndarray:
        """Coefficients whose spline follows the profile (s, h) (least squares, lightly
        smoothed), clipped into [lo, hi] (bounds of ln(h / H_SCALE))."""
        s_fit = np.union1d(s, self.samples(8))
        y = np.log(np.interp(s_fit, s, h) / H_SCALE)
        A = self.design_matrix(s_fit)
        D2 = np.diff(np.eye(self.n), 2, axis=0)
        rhs = np.append(y, np.zeros(self.n - 2))
        c = np.linalg.lstsq(np.vstack([A, 1e-3 * D2]), rhs, rcond=None)[0]
        return np.clip(c, lo, hi)

    def windows(self, strokes, width=None, margin: int = 1):
        """First coefficient k0 of each interval's window and the window width, so that
        every stroke of an interval (rows of ``strokes``) lies ``margin`` knot spans
        inside its window."""
        u = self.u(np.asarray(strokes, dtype=float))
        j_lo = np.floor(u.min(axis=1)).astype(int) - margin
        j_hi = np.minimum(np.floor(u.max(axis=1)).astype(int), self.span - 1) + margin
        need = int(np.max(j_hi - j_lo)) + 4
        W = min(self.n, max(need, width or 0))
        k0 = np.clip(j_lo, 0, self.n - W)
        return k0, W

    def window_strokes(self, k0, W):
        """(lowest, highest) stroke [m] where each window is exact."""
        lo = np.where(k0 > 0, self.s_of_u(k0), -np.inf)
        top = k0 + W - 3
        hi = np.where(top < self.span, self.s_of_u(np.minimum(top, self.span)), np.inf)
        return lo, hi
