"""Frequency response, refined grids and Bode data (reactionboom.frequency).

References
----------
* python-control's own frequency response (a dense LU solve per frequency) where it is accurate,
  judged by the componentwise condition number of ``c (j w I - A)^-1 b`` (Skeel, "Scaling for
  numerical stability in Gaussian elimination", J. ACM 26, 1979; Higham, *Accuracy and Stability of
  Numerical Algorithms*, 2002, sec. 7.2): a solve that is backward stable componentwise is accurate
  to about ``eps * kappa``.
* A 34-digit evaluation (mpmath) of the same matrices where python-control is not accurate.
* The peak of a lightly damped mode, ``|G| ~ |r| / (zeta w_n)`` with ``r`` its residue (any
  structural dynamics text, e.g. Ewins, *Modal Testing*, 2000, sec. 2.6), bounded rigorously below.
* Collocated rate output of a passive structure: poles and zeros interlace on the imaginary axis and
  ``Re G(j w) >= 0`` (Gevarter, "Basic relations for control of flexible vehicles", AIAA J. 8, 1970;
  Preumont, *Vibration Control of Active Structures*, 2011, ch. 7).
"""

import dataclasses
import itertools
import math

import control
import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

import reactionboom as rb
from reactionboom import frequency
from reactionboom.errors import ParameterError
from reactionboom.frequency import BodeData, bode_data, freqresp, frequency_grid, low_frequency_slope, peaks
from reactionboom.params import Damping, Orbit
from reactionboom.statespace import BoomModel

NOMINAL = rb.nominal()
FREE_SPACE = dataclasses.replace(NOMINAL, orbit=Orbit(0.0))
EPS = np.finfo(float).eps
CHANNELS = [("T_B", "eps_dot"), ("T_B", "theta"), ("F_J", "delta"), ("T_D", "omega_w")]
MODELS = [(1, "pin-free"), (4, "pin-free"), (4, "cantilever"), (10, "cantilever"), (4, "pin-free-tip"),
          (10, "cantilever-tip")]


def linear(config, n_modes=4, basis="pin-free", damping=None):
    if damping is not None:
        config = dataclasses.replace(config, damping=Damping(damping))
    return BoomModel(config, n_modes=n_modes, basis=basis).linearize()


#: python-control evaluates ``C (s I - A)^-1 B`` with SLICOT's TB05AD when slycot is importable (an
#: orthogonal Hessenberg reduction of ``A``, then Gaussian elimination on the Hessenberg matrix) and with a
#: dense LU solve per frequency otherwise.  The two are accurate in different senses (see
#: control_condition), so a comparison with python-control must use the bound of the path in use.
SLICOT = control.exception.slycot_check()


def control_response(sys, omega, input, output):
    """python-control's G(j omega) of one channel (it sorts omega: pass it sorted)."""
    i, j = sys.output_labels.index(output), sys.input_labels.index(input)
    return control.frequency_response(sys, omega).complex[i, j]


def _resolvent_vectors(sys, omega, input, output):
    A, b = sys.A, sys.B[:, sys.input_labels.index(input)]
    c = sys.C[sys.output_labels.index(output)]
    M = 1j * np.asarray(omega)[:, None, None] * np.eye(len(A)) - A
    x = np.linalg.solve(M, b[None, :, None])[..., 0]
    y = np.linalg.solve(np.swapaxes(M, 1, 2), c[None, :, None])[..., 0]
    return M, b, c, x, y


def componentwise_condition(sys, omega, input, output):
    """``kappa = |y|^T |M| |x| / |G|``, ``M = j w I - A``, ``x = M^-1 b``, ``y^T = c M^-1``: the
    first-order relative change of ``G`` under relative perturbations of the entries of ``M``."""
    M, _, c, x, y = _resolvent_vectors(sys, omega, input, output)
    return np.einsum("fi,fij,fj->f", np.abs(y), np.abs(M), np.abs(x)) / np.abs(x @ c)


def normwise_condition(sys, omega, input, output):
    """``kappa_N = (|y| |M|_F |x| + |y| |b| + |c| |x|) / |G|`` (2-norms): the first-order relative
    change of ``G = c M^-1 b`` under perturbations ``dM, db, dc`` of norm ``eps |M|_F, eps |b|, eps |c|``
    (Higham, *Accuracy and Stability of Numerical Algorithms*, 2002, sec. 7.1).  This is the bound of
    SLICOT's TB05AD: its orthogonal Hessenberg reduction mixes the entries of ``A`` (stiffness terms
    of 1e4 next to gravity-gradient terms of 1e-9), so it is normwise, not componentwise, backward
    stable (Laub, "Efficient multivariable frequency response computations", IEEE TAC 26, 1981)."""
    M, b, c, x, y = _resolvent_vectors(sys, omega, input, output)
    ny, nx = np.linalg.norm(y, axis=1), np.linalg.norm(x, axis=1)
    g = np.abs(x @ c)
    return (ny * np.linalg.norm(M, axis=(1, 2)) * nx + ny * np.linalg.norm(b) + np.linalg.norm(c) * nx) / g


def control_condition(sys, omega, input, output):
    """The condition number whose ``eps`` multiple bounds python-control's relative error on the path
    it takes here: normwise with SLICOT, componentwise with the dense LU (LU with partial pivoting
    on ``j w I - A`` keeps the zero pattern and scale of the entries; both observed within
    ``eps kappa`` on every channel of MODELS, SLICOT at most 0.61 eps kappa_N)."""
    return (normwise_condition if SLICOT else componentwise_condition)(sys, omega, input, output)


def high_precision_response(sys, omega, input, output, dps=34):
    """``c (j w I - A)^-1 b + d`` in ``dps``-digit arithmetic (mpmath) on the same double matrices: an
    independent reference, exact to far below ``eps`` (rounded once, to double, at the end)."""
    mpmath = pytest.importorskip("mpmath")
    j, i = sys.input_labels.index(input), sys.output_labels.index(output)
    with mpmath.workdps(dps):
        A, b = mpmath.matrix(sys.A.tolist()), mpmath.matrix(sys.B[:, j].tolist())
        c = mpmath.matrix([sys.C[i].tolist()])
        eye = mpmath.eye(sys.nstates)
        return np.array([complex((c * mpmath.lu_solve(mpmath.mpc(0, w) * eye - A, b))[0]) + sys.D[i, j]
                         for w in omega])


# --- freqresp against python-control --------------------------------------------------------
@pytest.mark.parametrize(("orbit", "model"), list(itertools.product(["on", "off"], MODELS)))
def test_freqresp_matches_python_control(orbit, model):
    """1e-9 relative against python-control wherever its own path is accurate (``eps * kappa <= 1e-10``,
    ``kappa`` = control_condition: componentwise for the dense LU, normwise for SLICOT), and 1e-9
    against 34-digit arithmetic at up to 6 further points per channel where ours is accurate
    (``eps * kappa <= 1e-10``, componentwise) but python-control's path is not.

    Bound: ours is within ``10 eps kappa`` (componentwise; module docstring) and the reference within
    ``eps kappa`` of its path (or exact), so they agree to ``11 eps kappa <= 1.1e-9``; 1e-9 leaves the
    reference's factor to the observed 0.61 (SLICOT) and below.  Frequencies: 200 log-spaced ones plus
    the refined grid of each channel (its peaks and notches).  With the orbit on the log grid starts at
    1e-5 rad/s: below about 2e-6 rad/s python-control's dense LU loses up to 6 digits
    (test_freqresp_beats_python_control_at_low_frequency).  Excluded by the condition number: the
    points right at the undamped librations (a double-precision pole, any solver is wrong there) and
    the bottoms of the deepest notches (eps * kappa up to 1e-7).  With SLICOT, python-control is off
    by up to 7e-3 relative near the librations of the 10-mode cantilever-with-tip model, within its
    normwise bound: those points are the ones checked against mpmath instead.
    """
    n_modes, basis = model
    sys = linear(NOMINAL if orbit == "on" else FREE_SPACE, n_modes, basis)
    base = np.logspace(-5 if orbit == "on" else -7, 2.5, 200)
    for input, output in CHANNELS:
        omega = np.unique(np.concatenate([base, frequency_grid(sys, input=input, output=output)]))
        ours = freqresp(sys, omega, input=input, output=output)
        accurate = EPS * componentwise_condition(sys, omega, input, output) <= 1e-10
        assert np.count_nonzero(accurate) >= 0.8 * len(omega), (input, output)
        assured = accurate & (EPS * control_condition(sys, omega, input, output) <= 1e-10)
        if assured.any():
            theirs = control_response(sys, omega, input, output)
            rel = np.abs(ours[assured] - theirs[assured]) / np.abs(theirs[assured])
            assert rel.max() <= 1e-9, (input, output, rel.max())
        rest = np.flatnonzero(accurate & ~assured)
        rest = rest[np.unique(np.linspace(0, len(rest) - 1, 6).round().astype(int))] if len(rest) else rest
        exact = high_precision_response(sys, omega[rest], input, output)
        rel = np.abs(ours[rest] - exact) / np.abs(exact)
        assert np.all(rel <= 1e-9), (input, output, rel.max())


def test_freqresp_full_matrix_matches_channels():
    """Every channel of the full matrix is the single-channel result (the same arithmetic, 1e-12), and
    python-control's where its path is accurate: ``eps * kappa <= 1e-10`` (control_condition) and
    1e-9 relative, the bound of test_freqresp_matches_python_control."""
    sys = linear(NOMINAL)
    omega = np.logspace(-3, 1, 50)
    G = freqresp(sys, omega)
    assert G.shape == (6, 4, 50) and G.dtype == complex
    theirs = control.frequency_response(sys, omega).complex
    checked = 0
    for (j, input), (i, output) in itertools.product(enumerate(sys.input_labels), enumerate(sys.output_labels)):
        np.testing.assert_allclose(G[i, j], freqresp(sys, omega, input=input, output=output), rtol=1e-12)
        assured = EPS * control_condition(sys, omega, input, output) <= 1e-10
        np.testing.assert_allclose(G[i, j, assured], theirs[i, j, assured], rtol=1e-9)
        checked += np.count_nonzero(assured)
    assert checked >= 0.25 * G.size


def test_freqresp_beats_python_control_at_low_frequency():
    """Orbit on, cantilever-with-tip basis, below the librations: against 34-digit arithmetic.

    python-control is off by up to about 4e-7 here (the free wheel's exact pole at the origin and
    gravity-gradient terms of 1e-9 next to stiffness terms of 1e4); the refined Schur solve is within
    its bound on every channel: ``10 eps kappa`` relative, ``kappa`` the componentwise condition number
    of the channel at that frequency (the refined solve is componentwise backward stable, so its
    forward error is a small multiple of ``eps kappa``; 10 is that multiple, as in the module's
    docstring).  Here ``eps kappa`` runs from 2e-16 to 6e-10 over the 24 channels.
    """
    mpmath = pytest.importorskip("mpmath")
    mpmath.mp.dps = 34
    sys = linear(NOMINAL, 4, "cantilever-tip")
    omega = np.array([1e-7, 3e-7, 1e-6])
    ours = freqresp(sys, omega)
    A, B, C = (mpmath.matrix(m.tolist()) for m in (sys.A, sys.B, sys.C))
    for j, input in enumerate(sys.input_labels):
        for i, output in enumerate(sys.output_labels):
            bound = 10 * EPS * componentwise_condition(sys, omega, input, output)
            for f, w in enumerate(omega):
                M = mpmath.mpc(0, w) * mpmath.eye(sys.nstates) - A
                exact = complex((C[i, :] * mpmath.lu_solve(M, B.column(j)))[0])
                assert abs(ours[i, j, f] - exact) <= bound[f] * abs(exact), (input, output, w)


def test_freqresp_checks_signals_and_frequencies():
    sys = linear(NOMINAL)
    with pytest.raises(ParameterError, match="valid inputs are T_B, T_W, F_J, T_D"):
        freqresp(sys, [1.0], input="T_X", output="eps_dot")
    with pytest.raises(ParameterError, match="valid outputs are theta, beta, eps, eps_dot, delta, omega_w"):
        freqresp(sys, [1.0], input="T_B", output="epsdot")
    with pytest.raises(ParameterError, match="valid outputs"):
        bode_data(sys, input="T_B", output="gimbal_rate")
    with pytest.raises(ParameterError, match="valid inputs"):
        frequency_grid(sys, input="thrust", output="delta")
    with pytest.raises(ParameterError, match="both input and output"):
        freqresp(sys, [1.0], input="T_B")
    with pytest.raises(ParameterError, match="finite"):
        freqresp(sys, [1.0, np.nan])
    with pytest.raises(ParameterError, match="1-D"):
        freqresp(sys, np.ones((2, 2)))
    with pytest.raises(ParameterError, match="StateSpace"):
        freqresp(control.tf([1], [1, 1]), [1.0])
    assert freqresp(sys, 0.1, input=0, output=3).shape == (1,)


def test_freqresp_at_the_origin_and_at_a_pole():
    """omega = 0 is refused for the satellite (wheel and rigid poles at s = 0) and is the DC gain
    ``D - C A^-1 B`` of a system without a pole there; exactly at a pole: complex(inf, nan)."""
    with pytest.raises(ParameterError, match="omega = 0 is a pole"):
        freqresp(linear(FREE_SPACE), [0.0, 1.0])
    stable = control.ss([[-1.0, 2.0], [0.0, -3.0]], [[1.0], [1.0]], [[1.0, 0.5]], [[0.25]])
    dc_gain = 0.25 - (stable.C @ np.linalg.solve(stable.A, stable.B))[0, 0]
    np.testing.assert_allclose(freqresp(stable, [0.0])[0, 0, 0], dc_gain, rtol=1e-14)
    oscillator = control.ss([[0.0, 1.0], [-4.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    g = freqresp(oscillator, [1.0, 2.0, 3.0])[0, 0]
    np.testing.assert_allclose(g[[0, 2]], [1 / 3, -1 / 5], rtol=1e-14)
    assert np.isinf(g[1].real) and np.isnan(g[1].imag)


# --- the refined grid ---------------------------------------------------------------------------
def dense_response(sys, w, input, output):
    """``c (j w I - A)^-1 b + d`` of one channel at one frequency by a dense LU solve (numpy): python-control's
    own method without slycot, used here whichever backend python-control has, accurate to
    ``eps * kappa`` (componentwise_condition)."""
    j, i = sys.input_labels.index(input), sys.output_labels.index(output)
    x = np.linalg.solve(1j * w * np.eye(sys.nstates) - sys.A, sys.B[:, j])
    return complex(sys.C[i] @ x + sys.D[i, j])


def true_extremum(sys, wn, kind, input="T_B", output="eps_dot"):
    """Local max (resonance) or min (antiresonance) of |G(j w)| within +-2 % of ``wn``, found with a dense
    LU evaluation (dense_response) and scipy's bounded Brent search, independently of the grid.  The
    evaluation's relative error at the extremum, ``eps * kappa``, is asserted below 1e-7 (a tenth of the
    callers' 1e-6; the deepest notch of the 10-mode cantilever-with-tip model has 4e-8), so the
    comparison measures the grid, not the rounding."""
    sign = -1.0 if kind == "max" else 1.0

    def mag(w):
        return abs(dense_response(sys, w, input, output))

    found = scipy.optimize.minimize_scalar(lambda w: sign * mag(w), bounds=(0.98 * wn, 1.02 * wn), method="bounded",
                                           options={"xatol": 1e-12 * wn})
    assert EPS * componentwise_condition(sys, np.array([found.x]), input, output)[0] <= 1e-7
    return found.x, mag(found.x)


def residue(sys, pole_guess, input, output):
    """Pole nearest ``pole_guess`` and its residue ``(c v)(u^H b) / (u^H v)`` (right and left
    eigenvectors; the pole is simple even where ``A`` is defective elsewhere)."""
    lam, left, right = scipy.linalg.eig(sys.A, left=True, right=True)
    k = int(np.argmin(np.abs(lam - pole_guess)))
    b, c = sys.B[:, sys.input_labels.index(input)], sys.C[sys.output_labels.index(output)]
    u, v = left[:, k], right[:, k]
    return lam[k], (c @ v) * (u.conj() @ b) / (u.conj() @ v)


@pytest.mark.parametrize(("config", "model"), [(NOMINAL, (4, "pin-free")), (FREE_SPACE, (4, "pin-free")),
                                               (NOMINAL, (10, "cantilever-tip"))])
def test_grid_resolves_peaks_and_notches(config, model):
    """Damping 0.005: the grid's local extrema near every resonance and antiresonance of
    eps_dot / T_B sit within 1e-6 relative of the true ones, with heights within 1e-6 relative."""
    model = BoomModel(dataclasses.replace(config, damping=Damping(0.005)), n_modes=model[0], basis=model[1])
    sys = model.linearize()
    omega = frequency_grid(sys)
    assert np.all(np.diff(omega) > 0)
    magnitude = np.abs(freqresp(sys, omega, input="T_B", output="eps_dot"))
    for kind, frequencies in (("max", model.resonances().flexible[:4]), ("min", model.antiresonances().flexible[:4])):
        for wn in frequencies:
            w_true, m_true = true_extremum(sys, wn, kind)
            window = np.flatnonzero(np.abs(omega - wn) <= 0.02 * wn)
            k = window[np.argmax(magnitude[window]) if kind == "max" else np.argmin(magnitude[window])]
            assert abs(omega[k] - w_true) <= 1e-6 * w_true, (kind, wn)
            assert abs(magnitude[k] - m_true) <= 1e-6 * m_true, (kind, wn)


def test_peak_heights_match_the_modal_prediction():
    """Peak of |G| near a lightly damped pole p = -sigma + j w_d with residue r: |r| / sigma.

    Tolerance, derived: write G = r / (s - p) + G_rest.  On the bracket, |G| <= |r|/|j w - p| +
    |G_rest| <= |r|/sigma + max|G_rest|, and at w = w_d, |G| >= |r|/sigma - |G_rest(j w_d)|; so the
    true peak is within max|G_rest| of |r|/sigma.  G_rest holds the conjugate term, about
    |r| / (2 w_n), and the other modes, so the relative bound is a few zeta -- checked to be below
    3 zeta, or the test would say nothing.  (The observed error is far smaller, about 1e-4: the
    background is nearly in quadrature with the resonant term at the peak.)
    """
    zeta = 0.005
    model = BoomModel(dataclasses.replace(NOMINAL, damping=Damping(zeta)), n_modes=4, basis="pin-free")
    sys = model.linearize()
    data = bode_data(sys)
    assert len(data.resonance_hz) == 6  # two undamped librations, four flexible modes
    for wn, f_peak, m_peak in zip(model.resonances().flexible, data.resonance_hz[2:], data.resonance_magnitude[2:],
                                  strict=True):
        p, r = residue(sys, complex(-zeta * wn, wn), "T_B", "eps_dot")
        sigma = -p.real
        _, m_true = true_extremum(sys, wn, "max")
        bracket = np.linspace(0.98 * wn, 1.02 * wn, 201)
        rest = max(abs(dense_response(sys, w, "T_B", "eps_dot") - r / (1j * w - p)) for w in bracket)
        assert rest <= 3 * zeta * abs(r) / sigma
        assert abs(m_true - abs(r) / sigma) <= rest
        assert abs(m_peak - m_true) <= 1e-6 * m_true
        assert abs(2 * math.pi * f_peak - wn) <= 2 * zeta * wn


def test_grid_range_and_options():
    sys = linear(FREE_SPACE)
    model = BoomModel(FREE_SPACE, n_modes=4, basis="pin-free")
    omega = frequency_grid(sys)
    assert omega[0] == pytest.approx(0.1 * model.antiresonances().flexible[0], rel=1e-6)
    assert omega[-1] == pytest.approx(10 * model.resonances().flexible[-1], rel=1e-6)
    narrow = frequency_grid(sys, wmin=0.05, wmax=0.2, points=50)
    assert narrow[0] == 0.05 and narrow[-1] == 0.2 and len(np.unique(narrow)) == len(narrow)
    for bad in ({"wmin": 1.0, "wmax": 0.5}, {"wmin": -1.0}, {"points": 1}, {"wmax": math.inf}):
        with pytest.raises(ParameterError):
            frequency_grid(sys, **bad)


# --- phase --------------------------------------------------------------------------------------
def straddling_phases(data: BodeData, f_hz: float) -> tuple[float, float, float, float]:
    """Phase (deg) at the finite grid points just below and just above ``f_hz``, and their Hz."""
    finite = np.flatnonzero(np.isfinite(data.phase_deg))
    below = finite[data.frequency_hz[finite] < f_hz][-1]
    above = finite[data.frequency_hz[finite] > f_hz][0]
    return data.phase_deg[below], data.phase_deg[above], data.frequency_hz[below], data.frequency_hz[above]


def test_undamped_phase_jumps_exactly_at_poles_and_zeros():
    """Paper's model, orbit off, damping 0: eps_dot / T_B is purely imaginary (phase +-90 deg only)
    and jumps by exactly +180 deg at each antiresonance, -180 deg at each resonance, between the two
    grid points that straddle it (JUMP_GAP apart relative), and nowhere else."""
    model = BoomModel(dataclasses.replace(FREE_SPACE, damping=Damping(0.0)), n_modes=4, basis="pin-free")
    data = bode_data(model.linearize())
    finite = np.isfinite(data.phase_deg)
    assert np.count_nonzero(~finite) == 8
    np.testing.assert_allclose(np.abs(data.phase_deg[finite]), 90.0, atol=1e-9)
    assert data.phase_deg[0] == pytest.approx(-90.0, abs=1e-9)
    for sign, frequencies in ((-1, model.resonances().flexible), (1, model.antiresonances().flexible)):
        for f in frequencies / (2 * math.pi):
            before, after, f_below, f_above = straddling_phases(data, f)
            assert after - before == pytest.approx(180.0 * sign, abs=1e-9)
            assert f_above - f_below <= 2.1 * frequency.JUMP_GAP * f
    assert np.count_nonzero(np.abs(np.diff(data.phase_deg[finite])) > 1.0) == 8
    np.testing.assert_array_equal(data.resonance_magnitude, np.inf)
    np.testing.assert_array_equal(data.antiresonance_magnitude, 0.0)


def test_damped_collocated_phase_stays_within_90_and_alternates():
    """Damping 0.005: Re G >= 0 (passive collocated pair), so -90 <= phase <= 90 deg on the whole
    grid; features interlace (antiresonance first) and the phase is near +90 after each
    antiresonance and near -90 after each resonance."""
    data = bode_data(linear(FREE_SPACE, damping=0.005))
    assert np.all(np.isfinite(data.phase_deg))
    assert data.phase_deg.min() >= -90 - 1e-6 and data.phase_deg.max() <= 90 + 1e-6
    features = np.sort(np.concatenate([data.antiresonance_hz, data.resonance_hz]))
    assert len(features) == 8
    np.testing.assert_array_equal(features[0::2], data.antiresonance_hz)
    midpoints = np.sqrt(features[:-1] * features[1:])
    phase = np.interp(midpoints, data.frequency_hz, data.phase_deg)
    assert np.all(phase[0::2] > 60) and np.all(phase[1::2] < -60), phase


def test_phase_anchor_for_orbit_on_and_other_channels():
    """Anchor from the low-frequency asymptote K (j w)^-r.  Orbit on: eps_dot / T_B ~ s below the
    librations (r = -1: +90 deg) and, past two undamped libration poles and one zero, -90 deg above
    them.  Orbit off: theta / T_B = K / s^2 with K < 0 (the torque on the boom turns the vehicle the
    other way), so -180 + 180 = 0 deg by the K < 0 convention; the branch agrees with the response.
    """
    data = bode_data(linear(NOMINAL))
    assert data.phase_deg[0] == pytest.approx(90.0, abs=0.01)
    above = (data.frequency_hz > 1e-4) & (data.frequency_hz < 3e-4)
    np.testing.assert_allclose(data.phase_deg[above], -90.0, atol=0.01)
    theta = bode_data(linear(FREE_SPACE), input="T_B", output="theta")
    gain = theta.response[0] * (1j * theta.omega[0]) ** 2
    assert gain.real < 0 and abs(gain.imag) <= 1e-6 * abs(gain)
    assert theta.phase_deg[0] == pytest.approx(0.0, abs=0.01)
    np.testing.assert_allclose(np.exp(1j * np.radians(theta.phase_deg)), theta.response / theta.magnitude, atol=1e-9)


def test_phase_anchor_picks_the_asymptote_branch_not_the_principal_angle():
    """The principal angle of 1/(j w)^3 is +90 deg and of K/(j w)^2 (K > 0) is +-180 by round-off;
    the anchored phase is -270 and -180.  The chain of integrators is also a defective A (a 3x3
    Jordan block at the origin), which the Schur solve handles exactly."""
    chain = control.ss(np.diag([1.0, 1.0], 1), [[0.0], [0.0], [1.0]], [[1.0, 0.0, 0.0]], [[0.0]])
    omega = np.logspace(-3, 3, 61)
    data = bode_data(chain, omega, input=0, output=0)
    np.testing.assert_allclose(data.response, 1 / (1j * omega) ** 3, rtol=1e-14)
    np.testing.assert_allclose(data.phase_deg, -270.0, atol=1e-9)
    assert low_frequency_slope(data, below_hz=1e3) == pytest.approx(-60.0, abs=1e-9)
    gimbal = bode_data(linear(FREE_SPACE), input="T_B", output="eps")
    low = gimbal.frequency_hz < 1e-4
    np.testing.assert_allclose(gimbal.phase_deg[low], -180.0, atol=0.01)


def test_decoupled_mode_is_neither_resonance_nor_antiresonance():
    """An undamped mode at 2 rad/s that the input cannot reach is both a pole of A and a zero of
    the pencil; the pair cancels, so only the reachable mode at 1 rad/s is a resonance and the phase
    does not jump at 2 rad/s (G = 1 / (s^2 + 1) exactly)."""
    A = np.zeros((4, 4))
    A[0, 1], A[1, 0], A[2, 3], A[3, 2], A[1, 2] = 1.0, -1.0, 1.0, -4.0, 0.3
    sys = control.ss(A, [[0.0], [1.0], [0.0], [0.0]], [[1.0, 0.0, 0.5, 0.0]], [[0.0]])
    data = bode_data(sys, frequency_grid(sys, input=0, output=0, wmin=0.1, wmax=10.0), input=0, output=0)
    np.testing.assert_allclose(2 * math.pi * data.resonance_hz, [1.0], rtol=1e-12)
    assert len(data.antiresonance_hz) == 0
    finite = np.isfinite(data.phase_deg)
    np.testing.assert_allclose(data.phase_deg[finite], np.where(data.omega[finite] < 1, 0.0, -180.0), atol=1e-9)


# --- low frequency and helpers ------------------------------------------------------------------
def test_low_frequency_rigid_body_slope_and_phase():
    """Fig. 3 of the paper: -20 dB/decade and -90 deg below the first antiresonance.

    Orbit off, from far below: exact to the first antiresonance's (f / f_a)^2 <= 1e-2 over the fit.
    Orbit on, from 1e-4 Hz (above the librations, near 2e-5 Hz): the librations bend the slope by
    about 2 (f_lib / f)^2 * 20 / ln 10 ~ 0.5 dB/decade at 1e-4 Hz, hence the looser tolerance.
    """
    for config, wmin, tolerance in ((FREE_SPACE, 1e-7, 0.02), (NOMINAL, 2 * math.pi * 1e-4, 1.0)):
        model = BoomModel(config, n_modes=4, basis="pin-free")
        sys = model.linearize()
        data = bode_data(sys, frequency_grid(sys, wmin=wmin))
        below = 0.1 * model.antiresonances().flexible[0] / (2 * math.pi)
        assert low_frequency_slope(data, below_hz=below) == pytest.approx(-20.0, abs=tolerance)
        np.testing.assert_allclose(data.phase_deg[data.frequency_hz < below], -90.0, atol=0.01)
    with pytest.raises(ParameterError, match="fewer than 2"):
        low_frequency_slope(data, below_hz=1e-9)


def test_bode_data_fields_and_peaks_helper():
    data = bode_data(linear(FREE_SPACE))
    np.testing.assert_allclose(data.frequency_hz, data.omega / (2 * math.pi))
    np.testing.assert_allclose(data.magnitude_db, 20 * np.log10(data.magnitude))
    np.testing.assert_allclose(data.magnitude, np.abs(data.response))
    with pytest.raises(dataclasses.FrozenInstanceError):
        data.omega = None
    f_max, m_max = peaks(data)
    f_min, m_min = peaks(data, kind="min")
    assert np.all(m_min < np.interp(f_min * 1.01, data.frequency_hz, data.magnitude))
    np.testing.assert_allclose(f_max, data.resonance_hz)
    np.testing.assert_allclose(m_max, data.resonance_magnitude)
    np.testing.assert_allclose(f_min, data.antiresonance_hz)
    assert data.input == "T_B" and data.output == "eps_dot"
    with pytest.raises(ParameterError, match="kind"):
        peaks(data, kind="maximum")
    with pytest.raises(ParameterError, match="positive"):
        bode_data(linear(FREE_SPACE), [0.0, 1.0])


def test_resonances_match_the_model():
    """Undamped natural frequencies from the grid's exact points equal the model's own (computed
    another way: free and locked gimbal eigenproblems) to 1e-10 relative."""
    model = BoomModel(dataclasses.replace(FREE_SPACE, damping=Damping(0.0)), n_modes=4, basis="pin-free")
    data = bode_data(model.linearize())
    np.testing.assert_allclose(2 * math.pi * data.resonance_hz, model.resonances().flexible, rtol=1e-10)
    np.testing.assert_allclose(2 * math.pi * data.antiresonance_hz, model.antiresonances().flexible, rtol=1e-10)


def test_module_does_not_import_matplotlib():
    """Compute and draw apart (DESIGN.md section 3): only ``plots`` imports matplotlib.  (python-control
    itself loads it, so the check reads the module's own import statements.)"""
    import ast
    import inspect

    tree = ast.parse(inspect.getsource(frequency))
    imported = {alias.name for node in ast.walk(tree) if isinstance(node, ast.Import) for alias in node.names}
    imported |= {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom) and node.module}
    assert "control" in imported
    assert not any(name.split(".")[0] == "matplotlib" for name in imported)


# --- the resolvent's two methods ---------------------------------------------------------------------
def test_resolvent_dense_method_agrees_with_the_schur_method():
    """The dense method is a plain LU per frequency, python-control's own method: held to the same 1e-9
    as test_freqresp_matches_python_control wherever eps * kappa <= 1e-10."""
    sys = linear(NOMINAL)
    omega = np.logspace(-5, 2.5, 200)
    for input, output in CHANNELS:
        j, i = sys.input_labels.index(input), sys.output_labels.index(output)
        schur = frequency.Resolvent.of(sys, [j], [i])(omega)[0, 0]
        dense = frequency.Resolvent.of(sys, [j], [i], method="dense")(omega)[0, 0]
        accurate = EPS * componentwise_condition(sys, omega, input, output) <= 1e-10
        assert np.count_nonzero(accurate) >= 0.8 * len(omega)
        rel = np.abs(dense[accurate] - schur[accurate]) / np.abs(schur[accurate])
        assert rel.max() <= 1e-9, (input, output, rel.max())
    full = frequency.Resolvent.from_matrices(sys.A, sys.B, sys.C, sys.D, method="dense")(omega[:3])
    assert full.shape == (6, 4, 3)
    np.testing.assert_allclose(full, freqresp(sys, omega[:3]), rtol=1e-6)
    one = frequency.Resolvent.of(sys, method="dense")(0.01)  # a scalar frequency, as the tuner calls it
    assert one.shape == (6, 4, 1)
    with pytest.raises(ParameterError, match="method"):
        frequency.Resolvent.of(sys, method="modal")


def test_resolvent_transmission_zeros():
    # 1 / (s + 1) + 1 / (s + 2) = (2 s + 3) / ((s + 1)(s + 2)): one finite zero at -1.5
    A, B, C, D = np.diag([-1.0, -2.0]), np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1))
    for method in frequency.RESOLVENT_METHODS:
        zeros = frequency.Resolvent.from_matrices(A, B, C, D, method=method).transmission_zeros()
        np.testing.assert_allclose(zeros, [-1.5], rtol=1e-14)


def test_bode_data_repr_is_one_short_line():
    data = bode_data(linear(NOMINAL))
    text = repr(data)
    assert "\n" not in text and len(text) < 120
    assert text.startswith(f"<BodeData eps_dot/T_B: {len(data.omega)} points, ")
    assert f"{len(data.resonance_hz)} resonances" in text
