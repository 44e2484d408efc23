"""Regenerates docs/damping-law-measured.md: the paper's 18 cases with the paper's viscous
bending damping and with a bending loss factor of 0.1 and 0.3 in its place
(`belt.bending_loss_factor`, docs/model.md "The bending damping"), for the paper's chain
and the land-resolved belt: each case's level, the bias against the measurements, and the
speed and preload trends beside the measured ones.

    .venv/bin/python scripts/damping_law_table.py [--work DIR] [--reuse]

Each configuration is one `beltcore validate` run (2 + 2 revolutions, one belt phase,
--jobs 2) into DIR/<label>; with --reuse a folder that already holds its tables is read,
not run again. About 25 minutes on 2 cores (the land-resolved belt's three runs).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "scripts"))

from doc_tables import measured_page, read_csv, run_validate, table, write_page  # noqa: E402

OUT = REPO / "docs" / "damping-law-measured.md"
LAND = 'belt.model="land"'
# (label, work folder, validate settings)
CONFIGURATIONS = [
    ("paper's chain, paper's damping", "val18_default", []),
    *(
        (
            f"paper's chain, loss factor {eta}",
            f"val18_paper_{eta}",
            [f"belt.bending_loss_factor={eta}", "belt.bending_damping_nmms_per_deg=0"],
        )
        for eta in ("0.1", "0.3")
    ),
    ("land-resolved, paper's damping", "val18_land_default", [LAND]),
    *(
        (
            f"land-resolved, loss factor {eta}",
            f"val18_land_{eta}",
            [LAND, f"belt.bending_loss_factor={eta}", "belt.bending_damping_nmms_per_deg=0"],
        )
        for eta in ("0.1", "0.3")
    ),
]


def run(folder: Path, settings: list[str], reuse: bool) -> bool:
    """Runs the configuration unless `reuse` finds its tables; whether it ran."""
    if reuse and all((folder / f"{n}.csv").exists() for n in ("table6", "trends", "summary")):
        return False
    arguments = []
    for setting in settings:
        arguments += ["--set", setting]
    run_validate(folder, arguments)
    return True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--work", type=Path, default=REPO / "build" / "damping-law-table")
    parser.add_argument("--reuse", action="store_true", help="read --work's tables if present")
    args = parser.parse_args()
    start = time.perf_counter()
    ran = [run(args.work / folder, settings, args.reuse) for _, folder, settings in CONFIGURATIONS]
    labels = [label for label, _, _ in CONFIGURATIONS]
    levels, measured, trends, bias = [], {}, [], []
    for _, folder, _ in CONFIGURATIONS:
        level = {}
        for row in read_csv(args.work / folder, "table6"):
            level.setdefault(row["case"], float(row["simulated_db"]))
            if row["uncertainty_db"]:  # Table 6's measurement (+-3 dB)
                measured.setdefault(row["case"], float(row["measured_db"]))
        levels.append(level)
        trends.append(
            {
                (r["trend"], r["layout"], r["preload_n"], r["crank_speed_rpm"]): r
                for r in read_csv(args.work / folder, "trends")
            }
        )
        bias.append(
            next(
                r
                for r in read_csv(args.work / folder, "summary")
                if r["model"] == "beltcore" and r["measurements"].startswith("Table 6")
            )
        )

    case_rows = [
        [
            case,
            f"{measured[case]:.1f}" if case in measured else "",
            *(f"{lv[case]:.1f}" for lv in levels),
        ]
        for case in sorted(levels[0])
    ]
    bias_rows = [
        [label, b["count"], f"{float(b['mean_bias_db']):+.1f}", f"{float(b['rms_error_db']):.1f}"]
        for label, b in zip(labels, bias, strict=True)
    ]
    trend_rows = []
    for key in sorted(trends[0]):
        kind = key[0]
        if kind not in ("speed_doubling", "preload_effect"):
            continue
        where = f"layout {key[1]}, " + (
            f"{float(key[2]):.0f} N" if kind == "speed_doubling" else f"{float(key[3]):.0f} r/min"
        )
        what = "speed doubling" if kind == "speed_doubling" else "preload 150 -> 350 N"
        trend_rows.append(
            [
                what,
                where,
                trends[0][key]["paper"],
                *(f"{float(t[key]['value_db']):+.1f}" for t in trends),
            ]
        )

    reused = not all(ran)
    lines = [
        *measured_page(
            "The bending damping law: measured",
            "damping_law_table.py",
            REPO,
            start,
            reused,
            "each column is one `beltcore validate` run of the 18 cases (2 + 2 revolutions, "
            "one belt phase, each case's Table 6 parameter set) with the paper's viscous "
            "bending damping or, in its place, a bending loss factor (`belt.bending_loss_factor`, "
            "[model.md](model.md), 'The bending damping'); a filled rubber's loss factor is "
            "near 0.1-0.3, and none is sourced for the paper's belt, so the default stays the "
            "paper's damping",
        ),
        "## Levels (dB re 1e-12 W at the meshing frequency)",
        "",
        *table(["case", "measured (Table 6)", *labels], case_rows),
        "",
        "## Bias against Table 6's measurements (+-3 dB)",
        "",
        *table(["configuration", "cases", "mean bias, dB", "RMS, dB"], bias_rows),
        "",
        "## Trends (dB; least squares over the three speeds per doubling)",
        "",
        *table(["trend", "where", "measured", *labels], trend_rows),
        "",
    ]
    write_page(OUT, lines)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
