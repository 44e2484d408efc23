"""The paper's validation data as data: test matrix, parameter sets, measured sound power.

``load_paper_data()`` reads ``callegari2003.toml`` (package data beside this module) into
a validated :class:`PaperData`: the 18-case matrix (layout x preload x crank speed), one
:class:`ParameterSet` per row of Tables 4, 5 and 6 (with the paper's own simulated sound
power), and every measured sound power the paper reports, each with its source. Where
the paper contradicts itself all values are kept (``measurements_for`` returns them all).

``case_config(case, parameter_set)`` builds the drive of a case: the built-in layout with
the case's preload and crank speed and the parameter set's belt and contact values.
"""

from __future__ import annotations

import math
from importlib import resources
from typing import Any, Literal

import tomllib
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from beltcore.cases import set_dotted
from beltcore.config import REPLACING_KEYS, DriveFile, read_config_text, validate_config
from beltcore.errors import ConfigError

DATA_FILE = "callegari2003.toml"

# Parameter-set keys and where each goes in a drive configuration.
PARAMETER_KEYS = {
    "bending_stiffness_nmm_per_deg": ("belt", "bending_stiffness_nmm_per_deg"),
    "bending_damping_nmms_per_deg": ("belt", "bending_damping_nmms_per_deg"),
    "radial_damping_ns_per_mm": ("contact", "radial_damping_ns_per_mm"),
    "back_damping_ns_per_mm": ("contact", "back_damping_ns_per_mm"),
    "point_of_applied_force_mm": ("contact", "point_of_applied_force_mm"),
    "angle_of_applied_force_rad": ("contact", "angle_of_applied_force_rad"),
}


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Source(_Frozen):
    citation: str
    test_matrix: str


class Matrix(_Frozen):
    layouts: list[int] = Field(min_length=1)
    preloads_n: list[float] = Field(min_length=1)
    crank_speeds_rpm: list[float] = Field(min_length=1)
    layout_names: list[str] = Field(min_length=1)
    default_parameter_set: str

    @model_validator(mode="after")
    def _names(self) -> Matrix:
        if len(self.layout_names) != len(self.layouts):
            raise ValueError("layout_names: needs one name per layout")
        return self


class ParameterSet(_Frozen):
    """One table row: the case it was run on, the model parameters, the paper's result."""

    name: str
    source: str
    layout: int
    preload_n: float = Field(gt=0)
    crank_speed_rpm: float = Field(gt=0)
    bending_stiffness_nmm_per_deg: float = Field(ge=0)
    bending_damping_nmms_per_deg: float = Field(ge=0)
    radial_damping_ns_per_mm: float = Field(ge=0)
    back_damping_ns_per_mm: float = Field(ge=0)
    point_of_applied_force_mm: float = Field(ge=0)
    angle_of_applied_force_rad: float = Field(ge=0)
    simulated_db: float

    def values(self) -> dict[str, float]:
        """The model parameters, by the parameter-set key (units in the names)."""
        return {key: getattr(self, key) for key in PARAMETER_KEYS}


class Measurement(_Frozen):
    """A measured sound power (dB re 1e-12 W) of one case, as one place in the paper gives it."""

    layout: int
    preload_n: float = Field(gt=0)
    crank_speed_rpm: float = Field(gt=0)
    sound_power_db: float
    uncertainty_db: float | None = Field(None, gt=0)
    source: str


class Trends(_Frozen):
    speed_doubling_db: list[float] = Field(min_length=2, max_length=2)
    width_db_per_10mm_min: float
    model_excess_db: list[float] = Field(min_length=2, max_length=2)


class Case(_Frozen):
    """One case of the test matrix."""

    layout: int
    preload_n: float
    crank_speed_rpm: float
    layout_name: str

    @property
    def name(self) -> str:
        """``L3-350N-2000rpm``: the case's short name."""
        return f"L{self.layout}-{self.preload_n:g}N-{self.crank_speed_rpm:g}rpm"

    def key(self) -> tuple[int, float, float]:
        return (self.layout, self.preload_n, self.crank_speed_rpm)


class PaperData(_Frozen):
    source: Source
    matrix: Matrix
    parameter_set: list[ParameterSet]
    measurement: list[Measurement]
    trends: Trends

    @model_validator(mode="after")
    def _unique(self) -> PaperData:
        names = [p.name for p in self.parameter_set]
        if len(set(names)) != len(names):
            raise ValueError("parameter_set: names must be unique")
        if self.matrix.default_parameter_set not in names:
            raise ValueError("matrix.default_parameter_set: must name a parameter_set")
        return self

    def cases(self) -> list[Case]:
        """The test matrix, layout by layout, preload, then crank speed (18 cases)."""
        m = self.matrix
        return [
            Case(layout=layout, preload_n=t0, crank_speed_rpm=n, layout_name=name)
            for layout, name in zip(m.layouts, m.layout_names, strict=True)
            for t0 in m.preloads_n
            for n in m.crank_speeds_rpm
        ]

    def case(self, name: str) -> Case:
        """A case by its short name (``L3-350N-2000rpm``); ConfigError if there is none."""
        for case in self.cases():
            if case.name == name:
                return case
        raise ConfigError(
            "validate",
            "--cases",
            "must name cases of the matrix such as L3-350N-2000rpm",
            name,
        )

    def parameter(self, name: str) -> ParameterSet:
        """A parameter set by name (``table6-3``); ConfigError if there is none."""
        for p in self.parameter_set:
            if p.name == name:
                return p
        raise ConfigError(
            "validate",
            "--parameter-set",
            "must name a parameter set (" + ", ".join(p.name for p in self.parameter_set) + ")",
            name,
        )

    def measurements_for(self, case: Case) -> list[Measurement]:
        """Every measured value the paper gives for a case (possibly none, possibly several)."""
        return [m for m in self.measurement if _key(m) == case.key()]

    def parameter_sets_for(self, case: Case) -> list[ParameterSet]:
        """The table rows run on this case, in the paper's order."""
        return [p for p in self.parameter_set if _key(p) == case.key()]

    def table6_row(self, case: Case) -> ParameterSet | None:
        """The case's Table 6 row, if it has one."""
        rows = [p for p in self.parameter_sets_for(case) if p.source.startswith("Table 6")]
        return rows[0] if rows else None

    def default_parameters(self, case: Case) -> ParameterSet:
        """The parameter set a case runs with: its Table 6 row, else the matrix default."""
        return self.table6_row(case) or self.parameter(self.matrix.default_parameter_set)


def _key(item: Measurement | ParameterSet) -> tuple[int, float, float]:
    return (item.layout, item.preload_n, item.crank_speed_rpm)


def load_paper_data(text: str | None = None) -> PaperData:
    """The paper's validation data (the packaged TOML, or ``text`` in the same format).

    Raises ConfigError naming the key and rule if the data does not validate.
    """
    label = DATA_FILE
    if text is None:
        text = resources.files(__name__).joinpath(DATA_FILE).read_text(encoding="utf-8")
    try:
        data = tomllib.loads(text)
        return PaperData.model_validate(data)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(label, "", f"invalid TOML: {exc}") from None
    except ValidationError as exc:
        error = exc.errors(include_url=False)[0]
        key = ".".join(str(part) for part in error["loc"])
        raise ConfigError(label, key, error["msg"]) from None


def case_config(
    case: Case,
    parameters: ParameterSet | None = None,
    *,
    overrides: dict[str, Any] | None = None,
) -> DriveFile:
    """The drive of a case: the built-in layout with the case's preload and crank speed,
    the parameter set's belt and contact values, then ``overrides`` (dotted keys such as
    ``simulation.record_revolutions``). An override of a ``REPLACING_KEYS`` key (the bending
    loss factor) leaves out the parameter-set value it replaces (the paper's viscous bending
    damping), which the overrides may still set."""
    label, text = read_config_text(case.layout_name)
    data = tomllib.loads(text)
    data.setdefault("preload", {})["tension_n"] = case.preload_n
    drivers = [p for p in data["pulley"] if "drive" in p]
    if len(drivers) != 1:
        raise ConfigError(label, "pulley", "needs exactly one driven pulley")
    drivers[0]["drive"]["speed_rpm"] = case.crank_speed_rpm
    overrides = overrides or {}
    if parameters is not None:
        replaced = {REPLACING_KEYS[k] for k in overrides if k in REPLACING_KEYS}
        for key, (table, field) in PARAMETER_KEYS.items():
            if f"{table}.{field}" not in replaced:
                data.setdefault(table, {})[field] = getattr(parameters, key)
    for dotted, value in overrides.items():
        set_dotted(data, dotted, value)
    return validate_config(data, f"{case.name} ({label})")


# What a wider belt of the same construction carries in proportion to its width: the mass
# per length, the cords, the hinges between teeth and the contact laws of each tooth (their
# force is spread over the width). The preload, the friction coefficient and the geometry
# in the drive plane stay.
WIDTH_PROPORTIONAL_KEYS = (
    "belt.mass_per_length_kg_per_m",
    "belt.cord_stiffness_n",
    "belt.cord_damping_ns_per_m",
    "belt.bending_stiffness_nmm_per_deg",
    "belt.bending_damping_nmms_per_deg",
    "contact.flank_stiffness_n_per_m",
    "contact.flank_damping_ns_per_m",
    "contact.radial_stiffness_n_per_m",
    "contact.radial_damping_ns_per_mm",
    "contact.back_stiffness_n_per_m",
    "contact.back_damping_ns_per_mm",
    "contact.stick_damping_ns_per_mm",
)
WidthVariant = Literal["strip", "section"]


def widened_settings(config: DriveFile, step_mm: float, variant: WidthVariant) -> dict[str, Any]:
    """Dotted settings that make ``config``'s belt ``step_mm`` wider.

    ``"strip"``: only the radiating strip widens (``acoustics.strip_width_mm``): the
    model spec, so the simulation, are ``config``'s own. ``"section"``: a belt of the
    same construction, each of ``WIDTH_PROPORTIONAL_KEYS`` scaled by the width ratio and
    the default pulley inertias following the width, at the same preload.
    """
    width = config.belt.width_mm
    if not (math.isfinite(step_mm) and step_mm != 0.0 and width + step_mm > 0.0):
        raise ConfigError(
            "validate",
            "--width-step-mm",
            f"must be a finite non-zero number leaving a positive width (belt {width:g} mm)",
            step_mm,
        )
    strip = config.acoustics.strip_width_mm
    if variant == "strip":
        return {"acoustics.strip_width_mm": (width if strip is None else strip) + step_mm}
    out: dict[str, Any] = {"belt.width_mm": width + step_mm}
    if strip is not None:
        out["acoustics.strip_width_mm"] = strip + step_mm
    ratio = (width + step_mm) / width
    for dotted in WIDTH_PROPORTIONAL_KEYS:
        table, field = dotted.split(".")
        out[dotted] = getattr(getattr(config, table), field) * ratio
    return out
