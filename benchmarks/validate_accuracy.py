"""Solver options against a tight reference over the paper's 18 test cases.

Runs `beltcore validate` once with every tolerance ten times tighter than the defaults
(the reference) and once per variant, and prints, per variant, the largest and RMS change
of the 18 cases' sound power levels against the reference, the steps and the engine time.

    .venv/bin/python benchmarks/validate_accuracy.py --jobs 2 \\
        --variant "default=" --variant "ramp=contact.damping_ramp_mm=0.01" \\
        --reference-set contact.damping_ramp_mm=0.01

A variant is NAME=KEY=VALUE[,KEY=VALUE...] (empty after NAME=: the defaults). Each run
writes into a folder under --work (default: a temporary folder), which it keeps; with
--reuse a folder that already holds its table6.csv is read, not run again. --write-doc
also writes docs/solver-options-measured.md (the table, the command line, date, machine
and commit). The decision of docs/solver-options.md rests on

    .venv/bin/python benchmarks/validate_accuracy.py --jobs 2 --work DIR --write-doc \\
        --reference-set contact.damping_ramp_mm=0.01 --variant "default=" \\
        --variant "v2=simulation.velocity_tolerance_mm_per_s=2" \\
        --variant "v3=simulation.velocity_tolerance_mm_per_s=3" \\
        --variant "no_ramp=contact.damping_ramp_mm=0"

(several minutes with --jobs 2 on 2 cores).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "docs" / "solver-options-measured.md"

TIGHT = (
    "simulation.relative_tolerance=1e-6",
    "simulation.absolute_tolerance_mm=1e-6",
    "simulation.velocity_tolerance_mm_per_s=0.1",
)


def run_validate(folder: Path, sets: list[str], jobs: int, reuse: bool = False) -> dict[str, dict]:
    """Runs the 18 cases with these --set overrides (or, with `reuse`, reads the folder's
    earlier run); returns per case its level (dB), and the runs' steps, contact events,
    engine seconds, and the wall seconds and 1-minute load average at the start and the end
    (None if not kept)."""
    timing = folder / "timing.json"
    if not (reuse and (folder / "table6.csv").exists()):
        command = [sys.executable, "-m", "beltcore.cli", "validate", "-o", str(folder)]
        command += ["--quiet", "--jobs", str(jobs)]
        for s in sets:
            command += ["--set", s]
        start, load = time.perf_counter(), os.getloadavg()[0]
        subprocess.run(command, check=True)
        kept = {"wall_s": time.perf_counter() - start, "load": [load, os.getloadavg()[0]]}
        timing.write_text(json.dumps(kept) + "\n", encoding="utf-8")
    levels = {}
    with open(folder / "table6.csv", encoding="utf-8") as f:
        for row in csv.DictReader(f):
            levels[row["case"]] = float(row["simulated_db"])
    solver = {"steps": 0, "events": 0, "engine_s": 0.0, "runs": 0}
    for path in (folder / "cache").glob("*.json"):
        outputs = json.loads(path.read_text(encoding="utf-8"))["outputs"]
        solver["steps"] += outputs["solver.steps"]
        solver["events"] += outputs["solver.events"]
        solver["engine_s"] += outputs["solver.wall_s"]
        solver["runs"] += 1
    kept = json.loads(timing.read_text(encoding="utf-8")) if timing.exists() else {}
    return {"levels": levels, **solver, "wall_s": kept.get("wall_s"), "load": kept.get("load")}


def command_line(argv: list[str]) -> str:
    """The command as run, --work's folder shown as DIR."""
    shown = []
    for i, arg in enumerate(argv):
        if i > 0 and argv[i - 1] == "--work":
            arg = "DIR"
        elif arg.startswith("--work="):
            arg = "--work=DIR"
        shown.append(arg)
    words = [".venv/bin/python", "benchmarks/validate_accuracy.py", *shown]
    line = shlex.join(words)
    for option in ("--reference-set", "--variant"):  # one per line, as a shell continues it
        line = line.replace(f" {option} ", f" \\\n        {option} ")
    return line


def write_doc(
    reference: dict, rows: list[tuple], reference_sets: list[str], argv: list[str]
) -> None:
    """Writes docs/solver-options-measured.md."""
    sys.path.insert(0, str(REPO / "scripts"))
    from doc_tables import commit_hash, generated_by, table, write_page

    from beltcore.config import load_config

    defaults = load_config("paper-layout-3")
    commit = commit_hash(REPO)
    cases = len(reference["levels"])

    def timing(run: dict) -> list[str]:
        if run["wall_s"] is None:
            return ["not kept", "not kept"]
        return [f"{run['wall_s']:.0f}", f"{run['load'][0]:.1f} / {run['load'][1]:.1f}"]

    header = ["run", "settings", "largest level change (dB)", "RMS (dB)", "steps"]
    header += ["contact events", "engine time (s)", "wall (s)", "load at start / end"]
    body = [
        [
            "reference",
            ", ".join([*TIGHT, *reference_sets]),
            "",
            "",
            f"{reference['steps']:,}",
            f"{reference['events']:,}",
            f"{reference['engine_s']:.0f}",
            *timing(reference),
        ]
    ]
    for name, sets, largest, rms, run in rows:
        body.append(
            [
                name,
                sets,
                f"{largest:.2f}",
                f"{rms:.2f}",
                f"{run['steps']:,}",
                f"{run['events']:,}",
                f"{run['engine_s']:.0f}",
                *timing(run),
            ]
        )
    lines = [
        "# Solver options: measured",
        "",
        f"{generated_by('validate_accuracy.py', 'benchmarks')} at commit {commit}, by",
        "",
        "    " + command_line(argv),
        "",
        f"Each run is one `beltcore validate` of the paper's {cases} test cases (2 + 2",
        "revolutions, each case's Table 6 parameter set); a level is the case's total sound",
        "power at the meshing frequency. The reference sets every tolerance ten times tighter",
        "than the defaults; each variant's levels are compared with the reference's, case by",
        "case: the largest change and the RMS over the cases. Steps, contact events and",
        "engine time (the integrator's wall time, summed) are over the",
        f"{reference['runs']} simulations of a run (the cases and the width trend's); wall is",
        "the whole `beltcore validate`. Engine and wall times depend on the machine's load",
        "(the 1-minute load average, on 2 cores, is given at each run's start and end);",
        "steps and events do not. The defaults at this commit:",
        f"`contact.damping_ramp_mm = {defaults.contact.damping_ramp_mm:g}`,",
        "`simulation.velocity_tolerance_mm_per_s = "
        f"{defaults.simulation.velocity_tolerance_mm_per_s:g}`. What the options do and the",
        "decision: [solver-options.md](solver-options.md).",
        "",
        *table(header, body),
        "",
    ]
    write_page(OUT, lines)
    print(f"wrote {OUT}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--variant", action="append", required=True, help="NAME=KEY=VALUE,...")
    parser.add_argument(
        "--reference-set", action="append", default=[], help="also set in the reference"
    )
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--work", type=Path, default=None)
    parser.add_argument("--reuse", action="store_true", help="read runs already in --work")
    parser.add_argument(
        "--write-doc", action="store_true", help="also write docs/solver-options-measured.md"
    )
    args = parser.parse_args()
    work = args.work or Path(tempfile.mkdtemp(prefix="validate-accuracy-"))
    work.mkdir(parents=True, exist_ok=True)
    reference = run_validate(
        work / "reference", [*TIGHT, *args.reference_set], args.jobs, args.reuse
    )
    rows = []
    for spec in args.variant:
        name, _, sets = spec.partition("=")
        run = run_validate(work / name, [s for s in sets.split(",") if s], args.jobs, args.reuse)
        diffs = [run["levels"][c] - reference["levels"][c] for c in reference["levels"]]
        largest = max(abs(d) for d in diffs)
        rms = math.sqrt(sum(d * d for d in diffs) / len(diffs))
        rows.append((name, sets or "(defaults)", largest, rms, run))
    print(
        f"reference: {', '.join([*TIGHT, *args.reference_set])}: {reference['steps']} steps, "
        f"{reference['engine_s']:.0f} s engine"
    )
    print("| variant | settings | largest dB | RMS dB | steps | engine s |")
    print("|---|---|---|---|---|---|")
    for name, sets, largest, rms, run in rows:
        print(
            f"| {name} | {sets} | {largest:.2f} | {rms:.2f} | {run['steps']} "
            f"| {run['engine_s']:.0f} |"
        )
    print(f"(runs kept in {work})")
    if args.write_doc:
        write_doc(reference, rows, args.reference_set, sys.argv[1:])


if __name__ == "__main__":
    main()
