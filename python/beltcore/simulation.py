"""Dynamics from Python: run the C++ engine on a configuration, keep and save its results.

The HDF5 results file (``Result.save``, ``load_result``) holds, in SI units, the datasets
that ``DATASETS`` describes (name, path, axes, unit, dtype, description; from the engine's
table, ``beltcore._core.result_datasets()``; docs/results.md lists them). Arrays are numpy
arrays with those shapes; a span's complex amplitudes are complex here, stored in the file
with a trailing axis of two (real, imaginary).

Attributes: ``config_toml`` (the configuration as given), ``acoustics_json`` (its
``[acoustics]`` table with defaults filled in), ``model_spec_json`` (the
resolved SI spec), ``solver_json`` (solver statistics), ``settle_s``,
``static_tension_n``, ``beltcore_version``, ``contact_kinds``, ``onset_points``.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from beltcore import _core
from beltcore.config import DriveFile, parse_config, read_config_text, resolve_spec
from beltcore.errors import from_core
from beltcore.files import atomic_path

# The results file's datasets, from the engine's table (cpp/include/beltcore/pipeline/
# result_datasets.hpp): the time march's record (the optional ones absent from files of
# earlier versions: loaded when present; the onset record's rows are onsets, not samples),
# and each span group's.
DATASETS = tuple(_core.result_datasets())
ARRAYS = tuple(d["name"] for d in DATASETS if d["kind"] == "result" and not d["optional"])
OPTIONAL_ARRAYS = tuple(d["name"] for d in DATASETS if d["kind"] == "result" and d["optional"])
# contact_force_n's kinds (its last axis) and the onset record's contact points' names, the
# engine's (ContactOutput, ContactPoint).
CONTACT_KINDS = _core.CONTACT_KINDS
ONSET_POINTS = _core.CONTACT_POINTS
SPAN_ARRAYS = tuple(d["name"] for d in DATASETS if d["kind"] == "span")
COMPLEX_SPAN_ARRAYS = tuple(
    d["name"] for d in DATASETS if d["kind"] == "span" and d["dtype"] == "complex128"
)
# The results file's filters, as the C++ writer's (cpp/src/io/results_h5.cpp): the
# datasets the engine's table marks ``deflate`` (mostly zeros or small integers) are byte
# shuffled, then deflated at level 1; the dense time series are stored as they are.
COMPRESSION = {"compression": "gzip", "compression_opts": 1, "shuffle": True}
DEFLATED = frozenset(d["name"] for d in DATASETS if d["kind"] == "result" and d["deflate"])


def _filters(name: str, data: np.ndarray) -> dict[str, Any]:
    """h5py's create_dataset keywords for a dataset: chunked (an empty record
    contiguous, as the C++ writer leaves it: HDF5 cannot chunk a dataset of no rows),
    deflated where the table says so."""
    if not data.size:
        return {}
    return COMPRESSION if name in DEFLATED else {"chunks": True}


@dataclass
class SpanProbes:
    """One free span's probes (SI; shapes in the module docstring, amplitudes complex)."""

    from_pulley: str
    to_pulley: str
    length_m: float
    arrays: dict[str, np.ndarray]

    def __getattr__(self, name: str) -> np.ndarray:
        arrays = self.__dict__.get("arrays", {})
        if name in arrays:
            return arrays[name]
        raise AttributeError(name)

    @property
    def name(self) -> str:
        return f"{self.from_pulley}->{self.to_pulley}"


@dataclass
class Result:
    """A simulation's sampled results (SI; shapes in the module docstring)."""

    arrays: dict[str, np.ndarray]
    spec: dict[str, Any]
    config_toml: str
    solver: dict[str, Any]
    settle_s: float
    static_tension_n: float
    pulley_names: list[str] = field(default_factory=list)
    spans: list[SpanProbes] = field(default_factory=list)
    analysis_frequencies_hz: np.ndarray = field(default_factory=lambda: np.zeros(0))
    # The run's [acoustics] table as validated (every key, defaults filled in): the
    # radiation stage reads its options here, also for a run made from a config object.
    acoustics: dict[str, Any] = field(default_factory=dict)

    def __getattr__(self, name: str) -> np.ndarray:
        arrays = self.__dict__.get("arrays", {})
        if name in arrays:
            return arrays[name]
        raise AttributeError(name)

    def save(self, path: str | Path) -> None:
        """Writes the HDF5 results file (through a temporary name, then renamed)."""
        import h5py

        with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
            for name in ARRAYS + tuple(n for n in OPTIONAL_ARRAYS if n in self.arrays):
                data = self.arrays[name]
                f.create_dataset(name, data=data, **_filters(name, data))
            f.attrs["config_toml"] = self.config_toml
            f.attrs["model_spec_json"] = json.dumps(self.spec)
            f.attrs["solver_json"] = json.dumps(self.solver)
            f.attrs["settle_s"] = self.settle_s
            f.attrs["static_tension_n"] = self.static_tension_n
            f.attrs["acoustics_json"] = json.dumps(self.acoustics)
            f.attrs["beltcore_version"] = _core.build_info()["beltcore_version"]
            f.attrs["contact_kinds"] = ",".join(CONTACT_KINDS)
            f.attrs["onset_points"] = ",".join(ONSET_POINTS)
            frequencies = self.analysis_frequencies_hz
            f.create_dataset(
                "analysis_frequencies_hz",
                data=frequencies,
                **_filters("analysis_frequencies_hz", frequencies),
            )
            group = f.create_group("spans")
            for i, span in enumerate(self.spans):
                g = group.create_group(str(i))
                g.attrs["from"] = span.from_pulley
                g.attrs["to"] = span.to_pulley
                g.attrs["length_m"] = span.length_m
                for name in SPAN_ARRAYS:
                    data = span.arrays[name]
                    if name in COMPLEX_SPAN_ARRAYS:
                        data = np.stack([data.real, data.imag], axis=-1)
                    g.create_dataset(name, data=data, **_filters(name, data))


PEAK_ARRAYS = ("contact_force_peak_n", "contact_peak_pulley")


def _sampled_peaks(force: np.ndarray, pulley: np.ndarray) -> dict[str, np.ndarray]:
    """The peak arrays of a results file written before they existed: each tooth's total
    at the samples alone, with the pulley of its largest kind."""
    strongest = np.take_along_axis(pulley, force.argmax(axis=2)[..., None], axis=2)[..., 0]
    total = force.sum(axis=2)
    return {
        "contact_force_peak_n": total,
        "contact_peak_pulley": np.where(total > 0.0, strongest, -1).astype(np.int8),
    }


def load_result(path: str | Path) -> Result:
    """Reads a results file written by ``Result.save``."""
    import h5py

    with h5py.File(path, "r") as f:
        arrays = {name: f[name][()] for name in ARRAYS if name not in PEAK_ARRAYS}
        if all(name in f for name in PEAK_ARRAYS):
            arrays.update({name: f[name][()] for name in PEAK_ARRAYS})
        else:  # written before the peaks existed
            arrays.update(_sampled_peaks(arrays["contact_force_n"], arrays["contact_pulley"]))
        arrays.update({name: f[name][()] for name in OPTIONAL_ARRAYS if name in f})
        spec = json.loads(f.attrs["model_spec_json"])
        spans = []
        for i in range(len(f["spans"])):
            g = f["spans"][str(i)]
            span_arrays = {name: g[name][()] for name in SPAN_ARRAYS}
            for name in COMPLEX_SPAN_ARRAYS:
                pair = span_arrays[name]
                span_arrays[name] = pair[..., 0] + 1j * pair[..., 1]
            spans.append(
                SpanProbes(
                    str(g.attrs["from"]),
                    str(g.attrs["to"]),
                    float(g.attrs["length_m"]),
                    span_arrays,
                )
            )
        return Result(
            arrays=arrays,
            spec=spec,
            config_toml=str(f.attrs["config_toml"]),
            solver=json.loads(f.attrs["solver_json"]),
            settle_s=float(f.attrs["settle_s"]),
            static_tension_n=float(f.attrs["static_tension_n"]),
            pulley_names=[p["name"] for p in spec["pulley"]],
            spans=spans,
            analysis_frequencies_hz=f["analysis_frequencies_hz"][()],
            acoustics=json.loads(f.attrs.get("acoustics_json", "{}")),
        )


def simulate(
    drive: DriveFile | str | Path,
    *,
    progress: Callable[[float, float], None] | None = None,
) -> Result:
    """Simulates a drive (a configuration, a TOML path or a built-in layout name).

    The GIL is released while the engine runs; Ctrl-C stops it with KeyboardInterrupt.
    Raises ConfigError for bad input and RuntimeError if the integrator fails.
    """
    if isinstance(drive, DriveFile):
        config, source, text = drive, "<config>", ""
    else:
        source, text = read_config_text(drive)
        config = parse_config(text, source)
    spec = resolve_spec(config, source)
    return simulate_spec(config, spec, source=source, config_toml=text, progress=progress)


def simulate_spec(
    config: DriveFile,
    spec: dict[str, Any],
    *,
    source: str = "<config>",
    config_toml: str = "",
    progress: Callable[[float, float], None] | None = None,
    assembled: Callable[[Result], None] | None = None,
) -> Result:
    """Simulates the model spec resolved from ``config`` (``resolve_spec``, or the layout
    stage's ``Layout.spec``); ``config_toml``: the configuration's text, kept with the
    results; ``assembled(static)``: called once before the time march with the run's
    static view (:func:`static_view`). As :func:`simulate` otherwise (ConfigError naming
    `source`)."""
    hook = None
    if assembled is not None:
        hook = lambda raw: assembled(static_view(config, spec, raw))  # noqa: E731
    try:
        raw = _core.simulate(json.dumps(spec), progress, hook)
    except _core.InputError as exc:
        raise from_core(exc, source) from None
    return _result(
        config,
        spec,
        raw,
        SPAN_ARRAYS,
        arrays={name: raw[name] for name in ARRAYS + OPTIONAL_ARRAYS},
        config_toml=config_toml,
        solver=dict(raw["stats"]),
        settle_s=float(raw["settle_s"]),
    )


def _result(
    config: DriveFile, spec: dict[str, Any], raw: dict[str, Any], span_arrays, **fields: Any
) -> Result:
    """A Result of the engine's output `raw` (static tension, spans with their pulleys,
    length and `span_arrays`) with the spec's pulley names and frequencies and `fields`."""
    names = [p["name"] for p in spec["pulley"]]
    spans = [
        SpanProbes(
            names[s["from_pulley"]],
            names[s["to_pulley"]],
            float(s["length_m"]),
            {name: np.asarray(s[name]) for name in span_arrays},
        )
        for s in raw["spans"]
    ]
    return Result(
        spec=spec,
        static_tension_n=float(raw["static_tension_n"]),
        pulley_names=names,
        spans=spans,
        acoustics=config.acoustics.model_dump(),
        analysis_frequencies_hz=np.asarray(spec["acoustics"]["analysis_frequencies_hz"]),
        **fields,
    )


def static_view(config: DriveFile, spec: dict[str, Any], raw: dict[str, Any]) -> Result:
    """A run's static state as a Result without records: its spans carry only their
    static lines (start_m, end_m, normal), its arrays none; spec, static tension,
    acoustics and analysis frequencies as the finished result's. ``raw``: what the
    engine's assembled hook gives (static_tension_n; spans with from_pulley, to_pulley,
    length_m, start_m, end_m, normal)."""
    lines = ("start_m", "end_m", "normal")
    return _result(config, spec, raw, lines, arrays={}, config_toml="", solver={}, settle_s=0.0)


def _impacts(result: Result, layout: dict[str, Any], duration_s: float) -> list[dict[str, Any]]:
    """Per pulley, the teeth's strikes on it over the record (``onset_strike``: a tooth
    coming into contact after being clear of that pulley): strikes per tooth passage (the
    meshing frequency times the record's length), the median and largest closing speed,
    and the paper's eq. 1 estimate of that speed (toothed pulleys). None where the
    results have no onset record (files from before it) or the record has no length."""
    eq1 = [p.get("impact_velocity_mm_per_s") for p in layout["pulleys"]]
    names = (
        "impacts_per_tooth_passage",
        "impact_speed_median_mm_per_s",
        "impact_speed_max_mm_per_s",
    )
    if "onset_strike" not in result.arrays or not duration_s > 0.0:
        return [{**dict.fromkeys(names), "impact_speed_eq1_mm_per_s": e} for e in eq1]
    strike = result.onset_strike == 1
    passages = layout["meshing_frequency_hz"] * duration_s
    out = []
    for j, estimate in enumerate(eq1):
        speeds = result.onset_speed_m_per_s[strike & (result.onset_pulley == j)] * 1e3
        out.append(
            {
                "impacts_per_tooth_passage": float(speeds.size / passages),
                "impact_speed_median_mm_per_s": float(np.median(speeds)) if speeds.size else None,
                "impact_speed_max_mm_per_s": float(speeds.max()) if speeds.size else None,
                "impact_speed_eq1_mm_per_s": estimate,
            }
        )
    return out


def running_tension(
    spans: list[dict[str, Any]], static_n: float, target_n: float | None
) -> dict[str, Any]:
    """The running tension against the static (installation) tension, N.

    ``running_mean_n``: the spans' mean running tensions averaged; ``offset_n``: that less
    the static tension. ``installation_for_n``: the static tension that makes the spans
    run at ``target_n`` on average (default: the static tension itself), to first order:
    ``target_n - offset_n``, the offset taken as this run's (it grows with the tension
    itself by a few per cent of the difference; a preload sweep gives it exactly).
    """
    means = [s["tension_mean_n"] for s in spans if s["tension_mean_n"] is not None]
    if not means:
        return dict.fromkeys(("running_mean_n", "offset_n", "target_n", "installation_for_n"))
    running = float(np.mean(means))
    target = static_n if target_n is None else float(target_n)
    offset = running - static_n
    return {
        "running_mean_n": running,
        "offset_n": offset,
        "target_n": target,
        "installation_for_n": target - offset,
    }


def running_tension_sentence(summary: dict[str, Any]) -> str | None:
    """The summary's running tension against the static one, for a reader (None without
    span tensions)."""
    t = summary["tension"]
    if t["running_mean_n"] is None:
        return None
    return (
        f"The spans run at {t['running_mean_n']:.1f} N on average, {t['offset_n']:+.1f} N "
        f"from the static tension {summary['static_tension_n']:.1f} N; to run at "
        f"{t['target_n']:.1f} N, install at about {t['installation_for_n']:.1f} N (first "
        "order: this run's offset; a preload sweep gives it exactly)."
    )


def summarize(
    result: Result, layout: dict[str, Any], target_n: float | None = None
) -> dict[str, Any]:
    """The run summary: span tensions, pulley speeds and loads, peak tooth load, solver.

    ``layout`` is the layout report of the same drive (``check_layout``): its static
    spans classify the joints. A joint belongs to a span while its tooth lies within
    5 mm of the span's static line, between its ends. ``target_n``: the running tension
    (N, the spans' mean) whose installation tension the summary's ``tension`` gives
    (default: the static tension); see ``running_tension``.
    """
    state = result.tooth_state
    xy = state[:, :, :2] * 1e3  # mm
    cord = result.cord_force_n
    spans = []
    for s in layout["spans"]:
        a, b = np.array(s["start_mm"]), np.array(s["end_mm"])
        d = b - a
        length = float(np.hypot(*d))
        t = d / length
        rel = xy - a
        along = rel @ t
        across = rel[..., 0] * t[1] - rel[..., 1] * t[0]
        mask = (np.abs(across) < 5.0) & (along > 0.1 * length) & (along < 0.9 * length)
        count = mask.sum(axis=1)
        mean_per_sample = np.where(
            count > 0, (cord * mask).sum(axis=1) / np.maximum(count, 1), np.nan
        )
        valid = mean_per_sample[~np.isnan(mean_per_sample)]
        spans.append(
            {
                "from": s["from"],
                "to": s["to"],
                "tension_layout_n": s["tension_n"],
                "tension_mean_n": float(valid.mean()) if valid.size else None,
                "tension_p2p_n": float(valid.max() - valid.min()) if valid.size else None,
            }
        )
    speed = result.pulley_speed_rad_per_s
    duration = float(result.time_s[-1] - result.time_s[0]) if result.time_s.size > 1 else 0.0
    impacts = _impacts(result, layout, duration)
    pulleys = []
    for j, name in enumerate(result.pulley_names):
        w = np.abs(speed[:, j])
        mean = float(w.mean())
        hub = np.hypot(result.hub_force_n[:, j, 0], result.hub_force_n[:, j, 1])
        pulleys.append(
            {
                "name": name,
                "mean_speed_rpm": mean * 30.0 / np.pi,
                "speed_fluctuation_pct": float((w.max() - w.min()) / mean * 100.0)
                if mean > 0
                else 0.0,
                "torque_mean_nm": float(result.pulley_torque_n_m[:, j].mean()),
                "hub_force_mean_n": float(hub.mean()),
                **impacts[j],
            }
        )
    solver = dict(result.solver)
    solver["simulated_s"] = float(result.settle_s + duration)
    return {
        "pulleys": pulleys,
        "spans": spans,
        "tension": running_tension(spans, result.static_tension_n, target_n),
        "peak_tooth_load_n": float(result.contact_force_peak_n.max()),
        "peak_tooth_load_elastic_n": float(result.contact_force_elastic_peak_n.max())
        if "contact_force_elastic_peak_n" in result.arrays
        else None,
        "static_tension_n": result.static_tension_n,
        "solver": solver,
    }
