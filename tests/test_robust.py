"""Robust studies (reactionboom.robust): uncertainty sets, sampling, the study, executors, results file, CLI.

4-mode models throughout (a sample costs about 0.3 s of CPU without margins).  The file takes about 45 s
of CPU; on the shared 2-core development machine (load 10) it ran in 150 s of wall time, 60 s of it the
Dask LocalCluster's start-up and the 10 s connect timeout of the unreachable scheduler.  Now one
LocalCluster serves the module (fixture ``cluster``) and the unreachable scheduler is given a 1 s
``--scheduler-timeout`` (the CLI's default stays 10 s).
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from reactionboom.cli import main
from reactionboom.config import load_design
from reactionboom.errors import ConfigError, ParameterError, ReactionBoomError
from reactionboom.locus import root_locus
from reactionboom.params import Boom, Section, TipMass
from reactionboom.robust import (
    BANDWIDTH_FRACTION,
    UncertainParameter,
    evaluate_sample,
    load_uncertainty,
    run_study,
    uncertainty_set,
    unit_points,
)
from reactionboom.robust.study import clopper_pearson, slack, spearman
from reactionboom.statespace import BoomModel
from reactionboom.tuning import evaluate_loops

DESIGN_FILE = Path(__file__).resolve().parents[1] / "examples" / "design.toml"
N = 4  # flexible modes of every model here


@pytest.fixture(scope="module")
def design():
    return load_design(DESIGN_FILE)


# --- the [uncertainty] table ----------------------------------------------------------------------------
def test_table_forms_resolve_against_the_design(design):
    u = load_uncertainty({
        "boom": {"bending_stiffness": "+-10 %"},  # an unquoted dotted key, as TOML reads it
        "tip.mass": ["0.44 slug", "0.49 slug"],
        "vehicle.gimbal_offset[1]": "+-2 in",
        "damping.ratio": {"range": [0.001, 0.01], "distribution": "log-uniform"},
        "vehicle.pitch_inertia": {"range": "+-5 %", "distribution": "normal", "sigma": "2 %"},
        "gimbal_loop.delay": ["50 ms", "200 ms"],
    }, design=design)
    assert u.names == ("boom.bending_stiffness", "tip.mass", "vehicle.gimbal_offset[1]", "damping.ratio",
                       "vehicle.pitch_inertia", "gimbal_loop.delay")
    ei = design.config.boom.EI
    slug = 14.593902937206364
    g2 = design.config.vehicle.gimbal_offset[1]
    expected = [[0.9 * ei, 1.1 * ei], [0.44 * slug, 0.49 * slug], [g2 - 0.0508, g2 + 0.0508], [0.001, 0.01],
                [0.95 * design.config.vehicle.pitch_inertia, 1.05 * design.config.vehicle.pitch_inertia],
                [0.05, 0.2]]
    np.testing.assert_allclose(u.bounds(), expected, rtol=1e-14)  # unit conversions: a few ulps
    assert u.parameters[4].sigma == pytest.approx(0.02 * design.config.vehicle.pitch_inertia, rel=1e-14)
    np.testing.assert_allclose(u.nominal(design), [ei, design.config.tip.mass, g2, 0.005,
                                                   design.config.vehicle.pitch_inertia, 0.1], rtol=0)


@pytest.mark.parametrize("table, words", [
    ({"boom.stiffness": "+-10 %"}, "unknown config path 'boom.stiffness'"),
    ({"tip.mass": ["1 kg", "1 kg"]}, "empty range"),
    ({"tip.mass": "+-0 %"}, "empty range"),
    ({"tip.mass": ["-1 kg", "1 kg"]}, "leaves the valid domain of tip.mass (non-negative)"),
    ({"vehicle.pitch_inertia": "+-150 %"}, "leaves the valid domain"),
    ({"damping.ratio": [0.5, 1.5]}, "in [0, 1)"),
    ({"tip.mass": ["1 m", "2 m"]}, "mass"),
    ({"tip.mass": {"range": "+-5 %", "distribution": "beta"}}, "unknown distribution"),
    ({"gimbal_offset": "+-5 %"}, "unknown config path"),
    ({"vehicle.gimbal_offset[0]": {"range": [-1, 1], "distribution": "log-uniform"}}, "log-uniform"),
])
def test_bad_tables_are_one_line_errors(design, table, words):
    with pytest.raises(ConfigError) as info:
        load_uncertainty(table, design=design)
    assert words in str(info.value) and "\n" not in str(info.value)


def test_a_design_file_validates_its_table(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[uncertainty]\ntip.mass = ["-1 kg", "1 kg"]\n')
    with pytest.raises(ConfigError, match=r"bad.toml: \[uncertainty\] tip.mass"):
        load_design(bad)
    good = tmp_path / "good.toml"
    good.write_text('[uncertainty]\ntip.mass = "+-5 %"\n')
    d = load_design(good)
    assert load_uncertainty(d).names == ("tip.mass",)


# --- distributions and sampling -----------------------------------------------------------------------------
def test_inverse_cdfs():
    u = uncertainty_set([UncertainParameter("tip.mass", 1.0, 3.0),
                         UncertainParameter("damping.ratio", 1e-3, 1e-2, "log-uniform"),
                         UncertainParameter("wheel.inertia", 1.0, 2.0, "normal", sigma=0.1)])
    v = u.values([[0.0, 0.0, 0.0], [0.5, 0.5, 0.5], [1.0, 1.0, 1.0]])
    assert v[0].tolist() == [1.0, 1e-3, 1.0] and v[2].tolist() == [3.0, 1e-2, 2.0]  # the ends exactly
    assert v[1, 0] == 2.0 and v[1, 1] == pytest.approx(math.sqrt(1e-5), rel=1e-14) and v[1, 2] == pytest.approx(1.5)
    # the normal truncated at 5 sigma: its quartiles are those of the normal, 0.6745 sigma from the mean
    q = u.values([[0.5, 0.5, 0.75]])[0, 2]
    assert q == pytest.approx(1.5 + 0.6744897501960817 * 0.1, rel=1e-6)


def test_monte_carlo_points_depend_on_seed_and_index_only():
    a = unit_points("mc", 5, 3, seed=7)
    b = unit_points("mc", 9, 3, seed=7)
    assert np.array_equal(a, b[:5])
    assert np.array_equal(a[3], np.random.default_rng([7, 3]).random(3))
    assert not np.array_equal(a, unit_points("mc", 5, 3, seed=8))


def test_lhs_sobol_corners():
    lhs = unit_points("lhs", 8, 2, seed=1)
    for j in range(2):  # one point per stratum of each parameter
        assert sorted(np.floor(lhs[:, j] * 8).astype(int).tolist()) == list(range(8))
    sobol = unit_points("sobol", 8, 2, seed=1)
    assert np.array_equal(sobol, unit_points("sobol", 8, 2, seed=1)) and np.all((sobol >= 0) & (sobol < 1))
    corners = unit_points("corners", None, 3)
    assert corners.shape == (8, 3) and {tuple(c) for c in corners} == {(a, b, c) for a in (0, 1) for b in (0, 1)
                                                                        for c in (0, 1)}
    with pytest.raises(ParameterError, match="samples must be a positive integer"):
        unit_points("mc", 0, 2)


def test_apply_sets_every_kind_of_path(design):
    u = load_uncertainty({"boom.bending_stiffness": "+-10 %", "vehicle.gimbal_offset[0]": "+-1 in",
                          "gimbal_loop.lowpass_frequency": "+-10 %", "wheel_loop.K_W": "+-10 %",
                          "orbit.rate": "+-1 %"}, design=design)
    values = u.bounds()[:, 1]
    d = u.apply(design, values)
    assert u.nominal(d).tolist() == values.tolist()
    assert isinstance(d.config.boom.section, Section)
    assert d.config.boom.mass_per_length == design.config.boom.mass_per_length
    assert d.gimbal.K_B == design.gimbal.K_B and d.gimbal.delay == design.gimbal.delay


# --- the study ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("parameter, path", [("tip_mass", "tip.mass"), ("boom_length", "boom.length"),
                                             ("vehicle_inertia", "vehicle.pitch_inertia")])
def test_single_parameter_study_reproduces_the_root_locus_sweep(design, parameter, path):
    u = load_uncertainty({path: "+-20 %"}, design=design)
    values = np.array([u.bounds()[0, 0], u.bounds()[0, 1]])
    study = run_study(design, u, points=values[:, None], n_modes=N, margins=False)
    rl = root_locus(design.boom_model(n_modes=N), parameter, values, gimbal=design.gimbal, wheel=design.wheel,
                    refine=False)
    for i, sample in enumerate(study.samples):
        ours = np.sort_complex(np.array([p.value for p in sample.poles]))
        # the same closed-loop matrix; both paths report its eigenvalues through reactionboom.spectrum, each
        # within 1e-9 relative of the exact ones (its stated bound, REFINE_BOUND and the refinement), so
        # within 2e-9 of each other; exact zeros are exact in both
        np.testing.assert_allclose(ours, np.sort_complex(rl.loci[i]), rtol=2e-9, atol=0.0)


def test_monte_carlo_agrees_with_a_brute_force_loop(design):
    seed, n = 3, 6
    u = load_uncertainty({"tip.mass": "+-5 %", "boom.bending_stiffness": "+-10 %"}, design=design)
    study = run_study(design, u, samples=n, seed=seed, n_modes=N, margins=False)
    # independently: the points, the satellites, the models and the requirements
    c = design.config
    basis = design.model.basis
    nominal_bw = evaluate_loops(BoomModel(c, n_modes=N, basis=basis), design.gimbal, design.wheel
                                ).requirement("bandwidth_hz").achieved
    passed, achieved = Counter(), {}
    for i in range(n):
        t = np.random.default_rng([seed, i]).random(2)
        tip = 0.95 * c.tip.mass + t[0] * (1.05 * c.tip.mass - 0.95 * c.tip.mass)
        ei = 0.9 * c.boom.EI + t[1] * (1.1 * c.boom.EI - 0.9 * c.boom.EI)
        config = dataclasses.replace(c, tip=TipMass(tip),
                                     boom=Boom(c.boom.length, Section(c.boom.mass_per_length, ei)))
        r = evaluate_loops(BoomModel(config, n_modes=N, basis=basis), design.gimbal, design.wheel)
        for q in r.requirements:
            if q.name == "delay":
                continue
            met = q.achieved >= BANDWIDTH_FRACTION * nominal_bw if q.name == "bandwidth_hz" else q.met
            passed[q.name] += bool(met)
            achieved[q.name, i] = q.achieved
    assert {s.name: s.passed for s in study.summaries} == dict(passed)
    for (name, i), value in achieved.items():  # same values up to the rounding of the range ends (1 ulp)
        assert study.achieved(name)[i] == pytest.approx(value, rel=1e-9, abs=1e-300)
    s = study.summary("rigid_damping")
    assert s.fraction == s.passed / n and s.interval == clopper_pearson(s.passed, n)
    worst = int(np.argmin(study.achieved("rigid_damping")))
    assert s.worst_index == worst and s.worst_parameters == tuple(study.values[worst])
    assert "rigid_damping" in study.report() and json.dumps(study.as_dict(), allow_nan=False)
    assert repr(study).startswith("<RobustStudy 6 mc samples of 2 parameters")
    assert "<table" in study._repr_html_() and "rigid_damping" in study._repr_html_()
    ranked = study.worst_samples("rigid_damping", 3)
    assert ranked[0].index == worst and [r.requirements["rigid_damping"][0] for r in ranked] == \
        sorted(study.achieved("rigid_damping"))[:3]


def test_statistics_helpers():
    assert clopper_pearson(0, 10)[0] == 0.0 and clopper_pearson(10, 10)[1] == 1.0
    lo, _ = clopper_pearson(10, 10)
    assert lo == pytest.approx(0.025 ** (1 / 10), rel=1e-12)  # k = n: the lower end solves p^n = a/2
    assert slack(">=", 1.0, 2.0) == -1.0 and slack("<=", 1.0, 2.0) == 1.0 and slack(">=", math.nan, 0) == -math.inf
    x = np.arange(6.0)
    assert spearman(x, x ** 3) == pytest.approx(1.0) and spearman(x, -x) == pytest.approx(-1.0)
    assert math.isnan(spearman(x, np.ones(6)))


def test_a_sample_that_cannot_be_built_fails_every_requirement(design):
    u = load_uncertainty({"boom.thickness": ["1e-5 m", "0.02 m"]}, design=design)  # beyond half the diameter
    r = evaluate_sample(design, [0.02], u, n_modes=N, margins=False)
    assert r.error and "thickness" in r.error and not r.ok


def test_margins_are_measured(design):
    u = load_uncertainty({"tip.mass": "+-5 %"}, design=design)
    r = evaluate_sample(design, u.nominal(design), u, n_modes=N)
    from reactionboom.margins import margins

    m = margins(design.boom_model(n_modes=N), "gimbal", gimbal=design.gimbal, wheel=design.wheel)
    assert r.margins["gimbal"] == {"phase_margin_deg": m.phase_margin, "delay_margin_s": m.delay_margin,
                                   "disk_alpha": m.disk.alpha}
    assert r.stable and set(r.margins) == {"gimbal", "wheel"}


# --- executors and the results file -------------------------------------------------------------------------
def _fingerprint(study):
    return [(s.index, s.values, s.requirements, tuple(p.value for p in s.poles), s.error) for s in study.samples]


@pytest.fixture(scope="module")
def serial(design, tmp_path_factory):
    u = load_uncertainty({"tip.mass": "+-5 %", "damping.ratio": {"range": [0.001, 0.01],
                                                                 "distribution": "log-uniform"}}, design=design)
    csv = tmp_path_factory.mktemp("robust") / "serial.csv"
    return u, csv, run_study(design, u, samples=4, seed=11, n_modes=N, margins=False, batch_size=1, csv=csv)


def test_local_processes_give_identical_results(design, serial):
    u, _, study = serial
    other = run_study(design, u, samples=4, seed=11, n_modes=N, margins=False, batch_size=1, workers=2)
    assert _fingerprint(other) == _fingerprint(study)
    assert other.as_dict() == study.as_dict()


@pytest.fixture(scope="module")
def cluster():
    """One Dask LocalCluster (two worker processes) for the module: its start-up is most of its cost."""
    distributed = pytest.importorskip("dask.distributed", reason="dask[distributed] (the 'cluster' extra) is not "
                                      "installed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
        yield cl


def test_dask_local_cluster_gives_identical_results(design, serial, cluster):
    import dask.distributed as distributed

    u, _, study = serial
    with distributed.Client(cluster) as client:
        other = run_study(design, u, samples=4, seed=11, n_modes=N, margins=False, batch_size=1, client=client)
    by_address = run_study(design, u, samples=4, seed=11, n_modes=N, margins=False, batch_size=2,
                           scheduler=cluster.scheduler_address)  # its own client, closed after
    assert _fingerprint(other) == _fingerprint(study) == _fingerprint(by_address)
    assert other.as_dict() == study.as_dict() == by_address.as_dict()


def test_results_file_resumes_and_refuses_another_study(design, serial, tmp_path):
    u, csv, study = serial
    lines = csv.read_text().splitlines(keepends=True)
    assert len(lines) == 5
    part = tmp_path / "part.csv"
    part.write_text("".join(lines[:3]) + lines[3][:10])  # two whole rows and a torn one
    seen = []
    resumed = run_study(design, u, samples=4, seed=11, n_modes=N, margins=False, csv=part,
                        progress=lambda done, total, what: seen.append(done))
    assert seen[0] == 2 and seen[-1] == 4
    assert [(s.index, s.values, s.requirements) for s in resumed.samples] == \
        [(s.index, s.values, s.requirements) for s in study.samples]
    assert resumed.as_dict() == study.as_dict()
    assert sorted(part.read_text().splitlines()[1:]) == sorted(x.rstrip("\n") for x in lines[1:])
    with pytest.raises(ReactionBoomError, match="other parameter values"):
        run_study(design, u, samples=4, seed=12, n_modes=N, margins=False, csv=part)


# --- command line -------------------------------------------------------------------------------------------
def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("table, words", [
    ('boom.stiffness = "+-10 %"', "unknown config path"),
    ('tip.mass = ["1 kg", "1 kg"]', "empty range"),
    ('tip.mass = ["-1 kg", "1 kg"]', "valid domain"),
])
def test_cli_bad_uncertainty(capsys, tmp_path, table, words):
    f = tmp_path / "u.toml"
    f.write_text(f"[uncertainty]\n{table}\n")
    code, out, err = _run(capsys, "robust", "--config", str(DESIGN_FILE), "--uncertainty", str(f), "--samples", "2")
    assert code == 2 and words in err and len(err.strip().splitlines()) == 1 and out == ""


def test_cli_bad_options(capsys, tmp_path):
    f = tmp_path / "u.toml"
    f.write_text('[uncertainty]\ntip.mass = "+-5 %"\n')
    base = ("robust", "--config", str(DESIGN_FILE), "--uncertainty", str(f))
    for extra, words in ((("--samples", "0"), "--samples must be a positive integer"),
                         ((), "--samples N is required"), (("--samples", "2", "--min-pass", "1.5"), "--min-pass")):
        code, _, err = _run(capsys, *base, *extra)
        assert code == 2 and words in err and len(err.strip().splitlines()) == 1
    code, _, err = _run(capsys, "robust", "--samples", "2")  # the nominal file has no [uncertainty]
    assert code == 2 and "no [uncertainty] table" in err


def test_cli_unreachable_scheduler(capsys, tmp_path):
    pytest.importorskip("dask.distributed", reason="dask[distributed] is not installed")
    f = tmp_path / "u.toml"
    f.write_text('[uncertainty]\ntip.mass = "+-5 %"\n')
    timeout = 1.0  # the CLI's default is CONNECT_TIMEOUT (10 s, stated in --help); the test gives a short one
    t0 = time.perf_counter()
    code, _, err = _run(capsys, "robust", "--config", str(DESIGN_FILE), "--uncertainty", str(f), "--samples", "2",
                        "--scheduler", "tcp://127.0.0.1:9", "--scheduler-timeout", str(timeout))
    elapsed = time.perf_counter() - t0
    assert code == 2 and "tcp://127.0.0.1:9" in err and len(err.strip().splitlines()) == 1
    assert "within 1 s" in err
    assert elapsed < timeout + 10  # the timeout given, plus start-up on a loaded machine


def test_cli_scheduler_timeout_default_and_checks(capsys):
    from reactionboom.cli import build_parser
    from reactionboom.robust.executors import CONNECT_TIMEOUT

    sub = next(a for a in build_parser()._actions if a.dest == "command" or (getattr(a, "choices", None)
               and "robust" in (a.choices or {})))
    text = " ".join(sub.choices["robust"].format_help().split())
    assert CONNECT_TIMEOUT == 10.0 and "before a one-line error (default 10)" in text  # the default --help states
    for extra, words in ((("--scheduler-timeout", "0", "--scheduler", "tcp://x:1"), "positive number"),
                         (("--scheduler-timeout", "1"), "belongs to --scheduler")):
        code, _, err = _run(capsys, "robust", "--samples", "1", *extra)
        assert code == 2 and words in err and len(err.strip().splitlines()) == 1


def test_cli_study_json_and_exit_status(capsys, tmp_path):
    f = tmp_path / "u.toml"
    f.write_text('[uncertainty]\ntip.mass = "+-1 %"\n')
    code, out, _ = _run(capsys, "robust", "--config", str(DESIGN_FILE), "--uncertainty", str(f), "--samples", "2",
                        "--modes", "4", "--no-margins", "--json", "--min-pass", "0.5")
    data = json.loads(out)
    assert code == (0 if data["ok"] else 1) and data["samples"] == 2 and data["n_modes"] == 4


# --- the spec's [robust] table and reactionboom.testing -------------------------------------------------------
def test_spec_robust_table_and_assert_robust(capsys, tmp_path, design):
    from reactionboom.config import spec_from_dict
    from reactionboom.testing import RobustCheckError, assert_robust

    spec = spec_from_dict({"robust": {"samples": 2, "seed": 2, "min_pass": 0.5},
                           "uncertainty": {"tip.mass": "+-1 %"}})
    assert spec.robust.samples == 2 and spec.robust.method == "mc" and spec.bounds == ()
    for bad, words in (({"robust": {"seed": 1}}, "gives no samples"), ({"robust": {"samples": 0}}, "samples = 0"),
                       ({"robust": {"samples": 2, "min_pass": 2}}, "min_pass"),
                       ({"robust": {"samples": 2, "method": "grid"}}, "method"),
                       ({"uncertainty": {"tip.mass": "+-1 %"}}, "without [robust]")):
        with pytest.raises(ConfigError, match=words.replace("[", r"\[").replace("]", r"\]")):
            spec_from_dict(bad)
    f = tmp_path / "spec.toml"
    f.write_text('[robust]\nsamples = 2\nmin_pass = 0.01\n[uncertainty]\n"gimbal_loop.delay" = ["90 ms", "110 ms"]\n')
    code, out, _ = _run(capsys, "poles", "--closed-loop", "--config", str(DESIGN_FILE), "--check", str(f),
                        "--modes", "2", "--json")
    data = json.loads(out)
    assert code == 0 and data["robust"]["samples"] == 2 and data["robust"]["parameters"] == ["gimbal_loop.delay"]
    code, _, err = _run(capsys, "poles", "--config", str(DESIGN_FILE), "--check", str(f), "--modes", "2")
    assert code == 2 and "--closed-loop" in err
    with pytest.raises(RobustCheckError, match=r"NOT ROBUST: .*min_flexible_damping"):
        assert_robust(design, {"damping.ratio": [0.001, 0.002]}, samples=2, n_modes=2)
    study = assert_robust(design, {"damping.ratio": [0.006, 0.007]}, samples=2, n_modes=2, min_pass=0.01)
    assert study.summary("min_flexible_damping").passed == 2


def test_pass_fraction_plot(serial):
    from reactionboom.plots import pass_fraction_plot

    _, _, study = serial
    cplt = pass_fraction_plot(study)
    bars = cplt.lines[0, 0]
    assert [b.get_width() for b in bars] == [s.fraction for s in study.summaries]
    with pytest.raises(ParameterError):
        pass_fraction_plot("not a study")


def test_an_interrupted_study_keeps_its_finished_samples(design, serial, tmp_path):
    u, _, study = serial
    csv = tmp_path / "interrupted.csv"

    def interrupt(done, total, what):
        if done == 1:  # after the first batch was written
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_study(design, u, samples=2, seed=11, n_modes=N, margins=False, batch_size=1, csv=csv, progress=interrupt)
    assert len(csv.read_text().splitlines()) == 2  # the header and the finished sample
    resumed = run_study(design, u, samples=2, seed=11, n_modes=N, margins=False, csv=csv)
    # Monte Carlo sample i depends on (seed, i) only: the first two of the 4-sample study
    assert [s.requirements for s in resumed.samples] == [s.requirements for s in study.samples[:2]]
