"""Margins of the gimbal and wheel loops checked against closed-loop eigenvalues: scaling the loop by a reported
gain margin, or delaying it by a reported delay margin, puts a pole on the imaginary axis at the reported
frequency; the disk margin against an independent ||S - T||_inf; the damp table; the plot's data; the CLI."""

from __future__ import annotations

import dataclasses
import json
import math

import control
import numpy as np
import pytest
from test_frequency import normwise_condition  # the normwise condition number, defined once

import reactionboom as rb
from reactionboom.cli import main
from reactionboom.errors import ParameterError
from reactionboom.locus import closed_loop_poles
from reactionboom.loops import (
    DEFAULT_GIMBAL_LOOP,
    DEFAULT_WHEEL_LOOP,
    GimbalLoop,
    WheelLoop,
    closed_loop,
    loop_transfer,
    pade_delay,
)
from reactionboom.margins import DiskMargin, margins
from reactionboom.params import Orbit
from reactionboom.poles import poles_table

HZ = 2 * math.pi
EPS = np.finfo(float).eps
G, W = DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP

#: The variations of the issue: with and without the gimbal roll-off, delays 0.1 and 0.5 s, both loops broken.
CASES = {
    "gimbal default (roll-off, 0.1 s)": ("gimbal", G, W),
    "gimbal roll-off, 0.5 s": ("gimbal", dataclasses.replace(G, delay=0.5), W),
    "gimbal no roll-off, 0.1 s (unstable)": ("gimbal", dataclasses.replace(G, roll_off=None), W),
    "gimbal no roll-off, 0.5 s, D_B = 0.002": (
        "gimbal", dataclasses.replace(G, roll_off=None, D_B=0.002, delay=0.5), W),
    "wheel default": ("wheel", G, W),
    "wheel no roll-off": ("wheel", G, dataclasses.replace(W, roll_off=None)),
}


@pytest.fixture(scope="module")
def model():
    return rb.BoomModel(rb.nominal())


@pytest.fixture(scope="module")
def results(model):
    return {name: margins(model, loop, gimbal=g, wheel=w) for name, (loop, g, w) in CASES.items()}


def dense_response(L, omega) -> tuple[np.ndarray, np.ndarray]:
    """``L(j w)`` of a SISO state-space loop by a dense LU solve per frequency, and ``eps * kappa`` with
    ``kappa = |y|^T |M| |x| / |L|`` (``M = j w I - A``, ``x = M^-1 b``, ``y^T = c M^-1``) the componentwise
    condition number, which bounds the solve's relative error to first order (Higham, *Accuracy and
    Stability of Numerical Algorithms*, 2002, sec. 7.2; tests/test_frequency.py).  This is python-control's
    own method when slycot is absent; it is used here whichever backend python-control has, because
    SLICOT's TB05AD (an orthogonal Hessenberg reduction) is only normwise accurate and is off by up to
    1.6e-6 relative at this loop's crossings."""
    omega = np.atleast_1d(np.asarray(omega, float))
    A, b, c, d = L.A, L.B[:, 0], L.C[0], L.D[0, 0]
    g, eps_kappa = np.empty(len(omega), complex), np.empty(len(omega))
    for k in range(0, len(omega), 500):  # chunks: one (500, n, n) stack at a time
        M = 1j * omega[k:k + 500, None, None] * np.eye(len(A)) - A
        x = np.linalg.solve(M, np.broadcast_to(b[:, None], (len(M), len(b), 1)))[..., 0]
        y = np.linalg.solve(np.swapaxes(M, 1, 2), np.broadcast_to(c[:, None], (len(M), len(c), 1)))[..., 0]
        g[k:k + 500] = x @ c + d
        eps_kappa[k:k + 500] = EPS * np.einsum("fi,fij,fj->f", np.abs(y), np.abs(M), np.abs(x)) / np.abs(x @ c)
    return g, eps_kappa


def exact_response(L, omega, dps=34) -> np.ndarray:
    """``L(j w)`` in ``dps``-digit arithmetic (mpmath) on the same double matrices: an independent reference,
    exact to far below ``eps``, for the few points where the dense solve's ``eps * kappa`` is not small enough."""
    mpmath = pytest.importorskip("mpmath")
    with mpmath.workdps(dps):
        A, b, c = mpmath.matrix(L.A.tolist()), mpmath.matrix(L.B[:, 0].tolist()), mpmath.matrix([L.C[0].tolist()])
        eye = mpmath.eye(L.nstates)
        return np.array([complex((c * mpmath.lu_solve(mpmath.mpc(0, w) * eye - A, b))[0]) + L.D[0, 0]
                         for w in np.atleast_1d(omega)])


def pole_on_axis(A: np.ndarray, frequency: float) -> complex:
    """The eigenvalue of ``A`` nearest ``j frequency``."""
    lam = np.linalg.eigvals(A)
    return complex(lam[np.argmin(np.abs(lam - 1j * frequency))])


def strictly_stable(A: np.ndarray, exclude: float = 0.0) -> bool:
    """Every eigenvalue of ``A`` (away from the origin) in the open left half-plane."""
    lam = np.linalg.eigvals(A)
    lam = lam[np.abs(lam) > exclude]
    return bool(np.all(lam.real < -1e-10 * np.abs(lam)))


# --- gain margins: a pole on the axis ------------------------------------------------------------------
@pytest.mark.parametrize("name", list(CASES))
def test_each_gain_margin_puts_a_pole_on_the_axis_at_its_frequency(model, results, name):
    """``control.feedback(k L, 1)`` with ``k`` the reported margin of a crossing has an eigenvalue at ``j w``
    (w the reported frequency), for every crossing whose margin is below 1e7 (above it ``k B C`` swamps A)."""
    loop, g, w = CASES[name]
    result = results[name]
    L = loop_transfer(model, loop, g, w)
    checked = 0
    for c in result.phase_crossings:
        if c.gain_margin > 1e7:
            continue
        s = pole_on_axis(control.feedback(c.gain_margin * L, 1).A, c.frequency)
        assert abs(s.real) <= 1e-7 * abs(s), (c, s)
        assert abs(abs(s.imag) / c.frequency - 1) <= 1e-6, (c, s)
        checked += 1
    if name == "wheel no roll-off":  # its phase never reaches -180 deg: unconditionally gain-stable
        assert result.phase_crossings == () and result.gain_margin == math.inf and result.lower_gain_margin == 0
    else:
        assert checked >= 2


def test_scaling_the_controller_gains_is_scaling_the_loop(model, results):
    """Scaling K_B and D_B themselves (the closed loop rebuilt by interconnect) by the first flexible mode's
    margin puts that mode on the imaginary axis: the pole there continues from "flexible 1"."""
    mode = results["gimbal default (roll-off, 0.1 s)"].modes[0]
    assert mode.label == "flexible 1" and 3 < mode.gain_margin < 4
    k = mode.gain_margin
    scaled = dataclasses.replace(G, K_B=k * G.K_B, D_B=k * G.D_B)
    poles = closed_loop_poles(model, scaled, W)
    p = min(poles, key=lambda p: abs(p.value - 1j * mode.frequency))
    assert p.label == "flexible 1"
    assert abs(p.value.real) <= 1e-7 * abs(p.value) and abs(p.value.imag / mode.frequency - 1) <= 1e-6


@pytest.mark.parametrize("name", ["gimbal default (roll-off, 0.1 s)", "gimbal no roll-off, 0.5 s, D_B = 0.002",
                                  "wheel default"])
def test_the_gain_range_is_exactly_the_stable_range(model, results, name):
    """Just inside (lower, upper) the closed loop is stable, just outside it is not: no crossing is missed."""
    loop, g, w = CASES[name]
    result = results[name]
    assert result.stable
    L = loop_transfer(model, loop, g, w)
    lower, upper = result.lower_gain_margin, result.gain_margin
    assert 0 < lower < 1 < upper
    inside = [lower * 1.001, 1.0] + ([upper * 0.999] if math.isfinite(upper) else [1e3])
    outside = [lower * 0.999] + ([upper * 1.001] if math.isfinite(upper) else [])
    for k in inside:
        assert strictly_stable(control.feedback(k * L, 1).A), k
    for k in outside:
        assert not strictly_stable(control.feedback(k * L, 1).A), k


# --- delay margin -------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["gimbal default (roll-off, 0.1 s)", "gimbal roll-off, 0.5 s",
                                  "gimbal no roll-off, 0.5 s, D_B = 0.002", "wheel default", "wheel no roll-off"])
def test_delay_margin_makes_the_loop_marginal_at_the_gain_crossover(model, results, name):
    """With a Pade delay of order 10 equal to the delay margin at the plant input, the closed loop has a pole
    at ``j w_c``; 1 % less delay is stable, 1 % more unstable.  The [n/n] Pade approximant of ``exp(-x)`` is
    off by about ``(n!)^2 / ((2n)! (2n + 1)!) x^(2n + 1)`` (Baker and Graves-Morris, *Pade Approximants*,
    1996, sec. 1.2): below 1e-12 for ``x = w_c DM < 4`` at n = 10 (3.4 for the unfiltered loop with
    D_B = 0.002, whose gain crossover is the default model's residual resonance, 12.7 Hz)."""
    loop, g, w = CASES[name]
    result = results[name]
    L = loop_transfer(model, loop, g, w)
    dm, wc = result.delay_margin, result.delay_margin_frequency
    x = wc * dm
    assert 0 < dm < math.inf and math.factorial(10) ** 2 / (math.factorial(20) * math.factorial(21)) * x**21 < 1e-12

    def delayed(tau):
        return control.feedback(control.series(control.ss(*pade_delay(tau, 10)), L), 1).A

    s = pole_on_axis(delayed(dm), wc)
    assert abs(s.real) <= 1e-6 * abs(s) and abs(abs(s.imag) / wc - 1) <= 1e-6
    assert strictly_stable(delayed(0.99 * dm))
    assert not strictly_stable(delayed(1.01 * dm))
    # the exact delay in the frequency domain: L(j w_c) e^{-j w_c DM} = -1, with L(j w_c) from 34 digits.  The
    # margin was found on double-precision evaluations of L, each good to eps * kappa (dense_response: up to
    # 2e-9 here; SLICOT's to 5e-8), so the crossing is exact to that: bound 10 eps * kappa at w_c
    g_c = exact_response(L, wc)[0]
    _, eps_kappa = dense_response(L, [wc])
    assert abs(g_c * np.exp(-1j * wc * dm) + 1) <= 10 * eps_kappa[0]


def test_phase_margin_and_delay_margin_agree(results):
    for name, result in results.items():
        for c in result.gain_crossings:
            assert -180 < c.phase_margin <= 180
            assert c.delay_margin == pytest.approx(math.radians(c.phase_margin % 360) / c.frequency, rel=1e-14), name


# --- disk margin --------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["gimbal default (roll-off, 0.1 s)", "wheel default", "wheel no roll-off"])
def test_disk_margin_against_a_dense_grid(model, results, name):
    """alpha = 2 / ||S - T||_inf, the peak against a dense-LU response (dense_response) on 20,000 points around
    it; the guaranteed gain range lies inside the exact stable range and the disk phase margin below the PM."""
    loop, g, w = CASES[name]
    result = results[name]
    L = loop_transfer(model, loop, g, w)
    omega = np.geomspace(result.disk.frequency / 30, result.disk.frequency * 30, 20000)
    G_, _ = dense_response(L, omega)
    # peak >= the grid's largest value, to 1e-9: the dense solve's relative error in |(1 - L)/(1 + L)| is
    # eps * kappa (of L, up to 3e-9 here) times |2 L / (1 - L^2)|, too large for that, so the grid's largest
    # point and its two neighbours are evaluated again in 34 digits (the grid is 3e-4 relative apart: no
    # other point is within eps * kappa of the largest)
    k = int(np.argmax(np.abs((1 - G_) / (1 + G_))))
    assert 0 < k < len(omega) - 1
    exact = exact_response(L, omega[k - 1:k + 2])
    dense = np.max(np.abs((1 - exact) / (1 + exact)))
    assert result.disk.peak >= dense * (1 - 1e-9)
    assert result.disk.peak == pytest.approx(dense, rel=1e-6)
    assert result.disk.alpha == pytest.approx(2 / dense, rel=1e-6)
    low, high = result.disk.gain_margin
    assert result.lower_gain_margin < low < 1 < high < result.gain_margin
    assert low * high == pytest.approx(1.0, rel=1e-12)  # symmetric in dB
    assert result.disk.phase_margin < abs(result.phase_margin)


def test_disk_margin_formulas():
    """alpha = 1 gives the gain range [1/3, 3] and +-2 atan(1/2) = 53.13 deg (Seiler et al. 2020, sigma = 0)."""
    d = DiskMargin.of(2.0, 1.0)
    assert d.alpha == 1.0
    assert d.gain_margin == pytest.approx((1 / 3, 3.0), rel=1e-15)
    assert d.phase_margin == pytest.approx(53.130102354155978, rel=1e-14)
    assert DiskMargin.of(math.inf, 1.0).gain_margin == (1.0, 1.0)


# --- crossings against an independent dense evaluation ----------------------------------------------------
def test_crossings_against_python_control_on_a_dense_grid(model, results):
    """Every sign change of Im L with Re L < 0 (and of |L| - 1) on 20,000 log-spaced points from 1e-6 to 0.3 Hz
    (a dense LU, dense_response) is a reported crossing, and no reported crossing there is missing."""
    result = results["gimbal default (roll-off, 0.1 s)"]
    L = loop_transfer(model, "gimbal", G, W)
    omega = HZ * np.geomspace(1e-6, 0.3, 20000)
    g, _ = dense_response(L, omega)
    i = np.flatnonzero((np.sign(g.imag[:-1]) != np.sign(g.imag[1:])) & (g.real[:-1] < 0))
    reported = np.array([c.frequency for c in result.phase_crossings if omega[0] < c.frequency < omega[-1]])
    assert len(i) == len(reported) >= 8
    assert np.all((omega[i] <= reported) & (reported <= omega[i + 1]))
    i = np.flatnonzero(np.sign(np.abs(g[:-1]) - 1) != np.sign(np.abs(g[1:]) - 1))
    reported = np.array([c.frequency for c in result.gain_crossings])
    assert len(i) == len(reported) == 1 and omega[i[0]] <= reported[0] <= omega[i[0] + 1]
    # at each crossing the dense evaluation agrees: phase -180 deg, |L| = 1 / GM.  The dense evaluation is
    # good to eps * kappa (componentwise; up to 2e-9 here).  The package's (frequency.Resolvent: a Schur
    # solve, normwise backward stable, and one step of refinement) is provably good to the normwise
    # eps * kappa_N (Higham 2002, sec. 7.1 and 12.1); measured 1e-4 to 3e-3 of that at these crossings, and
    # up to 600 eps * kappa at the deepest notches (gain margins near 1e5).  The root-finder puts the crossing
    # within brentq's xtol + rtol (1e-15 + 4 eps relative) of where its evaluations change sign, which moves
    # the phase by |d phase / d ln w| times that.  Bound: 10 times the sum.
    pc = [c for c in result.phase_crossings if c.gain_margin < 1e6]
    w_c = np.array([c.frequency for c in pc])
    gc, eps_kappa = dense_response(L, w_c)
    h = 1e-7
    slope = np.abs(np.angle(dense_response(L, w_c * (1 + h))[0] / dense_response(L, w_c * (1 - h))[0])) / (2 * h)
    located = (1e-15 + 4 * np.finfo(float).eps) * slope
    bound = 10 * (eps_kappa + EPS * normwise_condition(L, w_c, L.input_labels[0], L.output_labels[0]) + located)
    assert np.all(np.abs(np.abs(np.angle(gc)) - np.pi) <= bound)
    gm = np.array([c.gain_margin for c in pc])
    assert np.all(np.abs(1 / np.abs(gc) - gm) <= bound * gm)


# --- per-mode margins -----------------------------------------------------------------------------------
def test_mode_bands_tile_and_each_margin_is_its_bands_least(model, results):
    result = results["gimbal default (roll-off, 0.1 s)"]
    flexible = [p for p in model.poles() if p.label.startswith("flexible") and p.value.imag > 0]
    assert [m.label for m in result.modes] == [p.label for p in flexible]
    for a, b in zip(result.modes[:-1], result.modes[1:], strict=True):
        assert a.band[1] == b.band[0] == pytest.approx(math.sqrt(a.natural_frequency * b.natural_frequency))
    for m in result.modes:
        assert m.band[0] < m.natural_frequency < m.band[1]
        inside = [c.gain_margin for c in result.phase_crossings if m.band[0] <= c.frequency < m.band[1]]
        assert m.gain_margin == (min(inside) if inside else math.inf)
    # the roll-off gain-stabilises every mode; the first sets the loop's margin, the others are far larger
    first = result.modes[0]
    assert first.gain_margin == result.gain_margin
    assert abs(first.frequency / first.natural_frequency - 1) < 0.01
    assert all(m.gain_margin > 10 * first.gain_margin for m in result.modes[1:])
    # the wheel loop does not cross -180 deg near any flexible mode (its speed loop makes L ~ 1/s there)
    assert all(m.gain_margin == math.inf for m in results["wheel default"].modes)


def test_unstable_loop_is_reported_unstable_and_its_crossings_still_place_poles(results):
    """Without the roll-off D_B = 3.7 N m s is fifty times the unfiltered rate limit: unstable, said so,
    and the top mode's margin is below one (a gain decrease would stabilise it)."""
    result = results["gimbal no roll-off, 0.1 s (unstable)"]
    assert not result.stable and "UNSTABLE" in result.note
    assert min(m.gain_margin for m in result.modes) < 1
    assert results["gimbal no roll-off, 0.5 s, D_B = 0.002"].stable


def test_orbit_off_leaves_the_momentum_pole_out_of_the_verdict():
    """With the orbit off the total angular momentum is conserved: one closed-loop pole stays at the origin
    for every gain; the loop is otherwise stable and the margins hold."""
    model = rb.BoomModel(dataclasses.replace(rb.nominal(), orbit=Orbit(0.0)), n_modes=6)
    result = margins(model, "gimbal", gimbal=G, wheel=W)
    assert result.neutral == 1 and result.stable and "origin" in result.note
    L = loop_transfer(model, "gimbal", G, W)
    lam = np.linalg.eigvals(control.feedback(result.gain_margin * L, 1).A)
    assert np.min(np.abs(lam)) < 1e-10
    c = next(c for c in result.phase_crossings if c.gain_margin == result.gain_margin)
    s = pole_on_axis(control.feedback(c.gain_margin * L, 1).A, c.frequency)
    assert abs(s.real) <= 1e-7 * abs(s) and abs(abs(s.imag) / c.frequency - 1) <= 1e-6


# --- damp table ----------------------------------------------------------------------------------------
def test_damp_table_is_the_closed_loop_eigenvalues_with_labels(model, results):
    result = results["gimbal default (roll-off, 0.1 s)"]
    A = closed_loop(model, G, W).A
    lam = np.linalg.eigvals(A)
    poles = np.array([p.value for p in result.poles])
    assert len(poles) == len(lam)
    # the poles are the exact eigenvalues (slow ones refined, docs/verification.md 'Slow poles'); eigvals
    # itself is off by up to 3e-2 eps ||A||_1 (absolute; measured there), 7e-9 relative at the 2.3e-3 1/s
    # wheel-loop pole here: that is added to the 1e-9 relative agreement
    eig_error = 3e-2 * np.finfo(float).eps * np.linalg.norm(A, 1)
    for s in lam:
        assert np.min(np.abs(poles - s)) <= 1e-9 * max(abs(s), 1e-6) + eig_error
    rows = result.as_dict()["closed_loop_poles"]
    for row, p in zip(rows, result.poles, strict=True):
        assert row["natural_frequency_hz"] == pytest.approx(abs(p.value) / HZ, rel=1e-15)
        assert row["damping_ratio"] == pytest.approx(-p.value.real / abs(p.value), rel=1e-15)
    labels = {p.label for p in result.poles}
    assert {"flexible 1", "flexible 16", "libration 1", "delay", "filter"} <= labels
    f1 = [r for r in rows if r["label"] == "flexible 1"]
    assert len(f1) == 2 and 0 < f1[0]["damping_ratio"] < rb.nominal().damping.ratio  # the roll-off's phase lag


def test_a_loop_not_given_is_open(model):
    """The toolbox's one rule (reactionboom.loops): the wheel loop not given is the wheel loop open, in the
    margins as in the closed loop (the same closed-loop poles as closed_loop(model, G) without a wheel)."""
    implicit = margins(model, "gimbal", gimbal=G)
    explicit = margins(model, "gimbal", gimbal=G, wheel=None)
    closed = margins(model, "gimbal", gimbal=G, wheel=W)
    assert [p.value for p in implicit.poles] == [p.value for p in explicit.poles]
    n_wheel_states = closed_loop(model, G, W).nstates - closed_loop(model, G).nstates
    assert n_wheel_states > 0 and len(closed.poles) - len(implicit.poles) == n_wheel_states


def test_arguments_are_checked(model):
    with pytest.raises(ParameterError, match="'gimbal' or 'wheel'"):
        margins(model, "pitch")
    with pytest.raises(ParameterError, match="K_B, D_B all zero"):
        margins(model, "gimbal", gimbal=GimbalLoop(K_B=0.0, D_B=0.0))
    with pytest.raises(ParameterError, match="no loop to break"):
        margins(model, "wheel", wheel=None)
    with pytest.raises(ParameterError, match=r"not given .*loops\.DEFAULT_GIMBAL_LOOP"):
        margins(model, "gimbal")  # a loop not given is open, the loop broken included
    with pytest.raises(ParameterError, match="BoomModel"):
        margins(rb.nominal(), "gimbal")
    with pytest.raises(ParameterError, match="GimbalLoop"):
        margins(model, "gimbal", gimbal=WheelLoop(K_W=1.0, D_W=1.0))
    with pytest.raises(TypeError):
        margins(model, "gimbal", G, W)  # options are keyword-only


# --- plot data ------------------------------------------------------------------------------------------
def test_plot_marks_sit_on_the_curves(results):
    import matplotlib

    matplotlib.use("Agg")
    from reactionboom.plots.margins import crossing_marks, margins_plot

    result = results["gimbal default (roll-off, 0.1 s)"]
    marks = crossing_marks(result)
    b = result.bode
    assert len(marks["phase_hz"]) == len(result.phase_crossings)
    np.testing.assert_allclose(marks["phase_db"], [-c.gain_margin_db for c in result.phase_crossings], rtol=1e-14)
    # every phase mark on an odd multiple of 180 deg, on the plotted (unwrapped) branch
    assert np.all(np.abs((marks["phase_deg"] + 180) % 360) < 1e-9)
    keep = np.isfinite(b.phase_deg)
    plotted = np.interp(marks["phase_hz"], b.frequency_hz[keep], b.phase_deg[keep])
    assert np.all(np.abs(plotted - marks["phase_deg"]) < 45)
    assert (marks["gain_deg"][0] - result.phase_margin + 180) % 360 == pytest.approx(0, abs=1e-9)
    fig = margins_plot(result, fmin=1e-6, fmax=1.0).figure
    assert len(fig.axes) == 2 and fig.axes[0].get_legend() is not None
    with pytest.raises(ParameterError, match="fmin"):
        margins_plot(result, fmin=1.0, fmax=0.1)


# --- command line -----------------------------------------------------------------------------------------
def run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_cli_margins_json_equals_the_function(capsys, results):
    status, out, err = run(capsys, "margins", "--loop", "gimbal", "--json")
    assert status == 0 and err == ""
    data = json.loads(out)
    result = results["gimbal default (roll-off, 0.1 s)"]
    assert data["loop"] == "gimbal" and data["stable"] is True and data["n_modes"] == rb.DEFAULT_N_MODES
    assert data["gain_margin"] == pytest.approx(result.gain_margin, rel=1e-12)
    assert data["delay_margin_s"] == pytest.approx(result.delay_margin, rel=1e-12)
    assert data["disk_margin"]["alpha"] == pytest.approx(result.disk.alpha, rel=1e-12)
    assert [m["label"] for m in data["modes"]][:2] == ["flexible 1", "flexible 2"]
    assert data["modes"][0]["gain_margin_db"] == pytest.approx(20 * math.log10(result.modes[0].gain_margin))
    assert len(data["phase_crossings"]) == len(result.phase_crossings)
    assert len(data["closed_loop_poles"]) == len(result.poles)
    limit = data["rate_gain_limit"]
    assert limit["mode"] == "flexible 1" and limit["truncation_limited"] is False and limit["D_B_max"] > 12


def test_cli_margins_text_and_plot(capsys, tmp_path):
    path = tmp_path / "L.png"
    status, out, err = run(capsys, "margins", "--loop", "wheel", "--modes", "6", "-o", str(path))
    assert status == 0 and err == "" and path.stat().st_size > 1000
    for text in ("wheel loop broken at T_W", "phase crossings", "gain crossings", "flexible 6", "delay margin",
                 "disk margin (symmetric)", "closed-loop poles (damp)", "libration 2"):
        assert text in out
    assert "delay study" not in out  # the rate-gain study belongs to the gimbal loop


def test_cli_margins_gains_delay_and_no_roll_off(capsys):
    status, out, _ = run(capsys, "margins", "--gains", "K_B=4e-3,D_B=3.7", "--delay", "0.5", "--json")
    assert status == 0
    data = json.loads(out)
    assert data["stable"] is True and data["rate_gain_limit"]["delay_s"] == 0.5
    # unfiltered, the old default basis's top mode (16 cantilever-tip modes: an artefact at 6 Hz) sets the
    # delay study: flagged where the study is printed
    status, out, _ = run(capsys, "margins", "--no-roll-off", "gimbal", "--gains", "D_B=0.002", "--delay", "0.5",
                         "--basis", "cantilever-tip", "--modes", "16")
    assert status == 0 and "closed loop stable" in out
    assert "[truncation-limited]" in out and "flexible 16" in out and "pin-free-tip" in out
    # 16 pin-free-tip modes (converged) put it at flexible 9, 0.0702 N m s: not flagged
    status, out, _ = run(capsys, "margins", "--no-roll-off", "gimbal", "--gains", "D_B=0.002", "--delay", "0.5",
                         "--basis", "pin-free-tip", "--modes", "16")
    assert status == 0 and "closed loop stable" in out
    assert "[truncation-limited]" not in out and "D_B < 0.0701" in out and "set by flexible 9" in out
    status, out, _ = run(capsys, "margins", "--no-roll-off", "gimbal", "--json")
    data = json.loads(out)
    assert data["stable"] is False and "UNSTABLE" in data["note"]
    assert data["rate_gain_limit"]["truncation_limited"] is True


@pytest.mark.parametrize("argv, message", [
    (["margins", "--loop", "pitch"], "invalid choice"),
    (["margins", "--gains", "K_B=0,D_B=0"], "no loop to break"),
    (["margins", "--gains", "D_B=fast"], "--gains"),
    (["margins", "--delay", "-1"], "--delay"),
    (["margins", "-o", "plot.jpg"], ".png, .svg or .pdf"),
    (["margins", "--no-roll-off", "rate"], "invalid choice"),
])
def test_cli_bad_input_is_one_line_and_status_2(capsys, argv, message):
    status, out, err = run(capsys, *argv)
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and message in err


# --- reports -----------------------------------------------------------------------------------------------
def test_report_is_the_margins_command_text(capsys, results):
    status, out, err = run(capsys, "margins", "--loop", "wheel")
    assert status == 0 and err == ""
    assert out == results["wheel default"].report() + "\n"


def test_report_with_the_delay_study_and_the_short_repr(results):
    from reactionboom.locus import StabilityLimit

    r = results["gimbal default (roll-off, 0.1 s)"]
    limit = StabilityLimit("D_B", 12.7, (12.6, 12.8), "flexible 1", 0.0857, 0.1, truncation_limited=True,
                           note="set by flexible 1")
    lines = r.report(limit).splitlines()
    assert ("delay study (rate gain alone, K_B held, delay 0.1 s): D_B < 12.7 N m s; set by flexible 1"
            "  [truncation-limited]") in lines
    assert lines[-len(r.poles) - 2 :] == ["closed-loop poles (damp)", *poles_table(r.poles).split("\n")]
    assert "delay study" not in r.report()
    text = repr(r)
    assert "\n" not in text and len(text) < 120, text
    worst = min(r.modes, key=lambda m: m.gain_margin)
    assert text.startswith("<Margins gimbal loop: PM ") and text.endswith(", stable>")
    assert f"GM({worst.label}) {worst.gain_margin:.3g}" in text and f"disk {r.disk.alpha:.3g}" in text
    assert "UNSTABLE>" in repr(results["gimbal no roll-off, 0.1 s (unstable)"])


def test_frequency_mode_margins_carry_their_method_and_loop(results):
    for name, r in results.items():
        for m in r.modes:
            assert m.method == "frequency" and m.loop == r.loop and m.band is not None, name
            assert m.margin == m.gain_margin and math.isnan(m.increase) and math.isnan(m.damping)
            assert m.band[0] <= m.natural_frequency < m.band[1] * (1 + 1e-15)  # Hz -> rad/s round trip


# --- margins --check, --fmin/--fmax (issue 13) ------------------------------------------------------------
def _check_lines(out: str) -> list[str]:
    return [line for line in out.splitlines() if line.startswith(("OK  ", "FAIL"))]


def test_margins_check_passes_on_the_defaults_and_fails_below_a_floor(capsys):
    """Exit 0 when every floor holds, 1 naming the failed floor, 2 on a bad floor or a floor without --check."""
    assert main(["margins", "--modes", "4", "--check"]) == 0
    lines = _check_lines(capsys.readouterr().out)
    assert len(lines) == 6 and all(line.startswith("OK") for line in lines)
    assert lines[0] == "OK    closed loop stable"
    # flexible 1's gain margin on 4 modes is about 3.5: a floor of 4 fails it, and only the gain checks
    assert main(["margins", "--modes", "4", "--check", "--min-gain-margin", "4"]) == 1
    out = capsys.readouterr().out
    failed = [line for line in _check_lines(out) if line.startswith("FAIL")]
    assert any("flexible-mode gain margin >= 4: " in line and "flexible 1" in line for line in failed)
    assert all("gain margin" in line for line in failed)
    assert out.rstrip().endswith(")") and "checks FAIL (" in out.splitlines()[-1]
    assert main(["margins", "--modes", "4", "--check", "--min-phase-margin", "60", "--json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["check"]["ok"] is False and data["check"]["floors"]["phase"] == 60.0
    assert [c["name"] for c in data["check"]["checks"] if not c["ok"]] == ["phase_margin"]
    for argv in (["--min-gain-margin", "2"], ["--check", "--min-gain-margin", "0.5"],
                 ["--check", "--min-disk-margin", "2.5"], ["--check", "--min-phase-margin", "x"]):
        assert main(["margins", "--modes", "4", *argv]) == 2
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and "error" in err


def test_margins_check_fails_an_unstable_loop(capsys):
    assert main(["margins", "--modes", "4", "--gains", "D_B=20", "--check"]) == 1
    lines = _check_lines(capsys.readouterr().out)
    assert lines[0].startswith("FAIL  closed loop UNSTABLE")


def test_margins_fmin_fmax_take_quantities_and_need_a_figure(tmp_path, capsys):
    from reactionboom.plots.margins import default_band

    path = tmp_path / "m.png"
    assert main(["margins", "--modes", "4", "-o", str(path), "--fmin", "0.01 mHz", "--fmax", "500 mHz"]) == 0
    assert path.read_bytes()[:4] == b"\x89PNG"
    capsys.readouterr()
    assert main(["margins", "--modes", "4", "--fmin", "1 mHz"]) == 2  # no figure to frame
    assert main(["margins", "--modes", "4", "-o", str(path), "--force", "--fmin", "1", "--fmax", "0.1"]) == 2
    r = margins(rb.BoomModel(rb.nominal(), n_modes=4), "gimbal", gimbal=G, wheel=W)
    lo, hi = default_band(r)
    f = r.bode.frequency_hz
    # a decade below the lowest crossing that matters, a decade above flexible 2's resonance (GM ~ 50 < 100)
    assert lo == pytest.approx(0.1 * min(c.frequency_hz for c in r.phase_crossings), rel=1e-12)
    flex2 = next(m for m in r.modes if m.label == "flexible 2")
    assert flex2.gain_margin < 100 and hi >= 10 * flex2.natural_frequency_hz
    assert f[0] < 1e-6 and f[-1] > 1e3 and lo > 1e-6 and hi < 1.0  # the grid spans far wider
    ax_m = rb.margins_plot(r).axes[0, 0]
    assert ax_m.get_xlim() == pytest.approx((lo, hi))
