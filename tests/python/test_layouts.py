"""Built-in layouts: the paper's three rigs, congruent with Table 2 at both preloads."""

from __future__ import annotations

import math

import pytest

import beltcore
from beltcore.config import load_config, validate_config

PITCH_MM = 9.525
RHO = 0.12
EA = 4.0e5

# Paper Table 2: belt teeth, idle toothed pulleys, plain idlers.
TABLE_2 = {
    "paper-layout-1": (132, 0, 1),
    "paper-layout-2": (162, 1, 2),
    "paper-layout-3": (217, 1, 1),
}


def test_builtin_layouts_are_listed():
    assert beltcore.builtin_layouts() == sorted(TABLE_2)


@pytest.mark.parametrize("name", sorted(TABLE_2))
def test_layout_matches_table_2(name):
    teeth, idle_toothed, plain = TABLE_2[name]
    config = load_config(name)
    assert config.belt.teeth == teeth
    by_teeth = sorted(p.teeth for p in config.pulley if p.toothed and p.drive is None and p.load)
    assert by_teeth == [48]  # the cam
    crank = next(p for p in config.pulley if p.drive is not None)
    assert crank.teeth == 22
    assert sum(1 for p in config.pulley if p.toothed and not p.drive and not p.load) == idle_toothed
    assert sum(1 for p in config.pulley if not p.toothed) == plain
    adjust = next(p for p in config.pulley if p.name == config.preload.adjust)
    assert adjust.eccentric_pivot_mm is not None  # preload on an eccentric idler


@pytest.mark.parametrize("name", sorted(TABLE_2))
@pytest.mark.parametrize("tension_n", [150.0, 350.0])
def test_layout_reaches_both_paper_preloads(name, tension_n):
    data = load_config(name).model_dump(exclude_none=True)
    data["preload"]["tension_n"] = tension_n
    report = beltcore.check_layout(validate_config(data))
    teeth = TABLE_2[name][0]
    belt_mm = teeth * PITCH_MM
    assert report["belt_length_mm"] == pytest.approx(belt_mm, rel=1e-15)
    # Congruence: the stretched belt equals the path, strain = T / EA.
    assert report["preload_tension_n"] == pytest.approx(tension_n, rel=1e-9)
    # The bending stiffness takes bending_length_mm of it at the pulleys.
    assert report["path_length_mm"] + report["bending_length_mm"] == pytest.approx(
        belt_mm * (1 + tension_n / EA), rel=1e-12
    )
    assert 0.0 < report["bending_length_mm"] < 0.5
    # Path length = spans + arcs on the pitch-line diameters.
    arcs = sum(p["path_diameter_mm"] / 2 * math.radians(p["wrap_deg"]) for p in report["pulleys"])
    spans = sum(s["length_mm"] for s in report["spans"])
    assert spans + arcs == pytest.approx(report["path_length_mm"], rel=1e-12)
    # Signed wraps close the loop: + for the teeth side, - for the back.
    signed = sum(p["wrap_deg"] * (1 if p["side"] == "teeth" else -1) for p in report["pulleys"])
    assert signed == pytest.approx(360.0, abs=1e-9)
    # The eccentric moved the tensioner less than its throw (5 mm) x 2.
    assert report["preload_adjustment"]["moved_mm"] <= 10.0
    assert not [w for w in report["warnings"] if "teeth in mesh" in w]


@pytest.mark.parametrize("name", sorted(TABLE_2))
def test_layout_kinematics_and_string_modes(name):
    report = beltcore.check_layout(load_config(name))
    # 22-tooth crank at 2000 r/min.
    assert report["meshing_frequency_hz"] == pytest.approx(22 * 2000 / 60, rel=1e-12)
    v = report["belt_speed_m_per_s"]
    assert v == pytest.approx(22 * PITCH_MM * 1e-3 * 2000 / 60, rel=1e-12)
    for p in report["pulleys"]:
        if p["teeth"] and p["side"] == "teeth":
            assert p["teeth_in_mesh"] == pytest.approx(p["wrap_deg"] / 360 * p["teeth"], rel=1e-12)
            assert p["speed_rpm"] == pytest.approx(2000 * 22 / p["teeth"], rel=1e-12)
    for s in report["spans"]:
        length, tension = s["length_mm"] * 1e-3, s["tension_n"]
        c = math.sqrt(tension / RHO)
        for n in (1, 2, 10):
            f = n / (2 * length) * c  # paper eq. 2
            assert s["frequencies_hz"][n - 1] == pytest.approx(f, rel=1e-12)
            assert s["frequencies_moving_hz"][n - 1] == pytest.approx(
                f * (1 - v**2 / c**2), rel=1e-12
            )
    for r in report["resonances"]:
        span = next(s for s in report["spans"] if f"{s['from']}->{s['to']}" == r["span"])
        f1 = span["frequencies_moving_hz"][0]
        assert r["mode"] == round(r["meshing_frequency_hz"] / f1)
        assert abs(r["separation_percent"]) <= 50.0 * f1 / r["meshing_frequency_hz"] + 1e-9
    # The cam load: tight minus slack = torque / cam pitch radius (frictionless statics).
    cam = next(p for p in load_config(name).pulley if p.load)
    r_cam = cam.teeth * PITCH_MM / (2 * math.pi) * 1e-3
    tensions = [s["tension_n"] for s in report["spans"]]
    assert max(tensions) - min(tensions) == pytest.approx(cam.load.torque_nm / r_cam, rel=1e-9)


def test_plain_table_aligns_its_columns_and_takes_no_rows():
    from beltcore.layout import format_table

    assert format_table(["span", "f1_hz"], [["crank->cam", "85.0"], ["a->b", "120.5"]]) == [
        "span        f1_hz",
        "----------  -----",
        "crank->cam   85.0",
        "a->b        120.5",
    ]
    assert format_table(["span", "f1_hz"], []) == ["span  f1_hz", "----  -----"]
