"""Configuration: loading, defaults, resolution into the SI spec, and every error class."""

from __future__ import annotations

import json
import math

import pytest
from drives import EXAMPLE_TOML, REPO

import beltcore
from beltcore import _core
from beltcore.config import (
    DriveFile,
    iter_fields,
    load_config,
    parse_config,
    resolve_spec,
    validate_config,
)
from beltcore.errors import ConfigError

REQUIRED = {
    "belt",
    "belt.teeth",
    "belt.pitch_mm",
    "pulley[]",
    "pulley[].name",
    "pulley[].center_mm",
    "pulley[].drive.speed_rpm",
    # inside an optional harmonic table, these define it
    "pulley[].drive.harmonics[].order",
    "pulley[].drive.harmonics[].amplitude_rpm",
    "pulley[].load.harmonics[].order",
    "pulley[].load.harmonics[].amplitude_nm",
}


def test_example_schema_loads_and_resolves_to_si():
    config = parse_config(EXAMPLE_TOML, "example.toml")
    spec = resolve_spec(config)
    assert spec["belt"]["pitch_m"] == pytest.approx(9.525e-3, rel=1e-15)
    assert spec["belt"]["pitch_line_to_back_m"] == pytest.approx(1.3e-3, rel=1e-15)
    crank, cam, idler = spec["pulley"]
    assert crank["drive_speed_rad_per_s"] == pytest.approx(2000.0 * math.pi / 30.0, rel=1e-15)
    assert cam["drive_speed_rad_per_s"] is None
    assert cam["load_torque_n_m"] == 5.0
    assert idler["diameter_m"] == pytest.approx(0.060, rel=1e-15)
    assert idler["side"] == "back" and idler["mount"] == "slide"
    assert idler["slide_direction"] == [-1.0, 0.0]
    # Defaults: the toothed pulleys run on their teeth, the tip land is pitch - tooth width.
    assert crank["side"] == "teeth"
    assert crank["tip_land_m"] == pytest.approx((9.525 - 3.0) * 1e-3, rel=1e-12)
    assert spec["preload"] == {"tension_n": 150.0, "adjust": "idler"}
    # The C++ core accepts it as it is and writes back the same spec.
    assert json.loads(_core.normalize_spec(json.dumps(spec))) == spec


def test_a_bending_loss_factor_is_the_damping_at_the_meshing_frequency():
    # eta k / (2 pi f_mesh) in the configuration's N mm s/deg, with k in N mm/deg: the
    # belt's own damping left out becomes 0 and the spec carries the loss factor.
    profile = 'profile = "parabolic"'
    text = EXAMPLE_TOML.replace(profile, f"{profile}\nbending_loss_factor = 0.2")
    config = parse_config(text, "drive.toml")
    assert config.belt.bending_damping_nmms_per_deg == 0.0
    spec = resolve_spec(config)
    assert spec["belt"]["bending_loss_factor"] == 0.2
    assert spec["belt"]["bending_damping_n_m_s_per_rad"] == 0.0
    report = beltcore.check_layout(config)
    meshing = 22 * 2000.0 / 60.0  # teeth x r/min / 60 on the crank
    assert report["meshing_frequency_hz"] == pytest.approx(meshing, rel=1e-12)
    assert report["bending_damping_nmms_per_deg"] == pytest.approx(
        0.2 * 17.3 / (2 * math.pi * meshing), rel=1e-12
    )
    # Written back as it was read: the dumped configuration validates again.
    again = validate_config(config.model_dump(exclude_none=True))
    assert resolve_spec(again) == spec
    assert "bending_loss_factor" not in resolve_spec(parse_config(EXAMPLE_TOML))["belt"]


def test_every_optional_key_has_a_documented_default():
    for key, field in iter_fields():
        assert field.description, f"{key} has no description"
        if key not in REQUIRED:
            assert not field.is_required(), f"{key} has no default"


def test_side_defaults_by_pulley_kind():
    config = parse_config(EXAMPLE_TOML.replace('side = "back"\n', ""))
    assert [p.resolved_side for p in config.pulley] == ["teeth", "teeth", "back"]


def test_tension_without_adjust_is_only_compared():
    text = EXAMPLE_TOML.replace('adjust = "idler"', "").replace("tension_n = 150.0", "")
    assert resolve_spec(parse_config(text))["preload"] == {"tension_n": 0.0, "adjust": ""}


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (("teeth = 132", 'teeth = "many"'), "belt.teeth: must be an integer (got 'many')"),
        (("teeth = 132", "teeth = -3"), "belt.teeth: must be > 2 (got -3)"),
        (("pitch_mm = 9.525\n", ""), "belt.pitch_mm: is required"),
        (
            ("center_mm = [0.0, 0.0]", "centre_mm = [0.0, 0.0]"),
            "pulley[0].centre_mm: unknown key; did you mean 'center_mm'?",
        ),
        (
            ("[preload]", "[preloads]"),
            "preloads: unknown key; did you mean 'preload'?",
        ),
        (
            ('side = "back"', 'side = "front"'),
            "pulley[2].side: must be one of 'teeth' or 'back' (got 'front')",
        ),
        (
            ("center_mm = [0.0, 450.0]", "center_mm = [0.0, 450.0, 1.0]"),
            "pulley[1].center_mm: must have exactly 2 entries (got [0, 450, 1])",
        ),
        (
            ("drive = { speed_rpm = 2000.0 }", ""),
            "pulley: exactly one pulley needs a drive = { speed_rpm = ... } (got 0 driven)",
        ),
        (
            ("load = { torque_nm = 5.0 }", "drive = { speed_rpm = 900.0 }"),
            "pulley: exactly one pulley needs a drive = { speed_rpm = ... } "
            "(got 2 driven: crank, cam)",
        ),
        (
            ('name = "cam"', 'name = "crank"'),
            "pulley[1].name: must be unique (got 'crank')",
        ),
        (
            ('adjust = "idler"', 'adjust = "idlr"'),
            "preload.adjust: must name a pulley ('crank', 'cam', 'idler') (got 'idlr')",
        ),
        (
            ("diameter_mm = 60.0", "diameter_mm = 60.0\nteeth = 20"),
            "pulley[2].diameter_mm: give exactly one of teeth (toothed pulley) or diameter_mm "
            "(plain pulley) (got 60)",
        ),
        (
            ("diameter_mm = 60.0", ""),
            "pulley[2].teeth: give exactly one of teeth (toothed pulley) or diameter_mm "
            "(plain pulley)",
        ),
        (
            ("slide_direction = [-1.0, 0.0]", "slide_direction = [0.0, 0.0]"),
            "pulley[2].slide_direction: must not be the zero vector (got [0, 0])",
        ),
        (
            ('profile = "parabolic"', 'profile = "parabolic"\ntooth_width_mm = 9.6'),
            "belt.tooth_width_mm: must be smaller than pitch_mm (got 9.6)",
        ),
        (
            ('profile = "parabolic"', 'profile = "parabolic"\nmeasuring_tension_n = 4500.0'),
            "belt.measuring_tension_n: must be at most 1 % of cord_stiffness_n (4000 N: at "
            "most 1 % of cord strain) (got 4500)",
        ),
        (
            (
                'profile = "parabolic"',
                'profile = "parabolic"\nbending_loss_factor = 0.1\n'
                "bending_damping_nmms_per_deg = 0.05",
            ),
            "belt.bending_loss_factor: replaces bending_damping_nmms_per_deg, which must then be "
            "left out or 0 (is 0.05) (got 0.1)",
        ),
        (
            ('profile = "parabolic"', 'profile = "parabolic"\nbending_loss_factor = 2.5'),
            "belt.bending_loss_factor: must be <= 2 (got 2.5)",
        ),
        (
            ("speed_rpm = 2000.0", "speed_rpm = 0.0"),
            "pulley[0].drive.speed_rpm: must be >= 0.001 (got 0)",
        ),
        (
            ("[preload]", "[simulation]\nmax_step_us = 100.0\n\n[preload]"),
            "simulation.max_step_us: must be <= 50 (got 100)",
        ),
    ],
)
def test_validation_errors_name_key_rule_and_value(edit, message):
    old, new = edit
    assert old in EXAMPLE_TOML
    with pytest.raises(ConfigError) as info:
        parse_config(EXAMPLE_TOML.replace(old, new, 1), "drive.toml")
    assert str(info.value) == f"drive.toml: {message}"


def test_toml_syntax_error_gives_line_and_column():
    with pytest.raises(ConfigError) as info:
        parse_config("[belt]\nteeth = \n", "bad.toml")
    assert str(info.value) == "bad.toml: line 2, column 9: invalid TOML: Invalid value"


def test_missing_file_lists_builtin_layouts():
    with pytest.raises(ConfigError) as info:
        load_config("no-such-drive.toml")
    assert str(info.value) == (
        "no-such-drive.toml: no such file or built-in layout "
        "(built-in: paper-layout-1, paper-layout-2, paper-layout-3)"
    )


def test_validate_config_accepts_a_mapping():
    config = validate_config(
        {
            "belt": {"teeth": 90, "pitch_mm": 9.525},
            "pulley": [
                {"name": "a", "teeth": 30, "center_mm": [0, 0], "drive": {"speed_rpm": 1000}},
                {"name": "b", "teeth": 30, "center_mm": [300, 0]},
            ],
        }
    )
    assert isinstance(config, DriveFile)
    # Two equal 30-tooth pulleys 300 mm apart: path = 2 x 300 + 30 p.
    report = beltcore.check_layout(config)
    assert report["path_length_mm"] == pytest.approx(600.0 + 30 * 9.525, rel=1e-13)


def test_config_reference_page_is_current():
    from beltcore.reference import config_reference_markdown

    page = (REPO / "docs" / "config-reference.md").read_text(encoding="utf-8")
    assert page == config_reference_markdown(), "run: python -m beltcore.reference > docs/..."
