"""One layout's noise at three crank speeds: the sound power at the meshing frequency and
its A-weighted level, with the layout stage's nearest span resonance at each speed.

    python examples/noise_at_three_speeds.py [OUTPUT_FOLDER]    # default: example-output
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import beltcore
from beltcore.starter import starter_toml

SPEEDS_RPM = [300.0, 400.0, 500.0]


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    base = starter_toml("starter.toml")  # the drive `beltcore init` writes
    rows = []
    for speed in SPEEDS_RPM:
        text = base.replace("speed_rpm = 400.0", f"speed_rpm = {speed}")
        text = text.replace("settle_revolutions = 0.5", "settle_revolutions = 0.2")
        text = text.replace("record_revolutions = 0.5", "record_revolutions = 0.2")
        config = beltcore.parse_config(text, f"{speed:g} r/min")
        layout = beltcore.check_layout(config)
        nearest = min(layout["resonances"], key=lambda r: abs(r["separation_percent"]))
        result = beltcore.simulate(config)
        result.config_toml = text
        power = beltcore.sound_power(result)
        rows.append(
            (
                speed,
                layout["meshing_frequency_hz"],
                float(power.total_power_db[0]),
                power.total_a_weighted_db,
                f"{nearest['span']} mode {nearest['mode']} {nearest['separation_percent']:+.1f} %",
            )
        )
    print("speed_rpm  meshing_hz  sound_power_db  sound_power_dba  nearest span mode")
    for speed, mesh, db, dba, near in rows:
        print(f"{speed:9.0f}  {mesh:10.1f}  {db:14.1f}  {dba:15.1f}  {near}")
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot([r[0] for r in rows], [r[2] for r in rows], "o-", label="linear, dB")
    ax.plot([r[0] for r in rows], [r[3] for r in rows], "s-", label="A-weighted, dB(A)")
    ax.set_xlabel("crank speed, r/min")
    ax.set_ylabel("sound power at the meshing frequency, dB re 1e-12 W")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "noise-at-three-speeds.png", dpi=100, metadata={"Software": None})
    print(f"wrote {out / 'noise-at-three-speeds.png'}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("example-output"))
