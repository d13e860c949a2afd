"""Closed-loop poles of a rank-one gain family by the secular equation (reactionboom.secular), behind
reactionboom.locus.pole_grid.

References
----------
* 30-digit eigenvalues (mpmath) of the same double matrices: an independent reference.
* The first-order perturbation bound of a simple eigenvalue, ``|d lambda_i| <= kappa_i ||dA||_2``,
  ``kappa_i = ||x_i|| ||y_i|| / |y_i^H x_i|`` (right and left eigenvectors; Wilkinson, *The Algebraic
  Eigenvalue Problem*, 1965, sec. 2.8; Golub and Van Loan, *Matrix Computations*, 4th ed., sec. 7.2.2).
  The secular roots are the eigenvalues of the closed-loop matrix built from one backward-stable
  decomposition of the (balanced) open loop, ``||dA|| <= c n eps ||A_0||`` with a modest ``c`` (real
  Schur form, one Sylvester solve and one eigendecomposition of the flexible block; 10 taken here),
  plus the Newton tolerance :data:`reactionboom.secular.CERTIFY_RTOL` on each root.
"""

from __future__ import annotations

import dataclasses
import logging

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import linear_sum_assignment

import reactionboom as rb
from reactionboom import locus, secular
from reactionboom.loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP, GimbalLoop, closed_loop, rigid_body_gimbal_gains
from reactionboom.params import Orbit
from reactionboom.spectrum import structured_eigvals

EPS = np.finfo(float).eps
NOMINAL = rb.nominal()
FREE_SPACE = dataclasses.replace(NOMINAL, orbit=Orbit(0.0))
OPEN = GimbalLoop(K_B=0.0, D_B=0.0)


def family_of(model, gimbal=OPEN, wheel=None):
    A0 = closed_loop(model, gimbal, wheel).A
    dx = closed_loop(model, dataclasses.replace(gimbal, K_B=1.0), wheel).A - A0
    dy = closed_loop(model, dataclasses.replace(gimbal, D_B=1.0), wheel).A - A0
    return secular.RankOneFamily.of(A0, dx, dy)


def structural_family_of(model, gimbal=OPEN, wheel=None):
    """The family as :func:`reactionboom.locus.pole_grid` builds it: with the momentum rows conserved by
    all four corner matrices, removed exactly."""
    A = [closed_loop(model, dataclasses.replace(gimbal, K_B=k, D_B=d), wheel).A for k, d in ((0, 0), (1, 0), (0, 1),
                                                                                             (1, 1))]
    return secular.RankOneFamily.of(A[0], A[1] - A[0], A[2] - A[0], conserved=locus._conserved_rows(model, A))


def matched(a, b):
    """``a`` reordered to match ``b`` one to one (minimum total distance)."""
    return np.asarray(a)[_assignment(a, b)]


def reference_eigenvalues(A, dps=30):
    mpmath = pytest.importorskip("mpmath")
    with mpmath.workdps(dps):
        E = mpmath.eig(mpmath.matrix(A.tolist()), left=False, right=False)
    return np.array([complex(e) for e in E])


def perturbation_bound(family, A):
    """``10 n eps ||A_0|| kappa_i + 4 CERTIFY_RTOL |lambda_i|`` per eigenvalue of ``A`` (module docstring),
    in the open loop's balanced coordinates."""
    _, (scale, _) = scipy.linalg.matrix_balance(family.A0, permute=False, separate=True)
    Ab = A / scale[:, None] * scale[None, :]
    w, vl, vr = scipy.linalg.eig(Ab, left=True, right=True)
    kappa = np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0) / np.abs(np.sum(vl.conj() * vr, axis=0))
    n = len(A)
    return w, 10 * n * EPS * family.norm * kappa + 4 * secular.CERTIFY_RTOL * np.abs(w)


@pytest.mark.slow
@pytest.mark.parametrize("modes", [16])
@pytest.mark.parametrize("config", [NOMINAL, FREE_SPACE], ids=["orbit", "free"])
@pytest.mark.parametrize("conserved", [False, True], ids=["counted", "structural"])
@pytest.mark.parametrize("basis", ["cantilever-tip", rb.DEFAULT_BASIS])
def test_grid_poles_against_30_digit_eigenvalues(config, modes, conserved, basis):
    """Every pole with ``|s| >= 1e-9`` within the perturbation bound of the 30-digit eigenvalues: the
    default basis and the cantilever-tip one (the default until 2026-12-18), orbit on and off, the
    structural zeros found at the grid's middle (no conserved rows given) or removed exactly (pole_grid's
    momentum rows).  In the cantilever-tip basis, where dense ``eig`` scatters the slow poles (issue 12),
    the grid is also more accurate than ``eig`` there.  In the default basis ``eig`` keeps them within
    a few 1e-11 too (orbit off: 6e-11 against the grid's 1.6e-10 relative, both within the bound), so
    only the bound is asserted.  The same check at 64 modes (structural zeros removed, orbit on and off)
    runs in ``benchmarks/bench_secular_accuracy.py``: mpmath takes about 150 s a matrix there, too long
    for the suite."""
    model = rb.BoomModel(config, n_modes=modes, basis=basis)
    K, D = rigid_body_gimbal_gains(model)
    family = structural_family_of(model) if conserved else family_of(model)
    x, y = np.array([0.98, 0.99, 1.0]) * K, np.array([0.98, 0.99, 1.0]) * D
    grid = secular.grid_poles(family, x, y)
    assert grid.fallbacks == 0  # (2, 2) is tracked, not the dense fallback
    A = family.matrix(x[2], y[2])
    exact = reference_eigenvalues(A)
    w, bound = perturbation_bound(family, A)
    bound = bound[_assignment(w, exact)]
    err = np.abs(matched(grid.poles[2, 2], exact) - exact)
    keep = np.abs(exact) >= 1e-9
    assert np.all(err[keep] <= bound[keep]), exact[keep][err[keep] > bound[keep]]
    if basis == "cantilever-tip":
        dense = np.abs(matched(np.linalg.eigvals(A), exact) - exact)
        slow = keep & (np.abs(exact) < 1e-2)  # the rigid, libration and wheel poles: where eig loses digits
        assert np.max(err[slow] / np.abs(exact[slow])) < np.max(dense[slow] / np.abs(exact[slow]))


def _assignment(a, b):
    """``idx`` with ``a[idx]`` matched to ``b`` one to one."""
    rows, cols = linear_sum_assignment(np.abs(np.asarray(a)[:, None] - np.asarray(b)[None, :]))
    idx = np.empty(len(b), int)
    idx[cols] = rows
    return idx


def test_pole_grid_takes_the_secular_path_and_matches_dense_eigenvalues(monkeypatch):
    """``pole_grid`` over ``(K_B, D_B)`` with every loop closed (delay, roll-offs, wheel loop): the
    secular path, and at every grid point the dense eigenvalues' poles within the sum of both methods'
    bounds: each is within the perturbation bound ``10 n eps ||A|| kappa_i + 4 CERTIFY_RTOL |lambda_i|``
    of the exact eigenvalue of its matrix (perturbation_bound, in the open loop's balanced coordinates),
    and the grid's matrix (an affine family of corner matrices) and the dense one (the loop closed at
    that point) differ by the rounding of their assembly, which the same bound covers.  Measured up to
    1.3e-9 of a slow pole (floored at 1e-3 1/s) on another machine's rounding (tests/perturbed_rounding.py),
    where a fixed 1e-9 had been asserted."""
    model = rb.BoomModel(NOMINAL, n_modes=4)
    kb, db = np.linspace(0, 1e-2, 6), np.linspace(0, 8.0, 7)
    calls = []
    monkeypatch.setattr(locus, "grid_poles", lambda *a: calls.append(a) or secular.grid_poles(*a))
    grid = locus.pole_grid(model, "K_B", kb, "D_B", db, gimbal=DEFAULT_GIMBAL_LOOP, wheel=DEFAULT_WHEEL_LOOP)
    assert len(calls) == 1
    family = family_of(model, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP)
    for i, k in enumerate(kb):
        for j, d in enumerate(db):
            g = dataclasses.replace(DEFAULT_GIMBAL_LOOP, K_B=k, D_B=d)
            A = closed_loop(model, g, DEFAULT_WHEEL_LOOP).A
            w, bound = perturbation_bound(family, A)
            dense = np.linalg.eigvals(A)
            bound = bound[_assignment(w, dense)]
            assert np.all(np.abs(matched(grid[i, j], dense) - dense) <= 2 * bound)


def test_the_fallback_is_taken_counted_and_logged(monkeypatch, caplog):
    """With no Newton step allowed nothing can be certified: every point falls back to dense eigenvalues
    (counted, and logged at INFO), and the result is those eigenvalues: the fallback routine's, on the same
    matrix (the same call, so equal to the bit; spectrum.structured_eigvals, not refined)."""
    model = rb.BoomModel(NOMINAL, n_modes=4)
    family = family_of(model)
    x, y = np.array([1e-3, 2e-3, 3e-3]), np.array([1.0, 2.0])
    monkeypatch.setattr(secular, "MAX_STEPS", 0)
    with caplog.at_level(logging.INFO, logger="reactionboom.secular"):
        grid = secular.grid_poles(family, x, y)
    assert (grid.fallbacks, grid.points) == (6, 6)
    assert "6 of 6 grid points fell back" in caplog.text
    for i, j in [(0, 0), (2, 1)]:
        dense = structured_eigvals(family.matrix(x[i], y[j]), refine=False)
        np.testing.assert_array_equal(np.sort_complex(grid.poles[i, j]), np.sort_complex(dense))


def test_tracking_certifies_almost_every_point_of_a_fine_grid():
    """A 30 x 30 grid from zero gain (the double root of the free gimbal at the origin splits there): every
    point's poles certified or recomputed, the fallbacks a small minority (they are near ``K_B = 0`` and on
    the line where two real poles meet), and each point's poles those of dense eig to 1e-6 relative
    (floored at 1e-3 1/s; dense eig's own error at the slow poles of 16 modes is up to 1e-5 of 1e-4 1/s)."""
    model = rb.BoomModel(NOMINAL, n_modes=16)
    K, D = rigid_body_gimbal_gains(model)
    family = family_of(model)
    x, y = np.linspace(0, 10 * K, 30), np.linspace(0, 10 * D, 30)
    grid = secular.grid_poles(family, x, y)
    assert grid.fallbacks < 0.1 * grid.points
    for i, j in [(0, 0), (1, 5), (17, 3), (29, 29)]:
        dense = structured_eigvals(family.matrix(x[i], y[j]), refine=False)
        assert np.max(np.abs(matched(grid.poles[i, j], dense) - dense) / np.maximum(np.abs(dense), 1e-3)) < 1e-6


def test_families_that_are_not_rank_one_are_refused():
    """The wheel loop's ``K_W, D_W`` enter bilinearly and ``K_B, K_W`` through two inputs: no rank-one
    family (``pole_grid`` then takes the batched dense eigenvalues, tests/test_locus.py)."""
    A0 = np.diag([-1.0, -2.0, -3.0])
    e, ones = np.eye(3), np.ones((1, 3))
    assert secular.RankOneFamily.of(A0, e[:, :1] @ ones, e[:, 1:2] @ ones) is None
    fam = secular.RankOneFamily.of(A0, ones.T @ e[:1], ones.T @ e[1:2])
    assert fam is not None
    grid = secular.grid_poles(fam, np.array([0.0, 0.5, 1.0]), np.array([0.0, 2.0]))
    dense = np.linalg.eigvals(fam.matrix(1.0, 2.0))
    np.testing.assert_allclose(np.sort_complex(grid.poles[2, 1]), np.sort_complex(dense), rtol=1e-12)


@pytest.mark.parametrize("config", [NOMINAL, FREE_SPACE], ids=["orbit", "free"])
def test_the_fallbacks_of_the_default_grid_are_those_claimed(config, monkeypatch, caplog):
    """The 100 x 100 grid of docs/performance.md (0 to 10 times the rigid-body design, wheel free) as
    pole_grid builds it: with the orbit on no point falls back; with it off only the open loop itself,
    ``(0, 0)``, where the free gimbal's double root at the origin is a Jordan block that no structure
    removes (the reduced matrix keeps one zero there beside the deflated ``theta`` column).  Before the
    structural zeros were removed: 33 and 603 fallbacks."""
    model = rb.BoomModel(config)
    K, D = rigid_body_gimbal_gains(model)
    family = structural_family_of(model)
    x, y = np.linspace(0, 10 * K, 100), np.linspace(0, 10 * D, 100)
    where = []
    dense = secular._dense_poles
    monkeypatch.setattr(secular, "_dense_poles", lambda f, a, b: where.append((a, b)) or dense(f, a, b))
    with caplog.at_level(logging.INFO, logger="reactionboom.secular"):
        grid = secular.grid_poles(family, x, y)
    expected = [] if config is NOMINAL else [(0.0, 0.0)]
    assert where == expected and grid.fallbacks == len(expected)
    assert ("1 of 10000 grid points fell back" in caplog.text) == bool(expected)
    assert family.deflated == (1 if config is NOMINAL else 3)  # omega_w; with the orbit off also beta, momentum
    assert np.all(grid.poles[..., -family.deflated :] == 0)


def jordan_family():
    """A family whose characteristic polynomial keeps a double root at ``-1`` for every gain: a Jordan block
    the input does not reach (``b``, ``u``, ``v`` zero on it).  Newton's method converges to a double root
    only linearly and two approximations of it cannot be separated, so no point can be certified."""
    A0 = np.zeros((5, 5))
    A0[:2, :2] = [[-1.0, 1.0], [0.0, -1.0]]
    A0[2:, 2:] = np.diag([-10.0, -20.0, -30.0])
    b, u, v = np.array([0, 0, 1.0, 1.0, 1.0]), np.array([0, 0, 1.0, 0, 0]), np.array([0, 0, 0, 1.0, 0])
    return secular.RankOneFamily.decompose(A0, b, u, v)


def test_a_family_that_cannot_be_certified_falls_back_everywhere_and_says_so(caplog):
    """The grid and the locus on :func:`jordan_family`: every point is computed by the dense fallback,
    counted and logged; the result is the fallback's (its double root within ``sqrt(eps)`` of ``-1``)."""
    family = jordan_family()
    x, y = np.array([0.0, 1.0, 2.0]), np.array([0.5, 1.5])
    with caplog.at_level(logging.INFO, logger="reactionboom.secular"):
        grid = secular.grid_poles(family, x, y)
        solver = secular.LocusPoles(family)
        values = [solver(p) for p in (0.5, 1.0, 2.0, 1.0)]  # the last one asked again: computed once
        solver.log("test values")
    assert (grid.fallbacks, grid.points) == (6, 6)
    assert "6 of 6 grid points fell back" in caplog.text
    assert (solver.fallbacks, solver.values) == (3, 3)
    assert "3 of 3 test values fell back" in caplog.text
    for poles, (p, q) in ((grid.poles[1, 1], (1.0, 1.5)), (values[1], (1.0, 0.0))):
        dense = structured_eigvals(family.matrix(p, q), refine=False)
        np.testing.assert_array_equal(np.sort_complex(poles), np.sort_complex(dense))
        assert np.sum(np.abs(poles + 1.0) < 1e-6) == 2  # the double root (dense: within ~sqrt(eps))


def test_the_structural_reduction_keeps_the_family_and_its_spectrum():
    """The reduced family (the zero columns dropped, the momentum eliminated) is the full one on the
    invariant subspace: its eigenvalues at any gains are the full matrix's less the structural zeros, to the
    perturbation bound of the reduction's entrywise rounding (16 n eps ||A|| kappa_i, floored at 1e-12 of
    the spectral radius for the poles next to the origin)."""
    model = rb.BoomModel(FREE_SPACE, n_modes=4)
    family = structural_family_of(model)
    assert family.deflated == 3
    k, d = 3e-3, 2.0
    A = family.matrix(k, d)
    reduced = np.linalg.eigvals(family.reduced_matrices([k], [d])[0])
    full, vl, vr = scipy.linalg.eig(A, left=True, right=True)
    kappa = np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0) / np.abs(np.sum(vl.conj() * vr, axis=0))
    keep = np.argsort(np.abs(full))[family.deflated :]  # the three nearest the origin are the zeros
    full, kappa = full[keep], kappa[keep]
    err = np.abs(matched(reduced, full) - full)
    bound = 16 * len(A) * EPS * np.linalg.norm(A, 1) * kappa + 1e-12 * family.radius
    assert np.all(err <= bound), (err / bound).max()
