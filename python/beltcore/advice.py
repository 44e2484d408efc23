"""Design advice: the one stage that runs a drive again, at other settings.

:func:`advise` takes a :class:`~beltcore.pipeline.Run` and returns its :class:`Advice`:

- the resonance (Campbell) map (:func:`campbell_map`): the layout stage at driver speeds
  from 5 % to 200 % of the operating speed, each crossing of a span mode with a meshing
  order solved on the layout stage;
- for each span mode within 10 % of the meshing frequency or a harmonic, the preload (and
  the adjusting pulley's setting) that moves the mode to 15 % separation, found by
  bisection on ``preload.tension_n`` through the layout stage (:func:`design_advice`);
- when a re-run is cheap (``rerun_budget_s``) the drive run again through the pipeline at
  each advised preload, and the sound power change in dB (:func:`rerun_advice`).

The report (:mod:`beltcore.report`) renders it beside the run.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from beltcore import pipeline
from beltcore.config import DriveFile
from beltcore.errors import ConfigError
from beltcore.layout import check_layout

__all__ = [
    "Advice",
    "CampbellMap",
    "Crossing",
    "advise",
    "campbell_map",
    "default_orders",
    "design_advice",
    "rerun_advice",
    "with_preload",
    "with_speed",
]

RESONANCE_BAND = 0.10  # a mode this close to a forcing frequency (fraction) gets advice
TARGET_SEPARATION = 0.15  # the advice moves it this far away

# ---------------------------------------------------------------------------------------
# Layout stage at other settings


def _driver_index(config: DriveFile) -> int:
    return next(i for i, p in enumerate(config.pulley) if p.drive is not None)


def with_speed(config: DriveFile, speed_rpm: float) -> DriveFile:
    """A copy of the configuration with the driving pulley at speed_rpm (r/min)."""
    pulleys = list(config.pulley)
    i = _driver_index(config)
    drive = pulleys[i].drive.model_copy(update={"speed_rpm": float(speed_rpm)})
    pulleys[i] = pulleys[i].model_copy(update={"drive": drive})
    return config.model_copy(update={"pulley": pulleys})


def with_preload(config: DriveFile, tension_n: float) -> DriveFile:
    """A copy of the configuration with preload.tension_n = tension_n (N)."""
    preload = config.preload.model_copy(update={"tension_n": float(tension_n)})
    return config.model_copy(update={"preload": preload})


@dataclass(frozen=True)
class Crossing:
    """A span mode meeting a meshing order: span (name), mode (1..), order (1 = the meshing
    frequency), speed_rpm (driver, r/min), frequency_hz."""

    span: str
    mode: int
    order: int
    speed_rpm: float
    frequency_hz: float


@dataclass
class CampbellMap:
    """Span natural frequencies against driver speed, from the layout stage.

    speeds_rpm (n,); meshing_hz (n,) the meshing frequency; span_names; modes_hz (spans,
    modes, n) the moving-string frequencies; orders: meshing orders drawn; crossings;
    operating_rpm."""

    speeds_rpm: np.ndarray
    meshing_hz: np.ndarray
    span_names: list[str]
    modes_hz: np.ndarray
    orders: list[int]
    crossings: list[Crossing]
    operating_rpm: float


def campbell_map(
    config: DriveFile,
    *,
    orders: int = 3,
    speed_range_rpm: tuple[float, float] | None = None,
    points: int = 41,
    source: str = "",
) -> CampbellMap:
    """Runs the layout stage at ``points`` driver speeds over speed_range_rpm (default 5 %
    to 200 % of the operating speed) and solves each crossing of a span mode with a
    meshing order k (k f_mesh(n) = f_mode(n)) by Brent's method on the layout stage, to
    1e-6 of the operating speed. The meshing frequency rises with speed while a moving
    string's frequencies fall, so each pair crosses at most once."""
    import scipy.optimize

    operating = float(config.pulley[_driver_index(config)].drive.speed_rpm)
    lo, hi = speed_range_rpm or (0.05 * operating, 2.0 * operating)
    if not (0 < lo < hi):
        raise ConfigError(source, "speed_range_rpm", "must be 0 < low < high", [lo, hi])
    speeds = np.linspace(lo, hi, points)
    cache: dict[float, dict] = {}

    def layout_at(n: float) -> dict:
        if n not in cache:
            cache[n] = check_layout(with_speed(config, n), source)
        return cache[n]

    reports = [layout_at(float(n)) for n in speeds]
    names = [f"{s['from']}->{s['to']}" for s in reports[0]["spans"]]
    meshing = np.array([r["meshing_frequency_hz"] for r in reports])
    modes = np.array([[s["frequencies_moving_hz"] for s in r["spans"]] for r in reports])
    modes = np.transpose(modes, (1, 2, 0))  # (spans, modes, speeds)
    # Above the critical speed the layout stage gives 0 Hz: no mode left to meet.
    modes = np.where(modes > 0, modes, np.nan)

    def gap(n: float, span: int, mode: int, order: int) -> float:
        r = layout_at(n)
        f = r["spans"][span]["frequencies_moving_hz"][mode]
        return order * r["meshing_frequency_hz"] - (f if f > 0 else -1e9)

    crossings = []
    for s in range(modes.shape[0]):
        for m in range(modes.shape[1]):
            for k in range(1, orders + 1):
                g = k * meshing - np.nan_to_num(modes[s, m], nan=-1e9)
                change = np.nonzero((g[:-1] < 0) & (g[1:] >= 0))[0]
                if change.size == 0:
                    continue
                i = int(change[0])
                n = scipy.optimize.brentq(
                    gap, speeds[i], speeds[i + 1], args=(s, m, k), xtol=1e-6 * operating
                )
                f = k * layout_at(n)["meshing_frequency_hz"]
                crossings.append(Crossing(names[s], m + 1, k, float(n), float(f)))
    crossings.sort(key=lambda c: (c.speed_rpm, c.span, c.mode))
    return CampbellMap(
        speeds, meshing, names, modes, list(range(1, orders + 1)), crossings, operating
    )


def _adjuster_position(report: dict) -> tuple[float | None, str]:
    """The adjusting pulley's setting: (value, unit) - slide offset (mm) or eccentric angle
    (deg); (None, '') without an adjustment."""
    adj = report.get("preload_adjustment")
    if not adj:
        return None, ""
    if adj["mount"] == "slide":
        return float(adj["slide_offset_mm"]), "mm"
    return float(adj["eccentric_angle_deg"]), "deg"


def design_advice(
    config: DriveFile, layout: dict, *, orders: int = 3, source: str = ""
) -> list[dict[str, Any]]:
    """Preload changes that move each span mode near a forcing frequency out of the way.

    For every span mode (1-10, moving string) within 10 % of k f_mesh (k = 1..orders), two
    candidate preloads: the mode 15 % above and 15 % below the forcing frequency, each
    solved by bisection on preload.tension_n through the layout stage (to 0.01 N), with
    the adjusting pulley's new setting, and the span's other modes that the new preload
    brings within 15 % of a forcing frequency. A candidate the adjuster cannot reach (the
    layout stage rejects it) or outside 0.1-10 x the preload says so.
    Each entry: span, mode, order, forcing_hz, mode_hz, separation_pct, and options:
    a list of dicts with direction ("raise"/"lower"), and either preload_n, change_n,
    mode_hz, adjuster (pulley name), setting_before, setting_after, setting_unit,
    span_tension_n, conflicts (list of "mode m at f Hz, s % from k x mesh") or
    reason (why no preload was found).
    """
    preload = float(layout["preload_tension_n"])
    meshing = float(layout["meshing_frequency_hz"])
    adjust = config.preload.adjust
    advice = []
    if meshing <= 0:
        return advice
    for si, span in enumerate(layout["spans"]):
        name = f"{span['from']}->{span['to']}"
        for mi, f_mode in enumerate(span["frequencies_moving_hz"]):
            for k in range(1, orders + 1):
                forcing = k * meshing
                sep = (f_mode - forcing) / forcing
                if f_mode <= 0 or abs(sep) >= RESONANCE_BAND:
                    continue
                entry = {
                    "span": name,
                    "mode": mi + 1,
                    "order": k,
                    "forcing_hz": forcing,
                    "mode_hz": float(f_mode),
                    "separation_pct": sep * 100.0,
                    "options": [],
                }
                # Modes n f1 lie f1 apart: with f1 below 2 x 15 % of the forcing frequency,
                # a neighbouring mode always sits within 15 % of it, whatever the preload.
                if span["frequencies_moving_hz"][0] < 2 * TARGET_SEPARATION * forcing:
                    entry["note"] = (
                        f"f1 = {span['frequencies_moving_hz'][0]:.1f} Hz is below 30 % of "
                        f"{forcing:.1f} Hz: a neighbouring mode stays within 15 % at any "
                        "preload; shorten the span (move an idler) to clear it"
                    )
                for direction, target in (
                    ("raise", TARGET_SEPARATION),
                    ("lower", -TARGET_SEPARATION),
                ):
                    if adjust is None:
                        entry["options"].append(
                            {
                                "direction": direction,
                                "reason": "no pulley sets the preload (preload.adjust): "
                                "change the geometry instead",
                            }
                        )
                        continue
                    entry["options"].append(
                        _solve_preload(
                            config, si, mi, forcing, target, preload, layout, orders, source
                        )
                        | {"direction": direction}
                    )
                advice.append(entry)
    return advice


def _solve_preload(
    config: DriveFile,
    span: int,
    mode: int,
    forcing_hz: float,
    target: float,
    preload_n: float,
    layout: dict,
    orders: int,
    source: str,
) -> dict[str, Any]:
    def layout_at(t: float) -> dict | None:
        try:
            return check_layout(with_preload(config, t), source)
        except ConfigError:
            return None

    def miss(report: dict) -> float:
        f = report["spans"][span]["frequencies_moving_hz"][mode]
        return (f - forcing_hz) / forcing_hz - target

    # Bracket: the span frequencies rise with preload; step geometrically from the preload
    # toward the target until the sign changes or the layout stage refuses the preload.
    factor = 1.25 if target > 0 else 0.8
    a, ra = preload_n, layout
    b, rb = None, None
    t = preload_n
    for _ in range(40):
        t *= factor
        if t > 10.0 * preload_n or t < 0.1 * preload_n:
            return {"reason": "no preload within 0.1-10 x the present one reaches it"}
        r = layout_at(t)
        if r is None:
            return {
                "reason": f"the adjusting pulley cannot reach the preload ({t:.0f} N is "
                "outside its travel or makes the layout infeasible)"
            }
        if np.sign(miss(r)) != np.sign(miss(ra)):
            b, rb = t, r
            break
        a, ra = t, r
    if b is None:
        return {"reason": "no bracket found"}
    # Bisection to 0.01 N.
    while abs(b - a) > 0.01:
        mid = 0.5 * (a + b)
        rm = layout_at(mid)
        if rm is None:
            return {"reason": f"the layout stage rejects the preload {mid:.1f} N"}
        if np.sign(miss(rm)) == np.sign(miss(ra)):
            a, ra = mid, rm
        else:
            b, rb = mid, rm
    result_report = rb
    before, unit = _adjuster_position(layout)
    after, _ = _adjuster_position(result_report)
    meshing = result_report["meshing_frequency_hz"]
    conflicts = []
    for mj, f in enumerate(result_report["spans"][span]["frequencies_moving_hz"]):
        if mj == mode or f <= 0:
            continue
        for k in range(1, orders + 1):
            s = (f - k * meshing) / (k * meshing)
            if abs(s) < TARGET_SEPARATION:
                conflicts.append(f"mode {mj + 1} at {f:.1f} Hz, {s * 100:+.1f} % from {k} x mesh")
    return {
        "preload_n": b,
        "change_n": b - preload_n,
        "mode_hz": float(result_report["spans"][span]["frequencies_moving_hz"][mode]),
        "adjuster": config.preload.adjust,
        "setting_before": before,
        "setting_after": after,
        "setting_unit": unit,
        "span_tension_n": float(result_report["spans"][span]["tension_n"]),
        "conflicts": conflicts,
    }


def rerun_advice(run: pipeline.Run, advice: list[dict[str, Any]], *, budget_s: float) -> str:
    """Predicts the sound power change of each advised preload by running the drive again
    through the pipeline at it (same settings, same radiation options and boundary
    element size), if the runs fit in budget_s: their cost is estimated as this run's
    simulation and BEM wall time per distinct preload. Adds to each option ``delta_db``
    (total over the analysis frequencies both runs share, dB) and ``delta_forcing_db``
    (at the forcing frequency, if analysed; else None), both None when not re-run.
    Returns a sentence saying what was done. ``run`` needs its sound power."""
    from beltcore.belt_radiation import level_db

    sound = run.sound
    if sound is None:
        raise ValueError("rerun_advice: the run has no sound power (pipeline.run(sound=True))")
    options = [o for a in advice for o in a["options"] if "preload_n" in o]
    for o in options:
        o["delta_db"] = o["delta_forcing_db"] = None
    preloads = sorted({o["preload_n"] for o in options})
    if not preloads:
        return ""
    per_run = float(run.result.solver.get("wall_s", math.inf)) + float(np.sum(sound.bem_s))
    if per_run * len(preloads) > budget_s:
        return (
            f"The sound power at the advised preloads was not re-run: {len(preloads)} runs of "
            f"about {per_run:.0f} s each exceed the re-run budget of {budget_s:g} s."
        )
    g = sound.options.geometry
    overrides = {
        "strip_thickness_mm": g.thickness_m * 1e3,
        "element_size_mm": g.element_size_m * 1e3,
        "rigid_plane": sound.options.plane_gap_m is not None,
    }
    if sound.options.tooth_skew_deg is not None:
        overrides["tooth_skew_deg"] = sound.options.tooth_skew_deg
    else:
        overrides["width_phase_deg"] = math.degrees(sound.options.width_phase_rad)
    if sound.options.plane_gap_m is not None:
        overrides["plane_gap_mm"] = sound.options.plane_gap_m * 1e3
    base = dict(zip(sound.frequencies_hz.tolist(), sound.total_power_w.tolist(), strict=True))
    again = {}
    for t in preloads:
        power = pipeline.run(
            with_preload(run.config, t), source=run.source, radiation=overrides
        ).sound
        again[t] = dict(
            zip(power.frequencies_hz.tolist(), power.total_power_w.tolist(), strict=True)
        )
    for a in advice:
        for o in a["options"]:
            if "preload_n" not in o:
                continue
            new = again[o["preload_n"]]
            common = [f for f in base if f in new]
            o["delta_db"] = float(
                level_db(sum(new[f] for f in common)) - level_db(sum(base[f] for f in common))
            )
            match = [f for f in common if math.isclose(f, a["forcing_hz"], rel_tol=1e-9)]
            if match:
                o["delta_forcing_db"] = float(level_db(new[match[0]]) - level_db(base[match[0]]))
    return (
        f"The sound power at each advised preload was predicted by running the drive again "
        f"({len(preloads)} runs, same settings and boundary elements): the change is in dB "
        "against this run."
    )


def default_orders(config: DriveFile) -> int:
    """Meshing orders the advice and the report's spectra look at: at least 3, and every
    harmonic the configuration analyses."""
    return max(3, config.acoustics.meshing_harmonics)


@dataclass(frozen=True)
class Advice:
    """A run's design advice: the meshing ``orders`` looked at, the resonance map, the
    preload advice (``design_advice``'s entries, with ``rerun_advice``'s changes in dB)
    and the sentence saying whether the advised preloads were run again."""

    orders: int
    campbell: CampbellMap
    preloads: list[dict[str, Any]]
    rerun_note: str


def advise(
    run: pipeline.Run,
    *,
    rerun_budget_s: float = 20.0,
    orders: int | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> Advice:
    """The design advice of a run (with its sound power): the resonance map, the preload
    advice, and the advised preloads run again when estimated to take at most
    ``rerun_budget_s`` (:func:`rerun_advice`). ``orders``: meshing orders (default
    :func:`default_orders`); ``progress(stage, done, total)`` before each of its two
    stages."""
    orders = default_orders(run.config) if orders is None else orders
    if progress is not None:
        progress("resonance map", 0, 2)
    cmap = campbell_map(run.config, orders=orders, source=run.source)
    if progress is not None:
        progress("design advice", 1, 2)
    preloads = design_advice(run.config, run.layout, orders=orders, source=run.source)
    note = rerun_advice(run, preloads, budget_s=rerun_budget_s)
    return Advice(orders, cmap, preloads, note)
