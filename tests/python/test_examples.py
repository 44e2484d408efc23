"""The scripts in examples/ run as a new user runs them, each in a fresh folder."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest
from drives import REPO

EXAMPLES = REPO / "examples"


def run_example(name: str, tmp_path) -> str:
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / name), str(tmp_path / "out")],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout


def test_every_example_is_tested():
    tested = {"two_pulley_drive.py", "preload_sweep.py", "noise_at_three_speeds.py"}
    assert {p.name for p in EXAMPLES.glob("*.py")} == tested


def test_two_pulley_drive(tmp_path):
    out = run_example("two_pulley_drive.py", tmp_path)
    assert "meshing frequency 110.0 Hz" in out
    db = float(re.search(r"sound power at 110.0 Hz: (-?[0-9.]+) dB", out).group(1))
    assert 0.0 < db < 120.0
    files = {p.name for p in (tmp_path / "out").iterdir()}
    assert {"results.h5", "report.html", "report_figures"} <= files
    assert len(list((tmp_path / "out" / "report_figures").glob("*.png"))) == 7


def test_preload_sweep(tmp_path):
    out = run_example("preload_sweep.py", tmp_path)
    rows = re.findall(r"^\s+(\d+)\s+([0-9.]+)\s+([0-9.]+)\s+(-?[0-9.]+)$", out, re.M)
    assert [float(r[0]) for r in rows] == [200.0, 300.0, 400.0]
    f1 = [float(r[1]) for r in rows]
    # The layout stage's span frequency rises with the preload, about as sqrt(tension).
    assert f1[0] < f1[1] < f1[2]
    assert f1[2] / f1[0] == pytest.approx((400 / 200) ** 0.5, rel=0.1)
    assert (tmp_path / "out" / "preload-sweep.png").stat().st_size > 10_000


def test_noise_at_three_speeds(tmp_path):
    out = run_example("noise_at_three_speeds.py", tmp_path)
    rows = re.findall(r"^\s+(\d+)\s+([0-9.]+)\s+(-?[0-9.]+)\s+(-?[0-9.]+)\s+(.+)$", out, re.M)
    assert [float(r[0]) for r in rows] == [300.0, 400.0, 500.0]
    # Meshing frequency z n / 60 for the starter's 22-tooth crank.
    assert [float(r[1]) for r in rows] == pytest.approx([110.0, 146.7, 183.3], abs=0.05)
    assert (tmp_path / "out" / "noise-at-three-speeds.png").stat().st_size > 10_000
