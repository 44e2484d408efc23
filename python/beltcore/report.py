"""The run report: one self-contained HTML page of a run's results, with every figure
also written as a PNG file. It renders and computes nothing of the model: the stages did.

:func:`write_report` takes a :class:`~beltcore.pipeline.Run` (``pipeline.run``, or
``pipeline.run_of_result`` for a saved result) with its sound power and field plane, and
its :class:`~beltcore.advice.Advice` (``advice.advise``), and writes

- ``report.html``: the figures embedded as base64 PNG (the page opens offline, alone), the
  tables and the design advice;
- ``report_figures/`` beside it (named after the page): each figure as a PNG file.

Figures (matplotlib, Agg backend; SI inside, units on every axis):

1. the layout to scale: pulleys with names and tooth counts, the belt path, each span
   labelled with length, static tension and first natural frequency, the probe lines;
2. contact force between one tooth and each pulley over up to two revolutions of the
   driver, by kind (flank, tip, land, back), as the paper's Fig. 4;
3. transverse velocity at a fixed point (the middle probe) of each free span (Fig. 5);
4. span velocity spectra with the meshing frequency, its harmonics and the span natural
   frequencies marked;
5. the sound power at the analysis frequencies with the linear and A-weighted sums (Fig. 9);
6. the span shapes at the analysis frequency nearest the meshing frequency, coloured by
   velocity amplitude, and the sound pressure level on a field plane above the drive
   (from the sound power's boundary element solution: ``SoundPower.field_plane``)
   (Figs. 10-11);
7. the resonance (Campbell) map: meshing frequency and harmonics against crank speed, each
   span's moving-string natural frequencies from the layout stage at each speed, their
   crossings (solved on the layout stage) and the operating speed.

The design advice (the resonance map, the preloads that move a span mode away from the
meshing frequency and, when re-run, their sound power change) is :mod:`beltcore.advice`'s.
"""

from __future__ import annotations

import base64
import contextlib
import html
import io
import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from beltcore.advice import RESONANCE_BAND, Advice, CampbellMap
from beltcore.belt_radiation import FieldPlane
from beltcore.errors import ConfigError
from beltcore.files import atomic_path, write_text_atomically
from beltcore.pipeline import Run
from beltcore.simulation import CONTACT_KINDS, Result, running_tension_sentence
from beltcore.spectra import span_spectrum

__all__ = [
    "ReportFiles",
    "peak_loads",
    "remove_report",
    "transmission_error",
    "write_report",
]

FIGURE_DPI = 110

Progress = Callable[[str, int, int], None]


# ---------------------------------------------------------------------------------------
# Derived results


def transmission_error(result: Result, layout: dict) -> list[dict[str, Any]]:
    """Per pulley: theta_j - (n_j / n_driver) theta_driver, its mean removed, the speed
    ratio from the layout stage (signed as the recorded speeds). Returns name, ratio,
    p2p_deg, p2p_mm (at the pulley's belt path radius)."""
    angle = result.pulley_angle_rad
    driver = result.pulley_names.index(layout["driver"])
    out = []
    for j, p in enumerate(layout["pulleys"]):
        ratio = abs(p["speed_rpm"]) / abs(layout["pulleys"][driver]["speed_rpm"])
        sign = np.sign(
            result.pulley_speed_rad_per_s[:, j].mean()
            * result.pulley_speed_rad_per_s[:, driver].mean()
        )
        te = angle[:, j] - sign * ratio * angle[:, driver]
        te = te - te.mean()
        p2p = float(te.max() - te.min()) if te.size else 0.0
        out.append(
            {
                "name": p["name"],
                "ratio": float(sign * ratio),
                "p2p_deg": math.degrees(p2p),
                "p2p_mm": p2p * 0.5 * p["path_diameter_mm"],
            }
        )
    return out


def peak_loads(result: Result) -> list[dict[str, Any]]:
    """Per pulley: peak tooth load (N, all contact kinds of one tooth with it), its elastic
    part's peak (N, the springs' force without the dampers'; None in files from before
    it) and the hub force's mean and peak magnitude (N)."""
    force = result.contact_force_peak_n
    pulley = result.contact_peak_pulley
    elastic = result.arrays.get("contact_force_elastic_peak_n")
    out = []
    for j, name in enumerate(result.pulley_names):
        per_tooth = np.where(pulley == j, force, 0.0)
        hub = np.hypot(result.hub_force_n[:, j, 0], result.hub_force_n[:, j, 1])
        out.append(
            {
                "name": name,
                "peak_tooth_load_n": float(per_tooth.max()) if per_tooth.size else 0.0,
                "peak_tooth_load_elastic_n": None
                if elastic is None
                else float(elastic[:, j].max(initial=0.0)),
                "hub_mean_n": float(hub.mean()),
                "hub_peak_n": float(hub.max()),
            }
        )
    return out


# ---------------------------------------------------------------------------------------
# Figures


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update(
        {"font.size": 9, "axes.grid": True, "grid.alpha": 0.3, "svg.hashsalt": "beltcore"}
    )
    return plt


def _arc(center, radius, a0, sweep, n=60):
    t = a0 + np.linspace(0.0, sweep, n)
    return center[0] + radius * np.cos(t), center[1] + radius * np.sin(t)


def figure_layout(result: Result, layout: dict):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.5, 7.0))
    pulleys = {p["name"]: p for p in layout["pulleys"]}
    spans = layout["spans"]
    # Pulleys: outer circle filled, the belt path at the path radius drawn with the spans.
    for p in layout["pulleys"]:
        c = p["center_mm"]
        ax.add_patch(
            plt.Circle(c, 0.5 * p["outer_diameter_mm"], facecolor="0.88", edgecolor="0.4", lw=0.8)
        )
        ax.plot(*c, "+", color="0.3")
        label = f"{p['name']}\n{p['teeth']} teeth" if p["teeth"] else f"{p['name']}\nplain"
        ax.annotate(
            label,
            c,
            ha="center",
            va="center",
            fontsize=8,
            xytext=(0, -14),
            textcoords="offset points",
        )
    # Belt path: spans, and at each pulley the arc from the arriving span to the leaving one.
    centre = np.mean([p["center_mm"] for p in layout["pulleys"]], axis=0)
    for i, s in enumerate(spans):
        a, b = np.array(s["start_mm"]), np.array(s["end_mm"])
        ax.plot([a[0], b[0]], [a[1], b[1]], color="C0", lw=1.6)
        nxt = spans[(i + 1) % len(spans)]
        p = pulleys[s["to"]]
        c = np.array(p["center_mm"])
        e, st = b - c, np.array(nxt["start_mm"]) - c
        d = b - a
        ccw = (e[0] * d[1] - e[1] * d[0]) > 0
        a_e, a_s = math.atan2(e[1], e[0]), math.atan2(st[1], st[0])
        sweep = (a_s - a_e) % (2 * math.pi) if ccw else -((a_e - a_s) % (2 * math.pi))
        ax.plot(*_arc(c, 0.5 * p["path_diameter_mm"], a_e, sweep), color="C0", lw=1.6)
        # The label beside the span's middle, on the side away from the drive's centre.
        mid = 0.5 * (a + b)
        normal = np.array([-d[1], d[0]]) / max(float(np.hypot(*d)), 1e-9)
        if normal @ (mid - centre) < 0:
            normal = -normal
        f1 = s["frequencies_hz"][0]
        ax.annotate(
            f"{s['length_mm']:.0f} mm\n{s['tension_n']:.0f} N\nf1 {f1:.0f} Hz",
            mid,
            xytext=tuple(28.0 * normal),
            textcoords="offset points",
            fontsize=7,
            color="C0",
            ha="center",
            va="center",
            bbox={"boxstyle": "round", "fc": "white", "ec": "C0", "alpha": 0.85},
            arrowprops={"arrowstyle": "-", "color": "C0", "lw": 0.6},
        )
    # Probe lines (the recorded probes) and the fixed point of figure 3 (middle probe).
    for span in result.spans:
        pts = span.point_m * 1e3
        ax.plot(pts[:, 0], pts[:, 1], ".", color="C3", ms=1.5)
        m = pts[len(pts) // 2]
        ax.plot(m[0], m[1], "o", color="C3", ms=4, mfc="none")
    ax.plot([], [], ".", color="C3", label="probes (o: point of fig. 3)")
    ax.plot([], [], color="C0", label="belt pitch line")
    ax.legend(loc="best", fontsize=7)
    ax.set_aspect("equal")
    ax.margins(0.15)  # room for the span labels beside the belt
    ax.autoscale_view()
    ax.set_xlabel("x, mm")
    ax.set_ylabel("y, mm")
    ax.set_title(
        f"Layout: {layout['belt_teeth']}-tooth belt, {layout['belt_length_mm']:.1f} mm; "
        f"preload {layout['preload_tension_n']:.0f} N"
    )
    return fig


def _window(result: Result, layout: dict) -> np.ndarray:
    """Sample indices of up to two revolutions of the driver from the recording's start."""
    t = result.time_s
    driver = next(p for p in layout["pulleys"] if p["name"] == layout["driver"])
    period = 60.0 / abs(driver["speed_rpm"]) if driver["speed_rpm"] else np.inf
    return np.nonzero(t - t[0] <= 2.0 * period + 1e-12)[0]


def figure_contact(result: Result, layout: dict):
    plt = _plt()
    names = result.pulley_names
    window = _window(result, layout)
    t_ms = (result.time_s[window] - result.time_s[0]) * 1e3
    force = result.contact_force_n[window]
    pulley = result.contact_pulley[window]
    fig, axes = plt.subplots(
        len(names), 1, figsize=(7.5, 1.9 * len(names)), sharex=True, squeeze=False
    )
    for j, name in enumerate(names):
        ax = axes[j, 0]
        on = (pulley == j).any(axis=2)  # (samples, teeth)
        tooth = int(np.argmax(on.sum(axis=0)))
        if not on[:, tooth].any():
            ax.text(
                0.5, 0.5, "no tooth touches it in the window", transform=ax.transAxes, ha="center"
            )
        else:
            for k, kind in enumerate(CONTACT_KINDS):
                f = np.where(pulley[:, tooth, k] == j, force[:, tooth, k], 0.0)
                if f.any():
                    ax.plot(t_ms, f, lw=0.9, label=kind, color=f"C{k}")
            ax.legend(fontsize=7, loc="upper right")
        ax.set_ylabel("force, N")
        ax.set_title(f"tooth {tooth} on {name}", fontsize=8)
    axes[-1, 0].set_xlabel("time from the start of the recording, ms")
    fig.suptitle("Contact force between one tooth and each pulley (up to 2 driver revolutions)")
    fig.tight_layout()
    return fig


def figure_span_velocity(result: Result, layout: dict):
    plt = _plt()
    window = _window(result, layout)
    t_ms = (result.time_s[window] - result.time_s[0]) * 1e3
    n = len(result.spans)
    fig, axes = plt.subplots(n, 1, figsize=(7.5, 1.7 * n + 0.6), sharex=True, squeeze=False)
    for i, span in enumerate(result.spans):
        mid = span.velocity_m_per_s.shape[1] // 2
        ax = axes[i, 0]
        ax.plot(t_ms, span.velocity_m_per_s[window, mid] * 1e3, lw=0.8)
        ax.set_ylabel("velocity, mm/s")
        ax.set_title(
            f"{span.name}: fixed point {span.position_m[mid] * 1e3:.0f} mm from the start",
            fontsize=8,
        )
    axes[-1, 0].set_xlabel("time from the start of the recording, ms")
    fig.suptitle("Transverse vibration velocity at a fixed point of each free span")
    fig.tight_layout()
    return fig


def figure_spectra(result: Result, layout: dict, orders: int):
    plt = _plt()
    dt = float(result.time_s[1] - result.time_s[0])
    mesh = layout["meshing_frequency_hz"]
    f_max = min(0.5 / dt, max(orders + 0.5, 1.5) * mesh) if mesh > 0 else 0.5 / dt
    n = len(result.spans)
    fig, axes = plt.subplots(n, 1, figsize=(7.5, 1.8 * n + 0.6), sharex=True, squeeze=False)
    spans = {f"{s['from']}->{s['to']}": s for s in layout["spans"]}
    for i, span in enumerate(result.spans):
        ax = axes[i, 0]
        f, _, rms = span_spectrum(span.velocity_m_per_s, 1.0 / dt)
        keep = f <= f_max
        ax.semilogy(f[keep], np.maximum(rms[keep] * 1e3, 1e-9), lw=0.8, color="C0")
        for k in range(1, orders + 1):
            if k * mesh <= f_max:
                ax.axvline(
                    k * mesh, color="C3", lw=1.0, ls="--", label="meshing x k" if k == 1 else None
                )
        for m, fm in enumerate(spans[span.name]["frequencies_moving_hz"]):
            if 0 < fm <= f_max:
                ax.axvline(fm, color="C2", lw=0.8, ls=":", label="span modes" if m == 0 else None)
        ax.set_ylabel("rms amplitude, mm/s")
        ax.set_title(f"{span.name}", fontsize=8)
        ax.legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("frequency, Hz")
    fig.suptitle(
        "Span velocity spectra (rms over the probes, "
        f"{1.0 / (result.time_s[-1] - result.time_s[0] + dt):.1f} Hz resolution)"
    )
    fig.tight_layout()
    return fig


def figure_sound_power(sound):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(9.0, 3.8))
    f = sound.frequencies_hz
    x = np.arange(len(f))
    total = np.where(np.isfinite(sound.total_power_db), sound.total_power_db, np.nan)
    weighted = total + sound.a_weighting_db
    width = 0.35
    ax.bar(x - width / 2, total, width, label=f"total, linear (L = {sound.total_linear_db:.1f} dB)")
    ax.bar(
        x + width / 2,
        weighted,
        width,
        label=f"total, A-weighted (A = {sound.total_a_weighted_db:.1f} dB(A))",
    )
    spans = len(sound.span_names)
    for i, name in enumerate(sound.span_names):
        # Each span's share, spread across the linear bar so the markers do not overlap.
        offset = -width / 2 + width * (i + 0.5 - spans / 2) / max(spans, 1) * 0.8
        ax.plot(x + offset, sound.span_power_db[:, i], "o", ms=5, label=f"span {name}")
    ax.set_xticks(x, [f"{v:.1f}" for v in f], rotation=45 if len(f) > 6 else 0)
    ax.set_xlim(-0.6, len(f) - 0.4)
    ax.set_xlabel("analysis frequency, Hz")
    ax.set_ylabel("sound power, dB re 1e-12 W")
    finite = np.concatenate([total[np.isfinite(total)], weighted[np.isfinite(weighted)]])
    if finite.size:
        ax.set_ylim(min(0.0, finite.min() - 10.0), finite.max() + 10.0)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_title("Sound power at the analysis frequencies (paper Fig. 9)")
    fig.tight_layout()
    return fig


def figure_shape_and_field(result: Result, plane: FieldPlane):
    plt = _plt()
    index = plane.frequency_index
    from matplotlib.collections import LineCollection

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11.0, 5.0))
    f = float(result.analysis_frequencies_hz[index])
    amplitude = [np.abs(s.displacement_amplitude_m[index]) for s in result.spans]
    peak = max(float(a.max()) for a in amplitude) if amplitude else 0.0
    extent = max(
        float(np.ptp(np.concatenate([s.point_m for s in result.spans]), axis=0).max()), 1e-3
    )
    scale = 0.04 * extent / peak if peak > 0 else 0.0
    speed = (
        np.concatenate([np.abs(s.velocity_amplitude_m_per_s[index]) for s in result.spans]) * 1e3
    )
    norm = plt.Normalize(0.0, max(float(speed.max()), 1e-12))
    for s in result.spans:
        shape = s.point_m + scale * np.outer(s.displacement_amplitude_m[index].real, s.normal)
        pts = shape * 1e3
        segs = np.stack([pts[:-1], pts[1:]], axis=1)
        v = np.abs(s.velocity_amplitude_m_per_s[index]) * 1e3
        lc = LineCollection(segs, cmap="viridis", norm=norm, lw=2.5)
        lc.set_array(0.5 * (v[:-1] + v[1:]))
        a1.add_collection(lc)
        a1.plot(*(s.point_m.T * 1e3), color="0.6", lw=0.6)
        a2.plot(*(s.point_m.T * 1e3), color="k", lw=1.2)
    a1.set_aspect("equal")
    a1.autoscale_view()
    fig.colorbar(a1.collections[0], ax=a1, label="velocity amplitude, mm/s", shrink=0.8)
    a1.set_xlabel("x, mm")
    a1.set_ylabel("y, mm")
    a1.set_title(f"Span shapes at {f:.1f} Hz (Re X, x{scale:.3g})", fontsize=9)
    mesh = a2.pcolormesh(
        plane.x_m * 1e3, plane.y_m * 1e3, plane.spl_db, shading="auto", cmap="magma"
    )
    fig.colorbar(mesh, ax=a2, label="sound pressure level, dB re 20 uPa", shrink=0.8)
    a2.set_aspect("equal")
    a2.set_xlabel("x, mm")
    a2.set_ylabel("y, mm")
    a2.set_title(f"SPL at {f:.1f} Hz, plane z = {plane.height_m * 1e3:.0f} mm", fontsize=9)
    fig.tight_layout()
    return fig


def figure_campbell(cmap: CampbellMap):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.5, 5.0))
    for k in cmap.orders:
        ax.plot(
            cmap.speeds_rpm,
            k * cmap.meshing_hz,
            color="k",
            lw=1.4 if k == 1 else 0.9,
            ls="-" if k == 1 else "--",
            label="meshing" if k == 1 else f"meshing x {k}",
        )
    # Up to the highest meshing order or the highest span mode computed, whichever is lower.
    top = 1.1 * min(
        max(cmap.orders) * float(np.nanmax(cmap.meshing_hz)), float(np.nanmax(cmap.modes_hz))
    )
    for s, name in enumerate(cmap.span_names):
        for m in range(cmap.modes_hz.shape[1]):
            y = cmap.modes_hz[s, m]
            if np.nanmin(y) > top:
                continue
            ax.plot(
                cmap.speeds_rpm, y, color=f"C{s}", lw=0.7, label=f"span {name}" if m == 0 else None
            )
    for c in cmap.crossings:
        ax.plot(c.speed_rpm, c.frequency_hz, "o", color="C3", ms=3.5)
        if abs(c.speed_rpm - cmap.operating_rpm) <= 0.1 * cmap.operating_rpm:
            ax.annotate(
                f"{c.speed_rpm:.0f}",
                (c.speed_rpm, c.frequency_hz),
                fontsize=7,
                xytext=(3, 3),
                textcoords="offset points",
            )
    ax.axvline(
        cmap.operating_rpm, color="C3", lw=1.0, label=f"operating {cmap.operating_rpm:.0f} r/min"
    )
    ax.set_ylim(0.0, top)
    ax.set_xlim(cmap.speeds_rpm[0], cmap.speeds_rpm[-1])
    ax.set_xlabel("driver (crank) speed, r/min")
    ax.set_ylabel("frequency, Hz")
    ax.set_title("Resonance map: meshing orders and moving-string span modes (o: crossings)")
    ax.legend(fontsize=7, loc="upper left", ncol=2)
    fig.tight_layout()
    return fig


def _png(fig) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=FIGURE_DPI, metadata={"Software": None})
    _plt().close(fig)
    return buffer.getvalue()


# ---------------------------------------------------------------------------------------
# The page


def _table(headers: list[str], rows: list[list[Any]]) -> str:
    def cell(v: Any) -> str:
        if v is None:
            return "-"
        if isinstance(v, float):
            return (
                "-" if not math.isfinite(v) else f"{v:.4g}" if abs(v) < 1e-2 and v else f"{v:.2f}"
            )
        return html.escape(str(v))

    head = "".join(f"<th>{html.escape(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{cell(v)}</td>" for v in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


@dataclass
class ReportFiles:
    """What write_report wrote: html (path), figures (PNG paths, in figure order)."""

    html: Path
    figures: list[Path] = field(default_factory=list)
    advice: list[dict] = field(default_factory=list)
    campbell: CampbellMap | None = None


FIGURES = (
    ("layout", "Layout to scale"),
    ("contact-force", "Tooth contact force (paper Fig. 4)"),
    ("span-velocity", "Span vibration at a fixed point (paper Fig. 5)"),
    ("span-spectra", "Span velocity spectra"),
    ("sound-power", "Sound power spectrum (paper Fig. 9)"),
    ("shape-and-field", "Span shapes and sound pressure field (paper Figs. 10-11)"),
    ("campbell", "Resonance (Campbell) map"),
)

# Near the top of every report page (remove_report tells a report by it).
PAGE_TITLE = "<title>beltcore report</title>"
STYLE = """
body{font-family:sans-serif;max-width:1150px;margin:auto;padding:1em;color:#222}
table{border-collapse:collapse;margin:0.5em 0 1.2em}td,th{border:1px solid #bbb;padding:2px 6px;
font-size:13px;text-align:right}th{background:#eee}td:first-child{text-align:left}
img{max-width:100%;border:1px solid #ddd}pre{background:#f6f6f6;padding:0.6em;overflow:auto;
font-size:12px}figure{margin:1em 0}figcaption{font-weight:bold}
"""


def write_report(
    run: Run, path: str | Path, advice: Advice, *, progress: Progress | None = None
) -> ReportFiles:
    """Writes the HTML report of a run and its advice to ``path`` and its figures as PNG
    files to the folder ``<stem>_figures`` beside it (both atomically). The run needs its
    sound power with the field plane (``pipeline.run(config, field_plane=True)``, or
    ``pipeline.run_of_result``). ``progress(stage, done, total)`` is called before each
    of its two stages, figures and page. Raises ConfigError if the run has no field
    plane."""
    path = Path(path)
    sound = run.sound
    if sound is None or sound.field_plane is None:
        raise ConfigError(
            run.source,
            "report",
            "needs the run's sound power and field plane (pipeline.run(..., field_plane=True))",
        )
    result, layout = run.result, run.layout
    if progress is not None:
        progress("figures", 0, 2)
    figures = [
        figure_layout(result, layout),
        figure_contact(result, layout),
        figure_span_velocity(result, layout),
        figure_spectra(result, layout, advice.orders),
        figure_sound_power(sound),
        figure_shape_and_field(result, sound.field_plane),
        figure_campbell(advice.campbell),
    ]
    pngs = [_png(f) for f in figures]
    if progress is not None:
        progress("page", 1, 2)
    folder = path.parent / f"{path.stem}_figures"
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for i, ((key, _), data) in enumerate(zip(FIGURES, pngs, strict=True)):
        target = folder / f"fig{i + 1}-{key}.png"
        with atomic_path(target) as tmp:
            tmp.write_bytes(data)
        written.append(target)
    write_text_atomically(path, _page(run, advice, pngs))
    return ReportFiles(html=path, figures=written, advice=advice.preloads, campbell=advice.campbell)


def remove_report(path: str | Path) -> bool:
    """Removes the report ``path`` and its figures (``<stem>_figures/fig*.png`` of
    :func:`write_report`, and the folder if that leaves it empty), as when the results it
    shows are replaced: a page that is not a beltcore report is left alone. Returns
    whether the page was removed."""
    path = Path(path)
    folder = path.parent / f"{path.stem}_figures"
    for i, (key, _) in enumerate(FIGURES):
        (folder / f"fig{i + 1}-{key}.png").unlink(missing_ok=True)
    with contextlib.suppress(OSError):  # not there, or holding other files
        folder.rmdir()
    try:
        with path.open("rb") as f:
            head = f.read(200)
    except OSError:  # no page
        return False
    if PAGE_TITLE.encode() not in head:
        return False
    path.unlink()
    return True


def _advice_html(advice: list[dict], rerun_note: str) -> str:
    if not advice:
        return (
            f"<p>No span mode lies within {RESONANCE_BAND * 100:.0f} % of the meshing "
            "frequency or its harmonics drawn: no preload change is advised.</p>"
        )
    rows = []
    for a in advice:
        for o in a["options"]:
            head = [
                a["span"],
                a["mode"],
                a["order"],
                a["forcing_hz"],
                a["mode_hz"],
                a["separation_pct"],
                o["direction"],
            ]
            if "reason" in o:
                rows.append([*head, None, None, None, None, None, None, o["reason"]])
                continue
            setting = (
                f"{o['adjuster']}: {o['setting_before']:.2f} -> "
                f"{o['setting_after']:.2f} {o['setting_unit']}"
                if o["setting_before"] is not None
                else "-"
            )
            note = "; ".join(o["conflicts"]) if o["conflicts"] else "no other mode within 15 %"
            if "note" in a:
                note += f" ({a['note']})"
            rows.append(
                [
                    *head,
                    o["preload_n"],
                    o["change_n"],
                    o["mode_hz"],
                    setting,
                    o.get("delta_db"),
                    o.get("delta_forcing_db"),
                    note,
                ]
            )
    return (
        "<p>Each span mode within 10 % of k x the meshing frequency, and the preload that "
        "moves it to 15 % separation (bisection on preload.tension_n through the layout "
        f"stage). {html.escape(rerun_note)}</p>"
        + _table(
            [
                "span",
                "mode",
                "order k",
                "forcing_hz",
                "mode_hz",
                "separation_%",
                "move",
                "preload_n",
                "change_n",
                "new_mode_hz",
                "adjuster setting",
                "sound_power_change_db",
                "change_at_forcing_db",
                "other modes within 15 %",
            ],
            rows,
        )
    )


def _page(run: Run, advice: Advice, pngs: list[bytes]) -> str:
    result, config, layout, summary, sound = (
        run.result,
        run.config,
        run.layout,
        run.summary,
        run.sound,
    )
    cmap, plane = advice.campbell, sound.field_plane
    te = {t["name"]: t for t in transmission_error(result, layout)}
    loads = {p["name"]: p for p in peak_loads(result)}
    driver_rpm = next(p for p in layout["pulleys"] if p["name"] == layout["driver"])["speed_rpm"]
    recorded_s = float(result.time_s[-1] - result.time_s[0])
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        f"{PAGE_TITLE}<style>{STYLE}</style></head><body>",
        "<h1>beltcore run report</h1>",
        f"<p>{layout['belt_teeth']}-tooth belt over "
        + html.escape(", ".join(p["name"] for p in layout["pulleys"]))
        + f"; driver {html.escape(layout['driver'])} at "
        f"{driver_rpm:.0f} r/min, "
        f"meshing frequency {layout['meshing_frequency_hz']:.1f} Hz, static tension "
        f"{layout['preload_tension_n']:.1f} N; recorded {recorded_s:.4f} s "
        f"after {result.settle_s:.4f} s settling.</p>",
    ]
    for i, ((key, title), data) in enumerate(zip(FIGURES, pngs, strict=True)):
        b64 = base64.b64encode(data).decode("ascii")
        parts.append(
            f"<figure id='fig-{key}'><figcaption>Figure {i + 1}. {html.escape(title)}</figcaption>"
            f"<img alt='{html.escape(title)}' src='data:image/png;base64,{b64}'></figure>"
        )
        if key == "campbell" and cmap.crossings:
            near = [
                c
                for c in cmap.crossings
                if abs(c.speed_rpm - cmap.operating_rpm) <= 0.25 * cmap.operating_rpm
            ]
            parts.append("<p>Crossings within 25 % of the operating speed:</p>")
            parts.append(
                _table(
                    ["span", "mode", "meshing order", "speed_rpm", "frequency_hz"],
                    [[c.span, c.mode, c.order, c.speed_rpm, c.frequency_hz] for c in near],
                )
            )
    parts.append("<h2>Geometry</h2>")
    parts.append(
        _table(
            [
                "pulley",
                "teeth",
                "side",
                "center_x_mm",
                "center_y_mm",
                "pitch_d_mm",
                "path_d_mm",
                "wrap_deg",
                "teeth_in_mesh",
                "speed_rpm",
            ],
            [
                [
                    p["name"],
                    p["teeth"] or "plain",
                    p["side"],
                    p["center_mm"][0],
                    p["center_mm"][1],
                    p["pitch_diameter_mm"] or None,
                    p["path_diameter_mm"],
                    p["wrap_deg"],
                    p["teeth_in_mesh"],
                    p["speed_rpm"],
                ]
                for p in layout["pulleys"]
            ],
        )
    )
    parts.append(
        f"<p>belt length {layout['belt_length_mm']:.2f} mm, path {layout['path_length_mm']:.2f} mm "
        f"(strain {layout['strain_percent']:.4f} %), belt speed "
        f"{layout['belt_speed_m_per_s']:.3f} m/s</p>"
    )
    parts.append("<h2>Span tensions</h2>")
    static = {f"{s['from']}->{s['to']}": s for s in layout["spans"]}
    parts.append(
        _table(
            [
                "span",
                "length_mm",
                "static_tension_n",
                "tension_mean_n",
                "tension_p2p_n",
                "f1_hz",
                "f1_moving_hz",
            ],
            [
                [
                    f"{s['from']}->{s['to']}",
                    static[f"{s['from']}->{s['to']}"]["length_mm"],
                    static[f"{s['from']}->{s['to']}"]["tension_n"],
                    s["tension_mean_n"],
                    s["tension_p2p_n"],
                    static[f"{s['from']}->{s['to']}"]["frequencies_hz"][0],
                    static[f"{s['from']}->{s['to']}"]["frequencies_moving_hz"][0],
                ]
                for s in summary["spans"]
            ],
        )
    )
    sentence = running_tension_sentence(summary)
    if sentence:
        parts.append(f"<p>{html.escape(sentence)}</p>")
    parts.append("<h2>Pulleys: speed, transmission error, loads</h2>")
    parts.append(
        _table(
            [
                "pulley",
                "mean_speed_rpm",
                "speed_fluctuation_%",
                "speed_ratio",
                "transmission_error_p2p_deg",
                "transmission_error_p2p_mm",
                "torque_mean_nm",
                "peak_tooth_load_n",
                "peak_tooth_load_elastic_n",
                "hub_mean_n",
                "hub_peak_n",
            ],
            [
                [
                    p["name"],
                    p["mean_speed_rpm"],
                    p["speed_fluctuation_pct"],
                    te[p["name"]]["ratio"],
                    te[p["name"]]["p2p_deg"],
                    te[p["name"]]["p2p_mm"],
                    p["torque_mean_nm"],
                    loads[p["name"]]["peak_tooth_load_n"],
                    loads[p["name"]]["peak_tooth_load_elastic_n"],
                    loads[p["name"]]["hub_mean_n"],
                    loads[p["name"]]["hub_peak_n"],
                ]
                for p in summary["pulleys"]
            ],
        )
    )
    parts.append("<h2>Engagement impacts</h2>")
    parts.append(
        "<p>A tooth striking a pulley after being clear of it (an engagement, or the return "
        "after a rebound), per tooth passage, and the speed at which it closes on the "
        "pulley: the polygonal action's impact, a source of noise beside the spans' "
        "vibration. The paper's eq. 1 estimates that speed for a toothed pulley from its "
        "kinematics alone.</p>"
    )
    parts.append(
        _table(
            [
                "pulley",
                "impacts_per_tooth_passage",
                "impact_speed_median_mm_per_s",
                "impact_speed_max_mm_per_s",
                "impact_speed_eq1_mm_per_s",
            ],
            [
                [
                    p["name"],
                    p["impacts_per_tooth_passage"],
                    p["impact_speed_median_mm_per_s"],
                    p["impact_speed_max_mm_per_s"],
                    p["impact_speed_eq1_mm_per_s"],
                ]
                for p in summary["pulleys"]
            ],
        )
    )
    parts.append("<h2>Sound power</h2>")
    a = sound.summary()
    weights = 10.0 ** (sound.a_weighting_db / 10.0)
    from beltcore.belt_radiation import level_db

    rows = []
    for i, name in enumerate(sound.span_names):
        w = sound.span_power_w[:, i]
        rows.append(
            [
                name,
                *(a["spans"][i]["sound_power_db"]),
                float(level_db(w.sum())),
                float(level_db((w * weights).sum())),
            ]
        )
    rows.append(
        ["total", *a["total_sound_power_db"], a["total_linear_db"], a["total_a_weighted_db"]]
    )
    parts.append(
        _table(
            ["span", *(f"{f:.1f}_hz_db" for f in sound.frequencies_hz), "sum_db", "sum_db(A)"],
            rows,
        )
    )
    where = (
        f"rigid plane {a['plane_gap_mm']:g} mm below the belt" if a["rigid_plane"] else "free field"
    )
    parts.append(
        f"<p>dB re 1e-12 W; {where}; {a['faces']} boundary elements, element size "
        f"{a['element_size_mm']:.2f} mm. A span's share can be "
        "negative where its sound cancels the others' (shown as -). Field plane of figure 6: "
        f"peak {float(np.max(plane.spl_db)):.1f} dB re 20 uPa at {plane.frequency_hz:.1f} Hz.</p>"
    )
    parts.append("<h2>Design advice</h2>")
    parts.append(_advice_html(advice.preloads, advice.rerun_note))
    parts.append("<h2>Solver statistics</h2>")
    parts.append(_table(["statistic", "value"], [[k, v] for k, v in summary["solver"].items()]))
    parts.append("<h2>Input configuration</h2>")
    if result.config_toml:
        parts.append(f"<pre>{html.escape(result.config_toml)}</pre>")
    else:
        parts.append(
            "<p>The result carries no configuration text (it was run from a DriveFile); "
            "the validated configuration:</p>"
            f"<pre>{html.escape(config.model_dump_json(indent=2))}</pre>"
        )
    parts.append("<details><summary>Resolved model spec (SI, JSON)</summary>")
    parts.append(f"<pre>{html.escape(json.dumps(result.spec, indent=2))}</pre></details>")
    parts.append("</body></html>\n")
    return "\n".join(parts)
