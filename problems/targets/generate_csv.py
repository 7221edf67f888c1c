"""Writes the two measured-looking target tables of this folder (run it from anywhere):

    python problems/targets/generate_csv.py

noisy_breech.csv: the reference breech curve sampled at 20 us with 1 % of its peak of
Gaussian noise (seed 0), clipped at 0.  double_exp.csv: exp(-t/2.5 ms) - exp(-t/0.4 ms)
scaled to the reference's impulse, 27.5 kN s.  Both over 10 ms.
"""

from pathlib import Path

import numpy as np

from shockopt.config.schema import Problem

HERE = Path(__file__).resolve().parent


def main():
    t = np.arange(0.0, 10e-3 + 1e-9, 20e-6)
    noisy = Problem().curve.force(t) + 0.095e6 * np.random.default_rng(0).standard_normal(t.size)
    de = np.exp(-t / 2.5e-3) - np.exp(-t / 0.4e-3)
    for name, f in (("noisy_breech", noisy), ("double_exp", 27.5e3 * de / np.trapezoid(de, t))):
        np.savetxt(HERE / f"{name}.csv", np.column_stack([t, np.clip(f, 0, None)]),
                   delimiter=",", header="time_s,force_N", comments="", fmt="%.6g")  # fmt: skip


if __name__ == "__main__":
    main()
