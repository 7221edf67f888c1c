"""The worked example of ``shockopt calibrate``: three shots of a machine whose values
are not the textbook's, made by shockopt's own simulator, with 1 % noise (seeded).

    python benchmarks/example_shots.py      # writes results/calibration/shots/

The machine is problems/machine.yaml with the values of TRUE; the shots are the reference
part at 12 and 15 m/s and the machine's part at 14 m/s, 100 kHz, muzzle force and chamber
pressure.  ``benchmarks/regenerate_results.py`` runs it, then calibrates on them.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from shockopt.config.schema import load_problem
from shockopt.simulation.simulate import Gap, simulate

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "results" / "calibration" / "shots"
#: the machine the shots come from (problems/machine.yaml has the textbook values)
TRUE = {
    "consistency": 0.6,
    "flow_index": 0.88,
    "pad_stiffness": 5.6e8,
    "pad_damping": 1.5e4,
    "kinetic_loss": 1.2,
    "bulk_modulus": 1.9e9,
}
SHOTS = ((12.0, "reference"), (15.0, "reference"), (14.0, "machine"))
NOISE, RATE, SAMPLES = 0.01, 100e3, 1500


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(1)
    base = load_problem(ROOT / "problems/machine.yaml")
    rows = []
    for i, (V, part) in enumerate(SHOTS):
        pr = base.with_model(**TRUE, impact_velocity=V).to_domain()
        pr = pr.with_simulation(output_step=1 / RATE, max_time=SAMPLES / RATE)
        profile = ROOT / "results" / part / "design" / "profile.csv"
        d = np.loadtxt(profile, delimiter=",", skiprows=1)
        sim = simulate(pr, Gap.profile(d[:, 0], d[:, 1]), limits=False)
        t = np.arange(min(int(sim.t[-1] * RATE) + 1, SAMPLES)) / RATE  # the recorder's clock
        n = len(t)
        F = np.interp(t, sim.t, sim.F_n) + rng.normal(0, NOISE * sim.F_n.max(), n)
        P = np.interp(t, sim.t, sim.dp) + rng.normal(0, NOISE * sim.dp.max(), n)
        name = f"shot{i + 1}.csv"
        np.savetxt(
            OUT / name,
            np.column_stack([t, F, P]),
            delimiter=",",
            fmt="%.9g",
            header="time_s,muzzle_force_N,pressure_Pa",
            comments="",
        )
        rows.append(
            f"  - {{file: {name}, impact_velocity: {V:g} m/s, "
            f"part: ../../{part}/design/profile.csv}}"
        )
    (OUT / "shots.yaml").write_text(
        "# written by benchmarks/example_shots.py: synthetic shots of a machine unlike the\n"
        "# textbook (see TRUE there), 1 % noise\n"
        "problem: ../../../problems/machine.yaml\n"
        "fit: [consistency, flow_index, pad_stiffness, pad_damping, kinetic_loss, bulk_modulus]\n"
        "shots:\n" + "\n".join(rows) + "\n"
    )
    (OUT / "truth.json").write_text(json.dumps(TRUE, indent=2) + "\n")
    print(f"wrote {OUT}/")


if __name__ == "__main__":
    main()
