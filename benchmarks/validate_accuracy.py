"""Solver options against a tight reference over the paper's 18 test cases.

Runs `beltcore validate` once with every tolerance ten times tighter than the defaults
(the reference) and once per variant, and prints, per variant, the largest and RMS change
of the 18 cases' sound power levels against the reference, the steps and the engine time.

    .venv/bin/python benchmarks/validate_accuracy.py --jobs 2 \\
        --variant "default=" --variant "ramp=contact.damping_ramp_mm=0.01" \\
        --reference-set contact.damping_ramp_mm=0.01

A variant is NAME=KEY=VALUE[,KEY=VALUE...] (empty after NAME=: the defaults). Each run
writes into a folder under --work (default: a temporary folder), which it keeps.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

TIGHT = (
    "simulation.relative_tolerance=1e-6",
    "simulation.absolute_tolerance_mm=1e-6",
    "simulation.velocity_tolerance_mm_per_s=0.1",
)


def run_validate(folder: Path, sets: list[str], jobs: int) -> dict[str, dict]:
    """Runs the 18 cases with these --set overrides; returns per case its level (dB),
    steps and engine seconds."""
    command = [sys.executable, "-m", "beltcore.cli", "validate", "-o", str(folder), "--quiet"]
    command += ["--jobs", str(jobs)]
    for s in sets:
        command += ["--set", s]
    subprocess.run(command, check=True)
    levels = {}
    with open(folder / "table6.csv", encoding="utf-8") as f:
        for row in csv.DictReader(f):
            levels[row["case"]] = float(row["simulated_db"])
    solver = {"steps": 0, "engine_s": 0.0}
    for path in (folder / "cache").glob("*.json"):
        outputs = json.loads(path.read_text(encoding="utf-8"))["outputs"]
        solver["steps"] += outputs["solver.steps"]
        solver["engine_s"] += outputs["solver.wall_s"]
    return {"levels": levels, **solver}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--variant", action="append", required=True, help="NAME=KEY=VALUE,...")
    parser.add_argument(
        "--reference-set", action="append", default=[], help="also set in the reference"
    )
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--work", type=Path, default=None)
    args = parser.parse_args()
    work = args.work or Path(tempfile.mkdtemp(prefix="validate-accuracy-"))
    work.mkdir(parents=True, exist_ok=True)
    reference = run_validate(work / "reference", [*TIGHT, *args.reference_set], args.jobs)
    rows = []
    for spec in args.variant:
        name, _, sets = spec.partition("=")
        run = run_validate(work / name, [s for s in sets.split(",") if s], args.jobs)
        diffs = [run["levels"][c] - reference["levels"][c] for c in reference["levels"]]
        largest = max(abs(d) for d in diffs)
        rms = math.sqrt(sum(d * d for d in diffs) / len(diffs))
        rows.append((name, sets or "(defaults)", largest, rms, run["steps"], run["engine_s"]))
    print(
        f"reference: {', '.join([*TIGHT, *args.reference_set])}: {reference['steps']} steps, "
        f"{reference['engine_s']:.0f} s engine"
    )
    print("| variant | settings | largest dB | RMS dB | steps | engine s |")
    print("|---|---|---|---|---|---|")
    for name, sets, largest, rms, steps, engine in rows:
        print(f"| {name} | {sets} | {largest:.2f} | {rms:.2f} | {steps} | {engine:.0f} |")
    print(f"(runs kept in {work})")


if __name__ == "__main__":
    main()
