"""Root loci from closed-loop eigenvalues, python-control's polynomial route, the delay study, the plot's
data and the command line (``rlocus``, ``poles --closed-loop``)."""

from __future__ import annotations

import dataclasses
import json
import math
import warnings
from pathlib import Path

import control
import numpy as np
import pytest
import scipy.linalg
from matplotlib.figure import Figure
from scipy.optimize import linear_sum_assignment

import reactionboom as rb
from reactionboom import locus
from reactionboom.cli import main
from reactionboom.errors import ParameterError
from reactionboom.locus import closed_loop_poles, is_rigid, max_delay, max_rate_gain, root_locus
from reactionboom.loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP, GimbalLoop, WheelLoop, check_loops, closed_loop
from reactionboom.params import Orbit
from reactionboom.plots.locus import root_locus_plot

HZ = 2 * math.pi
EPS = np.finfo(float).eps


@pytest.fixture(scope="module")
def model4():
    return rb.BoomModel(rb.nominal(), n_modes=4)


@pytest.fixture(scope="module")
def model8():
    """Converged high modes for the delay study: the pin-free-with-tip basis (the cantilever bases put a
    spurious stiff mode at the top, see the report in locus.max_rate_gain's tests below)."""
    return rb.BoomModel(rb.nominal(), n_modes=8, basis="pin-free-tip")


def matched_error(a, b, floor=1e-3):
    """Largest |a_i - b_pi(i)| / max(|b|, floor) over the best one-to-one matching."""
    cost = np.abs(np.asarray(a)[:, None] - np.asarray(b)[None, :])
    rows, cols = linear_sum_assignment(cost)
    return float(np.max(cost[rows, cols] / np.maximum(np.abs(np.asarray(b)[cols]), floor)))


# --- the locus is the eigenvalues ---------------------------------------------------------------------
@pytest.mark.parametrize("parameter", ["K_B", "D_B", "K_W", "D_W", "delay", "tip_mass", "boom_length",
                                       "vehicle_inertia"])
def test_locus_equals_direct_eigenvalues_at_every_value(model4, parameter):
    """At every returned value, the loci are the eigenvalues of the closed loop built afresh (interconnect,
    the plant rebuilt for plant parameters): the affine fast paths are exact."""
    g, w = DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP
    rl = root_locus(model4, parameter, gimbal=g, wheel=w, points=21)
    assert rl.loci.shape == (len(rl.values), closed_loop(model4, g, w).nstates)
    step = 1 if parameter not in locus.PLANT_PARAMETERS else 7
    for k in range(0, len(rl.values), step):
        model, gk, wk = locus._Family(model4, parameter, g, w).setup(rl.values[k])
        if parameter in ("K_B", "D_B", "delay"):
            gk = dataclasses.replace(g, **{parameter: rl.values[k]})
        elif parameter in ("K_W", "D_W"):
            wk = dataclasses.replace(w, **{parameter: rl.values[k]})
        direct = np.linalg.eigvals(closed_loop(model, gk, wk).A)
        assert matched_error(rl.loci[k], direct) < 1e-8  # round-off (near-double real pairs: sqrt(eps)-sensitive)


def test_zero_gains_start_at_the_open_loop_poles_with_their_labels(model4):
    rl = root_locus(model4, "D_B", [0.0, 0.5, 1.0, 2.0], gimbal=GimbalLoop(K_B=0.0, D_B=0.0))
    expected = model4.poles()
    assert sorted(rl.labels) == sorted(p.label for p in expected)
    for j, label in enumerate(rl.labels):
        same = [p.value for p in expected if p.label == label]
        assert min(abs(rl.loci[0, j] - v) for v in same) <= 1e-8 * max(abs(rl.loci[0, j]), 1e-6)


def test_loci_are_continuous_and_refined(model4):
    """Refinement keeps every step small against each pole's size (or straight), and the loci never swap:
    a coarse grid refined equals a fine grid at the shared values."""
    g, w = DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP
    coarse = root_locus(model4, "D_B", np.linspace(0.0, 20.0, 6), gimbal=g, wheel=w)
    assert len(coarse.values) > 6
    fine = root_locus(model4, "D_B", coarse.values, gimbal=g, wheel=w, refine=False)
    np.testing.assert_allclose(fine.loci, coarse.loci, rtol=0, atol=1e-12)
    step = np.abs(np.diff(coarse.loci, axis=0))
    size = np.maximum(np.abs(coarse.loci[1:]), np.abs(coarse.loci[:-1]))
    assert np.median(step / np.maximum(size, 1e-12)) < 0.05
    # the first flexible locus stays near the first resonance (it does not jump to another mode)
    j = coarse.labels.index("flexible 1")
    assert np.all(np.abs(np.abs(coarse.loci[:, j]) / 0.0856 - 1) < 0.2)


def test_pole_zero_data_for_python_control(model4):
    rl = root_locus(model4, "D_B", gimbal=DEFAULT_GIMBAL_LOOP, wheel=DEFAULT_WHEEL_LOOP, points=11)
    data = rl.pole_zero_data()
    assert isinstance(data, control.PoleZeroData)
    np.testing.assert_array_equal(data.loci, rl.loci)
    np.testing.assert_array_equal(data.gains, rl.values)
    assert len(rl.zeros) > 0
    cplt = control.root_locus_plot(data)
    assert cplt.lines.size > 0


def test_loci_end_at_the_loop_zeros(model4):
    """As D_B grows, the rate loop's poles go to its zeros (the antiresonances, for the gimbal loop alone)."""
    rl = root_locus(model4, "D_B", [0.0, 1e6], gimbal=GimbalLoop(K_B=0.0, D_B=0.0), refine=True)
    finite = rl.loci[-1][np.abs(rl.loci[-1]) < 1e3]
    anti = model4.antiresonances().flexible
    for w in anti:
        assert np.min(np.abs(np.abs(finite) - w)) < 1e-3 * w
        assert np.min(np.abs(np.abs(rl.zeros) - w)) < 1e-6 * w


def test_pole_grid_matches_per_point_eigenvalues(model4):
    kb, db = np.linspace(0, 1e-2, 4), np.linspace(0, 8.0, 5)
    grid = locus.pole_grid(model4, "K_B", kb, "D_B", db, gimbal=DEFAULT_GIMBAL_LOOP, wheel=DEFAULT_WHEEL_LOOP)
    assert grid.shape[:2] == (4, 5)
    for i, j in [(0, 0), (1, 3), (3, 4)]:
        g = dataclasses.replace(DEFAULT_GIMBAL_LOOP, K_B=kb[i], D_B=db[j])
        assert matched_error(grid[i, j], np.linalg.eigvals(closed_loop(model4, g, DEFAULT_WHEEL_LOOP).A)) < 1e-9
    # the bilinear pair of the wheel loop
    kw, dw = np.linspace(0, 3e-3, 3), np.linspace(0, 0.05, 3)
    grid = locus.pole_grid(model4, "K_W", kw, "D_W", dw, gimbal=DEFAULT_GIMBAL_LOOP, wheel=DEFAULT_WHEEL_LOOP)
    w = WheelLoop(K_W=kw[2], D_W=dw[1], roll_off=DEFAULT_WHEEL_LOOP.roll_off)
    assert matched_error(grid[2, 1], np.linalg.eigvals(closed_loop(model4, DEFAULT_GIMBAL_LOOP, w).A)) < 1e-9


def test_locus_arguments_are_checked(model4):
    with pytest.raises(ParameterError, match="unknown locus parameter 'mass'"):
        root_locus(model4, "mass")
    with pytest.raises(ParameterError, match="positive delays"):
        root_locus(model4, "delay", [0.0, 1.0], gimbal=DEFAULT_GIMBAL_LOOP)
    with pytest.raises(ParameterError, match="monotonic"):
        root_locus(model4, "D_B", [0.0, 2.0, 1.0])
    with pytest.raises(ParameterError, match="LO < HI"):
        root_locus(model4, "D_B", span=(2.0, 1.0))


# --- python-control's polynomial route against eigenvalues ------------------------------------------------
def second_order_eigenvalues(model, D_B):
    """Closed-loop poles of the rate loop from the second-order pencil of the mechanics (QZ), a route
    independent of the first-order matrix and of any inverse of the mass matrix."""
    lm = model.dynamics.linear_mechanics
    n = lm.M.shape[0]  # (theta, beta, W, omega_w) speeds
    nq = n - 1
    c = np.zeros(n)  # eps_dot = beta_dot + f'(0) . W_dot
    c[1], c[2:nq] = 1.0, model.dynamics.modes.root_slope
    G = lm.G + D_B * np.outer(lm.B[:, 0], c)
    # state (q, nu): q_dot = nu[:nq]; M nu_dot = -K q - G nu
    P = np.zeros((nq + n, nq + n))
    Q = np.eye(nq + n)
    P[:nq, nq : 2 * nq] = np.eye(nq)
    P[nq:, :nq] = -lm.K[:, :nq]
    P[nq:, nq:] = -G
    Q[nq:, nq:] = lm.M
    return scipy.linalg.eigvals(P, Q)


def test_root_locus_map_is_wrong_at_40_modes_where_eigenvalues_are_right():
    """eps_dot / T_B of the 40-mode model (81 states, physical coordinates theta, beta, W): the roots of
    den + k num (control.root_locus_map) are off by up to ~4 % and, without slycot, put poles in the
    right half-plane, at D_B = 100 N m s; the eigenvalues of the closed-loop state matrix agree with a direct eig of
    A - k b c^T and with an independent QZ route on the second-order mechanics to 1e-6 and are all
    stable (collocated rate feedback).  At 12 modes python-control is still right (1e-8; with slycot only
    above 0.02 rad/s).  The cantilever-tip basis (the default until 2026-12-18), whose matrix this is."""
    model = rb.BoomModel(rb.nominal(), n_modes=40, basis="cantilever-tip")
    G = model.linearize()["eps_dot", "T_B"]
    k = 100.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        theirs = control.root_locus_map(G, [k]).loci[0]
    ours = root_locus(model, "D_B", [k], gimbal=GimbalLoop(K_B=0.0, D_B=0.0)).loci[0]
    direct = np.linalg.eigvals(G.A - k * np.outer(G.B[:, 0], G.C[0]))
    independent = second_order_eigenvalues(model, k)
    # relative to each pole's size, floored at 0.01 rad/s: this matrix is badly scaled (||A|| ~ 2e10),
    # its slow poles carry absolute round-off ~1e-9 by any route (QZ, unbalanced, does worse there)
    assert matched_error(ours, direct, floor=1e-2) < 1e-6
    fast = ours[np.abs(ours) > 0.02]
    assert max(np.min(np.abs(independent - z)) / abs(z) for z in fast) < 1e-6
    assert ours.real.max() <= 0.0
    assert matched_error(theirs, direct, floor=1e-2) > 1e-2
    # python-control converts to den + k num with numpy polynomials (spurious instability) or, with slycot,
    # SLICOT's TB04AD (still off by more than 1e-2, but its roots stay in the left half-plane)
    if control.exception.slycot_check():
        assert theirs.real.max() < 0.0
    else:
        assert theirs.real.max() > 1e-1  # spurious instability

    model12 = rb.BoomModel(rb.nominal(), n_modes=12, basis="cantilever-tip")
    G12 = model12.linearize()["eps_dot", "T_B"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        theirs12 = control.root_locus_map(G12, [k]).loci[0]
    ours12 = root_locus(model12, "D_B", [k], gimbal=GimbalLoop(K_B=0.0, D_B=0.0)).loci[0]
    if control.exception.slycot_check():
        # TB04AD's polynomials lose the roots near the origin (a spurious +8e-4 1/s beside ours at 0 and
        # -7.9e-8): python-control is right only above 0.02 rad/s there, and those are compared
        theirs12, ours12 = theirs12[np.abs(theirs12) > 0.02], ours12[np.abs(ours12) > 0.02]
        assert len(theirs12) == len(ours12) >= 20
    assert matched_error(theirs12, ours12, floor=1e-2) < 1e-7


# --- the delay study ---------------------------------------------------------------------------------
def flexible_max(model, gimbal):
    poles = closed_loop_poles(model, gimbal, None)
    return max(p.value.real / abs(p.value) for p in poles if not is_rigid(p.label))


def test_no_delay_no_filter_has_no_rate_limit(model8):
    lim = max_rate_gain(model8, 0.0)
    assert lim.value == math.inf and lim.mode is None
    assert not lim.truncation_limited and lim.note == "no limit up to the search bound"


def test_truncation_flag_of_the_delay_study():
    """The old default basis (16 cantilever-with-tip modes) puts its top gimbal-free mode at 6.0 Hz instead
    of 3.45 Hz with a fifty times too large gimbal-rate residue, and that mode sets the unfiltered rate limit
    at 0.1 s: flagged.  The 1 mHz roll-off moves the limit to the first mode, and 30 pin-free-tip modes
    converge it (0.068 N m s, set below their top two modes): neither flagged.  16 pin-free-tip modes (all
    converged) put it at 0.095 N m s, set by its top mode: flagged too, rightly (the
    limit of the boom is set by mode 19, at 4.9 Hz, outside a 16-mode model).  The default (20
    pin-free-tip modes and the residual shape) puts it at 0.032 N m s, set by the residual shape's own
    resonance: flagged, and named as the residual's; at 0.5 s it is 0.067 N m s, set by flexible 18, as 30
    pin-free-tip modes give (0.068): not flagged."""
    model = rb.BoomModel(rb.nominal(), n_modes=16, basis="cantilever-tip")
    lim = max_rate_gain(model, 0.1)
    assert lim.truncation_limited and lim.mode == "flexible 16"
    assert 0.0025 < lim.value < 0.003
    assert "highest modelled modes" in lim.note and "n_modes = 16" in lim.note and "pin-free-tip" in lim.note
    assert max_delay(model, 0.1).truncation_limited  # the other study carries the flag too
    filtered = max_rate_gain(model, 0.1, roll_off=DEFAULT_GIMBAL_LOOP.roll_off)
    assert not filtered.truncation_limited and filtered.mode == "flexible 1" and "flexible 1" in filtered.note
    converged = max_rate_gain(rb.BoomModel(rb.nominal(), n_modes=30, basis="pin-free-tip"), 0.1)
    assert not converged.truncation_limited and converged.mode not in ("flexible 29", "flexible 30")
    assert 0.065 < converged.value < 0.072 and converged.value > 20 * lim.value
    pinned = max_rate_gain(rb.BoomModel(rb.nominal(), n_modes=16, basis="pin-free-tip"), 0.1)
    assert pinned.truncation_limited and pinned.mode == "flexible 16" and 0.09 < pinned.value < 0.1
    default_model = rb.BoomModel(rb.nominal())
    default = max_rate_gain(default_model, 0.1)
    n = default_model.n_modes
    assert default.truncation_limited and default.mode == f"flexible {n}" and "residual shape's" in default.note
    assert 0.3 * converged.value < default.value < converged.value  # 0.032: 11 times the old default's 0.0028
    slow = max_rate_gain(default_model, 0.5)
    converged = max_rate_gain(rb.BoomModel(rb.nominal(), n_modes=30, basis="pin-free-tip"), 0.5)
    assert not slow.truncation_limited and abs(slow.value / converged.value - 1) < 0.03


def first_order_rate_limits(model, delay):
    """Per flexible mode, the D_B at which first-order theory puts it on the imaginary axis: with the
    residue rho of eps_dot / T_B at the open-loop pole lambda, the pole moves by -D_B exp(-lambda tau) rho,
    so it crosses at D_B = Re(lambda) / Re(exp(-j w tau) rho) when that is positive (else never)."""
    sys = model.linearize()
    lam, V = np.linalg.eig(sys.A)
    rho = (sys.C[3] @ V) * np.linalg.solve(V, sys.B[:, 0])
    limits = {}
    labelled = [p for p in model.poles() if p.label.startswith("flexible") and p.value.imag > 0]
    for p in labelled:
        j = int(np.argmin(np.abs(lam - p.value)))
        push = (np.exp(-1j * lam[j].imag * delay) * rho[j]).real
        limits[p.label] = lam[j].real / push if push < 0 else math.inf
    return limits


@pytest.mark.parametrize("delay", [0.5, 1.0])
def test_rate_limit_with_delay_is_confirmed_by_eigenvalues(model8, delay):
    """Just below the reported D_B every flexible pole is stable, just above one is not; the limit and the
    crossing mode are those of first-order theory with the exact delay (Pade order 10 is exact there;
    the theory neglects the other modes' share of the loop, a few per cent).
    The collocated residues grow like the frequencies, so every mode tolerates about 2 zeta w_k / r_k =
    0.068 N m s at the worst phase: the limit hardly depends on the delay."""
    lim = max_rate_gain(model8, delay, pade_order=10, rtol=1e-7)
    assert 0 < lim.value < math.inf
    theory = first_order_rate_limits(model8, delay)
    mode = min(theory, key=theory.get)
    assert lim.mode == mode
    assert lim.value == pytest.approx(theory[mode], rel=0.06)
    assert 0.065 < lim.value < 0.08
    g = GimbalLoop(K_B=0.0, D_B=lim.value * (1 - 1e-4), delay=delay, pade_order=10)
    assert flexible_max(model8, g) < 0
    assert flexible_max(model8, dataclasses.replace(g, D_B=lim.value * (1 + 1e-4))) > 0


def test_roll_off_raises_the_rate_limit_and_the_first_mode_sets_it(model8):
    ro = DEFAULT_GIMBAL_LOOP.roll_off
    lim = max_rate_gain(model8, 0.5, roll_off=ro, rtol=1e-7)
    assert lim.mode == "flexible 1"
    assert lim.value > 100 * max_rate_gain(model8, 0.5).value
    assert lim.value > DEFAULT_GIMBAL_LOOP.D_B  # the nominal rate gain is gain-stabilised
    g = GimbalLoop(K_B=0.0, D_B=lim.value * (1 - 1e-4), delay=0.5, roll_off=ro)
    assert flexible_max(model8, g) < 0
    assert flexible_max(model8, dataclasses.replace(g, D_B=lim.value * (1 + 1e-4))) > 0


def test_delay_limit_is_confirmed_by_eigenvalues(model8):
    lim = max_delay(model8, 0.1, rtol=1e-7)
    assert 0 < lim.value < math.inf
    g = GimbalLoop(K_B=0.0, D_B=0.1, delay=lim.value * (1 - 1e-4))
    assert flexible_max(model8, g) < 0
    assert flexible_max(model8, dataclasses.replace(g, delay=lim.value * (1 + 1e-4))) > 0
    # below the delay-independent rate limit there is no delay limit
    assert max_delay(model8, 0.03).value == math.inf


# --- plot and its data ------------------------------------------------------------------------------------
def test_s_plane_grid_lines():
    lines = locus.s_plane_grid((-2.0, 0.5), (-3.0, 3.0), damping=(0.1, 0.5), frequencies=(1.0, 2.0))
    rays = [ln for ln in lines if ln["kind"] == "damping"]
    arcs = [ln for ln in lines if ln["kind"] == "frequency"]
    assert len(rays) == 4 and len(arcs) == 2
    for ray in rays:
        s = ray["real"][1:] + 1j * ray["imag"][1:]
        np.testing.assert_allclose(-s.real / np.abs(s), ray["value"], rtol=1e-12)
    for arc in arcs:
        np.testing.assert_allclose(np.hypot(arc["real"], arc["imag"]), arc["value"], rtol=1e-12)
        assert np.all(arc["real"] <= 1e-12)


def test_root_locus_plot_draws_every_locus_with_labels(model4):
    rl = root_locus(model4, "K_W", gimbal=DEFAULT_GIMBAL_LOOP, wheel=DEFAULT_WHEEL_LOOP, points=11)
    fig = root_locus_plot(rl, max_frequency=0.01).figure
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert set(legend) == set(rl.labels) | {"zeros"}
    drawn = [ln for ln in ax.lines if len(ln.get_xdata()) == len(rl.values)]
    assert len(drawn) == rl.loci.shape[1]
    assert ax.get_ylim()[1] == pytest.approx(1.05 * 0.01, rel=1e-9)


# --- command line -----------------------------------------------------------------------------------------
def test_cli_rlocus_json(capsys):
    assert main(["rlocus", "--loop", "wheel", "--modes", "3", "--points", "11", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["parameter"] == "K_W" and data["unit"] == "N*m/rad" and data["n_modes"] == 3
    n = len(data["values"])
    assert n >= 11 and data["values"][0] == 0.0
    assert len(data["loci"]) == 2 * 3 + 5 + 4 + 2 + 2  # plant, Pade, rate filter, angle filter
    assert all(len(c["real"]) == n and len(c["imag"]) == n for c in data["loci"])
    assert {c["label"] for c in data["loci"]} >= {"wheel", "libration 1", "flexible 3", "delay", "filter"}


def test_cli_rlocus_range_gains_and_plot(capsys, tmp_path):
    out = tmp_path / "locus.png"
    argv = ["rlocus", "--param", "K_B", "--range", "0:0.02", "--points", "9", "--gains", "D_B=2 N*m*s,K_W=0",
            "--modes", "2", "--max-frequency", "0.002", "-o", str(out)]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "root locus of the gimbal loop in K_B (N*m/rad) from 0 to 0.02" in text
    assert "flexible 2" in text
    assert out.stat().st_size > 1000


def test_cli_rlocus_plant_parameter(capsys):
    assert main(["rlocus", "--param", "tip_mass", "--range", "3:9", "--points", "5", "--modes", "2",
                 "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["values"][0] == 3.0 and data["values"][-1] == 9.0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["rlocus", "--param", "mass"], "unknown parameter 'mass'"),
        (["rlocus", "--param", "K_W"], "K_W belongs to the wheel loop"),
        (["rlocus", "--range", "1:0"], "LO must be below HI"),
        (["rlocus", "--range", "a:b"], "expected LO:HI"),
        (["rlocus", "--param", "delay", "--range=-1:2"], "positive delays"),
        (["rlocus", "--delay", "-0.5"], "--delay must be zero or positive"),
        (["rlocus", "--gains", "K_B"], "expected NAME=VALUE"),
        (["rlocus", "--gains", "K_X=1"], "unknown gain 'K_X'"),
        (["rlocus", "--gains", "D_B=3 N*m"], "D_B=3 N\\*m"),
        (["rlocus", "-o", "locus.txt"], "must end in .png, .svg or .pdf"),
        (["poles", "--gains", "K_B=1"], "--gains needs --closed-loop"),
    ],
)
def test_cli_bad_input_is_one_line_and_status_2(capsys, argv, message):
    assert main([*argv, "--modes", "2"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("reactionboom: error:")
    assert pytest.importorskip("re").search(message, err)


def test_cli_poles_closed_loop(capsys):
    assert main(["poles", "--closed-loop", "--modes", "3", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    model = rb.BoomModel(rb.nominal(), n_modes=3)
    reference = closed_loop_poles(model, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP)
    assert [r["label"] for r in rows] == [p.label for p in reference]
    assert max(r["real"] for r in rows) < 0
    assert main(["poles", "--closed-loop", "--modes", "3"]) == 0
    text = capsys.readouterr().out
    assert text.splitlines()[0].split()[:2] == ["mode", "real"]
    assert "delay" in text and "filter" in text


def test_cli_poles_closed_loop_gains_and_config(capsys, tmp_path):
    """--gains overrides the file's [gimbal_loop]; zero gains with the orbit off give the open-loop
    poles plus the controller's."""
    path = tmp_path / "loops.toml"
    path.write_text('[orbit]\nrate = 0\n[gimbal_loop]\nK_B = 1e-3\ndelay = "0 s"\n[wheel_loop]\nlowpass_order = 1\n')
    assert main(["poles", "--closed-loop", "--config", str(path), "--gains", "K_B=0,D_B=0,K_W=0", "--modes", "2",
                 "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    labels = [r["label"] for r in rows]
    assert labels.count("filter") == 3 and "delay" not in labels
    model = rb.BoomModel(dataclasses.replace(rb.nominal(), orbit=Orbit(0.0)), n_modes=2)
    plant = sorted(abs(p.value) for p in model.poles())
    ours = sorted(abs(complex(r["real"], r["imag"])) for r in rows if r["label"] != "filter")
    np.testing.assert_allclose(ours, plant, rtol=1e-9, atol=1e-12)


def test_stability_limit_report_is_the_line_margins_prints(model4, capsys):
    from reactionboom.config import load_loops

    assert main(["margins", "--modes", "4"]) == 0
    printed = capsys.readouterr().out.splitlines()
    g, w = load_loops(None)
    limit = max_rate_gain(model4, g.delay, roll_off=g.roll_off, K_B=g.K_B, pade_order=g.pade_order, wheel=w)
    assert limit.report() in printed
    assert repr(limit).startswith("<StabilityLimit D_B < ")


# --- crossings of the imaginary axis (issue 13: reported in the text and the JSON, marked on the plot) ----
def _nearest(A, s):
    ev = np.linalg.eigvals(A)
    return ev[np.argmin(np.abs(ev - s))]


@pytest.mark.parametrize("loop, parameter, config", [("gimbal", "D_B", None), ("wheel", "K_W", "design")])
def test_locus_crossings_are_eigenvalues_on_the_imaginary_axis(model4, loop, parameter, config):
    """Each crossing is bisected to CROSSING_RTOL (1e-9) of the value: the pole's speed |ds/dp| p / |s| on
    these loci is below 1e2, so the eigenvalue at the reported value lies within 1e-7 |s| of j*frequency;
    1e-6 |s| is asserted.  Either side of the bracket the pole is on its stated side."""
    gimbal, wheel = DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP
    if config:
        gimbal, wheel = rb.load_design(str(Path(__file__).resolve().parents[1] / "examples" / "design.toml")).loops
    rl = root_locus(model4, parameter, gimbal=gimbal, wheel=wheel)
    assert rl.crossings, "the default loci of both loops cross the imaginary axis"
    assert any(c.into_rhp for c in rl.crossings)

    def matrix(value):
        if loop == "gimbal":
            return closed_loop(model4, dataclasses.replace(gimbal, **{parameter: value}), wheel).A
        return closed_loop(model4, gimbal, dataclasses.replace(wheel, **{parameter: value})).A

    for c in rl.crossings:
        lo, hi = c.bracket
        assert lo <= c.value <= hi and hi - lo <= locus.CROSSING_RTOL * max(abs(lo), abs(hi))
        s = _nearest(matrix(c.value), 1j * c.frequency)
        assert abs(s - 1j * c.frequency) <= 1e-6 * c.frequency, (c, s)
        s_lo, s_hi = _nearest(matrix(lo), s), _nearest(matrix(hi), s)
        stable_lo = s_lo.real <= locus.STABILITY_TOLERANCE * abs(s_lo)
        stable_hi = s_hi.real <= locus.STABILITY_TOLERANCE * abs(s_hi)
        assert (stable_lo, stable_hi) == ((True, False) if c.into_rhp else (False, True))
    text = rl.report(loop)
    assert sum(line.startswith("crossing: ") for line in text.splitlines()) == len(rl.crossings)
    assert rl.as_dict()["crossings"] == [c.as_dict() for c in rl.crossings]


def test_locus_without_crossings_says_so(model4):
    rl = root_locus(model4, "K_B", gimbal=DEFAULT_GIMBAL_LOOP, wheel=DEFAULT_WHEEL_LOOP, points=21)
    assert rl.crossings == ()
    assert rl.report().splitlines()[-1] == "no locus crosses the imaginary axis over this range"


def test_rlocus_cli_prints_the_report_with_crossings(model4, capsys):
    assert main(["rlocus", "--loop", "gimbal", "--modes", "4"]) == 0
    out = capsys.readouterr().out
    rl = root_locus(model4, "D_B", gimbal=DEFAULT_GIMBAL_LOOP, wheel=DEFAULT_WHEEL_LOOP)
    assert out.rstrip("\n") == rl.report("gimbal")
    assert "crossing: flexible 1 into the right half-plane at D_B = " in out
    assert main(["rlocus", "--loop", "gimbal", "--modes", "4", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [c["label"] for c in data["crossings"]] == [c.label for c in rl.crossings]


# --- the root locus in a gain through the secular equation (reactionboom.secular.LocusPoles) ------------
def _kappa_and_norm(A):
    """Eigenvalues of ``A``, their condition numbers ``||x|| ||y|| / |y^H x|`` and ``||A||_1``, in the balanced
    coordinates LAPACK's ``geev`` and the secular decomposition both work in."""
    B, _ = scipy.linalg.matrix_balance(A, permute=False)
    w, vl, vr = scipy.linalg.eig(B, left=True, right=True)
    kappa = np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0) / np.abs(np.sum(vl.conj() * vr, axis=0))
    return w, kappa, np.linalg.norm(B, 1)


@pytest.mark.parametrize("parameter", ["D_B", "K_B"])
def test_root_locus_through_the_secular_equation_agrees_with_dense_eigenvalues(parameter, monkeypatch):
    """The default model's locus in ``D_B`` and ``K_B`` (loops open) takes the secular path, certifies every
    value but those next to a break point of the locus (counted), and at every value agrees with the dense
    path's eigenvalues within the sum of both errors'
    first-order bounds: dense ``eig`` ``10 n eps ||A|| kappa_i`` (backward stable), the secular roots the
    same for the one decomposition, its residues' rounding ``LOCUS_COND eps`` relative more
    (``(10 n + LOCUS_COND) eps ||A|| kappa_i``), and the Newton certificate's tolerance times 4
    (``max(CERTIFY_RTOL |s|, CERTIFY_FLOOR rho)``).  Only the labelled loci (the values) are compared; the
    order of two loci that meet is a tie and is matched here."""
    from reactionboom import secular

    model = rb.BoomModel(rb.nominal())
    family = locus._Family(model, parameter, *check_loops(None, None))
    solver = family.secular()
    assert solver is not None and solver.family.conditioning <= secular.LOCUS_COND
    fell_back = []
    dense_poles = secular._dense_poles
    monkeypatch.setattr(secular, "_dense_poles", lambda f, x, y: fell_back.append(x) or dense_poles(f, x, y))
    rl = root_locus(model, parameter)
    # Fallbacks: Newton's method converges to a double root linearly and its corrections carry rounding
    # ~ eps |q / q'|, growing as the inverse distance of the two roots; at a break point of the locus (two
    # real poles meeting) they stall at the certificate's tolerance, and the refinement puts values next to
    # those points.  So a value may fall back only there: between the two values around a change in the
    # number of real poles; and every fallback is counted.
    assert rl.fallbacks == len(fell_back) <= 0.01 * len(rl.values)
    real = np.count_nonzero(rl.loci.imag == 0, axis=1)
    changes = np.flatnonzero(np.diff(real))
    around = rl.values[np.maximum(changes - 1, 0)], rl.values[np.minimum(changes + 2, len(real) - 1)]
    for p in fell_back:
        assert np.any((around[0] <= p) & (p <= around[1])), p
    n = rl.loci.shape[1]
    tolerance = 4 * np.maximum(secular.CERTIFY_RTOL * np.abs(rl.loci), secular.CERTIFY_FLOOR * solver.family.radius)
    for k in range(0, len(rl.values), 3):
        A = family.matrix(rl.values[k])
        dense = np.linalg.eigvals(A)
        w, kappa, norm = _kappa_and_norm(A)
        kappa = kappa[linear_sum_assignment(np.abs(dense[:, None] - w[None, :]))[1]]
        cost = np.abs(rl.loci[k][:, None] - dense[None, :])
        rows, cols = linear_sum_assignment(cost)
        bound = (20 * n + secular.LOCUS_COND) * EPS * norm * kappa[cols] + tolerance[k, rows]
        assert np.all(cost[rows, cols] <= bound), (rl.values[k], (cost[rows, cols] / bound).max())


def test_root_locus_takes_the_dense_path_where_the_decomposition_is_ill_conditioned(model4):
    """With a delay's Pade states and the roll-off filters in ``A_0`` (the default loops) the eigenvector
    matrix the secular equation would diagonalise has a condition number of 1e3 to 1e4 at 4 modes
    (near-double slow poles came out 4e-11 off against 1.5e-13 by ``eig``): the dense path, no fallbacks."""
    from reactionboom import secular

    family = locus._Family(model4, "D_B", DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP)
    assert family.secular() is None
    whole = secular.RankOneFamily.of(family._affine[0], family._affine[1], np.zeros_like(family._affine[1]))
    assert whole.conditioning > secular.LOCUS_COND
    assert root_locus(model4, "D_B", gimbal=DEFAULT_GIMBAL_LOOP, wheel=DEFAULT_WHEEL_LOOP, points=11).fallbacks == 0
