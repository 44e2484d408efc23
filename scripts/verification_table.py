"""Regenerates docs/verification-measured.md: the figures the C++ verification tests
measure against their closed forms and conservation laws, as the tests record them.

    .venv/bin/python scripts/verification_table.py [--build build/cpp]

Runs the test executables of the build (land_model_test, belt_model_test) with a gtest
filter for the verification tests that docs/land-model.md and docs/solver-options.md
describe, their disabled companions included (--gtest_also_run_disabled_tests: the
variants ctest does not run), and reads what each test records (gtest's RecordProperty)
from its JSON output. Writes nothing if a test fails. Three to five minutes on 2 cores
(the disabled string variants are most of it).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "scripts"))

from doc_tables import commit_hash, generated_by, table, write_page  # noqa: E402

OUT = REPO / "docs" / "verification-measured.md"
# Test executable -> gtest filter.
RUNS = {
    "land_model_test": (
        "BeltModel/BeltModels.PinnedSpanRingsAtTheTensionedBeamFrequencies/*:"
        "BeltModel/BeltModels.PinnedSpanDecaysAtTheKelvinVoigtBeamRates/*:"
        "BeltModel/BeltModels.LoopAtRestHoldsItsPreload/*:"
        "LandModel.StringDepartsAndArrivesAsAContinuousCord:"
        "LandModel.WrappedLandArchesAsABeamBetweenItsTeeth:"
        "DISABLED_LandModel/StringDepartureSources.*"
    ),
    "belt_model_test": "BeltModel/EnergyAtTolerance.*:DISABLED_BeltModel/EnergyAtLooserTolerance.*",
}
MODELS = {"Paper": "paper's chain", "Land1": "land, 1 segment"}
SPAN_ENDS = ["leaving_crank", "arriving_on_cam", "leaving_cam", "arriving_on_crank"]
SOURCES = {
    "PaperLands4": "the paper's lands, 4 segments",
    "PaperLands8": "the paper's lands, 8 segments",
    "PaperLands16": "the paper's lands, 16 segments",
    "PaperCord": "the paper's cord, 8 segments",
    "PaperDamping": "the paper's bending damping, 8 segments",
}


def executable(build: Path, name: str) -> Path:
    """The test executable `name` in the build folder (bin/, or wherever it lies)."""
    candidates = [build / "bin" / name, *sorted(build.rglob(name))]
    for path in candidates:
        if path.is_file():
            return path
    sys.exit(f"error: {build}: no test executable {name} (build with -DBELTCORE_BUILD_TESTS=ON)")


def run_tests(build: Path) -> dict[str, dict]:
    """Every test run, by its full name ('Suite.Name'), as gtest's JSON gives it."""
    tests = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, gtest_filter in RUNS.items():
            output = Path(tmp) / f"{name}.json"
            command = [
                str(executable(build, name)),
                f"--gtest_filter={gtest_filter}",
                "--gtest_also_run_disabled_tests",
                f"--gtest_output=json:{output}",
                "--gtest_brief=1",
            ]
            subprocess.run(command, check=False)
            if not output.exists():
                sys.exit(f"error: {command[0]}: wrote no JSON output")
            for suite in json.loads(output.read_text(encoding="utf-8"))["testsuites"]:
                for test in suite["testsuite"]:
                    tests[f"{suite['name']}.{test['name']}"] = test
    failed = [name for name, test in tests.items() if test.get("failures")]
    if failed:
        sys.exit("error: tests failed, no page written: " + ", ".join(failed))
    return tests


def model_label(case: str) -> str:
    """'Paper' -> "paper's chain", 'Land4' -> 'land, 4 segments'."""
    return MODELS.get(case, f"land, {case.removeprefix('Land')} segments")


def by_case(tests: dict[str, dict], prefix: str) -> list[tuple[str, dict]]:
    """The parameterised tests under `prefix/`, as (case, test), in the order run."""
    return [(name.split("/")[-1], t) for name, t in tests.items() if name.startswith(prefix + "/")]


def um(text: str) -> str:
    return f"{float(text):.2f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", type=Path, default=REPO / "build" / "cpp")
    args = parser.parse_args()
    start = time.perf_counter()
    tests = run_tests(args.build)
    wall = time.perf_counter() - start
    build = args.build.resolve()
    shown_build = build.relative_to(REPO) if build.is_relative_to(REPO) else build
    commit = commit_hash(REPO)

    pinned = by_case(tests, "BeltModel/BeltModels.PinnedSpanRingsAtTheTensionedBeamFrequencies")
    mode_rows = [
        [model_label(case), *(f"{float(t[f'mode{n}_ratio']):.4f}" for n in range(1, 6))]
        for case, t in pinned
    ]
    decays = by_case(tests, "BeltModel/BeltModels.PinnedSpanDecaysAtTheKelvinVoigtBeamRates")
    decay_rows = [
        [
            model_label(case),
            law,
            *(
                f"{100 * float(t[f'{key}_mode{n}_zeta']):.3g} % "
                f"({float(t[f'{key}_mode{n}_zeta_ratio']):.4f})"
                for n in range(1, 6)
            ),
        ]
        for case, t in decays
        for key, law in (("viscous", "0.05 N mm s/deg"), ("loss_factor", "loss factor 0.2"))
    ]
    loop = by_case(tests, "BeltModel/BeltModels.LoopAtRestHoldsItsPreload")
    loop_rows = [
        [
            model_label(case),
            f"{float(t['static_tension_n']):.2f}",
            f"{float(t['largest_span_tension_change_n']):.3f}",
        ]
        for case, t in loop
    ]
    string = tests["LandModel.StringDepartsAndArrivesAsAContinuousCord"]
    departure_rows = [
        [
            end.replace("_", " "),
            um(string[f"{end}_measured_um"]),
            um(string[f"{end}_closed_form_um"]),
        ]
        for end in SPAN_ENDS
    ]
    sources = dict(
        by_case(tests, "DISABLED_LandModel/StringDepartureSources.MoveTheLineBeyondTheClosedForm")
    )
    source_rows = [
        [
            "the rigid lands and inextensible cord above",
            *(um(string[f"{e}_measured_um"]) for e in SPAN_ENDS),
        ]
    ] + [
        [label, *(um(sources[case][f"{e}_measured_um"]) for e in SPAN_ENDS)]
        for case, label in SOURCES.items()
    ]
    arch = tests["LandModel.WrappedLandArchesAsABeamBetweenItsTeeth"]
    arch_rows = []
    for segments in (8, 16):
        for pulley, name in ((0, "crank (22)"), (1, "cam (48)")):
            key = f"land{segments}_pulley{pulley}"
            arch_rows.append(
                [
                    f"{segments}",
                    name,
                    arch[f"{key}_lands"],
                    f"{float(arch[f'{key}_tension_n']):.1f}",
                    um(arch[f"{key}_lift_um"]),
                    um(arch[f"{key}_closed_form_um"]),
                    f"{float(arch[key + '_ratio_min']):.4f} .. "
                    f"{float(arch[key + '_ratio_max']):.4f}",
                ]
            )
    energy = [
        t
        for name, t in tests.items()
        if "EnergyAtTolerance." in name or "EnergyAtLooserTolerance." in name
    ]
    energy_rows = [
        [
            "paper's chain" if t["belt_model"] == "paper" else "land, 2 segments",
            f"{float(t['velocity_tolerance_mm_per_s']):g} mm/s",
            f"{float(t['energy_drift']):.2e}",
            f"{int(t['steps']):,}",
            f"{int(t['events']):,}",
            "ctest" if not t["classname"].startswith("DISABLED_") else "disabled: this script",
        ]
        for t in energy
    ]
    energy_rows.sort(key=lambda row: (row[0] != "paper's chain", float(row[1].split()[0])))

    lines = [
        "# Verification: measured",
        "",
        f"{generated_by('verification_table.py')} at commit {commit}, from the test "
        f"executables in `{shown_build}`"
        f" ({wall:.0f} s wall). Each figure is what a test of `tests/cpp/` records with "
        "gtest's `RecordProperty`; the tests, their closed forms and their tolerances are "
        "described in [land-model.md](land-model.md) and [solver-options.md](solver-options.md).",
        "",
        "## A pinned span rings as a tensioned beam",
        "",
        "`BeltModels.PinnedSpanRingsAtTheTensionedBeamFrequencies` (`land_model_test`): an",
        "open chain of 40 pitches at 50 N, its cord ends pinned; the lowest five modes,",
        "computed from the system's stiffness and mass matrices, against the tensioned beam's",
        "f_n = (n / 2l) sqrt(T / rho) sqrt(1 + EI (n pi / l)^2 / T), EI = k_h p. Ratio",
        "computed / closed form (the test asks for 1 within 0.02):",
        "",
        *table(["model", "mode 1", "mode 2", "mode 3", "mode 4", "mode 5"], mode_rows),
        "",
        "## A pinned span decays as a Kelvin-Voigt beam",
        "",
        "`BeltModels.PinnedSpanDecaysAtTheKelvinVoigtBeamRates`: the same span, its cord",
        "damping 0; each mode's damping ratio from the system's damping matrix against the",
        "Kelvin-Voigt beam's zeta = c_h p k^4 / (2 rho w), with the paper's hinge damping",
        "and with a bending loss factor of 0.2 taken at mode 3's frequency (85 Hz), where",
        "it gives (eta / 2) times the bending's share of the mode's stiffness",
        "([model.md](model.md), 'The bending damping'). Damping ratio (computed / closed",
        "form; the test asks for 1 within 0.01):",
        "",
        *table(
            ["model", "bending damping", "mode 1", "mode 2", "mode 3", "mode 4", "mode 5"],
            decay_rows,
        ),
        "",
        "## A loop at rest holds its preload",
        "",
        "`BeltModels.LoopAtRestHoldsItsPreload`: a 100-tooth belt on 22/48 pulleys set to",
        "300 N by the adjuster, at rest over 20 ms: the static tension the adjuster reached,",
        "and the largest departure from 300 N of the free spans' mean cord force over the",
        "run's 11 samples (the test asks for 3 N, 1 %):",
        "",
        *table(["model", "static tension (N)", "largest change (N)"], loop_rows),
        "",
        "## A string departs and arrives as a continuous cord",
        "",
        "`LandModel.StringDepartsAndArrivesAsAContinuousCord`: a string belt (no bending",
        "stiffness or damping) of 8 segments per land at 20 r/min on 22/48 pulleys at 300 N,",
        "its lands 1000 times the paper's stiffness and its cord 100 times, as the closed form",
        "assumes. The first harmonic, at the tooth frequency, of the line's motion 5 mm from",
        "each end of each span, um, against the continuous cord's closed form (the near",
        "pulley's Fourier coefficient weighted by 1 - s/l plus the far one's by s/l; the test",
        "asks for 10 % of the near part plus all of the far part):",
        "",
        *table(["span end", "measured (um)", "closed form (um)"], departure_rows),
        "",
        "The same measurement with one of the physical sources the closed form leaves out put",
        "back (`StringDepartureSources`, disabled in ctest; each asks that the span end it",
        "names, leaving the crank or arriving on the cam, move beyond the closed form's",
        "bound), um:",
        "",
        *table(["variant", *(e.replace("_", " ") for e in SPAN_ENDS)], source_rows),
        "",
        "## The wrapped land stands off the tip land as a tensioned beam",
        "",
        "`LandModel.WrappedLandArchesAsABeamBetweenItsTeeth`: the 100-tooth belt on 22/48",
        "pulleys set to 300 N, at rest on rigid seats (1e9 N/m) without friction. Each seated",
        "land's middle above the circle of its ends, against the clamped tensioned beam's",
        "p / (2R) lambda tanh(l / (4 lambda)) - l^2 / (8R), lambda^2 = EI_land / T at its",
        "middle joint's tension: the first seated land's figures and the ratio over all of",
        "them (the test asks for 1 within 3 % at 8 segments, 1.5 % at 16):",
        "",
        *table(
            [
                "segments",
                "pulley",
                "seated lands",
                "tension (N)",
                "lift (um)",
                "closed form (um)",
                "ratio, all lands",
            ],
            arch_rows,
        ),
        "",
        "## Energy conservation, undamped and frictionless",
        "",
        "`EnergyAtTolerance.EnergyIsConservedWithoutDampingFrictionOrDrivePower`",
        "(`belt_model_test`): a 100-tooth belt at 7 m/s on two plain pulleys, every damping",
        "and the friction off, over 30 ms; the largest relative change of kinetic plus",
        "elastic energy (the test asks for less than 1e-3), the integrator's steps and the",
        "contact events, at the tests' velocity tolerance and the configuration's default. The",
        "looser tolerances are `EnergyAtLooserTolerance` (disabled in ctest; it asks for more",
        "than 1e-3 at 2, 3 and 5 mm/s and records 1.25 and 1.5 mm/s):",
        "",
        *table(
            ["belt", "velocity tolerance", "largest drift", "steps", "contact events", "run by"],
            energy_rows,
        ),
        "",
    ]
    write_page(OUT, lines)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
