"""Regenerates docs/land-convergence-measured.md: the land-resolved belt's land resolution
doubled, and doubled again, over all 18 cases of the paper's test matrix, each change
judged against the case's run-to-run spread over the drive's initial phase.

    .venv/bin/python scripts/land_convergence_table.py [--from 8] [--doublings 2]
        [--phases 2] [--work DIR] [--reuse]

One `beltcore validate` run per doubling (2 + 2 revolutions, --jobs 2, the cases'
parameter sets) with the finer resolution and the coarser one beside it (`--beside`),
into DIR/validate-M-2M; with --reuse a folder that already holds its table6.csv is read,
not run again. A doubling's coarser resolution is the previous one's finer: those cases
come from the previous run's cache.
"""

from __future__ import annotations

import argparse
import csv
import math
import shutil
import time
from pathlib import Path

from doc_tables import measured_page, run_validate, table, write_page

from beltcore.config import BeltConfig

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "docs" / "land-convergence-measured.md"
DEFAULT = BeltConfig.model_fields["land_segments"].default


def run(folder: Path, coarse: int, phases: int, reuse: bool, before: Path | None) -> bool:
    """The validate run of `coarse` against twice it into `folder`; True when reused.
    `before`, the previous doubling's folder: its finer resolution is this one's coarser,
    so its case cache is copied in and those cases are read, not run again."""
    if reuse and (folder / "table6.csv").exists():
        return True
    if before is not None and (before / "cache").is_dir():
        shutil.copytree(before / "cache", folder / "cache", dirs_exist_ok=True)
    arguments = ["--phases", str(phases), "--width-cases", "none"]
    arguments += ["--set", 'belt.model="land"', "--set", f"belt.land_segments={2 * coarse}"]
    arguments += ["--beside", 'belt.model="land"', "--beside", f"belt.land_segments={coarse}"]
    run_validate(folder, arguments)
    return False


def case_levels(folder: Path) -> dict[str, dict[str, float]]:
    """Per case (the matrix's order): both resolutions' levels and phase spreads, dB."""
    seen: dict[str, dict[str, float]] = {}
    with open(folder / "table6.csv", newline="", encoding="utf-8") as f:
        for row in csv.DictReader(f):
            if row["case"] in seen:
                continue
            seen[row["case"]] = {
                "fine_db": float(row["simulated_db"]),
                "fine_spread_db": float(row["phase_spread_db"]),
                "coarse_db": float(row["beside_db"]),
                "coarse_spread_db": float(row["beside_phase_spread_db"]),
            }
    return seen


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument(
        "--from", dest="first", type=int, default=DEFAULT, help="the coarsest land segments"
    )
    parser.add_argument("--doublings", type=int, default=2, help="how many times to double it")
    parser.add_argument("--phases", type=int, default=2, help="belt offsets per case")
    parser.add_argument("--work", type=Path, default=Path("land-convergence-runs"))
    parser.add_argument("--reuse", action="store_true", help="read the runs kept in --work")
    args = parser.parse_args()
    start = time.perf_counter()
    resolutions = [args.first * 2**i for i in range(args.doublings + 1)]
    runs, reused, before = [], True, None
    for coarse in resolutions[:-1]:
        folder = args.work / f"validate-{coarse}-{2 * coarse}"
        reused &= run(folder, coarse, args.phases, args.reuse, before)
        runs.append(case_levels(folder))
        before = folder
    cases = list(runs[0])
    # Each resolution's level and spread, from the run where it is the finer one (or, for
    # the coarsest, the beside column of the first run).
    level = {(resolutions[0], c): runs[0][c]["coarse_db"] for c in cases}
    spread = {(resolutions[0], c): runs[0][c]["coarse_spread_db"] for c in cases}
    for m, levels in zip(resolutions[1:], runs, strict=True):
        for c in cases:
            level[m, c] = levels[c]["fine_db"]
            spread[m, c] = levels[c]["fine_spread_db"]
    summary, rows = [], {c: [c] for c in cases}
    for m in resolutions:
        for c in cases:
            rows[c].append(f"{level[m, c]:.2f} ({spread[m, c]:.2f})")
    for coarse, levels in zip(resolutions[:-1], runs, strict=True):
        changes, beyond = [], 0
        for c in cases:
            # The same resolution's level in two runs is one computation (the runs share the
            # cache key); a difference would mean the runs are not comparable.
            if not math.isclose(levels[c]["coarse_db"], level[coarse, c], abs_tol=0.005):
                raise SystemExit(f"{c}: {coarse} segments gave two levels in two runs")
            change = levels[c]["fine_db"] - levels[c]["coarse_db"]
            judge = max(levels[c]["fine_spread_db"], levels[c]["coarse_spread_db"])
            beyond += abs(change) > judge
            changes.append(change)
            rows[c].append(f"{change:+.2f} {'beyond' if abs(change) > judge else 'within'}")
        rms = math.sqrt(sum(d * d for d in changes) / len(changes))
        summary.append(
            [
                f"{coarse} -> {2 * coarse}",
                f"**{rms:.2f}**",
                f"{max(changes, key=abs):+.2f}",
                f"{beyond} of {len(cases)}",
                "passes" if rms < 0.5 and beyond == 0 else "fails",
            ]
        )
    lines = measured_page(
        "The land-resolved belt's resolution over the 18 cases: measured",
        "land_convergence_table.py",
        REPO,
        start,
        reused,
        f"one `beltcore validate --phases {args.phases}` run of the 18 cases (2 + 2 "
        "revolutions, each case's parameter set) per doubling of `belt.land_segments`, "
        "with the finer resolution and the coarser one beside it; the default resolution "
        f"is {DEFAULT}; what the land resolution is: [land-model.md](land-model.md)",
    )
    lines += [
        "Total sound power at the meshing frequency, dB re 1e-12 W, at belt offset 0. The",
        f"spread of each resolution is the range of its levels over the {args.phases} belt",
        "offsets evenly over a pitch (the drive's initial phase); a change is judged against",
        "the larger of its two resolutions' spreads. The test a resolution must pass (the",
        "project's issue on a belt that bends like a belt): doubling it moves the 18 levels",
        "by less than 0.5 dB RMS, and no case by more than its spread.",
        "",
        *table(
            ["doubling", "RMS change dB", "largest dB", "cases beyond their spread", "test"],
            summary,
        ),
        "",
        *table(
            [
                "case",
                *(f"{m} segments dB (spread)" for m in resolutions),
                *(f"{m} -> {2 * m} dB" for m in resolutions[:-1]),
            ],
            list(rows.values()),
        ),
        "",
    ]
    write_page(OUT, lines)
    print(f"wrote {OUT.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
