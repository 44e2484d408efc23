"""The paper's validation data (Callegari et al. 2003) and `beltcore validate`."""

from __future__ import annotations

import csv
import math
from importlib import resources

import pytest

from beltcore.cases import CaseRecord
from beltcore.errors import ConfigError
from beltcore.validation import case_config, load_paper_data
from beltcore.validation.matrix import summary_rows, table6_rows, trend_rows


@pytest.fixture(scope="module")
def data():
    return load_paper_data()


def test_data_file_ships_with_the_package():
    assert resources.files("beltcore.validation").joinpath("callegari2003.toml").is_file()


def test_matrix_has_the_18_cases(data):
    cases = data.cases()
    assert len(cases) == 18
    assert [c.name for c in cases[:3]] == [
        "L1-150N-1000rpm",
        "L1-150N-1500rpm",
        "L1-150N-2000rpm",
    ]
    assert cases[-1].name == "L3-350N-2000rpm"
    assert cases[-1].layout_name == "paper-layout-3"


def test_the_three_measured_values_of_the_fig_11_case_are_kept(data):
    measured = data.measurements_for(data.case("L2-150N-1500rpm"))
    assert [(m.sound_power_db, m.uncertainty_db, m.source) for m in measured] == [
        (53.4, 3.0, "Table 6, row 1"),
        (52.4, None, "Table 5, rows 11, 12, experimental column"),
        (50.4, None, "text on Fig. 11"),
    ]


def test_table_values_are_pinned(data):
    t6 = data.parameter("table6-4")
    assert (t6.layout, t6.preload_n, t6.crank_speed_rpm) == (3, 350.0, 1000.0)
    assert (t6.bending_stiffness_nmm_per_deg, t6.bending_damping_nmms_per_deg) == (17.3, 0.05)
    assert t6.simulated_db == 66.0
    assert data.parameter("table5-13").bending_stiffness_nmm_per_deg == 100.0  # printed 1000
    assert data.parameter("table5-7").angle_of_applied_force_rad == 0.880
    assert data.parameter("table6-1").radial_damping_ns_per_mm == 0.3
    assert data.parameter("table4-3").simulated_db == 78.9
    sources = [p.source for p in data.parameter_set]
    assert sum(s.startswith("Table 4") for s in sources) == 3
    assert sum(s.startswith("Table 5") for s in sources) == 15
    assert sum(s.startswith("Table 6") for s in sources) == 4
    assert data.trends.speed_doubling_db == [4.0, 6.0]


def test_default_parameters_are_the_case_table6_row_else_table6_3(data):
    assert data.default_parameters(data.case("L3-150N-2000rpm")).name == "table6-2"
    assert data.default_parameters(data.case("L1-350N-1500rpm")).name == "table6-3"


def test_case_config_sets_preload_speed_and_parameters(data):
    case = data.case("L2-150N-1500rpm")
    config = case_config(case, data.parameter("table6-1"))
    assert config.preload.tension_n == 150.0
    assert [p.drive.speed_rpm for p in config.pulley if p.drive] == [1500.0]
    assert config.belt.bending_stiffness_nmm_per_deg == 5.0
    assert config.contact.radial_damping_ns_per_mm == 0.3
    assert config.acoustics.rigid_plane is True  # the layout's plate is kept


def test_a_loss_factor_replaces_the_parameter_sets_bending_damping(data):
    # The parameter set's damping is the paper's viscous law, which the loss factor
    # replaces; set beside it, the damping is the user's and the rule refuses the pair.
    case = data.case("L2-150N-1500rpm")
    config = case_config(
        case, data.parameter("table6-1"), overrides={"belt.bending_loss_factor": 0.1}
    )
    assert config.belt.bending_loss_factor == 0.1
    assert config.belt.bending_damping_nmms_per_deg == 0.0
    assert config.belt.bending_stiffness_nmm_per_deg == 5.0
    overrides = {"belt.bending_loss_factor": 0.1, "belt.bending_damping_nmms_per_deg": 0.1}
    with pytest.raises(ConfigError) as info:
        case_config(case, data.parameter("table6-1"), overrides=overrides)
    assert str(info.value).endswith(
        "belt.bending_loss_factor: replaces bending_damping_nmms_per_deg, which must then be "
        "left out or 0 (is 0.1) (got 0.1)"
    )


def test_unknown_case_and_parameter_set_are_named(data):
    with pytest.raises(ConfigError, match=r"--cases: must name cases .* \(got 'L9-1N-1rpm'\)"):
        data.case("L9-1N-1rpm")
    with pytest.raises(ConfigError, match=r"--parameter-set: must name a parameter set"):
        data.parameter("table7-1")


def test_bad_data_file_names_the_key():
    text = resources.files("beltcore.validation").joinpath("callegari2003.toml").read_text()
    bad = text.replace('default_parameter_set = "table6-3"', 'default_parameter_set = "none"')
    with pytest.raises(ConfigError, match=r"matrix\.default_parameter_set: must name"):
        load_paper_data(bad)


def _record(db: float, sep: float | None = None, offset: float | None = None) -> CaseRecord:
    outputs = {
        "total_sound_power_db": db,
        "min_abs_separation_pct": sep,
        "min_running_mode_offset": offset,
    }
    return CaseRecord(index=0, inputs={}, hash="x", outputs=outputs)


def test_speed_trend_is_the_least_squares_slope_per_doubling(data):
    # dB = 50 + 5 log2(n / 1000): exactly 5 dB per doubling
    runs, records = [], []
    for n in (1000.0, 1500.0, 2000.0):
        case = data.case(f"L3-350N-{n:g}rpm")
        runs.append((case, data.default_parameters(case)))
        records.append(_record(50.0 + 5.0 * math.log2(n / 1000.0), sep=abs(n - 1500.0) / 100))
    rows = trend_rows(runs, records)
    speed = [r for r in rows if r["trend"] == "speed_doubling"]
    assert len(speed) == 1
    assert speed[0]["value_db"] == pytest.approx(5.0, abs=1e-12)
    resonance = [r for r in rows if r["trend"] == "resonance"]
    assert [r["crank_speed_rpm"] for r in resonance] == [2000.0, 1500.0, 1000.0]  # loudest first


def test_resonance_ranks_at_static_and_running_tensions(data):
    # louder the nearer the running-tension mode (offset falls as dB rises: rank
    # correlation -1); the static separations rise with the level instead (+1)
    runs, records = [], []
    for k, n in enumerate((1000.0, 1500.0, 2000.0)):
        case = data.case(f"L3-350N-{n:g}rpm")
        runs.append((case, data.default_parameters(case)))
        records.append(_record(60.0 + k, sep=1.0 + k, offset=0.4 - 0.1 * k))
    rows = {r["trend"]: r for r in trend_rows(runs, records)}
    assert rows["resonance_rank_correlation"]["detail"].endswith(
        "dB with absolute separation (static tensions): 1.00"
    )
    assert rows["running_resonance_rank_correlation"]["detail"].endswith(
        "distance from a span mode at the running tensions: -1.00"
    )
    loudest = next(r for r in trend_rows(runs, records) if r["trend"] == "resonance")
    assert loudest["detail"] == (
        "smallest absolute separation of a span mode 3.0 % (static tensions); "
        "at the running tensions 0.20 mode spacings"
    )


def test_summary_is_mean_bias_and_rms_of_the_differences(data):
    runs, records = [], []
    for name, db in (("L3-350N-1000rpm", 62.2), ("L3-150N-2000rpm", 52.2)):
        case = data.case(name)
        runs.append((case, data.default_parameters(case)))
        records.append(_record(db))
    table = table6_rows(data, runs, records)
    # L3-350N-1000rpm: Table 6 only (52.2 +-3); L3-150N-2000rpm: Table 6 only (56.2 +-3)
    assert [r["difference_db"] for r in table] == pytest.approx([10.0, -4.0])
    assert [r["paper_difference_db"] for r in table] == pytest.approx([13.8, 17.8])
    rows = {(r["model"], r["measurements"]): r for r in summary_rows(table)}
    ours = rows[("beltcore", "Table 6 values (+-3 dB)")]
    assert ours["count"] == 2
    assert ours["mean_bias_db"] == pytest.approx(3.0)
    assert ours["rms_error_db"] == pytest.approx(math.sqrt((100 + 16) / 2))
    assert rows[("paper", "all measured values")]["mean_bias_db"] == pytest.approx(15.8)


def test_validate_runs_a_case_for_real(cli, tmp_path):
    out = tmp_path / "val"
    args = ["validate", "--cases", "L3-350N-1000rpm", "-o", str(out), "--quiet"]
    result = cli(*args, "--settle-revolutions", "0", "--record-revolutions", "0.1")
    assert result.code == 0, result.err
    with (out / "table6.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 1
    row = rows[0]
    assert row["parameter_set"] == "table6-4"
    assert row["measured_db"] == "52.2" and row["uncertainty_db"] == "3.0"
    assert row["paper_simulated_db"] == "66.0"
    simulated = float(row["simulated_db"])
    assert math.isfinite(simulated) and 30.0 < simulated < 120.0
    assert float(row["difference_db"]) == pytest.approx(simulated - 52.2, abs=1e-9)
    assert float(row["meshing_frequency_hz"]) == pytest.approx(22 * 1000 / 60)
    for name in ("table6", "trends", "summary"):
        assert (out / f"{name}.md").read_text().startswith("# ")
    # a second run reads the cache
    again = cli(*args, "--settle-revolutions", "0", "--record-revolutions", "0.1")
    assert again.code == 0
    assert (out / "table6.csv").read_text().splitlines()[1].split(",")[12] == row["simulated_db"]


def test_a_verdict_judges_the_difference_against_uncertainty_and_spread():
    from beltcore.validation.matrix import verdict

    assert verdict(2.5, 3.0, None) == "agrees: +2.5 dB within the uncertainty (3.0 dB)"
    assert verdict(-3.5, 3.0, 1.0) == ("agrees: -3.5 dB within the uncertainty + spread (4.0 dB)")
    assert verdict(6.2, 3.0, 0.4) == "above: +6.2 dB by 2.8 dB beyond the uncertainty + spread"
    assert verdict(-1.0, None, 0.5) == "below: -1.0 dB by 0.5 dB beyond the spread"
    assert verdict(1.0, None, None) == "above: +1.0 dB"
    assert verdict(None, 3.0, 1.0) == ""


def test_validate_phases_gives_each_case_its_spread_over_the_initial_phase(cli, tmp_path):
    # The case again with its belt started half a pitch on: offset 0's run is the case's
    # own (the same level as without --phases, to the digit), the other reaches the model
    # (another level), and the spread is the span of the two.
    rows = {}
    for name, extra in (("one", []), ("two", ["--phases", "2"])):
        out = tmp_path / name
        args = ["validate", "--cases", "L3-350N-1000rpm", "-o", str(out), "--quiet", *extra]
        result = cli(*args, "--settle-revolutions", "0", "--record-revolutions", "0.1")
        assert result.code == 0, result.err
        with (out / "table6.csv").open() as f:
            rows[name] = next(iter(csv.DictReader(f)))
    one, two = rows["one"], rows["two"]
    assert one["phase_spread_db"] == "" and one["verdict"].startswith("above: ")
    assert two["simulated_db"] == one["simulated_db"]
    low, high = float(two["phase_min_db"]), float(two["phase_max_db"])
    assert low <= float(two["simulated_db"]) <= high
    assert float(two["phase_spread_db"]) == pytest.approx(high - low, abs=1e-12)
    assert high - low > 0.0
    difference = float(two["difference_db"])
    margin = 3.0 + (high - low)
    assert two["verdict"] == (
        f"above: {difference:+.1f} dB by {difference - margin:.1f} dB beyond the "
        "uncertainty + spread"
        if difference > margin
        else f"agrees: {difference:+.1f} dB within the uncertainty + spread ({margin:.1f} dB)"
    )
    result = cli("validate", "--cases", "L3-350N-1000rpm", "-o", str(tmp_path), "--phases", "0")
    assert result.code == 2
    assert result.err == "error: validate: --phases: must be an integer in 1..64 (got 0)\n"


def test_validate_bad_input_is_one_line(cli, tmp_path):
    result = cli("validate", "--cases", "L4-150N-1000rpm", "-o", str(tmp_path), "--quiet")
    assert result.code == 2
    assert result.err == (
        "error: validate: --cases: must name cases of the matrix such as L3-350N-2000rpm "
        "(got 'L4-150N-1000rpm')\n"
    )
    result = cli("validate", "--record-revolutions", "-1", "-o", str(tmp_path), "--quiet")
    assert result.code == 2
    assert result.err == (
        "error: validate: --record-revolutions: must be a finite number > 0 (got -1)\n"
    )


def test_validate_set_runs_a_model_variant_through_the_matrix(cli, tmp_path):
    # The flank force along the flank's own normal at the tooth root (the conservative
    # flank law) on one case: the tables show the values used and name the settings.
    runs = {}
    for name, extra in (
        ("paper", []),
        ("variant", ["--set", "contact.point_of_applied_force_mm=0", "--set", "belt.teeth = 217"]),
    ):
        out = tmp_path / name
        args = ["validate", "--cases", "L3-350N-1000rpm", "-o", str(out), "--quiet", *extra]
        # a quarter turn: the teeth take up the backlash and bear on their flanks
        result = cli(*args, "--settle-revolutions", "0", "--record-revolutions", "0.25")
        assert result.code == 0, result.err
        with (out / "table6.csv").open() as f:
            runs[name] = (next(iter(csv.DictReader(f))), (out / "table6.md").read_text())
    paper, variant = runs["paper"][0], runs["variant"][0]
    assert paper["point_of_applied_force_mm"] == "1.44"
    assert variant["point_of_applied_force_mm"] == "0"
    assert variant["parameter_set"] == "table6-4 + --set"
    assert runs["variant"][1].startswith(
        "# Simulated and measured sound power at the meshing frequency (paper Table 6 analogue)"
        " (with contact.point_of_applied_force_mm = 0, belt.teeth = 217)\n"
    )
    assert variant["simulated_db"] != paper["simulated_db"]  # the setting reached the model


def test_validate_set_and_width_bad_input_is_one_line(cli, tmp_path):
    cases = (
        (
            ["--set", "contact.x"],
            "validate: --set: must be KEY=VALUE (a dotted configuration key) (got 'contact.x')",
        ),
        (
            ["--set", "contact.backlash_mm=abc"],
            "validate: --set: VALUE must be a TOML value "
            "(quote strings) (got 'contact.backlash_mm=abc')",
        ),
        (
            ["--set", "contact.bogus_mm=1"],
            "L3-350N-1000rpm (paper-layout-3): contact.bogus_mm: "
            "unknown key; did you mean 'backlash_mm'?",
        ),
        (
            ["--sensitivity", "--set", "belt.bending_stiffness_nmm_per_deg=10"],
            "validate: --set: "
            "cannot set a parameter the sensitivity runs vary (got "
            "'belt.bending_stiffness_nmm_per_deg')",
        ),
        (
            ["--sensitivity", "--set", "belt.bending_loss_factor=0.1"],
            "validate: --set: "
            "cannot set a parameter the sensitivity runs vary (got 'belt.bending_loss_factor')",
        ),
        (
            ["--width-cases", "L3-150N-1000rpm"],
            "validate: --width-cases: must be among the cases run (got 'L3-150N-1000rpm')",
        ),
        (
            ["--width-cases", "L3-350N-1000rpm", "--width-step-mm", "0"],
            "validate: --width-step-mm: must be a finite non-zero number leaving a positive "
            "width (belt 25 mm) (got 0)",
        ),
    )
    for extra, message in cases:
        result = cli(
            "validate", "--cases", "L3-350N-1000rpm", "-o", str(tmp_path), "--quiet", *extra
        )
        assert result.code == 2
        assert result.err == f"error: {message}\n"


def test_sensitivity_runs_each_distinct_row_of_tables_4_and_5_once(data):
    from beltcore.validation.matrix import sensitivity_runs

    runs = sensitivity_runs(data)
    # Table 5 repeats Table 4 rows 1 and 2 (its rows 5 and 8) and its own row 3 (row 9)
    assert len(runs) == 3 + 15 - 3
    names = [p.name for _, p in runs]
    assert "table5-5" not in names and "table5-8" not in names and "table5-9" not in names
    assert all(case.key() == (p.layout, p.preload_n, p.crank_speed_rpm) for case, p in runs)


def test_sensitivity_rows_show_the_measured_value_of_their_own_table(data):
    from beltcore.validation.matrix import sensitivity_rows, sensitivity_runs

    runs = sensitivity_runs(data)
    rows = sensitivity_rows(data, runs, [_record(70.0) for _ in runs])
    by_name = {r["parameter_set"]: r for r in rows}
    assert by_name["table5-11"]["measured_db"] == 52.4  # Table 5 (Table 6 says 53.4)
    assert by_name["table5-3"]["measured_db"] == 53.6
    assert by_name["table4-1"]["measured_db"] == 60.4
    assert by_name["table4-1"]["measured_source"] == "Tables 4 and 5, experimental column"
    assert by_name["table5-7"]["paper_simulated_db"] == 91.0
    assert all(r["simulated_db"] == 70.0 for r in rows)


def _spec_pair(data, variant, step_mm=10.0):
    from beltcore.config import resolve_spec
    from beltcore.validation import widened_settings

    case = data.case("L3-350N-2000rpm")
    params = data.default_parameters(case)
    config = case_config(case, params)
    wide = case_config(case, params, overrides=widened_settings(config, step_mm, variant))
    return config, wide, resolve_spec(config), resolve_spec(wide)


def test_a_wider_radiating_strip_leaves_the_model_spec_as_it_was(data):
    config, wide, spec, spec_wide = _spec_pair(data, "strip")
    assert spec_wide == spec  # the same simulation, bit for bit
    assert config.acoustics.strip_width_mm is None
    assert wide.acoustics.strip_width_mm == 35.0
    assert wide.belt == config.belt


def test_a_wider_section_scales_what_the_width_carries(data):
    from beltcore.validation import WIDTH_PROPORTIONAL_KEYS

    config, wide, spec, spec_wide = _spec_pair(data, "section")
    ratio = 35.0 / 25.0
    for dotted in WIDTH_PROPORTIONAL_KEYS:
        table, field = dotted.split(".")
        base = getattr(getattr(config, table), field)
        assert getattr(getattr(wide, table), field) == pytest.approx(base * ratio, rel=1e-15)
    # default inertias: solid discs belt width + 5 mm wide, 30 -> 40 mm
    for p0, p1 in zip(spec["pulley"], spec_wide["pulley"], strict=True):
        assert p1["inertia_kg_m2"] == pytest.approx(p0["inertia_kg_m2"] * 40.0 / 30.0, rel=1e-12)
    assert wide.preload == config.preload
    assert wide.contact.friction_coefficient == config.contact.friction_coefficient
    assert spec_wide["belt"]["pitch_m"] == spec["belt"]["pitch_m"]


def test_width_trend_is_the_level_difference_scaled_to_10mm(data):
    from beltcore.validation.matrix import width_rows

    case = data.case("L3-350N-2000rpm")
    base = {case.key(): _record(80.0)}
    failed = CaseRecord(index=0, inputs={}, hash="y", error="integrator failed")
    rows = width_rows(
        base, [(case, "strip", 25.0), (case, "section", 25.0)], [_record(84.5), failed], 5.0
    )
    assert [r["trend"] for r in rows] == ["width_10mm_strip", "width_10mm_section"]
    assert rows[0]["value_db"] == pytest.approx(9.0, abs=1e-12)  # 4.5 dB per 5 mm
    assert rows[0]["detail"].endswith("; 25 -> 30 mm: 80.00 -> 84.50 dB")
    assert rows[1]["value_db"] is None
    assert rows[1]["detail"].endswith("failed: integrator failed")


def test_validate_width_trend_runs_the_case_with_a_wider_belt(cli, tmp_path):
    import json

    out = tmp_path / "width"
    args = ["validate", "--cases", "L3-350N-1000rpm", "--width-cases", "L3-350N-1000rpm"]
    result = cli(
        *args, "-o", str(out), "--quiet", "--settle-revolutions", "0", "--record-revolutions", "0.1"
    )
    assert result.code == 0, result.err
    with (out / "trends.csv").open() as f:
        rows = {r["trend"]: r for r in csv.DictReader(f)}
    with (out / "table6.csv").open() as f:
        db0 = float(next(iter(csv.DictReader(f)))["simulated_db"])
    runs = [json.loads(p.read_text())["outputs"] for p in sorted((out / "cache").glob("*.json"))]
    assert len(runs) == 3
    by_db = {round(r["total_sound_power_db"], 9): r for r in runs}
    base = by_db.pop(round(db0, 9))
    for variant in ("strip", "section"):
        row = rows[f"width_10mm_{variant}"]
        db1 = float(row["detail"].rsplit("-> ", 1)[1].removesuffix(" dB"))
        assert float(row["value_db"]) == pytest.approx(db1 - db0, abs=0.006)  # 2-decimal detail
        assert row["paper"] == "more than +3 dB per +10 mm (measured)"
    # the strip variant is the case's own simulation (its wall-clock time too: shared)
    strip = next(r for r in by_db.values() if r["solver.wall_s"] == base["solver.wall_s"])
    assert strip["bem_faces"] > base["bem_faces"]
    for key, value in base.items():
        if key.startswith(("solver.", "span[")) and key.endswith(("_n", "steps", "events")):
            assert strip[key] == value, key


def test_the_adjuster_meets_the_preload_on_paper_layout_2(data):
    # The relaxed chain of layout 2 at 150 N is a third softer than the ideal polygon:
    # steps on the polygon's slope alone left 150.143 N after six of them.
    from beltcore.simulation import simulate

    case = data.case("L2-150N-1000rpm")
    short = {"simulation.settle_revolutions": 0.0, "simulation.record_revolutions": 0.06}
    result = simulate(case_config(case, data.default_parameters(case), overrides=short))
    assert result.static_tension_n == pytest.approx(150.0, abs=1e-4 * 150.0)


def test_validate_beside_shows_a_second_model_beside_the_main_one(cli, tmp_path):
    # The land-resolved belt as the main model, the paper's chain beside it: each column
    # is the level that model gives alone (the same runs, to the digit), judged alike.
    short = ["--cases", "L3-350N-1000rpm", "--quiet", "--settle-revolutions", "0"]
    short += ["--record-revolutions", "0.1"]
    land = ["--set", 'belt.model="land"', "--set", "belt.land_segments=2"]
    tables = {}
    for name, extra in (
        ("land", land),
        ("paper", []),
        ("both", [*land, "--beside", 'belt.model="paper"']),
    ):
        out = tmp_path / name
        result = cli("validate", "-o", str(out), *short, *extra)
        assert result.code == 0, result.err
        tables[name] = {}
        for table in ("table6", "trends", "summary"):
            with (out / f"{table}.csv").open() as f:
                tables[name][table] = list(csv.DictReader(f))
        tables[name]["md"] = (out / "table6.md").read_text()
    both, land_row, paper_row = (tables[n]["table6"][0] for n in ("both", "land", "paper"))
    assert both["simulated_db"] == land_row["simulated_db"]
    assert both["beside_db"] == paper_row["simulated_db"]
    assert both["beside_db"] != both["simulated_db"]
    assert both["beside_difference_db"] == paper_row["difference_db"]
    assert both["beside_verdict"] == paper_row["verdict"]  # no ensemble: the uncertainty alone
    assert both["beside_phase_spread_db"] == ""
    assert "; beside: belt.model = 'paper'" in tables["both"]["md"].split("\n")[0]
    (resonance,) = [r for r in tables["both"]["trends"] if r["trend"] == "resonance"]
    assert resonance["beside_value_db"] == paper_row["simulated_db"]
    models = [r["model"] for r in tables["both"]["summary"]]
    assert models == ["beltcore", "beltcore beside", "paper"] * 2
    beside_bias = tables["both"]["summary"][1]["mean_bias_db"]
    assert beside_bias == tables["paper"]["summary"][0]["mean_bias_db"]
    # the parameter sets' keys stay the parameter sets'
    result = cli(
        "validate", "-o", str(tmp_path / "bad"), *short,
        "--beside", "belt.bending_stiffness_nmm_per_deg=10",
    )  # fmt: skip
    assert result.code == 2
    assert result.err == (
        "error: validate: --beside: cannot set a key of the parameter sets "
        "(got 'belt.bending_stiffness_nmm_per_deg')\n"
    )
    result = cli("validate", "-o", str(tmp_path / "bad"), *short, "--beside", "belt.model")
    assert result.code == 2
    assert result.err == (
        "error: validate: --beside: must be KEY=VALUE (a dotted configuration key) "
        "(got 'belt.model')\n"
    )
