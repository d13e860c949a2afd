"""Boom mode library against textbook values, asymptotics and a high-precision (mpmath) evaluation.

References
----------
* Blevins, *Formulas for Natural Frequency and Mode Shape* (1979), table 8-1: uniform beam
  frequency parameters (clamped-free 1.875104, 4.694091, 7.854757; pinned-free 3.926602, 7.068583,
  10.210176) and their asymptotic forms (clamped-free (2i - 1) pi / 2, pinned-free (4i + 1) pi / 4).
* Laura, Pombo and Susemihl, J. Sound Vib. 37 (1974) 161: cantilever with tip mass, mu = 1:
  lambda^2 = 1.557298, 16.25009, 50.89584.
"""

import itertools
import math

import mpmath as mp
import numpy as np
import pytest

from reactionboom import beam
from reactionboom.errors import ParameterError

TEXTBOOK = {
    "clamped-free": [1.875104, 4.694091, 7.854757],
    "pinned-free": [3.926602, 7.068583, 10.210176],
}


@pytest.mark.parametrize("bc", beam.BOUNDARY_CONDITIONS)
def test_uniform_frequency_parameters_match_textbook(bc):
    lam = beam.frequency_parameters(bc, 3)
    # the table is printed to 7 significant figures: half a unit in the last place
    np.testing.assert_allclose(lam, TEXTBOOK[bc], rtol=0, atol=5e-7)


def test_uniform_frequency_parameters_match_textbook_to_1e8():
    # the same values to more digits (Blevins gives 1.87510407, 4.69409113, 7.85475744;
    # 3.92660231, 7.06858275, 10.21017612)
    np.testing.assert_allclose(
        beam.frequency_parameters("clamped-free", 3), [1.87510407, 4.69409113, 7.85475744], atol=1e-8
    )
    np.testing.assert_allclose(
        beam.frequency_parameters("pinned-free", 3), [3.92660231, 7.06858275, 10.21017612], atol=1e-8
    )


def test_asymptotic_forms_at_mode_100():
    # the exact roots differ from the asymptotic forms by O(exp(-lambda)) ~ 1e-136 at i = 100
    # (and by less than 1e-16 relative from i = 20 on, where exp(-lambda) < 1e-27)
    i = np.arange(20, 101)
    np.testing.assert_allclose(
        beam.frequency_parameters("clamped-free", 100)[19:], (2 * i - 1) * np.pi / 2, rtol=1e-14
    )
    np.testing.assert_allclose(
        beam.frequency_parameters("pinned-free", 100)[19:], (4 * i + 1) * np.pi / 4, rtol=1e-14
    )


def test_tip_mass_cantilever_matches_published_table():
    lam2 = beam.frequency_parameters("clamped-free", 3, mass_ratio=1.0) ** 2
    # printed to 7 significant figures: within half a unit of the last place
    assert np.all(np.abs(lam2 - [1.557298, 16.25009, 50.89584]) <= [5e-7, 5e-6, 5e-6])


def test_heavy_tip_limits():
    # mu -> infinity: the tip becomes a pin (pinned-pinned: i pi; clamped-pinned: tan = tanh roots),
    # and the first cantilever mode becomes the tip mass on the massless beam's spring, 3 EI / L^3:
    # lambda^4 -> 3 / mu.
    mu = 1e8
    np.testing.assert_allclose(beam.frequency_parameters("pinned-free", 3, mu), np.pi * np.arange(1, 4), rtol=1e-7)
    lam = beam.frequency_parameters("clamped-free", 3, mu)
    assert lam[0] ** 4 * mu == pytest.approx(3.0, rel=1e-6)
    np.testing.assert_allclose(lam[1:], beam.frequency_parameters("pinned-free", 2), rtol=1e-7)


@pytest.mark.parametrize("mu", [1e-300, 1e-59, 1e-17, 1e-12])
def test_vanishing_tip_mass_gives_the_uniform_boom(mu):
    # found by hypothesis: a tip-mass ratio below round-off must not break the bracketing
    for bc in beam.BOUNDARY_CONDITIONS:
        np.testing.assert_allclose(beam.frequency_parameters(bc, 5, mu), beam.frequency_parameters(bc, 5), rtol=1e-11)
        xi = np.linspace(0, 1, 11)
        np.testing.assert_allclose(beam.mode_set(bc, 5, mu).shapes(xi), beam.mode_set(bc, 5).shapes(xi), atol=1e-10)


def test_tip_mass_lowers_every_frequency_monotonically():
    for bc in beam.BOUNDARY_CONDITIONS:
        lams = np.array([beam.frequency_parameters(bc, 20, mu) for mu in (0.0, 0.1, 1.0, 10.0, 100.0)])
        assert np.all(np.diff(lams, axis=0) < 0)
        assert np.all(np.diff(lams, axis=1) > 0)


# --- high-precision reference -------------------------------------------------------------------
# The textbook hyperbolic forms, evaluated with mpmath at 200 digits (enough to survive the
# cosh - cos cancellation at mode 100, cosh(315) ~ 1e136), and the modal integrals in closed form
# from boundary values (integration by parts of F'''' = lambda^4 F), so the reference shares neither
# the shape basis nor the quadrature of reactionboom.beam.


def _mp_equation(bc, mu):
    """Textbook characteristic equations over cosh (so findroot's residual test is meaningful)."""
    s, c, sh, ch = mp.sin, mp.cos, mp.sinh, mp.cosh
    if bc == "pinned-free":
        return lambda x: (s(x) * ch(x) - c(x) * sh(x) + 2 * mu * x * s(x) * sh(x)) / ch(x)
    return lambda x: (1 + c(x) * ch(x) + mu * x * (c(x) * sh(x) - s(x) * ch(x))) / ch(x)


def _d(fun, k, x):
    """k-th derivative of sin, cos, sinh, cosh at x (unit argument scale)."""
    if fun in ("sin", "cos"):
        return (mp.sin if fun == "sin" else mp.cos)(x + k * mp.pi / 2)
    even = k % 2 == 0
    if fun == "sinh":
        return mp.sinh(x) if even else mp.cosh(x)
    return mp.cosh(x) if even else mp.sinh(x)


def _mp_shape(bc, lam):
    """Tip-normalised textbook shape: ``shape(x, k)`` is its k-th derivative in xi."""
    if bc == "pinned-free":
        a = mp.sin(lam) / mp.sinh(lam)

        def w(x, k=0):
            return lam**k * (_d("sin", k, lam * x) + a * _d("sinh", k, lam * x))
    else:
        b = -(mp.cosh(lam) + mp.cos(lam)) / (mp.sinh(lam) + mp.sin(lam))

        def w(x, k=0):
            return lam**k * (
                _d("cosh", k, lam * x) - _d("cos", k, lam * x) + b * (_d("sinh", k, lam * x) - _d("sin", k, lam * x))
            )
    tip = w(mp.mpf(1))
    return lambda x, k=0: w(mp.mpf(x), k) / tip


def _mp_integrals(si, sj, li, lj):
    """int F_i F_j and int F_i'' F_j'' in closed form from boundary values."""

    def bracket(f):
        return f(1) - f(0)

    def self_integral(v, lam4):  # int v^2 for v'''' = lam4 v
        return bracket(
            lambda x: x * (lam4 * v(x, 0) ** 2 - 2 * v(x, 1) * v(x, 3) + v(x, 2) ** 2)
            + 3 * v(x, 0) * v(x, 3) - v(x, 1) * v(x, 2)
        ) / (4 * lam4)

    def cross(u, v):  # int (u'''' v - u v'''') = [u''' v - u'' v' + u' v'' - u v''']
        return bracket(lambda x: u(x, 3) * v(x, 0) - u(x, 2) * v(x, 1) + u(x, 1) * v(x, 2) - u(x, 0) * v(x, 3))

    def curvature(s, lam):  # F'' also satisfies v'''' = lambda^4 v
        return lambda x, k: s(x, k + 2) if k < 2 else lam**4 * s(x, k - 2)

    if li == lj:
        return self_integral(si, li**4), self_integral(curvature(si, li), li**4)
    return (
        cross(si, sj) / (li**4 - lj**4),
        cross(curvature(si, li), curvature(sj, lj)) / (li**4 - lj**4),
    )


CASES = [(bc, mu) for bc in beam.BOUNDARY_CONDITIONS for mu in (0.0, 1.0, 8.913826984369928, 100.0)]
MODES = (0, 1, 9, 49, 99)


@pytest.fixture(scope="module")
def reference():
    """High-precision lambda and shapes for each case and the sampled modes."""
    out = {}
    with mp.workdps(200):
        for bc, mu in CASES:
            modes = beam.mode_set(bc, 100, mu)
            for i in MODES:
                lam = mp.findroot(_mp_equation(bc, mp.mpf(mu)), mp.mpf(modes.lambdas[i]))
                out[bc, mu, i] = (lam, _mp_shape(bc, lam))
    return out


@pytest.mark.parametrize(("bc", "mu"), CASES)
def test_shapes_against_mpmath_up_to_mode_100(bc, mu, reference):
    modes = beam.mode_set(bc, 100, mu)
    xi = np.linspace(0.0, 1.0, 9)
    fine = np.linspace(0.0, 1.0, 4001)
    with mp.workdps(200):
        for i in MODES:
            lam, shape = reference[bc, mu, i]
            # lambda = k pi + delta rounded to a double: within two units in the last place
            assert abs(float(lam) - modes.lambdas[i]) <= 4.5e-16 * modes.lambdas[i]
            for k in (0, 1, 2, 3):
                ref = np.array([float(shape(x, k)) for x in xi])
                got = modes.shapes(xi, k)[i]
                scale = np.abs(modes.shapes(fine, k)[i]).max()
                # accuracy relative to the shape's scale (the issue asks 1e-10)
                assert np.abs(got - ref).max() <= 1e-12 * scale, (i, k)


@pytest.mark.parametrize(("bc", "mu"), CASES)
def test_modal_integrals_against_mpmath(bc, mu, reference):
    modes = beam.mode_set(bc, 100, mu)
    fine = np.linspace(0.0, 1.0, 4001)
    with mp.workdps(200):
        for i in MODES:
            lam, shape = reference[bc, mu, i]
            scale = np.abs(modes.shapes(fine)[i]).max()
            integral = (shape(1, 3) - shape(0, 3)) / lam**4  # int F = [F'''] / lambda^4
            moment = (shape(1, 3) - shape(1, 2) + shape(0, 2)) / lam**4  # int xi F = [xi F''' - F''] / l^4
            assert abs(modes.integral[i] - float(integral)) <= 1e-12 * scale
            assert abs(modes.moment[i] - float(moment)) <= 1e-12 * scale
            assert abs(modes.root_slope[i] - float(shape(0, 1))) <= 1e-12 * scale * modes.lambdas[i]
        for i, j in ((0, 0), (0, 1), (1, 9), (9, 9), (49, 99), (99, 99)):
            (li, si), (lj, sj) = reference[bc, mu, i], reference[bc, mu, j]
            m_ref, k_ref = _mp_integrals(si, sj, li, lj)
            scale_m = math.sqrt(modes.mass[i, i] * modes.mass[j, j])
            scale_k = math.sqrt(modes.stiffness[i, i] * modes.stiffness[j, j])
            assert abs(modes.mass[i, j] - float(m_ref)) <= 1e-12 * scale_m, (i, j)
            assert abs(modes.stiffness[i, j] - float(k_ref)) <= 1e-12 * scale_k, (i, j)


@pytest.mark.parametrize(("bc", "mu"), CASES)
def test_boundary_conditions_and_tip_normalisation(bc, mu):
    modes = beam.mode_set(bc, 100, mu)
    lam = modes.lambdas
    scale = np.abs(modes.shapes(np.linspace(0, 1, 2001))).max(axis=1)
    f0, f1 = modes.shapes([0.0])[:, 0], modes.shapes([1.0])[:, 0]
    # tip value 1, to round-off of the shape's scale (heavy-tip shapes are ~ mu lambda at most)
    assert np.all(np.abs(f1 - 1.0) <= 1e-14 * scale)
    assert np.all(np.abs(f0) <= 1e-12 * scale)
    root = modes.shapes([0.0], 2 if bc == "pinned-free" else 1)[:, 0]
    assert np.all(np.abs(root) <= 1e-12 * scale * lam ** (2 if bc == "pinned-free" else 1))
    assert np.all(np.abs(modes.shapes([1.0], 2)[:, 0]) <= 1e-12 * scale * lam**2)
    # shear balances the tip mass: F'''(1) = -mu lambda^4 F(1)
    shear = modes.shapes([1.0], 3)[:, 0]
    assert np.all(np.abs(shear + mu * lam**4) <= 1e-10 * scale * lam**3)


@pytest.mark.parametrize(("bc", "mu"), CASES)
def test_orthogonality_with_the_tip_mass(bc, mu):
    # Modes of the boom with tip-mass ratio mu are orthogonal in the composite measure
    # int F_i F_j + mu F_i(1) F_j(1), and int F_i'' F_j'' = lambda_i^4 (that measure) (integration by
    # parts with the boundary conditions).
    modes = beam.mode_set(bc, 60, mu)
    composite = modes.mass + mu
    diag = np.sqrt(np.outer(np.diag(composite), np.diag(composite)))
    off = composite - np.diag(np.diag(composite))
    assert np.abs(off / diag).max() < 1e-12
    np.testing.assert_allclose(
        modes.stiffness / (modes.lambdas[:, None] ** 2 * modes.lambdas[None, :] ** 2 * diag),
        np.eye(60), atol=1e-12,
    )
    if bc == "pinned-free":
        # orthogonal to the rigid rotation about the pin (shape xi, tip value 1)
        assert np.all(np.abs(modes.moment + mu) <= 1e-12 * np.sqrt(np.diag(composite)))


# --- the residual shape (issue 12, item 2) ------------------------------------------------------------
@pytest.mark.parametrize("mu", [0.0, 0.7, 8.91])
def test_root_moment_deflection_solves_the_beam_equations(mu):
    """The hand derivation of ``beam.root_moment_deflection`` against the beam's equations: the inertia
    load ``G'''' = -alpha xi`` (alpha = 1), ``G(0) = G'(0) = 0``, the free tip ``G''(1) = 0`` with the
    tip mass's inertia force ``G'''(1) = mu alpha``, and the root's bending moment balancing the
    rigid rotation's angular acceleration, ``-G''(0) = (1/3 + mu) alpha``.  Coefficients of order
    ``1 + mu``: polynomial arithmetic leaves a few eps of that."""
    p = beam.root_moment_deflection(mu)
    d = [np.polyder(p, k) if k else p for k in range(5)]
    tol = 8 * np.finfo(float).eps * (1 + mu)
    xi = np.linspace(0, 1, 11)
    assert np.all(np.abs(np.polyval(d[4], xi) + xi) <= tol)
    assert abs(np.polyval(d[0], 0.0)) <= tol and abs(np.polyval(d[1], 0.0)) <= tol
    assert abs(np.polyval(d[2], 1.0)) <= tol and abs(np.polyval(d[3], 1.0) - mu) <= tol
    assert abs(np.polyval(d[2], 0.0) + (1 / 3 + mu)) <= tol


@pytest.mark.parametrize("mu", [0.0, 0.7, 8.91])
def test_the_root_moments_deflection_is_every_modes_static_response(mu):
    """Independent of the closed form: the modal series.  A root moment ``M0 = 1/3 + mu`` (alpha = 1)
    loads pinned-free mode n by ``M0 F_n'(0)``; its static response is that over its stiffness
    ``lambda_n^4 m_n`` (``m_n`` in the composite measure).  The sum over the first N modes must approach
    the closed form less its rigid rotation, in the mass norm, like ``N^-5/2``: the terms fall like
    ``lambda^-3`` (``F_n'(0) ~ lambda_n`` for tip-normalised shapes), so the tail's norm is
    ``(sum_{n > N} n^-6)^(1/2) ~ N^-5/2``.  Asserted: each doubling of N divides the error by at least 4
    (``2^2``; ``2^(5/2) = 5.7`` expected, 5.5 measured: 1.6e-4 to 9.5e-7 from N = 25 to 200 for mu = 0.7).
    The slow convergence is why the residual shape is built from the closed form."""
    errors = []
    for n in (25, 50, 100, 200):
        modes = beam.mode_set("pinned-free", n, mu)
        nodes, weights = beam._gauss_legendre(math.ceil(modes.lambdas[-1] / 4) + 4)
        x = np.r_[nodes, 1.0]
        w = np.r_[weights, mu]  # the composite measure: int f g + mu f(1) g(1)
        g = np.polyval(beam.root_moment_deflection(mu), x)
        g = g - (g @ (w * x)) / (x @ (w * x)) * x  # less its rigid rotation
        shapes = modes.shapes(x)
        m_n = (shapes**2) @ w
        series = (1 / 3 + mu) * (modes.root_slope / (modes.lambdas**4 * m_n)) @ shapes
        errors.append(math.sqrt(((g - series) ** 2) @ w / ((g**2) @ w)))
    assert all(b <= a / 4 for a, b in itertools.pairwise(errors)), errors


@pytest.mark.parametrize("n", [1, 2, 17, 21, 40])
@pytest.mark.parametrize("mu", [0.0, 8.91])
def test_the_residual_set_keeps_the_pinned_free_modes_and_adds_what_they_leave_out(n, mu):
    """``beam.residual_mode_set``: the first ``n - 1`` shapes are the pinned-free ones, bit for bit; the
    last is tip-normalised (as the model's tip-mass terms assume) with zero root value and slope;
    it is orthogonal to the kept modes in mass and in stiffness; the span holds the closed-form root
    moment deflection; and its Rayleigh quotient lies above the n-th pinned-free mode (Rayleigh-Ritz:
    a shape orthogonal to the first n - 1 modes has a quotient of at least the n-th eigenvalue).

    Bounds: the residual is the difference of the closed form and its projection, which cancel to
    about 1e-7 of their size; its rounding is eps times the sum of the magnitudes of the terms (kappa,
    computed below) times the terms' count, in mass or stiffness, whichever is being checked."""
    eps = np.finfo(float).eps
    modes = beam.residual_mode_set(n, mu)
    assert modes.n == n and len(modes.lambdas) == n
    nodes, weights = beam._gauss_legendre(math.ceil(modes.lambdas[-1] / 4) + 4)
    if n > 1:
        exact = beam.mode_set("pinned-free", n - 1, mu)
        for k in range(4):
            assert np.array_equal(modes.shapes(nodes, k)[:-1], exact.shapes(nodes, k))
        assert np.array_equal(modes.lambdas[:-1], exact.lambdas)
    poly, proj = modes._polynomial, modes._projection
    c0, c1 = modes.shapes([0.0])[-1, 0], modes.shapes([1.0])[-1, 0]
    # the tip value is a sum of n + 1 terms (every kept shape is 1 there) and the root slope one of n
    # terms of size |p_i F_i'(0)|: each within (n + 1) eps of the sum of their magnitudes
    tip_terms = abs(np.polyval(poly, 1.0)) + np.abs(proj).sum()
    slope_terms = abs(proj[0]) + (np.abs(proj[1:]) @ np.abs(modes.root_slope[:-1]) if n > 1 else 0.0)
    assert abs(c1 - 1.0) <= (n + 1) * eps * tip_terms and abs(c0) <= (n + 1) * eps * tip_terms
    assert abs(modes.root_slope[-1]) <= (n + 1) * eps * slope_terms
    # orthogonality to the kept modes, with the cancellation's rounding as the bound
    x = np.r_[nodes, 1.0]
    for k, w in ((0, np.r_[weights, mu]), (2, np.r_[weights, 0.0])):  # mass (composite measure), stiffness

        def norm(f, w=w):
            return math.sqrt(f**2 @ w)

        f = modes.shapes(x, k)
        c, kept = f[-1], f[:-1]
        g = np.polyval(np.polyder(poly, k) if k else poly, x)
        rigid = (x, 0 * x, 0 * x)[k]
        terms = norm(g) + abs(proj[0]) * norm(rigid) + sum(abs(p) * norm(fk) for p, fk in zip(proj[1:], kept,
                                                                                              strict=True))
        inner = (kept * w) @ c
        bound = 4 * n * eps * terms * np.array([norm(fk) for fk in kept])
        assert np.all(np.abs(inner) <= bound), (k, np.abs(inner) / bound)
    # the span holds the closed form (it was built from it): a least-squares fit's residual is within
    # eps cond(A) of the data (times the points' count's square root, 8 here for safety)
    span = np.vstack([nodes, modes.shapes(nodes)]).T
    g = np.polyval(beam.root_moment_deflection(mu), nodes)
    fit, *_ = np.linalg.lstsq(span, g, rcond=None)
    assert np.abs(span @ fit - g).max() <= 8 * math.sqrt(len(nodes)) * eps * np.linalg.cond(span) * np.abs(g).max()
    assert modes.lambdas[-1] > beam.mode_set("pinned-free", n, mu).lambdas[-1]


def test_uniform_clamped_free_classical_normalisation():
    # With the tip value 2 normalisation (Blevins), int F^2 = 1; tip value 1 gives 1/4.
    np.testing.assert_allclose(np.diag(beam.mode_set("clamped-free", 50).mass), 0.25, rtol=1e-12)


def test_natural_frequencies_dimensional():
    w = beam.natural_frequencies("clamped-free", 2, length=2.0, mass_per_length=3.0, EI=5.0)
    np.testing.assert_allclose(w, beam.frequency_parameters("clamped-free", 2) ** 2 * np.sqrt(5.0 / (3.0 * 16.0)))


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: beam.frequency_parameters("pinned", 3), "bc must be one of"),
        (lambda: beam.frequency_parameters("clamped-free", 0), "positive integer"),
        (lambda: beam.frequency_parameters("clamped-free", 2.5), "positive integer"),
        (lambda: beam.frequency_parameters("clamped-free", 3, -1.0), "mass_ratio must be zero or positive"),
        (lambda: beam.frequency_parameters("clamped-free", 3, float("nan")), "mass_ratio must be finite"),
        (lambda: beam.mode_set("pinned-free", 3).shapes([1.5]), r"xi must lie in \[0, 1\]"),
        (lambda: beam.mode_set("pinned-free", 3).shapes([0.5], 4), "derivative must be"),
        (lambda: beam.natural_frequencies("pinned-free", 2, length=-1.0, mass_per_length=1.0, EI=1.0),
         "length must be positive"),
    ],
)
def test_bad_input_is_named(call, match):
    with pytest.raises(ParameterError, match=match):
        call()
