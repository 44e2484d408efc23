"""Shared helpers for the Python tests."""

from __future__ import annotations

import textwrap

import pytest

from beltcore.cli import main


class CliResult:
    def __init__(self, code: int, out: str, err: str):
        self.code, self.out, self.err = code, out, err


@pytest.fixture
def cli(capsys):
    """Runs the beltcore CLI in-process; returns its exit code, stdout and stderr."""

    def run(*args: str) -> CliResult:
        try:
            code = main(list(args))
        except SystemExit as exc:  # argparse usage errors
            code = exc.code
        captured = capsys.readouterr()
        return CliResult(code, captured.out, captured.err)

    return run


@pytest.fixture
def write_toml(tmp_path):
    """Writes TOML text to a file in a temporary folder; returns its path as a string."""

    def write(text: str, name: str = "drive.toml") -> str:
        path = tmp_path / name
        path.write_text(textwrap.dedent(text), encoding="utf-8")
        return str(path)

    return write
