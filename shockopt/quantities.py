"""The one quantity table: how every metric and limit is labelled and shown.

Each row: the key (a metric of :func:`shockopt.simulation.metrics.match_metrics` or a
limit of :mod:`shockopt.simulation.limits`), its label, the unit it is shown in, the
factor from SI to that unit and the format.  report.md, report.html, the command line
and the limits' messages read it; a new metric or limit to show is one row.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Quantity:
    key: str
    label: str
    unit: str
    factor: float
    spec: str

    @property
    def short_unit(self) -> str:
        """The unit in a table cell: '%' for '% of target peak' (the heading says of what)."""
        return self.unit.split(" of ")[0]

    @property
    def heading(self) -> str:
        """'peak force [MN]': the label with its unit, for a column or an axis."""
        return f"{self.label} [{self.unit}]"

    def number(self, value: float) -> str:
        """The SI value in the shown unit, without the unit: '8.695'."""
        return format(value * self.factor, self.spec)

    def show(self, value: float) -> str:
        """The SI value with its unit: '8.695 MN'."""
        return f"{self.number(value)} {self.unit}"


def _q(key, label, unit, factor, spec) -> Quantity:
    return Quantity(key, label, unit, factor, spec)


#: the match metrics, in the order the reports list them
METRICS: tuple[Quantity, ...] = (
    _q("nrmse", "nrmse", "% of target peak", 100.0, ".2f"),
    _q("peak_force_N", "peak force", "MN", 1e-6, ".3f"),
    _q("peak_error", "peak error", "%", 100.0, "+.2f"),
    _q("time_to_peak_s", "time to peak", "ms", 1e3, ".3f"),
    _q("time_to_peak_error_s", "time-to-peak error", "ms", 1e3, "+.3f"),
    _q("impulse_Ns", "impulse", "kN s", 1e-3, ".2f"),
    _q("impulse_error", "impulse error", "%", 100.0, "+.2f"),
    _q("duration_s", "pulse duration", "ms", 1e3, ".3f"),
    _q("duration_error_s", "pulse duration error", "ms", 1e3, "+.3f"),
    _q("centroid_time_s", "central time (temporal moments)", "ms", 1e3, ".3f"),
    _q("centroid_time_error_s", "central time error", "ms", 1e3, "+.3f"),
    _q("rms_duration_s", "RMS duration (temporal moments)", "ms", 1e3, ".3f"),
    _q("rms_duration_error_s", "RMS duration error", "ms", 1e3, "+.3f"),
    _q("end_time_s", "end of the compared event", "ms", 1e3, ".3f"),
    _q("max_stroke_m", "max stroke", "mm", 1e3, ".2f"),
    _q("min_gap_m", "min gap", "mm", 1e3, ".3f"),
    _q("corridor_excursion", "outside the target's corridor", "% of target peak", 100.0, ".2f"),
)
#: the design limits checked on a verified run
LIMITS: tuple[Quantity, ...] = (
    _q("chamber_pressure", "peak chamber pressure", "MPa", 1e-6, ".4g"),
    _q("damper_force", "peak damper force", "MN", 1e-6, ".4g"),
    _q("stroke", "maximum stroke", "mm", 1e3, ".4g"),
    _q("gap_rate", "maximum gap rate |dh/dt|", "mm/ms", 1.0, ".4g"),
    _q("min_gap", "minimum gap", "mm", 1e3, ".4g"),
    _q("max_gap", "maximum gap", "mm", 1e3, ".4g"),
    _q("recoil_travel", "recoil travel", "mm", 1e3, ".4g"),
    _q("profile_coverage", "stroke on the machined profile", "mm", 1e3, ".4g"),
    _q("taper", "maximum taper |dh/ds|", "mm/mm", 1.0, ".4g"),
    _q("recut", "gap over the shot part's, smallest ratio (second cut)", "-", 1.0, ".4g"),
    _q(
        "column_stroke",
        "maximum stroke, within the chosen column less its margin",
        "mm",
        1e3,
        ".4g",
    ),
)
BY_KEY = {q.key: q for q in (*METRICS, *LIMITS)}
#: the report's first page: the key metrics of the target, the prediction and the run
KEY_METRICS = METRICS[:9]
