"""The command line: check, spec, tension, layouts; exit status and one-line errors."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from drives import EXAMPLE_TOML

from beltcore.errors import ConfigError


def test_check_defaults_to_paper_layout_3(cli):
    result = cli("check")
    assert result.code == 0
    assert result.out.startswith("Layout check: paper-layout-3\n")
    assert "belt: 217 teeth, length 2066.92 mm unstretched" in result.out
    assert "static tension 350.0 N" in result.out
    assert "meshing frequency 733.3 Hz" in result.out
    # The paper's damper as a material: 0.05 N mm s/deg x 2 pi 733.3 Hz / 17.3 N mm/deg.
    assert (
        "bending damping 0.05 N mm s/deg at each hinge: a loss factor of 13.3 at the "
        "meshing frequency" in result.out
    )


def test_check_json_has_the_documented_keys(cli, write_toml):
    result = cli("check", write_toml(EXAMPLE_TOML), "--json")
    assert result.code == 0
    report = json.loads(result.out)
    for key in ("belt_length_mm", "path_length_mm", "belt_speed_m_per_s", "meshing_frequency_hz"):
        assert isinstance(report[key], float)
    for key in ("name", "pitch_diameter_mm", "wrap_deg", "teeth_in_mesh", "center_mm"):
        assert key in report["pulleys"][0]
    for key in ("from", "to", "length_mm", "tension_n", "frequencies_hz", "frequencies_moving_hz"):
        assert key in report["spans"][0]
    assert len(report["spans"][0]["frequencies_hz"]) == 10
    assert report["resonances"]
    # The slide solved the preload: the reported centre is the moved one.
    idler = report["pulleys"][2]
    assert report["preload_tension_n"] == pytest.approx(150.0, rel=1e-9)
    assert idler["center_mm"][1] == pytest.approx(225.0, abs=1e-9)  # moved along x only
    assert idler["center_mm"] == report["preload_adjustment"]["solved_center_mm"]
    # Pitch diameter z p / pi.
    assert report["pulleys"][0]["pitch_diameter_mm"] == pytest.approx(
        22 * 9.525 / 3.141592653589793
    )


def one_error_line(result, code=2):
    assert result.code == code
    assert result.out == ""
    lines = result.err.strip().splitlines()
    assert len(lines) == 1, result.err
    assert "Traceback" not in result.err
    return lines[0]


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            ("teeth = 132", "teeth = 160"),
            "belt.teeth: the belt (160 x 9.525 mm = 1524 mm) is longer than the pulley path "
            "(1239.56 mm): it would hang slack (got 160)",
        ),
        (
            ("center_mm = [-60.0, 225.0]", "center_mm = [-20.0, 30.0]"),
            "pulley[2].center_mm: pulley 'idler' overlaps pulley 'crank': centre distance must "
            "be >= the sum of their radii, 62.6649 mm (got 36.0555 mm)",
        ),
        (
            ("tension_n = 150.0", "tension_n = 150000.0"),
            "preload.tension_n: cannot be reached by moving 'idler' on its slide (+-100 mm): "
            "the static tension ranges from",
        ),
        (
            (
                'side = "back"\ncenter_mm = [-60.0, 225.0]',
                'side = "teeth"\ncenter_mm = [150.0, 225.0]',
            ),
            "pulley: the belt does not close round the pulleys in this order and with these sides:",
        ),
    ],
)
def test_infeasible_layouts_exit_2_with_one_line(cli, write_toml, edit, message):
    old, new = edit
    text = EXAMPLE_TOML.replace(old, new, 1)
    if "tension_n = 150.0" in text:  # a fixed layout: the geometry alone decides
        text = text.replace('adjust = "idler"', "")
    path = write_toml(text)
    line = one_error_line(cli("check", path))
    assert line.startswith(f"error: {path}: {message}"), line


def test_span_through_a_pulley_and_tiny_wrap(cli, write_toml):
    base = """
        [belt]
        teeth = 140
        pitch_mm = 9.525
        [[pulley]]
        name = "a"
        teeth = 48
        center_mm = [0.0, {y}]
        drive = {{ speed_rpm = 1000.0 }}
        [[pulley]]
        name = "b"
        teeth = 22
        center_mm = [500.0, 0.0]
        [[pulley]]
        name = "c"
        teeth = 22
        center_mm = [-300.0, 0.0]
    """
    line = one_error_line(cli("check", write_toml(base.format(y=-40.0))))
    assert "pulley[0].center_mm: the span from 'b' to 'c' cuts through pulley 'a'" in line
    idler = """
        [belt]
        teeth = 110
        pitch_mm = 9.525
        [[pulley]]
        name = "a"
        teeth = 30
        center_mm = [0.0, 0.0]
        drive = { speed_rpm = 1000.0 }
        [[pulley]]
        name = "b"
        teeth = 30
        center_mm = [400.0, 0.0]
        [[pulley]]
        name = "idler"
        diameter_mm = 40.0
        center_mm = [200.0, 66.9]
    """
    line = one_error_line(cli("check", write_toml(idler, "idler.toml")))
    assert "pulley[2]: wrap angle on 'idler' must be >= 1 deg (got " in line


def test_bad_input_classes_exit_2(cli, write_toml, tmp_path):
    line = one_error_line(cli("check", write_toml("[belt\nteeth = 1\n")))
    assert line.endswith(
        "drive.toml: line 1, column 6: invalid TOML: Expected ']' at the end of a table declaration"
    )
    line = one_error_line(cli("check", write_toml(EXAMPLE_TOML.replace("width_mm", "widht_mm"))))
    assert line.endswith("drive.toml: belt.widht_mm: unknown key; did you mean 'width_mm'?")
    line = one_error_line(cli("check", str(tmp_path / "missing.toml")))
    assert "missing.toml: no such file or built-in layout" in line


def test_debug_shows_the_traceback(cli, write_toml):
    with pytest.raises(ConfigError):
        cli("--debug", "check", write_toml("[belt]\nteeth = 1\n"))


def test_warning_when_geometry_disagrees_with_asked_tension(cli, write_toml):
    text = EXAMPLE_TOML.replace('adjust = "idler"', "").replace("teeth = 132", "teeth = 129")
    report = json.loads(cli("check", write_toml(text), "--json").out)
    assert any(w.startswith("preload.tension_n: the geometry gives ") for w in report["warnings"])


def test_warning_for_few_teeth_in_mesh(cli, write_toml):
    # A 20-tooth idle pulley barely deflecting a long span: a few degrees of wrap.
    text = """
        [belt]
        teeth = 136
        pitch_mm = 9.525
        [[pulley]]
        name = "a"
        teeth = 30
        center_mm = [0.0, 0.0]
        drive = { speed_rpm = 1000.0 }
        [[pulley]]
        name = "b"
        teeth = 30
        center_mm = [500.0, 0.0]
        [[pulley]]
        name = "c"
        teeth = 20
        center_mm = [250.0, 70.0]
    """
    report = json.loads(cli("check", write_toml(text), "--json").out)
    c = report["pulleys"][2]
    assert c["teeth_in_mesh"] == pytest.approx(c["wrap_deg"] / 360 * 20, rel=1e-12)
    assert c["teeth_in_mesh"] < 6
    expected = f"pulley[2]: {c['teeth_in_mesh']:.6g} teeth in mesh on 'c', fewer than 6"
    assert [w for w in report["warnings"] if w.startswith(expected)], report["warnings"]


def test_tension_from_span_frequency(cli):
    # T = rho (2 l f)^2: 0.12 kg/m, 200 mm, 125 Hz gives 300 N.
    result = cli("tension", "--span-length-mm", "200", "--frequency-hz", "125", "--json")
    assert result.code == 0
    assert json.loads(result.out)["tension_n"] == pytest.approx(300.0, rel=1e-12)
    result = cli("tension", "--span-length-mm", "200", "--frequency-hz", "250", "--mode", "2")
    assert result.out.startswith("tension 300.0 N")
    line = one_error_line(cli("tension", "--span-length-mm", "200", "--frequency-hz", "-5"))
    assert line == "error: tension: --frequency-hz: must be a finite number > 0 (got -5)"
    line = one_error_line(cli("tension", "--span-length-mm", "200"))
    assert line == (
        "error: tension: the following arguments are required: --frequency-hz (see --help)"
    )
    line = one_error_line(cli("tension", "--span-length-mm", "long", "--frequency-hz", "5"))
    assert (
        line
        == "error: tension: argument --span-length-mm: invalid float value: 'long' (see --help)"
    )
    line = one_error_line(cli("chek"))
    assert line.startswith("error: beltcore: argument COMMAND: invalid choice: 'chek'")


def test_tension_round_trips_a_checked_span(cli):
    report = json.loads(cli("check", "paper-layout-1", "--json").out)
    span = report["spans"][0]
    result = cli(
        "tension",
        "--span-length-mm",
        repr(span["length_mm"]),
        "--frequency-hz",
        repr(span["frequencies_hz"][0]),
        "--json",
    )
    assert json.loads(result.out)["tension_n"] == pytest.approx(span["tension_n"], rel=1e-12)


def test_layouts_lists_builtins(cli):
    out = cli("layouts").out.splitlines()
    assert [line.split(":")[0] for line in out] == [
        "paper-layout-1",
        "paper-layout-2",
        "paper-layout-3",
    ]


def installed_sim() -> Path:
    """The beltcore-sim the package installed beside the beltcore command."""
    return Path(sys.executable).with_name("beltcore-sim")


def sim_executable() -> str:
    """The developer build's beltcore-sim when on PATH (scripts/test.sh), else the
    package's."""
    found = shutil.which("beltcore-sim") or str(installed_sim())
    assert Path(found).exists(), "beltcore-sim is not installed: run scripts/bootstrap.sh"
    return found


def test_the_package_installs_beltcore_sim_beside_beltcore():
    proc = subprocess.run([str(installed_sim()), "--help"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("usage: beltcore-sim SPEC.json -o RESULTS.h5\n")


def test_spec_feeds_beltcore_sim_with_the_same_report(cli, tmp_path):
    spec_path = tmp_path / "drive.json"
    result = cli("spec", "paper-layout-2", "-o", str(spec_path))
    assert result.code == 0
    assert sorted(os.listdir(tmp_path)) == ["drive.json"]  # no temporary left behind
    spec = json.loads(spec_path.read_text())
    assert spec["belt"]["teeth"] == 162
    sim = subprocess.run(
        [sim_executable(), "--layout", str(spec_path)], capture_output=True, text=True
    )
    assert sim.returncode == 0, sim.stderr
    assert json.loads(sim.stdout) == json.loads(cli("check", "paper-layout-2", "--json").out)


def test_beltcore_sim_rejects_a_bad_spec(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"belt": {}}))
    out = tmp_path / "out.h5"
    sim = subprocess.run(
        [sim_executable(), str(bad), "-o", str(out)], capture_output=True, text=True
    )
    assert sim.returncode == 2
    assert sim.stderr == f"error: {bad}: belt.teeth: is required\n"
    assert not out.exists()


def test_spec_to_missing_folder_writes_nothing(cli, tmp_path):
    target = tmp_path / "no" / "drive.json"
    line = one_error_line(cli("spec", "paper-layout-1", "-o", str(target)))
    assert line == f"error: {target}: -o: its folder does not exist"
    assert not (tmp_path / "no").exists()


def test_console_script_exit_status_and_no_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[belt]\nteeth = -1\npitch_mm = 9.525\n")
    exe = Path(sys.executable).with_name("beltcore")
    proc = subprocess.run([str(exe), "check", str(bad)], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr == f"error: {bad}: belt.teeth: must be > 2 (got -1)\n"


def test_a_closed_output_pipe_ends_the_command_quietly():
    # `beltcore check | head`: the reader leaves before the command writes; it stops with
    # SIGPIPE's status and nothing on stderr (no "internal error")
    exe = Path(sys.executable).with_name("beltcore")
    proc = subprocess.Popen(
        [str(exe), "check", "paper-layout-3"], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    proc.stdout.close()  # before the command has imported its modules
    err = proc.stderr.read()
    proc.wait(timeout=60)
    proc.stderr.close()
    assert (proc.returncode, err) == (141, b"")
