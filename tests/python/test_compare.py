"""`beltcore compare` on small synthetic measurement files written by the tests (none of
these numbers is a measurement)."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from drives import TINY

import beltcore
from beltcore.cases import evaluate
from beltcore.compare import compare_spectrum, level_difference_db, mac
from beltcore.simulation import simulate
from beltcore.validation import set_dotted


def _write_csv(path, columns, rows):
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        writer.writerows(rows)


def _read_csv(path):
    with path.open() as f:
        return list(csv.DictReader(f))


def test_mac_and_level_difference_closed_forms():
    rng = np.random.default_rng(7)
    a = rng.normal(size=20) + 1j * rng.normal(size=20)
    assert mac(a, a) == pytest.approx(1.0, abs=1e-14)
    assert mac(a, (2.0 - 3.0j) * a) == pytest.approx(1.0, abs=1e-14)
    assert mac([1.0, 0.0], [0.0, 1.0j]) == 0.0
    assert mac([1.0, 1.0], [1.0, 0.0]) == pytest.approx(0.5, abs=1e-15)
    assert level_difference_db(2.0 * a, a) == pytest.approx(20 * math.log10(2.0), abs=1e-12)
    assert level_difference_db(2.0 * a, a) == pytest.approx(6.0206, abs=1e-4)
    with pytest.raises(ValueError, match="mac: needs two fields of the same length"):
        mac([1.0], [1.0, 2.0])


def test_vibrometer_data_equal_to_the_model_twice_over(tmp_path, cli):
    drive = tmp_path / "tiny.toml"
    drive.write_text(TINY)
    config = beltcore.load_config(drive)
    frequency = 22 * 200.0 / 60.0  # the meshing frequency
    data = config.model_dump(mode="json", exclude_none=True)
    set_dotted(data, "acoustics.frequencies_hz", [frequency])
    result = simulate(beltcore.config.validate_config(data))
    index = int(np.argmin(np.abs(result.analysis_frequencies_hz - frequency)))
    rows = []
    for span in result.spans:
        x = span.velocity_amplitude_m_per_s[index]
        for position, value in zip(span.position_m[::3], x[::3], strict=True):
            for across in (2.0, 12.5, 23.0):
                v = 2.0 * value  # the synthetic "measurement": the model's field doubled
                rows.append(
                    [
                        frequency,
                        span.name,
                        float(position) * 1e3,
                        across,
                        float(v.real),
                        float(v.imag),
                    ]
                )
    columns = [
        "frequency_hz",
        "span",
        "position_along_mm",
        "position_across_mm",
        "velocity_real_m_per_s",
        "velocity_imag_m_per_s",
    ]
    measured = tmp_path / "vibrometer.csv"
    _write_csv(
        measured, columns, [[repr(c) if isinstance(c, float) else c for c in r] for r in rows]
    )
    out = tmp_path / "out"
    run = cli("compare", str(measured), "--config", str(drive), "-o", str(out), "--quiet")
    assert run.code == 0, run.err
    table = _read_csv(out / "compare_vibrometer.csv")
    assert [r["span"] for r in table] == [*(s.name for s in result.spans), "all"]
    for r in table:
        assert float(r["mac"]) == pytest.approx(1.0, abs=1e-9)
        assert float(r["level_difference_db"]) == pytest.approx(20 * math.log10(2), abs=1e-6)
    assert int(table[-1]["points"]) == len(rows)
    # The same drive with its teeth skewed by 10 deg: the model's field takes the
    # engagement's phase phi = 2 pi f W tan(10 deg) / V across the width (z / W - 1/2 at
    # each point), the in-phase "measurement" does not, so over each span's three heights
    # MAC = |sum exp(i phi zeta)|^2 / 9; the levels are unchanged.
    skewed = tmp_path / "skewed.toml"
    skewed.write_text(TINY + "\n[acoustics]\ntooth_skew_deg = 10.0\n")
    speed = beltcore.check_layout(config)["belt_speed_m_per_s"]
    width = config.belt.width_mm
    phi = 2 * math.pi * frequency * width * math.tan(math.radians(10.0)) / (speed * 1e3)
    zeta = np.array([2.0, 12.5, 23.0]) / width - 0.5
    expected = abs(np.exp(1j * phi * zeta).sum()) ** 2 / 9
    assert expected == pytest.approx(0.315, abs=0.01)  # phi = 167 deg on the 25 mm belt
    out = tmp_path / "out-skewed"
    run = cli("compare", str(measured), "--config", str(skewed), "-o", str(out), "--quiet")
    assert run.code == 0, run.err
    for r in _read_csv(out / "compare_vibrometer.csv"):
        assert float(r["mac"]) == pytest.approx(expected, rel=1e-9)
        assert float(r["level_difference_db"]) == pytest.approx(20 * math.log10(2), abs=1e-6)


def test_sound_power_per_case_difference(tmp_path, cli):
    drive = tmp_path / "tiny.toml"
    drive.write_text(TINY)
    measured = tmp_path / "power.csv"
    _write_csv(
        measured,
        ["case", "preload.tension_n", "sound_power_db", "uncertainty_db"],
        [["low", "200.0", "30.0", "3.0"], ["high", "400.0", "20.0", ""]],
    )
    out = tmp_path / "out"
    run = cli("compare", str(measured), "--config", str(drive), "-o", str(out), "--quiet")
    assert run.code == 0, run.err
    table = _read_csv(out / "compare_sound_power.csv")
    assert [r["case"] for r in table] == ["low", "high"]
    for r, preload, level in zip(table, (200.0, 400.0), (30.0, 20.0), strict=True):
        data = beltcore.load_config(drive).model_dump(mode="json", exclude_none=True)
        set_dotted(data, "preload.tension_n", preload)
        expected = evaluate(beltcore.config.validate_config(data))["total_sound_power_db"]
        assert float(r["simulated_db"]) == expected  # deterministic: bit for bit
        assert float(r["difference_db"]) == pytest.approx(expected - level, abs=1e-12)
    assert table[0]["within_uncertainty"] == str(abs(float(table[0]["difference_db"])) <= 3.0)
    assert table[1]["within_uncertainty"] == ""


def _synthetic_spectrum(report):
    """A level spectrum (40 dB floor) with 20 dB peaks at the meshing frequency, 1 % above
    the first span's first mode, and far from every predicted line; returns f, level, the
    predicted lines in the band and the extra peak."""
    mesh = report["meshing_frequency_hz"]
    modes = [s["frequencies_moving_hz"][0] for s in report["spans"]]
    low, high = 0.5 * min(modes), 1.2 * mesh
    f = np.arange(low, high, 0.05)
    lines = [mesh] + [n * m for m in modes for n in range(1, 4) if low <= n * m <= high]
    # an extra peak far from every predicted line
    candidates = np.linspace(low + 2, high - 2, 400)
    extra = float(candidates[np.argmax([min(abs(c - x) / x for x in lines) for c in candidates])])
    level = 40.0 + 0 * f
    for centre in (mesh, 1.01 * modes[0], extra):  # modes[0] found 1 % high
        level = level + 20.0 * np.exp(-(((f - centre) / 0.3) ** 2))
    return f, level, lines, extra


def test_spectrum_peaks_matched_missed_and_unexplained():
    report = beltcore.check_layout(beltcore.parse_config(TINY))
    f, level, lines, extra = _synthetic_spectrum(report)
    rows = compare_spectrum(report, f, level, tolerance_pct=3.0, peak_prominence_db=3.0)
    by_line = {r["line"]: r for r in rows if r["kind"] == "line"}
    assert by_line["meshing x1"]["status"] == "matched"
    assert by_line["meshing x1"]["offset_pct"] == pytest.approx(0.0, abs=0.1)
    first = f"span {report['spans'][0]['from']}->{report['spans'][0]['to']} mode 1"
    assert by_line[first]["status"] == "matched"
    assert by_line[first]["offset_pct"] == pytest.approx(1.0, abs=0.1)
    assert len(by_line) == len(lines)
    missed = [r for r in by_line.values() if r["status"] == "missed"]
    assert len(missed) == len(lines) - 2
    unexplained = [r for r in rows if r["status"] == "unexplained"]
    assert [round(r["peak_hz"] / 0.05) for r in unexplained] == [round(extra / 0.05)]


def test_spectrum_file_through_the_command(tmp_path, cli):
    # The same synthetic spectrum as a measurement file of format (b), two cases: the
    # command's table is the function's, case by case.
    drive = tmp_path / "tiny.toml"
    drive.write_text(TINY)
    report = beltcore.check_layout(beltcore.parse_config(TINY))
    f, level, _, extra = _synthetic_spectrum(report)
    measured = tmp_path / "spectrum.csv"
    _write_csv(
        measured,
        ["case", "frequency_hz", "sound_power_db"],
        [
            [name, repr(float(x)), repr(float(y))]
            for name in ("a", "b")
            for x, y in zip(f, level, strict=True)
        ],
    )
    out = tmp_path / "out"
    run = cli("compare", str(measured), "--config", str(drive), "-o", str(out), "--quiet")
    assert run.code == 0, run.err
    table = _read_csv(out / "compare_spectrum.csv")
    expected = compare_spectrum(report, f, level, tolerance_pct=3.0, peak_prominence_db=3.0)
    assert [r["case"] for r in table] == ["a"] * len(expected) + ["b"] * len(expected)
    assert [r["status"] for r in table] == [r["status"] for r in expected] * 2
    matched = [r for r in table if r["status"] == "matched"]
    assert len(matched) == 4  # meshing x1 and the first span mode, in each case
    unexplained = [r for r in table if r["status"] == "unexplained"]
    assert [float(r["peak_hz"]) for r in unexplained] == pytest.approx([extra] * 2, abs=0.05)


def test_bad_measurement_files_are_one_line_errors(tmp_path, cli):
    bad = tmp_path / "bad.csv"
    _write_csv(bad, ["frequency_hz", "level"], [["100", "3"]])
    run = cli("compare", str(bad), "--config", "paper-layout-1", "-o", str(tmp_path / "o"))
    assert run.code == 2
    assert run.err.startswith(f"error: {bad}: header: columns must be one of the documented")
    assert run.err.endswith("(got 'frequency_hz, level')\n")
    _write_csv(bad, ["frequency_hz", "sound_power_db"], [["100", "3"], ["x", "4"]])
    run = cli("compare", str(bad), "--config", "paper-layout-1", "-o", str(tmp_path / "o"))
    assert run.err == f"error: {bad}: line 3: frequency_hz: must be a number (got 'x')\n"
