"""The golden regression runs: three short reference runs and the quantities each pins.

Used by test_golden.py (compare with the committed summaries in golden/) and by
scripts/regenerate_golden.py (write them, with each quantity's measured sensitivity).

Each case is a function of a perturbation (None: the reference run) returning its pinned
quantities as a flat ``{name: value}``. The perturbations are the tiny changes the
sensitivity is measured under: for the drives, the preload by +-0.01 N and the IDA
relative tolerance by +-10 %; for the strip, the frequency by +-0.01 Hz and the phase of
the whole motion by +-0.1 rad (the same physics, other round-off: the power does not
depend on a global phase).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from drives import SMALL

import beltcore
from beltcore.belt_radiation import sound_power
from beltcore.config import validate_config
from beltcore.simulation import Result, SpanProbes, summarize

GOLDEN_DIR = Path(__file__).resolve().parent / "golden"

DRIVE_PERTURBATIONS = (
    "preload.tension_n +0.01",
    "preload.tension_n -0.01",
    "simulation.relative_tolerance x0.9",
    "simulation.relative_tolerance x1.1",
)
STRIP_PERTURBATIONS = (
    "frequency_hz +0.01",
    "frequency_hz -0.01",
    "phase_rad +0.1",
    "phase_rad -0.1",
)


def _perturbed_config(config, perturbation: str | None):
    """The configuration with one perturbation of DRIVE_PERTURBATIONS applied."""
    if perturbation is None:
        return config
    data = config.model_dump(exclude_none=True)
    key, change = perturbation.split()
    table, name = key.split(".")
    value = data[table][name]
    data[table][name] = value * float(change[1:]) if change[0] == "x" else value + float(change)
    return validate_config(data)


def drive_quantities(config) -> dict[str, float]:
    """The summary `beltcore run --summary-json` writes, by the same stages (layout,
    simulation, summary, sound power), flattened to the quantities pinned: tensions N,
    speeds r/min, speed fluctuation %, torques N m, forces N, frequencies Hz, sound power
    dB re 1e-12 W."""
    layout = beltcore.check_layout(config)
    result = beltcore.simulate(config)
    summary = summarize(result, layout)
    sound = sound_power(result).summary()
    out = {
        "static_tension_n": summary["static_tension_n"],
        "running_mean_tension_n": summary["tension"]["running_mean_n"],
        "peak_tooth_load_n": summary["peak_tooth_load_n"],
    }
    for s in summary["spans"]:
        name = f"span {s['from']}->{s['to']}"
        out[f"{name} tension_mean_n"] = s["tension_mean_n"]
        out[f"{name} tension_p2p_n"] = s["tension_p2p_n"]
    for p in summary["pulleys"]:
        for key in ("mean_speed_rpm", "speed_fluctuation_pct", "torque_mean_nm"):
            out[f"pulley {p['name']} {key}"] = p[key]
        out[f"pulley {p['name']} hub_force_mean_n"] = p["hub_force_mean_n"]
    for k, (f, db) in enumerate(
        zip(sound["frequencies_hz"], sound["total_sound_power_db"], strict=True)
    ):
        out[f"analysis frequency {k} hz"] = f
        out[f"analysis frequency {k} sound_power_db"] = db
    out["sound_power_a_weighted_db"] = sound["total_a_weighted_db"]
    out["boundary_elements"] = sound["faces"]
    return out


def two_pulleys(perturbation: str | None = None) -> dict[str, float]:
    """drives.SMALL: a 100-tooth belt, 22-tooth crank at 200 r/min, 48-tooth cam on its
    slide set to 300 N, 5 N m load; 0.25 crank revolutions settled, 0.25 recorded."""
    return drive_quantities(_perturbed_config(beltcore.parse_config(SMALL), perturbation))


def paper_layout_1(perturbation: str | None = None) -> dict[str, float]:
    """The built-in paper-layout-1 (2000 r/min, 350 N, tensioner on its eccentric, rigid
    plate) over a short window: 0.25 crank revolutions settled, 0.5 recorded."""
    data = beltcore.load_config("paper-layout-1").model_dump(exclude_none=True)
    data["simulation"].update(settle_revolutions=0.25, record_revolutions=0.5)
    return drive_quantities(_perturbed_config(validate_config(data), perturbation))


def bem_strip(perturbation: str | None = None) -> dict[str, float]:
    """The radiation stage alone on one span: a 200 mm strip (25 mm wide, 5 mm thick, 5 mm
    elements) vibrating in its first mode, 1 mm/s peak, at 500 and 2000 Hz, in the free
    field and 2 mm above a rigid plane; sound power dB re 1e-12 W."""
    nominal_hz = np.array([500.0, 2000.0])
    frequencies, phase_rad = nominal_hz, 0.4
    if perturbation is not None:
        key, change = perturbation.split()
        if key == "frequency_hz":
            frequencies = nominal_hz + float(change)
        else:
            phase_rad += float(change)
    length, probes = 0.2, 41
    position = np.linspace(0.0, length, probes)
    mode = 1e-3 * np.sin(math.pi * position / length) * np.exp(1j * phase_rad)
    arrays = {
        "start_m": np.array([0.0, 0.0]),
        "end_m": np.array([length, 0.0]),
        "normal": np.array([0.0, 1.0]),
        "position_m": position,
        "point_m": np.outer(position / length, [length, 0.0]),
        "velocity_amplitude_m_per_s": np.tile(mode, (frequencies.size, 1)),
    }
    belt = {
        "width_m": 0.025,
        "pitch_line_to_back_m": 0.0013,
        "pitch_line_differential_m": 0.686e-3,
        "tooth_height_m": 3.5e-3,
        "mass_per_length_kg_per_m": 0.12,
    }
    result = Result(
        arrays={},
        spec={"belt": belt},
        config_toml="",
        solver={},
        settle_s=0.0,
        static_tension_n=300.0,
        spans=[SpanProbes("a", "b", length, arrays)],
        analysis_frequencies_hz=frequencies,
    )
    out: dict[str, float] = {}
    for where, plane in (("free field", False), ("rigid plane", True)):
        power = sound_power(
            result,
            strip_thickness_mm=5.0,
            element_size_mm=5.0,
            rigid_plane=plane,
            plane_gap_mm=2.0,
        )
        for k, f in enumerate(nominal_hz):
            out[f"{where} {f:.0f} Hz sound_power_db"] = float(power.total_power_db[k])
            surface_db = 10 * math.log10(power.surface_power_w[k] / 1e-12)
            out[f"{where} {f:.0f} Hz surface_power_db"] = surface_db
        out[f"boundary_elements {where}"] = power.face_count
    return out


CASES = {
    "two-pulleys": (two_pulleys, DRIVE_PERTURBATIONS),
    "paper-layout-1": (paper_layout_1, DRIVE_PERTURBATIONS),
    "bem-strip": (bem_strip, STRIP_PERTURBATIONS),
}
