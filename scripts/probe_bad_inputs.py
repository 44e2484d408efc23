"""Tries a batch of malformed inputs through `beltcore` and `beltcore-sim` and counts the
clean refusals: exit status 2, one line on stderr naming the expected key, nothing
written where the run should have stopped at the door.

    .venv/bin/python scripts/probe_bad_inputs.py [--verbose] [--json OUT.json]

Classes follow issue 25: 1 integers past 32 bits, 2 inf and nan, 3 internal errors on bad
input, 4 runs and sweeps too large to run (a sweep in a subprocess with a deadline: one
that starts making its cases never ends), 5 beltcore-sim's deep JSON and its output on
failure and on signals, 6 outputs checked too late; "decimals": every decimal of the C++
spec out of range (beltcore-sim), "error": the core's error as key, rule and value across
the binding. beltcore-sim is looked up on PATH, then in build/cpp/bin. (The Python side of
class 5, and classes 7 and 8, signals, the sweep cache and file modes, are measured by
tests/python/test_hardening_files.py.)
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from beltcore.cli import main

REPO = Path(__file__).resolve().parents[1]

# The drive of tests/python/test_hardening.py (a 100-tooth belt on a 22-tooth crank at
# 200 r/min with a speed harmonic, a 48-tooth cam on a slide with a torque harmonic, 0.05
# crank revolutions recorded from rest), and its cases of non-finite numbers.
sys.path.insert(0, str(REPO / "tests" / "python"))
from test_hardening import DRIVE as BASE  # noqa: E402
from test_hardening import NON_FINITE  # noqa: E402


@dataclass
class Outcome:
    code: int
    err: str
    seconds: float


@dataclass
class Case:
    cls: int | str
    name: str
    run: Callable[[Path], Outcome]
    key: str
    # Files (relative to the case's folder) that a clean refusal leaves unwritten.
    absent: tuple[str, ...] = ()
    # A clean refusal comes before the simulation: within this many seconds.
    max_seconds: float | None = None
    # A run that must succeed (exit 0) instead of being refused.
    succeeds: bool = False


def _cli(*args: str) -> Outcome:
    out, err = io.StringIO(), io.StringIO()
    start = time.perf_counter()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(args))
        except SystemExit as exc:
            code = exc.code
        except BaseException as exc:  # an escape is a failure to report
            code, err = -1, io.StringIO(f"escaped: {type(exc).__name__}: {exc}\n")
    return Outcome(code, err.getvalue(), time.perf_counter() - start)


def _cli_process(*args: str, timeout_s: float = 20.0) -> Outcome:
    """The command line in a subprocess, stopped after `timeout_s` (exit -9)."""
    start = time.perf_counter()
    command = [sys.executable, "-m", "beltcore.cli", *args]
    try:
        proc = subprocess.run(command, capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        return Outcome(-9, f"still running after {timeout_s:g} s\n", time.perf_counter() - start)
    return Outcome(proc.returncode, proc.stderr, time.perf_counter() - start)


def _sim_executable() -> str:
    found = shutil.which("beltcore-sim") or str(REPO / "build" / "cpp" / "bin" / "beltcore-sim")
    if not Path(found).exists():
        sys.exit("beltcore-sim is not built (cmake --build build/cpp)")
    return found


def _sim(*args: str) -> Outcome:
    start = time.perf_counter()
    proc = subprocess.run([_sim_executable(), *args], capture_output=True, text=True)
    return Outcome(proc.returncode, proc.stderr, time.perf_counter() - start)


def _edit(old: str, new: str, text: str = BASE) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def check_toml(text: str, command: str = "check") -> Callable[[Path], Outcome]:
    def run(folder: Path) -> Outcome:
        path = folder / "drive.toml"
        path.write_text(text, encoding="utf-8")
        if command == "run":
            return _cli("run", str(path), "-o", str(folder / "out"), "--quiet", "--no-report")
        return _cli(command, str(path))

    return run


def edits(cls: int, table: list[tuple[str, str, str]], command: str = "check") -> list[Case]:
    """Cases of BASE with one text edit each: (key the refusal names, old text, new text)."""
    return [
        Case(cls, f"{key}: {new.strip()}", check_toml(_edit(old, new), command), key)
        for key, old, new in table
    ]


def _base_spec() -> dict:
    from beltcore.config import parse_config, resolve_spec

    return resolve_spec(parse_config(BASE))


def sim_spec(
    edit: Callable[[dict], None],
    raw: Callable[[str], str] | None = None,
    *,
    layout=True,
    output="out/results.h5",
):
    """beltcore-sim on the base spec changed by `edit` (and its JSON text by `raw`)."""

    def run(folder: Path) -> Outcome:
        spec = _base_spec()
        edit(spec)
        text = json.dumps(spec)
        if raw:
            text = raw(text)
        path = folder / "spec.json"
        path.write_text(text, encoding="utf-8")
        if layout:
            return _sim("--layout", str(path))
        return _sim(str(path), "-o", str(folder / output))

    return run


def _set(path: str, value):
    def edit(spec: dict) -> None:
        *parents, last = path.split(".")
        node = spec
        for part in parents:
            node = node[int(part)] if part.isdigit() else node[part]
        node[int(last) if last.isdigit() else last] = value

    return edit


def class1() -> list[Case]:
    big = [4294967412, 10**12, 2**63 - 1, -(2**40)]
    cases = edits(
        1,
        [("belt.teeth", "teeth = 100", f"teeth = {v}") for v in big]
        + [("pulley[0].teeth", "teeth = 22", f"teeth = {v}") for v in big]
        + [
            (
                "pulley[0].drive.harmonics[0].order",
                "order = 2, amplitude_rpm",
                "order = 4294967298, amplitude_rpm",
            ),
            (
                "pulley[1].load.harmonics[0].order",
                "order = 2, amplitude_nm",
                "order = 1099511627776, amplitude_nm",
            ),
            ("simulation.max_order", "[simulation]\n", "[simulation]\nmax_order = 4294967298\n"),
        ],
    )
    cases.append(
        Case(
            1,
            "acoustics.span_modes 2**40",
            check_toml(BASE + "[acoustics]\nspan_modes = 1099511627776\n"),
            "acoustics.span_modes",
        )
    )
    for value in (4294967412, 10**12, 2**64, -(2**40)):
        cases.append(
            Case(1, f"sim: belt.teeth = {value}", sim_spec(_set("belt.teeth", value)), "belt.teeth")
        )
        cases.append(
            Case(
                1,
                f"sim: pulley[0].teeth = {value}",
                sim_spec(_set("pulley.0.teeth", value)),
                "pulley[0].teeth",
            )
        )
    cases += [
        Case(
            1,
            "sim: harmonic order 2**32 + 2",
            sim_spec(_set("pulley.0.drive_harmonics.0.order", 2**32 + 2)),
            "pulley[0].drive_harmonics[0].order",
        ),
        Case(
            1,
            "sim: max_order 2**32 + 2",
            sim_spec(_set("simulation.max_order", 2**32 + 2)),
            "simulation.max_order",
        ),
    ]
    return cases


# Numbers beyond the tests' list, as (key, (text in BASE, its replacement with {v})).
EXTRA_NON_FINITE = [
    ("belt.tooth_height_mm", ("[belt]\n", "[belt]\ntooth_height_mm = {v}\n")),
    ("belt.pitch_line_to_back_mm", ("[belt]\n", "[belt]\npitch_line_to_back_mm = {v}\n")),
    ("pulley[0].inertia_kg_m2", ('name = "crank"\n', 'name = "crank"\ninertia_kg_m2 = {v}\n')),
    (
        "contact.radial_damping_ns_per_mm",
        ("[simulation]", "[contact]\nradial_damping_ns_per_mm = {v}\n[simulation]"),
    ),
    ("contact.backlash_mm", ("[simulation]", "[contact]\nbacklash_mm = {v}\n[simulation]")),
    ("acoustics.element_size_mm", ("", "[acoustics]\nelement_size_mm = {v}\n")),
]


def _with(field: tuple[str, str], value: str) -> str:
    old, new = field
    if not old:
        return BASE + new.format(v=value)
    return _edit(old, new.format(v=value))


def class2() -> list[Case]:
    cases = []
    for key, field in NON_FINITE + EXTRA_NON_FINITE:
        for value in ("inf", "nan"):
            cases.append(Case(2, f"{key} = {value}", check_toml(_with(field, value)), key))
    for path, key in (
        ("belt.pitch_m", "belt.pitch_m"),
        ("pulley.1.load_torque_n_m", "pulley[1].load_torque_n_m"),
        ("preload.tension_n", "preload.tension_n"),
    ):
        for token in ("Infinity", "NaN"):
            cases.append(
                Case(
                    2,
                    f"sim: {key} = {token}",
                    sim_spec(
                        _set(path, 12345.678), raw=lambda t, tok=token: t.replace("12345.678", tok)
                    ),
                    key,
                )
            )
        cases.append(
            Case(
                2,
                f"sim: {key} = 1e400",
                sim_spec(_set(path, 12345.678), raw=lambda t: t.replace("12345.678", "1e400")),
                key,
            )
        )
    cases.append(
        Case(
            2,
            "sim: center_m = [NaN, 0]",
            sim_spec(
                _set("pulley.0.center_m", [12345.678, 0.0]),
                raw=lambda t: t.replace("12345.678", "NaN"),
            ),
            "pulley[0].center_m",
        )
    )
    return cases


def _sweep(text: bytes, base: str | None = None) -> Callable[[Path], Outcome]:
    def run(folder: Path) -> Outcome:
        if base is not None:
            (folder / "base.toml").write_text(base, encoding="utf-8")
        path = folder / "sweep.toml"
        path.write_bytes(text)
        return _cli("sweep", str(path), "-o", str(folder / "sweep-out"), "--quiet", "--jobs", "1")

    return run


def _run_into(target: Callable[[Path], str], command: str = "run") -> Callable[[Path], Outcome]:
    def run(folder: Path) -> Outcome:
        path = folder / "drive.toml"
        path.write_text(BASE, encoding="utf-8")
        (folder / "a-file").write_text("x")
        if command == "spec":
            return _cli("spec", str(path), "-o", target(folder))
        return _cli("run", str(path), "-o", target(folder), "--quiet", "--no-report")

    return run


PLAIN_DRIVER = _edit('name = "crank"\nteeth = 22', 'name = "crank"\ndiameter_mm = 66.7').replace(
    'side = "teeth"', ""
)


def sim_layout_proc(folder: Path) -> Outcome:
    """beltcore-sim --layout -o into a folder that takes no file."""
    path = folder / "spec.json"
    path.write_text(json.dumps(_base_spec()))
    return _sim("--layout", str(path), "-o", "/proc/beltcore-layout.json")


def class3() -> list[Case]:
    nested = "[belt]\nteeth = 100\npitch_mm = 9.525\nx = " + "[" * 100000 + "]" * 100000 + "\n"
    sweep_ok = b'base = "base.toml"\n[[parameter]]\nkey = "preload.tension_n"\nvalues = [300.0]\n'
    nul = ('name = "crank"', 'name = "cr\\u0000ank"')
    cases = edits(
        3,
        [
            ("simulation.record_revolutions", "revolutions = 0.05", "revolutions = inf"),
            ("simulation.sample_rate_hz", "sample_rate_hz = 20000.0", "sample_rate_hz = inf"),
            ("belt.pitch_mm", "pitch_mm = 9.525", "pitch_mm = 1e300"),
            ("belt.width_mm", "[belt]\n", "[belt]\nwidth_mm = 1e300\n"),
            ("pulley[0].center_mm", "center_mm = [0.0, 0.0]", "center_mm = [1e300, 0.0]"),
            ("pulley[0].drive.speed_rpm", "speed_rpm = 200.0", "speed_rpm = 1e300"),
            (
                "contact.radial_damping_ns_per_mm",
                "[simulation]",
                "[contact]\nradial_damping_ns_per_mm = 1e306\n[simulation]",
            ),
            ("pulley[0].name", *nul),
        ],
    )
    cases += [
        Case(
            3,
            "a NUL in a pulley name (run)",
            check_toml(_edit(*nul), "run"),
            "pulley[0].name",
            absent=("out/results.h5",),
        ),
        Case(3, "a plain pulley as the driver", check_toml(PLAIN_DRIVER), "preload.tension_n"),
        Case(3, "a TOML array nested 100000 deep", check_toml(nested), "drive.toml: invalid TOML"),
        Case(
            3,
            "tension --mode 1e20",
            lambda f: _cli(
                "tension", "--span-length-mm", "200", "--frequency-hz", "100", "--mode", str(10**20)
            ),
            "--mode",
        ),
        Case(
            3,
            "tension --frequency-hz 1e300",
            lambda f: _cli("tension", "--span-length-mm", "200", "--frequency-hz", "1e300"),
            "--frequency-hz",
        ),
        Case(3, "a non-UTF-8 sweep file", _sweep(b'base = "\xff\xfe"\n'), "sweep.toml"),
        Case(3, "invalid base TOML in a sweep", _sweep(sweep_ok, base="[belt\n"), "base.toml"),
        Case(
            3, "run -o into /proc", _run_into(lambda f: "/proc/beltcore-out"), "-o", max_seconds=10
        ),
        Case(
            3,
            "run -o below a file",
            _run_into(lambda f: str(f / "a-file" / "out")),
            "-o",
            max_seconds=10,
        ),
        Case(3, "spec -o into /proc", _run_into(lambda f: "/proc/beltcore.json", "spec"), "-o"),
        Case(3, "sim --layout -o into /proc", sim_layout_proc, "-o"),
    ]
    return cases


def _large_sweep(body: str, *options: str) -> Callable[[Path], Outcome]:
    """`beltcore sweep` of a layout sweep over BASE with the tables `body`."""

    def run(folder: Path) -> Outcome:
        (folder / "base.toml").write_text(BASE, encoding="utf-8")
        path = folder / "sweep.toml"
        path.write_text('base = "base.toml"\noutputs = "layout"\n' + body, encoding="utf-8")
        out = str(folder / "sweep-out")
        return _cli_process("sweep", str(path), "-o", out, "--quiet", "--jobs", "1", *options)

    return run


def _grid(*counts: int) -> str:
    keys = ("preload.tension_n", "belt.width_mm", "pulley[1].load.torque_nm")
    return "".join(
        f'[[parameter]]\nkey = "{key}"\nlow = 200.0\nhigh = 400.0\ncount = {count}\n'
        for key, count in zip(keys[: len(counts)], counts, strict=True)
    )


def class4_sweeps() -> list[Case]:
    latin = 'method = "latin-hypercube"\nsamples = {n}\n' + _grid(1).replace("count = 1\n", "")
    values = ", ".join(f"{200 + i * 0.01:.2f}" for i in range(20001))
    cases = [
        ("a grid of 1e9 values", _large_sweep(_grid(10**9)), "parameter"),
        ("a grid of 1e4 x 1e4 x 1e4", _large_sweep(_grid(10**4, 10**4, 10**4)), "parameter"),
        ("a grid of 2e5 x 2e5", _large_sweep(_grid(2 * 10**5, 2 * 10**5)), "parameter"),
        ("a grid of 1e30 values", _large_sweep(_grid(10**30)), "parameter"),
        (
            "a grid of 20001 listed values",
            _large_sweep(f'[[parameter]]\nkey = "preload.tension_n"\nvalues = [{values}]\n'),
            "parameter",
        ),
        ("a Latin hypercube of 1e9 samples", _large_sweep(latin.format(n=10**9)), "samples"),
        ("a Latin hypercube of 1e6 samples", _large_sweep(latin.format(n=10**6)), "samples"),
        ("3 cases with --max-cases 2", _large_sweep(_grid(3), "--max-cases", "2"), "parameter"),
        ("--max-cases 0", _large_sweep(_grid(3), "--max-cases", "0"), "--max-cases: must be >= 1"),
        (
            "a grid over low..high without count",
            _large_sweep(_grid(1).replace("count = 1\n", "")),
            "a grid over low..high needs count",
        ),
    ]
    return [
        Case(4, name, run, key, absent=("sweep-out",), max_seconds=10) for name, run, key in cases
    ]


def _long_spec(folder: Path) -> Path:
    spec = _base_spec()
    spec["simulation"]["record_revolutions"] = 2.0
    path = folder / "spec.json"
    path.write_text(json.dumps(spec))
    return path


def class6() -> list[Case]:
    def summary_missing(folder: Path) -> Outcome:
        path = folder / "drive.toml"
        path.write_text(BASE, encoding="utf-8")
        target = folder / "no" / "summary.json"
        return _cli(
            "run",
            str(path),
            "-o",
            str(folder / "out"),
            "--quiet",
            "--no-report",
            "--summary-json",
            str(target),
        )

    def sim_missing(folder: Path) -> Outcome:
        return _sim(str(_long_spec(folder)), "-o", str(folder / "no" / "results.h5"))

    def sim_proc(folder: Path) -> Outcome:
        return _sim(str(_long_spec(folder)), "-o", "/proc/beltcore-results.h5")

    def sim_nul(folder: Path) -> Outcome:
        spec = _base_spec()
        spec["pulley"][0]["name"] = "cr\u0000ank"
        path = folder / "spec.json"
        path.write_text(json.dumps(spec))
        return _sim(str(path), "-o", str(folder / "results.h5"))

    cases = [
        Case(
            6,
            "--summary-json into a missing folder",
            summary_missing,
            "--summary-json",
            absent=("out/results.h5",),
        ),
        Case(6, "sim -o into a missing folder", sim_missing, "-o", max_seconds=1.0),
        Case(6, "sim -o into /proc", sim_proc, "-o", max_seconds=1.0),
        Case(6, "sim: a NUL in a pulley name", sim_nul, "pulley[0].name", absent=("results.h5",)),
    ]
    for key, value in (
        ("strip_thickness_mm", "inf"),
        ("strip_width_mm", "inf"),
        ("strip_width_mm", "nan"),
        ("plane_gap_mm", "inf"),
        ("element_size_mm", "nan"),
        ("width_phase_deg", "nan"),
    ):
        text = BASE + f"[acoustics]\nrigid_plane = true\n{key} = {value}\n"
        cases.append(
            Case(
                6,
                f"run: acoustics.{key} = {value}",
                check_toml(text, "run"),
                f"acoustics.{key}",
                absent=("out/results.h5",),
            )
        )
    return cases


def class4_runs() -> list[Case]:
    fast = _edit("sample_rate_hz = 20000.0", "sample_rate_hz = 1e7")
    big = _edit("record_revolutions = 0.05", "record_revolutions = 10.0", fast)
    settle = _edit("settle_revolutions = 0.0", "settle_revolutions = 1000.0")
    fine = BASE + "[acoustics]\nelement_size_mm = 0.02\n"
    modes = BASE + "[acoustics]\nspan_modes = 50\n"
    memory = "simulation.memory_limit_mb"

    def big_spec(spec: dict) -> None:
        spec["simulation"].update(sample_rate_hz=1e7, record_revolutions=10.0)

    def long_settle(folder: Path) -> Outcome:
        # Paper layout 3 (2000 r/min) settled 20 crank revolutions, 0.25 recorded.
        spec = json.loads(_core_spec("paper-layout-3"))
        spec["simulation"].update(settle_revolutions=20.0, record_revolutions=0.25)
        path = folder / "spec.json"
        path.write_text(json.dumps(spec))
        return _sim(str(path), "-o", str(folder / "results.h5"))

    return [
        Case(4, "check: 3e7 samples recorded", check_toml(big), memory),
        Case(4, "run: 3e7 samples recorded", check_toml(big, "run"), memory, ("out",), 10.0),
        Case(4, "check: 1000 settle revolutions", check_toml(settle), "simulation.step_limit"),
        Case(4, "check: element_size_mm = 0.02", check_toml(fine), memory),
        Case(4, "check: span_modes = 50", check_toml(modes), "acoustics.span_modes"),
        Case(
            4,
            "sim: sample_rate_hz = 1e12",
            sim_spec(_set("simulation.sample_rate_hz", 1e12), layout=False, output="r.h5"),
            "simulation.sample_rate_hz",
            ("r.h5",),
        ),
        Case(
            4,
            "sim: record_revolutions = 1e9",
            sim_spec(_set("simulation.record_revolutions", 1e9), layout=False, output="r.h5"),
            "simulation.record_revolutions",
            ("r.h5",),
        ),
        Case(
            4,
            "sim: 3e7 samples recorded",
            sim_spec(big_spec, layout=False, output="r.h5"),
            memory,
            ("r.h5",),
        ),
        Case(4, "sim: paper-layout-3 settled 20 revolutions", long_settle, "", succeeds=True),
    ]


def _core_spec(layout: str) -> str:
    from beltcore import layouts
    from beltcore.config import parse_config, resolve_spec

    return json.dumps(resolve_spec(parse_config(layouts.text(layout))))


def class5() -> list[Case]:
    def deep(folder: Path) -> Outcome:
        path = folder / "spec.json"
        path.write_text("[" * 100000 + "]" * 100000)
        return _sim(str(path), "-o", str(folder / "results.h5"))

    def into_folder(folder: Path) -> Outcome:
        (folder / "out").mkdir()
        return _sim(str(_long_spec(folder)), "-o", str(folder / "out"))

    def signalled(sig: int) -> Callable[[Path], Outcome]:
        def run(folder: Path) -> Outcome:
            start = time.perf_counter()
            command = [_sim_executable(), str(_long_spec(folder)), "-o", str(folder / "r.h5")]
            proc = subprocess.Popen(command, stderr=subprocess.PIPE, text=True)
            time.sleep(1.0)
            proc.send_signal(sig)
            _, err = proc.communicate(timeout=60)
            return Outcome(proc.returncode, err, time.perf_counter() - start)

        return run

    import signal

    leftovers = ("r.h5", "r.h5.tmp")
    cases = [
        Case(5, "sim: JSON nested 100,000 deep", deep, "nests"),
        Case(5, "sim -o FOLDER", into_folder, "-o", ("out.tmp",), 5.0),
    ]
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        name = signal.Signals(sig).name
        cases.append(Case(5, f"sim: {name} while simulating", signalled(sig), name, leftovers))
    return cases


def _float_keys(node, pointer=()):
    """(path, key as messages name it) of every decimal in a spec mapping."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _float_keys(v, (*pointer, k))
    elif isinstance(node, list):
        vector = pointer[-1] in ("center_m", "slide_direction", "eccentric_pivot_m")
        for i, v in enumerate(node):
            yield from _float_keys(v, (*pointer, i) if not vector else (*pointer, -1 - i))
    elif isinstance(node, float):
        key = ""
        for part in pointer:
            if isinstance(part, str):
                key += ("." if key else "") + part
            elif part >= 0:
                key += f"[{part}]"
        yield pointer, key


def class_decimals() -> list[Case]:
    def at(path, value) -> Callable[[dict], None]:
        def edit(spec: dict) -> None:
            node = spec
            for part in path[:-1]:
                node = node[part if not isinstance(part, int) or part >= 0 else -1 - part]
            last = path[-1]
            node[last if not isinstance(last, int) or last >= 0 else -1 - last] = value

        return edit

    spec = _base_spec()
    return [
        Case("decimals", f"{key} = {value:g}", sim_spec(at(path, value)), key + ":")
        for path, key in _float_keys(spec)
        for value in (1e300, -1e300)
    ]


def class_error() -> list[Case]:
    def structured(text: str) -> Callable[[Path], Outcome]:
        def run(folder: Path) -> Outcome:
            from beltcore import _core

            try:
                _core.normalize_spec(text)
            except _core.InputError as exc:
                if not all(hasattr(exc, f) for f in ("key", "rule", "value")):
                    return Outcome(1, f"no key, rule and value: {exc}\n", 0.0)
                return Outcome(2, f"key={exc.key!r} rule={exc.rule!r} value={exc.value!r}\n", 0.0)
            return Outcome(0, "", 0.0)

        return run

    spec = _base_spec()
    spec["pulley"][1]["load_torque_n_m"] = -5e6
    return [
        Case("error", "a key, a rule, a value", structured(json.dumps(spec)), "key="),
        Case("error", "no key, a rule with ': '", structured("{"), "key=''"),
    ]


def judge(case: Case, outcome: Outcome, folder: Path) -> str:
    """'' for a clean refusal (or a clean success), else what was wrong."""
    if case.succeeds:
        return "" if outcome.code == 0 else f"exit {outcome.code}: {outcome.err.strip()[-120:]}"
    lines = outcome.err.strip().splitlines()
    if outcome.code != 2:
        return f"exit {outcome.code}"
    if len(lines) != 1 or "Traceback" in outcome.err:
        return f"{len(lines)} lines"
    if case.key not in lines[0]:
        return "key not named"
    for name in case.absent:
        if (folder / name).exists():
            return f"{name} written"
    if case.max_seconds is not None and outcome.seconds > case.max_seconds:
        return f"refused after {outcome.seconds:.1f} s"
    return ""


def main_probe() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--verbose", action="store_true", help="print every case")
    parser.add_argument("--json", help="write each case's outcome to this file")
    parser.add_argument(
        "--classes", default="1,2,3,4,5,6,decimals,error", help="comma-separated classes"
    )
    args = parser.parse_args()
    wanted = set(args.classes.split(","))
    makers = (
        class1,
        class2,
        class3,
        class4_sweeps,
        class4_runs,
        class5,
        class6,
        class_decimals,
        class_error,
    )
    cases = [c for make in makers for c in make() if str(c.cls) in wanted]
    rows = []
    totals: dict[int | str, list[int]] = {}
    for case in cases:
        with tempfile.TemporaryDirectory() as tmp:
            folder = Path(tmp)
            outcome = case.run(folder)
            verdict = judge(case, outcome, folder)
        tried, clean = totals.setdefault(case.cls, [0, 0])
        totals[case.cls] = [tried + 1, clean + (verdict == "")]
        first = (outcome.err.strip().splitlines() or [""])[-1][:160]
        rows.append(
            {
                "class": case.cls,
                "case": case.name,
                "clean": not verdict,
                "why": verdict,
                "stderr": first,
            }
        )
        if args.verbose or verdict:
            mark = "ok  " if not verdict else "FAIL"
            print(f"{mark} [{case.cls}] {case.name}: {verdict or 'clean'} | {first}")
    print("\n   class  tried  clean")
    for cls in sorted(totals, key=str):
        print(f"{cls!s:>8}  {totals[cls][0]:>5}  {totals[cls][1]:>5}")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    os.environ.setdefault("PYTHONHASHSEED", "0")
    sys.exit(main_probe())
