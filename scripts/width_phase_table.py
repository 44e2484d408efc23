"""Regenerates docs/width-phase-measured.md: what the phase of the span velocity across the
belt's width does to the five measured cases' sound power (docs/acoustics.md, "The phase
across the width"). Each case runs once per belt model (the paper's chain and the
land-resolved belt, 2 + 2 revolutions, the case's Table 6 parameters) and is radiated
again from the same result: at the tooth skews of a misaligned pulley, and at the width
phase (found by bisection) at which its level would meet the measurement, with the skew
that phase takes.

    .venv/bin/python scripts/width_phase_table.py [--work DIR] [--reuse]

About 5 minutes on 2 cores. With --work the rows are kept in DIR (and read back with
--reuse).
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np
from doc_tables import MEASURED_CASES, cached_rows, measured_page, table, write_page

from beltcore import pipeline
from beltcore.belt_radiation import level_db, prepare_radiation, radiate
from beltcore.validation import case_config, load_paper_data

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "docs" / "width-phase-measured.md"
CASES = MEASURED_CASES
MODELS = {"paper's chain": "paper", "land-resolved belt": "land"}
SKEWS_DEG = (0.25, 0.5, 1.0)
BISECTIONS = 30  # halvings of [0, 360] deg: 3e-7 deg


def measured_db(data, case) -> float:
    """The measurement validate judges the case against: Table 6's, else Table 5's."""
    rows = data.measurements_for(case)
    table6 = [m for m in rows if m.source.startswith("Table 6")]
    return (table6 or rows)[0].sound_power_db


def case_rows(name: str, model: str) -> dict:
    """One case with one belt model: its level in phase, at each skew, and the width phase
    (and skew) that would meet the measurement, or the lowest level over [0, 360] deg."""
    data = load_paper_data()
    case = data.case(name)
    config = case_config(case, data.default_parameters(case), overrides={"belt.model": model})
    run = pipeline.run(config, source=name)
    result = run.result
    prepared = prepare_radiation(result)
    options = prepared.options
    frequency = float(result.analysis_frequencies_hz[0])
    positions = [s.position_m for s in result.spans]
    amplitudes = [s.velocity_amplitude_m_per_s[:1] for s in result.spans]

    def level(phase_rad: float) -> float:
        power = radiate(
            prepared.mesh,
            [frequency],
            positions,
            amplitudes,
            width_phase_rad=phase_rad,
            plane_gap_m=options.plane_gap_m,
            prepared=prepared,
        )["total_power_w"]
        return float(level_db(power)[0])

    width = options.geometry.width_m
    pitch = result.spec["belt"]["pitch_m"]

    def skew_of(phase_rad: float) -> float:
        # phase at the meshing frequency = 2 pi W tan(skew) / pitch
        return math.degrees(math.atan(phase_rad * pitch / (2 * math.pi * width)))

    in_phase = level(0.0)
    target = measured_db(data, case)
    row = {
        "case": name,
        "model": model,
        "measured_db": target,
        "in_phase_db": in_phase,
        "pipeline_db": float(run.summary["acoustics"]["total_sound_power_db"][0]),
        "skews": {
            f"{s:g}": level(2 * math.pi * width * math.tan(math.radians(s)) / pitch)
            for s in SKEWS_DEG
        },
    }
    phases = np.radians(np.linspace(0.0, 360.0, 73))
    grid = [level(p) for p in phases]
    lowest = int(np.argmin(grid))
    row["lowest_db"], row["lowest_phase_deg"] = grid[lowest], math.degrees(phases[lowest])
    if in_phase <= target or grid[lowest] > target:
        row["phase_deg"] = row["skew_deg"] = None
        return row
    # the first crossing of the target on the grid, then bisection within it
    above = max(i for i in range(lowest + 1) if grid[i] > target)
    lo, hi = phases[above], phases[above + 1]
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if level(mid) > target else (lo, mid)
    row["phase_deg"] = math.degrees(0.5 * (lo + hi))
    row["skew_deg"] = skew_of(0.5 * (lo + hi))
    return row


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--work", type=Path, help="folder to keep the rows in")
    parser.add_argument("--reuse", action="store_true", help="read the rows kept in --work")
    args = parser.parse_args()
    start = time.perf_counter()
    if args.work is not None:
        args.work.mkdir(parents=True, exist_ok=True)
    rows = cached_rows(
        args.work,
        args.reuse,
        "width_phase",
        lambda: [case_rows(name, model) for model in MODELS.values() for name in CASES],
    )
    lines = measured_page(
        "The phase across the width: measured",
        "width_phase_table.py",
        REPO,
        start,
        args.reuse and args.work is not None,
        "the derivation and what the figures mean are in "
        "[acoustics.md](acoustics.md#the-phase-across-the-width)",
    )
    skew_columns = [f"skew {s:g} deg, dB" for s in SKEWS_DEG]
    for label, model in MODELS.items():
        body = []
        for r in (r for r in rows if r["model"] == model):
            needed = (
                f"{r['phase_deg']:.0f} deg (skew {r['skew_deg']:.1f} deg)"
                if r["phase_deg"] is not None
                else (
                    "none: in phase already at or below"
                    if r["in_phase_db"] <= r["measured_db"]
                    else f"none: lowest {r['lowest_db']:.1f} dB at {r['lowest_phase_deg']:.0f} deg"
                )
            )
            body.append(
                [
                    r["case"],
                    f"{r['measured_db']:.1f}",
                    f"{r['in_phase_db']:.2f}",
                    *(f"{r['skews'][f'{s:g}'] - r['in_phase_db']:+.3f}" for s in SKEWS_DEG),
                    needed,
                ]
            )
        lines += [
            f"## {label.capitalize()}",
            "",
            "In phase: the level with the width in phase (the default), as `beltcore "
            "validate` gives it for one run. The skew columns: the change of level at "
            "that tooth skew (`acoustics.tooth_skew_deg`). Last column: the width phase at "
            "the meshing frequency at which the level would meet the measurement, and the "
            "tooth skew that gives it.",
            "",
            *table(
                [
                    "case",
                    "measured dB",
                    "in phase dB",
                    *skew_columns,
                    "phase to meet the measurement",
                ],
                body,
            ),
            "",
        ]
    write_page(OUT, lines)
    print(f"wrote {OUT.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
