"""Regenerates docs/tension-measured.md: the engine's static tension at fixed centres against
the layout stage's (a string belt, the paper's chain, the land-resolved belt), the hinge
chain's departure against the elastica's, and the running tensions of a loaded and a fast
drive.

    .venv/bin/python scripts/tension_table.py [--work DIR] [--reuse]   # 1-2 minutes on 2 cores

The drives are those of tests/python/test_tension.py (tests/python/drives.py builds them).
With --work each section's rows are kept in DIR as JSON; --reuse takes them from there
(delete a section's file to measure it again).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "python"))

from doc_tables import cached_rows, measured_page, table, write_page  # noqa: E402
from drives import (  # noqa: E402
    builtin_fixed,
    static_tensions,
    static_tensions_over_phase,
    two_pulleys,
)
from test_tension import STIFF_STRING, hinge_chain_departures  # noqa: E402
from wrap_closed_form import loaded_mean_rise, wrap_constants  # noqa: E402

import beltcore  # noqa: E402

OUT = REPO / "docs" / "tension-measured.md"
PITCH = 9.525e-3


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


def land_rows() -> list[str]:
    """The land-resolved belt at fixed centres: as it is, on rigid seats (1e9 N/m, where
    its lands arch between the teeth, land-model.md), and without bending stiffness."""
    land = 'model = "land"'
    rigid = "radial_stiffness_n_per_m = 1e9\nback_stiffness_n_per_m = 1e9"
    variants = [
        ("", land, ""),
        (", seats of 1e9 N/m", land, rigid),
        (", no bending stiffness", land + "\nbending_stiffness_nmm_per_deg = 0.0", ""),
        (
            ", no bending stiffness, seats of 1e9 N/m",
            land + "\nbending_stiffness_nmm_per_deg = 0.0",
            rigid,
        ),
    ]
    return [
        static_row(
            f"132 teeth, 22/48, land-resolved{label}",
            tension,
            two_pulleys(22, 48, tension, belt=belt, contact=contact),
        )
        for label, belt, contact in variants
        for tension in (100.0, 300.0)
    ]


def string_rows() -> list[list[str]]:
    rows = []
    for z1, z2 in [(22, 48), (48, 48), (22, 22)]:
        layout, engine = static_tensions(two_pulleys(z1, z2, 300.0, **STIFF_STRING))
        rows.append(
            [f"132 teeth, {z1}/{z2}", f"{layout:.2f}", f"{engine:.2f}", percent(engine, layout)]
        )
    return rows


def elastica_departure_m(radius: float, ei: float, tension: float) -> float:
    """The elastica's dL at one departure (docs/tension.md's exact form), m."""
    u = math.sqrt(ei / tension) / (2 * radius)
    return 2 * radius * (2 * u - math.asin(u) - u * math.sqrt(1 - u * u))


def departure_rows() -> list[list[str]]:
    """On 22/22 (four departures and arrivals, all on 22 teeth): the layout stage's mean
    departure, the exact shooting solution's over 256 phases, the elastica's."""
    radius = 22 * PITCH / (2 * math.pi)
    ei = 17.3e-3 * 180.0 / math.pi * PITCH
    rows = []
    for tension in (100.0, 300.0):
        bending_m = beltcore.check_layout(two_pulleys(22, 22, tension))["bending_length_mm"] * 1e-3
        layout_m = bending_m / 4
        exact = np.array(hinge_chain_departures(radius, PITCH, ei, tension))
        elastica_m = elastica_departure_m(radius, ei, tension)
        rows.append(
            [
                f"{tension:.0f}",
                f"{math.sqrt(ei / tension) / PITCH:.2f}",
                f"{elastica_m * 1e6:.1f}",
                f"{exact.min() * 1e6:.1f} .. {exact.max() * 1e6:.1f}",
                f"{exact.mean() * 1e6:.2f}",
                f"{layout_m * 1e6:.2f} ({percent(layout_m, float(exact.mean()))})",
                f"{layout_m / elastica_m:.2f}",
                f"{bending_m * 1e6:.0f}",
            ]
        )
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


def loaded(rpm: float, revs: tuple[float, float], contact: str) -> tuple[float, float, float]:
    """The loaded 22/48 drive (10 N m on the cam, centres fixed for 300 N): its static
    tension and the slack and tight spans' running means, N."""
    config = two_pulleys(22, 48, 300.0, rpm=rpm, torque=10.0, contact=contact, revs=revs)
    static, (slack, tight), _ = running(config)
    return static, slack, tight


def loaded_rows() -> list[str]:
    rows = []
    radius = 48 * PITCH / (2 * math.pi)
    for friction in (0.3, 0.0):
        static, slack, tight = loaded(300.0, (2, 2), f"friction_coefficient = {friction}")
        rows.append(
            f"| {friction} | {static:.2f} | {tight:.1f} | {slack:.1f} | "
            f"{tight - slack:.1f} ({percent(tight - slack, 10.0 / radius)}) | "
            f"{percent(0.5 * (tight + slack), static)} |"
        )
    return rows


def quasi_static_rows() -> list[str]:
    """The loaded drive at 60 r/min (quasi-static), with and without backlash and friction."""
    rows = []
    for backlash, friction in ((0.2, 0.3), (0.2, 0.0), (0.4, 0.0), (0.0, 0.3), (0.0, 0.0)):
        contact = f"backlash_mm = {backlash}\nfriction_coefficient = {friction}"
        static, slack, tight = loaded(60.0, (1, 1), contact)
        rows.append(
            f"| {backlash} | {friction} | {static:.2f} | {tight:.1f} | {slack:.1f} | "
            f"{percent(0.5 * (tight + slack), static)} |"
        )
    return rows


def closed_form_rows() -> list[list[str]]:
    """The loaded drive at 60 r/min without friction, with the default backlash: the
    spans' mean rise, the engine's against the wrap-with-backlash closed form's, at two
    loads and three seat stiffnesses."""
    rows = []
    for torque, radial in ((10.0, 1e6), (5.0, 1e6), (10.0, 3e6), (10.0, 1e8)):
        contact = f"friction_coefficient = 0.0\nradial_stiffness_n_per_m = {radial}"
        config = two_pulleys(22, 48, 300.0, rpm=60.0, torque=torque, contact=contact, revs=(1, 1))
        static, means, _ = running(config)
        engine = float(np.mean(means)) / static - 1
        closed = loaded_mean_rise(config, beltcore.check_layout(config), static, torque)
        rows.append(
            [
                f"{torque:g}",
                f"{radial:.0e}",
                f"{static:.2f}",
                f"{100 * engine:+.2f} %",
                f"{100 * closed:+.2f} %",
                f"{100 * (engine - closed):+.2f}",
            ]
        )
    return rows


def measuring_rows() -> list[list[str]]:
    """The loaded drive with the belt's pitch stated at a measuring tension T_m: S from
    it, the spans' mean rise at 60 r/min without friction (engine and closed form) and at
    300 r/min with the default friction (engine)."""
    rows = []
    for measuring in (0.0, 150.0, 300.0):
        belt = f"measuring_tension_n = {measuring}"
        slow = two_pulleys(
            22, 48, 300.0, rpm=60.0, torque=10.0, belt=belt,
            contact="friction_coefficient = 0.0", revs=(1, 1),
        )  # fmt: skip
        static, means, _ = running(slow)
        closed = loaded_mean_rise(slow, beltcore.check_layout(slow), static, 10.0)
        matching = [wrap_constants(slow, z, static)[1] for z in (22, 48)]
        fast = two_pulleys(22, 48, 300.0, rpm=300.0, torque=10.0, belt=belt, revs=(2, 2))
        fast_static, fast_means, _ = running(fast)
        rows.append(
            [
                f"{measuring:.0f}",
                f"{matching[0]:.0f} / {matching[1]:.0f}",
                f"{static:.2f}",
                percent(float(np.mean(means)), static),
                f"{100 * closed:+.2f} %",
                percent(float(np.mean(fast_means)), fast_static),
            ]
        )
    return rows


def matching_tension_line() -> str:
    """S = T0 a / (1 / EA + a), a = tan(pi / z) / (k_radial R) (wrap_constants, the
    default measuring tension 0): derived, not measured."""
    config = two_pulleys(22, 48, 300.0)
    ea, k = config.belt.cord_stiffness_n, config.contact.radial_stiffness_n_per_m
    parts = [
        f"{wrap_constants(config, z, 300.0)[1]:.0f} N on the {z}-tooth {name}"
        for z, name in ((22, "crank"), (48, "cam"))
    ]
    return (
        "The tension S at which the wrapped belt's pitch would match the grooves, S = T0 a / "
        "(1 / EA + a), a = tan(pi / z) / (k_radial R), from the defaults (EA = "
        f"{ea:.3g} N, k_radial = {k:.3g} N/m) at T0 = 300 N: {' and '.join(parts)} "
        "(derived, not measured)."
    )


def speed_rows() -> list[str]:
    """The fast drive with each belt model, with and without the bending damper, and at
    2000 r/min without friction too."""
    undamped = "bending_damping_nmms_per_deg = 0"
    land = 'model = "land"'
    land_undamped, frictionless = f"{land}\n{undamped}", "friction_coefficient = 0.0"
    paper, damped = "paper's chain", "paper (0.05 N mm s/deg)"
    variants = [
        (500.0, paper, "", damped, ""),
        (1000.0, paper, "", damped, ""),
        (1000.0, paper, undamped, "none", ""),
        (2000.0, paper, "", damped, ""),
        (2000.0, paper, undamped, "none", ""),
        (2000.0, paper, undamped, "none, friction 0", frictionless),
        (1000.0, "land-resolved", land, "paper's, along the land", ""),
        (1000.0, "land-resolved", land_undamped, "none", ""),
        (2000.0, "land-resolved", land, "paper's, along the land", ""),
        (2000.0, "land-resolved", land_undamped, "none", ""),
        (2000.0, "land-resolved", land_undamped, "none, friction 0", frictionless),
        *(
            (
                2000.0,
                "land-resolved",
                land_undamped,
                f"none, friction 0, seats of {radial} N/m",
                f"{frictionless}\nradial_stiffness_n_per_m = {radial}",
            )
            for radial in ("1e7", "1e8")
        ),
        (
            2000.0,
            "land-resolved",
            f"{land_undamped}\nbending_stiffness_nmm_per_deg = 0",
            "none, friction 0, no bending stiffness",
            frictionless,
        ),
    ]
    # A rubber's loss factor in place of the damper: the same loss per cycle at every speed.
    for rpm, eta in ((1000.0, 0.1), (2000.0, 0.1), (2000.0, 0.3)):
        for model, belt in ((paper, ""), ("land-resolved", land)):
            label = f"loss factor {eta} at the meshing frequency"
            variants.append((rpm, model, f"{belt}\nbending_loss_factor = {eta}", label, ""))
    rows = []
    for rpm, model, belt, label, contact in variants:
        config = two_pulleys(22, 48, 100.0, rpm=rpm, belt=belt, contact=contact, revs=(4, 2))
        static, spans, p2p = running(config)
        rows.append(
            f"| {rpm:.0f} | {model} | {label} | {static:.2f} | {np.mean(spans):.1f} | "
            f"{percent(float(np.mean(spans)), static)} | {max(p2p):.1f} |"
        )
    return rows


STRING_LAND = 'model = "land"\nbending_damping_nmms_per_deg = 0\nbending_stiffness_nmm_per_deg = 0'


def wrap_radii(config, result) -> list[float]:
    """Each pulley's mean radius of the tooth centroids seated on it over the record, m:
    the centroids within 0.6 mm of 1 mm inside the pitch circle."""
    state = result.arrays["tooth_state"]
    radii = []
    for pulley in config.pulley:
        centre = np.array(pulley.center_mm) * 1e-3
        pitch_radius = pulley.teeth * config.belt.pitch_mm * 1e-3 / (2 * math.pi)
        d = np.hypot(state[:, :, 0] - centre[0], state[:, :, 1] - centre[1])
        radii.append(float(d[np.abs(d - (pitch_radius - 1e-3)) < 0.6e-3].mean()))
    return radii


def stretch_rows() -> list[list[str]]:
    """The land-resolved belt without bending stiffness, damper and friction (a string of
    links), fast: its spans' mean rise against what the spans' vibration and the wraps'
    ride take up, EA (sum over the spans of the integral of <w'^2> / 2 + sum over the
    wraps of theta (r - r_slow)) / (N p), r the seated teeth's mean radius and r_slow the
    same at 60 r/min."""

    def run(rpm, revs):
        config = two_pulleys(
            22, 48, 100.0, rpm=rpm, belt=STRING_LAND, contact="friction_coefficient = 0.0",
            revs=revs,
        )  # fmt: skip
        layout = beltcore.check_layout(config)
        return config, layout, beltcore.simulate(config)

    slow_config, _, slow = run(60.0, (1, 1))
    slow_radii = wrap_radii(slow_config, slow)
    belt = slow_config.belt
    ea, length = belt.cord_stiffness_n, belt.teeth * belt.pitch_mm * 1e-3
    rows = []
    for rpm in (500.0, 1000.0, 2000.0):
        config, layout, result = run(rpm, (4, 2))
        spans = beltcore.summarize(result, layout)["spans"]
        rise = float(np.mean([s["tension_mean_n"] for s in spans])) - result.static_tension_n
        vibration = 0.0
        for span in result.spans:
            w = span.arrays["displacement_m"]
            x = span.arrays["position_m"]
            slope = np.gradient(w - w.mean(axis=0), x, axis=1)
            vibration += float(np.mean(np.trapezoid(0.5 * slope**2, x, axis=1)))
        ride = sum(
            math.radians(p["wrap_deg"]) * (r - r0)
            for p, r, r0 in zip(
                layout["pulleys"], wrap_radii(config, result), slow_radii, strict=True
            )
        )
        rows.append(
            [
                f"{rpm:.0f}",
                f"{rise:+.2f}",
                f"{1e6 * vibration:.1f}",
                f"{1e6 * ride:+.1f}",
                f"{ea * vibration / length:+.2f}",
                f"{ea * (vibration + ride) / length:+.2f}",
            ]
        )
    return rows


def speed_derived_rows() -> list[list[str]]:
    """The belt speed, rho v^2, the hinge damper's moment at a departure against the
    hinge spring's, c_b (2 pi / z) v / p against k_b (2 pi / z), and the damper as a loss
    factor at the meshing frequency, c_b 2 pi f / k_b: derived, not measured."""
    rows = []
    for rpm in (500.0, 1000.0, 2000.0):
        config = two_pulleys(22, 48, 100.0, rpm=rpm)
        layout = beltcore.check_layout(config)
        rho = config.belt.mass_per_length_kg_per_m
        stiffness = config.belt.bending_stiffness_nmm_per_deg
        damping = config.belt.bending_damping_nmms_per_deg
        v = 22 * PITCH * rpm / 60.0
        rows.append(
            [
                f"{rpm:.0f}",
                f"{v:.2f}",
                f"{rho * v * v:.2f}",
                f"{damping * v / (PITCH * stiffness):.2f}",
                f"{layout['bending_loss_factor_at_meshing']:.1f}",
            ]
        )
    return rows


def friction_rows() -> list[list[str]]:
    """22/48 at 1000 r/min on its slide (the engine's adjuster sets 100 N), with and
    without friction."""
    rows = []
    for friction in (0.3, 0.0):
        contact = f"friction_coefficient = {friction}"
        config = two_pulleys(22, 48, 100.0, rpm=1000.0, contact=contact, revs=(4, 2), adjusted=True)
        static, spans, _ = running(config)
        mean = float(np.mean(spans))
        rows.append([f"{friction}", f"{static:.2f}", f"{mean:.1f}", percent(mean, static)])
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--work", type=Path, help="keep each section's rows in this folder")
    parser.add_argument("--reuse", action="store_true", help="take the rows kept in --work")
    args = parser.parse_args()
    if args.work is not None:
        args.work.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()

    def rows(name: str, compute: Callable[[], list]) -> list:
        return cached_rows(args.work, args.reuse, name, compute)

    static_header = [
        "| drive | tension placed for, N | layout stage, N | engine at offset 0, N | "
        "offset 0 - layout | phase mean - layout | phase range - layout |",
        "|---|---|---|---|---|---|---|",
    ]
    body = [
        "## A string belt on stiff seats",
        "",
        "No bending stiffness (`belt.bending_stiffness_nmm_per_deg = 0`), seats of 1e9 N/m "
        "(radial and back), centres placed by the layout stage for 300 N, then fixed.",
        "",
        *table(
            ["drive", "layout stage, N", "engine, N", "engine - layout"],
            rows("string", string_rows),
        ),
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
        *static_header,
        *rows("static", static_rows),
        "",
        'The land-resolved belt (`belt.model = "land"`), the same way (the layout stage '
        "takes the elastica's departure for it), as it is, on rigid seats and without "
        "bending stiffness:",
        "",
        *static_header,
        *rows("land", land_rows),
        "",
        "## The hinge chain's departure against the elastica's",
        "",
        "On 22 teeth with the paper's hinge stiffness (EI = 17.3 N mm/deg times the pitch): "
        "the decay length lambda = sqrt(EI / T) in pitches; dL at one departure by the "
        "elastica's exact form, by an exact shooting solution of the hinges at each of 256 "
        "phases over a pitch (`tests/python/test_tension.py`; its range and mean), and by the "
        "layout stage (its phase mean: the 22/22 drive's `bending_length_mm` over its four "
        "departures and arrivals); B, the belt the bending takes on the 22/22 drive.",
        "",
        *table(
            [
                "T, N",
                "lambda / p",
                "elastica, um",
                "exact over the phase, um",
                "exact mean, um",
                "layout stage, um (vs exact)",
                "layout / elastica",
                "B on 22/22, um",
            ],
            rows("departure", departure_rows),
        ),
        "",
        "## A loaded drive: 22/48 at 300 r/min, 10 N m on the cam, centres fixed for 300 N",
        "",
        "| friction | static, N | tight, N | slack, N | tight - slack, N (vs M/R) "
        "| mean vs static |",
        "|---|---|---|---|---|---|",
        *rows("loaded", loaded_rows),
        "",
        "The same drive at 60 r/min (1 + 1 revolutions; the rise is quasi-static), the "
        "default backlash 0.2 mm beside twice it and none:",
        "",
        "| backlash, mm | friction | static, N | tight, N | slack, N | mean vs static |",
        "|---|---|---|---|---|---|",
        *rows("quasi_static", quasi_static_rows),
        "",
        matching_tension_line(),
        "",
        "The rise without friction against its closed form (the wrap with backlash: "
        "[tension.md](tension.md#the-wrap-with-backlash)), 60 r/min, 1 + 1 revolutions, "
        "friction 0, the default backlash:",
        "",
        *table(
            [
                "torque, N m",
                "k_radial, N/m",
                "static, N",
                "engine: mean vs static",
                "closed form",
                "engine - closed form, points",
            ],
            rows("closed_form", closed_form_rows),
        ),
        "",
        "With the belt's pitch length stated at a measuring tension T_m "
        "(`belt.measuring_tension_n`; the grooves fit the belt there, and unstretched it is "
        "p T_m / EA per pitch shorter), the same drive placed for 300 N: S on the crank and "
        "the cam, the rise at 60 r/min without friction (engine and closed form, 1 + 1 "
        "revolutions) and at 300 r/min with the default friction (2 + 2 revolutions):",
        "",
        *table(
            [
                "T_m, N",
                "S crank / cam, N",
                "static, N",
                "60 r/min, friction 0: mean vs static",
                "closed form",
                "300 r/min, friction 0.3: mean vs static",
            ],
            rows("measuring", measuring_rows),
        ),
        "",
        "## A fast drive: 22/48, centres fixed for 100 N, unloaded",
        "",
        "| r/min | belt | bending damping | static, N | running mean, N | running vs static "
        "| largest peak-to-peak, N |",
        "|---|---|---|---|---|---|---|",
        *rows("speed", speed_rows),
        "",
        "What the land-resolved belt's rise without damper and friction is made of: the "
        "same belt without bending stiffness (a string of links), whose spans' mean rise "
        "against the belt that the spans' vibration (the Kirchhoff-Carrier mean, from the "
        "span probes' displacement about its mean line) and the wraps' mean ride (the "
        "seated teeth's mean radius against 60 r/min's, times each wrap's angle) take up, "
        "times EA / (N p):",
        "",
        *table(
            [
                "r/min",
                "rise, N",
                "vibration takes, um",
                "wraps' ride, um",
                "vibration alone, N",
                "vibration and ride, N",
            ],
            rows("stretch", stretch_rows),
        ),
        "",
        "Derived from the defaults, not measured: the belt speed v on the 22-tooth crank, "
        "the centrifugal term rho v^2, the hinge damper's moment at a departure against "
        "the hinge spring's, c_b (2 pi / z) v / p over k_b (2 pi / z), and the damper as a "
        "loss factor at the meshing frequency f = v / p, c_b 2 pi f / k_b (a filled "
        "rubber's tan delta is near 0.1-0.3):",
        "",
        *table(
            ["r/min", "v, m/s", "rho v^2, N", "damper / spring", "loss factor at f"],
            speed_derived_rows(),
        ),
        "",
        "The same drive on its slide (the engine's adjuster sets the static tension to "
        "100 N), at 1000 r/min, with and without friction:",
        "",
        *table(
            ["friction", "static, N", "running mean, N", "running vs static"],
            rows("friction", friction_rows),
        ),
        "",
    ]
    lines = [
        *measured_page(
            "Tension at fixed centres: measured",
            "tension_table.py",
            REPO,
            start,
            args.reuse,
            "the derivations are in [tension.md](tension.md)",
        ),
        *body,
    ]
    write_page(OUT, lines)
    print(OUT.read_text(encoding="utf-8"))


if __name__ == "__main__":
    main()
