"""``beltcore identify SPEC.toml``: fit model parameters to measured data by least squares.

An identification file (TOML)::

    base = "my-drive.toml"           # built-in layout or TOML path (relative to this file)
    outputs = "layout"               # or "simulation": which model outputs are needed
    observations = "observed.csv"    # relative to this file
    jobs = 1                         # parallel cases per evaluation (default 1)
    diff_step = 0.05                 # finite-difference step, share of each bound range
                                     # (default 1e-6 for layout outputs, 0.05 for simulation)
    max_evaluations = 60             # model evaluations at most (default 100)

    [[parameter]]
    key = "belt.mass_per_length_kg_per_m"
    low = 0.05
    high = 0.30
    initial = 0.10                   # default: the middle of [low, high]

The observations CSV has one row per observed number: configuration-key columns (names
with a dot or bracket, as in ``beltcore compare``) giving the row's conditions, then
``output`` (the name of a model output, as ``beltcore sweep`` writes it, e.g.
``static_tension_n`` or ``span[crank->cam].f1_hz``), ``value`` (in that output's unit),
``uncertainty`` (same unit, > 0) and ``set``: ``calibration`` (fitted) or ``holdout``
(only predicted, to check the fit); empty means calibration.

The fit minimises sum ((model - value) / uncertainty)^2 over the calibration rows with
``scipy.optimize.least_squares`` (trust region reflective, within the bounds), the
parameters scaled to [0, 1] on their bounds; every model evaluation goes through the
sweep machinery (``run_cases``), so equal cases are computed once. Layout outputs are
smooth in the parameters, so the Jacobian comes from steps of 1e-6 of each range and the
fit converges to 1e-12. A simulation's outputs are not smooth at that scale (a small
change moves every contact event, and the dB of a run moves by its own scatter), so for
them the steps are 5 % of each range and the fit stops at 1e-3 (scaled) in the parameters
or the cost. The report gives the
fitted values, their standard errors from the Jacobian (cov = s^2 (J^T J)^-1 with
s^2 = chi^2 / (m - n), m calibration rows, n parameters; unscaled when m = n) and the
normalised RMS residual of the calibration and the hold-out rows separately.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from beltcore.cases import base_data, config_key, parse_key_value, run_cases, write_csv
from beltcore.errors import ConfigError
from beltcore.files import read_csv_rows, read_toml_model, write_text_atomically
from beltcore.layout import format_table


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class IdentifyParameter(_Strict):
    key: str = Field(min_length=1)
    low: float = Field(allow_inf_nan=False)
    high: float = Field(allow_inf_nan=False)
    initial: float | None = Field(None, allow_inf_nan=False)

    @model_validator(mode="after")
    def _bounds(self) -> IdentifyParameter:
        if not self.high > self.low:
            raise ValueError(f"high must be > low (got low {self.low:g}, high {self.high:g})")
        if self.initial is not None and not self.low <= self.initial <= self.high:
            raise ValueError(f"initial must lie within [low, high] (got {self.initial:g})")
        return self

    def start(self) -> float:
        return 0.5 * (self.low + self.high) if self.initial is None else self.initial


class IdentifyFile(_Strict):
    base: str
    outputs: Literal["layout", "simulation"] = "layout"
    observations: str
    jobs: int = Field(1, ge=1)
    diff_step: float | None = Field(None, gt=0, le=0.25)
    max_evaluations: int = Field(100, ge=1)
    parameter: list[IdentifyParameter] = Field(min_length=1)

    def step_and_tolerance(self) -> tuple[float, float]:
        """Finite-difference step (share of each range) and the stopping tolerance."""
        smooth = self.outputs == "layout"
        step = self.diff_step if self.diff_step is not None else (1e-6 if smooth else 0.05)
        return step, 1e-12 if smooth else 1e-3


@dataclass(frozen=True)
class Observation:
    line: int
    conditions: dict[str, Any]
    output: str
    value: float
    uncertainty: float
    set: str


def load_identify(path: str | Path) -> tuple[IdentifyFile, Path]:
    return read_toml_model(path, IdentifyFile, "identify")


def read_observations(path: Path) -> list[Observation]:
    """Reads the observations CSV; ConfigError naming file, line, column and value."""
    label = str(path)
    columns, raw_rows = read_csv_rows(path)
    required = {"output", "value", "uncertainty"}
    other = {c for c in columns if not config_key(c)} - required - {"set", "case"}
    if not required <= set(columns) or other:
        raise ConfigError(
            label,
            "header",
            "needs output, value, uncertainty (and optional set, case, dotted configuration keys)",
            ", ".join(columns),
        )
    out = []
    for line, raw in enumerate(raw_rows, start=2):
        numbers = {}
        for column in ("value", "uncertainty"):
            text = (raw.get(column) or "").strip()
            try:
                numbers[column] = float(text)
            except ValueError:
                raise ConfigError(
                    label, f"line {line}: {column}", "must be a number", text
                ) from None
            if not math.isfinite(numbers[column]):
                raise ConfigError(label, f"line {line}: {column}", "must be finite", text)
        if not numbers["uncertainty"] > 0:
            raise ConfigError(
                label, f"line {line}: uncertainty", "must be > 0", numbers["uncertainty"]
            )
        which = (raw.get("set") or "").strip() or "calibration"
        if which not in ("calibration", "holdout"):
            raise ConfigError(label, f"line {line}: set", "must be calibration or holdout", which)
        output = (raw.get("output") or "").strip()
        if not output:
            raise ConfigError(label, f"line {line}: output", "must name a model output")
        conditions = {c: parse_key_value(raw[c]) for c in columns if config_key(c) and raw.get(c)}
        out.append(
            Observation(line, conditions, output, numbers["value"], numbers["uncertainty"], which)
        )
    if not any(o.set == "calibration" for o in out):
        raise ConfigError(label, "set", "needs at least one calibration row")
    return out


def identify(spec_path: str | Path, out_dir: str | Path | None = None) -> dict[str, Any]:
    """Runs an identification file; returns (and with ``out_dir`` writes) the report:
    ``parameters`` (key, initial, fitted, standard_error, low, high), ``calibration`` and
    ``holdout`` (rows, rms_normalised_residual), ``observations`` (each with its model
    value and residual), ``evaluations`` and the optimiser's ``status`` and ``message``."""
    from scipy.optimize import least_squares

    spec, folder = load_identify(spec_path)
    label, base = base_data(spec.base, folder)
    observations = read_observations(folder / spec.observations)
    params = spec.parameter
    low = np.array([p.low for p in params])
    span = np.array([p.high - p.low for p in params])
    evaluations = 0

    def model(u: np.ndarray, rows: list[Observation]) -> np.ndarray:
        nonlocal evaluations
        x = low + np.clip(u, 0.0, 1.0) * span
        values = {p.key: float(v) for p, v in zip(params, x, strict=True)}
        cases = [{**o.conditions, **values} for o in rows]
        records = run_cases(label, base, cases, outputs=spec.outputs, jobs=spec.jobs)
        evaluations += 1
        out = np.empty(len(rows))
        for i, (o, r) in enumerate(zip(rows, records, strict=True)):
            if r.error:
                raise ConfigError(
                    str(spec_path), "identify", f"observation on line {o.line} failed: {r.error}"
                )
            if r.outputs.get(o.output) is None:
                known = ", ".join(sorted(r.outputs))
                raise ConfigError(
                    str(spec_path),
                    f"line {o.line}: output",
                    f"is not a model output ({known})",
                    o.output,
                )
            out[i] = r.outputs[o.output]
        return out

    calibration = [o for o in observations if o.set == "calibration"]
    holdout = [o for o in observations if o.set == "holdout"]
    value = np.array([o.value for o in calibration])
    sigma = np.array([o.uncertainty for o in calibration])
    u0 = (np.array([p.start() for p in params]) - low) / span
    step, tolerance = spec.step_and_tolerance()
    fit = least_squares(
        lambda u: (model(u, calibration) - value) / sigma,
        u0,
        bounds=(np.zeros(len(params)), np.ones(len(params))),
        method="trf",
        diff_step=step,
        x_scale=1.0,
        xtol=tolerance,
        ftol=tolerance,
        gtol=1e-12,
        max_nfev=spec.max_evaluations,
    )
    fitted = low + fit.x * span
    m, n = len(calibration), len(params)
    chi2 = float(np.sum(fit.fun**2))
    scale = chi2 / (m - n) if m > n else 1.0
    try:
        covariance = np.linalg.inv(fit.jac.T @ fit.jac) * scale
        errors = np.sqrt(np.maximum(np.diag(covariance), 0.0)) * span
    except np.linalg.LinAlgError:
        errors = np.full(n, math.nan)

    rows = []
    for group, name in ((calibration, "calibration"), (holdout, "holdout")):
        if not group:
            continue
        predicted = model(fit.x, group)
        for o, y in zip(group, predicted, strict=True):
            rows.append(
                {
                    "line": o.line,
                    "set": name,
                    **o.conditions,
                    "output": o.output,
                    "value": o.value,
                    "uncertainty": o.uncertainty,
                    "model": float(y),
                    "normalised_residual": float((y - o.value) / o.uncertainty),
                }
            )

    def rms(name: str) -> float | None:
        r = [row["normalised_residual"] for row in rows if row["set"] == name]
        return float(np.sqrt(np.mean(np.square(r)))) if r else None

    report = {
        "parameters": [
            {
                "key": p.key,
                "initial": p.start(),
                "fitted": float(v),
                "standard_error": float(e),
                "low": p.low,
                "high": p.high,
                "at_bound": bool(abs(u) < 1e-9 or abs(u - 1) < 1e-9),
            }
            for p, v, e, u in zip(params, fitted, errors, fit.x, strict=True)
        ],
        "calibration": {"rows": len(calibration), "rms_normalised_residual": rms("calibration")},
        "holdout": {"rows": len(holdout), "rms_normalised_residual": rms("holdout")},
        "chi2": chi2,
        "observations": rows,
        "evaluations": evaluations,
        "status": int(fit.status),
        "message": str(fit.message),
    }
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        write_text_atomically(out / "identify.json", json.dumps(report, indent=2) + "\n")
        columns: list[str] = []
        for row in rows:
            columns += [c for c in row if c not in columns]
        write_csv(out / "identify_observations.csv", columns, rows)
    return report


def format_identify(report: dict[str, Any]) -> str:
    lines = format_table(
        ["parameter", "initial", "fitted", "std_error", "low", "high"],
        [
            [
                p["key"],
                f"{p['initial']:.6g}",
                f"{p['fitted']:.6g}" + (" (at bound)" if p["at_bound"] else ""),
                f"{p['standard_error']:.3g}",
                f"{p['low']:.6g}",
                f"{p['high']:.6g}",
            ]
            for p in report["parameters"]
        ],
    )
    for name in ("calibration", "holdout"):
        part = report[name]
        value = part["rms_normalised_residual"]
        shown = "-" if value is None else f"{value:.3f}"
        lines.append(f"{name}: {part['rows']} rows, RMS normalised residual {shown}")
    lines.append(f"{report['evaluations']} model evaluations; {report['message']}")
    return "\n".join(lines)
