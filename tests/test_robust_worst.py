"""Worst case and robust tuning (reactionboom.robust.worst, reactionboom.robust.robust_tuning).

Every test runs on the 4-mode nominal model with two uncertain parameters (tip mass +-10 %, boom EI
+-20 %, uniform): the study engine's :class:`~reactionboom.robust.uncertainty.UncertaintySet`, read by
``load_uncertainty`` from a dict (:data:`BOX`).  One measurement is ~0.3 s, a tuning ~8 s: the counts are small.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from reactionboom.config.design import load_design
from reactionboom.errors import ParameterError
from reactionboom.params import Boom, Config, Section, TipMass, nominal
from reactionboom.robust.robust_tuning import design_set, robust_tune
from reactionboom.robust.uncertainty import UncertaintySet, load_uncertainty
from reactionboom.robust.worst import box_points, objective_value, rebuild, worst_case
from reactionboom.statespace import BoomModel
from reactionboom.tuning import evaluate_loops

#: One pytest-xdist worker runs this file (pyproject's --dist loadgroup): its module fixture (a nominal
#: tuning and a worst-case search, ~1 min) is built once, not once per worker.
pytestmark = pytest.mark.xdist_group("test_robust_worst")

N_MODES = 4


#: The box of every test: tip mass +-10 %, boom EI +-20 %, uniform (the real [uncertainty] table's syntax).
BOX = {"tip.mass": "+-10 %", "boom.bending_stiffness": "+-20 %"}


def fresh_model(tip_mass: float, ei: float) -> BoomModel:
    """The satellite built by hand from the nominal parameters (nothing of the search reused)."""
    c = nominal()
    config = Config(boom=Boom(length=c.boom.length, section=Section(mass_per_length=c.boom.mass_per_length, EI=ei)),
                    tip=TipMass(mass=tip_mass), vehicle=c.vehicle, wheel=c.wheel, orbit=c.orbit, damping=c.damping)
    return BoomModel(config, n_modes=N_MODES)


@pytest.fixture(scope="module")
def design():
    return load_design()


@pytest.fixture(scope="module")
def uncertainty(design):
    return load_uncertainty(BOX, design=design)


def test_the_box_is_the_real_uncertainty_set(design, uncertainty):
    # uniform on +-10 % and +-20 % of the design's own values: the unit cube maps linearly onto the box
    assert isinstance(uncertainty, UncertaintySet) and uncertainty.names == tuple(BOX)
    base = uncertainty.nominal(design)
    assert base.tolist() == [design.config.tip.mass, design.config.boom.EI]
    unit = np.array([[0.0, 1.0], [0.25, 0.5]])
    want = base * (1.0 + np.array([0.1, 0.2]) * (2.0 * unit - 1.0))
    assert uncertainty.values(unit) == pytest.approx(want, rel=1e-12)
    moved = uncertainty.apply(design, want[0])
    assert moved.config.tip.mass == want[0, 0] and moved.config.boom.EI == pytest.approx(want[0, 1], rel=1e-12)
    assert moved.config.boom.mass_per_length == pytest.approx(design.config.boom.mass_per_length, rel=1e-12)


# --- worst case ---------------------------------------------------------------------------------------
N_RANDOM = 16  # random satellites the search must beat (the 1e4 is the study engine's benchmark)


def test_worst_case_beats_random_samples_and_is_checked_by_rebuilding(design, uncertainty):
    rng = np.random.default_rng(20261217)
    unit = rng.random((N_RANDOM, 2))
    values = uncertainty.values(unit)
    random = [evaluate_loops(fresh_model(m, ei), design.gimbal, design.wheel).requirement(
        "min_gain_margin_gimbal").achieved for m, ei in values]
    # the search does not start from these samples: its own 6-point Latin hypercube
    found = worst_case(design, uncertainty, "gain_margin", n_modes=N_MODES, n_start=6, max_evaluations=16)
    assert found.value <= min(random)
    assert found.value < found.nominal_value
    assert found.evaluations <= 6 + 16
    # the check inside (the satellite rebuilt from a design file) and one here, by hand: the same floats in,
    # the same arithmetic (one thread), so the same value to rounding
    assert found.checked == pytest.approx(found.value, rel=1e-9)
    tip, ei = found.values
    by_hand = evaluate_loops(fresh_model(tip, ei), design.gimbal, design.wheel)
    assert objective_value(by_hand, "gain_margin")[0] == pytest.approx(found.value, rel=1e-9)
    assert found.design.config.tip.mass == tip and found.design.config.boom.EI == ei
    # the least gain margin falls with a heavier tip and a softer boom: the worst corner
    assert found.unit == pytest.approx([1.0, 0.0], abs=1e-3)
    text = found.report()
    assert "tip.mass" in text and "checked" in text
    assert found.as_dict()["checked"] == found.checked
    assert "WorstCase gain_margin" in repr(found) and "<table>" in found._repr_html_()


def test_worst_case_from_given_start_points_and_objective_senses(design, uncertainty):
    start = np.array([[0.5, 0.5], [0.0, 1.0]])
    found = worst_case(design, uncertainty, "stability", n_modes=N_MODES, start=start, start_values=[-1.0, -0.5],
                       max_evaluations=0)
    # no search, the start values as given: the worst ("max") of them is the start point [0, 1]
    assert found.sense == "max" and found.value == -0.5 and found.unit.tolist() == [0.0, 1.0]
    assert found.evaluations == 0  # only the nominal measurement and the check, neither counted
    assert found.checked < 0  # the real value there (the given one was made up)
    with pytest.raises(ParameterError, match="equality requirement"):
        objective_value(found.result, "bandwidth_hz")
    with pytest.raises(ParameterError, match="unknown objective"):
        objective_value(found.result, "nonsense")


def test_rebuild_reads_back_the_same_design(design, uncertainty):
    moved = uncertainty.apply(design, [7.0, 5.0])
    again = rebuild(moved, n_modes=N_MODES)
    assert again.config == moved.config and again.loops == moved.loops and again.model.n_modes == N_MODES


def test_box_points_corners_then_latin_hypercube():
    pts = box_points([0, 0], [1, 1], 6, seed=1)
    assert sorted(map(tuple, pts[:4])) == [(0, 0), (0, 1), (1, 0), (1, 1)]
    assert np.all((pts[4:] > 0) & (pts[4:] < 1))
    assert np.array_equal(pts, box_points([0, 0], [1, 1], 6, seed=1))  # seeded
    many = box_points(np.zeros(5), np.ones(5), 8, seed=0)  # 32 corners > 8: 4 of them, then 4 LHS points
    assert np.all(np.isin(many[:4], (0.0, 1.0))) and many.shape == (8, 5)
    assert box_points([0, 0], [1, 1], 1).shape == (1, 2)  # 4 corners > 1 point: 1 // 2 = 0 corners, one LHS point
    with pytest.raises(ParameterError):
        box_points([0], [1], 0)


# --- robust tuning -------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def robust(design, uncertainty):
    return robust_tune(design, uncertainty, samples=4, n_modes=N_MODES)


def _measure_all(uncertainty, units, gimbal, wheel):
    return [evaluate_loops(fresh_model(*v), gimbal, wheel) for v in uncertainty.values(units)]


def test_robust_design_passes_where_the_nominal_fails(robust, uncertainty):
    units = design_set(uncertainty, 4)
    assert sorted(map(tuple, units)) == [(0, 0), (0, 1), (1, 0), (1, 1)]  # the corners
    names = ("rigid_damping", "libration_damping", "min_flexible_damping", "min_gain_margin_gimbal", "stability")
    # measured here, on satellites built by hand
    nominal = _measure_all(uncertainty, units, robust.nominal.gimbal, robust.nominal.wheel)
    robust_rows = _measure_all(uncertainty, units, robust.gimbal, robust.wheel)
    assert not all(r.requirement(n).met for r in nominal for n in names)  # the nominal tuning fails some member
    assert all(r.requirement(n).met for r in robust_rows for n in names)  # the robust one none
    assert robust.feasible and not robust.reason
    assert robust.rounds >= 2 and not np.all(robust.nominal_met) and np.all(robust.met)
    # the result's own table is the same measurement
    j = robust.names.index("rigid_damping")
    assert robust.achieved[:, j] == pytest.approx([r.requirement("rigid_damping").achieved for r in robust_rows],
                                                  rel=1e-9)
    # the robust loops still meet every requirement on the nominal satellite, the bandwidth included
    home = evaluate_loops(fresh_model(*uncertainty.nominal(load_design())), robust.gimbal, robust.wheel,
                          bandwidth_hz=2e-4)
    assert home.feasible, home.reason


def test_price_is_the_difference_of_measured_values(robust, uncertainty):
    model = fresh_model(*uncertainty.nominal(load_design()))
    a = evaluate_loops(model, robust.nominal.gimbal, robust.nominal.wheel)
    b = evaluate_loops(model, robust.gimbal, robust.wheel)
    price = robust.price
    for key in ("bandwidth_hz", "rigid_damping", "libration_damping", "min_gain_margin_gimbal"):
        want = b.requirement(key).achieved - a.requirement(key).achieved
        assert price[key][2] == pytest.approx(want, rel=1e-6, abs=1e-12 if key == "bandwidth_hz" else 1e-9)
    # the targets were raised, and the robust loops damp more on the nominal satellite
    assert robust.targets["rigid_damping"] > 0.7 or robust.targets["libration_damping"] > 0.5
    assert price["rigid_damping"][2] > 0 or price["libration_damping"][2] > 0
    text = robust.report()
    assert "price on the nominal satellite" in text and "robust: every member" in text
    d = robust.as_dict()
    assert d["feasible"] and d["price"]["bandwidth_hz"]["difference"] == pytest.approx(price["bandwidth_hz"][2])
    assert "<table>" in robust._repr_html_() and "RobustTuning robust" in repr(robust)


def test_not_robust_names_the_requirement_and_the_parameter(design, uncertainty, robust):
    # one tuning allowed: the nominal one (given: the fixture's), which fails on the corners; the limiting
    # requirement is named, and the parameter that alone does the most damage to it
    r = robust_tune(design, uncertainty, samples=4, n_modes=N_MODES, max_rounds=1, nominal=robust.nominal)
    assert r.result is robust.nominal and r.rounds == 1
    assert not r.feasible and "not robust after 1 tunings" in r.reason
    lim = r.limiting
    assert lim["requirement"] in ("rigid_damping", "libration_damping")
    assert lim["parameter"] in uncertainty.names
    # the one-at-a-time check, here: that parameter alone at the worst member's value does more damage
    worst = r.values[lim["member"]]
    base = uncertainty.nominal(design)
    alone = []
    for i in range(2):
        v = base.copy()
        v[i] = worst[i]
        alone.append(evaluate_loops(fresh_model(*v), r.gimbal, r.wheel).requirement(lim["requirement"]).achieved)
    assert uncertainty.names[int(np.argmin(alone))] == lim["parameter"]
    assert math.isfinite(lim["parameter_value"])


def test_given_members_keep_what_they_change_in_their_loops(design, uncertainty, robust):
    # a model member takes the tuned loops; a design member with its own pick-off delay (an uncertain loop
    # parameter) keeps that delay with the tuned gains
    slow = dataclasses.replace(design, gimbal=dataclasses.replace(design.gimbal, delay=0.3))
    model = fresh_model(*uncertainty.values([[1.0, 0.0]])[0])
    r = robust_tune(design, members=[model, slow], n_modes=N_MODES, max_rounds=1, nominal=robust.nominal)
    g, w = robust.nominal.gimbal, robust.nominal.wheel
    want = [evaluate_loops(model, g, w), evaluate_loops(fresh_model(*uncertainty.nominal(design)),
                                                        dataclasses.replace(g, delay=0.3), w)]
    j = r.names.index("min_gain_margin_gimbal")
    assert r.achieved[:, j].tolist() == [x.requirement("min_gain_margin_gimbal").achieved for x in want]
    assert want[1].requirement("min_gain_margin_gimbal").achieved != \
        evaluate_loops(fresh_model(*uncertainty.nominal(design)), g, w).requirement(
            "min_gain_margin_gimbal").achieved  # the delay matters: the member's was used
    assert r.parameters == () and r.units is None
    if not r.feasible:
        assert r.limiting["member"] in (0, 1) and "parameter" not in r.limiting
    with pytest.raises(ParameterError, match="member satellites"):
        robust_tune(design, n_modes=N_MODES, nominal=robust.nominal)


def test_a_failing_gimbal_margin_is_bought_with_bandwidth(design, uncertainty):
    # the soft-boom satellite (EI -20 %) misses a 5x gimbal margin with the nominal tuning (4.79); the tuner's
    # roll-off already gives the most flexible slack, so the bandwidth target is lowered (slope -3)
    r = robust_tune(design, uncertainty, samples=[[0.5, 0.0]], n_modes=N_MODES,
                    requirements={"min_gain_margin": 5.0})
    j = r.names.index("min_gain_margin_gimbal")
    assert not r.nominal_met[0, j] and r.feasible and r.rounds == 2
    assert r.targets["bandwidth_hz"] < 2e-4 and r.targets.get("min_gain_margin") == 5.0
    member = fresh_model(*uncertainty.values([[0.5, 0.0]])[0])
    assert evaluate_loops(member, r.gimbal, r.wheel).requirement("min_gain_margin_gimbal").achieved >= 5.0
    home = fresh_model(*uncertainty.nominal(design))
    a, b = (evaluate_loops(home, x.gimbal, x.wheel).requirement("bandwidth_hz").achieved for x in (r.nominal, r.result))
    assert r.price["bandwidth_hz"][2] == pytest.approx(b - a, rel=1e-6) and b < a  # the price: bandwidth
    assert "bandwidth_hz 0.0002 -> " in r.report()


# --- the command line: tune --uncertainty -------------------------------------------------------------
def test_robust_tune_command_prints_writes_and_exits_by_the_verdict(design, robust, tmp_path, capsys, monkeypatch):
    import argparse
    import json

    import reactionboom.robust.robust_tuning as rt
    from reactionboom.cli._tune import robust_tune_command

    # the command's plumbing (print, write, exit status), not the tuner: tune_loops gives the fixture's nominal
    # tuning (the same model and requirements), and satellites as good as nominal need no second tuning
    calls = []
    monkeypatch.setattr(rt, "tune_loops", lambda model, **req: calls.append(req) or robust.nominal)
    tiny = load_uncertainty({"tip.mass": "+-0.01 %", "boom.bending_stiffness": "+-0.01 %"}, design=design)
    out = tmp_path / "robust.toml"
    args = argparse.Namespace(seed=None, write_config=str(out), force=False, json=True, uncertainty="<dict>")
    status = robust_tune_command(args, design, tiny, samples=1, requirements={"diagnose": True}, n_modes=N_MODES,
                                 basis="cantilever-tip")
    printed = json.loads(capsys.readouterr().out)
    assert status == 0 and printed["feasible"] and printed["members"] == 1 and printed["rounds"] == 1
    assert printed["written"] == str(out) and calls == [{"diagnose": False}]  # the command drops --no-diagnose
    again = load_design(out)
    assert again.gimbal.K_B == printed["robust"]["gimbal_loop"]["K_B"] and again.model.n_modes == N_MODES


def test_tune_design_samples_and_seed_need_uncertainty(capsys):
    from reactionboom.cli import main

    assert main(["tune", "--design-samples", "3", "--modes", "1"]) == 2
    assert "--design-samples belongs to the design set of --uncertainty" in capsys.readouterr().err
    assert main(["tune", "--uncertainty", "u.toml", "--loop", "gimbal", "--modes", "1"]) == 2
    assert "give --loop both" in capsys.readouterr().err


def test_tune_uncertainty_file(tmp_path, capsys):
    # the real file format: an [uncertainty] table by config path, read by load_uncertainty(path, design=...)
    from reactionboom.cli import main

    path = tmp_path / "u.toml"
    path.write_text('[uncertainty]\n"tip.mass" = "+-0.01 %"\n', encoding="utf-8")
    status = main(["tune", "--uncertainty", str(path), "--design-samples", "1", "--modes", str(N_MODES),
                   "--basis", "cantilever-tip", "--json"])
    import json

    out = json.loads(capsys.readouterr().out)
    assert status == 0 and out["feasible"] and out["parameters"] == ["tip.mass"] and out["members"] == 1


# --- robust --worst-case: the search started from a study's worst samples ------------------------------
def test_unit_is_the_inverse_of_values(design):
    u = load_uncertainty({"tip.mass": "+-10 %", "damping.ratio": {"range": [0.001, 0.01], "distribution":
                                                                   "log-uniform"},
                          "vehicle.pitch_inertia": {"range": "+-5 %", "distribution": "normal"}}, design=design)
    unit = np.array([[0.0, 0.3, 0.5], [1.0, 0.99, 0.01], [0.25, 0.0, 1.0]])
    # the inverse CDFs are exact to rounding (a few ulps of the log, of the normal's quantile)
    assert u.unit(u.values(unit)) == pytest.approx(unit, abs=1e-9)
    assert u.unit(u.bounds().T).tolist() == [[0, 0, 0], [1, 1, 1]]


def test_cli_objectives_are_the_search_objectives():
    from reactionboom.cli._robust import AUTO as CLI_AUTO
    from reactionboom.cli._robust import OBJECTIVES as CLI_OBJECTIVES
    from reactionboom.robust.worst import AUTO, OBJECTIVES

    assert CLI_OBJECTIVES == tuple(OBJECTIVES) and CLI_AUTO == AUTO


def test_robust_worst_case_is_at_least_as_bad_as_the_worst_sample(tmp_path, capsys):
    import json

    from reactionboom.cli import main

    path = tmp_path / "u.toml"
    path.write_text('[uncertainty]\n"tip.mass" = "+-10 %"\n"boom.bending_stiffness" = "+-20 %"\n', encoding="utf-8")
    argv = ["robust", "--uncertainty", str(path), "--samples", "6", "--modes", str(N_MODES), "--no-margins",
            "--json", "--worst-case", "min_gain_margin_gimbal", "--worst-evaluations", "8"]
    assert main(argv) in (0, 1)
    out = json.loads(capsys.readouterr().out)
    summary = next(s for s in out["summaries"] if s["name"] == "min_gain_margin_gimbal")
    found = out["worst_case"]
    assert found["objective"] == "min_gain_margin_gimbal" and found["sense"] == "min"
    # started from the study's 5 worst samples (their values given), then at most 8 more measurements
    assert found["start_points"] == 5 and found["evaluations"] <= 8
    assert found["start_value"] == summary["worst_value"]
    # at least as bad as the worst of the study's samples, and so is the satellite rebuilt from scratch
    assert found["value"] <= summary["worst_value"]
    assert found["checked"] == pytest.approx(found["value"], rel=1e-9)
    assert found["checked"] <= summary["worst_value"] * (1 + 1e-9)
    # the same satellite built by hand here gives the same margin
    tip, ei = (p["value"] for p in found["parameters"])
    by_hand = evaluate_loops(fresh_model(tip, ei), load_design().gimbal, load_design().wheel)
    assert by_hand.requirement("min_gain_margin_gimbal").achieved == pytest.approx(found["checked"], rel=1e-9)
    # the text form: the table, then the worst satellite and its check
    assert main([a for a in argv if a != "--json"]) in (0, 1)
    text = capsys.readouterr().out
    assert "worst case of" in text and "checked on the satellite rebuilt from scratch" in text


@pytest.fixture(scope="module")
def damping_study(design):
    """3 satellites of boom damping 0.001 to 0.004 (the flexible damping requirement fails most), 2 modes."""
    from reactionboom.robust import run_study

    u = load_uncertainty({"damping.ratio": [0.001, 0.004]}, design=design)
    return run_study(design, u, samples=3, n_modes=2, margins=False)


def test_worst_case_objective_by_default_is_the_least_passing_requirement(damping_study):
    from reactionboom.robust import worst_objective

    study = damping_study
    fractions = {s.name: s.fraction for s in study.summaries if s.name != "bandwidth_hz"}
    chosen = worst_objective(study)
    assert fractions[chosen] == min(fractions.values()) and chosen == "min_flexible_damping"
    assert worst_objective(study, objective="gain_margin") == "gain_margin"


def test_worst_of_study_refuses_a_bad_objective_naming_it_and_the_accepted_ones(damping_study):
    # the library's own errors (ParameterError, a ValueError), raised before any measurement
    from reactionboom.robust import OBJECTIVES, worst_of_study

    study = damping_study
    with pytest.raises(ParameterError) as info:
        worst_of_study(study, study.design, study.uncertainty, objective="nonsense")
    message = str(info.value)
    assert isinstance(info.value, ValueError) and "unknown objective 'nonsense'" in message
    assert all(name in message for name in OBJECTIVES)  # the named objectives, and the study's requirements
    assert all(s.name in message for s in study.summaries if s.name != "bandwidth_hz")
    assert "bandwidth_hz" not in message
    with pytest.raises(ParameterError, match="objective 'bandwidth_hz': the bandwidth is an equality"):
        worst_of_study(study, study.design, study.uncertainty, objective="bandwidth_hz")
    for n_start in (0, 2.5, True):
        with pytest.raises(ParameterError, match="n_start must be a positive integer"):
            worst_of_study(study, study.design, study.uncertainty, n_start=n_start)
    with pytest.raises(TypeError):  # the options are keyword-only
        worst_of_study(study, study.design, study.uncertainty, "gain_margin")


def test_worst_of_study_with_no_evaluated_sample_says_so(damping_study):
    import dataclasses as dc

    from reactionboom.robust import worst_objective, worst_of_study

    empty = dc.replace(damping_study, summaries=tuple(dc.replace(s, worst_index=None)
                                                      for s in damping_study.summaries))
    for call in (lambda: worst_objective(empty), lambda: worst_of_study(empty, empty.design, empty.uncertainty)):
        with pytest.raises(ParameterError, match="no sample of the study was evaluated"):
            call()


def test_worst_of_study_starts_from_the_studys_worst_samples(damping_study):
    # no local search (max_evaluations=0): the start points are the study's 2 worst samples of the requirement,
    # their values as the study measured them, and the worst of them is the one the study names
    from reactionboom.robust import worst_of_study

    study = damping_study
    found = worst_of_study(study, study.design, study.uncertainty, objective="min_flexible_damping",
                           max_evaluations=0, n_start=2)
    summary = study.summary("min_flexible_damping")
    assert found.start_points == 2 and found.evaluations == 0 and found.sense == "min"
    assert found.value == found.start_value == summary.worst_value
    assert found.values == pytest.approx(summary.worst_parameters, rel=1e-12)
    assert found.checked == pytest.approx(found.value, rel=1e-9)  # the rebuilt satellite measures the same


def test_worst_case_option_errors(capsys):
    from reactionboom.cli import main

    for extra, words in ((["--worst-evaluations", "3"], "belongs to --worst-case"),
                         (["--worst-case", "--worst-evaluations", "-1"], "non-negative"),
                         (["--plot", "poles"], "give -o FIG")):
        assert main(["robust", "--samples", "1", *extra]) == 2
        err = capsys.readouterr().err
        assert words in err and len(err.strip().splitlines()) == 1


def test_the_command_line_names_worst_case_in_the_librarys_errors(tmp_path, capsys, monkeypatch):
    # an objective that is no requirement is refused before the study runs (a study may take hours), with the
    # library's message (reactionboom.robust.worst.check_objective, which worst_of_study uses too)
    import reactionboom.robust
    from reactionboom.cli import main

    def no_study(*args, **kwargs):
        raise AssertionError("the study ran before the --worst-case objective was checked")

    monkeypatch.setattr(reactionboom.robust, "run_study", no_study)
    path = tmp_path / "u.toml"
    path.write_text('[uncertainty]\n"damping.ratio" = [0.001, 0.004]\n', encoding="utf-8")
    argv = ["robust", "--uncertainty", str(path), "--samples", "1000", "--modes", "1", "--no-margins"]
    for name, words in (("nonsense", "unknown objective 'nonsense'; objectives: gain_margin"),
                        ("bandwidth_hz", "objective 'bandwidth_hz': the bandwidth is an equality of the tuner")):
        assert main([*argv, "--worst-case", name]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"reactionboom: error: --worst-case: {words}")
        assert len(err.strip().splitlines()) == 1


def test_a_target_out_of_reach_stops_with_a_reason():
    # a member's wheel gain margin at 0 (its flexible mode unstable): no multiple of the target reaches it; a
    # tiny one overflows the ratio; a finite one raises the target by (required / worst) ** AIM (1 + MIN_RAISE)
    from reactionboom.robust.robust_tuning import AIM, MIN_RAISE, _raise_targets

    names, required, met = ("min_gain_margin_wheel",), np.array([2.0]), np.array([[False]])
    for worst in (0.0, 1e-250, math.inf):
        new, reason = _raise_targets({}, names, required, np.array([[worst]]), met, lower_bandwidth=True)
        assert new is None and reason.startswith("min_gain_margin_wheel would need a nominal target out of reach")
    new, reason = _raise_targets({}, names, required, np.array([[1.0]]), met, lower_bandwidth=True)
    assert reason == "" and new["min_gain_margin"] == pytest.approx(2.0 * 2.0 ** AIM * (1 + MIN_RAISE), rel=1e-12)
    new, reason = _raise_targets({"rigid_damping": 0.99}, ("rigid_damping",), np.array([0.7]), np.array([[0.5]]),
                                 met, lower_bandwidth=True)
    assert new is None and reason == "rigid_damping would need a nominal damping target of 1 or more"
