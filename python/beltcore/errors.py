"""Errors a user can act on: they name the file, the key, the rule and the value."""

from __future__ import annotations

from typing import Any


class Shown(str):
    """A value already formatted for a message (the C++ core's InputError.value): shown as
    it is."""


def show_value(value: Any) -> str:
    """The value as an error message shows it: strings quoted, numbers plain."""
    if isinstance(value, Shown):
        return str(value)
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {show_value(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(show_value(v) for v in value) + "]"
    return str(value)


class ConfigError(ValueError):
    """Bad user input.

    Formats as ``FILE: key.path: rule (got VALUE)``; the CLI prints it after ``error:``
    and exits with status 2.
    """

    def __init__(self, source: str, key: str, rule: str, value: Any = None, *, has_value=None):
        self.source = source
        self.key = key
        self.rule = rule
        self.value = value
        self.has_value = value is not None if has_value is None else has_value
        super().__init__(str(self))

    def __str__(self) -> str:
        text = f"{self.key}: {self.rule}" if self.key else self.rule
        if self.has_value:
            text += f" (got {show_value(self.value)})"
        return f"{self.source}: {text}" if self.source else text


def from_core(exc: Exception, source: str) -> ConfigError:
    """A ConfigError from the C++ core's InputError (beltcore._core.InputError), from its
    fields key, rule and value (the value as the core formats it; empty: none)."""
    return ConfigError(source, exc.key, exc.rule, Shown(exc.value), has_value=bool(exc.value))
