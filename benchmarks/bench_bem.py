"""Boundary element acoustics: error against closed forms and wall time of assembly,
factorisation and solve, for the cases of the verification suite on larger meshes.

Cases: pulsating sphere (2,000 triangles, ka = 1.83 and 0.46, Burton-Miller and
conventional); the conventional equation around its first irregular frequency ka = pi;
the thin strip 200 x 25 x 5 mm in translation at 540 Hz (1,960 quadrilaterals and the
same split into 3,920 triangles, both formulations); the strip convergence table; a
4,000-element case (the finest strip, and a 3,920-triangle sphere). Prints one JSON line
per case and markdown tables.

    .venv/bin/python benchmarks/bench_bem.py [--quick]
    .venv/bin/python benchmarks/bench_bem.py --write-doc [--work DIR] [--reuse]

--write-doc also runs `beltcore run paper-layout-3 --no-report` (its sound power over the
rigid plate, as the layout has it), radiates the same run in free field and both with half
the element size, and writes docs/acoustics-measured.md with the tables, the run's sound
power printout, the date, the machine and the commit (2-3 minutes on 2 cores). The
run goes to DIR (default a temporary folder); `--reuse` takes DIR's run if it is there.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "docs" / "acoustics-measured.md"

RHO, C, U = 1.21, 343.0, 1e-3


def pulsating_power_w(a: float, ka: float) -> float:
    return 2 * math.pi * a**2 * RHO * C * U**2 * ka**2 / (1 + ka**2)


def split_quads(faces: np.ndarray) -> np.ndarray:
    """Each quadrilateral (a, b, c, d) as the triangles (a, b, c) and (a, c, d)."""
    return (
        np.concatenate([faces[:, [0, 1, 2]], faces[:, [0, 2, 3]]])
        .reshape(2, -1, 3)
        .transpose(1, 0, 2)
        .reshape(-1, 3)
    )


def strip_velocity(solver, groups: np.ndarray) -> np.ndarray:
    x = solver.face_centroids_m[:, 0]
    profile = U * np.sin(np.pi * (x + 0.1) / 0.2)
    return np.where(groups == "top", profile, 0.0) - np.where(groups == "bottom", profile, 0.0)


def timed_case(name, vertices, faces, frequency_hz, velocity_of, formulation, exact_w=None):
    from beltcore import acoustics

    solver = acoustics.RadiationSolver(vertices, faces, frequency_hz, formulation=formulation)
    v = velocity_of(solver)
    start = time.perf_counter()
    p = solver.surface_pressure(v)
    solve_s = time.perf_counter() - start
    w = solver.power(v)
    row = {
        "case": name,
        "faces": solver.face_count,
        "formulation": formulation,
        "power_w": w,
        "power_db": acoustics.sound_power_level_db(w),
        "error_pct": None if exact_w is None else 100 * (w / exact_w - 1),
        "assembly_s": solver.assembly_s,
        "factorisation_s": solver.factorisation_s,
        "solve_s": solve_s,
        "total_s": solver.assembly_s + solver.factorisation_s + solve_s,
    }
    del p
    print(json.dumps(row), flush=True)
    return row


def start_up_s() -> float:
    """Wall time of a fresh interpreter importing beltcore and solving a 20-face sphere."""
    code = (
        "import time; t = time.perf_counter(); from beltcore import acoustics; import numpy as np;"
        "m = acoustics.sphere_mesh(0.1, 1);"
        "acoustics.radiated_power(m.vertices, m.faces, np.ones(20), 100.0);"
        "print(time.perf_counter() - t)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(out.stdout.strip())


def measure(quick: bool) -> dict:
    """Every case: the timed rows, the scan around ka = pi, the strip's mesh advice and
    convergence, the start-up time."""
    from beltcore import acoustics

    rows = []
    a = 0.1
    sphere = acoustics.sphere_mesh(a, 10)
    for ka in (1.83, 0.46, math.pi):
        f = ka * C / (2 * math.pi * a)
        for formulation in ("burton-miller", "conventional"):
            rows.append(
                timed_case(
                    f"pulsating sphere ka={ka:.4g}",
                    sphere.vertices,
                    sphere.faces,
                    f,
                    lambda s: np.full(s.face_count, U),
                    formulation,
                    pulsating_power_w(a, ka),
                )
            )

    # The conventional equation near its first irregular frequency (980 triangles).
    scan = []
    small = acoustics.sphere_mesh(a, 7)
    for ka in (2.9, 3.0, 3.1, math.pi, 3.2, 3.3):
        f = ka * C / (2 * math.pi * a)
        v = np.full(len(small.faces), U)
        errors = {}
        for formulation in ("conventional", "burton-miller"):
            w = acoustics.radiated_power(small.vertices, small.faces, v, f, formulation=formulation)
            errors[formulation] = 100 * (w / pulsating_power_w(a, ka) - 1)
        scan.append((ka, errors["conventional"], errors["burton-miller"]))
        print(json.dumps({"irregular_scan_ka": ka, **errors}), flush=True)

    strip = acoustics.box_mesh(0.2, 0.025, 0.005, 80, 10, 2)
    triangles = split_quads(strip.faces)
    triangle_groups = np.repeat(strip.groups, 2)
    for formulation in ("conventional", "burton-miller"):
        rows.append(
            timed_case(
                "strip 540 Hz (quads)",
                strip.vertices,
                strip.faces,
                540.0,
                lambda s: strip_velocity(s, strip.groups),
                formulation,
            )
        )
        rows.append(
            timed_case(
                "strip 540 Hz (triangles)",
                strip.vertices,
                triangles,
                540.0,
                lambda s: strip_velocity(s, triangle_groups),
                formulation,
            )
        )

    # Mesh advice: faces of one size across the long folds (2.5 mm on the top and bottom
    # as on the edges) against wider faces on the top and bottom (25 / 8 = 3.1 mm).
    advice = []
    for n in ((80, 10, 2), (80, 8, 2)):
        mesh = acoustics.box_mesh(0.2, 0.025, 0.005, *n)
        entry = {"mesh": n, "faces": len(mesh.faces)}
        for formulation in ("burton-miller", "conventional"):
            solver = acoustics.RadiationSolver(
                mesh.vertices, mesh.faces, 540.0, formulation=formulation
            )
            entry[formulation] = solver.power_db(strip_velocity(solver, mesh.groups))
        advice.append(entry)
        print(json.dumps({"mesh_advice": entry}), flush=True)

    levels = [(20, 5, 1), (40, 10, 2), (60, 15, 3)] + ([] if quick else [(80, 20, 4)])
    convergence = []
    for n in levels:
        mesh = acoustics.box_mesh(0.2, 0.025, 0.005, *n)
        entry = {"mesh": n, "faces": len(mesh.faces)}
        for formulation in ("burton-miller", "conventional"):
            row = timed_case(
                "strip convergence",
                mesh.vertices,
                mesh.faces,
                540.0,
                lambda s, m=mesh: strip_velocity(s, m.groups),
                formulation,
            )
            entry[formulation] = row["power_db"]
            if n == (80, 20, 4):
                rows.append(dict(row, case="strip 540 Hz, 4,000 quads"))
        convergence.append(entry)

    if not quick:
        big = acoustics.sphere_mesh(a, 14)
        rows.append(
            timed_case(
                "pulsating sphere ka=1.83",
                big.vertices,
                big.faces,
                1.83 * C / (2 * math.pi * a),
                lambda s: np.full(s.face_count, U),
                "burton-miller",
                pulsating_power_w(a, 1.83),
            )
        )
    return {
        "rows": rows,
        "scan": scan,
        "advice": advice,
        "convergence": convergence,
        "start_up_s": start_up_s(),
    }


def case_table(rows: list[dict]) -> tuple[list[str], list[list[str]]]:
    header = ["case", "faces", "formulation", "error", "L_W", "assembly", "factorisation", "solve"]
    body = [
        [
            r["case"],
            str(r["faces"]),
            r["formulation"],
            "" if r["error_pct"] is None else f"{r['error_pct']:+.2f} %",
            f"{r['power_db']:.2f} dB",
            f"{r['assembly_s']:.2f} s",
            f"{r['factorisation_s']:.2f} s",
            f"{r['solve_s'] * 1000:.0f} ms",
        ]
        for r in rows
    ]
    return header, body


def scan_table(scan: list[tuple]) -> tuple[list[str], list[list[str]]]:
    body = [[f"{ka:.4f}", f"{c:+.2f} %", f"{bm:+.2f} %"] for ka, c, bm in scan]
    return ["ka", "conventional", "burton-miller"], body


def advice_table(advice: list[dict]) -> tuple[list[str], list[list[str]]]:
    body = [
        [
            str(e["mesh"]),
            str(e["faces"]),
            f"{25.0 / e['mesh'][1]:.1f} mm / {5.0 / e['mesh'][2]:.1f} mm",
            f"{e['burton-miller']:.2f}",
            f"{e['conventional']:.2f}",
        ]
        for e in advice
    ]
    header = ["mesh (nl, nw, nt)", "faces", "top face width / edge face height"]
    return [*header, "burton-miller, dB", "conventional, dB"], body


def convergence_table(convergence: list[dict]) -> tuple[list[str], list[list[str]]]:
    body, previous = [], None
    for e in convergence:
        change = "" if previous is None else f"{e['burton-miller'] - previous:+.3f}"
        body.append(
            [
                str(e["mesh"]),
                str(e["faces"]),
                f"{e['burton-miller']:.3f}",
                change,
                f"{e['conventional']:.3f}",
            ]
        )
        previous = e["burton-miller"]
    return ["mesh (nl, nw, nt)", "faces", "burton-miller", "change", "conventional"], body


def print_tables(data: dict) -> None:
    from doc_tables import table

    print()
    print("\n".join(table(*case_table(data["rows"]))))
    print("\nconventional equation around ka = pi (980 triangles), power error:")
    print("\n".join(table(*scan_table(data["scan"]))))
    print("\nstrip 200 x 25 x 5 mm, 540 Hz, faces matched and unmatched across the folds (L_W):")
    print("\n".join(table(*advice_table(data["advice"]))))
    print("\nstrip 200 x 25 x 5 mm, 540 Hz, convergence (L_W, dB re 1e-12 W):")
    print("\n".join(table(*convergence_table(data["convergence"]))))
    print(f"\nstart-up (fresh interpreter, import and a 20-face solve): {data['start_up_s']:.2f} s")


def belt_radiator(work: Path, reuse: bool) -> dict:
    """paper-layout-3 by `beltcore run` (over the plate, as the layout has it), and the
    same run radiated in free field and both with half the element size."""
    import beltcore
    from beltcore.belt_radiation import sound_power

    results, summary = work / "results.h5", work / "summary.json"
    printout = work / "printout.txt"
    if not (reuse and results.exists() and summary.exists() and printout.exists()):
        command = [str(Path(sys.executable).with_name("beltcore")), "run", "paper-layout-3"]
        command += ["--no-report", "-o", str(work), "--summary-json", str(summary)]
        done = subprocess.run(command, capture_output=True, text=True, check=True)
        printout.write_text(done.stdout, encoding="utf-8")
    text = printout.read_text(encoding="utf-8")
    plate = json.loads(summary.read_text(encoding="utf-8"))["acoustics"]
    result = beltcore.load_result(results)
    free = sound_power(result, rigid_plane=False)
    half = plate["element_size_mm"] / 2
    cases = [("as run (`beltcore run`)", plate), ("free field", free.summary())]
    surface_w = (float(free.surface_power_w[0]), float(free.total_power_w[0]))
    for label, rigid in (("free field", False), ("plate", True)):
        power = sound_power(result, rigid_plane=rigid, element_size_mm=half)
        cases.append((f"{label}, half the element size", power.summary()))
        print(json.dumps({label: power.summary()["total_linear_db"], "half": half}), flush=True)
    return {
        "printout": text[text.index("sound power, dB") :].strip(),
        "cases": cases,
        "free_surface_power_w": surface_w,
        "frequency_hz": plate["frequencies_hz"][0],
    }


def radiator_table(cases: list[tuple[str, dict]]) -> tuple[list[str], list[list[str]]]:
    header = ["case", "rigid plane", "element size", "faces", "total", "A-weighted", "BEM time"]
    body = [
        [
            label,
            f"{a['plane_gap_mm']:g} mm below" if a["rigid_plane"] else "none",
            f"{a['element_size_mm']:.2f} mm",
            str(a["faces"]),
            f"{a['total_linear_db']:.1f} dB",
            f"{a['total_a_weighted_db']:.1f} dB(A)",
            f"{a['bem_s']:.1f} s",
        ]
        for label, a in cases
    ]
    return header, body


def write_doc(data: dict, radiator: dict, wall_s: float) -> None:
    from doc_tables import commit_hash, generated_by, table, write_page

    lines = [
        "# Acoustics: measured",
        "",
        f"{generated_by('bench_bem.py', 'benchmarks')} at commit {commit_hash(REPO)}, by "
        f"`benchmarks/bench_bem.py --write-doc` in {wall_s:.0f} s wall. The method and the "
        "closed forms are in [acoustics.md](acoustics.md). Times are wall times on this "
        "machine's shared cores.",
        "",
        "## Error against the closed forms, and cost",
        "",
        "Pulsating sphere of radius 0.1 m (geodesic triangles), 1 mm/s: power error against "
        "2 pi a^2 rho0 c0 U^2 (ka)^2 / (1 + (ka)^2). Thin strip 200 x 25 x 5 mm at 540 Hz, its "
        "top and bottom faces moving oppositely with a half-sine profile along the length "
        "(amplitude 1 mm/s). Assembly and factorisation happen once per mesh and frequency; "
        "a solve once per velocity field.",
        "",
        *table(*case_table(data["rows"])),
        "",
        "## The conventional equation around ka = pi",
        "",
        "Pulsating sphere, 980 triangles: the conventional equation fails near the interior "
        "Dirichlet eigenfrequency ka = pi, Burton-Miller does not.",
        "",
        *table(*scan_table(data["scan"])),
        "",
        "## Mesh advice: faces matched across the strip's folds",
        "",
        "The strip at 540 Hz: faces of one size on both sides of the long folds, and top "
        "and bottom faces wider than the edge faces.",
        "",
        *table(*advice_table(data["advice"])),
        "",
        "Convergence (L_W, dB re 1e-12 W; faces matched across the folds):",
        "",
        *table(*convergence_table(data["convergence"])),
        "",
        f"Start-up (a fresh interpreter importing beltcore and solving a 20-face sphere): "
        f"{data['start_up_s']:.2f} s.",
        "",
        "## The belt as a radiator: paper-layout-3",
        "",
        "`beltcore run paper-layout-3 --no-report` (350 N, 2000 r/min, 2 + 2 revolutions), "
        "the sound power it prints:",
        "",
        "```",
        radiator["printout"],
        "```",
        "",
        f"The same run at {radiator['frequency_hz']:.1f} Hz over the plate (the layout's "
        "`acoustics.rigid_plane`) and in free field, and both with half the element size "
        "(`acoustics.element_size_mm`; default: see acoustics.md):",
        "",
        *table(*radiator_table(radiator["cases"])),
        "",
        "In free field at the default element size the surface formula 1/2 Re sum p "
        f"conj(v) A gives {radiator['free_surface_power_w'][0]:.2g} W, the far-field flux "
        f"(the levels above) {radiator['free_surface_power_w'][1]:.2g} W.",
        "",
    ]
    write_page(OUT, lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="skip the 4,000-element cases")
    parser.add_argument(
        "--write-doc", action="store_true", help="also run paper-layout-3; write " + str(OUT.name)
    )
    parser.add_argument("--work", type=Path, help="folder for --write-doc's run (kept)")
    parser.add_argument("--reuse", action="store_true", help="take --work's run if it is there")
    args = parser.parse_args()
    if args.write_doc and args.quick:
        parser.error("--write-doc measures every case: leave out --quick")
    sys.path.insert(0, str(REPO / "scripts"))
    start = time.perf_counter()
    data = measure(args.quick)
    print_tables(data)
    if args.write_doc:
        with tempfile.TemporaryDirectory() as tmp:
            work = args.work or Path(tmp)
            work.mkdir(parents=True, exist_ok=True)
            radiator = belt_radiator(work, args.reuse)
        write_doc(data, radiator, time.perf_counter() - start)
        print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
