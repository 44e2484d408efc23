"""The version is written once (python/beltcore/version.py): the wheel's metadata, the
engine (CMake reads the same line) and a results file all carry it."""

from __future__ import annotations

import importlib.metadata
import re
from pathlib import Path

import beltcore
from beltcore import _core

ROOT = Path(__file__).resolve().parents[2]


def test_the_package_the_wheel_and_the_engine_carry_one_version():
    assert re.fullmatch(r"\d+\.\d+\.\d+", beltcore.__version__)
    assert importlib.metadata.version("beltcore") == beltcore.__version__
    assert _core.build_info()["beltcore_version"] == beltcore.__version__


def test_no_other_file_writes_the_version():
    pattern = re.compile(r"""version\s*=\s*["']?\d+\.\d+\.\d+|VERSION\s+\d+\.\d+\.\d+""")
    writers = [
        path.relative_to(ROOT).as_posix()
        for path in [ROOT / "pyproject.toml", ROOT / "CMakeLists.txt", *ROOT.glob("cpp/**/*.cpp")]
        if pattern.search(path.read_text(encoding="utf-8"))
    ]
    assert writers == []
