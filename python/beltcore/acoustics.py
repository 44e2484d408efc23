"""Sound radiation of vibrating closed surfaces by the boundary element method.

Constant-element collocation for the exterior Helmholtz problem (the C++ module
``beltcore_acoustics``): one unknown pressure per face, collocation at the face centroid,
the Burton-Miller formulation by default (correct at every frequency) or the conventional
boundary integral equation, optionally above a rigid plane z = z0 (image method).

Conventions: SI units; time dependence e^{-i omega t}, complex amplitudes are peak values
(the signal is Re(p e^{-i omega t})); faces counter-clockwise seen from outside; the normal
velocity is positive out of the body. Sound power W = 1/2 Re sum_j p_j conj(v_j) A_j.

    from beltcore import acoustics
    mesh = acoustics.sphere_mesh(0.1, 10)                   # 2,000 triangles
    v = np.full(len(mesh.faces), 1e-3)                      # pulsating, 1 mm/s
    acoustics.radiated_power(mesh.vertices, mesh.faces, v, 500.0)   # W

    solver = acoustics.RadiationSolver(mesh.vertices, mesh.faces, 500.0)
    solver.power(v), solver.power_db(v), solver.field_pressure(v, [[0.0, 0.0, 1.0]])
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from dataclasses import dataclass

import numpy as np

from beltcore import _core

__all__ = [
    "AIR_DENSITY_KG_PER_M3",
    "SOUND_SPEED_M_PER_S",
    "RadiationSolver",
    "SurfaceMesh",
    "box_mesh",
    "field_pressure",
    "radiated_power",
    "sound_power_level_db",
    "sphere_mesh",
]

_INT32_MAX = np.iinfo(np.int32).max

# Air at about 20 C: the fluid every function here takes by default.
AIR_DENSITY_KG_PER_M3 = 1.21
SOUND_SPEED_M_PER_S = 343.0


@dataclass(frozen=True)
class SurfaceMesh:
    """A closed surface mesh.

    vertices: (n, 3) float, m. faces: (m, 3) or (m, 4) int, counter-clockwise seen from
    outside. groups: (m,) label per face (box_mesh: "top", "bottom", "edge"), or None.
    """

    vertices: np.ndarray
    faces: np.ndarray
    groups: np.ndarray | None = None


def sphere_mesh(radius_m: float, subdivisions: int) -> SurfaceMesh:
    """Geodesic sphere about the origin: each icosahedron edge cut into `subdivisions`
    parts, 20 s^2 triangles (s = 10: 2,000). Raises ValueError for bad arguments."""
    vertices, faces = _core.bem_sphere_mesh(radius_m, subdivisions)
    return SurfaceMesh(vertices, faces)


_BOX_GROUPS = np.array(["top", "bottom", "edge"])


def box_mesh(
    length_m: float,
    width_m: float,
    thickness_m: float,
    n_length: int,
    n_width: int,
    n_thickness: int,
) -> SurfaceMesh:
    """Closed box (a thin strip) centred on the origin: length along x, width along y,
    thickness along z, m; uniform quadrilaterals, n_length x n_width on the top (+z) and
    bottom (-z), n_thickness across the edges. groups: "top", "bottom" or "edge" per face.

    Burton-Miller on constant elements wants faces of the same size on both sides of the
    long folds: choose width_m / n_width = thickness_m / n_thickness."""
    vertices, faces, group = _core.bem_box_mesh(
        length_m, width_m, thickness_m, n_length, n_width, n_thickness
    )
    return SurfaceMesh(vertices, faces, _BOX_GROUPS[group])


def sound_power_level_db(power_w: float) -> float:
    """L_W = 10 log10(W / 1e-12 W), dB (-inf for zero power)."""
    return _core.sound_power_level_db(power_w)


def _vertices(vertices) -> np.ndarray:
    array = np.asarray(vertices, dtype=np.float64)
    if array.ndim != 2:
        raise ValueError(f"vertices: expected shape (n, 3) with n >= 4 (got {array.shape})")
    return array


def _faces(faces, n_vertices: int) -> np.ndarray:
    array = np.asarray(faces)
    if array.size and not np.issubdtype(array.dtype, np.integer):
        raise ValueError(f"faces: expected integer vertex indices (got dtype {array.dtype})")
    if array.ndim != 2:
        raise ValueError(
            "faces: expected shape (m, 3) for triangles or (m, 4) for quadrilaterals, "
            f"m >= 4 (got {array.shape})"
        )
    outside = np.argwhere((array > _INT32_MAX) | (array < -_INT32_MAX))
    if len(outside):
        face, corner = outside[0]
        raise ValueError(
            f"faces: index {array[face, corner]} out of range for {n_vertices} vertices, "
            f"in face {face}"
        )
    return array.astype(np.int32)


def _velocity(normal_velocity) -> np.ndarray:
    array = np.asarray(normal_velocity, dtype=np.complex128)
    if array.ndim != 1:
        raise ValueError(
            f"normal_velocity: expected one value per face in a 1-D array (got shape {array.shape})"
        )
    return array


def _points(points) -> np.ndarray:
    array = np.asarray(points, dtype=np.float64)
    return array.reshape(1, -1) if array.ndim == 1 else array


class RadiationSolver:
    """The boundary element system of one mesh at one frequency, assembled and factorised
    once; every further velocity field costs one solve (two matrix-vector products and a
    triangular solve).

    vertices: (n, 3) m. faces: (m, 3) or (m, 4) vertex indices, counter-clockwise seen
    from outside; the surface closed. frequency_hz: > 0. density_kg_per_m3, sound_speed_m_
    per_s: the fluid (air by default). rigid_plane_z_m: height of a rigid plane z = z0
    (m) below the mesh, or None for free space. formulation: "burton-miller" (CBIE +
    (i/k) HBIE, correct at every frequency) or "conventional" (CBIE alone, wrong near the
    irregular frequencies of the body). threads: of the assembly and the factorisation
    (0: all cores; OpenBLAS's count is process-wide while it factorises). Raises
    ValueError for bad input, naming it.
    """

    def __init__(
        self,
        vertices,
        faces,
        frequency_hz: float,
        *,
        density_kg_per_m3: float = AIR_DENSITY_KG_PER_M3,
        sound_speed_m_per_s: float = SOUND_SPEED_M_PER_S,
        rigid_plane_z_m: float | None = None,
        formulation: str = "burton-miller",
        threads: int = 0,
    ):
        vertex_array = _vertices(vertices)
        self._core = _core.BemSolver(
            vertex_array,
            _faces(faces, len(vertex_array)),
            float(frequency_hz),
            density_kg_per_m3=float(density_kg_per_m3),
            sound_speed_m_per_s=float(sound_speed_m_per_s),
            formulation=formulation,
            rigid_plane_z_m=None if rigid_plane_z_m is None else float(rigid_plane_z_m),
            threads=int(threads),
        )
        self._last: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def face_count(self) -> int:
        return self._core.face_count

    @property
    def frequency_hz(self) -> float:
        return self._core.frequency_hz

    @property
    def wavenumber_per_m(self) -> float:
        return self._core.wavenumber_per_m

    @property
    def face_areas_m2(self) -> np.ndarray:
        """(m,) face areas, m^2."""
        return self._core.face_areas_m2

    @property
    def face_centroids_m(self) -> np.ndarray:
        """(m, 3) face centroids (the collocation points), m."""
        return self._core.face_centroids_m

    @property
    def face_normals(self) -> np.ndarray:
        """(m, 3) unit normals, out of the body."""
        return self._core.face_normals

    @property
    def assembly_s(self) -> float:
        """Wall time of the assembly, s."""
        return self._core.assembly_s

    @property
    def factorisation_s(self) -> float:
        """Wall time of the LU factorisation, s."""
        return self._core.factorisation_s

    def _solve(self, normal_velocity) -> tuple[np.ndarray, np.ndarray]:
        v = _velocity(normal_velocity)
        if self._last is not None and np.array_equal(self._last[0], v):
            return self._last
        p = self._core.surface_pressure(v)
        self._last = (v.copy(), p)
        return self._last

    def surface_pressure(self, normal_velocity) -> np.ndarray:
        """(m,) complex surface pressure per face, Pa, for the normal velocity (m,) complex
        m/s per face (positive out of the body)."""
        return self._solve(normal_velocity)[1].copy()

    def power(self, normal_velocity) -> float:
        """Radiated sound power, W."""
        v, p = self._solve(normal_velocity)
        return self._core.power_w(v, p)

    def power_db(self, normal_velocity) -> float:
        """Sound power level, dB re 1e-12 W."""
        return sound_power_level_db(self.power(normal_velocity))

    def group_power(self, normal_velocity, groups: Sequence[Hashable]) -> dict:
        """Power through each group of faces, W, keyed by label in order of first
        appearance; groups: one label per face (e.g. SurfaceMesh.groups or span names).
        The values add up to power()."""
        v, p = self._solve(normal_velocity)
        labels = list(np.asarray(groups).tolist()) if not isinstance(groups, list) else groups
        if len(labels) != self.face_count:
            raise ValueError(
                f"groups: expected {self.face_count} labels (one per face), got {len(labels)}"
            )
        index: dict = {}
        codes = np.array([index.setdefault(label, len(index)) for label in labels], np.int32)
        power = self._core.group_power_w(v, p, codes)
        return {label: float(power[i]) for label, i in index.items()}

    def field_pressure(self, normal_velocity, points) -> np.ndarray:
        """(k,) complex pressure, Pa, at field points (k, 3) m in the fluid (above the rigid
        plane, if any), by the Kirchhoff-Helmholtz integral."""
        v, p = self._solve(normal_velocity)
        return self._core.field_pressure(_points(points), v, p)

    def field_pressures(self, normal_velocities, points) -> np.ndarray:
        """(c, k) complex pressure, Pa, at field points (k, 3) m for c normal velocity
        fields (c, m) complex m/s: row i as field_pressure(normal_velocities[i], points)
        gives it, for about the cost of one (the kernels are integrated once)."""
        velocities = [_velocity(v) for v in normal_velocities]
        return self.solved_field_pressures(
            velocities, [self._solve(v)[1] for v in velocities], points
        )

    def solved_field_pressures(self, velocities, pressures, points) -> np.ndarray:
        """(c, k) complex pressure, Pa, at field points (k, 3) m of c fields already
        solved here: normal velocities[i] (m,) m/s and their surface pressures[i] (m,) Pa
        (surface_pressure), without solving them again."""
        point_array = _points(points)
        if not velocities:
            return np.zeros((0, len(point_array)), dtype=np.complex128)
        stacked_v = np.stack(velocities, axis=1)
        stacked_p = np.stack(pressures, axis=1)
        return self._core.field_pressures(point_array, stacked_v, stacked_p).T


def radiated_power(
    vertices,
    faces,
    normal_velocity,
    frequency_hz: float,
    *,
    density_kg_per_m3: float = AIR_DENSITY_KG_PER_M3,
    sound_speed_m_per_s: float = SOUND_SPEED_M_PER_S,
    rigid_plane_z_m: float | None = None,
    formulation: str = "burton-miller",
) -> float:
    """Sound power (W) radiated by a closed surface (vertices (n, 3) m, faces (m, 3) or
    (m, 4)) vibrating with normal_velocity ((m,) complex m/s per face, outward positive)
    at frequency_hz. Keywords as RadiationSolver. Raises ValueError for bad input."""
    solver = RadiationSolver(
        vertices,
        faces,
        frequency_hz,
        density_kg_per_m3=density_kg_per_m3,
        sound_speed_m_per_s=sound_speed_m_per_s,
        rigid_plane_z_m=rigid_plane_z_m,
        formulation=formulation,
    )
    return solver.power(normal_velocity)


def field_pressure(
    vertices,
    faces,
    normal_velocity,
    frequency_hz: float,
    points,
    *,
    density_kg_per_m3: float = AIR_DENSITY_KG_PER_M3,
    sound_speed_m_per_s: float = SOUND_SPEED_M_PER_S,
    rigid_plane_z_m: float | None = None,
    formulation: str = "burton-miller",
) -> np.ndarray:
    """Complex pressure (Pa) at field points (k, 3) m radiated by a closed surface
    vibrating with normal_velocity ((m,) complex m/s per face) at frequency_hz."""
    solver = RadiationSolver(
        vertices,
        faces,
        frequency_hz,
        density_kg_per_m3=density_kg_per_m3,
        sound_speed_m_per_s=sound_speed_m_per_s,
        rigid_plane_z_m=rigid_plane_z_m,
        formulation=formulation,
    )
    return solver.field_pressure(normal_velocity, points)
