"""Exact slow poles (docs/numerical-methods.md, 'Poles next to the conserved momentum'; docs/verification.md,
'Slow poles'): the poles the package reports against 40-digit eigenvalues of the same double matrices.

The reference (:func:`reference_eigenvalue`) is independent of :mod:`reactionboom.spectrum`: it starts
from ``numpy.linalg.eigvals`` of the full matrix, and runs Newton's method on the eigenpair with the
residual in 45-digit mpmath arithmetic until the correction is below 1e-40 relative; it is certified by
its residual times the eigenvalue's condition number (first-order bound, asserted below 1e-20).
"""

from __future__ import annotations

import dataclasses

import mpmath as mp
import numpy as np
import pytest
import scipy.linalg

import reactionboom as rb
from reactionboom.errors import ParameterError
from reactionboom.locus import closed_loop_poles
from reactionboom.loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP, GimbalLoop, closed_loop, state_matrix_poles
from reactionboom.params import Orbit
from reactionboom.poles import STABILITY_TOLERANCE
from reactionboom.spectrum import momentum_rows, refine_eigenvalues, spectrum

#: The requirement (issue 12): every pole with |s| >= 1e-9 1/s within 1e-8 relative of the 40-digit
#: eigenvalue.  The refined poles are bounded by their Newton fixed point, ~kappa 2^-90 |A| |x| / |s|
#: (measured at 1e-12 or better up to 60 modes); the unrefined ones by 3e-2 eps ||A||_1 / |s| <=
#: 3e-2 REFINE_BOUND = 1e-9 (the measured constant; docs/verification.md).  1e-8 is the requirement itself.
RTOL = 1e-8
#: Poles below this size are exempt from the relative comparison (the requirement's own floor, 1/s).
FLOOR = 1e-9
#: The slow poles compared digit by digit with the reference: |s| below this (1/s).
SLOW = 0.02

GIMBAL_100 = GimbalLoop(K_B=4e-3, D_B=100.0)


def model_of(n_modes, orbit=True):
    config = rb.nominal() if orbit else dataclasses.replace(rb.nominal(), orbit=Orbit(0.0))
    return rb.BoomModel(config, n_modes=n_modes)


def reference_eigenvalue(A, s0, *, dps=40, steps=60):
    """The eigenvalue of the double matrix ``A`` next to ``s0`` to ``dps`` digits, and its certified
    error bound (``kappa ||r|| / (||A|| ||x||)`` relative, kappa from the double left and right vectors)."""
    n = A.shape[0]
    real = s0.imag == 0.0
    s0 = s0.real if real else complex(s0)
    shifted = A - s0 * np.eye(n)
    x = scipy.linalg.lu_solve(scipy.linalg.lu_factor(shifted), np.ones(n))
    k = int(np.argmax(np.abs(x)))
    x = x / x[k]
    J = np.zeros((n + 1, n + 1), dtype=float if real else complex)
    J[:n, :n], J[:n, n], J[n, k] = shifted, -x, 1.0
    lu = scipy.linalg.lu_factor(J)
    conv = (lambda v: mp.mpf(float(v))) if real else (lambda v: mp.mpc(complex(v)))
    with mp.workdps(dps + 5):
        rows = [[mp.mpf(float(a)) for a in r] for r in A]
        xm, sm = [conv(v) for v in x], conv(s0)
        for _ in range(steps):
            r = [mp.fdot(row, xm) - sm * xi for row, xi in zip(rows, xm, strict=True)]
            rd = np.array([complex(v) for v in r])
            dz = scipy.linalg.lu_solve(lu, -np.r_[rd.real if real else rd, 0.0])
            xm = [a + conv(b) for a, b in zip(xm, dz[:n], strict=True)]
            sm = sm + conv(dz[n])
            if abs(dz[n]) <= 10.0 ** (-dps) * abs(complex(sm)):
                break
        r = [mp.fdot(row, xm) - sm * xi for row, xi in zip(rows, xm, strict=True)]
        residual = float(mp.sqrt(mp.fsum(abs(v) ** 2 for v in r)))
        xd = np.array([complex(v) for v in xm])
    # condition number kappa = ||y|| ||x|| / |y^H x| with the left vector by one inverse iteration
    y = scipy.linalg.lu_solve(scipy.linalg.lu_factor(shifted.conj().T), np.ones(n))
    kappa = np.linalg.norm(y) * np.linalg.norm(xd) / abs(np.vdot(y, xd))
    bound = kappa * residual / np.linalg.norm(xd) / abs(complex(sm))
    return complex(sm), float(bound)


#: The gimbal loop's slow real pole with the orbit off (1/s): the finite-element referee's, 6 digits.
PHYSICAL_SLOW_POLE = -3.31254e-5


def physical_tolerance(A, s) -> float:
    """How far the slow pole of the double matrix ``A`` (near ``s``) may be from :data:`PHYSICAL_SLOW_POLE`:
    its quoted 6 digits (1.5e-6 relative) and what the matrix's own rounding leaves of it: 4 eps of every
    entry (its assembly's few roundings) move the pole by up to ``4 eps |y|^T |A| |x| / |y^H x|`` (first
    order, entrywise; 1.3e-5 relative at 30 modes, 2.7e-5 at 40: a 2-ulp change of ``A`` moved it 2.4e-6
    at 40 modes and 3.3e-6 at 30)."""
    w, left, right = scipy.linalg.eig(A, left=True, right=True)
    k = int(np.argmin(np.abs(w - s)))
    y, x = left[:, k], right[:, k]
    entrywise = (np.abs(y) @ np.abs(A) @ np.abs(x)) / abs(np.vdot(y, x)) / abs(PHYSICAL_SLOW_POLE)
    return (1.5e-6 + 4 * np.finfo(float).eps * entrywise) * abs(PHYSICAL_SLOW_POLE)


def nearest(values, s):
    values = np.asarray(values)
    return values[np.argmin(np.abs(values - s))]


@pytest.fixture(scope="module", params=[(30, False), (40, False), (30, True)], ids=["30-off", "40-off", "30-on"])
def case(request):
    n_modes, orbit = request.param
    model = model_of(n_modes, orbit)
    sys = closed_loop(model, GIMBAL_100)
    A = sys.A
    return model, A, sys.state_labels, state_matrix_poles(model, A)


def test_slow_poles_match_40_digit_eigenvalues(case):
    _, A, _, values = case
    plain = np.linalg.eigvals(A)  # the reference's independent start
    # eig's images of the exact zeros (conserved momentum, cyclic states) are not poles: its absolute error
    # is ~ eps ||A||_1 (1.8e-6 1/s at 40 modes, 3e-7 at 30), so one can land above FLOOR * 1e3 (2.5e-6
    # 1/s at 40 modes under a 1-ulp change of A) where Newton from it does not converge; the package's
    # exact zeros (structural: test_the_origin_is_exact_and_labelled) say how many of eig's smallest are
    images_of_zeros = np.argsort(np.abs(plain))[: int(np.sum(values == 0.0))]
    plain = np.delete(plain, images_of_zeros)
    slow = [s for s in plain if FLOOR * 1e3 <= abs(s) < SLOW and s.imag >= 0.0]
    assert len(slow) >= 2  # the slow real pole and the first flexible pair (with the orbit: a libration too)
    for s0 in slow:
        ref, bound = reference_eigenvalue(A, s0)
        assert bound < 1e-20
        got = nearest(values, ref)
        assert abs(got - ref) <= RTOL * abs(ref), (s0, got, ref)


def test_the_slow_real_pole_of_the_gimbal_loop(case):
    # exact -3.31254e-5 1/s (issue 12; the FE referee's pole): eigvals had it 1.6 % off at 30 modes
    model, A, _, values = case
    if model.config.orbit.rate != 0.0:
        pytest.skip("with the orbit the slow pole is a libration mix")
    real = values[(values.imag == 0.0) & (np.abs(values) > FLOOR)]
    slow = real[np.argmin(np.abs(real))]
    ref, _ = reference_eigenvalue(A, nearest(np.linalg.eigvals(A), -3.3e-5))
    assert abs(slow - ref) <= RTOL * abs(ref)
    assert abs(slow - PHYSICAL_SLOW_POLE) <= physical_tolerance(A, ref)


def test_every_pole_within_the_bound(case):
    # the cheaper check of the rest: every pole with |s| >= FLOOR against Newton from eigvals with 40-digit
    # residuals, a few steps each (the well-conditioned fast poles converge in two or three)
    model, A, _, values = case
    if model.n_modes > 30:
        pytest.skip("30 modes suffice for the fast poles (their bound shrinks with |s|); keeps the file fast")
    plain = np.linalg.eigvals(A)
    away = values[np.abs(values) >= FLOOR]
    assert len(away) == len(values) - int(np.sum(values == 0.0))
    for s in away[away.imag >= 0.0]:
        if abs(s) < SLOW:
            continue  # compared above
        ref, bound = reference_eigenvalue(A, nearest(plain, s), dps=20, steps=8)
        assert bound < 1e-15
        assert abs(s - ref) <= RTOL * abs(ref), (s, ref)


def test_the_origin_is_exact_and_labelled(case):
    model, A, names, _ = case
    rows, labels = momentum_rows(model.dynamics, A)
    sp = spectrum(A, conserved=rows, conserved_names=labels, state_names=names)
    assert np.all(sp.values[: sp.n_zero] == 0.0)
    assert np.all(sp.values[sp.n_zero :] != 0.0)
    if model.config.orbit.rate == 0.0:
        # the boom angle is cyclic, the wheel free; the total momentum less the wheel's is conserved
        assert sp.zero_labels == ("reaction_boom_beta", "reaction_boom_omega_w", "wheel momentum")
        # the third zero is a Jordan partner: the double matrix's exact eigenvalue there is below the floor
        B = np.delete(np.delete(A, [1, model.dynamics.n_states - 1], 0), [1, model.dynamics.n_states - 1], 1)
        ref, _ = reference_eigenvalue(B, nearest(np.linalg.eigvals(B), 0.0))
        assert abs(ref) < FLOOR
    else:
        assert sp.zero_labels == ("reaction_boom_omega_w",)  # the free wheel alone


def test_closed_loop_poles_report_the_origin_exactly():
    model = model_of(30, orbit=False)
    poles = closed_loop_poles(model, GIMBAL_100)
    at_origin = [p for p in poles if p.value == 0.0]
    assert sorted(p.label for p in at_origin) == ["rigid", "rigid", "wheel"]
    assert all(p.value.real <= STABILITY_TOLERANCE * abs(p.value) for p in poles)  # eigvals: +7e-7 here
    slow = min((p for p in poles if p.value != 0.0), key=lambda p: abs(p.value))
    A = closed_loop(model, GIMBAL_100).A
    assert slow.label == "rigid" and abs(slow.value - PHYSICAL_SLOW_POLE) <= physical_tolerance(A, slow.value)


@pytest.mark.parametrize("n_modes", [16, 60])
@pytest.mark.parametrize("orbit", [False, True], ids=["orbit-off", "orbit-on"])
@pytest.mark.parametrize("loops", ["gimbal-100", "default"])
def test_no_spurious_right_half_plane_pole(n_modes, orbit, loops):
    # every closed-loop pole of these designs is stable (or an exact zero): a real part above
    # STABILITY_TOLERANCE |s| would be spurious; the refined poles are within 1e-12 relative (measured,
    # docs/verification.md), the least damped here has damping 5e-3, far from the tolerance.  With the
    # orbit on, the gimbal loop alone leaves a libration genuinely unstable (+2.38e-6 1/s, eigvals too):
    # the wheel loop closes there.
    model = model_of(n_modes, orbit)
    gimbal, wheel = (GIMBAL_100, None) if loops == "gimbal-100" else (DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP)
    if orbit and loops == "gimbal-100":
        wheel = DEFAULT_WHEEL_LOOP
    values = state_matrix_poles(model, closed_loop(model, gimbal, wheel).A)
    bad = values[values.real > STABILITY_TOLERANCE * np.abs(values)]
    assert not len(bad), bad


def test_refinement_reaches_the_40_digit_eigenvalue_from_a_poor_start():
    model = model_of(30, orbit=False)
    A = closed_loop(model, GIMBAL_100).A
    s0 = nearest(np.linalg.eigvals(A), -3.3e-5)  # 2 % off
    ref, _ = reference_eigenvalue(A, s0)
    got, err = refine_eigenvalues(A, [s0])
    assert abs(got[0] - ref) <= RTOL * abs(ref)
    assert err[0] <= RTOL  # the estimate: the last Newton correction


def test_spectrum_refuses_a_quantity_that_is_not_conserved():
    A = np.array([[0.0, 1.0], [-1.0, -0.5]])
    with pytest.raises(ParameterError, match="not conserved"):
        spectrum(A, conserved=[[1.0, 0.0]])


def test_momentum_rows_follow_the_physics():
    model = model_of(8, orbit=False)
    assert momentum_rows(model.dynamics, closed_loop(model, GIMBAL_100).A)[1] == ["momentum", "wheel momentum"]
    # a wheel torque leaves the wheel's momentum out, the orbit both
    assert momentum_rows(model.dynamics, closed_loop(model, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP).A)[1] == [
        "momentum"]
    orbiting = model_of(8)
    assert momentum_rows(orbiting.dynamics, closed_loop(orbiting, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP).A)[1] == []
