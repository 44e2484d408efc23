"""Boundary element acoustics: error against closed forms and wall time of assembly,
factorisation and solve, for the cases of the verification suite on larger meshes.

Cases: pulsating sphere (2,000 triangles, ka = 1.83 and 0.46, Burton-Miller and
conventional); the conventional equation around its first irregular frequency ka = pi;
the thin strip 200 x 25 x 5 mm in translation at 540 Hz (1,960 quadrilaterals and the
same split into 3,920 triangles, both formulations); the strip convergence table; a
4,000-element case (the finest strip, and a 3,920-triangle sphere). Prints one JSON line
per case and markdown tables.

    .venv/bin/python benchmarks/bench_bem.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time

import numpy as np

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


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="skip the 4,000-element cases")
    args = parser.parse_args()
    from beltcore import acoustics

    rows = []
    a = 0.1
    sphere = acoustics.sphere_mesh(a, 10)
    for ka in (1.83, 0.46):
        f = ka * C / (2 * math.pi * a)
        for formulation in ("burton-miller", "conventional"):
            rows.append(
                timed_case(
                    f"pulsating sphere ka={ka}",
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

    levels = [(20, 5, 1), (40, 10, 2), (60, 15, 3)] + ([] if args.quick else [(80, 20, 4)])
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

    if not args.quick:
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

    print("\n| case | faces | formulation | error | L_W | assembly | factorisation | solve |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        error = "" if r["error_pct"] is None else f"{r['error_pct']:+.2f} %"
        print(
            f"| {r['case']} | {r['faces']} | {r['formulation']} | {error} | "
            f"{r['power_db']:.2f} dB | {r['assembly_s']:.2f} s | {r['factorisation_s']:.2f} s | "
            f"{r['solve_s'] * 1000:.0f} ms |"
        )
    print("\nconventional equation around ka = pi (980 triangles), power error:")
    print("| ka | conventional | burton-miller |\n|---|---|---|")
    for ka, conventional, bm in scan:
        print(f"| {ka:.4f} | {conventional:+.2f} % | {bm:+.2f} % |")
    print("\nstrip 200 x 25 x 5 mm, 540 Hz, convergence (L_W, dB re 1e-12 W):")
    print("| mesh (nl, nw, nt) | faces | burton-miller | change | conventional |")
    print("|---|---|---|---|---|")
    previous = None
    for e in convergence:
        change = "" if previous is None else f"{e['burton-miller'] - previous:+.3f}"
        print(
            f"| {e['mesh']} | {e['faces']} | {e['burton-miller']:.3f} | {change} | "
            f"{e['conventional']:.3f} |"
        )
        previous = e["burton-miller"]
    print(f"\nstart-up (fresh interpreter, import and a 20-face solve): {start_up_s():.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
