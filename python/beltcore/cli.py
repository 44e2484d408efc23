"""The ``beltcore`` command line.

Exit status: 0 on success, 2 on bad input (one line ``error: FILE: key: rule (got VALUE)``,
no traceback unless ``--debug``), 1 on an internal error, 128 + the signal's number when
interrupted (130 for Ctrl-C, 129 for SIGHUP, 143 for SIGTERM; Ctrl-C during a run's
simulation is the error "interrupted: no results written", 2). SIGTERM and SIGHUP are
raised as Ctrl-C's KeyboardInterrupt is, so an interrupted command removes its partial
files and ends a sweep's worker processes.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import signal
import sys
import textwrap
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import tomllib

from beltcore.config import (
    MAX_COORDINATE_MM,
    MAX_FREQUENCY_HZ,
    MAX_HARMONIC_ORDER,
    builtin_layouts,
    load_config,
    read_config_text,
    resolve_spec,
)
from beltcore.errors import ConfigError, from_core, show_value
from beltcore.files import check_output_folder, write_text_atomically
from beltcore.sweep import DEFAULT_MAX_CASES
from beltcore.version import __version__

DEFAULT_LAYOUT = "paper-layout-3"


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised where the signal lands as Ctrl-C's KeyboardInterrupt
    is, so that the same clean-up runs (``files.atomic_path``, ``sweep.run_cases``)."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


@contextlib.contextmanager
def _signals_raised() -> Iterator[None]:
    """SIGTERM and SIGHUP raise Terminated while the command runs (in the main thread,
    where they are still at their default: a SIGHUP that nohup ignores stays ignored)."""

    def terminate(signum: int, frame: object) -> None:
        raise Terminated(signum)

    previous = {}
    if threading.current_thread() is threading.main_thread():
        for signum in (signal.SIGTERM, signal.SIGHUP):
            if signal.getsignal(signum) == signal.SIG_DFL:
                previous[signum] = signal.signal(signum, terminate)
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def _output_path(value: str, key: str = "-o", made: Path | None = None) -> Path:
    """An output file's path, checked before any work: not a folder, and in a folder that
    exists (or is `made`, the command's output folder) and takes a new file."""
    path = Path(value)
    if path.is_dir():
        raise ConfigError(value, key, "is a folder, not a file name")
    folder = path.parent if str(path.parent) else Path(".")
    if made is not None and folder.resolve() == made.resolve():
        return path
    check_output_folder(folder, value, key)  # a file in the way, or no room for a new one
    if not folder.is_dir():
        raise ConfigError(value, key, "its folder does not exist")
    return path


def _add_limits(p: argparse.ArgumentParser) -> None:
    p.add_argument("--memory-limit-mb", type=float, help="override simulation.memory_limit_mb")
    p.add_argument("--step-limit", type=float, help="override simulation.step_limit")


def _with_limits(config, args: argparse.Namespace, source: str):
    from beltcore.config import with_resource_limits

    return with_resource_limits(
        config, source, memory_limit_mb=args.memory_limit_mb, step_limit=args.step_limit
    )


def cmd_check(args: argparse.Namespace) -> int:
    from beltcore.layout import check_layout, format_report

    config = _with_limits(load_config(args.config), args, str(args.config))
    report = check_layout(config, str(args.config))
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(format_report(report, str(args.config)))
    return 0


def cmd_spec(args: argparse.Namespace) -> int:
    from beltcore import _core

    output = _output_path(args.output) if args.output else None
    config = load_config(args.config)
    spec = resolve_spec(config, str(args.config))
    try:
        text = json.dumps(json.loads(_core.normalize_spec(json.dumps(spec))), indent=2) + "\n"
    except _core.InputError as exc:
        raise from_core(exc, str(args.config)) from None
    if output:
        write_text_atomically(output, text)
        print(f"wrote {args.output}", file=sys.stderr)
    else:
        sys.stdout.write(text)
    return 0


def cmd_tension(args: argparse.Namespace) -> int:
    from beltcore import _core

    checks = [
        ("--span-length-mm", args.span_length_mm, MAX_COORDINATE_MM),
        ("--frequency-hz", args.frequency_hz, MAX_FREQUENCY_HZ),
        ("--mass-per-length-kg-per-m", args.mass_per_length_kg_per_m, 100.0),
    ]
    for flag, value, limit in checks:
        if not (value > 0 and value < float("inf")):
            raise ConfigError("tension", flag, "must be a finite number > 0", value)
        if value > limit:
            raise ConfigError("tension", flag, f"must be <= {show_value(limit)}", value)
    if args.mode < 1:
        raise ConfigError("tension", "--mode", "must be >= 1", args.mode)
    if args.mode > MAX_HARMONIC_ORDER:
        raise ConfigError("tension", "--mode", f"must be <= {MAX_HARMONIC_ORDER}", args.mode)
    tension = _core.string_tension_from_frequency(
        args.span_length_mm * 1e-3, args.frequency_hz, args.mass_per_length_kg_per_m, args.mode
    )
    if args.json:
        print(
            json.dumps(
                {
                    "tension_n": tension,
                    "span_length_mm": args.span_length_mm,
                    "frequency_hz": args.frequency_hz,
                    "mode": args.mode,
                    "mass_per_length_kg_per_m": args.mass_per_length_kg_per_m,
                }
            )
        )
    else:
        print(
            f"tension {tension:.1f} N  (span {args.span_length_mm:g} mm, mode {args.mode} at "
            f"{args.frequency_hz:g} Hz, {args.mass_per_length_kg_per_m:g} kg/m; "
            "T = rho (2 l f / n)^2, paper eq. 2)"
        )
    return 0


def _format_summary(summary: dict, title: str) -> str:
    from beltcore.layout import format_table
    from beltcore.simulation import running_tension_sentence

    def num(value: float | None, digits: int) -> str:
        return "-" if value is None else f"{value:.{digits}f}"

    lines = [
        f"Simulation: {title}",
        "",
        f"static tension {summary['static_tension_n']:.1f} N; peak tooth load "
        f"{summary['peak_tooth_load_n']:.1f} N, its elastic part "
        f"{num(summary['peak_tooth_load_elastic_n'], 1)} N",
        "",
    ]
    lines += format_table(
        [
            "pulley",
            "speed_rpm",
            "fluct_%",
            "torque_nm",
            "hub_n",
            "impacts/pass",
            "impact_mm_s",
            "max_mm_s",
            "eq1_mm_s",
        ],
        [
            [
                p["name"],
                num(p["mean_speed_rpm"], 1),
                num(p["speed_fluctuation_pct"], 2),
                num(p["torque_mean_nm"], 3),
                num(p["hub_force_mean_n"], 1),
                num(p["impacts_per_tooth_passage"], 2),
                num(p["impact_speed_median_mm_per_s"], 0),
                num(p["impact_speed_max_mm_per_s"], 0),
                num(p["impact_speed_eq1_mm_per_s"], 0),
            ]
            for p in summary["pulleys"]
        ],
    )
    lines.append(
        "(impacts: a tooth striking the pulley after being clear of it, per tooth passage, "
        "median and largest closing speed; eq1: the paper's estimate)"
    )
    lines.append("")
    lines += format_table(
        ["span", "layout_n", "tension_mean_n", "tension_p2p_n"],
        [
            [
                f"{s['from']}->{s['to']}",
                num(s["tension_layout_n"], 1),
                num(s["tension_mean_n"], 1),
                num(s["tension_p2p_n"], 1),
            ]
            for s in summary["spans"]
        ],
    )
    lines.append("(layout_n: the layout stage's quasi-static span tension)")
    sentence = running_tension_sentence(summary)
    if sentence:
        lines.append(sentence)
    sol = summary["solver"]
    lines.append("")
    lines.append(
        f"solver: {sol['steps']} steps, {sol['events']} events ({sol['reinitialisations']} "
        f"restarts), {sol['jacobian_evaluations']} Jacobians, {sol['simulated_s']:.4f} s "
        f"simulated in {sol['wall_s']:.1f} s"
    )
    if sol.get("static_relaxation_converged") is False:
        lines.append(
            "warning: the static relaxation did not converge "
            f"({sol['static_relaxation_iterations']} iterations, "
            f"{sol['static_relaxation_residual']:.3g} N or N m left): the run started from a "
            "chain not quite at rest"
        )
    if sol.get("static_settled") is False:
        lines.append(
            f"warning: the static stage stopped settling after {sol['static_settle_rounds']} "
            f"rounds, its span tension still changing by {sol['static_settle_change_n']:+.3g} N "
            "a round: the static tension depends on where its sticking points held the chain"
        )
    if "acoustics" in summary:
        lines += ["", *_format_acoustics(summary["acoustics"])]
    return "\n".join(lines)


def _format_acoustics(a: dict) -> list[str]:
    """The sound power table of `beltcore run`: spans by analysis frequency, dB."""
    from beltcore.layout import format_table

    def db(value: float | None) -> str:
        return "-" if value is None else f"{value:.1f}"

    where = (
        f"rigid plane {a['plane_gap_mm']:g} mm below the belt" if a["rigid_plane"] else "free field"
    )
    lines = [
        f"sound power, dB re 1e-12 W ({where}; {a['faces']} boundary elements, {a['bem_s']:.1f} s)"
    ]
    rows = [[s["name"], *(db(v) for v in s["sound_power_db"])] for s in a["spans"]]
    rows.append(["total", *(db(v) for v in a["total_sound_power_db"])])
    lines += format_table(["span", *(f"{f:.1f}_hz" for f in a["frequencies_hz"])], rows)
    lines.append(
        f"sum over the analysis frequencies: linear {db(a['total_linear_db'])} dB, "
        f"A-weighted {db(a['total_a_weighted_db'])} dB(A)"
    )
    return lines


def _add_rerun_budget(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--rerun-budget-s",
        type=float,
        default=20.0,
        help="re-run the drive at each advised preload to predict its sound power when "
        "that is estimated to take at most this many seconds (default 20; 0: never)",
    )


def _check_rerun_budget(args: argparse.Namespace, source: str) -> None:
    budget = args.rerun_budget_s
    if not (budget >= 0 and budget < float("inf")):
        raise ConfigError(source, "--rerun-budget-s", "must be a finite number >= 0", budget)


# The report's stages on its progress bar: the advice's two (resonance map, design
# advice) and the page's two (figures, page).
REPORT_STAGES = 4


def _write_report(run, html_path: Path, *, bar, progress, rerun_budget_s: float) -> None:
    """The design advice of a run, then its report page and figures at html_path;
    ``bar``, ``progress``: a _progress_bar's (None, None when quiet), closed here."""
    from beltcore.advice import advise
    from beltcore.report import write_report

    def stage_progress(offset: int):
        if progress is None:
            return None
        return lambda stage, done, total: progress(offset + done, REPORT_STAGES, stage)

    try:
        advice = advise(run, rerun_budget_s=rerun_budget_s, progress=stage_progress(0))
        files = write_report(run, html_path, advice, progress=stage_progress(2))
    finally:
        if bar is not None:
            bar.close()
    print(
        f"wrote {files.html} and {len(files.figures)} figures in {files.figures[0].parent}",
        file=sys.stderr,
    )


def run_writes_report(args: argparse.Namespace) -> bool:
    """Whether `beltcore run` writes report.html: --report / --no-report, and by default
    when no configuration is given (the paper's layout 3)."""
    return args.report if args.report is not None else args.config is None


def cmd_run(args: argparse.Namespace) -> int:
    from beltcore import pipeline

    out_dir = _out_dir(args.output)
    if args.summary_json:
        _output_path(args.summary_json, "--summary-json", made=out_dir)
    report = run_writes_report(args)
    config_name = args.config if args.config is not None else DEFAULT_LAYOUT
    source = str(config_name)
    _check_rerun_budget(args, source)
    target = args.running_tension_n
    if target is not None and not (0.0 < target < float("inf")):
        raise ConfigError(source, "--running-tension-n", "must be a finite number > 0", target)
    config = _with_limits(load_config(config_name), args, source)
    bar = None
    stage_now = ""

    def stage(name: str) -> None:
        nonlocal bar, stage_now
        stage_now = name
        if name == "simulation" and not args.quiet:
            from tqdm import tqdm

            bar = tqdm(
                total=1.0,
                unit="run",
                desc="simulating",
                file=sys.stderr,
                bar_format="{desc} {percentage:3.0f}%|{bar}| {postfix}",
                disable=None,  # off when stderr is not a terminal (logs get no bar)
            )

    def progress(t: float, t_end: float) -> None:
        if bar is not None:
            bar.n = min(1.0, t / t_end)
            bar.set_postfix_str(f"t = {t * 1e3:.1f} of {t_end * 1e3:.1f} ms")
            bar.refresh()

    def save(result) -> None:
        # The results file first, before the slower stages after the simulation.
        nonlocal stage_now
        stage_now = "saving"
        if bar is not None:
            bar.close()
        from beltcore.report import remove_report

        path = out_dir / "results.h5"
        # A report left from an earlier run would show other results than the new file's.
        stale = out_dir / "report.html"
        if remove_report(stale) and not report:
            print(f"removed {stale}: it was the report of the previous results", file=sys.stderr)
        try:
            out_dir.mkdir(parents=True, exist_ok=True)
            result.save(path)
        except OSError as exc:
            raise ConfigError(
                args.output, "-o", f"cannot write results.h5: {exc.strerror}"
            ) from None
        print(f"wrote {path}", file=sys.stderr)

    hooks = pipeline.RunHooks(stage=stage, progress=progress, simulated=save)
    try:
        run = pipeline.run(
            config,
            source=source,
            config_toml=read_config_text(config_name)[1],
            hooks=hooks,
            sound=bool(args.summary_json or not args.quiet or report),
            field_plane=report,
            target_n=target,
        )
    except Terminated:
        raise
    except KeyboardInterrupt:
        if stage_now != "simulation":
            raise
        raise ConfigError(source, "", "interrupted: no results written") from None
    finally:
        if bar is not None:
            bar.close()
    if args.summary_json:
        write_text_atomically(
            _output_path(args.summary_json, "--summary-json"),
            json.dumps(run.summary, indent=2) + "\n",
        )
    if not args.quiet:
        print(_format_summary(run.summary, source))
    if report:
        report_bar, report_progress = _progress_bar(args.quiet, "report", unit="stage")
        _write_report(
            run,
            out_dir / "report.html",
            bar=report_bar,
            progress=report_progress,
            rerun_budget_s=args.rerun_budget_s,
        )
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from beltcore import pipeline
    from beltcore.simulation import load_result

    _check_rerun_budget(args, args.results)
    source = Path(args.results)
    if not source.is_file():
        raise ConfigError(args.results, "", "no such results file")
    try:
        result = load_result(source)
    except (OSError, KeyError) as exc:
        raise ConfigError(args.results, "", f"not a beltcore results file ({exc})") from None
    if args.output:
        html_path = _output_path(args.output)
    else:
        html_path = source.parent / "report.html"
        check_output_folder(html_path.parent, str(html_path), "-o")
    if html_path.suffix not in (".html", ".htm"):
        raise ConfigError(str(html_path), "-o", "the report's file name must end in .html")
    config = load_config(args.config) if args.config else None
    bar, progress = _progress_bar(args.quiet, "report", unit="stage")
    try:
        run = pipeline.run_of_result(
            result,
            config=config,
            source=args.results,
            hooks=pipeline.RunHooks(
                stage=None if progress is None else lambda name: progress(0, REPORT_STAGES, name)
            ),
        )
    except BaseException:
        if bar is not None:
            bar.close()
        raise
    _write_report(run, html_path, bar=bar, progress=progress, rerun_budget_s=args.rerun_budget_s)
    return 0


def cmd_init(args: argparse.Namespace) -> int:
    from beltcore.starter import write_starter

    path = write_starter(args.config, force=args.force)
    print(f"wrote {path}; next: beltcore check {path}", file=sys.stderr)
    return 0


def _progress_bar(quiet: bool, desc: str, unit: str = "case"):
    """A tqdm bar on stderr (only on a terminal) and its progress(done, total, stage=None)
    callback; (None, None) when quiet."""
    if quiet:
        return None, None
    from tqdm import tqdm

    # disable=None: off when stderr is not a terminal (logs get no bar).
    bar = tqdm(total=0, unit=unit, desc=desc, file=sys.stderr, disable=None)

    def progress(done: int, total: int, stage: str | None = None) -> None:
        bar.total = total
        bar.n = done
        if stage is not None:
            bar.set_postfix_str(stage)
        bar.refresh()

    return bar, progress


def _out_dir(value: str) -> Path:
    """An output folder, checked before any work: a folder, or one that can be made, that
    takes a new file."""
    path = Path(value)
    if path.exists() and not path.is_dir():
        raise ConfigError(value, "-o", "is a file, not a folder")
    check_output_folder(path, value, "-o")
    return path


def _check_revolutions(args: argparse.Namespace) -> None:
    for flag, value, rule in (
        ("--settle-revolutions", args.settle_revolutions, "must be a finite number >= 0"),
        ("--record-revolutions", args.record_revolutions, "must be a finite number > 0"),
    ):
        if value is None:
            continue
        ok = math.isfinite(value) and (value >= 0 if flag.startswith("--settle") else value > 0)
        if not ok:
            raise ConfigError("validate", flag, rule, value)
    if args.jobs is not None and args.jobs < 1:
        raise ConfigError("validate", "--jobs", "must be >= 1", args.jobs)


def _parse_settings(command: str, items: list[str], option: str = "--set") -> dict[str, Any]:
    """``KEY=VALUE`` arguments: a dotted configuration key and a TOML value."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError(
                command, option, "must be KEY=VALUE (a dotted configuration key)", item
            )
        try:
            out[key] = tomllib.loads(f"value = {text.strip()}")["value"]
        except tomllib.TOMLDecodeError:
            raise ConfigError(
                command, option, "VALUE must be a TOML value (quote strings)", item
            ) from None
    return out


def cmd_validate(args: argparse.Namespace) -> int:
    from beltcore.validation.matrix import validate

    _check_revolutions(args)
    out = _out_dir(args.output)
    names = None
    if args.cases:
        names = [n.strip() for part in args.cases for n in part.split(",") if n.strip()]
    settings = _parse_settings("validate", args.set or [])
    beside = _parse_settings("validate", args.beside or [], "--beside")
    width_names = None
    if args.width_cases:
        width_names = [n.strip() for part in args.width_cases for n in part.split(",") if n.strip()]
        if width_names == ["none"]:
            width_names = []
    bar, progress = _progress_bar(args.quiet, "validate")
    try:
        tables = validate(
            out,
            case_names=names,
            parameter_set=args.parameter_set,
            settle_revolutions=args.settle_revolutions,
            record_revolutions=args.record_revolutions,
            jobs=args.jobs,
            sensitivity=args.sensitivity,
            settings=settings,
            progress=progress,
            width_case_names=width_names,
            width_step_mm=args.width_step_mm,
            phases=args.phases,
            beside=beside,
        )
    finally:
        if bar is not None:
            bar.close()
    if not args.quiet:
        print((out / "table6.md").read_text(encoding="utf-8"))
        print((out / "summary.md").read_text(encoding="utf-8"))
    failed = sum(1 for r in tables["table6"] if r["error"])
    names_written = ", ".join(f"{name}.csv/.md" for name in tables)
    print(
        f"wrote {names_written} in {out}" + (f"; {failed} failed" if failed else ""),
        file=sys.stderr,
    )
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from beltcore.sweep import run_sweep

    if args.jobs is not None and args.jobs < 1:
        raise ConfigError("sweep", "--jobs", "must be >= 1", args.jobs)
    if args.max_cases < 1:
        raise ConfigError("sweep", "--max-cases", "must be >= 1", args.max_cases)
    out = _out_dir(args.output)
    client = None
    if args.scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise ConfigError("sweep", "--scheduler", "needs dask.distributed installed") from None
        try:
            client = Client(args.scheduler, timeout=30)
        except OSError as exc:
            raise ConfigError(
                "sweep", "--scheduler", f"cannot connect: {exc}", args.scheduler
            ) from None
    bar, progress = _progress_bar(args.quiet, "sweep")

    def warn(message: str) -> None:
        line = f"warning: {message}"
        if bar is None:
            print(line, file=sys.stderr)
        else:
            bar.write(line, file=sys.stderr)

    try:
        records = run_sweep(
            args.sweep,
            out,
            jobs=args.jobs,
            client=client,
            progress=progress,
            max_cases=args.max_cases,
            warn=warn,
        )
    finally:
        if bar is not None:
            bar.close()
        if client is not None:
            client.close()
    failed = sum(1 for r in records if r.error)
    cached = sum(1 for r in records if r.cached)
    print(
        f"{len(records)} cases ({cached} from the cache, {failed} failed); "
        f"wrote {out / 'sweep.csv'} and {out / 'sweep.parquet'}",
        file=sys.stderr,
    )
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from beltcore.compare import compare

    if args.jobs is not None and args.jobs < 1:
        raise ConfigError("compare", "--jobs", "must be >= 1", args.jobs)
    for flag, value in (
        ("--tolerance-pct", args.tolerance_pct),
        ("--peak-prominence-db", args.peak_prominence_db),
    ):
        if not (math.isfinite(value) and value > 0):
            raise ConfigError("compare", flag, "must be a finite number > 0", value)
    out = _out_dir(args.output)
    kind, tables = compare(
        args.measured,
        args.config,
        out,
        jobs=args.jobs,
        tolerance_pct=args.tolerance_pct,
        peak_prominence_db=args.peak_prominence_db,
    )
    for name in tables:
        if not args.quiet:
            print((out / f"compare_{name}.md").read_text(encoding="utf-8"))
        print(f"wrote {out / f'compare_{name}.csv'} ({kind} data)", file=sys.stderr)
    return 0


def cmd_identify(args: argparse.Namespace) -> int:
    from beltcore.identify import format_identify, identify

    out = _out_dir(args.output)
    report = identify(args.spec, out)
    if not args.quiet:
        print(format_identify(report))
    print(f"wrote {out / 'identify.json'} and {out / 'identify_observations.csv'}", file=sys.stderr)
    return 0


def cmd_layouts(args: argparse.Namespace) -> int:
    for name in builtin_layouts():
        config = load_config(name)
        pulleys = ", ".join(
            f"{p.name} ({p.teeth} teeth)" if p.toothed else f"{p.name} ({p.diameter_mm:g} mm)"
            for p in config.pulley
        )
        print(f"{name}: {config.belt.teeth}-tooth belt over {pulleys}")
    return 0


EXAMPLES = {
    "check": """
        examples:
          beltcore check                      # the built-in paper-layout-3
          beltcore check paper-layout-1
          beltcore check my-drive.toml --json
    """,
    "spec": """
        examples:
          beltcore spec paper-layout-3 -o drive.json
          beltcore-sim drive.json
    """,
    "tension": """
        examples:
          beltcore tension --span-length-mm 200 --frequency-hz 125
          beltcore tension --span-length-mm 350 --frequency-hz 160 --mass-per-length-kg-per-m 0.14
    """,
    "run": """
        examples:
          beltcore run                        # paper-layout-3: results.h5 and report.html
          beltcore run my-drive.toml -o out --summary-json out/summary.json
          beltcore run my-drive.toml -o out --report
          beltcore run paper-layout-1 --quiet --no-report
    """,
    "report": """
        examples:
          beltcore report out/results.h5                 # writes out/report.html
          beltcore report out/results.h5 -o drive.html   # and drive_figures/*.png
          beltcore report sim.h5 --config drive.toml     # results of beltcore-sim
    """,
    "init": """
        examples:
          beltcore init my-drive.toml
          beltcore check my-drive.toml
          beltcore run my-drive.toml -o out --report
    """,
    "layouts": """
        examples:
          beltcore layouts
    """,
    "validate": """
        examples:
          beltcore validate -o validation            # all 18 cases, 2 + 2 revolutions each
          beltcore validate --cases L3-350N-2000rpm,L3-350N-1000rpm --jobs 2
          beltcore validate --record-revolutions 0.5 --settle-revolutions 0.5 --sensitivity
          beltcore validate --set contact.angle_of_applied_force_rad=0.349 -o variant
          beltcore validate --cases L1-350N-2000rpm --width-cases L1-350N-2000rpm
    """,
    "compare": """
        examples:
          beltcore compare measured-power.csv --config paper-layout-3 -o compare-out
          beltcore compare spectrum.csv --config my-drive.toml --tolerance-pct 2
          beltcore compare vibrometer.csv --config my-drive.toml
    """,
    "identify": """
        examples:
          beltcore identify fit.toml -o fit-out
    """,
    "sweep": """
        examples:
          beltcore sweep my-sweep.toml -o sweep-out            # local processes, all cores
          beltcore sweep my-sweep.toml --scheduler tcp://10.0.0.5:8786
    """,
}


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line, ``error: COMMAND: what is wrong``, with exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        name = self.prog.removeprefix("beltcore").strip() or "beltcore"
        self.exit(2, f"error: {name}: {message} (see --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="beltcore",
        description="Timing belt drive dynamics and noise.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=textwrap.dedent(
            """
            examples:
              beltcore init my-drive.toml && beltcore check my-drive.toml
              beltcore run my-drive.toml -o out --report
              beltcore run                  # paper-layout-3: results.h5 and report.html

            Run 'beltcore COMMAND --help' for a command's options and examples.
            """
        ),
    )
    parser.add_argument("--version", action="version", version=f"beltcore {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = parser.add_subparsers(
        dest="command", metavar="COMMAND", required=True, parser_class=_Parser
    )

    def add(name: str, help_text: str) -> argparse.ArgumentParser:
        p = sub.add_parser(
            name,
            help=help_text,
            description=help_text,
            epilog=textwrap.dedent(EXAMPLES[name]),
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        p.add_argument(
            "--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks"
        )
        return p

    p = add("check", "Check a drive's layout: belt path, preload, span tensions and modes.")
    p.add_argument(
        "config",
        nargs="?",
        default=DEFAULT_LAYOUT,
        help=f"TOML file or built-in layout name (default: {DEFAULT_LAYOUT})",
    )
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    _add_limits(p)
    p.set_defaults(func=cmd_check)

    p = add("spec", "Write the resolved SI model spec (JSON) that beltcore-sim reads.")
    p.add_argument("config", help="TOML file or built-in layout name")
    p.add_argument("-o", "--output", help="output file (default: standard output)")
    p.set_defaults(func=cmd_spec)

    p = add("tension", "Installation tension from a measured span frequency (sonic meter).")
    p.add_argument("--span-length-mm", type=float, required=True, help="free span length, mm")
    p.add_argument("--frequency-hz", type=float, required=True, help="measured frequency, Hz")
    p.add_argument(
        "--mass-per-length-kg-per-m",
        type=float,
        default=0.12,
        help="belt mass per metre, kg/m (default 0.12)",
    )
    p.add_argument("--mode", type=int, default=1, help="mode number of the frequency (default 1)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=cmd_tension)

    p = add("run", "Simulate a drive and write results.h5 with a summary of the run.")
    p.add_argument(
        "config",
        nargs="?",
        default=None,
        help=f"TOML file or built-in layout name (default: {DEFAULT_LAYOUT}, with --report)",
    )
    p.add_argument("-o", "--output", default=".", help="output folder (default: .)")
    p.add_argument("--summary-json", help="also write the summary as JSON to this file")
    p.add_argument(
        "--report",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="also write report.html and its figures in the output folder (default: on "
        "when no configuration is given)",
    )
    _add_rerun_budget(p)
    p.add_argument(
        "--running-tension-n",
        type=float,
        default=None,
        help="the spans' mean running tension to aim at, N: the summary gives the "
        "installation (static) tension that reaches it, to first order (default: the "
        "static tension itself)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bars and no summary table")
    _add_limits(p)
    p.set_defaults(func=cmd_run)

    p = add("report", "Write the HTML report (figures, tables, design advice) of a results file.")
    p.add_argument("results", help="results.h5 written by beltcore run")
    p.add_argument(
        "-o", "--output", help="report file (default: report.html beside the results file)"
    )
    p.add_argument(
        "--config",
        help="the drive's TOML file or layout name, for results that carry no configuration "
        "text (beltcore-sim output); default: the configuration in the results file",
    )
    _add_rerun_budget(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_report)

    p = add("init", "Write a commented starter configuration to edit into your drive.")
    p.add_argument("config", help="the new TOML file, e.g. my-drive.toml")
    p.add_argument("--force", action="store_true", help="overwrite the file if it exists")
    p.set_defaults(func=cmd_init)

    p = add("validate", "Run the paper's 18-case test matrix and compare with its data.")
    p.add_argument(
        "--cases",
        action="append",
        help="comma-separated case names such as L3-350N-2000rpm (default: all 18)",
    )
    p.add_argument("-o", "--output", default="validation", help="output folder")
    p.add_argument(
        "--parameter-set",
        help="run every case with this parameter set (e.g. table6-3; default: the case's "
        "Table 6 row, else table6-3)",
    )
    p.add_argument("--settle-revolutions", type=float, help="override [simulation]")
    p.add_argument("--record-revolutions", type=float, help="override [simulation]")
    p.add_argument("--jobs", type=int, default=1, help="parallel processes (default 1)")
    p.add_argument("--sensitivity", action="store_true", help="also run the rows of Tables 4 and 5")
    p.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="set a configuration key in every case, after its parameter set (repeatable; "
        "a TOML value), e.g. contact.point_of_applied_force_mm=0",
    )
    p.add_argument(
        "--width-cases",
        action="append",
        help="comma-separated cases whose belt is widened for the width trend, or "
        "'none' (default: L3-350N-2000rpm when it is run)",
    )
    p.add_argument(
        "--width-step-mm",
        type=float,
        default=10.0,
        help="belt width added for the width trend, mm (default 10)",
    )
    p.add_argument(
        "--phases",
        type=int,
        default=1,
        help="run each case at this many belt offsets evenly over a pitch (its initial "
        "phase; default 1) and judge each difference against the spread of their levels",
    )
    p.add_argument(
        "--beside",
        action="append",
        metavar="KEY=VALUE",
        help="run a second model over the same cases (these keys set after --set; "
        "repeatable) and show its level, spread, difference and verdict beside the main "
        "model's, e.g. --set 'belt.model=\"land\"' --beside 'belt.model=\"paper\"'",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar and no tables printed")
    p.set_defaults(func=cmd_validate)

    p = add("sweep", "Run a parameter sweep (grid or Latin hypercube) with an on-disk cache.")
    p.add_argument("sweep", help="sweep file (TOML)")
    p.add_argument("-o", "--output", default="sweep-out", help="output folder")
    p.add_argument("--jobs", type=int, help="local processes (default: all cores)")
    p.add_argument("--scheduler", help="address of a dask.distributed scheduler")
    p.add_argument(
        "--max-cases",
        type=int,
        default=DEFAULT_MAX_CASES,
        help="refuse a sweep of more cases than this, before any work (default "
        f"{DEFAULT_MAX_CASES})",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_sweep)

    p = add("compare", "Compare the model with measured sound power, spectra or span velocity.")
    p.add_argument("measured", help="measurement CSV (formats in the README)")
    p.add_argument(
        "--config", default=DEFAULT_LAYOUT, help=f"TOML file or built-in layout ({DEFAULT_LAYOUT})"
    )
    p.add_argument("-o", "--output", default="compare-out", help="output folder")
    p.add_argument("--jobs", type=int, default=1, help="parallel processes (sound power format)")
    p.add_argument(
        "--tolerance-pct", type=float, default=3.0, help="spectrum: line-to-peak match, %% (3)"
    )
    p.add_argument(
        "--peak-prominence-db", type=float, default=3.0, help="spectrum: peak prominence, dB (3)"
    )
    p.add_argument("--quiet", action="store_true", help="no tables printed")
    p.set_defaults(func=cmd_compare)

    p = add("identify", "Fit model parameters to observations (least squares, hold-out check).")
    p.add_argument("spec", help="identification file (TOML)")
    p.add_argument("-o", "--output", default="identify-out", help="output folder")
    p.add_argument("--quiet", action="store_true", help="no table printed")
    p.set_defaults(func=cmd_identify)

    p = add("layouts", "List the built-in layouts.")
    p.set_defaults(func=cmd_layouts)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with _signals_raised():
            return args.func(args)
    except ConfigError as exc:
        if args.debug:
            raise
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except Terminated as exc:
        print(f"error: terminated by {exc}", file=sys.stderr)
        return 128 + exc.signum
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 128 + signal.SIGINT
    except BrokenPipeError:
        # The reader of the output went away (`beltcore check ... | head`): stop quietly,
        # as a command killed by SIGPIPE does, and keep Python's exit-time flush from
        # reporting the closed pipe again.
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except Exception as exc:  # an internal error: say so plainly, trace only with --debug
        if args.debug:
            raise
        print(f"error: internal error (run with --debug for details): {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
