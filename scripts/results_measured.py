"""Regenerates docs/results-measured.md: the results file's size with the project's filters,
the peak tooth load kept between the samples against the samples alone, the elastic peak
per pulley, and the engagement impacts per pulley on the built-in layouts.

    .venv/bin/python scripts/results_measured.py [--work DIR] [--reuse]   # 1-3 minutes on 2 cores

docs/results.md describes the quantities (the datasets and the run summary's keys). With
--work each section's rows are kept in DIR as JSON; --reuse takes them from there (delete a
section's file to measure it again).
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import h5py
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "python"))

from doc_tables import cached_rows, measured_page, table, write_page  # noqa: E402
from drives import SMALL  # noqa: E402

import beltcore  # noqa: E402
from beltcore.pipeline import run  # noqa: E402

OUT = REPO / "docs" / "results-measured.md"
LAYOUTS = ("paper-layout-1", "paper-layout-2", "paper-layout-3")
RATES_KHZ = (20, 40, 80, 160)
# Every tolerance ten times tighter than the defaults (docs/solver-options.md's reference).
TIGHT = {
    "simulation.relative_tolerance": 1e-6,
    "simulation.absolute_tolerance_mm": 1e-6,
    "simulation.velocity_tolerance_mm_per_s": 0.1,
}


def drive(name: str, keys: dict[str, float]):
    """Built-in layout `name` at 350 N with its driven pulley at 2000 r/min and the dotted
    `keys` (section.key) set."""
    data = beltcore.load_config(name).model_dump(exclude_none=True)
    data["preload"]["tension_n"] = 350.0
    next(p for p in data["pulley"] if "drive" in p)["drive"]["speed_rpm"] = 2000.0
    for key, value in keys.items():
        section, item = key.split(".")
        data.setdefault(section, {})[item] = value
    return beltcore.config.validate_config(data)


def revolutions(settle: float, record: float) -> dict[str, float]:
    return {"simulation.settle_revolutions": settle, "simulation.record_revolutions": record}


# --- the results file's size


def reencoded_bytes(source: Path, target: Path, filters: dict) -> int:
    """The size of `source` with every dataset written again in its own chunks with
    `filters` (h5py keywords), attributes copied."""

    def copy(src: h5py.Group, dst: h5py.Group) -> None:
        dst.attrs.update(src.attrs)
        for name, item in src.items():
            if isinstance(item, h5py.Group):
                copy(item, dst.create_group(name))
            else:
                chunks = item.chunks if filters else None
                dst.create_dataset(name, data=item[()], chunks=chunks, **filters)
                dst[name].attrs.update(item.attrs)

    with h5py.File(source, "r") as src, h5py.File(target, "w") as dst:
        copy(src, dst)
    return target.stat().st_size


def write_seconds(source: Path, target: Path, filters: dict | None) -> float:
    """The wall time of writing `source`'s datasets (read into memory first) again in their
    own chunks, with `filters` for every dataset, or None: each as `source` stores it."""
    data: dict[str, tuple[np.ndarray, dict]] = {}
    with h5py.File(source, "r") as src:

        def take(name: str, item) -> None:
            if isinstance(item, h5py.Dataset):
                own = {"compression": item.compression, "compression_opts": item.compression_opts}
                own["shuffle"] = item.shuffle
                data[name] = (item[()], own if item.compression else {})

        src.visititems(take)
    begin = time.perf_counter()
    with h5py.File(target, "w") as dst:
        for name, (array, own) in data.items():
            chunks = True if array.size else None
            dst.create_dataset(
                name, data=array, chunks=chunks, **(own if filters is None else filters)
            )
    return time.perf_counter() - begin


def size_rows() -> list[list[str]]:
    """paper-layout-3 from rest, 50 ms recorded, written by `beltcore run`'s writer and by
    beltcore-sim; each file re-encoded with every dataset shuffled and deflated at level
    1, with deflate 4 alone and with no filter; and the time of writing the datasets as the
    file stores them against every dataset shuffled and deflated (median of 3)."""
    config = drive("paper-layout-3", revolutions(0.0, 0.05 * 2000.0 / 60.0))
    sim = shutil.which("beltcore-sim", path=str(Path(sys.executable).parent))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        files = {"`beltcore run` (Python, h5py's chunks)": folder / "run.h5"}
        result = beltcore.simulate(config)
        result.save(files["`beltcore run` (Python, h5py's chunks)"])
        if sim is not None:
            spec = folder / "spec.json"
            spec.write_text(json.dumps(beltcore.resolve_spec(config, "<config>")), "utf-8")
            files["`beltcore-sim` (C++, chunks of whole samples, at most 1 MiB)"] = (
                folder / "sim.h5"
            )
            subprocess.run([sim, str(spec), "-o", str(folder / "sim.h5")], check=True)
        raw = sum(array.nbytes for array in result.arrays.values())
        raw += sum(a.nbytes for s in result.spans for a in s.arrays.values())
        every = {"compression": "gzip", "compression_opts": 1, "shuffle": True}
        for writer, path in files.items():
            deflated = reencoded_bytes(path, folder / "d1.h5", every)
            deflate4 = reencoded_bytes(
                path, folder / "d4.h5", {"compression": "gzip", "compression_opts": 4}
            )
            plain = reencoded_bytes(path, folder / "plain.h5", {})
            size = path.stat().st_size
            times = [
                [write_seconds(path, folder / "t.h5", f) for f in (None, every)] for _ in range(3)
            ]
            own_s, every_s = np.median(np.array(times), axis=0)
            rows.append(
                [
                    writer,
                    f"{size / 1e6:.2f}",
                    f"{deflated / 1e6:.2f}",
                    f"{deflate4 / 1e6:.2f}",
                    f"{plain / 1e6:.2f}",
                    f"{own_s:.2f}",
                    f"{every_s:.2f}",
                ]
            )
        rows.append(["(the arrays in memory)", "", "", "", f"{raw / 1e6:.2f}", "", ""])
    return rows


# --- the peak tooth load against the samples


def peak_rows() -> list[list[str]]:
    """paper-layout-3, half a revolution settled, one recorded, at each sampling rate,
    with the default contact damping ramp and without it (the paper's spring-damper)."""
    rows = []
    for ramp in (None, 0.0):
        for khz in RATES_KHZ:
            keys = revolutions(0.5, 1.0) | {"simulation.sample_rate_hz": khz * 1e3}
            if ramp is not None:
                keys["contact.damping_ramp_mm"] = ramp
            done = run(drive("paper-layout-3", keys), sound=False)
            total = done.result.contact_force_n.sum(axis=2)
            touching = total[total > 0.0]
            p2p = max(s["tension_p2p_n"] for s in done.summary["spans"])
            rows.append(
                [
                    "0.01 (default)" if ramp is None else f"{ramp:g}",
                    f"{khz}",
                    f"{done.summary['peak_tooth_load_n']:,.0f}",
                    f"{total.max():,.0f}",
                    f"{np.percentile(touching, 99.9):,.1f}",
                    f"{done.summary['peak_tooth_load_elastic_n']:,.0f}",
                    f"{p2p:,.1f}",
                    f"{done.summary['solver']['steps']:,}",
                ]
            )
    return rows


# --- the elastic peaks and the impacts (2 + 2 revolutions)


def pulley_run(name: str, keys: dict[str, float]) -> dict:
    """A run's per-pulley elastic peaks (N) and impacts (the run summary's), its total
    peak (N)."""
    done = run(drive(name, revolutions(2.0, 2.0) | keys), sound=False)
    elastic = done.result.contact_force_elastic_peak_n.max(axis=0)
    pulleys = [
        {**p, "elastic_peak_n": float(e)}
        for p, e in zip(done.summary["pulleys"], elastic, strict=True)
    ]
    return {"pulleys": pulleys, "peak_n": done.summary["peak_tooth_load_n"]}


def pulley_runs() -> dict:
    runs = {name: pulley_run(name, {}) for name in LAYOUTS}
    runs["80 kHz"] = pulley_run("paper-layout-3", {"simulation.sample_rate_hz": 80e3})
    runs["tight"] = pulley_run("paper-layout-3", TIGHT)
    return runs


def mm_s(value: float | None) -> str:
    return "" if value is None else f"{value:,.0f}"


def impact_rows(runs: dict) -> list[list[str]]:
    rows = []
    for name in LAYOUTS:
        for p in runs[name]["pulleys"]:
            eq1 = p["impact_speed_eq1_mm_per_s"]
            median = p["impact_speed_median_mm_per_s"]
            rows.append(
                [
                    name,
                    p["name"],
                    f"{p['impacts_per_tooth_passage']:.2f}",
                    mm_s(median),
                    mm_s(p["impact_speed_max_mm_per_s"]),
                    mm_s(eq1),
                    "" if eq1 is None or median is None else f"{median / eq1:.2f}",
                ]
            )
    return rows


def change(value: float, reference: float) -> str:
    return f"{value:,.0f} ({(value / reference - 1) * 100:+.1f} %)"


def convergence_rows(runs: dict) -> list[list[str]]:
    """paper-layout-3's elastic peaks and impact medians per pulley at the defaults, at
    80 kHz and with every tolerance ten times tighter."""
    rows = []
    base = runs["paper-layout-3"]["pulleys"]
    fine, tight = runs["80 kHz"]["pulleys"], runs["tight"]["pulleys"]
    for p, f, t in zip(base, fine, tight, strict=True):
        e, m = p["elastic_peak_n"], p["impact_speed_median_mm_per_s"]
        rows.append(
            [
                p["name"],
                f"{e:,.0f}",
                change(f["elastic_peak_n"], e),
                change(t["elastic_peak_n"], e),
                mm_s(m),
                change(f["impact_speed_median_mm_per_s"], m),
                change(t["impact_speed_median_mm_per_s"], m),
            ]
        )
    peaks = [runs[k]["peak_n"] for k in ("paper-layout-3", "80 kHz", "tight")]
    rows.append(["(total peak, N)", f"{peaks[0]:,.0f}", *(change(x, peaks[0]) for x in peaks[1:])])
    rows[-1] += ["", "", ""]
    return rows


def small_rows() -> dict:
    """The 100-tooth test drive at 200 r/min (tests/python/drives.py's SMALL): elastic
    peak per toothed pulley against the wrap pressure 2 T sin(pi / z) at the tight span's
    running tension T (N, kept as tension_n), and the strikes' median against eq. 1 and w p."""
    config = beltcore.parse_config(SMALL)
    done = run(config, sound=False)
    elastic = done.result.contact_force_elastic_peak_n.max(axis=0)
    tight = max(s["tension_mean_n"] for s in done.summary["spans"])
    pitch_mm = config.belt.pitch_mm
    rows = []
    for p, e, spec in zip(done.summary["pulleys"], elastic, config.pulley, strict=True):
        z = spec.teeth
        wp = p["mean_speed_rpm"] * math.pi / 30.0 * pitch_mm
        median = p["impact_speed_median_mm_per_s"]
        eq1 = p["impact_speed_eq1_mm_per_s"]
        rows.append(
            [
                f"{p['name']} ({z} teeth)",
                f"{e:,.0f}",
                f"{2 * tight * math.sin(math.pi / z):,.0f}",
                f"{p['impacts_per_tooth_passage']:.2f}",
                mm_s(median),
                mm_s(eq1),
                f"{median / eq1:.2f}",
                f"{wp:,.0f}",
                f"{median / wp:.2f}",
            ]
        )
    return {"rows": rows, "tension_n": tight}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--work", type=Path, help="keep each section's rows in this folder")
    parser.add_argument("--reuse", action="store_true", help="take the rows kept in --work")
    args = parser.parse_args()
    if args.work is not None:
        args.work.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()

    def rows(name: str, compute: Callable[[], list | dict]) -> list | dict:
        return cached_rows(args.work, args.reuse, name, compute)

    runs = rows("pulleys", pulley_runs)
    small = rows("small", small_rows)
    body = [
        "## The results file's size",
        "",
        "`paper-layout-3` at 350 N, 2000 r/min from rest (no settling), 50 ms recorded at "
        "20 kHz. Each file as written (the datasets the engine's table marks, the contact "
        "forces and their pulleys, byte-shuffled and deflated at level 1, the others as they "
        "are), then the same datasets in the same chunks written again with every dataset "
        "shuffled and deflated at level 1, with deflate level 4 alone and with no filter "
        "(h5py), in MB (1e6 bytes); and the wall time of writing the datasets (h5py, from "
        "memory) as the file stores them and with every one shuffled and deflated, s "
        "(median of 3):",
        "",
        *table(
            [
                "writer",
                "as written",
                "every dataset shuffle + deflate 1",
                "deflate 4 alone",
                "no filter",
                "write as written (s)",
                "write every dataset deflated (s)",
            ],
            rows("size", size_rows),
        ),
        "",
        "## The peak tooth load: kept between the samples, and at the samples",
        "",
        "`paper-layout-3` at 350 N, 2000 r/min, half a revolution settled and one recorded, "
        "at each `simulation.sample_rate_hz`: the kept peak (`peak_tooth_load_n`, the largest "
        "of `contact_force_peak_n`), the largest total load at the samples alone (of "
        "`contact_force_n`), the 99.9th percentile of the sampled loads in touch, the "
        "elastic peak (`peak_tooth_load_elastic_n`), the largest span tension peak-to-peak "
        "(`tension_p2p_n`, from the samples) and the integration steps. With the default "
        "contact damping ramp and with `contact.damping_ramp_mm = 0` (the paper's "
        "spring-damper, whose force jumps at an onset); loads in N:",
        "",
        *table(
            [
                "damping ramp, mm",
                "rate, kHz",
                "kept peak",
                "at the samples",
                "99.9th percentile in touch",
                "elastic peak",
                "span p2p",
                "steps",
            ],
            rows("peaks", peak_rows),
        ),
        "",
        "## The elastic peak and the impacts on paper-layout-3 against resolution",
        "",
        "Two revolutions settled, two recorded, 350 N, 2000 r/min: per pulley the elastic "
        "peak (the largest of `contact_force_elastic_peak_n` over the teeth, N) and the "
        "strikes' median closing speed (`impact_speed_median_mm_per_s`, mm/s), at the "
        "defaults (20 kHz), at 80 kHz, and with every tolerance ten times tighter "
        "(relative 1e-6, positions 1e-6 mm, velocities 0.1 mm/s); the last row the total "
        "peak tooth load:",
        "",
        *table(
            [
                "pulley",
                "elastic peak",
                "80 kHz",
                "tight",
                "strike median",
                "80 kHz",
                "tight",
            ],
            convergence_rows(runs),
        ),
        "",
        "## The engagement impacts on the built-in layouts",
        "",
        "350 N, 2000 r/min, two revolutions settled, two recorded: per pulley the run "
        "summary's strikes per tooth passage, the strikes' median and largest closing "
        "speed, and the paper's eq. 1 estimate (toothed pulleys only: the tensioner and the "
        "plain idler run on the belt's back), in mm/s:",
        "",
        *table(
            [
                "layout",
                "pulley",
                "strikes per passage",
                "median",
                "largest",
                "eq. 1",
                "median / eq. 1",
            ],
            impact_rows(runs),
        ),
        "",
        "## The small test drive at 200 r/min",
        "",
        "The 100-tooth drive of the tests (22-tooth crank at 200 r/min, 48-tooth cam with "
        "5 N m, 300 N, a quarter revolution settled and a quarter recorded at 20 kHz): the "
        "elastic peak per pulley against the wrap pressure 2 T sin(pi / z) at the tight "
        f"span's running tension, T = {small['tension_n']:.1f} N, and the strikes' median "
        "closing speed against eq. 1 and against w p, the pulley's mean speed times the "
        "pitch (N; mm/s):",
        "",
        *table(
            [
                "pulley",
                "elastic peak",
                "2 T sin(pi / z)",
                "strikes per passage",
                "strike median",
                "eq. 1",
                "median / eq. 1",
                "w p",
                "median / w p",
            ],
            small["rows"],
        ),
        "",
    ]
    lines = [
        *measured_page(
            "The results file and the run summary: measured",
            "results_measured.py",
            REPO,
            start,
            args.reuse,
            "the quantities are described in [results.md](results.md)",
        ),
        *body,
    ]
    write_page(OUT, lines)
    print(OUT.read_text(encoding="utf-8"))


if __name__ == "__main__":
    main()
