"""The synthetic test campaign of docs/campaign.md: one hall (shockopt.jobs.campaign_sim.
reference_hall: a machine unlike its problem file, three pad batches, the oil heating
14 K a shot), fired four ways: by the planner (``shockopt campaign`` before every shot),
at the problem's fixed velocity, at the operating chart's velocity for the shot's oil
temperature, and by the oracle that knows the true machine.

    python benchmarks/campaign_demo.py --seeds 0 1 2 --out results/campaign/demo.json --docs

Judged from the third shot on: the share of shots that met, and the planner's share of
the oracle's meeting shots.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from shockopt.jobs import campaign_sim

ROOT = Path(__file__).resolve().parent.parent
POLICIES = ("planner", "fixed", "chart", "oracle")
FROM_SHOT = 3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shots", type=int, default=10)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--policies", nargs="+", default=list(POLICIES))
    ap.add_argument("--out", type=Path)
    ap.add_argument("--docs", action="store_true", help="write docs/campaign.md's table")
    args = ap.parse_args()
    rows = []
    for seed in args.seeds:
        hall = campaign_sim.reference_hall(ROOT, seed=seed, shots=args.shots)
        for policy in args.policies:
            t0 = time.perf_counter()
            with tempfile.TemporaryDirectory() as tmp:
                fired = campaign_sim.run(hall, policy, Path(tmp))
            judged = fired[FROM_SHOT - 1 :]
            rows.append(
                {
                    "seed": seed,
                    "policy": policy,
                    "met": [f.met for f in fired],
                    "judged_met": sum(f.met for f in judged),
                    "judged": len(judged),
                    "aimed_m_s": [round(f.aimed, 4) for f in fired],
                    "oil_temperature_degC": [round(f.temperature - 273.15, 2) for f in fired],
                    "batches": [f.batch for f in fired],
                    "p_meet": [None if f.planned is None else f.planned["p_meet"] for f in fired],
                    "elapsed_s": time.perf_counter() - t0,
                }
            )
            r = rows[-1]
            print(
                f"seed {seed} {policy:8s}: {r['judged_met']}/{r['judged']} met from shot "
                f"{FROM_SHOT} ({''.join('x' if m else '.' for m in r['met'])}), "
                f"{r['elapsed_s']:.0f} s",
                flush=True,
            )
    by = {p: sum(r["judged_met"] for r in rows if r["policy"] == p) for p in args.policies}
    if "oracle" in by and "planner" in by and by["oracle"]:
        print(
            f"planner / oracle: {by['planner']}/{by['oracle']} = {by['planner'] / by['oracle']:.0%}"
        )
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps({"from_shot": FROM_SHOT, "rows": rows}, indent=1) + "\n")
    if args.docs:
        write_docs_block(rows)


BEGIN, END = "<!-- campaign:begin -->", "<!-- campaign:end -->"
HEADS = {
    "planner": "planner",
    "fixed": "fixed 15 m/s",
    "chart": "operating chart",
    "oracle": "oracle",
}


def docs_block(rows: list[dict]) -> str:
    """docs/campaign.md's table: the shots met from FROM_SHOT on, per seed and policy."""
    seeds = sorted({r["seed"] for r in rows})
    cell = {(r["seed"], r["policy"]): r for r in rows}
    lines = ["| seed | " + " | ".join(HEADS.values()) + " |", "|---|" + "---:|" * len(HEADS)]
    for seed in seeds:
        cells = [f"{cell[seed, p]['judged_met']}/{cell[seed, p]['judged']}" for p in HEADS]
        lines.append(f"| {seed} | " + " | ".join(cells) + " |")
    total = []
    for p in HEADS:
        met = sum(cell[s, p]["judged_met"] for s in seeds)
        n = sum(cell[s, p]["judged"] for s in seeds)
        total.append(f"{met}/{n} ({met / n:.0%})")
    lines.append("| all | " + " | ".join(total) + " |")
    return "\n".join(lines)


def write_docs_block(rows: list[dict]) -> None:
    page = ROOT / "docs" / "campaign.md"
    text = page.read_text()
    head, rest = text.split(BEGIN)
    _, tail = rest.split(END)
    page.write_text(f"{head}{BEGIN}\n{docs_block(rows)}\n{END}{tail}")


if __name__ == "__main__":
    main()
