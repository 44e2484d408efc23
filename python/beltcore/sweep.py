"""Parameter sweeps: many variants of one drive, evaluated in parallel, cached on disk.

A sweep file (TOML) names a base drive, fixed overrides and the parameters to vary by
dotted configuration key, on a grid or a Latin hypercube::

    base = "paper-layout-3"          # built-in layout or TOML path (relative to this file)
    outputs = "simulation"           # or "layout": layout-stage outputs only (no dynamics)
    method = "grid"                  # or "latin-hypercube" (scipy.stats.qmc)
    samples = 24                     # latin-hypercube: number of cases
    seed = 1                         # latin-hypercube: seed (deterministic)

    [set]                            # fixed overrides, dotted keys
    "simulation.record_revolutions" = 0.5

    [[parameter]]
    key = "preload.tension_n"
    values = [150.0, 250.0, 350.0]   # grid: these values; or low/high/count

    [[parameter]]
    key = "belt.bending_stiffness_nmm_per_deg"
    low = 5.0
    high = 20.0
    count = 4                        # grid: count values from low to high (latin: low/high)

Each case is the base configuration with ``set`` and the case's values applied, run
through the pipeline and cached on disk by :func:`beltcore.cases.run_cases` (its notes
give the cache and the outputs, units in their names). A sweep of more than
``DEFAULT_MAX_CASES`` cases is refused before any work (``run_sweep``'s ``max_cases``,
``beltcore sweep --max-cases``).
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from beltcore.cases import (
    CaseRecord,
    OutputKind,
    apply_values,
    base_data,
    run_cases,
    write_csv,
)
from beltcore.errors import ConfigError
from beltcore.files import atomic_path, read_toml_model

# More cases than this are refused before any work (a grid of 1e9 values would never end).
DEFAULT_MAX_CASES = 10_000


# ---------------------------------------------------------------------------------------
# Sweep files


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class SweepParameter(_Strict):
    """``[[parameter]]``: one varied key."""

    key: str = Field(min_length=1, description="Dotted configuration key (required).")
    values: list[Any] | None = Field(None, min_length=1, description="Grid: the values.")
    low: float | None = Field(None, description="Lower bound (grid with count, or latin).")
    high: float | None = Field(None, description="Upper bound (grid with count, or latin).")
    count: int | None = Field(None, ge=1, description="Grid: values from low to high.")

    @model_validator(mode="after")
    def _range(self) -> SweepParameter:
        if self.values is None:
            if self.low is None or self.high is None:
                raise ValueError("give values, or low and high")
            if not (math.isfinite(self.low) and math.isfinite(self.high)) or self.high < self.low:
                raise ValueError(f"high must be >= low (got low {self.low:g}, high {self.high:g})")
        return self

    def grid_values(self) -> list[Any]:
        if self.values is not None:
            return list(self.values)
        if self.count is None:
            raise ValueError("count: required for a grid over low..high")
        if self.count == 1:
            return [self.low]
        step = (self.high - self.low) / (self.count - 1)
        return [self.low + i * step for i in range(self.count)]


class SweepFile(_Strict):
    base: str = Field(description="Built-in layout name or TOML path (required).")
    outputs: OutputKind = "simulation"
    method: Literal["grid", "latin-hypercube"] = "grid"
    samples: int | None = Field(None, ge=1)
    seed: int = 0
    set: dict[str, Any] = Field(default_factory=dict)
    parameter: list[SweepParameter] = Field(min_length=1)

    @model_validator(mode="after")
    def _method(self) -> SweepFile:
        keys = [p.key for p in self.parameter]
        if len(set(keys)) != len(keys):
            raise ValueError("parameter: keys must be unique")
        if self.method == "latin-hypercube":
            if self.samples is None:
                raise ValueError("samples: required for method 'latin-hypercube'")
            for p in self.parameter:
                if p.low is None or p.high is None:
                    raise ValueError(f"parameter {p.key!r}: latin-hypercube needs low and high")
        else:
            for p in self.parameter:
                if p.values is None and p.count is None:
                    raise ValueError(f"parameter {p.key!r}: a grid over low..high needs count")
        return self

    def case_count(self) -> int:
        """The number of cases, known without making them: the grid's product of value
        counts, or the Latin hypercube's samples."""
        if self.method == "latin-hypercube":
            return self.samples or 0
        return math.prod(
            len(p.values) if p.values is not None else p.count or 0 for p in self.parameter
        )

    def check_case_count(self, source: str, max_cases: int) -> None:
        """Raises ConfigError if the sweep has more than `max_cases` cases, before any is
        made: the message gives the count and how to lower it or raise the limit."""
        count = self.case_count()
        if count <= max_cases:
            return
        if self.method == "latin-hypercube":
            key, what, lower = "samples", "the Latin hypercube", "lower samples"
        else:
            key, what, lower = "parameter", "the grid", "give fewer values or a lower count"
        raise ConfigError(
            source,
            key,
            f"{what} must have at most {max_cases} cases: {lower}, or raise the limit with "
            "--max-cases",
            count,
        )


def load_sweep(path: str | Path) -> tuple[SweepFile, Path]:
    """Reads a sweep file; returns it and the folder its relative paths refer to."""
    return read_toml_model(path, SweepFile, "sweep")


def sweep_cases(sweep: SweepFile) -> list[dict[str, Any]]:
    """The cases of a sweep: one mapping of dotted key -> value each, in a fixed order."""
    if sweep.method == "grid":
        columns = [p.grid_values() for p in sweep.parameter]
        return [
            dict(zip((p.key for p in sweep.parameter), combo, strict=True))
            for combo in itertools.product(*columns)
        ]
    from scipy.stats import qmc

    sampler = qmc.LatinHypercube(d=len(sweep.parameter), seed=sweep.seed)
    unit = sampler.random(sweep.samples)
    return [
        {p.key: p.low + float(row[j]) * (p.high - p.low) for j, p in enumerate(sweep.parameter)}
        for row in unit.tolist()
    ]


# ---------------------------------------------------------------------------------------
# The sweep's tables


def records_table(records: Sequence[CaseRecord]) -> tuple[list[str], list[dict[str, Any]]]:
    """Columns and rows of a sweep table: case, status, error, cached, hash, inputs
    (dotted keys), outputs (sorted by name)."""
    input_keys: list[str] = []
    output_keys: set[str] = set()
    for r in records:
        for k in r.inputs:
            if k not in input_keys:
                input_keys.append(k)
        output_keys.update(r.outputs)
    columns = ["case", "status", "error", "cached", "hash", *input_keys, *sorted(output_keys)]
    rows = []
    for r in records:
        row: dict[str, Any] = {
            "case": r.index,
            "status": "failed" if r.error else "ok",
            "error": r.error or "",
            "cached": r.cached,
            "hash": r.hash or "",
        }
        for k in input_keys:
            value = r.inputs.get(k)
            row[k] = json.dumps(value) if isinstance(value, (list, dict)) else value
        for k in output_keys:
            row[k] = r.outputs.get(k)
        rows.append(row)
    return columns, rows


def write_parquet(path: Path, columns: Sequence[str], rows: Sequence[dict[str, Any]]) -> None:
    """A Parquet table (pyarrow), written atomically."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    data = {}
    for c in columns:
        values = [row.get(c) for row in rows]
        numbers = [v for v in values if v is not None and not isinstance(v, (str, bool))]
        all_numbers = numbers and len(numbers) == sum(v is not None for v in values)
        if all_numbers and any(isinstance(v, float) for v in numbers):
            values = [None if v is None else float(v) for v in values]
        data[c] = values
    table = pa.table(data)
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def run_sweep(
    sweep_path: str | Path,
    out_dir: str | Path,
    *,
    jobs: int | None = None,
    client: Any = None,
    progress: Callable[[int, int], None] | None = None,
    max_cases: int = DEFAULT_MAX_CASES,
    warn: Callable[[str], None] | None = None,
) -> list[CaseRecord]:
    """Runs a sweep file: writes ``OUT/sweep.csv`` and ``OUT/sweep.parquet``, caching each
    case under ``OUT/cache/``. Returns the records. Raises ConfigError, before any work,
    for a sweep of more than ``max_cases`` cases; ``warn`` as in ``run_cases``."""
    sweep, folder = load_sweep(sweep_path)
    sweep.check_case_count(str(sweep_path), max_cases)
    label, data = base_data(sweep.base, folder)
    data = apply_values(data, sweep.set)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    records = run_cases(
        label,
        data,
        sweep_cases(sweep),
        outputs=sweep.outputs,
        cache_dir=out / "cache",
        jobs=jobs,
        client=client,
        progress=progress,
        warn=warn,
    )
    columns, rows = records_table(records)
    write_csv(out / "sweep.csv", columns, rows)
    write_parquet(out / "sweep.parquet", columns, rows)
    return records
