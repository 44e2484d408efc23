"""Property: whatever a configuration holds, `beltcore check` exits 0, or exits 2 with one
line naming the file and a key (issue 25). Inputs are a valid drive with a few keys of the
schema set to values of any kind, or removed.

BELTCORE_PROPERTY_EXAMPLES sets how many inputs are tried (default 150; the search is
derandomised, so a run is repeatable).
"""

from __future__ import annotations

import json
import os
import re

import pytest
import tomllib
from test_hardening import DRIVE

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from beltcore.config import iter_fields  # noqa: E402

EXAMPLES = int(os.environ.get("BELTCORE_PROPERTY_EXAMPLES", "150"))

# Every key of the schema, with a concrete index for each array of tables: the drive's
# first and second pulley, and the first harmonic.
KEYS = sorted(
    {
        key.replace("pulley[]", f"pulley[{i}]").replace("harmonics[]", "harmonics[0]")
        for key, _ in iter_fields()
        for i in (0, 1)
    }
)

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")
# What follows "error: FILE: " in a refusal: a key and its rule, or a TOML syntax error.
KEY_FIRST = re.compile(r"^([A-Za-z_][\w.\[\]-]*: |line \d+, column \d+: invalid TOML)")


def toml_value(value) -> str:
    """A value as inline TOML (every table inline, so any nesting is one line)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if value != value:
            return "nan"
        if value in (float("inf"), float("-inf")):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        # JSON's escapes are TOML's, but for DEL, which TOML wants escaped too.
        return json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    items = (
        f"{k if _BARE_KEY.match(k) else json.dumps(k)} = {toml_value(v)}" for k, v in value.items()
    )
    return "{ " + ", ".join(items) + " }"


def toml_text(data: dict) -> str:
    return "".join(f"{k} = {toml_value(v)}\n" for k, v in data.items())


# TOML integers are 64-bit; floats of any size, inf and nan. The values that broke the
# engine once (issue 25) are drawn often.
nasty = st.sampled_from(
    [float("inf"), float("-inf"), float("nan"), 1e300, -1e300, 2**32 + 116, 10**12, -(2**40)]
)
scalars = st.one_of(
    nasty,
    nasty,
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.sampled_from([0, 1, -1, 2, 3, 5, 6, 10_000, 10_001, 2**31]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, 0.5, 9.525, 100.0, 1e6]),
    st.text(alphabet=st.characters(exclude_categories=["Cs"]), max_size=8),
    st.sampled_from(["", "crank", "cam", "cr\x00ank", "teeth", "back", "parabolic"]),
    st.booleans(),
)
values = st.one_of(
    scalars,
    st.lists(scalars, max_size=3),
    st.dictionaries(st.sampled_from(["order", "amplitude_rpm", "torque_nm", "x"]), scalars),
)
# (key, value) pairs; None removes the key.
edits = st.lists(st.tuples(st.sampled_from(KEYS), st.one_of(st.none(), values)), max_size=3)


def apply(data: dict, key: str, value) -> None:
    """Sets (or removes, value None) a dotted key, making tables on the way; a path that
    runs through a value or off an array is left as it is."""
    parts = re.findall(r"([^.\[\]]+)(?:\[(\d+)\])?", key)
    node = data
    for i, (name, index) in enumerate(parts):
        last = i == len(parts) - 1
        if not isinstance(node, dict):
            return
        if index:
            seq = node.get(name)
            if not isinstance(seq, list) or int(index) >= len(seq):
                return
            if last:
                if value is None:
                    del seq[int(index)]
                else:
                    seq[int(index)] = value
                return
            node = seq[int(index)]
        elif last:
            if value is None:
                node.pop(name, None)
            else:
                node[name] = value
        else:
            node = node.setdefault(name, {})


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(edits=edits)
def test_check_exits_0_or_2_with_one_line_naming_a_key(cli, tmp_path, edits):
    data = tomllib.loads(DRIVE)
    for key, value in edits:
        apply(data, key, value)
    path = tmp_path / "drive.toml"
    path.write_text(toml_text(data), encoding="utf-8")
    result = cli("check", str(path))
    assert result.code in (0, 2), result.err
    if result.code == 2:
        lines = result.err.strip().splitlines()
        assert len(lines) == 1, result.err
        assert "internal error" not in lines[0] and "Traceback" not in result.err
        # "error: FILE: key: rule ..." (or "error: FILE: rule" for the file as a whole)
        assert lines[0].startswith(f"error: {path}: "), lines[0]
        rest = lines[0].removeprefix(f"error: {path}: ")
        assert re.match(KEY_FIRST, rest), rest
