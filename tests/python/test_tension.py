"""The belt's tension at fixed centres: the engine's static stage against the layout stage,
and the running tensions of a loaded and a fast drive (issue: the belt's tension tells the
truth).

The drives: a 132-tooth belt on 22/48, 48/48 and 22/22 pulleys, the centres placed by the
layout stage for a static tension, then fixed; and the built-in layouts with their
centres fixed where the layout stage's adjuster put them.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from drives import builtin_fixed, static_tensions, two_pulleys

import beltcore

STIFF_STRING = dict(
    belt="bending_stiffness_nmm_per_deg = 0.0",
    contact="radial_stiffness_n_per_m = 1e9\nback_stiffness_n_per_m = 1e9",
)


@pytest.mark.parametrize(("z1", "z2"), [(22, 48), (48, 48), (22, 22)])
def test_a_string_belt_keeps_the_layout_tension_at_fixed_centres(z1, z2):
    # A belt without bending stiffness on stiff seats: the engine's static tension is the
    # belt-length congruence's, EA (L - N p) / (N p). Measured within 0.16 %. Before the
    # pulleys had their own geometry (each groove cut for the chain stretched by the
    # tension), 22/48 ran 41 % above it: the wrapped belt took none of the strain.
    layout, engine = static_tensions(two_pulleys(z1, z2, 300.0, **STIFF_STRING))
    assert engine == pytest.approx(layout, rel=0.005)


@pytest.mark.parametrize(
    ("z1", "z2", "measured"), [(22, 48, 301.26), (48, 48, 298.92), (22, 22, 295.76)]
)
def test_the_paper_belt_keeps_the_layout_tension_at_fixed_centres(z1, z2, measured):
    # With the paper's hinge stiffness (EI = 9.4e-3 N m^2) the layout stage adds the belt
    # the elastica takes at each departure (bending_length_mm). The hinge chain, one rigid
    # link per pitch, leaves the polygon of its wrap differently: it matches within
    # 0.5 % where the departure's decay length sqrt(EI / T) = 5.6 mm is short against the
    # pulley (48 teeth) and falls 1.4 % short on a 22/22 drive. What remains is pinned.
    layout, engine = static_tensions(two_pulleys(z1, z2, 300.0))
    assert layout == pytest.approx(300.0, rel=1e-6)
    assert engine == pytest.approx(layout, rel=0.015)
    assert engine == pytest.approx(measured, abs=0.05)


@pytest.mark.parametrize(
    ("name", "measured"),
    [("paper-layout-1", 346.70), ("paper-layout-2", 342.31), ("paper-layout-3", 349.16)],
)
def test_builtin_layouts_keep_the_layout_tension_at_fixed_centres(name, measured):
    # At 350 N, centres fixed where the layout stage's adjuster put them: within 2.3 %
    # (layout 2's two 60 mm plain idlers, where the hinge chain's departure differs most
    # from the elastica's). What remains is pinned.
    layout, engine = static_tensions(builtin_fixed(name, 350.0))
    assert engine == pytest.approx(layout, rel=0.025)
    assert engine == pytest.approx(measured, abs=0.05)


def span_tensions(result, layout):
    """Mean running tension of each span (N), in the layout's span order."""
    return [s["tension_mean_n"] for s in beltcore.summarize(result, layout)["spans"]]


def test_a_loaded_drive_transfers_the_torque_at_fixed_centres():
    # 22/48 at 300 r/min, the cam loaded with 10 N m, centres fixed for 300 N: the spans
    # differ by the torque over the cam's pitch radius. Their mean rises 6.8 % above the
    # static tension, not the T_t + T_s = 2 T_0 of a belt whose pitch matches the
    # pulleys': the grooves fit the unstretched belt, so once the flanks carry the load
    # the wrapped belt's tension sags towards the tension at which its pitch would match
    # (Gerbert's solution; 230 N at the middle of the cam's wrap), and the spans take up
    # the length. Before the friction fix (a tooth landing while sliding stuck on with
    # any tangential force) the mean ran 150 N above.
    config = two_pulleys(22, 48, 300.0, rpm=300.0, torque=10.0, revs=(2, 2))
    layout = beltcore.check_layout(config)
    result = beltcore.simulate(config)
    slack, tight = span_tensions(result, layout)
    radius = 48 * 9.525e-3 / (2 * math.pi)
    assert tight - slack == pytest.approx(10.0 / radius, rel=0.03)
    mean = 0.5 * (tight + slack)
    assert mean / result.static_tension_n - 1 == pytest.approx(0.068, abs=0.01)


def test_a_fast_drive_runs_above_its_installation_tension():
    # 22/48 at 100 N and 1000 r/min, unloaded: the spans run 15 % above the static
    # tension (fixed centres keep the belt's length; rho v^2 is 1.6 N). The rise grows
    # with the speed, not its square (7.5 % at 500 r/min, 35 % at 2000), so it is not
    # inertial: the paper's viscous hinge damper, whose moment at the departures (where
    # each hinge unbends by 2 pi / z in a pitch's travel) equals the hinge spring's at
    # 1000 r/min, holds the leaving belt bent and lengthens its path; without it the rise
    # halves. What remains is pinned.
    def rise(belt):
        config = two_pulleys(22, 48, 100.0, rpm=1000.0, belt=belt, revs=(4, 2))
        layout = beltcore.check_layout(config)
        result = beltcore.simulate(config)
        return np.mean(span_tensions(result, layout)) / result.static_tension_n - 1

    with_damper = rise("")
    without = rise("bending_damping_nmms_per_deg = 0.0")
    assert with_damper == pytest.approx(0.15, abs=0.02)
    assert without == pytest.approx(0.5 * with_damper, rel=0.3)


def test_the_installation_tension_for_a_running_tension_holds_to_first_order():
    # The summary's installation tension for a chosen running tension is that less the
    # run's offset (running mean less static). On the loaded 22/48 drive at 300 r/min,
    # installed by its adjuster at 300 N, the spans run about 20 N above; installed at
    # the summary's figure for 300 N they run within 1 % of 300 N (the offset grows with
    # the tension by a few per cent of the change).
    def run(tension, target=None):
        config = two_pulleys(22, 48, tension, torque=10.0, revs=(2, 2), adjusted=True)
        result = beltcore.simulate(config)
        return beltcore.summarize(result, beltcore.check_layout(config), target_n=target)

    first = run(300.0, target=300.0)["tension"]
    assert first["offset_n"] == pytest.approx(first["running_mean_n"] - 300.0, abs=0.05)
    assert first["installation_for_n"] == pytest.approx(300.0 - first["offset_n"], rel=1e-12)
    assert first["offset_n"] > 10.0
    second = run(first["installation_for_n"])["tension"]
    assert second["running_mean_n"] == pytest.approx(300.0, rel=0.01)
