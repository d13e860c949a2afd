"""Sampled controllers and the sampled-data loop (reactionboom.sampled, reactionboom.sampled_margins).

Bounds, stated before the numbers they check:

* **Order of convergence of the closed-loop poles: 1 for every method.**  The zero-order hold acts like a
  delay of ``T / 2`` in the loop (its phase ``-w T / 2``), so the sampled loop's poles move by ``O(T)``
  whatever the controller's discretisation; the measured order ``log2(e(T) / e(T/2))`` must lie in
  ``[0.9, 1.1]`` (measured 0.992-1.003 from 40 to 320 Hz, 4 modes; 1.01-1.12 from 20 to 40 Hz, still
  pre-asymptotic).  The delta form keeps the round-off of
  the slow poles (``|z - 1|`` down to 1e-7) below 1e-9 relative, far under the errors (1e-6 to 1e-5).
* **Order of the controller alone** (its frequency response at three times the first resonance against
  the continuous one): ZOH 1, Tustin 2, matched 2, each within 0.1 (measured 0.9995-1.0000 and 1.9996-2.0000).
* **Margins**: the sampled flexible gain margin, phase, disk and delay margins converge to the continuous
  ones with order in ``[0.85, 1.15]`` (measured 0.94-1.02: they are smooth functions of the loop).
* **Construction against control.c2d + control.interconnect**: both sample the plant by the exponential
  of the same augmented matrix and join the same blocks, so they differ by round-off in ``expm``
  (a few eps of ``||A T||``, here <= 10): ``|A - A_ref| <= 1e-12 max(1, ||A_ref||)``, the same for ``B, C, D``.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from pathlib import Path

import control
import numpy as np
import pytest

from reactionboom.cli import main
from reactionboom.config import load_design
from reactionboom.errors import ParameterError
from reactionboom.margins import margins
from reactionboom.sampled import (
    METHODS,
    default_prewarp,
    discretize,
    n_delay_states,
    sampled_closed_loop,
    sampled_plant,
)
from reactionboom.sampled_margins import sampled_design, sampled_margins, sampled_poles
from reactionboom.testing import load_spec
from reactionboom.tuning import pole_groups

ROOT = Path(__file__).resolve().parent.parent
DESIGN = str(ROOT / "examples" / "design.toml")
SPEC = str(ROOT / "examples" / "poles_spec.toml")


@pytest.fixture(scope="module")
def design():
    d = load_design(DESIGN)
    model = d.boom_model(n_modes=4)
    return model, d.gimbal, d.wheel, pole_groups(model, d.gimbal, d.wheel)


def _pole_error(model, gimbal, wheel, reference, rate, method, delay="pade"):
    c = discretize(gimbal, wheel, 1.0 / rate, method=method, model=model)
    poles = sampled_poles(model, c, delay=delay, reference=reference)
    worst = 0.0
    for p in poles:
        refs = [q.value for q, _ in reference if q.label == p.label and abs(q.value) > 0]
        if refs:
            worst = max(worst, min(abs(p.value - v) / abs(v) for v in refs))
    return worst


@pytest.mark.parametrize("method", METHODS)
def test_sampled_poles_converge_to_the_continuous_ones_with_order_one(design, method):
    model, gimbal, wheel, reference = design
    rates = (40.0, 80.0, 160.0, 320.0)
    errors = np.array([_pole_error(model, gimbal, wheel, reference, r, method) for r in rates])
    orders = np.log2(errors[:-1] / errors[1:])
    assert errors[-1] < 5e-6  # at 320 Hz (measured 1.6e-6 to 3.6e-6)
    assert np.all((0.9 <= orders) & (orders <= 1.1)), (method, errors, orders)


@pytest.mark.parametrize(("method", "order"), [("zoh", 1.0), ("tustin", 2.0), ("matched", 2.0)])
def test_controller_alone_converges_with_the_methods_order(design, method, order):
    model, gimbal, wheel, _ = design
    w = np.array([3.0 * default_prewarp(model)])
    errors = []
    for rate in (2.0, 4.0, 8.0, 16.0):
        prewarp = 0.0 if method == "tustin" else None
        c = discretize(gimbal, wheel, 1.0 / rate, method=method, model=model, prewarp=prewarp)
        Gd, Gc = c.state_space()(np.exp(1j * w * c.period)), c.continuous()(1j * w)
        errors.append(np.max(np.abs(Gd - Gc)) / np.max(np.abs(Gc)))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(orders - order) <= 0.1), (errors, orders)


def test_tustin_prewarping_is_exact_at_the_prewarp_frequency(design):
    model, gimbal, wheel, _ = design
    from reactionboom.loops import Notch, RollOff

    w = default_prewarp(model)
    notched = dataclasses.replace(gimbal, roll_off=RollOff(lowpass_frequency=2e-3, notches=(Notch(0.3),)))
    sections = [*discretize(gimbal, wheel, 1.0, method="tustin", model=model).sections,
                *discretize(notched, wheel, 1.0, method="tustin", model=model).sections]
    assert len(sections) == 5
    c = discretize(gimbal, wheel, 1.0, method="tustin", model=model)
    for s in sections:
        Ad, Bd, Cd, Dd = s.discrete
        z = np.exp(1j * w * c.period)
        Hd = (Cd @ np.linalg.solve(z * np.eye(len(Ad)) - Ad, Bd) + Dd)[0, 0]
        A, B, C, D = s.continuous
        Hc = (C @ np.linalg.solve(1j * w * np.eye(len(A)) - A, B) + D)[0, 0]
        assert abs(Hd - Hc) <= 1e-12 * abs(Hc)


def test_sampled_margins_converge_to_the_continuous_margins(design):
    model, gimbal, wheel, _ = design
    cm = margins(model, "gimbal", gimbal=gimbal, wheel=wheel)
    for method in METHODS:
        e = []
        for rate in (10.0, 20.0, 40.0):
            sm = sampled_margins(model, discretize(gimbal, wheel, 1.0 / rate, method=method, model=model),
                                 "gimbal", delay="pade")
            e.append([abs(sm.modes[0].gain_margin / cm.modes[0].gain_margin - 1),
                      abs(sm.phase_margin / cm.phase_margin - 1), abs(sm.disk.alpha / cm.disk.alpha - 1),
                      abs(sm.delay_margin / cm.delay_margin - 1)])
        e = np.array(e)
        orders = np.log2(e[:-1] / e[1:])
        assert np.all(e[-1] < 5e-4) and np.all((0.85 <= orders) & (orders <= 1.15)), (method, e, orders)


def _close_to(a, b):
    assert a.shape == b.shape
    assert np.max(np.abs(a - b), initial=0.0) <= 1e-12 * max(1.0, np.max(np.abs(b), initial=0.0))


@pytest.mark.parametrize("method", METHODS)
def test_construction_equals_c2d_closed_by_interconnect(design, method):
    model, gimbal, wheel, _ = design
    gimbal = dataclasses.replace(gimbal, delay=0.0)
    T = 0.1
    c = discretize(gimbal, wheel, T, method=method, model=model)
    mine = sampled_closed_loop(model, c)
    plant = control.c2d(model.linearize(), T, "zoh")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = control.interconnect([plant, c.state_space()], inplist=["theta_c", "F_J", "T_D"],
                                   outlist=list(mine.output_labels), check_unused=False)
    assert mine.dt == ref.dt == T and mine.isdtime()
    assert list(mine.input_labels) == ["theta_c", "F_J", "T_D"]
    for x, y in ((mine.A, ref.A), (mine.B, ref.B), (mine.C, ref.C), (mine.D, ref.D)):
        _close_to(np.asarray(x), np.asarray(y))


def test_whole_sample_computation_delay_is_a_shift_of_the_torques(design):
    model, gimbal, _, _ = design
    gimbal = dataclasses.replace(gimbal, delay=0.0)
    T = 0.1
    mine = sampled_plant(model, gimbal, T, computation_delay=1.0)
    plant = control.c2d(model.linearize(), T, "zoh")
    n = plant.nstates
    _close_to(np.asarray(mine.A[:n, :n]), np.asarray(plant.A))
    _close_to(np.asarray(mine.A[:n, n:n + 2]), np.asarray(plant.B[:, :2]))  # the torques one sample old
    assert not np.any(mine.B[:n, :2]) and np.all(mine.B[n:n + 2, :2] == np.eye(2))


@pytest.mark.parametrize("kind", ["computation", "pickoff"])
def test_a_fractional_delay_tends_to_the_whole_sample(design, kind):
    """``(1 - d) T`` tends to ``T`` (fraction to whole sample): the non-delay poles agree to O(d)."""
    model, gimbal, wheel, reference = design
    T = 0.1
    out = []
    for frac in (1.0 - 1e-6, 1.0):
        g = dataclasses.replace(gimbal, delay=frac * T if kind == "pickoff" else gimbal.delay)
        c = discretize(g, wheel, T, method="tustin", model=model,
                       computation_delay=frac if kind == "computation" else 0.0)
        out.append({p.label: p.value for p in sampled_poles(model, c, reference=reference) if p.group != "delay"})
    common = set(out[0]) & set(out[1])
    assert len(common) >= 7  # labels: a conjugate pair shares one
    assert max(abs(out[0][k] - out[1][k]) / abs(out[1][k]) for k in common) < 1e-4


def test_exact_pickoff_delay_is_close_to_the_pade_design(design):
    model, gimbal, wheel, reference = design
    c = discretize(gimbal, wheel, 0.01, method="tustin", model=model)
    exact = {p.label: p for p in sampled_poles(model, c, reference=reference)}
    pade = {p.label: p for p in sampled_poles(model, c, delay="pade", reference=reference)}
    for label in ("flexible 1", "libration 1", "flexible 4"):
        assert abs(exact[label].damping_ratio / pade[label].damping_ratio - 1) < 1e-3


def test_delay_states_are_counted_and_labelled(design):
    model, gimbal, wheel, reference = design
    T = 0.1
    plant = sampled_plant(model, gimbal, T, computation_delay=1.5)
    assert n_delay_states(plant) == 2 + 2 + 1  # holds, one whole-sample shift per torque, pick-off (0.1 s = T)
    c = discretize(gimbal, wheel, T, model=model, computation_delay=1.5)
    poles = sampled_poles(model, c, reference=reference)
    assert sum(p.label.startswith("delay ") for p in poles) == 5
    assert len(poles) == sampled_closed_loop(model, c).nstates


def test_sampled_design_of_the_example_meets_its_spec_at_10_hz(design):
    model, gimbal, wheel, _ = design
    sd = sampled_design(model, gimbal, wheel, 0.1, method="tustin")
    assert sd.stable and sd.system.isdtime() and sd.system.dt == 0.1
    report = sd.check(load_spec(SPEC))
    assert report.ok, report.text()
    d = sd.as_dict()
    assert d["margins"]["gimbal"]["sampled"]["least_flexible_gain_margin"] > 2
    assert "gimbal loop: stable" in sd.report()


def test_a_mode_above_nyquist_keeps_its_frequency_and_reports_its_alias(design):
    model, gimbal, wheel, reference = design
    top = max(p.value.imag for p in model.poles())  # the damped frequency folds
    rate = 1.5 * top / (2 * math.pi)  # Nyquist at 0.75 f_top
    c = discretize(gimbal, wheel, 1.0 / rate, method="zoh", model=model)
    sd = sampled_design(model, gimbal, wheel, 1.0 / rate, method="zoh", continuous=False)
    top_label = max(model.poles(), key=lambda p: p.value.imag).label
    alias = [a for a in sd.aliases() if a["label"] == top_label]
    assert alias and abs(alias[0]["alias_hz"] - 0.5 * rate) < 0.5 * rate
    assert abs(alias[0]["alias_hz"] - (rate - top / (2 * math.pi))) < 1e-9 * rate
    mapped = [p for p in sampled_poles(model, c, reference=reference) if p.label == top_label]
    assert mapped and all(p.aliased for p in mapped)
    assert abs(max(abs(p.value.imag) for p in mapped) / top - 1) < 0.05


def test_bad_arguments_raise():
    d = load_design(DESIGN)
    with pytest.raises(ParameterError):
        discretize(d.gimbal, d.wheel, 0.0, method="zoh")
    with pytest.raises(ParameterError):
        discretize(d.gimbal, d.wheel, 0.1, method="euler")
    with pytest.raises(ParameterError):
        discretize(d.gimbal, d.wheel, 0.1, method="zoh", computation_delay=-1)
    with pytest.raises(ParameterError):
        discretize(d.gimbal, d.wheel, 0.1, method="tustin", prewarp=100.0)


@pytest.mark.parametrize("argv", [
    ["--rate", "0"], ["--rate", "-3Hz"], ["--rate", "1e-5"], ["--rate", "10", "--method", "euler"],
    ["--rate", "10", "--computation-delay", "-1"], ["--rate", "10", "--computation-delay", "two"],
    ["--rate", "10", "--method", "zoh", "--prewarp", "0.01"], ["--rate", "10", "--prewarp", "6Hz"],
    ["--rate", "x"],
])
def test_discretize_bad_input_exits_2_in_one_line(argv, capsys):
    assert main(["discretize", "--config", DESIGN, "--modes", "2", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("reactionboom: error:")


def test_discretize_check_and_figure(tmp_path, capsys):
    fig = tmp_path / "d.png"
    assert main(["discretize", "--config", DESIGN, "--modes", "2", "--rate", "10Hz", "--check", SPEC,
                 "-o", str(fig)]) == 0
    out = capsys.readouterr().out
    assert "all 5 bounds hold" in out and fig.exists()
    assert main(["discretize", "--config", DESIGN, "--modes", "2", "--rate", "10Hz", "-o", str(fig),
                 "--method", "zoh"]) == 2  # exists and differs: refused without --force


def test_sampled_loop_matches_a_hybrid_simulation_with_fractional_delays(design):
    """The sampled closed loop against an independent hybrid simulation: the continuous plant integrated
    by scipy's DOP853 (rtol 1e-12) between the sampling instants and the switching instants of the
    computation delay, the discrete controller stepped at the samples, the pick-off read from the dense
    solution at ``t_k - tau``.  ``tau / T = 1.43`` and ``c = 0.6`` exercise both fractional formulas.
    Bound: the integrator's error, 1e-9 of the largest output (measured 2e-15 to 6e-15)."""
    from scipy.integrate import solve_ivp

    model, gimbal, wheel, _ = design
    T = 0.07
    g = dataclasses.replace(gimbal, delay=1.43 * T)
    c = discretize(g, wheel, T, method="tustin", model=model, computation_delay=0.6)
    cl = sampled_closed_loop(model, c)
    N = 60
    theta_c = 1e-3
    ref = np.asarray(control.forced_response(cl, T=np.arange(N) * T, U=np.vstack([np.full(N, theta_c),
                                                                                     np.zeros((2, N))])).outputs)
    plant = model.linearize()
    A, B, C = (np.asarray(x) for x in (plant.A, plant.B, plant.C))
    ctrl = c.state_space()
    Ac, Bc, Cc, Dc = (np.asarray(x) for x in (ctrl.A, ctrl.B, ctrl.C, ctrl.D))
    out = list(plant.output_labels)
    x, xc = np.zeros(A.shape[0]), np.zeros(Ac.shape[0])
    applied = np.zeros(2)
    pieces = []  # (t0, t1, dense solution)

    def flow(t0, t1, x0, torques):
        u = np.zeros(B.shape[1])
        u[:2] = torques
        sol = solve_ivp(lambda t, y: A @ y + B @ u, (t0, t1), x0, method="DOP853", rtol=1e-12, atol=1e-16,
                        dense_output=True)
        pieces.append((t0, t1, sol.sol))
        return sol.y[:, -1]

    def state_at(t):
        if t <= 0:
            return np.zeros(A.shape[0])
        for t0, t1, sol in pieces:
            if t0 <= t <= t1:
                return sol(t)
        raise AssertionError(t)

    got = np.zeros((8, N))
    for k in range(N):
        t = k * T
        y = C @ x
        rate = (C @ state_at(t - g.delay))[out.index("eps_dot")]
        meas = np.array([theta_c, y[out.index("theta")], y[out.index("eps")], rate, y[out.index("omega_w")]])
        torque = Cc @ xc + Dc @ meas
        xc = Ac @ xc + Bc @ meas
        got[:6, k], got[6:, k] = y, torque
        x = flow(t, t + 0.6 * T, x, applied)  # the previous torques until the computation is done
        applied = torque
        x = flow(t + 0.6 * T, t + T, x, applied)
    scale = np.max(np.abs(ref), axis=1, keepdims=True)
    assert np.all(np.abs(got - ref) <= 1e-9 * np.maximum(scale, 1e-300)), np.max(np.abs(got - ref) / scale, axis=1)


def test_rate_study_finds_the_slowest_rate_and_the_folding(design):
    from reactionboom.rate_study import RATE_RTOL, rate_study

    model, gimbal, wheel, _ = design
    st = rate_study(model, gimbal, wheel, fmin=0.05, fmax=5.0, points=4)
    assert st.slowest_rate_hz is not None and 0.05 < st.slowest_rate_hz <= 5.0
    rates = st.rates_hz
    assert rates == sorted(rates)
    above = [p for p in st.points if p.rate_hz >= st.slowest_rate_hz]
    below = max((p for p in st.points if p.rate_hz < st.slowest_rate_hz), key=lambda p: p.rate_hz)
    assert all(p.meets for p in above) and not below.meets
    assert st.slowest_rate_hz / below.rate_hz - 1 <= 2 * RATE_RTOL  # bisected
    top_label, top = st.mode_labels[-1], st.mode_frequencies_hz[-1]
    folded = dict((lab, a) for lab, _, a in st.alias_hz(1.5 * top))
    assert abs(folded[top_label] - 0.5 * top) < 1e-12 * top  # f folds to |f - f_s| at f_s = 1.5 f
    assert top_label not in dict((lab, a) for lab, _, a in st.alias_hz(2.5 * top))
    d = st.as_dict()
    assert d["slowest_rate_hz"] == st.slowest_rate_hz and len(d["points"]) == len(st.points)
    assert "slowest rate keeping every requirement" in st.report()


def test_plots_of_the_sampled_loop(design):
    import matplotlib

    matplotlib.use("Agg")
    from reactionboom.rate_study import rate_study

    model, gimbal, wheel, _ = design
    sd = sampled_design(model, gimbal, wheel, 0.5, method="zoh")
    cp = sd.plot()
    assert cp.axes.shape == (1, 2) and len(cp.lines[0, 0]) == 2 and cp.lines[0, 1]
    st = rate_study(model, gimbal, wheel, fmin=0.5, fmax=2.0, points=2)
    cp = st.plot()
    assert cp.axes.shape == (1, 3) and len(cp.lines[0, 2]) == len(st.mode_labels) + 1
    import matplotlib.pyplot as plt

    plt.close("all")


@pytest.mark.parametrize("argv", [
    ["discretize", "--rate", "10", "-o", "{path}"],
    ["sample-rate", "--points", "2", "-o", "{path}"],
    ["export", "--rate", "10", "--format", "json", "-o", "{path}.json"],
])
@pytest.mark.parametrize("where", ["missing directory", "a directory"])
def test_output_paths_fail_first_in_one_line(tmp_path, capsys, monkeypatch, argv, where):
    import reactionboom.statespace

    def refuse(*args, **kwargs):
        raise AssertionError("the command computed before checking its outputs")

    monkeypatch.setattr(reactionboom.statespace.BoomModel, "__init__", refuse)
    if where == "a directory":
        target = str(tmp_path / "adir.png")
        for suffix in ("", ".json"):
            Path(target + suffix).mkdir()
    else:
        target = str(tmp_path / "nowhere" / "plot.png")
    assert main([a.format(path=target) for a in argv]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1
    assert ("is a directory" in err) if where == "a directory" else ("no such directory" in err)


def test_help_of_the_sampling_commands_does_not_import_control():
    import subprocess
    import sys

    code = ("import sys\nfrom reactionboom.cli import main\n"
            "for argv in (['discretize', '--help'], ['export', '--bogus'], ['sample-rate', '--help']):\n"
            "    try:\n        main(argv)\n    except SystemExit:\n        pass\n"
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'control', 'matplotlib'}))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.stdout.strip().splitlines()[-1] == "[]", result.stdout + result.stderr


def test_the_command_lines_copies_of_the_choices_agree():
    """The CLI keeps its own lists (so that --help imports neither control nor scipy.signal): they must be the
    library's."""
    from reactionboom import export, sampled
    from reactionboom.cli import _discretize, _export

    assert _discretize.METHODS == sampled.METHODS
    assert _discretize.DELAY_TREATMENTS == sampled.DELAY_TREATMENTS
    assert tuple(_export.SUFFIXES) == export.FORMATS
