"""Dynamics from Python: results arrays, HDF5 round trip, run summary and `beltcore run`."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from drives import SMALL

import beltcore
from beltcore.simulation import (
    DEFLATED,
    ONSET_POINTS,
    OPTIONAL_ARRAYS,
    load_result,
    simulate,
    summarize,
)


@pytest.fixture(scope="module")
def small_run():
    result = simulate(beltcore.parse_config(SMALL, "small.toml"))
    layout = beltcore.check_layout(beltcore.parse_config(SMALL, "small.toml"))
    return result, layout


def test_result_arrays_on_the_exact_grid(small_run):
    result, _ = small_run
    revolution = 60.0 / 200.0
    samples = math.floor(0.25 * revolution * 20000.0) + 1
    assert result.time_s.shape == (samples,)
    k = np.arange(samples)
    np.testing.assert_array_equal(result.time_s, 0.25 * revolution + k * (1 / 20000.0))
    assert result.tooth_state.shape == (samples, 100, 6)
    assert result.contact_force_n.shape == (samples, 100, 4)
    assert result.hub_force_n.shape == (samples, 2, 2)
    # The crank is speed-driven: exactly 200 r/min; the static preload is the preload.
    np.testing.assert_allclose(result.pulley_speed_rad_per_s[:, 0], 200 * math.pi / 30, rtol=1e-12)
    assert result.static_tension_n == pytest.approx(300.0, rel=1e-3)


def test_results_file_round_trip_is_exact(small_run, tmp_path):
    result, _ = small_run
    path = tmp_path / "results.h5"
    result.save(path)
    back = load_result(path)
    for name, array in result.arrays.items():
        np.testing.assert_array_equal(back.arrays[name], array, err_msg=name)
        assert back.arrays[name].dtype == array.dtype
    assert back.spec == result.spec
    assert back.pulley_names == ["crank", "cam"]
    assert_same_spans(back, result)
    assert [p.name for p in tmp_path.iterdir()] == ["results.h5"]  # no temporary left


def assert_same_spans(back, result):
    np.testing.assert_array_equal(back.analysis_frequencies_hz, result.analysis_frequencies_hz)
    assert [s.name for s in back.spans] == [s.name for s in result.spans]
    for a, b in zip(back.spans, result.spans, strict=True):
        assert a.length_m == b.length_m
        for name, array in b.arrays.items():
            np.testing.assert_array_equal(a.arrays[name], array, err_msg=f"{b.name} {name}")
            assert a.arrays[name].dtype == array.dtype


def test_acoustics_options_travel_with_the_result(tmp_path):
    # A run made from a config object (no TOML text) keeps its [acoustics] table: the
    # sound power stage sees the plate, also after a save and load.
    from beltcore.belt_radiation import radiation_options
    from beltcore.config import validate_config

    data = beltcore.parse_config(SMALL, "small.toml").model_dump(exclude_none=True)
    data["acoustics"] = {"rigid_plane": True, "plane_gap_mm": 3.0}
    data["simulation"].update(settle_revolutions=0.0, record_revolutions=0.05)
    result = simulate(validate_config(data))
    assert result.config_toml == ""
    assert radiation_options(result).plane_gap_m == pytest.approx(3e-3, rel=1e-12)
    result.save(tmp_path / "r.h5")
    back = load_result(tmp_path / "r.h5")
    assert back.acoustics == result.acoustics
    assert radiation_options(back).plane_gap_m == pytest.approx(3e-3, rel=1e-12)


def test_span_probes_see_the_material_velocity(small_run):
    # The probes record the Eulerian displacement w(s, t) of the pitch line and the normal
    # velocity of the material passing them, which is w_t + V w_x for a belt running at V
    # along the span: both sides from the run's own arrays must agree.
    result, _ = small_run
    speed = 200 * math.pi / 30 * 22 * 9.525e-3 / (2 * math.pi)  # m/s
    assert [s.name for s in result.spans] == ["crank->cam", "cam->crank"]
    for span in result.spans:
        w, v = span.displacement_m, span.velocity_m_per_s
        assert w.shape == v.shape == (result.time_s.size, span.position_m.size)
        dt = result.time_s[1] - result.time_s[0]
        w_t = np.gradient(w, dt, axis=0)
        w_x = np.gradient(w, span.position_m, axis=1)
        inner = (slice(2, -2), slice(2, -2))
        expected = (w_t + speed * w_x)[inner]
        error = np.sqrt(np.mean((v[inner] - expected) ** 2) / np.mean(expected**2))
        assert error < 0.05, f"{span.name}: {error:.3f}"


def test_summary_span_tensions_carry_the_load(small_run):
    result, layout = small_run
    summary = summarize(result, layout)
    spans = {(s["from"], s["to"]): s for s in summary["spans"]}
    tight = spans[("cam", "crank")]["tension_mean_n"]
    slack = spans[("crank", "cam")]["tension_mean_n"]
    # Frictionless statics: tight - slack = M / R_cam; the belt's friction losses and the
    # span vibration in a quarter revolution stay within 3 %.
    expected = 5.0 / (48 * 9.525e-3 / (2 * math.pi))
    assert tight - slack == pytest.approx(expected, rel=0.03)
    cam = next(p for p in summary["pulleys"] if p["name"] == "cam")
    assert cam["mean_speed_rpm"] == pytest.approx(200 * 22 / 48, rel=0.01)
    assert cam["torque_mean_nm"] == pytest.approx(5.0, rel=0.03)
    assert summary["solver"]["steps"] > 0


def test_one_engagement_per_passage(small_run):
    # Verification 7 (contact history): within the window (shorter than a tooth's return
    # to a pulley, 100/22 crank revolutions) every tooth touches each toothed pulley over
    # at most one unbroken interval (no chatter), and every tooth seen seated on it (its
    # centre of mass inside the pitch circle + 0.2 mm) does touch it. Touching: more than
    # 0.1 N, 1 % of a seated land's force (a leaving tooth may graze its land once more as
    # it lifts off: 4 mN, one sample long, on the crank).
    result, layout = small_run
    force, pulley = result.contact_force_n, result.contact_pulley
    xy = result.tooth_state[:, :, :2]

    def starts(on: np.ndarray) -> int:
        return int(np.sum(on[1:] & ~on[:-1]) + on[0])

    seated_teeth = 0
    for j, p in enumerate(layout["pulleys"]):
        center = np.array(p["center_mm"]) * 1e-3
        radius = np.hypot(*(xy - center).transpose(2, 0, 1))  # (samples, teeth), m
        seated = radius < p["pitch_diameter_mm"] * 1e-3 / 2 + 0.2e-3
        touching = ((pulley == j) & (force > 0.1)).any(axis=2)
        for i in range(result.tooth_state.shape[1]):
            contacts = starts(touching[:, i])
            assert contacts <= 1, f"tooth {i} on {p['name']}: {contacts} contact intervals"
            if seated[:, i].any():
                assert contacts == 1, f"tooth {i} seated on {p['name']} without contact"
                seated_teeth += 1
    assert seated_teeth > 30  # both wraps and the teeth that entered them


@pytest.fixture(scope="module")
def fast_run():
    # The same drive at 2000 r/min, after 8 revolutions: the spans' first-mode ringing
    # from the start decays with a time constant of about 4 revolutions.
    text = (
        SMALL.replace("speed_rpm = 200.0", "speed_rpm = 2000.0")
        .replace("settle_revolutions = 0.25", "settle_revolutions = 8.0")
        .replace("record_revolutions = 0.25", "record_revolutions = 2.0")
    )
    return simulate(beltcore.parse_config(text, "fast.toml"))


def test_span_vibration_peaks_at_the_meshing_frequency(fast_run):
    # Verification 7 (meshing excitation): the span-averaged transverse velocity spectrum
    # of each span, and the tight span's mid-span probe, peak at z n / 60 = 733.3 Hz,
    # within one bin of the 60 ms record. (The slack span's middle still rings at its
    # first mode, 83 Hz, after 8 revolutions.)
    from beltcore.spectra import span_spectrum

    result = fast_run
    meshing = 22 * 2000.0 / 60.0
    for span in result.spans:
        f, per_probe, mean = span_spectrum(span.velocity_m_per_s, 20000.0)
        spectra = [mean]
        if span.name == "cam->crank":
            spectra.append(per_probe[:, span.position_m.size // 2])
        above = f > 20.0
        for spectrum in spectra:
            peak = f[above][np.argmax(spectrum[above])]
            assert abs(peak - meshing) <= f[1], f"{span.name}: peak at {peak:.1f} Hz"
        # The engine's whole-period amplitude at the meshing frequency agrees with the
        # spectrum's at its bin, to the leakage of a frequency between bins (Hann: < 16 %).
        k = np.argmin(np.abs(f - meshing))
        engine = np.abs(span.velocity_amplitude_m_per_s[0])
        assert np.sqrt(np.mean(engine**2)) == pytest.approx(mean[k], rel=0.16)


def test_cli_run_writes_results_and_summary(cli, write_toml, tmp_path):
    out = tmp_path / "out"
    result = cli(
        "run",
        write_toml(SMALL),
        "-o",
        str(out),
        "--summary-json",
        str(tmp_path / "summary.json"),
        "--quiet",
    )
    assert result.code == 0, result.err
    assert (out / "results.h5").is_file()
    summary = json.loads((tmp_path / "summary.json").read_text())
    for key in ("name", "mean_speed_rpm", "speed_fluctuation_pct", "hub_force_mean_n"):
        assert key in summary["pulleys"][0]
    for key in ("from", "to", "tension_mean_n", "tension_p2p_n"):
        assert key in summary["spans"][0]
    for key in ("steps", "events", "simulated_s", "wall_s"):
        assert key in summary["solver"]
    assert summary["peak_tooth_load_n"] > 0.0
    assert summary["solver"]["simulated_s"] == pytest.approx(0.5 * 60 / 200, rel=1e-9)


def test_cli_run_bad_input_writes_nothing(cli, write_toml, tmp_path):
    out = tmp_path / "out"
    result = cli("run", write_toml(SMALL.replace("teeth = 100", "teeth = 140")), "-o", str(out))
    assert result.code == 2
    assert "preload.tension_n: cannot be reached by moving 'cam' on its slide" in result.err
    assert not out.exists()


def test_beltcore_sim_writes_the_same_results(small_run, tmp_path):
    import subprocess

    from test_cli import sim_executable

    result, _ = small_run
    spec_path = tmp_path / "small.json"
    spec_path.write_text(json.dumps(result.spec))
    out = tmp_path / "sim.h5"
    proc = subprocess.run(
        [sim_executable(), str(spec_path), "-o", str(out)], capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr
    back = load_result(out)
    # The same engine on the same spec: bit-identical arrays (the run is deterministic).
    for name, array in result.arrays.items():
        np.testing.assert_array_equal(back.arrays[name], array, err_msg=name)
    assert back.spec == result.spec
    assert back.solver["steps"] == result.solver["steps"]
    # the same solver record, the wall-clock time aside
    assert {k: v for k, v in back.solver.items() if k != "wall_s"} == {
        k: v for k, v in result.solver.items() if k != "wall_s"
    }
    assert_same_spans(back, result)
    # and the same filters: byte shuffle and deflate level 1 on the datasets the engine's
    # table marks (mostly zeros or small integers), the rest as they are, in chunks of at
    # most 1 MiB
    import h5py

    mine = tmp_path / "python.h5"
    result.save(mine)
    for path in (out, mine):
        with h5py.File(path) as f:
            # the onset record's point names, from the engine in both writers
            assert f.attrs["onset_points"] == ",".join(ONSET_POINTS)
            names: list[str] = []
            f.visit(names.append)
            stored = [f[n] for n in names if isinstance(f[n], h5py.Dataset)]
            assert len(stored) > len(result.arrays)
            for d in stored:
                if d.size == 0:
                    continue
                deflated = d.name.lstrip("/") in DEFLATED  # (span datasets: none)
                filters = ("gzip", 1, True) if deflated else (None, None, False)
                assert (d.compression, d.compression_opts, d.shuffle) == filters, d.name
                assert np.prod(d.chunks) * d.dtype.itemsize <= 2**20, d.name


PAPER_LAW = "\n[contact]\ndamping_ramp_mm = 0.0\n"  # the paper's linear spring-damper


def test_peak_tooth_load_counts_the_impacts_between_samples(small_run):
    # With the paper's linear contact law (no damping ramp) a tooth landing on a pulley at
    # v meets the radial damper's c v at once, decaying in m / c = 2 us: the samples (every
    # 25-200 us here) miss it, the peak over every state the integration accepted does
    # not. At 5 and 40 kHz the trajectories differ only by where the sample times split
    # the root checks (a few steps); the onset's force c v then moves with v at the
    # velocity tolerance, 1 mm/s on about 0.15 m/s: 0.7 %.
    peaks, sampled = [], []
    for rate in (5000.0, 40000.0):
        text = SMALL.replace("sample_rate_hz = 20000.0", f"sample_rate_hz = {rate}") + PAPER_LAW
        result = simulate(beltcore.parse_config(text, "small.toml"))
        peak = result.contact_force_peak_n
        total = result.contact_force_n.sum(axis=2)
        assert peak.shape == total.shape == result.contact_peak_pulley.shape
        # each sample's own state is among those tracked, with the pulley it acts with
        assert (peak >= total).all()
        touching = total > 0.0
        assert (result.contact_peak_pulley[touching] >= 0).all()
        assert (result.contact_peak_pulley[peak == 0.0] == -1).all()
        peaks.append(peak.max())
        sampled.append(total.max())
    assert peaks[0] == pytest.approx(peaks[1], rel=0.015)
    assert max(sampled) < 0.9 * peaks[0]  # the samples' largest load: 110 N of 154 N
    # the summary reports the peak
    result, layout = small_run
    assert summarize(result, layout)["peak_tooth_load_n"] == result.contact_force_peak_n.max()


def test_results_files_without_the_peaks_load_with_the_sampled_loads(small_run, tmp_path):
    import h5py

    result, _ = small_run
    path = tmp_path / "old.h5"
    result.save(path)
    with h5py.File(path, "a") as f:  # as written before the peaks existed
        del f["contact_force_peak_n"], f["contact_peak_pulley"]
    back = load_result(path)
    total = result.contact_force_n.sum(axis=2)
    np.testing.assert_array_equal(back.contact_force_peak_n, total)
    strongest = np.take_along_axis(
        result.contact_pulley, result.contact_force_n.argmax(axis=2)[..., None], axis=2
    )[..., 0]
    np.testing.assert_array_equal(back.contact_peak_pulley, np.where(total > 0, strongest, -1))


def test_the_static_stage_is_reported_with_the_solver(small_run):
    result, _ = small_run
    solver = result.solver
    # the relaxation of the small drive converges; its adjuster (a slide) meets the preload
    assert solver["static_relaxation_converged"] is True
    assert 0 < solver["static_relaxation_iterations"] < 400
    assert solver["static_relaxation_residual"] < 1e-7
    assert solver["preload_steps"] >= 0
    # its settling rounds end when the span tension stops changing (1e-5 of itself)
    assert solver["static_settled"] is True
    assert 0 < solver["static_settle_rounds"] < 30
    assert abs(solver["static_settle_change_n"]) <= 1e-5 * result.static_tension_n
    assert result.static_tension_n == pytest.approx(result.spec["preload"]["tension_n"], rel=1e-4)


def test_the_summary_warns_of_a_relaxation_that_did_not_converge(small_run):
    from beltcore.cli import _format_summary

    result, layout = small_run
    summary = summarize(result, layout)
    assert "warning" not in _format_summary(summary, "drive")
    summary["solver"].update(
        static_relaxation_converged=False,
        static_relaxation_iterations=400,
        static_relaxation_residual=0.0075,
    )
    assert _format_summary(summary, "drive").splitlines()[-1] == (
        "warning: the static relaxation did not converge (400 iterations, 0.0075 N or N m "
        "left): the run started from a chain not quite at rest"
    )


def test_the_summary_warns_of_a_static_stage_that_did_not_settle(small_run):
    from beltcore.cli import _format_summary

    result, layout = small_run
    summary = summarize(result, layout)
    summary["solver"].update(
        static_settled=False, static_settle_rounds=30, static_settle_change_n=-0.012
    )
    assert _format_summary(summary, "drive").splitlines()[-1] == (
        "warning: the static stage stopped settling after 30 rounds, its span tension still "
        "changing by -0.012 N a round: the static tension depends on where its sticking "
        "points held the chain"
    )


def test_ctrl_c_stops_a_run_promptly(write_toml, tmp_path):
    import signal
    import subprocess
    import sys
    import time

    # Interrupted while still settling: no sample yet, the integrator polls on its own.
    long_run = SMALL.replace("settle_revolutions = 0.25", "settle_revolutions = 20.0")
    out = tmp_path / "out"
    # The console script's own code path (beltcore.cli.main), told to say when its
    # imports are done, so that the signal lands in the run on a slow machine too. With
    # Ctrl-C's handling of a terminal's foreground process: a test run started in the
    # background by a non-interactive shell inherits SIGINT ignored, and so would the run.
    script = (
        "import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
        "from beltcore.cli import main; print('imported', flush=True); "
        "sys.exit(main(sys.argv[1:]))"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", script, "run", write_toml(long_run), "-o", str(out), "--quiet"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout.readline() == "imported\n"
    time.sleep(1.0)
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert time.monotonic() - sent < 5.0  # stops within a few samples, not at the end
    assert proc.returncode == 2
    assert err.strip().endswith("interrupted: no results written")
    assert "Traceback" not in err
    assert not (out / "results.h5").exists()


def test_reused_jacobians_keep_newton_converging():
    # The engine refreshes the iteration matrix for a new step size from the last element
    # derivatives, afresh after any Newton failure. 10 ms of paper layout 3 at 2000 r/min
    # with IDA's own cj window (0.25) fails 26 times when every setup evaluates them; a
    # reuse that missed IDA's failed steps retried them with the same matrix (1,014). With
    # the reuse and the chain factorisation: 36.
    from beltcore.config import validate_config

    data = beltcore.load_config("paper-layout-3").model_dump(exclude_none=True)
    data["simulation"].update(
        settle_revolutions=0.0,
        record_revolutions=0.01 / 0.03,
        sample_rate_hz=20000.0,
        jacobian_cj_change=0.25,
    )
    data.setdefault("contact", {})["damping_ramp_mm"] = 0.0  # the law these counts are of
    solver = simulate(validate_config(data)).solver
    assert solver["jacobian_reuses"] > solver["jacobian_evaluations"] / 2
    assert solver["nonlinear_convergence_failures"] <= 2 * 26


def test_onsets_record_one_strike_per_tooth_passage(small_run):
    # Synchronous meshing: each tooth strikes each toothed pulley once as it engages, the
    # teeth in belt order, one every 1 / f_mesh = 60 / (200 x 22) s (the crank is driven at
    # exactly 200 r/min). Each interval within 0.5 %: the strike's instant moves with the
    # tooth's approach, a few um of vibration at 0.08-0.15 m/s shifting it by tens of us
    # of the 13.6 ms (measured: up to 0.28 %). The 75 ms record holds 5.5 passages.
    result, layout = small_run
    t, strike = result.onset_time_s, result.onset_strike == 1
    assert (np.diff(t) >= 0).all()
    assert t[0] >= result.time_s[0] and t[-1] <= result.time_s[-1]
    assert (result.onset_speed_m_per_s >= 0).all()
    period = 60.0 / (200.0 * 22)
    passages = (result.time_s[-1] - result.time_s[0]) / period
    for j in range(2):
        mine = strike & (result.onset_pulley == j)
        assert mine.sum() in (math.floor(passages), math.ceil(passages))
        teeth = result.onset_tooth[mine]
        steps = np.diff(teeth)
        assert (steps == steps[0]).all() and abs(steps[0]) == 1, teeth
        np.testing.assert_allclose(np.diff(t[mine]), period, rtol=0.005)
    # The summary: strikes per tooth passage and their closing speeds, beside eq. 1.
    summary = summarize(result, layout)
    for j, p in enumerate(summary["pulleys"]):
        speeds = result.onset_speed_m_per_s[strike & (result.onset_pulley == j)] * 1e3
        assert p["impacts_per_tooth_passage"] == pytest.approx(speeds.size / passages, rel=1e-12)
        assert p["impact_speed_median_mm_per_s"] == pytest.approx(np.median(speeds), rel=1e-12)
        assert p["impact_speed_max_mm_per_s"] == speeds.max()
        eq1 = layout["pulleys"][j]["impact_velocity_mm_per_s"]
        assert p["impact_speed_eq1_mm_per_s"] == eq1


def test_the_papers_law_meets_a_landing_with_the_dampers_force_at_once():
    # With the paper's linear law the radial damper answers a land's onset at once with
    # c v: the tooth's peak load over that sample interval (which holds the restart's
    # state) is at least that. (The default damping ramp makes it continuous instead.)
    result = simulate(beltcore.parse_config(SMALL + PAPER_LAW, "small.toml"))
    t = result.onset_time_s
    c = result.spec["contact"]["radial_damping_n_s_per_m"]
    land = [ONSET_POINTS.index("land_rear"), ONSET_POINTS.index("land_front")]
    sample = np.searchsorted(result.time_s, t)  # the first sample at or after the onset
    onsets = np.where(np.isin(result.onset_point, land))[0]
    assert onsets.size > 10
    for k in onsets:
        peak = result.contact_force_peak_n[sample[k], result.onset_tooth[k]]
        assert peak >= c * result.onset_speed_m_per_s[k] * (1 - 1e-9)


def test_results_files_without_the_onsets_load_without_impacts(small_run, tmp_path):
    import h5py

    result, layout = small_run
    path = tmp_path / "old.h5"
    result.save(path)
    with h5py.File(path, "a") as f:  # as written before the onset record and elastic peaks
        for name in OPTIONAL_ARRAYS:
            del f[name]
    back = load_result(path)
    assert not set(OPTIONAL_ARRAYS) & set(back.arrays)
    summary = summarize(back, layout)
    assert summary["peak_tooth_load_elastic_n"] is None
    for p in summary["pulleys"]:
        assert p["impacts_per_tooth_passage"] is None
        assert p["impact_speed_median_mm_per_s"] is None
        assert p["impact_speed_eq1_mm_per_s"] > 0.0


def test_elastic_peak_tooth_load_is_the_wrap_pressure_and_the_torque(small_run):
    # The springs' part of the tooth load, without the onset's damper spike: on a wrap a
    # tooth carries the belt tension's turn over one pitch, 2 T sin(pi / z) radially,
    # plus a share of the tangential load T1 - T2 on its flanks (all of it at most). At
    # 200 r/min the run is quasi-static: the dampers' part c g' at the samples' largest
    # load is a few newtons (c = 1 N s/mm on mm/s of vibration), so the samples' largest
    # total load per pulley lies within 5 % of the elastic peak (measured 2.2 and 1.2 %).
    result, layout = small_run
    elastic = result.contact_force_elastic_peak_n
    assert elastic.shape == (100, 2)
    summary = summarize(result, layout)
    spans = {(s["from"], s["to"]): s["tension_mean_n"] for s in summary["spans"]}
    tight, slack = spans[("cam", "crank")], spans[("crank", "cam")]
    for j, teeth in enumerate((22, 48)):
        wrap = 2.0 * tight * math.sin(math.pi / teeth)
        peak = elastic[:, j].max()
        assert wrap < peak < wrap + (tight - slack) / math.cos(0.175)
        sampled = np.where(result.contact_pulley == j, result.contact_force_n, 0.0).sum(axis=2)
        assert peak == pytest.approx(sampled.max(), rel=0.05)
    assert summary["peak_tooth_load_elastic_n"] == elastic.max()
