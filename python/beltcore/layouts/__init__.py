"""Built-in drive layouts, usable wherever a config path is (``beltcore check paper-layout-3``)."""

from __future__ import annotations

from importlib import resources


def names() -> list[str]:
    """Names of the built-in layouts, sorted."""
    files = resources.files(__name__)
    return sorted(f.name[: -len(".toml")] for f in files.iterdir() if f.name.endswith(".toml"))


def text(name: str) -> str:
    """TOML text of a built-in layout."""
    return resources.files(__name__).joinpath(f"{name}.toml").read_text(encoding="utf-8")
