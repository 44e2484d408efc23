"""``beltcore compare MEASURED.csv --config CONFIG``: the model beside measured data.

Three CSV formats, told apart by their columns (units in the names). Any column whose
name contains a dot or a bracket is a configuration key applied to CONFIG for that row's
case (``preload.tension_n``, ``pulley[0].drive.speed_rpm``; a list as JSON text,
``"[0.0, 310.0]"``); the optional ``case`` column names the case (rows with the same name
form one case and must agree on the keys). Other columns are an error.

(a) Sound power per case: ``sound_power_db`` (dB re 1e-12 W), optional ``uncertainty_db``.
    Each case is simulated; the report gives the simulated total sound power at the first
    analysis frequency (by default the meshing frequency), the difference simulated minus
    measured, and whether it lies within the uncertainty.

(b) Sound power spectrum: ``frequency_hz``, ``sound_power_db``, one row per frequency of
    a case. The measured peaks (``scipy.signal.find_peaks``, prominence at least
    ``peak_prominence_db``) are matched against the lines the layout predicts in the
    measured band: meshing harmonics and each span's axially moving string modes; a
    line is *matched* when a peak lies within ``tolerance_pct`` of it, else *missed*;
    peaks near no line are *unexplained*.

(c) Scanning-vibrometer span data at one frequency: ``frequency_hz``, ``span``
    (``FROM->TO`` as the layout report names it), ``position_along_mm`` (from the span's
    start, the pulley it leaves), ``position_across_mm`` (from the belt's lower edge,
    z = 0, toward the upper), ``velocity_real_m_per_s``, ``velocity_imag_m_per_s``: the
    complex normal velocity V toward the belt's tooth side, in the engine's convention
    v(t) = Re(V exp(+i 2 pi f t)) (peak amplitude; data in the exp(-i omega t)
    convention must be conjugated first). The case is simulated with f added to the
    analysis frequencies; the simulated span amplitudes are interpolated linearly along
    the span to the measured points, with the radiation model's phase phi across the width
    at f (``width_phase_deg``, or ``tooth_skew_deg``'s): X exp(+i phi (z / width - 1/2)).
    Reported per span and over all points: the modal assurance criterion
    MAC = |m^H s|^2 / ((m^H m)(s^H s)) and the level difference
    10 log10(sum |m|^2 / sum |s|^2) dB, measured over simulated.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from beltcore import pipeline
from beltcore.belt_radiation import radiation_options
from beltcore.cases import (
    apply_values,
    base_data,
    config_key,
    markdown_table,
    parse_key_value,
    run_cases,
    write_csv,
)
from beltcore.config import validate_config
from beltcore.errors import ConfigError
from beltcore.files import read_csv_rows, write_text_atomically
from beltcore.layout import check_layout

SOUND_POWER = "sound power"
SPECTRUM = "spectrum"
VIBROMETER = "vibrometer"

_COLUMNS = {
    SOUND_POWER: ({"sound_power_db"}, {"uncertainty_db"}),
    SPECTRUM: ({"frequency_hz", "sound_power_db"}, set()),
    VIBROMETER: (
        {
            "frequency_hz",
            "span",
            "position_along_mm",
            "position_across_mm",
            "velocity_real_m_per_s",
            "velocity_imag_m_per_s",
        },
        set(),
    ),
}


def mac(measured: Sequence[complex], simulated: Sequence[complex]) -> float:
    """Modal assurance criterion |m^H s|^2 / ((m^H m)(s^H s)) of two complex fields on
    the same points: 1 for fields equal up to a complex factor, 0 for orthogonal ones."""
    m = np.asarray(measured, dtype=np.complex128)
    s = np.asarray(simulated, dtype=np.complex128)
    if m.shape != s.shape or m.ndim != 1 or m.size == 0:
        raise ValueError(f"mac: needs two fields of the same length > 0 (got {m.shape}, {s.shape})")
    denominator = float(np.vdot(m, m).real * np.vdot(s, s).real)
    if denominator <= 0.0:
        return math.nan
    return float(abs(np.vdot(m, s)) ** 2 / denominator)


def level_difference_db(measured: Sequence[complex], simulated: Sequence[complex]) -> float:
    """10 log10(sum |m|^2 / sum |s|^2), dB: the measured field's level over the simulated."""
    m = np.asarray(measured, dtype=np.complex128)
    s = np.asarray(simulated, dtype=np.complex128)
    em, es = float(np.sum(np.abs(m) ** 2)), float(np.sum(np.abs(s) ** 2))
    if em <= 0.0 or es <= 0.0:
        return math.nan
    return 10.0 * math.log10(em / es)


# ---------------------------------------------------------------------------------------
# Reading the measurements


@dataclass
class MeasuredCase:
    """One case of a measurement file: its name, configuration keys and rows."""

    name: str
    keys: dict[str, Any]
    rows: list[dict[str, Any]] = field(default_factory=list)


def read_measurements(path: str | Path) -> tuple[str, list[MeasuredCase]]:
    """Reads a measurement CSV; returns its format and cases. ConfigError (file, line,
    column, rule, value) for a bad file."""
    path = Path(path)
    label = str(path)
    columns, raw_rows = read_csv_rows(path)
    if not columns:
        raise ConfigError(label, "", "is empty (needs a header row)")
    data_columns = {c for c in columns if not config_key(c) and c != "case"}
    kind = None
    for name, (required, optional) in _COLUMNS.items():
        if data_columns == required or (required <= data_columns <= required | optional):
            kind = name
    if kind is None:
        raise ConfigError(
            label,
            "header",
            "columns must be one of the documented formats: (a) sound_power_db "
            "[uncertainty_db]; (b) frequency_hz, sound_power_db; (c) frequency_hz, span, "
            "position_along_mm, position_across_mm, velocity_real_m_per_s, "
            "velocity_imag_m_per_s (plus case and dotted configuration keys)",
            ", ".join(columns),
        )
    text_columns = {"case", "span"}
    cases: dict[str, MeasuredCase] = {}
    for line, raw in enumerate(raw_rows, start=2):
        row: dict[str, Any] = {}
        for column in data_columns:
            value = (raw.get(column) or "").strip()
            if column in text_columns:
                if not value:
                    raise ConfigError(label, f"line {line}: {column}", "must not be empty")
                row[column] = value
                continue
            if column == "uncertainty_db" and value == "":
                row[column] = None
                continue
            try:
                number = float(value)
            except ValueError:
                raise ConfigError(
                    label, f"line {line}: {column}", "must be a number", value
                ) from None
            if not math.isfinite(number):
                raise ConfigError(label, f"line {line}: {column}", "must be finite", value)
            if column in ("uncertainty_db", "frequency_hz") and number <= 0:
                raise ConfigError(label, f"line {line}: {column}", "must be > 0", number)
            row[column] = number
        name = (raw.get("case") or "").strip() or "1"
        keys = {c: parse_key_value(raw[c]) for c in columns if config_key(c) and raw.get(c)}
        case = cases.setdefault(name, MeasuredCase(name, keys))
        if keys != case.keys:
            raise ConfigError(
                label, f"line {line}", f"case {name!r}: configuration keys differ between its rows"
            )
        case.rows.append(row)
    if not cases:
        raise ConfigError(label, "", "has no data rows")
    if kind == SOUND_POWER:
        for case in cases.values():
            if len(case.rows) != 1:
                raise ConfigError(label, "case", "needs one row per case in format (a)", case.name)
    return kind, list(cases.values())


# ---------------------------------------------------------------------------------------
# Comparing


def _case_config(base: dict[str, Any], case: MeasuredCase, source: str, overrides=None):
    data = apply_values(base, {**case.keys, **(overrides or {})})
    return validate_config(data, f"{source} case {case.name}")


def compare_sound_power(
    label: str,
    base: dict[str, Any],
    cases: Sequence[MeasuredCase],
    *,
    jobs: int | None = 1,
    cache_dir: Path | None = None,
) -> list[dict[str, Any]]:
    """Format (a): one row per case, simulated against measured sound power."""
    records = run_cases(
        label, base, [c.keys for c in cases], outputs="simulation", cache_dir=cache_dir, jobs=jobs
    )
    rows = []
    for case, record in zip(cases, records, strict=True):
        measured = case.rows[0]["sound_power_db"]
        uncertainty = case.rows[0].get("uncertainty_db")
        simulated = None if record.error else record.outputs.get("total_sound_power_db")
        difference = None if simulated is None else simulated - measured
        rows.append(
            {
                "case": case.name,
                **case.keys,
                "frequency_hz": record.outputs.get("analysis_frequency_hz"),
                "simulated_db": simulated,
                "measured_db": measured,
                "uncertainty_db": uncertainty,
                "difference_db": difference,
                "within_uncertainty": None
                if difference is None or uncertainty is None
                else abs(difference) <= uncertainty,
                "error": record.error or "",
            }
        )
    return rows


def predicted_lines(report: dict[str, Any], low_hz: float, high_hz: float) -> list[dict]:
    """Spectral lines the layout predicts in [low, high]: meshing harmonics and each
    span's axially moving string modes (n f1_moving)."""
    lines = []
    mesh = report["meshing_frequency_hz"]
    k = 1
    while k * mesh <= high_hz * (1 + 1e-12):
        if k * mesh >= low_hz:
            lines.append({"line": f"meshing x{k}", "frequency_hz": k * mesh})
        k += 1
    for s in report["spans"]:
        f1 = s["frequencies_moving_hz"][0]
        n = 1
        while n * f1 <= high_hz * (1 + 1e-12):
            if n * f1 >= low_hz:
                lines.append(
                    {"line": f"span {s['from']}->{s['to']} mode {n}", "frequency_hz": n * f1}
                )
            n += 1
    return sorted(lines, key=lambda item: item["frequency_hz"])


def compare_spectrum(
    report: dict[str, Any],
    frequency_hz: Sequence[float],
    level_db: Sequence[float],
    *,
    tolerance_pct: float = 3.0,
    peak_prominence_db: float = 3.0,
) -> list[dict[str, Any]]:
    """Format (b) for one case: each predicted line matched or missed, each measured peak
    near no line unexplained."""
    from scipy.signal import find_peaks

    f = np.asarray(frequency_hz, dtype=float)
    level = np.asarray(level_db, dtype=float)
    order = np.argsort(f)
    f, level = f[order], level[order]
    peaks, _ = find_peaks(level, prominence=peak_prominence_db)
    peak_f = f[peaks]
    rows = []
    used = set()
    for line in predicted_lines(report, float(f[0]), float(f[-1])):
        target = line["frequency_hz"]
        near = [
            int(i) for i in np.flatnonzero(np.abs(peak_f - target) <= tolerance_pct / 100 * target)
        ]
        best = min(near, key=lambda i: abs(peak_f[i] - target)) if near else None
        if best is not None:
            used.add(best)
        rows.append(
            {
                "kind": "line",
                "line": line["line"],
                "predicted_hz": target,
                "peak_hz": None if best is None else float(peak_f[best]),
                "peak_db": None if best is None else float(level[peaks[best]]),
                "offset_pct": None
                if best is None
                else float((peak_f[best] - target) / target * 100.0),
                "status": "matched" if best is not None else "missed",
            }
        )
    for i, fp in enumerate(peak_f):
        if i not in used:
            rows.append(
                {
                    "kind": "peak",
                    "line": "",
                    "predicted_hz": None,
                    "peak_hz": float(fp),
                    "peak_db": float(level[peaks[i]]),
                    "offset_pct": None,
                    "status": "unexplained",
                }
            )
    return rows


def simulated_span_field(result, span_name: str, frequency_index: int, along_m, across_m, phase):
    """Simulated complex velocity (engine convention) of one span at measured points:
    linear along the span, the width twist X exp(+i phi (z / width - 1/2))."""
    spans = {s.name: s for s in result.spans}
    span = spans[span_name]
    x = span.velocity_amplitude_m_per_s[frequency_index]
    along = np.asarray(along_m, dtype=float)
    value = np.interp(along, span.position_m, x.real) + 1j * np.interp(
        along, span.position_m, x.imag
    )
    width = result.spec["belt"]["width_m"]
    zeta = np.asarray(across_m, dtype=float) / width - 0.5
    return value * np.exp(1j * phase * zeta)


def compare_vibrometer(
    result, rows: Sequence[dict[str, Any]], source: str, *, width_phase_deg: float = 0.0
) -> list[dict]:
    """Format (c) for one simulated case: MAC and level difference per span and overall
    (``width_phase_deg``: the phase across the width at the case's frequency, the
    radiation model's)."""
    frequencies = np.asarray(result.analysis_frequencies_hz)
    target = rows[0]["frequency_hz"]
    if any(abs(r["frequency_hz"] - target) > 1e-9 * target for r in rows):
        raise ConfigError(source, "frequency_hz", "must be the same on every row of a case")
    index = int(np.argmin(np.abs(frequencies - target)))
    spans = {s.name: s for s in result.spans}
    twist = math.radians(width_phase_deg)
    measured_all, simulated_all = [], []
    out = []
    by_span: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        if r["span"] not in spans:
            raise ConfigError(
                source, "span", "must name a free span (" + ", ".join(spans) + ")", r["span"]
            )
        by_span.setdefault(r["span"], []).append(r)
    for name, points in by_span.items():
        length = spans[name].length_m
        along = np.array([p["position_along_mm"] for p in points]) * 1e-3
        across = np.array([p["position_across_mm"] for p in points]) * 1e-3
        width = result.spec["belt"]["width_m"]
        if along.min() < 0 or along.max() > length * (1 + 1e-9):
            raise ConfigError(
                source, "position_along_mm", f"must lie on span {name} (0 to {length * 1e3:.1f} mm)"
            )
        if across.min() < 0 or across.max() > width * (1 + 1e-9):
            raise ConfigError(
                source, "position_across_mm", f"must lie on the belt (0 to {width * 1e3:.1f} mm)"
            )
        m = np.array([p["velocity_real_m_per_s"] + 1j * p["velocity_imag_m_per_s"] for p in points])
        s = simulated_span_field(result, name, index, along, across, twist)
        measured_all.append(m)
        simulated_all.append(s)
        out.append(_vibrometer_row(name, frequencies[index], m, s))
    out.append(
        _vibrometer_row(
            "all", frequencies[index], np.concatenate(measured_all), np.concatenate(simulated_all)
        )
    )
    return out


def _vibrometer_row(name: str, frequency: float, m: np.ndarray, s: np.ndarray) -> dict:
    return {
        "span": name,
        "frequency_hz": float(frequency),
        "points": int(m.size),
        "mac": mac(m, s),
        "level_difference_db": level_difference_db(m, s),
        "measured_rms_m_per_s": float(np.sqrt(np.mean(np.abs(m) ** 2) / 2)),
        "simulated_rms_m_per_s": float(np.sqrt(np.mean(np.abs(s) ** 2) / 2)),
    }


def compare(
    measured_path: str | Path,
    config_source: str,
    out_dir: str | Path,
    *,
    jobs: int | None = 1,
    tolerance_pct: float = 3.0,
    peak_prominence_db: float = 3.0,
) -> tuple[str, dict[str, list[dict[str, Any]]]]:
    """Compares a measurement file with the model of ``config_source``; writes the
    report tables (CSV and markdown) into ``out_dir``. Returns the format and tables."""
    kind, cases = read_measurements(measured_path)
    label, base = base_data(config_source)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tables: dict[str, list[dict[str, Any]]] = {}
    if kind == SOUND_POWER:
        tables["sound_power"] = compare_sound_power(
            label, base, cases, jobs=jobs, cache_dir=out / "cache"
        )
    elif kind == SPECTRUM:
        rows = []
        for case in cases:
            config = _case_config(base, case, label)
            report = check_layout(config, label)
            for r in compare_spectrum(
                report,
                [p["frequency_hz"] for p in case.rows],
                [p["sound_power_db"] for p in case.rows],
                tolerance_pct=tolerance_pct,
                peak_prominence_db=peak_prominence_db,
            ):
                rows.append({"case": case.name, **r})
        tables["spectrum"] = rows
    else:
        rows = []
        for case in cases:
            extra = list(base.get("acoustics", {}).get("frequencies_hz", []))
            frequency = case.rows[0]["frequency_hz"]
            config = _case_config(
                base, case, label, {"acoustics.frequencies_hz": [*extra, frequency]}
            )
            run = pipeline.run(config, source=label, sound=False)
            result = run.result
            speed = run.layout["belt_speed_m_per_s"]
            options = radiation_options(result, source=label, belt_speed_m_per_s=speed)
            phase = math.degrees(options.width_phase_at(frequency))
            for r in compare_vibrometer(
                result, case.rows, str(measured_path), width_phase_deg=phase
            ):
                rows.append({"case": case.name, **r})
        tables["vibrometer"] = rows
    for name, rows in tables.items():
        columns: list[str] = []
        for row in rows:
            columns += [c for c in row if c not in columns]
        write_csv(out / f"compare_{name}.csv", columns, rows)
        write_text_atomically(
            out / f"compare_{name}.md",
            f"# {name.replace('_', ' ')}: {measured_path} against {label}\n\n"
            + markdown_table(columns, rows),
        )
    return kind, tables
