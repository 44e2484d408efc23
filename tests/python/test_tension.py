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
from drives import (
    builtin_fixed,
    static_tensions,
    static_tensions_over_phase,
    two_pulleys,
    with_belt_offset,
)
from wrap_closed_form import loaded_mean_rise, wrap_constants, wrap_with_backlash

import beltcore
from beltcore.errors import ConfigError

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


def test_a_static_stage_left_far_from_rest_is_refused():
    # The paper's chain at 100 N on seats of 1e9 N/m without friction: the static
    # relaxation's steps overshoot into the stiff contacts (a millimetre is 1e6 N) and it
    # wanders for all 400 iterations, about 3e5 N left (with friction it converges in 55).
    # A run from there would start from a chain torn by its contacts: refused, naming the
    # stiffest contact.
    stiff = "radial_stiffness_n_per_m = 1e9\nback_stiffness_n_per_m = 1e9"
    config = two_pulleys(22, 48, 100.0, contact=stiff + "\nfriction_coefficient = 0.0")
    with pytest.raises(ConfigError) as info:
        beltcore.simulate(config)
    message = str(info.value)
    assert message.startswith(
        "<config>: contact.radial_stiffness_n_per_m: the static stage found no state at rest: "
    )
    assert message.endswith(
        " N (or N m) left after 400 Newton iterations, against 100 N of tension (the stiffest "
        "contact makes its steps overshoot) (got 1e+09)"
    )


def hinge_chain_departures(radius, pitch, ei, tension, phases=256):
    """Belt a hinge chain's stiffness takes at one departure from a circle of its hinges,
    m: an exact (nonlinear) shooting solution at each of `phases` phases. The free
    hinges carry (EI / p) theta = T (d - y) below the line of action y = d, found by
    bisection between chains that rise through it and chains that fall away; the last
    seated hinge is the earliest whose bend stays within the polygon's."""
    kh, a = ei / pitch, 2.0 * math.asin(pitch / (2.0 * radius))

    def hinge(psi):
        return radius * math.sin(psi), radius * math.cos(psi)

    def march(x, y, phi, d, n=40, stop=True):
        xs = [x]
        for _ in range(n):
            phi -= tension * (d - y) / kh
            x, y = x + pitch * math.cos(phi), y + pitch * math.sin(phi)
            xs.append(x)
            if not stop:
                continue
            if y > d or phi > 0.5:
                return xs, +1
            if y < d - 4.0 * pitch or phi < -1.5:
                return xs, -1
        return xs, 0

    departures = []
    for n in range(phases):
        psi0 = ((n + 0.5) / phases - 0.5) * a
        for lift in range(int(0.5 * math.pi / a), -1, -1):
            psi = psi0 - lift * a
            (x0, y0), (xm, ym) = hinge(psi - a), hinge(psi)
            phi = math.atan2(ym - y0, xm - x0)
            lo, hi = ym, ym + 2.0 * pitch
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                xs, sign = march(xm, ym, phi, mid)
                lo, hi = (mid, hi) if sign > 0 else (lo, mid)
            if tension * (lo - ym) / kh <= a:
                break
        far = 12  # hinges past j0, where the span is straight
        xs, _ = march(xm, ym, phi, lo, n=far + lift + 1, stop=False)
        straight = hinge(psi0)[0] + far * pitch
        departures.append(straight - xs[far + lift])
    return departures


@pytest.mark.parametrize("tension", [100.0, 300.0])
def test_the_layout_stage_takes_the_hinge_chains_departure(tension):
    # The paper's chain leaves a pulley by whole links (sqrt(EI / T) is 0.6-1.0 pitch):
    # the layout stage's linearised departure, averaged over the chain's phase, against an
    # exact shooting solution of the hinges on 22/22 (four departures and arrivals).
    # Measured within 0.3 %; the elastica would take 30 % (300 N) and 10 % (100 N) more.
    config = two_pulleys(22, 22, tension)
    radius = 22 * 9.525e-3 / (2.0 * math.pi)
    ei = 17.3e-3 * 180.0 / math.pi * 9.525e-3
    exact = 4.0 * np.mean(hinge_chain_departures(radius, 9.525e-3, ei, tension))
    bending = beltcore.check_layout(config)["bending_length_mm"] * 1e-3
    assert bending == pytest.approx(exact, rel=0.005)


@pytest.mark.parametrize(
    ("z1", "z2", "measured"), [(22, 48, 303.20), (48, 48, 299.67), (22, 22, 298.77)]
)
def test_the_paper_belt_keeps_the_layout_tension_at_fixed_centres(z1, z2, measured):
    # With the paper's hinge stiffness (EI = 9.4e-3 N m^2) the layout stage adds the belt
    # the hinge chain takes at each departure (bending_length_mm), averaged over the
    # chain's phase on the pulley. The engine's static state sits at one phase, set by
    # simulation.belt_offset_mm: over 8 offsets a pitch its mean is within 1 % (measured
    # +0.58, +0.23 and +0.82 %; with the elastica's departure instead, offset 0 was +0.42,
    # -0.36 and -1.41 %), and one offset moves it by up to 1-4 % (22/48: -0.79 to
    # +1.48 %). Offset 0 is pinned.
    layout, engines = static_tensions_over_phase(two_pulleys(z1, z2, 300.0))
    assert layout == pytest.approx(300.0, rel=1e-6)
    assert np.mean(engines) == pytest.approx(layout, rel=0.01)
    assert engines[0] == pytest.approx(measured, abs=0.05)


def test_a_static_stage_that_runs_out_of_settling_rounds_says_so():
    # paper-layout-2, centres fixed for 150 N, a string belt (no bending stiffness) on
    # seats of 1e8 N/m, started 2.38 mm on: each relaxation re-anchors the sticking lands
    # and the chain creeps on for all 30 rounds (given 400, it settles after 140, at
    # 89.06 N against 88.42 N at 30; the friction coefficient does not matter, the anchors
    # hold the chain between rounds). The run says so rather than pass the tension its
    # anchors held off as settled.
    data = builtin_fixed("paper-layout-2", 150.0).model_dump(exclude_none=True)
    data["belt"]["bending_stiffness_nmm_per_deg"] = 0.0
    data["contact"] = {"radial_stiffness_n_per_m": 1e8, "back_stiffness_n_per_m": 1e8}
    data["simulation"]["belt_offset_mm"] = 2.38
    result = beltcore.simulate(beltcore.config.validate_config(data))
    assert result.solver["static_settled"] is False
    assert result.solver["static_settle_rounds"] == 30
    assert abs(result.solver["static_settle_change_n"]) > 1e-5 * result.static_tension_n
    assert result.static_tension_n == pytest.approx(88.42, abs=0.01)


def test_the_belt_offset_is_periodic_in_the_pitch():
    # An offset of one pitch places the same belt, its teeth numbered from the next: the
    # static tension returns to offset 0's within what friction leaves of the relaxation's
    # path (measured 1.6e-4 of it, against the 2.3 % the offset moves it over the pitch).
    config = two_pulleys(22, 48, 300.0)
    pitch = config.belt.pitch_mm
    _, start = static_tensions(config)
    _, almost_one = static_tensions(with_belt_offset(config, pitch * (1.0 - 1e-9)))
    assert almost_one == pytest.approx(start, rel=5e-4)


def test_a_belt_offset_of_a_pitch_is_refused():
    data = two_pulleys(22, 48, 300.0).model_dump(exclude_none=True)
    data["simulation"]["belt_offset_mm"] = 9.525
    with pytest.raises(ConfigError) as info:
        beltcore.config.validate_config(data)
    assert str(info.value) == (
        "<dict>: simulation.belt_offset_mm: must be smaller than belt.pitch_mm (got 9.525)"
    )


@pytest.mark.parametrize(
    ("name", "measured"),
    [("paper-layout-1", 349.85), ("paper-layout-2", 347.14), ("paper-layout-3", 352.19)],
)
def test_builtin_layouts_keep_the_layout_tension_at_fixed_centres(name, measured):
    # At 350 N, centres fixed where the layout stage's adjuster put them: the mean over 8
    # belt offsets within 1 % (measured +0.70, +0.96 and +0.72 %; offset 0 with the
    # elastica's departure -0.94, -2.2 and -0.24 %). Offset 0 is pinned.
    layout, engines = static_tensions_over_phase(builtin_fixed(name, 350.0))
    assert np.mean(engines) == pytest.approx(layout, rel=0.01)
    assert engines[0] == pytest.approx(measured, abs=0.05)


def span_tensions(result, layout):
    """Mean running tension of each span (N), in the layout's span order."""
    return [s["tension_mean_n"] for s in beltcore.summarize(result, layout)["spans"]]


def test_a_loaded_drive_transfers_the_torque_at_fixed_centres():
    # 22/48 at 300 r/min, the cam loaded with 10 N m, centres fixed for 300 N: the spans
    # differ by the torque over the cam's pitch radius. Their mean rises 6.8 % above the
    # static tension, not the T_t + T_s = 2 T_0 of a belt whose pitch matches the
    # pulleys': the grooves fit the unstretched belt, and the wrap, which floats in its
    # backlash at rest, sags once the flanks carry the load towards the tension at which
    # its pitch would match (Gerbert's solution; 230 N at the middle of the cam's wrap),
    # and the spans take up the length (the next test takes it apart). Before the
    # friction fix (a tooth landing while sliding stuck on with any tangential force) the
    # mean ran 150 N above.
    config = two_pulleys(22, 48, 300.0, rpm=300.0, torque=10.0, revs=(2, 2))
    layout = beltcore.check_layout(config)
    result = beltcore.simulate(config)
    slack, tight = span_tensions(result, layout)
    radius = 48 * 9.525e-3 / (2 * math.pi)
    assert tight - slack == pytest.approx(10.0 / radius, rel=0.03)
    mean = 0.5 * (tight + slack)
    assert mean / result.static_tension_n - 1 == pytest.approx(0.068, abs=0.01)


def loaded_slowly(contact, belt=""):
    """The loaded drive above at 60 r/min (the rise is quasi-static; 30 r/min gives the
    same), one revolution settled and one recorded: its configuration, layout report and
    result."""
    config = two_pulleys(
        22, 48, 300.0, rpm=60.0, torque=10.0, belt=belt, contact=contact, revs=(1, 1)
    )
    return config, beltcore.check_layout(config), beltcore.simulate(config)


def mean_rise(layout, result):
    """The spans' mean running tension over the static tension, less 1."""
    return np.mean(span_tensions(result, layout)) / result.static_tension_n - 1


@pytest.fixture(scope="module")
def floating():
    """The loaded drive without friction, with the default backlash."""
    return loaded_slowly("friction_coefficient = 0.0")


def test_the_two_shaft_relation_holds_where_the_wrap_keeps_its_state(floating):
    # T_t + T_s = 2 T_0 assumes the wrapped belt holds as much belt loaded as at rest.
    # Without backlash and friction it does: the flanks carry the wrapped belt at rest as
    # under load, a linear chain whose Gerbert profile sags toward S from both ends, so
    # its length changes with T_t + T_s alone and the spans keep the relation (measured
    # -0.07 %). With backlash the unloaded wrap floats inside it at the static tension;
    # under load the flanks engage and the wrap sags toward S, holding less belt, and the
    # spans take the length up: +5.0 % without friction (the next test derives it), about
    # the same with twice the default backlash (the flanks float at rest either way),
    # +7.3 % with friction.
    assert mean_rise(*loaded_slowly("backlash_mm = 0.0\nfriction_coefficient = 0.0")[1:]) == (
        pytest.approx(0.0, abs=0.005)
    )
    rise = mean_rise(*floating[1:])
    assert rise == pytest.approx(0.050, abs=0.005)
    twice = loaded_slowly("backlash_mm = 0.4\nfriction_coefficient = 0.0")
    assert mean_rise(*twice[1:]) == pytest.approx(rise, abs=0.005)


def test_the_loaded_wrap_with_backlash_follows_gerbert_with_a_dead_zone(floating):
    # The loaded drive without friction. The cam's wrap, from its tight end: the teeth
    # bear on their flanks over n_e = acosh((T1 - S) / (T2 - S)) / l pitches, the tension
    # falling as S + (T2 - S) cosh(l (n_e - i)); the rest float in their backlash at T2
    # (docs/tension.md, "The wrap with backlash"). Measured at the record's end: 10 teeth
    # bear, in one stretch from the tight end (n_e = 9.9), and the profile lies within
    # 0.51 % of its range T1 - T2 (the tolerance, 1 %, is twice that). With friction the
    # lands hold the floating teeth's tension, and the closed form does not apply.
    config, _, result = floating
    arrays, cam = result.arrays, 1
    seated = np.flatnonzero(arrays["contact_pulley"][-1, :, 2] == cam)
    teeth = len(arrays["cord_force_n"][-1])
    # The seated teeth in the belt's order (the wrap may straddle tooth 0).
    start = int(np.argmax(np.diff(np.r_[seated, seated[0] + teeth]) != 1)) + 1
    order = np.roll(seated, -start)
    flank = np.where(
        arrays["contact_pulley"][-1, order, 0] == cam, arrays["contact_force_n"][-1, order, 0], 0
    )
    cord = arrays["cord_force_n"][-1]  # joint i: between teeth i and i + 1
    if cord[order[-1]] > cord[(order[0] - 1) % teeth]:  # the tight end last: run from it
        order, flank = order[::-1], flank[::-1]
        tight_links = order  # each tooth's tight side is the joint after it
    else:
        tight_links = (order - 1) % teeth
    bearing = np.flatnonzero(flank > 0)
    first = bearing[0]
    profile = cord[tight_links[first:]]  # from the first bearing tooth's tight side
    t1, t2 = profile[0], float(np.median(profile))
    _, s, decay = wrap_constants(config, 48, result.static_tension_n)
    closed, engaged = wrap_with_backlash(t1, t2, s, decay, len(profile) - 1)
    assert len(bearing) == round(engaged)
    assert bearing[-1] - first + 1 == len(bearing)  # one engaged stretch from the tight end
    assert np.max(np.abs(profile - closed)) < 0.01 * (t1 - t2)


def test_the_loaded_mean_rise_follows_from_the_wraps_sag(floating):
    # With fixed centres the loop's elongation is fixed: each link's p T / EA, plus on the
    # wrapped links the seat compression's shortening of the pitch line, p a EA T / EA.
    # Loaded against at rest (T0 everywhere), with the wraps' profiles from the dead-zone
    # solution above: n (T_t + T_s - 2 T_0) = sum over the wraps of (1 + a EA) (T_0 - T_i),
    # n the links in each span, solved for the mean with T_t - T_s = M / R. It predicts
    # +5.08 %; the engine runs +5.05 %. Counting a wrap's end link in the span or in the
    # wrap moves the prediction by up to 0.7 points: the tolerance, 0.5 points, is that
    # closed form's own resolution (it gives +3.14 % at 5 N m, where the engine runs
    # +2.74 %).
    config, layout, result = floating
    predicted = loaded_mean_rise(config, layout, result.static_tension_n, 10.0)
    assert predicted == pytest.approx(0.0508, abs=0.0005)
    assert mean_rise(layout, result) == pytest.approx(predicted, abs=0.005)


MATCHED = "measuring_tension_n = 300.0"  # the belt's pitch fits the grooves at 300 N


def test_a_belt_whose_pitch_fits_the_grooves_at_its_tension_keeps_the_two_shaft_relation():
    # The belt's pitch length stated at 300 N, the installation tension: S = T0 on both
    # pulleys (S = (T_m / EA + a T0) / (1 / EA + a)). Each wrap's Gerbert profile then falls
    # monotonically through S, every tooth bears on the same flank, and the loop's balance
    # gives T_t + T_s = 2 T0: +0.10 % in closed form (T0 is the static 303.6 N, not 300).
    # The engine without friction runs +0.50 % (the tolerance is the closed form's 0.5
    # points, as above). With friction, at 300 r/min as in the loaded test above, +2.31 %
    # where grooves that fit the unstretched belt give +6.83 %: the lands' stick adds
    # about 1.8 points either way.
    config, layout, result = loaded_slowly("friction_coefficient = 0.0", belt=MATCHED)
    predicted = loaded_mean_rise(config, layout, result.static_tension_n, 10.0)
    assert predicted == pytest.approx(0.0010, abs=0.0005)
    assert mean_rise(layout, result) == pytest.approx(predicted, abs=0.005)
    config = two_pulleys(22, 48, 300.0, rpm=300.0, torque=10.0, belt=MATCHED, revs=(2, 2))
    layout = beltcore.check_layout(config)
    assert mean_rise(layout, beltcore.simulate(config)) == pytest.approx(0.023, abs=0.01)


@pytest.mark.parametrize("model", ["paper", "land"])
def test_a_belt_with_a_measuring_tension_keeps_the_layout_tension_at_fixed_centres(model):
    # The string belt on stiff seats of the first test, its pitch stated at 300 N: the
    # layout stage places the cam for a belt p T_m / EA per pitch shorter unstretched (the
    # grooves unchanged), and the engine, its links as long, meets that tension as before
    # (measured +0.11 % for the paper's chain, -0.06 % for the land-resolved belt).
    belt = f'{STIFF_STRING["belt"]}\n{MATCHED}\nmodel = "{model}"'
    layout, engine = static_tensions(
        two_pulleys(22, 48, 300.0, belt=belt, contact=STIFF_STRING["contact"])
    )
    assert engine == pytest.approx(layout, rel=0.005)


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


def test_a_belt_that_loses_as_rubber_does_runs_near_its_installation_tension_at_speed():
    # The same drive at 2000 r/min. The paper's damper (0.05 N mm s/deg on 17.3 N mm/deg)
    # is a loss factor c w / k of 13 at the meshing frequency, 733 Hz: it runs 35 % above.
    # A bending loss factor of 0.1 (a filled rubber's tan delta lies near 0.1-0.3 away from
    # its glass transition; not a measured value for this belt) loses as much per cycle at
    # every speed, and the spans run within the 10 % a designer is promised of the 100 N
    # (measured +9.3 %). What remains is the spans' vibration (20-25 N peak to peak): the
    # belt it takes up (Kirchhoff-Carrier), as the land-resolved belt shows
    # (docs/tension.md, "A fast drive at fixed centres").
    def run(belt):
        config = two_pulleys(22, 48, 100.0, rpm=2000.0, belt=belt, revs=(4, 2))
        layout = beltcore.check_layout(config)
        result = beltcore.simulate(config)
        return np.mean(span_tensions(result, layout)), result.static_tension_n

    rubber, static = run("bending_loss_factor = 0.1")
    viscous, _ = run("")
    assert static == pytest.approx(100.0, rel=0.01)
    assert rubber == pytest.approx(100.0, rel=0.10)
    assert rubber / static - 1 < (viscous / static - 1) / 3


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
