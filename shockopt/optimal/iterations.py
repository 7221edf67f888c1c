"""Every solver iteration as progress: a CasADi iteration callback for IPOPT and the SQP
that reports the iteration, the objective and the largest constraint violation
(:func:`shockopt.progress.iteration`), so that a long solve is never silent."""

from __future__ import annotations

import casadi as ca
import numpy as np

from shockopt import progress


class IterationReport(ca.Callback):
    """nlpsol's ``iteration_callback``: called with (x, f, g, lam_x, lam_g, lam_p) after
    each iteration; reports when a progress sink is installed, always continues.  Set
    ``bounds`` (lbg, ubg) and ``label`` before each solve."""

    def __init__(self, nlp: dict, label: str):
        ca.Callback.__init__(self)
        size = {k: (nlp[k].numel() if k in nlp else 0) for k in ("x", "g", "p")}
        self.sizes = {"x": size["x"], "lam_x": size["x"], "g": size["g"], "lam_g": size["g"]}
        self.sizes.update({"p": size["p"], "lam_p": size["p"]})
        self.label, self.count, self.bounds = label, 0, None
        self.construct("iterations", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        name = ca.nlpsol_out(i)
        if name == "f":
            return ca.Sparsity.dense(1, 1)
        return ca.Sparsity.dense(self.sizes[name], 1)

    def start(self, label: str, lbg, ubg) -> IterationReport:
        """Ready for a solve: its label and the rows' bounds."""
        self.label, self.count = label, 0
        self.bounds = (np.asarray(lbg, float).ravel(), np.asarray(ubg, float).ravel())
        return self

    def eval(self, arg):
        self.count += 1
        if progress.active():
            g = np.asarray(arg[2]).ravel()
            worst = 0.0
            if self.bounds is not None and g.size:
                lo, hi = self.bounds
                worst = float(np.max(np.maximum(lo - g, g - hi), initial=0.0))
            progress.iteration(self.label, self.count, float(arg[1]), worst)
        return [0]
