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

Each case is the base configuration with ``set`` and the case's values applied, validated
and resolved to the SI model spec; its outputs are cached as JSON under
``CACHE/<hash>.json``, the hash taken over the resolved spec, the radiation options, the
output kind and the engine's versions (``beltcore._core.build_info``), so an interrupted
sweep resumes where it stopped and a repeated case is computed once. An entry is checked
when read (its own hash and a checksum of its content): one that is unreadable, empty,
truncated, edited or another case's is reported in a warning line and computed again.
Cases that differ only in their radiation keys (``[acoustics]`` keys the model spec does
not carry: rigid plane, gap, strip, element size, width phase) share one simulation,
each with its own sound power. A case that fails (bad value, infeasible layout,
integrator failure) is recorded with its error and the sweep goes on. A sweep of more
than ``DEFAULT_MAX_CASES`` cases is refused before any work (``run_sweep``'s
``max_cases``, ``beltcore sweep --max-cases``).

Outputs (units in the names): ``meshing_frequency_hz``, ``belt_speed_m_per_s``,
``static_tension_n``, ``min_abs_separation_pct`` (smallest |separation| of a span mode from
the meshing frequency), and per span ``span[FROM->TO].length_mm``, ``.tension_n``,
``.f1_hz``, ``.f1_moving_hz``, ``.separation_pct``; with ``outputs = "simulation"`` also
``span[..].tension_mean_n``, ``.tension_p2p_n``, ``.sound_power_db`` (at the first analysis
frequency), ``.f1_running_hz`` (the axially moving string's first mode at the running
tension ``tension_mean_n``) and ``.running_mode_offset`` (how far the meshing frequency
lies from the nearest mode n f1_running, in mode spacings: 0 on a mode, 0.5 midway),
``min_running_mode_offset`` (the smallest over the spans), ``total_sound_power_db``,
``total_linear_db``, ``total_a_weighted_db``, ``peak_tooth_load_n``,
``peak_tooth_load_elastic_n``, per pulley
``pulley[NAME].impacts_per_tooth_passage`` and ``.impact_speed_median_mm_per_s`` (the
run summary's engagement impacts) and the solver's
``solver.steps``, ``solver.events``, ``solver.wall_s``, ... (all deterministic except the
wall-clock ``solver.wall_s``).
"""

from __future__ import annotations

import concurrent.futures as cf
import copy
import csv
import hashlib
import itertools
import json
import math
import multiprocessing
import os
import signal
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from beltcore.config import DriveFile, parse_toml, read_config_text, resolve_spec, validate_config
from beltcore.errors import ConfigError, show_value
from beltcore.files import atomic_path, read_toml_model, write_text_atomically

# 2: the running-tension span modes; 3: the peak tooth load between samples; 4: the
# pulleys' engagement impacts and the elastic peak tooth load; 5: the engine's versions
# in the hash, each entry's own hash and checksum in it
CACHE_VERSION = 5
# More cases than this are refused before any work (a grid of 1e9 values would never end).
DEFAULT_MAX_CASES = 10_000
OutputKind = Literal["layout", "simulation"]


# ---------------------------------------------------------------------------------------
# Evaluating one configuration


def layout_outputs(report: dict[str, Any]) -> dict[str, Any]:
    """Flat layout-stage outputs of a layout report (units in the names)."""
    out: dict[str, Any] = {
        "meshing_frequency_hz": report["meshing_frequency_hz"],
        "belt_speed_m_per_s": report["belt_speed_m_per_s"],
        "static_tension_n": report["preload_tension_n"],
    }
    resonances = {r["span"]: r for r in report["resonances"]}
    separations = []
    for s in report["spans"]:
        name = f"{s['from']}->{s['to']}"
        prefix = f"span[{name}]"
        out[f"{prefix}.length_mm"] = s["length_mm"]
        out[f"{prefix}.tension_n"] = s["tension_n"]
        out[f"{prefix}.f1_hz"] = s["frequencies_hz"][0]
        out[f"{prefix}.f1_moving_hz"] = s["frequencies_moving_hz"][0]
        r = resonances.get(name)
        sep = r["separation_percent"] if r else None
        out[f"{prefix}.separation_pct"] = sep
        if sep is not None:
            separations.append(abs(sep))
    out["min_abs_separation_pct"] = min(separations) if separations else None
    return out


def running_span_mode(
    length_m: float, tension_n: float, rho_kg_per_m: float, speed_m_per_s: float, forcing_hz: float
) -> tuple[float | None, float | None]:
    """First mode of the axially moving string at the running tension (Hz) and the forcing
    frequency's distance from the nearest mode n f1, in mode spacings (0 to 0.5); None for
    both where the span has no such mode (tension not positive, belt at its critical speed)
    or there is no forcing."""
    from beltcore import _core

    if not tension_n > 0.0:
        return None, None
    # 0 at or above the critical speed
    f1 = _core.moving_string_frequency_hz(1, length_m, tension_n, rho_kg_per_m, speed_m_per_s)
    if not f1 > 0.0:
        return None, None
    if not forcing_hz > 0.0:
        return f1, None
    ratio = forcing_hz / f1
    return f1, abs(ratio - round(ratio))


def evaluate(config: DriveFile, outputs: OutputKind = "simulation", source: str = "") -> dict:
    """The outputs of one drive: layout stage, and with ``outputs="simulation"`` the
    dynamics, span tensions, solver statistics and sound power (with the configuration's
    own radiation keys: rigid plane, gap, strip, element size, width phase).

    Raises ConfigError for an infeasible layout and RuntimeError if the integrator fails.
    """
    out, result = _dynamics(config, outputs, source)
    if result is not None:
        out.update(_radiation(result, source))
    return out


def _dynamics(config: DriveFile, outputs: OutputKind, source: str) -> tuple[dict, Any]:
    """The layout-stage outputs, and with ``outputs="simulation"`` the simulation's own
    (everything but the radiation) and its result; (outputs, None) for ``"layout"``."""
    from beltcore.layout import check_layout

    report = check_layout(config, source)
    out = layout_outputs(report)
    if outputs == "layout":
        return out, None
    from beltcore.simulation import simulate, summarize

    result = simulate(config)
    summary = summarize(result, report)
    offsets = []
    for s in summary["spans"]:
        prefix = f"span[{s['from']}->{s['to']}]"
        out[f"{prefix}.tension_mean_n"] = s["tension_mean_n"]
        out[f"{prefix}.tension_p2p_n"] = s["tension_p2p_n"]
        f1, offset = running_span_mode(
            out[f"{prefix}.length_mm"] * 1e-3,
            s["tension_mean_n"],
            config.belt.mass_per_length_kg_per_m,
            out["belt_speed_m_per_s"],
            out["meshing_frequency_hz"],
        )
        out[f"{prefix}.f1_running_hz"] = f1
        out[f"{prefix}.running_mode_offset"] = offset
        if offset is not None:
            offsets.append(offset)
    out["min_running_mode_offset"] = min(offsets) if offsets else None
    out["peak_tooth_load_n"] = summary["peak_tooth_load_n"]
    out["peak_tooth_load_elastic_n"] = summary["peak_tooth_load_elastic_n"]
    for p in summary["pulleys"]:
        for key in ("impacts_per_tooth_passage", "impact_speed_median_mm_per_s"):
            out[f"pulley[{p['name']}].{key}"] = p[key]
    for key, value in summary["solver"].items():
        if isinstance(value, (int, float)):
            out[f"solver.{key}"] = value
    return out, result


def _radiation(result: Any, source: str) -> dict:
    """The sound power outputs of a result, with its own ``[acoustics]`` keys."""
    from beltcore.belt_radiation import sound_power

    power = sound_power(result, source=source).summary()
    out: dict[str, Any] = {"analysis_frequency_hz": power["frequencies_hz"][0]}
    for s in power["spans"]:
        out[f"span[{s['name']}].sound_power_db"] = s["sound_power_db"][0]
    out["total_sound_power_db"] = power["total_sound_power_db"][0]
    out["total_linear_db"] = power["total_linear_db"]
    out["total_a_weighted_db"] = power["total_a_weighted_db"]
    out["bem_faces"] = power["faces"]
    return out


def _finite(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def case_hash(config: DriveFile, outputs: OutputKind) -> str:
    """SHA-256 of what determines a case's outputs: the resolved SI model spec, the
    radiation options (``[acoustics]``, Python-side) and the output kind."""
    return case_hashes(config, outputs)[0]


def _digest(item: dict[str, Any]) -> str:
    """SHA-256 of a mapping's canonical JSON text."""
    text = json.dumps(item, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def case_hashes(config: DriveFile, outputs: OutputKind) -> tuple[str, str]:
    """``case_hash``, and the same without the radiation options: what determines the
    case's simulation. Cases with the same second hash share one simulation. Both cover
    the engine that computes the case: the Python package's version and the C++ core's
    ``build_info`` (its version, Eigen's, SUNDIALS' and the compiler)."""
    from beltcore import __version__, _core

    payload: dict[str, Any] = {
        "cache_version": CACHE_VERSION,
        "beltcore": __version__,
        "engine": _core.build_info(),
        "spec": resolve_spec(config),
        "outputs": outputs,
    }
    simulation = _digest(payload)
    payload["acoustics"] = config.acoustics.model_dump(mode="json")
    return _digest(payload), simulation


def run_task(data: dict[str, Any], outputs: OutputKind, label: str) -> dict[str, Any]:
    """Evaluates one configuration mapping (a worker task: picklable in and out).

    Returns ``{"outputs": {...}}`` or ``{"error": "one line"}``; never raises for a failed
    case (bad value, infeasible layout, integrator failure)."""
    try:
        config = validate_config(data, label)
        return {"outputs": {k: _finite(v) for k, v in evaluate(config, outputs, label).items()}}
    except ConfigError as exc:
        return {"error": str(exc)}
    except RuntimeError as exc:
        return {"error": f"{label}: simulation: the integrator failed: {exc}"}


def run_shared_task(
    members: Sequence[tuple[dict[str, Any], str]], outputs: OutputKind
) -> list[dict[str, Any]]:
    """Evaluates configuration mappings (data, label) that resolve to one model spec and
    differ only in their radiation keys: one simulation, each member's own sound power. A
    member's outputs are those ``run_task`` gives it alone (the wall-clock
    ``solver.wall_s`` aside, shared). If the simulation fails, each member is evaluated
    alone, so that its error names it."""
    if len(members) == 1 or outputs != "simulation":
        return [run_task(data, outputs, label) for data, label in members]
    import dataclasses

    try:
        configs = [validate_config(data, label) for data, label in members]
        shared, result = _dynamics(configs[0], outputs, members[0][1])
    except (ConfigError, RuntimeError):
        return [run_task(data, outputs, label) for data, label in members]
    results = []
    for config, (_, label) in zip(configs, members, strict=True):
        own = dataclasses.replace(result, acoustics=config.acoustics.model_dump())
        try:
            out = {**shared, **_radiation(own, label)}
        except ConfigError as exc:
            results.append({"error": str(exc)})
            continue
        results.append({"outputs": {k: _finite(v) for k, v in out.items()}})
    return results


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


def base_data(base: str, folder: Path | None = None) -> tuple[str, dict[str, Any]]:
    """(label, parsed TOML mapping) of a base drive: a path (relative to folder) or a
    built-in layout name."""
    candidate = Path(base)
    if folder is not None and not candidate.is_absolute() and (folder / candidate).is_file():
        candidate = folder / candidate
    label, text = read_config_text(candidate if candidate.is_file() else base)
    return label, parse_toml(text, label)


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


def apply_values(data: dict[str, Any], values: dict[str, Any]) -> dict[str, Any]:
    """A deep copy of a configuration mapping with dotted keys set."""
    from beltcore.validation import set_dotted

    out = copy.deepcopy(data)
    for key, value in values.items():
        set_dotted(out, key, value)
    return out


# ---------------------------------------------------------------------------------------
# Running many cases


@dataclass
class CaseRecord:
    """One case of a sweep: its inputs, hash, outputs or error, and whether it came from
    the cache."""

    index: int
    inputs: dict[str, Any]
    hash: str | None
    outputs: dict[str, Any] = field(default_factory=dict)
    error: str | None = None
    cached: bool = False


def _cache_file(cache_dir: Path, digest: str) -> Path:
    return cache_dir / f"{digest}.json"


def _cache_entry(digest: str, result: dict[str, Any]) -> dict[str, Any]:
    """A case's cache entry: its result (``outputs`` or ``error``), its own hash and a
    checksum of both, so that a reader can tell it belongs to the case and is whole."""
    entry = {"cache_version": CACHE_VERSION, "hash": digest, **result}
    return {**entry, "checksum": _digest(entry)}


def read_cache_entry(path: Path, digest: str) -> tuple[dict[str, Any] | None, str]:
    """The result stored for the case of hash `digest` at `path`, checked: (result, "")
    for a sound entry, (None, why) for one that cannot be read, is empty, is not whole
    JSON, is of another cache version or another case, or whose checksum does not match
    its content."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        return None, f"cannot be read ({getattr(exc, 'strerror', None) or exc})"
    if not text.strip():
        return None, "is empty"
    try:
        entry = json.loads(text)
    except json.JSONDecodeError as exc:
        return None, f"is not valid JSON ({exc})"
    if not isinstance(entry, dict) or "checksum" not in entry:
        return None, "is not a cache entry"
    if entry.get("cache_version") != CACHE_VERSION:
        return (
            None,
            f"is of cache version {show_value(entry.get('cache_version'))}, not {CACHE_VERSION}",
        )
    if entry.get("hash") != digest:
        return None, f"is the entry of another case (hash {show_value(entry.get('hash'))})"
    checksum = entry.pop("checksum")
    if checksum != _digest(entry):
        return None, "does not match its checksum (edited or damaged)"
    outputs, error = entry.get("outputs"), entry.get("error")
    if not (isinstance(outputs, dict) or isinstance(error, str)):
        return None, "holds neither outputs nor an error"
    return ({"outputs": outputs} if isinstance(outputs, dict) else {"error": error}), ""


def _warn_on_stderr(message: str) -> None:
    print(f"warning: {message}", file=sys.stderr)


def _expected_cost(config: DriveFile) -> float:
    """A case's relative cost for scheduling: simulated time times belt teeth."""
    driver = next((p for p in config.pulley if p.drive is not None), None)
    if driver is None:
        return 0.0
    sim = config.simulation
    revolutions = sim.settle_revolutions + sim.record_revolutions
    return revolutions * 60.0 / driver.drive.speed_rpm * config.belt.teeth


def _start_worker(parent_pid: int) -> None:
    """A pool worker's set-up: Ctrl-C is its parent's to handle (the parent ends its
    workers on any interruption), and on Linux the worker is sent SIGTERM when its parent
    dies, however it dies (SIGKILL too), so no worker outlives its sweep."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        import ctypes

        pr_set_pdeathsig = 1  # <linux/prctl.h>
        ctypes.CDLL(None, use_errno=True).prctl(pr_set_pdeathsig, signal.SIGTERM)
        if os.getppid() != parent_pid:  # the parent died before the prctl
            os._exit(1)


def _pool_submitter(jobs: int | None):
    """A process pool (spawned workers, so no OpenMP state is forked)."""
    workers = jobs or os.cpu_count() or 1
    return cf.ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_start_worker,
        initargs=(os.getpid(),),
    )


def _end_pool(pool: cf.ProcessPoolExecutor) -> None:
    """Ends a pool at once, its running cases too (the sweep was interrupted): the
    queued cases are cancelled and the workers terminated (as Python 3.14's
    ``terminate_workers`` does), not waited for."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(timeout=5.0)


def run_cases(
    label: str,
    data: dict[str, Any],
    cases: Sequence[dict[str, Any]],
    *,
    outputs: OutputKind = "simulation",
    cache_dir: Path | None = None,
    jobs: int | None = None,
    client: Any = None,
    progress: Callable[[int, int], None] | None = None,
    labels: Sequence[str] | None = None,
    warn: Callable[[str], None] | None = None,
) -> list[CaseRecord]:
    """Evaluates cases (dotted-key values over the base mapping ``data``) in parallel.

    ``client``: a dask.distributed Client to submit to; otherwise a local process pool of
    ``jobs`` workers (default: all cores); ``jobs=1`` runs in this process. Results are
    read from and written to ``cache_dir`` (one JSON per case hash) when given; equal cases
    are computed once, and cases differing only in their radiation keys are one task
    (``run_shared_task``: one simulation). ``progress(done, total)`` is called as cases
    finish. ``labels`` name the cases in error messages (default ``LABEL case I``).
    A cache entry that is not sound (``read_cache_entry``) or cannot be written is
    reported by ``warn(message)`` (default: a ``warning:`` line on stderr), and its case
    computed. On an interruption (KeyboardInterrupt, SIGTERM raised as one by the command
    line) the pool's workers are terminated and the dask futures cancelled before it is
    raised again.
    """
    warn = warn or _warn_on_stderr
    records: list[CaseRecord] = []
    todo: dict[str, tuple[dict[str, Any], str]] = {}
    cost: dict[str, float] = {}
    simulations: dict[str, list[str]] = {}  # case hashes by simulation hash
    for i, values in enumerate(cases):
        case_label = labels[i] if labels is not None else f"{label} case {i}"
        record = CaseRecord(index=i, inputs=dict(values), hash=None)
        records.append(record)
        try:
            case_data = apply_values(data, values)
            config = validate_config(case_data, case_label)
            record.hash, simulation = case_hashes(config, outputs)
        except ConfigError as exc:
            record.error = str(exc)
            continue
        if cache_dir is not None:
            path = _cache_file(cache_dir, record.hash)
            if path.exists():
                stored, why = read_cache_entry(path, record.hash)
                if stored is not None:
                    record.outputs = stored.get("outputs", {})
                    record.error = stored.get("error")
                    record.cached = True
                    continue
                warn(f"{path}: the cache entry of {case_label} {why}: computed again")
        if record.hash not in todo:
            todo[record.hash] = (case_data, case_label)
            cost[record.hash] = _expected_cost(config)
            simulations.setdefault(simulation, []).append(record.hash)

    done_results: dict[str, dict[str, Any]] = {}
    total = len(todo)
    finished = 0

    def store(digest: str, result: dict[str, Any]) -> None:
        nonlocal finished
        done_results[digest] = result
        if cache_dir is not None:
            path = _cache_file(cache_dir, digest)
            text = json.dumps(_cache_entry(digest, result)) + "\n"
            try:
                cache_dir.mkdir(parents=True, exist_ok=True)
                write_text_atomically(path, text)
            except OSError as exc:
                warn(f"{path}: the cache entry cannot be written ({exc.strerror or exc})")
        finished += 1
        if progress is not None:
            progress(finished, total)

    if total:
        # One task per simulation (cases differing only in their radiation keys share
        # it), the longest first, so that workers finish together (results are keyed by
        # case, so the order changes nothing else).
        tasks = sorted(simulations.values(), key=lambda digests: -cost[digests[0]])

        def store_task(digests: list[str], results: list[dict[str, Any]]) -> None:
            for digest, result in zip(digests, results, strict=True):
                store(digest, result)

        if client is not None:
            from distributed import as_completed

            futures = {
                client.submit(
                    run_shared_task,
                    [todo[d] for d in digests],
                    outputs,
                    key=f"beltcore-{digests[0]}",
                    pure=False,
                ): digests
                for digests in tasks
            }
            try:
                for future in as_completed(futures):
                    store_task(futures[future], future.result())
            except BaseException:
                client.cancel(list(futures))
                raise
        elif jobs == 1:
            for digests in tasks:
                store_task(digests, run_shared_task([todo[d] for d in digests], outputs))
        else:
            pool = _pool_submitter(min(jobs or os.cpu_count() or 1, len(tasks)))
            try:
                futures = {
                    pool.submit(run_shared_task, [todo[d] for d in digests], outputs): digests
                    for digests in tasks
                }
                for future in cf.as_completed(futures):
                    store_task(futures[future], future.result())
            except BaseException:
                _end_pool(pool)
                raise
            pool.shutdown()

    for record in records:
        if record.hash in done_results:
            result = done_results[record.hash]
            record.outputs = result.get("outputs", {})
            record.error = result.get("error")
    return records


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


def write_csv(path: Path, columns: Sequence[str], rows: Sequence[dict[str, Any]]) -> None:
    """A CSV table, written atomically; None is an empty cell."""
    with atomic_path(path) as tmp, tmp.open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        for row in rows:
            writer.writerow(["" if row.get(c) is None else row.get(c) for c in columns])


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
