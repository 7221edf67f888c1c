"""srs.png and srs.csv of a design folder: the SRS (simulation/srs.py, Q = 10) of the
target, the verified and the predicted muzzle force, 10 Hz - 10 kHz."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shockopt.folders import write_csv
from shockopt.simulation.srs import frequencies, srs

Q = 10.0
DT = 1e-5  # every history resampled to this step [s] (Nyquist 50 kHz)


def _uniform(t, F, end):
    tu = np.arange(0.0, end + DT / 2, DT)
    return tu, np.interp(tu, t, F, right=0.0)


def srs_figure(folder: Path, target: dict, traj: dict, predicted: dict | None) -> dict:
    """Write srs.csv and srs.png; returns the largest deviations of the verified SRS
    from the target's (dB) below and above 1 kHz."""
    from shockopt.plotting import PANEL_MARGINS, figure

    end = max(float(target["time_s"][-1]), float(traj["time_s"][-1]))
    f = frequencies()
    series = {
        "target": (target["time_s"], target["target_force_N"]),
        "verified": (traj["time_s"], traj["muzzle_force_N"]),
    }
    if predicted is not None:
        series["predicted"] = (predicted["time_s"], predicted["muzzle_force_N"])
    spectra = {k: srs(*_uniform(t, F, end), f, Q) for k, (t, F) in series.items()}
    write_csv(
        folder / "srs.csv", {"frequency_Hz": f, **{f"{k}_srs_N": v for k, v in spectra.items()}}
    )
    with figure(folder / "srs.png", figsize=(7, 4.2), margins=PANEL_MARGINS) as (_, ax):
        ax.loglog(f, spectra["target"] * 1e-6, "k--", lw=1.5, label="target")
        if "predicted" in spectra:
            ax.loglog(f, spectra["predicted"] * 1e-6, lw=1.2, label="predicted (collocation)")
        ax.loglog(f, spectra["verified"] * 1e-6, lw=1.4, label="verified (h(s) simulated)")
        ax.set_xlabel("Natural frequency [Hz]")
        ax.set_ylabel("Maximax response [MN]")
        ax.set_title(f"Shock response spectrum of the muzzle force (Q = {Q:g})")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    db = 20 * np.log10(spectra["verified"] / spectra["target"])
    low, high = f < 1e3, f >= 1e3
    return {
        "Q": Q,
        "worst_low_dB": float(db[low][np.argmax(np.abs(db[low]))]),
        "worst_low_Hz": float(f[low][np.argmax(np.abs(db[low]))]),
        "worst_high_dB": float(db[high][np.argmax(np.abs(db[high]))]),
        "worst_high_Hz": float(f[high][np.argmax(np.abs(db[high]))]),
    }
