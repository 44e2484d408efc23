"""Reading input files with one-line errors, and writing output files safely: through a
temporary name in the same folder, renamed at the end, so a failed or interrupted write
never leaves a partial file behind. The command line turns SIGTERM and SIGHUP into an
exception as Ctrl-C is (``beltcore.cli``), so an interrupted write is removed on those too.
Output files get the mode the umask gives a new file (as ``beltcore-sim``'s do), not the
0600 of a private temporary file."""

from __future__ import annotations

import csv
import os
import secrets
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TypeVar

from pydantic import BaseModel, ValidationError

from beltcore.config import parse_toml
from beltcore.errors import ConfigError

Model = TypeVar("Model", bound=BaseModel)


def read_toml_model(path: str | Path, model: type[Model], root_key: str) -> tuple[Model, Path]:
    """Reads a TOML file into a pydantic model; returns it and the folder its relative
    paths refer to. Raises ConfigError naming the file, the key (root_key for the file as a
    whole), the rule and the value."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(str(path), "", f"cannot read the file: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(str(path), "", f"cannot read the file: {exc}") from None
    data = parse_toml(text, str(path))
    try:
        return model.model_validate(data), path.parent
    except ValidationError as exc:
        error = exc.errors(include_url=False)[0]
        key = ".".join(str(p) for p in error["loc"]) or root_key
        value = error.get("input")
        shown = not isinstance(value, dict) and error["type"] != "value_error"
        raise ConfigError(
            str(path), key, error["msg"].removeprefix("Value error, "), value, has_value=shown
        ) from None


def read_csv_rows(path: str | Path) -> tuple[list[str], list[dict[str, str]]]:
    """The header and the rows of a CSV file. Raises ConfigError if it cannot be read."""
    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            return list(reader.fieldnames or []), list(reader)
    except OSError as exc:
        raise ConfigError(str(path), "", f"cannot read the file: {exc.strerror}") from None


def check_output_folder(folder: str | Path, label: str, key: str) -> None:
    """Checks, before any work is done, that `folder` is or can be made a folder this
    process can write in: its nearest existing ancestor is a folder that takes a new file.
    Raises ConfigError naming `label` (the path as given) and `key` (the option)."""
    existing = Path(folder) if str(folder) else Path(".")
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise ConfigError(label, key, f"'{existing}' is a file, not a folder")
    try:
        fd, probe = tempfile.mkstemp(prefix=".beltcore-probe.", suffix=".tmp", dir=existing)
    except OSError as exc:
        raise ConfigError(label, key, f"cannot write in '{existing}' ({exc.strerror})") from None
    os.close(fd)
    os.unlink(probe)


def _new_temporary(path: Path) -> Path:
    """A new empty file ``.NAME.XXXXXXXX.tmp`` beside `path`, created as any new file is
    (mode 0666 less the umask: ``tempfile.mkstemp``'s 0600 would survive the rename)."""
    folder = path.parent if str(path.parent) else Path(".")
    for _ in range(100):
        tmp = folder / f".{path.name}.{secrets.token_hex(4)}.tmp"
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        os.close(fd)
        return tmp
    raise FileExistsError(f"no free temporary name beside {path}")


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yields a temporary path to write (an empty file, mode as the umask says); on
    success it replaces `path`, on error or interruption it is removed."""
    path = Path(path)
    tmp = _new_temporary(path)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text_atomically(path: str | Path, text: str) -> None:
    """Writes text to `path` through a temporary file."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
