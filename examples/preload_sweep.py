"""A preload sweep: the same drive simulated at three preloads; the first span mode (layout
stage), the span tension fluctuation and the sound power at the meshing frequency against
preload, as a table and a plot.

    python examples/preload_sweep.py [OUTPUT_FOLDER]    # default: example-output
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import beltcore

DRIVE = """
[belt]
teeth = 100
pitch_mm = 9.525

[[pulley]]
name = "crank"
teeth = 22
center_mm = [0.0, 0.0]
drive = {{ speed_rpm = 200.0 }}

[[pulley]]
name = "cam"
teeth = 48
center_mm = [0.0, 310.0]
slide_direction = [0.0, 1.0]
slide_travel_mm = 50.0
load = {{ torque_nm = 5.0 }}

[preload]
tension_n = {preload_n}
adjust = "cam"

[simulation]
settle_revolutions = 0.25
record_revolutions = 0.25
"""

PRELOADS_N = [200.0, 300.0, 400.0]


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for preload in PRELOADS_N:
        text = DRIVE.format(preload_n=preload)
        config = beltcore.parse_config(text, f"preload {preload:g} N")
        layout = beltcore.check_layout(config)
        result = beltcore.simulate(config)
        result.config_toml = text
        summary = beltcore.summarize(result, layout)
        power = beltcore.sound_power(result)
        rows.append(
            (
                preload,
                layout["spans"][0]["frequencies_moving_hz"][0],
                summary["spans"][0]["tension_p2p_n"],
                float(power.total_power_db[0]),
            )
        )
    meshing_hz = layout["meshing_frequency_hz"]
    print(f"meshing frequency {meshing_hz:.1f} Hz")
    print("preload_n  f1_crank_cam_hz  tension_p2p_n  sound_power_db")
    for preload, f1, p2p, db in rows:
        print(f"{preload:9.0f}  {f1:15.1f}  {p2p:13.1f}  {db:14.1f}")

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6, 6), sharex=True)
    preloads = [r[0] for r in rows]
    a1.plot(preloads, [r[1] for r in rows], "o-", label="crank->cam mode 1")
    a1.axhline(meshing_hz, color="C3", ls="--", label="meshing frequency")
    a1.set_ylabel("frequency, Hz")
    a1.legend()
    a2.plot(preloads, [r[3] for r in rows], "s-", color="C1")
    a2.set_ylabel(f"sound power at {meshing_hz:.1f} Hz, dB re 1e-12 W")
    a2.set_xlabel("preload, N")
    fig.tight_layout()
    fig.savefig(out / "preload-sweep.png", dpi=100, metadata={"Software": None})
    print(f"wrote {out / 'preload-sweep.png'}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("example-output"))
