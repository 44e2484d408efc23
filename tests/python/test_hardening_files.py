"""Outputs and the sweep cache under stress (issue 25, classes 4, 5, 7 and 8): a sweep too
large to run refused at the door, signals that leave no partial file and no worker
behind, cache entries checked when read, output files with the umask's mode and no stale
report beside new results."""

from __future__ import annotations

import os
import stat
import textwrap
from pathlib import Path

import pytest
from drives import TINY

OLD_RESULTS = b"the results of an earlier run\n"
CACHE_SWEEP = '[[parameter]]\nkey = "preload.tension_n"\nvalues = [150.0, 200.0, 250.0]\n'


def _sweep_file(tmp_path: Path, body: str, outputs: str = "layout") -> Path:
    """A sweep file over TINY (``body``: its tables)."""
    (tmp_path / "tiny.toml").write_text(TINY)
    path = tmp_path / "sweep.toml"
    path.write_text(f'base = "tiny.toml"\noutputs = "{outputs}"\n' + textwrap.dedent(body))
    return path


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
