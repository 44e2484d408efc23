"""Regenerates docs/tension-measured.md: the engine's static tension at fixed centres against
the layout stage's, and the running tensions of a loaded and a fast drive.

    .venv/bin/python scripts/tension_table.py        # about 4 minutes on 2 cores

The drives are those of tests/python/test_tension.py (tests/python/drives.py builds them).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "python"))

from doc_tables import generated_by, write_page  # noqa: E402
from drives import builtin_fixed, static_tensions_over_phase, two_pulleys  # noqa: E402

import beltcore  # noqa: E402

OUT = REPO / "docs" / "tension-measured.md"


def percent(a: float, b: float) -> str:
    return f"{(a / b - 1) * 100:+.2f} %"


PHASES = 16


def static_row(label: str, tension: float, config) -> str:
    layout, engines = static_tensions_over_phase(config, PHASES)
    mean = float(np.mean(engines))
    return (
        f"| {label} | {tension:.0f} | {layout:.2f} | {engines[0]:.2f} | "
        f"{percent(engines[0], layout)} | {percent(mean, layout)} | "
        f"{percent(min(engines), layout)} .. {percent(max(engines), layout)} |"
    )


def static_rows() -> list[str]:
    rows = []
    for z1, z2 in [(22, 48), (48, 48), (22, 22)]:
        for tension in (100.0, 300.0):
            rows.append(static_row(f"132 teeth, {z1}/{z2}", tension, two_pulleys(z1, z2, tension)))
    for name in ("paper-layout-1", "paper-layout-2", "paper-layout-3"):
        for tension in (150.0, 350.0):
            rows.append(static_row(name, tension, builtin_fixed(name, tension)))
    return rows


def running(config) -> tuple[float, list[float], list[float]]:
    layout = beltcore.check_layout(config)
    result = beltcore.simulate(config)
    spans = beltcore.summarize(result, layout)["spans"]
    return (
        result.static_tension_n,
        [s["tension_mean_n"] for s in spans],
        [s["tension_p2p_n"] for s in spans],
    )


def loaded_rows() -> list[str]:
    rows = []
    radius = 48 * 9.525e-3 / (2 * math.pi)
    for friction in (0.3, 0.0):
        contact = f"friction_coefficient = {friction}"
        config = two_pulleys(22, 48, 300.0, rpm=300.0, torque=10.0, contact=contact, revs=(2, 2))
        static, (slack, tight), _ = running(config)
        rows.append(
            f"| {friction} | {static:.2f} | {tight:.1f} | {slack:.1f} | "
            f"{tight - slack:.1f} ({percent(tight - slack, 10.0 / radius)}) | "
            f"{percent(0.5 * (tight + slack), static)} |"
        )
    return rows


def speed_rows() -> list[str]:
    rows = []
    for rpm in (500.0, 1000.0, 2000.0):
        for belt, label in (
            ("", "paper (0.05 N mm s/deg)"),
            ("bending_damping_nmms_per_deg = 0", "none"),
        ):
            if rpm == 500.0 and label == "none":
                continue
            config = two_pulleys(22, 48, 100.0, rpm=rpm, belt=belt, revs=(4, 2))
            static, spans, p2p = running(config)
            rows.append(
                f"| {rpm:.0f} | {label} | {static:.2f} | {np.mean(spans):.1f} | "
                f"{percent(float(np.mean(spans)), static)} | {max(p2p):.1f} |"
            )
    return rows


def main() -> None:
    lines = [
        "# Tension at fixed centres: measured",
        "",
        f"{generated_by('tension_table.py')}; the derivations are in [tension.md](tension.md).",
        "",
        "## Static tension: the engine's against the layout stage's",
        "",
        "Centres placed by the layout stage for the tension given (two-pulley drives), or "
        "where its adjuster put the adjusted pulley (built-in layouts), then fixed; the "
        "paper's belt (hinge stiffness 17.3 N mm/deg). The engine at belt offset 0, and "
        f"over {PHASES} offsets evenly over a pitch (`simulation.belt_offset_mm`: the "
        "belt's phase on the pulleys, on which the hinge chain's departures depend): their "
        "mean and range. The layout stage takes the phase's mean.",
        "",
        "| drive | tension placed for, N | layout stage, N | engine at offset 0, N | "
        "offset 0 - layout | phase mean - layout | phase range - layout |",
        "|---|---|---|---|---|---|---|",
        *static_rows(),
        "",
        "## A loaded drive: 22/48 at 300 r/min, 10 N m on the cam, centres fixed for 300 N",
        "",
        "| friction | static, N | tight, N | slack, N | tight - slack, N (vs M/R) "
        "| mean vs static |",
        "|---|---|---|---|---|---|",
        *loaded_rows(),
        "",
        "## A fast drive: 22/48, centres fixed for 100 N, unloaded",
        "",
        "| r/min | hinge damping | static, N | running mean, N | running vs static "
        "| largest peak-to-peak, N |",
        "|---|---|---|---|---|---|",
        *speed_rows(),
        "",
    ]
    write_page(OUT, lines)
    print(OUT.read_text(encoding="utf-8"))


if __name__ == "__main__":
    main()
