"""``Trajectory``: named signals with units on one time base (a simulated or a
predicted shock event), after python-control's ``TimeResponseData``.

>>> traj = shockopt.simulate(problem, gap="1.2 mm")
>>> traj["muzzle_force_N"].max(), traj.summary["ended_by"]
>>> traj.sample("stroke_m", [1e-3, 2e-3])   # any signal on any grid
>>> traj.to_csv("trajectories.csv"); traj.plot("force.png", problem.curve)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from shockopt.physics.model import closing_speed, stroke
from shockopt.physics.states import BODY_STATES


def _column(name: str, unit: str) -> str:
    return f"{name}_{unit.replace('/', '_')}" if unit else name


#: a column's SI suffix -> (engineering unit, factor): what a plot's axis shows
_DISPLAY = (
    ("_m_s", "m/s", 1.0),
    ("_Pa", "MPa", 1e-6),
    ("_N", "MN", 1e-6),
    ("_m", "mm", 1e3),
    ("_K", "K", 1.0),
    ("_s", "ms", 1e3),
    ("_kg", "kg", 1.0),
)


def _display(name: str) -> tuple[str, str, float]:
    """(label, engineering unit, factor from SI) of a column name."""
    for suffix, unit, factor in _DISPLAY:
        if name.endswith(suffix):
            return name[: -len(suffix)].replace("_", " "), unit, factor
    return name.replace("_", " "), "-", 1.0


@dataclass
class Trajectory:
    """One event: states x (N, nx) and the forces on the times t (all SI).

    ``kind`` is 'simulated' (CVODES, the independent verification) or 'predicted'
    (the collocation solution); ``summary`` holds the events, the balance checks and
    the limit rows of a simulated run; ``metrics`` the match with a target when
    computed (:func:`shockopt.simulation.metrics.simulation_metrics`).
    """

    t: np.ndarray
    x: np.ndarray  # (N, nx): the states of the model (ShockModel.states)
    h: np.ndarray  # gap [m]
    F_n: np.ndarray  # muzzle (pad) force [N]
    F_DM: np.ndarray  # damper force [N]
    dp: np.ndarray  # chamber pressure [Pa]
    F_res: np.ndarray  # recoil resistance acting on the cannon [N]
    kind: str = "simulated"
    summary: dict = field(default_factory=dict)
    metrics: dict | None = None
    #: what the columns of x are (the model's ShockModel.states)
    states: tuple = BODY_STATES

    def __repr__(self) -> str:
        ended = self.summary.get("ended_by")
        fit = f", nrmse {self.metrics['nrmse'] * 100:.2f} %" if self.metrics else ""
        return (
            f"Trajectory({self.kind}, {len(self.t)} samples to {self.t[-1] * 1e3:.3f} ms, "
            f"peak {self.F_n.max() * 1e-6:.3f} MN{fit}" + (f", ended by {ended})" if ended else ")")
        )

    @property
    def stroke(self):
        return stroke(self.x)

    @property
    def closing_speed(self):
        return closing_speed(self.x)

    def columns(self) -> dict[str, np.ndarray]:
        """Every signal by its name with its SI unit (the trajectories.csv header)."""
        cols = {
            "time_s": self.t,
            "muzzle_force_N": self.F_n,
            "damper_force_N": self.F_DM,
            "pressure_Pa": self.dp,
            "stroke_m": self.stroke,
            "closing_speed_m_s": self.closing_speed,
            "gap_m": self.h,
            "recoil_resistance_N": self.F_res,
        }
        for i, st in enumerate(self.states):  # the bodies, then the submodels' states
            cols[_column(st.name, st.unit)] = self.x[:, i]
        return cols

    def __getitem__(self, name: str) -> np.ndarray:
        cols = self.columns()
        if name not in cols:
            raise KeyError(f"no signal {name!r}; signals: {', '.join(cols)}")
        return cols[name]

    def sample(self, name: str, times) -> np.ndarray:
        """A signal at the given times [s] (linear interpolation)."""
        return np.interp(np.asarray(times, dtype=float), self.t, self[name])

    def to_csv(self, path) -> None:
        from shockopt.folders import write_csv

        write_csv(path, self.columns())

    def plot(self, path, curve=None, label: str | None = None, title: str = "") -> None:
        """As PNG: the muzzle force against time, the target ``curve`` dashed; or, with
        ``curve`` a channel's name (``"pressure_Pa"``) or a list of names of one unit,
        those channels against time in engineering units (``self.columns()``'s names)."""
        from shockopt.plotting import force_plot

        if curve is None or not isinstance(curve, str | list | tuple):
            force_plot(path, curve, [(label or self.kind, self.t, self.F_n)], title)
        else:
            self._plot_channels(
                path, [curve] if isinstance(curve, str) else list(curve), label, title
            )

    def _plot_channels(self, path, names: list[str], label, title) -> None:
        from shockopt.plotting import panels_plot

        cols = self.columns()
        unknown = [n for n in names if n not in cols]
        if unknown:
            raise ValueError(f"{unknown[0]}: not a channel; allowed: {', '.join(cols)}")
        shown = [_display(n) for n in names]
        units = {unit for _, unit, _ in shown}
        if len(units) > 1:
            raise ValueError(f"channels of one unit on one plot, got {sorted(units)}")
        lines = [
            (label if label and len(names) == 1 else what, self.t * 1e3, cols[n] * f, "-")
            for n, (what, _, f) in zip(names, shown, strict=True)
        ]
        ylabel = f"{' / '.join(what for what, _, _ in shown)} [{units.pop()}]"
        panel = {"xlabel": "Time [ms]", "ylabel": ylabel, "lines": lines, "legend": True}
        panels_plot(path, [panel], title or f"{self.kind}: {', '.join(names)}")
