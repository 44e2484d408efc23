"""The contact parameters, described once in the engine (model_spec.hpp,
kContactParameters): the configuration's [contact] keys, defaults, bounds and descriptions
are the table's, the configuration resolves each key to the spec's in the table's unit,
and every value the configuration accepts the spec accepts too."""

from __future__ import annotations

import json
import math

import pytest
from drives import SMALL

import beltcore
from beltcore import _core
from beltcore.config import ContactConfig, resolve_spec
from beltcore.errors import ConfigError

PARAMETERS = _core.contact_parameters()


def test_contact_keys_are_the_tables():
    assert list(ContactConfig.model_fields) == [p["config_key"] for p in PARAMETERS]
    for p in PARAMETERS:
        field = ContactConfig.model_fields[p["config_key"]]
        assert field.default == p["default"]
        assert field.description == p["description"]


def test_defaults_resolve_to_the_spec_in_the_tables_unit():
    spec = resolve_spec(beltcore.parse_config(SMALL, "small.toml"))
    assert list(spec["contact"]) == [p["key"] for p in PARAMETERS]
    for p in PARAMETERS:
        si = (
            math.radians(p["default"])
            if p["config_key"].endswith("_deg")
            else p["default"] * p["config_unit"]
        )
        assert spec["contact"][p["key"]] == pytest.approx(si, rel=1e-15), p["key"]


def _with_contact(key: str, value: float) -> str:
    return SMALL + f"\n[contact]\n{key} = {value!r}\n"


@pytest.mark.parametrize(
    "p",
    [p for p in PARAMETERS if p["upper"] == "le" and p["key"] != "force_height_m"],
    ids=lambda p: p["config_key"],
)
def test_the_largest_value_the_configuration_takes_the_spec_takes(p):
    top = ContactConfig.model_fields[p["config_key"]].metadata
    upper = next(m.le for m in top if getattr(m, "le", None) is not None)
    assert upper * p["config_unit"] == pytest.approx(p["max"], rel=1e-12)
    spec = resolve_spec(beltcore.parse_config(_with_contact(p["config_key"], upper), "x.toml"))
    back = json.loads(_core.normalize_spec(json.dumps(spec)))
    assert back["contact"][p["key"]] == pytest.approx(p["max"], rel=1e-12)


def test_a_value_past_the_spec_bound_is_refused_in_the_keys_unit():
    # N s/m as the spec's: 1e9 (before the table, the configuration held it to 1e6)
    beltcore.parse_config(_with_contact("flank_damping_ns_per_m", 1.0e9), "x.toml")
    with pytest.raises(ConfigError) as error:
        beltcore.parse_config(_with_contact("flank_damping_ns_per_m", 2.0e9), "x.toml")
    assert str(error.value) == (
        "x.toml: contact.flank_damping_ns_per_m: must be <= 1e+09 (got 2e+09)"
    )
