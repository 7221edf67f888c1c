"""Synthetic test-hall records: shots of a machine of known values, as a data
acquisition writes them (for the tests, the benchmarks and the docs' worked examples).

``record(problem, part, ...)`` runs the machine's model on the part and samples its
channels at the recorder's rate, from ``pretrigger`` before the impact, with sensor
noise: white, or first order (AR(1): e[k] = phi e[k-1] + w[k], the colour of a
charge amplifier or a mounting resonance seen far below it), of a stated rms as a share
of each channel's peak.  ``write_csv`` and ``write_tdms`` write it as CSV or as LabVIEW
TDMS with waveform timing (``wf_start_offset``, ``wf_increment``) and no time channel.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shockopt.simulation.simulate import Gap, simulate

#: the channels a record may carry (shockopt calibrate's names)
SIGNALS = {"muzzle_force_N": "F_n", "pressure_Pa": "dp", "stroke_m": "stroke"}


def part_gap(profile_csv: str | Path) -> Gap:
    """The part of a profile.csv as the simulation's gap."""
    d = np.loadtxt(profile_csv, delimiter=",", skiprows=1)
    return Gap.profile(d[:, 0], d[:, 1])


def ar1_noise(rng: np.random.Generator, n: int, phi: float, rms: float) -> np.ndarray:
    """A stationary AR(1) sequence of rms ``rms`` (phi = 0: white)."""
    w = rng.normal(0.0, rms * np.sqrt(1.0 - phi**2), n)
    x = np.empty(n)
    x[0] = rng.normal(0.0, rms)
    for k in range(1, n):
        x[k] = phi * x[k - 1] + w[k]
    return x


def record(
    problem,
    part: str | Path,
    rng: np.random.Generator,
    rate: float = 100e3,
    channels=("muzzle_force_N", "pressure_Pa"),
    noise: float = 0.01,
    phi: float = 0.0,
    pretrigger: float = 0.0,
    window: float = 0.015,
) -> dict[str, np.ndarray]:
    """{time_s: the recorder's clock from 0, channel: values} of one shot of the machine
    ``problem`` (a DesignProblem at the shot's velocity and temperature) on the part: the
    impact at ``pretrigger``, the record to the event's end or ``window`` after the
    impact, whichever comes first."""
    pr = problem.with_simulation(output_step=min(1.0 / rate, problem.simulation.output_step))
    sim = simulate(pr, part_gap(part), limits=False)
    end = min(sim.t[-1], window) + pretrigger
    t = np.arange(int(np.floor(end * rate)) + 1) / rate
    out = {"time_s": t}
    for name in channels:
        y = getattr(sim, SIGNALS[name])
        clean = np.interp(t - pretrigger, sim.t, y, left=y[0])
        out[name] = clean + ar1_noise(rng, len(t), phi, noise * float(np.max(np.abs(y))))
    return out


def write_csv(path: Path, rec: dict[str, np.ndarray]) -> None:
    table = np.column_stack(list(rec.values()))
    np.savetxt(path, table, delimiter=",", header=",".join(rec), comments="", fmt="%.10g")


def write_tdms(path: Path, rec: dict[str, np.ndarray], group: str = "shock") -> None:
    """The channels with LabVIEW's waveform timing, and no time channel."""
    from nptdms import ChannelObject, TdmsWriter

    t = rec["time_s"]
    timing = {"wf_start_offset": float(t[0]), "wf_increment": float(t[1] - t[0])}
    with TdmsWriter(path) as w:
        objs = [
            ChannelObject(group, k, v, properties=timing) for k, v in rec.items() if k != "time_s"
        ]
        w.write_segment(objs)
