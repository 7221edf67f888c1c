"""A synthetic test campaign, for the tests, the benchmarks and the docs: a machine whose
true values are unlike its problem file's fires the velocities a policy chooses.

The hall (:class:`Hall`): pad batches of their own spring rates (one of them inspected,
its rate known to a few per cent), the oil heating ``heating_K`` a shot and cooling
toward ``ambient`` with the time constant ``cooling_s`` over each pause, the launcher's
shot-to-shot scatter (the aimed velocity plus a normal error; the light gate reads the
true one), and the recorder's noise (synthetic.record).

A policy picks each shot's aimed velocity from what it may know:
- ``planner``: the campaign file of the shots so far, planned by ``shockopt campaign``;
- ``fixed``: the problem's own impact velocity;
- ``chart``: the operating chart's rule at the shot's oil temperature, on the problem's
  values (:func:`shockopt.jobs.tolerance.best_velocity`);
- ``oracle``: the true machine at the shot's conditions: the middle of the velocities at
  which it meets (their widest interval), the least-nrmse velocity when none does.
Every shot is judged as a measured one (:func:`shockopt.jobs.campaign.judge_shot`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from shockopt.jobs import synthetic


@dataclass
class Hall:
    problem_file: Path  # the campaign's problem (the machine as known before)
    part_file: Path
    truth: dict  # true model values (SI) unlike the problem's
    batches: dict  # batch -> true spring rate [N/m]
    inspected: dict = field(default_factory=dict)  # batch -> inspected rate [N/m]
    schedule: tuple = ()  # per shot: (batch, pause before it [s])
    start_temperature: float = 311.15
    ambient: float = 303.15
    heating_K: float = 14.0
    cooling_s: float = 1500.0
    velocity_std: float = 0.1
    noise: float = 0.01
    phi: float = 0.0
    filter: str | None = "CFC1000"
    velocity_range: tuple = (10.0, 20.0)
    fit: tuple = ("consistency", "pad_stiffness", "pad_damping")
    seed: int = 0

    def temperatures(self) -> list[float]:
        """The oil temperature before each shot [K]: +heating_K a shot, cooling over the
        pauses."""
        out, T = [], self.start_temperature
        for k, (_, pause) in enumerate(self.schedule):
            if k:
                T = self.ambient + (T + self.heating_K - self.ambient) * np.exp(
                    -pause / self.cooling_s
                )
            out.append(float(T))
        return out


def reference_hall(root: Path, seed: int = 0, shots: int = 10, noise_phi: float = 0.0) -> Hall:
    """The docs' and tests' hall: the reference part under problems/tolerance.yaml, an
    oil 5 % more viscous and a pad 15 % more damped than the file says, three pad
    batches (+12 %, +4 % and an inspected -3 %, inspected at -2 %), 14 K a shot and
    pauses of 13-40 min toward a 30 degC hall."""
    from shockopt.config.schema import load_problem

    problem_file = root / "problems" / "tolerance.yaml"
    m = load_problem(problem_file).model
    rng = np.random.default_rng(seed + 1000)
    names = ["B1"] * 4 + ["B2"] * 3 + ["B3"] * 5
    pauses = rng.uniform(800.0, 2400.0, shots)
    k = m.pad_stiffness
    return Hall(
        problem_file=problem_file,
        part_file=root / "results" / "reference" / "design" / "profile.csv",
        truth={"consistency": 1.05 * m.consistency, "pad_damping": 1.15 * m.pad_damping},
        batches={"B1": 1.12 * k, "B2": 1.04 * k, "B3": 0.97 * k},
        inspected={"B3": 0.98 * k},
        schedule=tuple(zip(names[:shots], pauses, strict=True)),
        start_temperature=309.15,
        ambient=303.15,
        phi=noise_phi,
        seed=seed,
    )


@dataclass
class Fired:
    """One fired shot: its conditions, the aimed and true velocity, the verdict."""

    batch: str
    temperature: float
    aimed: float
    velocity: float
    met: bool
    metrics: dict
    planned: dict | None = None  # the planner's next_shot block


def true_problem(hall: Hall, batch: str, T: float, v: float):
    """The true machine (a domain problem) at a shot's conditions."""
    from shockopt.config.schema import load_problem

    pr = load_problem(hall.problem_file)
    changes = {**hall.truth, "pad_stiffness": hall.batches[batch], "oil_temperature": T}
    return pr.with_model(impact_velocity=float(v), **changes).to_domain()


def _write_campaign(hall: Hall, folder: Path, fired: list, batch: str, T: float) -> Path:
    shots = [
        {
            "file": f"shot{k + 1}.csv",
            "impact_velocity": f"{f.velocity:.6g} m/s",
            "oil_temperature": f"{f.temperature:.6g} K",
            "pad_batch": f.batch,
        }
        for k, f in enumerate(fired)
    ]
    lo, hi = hall.velocity_range
    spec = {
        "problem": os.path.relpath(hall.problem_file.resolve(), folder.resolve()),
        "part": os.path.relpath(hall.part_file.resolve(), folder.resolve()),
        "fit": list(hall.fit),
        **({"filter": hall.filter} if hall.filter else {}),
        "pad_batches": {b: {"pad_stiffness": f"{v:.6g} N/m"} for b, v in hall.inspected.items()},
        "shots": shots,
        "next": {
            "oil_temperature": f"{T:.6g} K",
            "pad_batch": batch,
            "impact_velocity": {"min": f"{lo} m/s", "max": f"{hi} m/s"},
        },
        "seed": hall.seed,
    }
    path = folder / "campaign.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


def _fire(hall, folder, k, batch, T, aimed, rng) -> tuple[float, dict]:
    """The shot fired at ``aimed`` (its true velocity with the launcher's error), its
    record written as shot<k+1>.csv; (true velocity, record)."""
    v = aimed + hall.velocity_std * rng.standard_normal()
    rec = synthetic.record(
        true_problem(hall, batch, T, v), hall.part_file, rng, noise=hall.noise, phi=hall.phi
    )
    synthetic.write_csv(folder / f"shot{k + 1}.csv", rec)
    return v, rec


def oracle_velocity(hall: Hall, batch: str, T: float) -> tuple[float, bool]:
    """The velocity the oracle fires: the middle of the widest interval of scanned
    velocities (every 0.05 m/s) at which the true machine meets; (velocity, whether any
    does)."""
    from shockopt.config.schema import load_problem
    from shockopt.criteria import criteria_met
    from shockopt.jobs.tolerance import _chart_run

    lo, hi = hall.velocity_range
    grid = np.arange(lo, hi + 1e-9, 0.05)
    pr = true_problem(hall, batch, T, hall.velocity_range[0])
    tol = load_problem(hall.problem_file).tolerances
    pr = pr.with_simulation(rtol=tol.rtol, atol=tol.atol)  # the Monte Carlo's
    part = _part(hall)
    runs = [_chart_run(pr, part, v, False) for v in grid]
    ok = np.array([m is not None and criteria_met(pr, m, srs=True) for m in runs])
    if not ok.any():
        fits = [np.inf if m is None else m["nrmse"] for m in runs]
        return float(grid[int(np.argmin(fits))]), False
    best, run = (0, 0), None
    for i, good in enumerate(ok):  # the widest run of consecutive meeting velocities
        if good:
            run = i if run is None else run
            if i - run > best[1] - best[0]:
                best = (run, i)
            if best == (0, 0) and run == i:
                best = (i, i)
        else:
            run = None
    return float(0.5 * (grid[best[0]] + grid[best[1]])), True


def _part(hall: Hall):
    from shockopt.physics.shaft import Profile

    d = np.loadtxt(hall.part_file, delimiter=",", skiprows=1)
    return Profile(d[:, 0], d[:, 1], reached_m=float(d[-1, 0]))


def run(hall: Hall, policy: str, folder: Path, on_shot=None, stop_before_last=False) -> list[Fired]:
    """The campaign fired by ``policy`` into ``folder`` (its records and, for the
    planner, its campaign file before each shot); the same launcher errors and noise
    whatever the policy (one seed).  ``stop_before_last``: the last shot not fired, the
    campaign file left as the one before it (the shots so far, the last one next)."""
    from shockopt.config.campaign import load_campaign
    from shockopt.config.schema import load_problem
    from shockopt.jobs.campaign import judge_shot
    from shockopt.jobs.campaign_plan import plan
    from shockopt.jobs.tolerance import best_velocity

    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(hall.seed)
    known = load_problem(hall.problem_file)
    fired: list[Fired] = []
    for k, ((batch, _), T) in enumerate(zip(hall.schedule, hall.temperatures(), strict=True)):
        if stop_before_last and k == len(hall.schedule) - 1:
            _write_campaign(hall, folder, fired, batch, T)
            break
        planned = None
        if policy == "planner":
            path = _write_campaign(hall, folder, fired, batch, T)
            planned = plan(load_campaign(path))
            aimed = planned["impact_velocity_m_s"]
        elif policy == "fixed":
            aimed = known.model.impact_velocity
        elif policy == "chart":
            pr = known.to_domain()
            aimed = best_velocity(pr, _part(hall), T, *hall.velocity_range)["impact_velocity"]
        elif policy == "oracle":
            aimed, _ = oracle_velocity(hall, batch, T)
        else:
            raise ValueError(f"policy: {policy}")
        v, _ = _fire(hall, folder, k, batch, T, aimed, rng)
        path = _write_campaign(
            hall, folder, [*fired, Fired(batch, T, aimed, v, False, {})], batch, T
        )
        c = load_campaign(path)
        metrics, verdict = judge_shot(c.problem.to_domain(), c.shots[-1])
        fired.append(Fired(batch, T, float(aimed), float(v), verdict.met, metrics, planned))
        if on_shot is not None:
            on_shot(k, fired[-1])
    return fired
