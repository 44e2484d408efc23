"""A two-pulley drive from scratch: describe it, check its layout, simulate a short window,
print the sound power and write the HTML report.

    python examples/two_pulley_drive.py [OUTPUT_FOLDER]    # default: example-output
"""

from __future__ import annotations

import sys
from pathlib import Path

import beltcore

# A 100-tooth belt on a 22-tooth crank at 300 r/min and a 48-tooth cam on a slide that sets
# the preload; short settle and record windows keep the run to a few seconds.
DRIVE = """
[belt]
teeth = 100
pitch_mm = 9.525
width_mm = 25.0

[[pulley]]
name = "crank"
teeth = 22
center_mm = [0.0, 0.0]
drive = { speed_rpm = 300.0 }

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
record_revolutions = 0.5
"""


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    config = beltcore.parse_config(DRIVE, "two-pulley")
    # The pipeline: layout stage, simulation, summary and sound power, with the field plane
    # the report draws; the text is kept in results.h5 and shown in the report.
    run = beltcore.run(config, source="two-pulley", config_toml=DRIVE, field_plane=True)
    print(beltcore.format_report(run.layout, "two-pulley drive"))
    run.result.save(out / "results.h5")
    for f, db in zip(run.sound.frequencies_hz, run.sound.total_power_db, strict=True):
        print(f"sound power at {f:.1f} Hz: {db:.1f} dB re 1e-12 W")
    # rerun_budget_s=0: the design advice gives the preloads without simulating them again
    # (raise it to have the advice predict their sound power, a run per preload).
    advice = beltcore.advise(run, rerun_budget_s=0.0)
    files = beltcore.write_report(run, out / "report.html", advice)
    print(f"wrote {out / 'results.h5'}, {files.html} and {len(files.figures)} figures")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("example-output"))
