"""Many drives through the pipeline: the cases that sweeps, validation, comparison and
identification run, evaluated in parallel and cached on disk, and the tables they write.

A case is a base configuration mapping (``base_data``) with dotted keys set
(``apply_values``), validated and resolved to the SI model spec; :func:`evaluate` takes
it through the pipeline (``pipeline.run``) and flattens the outputs. Its outputs are
cached as JSON under ``CACHE/<hash>.json``, the hash taken over the resolved spec, the
radiation options, the output kind and the engine's versions
(``beltcore._core.build_info``), so an interrupted sweep resumes where it stopped and a
repeated case is computed once. An entry is checked when read (its own hash and a
checksum of its content): one that is unreadable, empty, truncated, edited or another
case's is reported in a warning line and computed again. Cases that differ only in
their radiation keys (``[acoustics]`` keys the model spec does not carry: rigid plane,
gap, strip, element size, width phase) share one simulation, each with its own sound
power. A case that fails (bad value, infeasible layout, integrator failure) is recorded
with its error and the others go on.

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
import json
import math
import multiprocessing
import os
import signal
import sys
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from beltcore import pipeline
from beltcore.config import DriveFile, parse_toml, read_config_text, resolve_spec, validate_config
from beltcore.errors import ConfigError, show_value
from beltcore.files import atomic_path, write_text_atomically
from beltcore.layout import check_layout
from beltcore.version import __version__

# 2: the running-tension span modes; 3: the peak tooth load between samples; 4: the
# pulleys' engagement impacts and the elastic peak tooth load; 5: the engine's versions
# in the hash, each entry's own hash and checksum in it
CACHE_VERSION = 5
OutputKind = Literal["layout", "simulation"]


# ---------------------------------------------------------------------------------------
# Configuration mappings


def base_data(base: str, folder: Path | None = None) -> tuple[str, dict[str, Any]]:
    """(label, parsed TOML mapping) of a base drive: a path (relative to folder) or a
    built-in layout name."""
    candidate = Path(base)
    if folder is not None and not candidate.is_absolute() and (folder / candidate).is_file():
        candidate = folder / candidate
    label, text = read_config_text(candidate if candidate.is_file() else base)
    return label, parse_toml(text, label)


def apply_values(data: dict[str, Any], values: dict[str, Any]) -> dict[str, Any]:
    """A deep copy of a configuration mapping with dotted keys set."""
    out = copy.deepcopy(data)
    for key, value in values.items():
        set_dotted(out, key, value)
    return out


def set_dotted(data: dict[str, Any], dotted: str, value: Any) -> None:
    """Sets ``a.b.c`` (or ``pulley[2].teeth``) in a nested configuration mapping."""
    parts = dotted.split(".")
    node: Any = data
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        name, index = part, None
        if part.endswith("]") and "[" in part:
            name, _, rest = part.partition("[")
            try:
                index = int(rest[:-1])
            except ValueError:
                raise ConfigError("", dotted, "an index must be an integer", rest[:-1]) from None
        if index is None:
            if last:
                node[name] = value
            else:
                node = node.setdefault(name, {})
            if not isinstance(node, dict) and not last:
                raise ConfigError("", dotted, f"'{name}' is not a table")
            continue
        seq = node.get(name)
        if not isinstance(seq, list) or not 0 <= index < len(seq):
            count = len(seq) if isinstance(seq, list) else 0
            raise ConfigError("", dotted, f"index out of range ({name} has {count} entries)", index)
        if last:
            seq[index] = value
        else:
            node = seq[index]


def config_key(column: str) -> bool:
    """Whether a table column names a configuration key (a dot or a bracket in it:
    ``preload.tension_n``, ``pulley[0].drive.speed_rpm``)."""
    return "." in column or "[" in column


def parse_key_value(text: str) -> Any:
    """A configuration key's value from a table cell: JSON (numbers, lists) or the text."""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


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
    own radiation keys: rigid plane, gap, strip, element size, width phase), through
    the pipeline.

    Raises ConfigError for an infeasible layout or a failed time march.
    """
    out, run = _dynamics(config, outputs, source)
    if run is not None:
        out.update(_radiation(run.result, run.layout, source))
    return out


def _dynamics(
    config: DriveFile, outputs: OutputKind, source: str
) -> tuple[dict, pipeline.Run | None]:
    """The layout-stage outputs, and with ``outputs="simulation"`` the simulation's own
    (everything but the radiation) and its run (without the sound power); (outputs,
    None) for ``"layout"``."""
    if outputs == "layout":
        return layout_outputs(check_layout(config, source)), None
    run = pipeline.run(config, source=source, sound=False)
    out = layout_outputs(run.layout)
    summary = run.summary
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
    return out, run


def _radiation(result: Any, layout: dict[str, Any], source: str) -> dict:
    """The sound power outputs of a result (with its layout report), with its own
    ``[acoustics]`` keys."""
    power = pipeline.sound_stage(result, layout, source=source).summary()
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
    from beltcore import _core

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
    except ConfigError as exc:  # the integrator's failure too (pipeline.run)
        return {"error": str(exc)}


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
        shared, run = _dynamics(configs[0], outputs, members[0][1])
    except ConfigError:
        return [run_task(data, outputs, label) for data, label in members]
    results = []
    for config, (_, label) in zip(configs, members, strict=True):
        own = dataclasses.replace(run.result, acoustics=config.acoustics.model_dump())
        try:
            out = {**shared, **_radiation(own, run.layout, label)}
        except ConfigError as exc:
            results.append({"error": str(exc)})
            continue
        results.append({"outputs": {k: _finite(v) for k, v in out.items()}})
    return results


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


class _WorkerPool:
    """A pool of spawned worker processes (no OpenMP state is forked) that knows its
    workers: the children this process started since the pool was made, from the public
    ``multiprocessing.active_children``, so that an interruption ends them at once."""

    def __init__(self, jobs: int | None):
        self._before = set(multiprocessing.active_children())
        self.executor = cf.ProcessPoolExecutor(
            max_workers=jobs or os.cpu_count() or 1,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_start_worker,
            initargs=(os.getpid(),),
        )

    def end(self) -> None:
        """Ends the pool at once, its running cases too (the run was interrupted): the
        queued cases are cancelled and the workers terminated (as Python 3.14's
        ``terminate_workers`` does), not waited for."""
        workers = [p for p in multiprocessing.active_children() if p not in self._before]
        self.executor.shutdown(wait=False, cancel_futures=True)
        for process in workers:
            process.terminate()
        for process in workers:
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
            pool = _WorkerPool(min(jobs or os.cpu_count() or 1, len(tasks)))
            try:
                futures = {
                    pool.executor.submit(
                        run_shared_task, [todo[d] for d in digests], outputs
                    ): digests
                    for digests in tasks
                }
                for future in cf.as_completed(futures):
                    store_task(futures[future], future.result())
            except BaseException:
                pool.end()
                raise
            pool.executor.shutdown()

    for record in records:
        if record.hash in done_results:
            result = done_results[record.hash]
            record.outputs = result.get("outputs", {})
            record.error = result.get("error")
    return records


# ---------------------------------------------------------------------------------------
# Tables


def write_csv(path: Path, columns: Sequence[str], rows: Sequence[dict[str, Any]]) -> None:
    """A CSV table, written atomically; None is an empty cell."""
    with atomic_path(path) as tmp, tmp.open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        for row in rows:
            writer.writerow(["" if row.get(c) is None else row.get(c) for c in columns])


def format_cell(value: Any, digits: int = 1) -> str:
    """A table cell: a float with `digits` decimals, empty for None or a non-finite one."""
    if value is None:
        return ""
    if isinstance(value, float):
        return "" if not math.isfinite(value) else f"{value:.{digits}f}"
    return str(value)


def markdown_table(
    columns: Sequence[str], rows: Sequence[dict[str, Any]], *, fine: Collection[str] = ()
) -> str:
    """A markdown table: floats with 1 decimal (the ``_db`` and ``_hz`` columns too, but
    ``uncertainty_db`` whole), those of the columns in `fine` with 3."""
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for row in rows:
        cells = []
        for c in columns:
            value = row.get(c)
            digits = 3 if c in fine else 1
            if isinstance(value, float) and (c.endswith("_db") or c.endswith("_hz")):
                digits = 1 if c != "uncertainty_db" else 0
            cells.append(format_cell(value, digits).replace("|", "/"))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
