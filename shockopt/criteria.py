"""The acceptance criteria: one registry row each, judged once into a verdict.

A criterion bounds one metric of a run (the keys of
:func:`shockopt.simulation.metrics.match_metrics`): ``nrmse <= bound``, or
``|metric| <= bound`` for the signed errors.  Its bound is the problem file's
``tolerances.acceptance.<key>`` (its default when the file gives none; a criterion whose
default is None is judged only where a file sets it).  The corridor is the target's own
(``target.corridor``): judged whenever the run's metrics hold its excursion.

A new criterion is one :data:`CRITERIA` row: the problem-file key
(``tolerances.acceptance``, see :class:`shockopt.config.tolerances.Acceptance`), the
verdict of designs and of the tolerance analysis, summary.json's ``verdict`` block and
both reports read it from here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass

from shockopt.quantities import BY_KEY as QUANTITIES
from shockopt.quantities import Quantity

#: a shown unit (shockopt.quantities) -> the SI unit of a bound in a problem file
SI_UNIT = {"%": "", "ms": "s"}


@dataclass(frozen=True)
class Criterion:
    """One row: ``key`` in ``tolerances.acceptance``, the ``metric`` it bounds (SI; its
    label, unit and format are the quantity table's, :mod:`shockopt.quantities`), its
    default bound (None: judged only when a file gives one) and whether the metric is a
    signed error bounded in magnitude (``two_sided``)."""

    key: str
    metric: str
    default: float | None = None
    two_sided: bool = True

    @property
    def quantity(self) -> Quantity:
        return QUANTITIES[self.metric]

    @property
    def label(self) -> str:
        return self.quantity.label

    @property
    def shown(self) -> str:
        """The unit the reports show it in (in a cell: '%', not '% of target peak')."""
        return self.quantity.short_unit

    @property
    def axis_label(self) -> str:
        """'nrmse [% of target peak]', 'time-to-peak error [ms]'."""
        return self.quantity.heading

    @property
    def factor(self) -> float:
        """From SI to the report's unit."""
        return self.quantity.factor

    @property
    def unit(self) -> str:
        """The bound's SI unit (a problem file may give it in any unit of its kind)."""
        return SI_UNIT[self.shown]

    def show(self, value: float, signed: bool = False, points: bool = False) -> str:
        """A value (SI) in the report's unit, with it: '4.69 %', '+0.120 ms' (``points``:
        a difference of percentages in percentage points, 'pts')."""
        spec = self.quantity.spec.lstrip("+")
        unit = "pts" if points and self.shown == "%" else self.shown
        return f"{value * self.factor:{'+' if signed else ''}{spec}} {unit}"

    def rule(self, bound: float) -> str:
        """The rule in words, in the report's unit: 'nrmse <= 8 %'."""
        lhs = f"|{self.label}|" if self.two_sided else self.label
        return f"{lhs} <= {bound * self.factor:g} {self.shown}"

    def margin(self, bound: float, value: float) -> float:
        """How far inside its bound the value is (SI; negative: outside)."""
        return bound - (abs(value) if self.two_sided else value)


CRITERIA: tuple[Criterion, ...] = (
    Criterion("nrmse", "nrmse", 0.08, two_sided=False),
    Criterion("peak_error", "peak_error", 0.10),
    Criterion("time_to_peak_error", "time_to_peak_error_s"),
    Criterion("impulse_error", "impulse_error"),
    Criterion("pulse_duration_error", "duration_error_s"),
    Criterion("centroid_time_error", "centroid_time_error_s"),
    Criterion("rms_duration_error", "rms_duration_error_s"),
)
BY_KEY = {c.key: c for c in CRITERIA}
#: the target's corridor (``target.corridor``): the run's excursion outside it, as a
#: fraction of the peak, at most 0
CORRIDOR_METRIC = "corridor_excursion"


@dataclass(frozen=True)
class Judged:
    """One criterion on one run: its rule, the value and the margin (SI and as shown)."""

    key: str
    label: str
    required: str
    value: float
    shown_value: str
    margin: float
    shown_margin: str
    ok: bool

    def as_dict(self) -> dict:
        return asdict(self)


def bounds_of(acceptance: Mapping) -> dict[str, float]:
    """The bounds a verdict judges (key -> SI bound): the given ones, else the defaults;
    a criterion with neither is left out."""
    out = {}
    for c in CRITERIA:
        bound = acceptance.get(c.key, c.default)
        if bound is not None:
            out[c.key] = float(bound)
    return out


def judge(acceptance: Mapping, metrics: Mapping, corridor: str | None = None) -> list[Judged]:
    """Every criterion of ``acceptance`` (a mapping of bounds, ``tolerances.acceptance``)
    on a run's ``metrics``, then the corridor when the metrics hold its excursion
    (``corridor``: its description, for the rule)."""
    rows = []
    for key, bound in bounds_of(acceptance).items():
        c = BY_KEY[key]
        value = float(metrics[c.metric])
        margin = c.margin(bound, value)
        shown, margin_shown = c.show(value, c.two_sided), c.show(margin, signed=True, points=True)
        rows.append(
            Judged(key, c.label, c.rule(bound), value, shown, margin, margin_shown, margin >= 0)
        )
    if acceptance.get("srs") is not None:
        rows.append(_srs_judged(acceptance["srs"], metrics))
    excursion = metrics.get(CORRIDOR_METRIC)
    if excursion is not None:
        x = float(excursion)
        rule = _corridor_rule(corridor)
        shown = "inside" if x <= 0 else f"outside by {x * 100:.2f} % of peak"
        rows.append(
            Judged("corridor", "corridor", rule, x, shown, -x, f"{-x * 100:+.2f} pts", x <= 0)
        )
    return rows


#: the run's SRS metrics (shockopt.simulation.srs.band_metrics) the SRS criterion reads
SRS_METRICS = ("srs_inner_share", "srs_share_margin", "srs_outer_margin_db", "srs_worst_db")


def srs_rule(band: Mapping) -> str:
    (f0, f1), (ilo, ihi), (olo, ohi) = band["frequencies"], band["inner_db"], band["outer_db"]
    return (
        f"SRS (Q = {band['quality_factor']:g}, 1/{band['per_octave']}-octave points, "
        f"{f0:g} Hz to {f1 / 1e3:g} kHz) within {ilo:+g}/{ihi:+g} dB of the target's on "
        f">= {band['inner_share'] * 100:g} % of the points, within {olo:+g}/{ohi:+g} dB at all"
    )


def _srs_judged(band: Mapping, metrics: Mapping) -> Judged:
    """The SRS criterion: the share of points in the inner band at least the required
    one, and every point in the outer band; its margin is the smallest distance to the
    outer band (dB) while the share holds, else the share's shortfall."""
    share, short = metrics["srs_inner_share"], metrics["srs_share_margin"]
    outer = metrics["srs_outer_margin_db"]
    shown = f"{share * 100:.1f} % inside, worst {metrics['srs_worst_db']:+.2f} dB"
    margin_shown = f"{outer:+.2f} dB to the outer band, share {short * 100:+.1f} pts"
    ok = short >= 0 and outer >= 0
    margin = outer if short >= 0 else short
    return Judged("srs", "SRS", srs_rule(band), share, shown, margin, margin_shown, ok)


def met(acceptance: Mapping, metrics: Mapping) -> bool:
    """Whether a run's metrics meet every criterion (and its corridor)."""
    return all(j.ok for j in judge(acceptance, metrics))


def rules(acceptance: Mapping, corridor: str | None = None) -> list[str]:
    """The criteria in words, as reports and the command line state them."""
    out = [BY_KEY[k].rule(b) for k, b in bounds_of(acceptance).items()]
    if acceptance.get("srs") is not None:
        out.append(srs_rule(acceptance["srs"]))
    if corridor is not None:
        out.append(_corridor_rule(corridor))
    return out


def _corridor_rule(corridor: str | None) -> str:
    return "inside the target's corridor" + (f" ({corridor})" if corridor else "")


@dataclass(frozen=True)
class ScenarioVerdict:
    """One scenario of a part shared by several: its criteria and its broken limits."""

    name: str
    criteria: tuple[Judged, ...]
    broken_limits: tuple[str, ...]

    @property
    def met(self) -> bool:
        return all(j.ok for j in self.criteria) and not self.broken_limits


@dataclass(frozen=True)
class Verdict:
    """Whether a verified run meets: every criterion, every design limit and, for a part
    shared by scenarios, every scenario's criteria and limits.  ``reason`` says why not
    when there is no run to judge (a failed solve, an unattainable target)."""

    criteria: tuple[Judged, ...] = ()
    limits: Mapping = None  # the verified run's limits: key -> {value, limit, margin, ok, ...}
    scenarios: tuple[ScenarioVerdict, ...] = ()
    reason: str = ""

    @property
    def broken_limits(self) -> list[str]:
        return [k for k, lim in (self.limits or {}).items() if not lim["ok"]]

    @property
    def criteria_met(self) -> bool:
        """Every acceptance criterion holds, in every scenario (the limits aside)."""
        if self.reason:
            return False
        return all(j.ok for j in self.criteria) and all(
            j.ok for s in self.scenarios for j in s.criteria
        )

    @property
    def met(self) -> bool:
        return (
            self.criteria_met
            and not self.broken_limits
            and not any(s.broken_limits for s in self.scenarios)
        )

    @property
    def missed(self) -> list[str]:
        """What fails, in words (empty when met)."""
        out = [f"{j.label} {j.shown_value} ({j.required})" for j in self.criteria if not j.ok]
        out += [f"limit {k}" for k in self.broken_limits]
        for s in self.scenarios:
            out += [f"scenario {s.name}: {j.label} {j.shown_value}" for j in s.criteria if not j.ok]
            out += [f"scenario {s.name}: limit {k}" for k in s.broken_limits]
        return out if not self.reason else [self.reason]

    def as_dict(self) -> dict:
        """summary.json's ``verdict`` block."""
        return {
            "met": self.met,
            "missed": self.missed,
            "criteria": [j.as_dict() for j in self.criteria],
            "broken_limits": self.broken_limits,
            "scenarios": [
                {
                    "name": s.name,
                    "met": s.met,
                    "criteria": [j.as_dict() for j in s.criteria],
                    "broken_limits": list(s.broken_limits),
                }
                for s in self.scenarios
            ],
        }


def verdict_of(
    acceptance: Mapping,
    metrics: Mapping,
    limits: Mapping,
    scenarios=(),
    corridor: str | None = None,
) -> Verdict:
    """The verdict of a verified run: ``metrics`` and ``limits`` as summary.json holds
    them; ``scenarios``: (name, metrics, broken limits) of each scenario of a shared part.
    The SRS criterion is judged on the run itself (the scenarios' histories are not kept)."""
    return Verdict(
        tuple(judge(acceptance, metrics, corridor)),
        dict(limits),
        scenario_verdicts(acceptance, scenarios, corridor),
    )


def judged_rows(verified: list[dict]) -> list[tuple]:
    """(name, metrics, broken limits) of each of a design's verified scenarios (rows of
    ``shockopt.jobs.design.verify_scenarios``), as :func:`scenario_verdicts` judges them."""
    return [(v["name"], v["metrics"], v["limit_violations"]) for v in verified]


def scenario_verdicts(
    acceptance: Mapping, scenarios, corridor: str | None = None
) -> tuple[ScenarioVerdict, ...]:
    """Each scenario's verdict, from (name, metrics, broken limits): every criterion but
    the SRS (judged on the run itself: the scenarios' histories are not kept)."""
    per_scenario = {**acceptance, "srs": None}
    return tuple(
        ScenarioVerdict(name, tuple(judge(per_scenario, m, corridor)), tuple(broken))
        for name, m, broken in scenarios
    )


def criteria_met(problem, metrics: dict, srs: bool = False) -> bool:
    """Whether a run's metrics meet every acceptance criterion of the problem (its
    corridor included); the SRS band only with ``srs`` (the metrics then carry the run's
    spectra, :func:`shockopt.simulation.srs.history_metrics`)."""
    acceptance = problem.acceptance
    judged = acceptance if srs else {k: v for k, v in acceptance.items() if k != "srs"}
    return met(judged, metrics)
