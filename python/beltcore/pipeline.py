"""The pipeline: a drive's configuration through every stage, in order, in one call.

    layout stage   layout.layout_stage: belt path, preload, span tensions and modes; the
                   resolved SI model spec (run once)
    -> simulation  simulation.simulate_spec: the C++ run() (assembly, static stage, time
                   march with contact events, span sampling)
    -> summary     simulation.summarize: span tensions, pulley speeds and loads, impacts
    -> sound power belt_radiation.sound_power: one boundary element solution per analysis
                   frequency (and from it the report's field plane, when asked for)

The sound power's mesh depends only on the run's static state, so the first analysis
frequency's boundary element matrix is assembled and factorised in a second thread
while the time march runs (``belt_radiation.prepare_radiation``, started from the
engine's assembled hook), on the cores the march (single-threaded) leaves; the results
agree with a solution made after the march to rounding.

The command line and every workflow run a drive through :func:`run` and read its
:class:`Run`; the report renders one; :mod:`beltcore.advice` is the one stage that runs
the drive again (at other speeds and preloads). :func:`run_of_result` takes a saved
result through the stages after the simulation (``beltcore report``).
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from beltcore.belt_radiation import PreparedSolver, SoundPower, prepare_radiation, sound_power
from beltcore.config import DriveFile, parse_config
from beltcore.errors import ConfigError
from beltcore.layout import layout_stage
from beltcore.simulation import Result, simulate_spec, summarize

STAGES = ("layout", "simulation", "summary", "sound power")


@dataclass(frozen=True)
class RunHooks:
    """What a caller may watch during a run: ``stage(name)`` as each of ``STAGES`` begins;
    ``progress(t, t_end)`` from the time march (simulated and end time, s);
    ``simulated(result)`` once the simulation has its result, before the stages after it
    (the command line saves the results file there)."""

    stage: Callable[[str], None] | None = None
    progress: Callable[[float, float], None] | None = None
    simulated: Callable[[Result], None] | None = None


@dataclass(frozen=True)
class Run:
    """A drive through the pipeline: its configuration (``source`` names it in errors),
    the layout report (keys with units), the simulation's result, the run summary (with
    ``acoustics``, the sound power's, when it was computed) and the sound power (None
    when not asked for; its ``field_plane`` when asked for)."""

    config: DriveFile
    source: str
    layout: dict[str, Any]
    result: Result
    summary: dict[str, Any]
    sound: SoundPower | None


def run(
    config: DriveFile,
    *,
    source: str = "<config>",
    config_toml: str = "",
    hooks: RunHooks | None = None,
    sound: bool = True,
    field_plane: bool = False,
    target_n: float | None = None,
    radiation: Mapping[str, Any] | None = None,
) -> Run:
    """Runs a drive through the stages (module notes), the layout stage once.

    ``config_toml``: the configuration's text, kept with the results; ``sound``: compute
    the sound power; ``field_plane``: and the report's field plane with it; ``target_n``:
    the running tension the summary's installation tension aims at (``summarize``);
    ``radiation``: keyword overrides of the radiation options (``sound_power``).
    Raises ConfigError naming `source` for bad input, an infeasible layout or a failed
    time march ("simulation: the integrator failed: ..."); KeyboardInterrupt as it comes.
    """
    hooks = hooks or RunHooks()
    stage = _announcer(hooks)
    stage("layout")
    layout = layout_stage(config, source)
    stage("simulation")
    preparation = _Preparation(layout.report, source, radiation) if sound else None
    try:
        result = simulate_spec(
            config,
            layout.spec,
            source=source,
            config_toml=config_toml,
            progress=hooks.progress,
            assembled=None if preparation is None else preparation.start,
        )
    except RuntimeError as exc:
        raise ConfigError(source, "simulation", f"the integrator failed: {exc}") from None
    if hooks.simulated is not None:
        hooks.simulated(result)
    stage("summary")
    summary = summarize(result, layout.report, target_n=target_n)
    power = None
    if sound:
        stage("sound power")
        power = sound_stage(
            result,
            layout.report,
            source=source,
            field_plane=field_plane,
            prepared=preparation.get(),
            **(radiation or {}),
        )
        summary["acoustics"] = power.summary()
    return Run(config, source, layout.report, result, summary, power)


def run_of_result(
    result: Result,
    *,
    config: DriveFile | None = None,
    source: str = "report",
    hooks: RunHooks | None = None,
) -> Run:
    """A saved result (``load_result``) through the stages after the simulation: the
    layout stage of its configuration, the summary and the sound power with the field
    plane. ``config``: the drive it ran (default: parsed from ``result.config_toml``).
    Raises ConfigError if the result carries no configuration text or ``config`` is not
    its drive."""
    hooks = hooks or RunHooks()
    if config is None:
        if not result.config_toml:
            raise ConfigError(
                source,
                "config_toml",
                "the result carries no configuration text; give the drive it ran "
                "(beltcore report --config FILE, or config= in Python)",
            )
        config = parse_config(result.config_toml, source)
    names = [p.name for p in config.pulley]
    if result.pulley_names and names != list(result.pulley_names):
        raise ConfigError(
            source,
            "config",
            "is not the drive of the result: its pulleys are "
            + ", ".join(names)
            + "; the result's are "
            + ", ".join(result.pulley_names),
        )
    stage = _announcer(hooks)
    stage("layout")
    layout = layout_stage(config, source).report
    stage("summary")
    summary = summarize(result, layout)
    stage("sound power")
    power = sound_stage(result, layout, source=source, field_plane=True)
    summary["acoustics"] = power.summary()
    return Run(config, source, layout, result, summary, power)


class _Preparation:
    """The sound power's first solver, prepared in a thread from a run's static view
    (``start``, the engine's assembled hook) while the time march runs; ``get`` waits for
    it and raises what preparing it raised (a ConfigError for a bad acoustics option, as
    the sound power stage would). A thread that was never started gives None."""

    def __init__(self, layout: dict[str, Any], source: str, radiation: Mapping[str, Any] | None):
        self._layout, self._source, self._radiation = layout, source, dict(radiation or {})
        self._thread: threading.Thread | None = None
        self._outcome: PreparedSolver | BaseException | None = None

    def start(self, static: Result) -> None:
        def prepare() -> None:
            try:
                self._outcome = prepare_radiation(
                    static,
                    source=self._source,
                    belt_speed_m_per_s=self._layout["belt_speed_m_per_s"],
                    **self._radiation,
                )
            except BaseException as exc:  # re-raised by get(), in the caller's thread
                self._outcome = exc

        # A daemon: a run stopped during the march does not wait for the assembly.
        self._thread = threading.Thread(target=prepare, name="beltcore-bem", daemon=True)
        self._thread.start()

    def get(self) -> PreparedSolver | None:
        if self._thread is None:
            return None
        self._thread.join()
        if isinstance(self._outcome, BaseException):
            raise self._outcome
        return self._outcome


def _announcer(hooks: RunHooks) -> Callable[[str], None]:
    """hooks.stage, or a stage hook that does nothing."""
    return hooks.stage or (lambda name: None)


def sound_stage(
    result: Result,
    layout: dict[str, Any],
    *,
    source: str,
    field_plane: bool = False,
    prepared: PreparedSolver | None = None,
    **overrides: Any,
) -> SoundPower:
    """The sound power of a result with its layout report (whose belt speed sizes the
    default elements); with ``field_plane``, the field plane at the analysis frequency
    nearest the meshing frequency (the report's figure 6) from the same solution;
    ``prepared``: the first frequency's solver made from the run's static state
    (``prepare_radiation``)."""
    frequencies = np.asarray(result.analysis_frequencies_hz)
    index = None
    if field_plane and frequencies.size:  # (none: sound_power refuses the result)
        index = int(np.argmin(np.abs(frequencies - layout["meshing_frequency_hz"])))
    return sound_power(
        result,
        source=source,
        belt_speed_m_per_s=layout["belt_speed_m_per_s"],
        field_plane_index=index,
        prepared=prepared,
        **overrides,
    )
