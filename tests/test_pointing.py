"""The pointing budget (reactionboom.pointing): Lyapunov RMS against the frequency-domain integral and against a
long seeded simulation, the discrete-time path against the continuous one, the shares by source and by mode."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

import reactionboom as rb
from reactionboom.errors import ParameterError
from reactionboom.loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP, closed_loop
from reactionboom.pointing import (
    NoiseSpec,
    Random,
    continuous_covariance,
    discrete_covariance,
    pointing_budget,
    sampled_noise,
)
from reactionboom.units import HZ

G, W = DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP


@pytest.fixture(scope="module")
def model2():
    return rb.BoomModel(rb.nominal(), n_modes=2)


@pytest.fixture(scope="module")
def loop(model2):
    """The closed loop driven by white attitude-sensor noise and a white torque on the boom."""
    return closed_loop(model2, G, W, inputs=["theta_noise", "T_D"], outputs=["theta", "omega_w", "delta"])


S_ATT, S_T = 1e-8, 1e-10  # one-sided densities per rad/s: rad^2 s, (N m)^2 s
INTENSITY = np.diag([math.pi * S_ATT, math.pi * S_T])


def test_lyapunov_against_the_frequency_domain_integral(loop):
    """var y = int_0^inf S |G(j w)|^2 dw (one-sided density per rad/s), by quadrature on a fine log grid:
    independent of the intensity convention W = pi S that the Lyapunov solve uses."""
    _, Y = continuous_covariance(loop, INTENSITY)
    w = np.logspace(-9, 2, 400001)
    H = np.asarray(loop(1j * w))  # (outputs, inputs, frequencies)
    for i in range(3):
        integrand = S_ATT * np.abs(H[i, 0]) ** 2 + S_T * np.abs(H[i, 1]) ** 2
        var = np.trapezoid(integrand, w)
        # the grid resolves the lightest damped peak (flexible, zeta ~ 4e-3: 1e-4 relative spacing is 40
        # points per half-power width) and the tails beyond the grid are below 1e-6 of the integral
        assert var == pytest.approx(Y[i, i], rel=2e-3)


def test_lyapunov_against_a_long_seeded_simulation(loop):
    """The exactly sampled process (Van Loan), N steps from the stationary distribution: the sample mean square of
    each output estimates its variance sigma^2 with relative standard error sqrt(2 / N_eff), N_eff = N / (1 + 2 sum
    rho_k^2) (rho_k the output's autocorrelation at lag k, from the model: C Phi^k P C^T / sigma^2).  The bound is
    four standard errors (a Gaussian estimate; with the fixed seed the test is deterministic)."""
    P, Y = continuous_covariance(loop, INTENSITY)
    dt, N = 200.0, 60000
    Phi, Q = sampled_noise(loop.A, loop.B, INTENSITY, dt)
    # the sampled process has the continuous covariance as its own stationary covariance
    assert np.allclose(Phi @ P @ Phi.T + Q, P, rtol=0, atol=1e-9 * np.abs(P).max())
    rng = np.random.default_rng(20261217)
    L = np.linalg.cholesky(Q + 1e-30 * np.eye(len(Q)))
    x = np.linalg.cholesky(P + 1e-30 * np.eye(len(P))) @ rng.standard_normal(len(P))
    noise = rng.standard_normal((N, len(Q))) @ L.T
    C = np.asarray(loop.C)
    y = np.empty((N, C.shape[0]))
    for k in range(N):
        y[k] = C @ x
        x = Phi @ x + noise[k]
    for i in range(C.shape[0]):
        sigma2 = Y[i, i]
        lag, rho2, c = P @ C[i], 0.0, C[i]
        for _ in range(5000):
            lag = Phi @ lag
            r = (c @ lag) / sigma2
            rho2 += r * r
        n_eff = N / (1 + 2 * rho2)
        assert n_eff > 500
        estimate = np.mean(y[:, i] ** 2)
        assert abs(estimate / sigma2 - 1) < 4 * math.sqrt(2 / n_eff), (i, estimate / sigma2, n_eff)


def test_discrete_path_on_a_sampled_continuous_loop(loop):
    """discrete_covariance on a python-control system with dt > 0: (1) the exact sampling (c2d's Phi, the Van Loan
    noise as a white input of unit covariance) gives the continuous covariance to round-off; (2) control.c2d with a
    zero-order hold of the white noise (a held sample of covariance W / T) converges to it as T -> 0."""
    _, Y = continuous_covariance(loop, INTENSITY)
    dt = 60.0
    sysd = control.c2d(loop, dt, method="zoh")
    Phi, Q = sampled_noise(loop.A, loop.B, INTENSITY, dt)
    # the same transition matrix to round-off (the doubling squares Phi six times: a few ulps times 2^6)
    assert np.allclose(sysd.A, Phi, rtol=0, atol=1e-11 * np.abs(Phi).max())
    lam, V = np.linalg.eigh(Q)
    F = V * np.sqrt(np.clip(lam, 0, None))
    exact = control.ss(sysd.A, F, sysd.C, np.zeros((sysd.noutputs, F.shape[1])), dt)
    _, Yd = discrete_covariance(exact, np.eye(F.shape[1]))
    # to the round-off of Q (1e-16 of P relative to its largest entries) times the discrete Lyapunov's
    # condition, 1 / (1 - |lambda_d|^2) ~ 1 / (2 zeta omega dt) ~ 1e4 for the slow librations: 2.4e-7 seen
    assert np.allclose(np.diag(Yd), np.diag(Y), rtol=1e-6, atol=0)
    errors = []
    for T in (20.0, 10.0, 5.0):
        zoh = control.c2d(loop, T, method="zoh")
        _, Yz = discrete_covariance(zoh, INTENSITY / T)
        errors.append(abs(Yz[0, 0] / Y[0, 0] - 1))
    assert errors[2] < errors[1] < errors[0] < 0.2
    # halving T divides the error by about four here (the hold's first-order errors cancel in the stationary
    # variance); at least by two, the first order of the held sample
    assert errors[0] / errors[1] > 1.8 and errors[1] / errors[2] > 1.8
    with pytest.raises(ParameterError, match="discrete-time"):
        discrete_covariance(loop, INTENSITY)


@pytest.fixture(scope="module")
def budget(model2):
    noise = NoiseSpec(attitude=Random(rms=1e-4, bandwidth=HZ * 1.0), rate=Random(rms=1e-6, bandwidth=HZ * 5.0),
                      torque=Random(psd=1e-12), constant=1e-5, orbital=5e-6, twice_orbital=2e-6)
    return pointing_budget(model2, G, W, noise=noise, wheel_speed_limit=50.0)


def test_budget_shares_add_up(budget):
    for name, out in budget.outputs.items():
        assert sum(out.contributions.values()) == pytest.approx(out.total**2, rel=1e-12), name
        random = sum(v for s, v in out.contributions.items() if s in ("attitude", "rate", "torque"))
        if random > 1e-30:
            assert sum(out.modes.values()) == pytest.approx(random, rel=1e-6), name
    theta = budget["theta"]
    assert theta.largest()[0][1] <= 1.0
    assert "pointing error (theta)" in budget.report()


def test_budget_deterministic_parts(model2, budget):
    """The constant torque's mean is the static gain (the linear response's final value), a sinusoid's mean
    square is |G(j w)|^2 a^2 / 2."""
    from reactionboom.response import linear_response

    step = linear_response(model2, G, W, kind="disturbance", amplitude=1e-5, duration=2e6, points=2001)
    assert budget["theta"].mean == pytest.approx(step.final("theta"), rel=1e-3)
    sys = closed_loop(model2, G, W, inputs=["T_D"], outputs=["theta"])
    g = abs(np.asarray(sys(1j * model2.config.orbit.rate)).ravel()[0])
    assert budget["theta"].contributions["orbital"] == pytest.approx(g**2 * 5e-6**2 / 2, rel=1e-9)
    assert budget.capacity == pytest.approx(model2.config.wheel.inertia * 50.0)


def test_white_sensor_noise_straight_to_the_torque_is_infinite(model2):
    b = pointing_budget(model2, G, W, noise=NoiseSpec(attitude=Random(psd=1e-10)))
    assert math.isinf(b["T_B"].rms) and math.isfinite(b["theta"].rms)
    assert "inf: white sensor noise" in b.report()
    assert b.as_dict()["outputs"]["T_B"]["rms"] is None


def test_noise_spec_is_checked():
    with pytest.raises(ParameterError, match="psd, or an rms"):
        Random(rms=1.0)
    with pytest.raises(ParameterError, match="positive"):
        Random(psd=0.0)
    with pytest.raises(ParameterError, match="Random"):
        NoiseSpec(attitude=1e-3)
