"""The worked example of docs/campaign.md: the first shots of the synthetic hall
(shockopt.jobs.campaign_sim.reference_hall, seed 0), each fired at the velocity the
planner chose, written to results/campaign/shots (the records and campaign.yaml, whose
``next`` is the following shot's conditions).

    python benchmarks/example_campaign.py [--shots 6]
    shockopt campaign results/campaign/shots/campaign.yaml --out results/campaign/plan
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from shockopt.jobs import campaign_sim

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "results" / "campaign" / "shots"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shots", type=int, default=6)
    args = ap.parse_args()
    hall = campaign_sim.reference_hall(ROOT, seed=0, shots=args.shots + 1)
    if OUT.exists():
        shutil.rmtree(OUT)
    fired = campaign_sim.run(hall, "planner", OUT, stop_before_last=True)
    truth = {
        "written_by": "benchmarks/example_campaign.py",
        "truth": hall.truth,
        "pad_batches_N_m": hall.batches,
        "inspected_N_m": hall.inspected,
        "oil_temperature_K": hall.temperatures(),
        "aimed_m_s": [f.aimed for f in fired],
        "fired_m_s": [f.velocity for f in fired],
        "met": [f.met for f in fired],
    }
    (OUT / "truth.json").write_text(json.dumps(truth, indent=1) + "\n")


if __name__ == "__main__":
    main()
