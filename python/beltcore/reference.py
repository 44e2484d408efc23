"""The configuration reference page, generated from the pydantic models so it cannot drift.

``python -m beltcore.reference > docs/config-reference.md`` rewrites it; a test checks that
the committed page matches.
"""

from __future__ import annotations

from typing import Any

from pydantic_core import PydanticUndefined

from beltcore.config import iter_fields


def _default(field: Any) -> str:
    if field.is_required():
        return "required"
    if field.default_factory is not None:
        return "(table)"
    if field.default is None or field.default is PydanticUndefined:
        return "none"
    value = field.default
    return (
        f'"{value}"'
        if isinstance(value, str)
        else f"{value:g}"
        if isinstance(value, float)
        else str(value)
    )


def config_reference_markdown() -> str:
    """The reference page as Markdown."""
    lines = [
        "# Configuration reference",
        "",
        "Generated from `python/beltcore/config.py` by `python -m beltcore.reference`; do not",
        "edit by hand. Every key carries its unit in its name; `pulley[]` is the `[[pulley]]`",
        "array, in the order the belt runs over the pulleys.",
        "",
        "| key | default | meaning |",
        "|---|---|---|",
    ]
    for key, field in iter_fields():
        description = (field.description or "").replace("|", "\\|")
        lines.append(f"| `{key}` | {_default(field)} | {description} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(config_reference_markdown(), end="")
