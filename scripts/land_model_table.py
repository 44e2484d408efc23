"""Regenerates docs/land-model-measured.md: the five measured cases of the paper's test
matrix with the paper's chain and with the land-resolved belt at several land resolutions,
their differences between resolutions (the convergence), the residuals against the
measurements and the speed trend.

    .venv/bin/python scripts/land_model_table.py [--segments 2,4,8,16] [--spread-segments 8]
        [--work DIR] [--reuse]

Each configuration is one `beltcore validate` run (2 + 2 revolutions, --jobs 2) into
DIR/<label>; with --reuse a folder that already holds its table6.csv is read, not run
again. About 40 minutes on 2 cores with 16 segments.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import math
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "python"))

from doc_tables import generated_by, table, write_page  # noqa: E402
from drives import static_tensions, two_pulleys  # noqa: E402

OUT = REPO / "docs" / "land-model-measured.md"
CASES = [
    "L2-150N-1500rpm",
    "L2-350N-1500rpm",
    "L3-150N-2000rpm",
    "L3-350N-1000rpm",
    "L3-350N-2000rpm",
]
# The measurement each case is judged against: Table 6 (+-3 dB), or for L2-350N-1500rpm,
# which Table 6 lacks, Table 5's experimental column.
SOURCES = ("Table 6", "Table 5, rows 3, 4, 9, 10")


def run(label: str, settings: list[str], work: Path, reuse: bool) -> Path:
    folder = work / label
    if reuse and (folder / "table6.csv").exists():
        return folder
    command = [
        sys.executable,
        "-m",
        "beltcore.cli",
        "validate",
        "--cases",
        ",".join(CASES),
        "--width-cases",
        "none",
        "--jobs",
        "2",
        "--quiet",
        "-o",
        str(folder),
    ]
    for setting in settings:
        command += ["--set", setting]
    subprocess.run(command, check=True)
    return folder


def levels(folder: Path) -> tuple[dict[str, float], dict[str, float], float]:
    """Simulated dB per case, measured dB per case, and the L3-350N speed doubling."""
    simulated, measured = {}, {}
    with open(folder / "table6.csv", newline="", encoding="utf-8") as f:
        for row in csv.DictReader(f):
            simulated[row["case"]] = float(row["simulated_db"])
            if row["measured_source"].startswith(SOURCES) and row["case"] not in measured:
                measured[row["case"]] = float(row["measured_db"])
    doubling = math.nan
    with open(folder / "trends.csv", newline="", encoding="utf-8") as f:
        for row in csv.DictReader(f):
            if row["trend"] == "speed_doubling" and row["layout"] == "3":
                doubling = float(row["value_db"])
    return simulated, measured, doubling


def static_rows() -> list[list[str]]:
    """Static tension at fixed centres against the layout stage's, 22/48 pulleys."""
    variants = [("paper's chain", 'model = "paper"')] + [
        (f"land, {m} segment{'s' if m > 1 else ''}", f'model = "land"\nland_segments = {m}')
        for m in (1, 2, 4, 8)
    ]
    variants += [
        (
            "land, 8 segments, tooth 1 mm wide",
            'model = "land"\nland_segments = 8\ntooth_width_mm = 1.0',
        ),
        (
            "land, 8 segments, tooth 0.3 mm wide",
            'model = "land"\nland_segments = 8\ntooth_width_mm = 0.3',
        ),
        (
            "land, 2 segments, no bending stiffness",
            'model = "land"\nland_segments = 2\nbending_stiffness_nmm_per_deg = 0.0',
        ),
    ]
    rows = []
    for label, belt in variants:
        cells = []
        for tension in (100.0, 300.0):
            layout, engine = static_tensions(two_pulleys(22, 48, tension, belt=belt))
            cells.append(f"{(engine / layout - 1) * 100:+.2f} %")
        rows.append([label, *cells])
    return rows


def rms(values: list[float]) -> float:
    return math.sqrt(sum(v * v for v in values) / len(values))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--segments", default="2,4,8,16", help="land segments, comma-separated")
    parser.add_argument("--work", default="land-model-runs", help="folder for the runs")
    parser.add_argument("--reuse", action="store_true", help="read runs already in --work")
    parser.add_argument(
        "--spread-segments", type=int, default=8, help="land segments of the spread's runs"
    )
    args = parser.parse_args()
    work = Path(args.work)
    segments = [int(s) for s in args.segments.split(",")]

    configurations = [("paper's chain", run("paper", [], work, args.reuse))]
    for m in segments:
        folder = run(f"land{m}", ['belt.model="land"', f"belt.land_segments={m}"], work, args.reuse)
        configurations.append((f"land, {m} segments", folder))
    results = [(label, *levels(folder)) for label, folder in configurations]
    measured = results[0][2]
    # The run-to-run spread of the paper's chain and of one land resolution, two ways: the
    # integration tolerance 10 % tighter and looser (the trajectory's sensitivity), and the
    # record started a quarter, a half and three quarters of a revolution later (the level's
    # dependence on the drive's phase at the record's start: an ensemble of records), and the
    # belt started a quarter, a half and three quarters of a pitch on (the drive's initial
    # phase: simulation.belt_offset_mm).
    from beltcore.config import load_config

    pitch = load_config("paper-layout-3").belt.pitch_mm  # the paper's belt, every layout
    variations = {
        "integration tolerance +-10 %": [
            ("0.9e-5", "simulation.relative_tolerance=0.9e-5"),
            ("1.1e-5", "simulation.relative_tolerance=1.1e-5"),
        ],
        "record started 0.25-0.75 rev later": [
            (f"settle{settle}", f"simulation.settle_revolutions={settle}")
            for settle in ("2.25", "2.5", "2.75")
        ],
        "belt started 0.25-0.75 pitch on": [
            (f"offset{k / 4}", f"simulation.belt_offset_mm={k * pitch / 4}") for k in (1, 2, 3)
        ],
    }
    spread_rows = []
    spreads: dict[str, dict[str, float]] = {}
    finest = args.spread_segments
    for label, folder_label, settings in (
        ("paper's chain", "paper", []),
        (
            f"land, {finest} segments",
            f"land{finest}",
            ['belt.model="land"', f"belt.land_segments={finest}"],
        ),
    ):
        base = levels(work / folder_label)[0]
        overall = {c: 0.0 for c in CASES}
        for variation, runs in variations.items():
            changes = {c: 0.0 for c in CASES}
            for suffix, setting in runs:
                folder = run(f"{folder_label}_{suffix}", [*settings, setting], work, args.reuse)
                other = levels(folder)[0]
                for c in CASES:
                    changes[c] = max(changes[c], abs(other[c] - base[c]))
                    overall[c] = max(overall[c], changes[c])
            spread_rows.append([label, variation, *(f"{changes[c]:.2f}" for c in CASES)])
        spreads[label] = overall

    lines = [
        "# The land-resolved belt: measured figures",
        "",
        f"{generated_by('land_model_table.py')}; each column is one",
        "`beltcore validate` run of the five measured cases (2 + 2 revolutions, the cases'",
        "Table 6 parameter sets). Total sound power at the meshing frequency, dB re 1e-12 W.",
        "",
        "## Levels",
        "",
    ]
    level_rows = [
        [case, f"{measured[case]:.1f}", *(f"{sim[case]:.1f}" for _, sim, _, _ in results)]
        for case in CASES
    ]
    level_rows.append(
        ["L3-350N speed doubling (measured +8.2)", "", *(f"{d:+.1f}" for *_, d in results)]
    )
    lines += table(["case", "measured", *(label for label, *_ in results)], level_rows)
    residual_rows = []
    for label, sim, _, _ in results:
        residuals = [sim[c] - measured[c] for c in CASES]
        mean = sum(residuals) / len(residuals)
        cells = [f"{r:+.1f}" for r in residuals]
        residual_rows.append([label, *cells, f"{mean:+.1f}", f"{rms(residuals):.1f}"])
    convergence_rows = []
    for (a, sim_a, _, _), (b, sim_b, _, _) in itertools.pairwise(results[1:]):
        changes = [sim_b[c] - sim_a[c] for c in CASES]
        largest = max(changes, key=abs)
        # Cases moved by more than the spread of the resolution doubled from (where known).
        spread = spreads.get(a)
        beyond = (
            str(sum(abs(d) > spread[c] for d, c in zip(changes, CASES, strict=True)))
            if spread
            else ""
        )
        convergence_rows.append(
            [
                a,
                b,
                *(f"{d:+.1f}" for d in changes),
                f"{rms(changes):.2f}",
                f"{largest:+.1f}",
                beyond,
            ]
        )
    lines += [
        "",
        "## Residuals against the measurements (simulated - measured, dB)",
        "",
        *table(["configuration", *CASES, "mean", "RMS"], residual_rows),
        "",
        "## Convergence: doubling the land's resolution (dB)",
        "",
        *table(
            ["from", "to", *CASES, "RMS", "largest", "cases beyond their spread"],
            convergence_rows,
        ),
    ]
    lines += [
        "",
        "## Run-to-run spread (dB)",
        "",
        "The largest change of each level with the integration's relative tolerance 10 %",
        "tighter or looser (1e-5 by default: the trajectory's sensitivity), and with the",
        "record started a quarter, a half or three quarters of a crank revolution later",
        "(settling 2.25, 2.5, 2.75 revolutions instead of 2: an ensemble of records over",
        "the drive's phase), and with the belt started a quarter, a half or three quarters",
        "of a pitch on (`simulation.belt_offset_mm`: the drive's initial phase, as",
        "`beltcore validate --phases 4` runs it). The largest of the three is the spread the",
        "convergence above is judged against.",
        "",
        *table(["configuration", "varied", *CASES], spread_rows),
        "",
        "## Static tension at fixed centres against the layout stage",
        "",
        "Two pulleys, 22/48, 132 teeth, the centres placed by the layout stage for the tension",
        "(its bending length the hinge chain's for the paper's chain, a homogeneous beam's of",
        "EI = k_h p for the land-resolved belt); the engine's static",
        "tension after its run-in, against it:",
        "",
        *table(["belt", "100 N", "300 N"], static_rows()),
        "",
    ]
    write_page(OUT, lines)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
