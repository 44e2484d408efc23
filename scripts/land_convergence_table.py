"""Regenerates docs/land-convergence-measured.md: the land-resolved belt's default land
resolution against twice it over all 18 cases of the paper's test matrix, each change
judged against the case's run-to-run spread over the drive's initial phase.

    .venv/bin/python scripts/land_convergence_table.py [--phases 2] [--work DIR] [--reuse]

One `beltcore validate` run (2 + 2 revolutions, --jobs 2, the cases' parameter sets) with
the doubled resolution and the default one beside it (`--beside`), into DIR/validate;
with --reuse a folder that already holds its table6.csv is read, not run again. About 30
minutes on 2 cores with 2 phases.
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from pathlib import Path

from doc_tables import measured_page, run_validate, table, write_page

from beltcore.config import BeltConfig

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "docs" / "land-convergence-measured.md"
DEFAULT = BeltConfig.model_fields["land_segments"].default


def run(folder: Path, phases: int, reuse: bool) -> bool:
    """The validate run into `folder`; True when an earlier one was reused."""
    if reuse and (folder / "table6.csv").exists():
        return True
    arguments = ["--phases", str(phases), "--width-cases", "none"]
    arguments += ["--set", 'belt.model="land"', "--set", f"belt.land_segments={2 * DEFAULT}"]
    arguments += ["--beside", 'belt.model="land"', "--beside", f"belt.land_segments={DEFAULT}"]
    run_validate(folder, arguments)
    return False


def case_levels(folder: Path) -> list[dict[str, float]]:
    """Per case (the matrix's order): both resolutions' levels and phase spreads, dB."""
    seen: dict[str, dict[str, float]] = {}
    with open(folder / "table6.csv", newline="", encoding="utf-8") as f:
        for row in csv.DictReader(f):
            if row["case"] in seen:
                continue
            seen[row["case"]] = {
                "case": row["case"],
                "fine_db": float(row["simulated_db"]),
                "fine_spread_db": float(row["phase_spread_db"]),
                "default_db": float(row["beside_db"]),
                "default_spread_db": float(row["beside_phase_spread_db"]),
            }
    return list(seen.values())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--phases", type=int, default=2, help="belt offsets per case")
    parser.add_argument("--work", type=Path, default=Path("land-convergence-runs"))
    parser.add_argument("--reuse", action="store_true", help="read the run kept in --work")
    args = parser.parse_args()
    start = time.perf_counter()
    reused = run(args.work / "validate", args.phases, args.reuse)
    cases = case_levels(args.work / "validate")
    rows, changes, beyond = [], [], 0
    for c in cases:
        change = c["fine_db"] - c["default_db"]
        spread = max(c["fine_spread_db"], c["default_spread_db"])
        changes.append(change)
        outside = abs(change) > spread
        beyond += outside
        rows.append(
            [
                c["case"],
                f"{c['default_db']:.2f}",
                f"{c['fine_db']:.2f}",
                f"{change:+.2f}",
                f"{c['default_spread_db']:.2f}",
                f"{c['fine_spread_db']:.2f}",
                "beyond" if outside else "within",
            ]
        )
    rms = math.sqrt(sum(d * d for d in changes) / len(changes))
    largest = max(changes, key=abs)
    lines = measured_page(
        "The land-resolved belt's resolution over the 18 cases: measured",
        "land_convergence_table.py",
        REPO,
        start,
        reused,
        f"one `beltcore validate --phases {args.phases}` run of the 18 cases (2 + 2 "
        f"revolutions, each case's parameter set) with `belt.land_segments = {2 * DEFAULT}` "
        f"and the default {DEFAULT} beside it; what the land resolution is: "
        "[land-model.md](land-model.md)",
    )
    lines += [
        "Total sound power at the meshing frequency, dB re 1e-12 W, at belt offset 0. The",
        f"spread of each resolution is the range of its levels over the {args.phases} belt",
        "offsets evenly over a pitch (the drive's initial phase); a change is judged against",
        "the larger of the two spreads.",
        "",
        f"Doubling the resolution from {DEFAULT} to {2 * DEFAULT} segments per land: RMS "
        f"change **{rms:.2f} dB**, largest {largest:+.2f} dB; {beyond} of {len(cases)} "
        "cases moved by more than their spread.",
        "",
        *table(
            [
                "case",
                f"{DEFAULT} segments dB",
                f"{2 * DEFAULT} segments dB",
                "change dB",
                f"spread, {DEFAULT} dB",
                f"spread, {2 * DEFAULT} dB",
                "change against the spread",
            ],
            rows,
        ),
        "",
    ]
    write_page(OUT, lines)
    print(f"wrote {OUT.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
