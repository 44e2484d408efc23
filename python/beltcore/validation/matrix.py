"""``beltcore validate``: the paper's test matrix run through the model, beside its data.

Each case is the built-in layout with the case's preload and crank speed and a parameter
set of the paper's tables (by default the case's Table 6 row, else Table 6's common set);
its sound power is the total the free spans radiate at the meshing frequency, with the
layout's own radiation keys (the rigid plate beneath the paper's rig). The tables:

- ``table6.csv/.md``: case, parameter set, simulated dB (ours), every measured value
  with its uncertainty and source, our difference, the paper's own simulated dB; with
  ``phases`` above 1, each case run again with its belt started at that many offsets
  evenly over a pitch (``simulation.belt_offset_mm``, the drive's initial phase): the
  lowest and highest level of that ensemble and their span, the case's run-to-run spread,
  and a verdict that judges the difference from the measurement against the
  measurement's uncertainty and the spread;
- ``trends.csv/.md``: dB per doubling of speed for each layout and preload (least squares
  on log2 of the speed; the paper measured +4 to +6 dB), the effect of the preload at each
  layout and speed, and each case's smallest separation of a span mode from the meshing
  frequency (the paper: the loudest cases are those where the meshing frequency meets a
  span mode), at the layout stage's static span tensions and, as the run's own span
  tensions move the modes (5-50 % above the static tension in the 18 cases), as the
  meshing frequency's distance from the nearest mode at the running tensions in mode
  spacings, each with its Spearman rank correlation with the level; and dB per +10 mm of
  belt width (the paper measured more than +3 dB) on ``WIDTH_CASES``, the belt 10 mm
  wider in two ways: the radiating strip alone (the case's own simulation radiated from
  a wider strip), and the whole section (a run of a belt whose mass, cord, hinges and
  contact laws grow in proportion to the width);
- ``summary.csv/.md``: mean bias and RMS error against the measurements, ours and the
  paper's own model's (12-18 dB high);
- with ``sensitivity``: ``sensitivity.csv/.md``, each distinct row of Tables 4 and 5 on
  its case, our dB beside the paper's.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from beltcore.cases import CaseRecord, format_cell, markdown_table, run_cases, write_csv
from beltcore.config import REPLACING_KEYS
from beltcore.errors import ConfigError
from beltcore.validation import (
    PARAMETER_KEYS,
    Case,
    PaperData,
    ParameterSet,
    WidthVariant,
    case_config,
    load_paper_data,
    widened_settings,
)


def _case_data(case: Case, parameters: ParameterSet, overrides: dict[str, Any]) -> dict:
    config = case_config(case, parameters, overrides=overrides)
    return config.model_dump(mode="json", exclude_none=True)


def run_matrix(
    data: PaperData,
    runs: Sequence[tuple[Case, ParameterSet]],
    *,
    overrides: dict[str, Any],
    jobs: int | None,
    cache_dir: Path | None,
    progress: Callable[[int, int], None] | None = None,
    run_settings: Sequence[dict[str, Any]] | None = None,
) -> list[CaseRecord]:
    """Simulates (case, parameter set) pairs through the sweep machinery; ``run_settings``
    (one mapping per run) are dotted settings applied after ``overrides``."""
    extra = run_settings or [{}] * len(runs)
    cases = [
        _case_data(case, params, {**overrides, **more})
        for (case, params), more in zip(runs, extra, strict=True)
    ]
    # run_cases applies dotted values to one base mapping; here each case is a whole
    # configuration, so the "values" replace the top-level tables.
    values = [{key: table for key, table in case.items()} for case in cases]
    return run_cases(
        "validate",
        {},
        values,
        outputs="simulation",
        cache_dir=cache_dir,
        jobs=jobs,
        progress=progress,
        labels=[f"{case.name} ({params.name})" for case, params in runs],
    )


def _db(record: CaseRecord) -> float | None:
    return None if record.error else record.outputs.get("total_sound_power_db")


def _spread(ours: float | None, ensemble: Sequence[CaseRecord]) -> dict[str, Any]:
    """The phase ensemble's columns: its lowest and highest level with offset 0's run
    among them, their span (None without an ensemble or where a run failed)."""
    levels = [_db(r) for r in ensemble]
    if not ensemble or ours is None or any(v is None for v in levels):
        return {"phase_min_db": None, "phase_max_db": None, "phase_spread_db": None}
    low, high = min(ours, *levels), max(ours, *levels)
    return {"phase_min_db": low, "phase_max_db": high, "phase_spread_db": high - low}


def verdict(difference: float | None, uncertainty: float | None, spread: float | None) -> str:
    """One line on a difference from a measurement (dB), judged against the measurement's
    uncertainty and the run-to-run spread over the initial phase (dB, None: unknown)."""
    if difference is None:
        return ""
    margin = (uncertainty or 0.0) + (spread or 0.0)
    which = " + ".join(
        name
        for name, value in (("uncertainty", uncertainty), ("spread", spread))
        if value is not None
    )
    if abs(difference) <= margin:
        return f"agrees: {difference:+.1f} dB within the {which} ({margin:.1f} dB)"
    side = "above" if difference > 0 else "below"
    beyond = abs(difference) - margin
    judged = f" by {beyond:.1f} dB beyond the {which}" if which else ""
    return f"{side}: {difference:+.1f} dB{judged}"


def table6_rows(
    data: PaperData,
    runs: Sequence[tuple[Case, ParameterSet]],
    records: Sequence[CaseRecord],
    ensembles: Sequence[Sequence[CaseRecord]] | None = None,
) -> list[dict[str, Any]]:
    """The Table 6 analogue: one row per (case, measured value); a case the paper gives
    no measurement for has one row with the measured columns empty. ``ensembles``: per
    run, the same case at the other belt offsets (the phase ensemble)."""
    rows = []
    ensembles = ensembles or [[] for _ in runs]
    for (case, params), record, ensemble in zip(runs, records, ensembles, strict=True):
        ours = _db(record)
        spread = _spread(ours, ensemble)
        paper_sim = params.simulated_db if _same_case(params, case) else None
        base = {
            "case": case.name,
            "layout": case.layout,
            "preload_n": case.preload_n,
            "crank_speed_rpm": case.crank_speed_rpm,
            "parameter_set": params.name,
            **params.values(),
            "meshing_frequency_hz": record.outputs.get("meshing_frequency_hz"),
            "simulated_db": ours,
            **spread,
            "paper_simulated_db": paper_sim,
            "error": record.error or next((r.error for r in ensemble if r.error), ""),
        }
        measured = data.measurements_for(case)
        if not measured:
            rows.append(
                {
                    **base,
                    "measured_db": None,
                    "uncertainty_db": None,
                    "measured_source": "",
                    "difference_db": None,
                    "verdict": "",
                    "paper_difference_db": None,
                }
            )
        for m in measured:
            difference = None if ours is None else ours - m.sound_power_db
            rows.append(
                {
                    **base,
                    "measured_db": m.sound_power_db,
                    "uncertainty_db": m.uncertainty_db,
                    "measured_source": m.source,
                    "difference_db": difference,
                    "verdict": verdict(difference, m.uncertainty_db, spread["phase_spread_db"]),
                    "paper_difference_db": None
                    if paper_sim is None
                    else paper_sim - m.sound_power_db,
                }
            )
    return rows


def beside_rows(
    table6: Sequence[dict[str, Any]],
    runs: Sequence[tuple[Case, ParameterSet]],
    records: Sequence[CaseRecord],
    ensembles: Sequence[Sequence[CaseRecord]],
) -> list[dict[str, Any]]:
    """table6's rows with the model run beside the main one (``validate``'s ``beside``):
    its level, its spread over the initial phase, its difference from the measured value
    and its verdict, judged as the main model's are."""
    by_case = {}
    for (case, _), record, ensemble in zip(runs, records, ensembles, strict=True):
        ours = _db(record)
        error = record.error or next((r.error for r in ensemble if r.error), "")
        by_case[case.name] = (ours, _spread(ours, ensemble)["phase_spread_db"], error)
    out = []
    for row in table6:
        level, spread, error = by_case[row["case"]]
        measured = row["measured_db"]
        difference = None if level is None or measured is None else level - measured
        out.append(
            {
                **row,
                "beside_db": level,
                "beside_phase_spread_db": spread,
                "beside_difference_db": difference,
                "beside_verdict": verdict(difference, row["uncertainty_db"], spread),
                "error": row["error"] or (f"beside: {error}" if error else ""),
            }
        )
    return out


def beside_trend_rows(
    trends: Sequence[dict[str, Any]], beside: Sequence[dict[str, Any]]
) -> list[dict[str, Any]]:
    """The trend rows with the model run beside the main one: each trend's value of the
    beside model (``beside_value_db``; None where it has no such row)."""

    def key(row: dict[str, Any]) -> tuple:
        return (row["trend"], row["layout"], row["preload_n"], row["crank_speed_rpm"])

    values = {key(row): row["value_db"] for row in beside}
    return [{**row, "beside_value_db": values.get(key(row))} for row in trends]


def _same_case(params: ParameterSet, case: Case) -> bool:
    return (params.layout, params.preload_n, params.crank_speed_rpm) == case.key()


def trend_rows(
    runs: Sequence[tuple[Case, ParameterSet]], records: Sequence[CaseRecord]
) -> list[dict[str, Any]]:
    """Speed, preload and resonance trends of the simulated sound power."""
    by_key = {}
    for (case, _), record in zip(runs, records, strict=True):
        by_key[case.key()] = (case, record)
    rows: list[dict[str, Any]] = []
    # dB per doubling of speed: least squares of dB on log2(speed), per layout and preload
    groups: dict[tuple[int, float], list[tuple[float, float]]] = {}
    for (layout, t0, n), (_, record) in by_key.items():
        db = _db(record)
        if db is not None:
            groups.setdefault((layout, t0), []).append((n, db))
    for (layout, t0), points in sorted(groups.items()):
        if len({n for n, _ in points}) < 2:
            continue
        x = np.log2([n for n, _ in points])
        y = np.array([db for _, db in points])
        slope = float(np.polyfit(x, y, 1)[0])
        rows.append(
            {
                "trend": "speed_doubling",
                "layout": layout,
                "preload_n": t0,
                "crank_speed_rpm": None,
                "value_db": slope,
                "paper": "+4 to +6 dB per doubling (measured)",
                "detail": f"{len(points)} speeds " + ", ".join(f"{n:g}" for n, _ in points),
            }
        )
    # preload: dB(high) - dB(low) at each layout and speed
    speeds: dict[tuple[int, float], dict[float, float]] = {}
    for (layout, t0, n), (_, record) in by_key.items():
        db = _db(record)
        if db is not None:
            speeds.setdefault((layout, n), {})[t0] = db
    for (layout, n), levels in sorted(speeds.items()):
        if len(levels) < 2:
            continue
        low, high = min(levels), max(levels)
        rows.append(
            {
                "trend": "preload_effect",
                "layout": layout,
                "preload_n": None,
                "crank_speed_rpm": n,
                "value_db": levels[high] - levels[low],
                "paper": "no figure given",
                "detail": f"dB at {high:g} N minus dB at {low:g} N",
            }
        )
    # resonance: loudness against the smallest mode separation from the meshing frequency,
    # at the layout stage's static span tensions and at the run's own span tensions
    loud = [
        (
            case,
            _db(record),
            record.outputs.get("min_abs_separation_pct"),
            record.outputs.get("min_running_mode_offset"),
        )
        for case, record in by_key.values()
        if _db(record) is not None
    ]
    for case, db, sep, offset in sorted(loud, key=lambda item: -item[1]):
        rows.append(
            {
                "trend": "resonance",
                "layout": case.layout,
                "preload_n": case.preload_n,
                "crank_speed_rpm": case.crank_speed_rpm,
                "value_db": db,
                "paper": "loudest where the meshing frequency meets a span mode",
                "detail": f"smallest absolute separation of a span mode {format_cell(sep)} % "
                "(static tensions); at the running tensions "
                f"{format_cell(offset, 2)} mode spacings",
            }
        )
    for trend, column, what in (
        ("resonance_rank_correlation", 2, "dB with absolute separation (static tensions)"),
        (
            "running_resonance_rank_correlation",
            3,
            "dB with the meshing frequency's distance from a span mode at the running tensions",
        ),
    ):
        pairs = [(item[1], item[column]) for item in loud if item[column] is not None]
        if len(pairs) < 3:
            continue
        from scipy.stats import spearmanr

        rho = float(spearmanr([p[0] for p in pairs], [p[1] for p in pairs]).statistic)
        rows.append(
            {
                "trend": trend,
                "layout": None,
                "preload_n": None,
                "crank_speed_rpm": None,
                "value_db": None,
                "paper": "negative expected (louder nearer a mode)",
                "detail": f"Spearman rank correlation, {what}: {format_cell(rho, 2)}",
            }
        )
    return rows


WIDTH_VARIANTS: dict[WidthVariant, str] = {
    "strip": "radiating strip only (acoustics.strip_width_mm; the case's own simulation)",
    "section": "belt of the same construction: mass, cord, hinge and contact stiffness and "
    "damping scaled with the width, default pulley inertias following it, preload held",
}


def width_rows(
    base: Mapping[tuple[int, float, float], CaseRecord],
    width_runs: Sequence[tuple[Case, WidthVariant, float]],
    records: Sequence[CaseRecord],
    step_mm: float,
) -> list[dict[str, Any]]:
    """dB per +10 mm of belt width: (dB of the widened belt - dB of the case) scaled to
    10 mm, for each widened run (case, variant, the case's belt width in mm) beside its
    case's own run."""
    rows = []
    for (case, variant, width_mm), record in zip(width_runs, records, strict=True):
        db0, db1 = _db(base[case.key()]), _db(record)
        value = None if db0 is None or db1 is None else (db1 - db0) * 10.0 / step_mm
        detail = (
            f"{WIDTH_VARIANTS[variant]}; {width_mm:g} -> {width_mm + step_mm:g} mm: "
            f"{format_cell(db0, 2)} -> {format_cell(db1, 2)} dB"
        )
        if record.error:
            detail += f"; failed: {record.error}"
        rows.append(
            {
                "trend": f"width_10mm_{variant}",
                "layout": case.layout,
                "preload_n": case.preload_n,
                "crank_speed_rpm": case.crank_speed_rpm,
                "value_db": value,
                "paper": "more than +3 dB per +10 mm (measured)",
                "detail": detail,
            }
        )
    return rows


def summary_rows(table6: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Mean bias and RMS error against the measurements: over every measured value, and
    over the Table 6 values only (those with a stated uncertainty); ours, the model beside
    it where table6 has one (``beltcore beside``), and the paper's."""
    rows = []
    selections = {
        "all measured values": lambda r: r["measured_db"] is not None,
        "Table 6 values (+-3 dB)": lambda r: r["uncertainty_db"] is not None,
    }
    models = [("beltcore", "difference_db")]
    if table6 and "beside_difference_db" in table6[0]:
        models.append(("beltcore beside", "beside_difference_db"))
    models.append(("paper", "paper_difference_db"))
    for label, keep in selections.items():
        for model, column in models:
            diffs = [r[column] for r in table6 if keep(r) and r[column] is not None]
            rows.append(
                {
                    "model": model,
                    "measurements": label,
                    "count": len(diffs),
                    "mean_bias_db": float(np.mean(diffs)) if diffs else None,
                    "rms_error_db": float(np.sqrt(np.mean(np.square(diffs)))) if diffs else None,
                    "min_difference_db": float(min(diffs)) if diffs else None,
                    "max_difference_db": float(max(diffs)) if diffs else None,
                }
            )
    return rows


def sensitivity_runs(data: PaperData) -> list[tuple[Case, ParameterSet]]:
    """Each distinct row of Tables 4 and 5 (parameters and case), on its case."""
    seen = set()
    runs = []
    cases = {c.key(): c for c in data.cases()}
    for p in data.parameter_set:
        if not p.source.startswith(("Table 4", "Table 5")):
            continue
        key = (p.layout, p.preload_n, p.crank_speed_rpm, *p.values().values())
        if key in seen:
            continue
        seen.add(key)
        runs.append((cases[(p.layout, p.preload_n, p.crank_speed_rpm)], p))
    return runs


def sensitivity_rows(
    data: PaperData, runs: Sequence[tuple[Case, ParameterSet]], records: Sequence[CaseRecord]
) -> list[dict[str, Any]]:
    rows = []
    for (case, params), record in zip(runs, records, strict=True):
        # the experimental column of the table the row comes from, else Table 6's value
        table = params.source.split(",")[0]  # "Table 4" or "Table 5"
        found = data.measurements_for(case)
        same = [m for m in found if table in m.source or "Tables 4 and 5" in m.source]
        chosen = (same or [m for m in found if m.uncertainty_db] or [None])[0]
        rows.append(
            {
                "case": case.name,
                "parameter_set": params.name,
                "source": params.source,
                **params.values(),
                "simulated_db": _db(record),
                "paper_simulated_db": params.simulated_db,
                "measured_db": None if chosen is None else chosen.sound_power_db,
                "measured_source": "" if chosen is None else chosen.source,
                "error": record.error or "",
            }
        )
    return rows


TABLE6_COLUMNS = [
    "case",
    "layout",
    "preload_n",
    "crank_speed_rpm",
    "parameter_set",
    *PARAMETER_KEYS,
    "meshing_frequency_hz",
    "simulated_db",
    "phase_min_db",
    "phase_max_db",
    "phase_spread_db",
    "measured_db",
    "uncertainty_db",
    "measured_source",
    "difference_db",
    "verdict",
    "paper_simulated_db",
    "paper_difference_db",
    "error",
]
TREND_COLUMNS = ["trend", "layout", "preload_n", "crank_speed_rpm", "value_db", "paper", "detail"]
# With a model beside the main one (validate's ``beside``): after the main model's columns.
BESIDE_COLUMNS = ["beside_db", "beside_phase_spread_db", "beside_difference_db", "beside_verdict"]
BESIDE_TREND_COLUMNS = ["beside_value_db"]
SUMMARY_COLUMNS = [
    "model",
    "measurements",
    "count",
    "mean_bias_db",
    "rms_error_db",
    "min_difference_db",
    "max_difference_db",
]
SENSITIVITY_COLUMNS = [
    "case",
    "parameter_set",
    "source",
    *PARAMETER_KEYS,
    "simulated_db",
    "paper_simulated_db",
    "measured_db",
    "measured_source",
    "error",
]


def write_table(out: Path, name: str, columns: Sequence[str], rows, title: str) -> None:
    from beltcore.files import write_text_atomically

    write_csv(out / f"{name}.csv", columns, rows)
    write_text_atomically(
        out / f"{name}.md", f"# {title}\n\n" + markdown_table(columns, rows, fine=PARAMETER_KEYS)
    )


WIDTH_CASES = ("L3-350N-2000rpm",)  # the loudest measured case (Table 6)
MAX_PHASES = 64  # belt offsets per case in the phase ensemble


def _by_case(records: Sequence[CaseRecord], cases: int, each: int) -> list[list[CaseRecord]]:
    """A phase ensemble's records, `each` per case in the cases' order, by case."""
    return [list(records[i * each : (i + 1) * each]) for i in range(cases)]


def validate(
    out_dir: str | Path,
    *,
    case_names: Sequence[str] | None = None,
    parameter_set: str | None = None,
    settle_revolutions: float | None = None,
    record_revolutions: float | None = None,
    jobs: int | None = 1,
    sensitivity: bool = False,
    settings: Mapping[str, Any] | None = None,
    progress: Callable[[int, int], None] | None = None,
    width_case_names: Sequence[str] | None = None,
    width_step_mm: float = 10.0,
    phases: int = 1,
    beside: Mapping[str, Any] | None = None,
) -> dict[str, list[dict[str, Any]]]:
    """Runs the matrix (or the named cases), writes the tables into ``out_dir`` and
    returns their rows by table name. ``settings`` (dotted configuration keys) apply to
    every case after its parameter set: a model variant run through the whole matrix;
    the tables show the values used and name the settings in their titles.

    The width trend takes each of ``width_case_names`` (default: those of
    ``WIDTH_CASES`` among the cases run; each must be among them) with the belt
    ``width_step_mm`` wider in two ways (:func:`beltcore.validation.widened_settings`):
    the radiating strip alone (the case's own simulation, radiated again) and the whole
    section (a run of its own).

    ``phases`` above 1 runs each case again at ``phases - 1`` more belt offsets evenly
    over a pitch (``simulation.belt_offset_mm``; offset 0 is the case's own run), for
    table6's phase ensemble columns and verdict.

    ``beside`` (dotted configuration keys, applied after ``settings``): a second model
    run over the same cases, with the same phase ensemble, and shown beside the main one
    (e.g. ``{"belt.model": "paper"}`` beside ``settings={"belt.model": "land"}``): table6
    gains its level, spread, difference and verdict (``BESIDE_COLUMNS``), the trends its
    value of each trend. It may not set the parameter sets' keys."""
    if not (isinstance(phases, int) and 1 <= phases <= MAX_PHASES):
        raise ConfigError("validate", "--phases", f"must be an integer in 1..{MAX_PHASES}", phases)
    data = load_paper_data()
    cases = [data.case(n) for n in case_names] if case_names else data.cases()
    fixed = data.parameter(parameter_set) if parameter_set else None
    settings = dict(settings or {})
    varied = {f"{table}.{field}": key for key, (table, field) in PARAMETER_KEYS.items()}
    changed = {varied[k]: v for k, v in settings.items() if k in varied}
    if sensitivity and any(k in varied or k in REPLACING_KEYS for k in settings):
        key = next(k for k in settings if k in varied or k in REPLACING_KEYS)
        raise ConfigError(
            "validate", "--set", "cannot set a parameter the sensitivity runs vary", key
        )

    beside = dict(beside or {})
    for key in beside:
        if key in varied:
            raise ConfigError("validate", "--beside", "cannot set a key of the parameter sets", key)

    def with_settings(params: ParameterSet) -> ParameterSet:
        if not changed:
            return params
        return params.model_copy(update={**changed, "name": f"{params.name} + --set"})

    runs = [(case, with_settings(fixed or data.default_parameters(case))) for case in cases]
    overrides: dict[str, Any] = dict(settings)
    if settle_revolutions is not None:
        overrides["simulation.settle_revolutions"] = settle_revolutions
    if record_revolutions is not None:
        overrides["simulation.record_revolutions"] = record_revolutions
    sens_runs = sensitivity_runs(data) if sensitivity else []
    if case_names and sens_runs:
        wanted = {c.key() for c in cases}
        sens_runs = [(c, p) for c, p in sens_runs if c.key() in wanted]
    names_run = [c.name for c in cases]
    if width_case_names is None:
        width_case_names = [n for n in WIDTH_CASES if n in names_run]
    width_runs: list[tuple[Case, WidthVariant, float]] = []  # case, variant, its width
    width_params: list[tuple[Case, ParameterSet]] = []  # the same runs for run_matrix
    width_settings: list[dict[str, Any]] = []
    for name in width_case_names:
        if name not in names_run:
            raise ConfigError("validate", "--width-cases", "must be among the cases run", name)
        case, params = runs[names_run.index(name)]
        config = case_config(case, params, overrides=overrides)
        for variant in WIDTH_VARIANTS:
            width_runs.append((case, variant, config.belt.width_mm))
            width_params.append((case, params))
            width_settings.append(widened_settings(config, width_step_mm, variant))
    phase_runs: list[tuple[Case, ParameterSet]] = []
    phase_settings: list[dict[str, Any]] = []
    for case, params in runs:
        pitch = case_config(case, params, overrides=overrides).belt.pitch_mm
        for k in range(1, phases):
            phase_runs.append((case, params))
            phase_settings.append({"simulation.belt_offset_mm": k * pitch / phases})
    # the model beside: the main runs and their phase ensemble again, with its settings
    beside_runs = [*runs, *phase_runs] if beside else []
    beside_settings = [{**more, **beside} for more in [{}] * len(runs) + phase_settings]
    beside_settings = beside_settings if beside else []
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    records = run_matrix(
        data,
        [*runs, *width_params, *sens_runs, *phase_runs, *beside_runs],
        overrides=overrides,
        jobs=jobs,
        cache_dir=out / "cache",
        progress=progress,
        run_settings=[{}] * len(runs)
        + width_settings
        + [{}] * len(sens_runs)
        + phase_settings
        + beside_settings,
    )
    n_main, n_width, n_sens = len(runs), len(width_runs), len(sens_runs)
    main = records[:n_main]
    wide = records[n_main : n_main + n_width]
    sens = records[n_main + n_width : n_main + n_width + n_sens]
    rest = records[n_main + n_width + n_sens : n_main + n_width + n_sens + len(phase_runs)]
    ensembles = _by_case(rest, n_main, phases - 1)
    base = {case.key(): record for (case, _), record in zip(runs, main, strict=True)}
    tables = {
        "table6": table6_rows(data, runs, main, ensembles),
        "trends": trend_rows(runs, main) + width_rows(base, width_runs, wide, width_step_mm),
    }
    table6_columns, trend_columns = TABLE6_COLUMNS, TREND_COLUMNS
    if beside:
        other = records[len(records) - len(beside_runs) :]
        other_main, other_ensembles = other[:n_main], _by_case(other[n_main:], n_main, phases - 1)
        tables["table6"] = beside_rows(tables["table6"], runs, other_main, other_ensembles)
        tables["trends"] = beside_trend_rows(tables["trends"], trend_rows(runs, other_main))
        at = TABLE6_COLUMNS.index("paper_simulated_db")
        table6_columns = [*TABLE6_COLUMNS[:at], *BESIDE_COLUMNS, *TABLE6_COLUMNS[at:]]
        trend_columns = [*TREND_COLUMNS[:5], *BESIDE_TREND_COLUMNS, *TREND_COLUMNS[5:]]
    tables["summary"] = summary_rows(tables["table6"])
    suffix = ""
    if settings:
        suffix = " (with " + ", ".join(f"{k} = {v!r}" for k, v in settings.items()) + ")"
    if beside:
        suffix += "; beside: " + ", ".join(f"{k} = {v!r}" for k, v in beside.items())
    write_table(
        out,
        "table6",
        table6_columns,
        tables["table6"],
        "Simulated and measured sound power at the meshing frequency (paper Table 6 analogue)"
        + suffix,
    )
    write_table(
        out,
        "trends",
        trend_columns,
        tables["trends"],
        "Trends of the simulated sound power" + suffix,
    )
    write_table(
        out,
        "summary",
        SUMMARY_COLUMNS,
        tables["summary"],
        "Bias and RMS error vs measurements" + suffix,
    )
    if sensitivity:
        tables["sensitivity"] = sensitivity_rows(data, sens_runs, sens)
        write_table(
            out,
            "sensitivity",
            SENSITIVITY_COLUMNS,
            tables["sensitivity"],
            "Sensitivity to the parameters of paper Tables 4 and 5" + suffix,
        )
    return tables
