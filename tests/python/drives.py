"""Drive configurations shared by the tests."""

from __future__ import annotations

import textwrap
from pathlib import Path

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
