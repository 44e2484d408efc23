"""Drive configurations shared by the tests."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import beltcore

REPO = Path(__file__).resolve().parents[2]

# The minimum schema of the foundation issue, verbatim: it must keep working as written.
EXAMPLE_TOML = textwrap.dedent(
    """
    [belt]
    teeth = 132
    pitch_mm = 9.525
    width_mm = 25.0
    tooth_height_mm = 3.5
    profile = "parabolic"
    mass_per_length_kg_per_m = 0.12
    cord_stiffness_n = 4.0e5            # EA, N per unit strain
    pitch_line_to_back_mm = 1.3         # cord (pitch) line to belt back

    [[pulley]]
    name = "crank"
    teeth = 22                          # toothed: pitch diameter = teeth * pitch / pi
    center_mm = [0.0, 0.0]
    drive = { speed_rpm = 2000.0 }

    [[pulley]]
    name = "cam"
    teeth = 48
    center_mm = [0.0, 450.0]
    load = { torque_nm = 5.0 }

    [[pulley]]
    name = "idler"
    diameter_mm = 60.0                  # plain pulley
    side = "back"
    center_mm = [-60.0, 225.0]
    slide_direction = [-1.0, 0.0]       # how the idler moves when it sets the preload

    [preload]
    tension_n = 150.0
    adjust = "idler"                    # optional: move this pulley to reach the preload
    """
)

# A 100-tooth belt on a 22-tooth crank at 200 r/min and a 48-tooth cam on a slide that
# sets the preload, loaded with 5 N m: a short window keeps the test quick.
SMALL = """
[belt]
teeth = 100
pitch_mm = 9.525

[[pulley]]
name = "crank"
teeth = 22
center_mm = [0.0, 0.0]
drive = { speed_rpm = 200.0 }

[[pulley]]
name = "cam"
teeth = 48
center_mm = [0.0, 310.0]
slide_direction = [0.0, 1.0]
slide_travel_mm = 50.0
load = { torque_nm = 5.0 }

[preload]
tension_n = 300.0
adjust = "cam"

[simulation]
settle_revolutions = 0.25
record_revolutions = 0.25
sample_rate_hz = 20000.0
"""

# The same drive recording 0.05 crank revolutions from rest: about 0.3 s per case with its
# sound power (sweeps, comparisons).
TINY = SMALL.replace(
    "settle_revolutions = 0.25\nrecord_revolutions = 0.25",
    "settle_revolutions = 0.0\nrecord_revolutions = 0.05",
)
assert TINY != SMALL

# A 132-tooth belt on two toothed pulleys with the cam's centre placed by the layout stage
# for a static tension, then fixed (the drives of the issue on the belt's tension).
TWO_PULLEYS = """
[belt]
teeth = 132
pitch_mm = 9.525
mass_per_length_kg_per_m = 0.12
cord_stiffness_n = 4.0e5
{belt}

[[pulley]]
name = "crank"
teeth = {z1}
center_mm = [0.0, 0.0]
drive = {{ speed_rpm = {rpm} }}

[[pulley]]
name = "cam"
teeth = {z2}
center_mm = [0.0, {center}]
{cam}

[preload]
tension_n = {tension}
{adjust}

[contact]
{contact}

[simulation]
settle_revolutions = {settle}
record_revolutions = {record}

[acoustics]
meshing_harmonics = 0
"""


def two_pulleys(
    z1, z2, tension, rpm=300.0, torque=0.0, belt="", contact="", revs=(0, 0.002), adjusted=False
):
    """The drive with its cam centre placed by the layout stage for `tension` (N), fixed;
    or, `adjusted`, on its slide with the engine's adjuster setting the static tension."""
    pitch = 9.525
    nominal = (132 * pitch - math.pi * (z1 + z2) * pitch / (2 * math.pi)) / 2
    fields = dict(z1=z1, z2=z2, rpm=rpm, tension=tension, belt=belt, contact=contact)
    fields.update(settle=revs[0], record=revs[1])
    load = f"load = {{ torque_nm = {torque} }}" if torque else ""
    slide = TWO_PULLEYS.format(
        center=round(nominal, 3),
        cam=f"slide_direction = [0.0, 1.0]\nslide_travel_mm = 60.0\n{load if adjusted else ''}",
        adjust='adjust = "cam"',
        **fields,
    )
    if adjusted:
        return beltcore.parse_config(slide)
    report = beltcore.check_layout(beltcore.parse_config(slide))
    center = report["preload_adjustment"]["solved_center_mm"][1]
    text = TWO_PULLEYS.format(center=repr(center), cam=load, adjust="", **fields)
    return beltcore.parse_config(text)


def builtin_fixed(name, tension):
    """A built-in layout at `tension` (N), its adjusted pulley fixed where the layout
    stage's adjuster put it."""
    data = beltcore.load_config(name).model_dump(exclude_none=True)
    data["preload"]["tension_n"] = tension
    report = beltcore.check_layout(beltcore.config.validate_config(data))
    adjusted = data["preload"].pop("adjust")
    pulley = next(p for p in data["pulley"] if p["name"] == adjusted)
    pulley["center_mm"] = report["preload_adjustment"]["solved_center_mm"]
    for key in ("eccentric_pivot_mm", "eccentric_radius_mm", "slide_direction"):
        pulley.pop(key, None)
    data["simulation"] = {"settle_revolutions": 0.0, "record_revolutions": 0.002}
    data["acoustics"] = {"meshing_harmonics": 0}
    return beltcore.config.validate_config(data)


def static_tensions(config):
    """The layout stage's static tension and the engine's (N)."""
    layout = beltcore.check_layout(config)["preload_tension_n"]
    return layout, beltcore.simulate(config).static_tension_n


def with_belt_offset(config, offset_mm):
    """The drive with its belt started `offset_mm` along the path (its phase)."""
    data = config.model_dump(exclude_none=True)
    data["simulation"]["belt_offset_mm"] = offset_mm
    return beltcore.config.validate_config(data)


def static_tensions_over_phase(config, phases=8):
    """The layout stage's static tension and the engine's at `phases` belt offsets evenly
    over a pitch (N, a list)."""
    pitch = config.belt.pitch_mm
    runs = [static_tensions(with_belt_offset(config, k * pitch / phases)) for k in range(phases)]
    return runs[0][0], [engine for _, engine in runs]
