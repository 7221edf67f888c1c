"""Problem files: one YAML file declares one whole design problem.

``load_problem(path)`` validates a file and returns a :class:`Problem` whose
values are all SI; ``reference_problem()`` is the built-in reference problem of
model.md (every default below is its value).  Any bad input raises
:class:`ProblemError`, whose text names the file, the key path and what is
allowed.
"""

from __future__ import annotations

import re
from pathlib import Path

from pydantic import (
    BaseModel,
    ValidationError,
    field_validator,
    model_validator,
)

from shockopt.config.basics import (  # noqa: F401 (the problem files' one import place)
    Bool,
    Int,
    ProblemError,
    Real,
    _short,
    read_table,
)
from shockopt.config.design_spec import Bounds, DesignSpec  # noqa: F401
from shockopt.config.fields import StrictModel as _Strict
from shockopt.config.model_spec import LAW_NAMES, ModelSpec, OilSpec  # noqa: F401
from shockopt.config.scenarios_spec import (  # noqa: F401
    CASE_KEYS,
    MAX_SCENARIOS,
    SCENARIO_KEYS,
    ScenarioCase,
    ScenariosSpec,
)
from shockopt.config.solver_spec import SimulationSpec, SolverSpec  # noqa: F401
from shockopt.config.target_spec import (  # noqa: F401
    TARGET_CLASSES,
    TARGET_KINDS,
    BreechTarget,
    CorridorSpec,
    CsvTarget,
    GapSpec,
    HalfSineTarget,
    SawtoothTarget,
    TargetSpec,
    TrapezoidTarget,
)
from shockopt.config.textfiles import InputFileError
from shockopt.config.textfiles import read_yaml_mapping as _read_yaml
from shockopt.config.tolerances import TolerancesSpec
from shockopt.config.transcription_kinds import TRANSCRIPTION_KINDS, kind_of
from shockopt.physics.parameters import FREEABLE, PARAMETERS, apply_free
from shockopt.physics.submodels import registered

#: a problem's name becomes its folder name: letters of any script, digits, '_', '.', '-'
#: (no path separator, no space), starting with a letter or digit; NFC-normalized
NAME_PATTERN = r"^[^\W_][\w.-]{0,63}$"


#: the time transcription's taper limit |dh/ds| when the file gives none (Problem._default_taper)
DEFAULT_TAPER = 0.5


class Problem(_Strict):
    # the name becomes a folder name: no path separators, no '..'
    name: str = "reference"
    description: str = ""
    model: ModelSpec = ModelSpec()
    target: TargetSpec = BreechTarget(kind="breech")
    gap: GapSpec | None = None
    design: DesignSpec = DesignSpec()
    solver: SolverSpec = SolverSpec()
    simulation: SimulationSpec = SimulationSpec()
    scenarios: ScenariosSpec | None = None
    tolerances: TolerancesSpec | None = None  # shockopt tolerance (config/tolerances.py)
    source: str = "<built-in reference problem>"

    @field_validator("name", mode="before")
    @classmethod
    def _name(cls, v):
        import re
        import unicodedata

        if not isinstance(v, str):
            raise ValueError("expected a text")
        v = unicodedata.normalize("NFC", v)
        if not re.fullmatch(NAME_PATTERN, v):
            raise ValueError(
                "it names the output folder: letters (any script), digits, '_', '.' and "
                "'-', starting with a letter or digit, at most 64 characters"
            )
        return v

    @model_validator(mode="after")
    def _default_taper(self):
        """design.taper_limit when the file does not give it: 0.5 mm/mm (DEFAULT_TAPER)
        with the time transcription, none with the profile transcription, whose shared
        part of several scenarios (single shooting) does not converge with the taper
        rows active (0.5 and 1.0 mm/mm on robust.yaml, 2 and 3 pad batches: CasADi's SQP
        stops, 'search direction too small', 1e-6 to 4e-3 over the limit)."""
        d = self.design
        designs_schedule = kind_of(self.solver.transcription).designs == "h(t)"
        if "taper_limit" not in d.model_fields_set and designs_schedule:
            object.__setattr__(self, "design", d.model_copy(update={"taper_limit": DEFAULT_TAPER}))
        return self

    @model_validator(mode="after")
    def _consistent(self):
        m, d = self.model, self.design
        if ".." in self.name:
            raise ValueError("name: must not contain '..' (it names the output folder)")
        if d.gap_max >= m.gap_radius:
            raise ValueError(
                f"design.gap_max: {d.gap_max * 1e3:g} mm does not fit the orifice bore "
                f"(model.gap_radius {m.gap_radius * 1e3:g} mm); it must be smaller"
            )
        if self.gap is not None:
            try:
                self.gap.check_geometry(m.gap_radius)
            except ValueError as e:
                raise ValueError(f"gap.{e}") from None
        for name, b in d.free.items():
            for end in ("min", "max"):
                value = getattr(b, end)
                try:
                    ModelSpec(**{**m.model_dump(), **apply_free({name: value}, m.shock_mass)})
                except ValidationError as e:
                    why = e.errors()[0]["msg"].removeprefix("Value error, ")
                    where = ".".join(str(x) for x in e.errors()[0]["loc"])
                    raise ValueError(
                        f"design.free.{name}.{end}: {value:g} {FREEABLE[name]} is not a "
                        f"valid model value ({where or 'model'}: {why})"
                    ) from None
        self._check_column()
        t = self.tolerances  # before the scenarios: a yield design draws its samples
        if t is not None and "oil_temperature" in t.inputs and m.oil_temperature is None:
            raise ValueError(
                "tolerances.inputs.oil_temperature: needs model.oil_temperature (the "
                "nominal temperature the spread is around)"
            )
        self._check_scenarios()
        steps = self.simulation.max_time / self.simulation.output_step
        if steps > 1e6:
            raise ValueError(
                f"simulation.output_step: {steps:.3g} samples up to max_time; at most 1e6 "
                "(raise output_step or lower max_time)"
            )
        return self

    def _check_column(self):
        """The compressible column's values: a column longer than the stroke, and no
        scenario, tolerance or free parameter on a value the model does not read (a
        submodel it does not have)."""
        m = self.model
        if m.bulk_modulus is not None and m.oil_column <= self.design.stroke_limit:
            raise ValueError(
                f"model.oil_column: {m.oil_column * 1e3:g} mm of oil must be longer than "
                f"design.stroke_limit ({self.design.stroke_limit * 1e3:g} mm): the piston "
                "would reach the end of the chamber"
            )
        free = self.design.free.get("oil_column")
        if free is not None and free.min <= self.design.column_margin:
            raise ValueError(
                f"design.free.oil_column.min: {free.min * 1e3:g} mm leaves no stroke after "
                f"design.column_margin ({self.design.column_margin * 1e3:g} mm)"
            )
        shock = m.shock
        unused = {p.key for p in PARAMETERS if not p.used_by(shock)}
        uses = [("design.free", self.design.free)]
        if self.scenarios is not None:
            uses.append(("scenarios.grid", self.scenarios.grid))
            for i, case in enumerate(self.scenarios.cases):
                uses.append((f"scenarios.cases[{i}].model", case.model))
        if self.tolerances is not None:
            uses.append(("tolerances.inputs", self.tolerances.inputs))
        for where, keys in uses:
            for key in sorted(set(keys) & unused):
                owner = next(s for s in registered() if key in s.keys)
                raise ValueError(
                    f"{where}.{key}: the model does not read it ({owner.name} is off); "
                    f"{owner.how()}"
                )

    def _check_scenarios(self):
        kind = kind_of(self.solver.transcription)
        if not kind.free_end_time and self.design.end_time == "free":
            free = [k.name for k in TRANSCRIPTION_KINDS.values() if k.free_end_time]
            raise ValueError(
                f"design.end_time: 'free' needs solver.transcription: {' or '.join(free)} "
                f"(the {kind.name} transcription runs over a fixed horizon)"
            )
        for name in self.design.per_shot:
            if name not in self.design.free:
                raise ValueError(
                    f"design.per_shot: {name} must also be in design.free (with its bounds)"
                )
        if self.design.robust == "yield":
            return self._check_yield(kind)
        if self.scenarios is None:
            if self.design.per_shot:
                raise ValueError("design.per_shot: needs a scenarios: block")
            return
        cases = self.scenarios.expand(self.model)
        if not 1 <= len(cases) <= MAX_SCENARIOS:
            raise ValueError(f"scenarios: need 1 to {MAX_SCENARIOS} scenarios, got {len(cases)}")
        names = [c[0] for c in cases]
        if len(set(names)) != len(names):
            raise ValueError(f"scenarios: names must differ, got {names}")
        if not kind.scenarios:
            shared = [k.name for k in TRANSCRIPTION_KINDS.values() if k.scenarios and k.selectable]
            raise ValueError(
                f"scenarios: need solver.transcription: {' or '.join(shared)} (one machined "
                f"profile h(s) shared by the scenarios; the {kind.name} transcription designs "
                f"{kind.designs} for one)"
            )
        for i, (name, _, changes, _) in enumerate(cases):
            wrong = self._model_error(changes)
            if wrong:
                raise ValueError(f"scenarios: {name!r} ({i + 1}): {wrong}")

    def _model_error(self, changes: dict) -> str | None:
        """'model.<key>: why' when the model with these values is not valid, else None."""
        try:
            ModelSpec(**{**self.model.model_dump(), **changes})
        except ValidationError as e:
            err = e.errors()[0]
            where = ".".join(str(x) for x in err["loc"])
            return f"model.{where}: {err['msg'].removeprefix('Value error, ')}"
        return None

    def _check_yield(self, kind):
        """A yield design: its scatter is the ``tolerances:`` block's inputs, judged by its
        acceptance; its part is shared (the profile transcription), its values its own."""
        t, d = self.tolerances, self.design
        if t is None or not t.inputs:
            raise ValueError(
                "design.robust: 'yield' needs a tolerances: block with inputs (the scatter "
                "whose share that meets tolerances.acceptance is maximized)"
            )
        for key, what in (
            ("scenarios", self.scenarios),
            ("design.free", d.free),
            ("design.per_shot", d.per_shot),
        ):
            if what:
                raise ValueError(
                    f"{key}: not with design.robust: 'yield' (its scenarios are samples of "
                    "the tolerances: block, and every value but the part is the problem's)"
                )
        if not kind.scenarios:
            raise ValueError(
                "design.robust: 'yield' needs solver.transcription: profile (one machined "
                f"part h(s); the {kind.name} transcription designs {kind.designs})"
            )
        for i, (model, _) in enumerate(self._yield_samples()):
            wrong = self._model_error(model)
            if wrong:
                raise ValueError(
                    f"tolerances.inputs: the yield design's sample {i + 1} is not a valid "
                    f"model ({wrong}); narrow the spread"
                )

    def _yield_samples(self) -> list[tuple[dict, tuple]]:
        """A yield design's samples of its tolerances (:meth:`TolerancesSpec.draw`,
        spread), each as (model values, machining error)."""
        t, n = self.tolerances, self.design.yield_samples
        values = t.draw(self.model, n, spread=True)
        return [t.split({k: float(v[i]) for k, v in values.items()}) for i in range(n)]

    def to_domain(self):
        """The design problem the inner layers read (:mod:`shockopt.domain`): frozen SI
        values, its scenarios and acceptance (:func:`shockopt.config.to_domain.domain_of`)."""
        from shockopt.config.to_domain import domain_of

        return domain_of(self)

    def with_tolerances(self, prefix: str = "", **changes) -> Problem:
        """A copy with some of ``tolerances:`` replaced (``samples``, ``seed``: those
        given, not None), re-validated; a bad value raises ProblemError naming
        ``prefix`` + the key (``--samples`` on the command line)."""
        changes = {k: v for k, v in changes.items() if v is not None}
        if not changes:
            return self
        try:
            spec = TolerancesSpec.model_validate({**self.tolerances.model_dump(), **changes})
        except ValidationError as e:
            err = e.errors()[0]
            raise ProblemError(f"{prefix}{err['loc'][0]}: {err['msg']}") from None
        return self.model_copy(update={"tolerances": spec})

    def with_model(self, **changes) -> Problem:
        """A copy with some model values replaced (SI), re-validated; a bad value raises
        ProblemError naming the problem, the key (model.<name>) and what is allowed, as
        the file's own errors do."""
        unknown = sorted(set(changes) - set(ModelSpec.model_fields))
        if unknown:
            raise ProblemError(
                f"{self.source}: model.{unknown[0]}: not a model value; allowed: "
                f"{', '.join(ModelSpec.model_fields)}"
            )
        try:
            model = ModelSpec(**{**self.model.model_dump(), **changes})
        except ValidationError as e:
            first = e.errors()[0]
            where = ".".join(["model", *(_key(p) for p in first["loc"])])
            raise ProblemError(f"{self.source}: {where}: {first['msg']}") from None
        return self.model_copy(update={"model": model})


# --------------------------------------------------------------------------- load
def reference_problem() -> Problem:
    """The reference problem of the model notes (docs/model.md): every default.

    >>> p = shockopt.reference_problem()
    >>> p.name, p.model.impact_velocity, p.design.gap_rate_limit   # SI: m/s, m/s
    ('reference', 15.0, 5.0)
    """
    return Problem()


def read_yaml_mapping(path: Path, keys: str) -> dict:
    """The YAML file as a dict; ProblemError (file, line) if it cannot be one."""
    try:
        raw = _read_yaml(path, keys)
    except InputFileError as e:
        raise ProblemError(str(e)) from None
    raw.setdefault("name", path.stem)
    return raw


def load_problem(path: str | Path) -> Problem:
    """A problem file (YAML), validated, every value in SI.

    Values may carry units (``impact_velocity: 15 m/s``, ``gap_min: 0.2 mm``); a key
    left out takes the reference value.  Bad input raises :class:`ProblemError`, whose
    text names the file, the key path and what is allowed.

    >>> p = shockopt.load_problem("problems/reference.yaml")
    >>> p.design.gap_min                  # 0.2 mm in the file
    0.0002
    >>> shockopt.load_problem("missing.yaml")
    Traceback (most recent call last):
    shockopt.config.schema.ProblemError: missing.yaml: ...
    """
    path = Path(path)
    label = str(path)
    raw = read_yaml_mapping(path, "name, model, target, ...")
    raw["source"] = label
    return validate(raw, label, path.parent)


def validate(raw: dict, label: str, base_dir: Path) -> Problem:
    try:
        return Problem.model_validate(raw, context={"base_dir": base_dir})
    except ValidationError as e:
        raise ProblemError(format_error(label, e)) from None


def format_error(label: str, err: ValidationError) -> str:
    """One message: file, key path, what is wrong and what is allowed."""
    first = err.errors()[0]
    loc = [_key(p) for p in first["loc"]]
    kind = None
    if len(loc) >= 2 and loc[0] == "target" and loc[1] in TARGET_KINDS:
        kind = loc.pop(1)  # pydantic adds the union tag to the path
    msg = first["msg"].removeprefix("Value error, ")
    if first["type"] == "extra_forbidden":
        msg = f"unknown key; allowed here: {', '.join(_allowed(loc[:-1], kind))}"
    elif first["type"] in ("union_tag_invalid", "union_tag_not_found"):
        loc.append("kind")
        given = first["input"].get("kind") if isinstance(first["input"], dict) else None
        msg = f"must be one of {', '.join(TARGET_KINDS)} (got {_short(given)})"
    elif "input" in first and first["type"] != "missing" and not isinstance(first["input"], dict):
        msg = f"{msg} (got {_short(first['input'])})"
    if ": " in msg and msg.split(": ")[0].replace(".", "").isidentifier():
        head, msg = msg.split(": ", 1)  # a model validator names its own key
        loc.append(head)
    extra = len(err.errors()) - 1
    more = f" (and {extra} more problem{'s' * (extra > 1)})" if extra else ""
    if len(msg) > 400:  # one readable line, whatever the input
        msg = msg[:397] + "..."
    return f"{label}: {'.'.join(loc) or '(top level)'}: {msg}{more}"


def _key(part) -> str:
    """A key of the path as written, quoted when it is not a plain name."""
    text = str(part)
    return text if re.fullmatch(r"[A-Za-z0-9_\-]+", text) else repr(text)


def _allowed(loc: list[str], kind: str | None = None) -> list[str]:
    cls: type[BaseModel] = Problem
    if loc == ["target"] and kind is not None:
        cls = TARGET_CLASSES[kind]
        loc = []
    for part in loc:
        field = cls.model_fields.get(part)
        ann = getattr(field, "annotation", None)
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            cls = ann
        else:
            return ["see docs/problem-files.md"]
    return [k for k in cls.model_fields if k not in ("source", "data", "table", "diameter")]


def checked_gap(raw: dict, gap_radius: float, key: str) -> GapSpec:
    """A gap given outside a problem file (a command's --gap/--schedule/--profile, the
    API's part file) checked as the file's ``gap:`` is: its table read, every gap inside
    the orifice bore, a diameter column agreeing; errors name ``key``."""
    ((kind, value),) = raw.items()
    if kind in ("schedule", "profile"):
        if "\0" in str(value):  # no file has that name (Path.resolve would raise)
            raise ProblemError(f"{key}: {str(value)!r} is not a file name")
        raw = {kind: str(Path(value).resolve())}
    try:
        spec = GapSpec.model_validate(raw, context={"base_dir": Path(".")})
        spec.check_geometry(gap_radius)
    except ValidationError as e:
        raise ProblemError(format_error(key, e)) from None
    except ValueError as e:
        raise ProblemError(f"{key}: {str(e).split(': ', 1)[-1]}") from None
    return spec
