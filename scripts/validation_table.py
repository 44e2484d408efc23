"""Regenerates docs/validation-measured.md: `beltcore validate` over the paper's 18 cases
with each case's spread over the drive's initial phase, the bias against the measurements,
and the trends beside the measured ones.

    .venv/bin/python scripts/validation_table.py [--phases 4] [--work DIR] [--reuse]

It runs `beltcore validate --jobs 2 --phases N -o DIR` (about 3 minutes on 2 cores with 4
phases; `--reuse` reads DIR's tables if they are there) and writes the page with the
run's wall time. The default belt model is the one validated; docs/land-model-measured.md
has the land-resolved belt's five measured cases.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "scripts"))

from doc_tables import generated_by, read_csv, run_validate, table, write_page  # noqa: E402

OUT = REPO / "docs" / "validation-measured.md"


def num(text: str, digits: int = 1, sign: bool = False) -> str:
    if text == "":
        return "-"
    return f"{float(text):+.{digits}f}" if sign else f"{float(text):.{digits}f}"


def case_rows(rows: list[dict[str, str]]) -> list[list[str]]:
    out = []
    for r in rows:
        spread = (
            f"{num(r['phase_min_db'])} .. {num(r['phase_max_db'])} ({num(r['phase_spread_db'], 2)})"
            if r["phase_spread_db"]
            else "-"
        )
        measured = "-"
        if r["measured_db"]:
            measured = num(r["measured_db"])
            if r["uncertainty_db"]:
                measured += f" +-{num(r['uncertainty_db'])}"
            measured += f" ({r['measured_source']})"
        out.append(
            [
                r["case"],
                r["parameter_set"],
                num(r["simulated_db"]),
                spread,
                measured,
                num(r["difference_db"], sign=True),
                r["verdict"] or "-",
                num(r["paper_simulated_db"]),
            ]
        )
    return out


def summary_rows(rows: list[dict[str, str]]) -> list[list[str]]:
    return [
        [
            r["model"],
            r["measurements"],
            r["count"],
            num(r["mean_bias_db"], sign=True),
            num(r["rms_error_db"]),
            f"{num(r['min_difference_db'], sign=True)} .. {num(r['max_difference_db'], sign=True)}",
        ]
        for r in rows
    ]


def trend_rows(rows: list[dict[str, str]], kinds: tuple[str, ...]) -> list[list[str]]:
    out = []
    for r in rows:
        if r["trend"] not in kinds:
            continue
        where = ", ".join(
            part
            for part in (
                f"layout {r['layout']}" if r["layout"] else "",
                f"{float(r['preload_n']):.0f} N" if r["preload_n"] else "",
                f"{float(r['crank_speed_rpm']):.0f} r/min" if r["crank_speed_rpm"] else "",
            )
            if part
        )
        value = num(r["value_db"], 2, sign=True) if r["value_db"] else r["detail"]
        out.append([r["trend"], where or "all cases", value, r["paper"]])
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--phases", type=int, default=4, help="belt offsets per case")
    parser.add_argument("--work", type=Path, default=REPO / "build" / "validation-table")
    parser.add_argument("--reuse", action="store_true", help="read --work's tables if present")
    args = parser.parse_args()
    wall = None
    if not (args.reuse and (args.work / "table6.csv").exists()):
        start = time.perf_counter()
        run_validate(args.work, ["--phases", str(args.phases)])
        wall = time.perf_counter() - start
        (args.work / "wall_s.txt").write_text(f"{wall:.1f}\n", encoding="utf-8")
    elif (args.work / "wall_s.txt").exists():
        wall = float((args.work / "wall_s.txt").read_text(encoding="utf-8"))
    table6, summary, trends = (read_csv(args.work, n) for n in ("table6", "summary", "trends"))
    ran = (
        f"The run took {wall:.0f} s wall (`--jobs 2`)."
        if wall is not None
        else "Read from an earlier run's tables, its wall time not kept (`--reuse`)."
    )
    lines = [
        "# Validation against the paper: measured",
        "",
        f"{generated_by('validation_table.py')}, by `beltcore validate --jobs 2 --phases "
        f"{args.phases}` (the default belt model, each case's Table 6 parameter set, 2 + 2 "
        f"revolutions). {ran} What the columns mean: [validation.md](validation.md).",
        "",
        "## The cases",
        "",
        f"Total sound power at the meshing frequency, dB re 1e-12 W, at belt offset 0; its "
        f"range over {args.phases} belt offsets evenly over a pitch (the drive's initial "
        "phase) with their span, the case's run-to-run spread; every measured value with its "
        "uncertainty and source; the difference; the verdict, which judges it against the "
        "uncertainty plus the spread; the paper's own simulated level.",
        "",
        *table(
            [
                "case",
                "parameter set",
                "dB",
                "over the phase (spread)",
                "measured dB",
                "difference",
                "verdict",
                "paper's model dB",
            ],
            case_rows(table6),
        ),
        "",
        "## Bias against the measurements",
        "",
        *table(
            ["model", "measurements", "count", "mean bias dB", "RMS dB", "range dB"],
            summary_rows(summary),
        ),
        "",
        "## Trends beside the measured ones",
        "",
        "dB per doubling of the crank speed (least squares on log2 of the speed), the "
        "preload's effect (350 N less 150 N), the rank correlations of level with a span "
        "mode's nearness to the meshing frequency, and the belt 10 mm wider.",
        "",
        *table(
            ["trend", "where", "value (dB, or as stated)", "the paper"],
            trend_rows(
                trends,
                (
                    "speed_doubling",
                    "preload_effect",
                    "resonance_rank_correlation",
                    "running_resonance_rank_correlation",
                    "width_10mm_strip",
                    "width_10mm_section",
                ),
            ),
        ),
        "",
    ]
    write_page(OUT, lines)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
