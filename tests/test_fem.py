"""Tests of the finite-element referee, reactionboom.fem.

References cited below:

* Przemieniecki, J. S., Theory of Matrix Structural Analysis (McGraw-Hill, 1968), the Hermite beam
  element's consistent mass and stiffness matrices.
* Blevins, R. D., Formulas for Natural Frequency and Mode Shape (1979), Table 8-1 (uniform beams:
  clamped-free 1.87510407, 4.69409113, 7.85475744; pinned-free 3.92660231, 7.06858275,
  10.21017612) and Table 8-8 / Laura, Pombo & Susemihl, J. Sound Vib. 37 (1974) 161 (cantilever
  with tip mass, mass ratio 1: lambda^2 = 1.557298, 16.25009, 50.89584).
* Rayleigh's constraint theorem (Courant-Fischer minimax): adding c constraints to a
  positive semidefinite pencil raises each eigenvalue, but by no more than c places.
"""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy import linalg, optimize

import reactionboom
from reactionboom import fem
from reactionboom.errors import ParameterError
from reactionboom.params import Boom, Section, TipMass

NOMINAL = reactionboom.nominal()
UNIFORM = dataclasses.replace(NOMINAL, tip=TipMass(0.0))


def frequency_scale(config) -> float:
    """sqrt(EI / (m L^4)) (rad/s): omega = lambda^2 times this."""
    boom = config.boom
    return math.sqrt(boom.EI / (boom.mass_per_length * boom.length**4))


def roots(function, upper: float, count: int) -> np.ndarray:
    """First ``count`` sign changes of ``function`` on (0.5, upper), refined by brentq."""
    grid = np.linspace(0.5, upper, 4000)
    values = function(grid)
    found = [
        optimize.brentq(function, a, b, xtol=1e-15, rtol=1e-15)
        for a, b, fa, fb in zip(grid, grid[1:], values, values[1:], strict=False)
        if fa * fb < 0
    ]
    return np.array(found[:count])


def clamped_free_equation(mu: float):
    """Cantilever with tip mass ratio mu: 1 + cos cosh + mu lam (cos sinh - sin cosh) = 0,
    divided by cosh (Blevins Table 8-8) so that it does not overflow."""
    return lambda x: 1 / np.cosh(x) + np.cos(x) + mu * x * (np.cos(x) * np.tanh(x) - np.sin(x))


def pinned_free_equation(x):
    """Uniform pinned-free beam: tan(lam) = tanh(lam), as sin - cos tanh = 0."""
    return np.sin(x) - np.cos(x) * np.tanh(x)


def hermite(xi: np.ndarray, length: float) -> tuple[np.ndarray, np.ndarray]:
    """Hermite cubic shape functions and their second derivatives (w.r.t. x) at xi in [0, 1]."""
    n = np.array([1 - 3 * xi**2 + 2 * xi**3, length * (xi - 2 * xi**2 + xi**3),
                  3 * xi**2 - 2 * xi**3, length * (-(xi**2) + xi**3)])
    d2 = np.array([-6 + 12 * xi, length * (-4 + 6 * xi), 6 - 12 * xi, length * (-2 + 6 * xi)])
    return n, d2 / length**2


def gauss(points: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [0, 1]."""
    x, w = np.polynomial.legendre.leggauss(points)
    return (x + 1) / 2, w / 2


# --- element matrices -----------------------------------------------------------------------------
def test_element_matrices_match_przemieniecki_closed_forms():
    m, EI, h = 1.3, 2.1, 0.7
    # Przemieniecki (1968), typed from the textbook.
    mass = m * h / 420 * np.array([[156, 22 * h, 54, -13 * h], [22 * h, 4 * h**2, 13 * h, -3 * h**2],
                                   [54, 13 * h, 156, -22 * h], [-13 * h, -3 * h**2, -22 * h, 4 * h**2]])
    stiffness = EI / h**3 * np.array([[12, 6 * h, -12, 6 * h], [6 * h, 4 * h**2, -6 * h, 2 * h**2],
                                      [-12, -6 * h, 12, -6 * h], [6 * h, 2 * h**2, -6 * h, 4 * h**2]])
    np.testing.assert_allclose(fem.element_mass(m, h), mass, rtol=1e-14, atol=0)
    np.testing.assert_allclose(fem.element_stiffness(EI, h), stiffness, rtol=1e-14, atol=1e-14)
    # ... and from their definitions, m l int N N^T and EI l int N'' N''^T (4-point Gauss: exact).
    xi, w = gauss(4)
    n, d2 = hermite(xi, h)
    np.testing.assert_allclose((n * w) @ n.T * m * h, mass, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose((d2 * w) @ d2.T * EI * h, stiffness, rtol=1e-13, atol=1e-13)


def test_element_strain_factors_the_stiffness():
    g = fem.element_strain(2.1, 0.7)
    assert g.shape == (2, 4)
    np.testing.assert_allclose(g.T @ g, fem.element_stiffness(2.1, 0.7), rtol=1e-14, atol=1e-13)
    rigid = np.array([[1.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.7, 1.0]]).T  # translation, rotation
    np.testing.assert_allclose(g @ rigid, 0.0, atol=1e-15)


# --- assembled matrices ---------------------------------------------------------------------------
@pytest.mark.parametrize(("gimbal", "n_rigid"), [("free", 4), ("locked", 3)])
@pytest.mark.parametrize("beta0", [0.0, 0.4])
def test_assembled_matrices_structure(gimbal, n_rigid, beta0):
    n = 6
    mass, stiffness, rigid, names = fem.assemble(NOMINAL, n_elements=n, gimbal=gimbal, beta0=beta0)
    n_dof = n_rigid + 2 * n
    assert mass.shape == stiffness.shape == (n_dof, n_dof)
    assert len(names) == n_dof and names[:3] == ("ux", "uz", "theta") and names[-1] == f"psi{n}"
    assert ("psi0" in names) == (gimbal == "free")
    np.testing.assert_array_equal(mass, mass.T)
    np.testing.assert_array_equal(stiffness, stiffness.T)
    assert linalg.eigvalsh(mass).min() > 0  # positive definite
    # K N_r = 0 to round-off, and the null space has exactly n_rigid dimensions.
    assert rigid.shape == (n_dof, n_rigid)
    assert fem.check_rigid_basis(stiffness, rigid) < 1e-14
    assert np.linalg.matrix_rank(rigid) == n_rigid
    k_eigen = linalg.eigvalsh(stiffness)
    top = k_eigen.max()
    assert k_eigen.min() > -1e-13 * top  # positive semidefinite
    assert np.sum(np.abs(k_eigen) < 1e-12 * top) == n_rigid
    assert np.sort(np.abs(k_eigen))[n_rigid] > 1e-8 * top  # a clear gap above the null space


def test_rigid_basis_check_can_fail():
    _, stiffness, rigid, _ = fem.assemble(NOMINAL, n_elements=4, gimbal="free")
    wrong = rigid.copy()
    wrong[-2, 2] += 1e-3  # tip displacement of the rigid rotation slightly off
    with pytest.raises(RuntimeError, match="not zero"):
        fem.check_rigid_basis(stiffness, wrong)


@pytest.mark.parametrize("beta0", [0.0, -0.7])
def test_rigid_mode_masses_are_the_physical_mass_and_inertias(beta0):
    """Rigid modes carry the composite mass, first moment and inertia (axial mass included)."""
    c, n = NOMINAL, 5
    mass, _, rigid, _ = fem.assemble(c, n_elements=n, gimbal="free", beta0=beta0)
    gram = rigid.T @ mass @ rigid  # columns: x, z, rotation about the vehicle's centre, pivot
    m, L, mt = c.boom.mass_per_length, c.boom.length, c.tip.mass
    g = np.array(c.vehicle.gimbal_offset)
    e_a = np.array([math.sin(beta0), math.cos(beta0)])
    total = c.total_mass
    # first moment sum(m r) of boom and tip, r = g + s e_a (vehicle centre at the origin)
    moment = m * (L * g + L**2 / 2 * e_a) + mt * (g + L * e_a)
    # inertia about the vehicle's centre: I_v + int m |g + s e_a|^2 ds + M_T |g + L e_a|^2
    inertia = (c.vehicle.pitch_inertia + m * (L * g @ g + L**2 * g @ e_a + L**3 / 3)
               + mt * (g + L * e_a) @ (g + L * e_a))
    pivot = m * L**3 / 3 + mt * L**2
    # rotation theta moves r by theta (z, -x): x-momentum sum m z, z-momentum -sum m x; the pivot
    # mode moves the boom by s e_t, e_t = (cos beta0, -sin beta0), and (z, -x) . e_t = r . e_a
    cross = pivot + m * L**2 / 2 * (g @ e_a) + mt * L * (g @ e_a)
    swing = m * L**2 / 2 + mt * L  # first moment of boom and tip about the joint
    expected = np.array([
        [total, 0, moment[1], swing * math.cos(beta0)],
        [0, total, -moment[0], -swing * math.sin(beta0)],
        [moment[1], -moment[0], inertia, cross],
        [swing * math.cos(beta0), -swing * math.sin(beta0), cross, pivot],
    ])
    np.testing.assert_allclose(gram, expected, rtol=1e-12, atol=1e-9)


def test_strain_coordinates_invert_the_strains():
    """G H = I, H has zero root rows, and G^T G is the assembled textbook K."""
    for condition in fem.CONDITIONS:
        coords = fem.strain_coordinates(NOMINAL, n_elements=5, condition=condition, beta0=0.3)
        h = coords.basis.matrix()
        g = coords.strain_matrix.toarray()
        np.testing.assert_allclose(g @ h, np.eye(10), atol=1e-12)
        assert not h[: coords.basis.n_root].any()
        if condition in fem.GIMBAL_CONDITIONS:
            stiffness = fem.assemble(NOMINAL, n_elements=5, gimbal=condition, beta0=0.3).stiffness
        else:
            stiffness = fem.assemble_fixed_base(NOMINAL, condition, n_elements=5).stiffness
        np.testing.assert_allclose(g.T @ g, stiffness, rtol=1e-12, atol=1e-12 * abs(stiffness).max())
        x = np.random.default_rng(5).standard_normal(h.shape[0])
        np.testing.assert_allclose(coords.basis.adjoint(x), h.T @ x, rtol=1e-12, atol=1e-12)


# --- fixed base: classical beams ------------------------------------------------------------------
# Measured at the default mesh (640 elements), relative error in lambda against the roots of the
# frequency equations: clamped-free 2.6e-14, 1.0e-12, 7.9e-12; pinned-free 4.9e-13, 5.2e-12,
# 2.2e-11 (in omega: twice these).  Against the 7-digit table values the differences, 3.7e-8,
# 2.8e-8, 5.6e-8 and 7.9e-8, -3.6e-8, 1.2e-8, are the table's rounding.  The 1e-9 assertion
# leaves room for a default mesh down to ~300 elements.
@pytest.mark.parametrize(
    ("bc", "table", "equation"),
    [
        ("clamped-free", [1.875104, 4.694091, 7.854757], clamped_free_equation(0.0)),
        ("pinned-free", [3.926602, 7.068583, 10.210176], pinned_free_equation),
    ],
)
def test_uniform_fixed_base_matches_textbook(bc, table, equation):
    omega = fem.fixed_base_frequencies(UNIFORM, bc, n_modes=3)
    lam = np.sqrt(omega / frequency_scale(UNIFORM))
    exact = roots(equation, 12.0, 3)
    np.testing.assert_allclose(exact, table, atol=5.1e-7)  # the table, to its printed digits
    np.testing.assert_allclose(lam, table, rtol=1e-6)
    np.testing.assert_allclose(lam, exact, rtol=1e-9)


def test_cantilever_with_tip_mass_matches_published_table():
    # Laura et al. (1974) / Blevins Table 8-8, mass ratio 1.  Measured at the default mesh, in
    # lambda^2: 2.7e-15, 9.9e-13, 1.0e-11 against the frequency equation; -8.9e-8, -3.0e-7, 5.6e-8
    # against the rounded table.
    config = dataclasses.replace(NOMINAL, tip=TipMass(NOMINAL.boom.mass))
    assert config.tip_mass_ratio == pytest.approx(1.0, rel=1e-15)
    lam2 = fem.fixed_base_frequencies(config, "clamped-free", n_modes=3) / frequency_scale(config)
    np.testing.assert_allclose(lam2, [1.557298, 16.25009, 50.89584], rtol=1e-6)
    np.testing.assert_allclose(lam2, roots(clamped_free_equation(1.0), 12.0, 3) ** 2, rtol=1e-9)


def test_pinned_free_with_tip_mass_has_one_rigid_mode_removed():
    _, stiffness, rigid, names = fem.assemble_fixed_base(NOMINAL, "pinned-free", n_elements=4)
    assert rigid.shape == (9, 1) and names[0] == "psi0"
    assert fem.check_rigid_basis(stiffness, rigid) < 1e-14
    omega = fem.fixed_base_frequencies(NOMINAL, "pinned-free", n_elements=4)
    assert omega.shape == (8,) and omega[0] > 0 and np.all(np.diff(omega) > 0)
    assert fem.fixed_base_frequencies(NOMINAL, "clamped-free", n_elements=4).shape == (8,)


# --- mesh convergence -----------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("bc", "equation"), [("clamped-free", clamped_free_equation(0.0)), ("pinned-free", pinned_free_equation)]
)
def test_fixed_base_errors_fall_as_h4(bc, equation):
    exact = roots(equation, 12.0, 3) ** 2 * frequency_scale(UNIFORM)
    errors = np.array([
        fem.fixed_base_frequencies(UNIFORM, bc, n_elements=n, n_modes=3) / exact - 1
        for n in (8, 16, 32)
    ])
    assert np.all(errors > 0)  # consistent mass, conforming elements: the FE bounds from above
    order = np.log2(errors[:-1] / errors[1:])
    assert np.all((order > 3.5) & (order < 4.5)), order


def test_system_frequencies_converge_as_h4():
    """Successive differences on the nominal satellite fall by 16 per halving (observed 4.00).
    Locked mode 1 is left out: it is the vehicle swinging against the tip mass on an almost static
    cantilever, whose cubic deflection Hermite elements represent exactly; it converges to
    round-off by 40 elements (benchmark table)."""
    runs = [fem.system_frequencies(NOMINAL, n_elements=n, n_modes=4) for n in (10, 20, 40)]
    free = np.array([r.free for r in runs])
    locked = np.array([r.locked for r in runs])[:, 1:]
    for values in (free, locked):
        order = np.log2(np.abs(values[0] - values[1]) / np.abs(values[1] - values[2]))
        assert np.all((order > 3.5) & (order < 4.5)), order


# --- the whole satellite --------------------------------------------------------------------------
def test_system_frequencies_result():
    result = fem.system_frequencies(NOMINAL, n_elements=20)
    assert (result.n_rigid_free, result.n_rigid_locked, result.n_elements) == (4, 3, 20)
    assert result.free.shape == result.locked.shape == (40,)  # 2 n flexible modes each
    assert np.all(np.diff(result.free) > 0) and np.all(np.diff(result.locked) > 0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.n_elements = 3
    first = fem.system_frequencies(NOMINAL, n_elements=20, n_modes=3)
    np.testing.assert_allclose(first.free, result.free[:3], rtol=1e-12)
    np.testing.assert_allclose(first.locked, result.locked[:3], rtol=1e-12)
    # the public pieces give the same: dense assembled matrices + strain coordinates
    model = fem.assemble(NOMINAL, n_elements=20, gimbal="free")
    coords = fem.strain_coordinates(NOMINAL, n_elements=20, condition="free")
    np.testing.assert_allclose(fem.flexible_frequencies(model, coords), result.free, rtol=1e-12)


def test_lanczos_and_dense_solutions_agree():
    """A few modes come from Lanczos iteration, all of them from a dense eigensolver."""
    for condition in ("free", "locked"):
        few, _, _ = fem.natural_modes(NOMINAL, condition, n_elements=160, n_modes=8)
        every, _, _ = fem.natural_modes(NOMINAL, condition, n_elements=160)
        np.testing.assert_allclose(few, every[:8], rtol=1e-11)


@pytest.mark.parametrize("condition", fem.CONDITIONS)
def test_flexibility_form_agrees_with_textbook_stiffness_form(condition):
    """Cross-check against eigh(Z^T K Z, Z^T M Z), Z = null((M N_r)^T), on a coarse mesh where the
    stiffness form's round-off (eps omega_max^2 / omega^2) is still small."""
    omega, shapes, (mass, stiffness, rigid, _) = fem.natural_modes(NOMINAL, condition, n_elements=12)
    z = linalg.null_space((mass @ rigid).T) if rigid.shape[1] else np.eye(mass.shape[0])
    textbook = np.sqrt(linalg.eigh(z.T @ stiffness @ z, z.T @ mass @ z, eigvals_only=True))
    np.testing.assert_allclose(omega, textbook, rtol=1e-8)
    # The mode shapes solve K phi = omega^2 M phi: normwise backward error (Higham) ~eps for the
    # low modes; the highest shapes, closely spaced in 1 / omega, are good to ~1e-9 (measured).
    residual = np.linalg.norm(stiffness @ shapes - mass @ shapes * omega**2, axis=0)
    scale = (linalg.norm(stiffness, 2) + omega**2 * linalg.norm(mass, 2)) * linalg.norm(shapes, axis=0)
    backward = residual / scale
    assert backward[:10].max() < 1e-13 and backward.max() < 1e-8
    np.testing.assert_allclose(shapes.T @ mass @ shapes, np.eye(omega.size), atol=1e-12)


@pytest.mark.parametrize("gimbal", ["free", "locked"])
def test_flexible_modes_carry_no_momentum(gimbal):
    """Linear and angular momentum of each flexible mode, computed from the physical positions
    (Hermite interpolation of the boom, Gauss quadrature), are zero; so is N_r^T M Phi."""
    c, n, beta0 = NOMINAL, 8, 0.3
    _, shapes, (mass, _, rigid, names) = fem.natural_modes(
        c, gimbal, n_elements=n, beta0=beta0, n_modes=6)
    assert np.abs(rigid.T @ mass @ shapes).max() < 1e-10 * np.abs(rigid.T @ mass).max()
    g1, g2 = c.vehicle.gimbal_offset
    e_a = np.array([math.sin(beta0), math.cos(beta0)])
    e_t = np.array([math.cos(beta0), -math.sin(beta0)])
    h = c.boom.length / n
    xi, w = gauss(3)
    shape_functions, _ = hermite(xi, h)
    for phi in shapes.T:
        q = dict(zip(names, phi, strict=True))
        joint = np.array([q["ux"] + q["theta"] * g2, q["uz"] - q["theta"] * g1])
        nodes = np.concatenate([[joint @ e_t, q.get("psi0", q["theta"])], phi[-2 * n:]])
        momentum = c.vehicle.mass * np.array([q["ux"], q["uz"]])
        angular = c.vehicle.pitch_inertia * q["theta"]
        for e in range(n):
            s = (e + xi) * h
            v = nodes[2 * e: 2 * e + 4] @ shape_functions  # transverse displacement at the points
            for si, vi, wi in zip(s, v, w, strict=True):
                r = np.array([g1, g2]) + si * e_a
                dr = (joint @ e_a) * e_a + vi * e_t
                momentum = momentum + c.boom.mass_per_length * h * wi * dr
                angular += c.boom.mass_per_length * h * wi * (r[1] * dr[0] - r[0] * dr[1])
        tip_r = np.array([g1, g2]) + c.boom.length * e_a
        tip_dr = (joint @ e_a) * e_a + nodes[-2] * e_t
        momentum = momentum + c.tip.mass * tip_dr
        angular += c.tip.mass * (tip_r[1] * tip_dr[0] - tip_r[0] * tip_dr[1])
        scale = math.sqrt(c.total_mass)  # phi is mass-normalised: sum m |dr|^2 = 1
        assert np.abs(momentum).max() < 1e-11 * scale
        assert abs(angular) < 1e-11 * scale * c.boom.length


def test_locked_mode_of_massless_boom_is_the_two_body_oscillator():
    """Boom mass 1e-9 of the tip mass: the locked system is the vehicle (m_v, I) and the tip mass
    on a massless cantilever of tip stiffness k = 3 EI / L^3.  With q = (ux, uz, theta, y_tip),
    K = k c c^T, c = (-1, 0, -(g2 + L), 1), and M couples uz and theta through the tip's axial
    mass (-M_T g1), so omega^2 = k c^T M^-1 c.  Tests the joint kinematics, the axial mass and
    the offset g.  (The cantilever's cubic static shape is exact for Hermite elements.)"""
    c = NOMINAL
    L, EI, mt = c.boom.length, c.boom.EI, c.tip.mass
    mv, inertia = c.vehicle.mass, c.vehicle.pitch_inertia
    g1, g2 = c.vehicle.gimbal_offset
    massless = dataclasses.replace(c, boom=Boom(length=L, section=Section(1e-9 * mt / L, EI)))
    det = (mv + mt) * inertia + mv * mt * g1**2
    expected = math.sqrt(3 * EI / L**3 * (1 / mv + 1 / mt + (g2 + L) ** 2 * (mv + mt) / det))
    locked = fem.system_frequencies(massless, n_elements=4).locked
    assert locked[0] == pytest.approx(expected, rel=1e-8)
    assert locked[1] > 1e4 * locked[0]  # the boom's own modes are far above


def test_infinite_vehicle_limit_is_the_fixed_base_boom():
    """The paper's check: vehicle mass and inertia x1e8 -> free = pinned-free, locked =
    clamped-free (measured worst 3.0e-8, locked mode 1; other modes <= 7e-11).  The gap closes as
    1 / (vehicle inertia): x1e4 gives a gap 1e4 times larger."""
    n = 40
    pinned = fem.fixed_base_frequencies(NOMINAL, "pinned-free", n_elements=n, n_modes=6)
    clamped = fem.fixed_base_frequencies(NOMINAL, "clamped-free", n_elements=n, n_modes=6)
    gaps = {}
    for factor in (1e4, 1e8):
        v = NOMINAL.vehicle
        heavy = dataclasses.replace(NOMINAL, vehicle=dataclasses.replace(
            v, mass=v.mass * factor, pitch_inertia=v.pitch_inertia * factor))
        result = fem.system_frequencies(heavy, n_elements=n, n_modes=6)
        gaps[factor] = (result.free / pinned - 1, result.locked / clamped - 1)
    free_gap, locked_gap = gaps[1e8]
    assert np.all(np.abs(free_gap) < 1e-6) and np.all(np.abs(locked_gap) < 1e-6)
    assert np.all(free_gap >= -1e-12) and np.all(locked_gap >= -1e-12)  # approached from above
    ratio = gaps[1e4][1][0] / gaps[1e8][1][0]
    assert 0.9e4 < ratio < 1.1e4


def test_nominal_interlacing_and_fixed_base_bounds():
    """Gimbal locked = gimbal free plus one constraint, so (Rayleigh) their flexible frequencies
    interlace: locked_1 < free_1 < locked_2 < free_2 < ...  Fixing the vehicle adds 3 more
    constraints: pinned_k <= free_k <= pinned_{k+3} and clamped_k <= locked_k <= clamped_{k+3}."""
    n = 40
    result = fem.system_frequencies(NOMINAL, n_elements=n)
    free, locked = result.free, result.locked
    assert np.all(locked < free)
    assert np.all(free[:-1] < locked[1:])
    pinned = fem.fixed_base_frequencies(NOMINAL, "pinned-free", n_elements=n)
    clamped = fem.fixed_base_frequencies(NOMINAL, "clamped-free", n_elements=n)
    assert np.all(pinned <= free * (1 + 1e-12)) and np.all(free[:-3] <= pinned[3:])
    assert np.all(clamped <= locked * (1 + 1e-12)) and np.all(locked[:-3] <= clamped[3:])
    # What the physics gives for Table 1 (measured at 40 elements):
    # resonances sit on the pinned-free boom's, 1.9e-4, 4.8e-5, 2.1e-5, 1.2e-5 above;
    # antiresonances 2 and up sit just above the clamped-free ones (6.6e-3, 7.9e-4, 2.2e-4), but
    # the first is 2.63 times the cantilever's: the tip mass's inertia about the joint
    # (6.79 kg x 45.7^2 m^2 = 1.42e4 kg m^2) dwarfs the vehicle's 2.62e3 kg m^2, so the vehicle
    # swings against the tip mass (the massless-boom two-body estimate gives 2.65).
    free_gap = free[:4] / pinned[:4] - 1
    assert np.all((free_gap > 0) & (free_gap < 1e-3))
    assert 2.5 < locked[0] / clamped[0] < 2.8
    locked_gap = locked[1:4] / clamped[1:4] - 1
    assert np.all((locked_gap > 0) & (locked_gap < 1e-2))
    assert np.all(np.diff(locked_gap) < 0)  # and the gap closes with mode number


def test_beta0_only_turns_the_gimbal_offset():
    """Rotating the boom by beta0 with offset g is the same satellite as beta0 = 0 with g
    expressed in the boom's axes, (g . e_t, g . e_a)."""
    beta0 = 0.6
    g = np.array(NOMINAL.vehicle.gimbal_offset)
    e_a = np.array([math.sin(beta0), math.cos(beta0)])
    e_t = np.array([math.cos(beta0), -math.sin(beta0)])
    turned = dataclasses.replace(NOMINAL, vehicle=dataclasses.replace(
        NOMINAL.vehicle, gimbal_offset=(float(g @ e_t), float(g @ e_a))))
    a = fem.system_frequencies(NOMINAL, n_elements=10, beta0=beta0)
    b = fem.system_frequencies(turned, n_elements=10)
    np.testing.assert_allclose(a.free, b.free, rtol=1e-12)
    np.testing.assert_allclose(a.locked, b.locked, rtol=1e-12)
    c = fem.system_frequencies(NOMINAL, n_elements=10)
    assert np.abs(c.free / a.free - 1).max() > 1e-5  # beta0 does matter with an offset (2.4e-5)


def test_the_default_mesh_is_used():
    # its cost is measured in benchmarks/fem_mesh_convergence.py, not asserted here (no timed tests)
    result = fem.system_frequencies(NOMINAL, n_modes=8)
    assert result.n_elements == fem.DEFAULT_ELEMENTS


# --- bad input ------------------------------------------------------------------------------------
@pytest.mark.parametrize("value", [0, -3, 2.5, True, "10", None])
def test_bad_n_elements(value):
    with pytest.raises(ParameterError, match=r"n_elements must be a positive integer, got"):
        fem.system_frequencies(NOMINAL, n_elements=value)


@pytest.mark.parametrize("value", [0, -1, 1.5, False])
def test_bad_n_modes(value):
    with pytest.raises(ParameterError, match=r"n_modes must be None or a positive integer"):
        fem.fixed_base_frequencies(NOMINAL, "clamped-free", n_elements=4, n_modes=value)


def test_too_many_modes():
    with pytest.raises(ParameterError, match=r"n_modes must be at most 8 .* got 9"):
        fem.system_frequencies(NOMINAL, n_elements=4, n_modes=9)


def test_bad_bc():
    with pytest.raises(ParameterError, match="bc must be 'pinned-free' or 'clamped-free', got 'pinned'"):
        fem.fixed_base_frequencies(NOMINAL, "pinned")


def test_bad_gimbal():
    with pytest.raises(ParameterError, match="gimbal must be 'free' or 'locked', got 'open'"):
        fem.assemble(NOMINAL, n_elements=4, gimbal="open")


def test_bad_condition():
    with pytest.raises(ParameterError, match="condition must be 'free', 'locked', 'pinned-free' or"):
        fem.natural_modes(NOMINAL, "clamped", n_elements=4)


def test_bad_config():
    with pytest.raises(ParameterError, match=r"config must be a reactionboom\.params\.Config, got dict"):
        fem.system_frequencies({}, n_elements=4)


@pytest.mark.parametrize("value", [math.nan, math.inf, "0", None])
def test_bad_beta0(value):
    with pytest.raises(ParameterError, match=r"beta0 must be a finite real angle \(rad\), got"):
        fem.system_frequencies(NOMINAL, n_elements=4, beta0=value)


# --- layering -------------------------------------------------------------------------------------
def test_fem_does_not_import_control_or_matplotlib():
    code = ("import sys, reactionboom.fem; "
            "print(sorted(m for m in ('control', 'matplotlib') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
