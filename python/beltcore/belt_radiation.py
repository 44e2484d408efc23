"""The belt as a sound radiator: every free span a thin closed strip, all in one BEM problem.

Stage "BEM sound power" of the pipeline: it takes a simulation ``Result`` (the span probes'
complex velocity amplitudes at the analysis frequencies) and returns the sound power each
span radiates and the total, per analysis frequency, with the linear and A-weighted sums
over the frequencies (:func:`sound_power`).

The model (after the paper's plane strip model, its section 7):

- Each free span is a closed box, span length x belt width x strip thickness, lying along
  the span's static line in the drive plane (x, y), its width along z (the shaft axes are
  vertical), its lower edge at z = 0. Across the section it reaches from the belt back
  (``pitch_line_to_back`` behind the pitch line) toward the tooth side.
- The strip moves as a whole: its two large faces (outward normals +-span normal) carry
  the probes' normal velocity, interpolated linearly along the span to each face centroid
  (held constant beyond the end probes), equal and opposite in outward-normal terms; the
  edges and ends carry none. Across the width the velocity is in phase unless
  ``width_phase_deg`` spreads a linear phase over it, or ``tooth_skew_deg`` the phase of
  teeth engaging progressively across the width (2 pi f W tan(skew) / V at frequency f).
- All spans make one boundary element problem (each radiates into the field of the
  others), optionally above a rigid plane z = -gap (image method). One assembly and
  factorisation per frequency serves the whole belt's velocity field and each span's own.

Sound power from the far field: the spans' transverse waves at the meshing frequency are
much shorter than the sound's (about 65 mm against 470 mm at 733 Hz), so a span radiates
only a small fraction of the reactive power near its surface, and the surface formula
1/2 Re sum p conj(v) A takes that fraction as a small difference of large numbers: with
constant elements its error exceeds it (a 300 mm strip carrying a travelling 65 mm wave at
733 Hz gives -6e-10 W, -3.7e-10 W, -1.5e-10 W on refining the mesh twice). The power is
therefore the flux |p|^2 / (2 rho0 c0) through a sphere far away (the upper hemisphere
above a rigid plane), p from the Kirchhoff-Helmholtz integral of the BEM solution: it is
positive by construction and converges (1.89e-11, 1.78e-11, 1.65e-11 W on the same
meshes). For a strip translating as a whole the two agree within about 3 %.

Time convention: the engine's amplitudes X mean x(t) = mean + Re(X e^{+i 2 pi f t}); the
BEM's mean v(t) = Re(v e^{-i 2 pi f t}). The BEM normal velocity is therefore conj(X).
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import tomllib

from beltcore import _core, acoustics
from beltcore.config import AcousticsConfig, validate_acoustics
from beltcore.errors import ConfigError

__all__ = [
    "BeltMesh",
    "FieldPlane",
    "SoundPower",
    "StripGeometry",
    "a_weighting_db",
    "belt_mesh",
    "face_velocity",
    "far_field_points",
    "field_plane_points",
    "level_db",
    "radiate",
    "radiation_options",
    "sound_power",
    "strip_geometry",
]

REFERENCE_POWER_W = 1e-12
REFERENCE_PRESSURE_PA = 20e-6


def a_weighting_db(frequency_hz) -> np.ndarray:
    """A-weighting (the analytical form of IEC 61672-1), dB, normalised to 0 dB at
    1 kHz: A(f) = 20 log10(R_A(f) / R_A(1 kHz)),
    R_A(f) = f4^2 f^4 / ((f^2 + f1^2) sqrt((f^2 + f2^2)(f^2 + f3^2)) (f^2 + f4^2)),
    f1 = 20.6 Hz, f2 = 107.7 Hz, f3 = 737.9 Hz, f4 = 12194 Hz. frequency_hz: array, Hz."""
    f = np.asarray(frequency_hz, dtype=np.float64)

    def response(f: np.ndarray) -> np.ndarray:
        f2 = f * f
        return (
            12194.0**2
            * f2
            * f2
            / ((f2 + 20.6**2) * np.sqrt((f2 + 107.7**2) * (f2 + 737.9**2)) * (f2 + 12194.0**2))
        )

    with np.errstate(divide="ignore"):
        return 20.0 * np.log10(response(f) / response(np.float64(1000.0)))


def level_db(power_w) -> np.ndarray:
    """10 log10(W / 1e-12 W), dB; -inf for zero or negative power (a span that takes in
    more sound from the others than it gives out)."""
    w = np.asarray(power_w, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(
            w > 0, 10.0 * np.log10(np.where(w > 0, w, 1.0) / REFERENCE_POWER_W), -np.inf
        )


# ---------------------------------------------------------------------------------------
# Options


@dataclass(frozen=True)
class StripGeometry:
    """The strips' section and mesh, SI: belt width_m (along z), thickness_m (across the
    span, in the drive plane), back_offset_m (pitch line to the belt back, where the strip
    starts), element_size_m (face length along the span)."""

    width_m: float
    thickness_m: float
    back_offset_m: float
    element_size_m: float


@dataclass(frozen=True)
class RadiationOptions:
    """The resolved ``[acoustics]`` radiation keys, SI. The phase across the strip's
    width at frequency f is width_phase_rad + 2 pi f width_delay_s (width_phase_at):
    ``width_phase_deg`` gives the first, ``tooth_skew_deg`` the second, the time by which
    the teeth engage later at the strip's upper edge than at its lower, W tan(skew) / V."""

    geometry: StripGeometry
    width_phase_rad: float
    plane_gap_m: float | None  # None: free field
    tooth_skew_deg: float | None = None
    width_delay_s: float = 0.0

    def width_phase_at(self, frequency_hz: float) -> float:
        """The phase across the strip's width at frequency_hz, rad."""
        return self.width_phase_rad + 2.0 * math.pi * frequency_hz * self.width_delay_s


def _acoustics_of(result, overrides: dict, source: str) -> AcousticsConfig:
    """The [acoustics] table of the run's configuration (``result.acoustics``; for a
    result without it, its configuration text, else the defaults), with keyword
    overrides, validated; a ConfigError names the key, rule and value."""
    table: dict = dict(getattr(result, "acoustics", None) or {})
    if not table and getattr(result, "config_toml", ""):
        table = dict(tomllib.loads(result.config_toml).get("acoustics", {}))
    given = {k: v for k, v in overrides.items() if v is not None}
    # The width phase and the tooth skew set one thing: an override of either replaces
    # the run's other.
    for key, other in (
        ("width_phase_deg", "tooth_skew_deg"),
        ("tooth_skew_deg", "width_phase_deg"),
    ):
        if key in given:
            table.pop(other, None)
    table.update(given)
    return validate_acoustics(table, source)


def _belt_speed(spec: dict, belt_speed_m_per_s: float | None) -> float:
    """The belt speed, m/s: the given one (the layout report's), else the layout stage's
    for the spec."""
    if belt_speed_m_per_s is not None:
        return belt_speed_m_per_s
    return json.loads(_core.analyze_layout(json.dumps(spec)))["belt_speed_m_per_s"]


def strip_geometry(
    spec: dict,
    acoustics_config: AcousticsConfig,
    *,
    frequency_hz: float,
    static_tension_n: float,
    belt_speed_m_per_s: float | None = None,
) -> StripGeometry:
    """The strip section and element size for a model spec (SI) and its [acoustics] keys.

    Default thickness: the belt's full height (back to tooth tips). Default element size:
    a sixth of the shorter of the sound wavelength c0 / f and the slower transverse belt
    wave's (sqrt(T0 / rho) - V) / f at frequency_hz (the highest analysis frequency),
    T0 the static tension, V the belt speed (m/s, the layout report's; the layout stage
    is run on the spec for it when not given)."""
    belt = spec["belt"]
    a = acoustics_config
    if a.strip_thickness_mm is not None:
        thickness = a.strip_thickness_mm * 1e-3
    else:
        thickness = (
            belt["pitch_line_to_back_m"]
            + belt["pitch_line_differential_m"]
            + belt["tooth_height_m"]
        )
    if a.element_size_mm is not None:
        size = a.element_size_mm * 1e-3
    else:
        speed = _belt_speed(spec, belt_speed_m_per_s)
        wave = math.sqrt(max(static_tension_n, 0.0) / belt["mass_per_length_kg_per_m"])
        belt_wave = max(wave - speed, 0.1 * wave)
        size = min(acoustics.SOUND_SPEED_M_PER_S, belt_wave) / frequency_hz / 6.0
    return StripGeometry(
        width_m=belt["width_m"] if a.strip_width_mm is None else a.strip_width_mm * 1e-3,
        thickness_m=thickness,
        back_offset_m=belt["pitch_line_to_back_m"],
        element_size_m=size,
    )


def radiation_options(
    result,
    *,
    source: str = "sound_power",
    belt_speed_m_per_s: float | None = None,
    **overrides,
) -> RadiationOptions:
    """The radiation model's options for a result: its configuration's [acoustics] keys
    (``strip_thickness_mm``, ``strip_width_mm``, ``element_size_mm``, ``width_phase_deg``,
    ``tooth_skew_deg``, ``rigid_plane``,
    ``plane_gap_mm``), each overridable by keyword. ``belt_speed_m_per_s``: the layout
    report's belt speed (m/s) for the default element size (strip_geometry) and the
    tooth skew's delay (else the layout stage is run for it). Raises ConfigError for bad
    values."""
    a = _acoustics_of(result, overrides, source)
    if a.tooth_skew_deg is not None:  # (one layout stage for the skew and the mesh)
        belt_speed_m_per_s = _belt_speed(result.spec, belt_speed_m_per_s)
    frequencies = np.asarray(result.analysis_frequencies_hz, dtype=np.float64)
    if frequencies.size == 0:
        raise ConfigError(
            source,
            "acoustics",
            "the result has no analysis frequencies (set meshing_harmonics, rotation_orders, "
            "span_modes or frequencies_hz)",
        )
    geometry = strip_geometry(
        result.spec,
        a,
        frequency_hz=float(frequencies.max()),
        static_tension_n=float(result.static_tension_n),
        belt_speed_m_per_s=belt_speed_m_per_s,
    )
    delay = 0.0
    if a.tooth_skew_deg is not None:
        speed = belt_speed_m_per_s
        if not speed > 0.0:
            raise ConfigError(
                source,
                "acoustics.tooth_skew_deg",
                "needs a moving belt (the engagement's delay across the width is W tan(skew) / V)",
                a.tooth_skew_deg,
            )
        delay = geometry.width_m * math.tan(math.radians(a.tooth_skew_deg)) / speed
    return RadiationOptions(
        geometry=geometry,
        width_phase_rad=math.radians(a.width_phase_deg or 0.0),
        plane_gap_m=a.plane_gap_mm * 1e-3 if a.rigid_plane else None,
        tooth_skew_deg=a.tooth_skew_deg,
        width_delay_s=delay,
    )


# ---------------------------------------------------------------------------------------
# Mesh and face velocities


@dataclass(frozen=True)
class BeltMesh:
    """All spans' strips as one closed-surface mesh (several bodies).

    vertices (n, 3) m; faces (m, 4) quadrilaterals, counter-clockwise seen from outside;
    span (m,) index of the span each face belongs to; side (m,) +1 / -1 where the face's
    outward normal is + / - the span normal (the large faces), 0 on edges and ends;
    along_m (m,) face centroid's distance along the span from its start; across (m,) its
    height across the width as a fraction, -1/2 at the lower edge to +1/2 at the upper.
    """

    vertices: np.ndarray
    faces: np.ndarray
    span: np.ndarray
    side: np.ndarray
    along_m: np.ndarray
    across: np.ndarray
    geometry: StripGeometry

    @property
    def face_count(self) -> int:
        return len(self.faces)


def _span_frame(span) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    start = np.asarray(span.start_m, dtype=np.float64)
    end = np.asarray(span.end_m, dtype=np.float64)
    normal = np.asarray(span.normal, dtype=np.float64)
    length = float(np.hypot(*(end - start)))
    if not length > 0:
        raise ValueError(f"span {span.name}: its static line has zero length")
    return start, (end - start) / length, normal / np.hypot(*normal), length


def _corners(span, geometry: StripGeometry) -> np.ndarray:
    """(4, 2) in-plane corners of a span's strip, m."""
    start, t, n, length = _span_frame(span)
    back = start - geometry.back_offset_m * n
    front = back + geometry.thickness_m * n
    return np.array([back, back + length * t, front + length * t, front])


def _check_apart(spans, geometry: StripGeometry) -> None:
    """Raises ValueError if a corner of one span's strip lies inside another's."""
    for i, a in enumerate(spans):
        for j, b in enumerate(spans):
            if i == j:
                continue
            start, t, n, length = _span_frame(b)
            back = start - geometry.back_offset_m * n
            rel = _corners(a, geometry) - back
            u, w = rel @ t, rel @ n
            inside = (
                (u > 1e-9) & (u < length - 1e-9) & (w > 1e-9) & (w < geometry.thickness_m - 1e-9)
            )
            if inside.any():
                raise ValueError(
                    f"the strips of spans {a.name} and {b.name} overlap (a wrap too small "
                    "for the strip thickness); lower it "
                    f"(got {geometry.thickness_m * 1e3:.6g} mm)"
                )


def _section_divisions(g: StripGeometry) -> tuple[int, int]:
    """Faces across a strip's thickness and along its width (belt_mesh)."""
    n_thickness = max(1, math.ceil(g.thickness_m / g.element_size_m - 1e-9))
    return n_thickness, max(1, round(g.width_m / (g.thickness_m / n_thickness)))


def _length_divisions(g: StripGeometry, length_m: float) -> int:
    """Faces along a strip of length_m (belt_mesh)."""
    return max(1, math.ceil(length_m / g.element_size_m - 1e-9))


# Bytes per entry of the boundary element matrix (complex double): a mesh of n faces
# holds an n x n matrix for each frequency.
BEM_ENTRY_BYTES = 16


def estimate_face_count(spec: dict, acoustics_config: AcousticsConfig, layout: dict) -> int:
    """Faces of the belt mesh a run of `spec` (SI) will radiate from, before any run: the
    strips of belt_mesh on the layout report's free spans (`layout`), the element size at
    the highest analysis frequency and the layout's preload tension (the run's static
    tension, within its settling). 0 without analysis frequencies."""
    frequencies = spec["acoustics"]["analysis_frequencies_hz"]
    if not frequencies:
        return 0
    g = strip_geometry(
        spec,
        acoustics_config,
        frequency_hz=max(frequencies),
        static_tension_n=layout["preload_tension_n"],
        belt_speed_m_per_s=layout["belt_speed_m_per_s"],
    )
    if not g.element_size_m > 0:  # no belt wave to size the elements: belt_mesh refuses it
        return 0
    n_thickness, n_width = _section_divisions(g)
    faces = 0
    for span in layout["spans"]:
        n_length = _length_divisions(g, span["length_mm"] * 1e-3)
        faces += 2 * (n_length * n_width + n_length * n_thickness + n_thickness * n_width)
    return faces


def check_radiation_size(spec: dict, config, layout: dict, source: str) -> None:
    """Refuses (ConfigError) a drive whose boundary element matrix, estimated before any
    run (estimate_face_count), would take more than simulation.memory_limit_mb."""
    faces = estimate_face_count(spec, config.acoustics, layout)
    memory_mb = faces * faces * BEM_ENTRY_BYTES * 1e-6
    limit = config.simulation.memory_limit_mb
    if memory_mb > limit:
        raise ConfigError(
            source,
            "simulation.memory_limit_mb",
            f"the sound radiation's boundary element matrix would take about "
            f"{memory_mb:.6g} MB ({faces} faces squared x {BEM_ENTRY_BYTES} bytes); raise "
            "acoustics.element_size_mm or lower the highest analysis frequency, or raise "
            "this limit",
            limit,
        )


def belt_mesh(spans: Sequence, geometry: StripGeometry) -> BeltMesh:
    """The strips of the spans (objects with start_m, end_m, normal, name: SpanProbes).

    Each strip is ``acoustics.box_mesh(length, thickness, width, n_length, n_thickness,
    n_width)`` turned about z onto its span: n_length = ceil(length / element size),
    n_thickness = ceil(thickness / element size), n_width = round(width / (thickness /
    n_thickness)), so the faces on either side of the long folds have the same size.
    Raises ValueError if two strips overlap."""
    g = geometry
    if not (g.element_size_m > 0 and g.thickness_m > 0 and g.width_m > 0):
        raise ValueError(f"strip geometry: sizes must be > 0 (got {g})")
    _check_apart(spans, g)
    n_thickness, n_width = _section_divisions(g)
    vertices, faces, span_of, side, along, across = [], [], [], [], [], []
    offset = 0
    for index, span in enumerate(spans):
        start, t, n, length = _span_frame(span)
        n_length = _length_divisions(g, length)
        box = acoustics.box_mesh(length, g.thickness_m, g.width_m, n_length, n_thickness, n_width)
        # box x -> t, box y -> rot90(t), box z -> z: a proper rotation keeps the faces'
        # outward orientation; then move the box's centre onto the strip's centre.
        rot = np.array([[t[0], -t[1], 0.0], [t[1], t[0], 0.0], [0.0, 0.0, 1.0]])
        centre_xy = start + 0.5 * length * t + (0.5 * g.thickness_m - g.back_offset_m) * n
        centre = np.array([centre_xy[0], centre_xy[1], 0.5 * g.width_m])
        v = box.vertices @ rot.T + centre
        f = box.faces.astype(np.int64)
        corner = v[f]  # (faces, 4, 3)
        normal = np.cross(corner[:, 2] - corner[:, 0], corner[:, 3] - corner[:, 1])
        normal /= np.linalg.norm(normal, axis=1, keepdims=True)
        centroid = corner.mean(axis=1)
        vertices.append(v)
        faces.append(f + offset)
        offset += len(v)
        span_of.append(np.full(len(f), index))
        side.append(np.rint(normal[:, :2] @ n).astype(np.int8))
        along.append((centroid[:, :2] - start) @ t)
        across.append(centroid[:, 2] / g.width_m - 0.5)
    return BeltMesh(
        vertices=np.concatenate(vertices),
        faces=np.concatenate(faces),
        span=np.concatenate(span_of),
        side=np.concatenate(side),
        along_m=np.concatenate(along),
        across=np.concatenate(across),
        geometry=g,
    )


def face_velocity(
    mesh: BeltMesh,
    positions_m: Sequence[np.ndarray],
    amplitudes: Sequence[np.ndarray | None],
    width_phase_rad: float = 0.0,
) -> np.ndarray:
    """(m,) complex outward normal velocity per face in the BEM's e^{-i omega t}
    convention, m/s, from each span's probe amplitudes X (probes,) in the engine's
    e^{+i omega t} convention at probe positions_m (probes,) along it (None: the span
    at rest). On the large faces side * conj(X(s)) * e^{-i phi zeta}, X interpolated to
    the face centroid s, zeta its height across the width (-1/2 .. 1/2), phi the width
    phase; 0 on edges and ends."""
    velocity = np.zeros(mesh.face_count, dtype=np.complex128)
    for index, (position, amplitude) in enumerate(zip(positions_m, amplitudes, strict=True)):
        if amplitude is None:
            continue
        on = (mesh.span == index) & (mesh.side != 0)
        x = np.asarray(amplitude, dtype=np.complex128)
        s = mesh.along_m[on]
        interpolated = np.interp(s, position, x.real) + 1j * np.interp(s, position, x.imag)
        twist = np.exp(+1j * width_phase_rad * mesh.across[on])
        # engine X e^{+i w t} -> BEM conj(X) e^{-i w t}, the twist with it
        velocity[on] = mesh.side[on] * np.conj(interpolated * twist)
    return velocity


# ---------------------------------------------------------------------------------------
# Sound power


@dataclass(frozen=True)
class FieldPlane:
    """Sound pressure level on a plane z = height_m parallel to the drive: x_m (nx,), y_m
    (ny,), spl_db (ny, nx) dB re 20 uPa, at frequency_hz, the analysis frequency of index
    frequency_index."""

    x_m: np.ndarray
    y_m: np.ndarray
    spl_db: np.ndarray
    height_m: float
    frequency_hz: float
    frequency_index: int


def field_plane_points(
    mesh: BeltMesh, *, grid: int = 41, margin_m: float = 0.1, height_m: float | None = None
) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
    """A grid x grid plane parallel to the drive, height_m above z = 0 (default: 50 mm
    above the strips' upper edge), covering the mesh's extent plus margin_m: x (grid,),
    y (grid,), z, and the points (grid * grid, 3) m, row by row in y."""
    xy = mesh.vertices[:, :2]
    x = np.linspace(xy[:, 0].min() - margin_m, xy[:, 0].max() + margin_m, grid)
    y = np.linspace(xy[:, 1].min() - margin_m, xy[:, 1].max() + margin_m, grid)
    z = mesh.geometry.width_m + 0.05 if height_m is None else height_m
    gx, gy = np.meshgrid(x, y)
    points = np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, z)], axis=1)
    return x, y, z, points


def _field_plane(
    frequencies_hz: np.ndarray, index: int, pressure_pa: np.ndarray, grid: tuple
) -> FieldPlane:
    """The level of the complex pressures (peak, Pa) at the points of field_plane_points,
    at the analysis frequency of that index."""
    x, y, z, _ = grid
    rms = np.abs(pressure_pa.reshape(len(y), len(x))) / math.sqrt(2.0)
    with np.errstate(divide="ignore"):
        spl = 20.0 * np.log10(np.maximum(rms, 1e-30) / REFERENCE_PRESSURE_PA)
    return FieldPlane(x, y, spl, z, float(frequencies_hz[index]), index)


@dataclass(frozen=True)
class SoundPower:
    """Sound power of the belt's spans at the analysis frequencies.

    frequencies_hz (f,); span_names (spans); total_power_w (f,): the whole belt's radiated
    power, all spans vibrating together; span_power_w (f, spans): each span's share of it,
    Re of the far-field integral of p_span conj(p) / (2 rho0 c0) (the shares add up to the
    total; a share can be negative where a span's sound cancels the others'); span_alone_
    power_w (f, spans): each span vibrating alone, the others at rest but present;
    surface_power_w (f,): the total from the surface, 1/2 Re sum p conj(v) A, a check
    (unreliable for subsonic span waves, see the module notes); face_count; bem_s (f,)
    wall time per frequency (assembly, factorisation, solves, far field), s; options;
    field_plane: the sound pressure level on a plane above the drive at one analysis
    frequency, from the same solution (None unless asked for).
    """

    frequencies_hz: np.ndarray
    span_names: list[str]
    span_power_w: np.ndarray
    span_alone_power_w: np.ndarray
    total_power_w: np.ndarray
    surface_power_w: np.ndarray
    face_count: int
    bem_s: np.ndarray
    options: RadiationOptions
    field_plane: FieldPlane | None = None

    @property
    def span_power_db(self) -> np.ndarray:
        """(f, spans) dB re 1e-12 W (-inf where a span's share is not positive)."""
        return level_db(self.span_power_w)

    @property
    def total_power_db(self) -> np.ndarray:
        """(f,) dB re 1e-12 W."""
        return level_db(self.total_power_w)

    @property
    def a_weighting_db(self) -> np.ndarray:
        """(f,) IEC 61672-1 A-weighting at the analysis frequencies, dB."""
        return a_weighting_db(self.frequencies_hz)

    @property
    def total_linear_db(self) -> float:
        """Sum over the analysis frequencies of the total power, dB re 1e-12 W (the
        paper's "L")."""
        return float(level_db(self.total_power_w.sum()))

    @property
    def total_a_weighted_db(self) -> float:
        """A-weighted sum over the analysis frequencies, dB(A) re 1e-12 W (the paper's
        "A")."""
        weights = 10.0 ** (self.a_weighting_db / 10.0)
        return float(level_db((self.total_power_w * weights).sum()))

    def summary(self) -> dict:
        """The run summary's ``acoustics`` object (dB; None where a level is not defined:
        a span's share of the total that is not positive)."""

        def db(values) -> list:
            return [float(v) if np.isfinite(v) else None for v in np.atleast_1d(values)]

        gap = self.options.plane_gap_m
        return {
            "frequencies_hz": [float(f) for f in self.frequencies_hz],
            "spans": [
                {"name": name, "sound_power_db": db(self.span_power_db[:, i])}
                for i, name in enumerate(self.span_names)
            ],
            "total_sound_power_db": db(self.total_power_db),
            "total_linear_db": db(self.total_linear_db)[0],
            "total_a_weighted_db": db(self.total_a_weighted_db)[0],
            "rigid_plane": gap is not None,
            "plane_gap_mm": None if gap is None else gap * 1e3,
            "strip_thickness_mm": self.options.geometry.thickness_m * 1e3,
            "element_size_mm": self.options.geometry.element_size_m * 1e3,
            "width_phase_deg": math.degrees(self.options.width_phase_rad),
            "tooth_skew_deg": self.options.tooth_skew_deg,
            "width_phase_at_deg": [
                math.degrees(self.options.width_phase_at(f)) for f in self.frequencies_hz
            ],
            "faces": self.face_count,
            "bem_s": float(self.bem_s.sum()),
        }


def far_field_points(
    vertices: np.ndarray, wavenumber_per_m: float, plane_z_m: float | None
) -> tuple[np.ndarray, float]:
    """Points on a sphere far from the mesh (its upper half above a rigid plane z = z0)
    and the area each stands for: (q, 3) m, m^2. Centre: the middle of the mesh's
    bounding box (dropped onto the plane); radius R = 100 max(a, wavelength), a the
    largest distance of a vertex from the centre, so the far-field intensity |p|^2 /
    (2 rho0 c0) is exact to about 1 / (k R)^2; a Fibonacci lattice of 4 (k a + 10)^2
    points (at least 800) over the whole sphere resolves the directivity."""
    centre = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))
    if plane_z_m is not None:
        centre[2] = plane_z_m
    a = float(np.max(np.linalg.norm(vertices - centre, axis=1)))
    radius = 100.0 * max(a, 2.0 * math.pi / wavenumber_per_m)
    count = max(800, math.ceil(4.0 * (wavenumber_per_m * a + 10.0) ** 2))
    if plane_z_m is not None:
        count = (count + 1) // 2
        i = np.arange(count) + 0.5
        z = i / count  # uniform in z: equal areas on the upper hemisphere
        area = 2.0 * math.pi * radius**2 / count
    else:
        i = np.arange(count) + 0.5
        z = 1.0 - 2.0 * i / count
        area = 4.0 * math.pi * radius**2 / count
    phi = math.pi * (3.0 - math.sqrt(5.0)) * np.arange(count)
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    points = radius * np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1) + centre
    return points, area


def _solver(
    mesh: BeltMesh,
    frequency_hz: float,
    density: float,
    sound_speed: float,
    plane_z: float | None,
    threads: int = 0,
) -> acoustics.RadiationSolver:
    return acoustics.RadiationSolver(
        mesh.vertices,
        mesh.faces,
        frequency_hz,
        density_kg_per_m3=density,
        sound_speed_m_per_s=sound_speed,
        rigid_plane_z_m=plane_z,
        threads=threads,
    )


def cores_beside_the_march() -> int:
    """The cores a solver assembled during the time march may take: those the march, one
    thread, leaves (at least one)."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return max(1, (cores or 1) - 1)


@dataclass(frozen=True)
class PreparedSolver:
    """The mesh, the options and the first analysis frequency's assembled and factorised
    solver, made from a run's static state (:func:`prepare_radiation`) before its time
    march ends; assembly_s its wall time, s; lines the spans' static lines it was made
    from (start_m, end_m, normal each)."""

    options: RadiationOptions
    mesh: BeltMesh
    solver: acoustics.RadiationSolver
    assembly_s: float
    lines: list[tuple[np.ndarray, np.ndarray, np.ndarray]]


def prepare_radiation(
    static, *, source: str = "sound_power", belt_speed_m_per_s: float | None = None, **overrides
) -> PreparedSolver:
    """What :func:`sound_power` will need of `static` before its spans' amplitudes exist:
    the options, the mesh and the first analysis frequency's solver. `static` is a result
    whose spans carry only their static lines (start_m, end_m, normal): the pipeline's
    view of a run once its static stage is done (``simulation.static_view``). The solver
    takes the cores the march leaves (``cores_beside_the_march``); its solution agrees
    with one on every core to rounding (the LU's block updates round by their threads).
    The same options as sound_power's; raises ConfigError as it does."""
    begin = time.perf_counter()
    options = radiation_options(
        static, source=source, belt_speed_m_per_s=belt_speed_m_per_s, **overrides
    )
    mesh = _mesh(static.spans, options, source)
    frequency = float(np.asarray(static.analysis_frequencies_hz, dtype=np.float64)[0])
    solver = _solver(
        mesh,
        frequency,
        acoustics.AIR_DENSITY_KG_PER_M3,
        acoustics.SOUND_SPEED_M_PER_S,
        _plane_z(options.plane_gap_m),
        threads=cores_beside_the_march(),
    )
    return PreparedSolver(options, mesh, solver, time.perf_counter() - begin, _lines(static.spans))


def _lines(spans) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Each span's static line: start_m, end_m, normal."""
    return [
        tuple(
            np.asarray(getattr(s, name), dtype=np.float64)
            for name in ("start_m", "end_m", "normal")
        )
        for s in spans
    ]


def _plane_z(plane_gap_m: float | None) -> float | None:
    return None if plane_gap_m is None else -plane_gap_m


def _mesh(spans, options: RadiationOptions, source: str) -> BeltMesh:
    try:
        return belt_mesh(spans, options.geometry)
    except ValueError as exc:
        raise ConfigError(source, "acoustics.strip_thickness_mm", str(exc)) from None


def radiate(
    mesh: BeltMesh,
    frequencies_hz: Sequence[float],
    positions_m: Sequence[np.ndarray],
    amplitudes: Sequence[np.ndarray],
    *,
    width_phase_rad: float | Sequence[float] = 0.0,
    plane_gap_m: float | None = None,
    density_kg_per_m3: float = acoustics.AIR_DENSITY_KG_PER_M3,
    sound_speed_m_per_s: float = acoustics.SOUND_SPEED_M_PER_S,
    field_index: int | None = None,
    field_points_m: np.ndarray | None = None,
    prepared: PreparedSolver | None = None,
) -> dict[str, np.ndarray]:
    """Sound power of the belt mesh: amplitudes[i] (frequencies, probes) complex, the
    engine's convention, for span i with probes at positions_m[i]; width_phase_rad the
    phase across the width, one for every frequency or one per frequency. Returns arrays
    span_power_w, span_alone_power_w (f, spans), total_power_w, surface_power_w, bem_s
    (f,), as in SoundPower. One RadiationSolver (one assembly and LU factorisation) per
    frequency; one solve per span; the whole belt's field is the sum of the spans'.
    With ``field_index`` and ``field_points_m`` (k, 3) m, also ``field_pressure_pa``
    (k,): the whole belt's complex pressure at those points at that frequency, from its
    own solve with the same solver (not counted in bem_s). ``prepared``: the first
    frequency's solver, assembled beforehand (:func:`prepare_radiation`); its assembly's
    wall time is counted in that frequency's bem_s."""
    spans = len(positions_m)
    count = len(frequencies_hz)
    out = {
        "span_power_w": np.zeros((count, spans)),
        "span_alone_power_w": np.zeros((count, spans)),
        "total_power_w": np.zeros(count),
        "surface_power_w": np.zeros(count),
        "bem_s": np.zeros(count),
    }
    plane_z = _plane_z(plane_gap_m)
    impedance = 2.0 * density_kg_per_m3 * sound_speed_m_per_s
    phases = np.broadcast_to(np.asarray(width_phase_rad, dtype=np.float64), (count,))
    for k, f in enumerate(frequencies_hz):
        begin = time.perf_counter()
        if k == 0 and prepared is not None:
            if prepared.solver.frequency_hz != f:
                raise RuntimeError("radiate: the prepared solver is not at the first frequency")
            solver, begin = prepared.solver, begin - prepared.assembly_s
        else:
            solver = _solver(mesh, f, density_kg_per_m3, sound_speed_m_per_s, plane_z)
        points, area = far_field_points(mesh.vertices, solver.wavenumber_per_m, plane_z)
        rows = [np.asarray(a)[k] for a in amplitudes]
        surface = np.zeros(mesh.face_count, dtype=np.complex128)  # p conj(v) A, whole belt
        phase = float(phases[k])
        whole = face_velocity(mesh, positions_m, rows, phase)
        velocities, pressures = [], []
        for i in range(spans):
            only = [row if j == i else None for j, row in enumerate(rows)]
            velocities.append(face_velocity(mesh, positions_m, only, phase))
            pressures.append(solver.surface_pressure(velocities[-1]))
            surface += pressures[-1]
        # All spans' far fields in one pass over points and faces.
        field = solver.solved_field_pressures(velocities, pressures, points)
        total = field.sum(axis=0)
        out["total_power_w"][k] = np.sum(np.abs(total) ** 2) * area / impedance
        out["span_power_w"][k] = np.real(field @ np.conj(total)) * area / impedance
        out["span_alone_power_w"][k] = np.sum(np.abs(field) ** 2, axis=1) * area / impedance
        out["surface_power_w"][k] = 0.5 * np.real(
            np.sum(surface * np.conj(whole) * solver.face_areas_m2)
        )
        out["bem_s"][k] = time.perf_counter() - begin
        if k == field_index:
            out["field_pressure_pa"] = solver.field_pressure(whole, field_points_m)
    return out


def sound_power(
    result,
    *,
    source: str = "sound_power",
    belt_speed_m_per_s: float | None = None,
    field_plane_index: int | None = None,
    prepared: PreparedSolver | None = None,
    **overrides,
) -> SoundPower:
    """Sound power radiated by the free spans of a simulation result, at its analysis
    frequencies, each span a closed strip and all spans one BEM problem.

    The options are the run's ``[acoustics]`` keys (``result.acoustics``), each
    overridable by keyword: ``strip_thickness_mm``, ``element_size_mm``, ``width_phase_deg``,
    ``tooth_skew_deg`` (either of these two replaces the run's other),
    ``rigid_plane``, ``plane_gap_mm``. ``belt_speed_m_per_s``: the layout report's, for
    the default element size (else the layout stage is run for it). With
    ``field_plane_index`` (an index into the analysis frequencies) the result also holds
    the sound pressure level on the plane of field_plane_points at that frequency, from
    the same boundary element solution. ``prepared``: the mesh and first solver
    :func:`prepare_radiation` made, with the same options, from this result's static
    state (its spans' static lines must be these). Raises ConfigError for a bad option or
    overlapping strips, naming the key (``source`` labels the message)."""
    if prepared is None:
        options = radiation_options(
            result, source=source, belt_speed_m_per_s=belt_speed_m_per_s, **overrides
        )
        mesh = _mesh(result.spans, options, source)
    else:
        options, mesh = prepared.options, prepared.mesh
        same = len(prepared.lines) == len(result.spans) and all(
            np.array_equal(a, b)
            for pair in zip(prepared.lines, _lines(result.spans), strict=True)
            for a, b in zip(*pair, strict=True)
        )
        if not same:
            raise RuntimeError("sound_power: the prepared mesh is not this result's")
    frequencies = np.asarray(result.analysis_frequencies_hz, dtype=np.float64)
    grid = None if field_plane_index is None else field_plane_points(mesh)
    power = radiate(
        mesh,
        frequencies,
        [s.position_m for s in result.spans],
        [s.velocity_amplitude_m_per_s for s in result.spans],
        width_phase_rad=[options.width_phase_at(f) for f in frequencies],
        plane_gap_m=options.plane_gap_m,
        field_index=field_plane_index,
        field_points_m=None if grid is None else grid[3],
        prepared=prepared,
    )
    plane = None
    if grid is not None:
        pressure = power.pop("field_pressure_pa")
        plane = _field_plane(frequencies, field_plane_index, pressure, grid)
    return SoundPower(
        frequencies_hz=frequencies,
        span_names=[s.name for s in result.spans],
        face_count=mesh.face_count,
        **power,
        options=options,
        field_plane=plane,
    )
