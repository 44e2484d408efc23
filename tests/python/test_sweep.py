"""`beltcore sweep`: grid and Latin hypercube cases, process pool and dask.distributed,
the on-disk cache, failed cases recorded."""

from __future__ import annotations

import csv
import json
import math
import textwrap

import pytest
from drives import TINY

from beltcore.cases import apply_values, base_data, run_task
from beltcore.config import validate_config
from beltcore.errors import ConfigError
from beltcore.sweep import load_sweep, run_sweep, sweep_cases

# 4 preloads x 3 torques x 2 stiffnesses = 24 cases; 1e6 N is out of the slide's reach,
# so its 6 cases fail at the layout stage.
SWEEP = """
base = "tiny.toml"
outputs = "simulation"

[[parameter]]
key = "preload.tension_n"
values = [150.0, 300.0, 450.0, 1.0e6]

[[parameter]]
key = "pulley[1].load.torque_nm"
low = 0.0
high = 10.0
count = 3

[[parameter]]
key = "belt.bending_stiffness_nmm_per_deg"
values = [10.0, 17.3]
"""


@pytest.fixture
def sweep_file(tmp_path):
    (tmp_path / "tiny.toml").write_text(TINY)
    path = tmp_path / "sweep.toml"
    path.write_text(textwrap.dedent(SWEEP))
    return path


def _rows(path):
    with path.open() as f:
        return list(csv.DictReader(f))


def _outputs(records):
    """Everything but the wall-clock times (solver.wall_s)."""
    return [
        (r.inputs, r.hash, {k: v for k, v in r.outputs.items() if k != "solver.wall_s"}, r.error)
        for r in records
    ]


def test_grid_cases_in_order(sweep_file):
    sweep, _ = load_sweep(sweep_file)
    cases = sweep_cases(sweep)
    assert len(cases) == 24
    assert cases[0] == {
        "preload.tension_n": 150.0,
        "pulley[1].load.torque_nm": 0.0,
        "belt.bending_stiffness_nmm_per_deg": 10.0,
    }
    assert cases[3]["pulley[1].load.torque_nm"] == 5.0
    assert cases[-1]["preload.tension_n"] == 1.0e6


def test_latin_hypercube_one_sample_per_stratum_and_deterministic(tmp_path):
    path = tmp_path / "lhs.toml"
    path.write_text(
        textwrap.dedent(
            """
            base = "paper-layout-1"
            outputs = "layout"
            method = "latin-hypercube"
            samples = 8
            seed = 3
            [[parameter]]
            key = "preload.tension_n"
            low = 100.0
            high = 500.0
            [[parameter]]
            key = "belt.mass_per_length_kg_per_m"
            low = 0.10
            high = 0.14
            """
        )
    )
    sweep, _ = load_sweep(path)
    cases = sweep_cases(sweep)
    assert cases == sweep_cases(sweep)
    for key, low, high in (
        ("preload.tension_n", 100.0, 500.0),
        ("belt.mass_per_length_kg_per_m", 0.10, 0.14),
    ):
        strata = sorted(int((c[key] - low) / (high - low) * 8) for c in cases)
        assert strata == list(range(8))


def test_pool_and_dask_give_identical_results(sweep_file, tmp_path):
    import distributed

    pool = run_sweep(sweep_file, tmp_path / "pool", jobs=2)
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        dask = run_sweep(sweep_file, tmp_path / "dask", client=client)
    assert _outputs(pool) == _outputs(dask)
    assert len(pool) == 24
    failed = [r for r in pool if r.error]
    assert len(failed) == 6
    assert all(r.inputs["preload.tension_n"] == 1.0e6 for r in failed)
    assert all("case" in r.error and "tiny.toml" in r.error for r in failed)
    ok = [r for r in pool if not r.error]
    for r in ok:
        assert math.isfinite(r.outputs["total_sound_power_db"])
        assert r.outputs["solver.steps"] > 0
        assert r.outputs["static_tension_n"] == pytest.approx(
            r.inputs["preload.tension_n"], rel=1e-6
        )
        # the running-tension span modes: the moving string's closed form on the run's own
        # span tension (TINY: 0.12 kg/m)
        offsets = []
        for span in ("crank->cam", "cam->crank"):
            length = r.outputs[f"span[{span}].length_mm"] * 1e-3
            c = math.sqrt(r.outputs[f"span[{span}].tension_mean_n"] / 0.12)
            v = r.outputs["belt_speed_m_per_s"]
            f1 = c / (2.0 * length) * (1.0 - v * v / (c * c))
            assert r.outputs[f"span[{span}].f1_running_hz"] == pytest.approx(f1, rel=1e-12)
            ratio = r.outputs["meshing_frequency_hz"] / f1
            offsets.append(abs(ratio - round(ratio)))
            assert r.outputs[f"span[{span}].running_mode_offset"] == pytest.approx(
                offsets[-1], rel=1e-9, abs=1e-12
            )
        assert r.outputs["min_running_mode_offset"] == pytest.approx(min(offsets), abs=1e-12)
    rows = _rows(tmp_path / "pool" / "sweep.csv")
    assert len(rows) == 24
    assert rows[0]["status"] == "ok" and rows[-1]["status"] == "failed"
    import pyarrow.parquet as pq

    table = pq.read_table(tmp_path / "dask" / "sweep.parquet")
    assert table.num_rows == 24
    assert table.column("preload.tension_n").to_pylist()[:2] == [150.0, 150.0]


def _tiny_sweep(tmp_path, body: str):
    """A simulation sweep file over the tiny drive (``body``: its tables)."""
    (tmp_path / "tiny.toml").write_text(TINY)
    path = tmp_path / "sweep.toml"
    path.write_text('base = "tiny.toml"\noutputs = "simulation"\n' + textwrap.dedent(body))
    return path


def test_cache_resumes_and_computes_a_repeated_case_once(tmp_path):
    path = _tiny_sweep(
        tmp_path,
        """
        [[parameter]]
        key = "preload.tension_n"
        values = [200.0, 300.0, 200.0, 400.0]
        """,
    )
    calls = []
    out = tmp_path / "out"
    first = run_sweep(path, out, jobs=1, progress=lambda done, total: calls.append(total))
    assert calls == [3, 3, 3]  # four cases, three distinct
    assert [r.cached for r in first] == [False] * 4
    assert first[0].outputs == first[2].outputs
    assert len(list((out / "cache").glob("*.json"))) == 3
    # an interrupted sweep: one case's result is missing; only it is computed again
    (out / "cache" / f"{first[3].hash}.json").unlink()
    calls.clear()
    second = run_sweep(path, out, jobs=1, progress=lambda done, total: calls.append(total))
    assert calls == [1]
    assert [r.cached for r in second] == [True, True, True, False]
    assert _outputs(second) == _outputs(first)
    stored = json.loads((out / "cache" / f"{first[1].hash}.json").read_text())
    assert stored["outputs"] == first[1].outputs


def test_cases_differing_in_radiation_keys_share_one_simulation(tmp_path):
    path = _tiny_sweep(
        tmp_path,
        """
        [set]
        "acoustics.rigid_plane" = true
        [[parameter]]
        key = "acoustics.strip_width_mm"
        values = [25.0, 50.0]
        [[parameter]]
        key = "acoustics.plane_gap_mm"
        values = [1.0, 3.0]
        """,
    )
    records = run_sweep(path, tmp_path / "out", jobs=1)
    assert [r.error for r in records] == [None] * 4
    # one simulation: the same wall-clock time, steps and tensions in every case
    assert len({r.outputs["solver.wall_s"] for r in records}) == 1
    levels = [r.outputs["total_sound_power_db"] for r in records]
    assert len(set(levels)) == 4  # each case's own radiation
    faces = [r.outputs["bem_faces"] for r in records]
    assert faces[2] > faces[0] and faces[3] == faces[2]  # the 50 mm strip: more faces
    # a case's outputs are those it gets alone (the shared wall-clock time aside)
    _, base = base_data(str(tmp_path / "tiny.toml"))
    base = apply_values(base, {"acoustics.rigid_plane": True})
    alone = run_task(apply_values(base, records[3].inputs), "simulation", "alone")["outputs"]
    shared = dict(records[3].outputs)
    del alone["solver.wall_s"], shared["solver.wall_s"]
    assert alone == shared
    # a strip of the belt's own width is the default strip, exactly
    default = run_task(apply_values(base, {"acoustics.plane_gap_mm": 1.0}), "simulation", "d")
    assert default["outputs"]["total_sound_power_db"] == levels[0]


def test_a_bad_value_is_recorded_not_raised(tmp_path):
    (tmp_path / "tiny.toml").write_text(TINY)
    path = tmp_path / "sweep.toml"
    path.write_text(
        'base = "tiny.toml"\noutputs = "layout"\n'
        '[[parameter]]\nkey = "preload.tension_n"\nvalues = [-5.0, 300.0]\n'
    )
    records = run_sweep(path, tmp_path / "out", jobs=1)
    assert records[0].error.endswith("preload.tension_n: must be > 0 (got -5)")
    assert records[1].error is None
    assert records[1].outputs["static_tension_n"] == pytest.approx(300.0, rel=1e-6)


def test_sweep_file_errors_name_the_key(tmp_path, cli):
    path = tmp_path / "sweep.toml"
    path.write_text(
        'base = "paper-layout-1"\nmethod = "latin-hypercube"\n'
        '[[parameter]]\nkey = "a"\nvalues = [1]\n'
    )
    with pytest.raises(ConfigError, match="samples: required for method 'latin-hypercube'"):
        load_sweep(path)
    path.write_text(
        'base = "paper-layout-1"\noutputs = "all"\n[[parameter]]\nkey = "a"\nvalues = [1]\n'
    )
    result = cli("sweep", str(path), "-o", str(tmp_path / "o"), "--quiet")
    assert result.code == 2
    assert result.err == (
        f"error: {path}: outputs: Input should be 'layout' or 'simulation' (got 'all')\n"
    )


def test_sweep_command_line(tmp_path, cli):
    path = tmp_path / "sweep.toml"
    path.write_text(
        'base = "paper-layout-1"\noutputs = "layout"\n'
        '[[parameter]]\nkey = "preload.tension_n"\nlow = 150.0\nhigh = 350.0\ncount = 3\n'
    )
    out = tmp_path / "out"
    result = cli("sweep", str(path), "-o", str(out), "--jobs", "1", "--quiet")
    assert result.code == 0, result.err
    assert result.err.startswith("3 cases (0 from the cache, 0 failed); wrote ")
    rows = _rows(out / "sweep.csv")
    assert [float(r["preload.tension_n"]) for r in rows] == [150.0, 250.0, 350.0]
    assert [float(r["static_tension_n"]) for r in rows] == pytest.approx([150, 250, 350], rel=1e-6)
    again = cli("sweep", str(path), "-o", str(out), "--jobs", "1", "--quiet")
    assert again.err.startswith("3 cases (3 from the cache, 0 failed); wrote ")


def test_sweep_command_line_on_a_scheduler(tmp_path, cli):
    import distributed

    path = tmp_path / "sweep.toml"
    path.write_text(
        'base = "paper-layout-2"\noutputs = "layout"\n'
        '[[parameter]]\nkey = "preload.tension_n"\nvalues = [150.0, 350.0]\n'
    )
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        result = cli(
            "sweep",
            str(path),
            "-o",
            str(tmp_path / "out"),
            "--quiet",
            "--scheduler",
            cluster.scheduler_address,
        )
    assert result.code == 0, result.err
    rows = _rows(tmp_path / "out" / "sweep.csv")
    assert [float(r["static_tension_n"]) for r in rows] == pytest.approx([150, 350], rel=1e-6)


def test_cases_scheduled_longest_first_by_simulated_time_and_teeth():
    # 2 + 2 revolutions at 2000 r/min of a 217-tooth belt: 0.12 s x 217 teeth; at
    # 1000 r/min twice that, so it is submitted first.
    from beltcore import load_config
    from beltcore.cases import _expected_cost

    data = load_config("paper-layout-3").model_dump(exclude_none=True)
    fast = validate_config(data)
    for pulley in data["pulley"]:
        if "drive" in pulley:
            pulley["drive"]["speed_rpm"] = 1000.0
    slow = validate_config(data)
    assert fast.belt.teeth == 217
    assert _expected_cost(fast) == pytest.approx(4 * 60.0 / 2000.0 * 217, rel=1e-12)
    assert _expected_cost(slow) == pytest.approx(2 * _expected_cost(fast), rel=1e-12)
