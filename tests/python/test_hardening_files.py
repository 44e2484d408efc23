"""Outputs and the sweep cache under stress (issue 25, classes 4, 5, 7 and 8): a sweep too
large to run refused at the door, signals that leave no partial file and no worker
behind, cache entries checked when read, output files with the umask's mode and no stale
report beside new results."""

from __future__ import annotations

import csv
import json
import os
import signal
import stat
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from drives import SMALL, TINY
from test_cli import one_error_line

from beltcore.cases import case_hash
from beltcore.config import parse_config

OLD_RESULTS = b"the results of an earlier run\n"
CACHE_SWEEP = '[[parameter]]\nkey = "preload.tension_n"\nvalues = [150.0, 200.0, 250.0]\n'


def _sweep_file(tmp_path: Path, body: str, outputs: str = "layout") -> Path:
    """A sweep file over TINY (``body``: its tables)."""
    (tmp_path / "tiny.toml").write_text(TINY)
    path = tmp_path / "sweep.toml"
    path.write_text(f'base = "tiny.toml"\noutputs = "{outputs}"\n' + textwrap.dedent(body))
    return path


# ---------------------------------------------------------------------------------------
# Class 4: a sweep too large to run


GRID_1E9 = """
[[parameter]]
key = "preload.tension_n"
low = 100.0
high = 400.0
count = 1000000000
"""

TOO_LARGE = [
    (
        "grid of 1e9 values",
        GRID_1E9,
        "parameter: the grid must have at most 10000 cases: give fewer values or a lower "
        "count, or raise the limit with --max-cases (got 1000000000)",
    ),
    (
        "grid of 1e4 x 1e4 x 1e4",
        "".join(
            f'[[parameter]]\nkey = "{key}"\nlow = 1.0\nhigh = 2.0\ncount = 10000\n'
            for key in ("preload.tension_n", "belt.width_mm", "pulley[1].load.torque_nm")
        ),
        "parameter: the grid must have at most 10000 cases: give fewer values or a lower "
        "count, or raise the limit with --max-cases (got 1000000000000)",
    ),
    (
        "latin hypercube of 1e9 samples",
        'method = "latin-hypercube"\nsamples = 1000000000\n'
        '[[parameter]]\nkey = "preload.tension_n"\nlow = 100.0\nhigh = 400.0\n',
        "samples: the Latin hypercube must have at most 10000 cases: lower samples, or raise "
        "the limit with --max-cases (got 1000000000)",
    ),
]


@pytest.mark.parametrize(
    ("body", "message"), [c[1:] for c in TOO_LARGE], ids=[c[0] for c in TOO_LARGE]
)
def test_class4_a_sweep_of_too_many_cases_is_refused_before_any_work(tmp_path, body, message):
    # A subprocess with a deadline: a sweep that starts making 1e9 cases never ends.
    path = _sweep_file(tmp_path, body)
    out = tmp_path / "out"
    start = time.monotonic()
    proc = subprocess.run(
        [sys.executable, "-m", "beltcore.cli", "sweep", str(path), "-o", str(out), "--quiet"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert time.monotonic() - start < 30.0
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr == f"error: {path}: {message}\n"
    assert not out.exists()


def test_class4_the_limit_is_an_option(cli, tmp_path):
    path = _sweep_file(
        tmp_path, '[[parameter]]\nkey = "preload.tension_n"\nvalues = [2e2, 3e2, 4e2]\n'
    )
    out = tmp_path / "out"
    line = one_error_line(cli("sweep", str(path), "-o", str(out), "--quiet", "--max-cases", "2"))
    assert line == (
        f"error: {path}: parameter: the grid must have at most 2 cases: give fewer values or "
        "a lower count, or raise the limit with --max-cases (got 3)"
    )
    assert not out.exists()
    line = one_error_line(cli("sweep", str(path), "-o", str(out), "--max-cases", "0"))
    assert line == "error: sweep: --max-cases: must be >= 1 (got 0)"
    result = cli("sweep", str(path), "-o", str(out), "--quiet", "--jobs", "1", "--max-cases", "3")
    assert result.code == 0, result.err
    assert result.err.startswith("3 cases (0 from the cache, 0 failed); wrote ")


def test_class4_a_grid_over_low_high_without_count_names_it(cli, tmp_path):
    path = _sweep_file(
        tmp_path, '[[parameter]]\nkey = "preload.tension_n"\nlow = 1.0\nhigh = 2.0\n'
    )
    line = one_error_line(cli("sweep", str(path), "-o", str(tmp_path / "out"), "--quiet"))
    assert (
        line
        == f"error: {path}: sweep: parameter 'preload.tension_n': a grid over low..high needs count"
    )


# ---------------------------------------------------------------------------------------
# Class 5: signals

# The console script's code path with the signal sent from inside the results write: the
# first dataset the HDF5 file gets sends it to this very process, so it lands, every
# time, while the temporary file is open and half written. Ctrl-C's handler and the
# other two signals' defaults are put back: a test run started in the background inherits
# SIGINT ignored, one started under nohup SIGHUP ignored (which the command line keeps
# ignored, as nohup asks).
SIGNAL_IN_WRITE = """
import os, signal, sys
import h5py
from beltcore.cli import main

signal.signal(signal.SIGINT, signal.default_int_handler)
signal.signal(signal.SIGHUP, signal.SIG_DFL)
signal.signal(signal.SIGTERM, signal.SIG_DFL)
create_dataset = h5py.Group.create_dataset

def create_and_signal(self, *args, **kwargs):
    out = create_dataset(self, *args, **kwargs)
    os.kill(os.getpid(), signal.{name})
    return out

h5py.Group.create_dataset = create_and_signal
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize(
    ("name", "code", "message"),
    [
        ("SIGTERM", 143, "error: terminated by SIGTERM"),
        ("SIGHUP", 129, "error: terminated by SIGHUP"),
        ("SIGINT", 130, "error: interrupted"),
    ],
)
def test_class5_a_signal_in_the_results_write_leaves_no_partial_file(
    write_toml, tmp_path, name, code, message
):
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.h5").write_bytes(OLD_RESULTS)
    script = SIGNAL_IN_WRITE.replace("{name}", name)
    args = ["run", write_toml(TINY), "-o", str(out), "--quiet", "--no-report"]
    proc = subprocess.run(
        [sys.executable, "-c", script, *args], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == code, proc.stderr
    assert proc.stderr.strip().splitlines()[-1] == message
    assert "Traceback" not in proc.stderr
    assert sorted(p.name for p in out.iterdir()) == ["results.h5"]
    assert (out / "results.h5").read_bytes() == OLD_RESULTS


def _start(args: list[str]) -> subprocess.Popen:
    """The command line in a subprocess that says when its imports are done (with Ctrl-C's
    handler: a test run started in the background inherits SIGINT ignored)."""
    script = (
        "import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
        "from beltcore.cli import main; print('imported', flush=True); "
        "sys.exit(main(sys.argv[1:]))"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", script, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout.readline() == "imported\n"
    return proc


# SMALL settling for 20 crank revolutions: minutes of engine time per run.
LONG = SMALL.replace("settle_revolutions = 0.25", "settle_revolutions = 20.0")


def test_class5_sigterm_stops_a_run_promptly_and_keeps_the_old_results(write_toml, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.h5").write_bytes(OLD_RESULTS)
    proc = _start(["run", write_toml(LONG), "-o", str(out), "--quiet", "--no-report"])
    time.sleep(1.0)
    sent = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert time.monotonic() - sent < 5.0
    assert proc.returncode == 143, err
    assert err == "error: terminated by SIGTERM\n"
    assert sorted(p.name for p in out.iterdir()) == ["results.h5"]
    assert (out / "results.h5").read_bytes() == OLD_RESULTS


def _descendants(pid: int, count: int, timeout_s: float = 60.0) -> list:
    """The process's descendants once `count` of them run beltcore's pool workers."""
    import psutil

    parent = psutil.Process(pid)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        found = parent.children(recursive=True)
        workers = [p for p in found if "spawn_main" in " ".join(p.cmdline())]
        if len(workers) >= count:
            return found
        time.sleep(0.1)
    raise AssertionError(f"{count} workers did not start in {timeout_s} s")


# SIGHUP is handled as SIGTERM; SIGKILL cannot be caught: the kernel tells the workers.
@pytest.mark.parametrize(("name", "code"), [("SIGTERM", 143), ("SIGINT", 130), ("SIGKILL", -9)])
def test_class5_a_signalled_sweep_ends_its_workers(tmp_path, name, code):
    import psutil

    path = _sweep_file(
        tmp_path,
        '[[parameter]]\nkey = "preload.tension_n"\nvalues = [250.0, 300.0, 350.0]\n',
        "simulation",
    )
    (tmp_path / "tiny.toml").write_text(LONG)
    proc = _start(["sweep", str(path), "-o", str(tmp_path / "out"), "--quiet", "--jobs", "2"])
    children = _descendants(proc.pid, 2)
    try:
        time.sleep(0.5)  # the workers in their cases
        proc.send_signal(getattr(signal, name))
        _, err = proc.communicate(timeout=30)
        _, alive = psutil.wait_procs(children, timeout=10)
        assert [p.pid for p in alive] == []
        assert proc.returncode == code, err
        assert "Traceback" not in err
        assert not list((tmp_path / "out").rglob("*.tmp"))
    finally:  # nothing left running when the test fails
        for p in children:
            if p.is_running():
                p.kill()
        if proc.poll() is None:
            proc.kill()
        proc.communicate()


# ---------------------------------------------------------------------------------------
# Class 7: the sweep cache


def _table(out: Path) -> list[dict[str, str]]:
    """sweep.csv's rows without the column that says where each came from."""
    with (out / "sweep.csv").open() as f:
        return [{k: v for k, v in row.items() if k != "cached"} for row in csv.DictReader(f)]


def _swap(entry: Path, other: Path) -> None:
    entry.write_bytes(other.read_bytes())


def _edit_outputs(entry: Path, other: Path) -> None:
    stored = json.loads(entry.read_text())
    stored["outputs"]["static_tension_n"] = 999.0
    entry.write_text(json.dumps(stored))


def _old_format(entry: Path, other: Path) -> None:
    stored = json.loads(entry.read_text())
    entry.write_text(json.dumps({"outputs": stored["outputs"]}))


# (how the first case's entry is damaged, what the warning says of it)
DAMAGE = [
    (
        "truncated",
        lambda e, o: e.write_bytes(e.read_bytes()[: len(e.read_bytes()) // 2]),
        "is not valid JSON (",
    ),
    ("empty", lambda e, o: e.write_bytes(b""), "is empty"),
    ("junk", lambda e, o: e.write_bytes(b"\x00\xff junk"), "cannot be read ("),
    ("not json", lambda e, o: e.write_text("[results]\nx = 1\n"), "is not valid JSON ("),
    ("another case's", _swap, "is the entry of another case (hash '"),
    ("edited", _edit_outputs, "does not match its checksum (edited or damaged)"),
    ("of an older format", _old_format, "is not a cache entry"),
    ("a folder", lambda e, o: (e.unlink(), e.mkdir()), "cannot be read ("),
]


@pytest.mark.parametrize(("damage", "why"), [d[1:] for d in DAMAGE], ids=[d[0] for d in DAMAGE])
def test_class7_a_bad_cache_entry_is_computed_again_with_a_warning(cli, tmp_path, damage, why):
    path = _sweep_file(tmp_path, CACHE_SWEEP)
    out = tmp_path / "out"
    args = ("sweep", str(path), "-o", str(out), "--quiet", "--jobs", "1")
    assert cli(*args).code == 0
    fresh = _table(out)
    entries = [out / "cache" / f"{row['hash']}.json" for row in fresh]
    damage(entries[0], entries[1])
    result = cli(*args)
    assert result.code == 0, result.err
    warning, *rest, summary = result.err.strip().splitlines()
    label = tmp_path / "tiny.toml"
    assert warning.startswith(f"warning: {entries[0]}: the cache entry of {label} case 0 {why}")
    assert warning.endswith(": computed again"), warning
    if entries[0].is_dir():  # and it cannot be written
        assert rest == [
            f"warning: {entries[0]}: the cache entry cannot be written (Is a directory)"
        ]
    else:
        assert rest == []
    assert summary.startswith("3 cases (2 from the cache, 0 failed); wrote ")
    assert _table(out) == fresh
    if entries[0].is_file():  # written anew: the next run takes it
        assert cli(*args).err.startswith("3 cases (3 from the cache, 0 failed)")


def test_class7_the_cache_key_covers_the_engine(monkeypatch):
    from beltcore import _core

    config = parse_config(TINY)
    before = case_hash(config, "layout")
    info = dict(_core.build_info())
    monkeypatch.setattr(_core, "build_info", lambda: {**info, "sundials_version": "0.0.0"})
    assert case_hash(config, "layout") != before


# ---------------------------------------------------------------------------------------
# Class 8: file modes and a stale report


@pytest.fixture(params=[0o022, 0o027], ids=["umask022", "umask027"])
def umask(request):
    old = os.umask(request.param)
    yield request.param
    os.umask(old)


def _modes(folder: Path) -> dict[str, int]:
    return {
        str(p.relative_to(folder)): stat.S_IMODE(p.stat().st_mode)
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def test_class8_output_files_have_the_umasks_mode(cli, write_toml, tmp_path, umask):
    drive = write_toml(TINY)
    out = tmp_path / "out"
    args = ["-o", str(out / "run"), "--quiet", "--no-report"]
    assert cli("run", drive, *args, "--summary-json", str(out / "run" / "summary.json")).code == 0
    assert cli("spec", drive, "-o", str(out / "spec.json")).code == 0
    assert cli("init", str(out / "starter.toml")).code == 0
    sweep = _sweep_file(tmp_path, CACHE_SWEEP)
    assert cli("sweep", str(sweep), "-o", str(out / "sweep"), "--quiet", "--jobs", "1").code == 0
    modes = _modes(out)
    assert len(modes) == 9  # results, summary, spec, starter, csv, parquet, 3 cache entries
    assert set(modes.values()) == {0o666 & ~umask}, {k: oct(v) for k, v in modes.items()}


# How a report page begins (report.write_report).
REPORT_HEAD = (
    "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>\n"
    "<title>beltcore report</title><style>"
)


def _old_report(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.h5").write_bytes(OLD_RESULTS)
    (out / "report.html").write_text(REPORT_HEAD + "</style></head><body>old</body></html>\n")
    figures = out / "report_figures"
    figures.mkdir()
    for name in ("fig1-layout.png", "fig7-campbell.png"):
        (figures / name).write_bytes(b"\x89PNG old")


def test_class8_a_run_without_a_report_removes_the_stale_one(cli, write_toml, tmp_path):
    out = tmp_path / "out"
    _old_report(out)
    result = cli("run", write_toml(TINY), "-o", str(out), "--quiet", "--no-report")
    assert result.code == 0, result.err
    assert result.err.splitlines() == [
        f"removed {out / 'report.html'}: it was the report of the previous results",
        f"wrote {out / 'results.h5'}",
    ]
    assert sorted(p.name for p in out.iterdir()) == ["results.h5"]
    assert (out / "results.h5").read_bytes() != OLD_RESULTS


def test_class8_a_page_that_is_not_a_report_is_kept(cli, write_toml, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.html").write_text("<html><body>my own notes</body></html>\n")
    result = cli("run", write_toml(TINY), "-o", str(out), "--quiet", "--no-report")
    assert result.err.splitlines() == [f"wrote {out / 'results.h5'}"]
    assert (out / "report.html").read_text() == "<html><body>my own notes</body></html>\n"


def test_class8_a_failed_run_keeps_the_old_results_and_their_report(cli, write_toml, tmp_path):
    out = tmp_path / "out"
    _old_report(out)
    bad = TINY.replace("record_revolutions = 0.05", "record_revolutions = -1.0")
    assert cli("run", write_toml(bad), "-o", str(out), "--quiet", "--no-report").code == 2
    assert sorted(p.name for p in out.iterdir()) == ["report.html", "report_figures", "results.h5"]
    assert (out / "results.h5").read_bytes() == OLD_RESULTS
