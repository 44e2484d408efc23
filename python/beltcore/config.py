"""The user's drive configuration: TOML with the unit in every key, validated by pydantic.

Python owns the configuration (keys, units, defaults, built-in layouts) and resolves it
into the SI model spec the C++ core consumes (:func:`resolve_spec`). Every default is
defined here, once, and documented in its field's description; physical defaults come
from the project's physics reference and are marked *estimate* where they are not
measured values.
"""

from __future__ import annotations

import difflib
import json
import math
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import tomllib
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from beltcore import _core, layouts
from beltcore.errors import ConfigError, show_value

# Upper bounds for values that have no physical one of their own: far beyond any timing
# belt drive, low enough that no product of them overflows. Every number is also finite
# (allow_inf_nan=False below). They are the C++ spec's bounds (SI, model_spec.hpp), in the
# keys' units, so that a configuration in range resolves to a spec in range.
_LIMITS = _core.SPEC_LIMITS


def _in_unit(name: str, scale: float = 1.0) -> float:
    return float(f"{_LIMITS[name] * scale:.12g}")  # 0.1 m x 1e3 is 100 mm, not 100.00000000000001


MAX_TEETH = int(_LIMITS["max_teeth"])  # a belt or a pulley
MAX_HARMONIC_ORDER = int(_LIMITS["max_harmonic_order"])
MAX_COORDINATE_MM = _in_unit("max_coordinate_m", 1e3)  # 100 m from the drive's origin
MAX_LENGTH_MM = _in_unit("max_length_m", 1e3)  # a pulley diameter, a slide's travel
MAX_SECTION_MM = _in_unit("max_section_m", 1e3)  # belt pitch, tooth and section sizes
MAX_SPEED_RPM = _in_unit("max_speed_rad_per_s", 30.0 / math.pi)
MIN_SPEED_RPM = 1.0e-3  # slower, the revolution frequency underflows (5e-324 r/min gives 0 Hz)
MAX_TORQUE_NM = _in_unit("max_torque_n_m")
MAX_TENSION_N = _in_unit("max_tension_n")
MAX_STIFFNESS = _in_unit("max_stiffness")  # contact stiffnesses N/m, cord stiffness N
# Dampings and the bending stiffness, in each key's own unit (N s/mm, N mm/deg, ...): the
# spec's bounds in SI are wider (1e9 N s/m, 1e5 N m/rad), so any of them fits.
MAX_DAMPING = 1.0e6
MAX_FREQUENCY_HZ = _in_unit("max_frequency_hz")
MAX_REVOLUTIONS = _in_unit("max_revolutions")
MAX_PHASE_DEG = _in_unit("max_phase_rad", 180.0 / math.pi)  # a harmonic's phase

Coordinate = Annotated[float, Field(ge=-MAX_COORDINATE_MM, le=MAX_COORDINATE_MM)]
Vec2 = Annotated[list[Coordinate], Field(min_length=2, max_length=2)]
# A name is shown in reports and stored in HDF5 attributes: printable text only.
_CONTROL_CHARACTERS = re.compile(r"[\x00-\x1f\x7f]")


# The least a quantity that must be > 0 may be, in its key's own unit: below it products
# and quotients of the stages underflow (a 2e-313 kg/m belt gave the layout stage NaN).
MIN_POSITIVE = 1.0e-9


# Keys that replace another when set, which must then be left out (it becomes 0) or 0:
# the bending loss factor replaces the viscous bending damping.
REPLACING_KEYS = {"belt.bending_loss_factor": "belt.bending_damping_nmms_per_deg"}


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=False, frozen=True, allow_inf_nan=False)

    @model_validator(mode="after")
    def _not_vanishing(self) -> _Strict:
        for name, field in type(self).model_fields.items():
            value = getattr(self, name)
            positive = any(getattr(m, "gt", None) == 0 for m in field.metadata)
            if positive and isinstance(value, float) and value < MIN_POSITIVE:
                raise _KeyError(name, f"must be >= {show_value(MIN_POSITIVE)}", value)
        return self


class BeltConfig(_Strict):
    """``[belt]``: the belt's section and cord."""

    teeth: int = Field(gt=2, le=MAX_TEETH, description="Number of belt teeth (required).")
    pitch_mm: float = Field(
        gt=0, le=MAX_SECTION_MM, description="Tooth pitch on the pitch (cord) line, mm (required)."
    )
    width_mm: float = Field(
        25.0,
        gt=0,
        le=_in_unit("max_belt_width_m", 1e3),
        description="Belt width, mm. Paper Table 1: 25 mm.",
    )
    tooth_height_mm: float = Field(
        3.5,
        gt=0,
        le=MAX_SECTION_MM,
        description="Tooth height from land to tip, mm. Paper Table 1: 3.5 mm.",
    )
    tooth_width_mm: float = Field(
        3.0,
        gt=0,
        le=MAX_SECTION_MM,
        description="Tooth width at its root, mm. Paper Table 1: 3 mm.",
    )
    profile: Literal["parabolic"] = Field(
        "parabolic", description="Tooth profile. Paper Table 1: parabolic."
    )
    mass_per_length_kg_per_m: float = Field(
        0.12,
        gt=0,
        le=_in_unit("max_mass_per_length_kg_per_m"),
        description="Belt mass per metre, kg/m. Estimate (range 0.10-0.14).",
    )
    cord_stiffness_n: float = Field(
        4.0e5,
        gt=0,
        le=MAX_STIFFNESS,
        description="Cord axial stiffness EA, N per unit strain. Estimate (2e5-6e5).",
    )
    pitch_line_to_back_mm: float = Field(
        1.3,
        gt=0,
        le=MAX_SECTION_MM,
        description="Cord (pitch) line to belt back, mm: a back-side pulley of radius r "
        "carries the pitch line at r + this.",
    )
    pitch_line_differential_mm: float = Field(
        0.686,
        gt=0,
        le=MAX_SECTION_MM,
        description="PLD, pitch line to belt land, mm: a toothed pulley's outside diameter "
        "is its pitch diameter minus 2 PLD.",
    )

    bending_stiffness_nmm_per_deg: float = Field(
        17.3,
        ge=0,
        le=MAX_DAMPING,
        description="Rotational stiffness at each fulcrum (paper: bending stiffness), N mm/deg. "
        "Paper Table 6: 17.3 (= 0.99 N m/rad).",
    )
    bending_damping_nmms_per_deg: float = Field(
        0.05,
        ge=0,
        le=MAX_DAMPING,
        description="Rotational damping at each fulcrum (paper: bending damping), N mm s/deg. "
        "Paper Table 6: 0.05.",
    )
    cord_damping_ns_per_m: float = Field(
        20.0,
        ge=0,
        le=MAX_DAMPING,
        description="Cord damping at each fulcrum, N s/m. Estimate: about 5 % of critical "
        "for one element on its cord stiffness EA / pitch.",
    )
    fulcrum_offset_mm: float = Field(
        0.0,
        description="Fulcrum position: the joints sit on the cord line at +-pitch/2 + this "
        "from the tooth centre, mm (the paper calls it one of the most important parameters).",
    )
    model: Literal["paper", "land"] = Field(
        "paper",
        description="Belt model. 'paper': the paper's chain, one rigid element per pitch with "
        "spring-dampers at a hinge (the fulcrum). 'land': the land resolved, a rigid tooth over "
        "its root width on the cord and the cord over the land as land_segments rigid "
        "segments, each hinge with the land's bending stiffness EI = k_h (pitch - tooth "
        "width) over its share of the land (k_h the bending stiffness above, so the long-wave "
        "stiffness is the paper's); fulcrum_offset_mm does not apply. Not yet validated: see "
        "docs/land-model.md.",
    )
    land_segments: int = Field(
        8,
        ge=1,
        le=int(_LIMITS["max_land_segments"]),
        description="model = 'land': rigid segments per land (cord between two teeth). "
        "Default 8, chosen by convergence: the coarsest resolution whose doubling moves the "
        "levels by less than 0.5 dB RMS, on the five measured cases "
        "(docs/land-model-measured.md) and on all 18 of the test matrix (0.49 dB; 16 -> 32: "
        "0.22 dB), though a few low-spread cases move by more than their spread over the "
        "drive's initial phase at either doubling (docs/land-convergence-measured.md).",
    )

    measuring_tension_n: float = Field(
        0.0,
        ge=0,
        description="The tension at which the belt's pitch is pitch_mm, N: a belt's pitch "
        "length (teeth x pitch) is stated at the test force of its length measurement (a "
        "two-pulley fixture under a stated force: ISO 21342 for automotive belts, the maker's "
        "manual for others), and the pulleys' grooves fit that pitch. Unstretched the belt "
        "is shorter by this tension over cord_stiffness_n; the wrapped belt's pitch matches "
        "the grooves at it, which sets how much tension a loaded wrap sheds "
        "(docs/tension.md, 'The wrap with backlash'). At most 1 % of cord_stiffness_n. "
        "Default 0: pitch_mm is the unstretched pitch (the paper's model; no sourced "
        "value for the paper's belt).",
    )

    bending_loss_factor: float | None = Field(
        None,
        ge=0,
        le=_in_unit("max_loss_factor"),
        description="The belt's bending loss factor eta (tan delta of its bending, from the "
        "compound's or the belt's dynamic test at the drive's meshing frequency). When set, "
        "it replaces bending_damping_nmms_per_deg (left out, or 0) by the viscous damping "
        "that loses a material of loss factor eta's energy per cycle at the meshing "
        "frequency, eta k / (2 pi f_mesh), k the bending stiffness: the same dissipation per "
        "cycle at every speed, where a fixed damping's grows with the speed. The layout "
        "report gives the coefficient (bending_damping_nmms_per_deg). The paper's 0.05 N mm "
        "s/deg on its 17.3 N mm/deg is a loss factor of 6.7 at 1000 r/min and 13 at 2000 r/min "
        "on the 22-tooth crank (docs/model.md, 'The bending damping'). Default: none (the "
        "bending damping as given).",
    )

    @model_validator(mode="before")
    @classmethod
    def _loss_factor_replaces_damping(cls, data: Any) -> Any:
        # A loss factor without a bending damping (REPLACING_KEYS): the hinges' damping is
        # the loss factor's, none of its own (the layout stage takes it at the meshing
        # frequency).
        if isinstance(data, dict) and data.get("bending_loss_factor") is not None:
            data = {"bending_damping_nmms_per_deg": 0.0, **data}
        return data

    @model_validator(mode="after")
    def _tooth_fits(self) -> BeltConfig:
        if self.tooth_width_mm >= self.pitch_mm:
            raise _KeyError("tooth_width_mm", "must be smaller than pitch_mm", self.tooth_width_mm)
        if self.measuring_tension_n > 0.01 * self.cord_stiffness_n:
            raise _KeyError(
                "measuring_tension_n",
                f"must be at most 1 % of cord_stiffness_n ({0.01 * self.cord_stiffness_n:g} N: "
                "at most 1 % of cord strain)",
                self.measuring_tension_n,
            )
        if self.bending_loss_factor is not None and self.bending_damping_nmms_per_deg != 0.0:
            raise _KeyError(
                "bending_loss_factor",
                "replaces bending_damping_nmms_per_deg, which must then be left out or 0 "
                f"(is {self.bending_damping_nmms_per_deg:g})",
                self.bending_loss_factor,
            )
        if abs(self.fulcrum_offset_mm) >= 0.5 * self.pitch_mm:
            raise _KeyError(
                "fulcrum_offset_mm",
                "must lie within half a pitch of the tooth centre",
                self.fulcrum_offset_mm,
            )
        return self


class SpeedHarmonic(_Strict):
    """One speed fluctuation: amplitude_rpm cos(order theta + phase), theta the pulley angle."""

    order: int = Field(
        ge=1, le=MAX_HARMONIC_ORDER, description="Order in the pulley's own rotation (required)."
    )
    amplitude_rpm: float = Field(
        ge=-MAX_SPEED_RPM, le=MAX_SPEED_RPM, description="Speed amplitude, r/min (required)."
    )
    phase_deg: float = Field(0.0, ge=-MAX_PHASE_DEG, le=MAX_PHASE_DEG, description="Phase, deg.")


class TorqueHarmonic(_Strict):
    """One torque fluctuation: amplitude_nm cos(order theta + phase), theta the pulley angle."""

    order: int = Field(
        ge=1, le=MAX_HARMONIC_ORDER, description="Order in the pulley's own rotation (required)."
    )
    amplitude_nm: float = Field(
        ge=-MAX_TORQUE_NM, le=MAX_TORQUE_NM, description="Torque amplitude, N m (required)."
    )
    phase_deg: float = Field(0.0, ge=-MAX_PHASE_DEG, le=MAX_PHASE_DEG, description="Phase, deg.")


class DriveConfig(_Strict):
    """``drive = { speed_rpm = ... }``: the pulley is driven at a set speed."""

    speed_rpm: float = Field(
        ge=MIN_SPEED_RPM,
        le=MAX_SPEED_RPM,
        description="Mean drive speed, r/min (required in a drive).",
    )
    harmonics: list[SpeedHarmonic] = Field(
        default_factory=list, max_length=5, description="Speed fluctuation, up to 5 harmonics."
    )


class LoadConfig(_Strict):
    """``load = { torque_nm = ... }``: a resisting torque the belt must supply."""

    torque_nm: float = Field(
        0.0,
        ge=-MAX_TORQUE_NM,
        le=MAX_TORQUE_NM,
        description="Mean load torque absorbed from the belt, N m.",
    )
    harmonics: list[TorqueHarmonic] = Field(
        default_factory=list,
        max_length=5,
        description="Torque fluctuation (valve train), up to 5 harmonics.",
    )


class PulleyConfig(_Strict):
    """``[[pulley]]``: one pulley, in the order the belt runs over them."""

    name: str = Field(min_length=1, description="Unique name (required).")
    teeth: int | None = Field(
        None,
        ge=6,
        le=MAX_TEETH,
        description="Grooves of a toothed pulley; pitch diameter = teeth x pitch / pi. "
        "Give teeth or diameter_mm (one is required).",
    )
    diameter_mm: float | None = Field(
        None,
        gt=0,
        le=MAX_LENGTH_MM,
        description="Outer diameter of a plain pulley, mm (or give teeth).",
    )
    center_mm: Vec2 = Field(description="Centre [x, y] in the drive plane seen from the front, mm.")
    side: Literal["teeth", "back"] | None = Field(
        None,
        description="Belt face that wraps the pulley: 'teeth' (counter-clockwise) or 'back' "
        "(clockwise). Default: 'teeth' for a toothed pulley, 'back' for a plain one.",
    )
    drive: DriveConfig | None = Field(None, description="Speed drive; exactly one pulley has one.")
    load: LoadConfig | None = Field(None, description="Load torque; default none (idle).")
    tip_land_mm: float | None = Field(
        None,
        gt=0,
        le=MAX_SECTION_MM,
        description="Toothed pulley: tooth thickness on the pitch circle (h of paper eq. 1), mm. "
        "Default: pitch_mm - belt tooth_width_mm (estimate).",
    )
    slide_direction: Vec2 | None = Field(
        None,
        description="Slide mount: direction [x, y] along which the centre moves when it sets "
        "the preload (either way). Default for the adjusted pulley without an eccentric: "
        "along its hub load, where the belt length changes fastest.",
    )
    slide_travel_mm: float = Field(
        100.0,
        gt=0,
        le=MAX_LENGTH_MM,
        description="Slide mount: travel either way from center_mm, mm.",
    )
    eccentric_pivot_mm: Vec2 | None = Field(
        None, description="Eccentric mount: pivot [x, y] the centre turns about, mm."
    )
    eccentric_radius_mm: float | None = Field(
        None,
        gt=0,
        le=MAX_LENGTH_MM,
        description="Eccentric mount: throw, mm. Default: distance from the pivot to center_mm.",
    )
    inertia_kg_m2: float | None = Field(
        None,
        gt=0,
        le=_in_unit("max_inertia_kg_m2"),
        description="Rotary inertia with its shaft, kg m^2 (for pulleys not speed-driven). "
        "Default: a solid steel disc of the outer diameter, belt width + 5 mm wide (estimate).",
    )

    @model_validator(mode="after")
    def _one_size(self) -> PulleyConfig:
        if _CONTROL_CHARACTERS.search(self.name):
            raise _KeyError("name", "must not contain control characters", self.name)
        if (self.teeth is None) == (self.diameter_mm is None):
            both = self.teeth is not None
            raise _KeyError(
                "diameter_mm" if both else "teeth",
                "give exactly one of teeth (toothed pulley) or diameter_mm (plain pulley)",
                self.diameter_mm if both else None,
                has_value=both,
            )
        if self.teeth is None and self.tip_land_mm is not None:
            raise _KeyError("tip_land_mm", "applies to toothed pulleys only", self.tip_land_mm)
        if self.slide_direction is not None and self.eccentric_pivot_mm is not None:
            raise _KeyError(
                "eccentric_pivot_mm",
                "a pulley has either a slide (slide_direction) or an eccentric, not both",
                self.eccentric_pivot_mm,
            )
        if self.slide_direction is not None and math.hypot(*self.slide_direction) == 0.0:
            raise _KeyError("slide_direction", "must not be the zero vector", self.slide_direction)
        if self.eccentric_radius_mm is not None and self.eccentric_pivot_mm is None:
            raise _KeyError(
                "eccentric_radius_mm", "needs eccentric_pivot_mm", self.eccentric_radius_mm
            )
        if (
            self.eccentric_pivot_mm is not None
            and self.eccentric_radius_mm is None
            and self.eccentric_pivot_mm == self.center_mm
        ):
            raise _KeyError(
                "eccentric_radius_mm", "is required when center_mm is the pivot", has_value=False
            )
        if self.drive is not None and self.load is not None:
            raise _KeyError("load", "a speed-driven pulley takes no load", self.load.model_dump())
        return self

    @property
    def toothed(self) -> bool:
        return self.teeth is not None

    @property
    def resolved_side(self) -> str:
        return self.side or ("teeth" if self.toothed else "back")


class PreloadConfig(_Strict):
    """``[preload]``: the static installation tension."""

    tension_n: float = Field(
        150.0,
        gt=0,
        le=MAX_TENSION_N,
        description="Static (installation) span tension, N. Reached by moving the 'adjust' "
        "pulley; without 'adjust' the geometry sets the tension and a given value is only "
        "compared with it. Default 150 N (the paper's lower preload).",
    )
    adjust: str | None = Field(
        None, description="Name of the pulley moved to reach tension_n. Default: none."
    )


# The [contact] keys' defaults, bounds and descriptions are the engine's, from its table of
# the contact parameters (cpp/include/beltcore/spec/model_spec.hpp, kContactParameters):
# each key's bounds are the spec's, in the key's unit.
_CONTACT_PARAMETERS = {p["config_key"]: p for p in _core.contact_parameters()}


def _contact_field(key: str) -> Any:
    p = _CONTACT_PARAMETERS[key]
    upper = float(f"{p['max'] / p['config_unit']:.12g}")  # 0.1 m is 100 mm, as _in_unit
    return Field(p["default"], description=p["description"], **{p["lower"]: 0, p["upper"]: upper})


class ContactConfig(_Strict):
    """``[contact]``: contact force laws (paper Tables 4-6) and groove geometry."""

    flank_stiffness_n_per_m: float = _contact_field("flank_stiffness_n_per_m")
    flank_damping_ns_per_m: float = _contact_field("flank_damping_ns_per_m")
    radial_stiffness_n_per_m: float = _contact_field("radial_stiffness_n_per_m")
    radial_damping_ns_per_mm: float = _contact_field("radial_damping_ns_per_mm")
    back_stiffness_n_per_m: float = _contact_field("back_stiffness_n_per_m")
    back_damping_ns_per_mm: float = _contact_field("back_damping_ns_per_mm")
    friction_coefficient: float = _contact_field("friction_coefficient")
    stick_damping_ns_per_mm: float = _contact_field("stick_damping_ns_per_mm")
    damping_ramp_mm: float = _contact_field("damping_ramp_mm")
    point_of_applied_force_mm: float = _contact_field("point_of_applied_force_mm")
    angle_of_applied_force_rad: float = _contact_field("angle_of_applied_force_rad")
    flank_angle_deg: float = _contact_field("flank_angle_deg")
    backlash_mm: float = _contact_field("backlash_mm")
    tip_clearance_mm: float = _contact_field("tip_clearance_mm")


class SimulationConfig(_Strict):
    """``[simulation]``: integration and output."""

    settle_revolutions: float = Field(
        2.0,
        ge=0,
        le=MAX_REVOLUTIONS,
        description="Revolutions of the driving pulley discarded as transient.",
    )
    record_revolutions: float = Field(
        2.0, gt=0, le=MAX_REVOLUTIONS, description="Revolutions of the driving pulley recorded."
    )
    sample_rate_hz: float = Field(
        20000.0, gt=0, le=_in_unit("max_sample_rate_hz"), description="Output sample rate, Hz."
    )
    relative_tolerance: float = Field(1.0e-5, gt=0, lt=0.1, description="IDA relative tolerance.")
    absolute_tolerance_mm: float = Field(
        1.0e-5, gt=0, le=1.0e3, description="IDA absolute tolerance on positions, mm."
    )
    velocity_tolerance_mm_per_s: float = Field(
        1.0,
        gt=0,
        le=1.0e6,
        description="IDA absolute tolerance on velocities, mm/s. The error control follows "
        "the teeth's 60-75 kHz cord and joint oscillations (sub-nanometre amplitudes) to "
        "this tolerance. 1 is the loosest that keeps an undamped drive's energy within "
        "0.1 % over a crank revolution at 2000 r/min; looser ones miss brief contacts. The "
        "18 test cases' levels against a run with every tolerance ten times tighter, and the "
        "energy drift per tolerance: docs/solver-options.md.",
    )
    max_order: int = Field(
        2, ge=1, le=5, description="BDF order limit; 2 is A-stable for the stiff cord modes."
    )
    max_step_us: float = Field(
        _in_unit("max_step_s", 1e6),
        gt=0,
        le=_in_unit("max_step_s", 1e6),
        description="Longest integration step, microseconds. Where no contact event keeps "
        "the steps short (a belt at rest, slow drives) the error control alone lets BDF "
        "steps grow until span vibrations lose accuracy in frequency; the default keeps the "
        "first three modes of a 300 mm span at their converged frequencies. It is also the "
        "most: the contact roots the integrator watches are chosen afresh every longest step "
        "of simulated time, and a longer step could carry a tooth into contact unwatched.",
    )
    jacobian_cj_change: float = Field(
        0.5,
        gt=0,
        lt=1,
        description="Relative change of IDA's cj (leading BDF coefficient over the step) up "
        "to which the iteration matrix and its factorisation are kept "
        "(IDASetDeltaCjLSetup; IDA's own default 0.25). It sets how stale Newton's matrix "
        "may get, not the accuracy (the tolerances do). Over the paper's 18 test cases 0.5 "
        "takes fewer Jacobians and less engine time than 0.25 for a few more steps; 0.75 and "
        "0.9 lose the gain to Newton convergence failures.",
    )
    min_step_growth: float = Field(
        1.5,
        ge=1,
        le=10,
        description="IDA keeps its step unless the error estimate allows one at least this "
        "many times longer (IDASetEtaFixedStepBounds; IDA's own 2). It sets how often the "
        "step follows the error control, not the accuracy (the tolerances do): IDA's rule "
        "saves iteration matrices, which the engine refreshes cheaply (from the last element "
        "derivatives): on the engine benchmark and over the paper's 18 test cases 1.5 took "
        "fewer steps than 2 when it was chosen, the levels within the tolerances' own "
        "accuracy.",
    )
    memory_limit_mb: float = Field(
        _LIMITS["default_memory_limit_mb"],
        gt=0,
        le=_LIMITS["max_memory_limit_mb"],
        description="Most memory the run's recorded results, and the sound radiation's "
        "boundary element matrix (faces squared x 16 bytes), may each take, MB (1e6 "
        "bytes). `beltcore check` and `beltcore run` estimate both before any work (and "
        "beltcore-sim the results) and refuse a larger run, giving the estimate and the "
        "keys that lower it; raise the limit here or with --memory-limit-mb.",
    )
    step_limit: float = Field(
        _LIMITS["default_step_limit"],
        gt=0,
        le=_LIMITS["max_step_limit"],
        description="Most integration steps a run may expect: its simulated time (settle and "
        "record) over max_step_us, the fewest the integrator can take (1e6: 50 s of "
        "simulated time, hours of computing). A run expecting more is refused before it "
        "starts; raise the limit here or with --step-limit.",
    )
    belt_offset_mm: float = Field(
        0.0,
        ge=0,
        description="Where the belt sits at the start, mm: its first tooth's rear hinge this "
        "far along the belt path from the path's start on the first pulley, 0 to one pitch "
        "(below belt.pitch_mm). It sets the belt's phase on the pulleys: the static tension "
        "of a fixed-centre drive depends on it (the hinge chain's departures take more or "
        "less belt, docs/tension.md and docs/tension-measured.md), and so "
        "does the start of a run. Runs at several offsets give a result's spread over the "
        "drive's initial phase.",
    )


class AcousticsConfig(_Strict):
    """``[acoustics]``: span probes, the frequencies analysed at them, and the belt's sound
    radiation model (each free span a closed strip, boundary elements)."""

    probe_spacing_mm: float = Field(
        4.0,
        gt=0,
        le=MAX_LENGTH_MM,
        description="Probes on each free span's static line, every this many mm (the "
        "paper's vibrometer grid: 4 mm).",
    )
    meshing_harmonics: int = Field(
        1,
        ge=0,
        le=MAX_HARMONIC_ORDER,
        description="Analyse the meshing frequency (belt speed / pitch) and its harmonics up "
        "to this order (0: none).",
    )
    rotation_orders: list[
        Annotated[float, Field(ge=-MAX_HARMONIC_ORDER, le=MAX_HARMONIC_ORDER)]
    ] = Field(
        default_factory=list,
        description="Also analyse these orders of the driving pulley's rotation (1 = once per "
        "revolution).",
    )
    span_modes: int = Field(
        0,
        ge=0,
        le=int(_LIMITS["span_modes"]),
        description="Also analyse each span's first this many natural frequencies (axially "
        "moving string at its quasi-static tension; the layout stage computes "
        f"{int(_LIMITS['span_modes'])}).",
    )
    frequencies_hz: list[Annotated[float, Field(gt=0, le=MAX_FREQUENCY_HZ)]] = Field(
        default_factory=list, description="Also analyse these frequencies, Hz."
    )
    strip_thickness_mm: float | None = Field(
        None,
        gt=0,
        le=MAX_SECTION_MM,
        description="Thickness of the closed strip that stands for each free span in the "
        "sound radiation model, mm; the strip reaches from the belt back toward the tooth "
        "side. Default: the belt's full height, belt.pitch_line_to_back_mm + "
        "belt.pitch_line_differential_mm + belt.tooth_height_mm (5.49 mm for the paper's "
        "belt: the teeth and the air between them move with the belt).",
    )
    strip_width_mm: float | None = Field(
        None,
        gt=0,
        le=1000.0,
        description="Width of the closed strip (along the pulley axes, from its lower edge), "
        "mm. Default: belt.width_mm. Another width radiates the belt's own span motion from "
        "a wider or narrower strip, the dynamics unchanged: the radiation's share of a width "
        "change (width_phase_deg spans the strip).",
    )
    element_size_mm: float | None = Field(
        None,
        gt=0,
        le=MAX_LENGTH_MM,
        description="Boundary element length along the spans, mm; across the section the "
        "faces are the strip thickness over ceil(thickness / this), and the width is cut "
        "into faces of the same size. Default: one sixth of the shorter of the sound "
        "wavelength and the belt's slower transverse wavelength, (sqrt(T0 / rho) - belt "
        "speed) / f, at the highest analysis frequency, T0 the static tension.",
    )
    width_phase_deg: float | None = Field(
        None,
        allow_inf_nan=False,
        description="Phase of the span velocity across the belt width, deg: it varies "
        "linearly from -this/2 at the lower edge (z = 0, toward the plate) to +this/2 at "
        "the upper edge, the amplitude unchanged, the same at every analysis frequency. "
        "Default: none, 0 (the width in phase: the paper's plane model, which the paper "
        "holds partly to blame for its 12-18 dB excess); other values stand in for twisting "
        "of the span, whose halves then partly cancel. tooth_skew_deg gives it from the "
        "belt's geometry instead.",
    )
    tooth_skew_deg: float | None = Field(
        None,
        gt=-45.0,
        lt=45.0,
        allow_inf_nan=False,
        description="Angle between the belt's tooth line and the pulley axes where the teeth "
        "engage, deg: the helix angle of helically toothed belts and pulleys, or the "
        "angular misalignment of a pulley whose axis is skewed in the belt's plane. The "
        "teeth then engage progressively across the width, each height z a time z tan(this) "
        "/ V later (V the belt speed), so the span's velocity at frequency f takes the phase "
        "360 f W tan(this) / V across the strip's width W: 360 W tan(this) / pitch at the "
        "meshing frequency V / pitch (docs/acoustics.md). It sets the width phase in place "
        "of width_phase_deg (give one of the two). Default: none, the width in phase (a "
        "straight-toothed belt on aligned pulleys).",
    )
    rigid_plane: bool = Field(
        False,
        strict=True,
        description="Put an infinite rigid plane (the steel plate under the paper's rig) "
        "below the belt's lower edge, parallel to the drive plane (image method); "
        "the sound power is then what the belt radiates into the half-space above it.",
    )
    plane_gap_mm: float = Field(
        2.0,
        gt=0,
        le=MAX_LENGTH_MM,
        description="Gap between the belt's lower edge and the rigid plane, mm (with "
        "rigid_plane = true). Default 2 mm: a project estimate, the paper gives no value.",
    )

    @model_validator(mode="after")
    def _one_width_phase(self) -> AcousticsConfig:
        if self.tooth_skew_deg is not None and self.width_phase_deg is not None:
            raise _KeyError(
                "tooth_skew_deg",
                "sets the width phase itself: give it or width_phase_deg, not both",
                self.tooth_skew_deg,
            )
        return self


class DriveFile(_Strict):
    """A whole drive configuration file."""

    belt: BeltConfig = Field(description="The belt (required).")
    pulley: list[PulleyConfig] = Field(
        min_length=2, description="The pulleys, in the order the belt runs (at least two)."
    )
    preload: PreloadConfig = Field(
        default_factory=PreloadConfig, description="Static preload; defaults as below."
    )
    contact: ContactConfig = Field(
        default_factory=ContactConfig, description="Contact laws; defaults as below."
    )
    simulation: SimulationConfig = Field(
        default_factory=SimulationConfig, description="Integration; defaults as below."
    )
    acoustics: AcousticsConfig = Field(
        default_factory=AcousticsConfig,
        description="Span probes and sound radiation; defaults as below.",
    )

    @model_validator(mode="after")
    def _references(self) -> DriveFile:
        seen: list[str] = []
        for i, p in enumerate(self.pulley):
            if p.name in seen:
                raise _KeyError(f"pulley[{i}].name", "must be unique", p.name)
            seen.append(p.name)
            if p.tip_land_mm is not None and p.tip_land_mm >= self.belt.pitch_mm:
                raise _KeyError(
                    f"pulley[{i}].tip_land_mm", "must be smaller than belt.pitch_mm", p.tip_land_mm
                )
        drivers = [p.name for p in self.pulley if p.drive is not None]
        if len(drivers) != 1:
            raise _KeyError(
                "pulley",
                "exactly one pulley needs a drive = { speed_rpm = ... }",
                f"{len(drivers)} driven" + (f": {', '.join(drivers)}" if drivers else ""),
                raw=True,
            )
        adjust = self.preload.adjust
        if adjust is not None and adjust not in seen:
            raise _KeyError(
                "preload.adjust",
                "must name a pulley (" + ", ".join(repr(n) for n in seen) + ")",
                adjust,
            )
        if self.simulation.belt_offset_mm >= self.belt.pitch_mm:
            raise _KeyError(
                "simulation.belt_offset_mm",
                "must be smaller than belt.pitch_mm",
                self.simulation.belt_offset_mm,
            )
        _frequency_list(self, None, check=True)
        return self


class _KeyError(ValueError):
    """Raised inside validators: a key relative to the model being validated."""

    def __init__(self, key: str, rule: str, value: Any = None, *, has_value=None, raw=False):
        self.key = key
        self.rule = rule
        self.value = value
        self.has_value = value is not None if has_value is None else has_value
        self.raw = raw
        super().__init__(rule)


def with_resource_limits(
    config: DriveFile,
    source: str,
    *,
    memory_limit_mb: float | None = None,
    step_limit: float | None = None,
) -> DriveFile:
    """A copy of the configuration with [simulation] memory_limit_mb and step_limit set
    where given (the command line's --memory-limit-mb and --step-limit). Raises ConfigError
    naming the flag for a value out of the key's range."""
    update = {}
    for flag, key, value in (
        ("--memory-limit-mb", "memory_limit_mb", memory_limit_mb),
        ("--step-limit", "step_limit", step_limit),
    ):
        if value is None:
            continue
        top = SimulationConfig.model_fields[key].metadata
        upper = next(m.le for m in top if getattr(m, "le", None) is not None)
        if not (0 < value <= upper):
            raise ConfigError(source, flag, f"must be > 0 and <= {show_value(upper)}", value)
        update[key] = float(value)
    if not update:
        return config
    return config.model_copy(update={"simulation": config.simulation.model_copy(update=update)})


# ---------------------------------------------------------------------------------------
# Loading


def builtin_layouts() -> list[str]:
    """Names of the built-in layouts, usable wherever a config path is."""
    return layouts.names()


def read_config_text(source: str | Path) -> tuple[str, str]:
    """Returns (label, TOML text) for a file path or a built-in layout name."""
    path = Path(source)
    if path.is_file():
        try:
            return str(source), path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ConfigError(str(source), "", f"cannot read the file: {exc}") from None
    if str(source) in layouts.names():
        return str(source), layouts.text(str(source))
    raise ConfigError(
        str(source),
        "",
        "no such file or built-in layout (built-in: " + ", ".join(layouts.names()) + ")",
    )


def load_config(source: str | Path) -> DriveFile:
    """Reads and validates a drive configuration from a TOML file or a built-in layout.

    Raises ConfigError naming the file, the key, the rule and the value.
    """
    label, text = read_config_text(source)
    return parse_config(text, label)


_TOML_POSITION = re.compile(r"^(?P<msg>.*?)\s*\(at line (?P<line>\d+), column (?P<col>\d+)\)$")


def parse_config(text: str, label: str = "<string>") -> DriveFile:
    """Parses and validates TOML text (label names it in errors)."""
    return validate_config(parse_toml(text, label), label)


def parse_toml(text: str, label: str = "<string>") -> dict[str, Any]:
    """Parses TOML text; raises ConfigError naming the line and column (label names the
    text)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        match = _TOML_POSITION.match(str(exc))
        if match:
            where = f"line {match['line']}, column {match['col']}"
            raise ConfigError(label, where, f"invalid TOML: {match['msg']}") from None
        raise ConfigError(label, "", f"invalid TOML: {exc}") from None
    except RecursionError:
        raise ConfigError(label, "", "invalid TOML: arrays or tables nested too deeply") from None


def validate_config(data: dict[str, Any], label: str = "<dict>") -> DriveFile:
    """Validates an already-parsed configuration mapping."""
    try:
        return DriveFile.model_validate(data)
    except ValidationError as exc:
        raise _first_error(exc, label) from None


def _loc_key(loc: tuple[Any, ...]) -> str:
    text = ""
    for part in loc:
        if isinstance(part, int):
            text += f"[{part}]"
        else:
            text += ("." if text else "") + str(part)
    return text


def _model_at(loc: tuple[Any, ...]) -> type[BaseModel] | None:
    """The pydantic model whose fields live at `loc` (for suggesting key names)."""
    model: Any = DriveFile
    for part in loc:
        if isinstance(part, int):
            continue
        if not (isinstance(model, type) and issubclass(model, BaseModel)):
            return None
        field = model.model_fields.get(str(part))
        if field is None:
            return None
        model = _inner_model(field.annotation)
    return model if isinstance(model, type) and issubclass(model, BaseModel) else None


def _inner_model(annotation: Any) -> Any:
    """Strips Optional[...] and list[...] down to the model inside, if any."""
    for _ in range(4):
        origin = get_origin(annotation)
        if origin in (list, Union) or str(origin) == "<class 'types.UnionType'>":
            args = [a for a in get_args(annotation) if a is not type(None)]
            annotation = args[0] if args else None
        else:
            break
    return annotation


def describe_error(error: dict[str, Any]) -> tuple[str, bool]:
    """A rule a user can act on, from one pydantic error; and whether to show the value."""
    kind = error["type"]
    ctx = error.get("ctx", {})
    rules = {
        "missing": ("is required", False),
        "int_type": ("must be an integer", True),
        "int_parsing": ("must be an integer", True),
        "int_from_float": ("must be an integer", True),
        "float_type": ("must be a number", True),
        "float_parsing": ("must be a number", True),
        "string_type": ("must be a string", True),
        "list_type": ("must be an array", True),
        "model_type": ("must be a table", True),
        "model_attributes_type": ("must be a table", True),
        "dict_type": ("must be a table", True),
        "finite_number": ("must be finite", True),
        "bool_type": ("must be true or false", True),
        "bool_parsing": ("must be true or false", True),
    }
    if kind in rules:
        return rules[kind]
    if kind == "greater_than":
        return f"must be > {show_value(ctx.get('gt'))}", True
    if kind == "greater_than_equal":
        return f"must be >= {show_value(ctx.get('ge'))}", True
    if kind == "less_than":
        return f"must be < {show_value(ctx.get('lt'))}", True
    if kind == "less_than_equal":
        return f"must be <= {show_value(ctx.get('le'))}", True
    if kind in ("too_short", "too_long"):
        if error["loc"] and error["loc"][-1] in ("pulley",):
            return f"needs at least {ctx.get('min_length')} entries", False
        return f"must have exactly {ctx.get('min_length', ctx.get('max_length'))} entries", True
    if kind == "literal_error":
        return f"must be one of {ctx.get('expected')}", True
    msg = error.get("msg", kind)
    return msg[0].lower() + msg[1:], True


def validate_acoustics(table: dict[str, Any], label: str) -> AcousticsConfig:
    """An ``[acoustics]`` table validated on its own (the radiation stage's keyword
    overrides on a run's table); a ConfigError names the key as ``acoustics.KEY``."""
    try:
        return AcousticsConfig.model_validate(table)
    except ValidationError as exc:
        raise _first_error(exc, label, ("acoustics",)) from None


def _first_error(exc: ValidationError, label: str, prefix: tuple[str, ...] = ()) -> ConfigError:
    errors = exc.errors(include_url=False)
    # An unknown key usually is a misspelt one, which also makes its right name "missing":
    # report the unknown key, with its suggestion, first.
    error = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    loc = prefix + tuple(error["loc"])
    if error["type"] == "extra_forbidden":
        model = _model_at(loc[:-1])
        names = list(model.model_fields) if model else []
        close = difflib.get_close_matches(str(loc[-1]), names, n=1, cutoff=0.5)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        if names and not close:
            hint = "; valid keys: " + ", ".join(names)
        return ConfigError(label, _loc_key(loc), "unknown key" + hint)
    if error["type"] == "value_error" and isinstance(error.get("ctx", {}).get("error"), _KeyError):
        inner: _KeyError = error["ctx"]["error"]
        key = _loc_key(loc) + "." + inner.key if loc else inner.key
        if inner.raw:
            return ConfigError(label, key, inner.rule + f" (got {inner.value})", has_value=False)
        return ConfigError(label, key, inner.rule, inner.value, has_value=inner.has_value)
    rule, show = describe_error(error)
    return ConfigError(label, _loc_key(loc), rule, error.get("input"), has_value=show)


# ---------------------------------------------------------------------------------------
# Resolution into the SI model spec


def resolve_spec(
    config: DriveFile, source: str = "", *, layout_report: dict[str, Any] | None = None
) -> dict[str, Any]:
    """Resolves a configuration into the model spec (SI, every field explicit).

    The spec's keys are the C++ core's (``beltcore::spec_from_json``); it checks them again.
    Where the analysis frequencies need the layout stage (:func:`frequencies_need_layout`)
    they come from ``layout_report``, the layout report of :func:`layout_spec`; without
    it the layout stage is run here, and raises ConfigError (naming `source`) if it finds
    the layout infeasible.
    """
    spec = layout_spec(config)
    spec["acoustics"]["analysis_frequencies_hz"] = _analysis_frequencies(
        config, spec, source, layout_report
    )
    return spec


def frequencies_need_layout(config: DriveFile) -> bool:
    """Whether the analysis frequencies need the layout report: span modes are analysed,
    or the driver is a plain pulley (its meshing frequency is the belt's)."""
    driver = next(p for p in config.pulley if p.drive)
    return config.acoustics.span_modes > 0 or driver.teeth is None


def layout_spec(config: DriveFile) -> dict[str, Any]:
    """The model spec of :func:`resolve_spec` without its analysis frequencies (an empty
    list): what the layout stage needs, the frequencies aside."""
    mm = 1e-3
    belt = config.belt
    spec_belt = {
        "teeth": belt.teeth,
        "pitch_m": belt.pitch_mm * mm,
        "width_m": belt.width_mm * mm,
        "tooth_height_m": belt.tooth_height_mm * mm,
        "tooth_width_m": belt.tooth_width_mm * mm,
        "profile": belt.profile,
        "mass_per_length_kg_per_m": belt.mass_per_length_kg_per_m,
        "cord_stiffness_n": belt.cord_stiffness_n,
        "pitch_line_to_back_m": belt.pitch_line_to_back_mm * mm,
        "pitch_line_differential_m": belt.pitch_line_differential_mm * mm,
        "bending_stiffness_n_m_per_rad": belt.bending_stiffness_nmm_per_deg * mm * 180.0 / math.pi,
        "bending_damping_n_m_s_per_rad": belt.bending_damping_nmms_per_deg * mm * 180.0 / math.pi,
        "cord_damping_n_s_per_m": belt.cord_damping_ns_per_m,
        "fulcrum_offset_m": belt.fulcrum_offset_mm * mm,
        "model": belt.model,
        "land_segments": belt.land_segments,
    }
    if belt.measuring_tension_n:  # absent by default: the specs and their hashes of before
        spec_belt["measuring_tension_n"] = belt.measuring_tension_n
    if belt.bending_loss_factor is not None:
        spec_belt["bending_loss_factor"] = belt.bending_loss_factor
    pulleys = [_resolve_pulley(p, config) for p in config.pulley]
    preload_set = "tension_n" in config.preload.model_fields_set or config.preload.adjust
    preload = {
        "tension_n": config.preload.tension_n if preload_set else 0.0,
        "adjust": config.preload.adjust or "",
    }
    # The spec's contact keys from the engine's table: each is its configuration key's value
    # in SI (config_unit: SI per configuration unit, 1e3 for N s/mm, pi / 180 for degrees).
    contact = {
        p["key"]: getattr(config.contact, key) * p["config_unit"]
        for key, p in _CONTACT_PARAMETERS.items()
    }
    sim = config.simulation
    simulation = {
        "settle_revolutions": sim.settle_revolutions,
        "record_revolutions": sim.record_revolutions,
        "sample_rate_hz": sim.sample_rate_hz,
        "relative_tolerance": sim.relative_tolerance,
        "absolute_tolerance_m": sim.absolute_tolerance_mm * mm,
        "velocity_tolerance_m_per_s": sim.velocity_tolerance_mm_per_s * mm,
        "max_order": sim.max_order,
        "max_step_s": sim.max_step_us * 1e-6,
        "jacobian_cj_change": sim.jacobian_cj_change,
        "min_step_growth": sim.min_step_growth,
        "memory_limit_mb": sim.memory_limit_mb,
        "step_limit": sim.step_limit,
        "belt_offset_m": sim.belt_offset_mm * mm,
    }
    spec = {
        "belt": spec_belt,
        "pulley": pulleys,
        "preload": preload,
        "contact": contact,
        "simulation": simulation,
        "acoustics": {
            "probe_spacing_m": config.acoustics.probe_spacing_mm * mm,
            "analysis_frequencies_hz": [],
        },
    }
    return spec


def _analysis_frequencies(
    config: DriveFile, spec: dict[str, Any], source: str, report: dict[str, Any] | None
) -> list[float]:
    """The ``[acoustics]`` selection as a sorted list of distinct frequencies, Hz; the
    layout stage is run on `spec` where they need it and `report` is not given."""
    if not frequencies_need_layout(config):
        report = None
    elif report is None:
        from beltcore.errors import from_core

        try:
            report = json.loads(_core.analyze_layout(json.dumps(spec)))
        except _core.InputError as exc:
            raise from_core(exc, source) from None
    return _frequency_list(config, report, check=False)


def _frequency_list(config: DriveFile, report: dict | None, *, check: bool) -> list[float]:
    """Frequencies of the ``[acoustics]`` selection, Hz. Without the layout report only
    those that need none (a toothed driver's meshing frequency, rotation orders, the list).
    With ``check``, each must fit one whole period in the record and lie below Nyquist."""
    a = config.acoustics
    driver = next(p for p in config.pulley if p.drive)
    rotation_hz = driver.drive.speed_rpm / 60.0
    if driver.teeth is not None:
        meshing_hz = driver.teeth * rotation_hz
    else:
        meshing_hz = report["meshing_frequency_hz"] if report else None
    chosen: list[tuple[float, str]] = []
    if meshing_hz is not None:
        orders = range(1, a.meshing_harmonics + 1)
        chosen += [(n * meshing_hz, "acoustics.meshing_harmonics") for n in orders]
    chosen += [(o * rotation_hz, "acoustics.rotation_orders") for o in a.rotation_orders]
    if a.span_modes > 0 and report:
        for span in report["spans"]:
            modes = span["frequencies_moving_hz"][: a.span_modes]
            chosen += [(f, "acoustics.span_modes") for f in modes]
    chosen += [(f, "acoustics.frequencies_hz") for f in a.frequencies_hz]
    sim = config.simulation
    samples = math.floor(sim.record_revolutions / rotation_hz * sim.sample_rate_hz) + 1
    record_s = samples / sim.sample_rate_hz
    nyquist = 0.5 * sim.sample_rate_hz
    out: list[float] = []
    for f, key in sorted(chosen):
        if check and not f > 0:
            raise _KeyError(key, "must give frequencies above 0 Hz", f)
        if check and f >= nyquist:
            raise _KeyError(
                key,
                f"gives {f:.6g} Hz, at or above the Nyquist frequency {nyquist:.6g} Hz "
                "(raise simulation.sample_rate_hz)",
                has_value=False,
            )
        if check and f * record_s < 1.0:
            raise _KeyError(
                key,
                f"gives {f:.6g} Hz, less than one period in the {record_s:.6g} s record "
                "(raise simulation.record_revolutions)",
                has_value=False,
            )
        if not out or f > out[-1] * (1.0 + 1e-9):
            out.append(f)
    return out


def _resolve_pulley(p: PulleyConfig, config: DriveFile) -> dict[str, Any]:
    mm = 1e-3
    belt = config.belt
    if p.eccentric_pivot_mm is not None:
        mount = "eccentric"
    elif p.slide_direction is not None or config.preload.adjust == p.name:
        mount = "slide"
    else:
        mount = "fixed"
    pivot = p.eccentric_pivot_mm or [0.0, 0.0]
    radius = p.eccentric_radius_mm
    if mount == "eccentric" and radius is None:
        radius = math.hypot(p.center_mm[0] - pivot[0], p.center_mm[1] - pivot[1])
    tip_land = p.tip_land_mm if p.tip_land_mm is not None else belt.pitch_mm - belt.tooth_width_mm
    rpm = math.pi / 30.0
    drive_harmonics = [
        {
            "order": h.order,
            "amplitude_rad_per_s": h.amplitude_rpm * rpm,
            "phase_rad": math.radians(h.phase_deg),
        }
        for h in (p.drive.harmonics if p.drive else [])
    ]
    load_harmonics = [
        {"order": h.order, "amplitude_n_m": h.amplitude_nm, "phase_rad": math.radians(h.phase_deg)}
        for h in (p.load.harmonics if p.load else [])
    ]
    return {
        "name": p.name,
        "teeth": p.teeth or 0,
        "diameter_m": (p.diameter_mm or 0.0) * mm,
        "side": p.resolved_side,
        "center_m": [p.center_mm[0] * mm, p.center_mm[1] * mm],
        "drive_speed_rad_per_s": p.drive.speed_rpm * math.pi / 30.0 if p.drive else None,
        "load_torque_n_m": p.load.torque_nm if p.load else 0.0,
        "drive_harmonics": drive_harmonics,
        "load_harmonics": load_harmonics,
        "inertia_kg_m2": p.inertia_kg_m2 or default_inertia_kg_m2(p, belt),
        "tip_land_m": tip_land * mm if p.toothed else 0.0,
        "mount": mount,
        "slide_direction": list(p.slide_direction or [0.0, 0.0]),
        "slide_travel_m": p.slide_travel_mm * mm,
        "eccentric_pivot_m": [pivot[0] * mm, pivot[1] * mm],
        "eccentric_radius_m": (radius or 0.0) * mm,
    }


STEEL_DENSITY_KG_PER_M3 = 7850.0


def default_inertia_kg_m2(pulley: PulleyConfig, belt: BeltConfig) -> float:
    """Estimate: a solid steel disc of the pulley's outer diameter, belt width + 5 mm wide."""
    if pulley.toothed:
        radius_mm = pulley.teeth * belt.pitch_mm / (2 * math.pi) - belt.pitch_line_differential_mm
    else:
        radius_mm = 0.5 * pulley.diameter_mm
    r, w = radius_mm * 1e-3, (belt.width_mm + 5.0) * 1e-3
    return 0.5 * STEEL_DENSITY_KG_PER_M3 * math.pi * r**4 * w


def iter_fields(model: type[BaseModel] = DriveFile, prefix: str = "") -> Iterator[tuple[str, Any]]:
    """Yields (dotted key, FieldInfo) for every key of the schema, for reference pages."""
    for name, field in model.model_fields.items():
        key = f"{prefix}{name}"
        inner = _inner_model(field.annotation)
        if isinstance(inner, type) and issubclass(inner, BaseModel):
            suffix = "[]" if get_origin(field.annotation) is list else ""
            yield key + suffix, field
            yield from iter_fields(inner, key + suffix + ".")
        else:
            yield key, field
