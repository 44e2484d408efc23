"""beltcore.acoustics: the Python API, its error messages and the reuse of one
factorisation. The closed-form verification lives in tests/cpp/bem_test.cpp."""

from __future__ import annotations

import math

import numpy as np
import pytest

import beltcore
from beltcore import acoustics

RHO, C = 1.21, 343.0


def pulsating_power_w(a: float, ka: float, u: float) -> float:
    return 2 * math.pi * a**2 * RHO * C * u**2 * ka**2 / (1 + ka**2)


@pytest.fixture(scope="module")
def sphere():
    return acoustics.sphere_mesh(0.1, 5)  # 500 triangles


@pytest.fixture(scope="module")
def strip():
    return acoustics.box_mesh(0.2, 0.025, 0.005, 20, 5, 1)  # 250 quadrilaterals


def test_package_exports_the_module():
    assert beltcore.acoustics is acoustics


def test_radiated_power_of_a_pulsating_sphere(sphere):
    # 500 faces: the faceting error falls as h^2 (0.45 % at 2,000 faces, bem_test), so
    # about 1.8 % here; 3 % allows for it.
    ka = 1.0
    f = ka * C / (2 * math.pi * 0.1)
    v = np.full(len(sphere.faces), 1e-3)
    w = acoustics.radiated_power(sphere.vertices, sphere.faces, v, f)
    assert w == pytest.approx(pulsating_power_w(0.1, ka, 1e-3), rel=0.03)
    conventional = acoustics.radiated_power(
        sphere.vertices, sphere.faces, v, f, formulation="conventional"
    )
    assert conventional == pytest.approx(w, rel=0.01)


def test_field_pressure_function_matches_the_solver_and_the_closed_form(sphere):
    ka = 1.0
    f = ka * C / (2 * math.pi * 0.1)
    v = np.full(len(sphere.faces), 1e-3)
    points = np.array([[0.0, 0.0, 0.4], [0.3, 0.0, 0.0]])
    p = acoustics.field_pressure(sphere.vertices, sphere.faces, v, f, points)
    solver = acoustics.RadiationSolver(sphere.vertices, sphere.faces, f)
    np.testing.assert_array_equal(p, solver.field_pressure(v, points))
    r = np.linalg.norm(points, axis=1)
    exact = RHO * C * 1e-3 * (0.1 / r) * (1j * ka) / (1j * ka - 1) * np.exp(1j * ka * (r / 0.1 - 1))
    np.testing.assert_allclose(np.abs(p), np.abs(exact), rtol=0.03)
    assert p.dtype == np.complex128 and p.shape == (2,)
    single = solver.field_pressure(v, [0.0, 0.0, 0.4])
    assert single[0] == p[0]


def test_field_pressures_of_several_fields_equal_one_at_a_time(strip):
    # The batched evaluation integrates the kernels once for all fields; each row is the
    # same sum in the same order as field_pressure's, so bit for bit the same.
    solver = acoustics.RadiationSolver(strip.vertices, strip.faces, 540.0)
    top = np.where(strip.groups == "top", 1e-3, 0.0)
    edge = np.where(strip.groups == "edge", 2e-3j, 0.0)
    points = np.array([[0.0, 0.0, 0.5], [0.4, 0.1, 0.2], [-0.3, 0.0, 0.05]])
    both = solver.field_pressures([top, edge], points)
    assert both.shape == (2, 3)
    np.testing.assert_array_equal(both[0], solver.field_pressure(top, points))
    np.testing.assert_array_equal(both[1], solver.field_pressure(edge, points))
    assert solver.field_pressures([], points).shape == (0, 3)


def test_solver_reuses_one_factorisation(strip):
    solver = acoustics.RadiationSolver(strip.vertices, strip.faces, 540.0)
    top = np.where(strip.groups == "top", 1e-3, 0.0)
    bottom = np.where(strip.groups == "bottom", -1e-3j, 0.0)
    p_top = solver.surface_pressure(top)
    p_bottom = solver.surface_pressure(bottom)
    p_both = solver.surface_pressure(top + bottom)
    np.testing.assert_allclose(p_both, p_top + p_bottom, rtol=0, atol=1e-12 * np.abs(p_both).max())
    assert solver.face_count == 250
    assert solver.assembly_s > 0 and solver.factorisation_s >= 0
    assert solver.wavenumber_per_m == pytest.approx(2 * math.pi * 540.0 / C, rel=1e-15)
    assert solver.face_areas_m2.sum() == pytest.approx(
        2 * (0.2 * 0.025 + 0.2 * 0.005 + 0.025 * 0.005), rel=1e-12
    )


def test_group_powers_add_up_and_the_level_is_re_one_picowatt(strip):
    solver = acoustics.RadiationSolver(strip.vertices, strip.faces, 540.0)
    x = solver.face_centroids_m[:, 0]
    profile = 1e-3 * np.sin(np.pi * (x + 0.1) / 0.2)
    v = np.where(strip.groups == "top", profile, 0.0) - np.where(
        strip.groups == "bottom", profile, 0.0
    )
    total = solver.power(v)
    groups = solver.group_power(v, strip.groups)
    assert list(groups) == ["top", "bottom", "edge"]
    assert sum(groups.values()) == pytest.approx(total, rel=1e-12)
    assert groups["edge"] == 0.0
    assert groups["top"] == pytest.approx(groups["bottom"], rel=1e-6)  # mirror symmetry
    assert solver.power_db(v) == pytest.approx(10 * math.log10(total / 1e-12), abs=1e-12)
    assert acoustics.sound_power_level_db(1e-12) == 0.0


def test_rigid_plane_keyword(sphere):
    lifted = sphere.vertices + np.array([0.0, 0.0, 0.2])
    v = np.full(len(sphere.faces), 1e-3)
    free = acoustics.radiated_power(lifted, sphere.faces, v, 200.0)
    plane = acoustics.radiated_power(lifted, sphere.faces, v, 200.0, rigid_plane_z_m=0.0)
    k = 2 * math.pi * 200.0 / C
    # Image closed form for a compact source at h = 0.2 m (ka = 0.37): within 1 %.
    assert plane / free == pytest.approx(1 + math.sin(2 * k * 0.2) / (2 * k * 0.2), rel=0.01)


def error_of(call) -> str:
    with pytest.raises(ValueError) as info:
        call()
    return str(info.value)


def test_errors_name_the_argument_the_rule_and_the_value(sphere):
    verts, faces = sphere.vertices, sphere.faces
    v = np.full(len(faces), 1e-3)
    box = acoustics.box_mesh(1.0, 1.0, 1.0, 1, 1, 1)

    assert (
        error_of(lambda: acoustics.radiated_power(verts, faces, v, -5.0))
        == "frequency_hz: must be finite and > 0 (got -5)"
    )
    assert (
        error_of(lambda: acoustics.radiated_power(verts, faces, v[:-1], 100.0))
        == "normal_velocity: expected 500 values (one per face), got 499"
    )
    bad = v.astype(complex)
    bad[3] = np.nan
    assert (
        error_of(lambda: acoustics.radiated_power(verts, faces, bad, 100.0))
        == "normal_velocity: value 3 is not finite (got nan+0j)"
    )
    assert (
        error_of(lambda: acoustics.radiated_power(verts, faces, v.reshape(-1, 1), 100.0))
        == "normal_velocity: expected one value per face in a 1-D array (got shape (500, 1))"
    )
    out_of_range = box.faces.copy()
    out_of_range[3, 1] = 12
    assert (
        error_of(lambda: acoustics.RadiationSolver(box.vertices, out_of_range, 100.0))
        == "faces: index 12 out of range for 8 vertices, in face 3"
    )
    assert (
        error_of(lambda: acoustics.RadiationSolver(box.vertices, box.faces * 1.0, 100.0))
        == "faces: expected integer vertex indices (got dtype float64)"
    )
    assert (
        error_of(lambda: acoustics.RadiationSolver(box.vertices[:, :2], box.faces, 100.0))
        == "vertices: expected shape (n, 3) with n >= 4 (got (8, 2))"
    )
    assert (
        error_of(lambda: acoustics.RadiationSolver(verts, faces, 100.0, formulation="galerkin"))
        == "formulation: must be 'conventional' or 'burton-miller' (got 'galerkin')"
    )
    assert (
        error_of(lambda: acoustics.RadiationSolver(verts, faces, 100.0, sound_speed_m_per_s=0))
        == "sound_speed_m_per_s: must be finite and > 0 (got 0)"
    )
    assert error_of(
        lambda: acoustics.RadiationSolver(verts, faces, 100.0, rigid_plane_z_m=-0.05)
    ) == (
        "rigid_plane_z_m: the mesh must lie above the plane z = -0.05 m; vertex 45 has "
        "z = -0.0595468 m"
    )
    solver = acoustics.RadiationSolver(verts, faces, 100.0, rigid_plane_z_m=-0.5)
    assert (
        error_of(lambda: solver.field_pressure(v, [[0.0, 0.0, -1.0]]))
        == "points: point 0 lies below the rigid plane z = -0.5 m (got z = -1 m)"
    )
    assert (
        error_of(lambda: solver.group_power(v, ["a"] * 10))
        == "groups: expected 500 labels (one per face), got 10"
    )
    assert (
        error_of(lambda: acoustics.sphere_mesh(0.0, 4))
        == "radius_m: must be finite and > 0 (got 0)"
    )
    assert error_of(lambda: acoustics.box_mesh(0.2, 0.025, 0.005, 0, 1, 1)) == (
        "n_length: must be >= 1 (got 0)"
    )


def test_the_threads_change_the_solution_only_by_rounding():
    # One thread against all cores: the assembly is the same entry by entry, the LU the
    # same factorisation to rounding; a negative count is refused by name.
    mesh = acoustics.sphere_mesh(0.1, 6)
    v = np.full(len(mesh.faces), 1e-3, dtype=complex)
    one = acoustics.RadiationSolver(mesh.vertices, mesh.faces, 500.0, threads=1)
    every = acoustics.RadiationSolver(mesh.vertices, mesh.faces, 500.0)
    assert one.power(v) == pytest.approx(every.power(v), rel=1e-12)
    with pytest.raises(ValueError) as error:
        acoustics.RadiationSolver(mesh.vertices, mesh.faces, 500.0, threads=-1)
    assert str(error.value) == "threads: must be >= 0 (0: all cores) (got -1)"
