"""The belt as a radiator: A-weighting, strip meshes, face velocities and their time
convention, coupling of the spans, the rigid plane, and `beltcore run` end to end."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

import beltcore
from beltcore import acoustics
from beltcore.belt_radiation import (
    StripGeometry,
    a_weighting_db,
    belt_mesh,
    face_velocity,
    far_field_points,
    radiation_options,
    sound_power,
)
from beltcore.errors import ConfigError
from beltcore.simulation import Result, SpanProbes

RHO_C2 = 2 * 1.21 * 343.0  # 2 rho0 c0, kg/(m^2 s)


def test_a_weighting_matches_the_iec_61672_table():
    # IEC 61672-1 Table 3, at the exact base-ten frequencies 1000 x 10^(n/10) Hz, the
    # tabulated values rounded to 0.1 dB.
    table = [-70.4, -63.4, -56.7, -50.5, -44.7, -39.4, -34.6, -30.2, -26.2, -22.5, -19.1]
    table += [-16.1, -13.4, -10.9, -8.6, -6.6, -4.8, -3.2, -1.9, -0.8, 0.0, 0.6, 1.0]
    table += [1.2, 1.3, 1.2, 1.0, 0.5, -0.1, -1.1, -2.5, -4.3, -6.6, -9.3]
    n = np.arange(-20, 14)
    np.testing.assert_allclose(a_weighting_db(1000.0 * 10 ** (n / 10)), table, atol=0.1)
    assert a_weighting_db(1000.0) == 0.0  # the normalisation is exact


def span(start, end, normal, amplitude, *, frm="a", to="b", probes=41):
    """A SpanProbes with probe amplitudes amplitude(s) (engine convention) at one frequency."""
    start, end = np.asarray(start, float), np.asarray(end, float)
    length = float(np.hypot(*(end - start)))
    position = np.linspace(0.0, length, probes)
    x = np.broadcast_to(np.asarray(amplitude(position), np.complex128), position.shape)
    arrays = {
        "start_m": start,
        "end_m": end,
        "normal": np.asarray(normal, float),
        "position_m": position,
        "point_m": start + np.outer(position / length, end - start),
        "velocity_amplitude_m_per_s": x.reshape(1, -1).copy(),
    }
    return SpanProbes(frm, to, length, arrays)


def result_of(spans, frequency_hz, *, back_m=0.0025, toml=""):
    """A Result carrying only what the radiation stage reads."""
    belt = {
        "width_m": 0.025,
        "pitch_m": 9.525e-3,
        "pitch_line_to_back_m": back_m,
        "pitch_line_differential_m": 0.686e-3,
        "tooth_height_m": 3.5e-3,
        "mass_per_length_kg_per_m": 0.12,
    }
    return Result(
        arrays={},
        spec={"belt": belt},
        config_toml=toml,
        solver={},
        settle_s=0.0,
        static_tension_n=300.0,
        spans=list(spans),
        analysis_frequencies_hz=np.array([frequency_hz]),
    )


def face_areas_and_normals(mesh):
    corner = mesh.vertices[mesh.faces]
    cross = np.cross(corner[:, 2] - corner[:, 0], corner[:, 3] - corner[:, 1])
    area = 0.5 * np.linalg.norm(cross, axis=1)
    return area, cross / (2 * area[:, None]), corner.mean(axis=1)


GEOMETRY = StripGeometry(
    width_m=0.025, thickness_m=0.005, back_offset_m=0.0013, element_size_m=0.01
)


def test_strip_mesh_is_the_span_box():
    # A 173.2 mm span at 30 deg: the strip's area, volume and placement are exact.
    t = np.array([math.cos(math.pi / 6), math.sin(math.pi / 6)])
    n = np.array([-t[1], t[0]])
    s = span([0.1, -0.05], [0.1, -0.05] + 0.1732 * t, n, lambda x: 1.0)
    mesh = belt_mesh([s], GEOMETRY)
    L, W, T = 0.1732, 0.025, 0.005
    area, normal, centroid = face_areas_and_normals(mesh)
    assert area.sum() == pytest.approx(2 * (L * W + L * T + W * T), rel=1e-12)
    volume = np.sum(np.einsum("ij,ij->i", centroid, normal) * area) / 3  # divergence theorem
    assert volume == pytest.approx(L * W * T, rel=1e-9)
    assert area[mesh.side == 1].sum() == pytest.approx(L * W, rel=1e-12)
    assert area[mesh.side == -1].sum() == pytest.approx(L * W, rel=1e-12)
    across = (mesh.vertices[:, :2] - [0.1, -0.05]) @ n
    assert across.min() == pytest.approx(-0.0013, abs=1e-15)  # the belt back
    assert across.max() == pytest.approx(T - 0.0013, abs=1e-15)
    assert mesh.vertices[:, 2].min() == 0.0 and mesh.vertices[:, 2].max() == W
    # 18 faces along (10 mm), 1 across the thickness, 5 across the width (5 mm each side
    # of the long folds): 18 x (2 x 5 + 2 x 1) + 2 x 5 faces.
    assert mesh.face_count == 18 * 12 + 10


def test_uniform_probe_velocity_gives_plus_minus_u_on_the_large_faces():
    u = 2e-3 * np.exp(0.7j)
    s = span([0.0, 0.0], [0.0, 0.12], [1.0, 0.0], lambda x: u)
    mesh = belt_mesh([s], GEOMETRY)
    v = face_velocity(mesh, [s.position_m], [s.velocity_amplitude_m_per_s[0]])
    _, normal, _ = face_areas_and_normals(mesh)
    large = mesh.side != 0
    np.testing.assert_array_equal(mesh.side[large], np.rint(normal[large, 0]))  # +-x faces
    np.testing.assert_array_equal(v[mesh.side == 1], np.conj(u))
    np.testing.assert_array_equal(v[mesh.side == -1], -np.conj(u))
    np.testing.assert_array_equal(v[~large], 0.0)


def far_power(solver, v, points, area):
    return np.sum(np.abs(solver.field_pressure(v, points)) ** 2) * area / RHO_C2


def test_translating_strip_equals_the_box_mesh_solution():
    # A span along +x with the pitch line mid-thickness: its strip is box_mesh moved by
    # (L/2, 0, W/2); the stage's power equals RadiationSolver's on that mesh.
    L, W, T, f = 0.2, 0.025, 0.005, 540.0
    u = 1e-3 * np.exp(-0.3j)
    s = span([0.0, 0.0], [L, 0.0], [0.0, 1.0], lambda x: u)
    result = result_of([s], f, back_m=T / 2)
    power = sound_power(result, strip_thickness_mm=5.0, element_size_mm=5.0)
    assert power.face_count == 40 * 12 + 10
    box = acoustics.box_mesh(L, T, W, 40, 1, 5)
    vertices = box.vertices + np.array([L / 2, 0.0, W / 2])
    solver = acoustics.RadiationSolver(vertices, box.faces, f)
    normal_y = np.rint(solver.face_normals[:, 1])
    v = normal_y * np.conj(u)
    points, area = far_field_points(vertices, solver.wavenumber_per_m, None)
    expected = far_power(solver, v, points, area)
    assert power.total_power_w[0] == pytest.approx(expected, rel=1e-9)
    assert power.surface_power_w[0] == pytest.approx(solver.power(v), rel=1e-9)
    # Energy balance: the far-field flux and the surface power of a strip translating as
    # a whole agree to the discretisation (9 % at this coarse mesh, 4 % at 2.5 mm faces).
    assert power.total_power_w[0] == pytest.approx(power.surface_power_w[0], rel=0.12)
    assert power.span_power_w[0, 0] == pytest.approx(power.total_power_w[0], rel=1e-12)


def two_spans(gap_m, first, second, length=0.15):
    """Two parallel spans along x, gap_m apart (pitch line to pitch line), normals +y."""
    a = span([0.0, 0.0], [length, 0.0], [0.0, 1.0], first, frm="a", to="b")
    b = span([0.0, gap_m], [length, gap_m], [0.0, 1.0], second, frm="c", to="d")
    return [a, b]


def test_power_is_invariant_to_a_global_phase():
    rng = np.random.default_rng(7)
    x1 = rng.normal(size=41) + 1j * rng.normal(size=41)
    x2 = rng.normal(size=41) + 1j * rng.normal(size=41)
    spans = two_spans(0.012, lambda s: 1e-3 * x1, lambda s: 1e-3 * x2)
    turned = two_spans(0.012, lambda s: 1e-3 * x1 * 1j**0.3, lambda s: 1e-3 * x2 * 1j**0.3)
    options = {"strip_thickness_mm": 5.0, "element_size_mm": 10.0}
    a = sound_power(result_of(spans, 733.0), **options)
    b = sound_power(result_of(turned, 733.0), **options)
    np.testing.assert_allclose(b.total_power_w, a.total_power_w, rtol=1e-10)
    np.testing.assert_allclose(b.span_power_w, a.span_power_w, rtol=1e-9)


def test_close_spans_radiate_into_each_other():
    # Two strips 12 mm apart at 300 Hz (k d = 0.07): in phase they radiate as one dipole,
    # in antiphase they nearly cancel. Power is a quadratic form of the velocity, so
    # W(a + b) + W(a - b) = 2 W(a) + 2 W(b) exactly (W(a): span a alone, b at rest).
    options = {"strip_thickness_mm": 5.0, "element_size_mm": 10.0}
    same = sound_power(
        result_of(two_spans(0.012, lambda s: 1e-3, lambda s: 1e-3), 300.0), **options
    )
    opposite = sound_power(
        result_of(two_spans(0.012, lambda s: 1e-3, lambda s: -1e-3), 300.0), **options
    )
    w_same, w_opposite = same.total_power_w[0], opposite.total_power_w[0]
    alone = same.span_alone_power_w[0]
    assert w_same + w_opposite == pytest.approx(2 * alone.sum(), rel=1e-9)
    assert (w_same - w_opposite) / (w_same + w_opposite) > 0.95
    # the shares add up to the total
    assert same.span_power_w[0].sum() == pytest.approx(w_same, rel=1e-12)
    np.testing.assert_allclose(opposite.span_power_w[0], 0.5 * w_opposite, rtol=1e-3)


def test_the_engine_amplitudes_are_conjugated():
    # X(s) = U e^{-i k s} in the engine's e^{+i w t} is the wave U cos(w t - k s), running
    # along +s; in the BEM's e^{-i w t} the same wave is v(s) = U e^{+i k s}.
    k, u, f = 2 * math.pi / 0.065, 1e-3, 733.0

    def wave(s):
        return u * np.exp(-1j * k * s)

    spans = two_spans(0.012, wave, wave, length=0.2)
    mesh = belt_mesh(spans, GEOMETRY)
    v = face_velocity(mesh, [s.position_m for s in spans], [wave(s.position_m) for s in spans])
    large = mesh.side != 0
    s = mesh.along_m[large]
    # the probes are 5 mm apart: linear interpolation of the wave, exact at the probes
    interpolated = np.interp(s, spans[0].position_m, np.cos(k * spans[0].position_m)) + 1j * (
        np.interp(s, spans[0].position_m, np.sin(k * spans[0].position_m))
    )
    np.testing.assert_allclose(v[large], mesh.side[large] * u * interpolated, rtol=0, atol=1e-18)
    # The stage's power is that of the hand-built BEM input; mixing the conventions
    # (one span conjugated, the other not) would reverse one wave and change the power.
    options = {"strip_thickness_mm": 5.0, "element_size_mm": 10.0}
    power = sound_power(result_of(spans, f, back_m=0.0013), **options)
    solver = acoustics.RadiationSolver(mesh.vertices, mesh.faces, f)
    points, area = far_field_points(mesh.vertices, solver.wavenumber_per_m, None)
    assert power.total_power_w[0] == pytest.approx(far_power(solver, v, points, area), rel=1e-9)
    mixed = np.where(mesh.span == 0, np.conj(v), v)  # span 0 given X itself
    w_mixed = far_power(solver, mixed, points, area)
    assert abs(w_mixed / power.total_power_w[0] - 1) > 0.1
    # One span alone: the direction of the wave does not matter (the strip is symmetric).
    single = [spans[0]]
    back = [span([0.0, 0.0], [0.2, 0.0], [0.0, 1.0], lambda s: np.conj(wave(s)))]
    w_forward = sound_power(result_of(single, f), **options).total_power_w[0]
    w_backward = sound_power(result_of(back, f), **options).total_power_w[0]
    assert w_backward == pytest.approx(w_forward, rel=1e-3)


def test_rigid_plane_is_the_free_field_of_strip_and_image():
    # Two spans (a little twist across the width) 3 mm above a rigid plane: the power
    # into the half-space equals half the free-field power of the strips and their
    # mirror images below the plane carrying the same normal velocity.
    gap, f = 0.003, 500.0
    spans = two_spans(0.02, lambda s: 1e-3 * np.exp(-20j * s), lambda s: 1e-3 * (1 + 0j) * s)
    options = {"strip_thickness_mm": 5.0, "element_size_mm": 10.0, "width_phase_deg": 40.0}
    plane = sound_power(result_of(spans, f), rigid_plane=True, plane_gap_mm=3.0, **options)
    free = sound_power(result_of(spans, f), **options)
    mesh = belt_mesh(spans, StripGeometry(0.025, 0.005, 0.0025, 0.01))
    v = face_velocity(
        mesh,
        [s.position_m for s in spans],
        [s.velocity_amplitude_m_per_s[0] for s in spans],
        math.radians(40.0),
    )
    image = mesh.vertices * [1.0, 1.0, -1.0] + [0.0, 0.0, -2 * gap]
    vertices = np.concatenate([mesh.vertices, image])
    faces = np.concatenate([mesh.faces, mesh.faces[:, ::-1] + len(mesh.vertices)])
    pair = acoustics.RadiationSolver(vertices, faces, f)
    both = np.concatenate([v, v])
    # the pair's field on the upper hemisphere the stage integrates over
    points, area = far_field_points(mesh.vertices, pair.wavenumber_per_m, -gap)
    assert plane.total_power_w[0] == pytest.approx(far_power(pair, both, points, area), rel=1e-6)
    assert plane.surface_power_w[0] == pytest.approx(0.5 * pair.power(both), rel=1e-6)
    assert abs(10 * math.log10(plane.total_power_w[0] / free.total_power_w[0])) > 1.0


def test_a_tooth_skew_phases_the_width_by_the_engagement_delay():
    # Teeth skewed by psi to the pulley axes engage at height z a time z tan(psi) / V
    # later, so across the strip's width W the velocity at f takes the phase 2 pi f W
    # tan(psi) / V: 2 pi W tan(psi) / pitch at the meshing frequency V / pitch (for the
    # paper's 25 mm belt at a 0.5 deg misalignment, 8.2 deg), twice that at its harmonic.
    speed, pitch, skew = 7.0, 9.525e-3, 0.5
    mesh_hz = speed / pitch
    one = span([0.0, 0.0], [0.15, 0.0], [0.0, 1.0], lambda x: 1e-3 * np.exp(-30j * x))
    rows = one.velocity_amplitude_m_per_s
    s = SpanProbes(
        "a",
        "b",
        one.length_m,
        {**one.arrays, "velocity_amplitude_m_per_s": np.vstack([rows, 0.5 * rows])},
    )
    result = result_of([s], mesh_hz)
    result.analysis_frequencies_hz = np.array([mesh_hz, 2 * mesh_hz])
    options = radiation_options(result, belt_speed_m_per_s=speed, tooth_skew_deg=skew)
    at_mesh = 2 * math.pi * 0.025 * math.tan(math.radians(skew)) / pitch
    assert options.width_phase_at(mesh_hz) == pytest.approx(at_mesh, rel=1e-14)
    assert options.width_phase_at(2 * mesh_hz) == pytest.approx(2 * at_mesh, rel=1e-14)
    assert math.degrees(at_mesh) == pytest.approx(8.2, abs=0.05)
    # The same power as the plain width phase of the same size, frequency by frequency.
    geometry = {"strip_thickness_mm": 5.0, "element_size_mm": 10.0}
    skewed = sound_power(result, belt_speed_m_per_s=speed, tooth_skew_deg=10.0, **geometry)
    for k, f in enumerate(result.analysis_frequencies_hz):
        phase = 2 * math.pi * f * 0.025 * math.tan(math.radians(10.0)) / speed
        alone = {
            **one.arrays,
            "velocity_amplitude_m_per_s": s.velocity_amplitude_m_per_s[k : k + 1],
        }
        single = result_of([SpanProbes("a", "b", one.length_m, alone)], f)
        plain = sound_power(single, width_phase_deg=math.degrees(phase), **geometry)
        assert skewed.total_power_w[k] == pytest.approx(plain.total_power_w[0], rel=1e-12)
    summary = skewed.summary()
    assert summary["tooth_skew_deg"] == 10.0 and summary["width_phase_deg"] == 0.0
    assert summary["width_phase_at_deg"][1] == pytest.approx(
        2 * summary["width_phase_at_deg"][0], rel=1e-14
    )
    # A keyword override of either key replaces the run's other; both in one table, or a
    # skew on a belt at rest, are refused.
    twisted = result_of([one], mesh_hz, toml="[acoustics]\nwidth_phase_deg = 40.0\n")
    replaced = radiation_options(twisted, belt_speed_m_per_s=speed, tooth_skew_deg=skew)
    assert replaced.width_phase_rad == 0.0 and replaced.width_delay_s > 0.0
    both = result_of(
        [s], mesh_hz, toml="[acoustics]\nwidth_phase_deg = 40.0\ntooth_skew_deg = 1.0\n"
    )
    with pytest.raises(ConfigError) as info:
        radiation_options(both, belt_speed_m_per_s=speed)
    assert str(info.value) == (
        "sound_power: acoustics.tooth_skew_deg: sets the width phase itself: give it or "
        "width_phase_deg, not both (got 1)"
    )
    with pytest.raises(ConfigError) as info:
        radiation_options(result, belt_speed_m_per_s=0.0, tooth_skew_deg=skew)
    assert str(info.value) == (
        "sound_power: acoustics.tooth_skew_deg: needs a moving belt (the engagement's delay "
        "across the width is W tan(skew) / V) (got 0.5)"
    )


def test_bad_options_name_the_key():
    s = span([0.0, 0.0], [0.1, 0.0], [0.0, 1.0], lambda x: 1e-3)
    result = result_of([s], 500.0)
    with pytest.raises(ConfigError) as info:
        sound_power(result, plane_gap_mm=-1.0)
    assert str(info.value) == "sound_power: acoustics.plane_gap_mm: must be > 0 (got -1)"
    with pytest.raises(ConfigError) as info:
        sound_power(result, width_phase_deg=math.inf)
    assert str(info.value) == "sound_power: acoustics.width_phase_deg: must be finite (got inf)"
    # a strip laid over another
    over = span([0.05, 0.002], [0.15, 0.002], [0.0, 1.0], lambda x: 1e-3, frm="c", to="d")
    with pytest.raises(ConfigError) as info:
        sound_power(result_of([s, over], 500.0), strip_thickness_mm=5.0, element_size_mm=10.0)
    assert str(info.value) == (
        "sound_power: acoustics.strip_thickness_mm: the strips of spans a->b and c->d "
        "overlap (a wrap too small for the strip thickness); lower it (got 5 mm)"
    )


def test_rigid_plane_key_must_be_a_boolean(cli, write_toml):
    from drives import EXAMPLE_TOML

    result = cli("check", write_toml(EXAMPLE_TOML + '\n[acoustics]\nrigid_plane = "yes"\n'))
    assert result.code == 2
    assert result.err.strip().endswith("acoustics.rigid_plane: must be true or false (got 'yes')")


def test_paper_layouts_stand_on_the_plate():
    for name in ("paper-layout-1", "paper-layout-2", "paper-layout-3"):
        a = beltcore.load_config(name).acoustics
        assert a.rigid_plane is True and a.plane_gap_mm == 2.0


def test_run_prints_and_writes_the_sound_power(cli, write_toml, tmp_path):
    from drives import SMALL

    summary_path = tmp_path / "summary.json"
    result = cli(
        "run", write_toml(SMALL), "-o", str(tmp_path / "out"), "--summary-json", str(summary_path)
    )
    assert result.code == 0, result.err
    lines = result.out.splitlines()
    at = next(i for i, line in enumerate(lines) if line.startswith("sound power"))
    assert re.fullmatch(
        r"sound power, dB re 1e-12 W \(free field; \d+ boundary elements, \d+\.\d s\)", lines[at]
    )
    assert lines[at + 1] == "span        73.3_hz"
    assert [line.split()[0] for line in lines[at + 3 : at + 6]] == [
        "crank->cam",
        "cam->crank",
        "total",
    ]
    summary = json.loads(summary_path.read_text())
    a = summary["acoustics"]
    # default mesh: the belt's full height; a sixth of the slower belt wave at 73.3 Hz,
    # (sqrt(T0 / rho) - V) / f, V = 22 x 9.525 mm x 200 / 60 s
    assert a["strip_thickness_mm"] == pytest.approx(1.3 + 0.686 + 3.5, rel=1e-12)
    wave = math.sqrt(summary["static_tension_n"] / 0.12) - 22 * 9.525e-3 * 200 / 60
    assert a["element_size_mm"] == pytest.approx(wave / (22 * 200 / 60) / 6 * 1e3, rel=1e-6)
    assert a["rigid_plane"] is False and a["plane_gap_mm"] is None
    assert a["frequencies_hz"] == pytest.approx([22 * 200 / 60], rel=1e-12)
    assert [s["name"] for s in a["spans"]] == ["crank->cam", "cam->crank"]
    total = a["total_sound_power_db"][0]
    shares = [s["sound_power_db"][0] for s in a["spans"]]
    # the span shares add up in power to the total; one frequency: the linear sum is the
    # total, the A-weighted sum is it plus A(73.3 Hz)
    assert 10 * math.log10(sum(10 ** (x / 10) for x in shares)) == pytest.approx(total, abs=1e-9)
    assert a["total_linear_db"] == pytest.approx(total, abs=1e-12)
    weight = float(a_weighting_db(22 * 200 / 60))
    assert a["total_a_weighted_db"] == pytest.approx(total + weight, abs=1e-9)
    assert lines[at + 6] == (
        f"sum over the analysis frequencies: linear {total:.1f} dB, "
        f"A-weighted {total + weight:.1f} dB(A)"
    )
