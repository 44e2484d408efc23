"""The pipeline runs each stage once: one layout stage per `beltcore run` (and per
`beltcore report`), one boundary element solution per radiated frequency, the report's
field plane from it; only the design advice runs the drive again."""

from __future__ import annotations

import collections

import h5py
import numpy as np
import pytest
from drives import TINY

import beltcore
import beltcore.advice
from beltcore import _core

# TINY with the span modes among the analysis frequencies: their frequencies come from the
# layout report, so the layout stage runs before the spec is resolved.
TINY_MODES = TINY + "\n[acoustics]\nspan_modes = 1\n"


@pytest.fixture
def stages(monkeypatch):
    """Counts the layout stage's calls (outside the design advice and within it), the
    simulations and the boundary element solutions (one assembly and factorisation each)
    by frequency, while the CLI runs in this process."""
    counts = collections.Counter()
    where = ["run"]
    analyze, simulate, solver = _core.analyze_layout, _core.simulate, _core.BemSolver

    def counted_analyze(spec_json):
        counts[f"layout in the {where[0]}"] += 1
        return analyze(spec_json)

    def counted_simulate(spec_json, progress=None, assembled=None):
        counts[f"simulation in the {where[0]}"] += 1
        return simulate(spec_json, progress, assembled)

    class CountedSolver(solver):
        def __init__(self, vertices, faces, frequency_hz, **options):
            counts[f"BEM in the {where[0]} at {frequency_hz:.6g} Hz"] += 1
            super().__init__(vertices, faces, frequency_hz, **options)

    advise = beltcore.advice.advise

    def counted_advise(*args, **kwargs):
        where[0] = "advice"
        try:
            return advise(*args, **kwargs)
        finally:
            where[0] = "run"

    monkeypatch.setattr(_core, "analyze_layout", counted_analyze)
    monkeypatch.setattr(_core, "simulate", counted_simulate)
    monkeypatch.setattr(_core, "BemSolver", CountedSolver)
    monkeypatch.setattr(beltcore.advice, "advise", counted_advise)
    return counts


def _frequencies(path) -> list[float]:
    with h5py.File(path, "r") as f:
        return [float(v) for v in f["analysis_frequencies_hz"][()]]


@pytest.mark.parametrize("text", [TINY, TINY_MODES], ids=["meshing", "span-modes"])
def test_one_layout_stage_and_one_solution_per_frequency_in_a_run(cli, tmp_path, stages, text):
    drive = tmp_path / "drive.toml"
    drive.write_text(text, encoding="utf-8")
    out = tmp_path / "out"
    args = ("run", str(drive), "-o", str(out), "--no-report", "--quiet", "--summary-json")
    assert cli(*args, str(out / "summary.json")).code == 0
    frequencies = _frequencies(out / "results.h5")
    assert len(frequencies) == (1 if text == TINY else 3)  # meshing; and a mode per span
    expected = {"layout in the run": 1, "simulation in the run": 1}
    expected |= {f"BEM in the run at {f:.6g} Hz": 1 for f in frequencies}
    assert dict(stages) == expected


def test_the_report_draws_the_field_plane_from_the_runs_solution(cli, tmp_path, stages):
    drive = tmp_path / "drive.toml"
    drive.write_text(TINY, encoding="utf-8")
    out = tmp_path / "out"
    args = ("run", str(drive), "-o", str(out), "--report", "--quiet", "--rerun-budget-s", "0")
    assert cli(*args).code == 0
    (frequency,) = _frequencies(out / "results.h5")
    solution = f"BEM in the run at {frequency:.6g} Hz"
    assert {key: n for key, n in stages.items() if "advice" not in key} == {
        "layout in the run": 1,
        "simulation in the run": 1,
        solution: 1,
    }
    # The advice's resonance map and preload bisection run the layout stage at other
    # speeds and preloads (41 speeds, then each crossing and each bisection step).
    assert stages["layout in the advice"] > 41
    assert "simulation in the advice" not in stages  # the budget of 0 s: no re-run
    assert not [key for key in stages if key.startswith("BEM in the advice")]

    # `beltcore report` of the saved results: its layout stage and solution, once each;
    # within the default re-run budget the advice runs the drive again at each of the two
    # advised preloads, each a whole pipeline run (its layout stage among the advice's).
    stages.clear()
    again = tmp_path / "again.html"
    assert cli("report", str(out / "results.h5"), "-o", str(again), "--quiet").code == 0
    assert {key: n for key, n in stages.items() if "advice" not in key} == {
        "layout in the run": 1,
        solution: 1,
    }
    assert stages["simulation in the advice"] == 2
    assert stages[f"BEM in the advice at {frequency:.6g} Hz"] == 2


def test_a_run_in_python_holds_every_stage(tmp_path):
    config = beltcore.parse_config(TINY, "tiny.toml")
    seen = []
    saved = []
    hooks = beltcore.pipeline.RunHooks(stage=seen.append, simulated=saved.append)
    run = beltcore.run(config, source="tiny.toml", hooks=hooks, field_plane=True)
    assert seen == ["layout", "simulation", "summary", "sound power"]
    assert saved == [run.result]
    assert run.layout == beltcore.check_layout(config)
    assert run.summary["acoustics"] == run.sound.summary()
    plane = run.sound.field_plane
    assert plane.spl_db.shape == (41, 41)
    assert plane.frequency_hz == run.result.analysis_frequencies_hz[plane.frequency_index]
    assert plane.frequency_hz == pytest.approx(73.333333, rel=1e-6)  # 22 teeth at 200 r/min
    quiet = beltcore.run(config, sound=False)
    assert quiet.sound is None and "acoustics" not in quiet.summary
    assert quiet.summary["spans"] == run.summary["spans"]  # the same run, bit for bit


@pytest.mark.parametrize("text", [TINY, TINY_MODES], ids=["meshing", "span-modes"])
def test_the_solution_prepared_during_the_march_is_the_one_made_after_it(text):
    # The first frequency's matrix is assembled in a second thread while the time march
    # runs, from the static view the engine's hook gives, on the cores the march leaves:
    # the same mesh and the same solution as the sound power computed from the finished
    # result on every core. The assembly does not depend on its threads (each entry is
    # one thread's); the LU's block updates through OpenBLAS round by their threads, so
    # the two agree to rounding (a few units of 1e-16, relative).
    config = beltcore.parse_config(text, "tiny.toml")
    run = beltcore.run(config, source="tiny.toml", field_plane=True)
    after = beltcore.pipeline.sound_stage(
        run.result, run.layout, source="tiny.toml", field_plane=True
    )
    assert run.sound.face_count == after.face_count
    for name in ("total_power_w", "span_power_w", "span_alone_power_w", "surface_power_w"):
        a, b = getattr(run.sound, name), getattr(after, name)
        assert np.allclose(a, b, rtol=1e-12, atol=0.0), name
    spl = run.sound.field_plane.spl_db
    assert np.allclose(spl, after.field_plane.spl_db, rtol=0.0, atol=1e-9)


def test_the_static_view_holds_the_finished_results_static_lines():
    config = beltcore.parse_config(TINY, "tiny.toml")
    views = []
    spec = beltcore.layout.layout_stage(config, "tiny.toml").spec
    result = beltcore.simulation.simulate_spec(config, spec, assembled=views.append)
    (view,) = views
    assert view.static_tension_n == result.static_tension_n
    assert [s.name for s in view.spans] == [s.name for s in result.spans]
    for static, span in zip(view.spans, result.spans, strict=True):
        for name in ("start_m", "end_m", "normal"):
            assert np.array_equal(getattr(static, name), getattr(span, name)), name
        assert static.length_m == span.length_m


def test_a_preparation_error_is_the_sound_stages_own():
    # A strip too thick for the wraps: the prepared mesh fails in the second thread, and
    # the sound power stage raises the error it raises without the preparation.
    config = beltcore.parse_config(TINY, "tiny.toml")
    quiet = beltcore.run(config, sound=False)
    with pytest.raises(beltcore.ConfigError) as alone:
        beltcore.pipeline.sound_stage(
            quiet.result, quiet.layout, source="tiny.toml", strip_thickness_mm=60.0
        )
    with pytest.raises(beltcore.ConfigError) as prepared:
        beltcore.run(config, source="tiny.toml", radiation={"strip_thickness_mm": 60.0})
    assert "overlap" in str(alone.value)
    assert str(prepared.value) == str(alone.value)
