"""Bad input refused at the door (issue 25, classes 1, 2, 3 and 6): integers past 32 bits,
inf and nan, inputs that used to end in an internal error, and outputs checked before
any simulation. Each refusal is exit status 2 and one line naming the key."""

from __future__ import annotations

import json
import subprocess
import time

import pytest
from drives import TINY
from test_cli import one_error_line, sim_executable

from beltcore.config import parse_config, resolve_spec

# TINY with a speed and a torque harmonic, so every kind of key has a place to go.
DRIVE = TINY.replace(
    "drive = { speed_rpm = 200.0 }",
    "drive = { speed_rpm = 200.0, harmonics = [{ order = 2, amplitude_rpm = 5.0 }] }",
).replace(
    "load = { torque_nm = 5.0 }",
    "load = { torque_nm = 5.0, harmonics = [{ order = 2, amplitude_nm = 1.0 }] }",
)
assert DRIVE.count("harmonics") == 2


def edited(old: str, new: str, text: str = DRIVE) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def check_line(cli, write_toml, text: str) -> str:
    path = write_toml(text)
    line = one_error_line(cli("check", path))
    prefix = f"error: {path}: "
    assert line.startswith(prefix), line
    return line.removeprefix(prefix)


def run_sim(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sim_executable(), *args], capture_output=True, text=True)


def spec_file(tmp_path, edit=None, raw=None):
    """The drive's resolved spec as a beltcore-sim input, changed by `edit` (on the mapping)
    and `raw` (on the JSON text)."""
    spec = resolve_spec(parse_config(DRIVE))
    if edit:
        edit(spec)
    text = json.dumps(spec)
    if raw:
        text = raw(text)
    path = tmp_path / "spec.json"
    path.write_text(text)
    return path


def sim_line(proc: subprocess.CompletedProcess, spec) -> str:
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    prefix = f"error: {spec}: "
    assert lines[0].startswith(prefix), lines[0]
    return lines[0].removeprefix(prefix)


# ---------------------------------------------------------------------------------------
# Class 1: integers past 32 bits


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (("teeth = 100", "teeth = 4294967412"), "belt.teeth: must be <= 10000 (got 4294967412)"),
        (
            ("teeth = 22", "teeth = 1000000000000"),
            "pulley[0].teeth: must be <= 10000 (got 1000000000000)",
        ),
        (
            ("order = 2, amplitude_rpm", "order = 4294967298, amplitude_rpm"),
            "pulley[0].drive.harmonics[0].order: must be <= 1000 (got 4294967298)",
        ),
        (
            ("order = 2, amplitude_nm", "order = 1099511627776, amplitude_nm"),
            "pulley[1].load.harmonics[0].order: must be <= 1000 (got 1099511627776)",
        ),
    ],
)
def test_large_integers_are_refused_in_the_configuration(cli, write_toml, edit, message):
    assert check_line(cli, write_toml, edited(*edit)) == message


def _set(*path_and_value):
    *path, value = path_and_value

    def edit(spec):
        node = spec
        for part in path[:-1]:
            node = node[part]
        node[path[-1]] = value

    return edit


@pytest.mark.parametrize(
    ("path", "message"),
    [
        (("belt", "teeth", 4294967412), "belt.teeth: must be <= 10000 (got 4294967412)"),
        (("belt", "teeth", -(2**40)), "belt.teeth: must be >= 3 (got -1099511627776)"),
        (
            ("pulley", 0, "teeth", 10**12),
            "pulley[0].teeth: must be <= 10000 (got 1000000000000)",
        ),
        (
            ("pulley", 0, "teeth", 2**64 - 1),
            "pulley[0].teeth: must be <= 10000 (got 18446744073709551615)",
        ),
        (
            ("pulley", 0, "drive_harmonics", 0, "order", 2**32 + 2),
            "pulley[0].drive_harmonics[0].order: must be <= 1000 (got 4294967298)",
        ),
        (
            ("simulation", "max_order", 2**32 + 2),
            "simulation.max_order: must be in 1..5 (got 4294967298)",
        ),
    ],
)
def test_large_integers_are_refused_by_beltcore_sim(tmp_path, path, message):
    spec = spec_file(tmp_path, _set(*path))
    assert sim_line(run_sim("--layout", str(spec)), spec) == message


# ---------------------------------------------------------------------------------------
# Class 2: inf and nan


def _in_table(table: str, line: str) -> tuple[str, str]:
    return (f"[{table}]\n", f"[{table}]\n{line}\n")


# (key as the message names it, how to put the value {v} into DRIVE)
NON_FINITE = [
    ("belt.pitch_mm", ("pitch_mm = 9.525", "pitch_mm = {v}")),
    ("belt.width_mm", _in_table("belt", "width_mm = {v}")),
    ("belt.mass_per_length_kg_per_m", _in_table("belt", "mass_per_length_kg_per_m = {v}")),
    ("belt.cord_stiffness_n", _in_table("belt", "cord_stiffness_n = {v}")),
    (
        "belt.bending_stiffness_nmm_per_deg",
        _in_table("belt", "bending_stiffness_nmm_per_deg = {v}"),
    ),
    ("belt.cord_damping_ns_per_m", _in_table("belt", "cord_damping_ns_per_m = {v}")),
    ("belt.fulcrum_offset_mm", _in_table("belt", "fulcrum_offset_mm = {v}")),
    ("pulley[0].center_mm[0]", ("center_mm = [0.0, 0.0]", "center_mm = [{v}, 0.0]")),
    ("pulley[0].drive.speed_rpm", ("speed_rpm = 200.0", "speed_rpm = {v}")),
    ("pulley[0].drive.harmonics[0].amplitude_rpm", ("amplitude_rpm = 5.0", "amplitude_rpm = {v}")),
    (
        "pulley[1].slide_direction[0]",
        ("slide_direction = [0.0, 1.0]", "slide_direction = [{v}, 1.0]"),
    ),
    ("pulley[1].slide_travel_mm", ("slide_travel_mm = 50.0", "slide_travel_mm = {v}")),
    ("pulley[1].load.torque_nm", ("torque_nm = 5.0", "torque_nm = {v}")),
    ("pulley[1].load.harmonics[0].amplitude_nm", ("amplitude_nm = 1.0", "amplitude_nm = {v}")),
    ("preload.tension_n", ("tension_n = 300.0", "tension_n = {v}")),
    (
        "contact.flank_stiffness_n_per_m",
        ("[simulation]", "[contact]\nflank_stiffness_n_per_m = {v}\n[simulation]"),
    ),
    (
        "contact.friction_coefficient",
        ("[simulation]", "[contact]\nfriction_coefficient = {v}\n[simulation]"),
    ),
    ("simulation.settle_revolutions", ("settle_revolutions = 0.0", "settle_revolutions = {v}")),
    ("simulation.absolute_tolerance_mm", _in_table("simulation", "absolute_tolerance_mm = {v}")),
    ("acoustics.probe_spacing_mm", ("", "[acoustics]\nprobe_spacing_mm = {v}\n")),
    ("acoustics.rotation_orders[0]", ("", "[acoustics]\nrotation_orders = [{v}]\n")),
    ("acoustics.frequencies_hz[0]", ("", "[acoustics]\nfrequencies_hz = [{v}]\n")),
]


@pytest.mark.parametrize("value", ["inf", "nan", "-inf"])
@pytest.mark.parametrize(("key", "where"), NON_FINITE, ids=[k for k, _ in NON_FINITE])
def test_inf_and_nan_are_refused_naming_the_key(cli, write_toml, key, where, value):
    old, new = where
    text = DRIVE + new.format(v=value) if not old else edited(old, new.format(v=value))
    assert check_line(cli, write_toml, text) == f"{key}: must be finite (got {value})"


@pytest.mark.parametrize(
    ("path", "token", "message"),
    [
        (("belt", "pitch_m"), "Infinity", "belt.pitch_m: must be finite (got Infinity)"),
        (("belt", "pitch_m"), "1e400", "belt.pitch_m: must be finite (got 1e400)"),
        (
            ("pulley", 1, "load_torque_n_m"),
            "NaN",
            "pulley[1].load_torque_n_m: must be finite (got NaN)",
        ),
        (
            ("preload", "tension_n"),
            "-Infinity",
            "preload.tension_n: must be finite (got -Infinity)",
        ),
        (
            ("pulley", 0, "center_m", 0),
            "NaN",
            "pulley[0].center_m: must be an array of two finite numbers [x, y] (got [NaN,0.0])",
        ),
    ],
)
def test_inf_and_nan_are_refused_by_beltcore_sim(tmp_path, path, token, message):
    spec = spec_file(tmp_path, _set(*path, 12345.678), lambda t: t.replace("12345.678", token))
    assert sim_line(run_sim("--layout", str(spec)), spec) == message


# ---------------------------------------------------------------------------------------
# Class 3: bad input that ended in an internal error

PLAIN_DRIVER = edited('name = "crank"\nteeth = 22', 'name = "crank"\ndiameter_mm = 66.7')


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            ("record_revolutions = 0.05", "record_revolutions = inf"),
            "simulation.record_revolutions: must be finite (got inf)",
        ),
        (
            ("sample_rate_hz = 20000.0", "sample_rate_hz = inf"),
            "simulation.sample_rate_hz: must be finite (got inf)",
        ),
        (("pitch_mm = 9.525", "pitch_mm = 1e300"), "belt.pitch_mm: must be <= 100 (got 1e+300)"),
        (
            ("center_mm = [0.0, 0.0]", "center_mm = [1e300, 0.0]"),
            "pulley[0].center_mm[0]: must be <= 100000 (got 1e+300)",
        ),
        (
            ("speed_rpm = 200.0", "speed_rpm = 1e300"),
            "pulley[0].drive.speed_rpm: must be <= 100000 (got 1e+300)",
        ),
        (  # found by the property test: the layout stage's wave speeds became NaN
            ("[belt]\n", "[belt]\nmass_per_length_kg_per_m = 2.2250738585e-313\n"),
            "belt.mass_per_length_kg_per_m: must be >= 1e-09 (got 2.22507e-313)",
        ),
        (  # found by the property test: the revolution frequency underflowed to 0 Hz
            ("speed_rpm = 200.0", "speed_rpm = 5e-324"),
            "pulley[0].drive.speed_rpm: must be >= 0.001 (got 4.94066e-324)",
        ),
        (
            ("[simulation]", "[contact]\nradial_damping_ns_per_mm = 1e306\n[simulation]"),
            "contact.radial_damping_ns_per_mm: must be <= 1e+06 (got 1e+306)",
        ),
        (
            ('name = "crank"', 'name = "cr\\u0000ank"'),
            "pulley[0].name: must not contain control characters (got 'cr\\x00ank')",
        ),
    ],
)
def test_values_that_broke_the_engine_are_refused(cli, write_toml, edit, message):
    assert check_line(cli, write_toml, edited(*edit)) == message


def test_a_plain_pulley_as_the_driver_is_a_layout_error(cli, write_toml):
    # Its meshing frequency comes from the layout stage, run while the spec is resolved.
    assert check_line(cli, write_toml, PLAIN_DRIVER) == (
        "preload.tension_n: cannot be reached by moving 'cam' on its slide (+-50 mm): no "
        "position in it gives a feasible belt path (got 300 N)"
    )


def test_a_deeply_nested_toml_array(cli, write_toml):
    text = DRIVE + "[acoustics]\nrotation_orders = " + "[" * 100000 + "]" * 100000 + "\n"
    assert check_line(cli, write_toml, text) == "invalid TOML: arrays or tables nested too deeply"


def test_tension_mode_out_of_range(cli):
    args = ("tension", "--span-length-mm", "200", "--frequency-hz", "100")
    line = one_error_line(cli(*args, "--mode", str(10**20)))
    assert line == "error: tension: --mode: must be <= 1000 (got 100000000000000000000)"
    line = one_error_line(cli("tension", "--span-length-mm", "200", "--frequency-hz", "1e300"))
    assert line == "error: tension: --frequency-hz: must be <= 1e+06 (got 1e+300)"


SWEEP = b'base = "base.toml"\n[[parameter]]\nkey = "preload.tension_n"\nvalues = [300.0]\n'


def test_sweep_file_not_utf8_or_with_a_bad_base(cli, tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_bytes(b'base = "\xff"\n')
    out = str(tmp_path / "out")
    line = one_error_line(cli("sweep", str(path), "-o", out, "--quiet"))
    assert line.startswith(f"error: {path}: cannot read the file: 'utf-8' codec"), line
    path.write_bytes(SWEEP)
    (tmp_path / "base.toml").write_text("[belt\n")
    line = one_error_line(cli("sweep", str(path), "-o", out, "--quiet"))
    assert line == (
        f"error: {tmp_path / 'base.toml'}: line 1, column 6: invalid TOML: "
        "Expected ']' at the end of a table declaration"
    )


@pytest.mark.parametrize("command", ["run", "spec", "sweep", "validate"])
def test_output_below_a_file_or_in_an_unwritable_folder(cli, write_toml, tmp_path, command):
    drive = write_toml(DRIVE)
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    (tmp_path / "sweep.toml").write_bytes(SWEEP.replace(b"base.toml", drive.encode()))
    first = {
        "run": ["run", drive, "--quiet", "--no-report"],
        "spec": ["spec", drive],
        "sweep": ["sweep", str(tmp_path / "sweep.toml"), "--quiet"],
        "validate": [
            "validate",
            "--cases",
            "L3-350N-2000rpm",
            "--record-revolutions",
            "0.01",
            "--quiet",
        ],
    }[command]
    target = blocker / "out"
    line = one_error_line(cli(*first, "-o", str(target)))
    assert line == f"error: {target}: -o: '{blocker}' is a file, not a folder"
    target = "/proc/beltcore-out"
    line = one_error_line(cli(*first, "-o", target))
    assert line.startswith(f"error: {target}: -o: cannot write in '/proc' ("), line


def test_init_into_an_unwritable_folder(cli):
    line = one_error_line(cli("init", "/proc/drive.toml"))
    assert line.startswith("error: /proc/drive.toml: init: cannot write in '/proc' ("), line


# ---------------------------------------------------------------------------------------
# Class 6: outputs and values checked before simulating


def test_summary_json_folder_checked_before_the_run(cli, write_toml, tmp_path):
    target = tmp_path / "no" / "summary.json"
    out = tmp_path / "out"
    result = cli("run", write_toml(DRIVE), "-o", str(out), "--quiet", "--summary-json", str(target))
    assert one_error_line(result) == f"error: {target}: --summary-json: its folder does not exist"
    assert not out.exists()


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ("strip_thickness_mm = inf", "acoustics.strip_thickness_mm: must be finite (got inf)"),
        ("strip_width_mm = nan", "acoustics.strip_width_mm: must be finite (got nan)"),
        ("plane_gap_mm = inf", "acoustics.plane_gap_mm: must be finite (got inf)"),
        ("element_size_mm = inf", "acoustics.element_size_mm: must be finite (got inf)"),
    ],
)
def test_radiation_values_checked_before_the_run(cli, write_toml, tmp_path, line, message):
    drive = write_toml(DRIVE + f"[acoustics]\nrigid_plane = true\n{line}\n")
    out = tmp_path / "out"
    error = one_error_line(cli("run", drive, "-o", str(out), "--quiet", "--no-report"))
    assert error == f"error: {drive}: {message}"
    assert not out.exists()


def test_a_nul_in_a_name_is_refused_before_the_run(cli, write_toml, tmp_path):
    drive = write_toml(edited('name = "crank"', 'name = "cr\\u0000ank"'))
    out = tmp_path / "out"
    error = one_error_line(cli("run", drive, "-o", str(out), "--quiet", "--no-report"))
    assert error.endswith("pulley[0].name: must not contain control characters (got 'cr\\x00ank')")
    assert not out.exists()


def _long_run(spec):
    # 20 crank revolutions at 200 r/min: six simulated seconds, minutes of engine time.
    spec["simulation"]["record_revolutions"] = 20.0


def test_beltcore_sim_checks_its_output_before_simulating(tmp_path):
    spec = spec_file(tmp_path, _long_run)
    target = tmp_path / "no" / "results.h5"
    start = time.perf_counter()
    proc = run_sim(str(spec), "-o", str(target))
    assert sim_line(proc, spec) == f"-o: its folder does not exist (got '{target}')"
    proc = run_sim(str(spec), "-o", "/proc/beltcore-results.h5")
    assert sim_line(proc, spec).startswith("-o: cannot write in '/proc' (")
    assert time.perf_counter() - start < 30.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.json"]


def test_beltcore_sim_refuses_a_nul_in_a_name(tmp_path):
    spec = spec_file(tmp_path, _set("pulley", 0, "name", "cr\u0000ank"))
    proc = run_sim(str(spec), "-o", str(tmp_path / "results.h5"))
    message = "pulley[0].name: must not contain control characters (got 'cr\\x00ank')"
    assert sim_line(proc, spec) == message
    assert not (tmp_path / "results.h5").exists()
