"""The run report: files, figures rendered in headless Chromium, resonance map against the
closed form of the moving string, the preload advice against the layout stage, the CLI."""

from __future__ import annotations

import base64
import math
import re
import shutil
import subprocess

import numpy as np
import pytest
from drives import SMALL

import beltcore
from beltcore.advice import TARGET_SEPARATION, campbell_map, design_advice, with_preload
from beltcore.cli import build_parser, run_writes_report
from beltcore.report import FIGURES, transmission_error
from beltcore.simulation import load_result

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def small_report(tmp_path_factory):
    """`beltcore run small.toml --report --quiet`: results.h5, report.html, figures."""
    from beltcore.cli import main

    folder = tmp_path_factory.mktemp("report")
    config = folder / "small.toml"
    config.write_text(SMALL, encoding="utf-8")
    out = folder / "out"
    assert main(["run", str(config), "-o", str(out), "--report", "--quiet"]) == 0
    return out


@pytest.fixture(scope="module")
def small_config():
    return beltcore.parse_config(SMALL, "small.toml")


def test_report_writes_the_page_and_every_figure(small_report):
    page = (small_report / "report.html").read_text(encoding="utf-8")
    folder = small_report / "report_figures"
    names = [f"fig{i + 1}-{key}.png" for i, (key, _) in enumerate(FIGURES)]
    assert sorted(p.name for p in folder.iterdir()) == sorted(names)
    embedded = re.findall(r"src='data:image/png;base64,([A-Za-z0-9+/=]+)'", page)
    assert len(embedded) == len(FIGURES) == 7
    for name, data in zip(names, embedded, strict=True):
        png = base64.b64decode(data)
        assert png.startswith(PNG_MAGIC)
        assert png == (folder / name).read_bytes(), name  # the same figure, embedded
    # Self-contained: no reference to another file or the network.
    assert not re.search(r"(src|href)=['\"](?!data:)", page)
    for heading in ("Geometry", "Span tensions", "Sound power", "Design advice"):
        assert f"<h2>{heading}" in page
    assert "Solver statistics" in page and "Input configuration" in page
    # the engagement impacts: the crank's strikes from the results file, beside eq. 1
    from beltcore.simulation import load_result, summarize

    result = load_result(small_report / "results.h5")
    crank = summarize(result, beltcore.check_layout(beltcore.parse_config(SMALL, "s.toml")))
    crank = crank["pulleys"][0]
    row = (
        f"<tr><td>crank</td><td>{crank['impacts_per_tooth_passage']:.2f}</td>"
        f"<td>{crank['impact_speed_median_mm_per_s']:.2f}</td>"
        f"<td>{crank['impact_speed_max_mm_per_s']:.2f}</td>"
        f"<td>{crank['impact_speed_eq1_mm_per_s']:.2f}</td></tr>"
    )
    assert "<h2>Engagement impacts" in page and row in page
    assert "name = &quot;crank&quot;" in page  # the configuration as given (escaped)
    assert not [p for p in small_report.iterdir() if p.name.startswith(".")]  # no temporaries


def test_report_is_the_same_bit_for_bit_when_written_again(small_report, tmp_path):
    from beltcore.cli import main

    assert main(["report", str(small_report / "results.h5"), "-o", str(tmp_path / "r.html")]) == 0
    first = (small_report / "report.html").read_bytes()
    assert (tmp_path / "r.html").read_bytes() == first
    for png in (small_report / "report_figures").iterdir():
        assert (tmp_path / "r_figures" / png.name).read_bytes() == png.read_bytes()


# An inline script that, once the page has loaded, writes how many images decoded and how
# many errors were raised into the DOM, which --dump-dom returns.
RENDER_PROBE = """<script>
window.__errors = [];
window.addEventListener('error', e => window.__errors.push(String(e.message || e)), true);
window.addEventListener('load', () => {
  const images = Array.from(document.images);
  const decoded = images.filter(i => i.complete && i.naturalWidth > 0).length;
  const marker = document.createElement('div');
  marker.id = 'render-check';
  marker.textContent = 'images ' + decoded + '/' + images.length +
      ' errors ' + window.__errors.length;
  document.body.appendChild(marker);
});
</script>"""


def _chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.mark.skipif(_chromium() is None, reason="chromium is not installed (scripts/bootstrap.sh)")
def test_report_renders_in_headless_chromium(small_report, tmp_path):
    # A copy alone in another folder: the page must not need its figure folder.
    page = (small_report / "report.html").read_text(encoding="utf-8")
    check = tmp_path / "alone" / "check.html"
    check.parent.mkdir()
    check.write_text(page.replace("<head>", "<head>" + RENDER_PROBE, 1), encoding="utf-8")
    common = [
        _chromium(),
        "--headless",
        "--disable-gpu",
        "--no-sandbox",
        f"--user-data-dir={tmp_path / 'profile'}",
        "--virtual-time-budget=5000",
    ]
    dom = subprocess.run(
        [*common, "--enable-logging=stderr", "--v=0", "--dump-dom", check.as_uri()],
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    marker = re.search(r'id="render-check">([^<]*)<', dom.stdout)
    assert marker is not None, dom.stderr[-2000:]
    assert marker.group(1) == "images 7/7 errors 0"
    console = [line for line in dom.stderr.splitlines() if ":CONSOLE" in line]
    assert console == []
    # The screenshot stays in the test's temporary folder as an artefact.
    shot = tmp_path / "report.png"
    subprocess.run(
        [*common, "--window-size=1200,4000", f"--screenshot={shot}", check.as_uri()],
        capture_output=True,
        timeout=60,
        check=True,
    )
    data = shot.read_bytes()
    assert data.startswith(PNG_MAGIC)
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert (width, height) == (1200, 4000)


def test_campbell_crossings_match_the_moving_string_closed_form(small_config):
    """k z n / 60 = m f1(v) with f1(v) = (c / 2 l)(1 - v^2 / c^2), v = z p n / 60,
    c = sqrt(T / rho): a quadratic in the speed n, solved here independently."""
    layout = beltcore.check_layout(small_config)
    cmap = campbell_map(small_config, orders=3)
    z, pitch = 22, 9.525e-3
    rho = 0.12
    spans = {f"{s['from']}->{s['to']}": s for s in layout["spans"]}
    assert cmap.crossings
    for c in cmap.crossings:
        span = spans[c.span]
        wave = math.sqrt(span["tension_n"] / rho)
        f1 = wave / (2 * span["length_mm"] * 1e-3)
        a = z / 60.0
        q = c.mode * f1 * (a * pitch / wave) ** 2
        n = (-c.order * a + math.sqrt((c.order * a) ** 2 + 4 * q * c.mode * f1)) / (2 * q)
        assert c.speed_rpm == pytest.approx(n, rel=1e-5), c
        assert c.frequency_hz == pytest.approx(c.order * z * n / 60.0, rel=1e-5)
    # Every pair that meets below 400 r/min is found once: modes 1-10 of two spans and three
    # orders give 2 x 10 x 3 pairs, each with one root of the quadratic.
    found = {(c.span, c.mode, c.order) for c in cmap.crossings}
    assert len(found) == len(cmap.crossings)
    first = next(c for c in cmap.crossings if (c.span, c.mode, c.order) == ("crank->cam", 1, 1))
    assert first.speed_rpm == pytest.approx(210.41, abs=0.01)


def test_design_advice_moves_the_mode_to_15_percent(small_config):
    layout = beltcore.check_layout(small_config)
    advice = design_advice(small_config, layout, orders=1)
    # The layout stage flags crank->cam mode 1 at +5.2 % of the 73.3 Hz meshing frequency.
    assert [(a["span"], a["mode"], a["order"]) for a in advice] == [("crank->cam", 1, 1)]
    entry = advice[0]
    resonance = next(r for r in layout["resonances"] if r["span"] == "crank->cam")
    assert entry["separation_pct"] == pytest.approx(resonance["separation_percent"], rel=1e-12)
    raise_, lower = entry["options"]
    assert (raise_["direction"], lower["direction"]) == ("raise", "lower")
    assert raise_["preload_n"] > 300.0 > lower["preload_n"]
    for option, target in ((raise_, TARGET_SEPARATION), (lower, -TARGET_SEPARATION)):
        # Checked on the layout stage itself and on the string formula of the new tension.
        again = beltcore.check_layout(with_preload(small_config, option["preload_n"]))
        span = again["spans"][0]
        forcing = entry["forcing_hz"]
        assert span["frequencies_moving_hz"][0] == pytest.approx(forcing * (1 + target), rel=2e-4)
        wave = math.sqrt(span["tension_n"] / 0.12)
        v = again["belt_speed_m_per_s"]
        closed = wave / (2 * span["length_mm"] * 1e-3) * (1 - v**2 / wave**2)
        assert option["mode_hz"] == pytest.approx(closed, rel=1e-9)
        assert option["change_n"] == pytest.approx(option["preload_n"] - 300.0, abs=0.02)
        assert option["adjuster"] == "cam" and option["setting_unit"] == "mm"
    assert raise_["conflicts"] == []


def test_design_advice_without_an_adjusting_pulley_says_so(small_config):
    fixed = small_config.model_copy(
        update={"preload": small_config.preload.model_copy(update={"adjust": None})}
    )
    layout = beltcore.check_layout(small_config)
    advice = design_advice(fixed, layout, orders=1)
    assert advice[0]["options"][0]["reason"].startswith("no pulley sets the preload")


def test_transmission_error_of_the_driver_is_zero(small_report):
    result = load_result(small_report / "results.h5")
    layout = beltcore.check_layout(beltcore.parse_config(SMALL, "small.toml"))
    te = {t["name"]: t for t in transmission_error(result, layout)}
    assert te["crank"]["p2p_deg"] == 0.0
    assert abs(te["cam"]["ratio"]) == pytest.approx(22 / 48, rel=1e-12)
    assert 0.0 < te["cam"]["p2p_deg"] < 5.0


def test_run_writes_the_report_by_default_only_without_a_configuration():
    parser = build_parser()
    assert run_writes_report(parser.parse_args(["run"]))
    assert not run_writes_report(parser.parse_args(["run", "paper-layout-1"]))
    assert run_writes_report(parser.parse_args(["run", "paper-layout-1", "--report"]))
    assert not run_writes_report(parser.parse_args(["run", "--no-report"]))


def test_report_errors_are_one_line(cli, tmp_path, small_report):
    result = cli("report", str(tmp_path / "missing.h5"))
    assert (result.code, result.err) == (
        2,
        f"error: {tmp_path / 'missing.h5'}: no such results file\n",
    )
    bad = tmp_path / "bad.h5"
    bad.write_text("not hdf5", encoding="utf-8")
    result = cli("report", str(bad))
    assert result.code == 2 and result.err.startswith(f"error: {bad}: not a beltcore results file")
    result = cli("report", str(small_report / "results.h5"), "-o", str(tmp_path / "r.txt"))
    assert (result.code, result.err) == (
        2,
        f"error: {tmp_path / 'r.txt'}: -o: the report's file name must end in .html\n",
    )


@pytest.mark.parametrize(
    "command", ["check", "spec", "tension", "run", "report", "init", "layouts"]
)
def test_every_command_help_has_examples(cli, command):
    result = cli(command, "--help")
    assert result.code == 0
    assert "examples:\n  beltcore " in result.out


def test_the_top_level_help_has_examples(cli):
    result = cli("--help")
    assert result.code == 0
    assert "examples:\n  beltcore init my-drive.toml" in result.out


def test_init_writes_a_starter_that_loads_and_checks(cli, tmp_path):
    path = tmp_path / "my-drive.toml"
    result = cli("init", str(path))
    assert result.code == 0
    text = path.read_text(encoding="utf-8")
    assert "beltcore check my-drive.toml" in text
    config = beltcore.load_config(path)
    layout = beltcore.check_layout(config, str(path))
    assert layout["preload_tension_n"] == pytest.approx(250.0, rel=1e-9)
    assert [p["name"] for p in layout["pulleys"]] == ["crank", "cam", "idler"]
    # A starter a new user runs first: short simulation settings.
    assert config.simulation.record_revolutions == 0.5
    again = cli("init", str(path))
    assert (again.code, again.err) == (
        2,
        f"error: {path}: init: the file exists; pass --force to overwrite it\n",
    )
    path.write_text("edited", encoding="utf-8")
    assert cli("init", str(path), "--force").code == 0
    assert path.read_text(encoding="utf-8") == text
    bad = cli("init", str(tmp_path / "drive.txt"))
    assert bad.err == f"error: {tmp_path / 'drive.txt'}: init: the file name must end in .toml\n"


def test_report_of_a_result_without_configuration_text_names_it(small_config, tmp_path):
    from beltcore.errors import ConfigError
    from beltcore.pipeline import run_of_result
    from beltcore.simulation import Result

    empty = Result(
        arrays={},
        spec={},
        config_toml="",
        solver={},
        settle_s=0.0,
        static_tension_n=0.0,
        analysis_frequencies_hz=np.zeros(0),
    )
    with pytest.raises(ConfigError) as info:
        run_of_result(empty)
    assert str(info.value) == (
        "report: config_toml: the result carries no configuration text; give the drive it "
        "ran (beltcore report --config FILE, or config= in Python)"
    )


def test_advised_preloads_are_re_run_when_cheap(small_report):
    page = (small_report / "report.html").read_text(encoding="utf-8")
    assert "predicted by running the drive again (2 runs, same settings" in page
    # crank->cam mode 1 raised to +15 %: a change in dB is shown, not a dash.
    row = re.search(r"<td>raise</td><td>351\.86</td>.*?</tr>", page).group(0)
    cells = re.findall(r"<td>([^<]*)</td>", row)
    assert float(cells[5]) == pytest.approx(float(cells[6]))  # one analysis frequency
    assert -60.0 < float(cells[5]) < 60.0


def test_advice_is_not_re_run_beyond_the_budget(small_report, small_config):
    import dataclasses

    from beltcore.advice import rerun_advice
    from beltcore.pipeline import run_of_result

    run = run_of_result(load_result(small_report / "results.h5"))
    advice = design_advice(small_config, run.layout, orders=1)

    class Sound:
        bem_s = np.array([0.5])

    run.result.solver["wall_s"] = 2.0
    note = rerun_advice(dataclasses.replace(run, sound=Sound()), advice, budget_s=4.0)
    assert note == (
        "The sound power at the advised preloads was not re-run: 2 runs of about 2 s each "
        "exceed the re-run budget of 4 s."
    )
    assert all(o["delta_db"] is None for o in advice[0]["options"])


def test_a_bad_rerun_budget_is_refused_before_any_work(cli, tmp_path):
    result = cli("run", "--rerun-budget-s", "-1", "-o", str(tmp_path))
    assert (result.code, result.err) == (
        2,
        "error: paper-layout-3: --rerun-budget-s: must be a finite number >= 0 (got -1)\n",
    )
    assert list(tmp_path.iterdir()) == []


def test_report_refuses_a_configuration_of_another_drive(cli, small_report):
    results = small_report / "results.h5"
    result = cli("report", str(results), "--config", "paper-layout-3", "--quiet")
    assert (result.code, result.err) == (
        2,
        f"error: {results}: config: is not the drive of the result: its pulleys are crank, "
        "tensioner, idler-toothed, cam; the result's are crank, cam\n",
    )
