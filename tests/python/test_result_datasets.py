"""The results' datasets, described once in the engine (result_datasets.hpp): the files both
writers make hold exactly those, with the table's shapes and element types, and the page
docs/results.md lists them as the table says."""

from __future__ import annotations

import importlib.util
import json
import subprocess

import h5py
import numpy as np
import pytest
from drives import REPO, SMALL
from test_cli import sim_executable

import beltcore
from beltcore import _core
from beltcore.simulation import DATASETS, simulate


def _results_doc():
    spec = importlib.util.spec_from_file_location(
        "results_doc", REPO / "scripts" / "results_doc.py"
    )
    module = importlib.util.module_from_spec(spec)
    import sys

    sys.path.insert(0, str(REPO / "scripts"))
    try:
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(REPO / "scripts"))
    return module


def test_results_page_is_current():
    doc = _results_doc()
    page = doc.PAGE.read_text(encoding="utf-8")
    assert page == doc.page_text(page), "run: .venv/bin/python scripts/results_doc.py"
    # one row per dataset of the table, in its order, then one per solver statistic
    rows = [line for line in page.split("\n") if line.startswith("| `")]
    names = [s["name"] for s in _core.solver_statistics()]
    assert [row.split("`")[1] for row in rows] == [d["path"] for d in DATASETS] + names


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """The small drive's results as beltcore-sim and the Python package write them."""
    tmp = tmp_path_factory.mktemp("datasets")
    result = simulate(beltcore.parse_config(SMALL, "small.toml"))
    spec_path = tmp / "small.json"
    spec_path.write_text(json.dumps(result.spec))
    proc = subprocess.run(
        [sim_executable(), str(spec_path), "-o", str(tmp / "sim.h5")],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    result.save(tmp / "python.h5")
    return result, [tmp / "sim.h5", tmp / "python.h5"]


@pytest.mark.parametrize("writer", [0, 1], ids=["beltcore-sim", "python"])
def test_files_hold_the_solver_statistics_the_page_lists(files, writer):
    result, paths = files
    names = [s["name"] for s in _core.solver_statistics()]
    assert list(result.solver) == names
    with h5py.File(paths[writer]) as f:
        solver = json.loads(f.attrs["solver_json"])
    assert sorted(solver) == sorted(names)  # beltcore-sim's JSON object sorts its keys
    kinds = {"int": int, "float": float, "bool": bool}
    assert [type(solver[n]) for n in names] == [kinds[s["type"]] for s in _core.solver_statistics()]


@pytest.mark.parametrize("writer", [0, 1], ids=["beltcore-sim", "python"])
def test_files_hold_the_tables_datasets(files, writer):
    result, paths = files
    with h5py.File(paths[writer]) as f:
        stored: list[str] = []
        f.visit(lambda name: stored.append(name) if isinstance(f[name], h5py.Dataset) else None)
        spans = len(f["spans"])
        sizes = {
            "samples": result.time_s.size,
            "teeth": 100,
            "pulleys": 2,
            "onsets": result.onset_time_s.size,
            "frequencies": result.analysis_frequencies_hz.size,
        }
        expected = []
        for d in DATASETS:
            for i in range(spans) if d["kind"] == "span" else [None]:
                path = d["path"].replace("<i>", str(i))
                expected.append(path)
                if i is not None:
                    sizes["probes"] = result.spans[i].position_m.size
                shape = tuple(int(a) if a.isdigit() else sizes[a] for a in d["axes"])
                assert f[path].shape == shape, path
                dtype = "float64" if d["dtype"] == "complex128" else d["dtype"]
                assert f[path].dtype == np.dtype(dtype), path
        assert sorted(stored) == sorted(expected)
    assert result.onset_time_s.size > 0  # the onset record is not empty here
