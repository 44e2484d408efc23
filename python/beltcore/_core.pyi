"""Type stub of the private extension beltcore._core (see bindings/module.cpp)."""

from collections.abc import Callable
from typing import Any

import numpy as np

class InputError(ValueError):
    key: str
    rule: str
    value: str

class IntegrationError(RuntimeError): ...

CONTACT_POINTS: tuple[str, ...]
CONTACT_KINDS: tuple[str, ...]
SPEC_LIMITS: dict[str, float]

def build_info() -> dict[str, str]: ...
def result_datasets() -> list[dict[str, Any]]: ...
def contact_parameters() -> list[dict[str, Any]]: ...
def normalize_spec(spec_json: str) -> str: ...
def analyze_layout(spec_json: str) -> str: ...
def simulate(
    spec_json: str, progress: Callable[[float, float], None] | None = None
) -> dict[str, Any]: ...
def string_frequency_hz(
    mode: int, length_m: float, tension_n: float, mass_per_length_kg_per_m: float
) -> float: ...
def moving_string_frequency_hz(
    mode: int,
    length_m: float,
    tension_n: float,
    mass_per_length_kg_per_m: float,
    speed_m_per_s: float,
) -> float: ...
def string_tension_from_frequency(
    length_m: float, frequency_hz: float, mass_per_length_kg_per_m: float, mode: int = 1
) -> float: ...
def impact_velocity_m_per_s(
    teeth: int, pitch_m: float, tip_land_m: float, speed_rad_per_s: float
) -> float: ...
def bem_sphere_mesh(radius_m: float, subdivisions: int) -> tuple[np.ndarray, np.ndarray]: ...
def bem_box_mesh(
    length_m: float,
    width_m: float,
    thickness_m: float,
    n_length: int,
    n_width: int,
    n_thickness: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...
def sound_power_level_db(power_w: float) -> float: ...

class BemSolver:
    def __init__(
        self,
        vertices_m: np.ndarray,
        faces: np.ndarray,
        frequency_hz: float,
        density_kg_per_m3: float = 1.21,
        sound_speed_m_per_s: float = 343.0,
        formulation: str = "burton-miller",
        rigid_plane_z_m: float | None = None,
    ) -> None: ...
    @property
    def face_count(self) -> int: ...
    @property
    def frequency_hz(self) -> float: ...
    @property
    def wavenumber_per_m(self) -> float: ...
    @property
    def assembly_s(self) -> float: ...
    @property
    def factorisation_s(self) -> float: ...
    @property
    def face_areas_m2(self) -> np.ndarray: ...
    @property
    def face_centroids_m(self) -> np.ndarray: ...
    @property
    def face_normals(self) -> np.ndarray: ...
    def surface_pressure(self, normal_velocity_m_per_s: np.ndarray) -> np.ndarray: ...
    def power_w(
        self, normal_velocity_m_per_s: np.ndarray, surface_pressure_pa: np.ndarray
    ) -> float: ...
    def group_power_w(
        self,
        normal_velocity_m_per_s: np.ndarray,
        surface_pressure_pa: np.ndarray,
        group_of_face: np.ndarray,
    ) -> np.ndarray: ...
    def field_pressure(
        self,
        points_m: np.ndarray,
        normal_velocity_m_per_s: np.ndarray,
        surface_pressure_pa: np.ndarray,
    ) -> np.ndarray: ...
