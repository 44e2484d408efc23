"""Layout stage from Python: run the C++ geometry on a configuration, format its report."""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

from beltcore import _core
from beltcore.config import DriveFile, frequencies_need_layout, layout_spec, resolve_spec
from beltcore.errors import from_core


@dataclass(frozen=True)
class Layout:
    """The layout stage's output: the resolved SI model spec (``resolve_spec``, its
    analysis frequencies filled in) and the layout report (keys carry their units: mm,
    deg, Hz, N)."""

    spec: dict[str, Any]
    report: dict[str, Any]


def _analyze(spec: dict[str, Any], source: str) -> dict[str, Any]:
    try:
        return json.loads(_core.analyze_layout(json.dumps(spec)))
    except _core.InputError as exc:
        raise from_core(exc, source) from None


def layout_stage(config: DriveFile, source: str = "") -> Layout:
    """Runs the layout stage once and resolves the model spec with its report (the
    analysis frequencies may need the report: span modes, a plain driver).

    Raises ConfigError (naming `source`) for an infeasible layout. Also refuses
    (ConfigError) a drive whose run would not fit its resource limits: the C++ spec checks
    the recorded results and the integration steps, and here the sound radiation's
    boundary element matrix is sized (its faces need the layout's spans).
    """
    from beltcore.belt_radiation import check_radiation_size

    if frequencies_need_layout(config):
        report = _analyze(layout_spec(config), source)
        spec = resolve_spec(config, source, layout_report=report)
    else:
        spec = resolve_spec(config, source)
        report = _analyze(spec, source)
    check_radiation_size(spec, config, report, source)
    return Layout(spec, report)


def check_layout(config: DriveFile, source: str = "") -> dict[str, Any]:
    """Runs the layout stage (:func:`layout_stage`); returns its report (keys carry their
    units: mm, deg, Hz, N). Raises ConfigError as layout_stage does."""
    return layout_stage(config, source).report


def format_table(headers: list[str], rows: list[list[str]]) -> list[str]:
    """Plain-text table: first column left-aligned, the others right-aligned."""
    widths = [max([len(h), *(len(r[i]) for r in rows)]) for i, h in enumerate(headers)]

    def line(cells: list[str]) -> str:
        return "  ".join(
            c.rjust(w) if i else c.ljust(w)
            for i, (c, w) in enumerate(zip(cells, widths, strict=True))
        )

    return [line(headers), "  ".join("-" * w for w in widths), *(line(r) for r in rows)]


def _num(value: float | None, digits: int = 1) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _bending_line(report: dict[str, Any]) -> list[str]:
    """The bending stiffness's share of the static tension, where it has one."""
    if not report.get("bending_length_mm"):
        return []
    share = report["preload_tension_n"] - report["string_tension_n"]
    return [
        f"bending: leaving and joining the pulleys, the belt takes "
        f"{report['bending_length_mm'] * 1e3:.0f} um more than a string would "
        f"({share:+.1f} N of the static tension)"
    ]


def format_report(report: dict[str, Any], title: str = "") -> str:
    """The layout report as the readable tables `beltcore check` prints."""
    t = report["tooth"]
    out = []
    if title:
        out += [f"Layout check: {title}", ""]
    out += [
        f"belt: {report['belt_teeth']} teeth, length {report['belt_length_mm']:.2f} mm "
        f"unstretched; path {report['path_length_mm']:.2f} mm "
        f"(strain {report['strain_percent']:.4f} %)",
        f"static tension {report['preload_tension_n']:.1f} N; belt speed "
        f"{report['belt_speed_m_per_s']:.3f} m/s; meshing frequency "
        f"{report['meshing_frequency_hz']:.1f} Hz (driver '{report['driver']}')",
        *_bending_line(report),
        f"bending damping {report['bending_damping_nmms_per_deg']:.3g} N mm s/deg at each hinge: "
        f"a loss factor of {report['bending_loss_factor_at_meshing']:.3g} at the meshing frequency",
        f"tooth element: {t['mass_g']:.3f} g, inertia {t['inertia_kg_mm2'] * 1e3:.4f} g mm^2, "
        f"centroid {t['centroid_above_pitch_line_mm']:.3f} mm above the pitch line, "
        f"density {t['density_kg_per_m3']:.0f} kg/m^3",
    ]
    adj = report.get("preload_adjustment")
    if adj:
        how = (
            f"slide offset {adj['slide_offset_mm']:+.2f} mm"
            if adj["mount"] == "slide"
            else f"eccentric at {adj['eccentric_angle_deg']:.1f} deg"
        )
        out.append(
            f"preload: '{adj['pulley']}' moved {adj['moved_mm']:.2f} mm to "
            f"[{adj['solved_center_mm'][0]:.2f}, {adj['solved_center_mm'][1]:.2f}] mm ({how})"
        )
    out.append("")
    rows = []
    for p in report["pulleys"]:
        rows.append(
            [
                p["name"],
                str(p["teeth"]) if p["teeth"] else "plain",
                p["side"],
                f"{p['center_mm'][0]:.2f}, {p['center_mm'][1]:.2f}",
                _num(p["pitch_diameter_mm"] or None, 2),
                _num(p["path_diameter_mm"], 2),
                _num(p["wrap_deg"], 1),
                _num(p["teeth_in_mesh"], 1),
                _num(p["speed_rpm"], 0),
                _num(p["impact_velocity_mm_per_s"], 0),
                _num(p["hub_load_n"], 0),
            ]
        )
    out += format_table(
        [
            "pulley",
            "teeth",
            "side",
            "center_mm",
            "pitch_d_mm",
            "path_d_mm",
            "wrap_deg",
            "in_mesh",
            "speed_rpm",
            "impact_mm/s",
            "hub_load_n",
        ],
        rows,
    )
    out.append("")
    resonances = {r["span"]: r for r in report["resonances"]}
    rows = []
    for s in report["spans"]:
        label = f"{s['from']}->{s['to']}"
        r = resonances.get(label)
        rows.append(
            [
                label,
                _num(s["length_mm"], 2),
                _num(s["tension_n"], 1),
                _num(s["frequencies_hz"][0], 1),
                _num(s["frequencies_moving_hz"][0], 1),
                str(r["mode"]) if r else "-",
                _num(r["mode_frequency_hz"], 1) if r else "-",
                f"{r['separation_percent']:+.1f}" if r else "-",
            ]
        )
    out += format_table(
        [
            "span",
            "length_mm",
            "tension_n",
            "f1_hz",
            "f1_moving_hz",
            "near_mode",
            "mode_hz",
            "sep_%",
        ],
        rows,
    )
    if report["warnings"]:
        out.append("")
        out += [f"warning: {w}" for w in report["warnings"]]
    return "\n".join(out)
