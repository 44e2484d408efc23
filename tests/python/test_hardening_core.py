"""Bad input refused at the door (issue 25, classes 4 and 5, the spec's decimal ranges and
the structured core error): runs sized before they start, beltcore-sim's deep JSON and
signals, and every decimal of the C++ spec range-checked. Each refusal is exit status 2
and one line naming the key, the rule and the value."""

from __future__ import annotations

import json
import signal
import subprocess
import time

import pytest
from test_cli import one_error_line, sim_executable
from test_hardening import DRIVE, check_line, edited, run_sim, sim_line, spec_file

from beltcore import _core
from beltcore.errors import from_core

# ---------------------------------------------------------------------------------------
# Class 4: runs sized before they start

# TINY records 0.05 revolutions of the crank at 200 r/min (15 ms) at 20 kHz.
FAST_RECORD = edited("sample_rate_hz = 20000.0", "sample_rate_hz = 1e7")
BIG_RECORD = edited("record_revolutions = 0.05", "record_revolutions = 10.0", FAST_RECORD)
MEMORY = (
    "simulation.memory_limit_mb: the recorded results would take about 420600 MB "
    "(3e+07 samples x 100 teeth, 239 probes); lower simulation.record_revolutions or "
    "simulation.sample_rate_hz, or raise this limit (got 4096)"
)
LONG_SETTLE = edited("settle_revolutions = 0.0", "settle_revolutions = 1000.0")
STEPS = (
    "simulation.step_limit: the run would take at least 6.0003e+06 integration steps "
    "(300.015 s simulated at steps of at most 5e-05 s); lower simulation.settle_revolutions "
    "or simulation.record_revolutions, or raise this limit (got 1e+06)"
)


def test_a_run_too_large_for_memory_is_refused_by_check_and_run(cli, write_toml, tmp_path):
    assert check_line(cli, write_toml, BIG_RECORD) == MEMORY
    out = tmp_path / "out"
    start = time.perf_counter()
    line = one_error_line(cli("run", write_toml(BIG_RECORD), "-o", str(out), "--quiet"))
    assert line.endswith(MEMORY)
    assert time.perf_counter() - start < 10.0
    assert not out.exists()


def test_the_memory_limit_is_raised_in_the_file_or_on_the_command_line(cli, write_toml):
    drive = write_toml(BIG_RECORD)
    assert cli("check", drive, "--memory-limit-mb", "5e5").code == 0
    raised = edited("[simulation]\n", "[simulation]\nmemory_limit_mb = 5e5\n", BIG_RECORD)
    assert cli("check", write_toml(raised)).code == 0
    line = one_error_line(cli("check", drive, "--memory-limit-mb", "-1"))
    assert line == f"error: {drive}: --memory-limit-mb: must be > 0 and <= 1e+09 (got -1)"


def test_a_run_of_too_many_steps_is_refused(cli, write_toml):
    assert check_line(cli, write_toml, LONG_SETTLE) == STEPS
    assert cli("check", write_toml(LONG_SETTLE), "--step-limit", "1e7").code == 0


def test_beltcore_sim_sizes_the_run_and_takes_the_limits(tmp_path):
    spec = spec_file(tmp_path, raw=lambda t: t)
    data = json.loads(spec.read_text())
    data["simulation"].update(sample_rate_hz=1e7, record_revolutions=10.0)
    spec.write_text(json.dumps(data))
    out = tmp_path / "results.h5"
    assert sim_line(run_sim(str(spec), "-o", str(out)), spec) == MEMORY
    proc = run_sim("--layout", str(spec), "--memory-limit-mb", "5e5")
    assert proc.returncode == 0, proc.stderr
    proc = run_sim("--layout", str(spec), "--memory-limit-mb", "lots")
    assert proc.returncode == 2
    assert proc.stderr.splitlines()[0] == "error: --memory-limit-mb needs a number > 0, got 'lots'"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.json"]


# The element size along the spans: 0.02 mm for strips 5.49 mm thick and 25 mm wide.
FINE_MESH = DRIVE + "[acoustics]\nelement_size_mm = 0.02\n"


def test_a_boundary_element_matrix_too_large_is_refused_before_the_run(cli, write_toml):
    assert check_line(cli, write_toml, FINE_MESH) == (
        "simulation.memory_limit_mb: the sound radiation's boundary element matrix would "
        "take about 1.42997e+11 MB (94537404 faces squared x 16 bytes); raise "
        "acoustics.element_size_mm or lower the highest analysis frequency, or raise this "
        "limit (got 4096)"
    )


def test_the_face_estimate_is_the_mesh_the_run_radiates_from(tmp_path):
    from beltcore.belt_radiation import belt_mesh, estimate_face_count, radiation_options
    from beltcore.config import parse_config, resolve_spec
    from beltcore.simulation import simulate

    config = parse_config(DRIVE + "[acoustics]\nmeshing_harmonics = 2\n")
    spec = resolve_spec(config)
    layout = json.loads(_core.analyze_layout(json.dumps(spec)))
    result = simulate(config)
    mesh = belt_mesh(result.spans, radiation_options(result).geometry)
    assert estimate_face_count(spec, config.acoustics, layout) == mesh.face_count == 164


def test_a_harmonic_phase_out_of_the_specs_range(cli, write_toml):
    text = edited("amplitude_rpm = 5.0", "amplitude_rpm = 5.0, phase_deg = 1e300")
    assert check_line(cli, write_toml, text) == (
        "pulley[0].drive.harmonics[0].phase_deg: must be <= 5.72958e+07 (got 1e+300)"
    )


def test_span_modes_beyond_those_the_layout_computes(cli, write_toml):
    text = DRIVE + "[acoustics]\nspan_modes = 50\n"
    assert check_line(cli, write_toml, text) == "acoustics.span_modes: must be <= 10 (got 50)"


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("sample_rate_hz", 1e12, "simulation.sample_rate_hz: must be <= 1e+07 (got 1e+12)"),
        (
            "record_revolutions",
            1e9,
            "simulation.record_revolutions: must be <= 1e+06 (got 1e+09)",
        ),
    ],
)
def test_beltcore_sim_refuses_what_ended_in_bad_alloc(tmp_path, key, value, message):
    spec = spec_file(tmp_path, lambda s: s["simulation"].__setitem__(key, value))
    assert sim_line(run_sim(str(spec), "-o", str(tmp_path / "results.h5")), spec) == message
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.json"]


# ---------------------------------------------------------------------------------------
# Class 5: beltcore-sim's input nesting and its output on failure and on signals


def test_beltcore_sim_refuses_deeply_nested_json(tmp_path):
    spec = tmp_path / "spec.json"
    spec.write_text("[" * 100000 + "]" * 100000)
    assert sim_line(run_sim(str(spec), "-o", str(tmp_path / "results.h5")), spec) == (
        "model spec nests arrays and objects deeper than 64 levels (a spec has 4)"
    )


def test_beltcore_sim_refuses_a_folder_as_its_output(tmp_path):
    spec = spec_file(tmp_path)
    (tmp_path / "out").mkdir()
    proc = run_sim(str(spec), "-o", str(tmp_path / "out"))
    assert sim_line(proc, spec) == f"-o: is a folder, not a file name (got '{tmp_path / 'out'}')"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "spec.json"]


@pytest.mark.parametrize(
    "sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP], ids=["SIGINT", "SIGTERM", "SIGHUP"]
)
def test_beltcore_sim_stops_on_a_signal_and_leaves_no_file(tmp_path, sig):
    # 2 crank revolutions at 200 r/min: 0.6 simulated seconds, many seconds of engine time.
    spec = spec_file(tmp_path, lambda s: s["simulation"].__setitem__("record_revolutions", 2.0))
    out = tmp_path / "results.h5"
    proc = subprocess.Popen(
        [sim_executable(), str(spec), "-o", str(out)], stderr=subprocess.PIPE, text=True
    )
    time.sleep(1.0)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 2, err
    name = signal.Signals(sig).name
    assert err.splitlines() == [f"error: {spec}: interrupted ({name}): no results written"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.json"]


def test_beltcore_sim_removes_its_temporary_file_on_a_signal_while_writing(tmp_path):
    # 0.05 crank revolutions at 500 kHz: 7,501 samples, a results file that takes seconds
    # to write; the signal comes as soon as its temporary file exists.
    spec = spec_file(tmp_path, lambda s: s["simulation"].__setitem__("sample_rate_hz", 5e5))
    out = tmp_path / "results.h5"
    tmp = tmp_path / "results.h5.tmp"
    proc = subprocess.Popen(
        [sim_executable(), str(spec), "-o", str(out)], stderr=subprocess.PIPE, text=True
    )
    while not tmp.exists() and proc.poll() is None:
        time.sleep(0.001)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert (proc.returncode, err) == (
        2,
        f"error: {spec}: interrupted by a signal: no results written\n",
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.json"]


# ---------------------------------------------------------------------------------------
# The C++ spec's decimals have ranges; its error crosses the binding as key, rule, value


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        (
            ("pulley", 1, "load_torque_n_m"),
            1e300,
            "pulley[1].load_torque_n_m: must be in [-1e+06, 1e+06] (got 1e+300)",
        ),
        (("belt", "pitch_m"), 1.0, "belt.pitch_m: must be <= 0.1 (got 1)"),
        (
            ("contact", "flank_stiffness_n_per_m"),
            1e300,
            "contact.flank_stiffness_n_per_m: must be <= 1e+12 (got 1e+300)",
        ),
        (
            ("pulley", 1, "inertia_kg_m2"),
            1e300,
            "pulley[1].inertia_kg_m2: must be <= 1e+06 (got 1e+300)",
        ),
        (("preload", "tension_n"), 1e300, "preload.tension_n: must be <= 1e+06 (got 1e+300)"),
        (
            ("simulation", "velocity_tolerance_m_per_s"),
            1e300,
            "simulation.velocity_tolerance_m_per_s: must be <= 1000 (got 1e+300)",
        ),
    ],
)
def test_beltcore_sim_refuses_decimals_out_of_range(tmp_path, path, value, message):
    def edit(spec):
        node = spec
        for part in path[:-1]:
            node = node[part]
        node[path[-1]] = value

    spec = spec_file(tmp_path, edit)
    assert sim_line(run_sim(str(spec), "-o", str(tmp_path / "results.h5")), spec) == message


def test_the_core_error_carries_key_rule_and_value():
    spec = spec_file_text(lambda s: s["pulley"][1].__setitem__("load_torque_n_m", 1e300))
    with pytest.raises(_core.InputError) as info:
        _core.normalize_spec(spec)
    error = info.value
    assert (error.key, error.rule, error.value) == (
        "pulley[1].load_torque_n_m",
        "must be in [-1e+06, 1e+06]",
        "1e+300",
    )
    converted = from_core(error, "drive.toml")
    assert (converted.key, converted.rule, converted.value) == (
        "pulley[1].load_torque_n_m",
        "must be in [-1e+06, 1e+06]",
        "1e+300",
    )
    assert (
        str(converted)
        == "drive.toml: pulley[1].load_torque_n_m: must be in [-1e+06, 1e+06] (got 1e+300)"
    )
    # A rule with ": " in it and no key: the text alone cannot tell them apart.
    with pytest.raises(_core.InputError) as info:
        _core.normalize_spec("{")
    assert info.value.key == ""
    assert info.value.rule.startswith("model spec is not valid JSON: [json.exception.parse_error")
    assert from_core(info.value, "x").key == ""


def spec_file_text(edit) -> str:
    from beltcore.config import parse_config, resolve_spec

    spec = resolve_spec(parse_config(DRIVE))
    edit(spec)
    return json.dumps(spec)


def test_the_configuration_bounds_are_the_specs():
    from beltcore import config

    limits = _core.SPEC_LIMITS
    assert config.MAX_SECTION_MM == limits["max_section_m"] * 1e3 == 100.0
    assert config.MAX_SPEED_RPM == 1e5
    assert config.SimulationConfig().memory_limit_mb == limits["default_memory_limit_mb"]
