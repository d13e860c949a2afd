"""The assumed-modes model against independent references.

References
----------
* Finite-element referee: :mod:`reactionboom.fem` (its own tests check it against textbook values).
* Classical frequencies: pinned-free and clamped-free boom with tip mass (:mod:`reactionboom.beam`).
* Rigid-body pitch libration in a circular orbit, ``omega^2 = 3 omega_0^2 (I_x - I_z) / I_y``
  (Kaplan, *Modern Spacecraft Dynamics and Control*, 1976, sec. 5.2; Hughes, *Spacecraft Attitude
  Dynamics*, 1986, ch. 8).
* The paper's Eqs. (7a)-(7b) for the thrust's generalised forces.
* Energy, the Jacobi integral and angular momentum of a Lagrangian system (Goldstein, ch. 2, 8).
* Independent discretisations written here: kinetic energy and gravity-gradient potential summed
  over point masses of the boom, tip and vehicle.
"""

import dataclasses
import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

import reactionboom as rb
from reactionboom import beam, fem
from reactionboom.errors import ParameterError
from reactionboom.model import BASES, BoomDynamics, modal_frequencies
from reactionboom.params import Boom, Config, Damping, Orbit, Section, TipMass, Vehicle, Wheel

NOMINAL = rb.nominal()
FREE_SPACE = dataclasses.replace(NOMINAL, orbit=Orbit(0.0))


def scaled(config, *, vehicle=1.0, modulus=1.0, orbit=None, damping=None):
    """A variant of ``config``: vehicle mass and inertia times ``vehicle``, EI times ``modulus``."""
    v = config.vehicle
    boom = config.boom
    section = Section(boom.mass_per_length, boom.EI * modulus)
    return dataclasses.replace(
        config,
        boom=Boom(boom.length, section),
        vehicle=dataclasses.replace(v, mass=v.mass * vehicle, pitch_inertia=v.pitch_inertia * vehicle),
        orbit=config.orbit if orbit is None else Orbit(orbit),
        damping=config.damping if damping is None else Damping(damping),
    )


# --- mass matrix -------------------------------------------------------------------------------
configs = st.builds(
    lambda L, m, EI, MT, MF, IF, g1, g2, Iw: Config(
        boom=Boom(L, Section(m, EI)), tip=TipMass(MT),
        vehicle=Vehicle(mass=MF, pitch_inertia=IF, roll_inertia=IF, gimbal_offset=(g1, g2)),
        wheel=Wheel(Iw),
    ),
    L=st.floats(1.0, 300.0), m=st.floats(1e-3, 10.0), EI=st.floats(0.1, 1e6), MT=st.floats(0.0, 100.0),
    MF=st.floats(1.0, 1e4), IF=st.floats(1.0, 1e5), g1=st.floats(-5.0, 5.0), g2=st.floats(-5.0, 5.0),
    Iw=st.floats(1e-3, 10.0),
)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(config=configs, basis=st.sampled_from(list(BASES)), n=st.integers(1, 50),
       beta=st.floats(-math.pi, math.pi), seed=st.integers(0, 2**31 - 1))
def test_mass_matrix_is_symmetric_positive_definite(config, basis, n, beta, seed):
    dyn = BoomDynamics(config, n_modes=n, basis=basis)
    rng = np.random.default_rng(seed)
    q = np.concatenate([[rng.uniform(-3, 3), beta], rng.normal(0, 0.01 * config.boom.length / n, n)])
    M = dyn.mass_matrix(q)
    assert np.array_equal(M, M.T)
    # positive definite in floating point: the Cholesky factorisation exists (it raises otherwise).
    # With the cantilever shapes beta and W are nearly redundant in inertia (the smallest eigenvalue
    # falls as ~N^-3, to ~1e-8 of the largest at N = 50), so an eigenvalue ratio is no test here.
    L = np.linalg.cholesky(M)
    assert np.all(np.diag(L) > 0)


def _points(config, q, n_points=4001):
    """Independent kinematics: boom points, tip, four vehicle masses (vehicle axes, about its CM)."""
    L, m, MT = config.boom.length, config.boom.mass_per_length, config.tip.mass
    v = config.vehicle
    beta = q[1]
    e_l, e_w = np.array([np.sin(beta), np.cos(beta)]), np.array([np.cos(beta), -np.sin(beta)])
    x, wts = np.polynomial.legendre.leggauss(n_points // 20)
    edges = np.linspace(0, L, 21)
    ls = np.concatenate([(a + b) / 2 + (b - a) / 2 * x for a, b in itertools.pairwise(edges)])
    ws = np.concatenate([(b - a) / 2 * wts for a, b in itertools.pairwise(edges)])
    return ls, ws, e_l, e_w, L, m, MT, v


# --- kinetic energy against point masses ------------------------------------------------------
@pytest.mark.parametrize("basis", list(BASES))
def test_kinetic_energy_matches_a_direct_sum_over_the_masses(basis):
    # With the boom straight (W = 0) the assumed-modes mass matrix is exact: compare 1/2 nu^T M nu
    # with 1/2 sum m |v - v_cm|^2 over a quadrature of the boom, the tip mass, the vehicle
    # (I_F (theta_dot + w0)^2 / 2) and the wheel, the velocities computed from the positions.
    config = NOMINAL
    n = 6
    dyn = BoomDynamics(config, n_modes=n, basis=basis)
    rng = np.random.default_rng(1)
    entry = BASES[basis]
    modes = entry.mode_set(n, config.tip_mass_ratio)  # the basis's own shapes (its residual one too)
    for _ in range(3):
        q = np.concatenate([[rng.uniform(-1, 1), rng.uniform(-2, 2)], np.zeros(n)])
        nu = rng.normal(size=n + 3) * np.r_[0.01, 0.01, 0.1 * np.ones(n), 1.0]
        ls, ws, e_l, e_w, L, m, MT, v = _points(config, q)
        g = np.array(v.gimbal_offset)
        Om, bd, Wd = nu[0], nu[1], nu[2 : n + 2]

        def J(r):
            return np.stack([r[..., 1], -r[..., 0]], axis=-1)

        f = modes.shapes(ls / L).T  # (points, n)
        p = g + ls[:, None] * e_l  # W = 0
        vel = Om * J(p) + bd * (ls[:, None] * e_w) + (f @ Wd)[:, None] * e_w
        p_tip = g + L * e_l
        v_tip = Om * J(p_tip) + bd * L * e_w + Wd.sum() * e_w
        mass = m * ws
        M_s = config.total_mass
        momentum = mass @ vel + MT * v_tip  # vehicle's own momentum about its CM is zero
        T = 0.5 * (mass @ np.sum(vel**2, axis=1) + MT * v_tip @ v_tip) - 0.5 * momentum @ momentum / M_s
        T += 0.5 * v.pitch_inertia * Om**2 + 0.5 * config.wheel.inertia * (Om + nu[-1]) ** 2
        assert 0.5 * nu @ dyn.mass_matrix(q) @ nu == pytest.approx(T, rel=1e-11)


@pytest.mark.parametrize("basis", ["cantilever-tip", "pin-free"])
def test_foreshortening_inertia_matches_a_direct_sum_over_the_masses(basis):
    # The bent boom (W != 0): point l at g + (l - u) e_l + w e_w, u = int_0^l w'^2 / 2, so
    # v = Om J p + bd ((l - u) e_w - w e_l) + sum Wd_j (f_j e_w - (int_0^l f_j' w') e_l).  The kinetic
    # energy's foreshortening part, T(u) - T(u = 0), summed over a Simpson grid of the boom and the
    # tip (its own cumulative integrals), against 1/2 nu^T foreshortening_inertia(q) nu.  Simpson on
    # 20001 points: ~1e-15 relative on these smooth shapes; round-off of the difference ~1e-16 T,
    # 1e-12 of it at these deflections; bound 1e-9 of the difference.
    from scipy.integrate import cumulative_simpson, simpson

    config, n = NOMINAL, 4
    dyn = BoomDynamics(config, n_modes=n, basis=basis)
    entry = BASES[basis]
    modes = beam.mode_set(entry.boundary_condition, n, config.tip_mass_ratio if entry.tip_mass else 0.0)
    L, m, MT, M_s = config.boom.length, config.boom.mass_per_length, config.tip.mass, config.total_mass
    g = np.array(config.vehicle.gimbal_offset)
    ls = np.linspace(0, L, 20001)
    f, fp = modes.shapes(ls / L).T, modes.shapes(ls / L, 1).T / L
    rng = np.random.default_rng(4)
    for _ in range(3):
        W = rng.normal(0, 0.02 * L, n) / np.arange(1, n + 1) ** 2
        q = np.r_[rng.uniform(-1, 1), rng.uniform(-2, 2), W]
        nu = rng.normal(size=n + 3) * np.r_[0.01, 0.01, 0.1 * np.ones(n), 1.0]
        Om, bd, Wd = nu[0], nu[1], nu[2 : n + 2]
        e_l, e_w = np.array([np.sin(q[1]), np.cos(q[1])]), np.array([np.cos(q[1]), -np.sin(q[1])])
        fw = cumulative_simpson(fp * (fp @ W)[:, None], x=ls, axis=0, initial=0.0)  # int_0^l f_j' w'
        u = 0.5 * fw @ W

        def energy(fore, fw=fw, u=u, Om=Om, bd=bd, Wd=Wd, W=W, e_l=e_l, e_w=e_w):
            ax, c = (ls - u, fw) if fore else (ls, 0 * fw)
            w = f @ W
            p = g + ax[:, None] * e_l + w[:, None] * e_w
            vel = (Om * np.stack([p[:, 1], -p[:, 0]], axis=1) + bd * (ax[:, None] * e_w - w[:, None] * e_l)
                   + (f @ Wd)[:, None] * e_w - (c @ Wd)[:, None] * e_l)
            momentum = m * simpson(vel, x=ls, axis=0) + MT * vel[-1]  # the tip is the point l = L
            sq = m * simpson(np.sum(vel**2, axis=1), x=ls) + MT * vel[-1] @ vel[-1]
            return 0.5 * (sq - momentum @ momentum / M_s)

        expected = energy(True) - energy(False)
        assert abs(expected) > 1e-6 * abs(energy(False))  # a real foreshortening effect
        assert 0.5 * nu @ dyn.foreshortening_inertia(q) @ nu == pytest.approx(expected, rel=1e-9)


def test_foreshortening_inertia_is_batched_and_complex_step_exact():
    # Batched (..., N + 2) -> (..., N + 3, N + 3), the same values as one at a time (to the round-off of a
    # different summation order in the matrix products, a few eps of the largest entry), and analytic: it
    # is a polynomial of degree 4 in W, so the Richardson combination (4 D(h) - D(2h)) / 3 of central
    # differences is exact but for round-off, ~eps max|dM| / h; the complex step must match it.
    dyn = BoomDynamics(NOMINAL, n_modes=6, basis="cantilever-tip")
    rng = np.random.default_rng(5)
    nq = dyn.n_q
    q = dyn.operating_point.q + np.r_[0.3, 0.2, 1e-3 * rng.normal(size=nq - 2) / np.arange(1, nq - 1) ** 2]
    batch = q + 1e-4 * rng.normal(size=(2, 3, nq))
    M = dyn.inertia_matrix(batch)
    assert M.shape == (2, 3, nq + 1, nq + 1)
    for idx in np.ndindex(2, 3):
        single = dyn.inertia_matrix(batch[idx])
        np.testing.assert_allclose(M[idx], single, rtol=0, atol=8 * np.finfo(float).eps * np.abs(single).max())
    for j in range(2, nq):
        e = np.eye(nq)[j]
        h = 1e-2 * abs(q[j])

        def D(s, e=e):
            return (dyn.foreshortening_inertia(q + s * e) - dyn.foreshortening_inertia(q - s * e)) / (2 * s)

        richardson = (4 * D(h) - D(2 * h)) / 3
        cs = dyn.foreshortening_inertia(q + 1e-30j * e).imag / 1e-30
        bound = 100 * np.finfo(float).eps * np.abs(dyn.foreshortening_inertia(q + 2 * h * e)).max() / h
        assert np.abs(cs - richardson).max() <= bound, j
        assert np.abs(cs).max() > 1e3 * bound


# --- gravity-gradient potential against point masses -------------------------------------------
def test_gravity_gradient_gradient_matches_a_direct_sum_over_the_masses():
    # V = w0^2 / 2 sum m (|r|^2 - 3 (r . e)^2) (second-order tidal potential, Hughes ch. 8) summed
    # over a quadrature of the foreshortened boom (l -> l - 1/2 int w'^2), the tip and four point
    # masses that reproduce the vehicle's in-plane second moments; its gradient by central
    # differences against the model's, at a bent, tilted configuration.
    config = dataclasses.replace(
        NOMINAL, orbit=Orbit(1e-3), vehicle=dataclasses.replace(NOMINAL.vehicle, yaw_inertia=3000.0)
    )
    n = 4
    dyn = BoomDynamics(config, n_modes=n, basis="pin-free")
    modes = beam.mode_set("pinned-free", n)
    v = config.vehicle
    S_xx = (v.pitch_inertia - v.roll_minus_yaw) / 2
    S_zz = (v.pitch_inertia + v.roll_minus_yaw) / 2
    a, c = math.sqrt(S_xx / v.mass * 2), math.sqrt(S_zz / v.mass * 2)
    vehicle_points = np.array([[a, 0], [-a, 0], [0, c], [0, -c]])

    def potential(q):
        ls, ws, e_l, e_w, L, m, MT, _ = _points(config, q)
        W = q[2:]
        w = modes.shapes(ls / L).T @ W
        slope = (modes.shapes(ls / L, 1).T @ W) / L
        # foreshortening u(l) = 1/2 int_0^l w'^2, by cumulative quadrature on a fine grid
        fine = np.linspace(0, L, 20001)
        sl = (modes.shapes(fine / L, 1).T @ W) / L
        u_fine = np.concatenate([[0], np.cumsum(0.5 * (sl[1:] ** 2 + sl[:-1] ** 2) / 2 * np.diff(fine))])
        u = np.interp(ls, fine, u_fine)
        g = np.array(v.gimbal_offset)
        pts = np.concatenate([g + (ls - u)[:, None] * e_l + w[:, None] * e_w,
                              [g + (L - u_fine[-1]) * e_l + W.sum() * e_w], vehicle_points])
        mass = np.concatenate([m * ws, [MT], np.full(4, v.mass / 4)])
        r = pts - mass @ pts / mass.sum()
        e = np.array([-np.sin(q[0]), np.cos(q[0])])
        del slope
        return 0.5 * config.orbit.rate**2 * np.sum(mass * (np.sum(r**2, axis=1) - 3 * (r @ e) ** 2))

    q = np.array([0.3, -0.4, 0.05, -0.02, 0.01, 0.004])
    grad = dyn.potential_gradient(q)[: n + 2] - np.r_[0, 0, dyn.modes.stiffness @ q[2:]]
    h = 1e-5
    numeric = np.array([(potential(q + h * e) - potential(q - h * e)) / (2 * h) for e in np.eye(n + 2)])
    # agreement to the quadrature of u and the O(W^3) terms the model drops (|W| / L ~ 1e-3)
    np.testing.assert_allclose(grad, numeric, rtol=2e-5, atol=1e-7 * np.abs(numeric).max())


def test_geometric_stiffness_is_that_of_the_orbital_tension():
    # Boom along the local vertical (g1 = 0): the tidal field pulls every mass outward with
    # 3 w0^2 r (r from the composite mass centre: 2 w0^2 gravity gradient + w0^2 centrifugal), so the
    # boom carries the tension P(s) = 3 w0^2 int_s^L r dm, whose geometric stiffness is
    # int P(s) f_i' f_j' ds (e.g. Przemieniecki, Theory of Matrix Structural Analysis, sec. 15).
    # The foreshortening must add exactly that to the linear modal stiffness.
    c = dataclasses.replace(
        NOMINAL, orbit=Orbit(1e-3), vehicle=dataclasses.replace(NOMINAL.vehicle, gimbal_offset=(0.0, 1.524))
    )
    n = 5
    on = BoomDynamics(c, n_modes=n, basis="cantilever-tip").linear_mechanics.K[2 : n + 2, 2 : n + 2]
    off = BoomDynamics(c, n_modes=n, basis="cantilever-tip", foreshortening=False)
    off = off.linear_mechanics.K[2 : n + 2, 2 : n + 2]
    L, m, MT, g2 = c.boom.length, c.boom.mass_per_length, c.tip.mass, 1.524
    M_s = c.total_mass
    z_cm = ((m * L + MT) * g2 + m * L**2 / 2 + MT * L) / M_s  # along the boom, from the vehicle centre
    s = np.linspace(0, L, 40001)
    r_out = m * ((g2 - z_cm) * (L - s) + (L**2 - s**2) / 2) + MT * (g2 + L - z_cm)  # int_s^L r dm
    P = 3 * c.orbit.rate**2 * r_out
    slope = beam.mode_set("clamped-free", n, c.tip_mass_ratio).shapes(s / L, 1) / L
    integrand = slope[:, None, :] * slope[None, :, :] * P
    expected = np.sum(0.5 * (integrand[..., 1:] + integrand[..., :-1]) * np.diff(s), axis=-1)
    np.testing.assert_allclose(on - off, expected, rtol=1e-6, atol=1e-6 * np.abs(expected).max())


# --- generalised forces -------------------------------------------------------------------------
def test_thrust_forces_match_the_paper_eq_7():
    # Eq. (7a): Q_theta = F_J M2 L [cos(theta) - cos(theta + beta)], (7b): Q_beta = -F_J M2 L
    # cos(theta + beta), with M2 L = (M_T + M_u / 2) L / M_s and the jet at the mass centre of the
    # straight boom at beta = 0.  (Eq. 7c, the modal forces, keeps only the tip mass's share of
    # int f dm; ours keeps the boom's too: checked by the virtual-work test below.)
    dyn = BoomDynamics(NOMINAL, n_modes=3, basis="pin-free")
    c = NOMINAL
    M2L = (c.tip.mass + c.boom.mass / 2) * c.boom.length / c.total_mass
    for theta, beta in ((0.0, 0.0), (0.3, -0.2), (-1.0, 2.0)):
        Q = dyn.generalized_forces(np.r_[theta, beta, 0, 0, 0], np.array([0, 0, 2.0, 0]))
        assert Q[0] == pytest.approx(2.0 * M2L * (math.cos(theta) - math.cos(theta + beta)), abs=1e-12)
        assert Q[1] == pytest.approx(-2.0 * M2L * math.cos(theta + beta), rel=1e-12)


def test_disturbance_and_thrust_forces_equal_their_virtual_work():
    # Q_k = sum F . d(r - r_cm)/dq_k for the uniform boom load (moment T_D about the joint) and
    # the thrust at the jet, with r - r_cm from the independent kinematics (W = 0, any angles).
    c = NOMINAL
    n = 4
    dyn = BoomDynamics(c, n_modes=n, basis="cantilever-tip")
    modes = beam.mode_set("clamped-free", n, c.tip_mass_ratio)
    rng = np.random.default_rng(3)
    q = np.r_[rng.uniform(-1, 1, 2), np.zeros(n)]
    ls, ws, e_l, e_w, L, m, MT, v = _points(c, q)
    g = np.array(v.gimbal_offset)
    f = modes.shapes(ls / L).T
    M_s = c.total_mass
    r_cm = (m * ws @ (g + ls[:, None] * e_l) + MT * (g + L * e_l)) / M_s

    def J(r):
        return np.stack([r[..., 1], -r[..., 0]], axis=-1)

    # d r / d q_k for every boom point (vehicle axes), minus the mass centre's
    def dr(points, shapes, tip_shape):
        d = [J(points - r_cm), ls[:, None] * e_w if points.ndim > 1 else L * e_w]
        d_cm = [np.zeros(2), (m * ws @ (ls[:, None] * e_w) + MT * L * e_w) / M_s]
        for k in range(n):
            d.append((shapes[:, k, None] if points.ndim > 1 else tip_shape[k]) * e_w)
            d_cm.append((m * ws @ f[:, k] + MT) * e_w / M_s)
        return [a - b for a, b in zip(d, d_cm, strict=True)]

    T_D = 0.7
    load = 2 * T_D / L**2 * (m * ws / m)  # force per quadrature weight
    boom_d = dr(g + ls[:, None] * e_l, f, None)
    Q_ref = np.array([np.sum(load[:, None] * e_w * d) for d in boom_d])
    Q = dyn.generalized_forces(q, np.array([0, 0, 0, T_D]))[: n + 2]
    np.testing.assert_allclose(Q, Q_ref, rtol=1e-10, atol=1e-12 * np.abs(Q_ref).max())
    # thrust: direction along the orbit-frame x axis, jet fixed at the mass centre of beta = 0
    F_J = 1.5
    along = np.array([math.cos(q[0]), math.sin(q[0])])
    jet = (c.boom.mass * g + c.tip.mass * g + (c.boom.mass / 2 + c.tip.mass) * L * np.array([0, 1])) / M_s
    ones = np.ones(n)
    d_jet = [J(jet - r_cm)] + [-d for d in dr(g + L * e_l, None, ones)[1:]]
    d_jet[1] = -(m * ws @ (ls[:, None] * e_w) + MT * L * e_w) / M_s
    for k in range(n):
        d_jet[2 + k] = -(m * ws @ f[:, k] + MT) * e_w / M_s
    Q_ref = np.array([F_J * along @ d for d in d_jet])
    Q = dyn.generalized_forces(q, np.array([0, 0, F_J, 0]))[: n + 2]
    np.testing.assert_allclose(Q, Q_ref, rtol=1e-10, atol=1e-12 * np.abs(Q_ref).max())


def test_gimbal_torque_does_virtual_work_on_the_gimbal_angle_only():
    dyn = BoomDynamics(NOMINAL, n_modes=5, basis="pin-free")
    Q = dyn.generalized_forces(np.zeros(7), np.array([1.0, 0, 0, 0]))
    np.testing.assert_array_equal(Q[:2], [0.0, 1.0])
    np.testing.assert_array_equal(Q[2:7], dyn.modes.root_slope)
    assert Q[7] == 0.0
    Q = dyn.generalized_forces(np.zeros(7), np.array([0, 2.0, 0, 0]))
    np.testing.assert_array_equal(Q, np.r_[np.zeros(7), 2.0])


# --- conservation -------------------------------------------------------------------------------
def _integrals(dyn, x):
    nq = dyn.n_q
    q = x[:nq]
    qd = np.concatenate([x[nq : 2 * nq], x[2 * nq :]])
    nu = qd.copy()
    nu[0] += dyn.omega0
    M = dyn.inertia_matrix(q)  # the mass matrix, plus the foreshortening's inertia when it is on
    T = 0.5 * nu @ M @ nu
    V = 0.5 * q[2:] @ dyn.modes.stiffness @ q[2:]
    if dyn.omega0:
        S, _ = dyn._second_moment(q)
        e = np.array([-np.sin(q[0]), np.cos(q[0])])
        V += 0.5 * dyn.omega0**2 * (np.trace(S) - 3 * e @ S @ e)
    p = M @ nu
    return p @ qd - (T - V), p[0]


def _five_point(f, x, e, h):
    """Derivative of ``f`` at ``x`` along ``e``: the five-point rule, exact for polynomials of degree 4."""
    return (-f(x + 2 * h * e) + 8 * f(x + h * e) - 8 * f(x - h * e) + f(x - 2 * h * e)) / (12 * h)


@pytest.mark.parametrize("basis", ["cantilever-tip", "pin-free-tip"])
def test_foreshortening_velocity_forces_are_lagranges_of_their_kinetic_energy(basis):
    # Lagrange (Goldstein, ch. 1): the forces of T_r = Omega_b b(W) . W_dot + W_dot^T C(W) W_dot / 2
    # + Omega_b^2 (U_2 - U_0^2 / M_s) / 2 (the rest of foreshortening_inertia) are dT_r/dq - d/dt dT_r/dnu without
    # the nu_dot terms, here by nested five-point differences of T_r built from foreshortening_inertia itself.
    # T_r is of degree 4 in W and 2 in nu, so the rule is exact; what is left is rounding: the nested rules'
    # weights (1.5 a level) on values each within eps |T_r|, over h^2 -- 2.25 eps |T_r| / h^2 in every entry,
    # 1e2 of it allowed (measured 1.5e-14 of the largest force, 1e-11 of the theta and beta rows).
    dyn = BoomDynamics(NOMINAL, n_modes=5, basis=basis)
    n, nq, fm = dyn.n_modes, dyn.n_q, dyn._foreshortening_moments

    def T_r(q, nu):
        F = dyn.foreshortening_inertia(q)
        W, Wd, Ob = q[2:], nu[2 : n + 2], nu[0] + nu[1]
        U0 = 0.5 * W @ fm.C0 @ W
        FF = ((W[fm.pairs[0]] * W[fm.pairs[1]]) @ fm.Q)[fm.unpack]
        return (Ob * F[1, 2 : n + 2] @ Wd + 0.5 * Wd @ F[2 : n + 2, 2 : n + 2] @ Wd
                + 0.5 * Ob**2 * (0.25 * W @ FF @ W - U0**2 / dyn.M_s))

    rng = np.random.default_rng(0)
    q = np.r_[0.3, -0.2, 0.05 * rng.standard_normal(n)]
    nu = np.r_[0.7, -0.4, 0.3 * rng.standard_normal(n), 0.1]
    q_dot = nu[:nq] - np.eye(nq)[0] * dyn.omega0
    h, Eq, En = 1e-2, np.eye(nq), np.eye(n + 3)

    def dT_dnu(qq):
        return np.array([_five_point(lambda v: T_r(qq, v), nu, En[k], h) for k in range(n + 3)])

    Q_ref = -sum(_five_point(dT_dnu, q, Eq[j], h) * q_dot[j] for j in range(nq))
    Q_ref[:nq] += [_five_point(lambda x: T_r(x, nu), q, Eq[k], h) for k in range(nq)]
    Q = dyn._foreshortening_velocity_forces(q[2:], nu[2 : n + 2], np.array(nu[0] + nu[1]))
    assert np.max(np.abs(Q - Q_ref)) <= 1e-10 * np.max(np.abs(Q_ref))  # looser: the bound below is ~5e-12 of it
    # every entry, the theta and beta rows (5.7e-4 of the largest here) included, to the rounding bound
    assert np.all(np.abs(Q - Q_ref) <= 1e2 * 2.25 * np.finfo(float).eps * abs(T_r(q, nu)) / h**2)


@pytest.mark.parametrize("orbit", [0.0, 5e-3])
@pytest.mark.parametrize(("basis", "foreshortening"), [("pin-free", False), ("pin-free", True),
                                                       ("cantilever-tip", True)])
def test_nonlinear_model_conserves_energy_and_momentum(orbit, basis, foreshortening):
    # Unforced, undamped: the Jacobi integral p . q_dot - L (the energy when the orbit is off) is conserved;
    # with the orbit off the attitude is cyclic and p_theta (angular momentum) too.  Large angles: the
    # vehicle tumbles through turns over 20 first-mode periods.  With the foreshortening the kinetic energy
    # is nu^T inertia_matrix nu / 2: conserved only since its velocity forces are complete (before: a drift
    # of 7.4e-6 and 1.7e-4 in the pin-free basis, and the cantilever-tip one, whose W is large here, blew up).
    # Bound: ten times the integrator's rtol, or the accelerations' own rounding, eps cond(M) (the solve of
    # M nu_dot = f is backward stable), whichever is larger: 1.4e-10 pin-free, 2.9e-9 cantilever-tip (cond 1.3e7;
    # its drift is that floor, not the integrator's: the same at rtol 1e-12 and 1e-13, and it moved from 2.5e-11
    # to 4.8e-11 with a rounding-level change of the forces).  Measured 1e-16 to 7e-15 pin-free, 2.1e-12 and
    # 4.8e-11 cantilever-tip; the missing forces gave 7.4e-6 and more.
    config = scaled(NOMINAL, orbit=orbit, damping=0.0)
    dyn = BoomDynamics(config, n_modes=2, basis=basis, foreshortening=foreshortening)
    nq = dyn.n_q
    x0 = np.zeros(dyn.n_states)
    x0[:nq] = [0.2, 0.3, 0.5, -0.1]
    x0[nq : 2 * nq] = [0.01, 0.02, 0.05, -0.01]
    x0[-1] = 0.3
    h0, p0 = _integrals(dyn, x0)
    t_end = 20 / 0.0136
    sol = solve_ivp(lambda t, x: dyn.rhs(x, np.zeros(4)), (0, t_end), x0, method="DOP853", rtol=1e-11, atol=1e-13)
    assert sol.success and abs(sol.y[0, -1] - x0[0]) > math.pi  # large motion indeed
    h1, p1 = _integrals(dyn, sol.y[:, -1])
    bound = max(1e-10, np.finfo(float).eps * np.linalg.cond(dyn.inertia_matrix(x0[:nq])))
    assert abs(h1 - h0) <= bound * abs(h0)
    if orbit == 0.0:
        assert abs(p1 - p0) <= bound * abs(p0)


# --- frequencies against the referee and the classical boom ------------------------------------
@pytest.fixture(scope="module")
def referee():
    return fem.system_frequencies(FREE_SPACE, n_modes=4)


@pytest.mark.parametrize("basis", list(BASES))
def test_frequencies_converge_from_above_to_the_fe_referee(basis, referee):
    # Rayleigh-Ritz with nested shape sets: each frequency is an upper bound that falls with the
    # mode count (to within the referee's own mesh error, ~1e-10).
    previous_r = previous_a = None
    for n in (1, 2, 4, 8, 12, 16):
        dyn = BoomDynamics(FREE_SPACE, n_modes=n, basis=basis)
        k = min(n, 4)
        err_r = modal_frequencies(dyn, "free").flexible[:k] / referee.free[:k] - 1
        err_a = modal_frequencies(dyn, "locked").flexible[:k] / referee.locked[:k] - 1
        assert np.all(err_r > -3e-10) and np.all(err_a > -3e-10)
        if previous_r is not None:
            assert np.all(err_r[: len(previous_r)] <= previous_r + 3e-10)
            assert np.all(err_a[: len(previous_a)] <= previous_a + 3e-10)
        previous_r, previous_a = err_r, err_a


def test_default_model_matches_the_referee_to_1e6(referee):
    # the default (16 cantilever-tip modes): its first four poles and zeros; 16 pin-free-tip modes have
    # every pole converged (test_every_pole_of_the_pin_free_tip_model_is_converged) but not the zeros
    model = rb.BoomModel(FREE_SPACE)
    np.testing.assert_allclose(model.resonances().flexible[:4], referee.free, rtol=1e-6)
    np.testing.assert_allclose(model.antiresonances().flexible[:4], referee.locked, rtol=1e-6)
    pin_free = rb.BoomModel(FREE_SPACE, n_modes=16, basis="pin-free-tip")
    np.testing.assert_allclose(pin_free.resonances().flexible[:4], referee.free, rtol=1e-6)


def gimbal_rate_residues(dyn):
    """Undamped gimbal-free modes (orbit off) and the residue of ``eps_dot / T_B`` at each,
    ``(c . w_k)^2`` with ``w_k`` mass-normalised on the momentum-free subspace and ``c`` the gimbal
    angle's row there (collocated: the torque's generalised force is the same row)."""
    from reactionboom.gyroscopic import flexible_modes
    from reactionboom.model import reduced_mechanics

    M, _, K, _ = reduced_mechanics(dyn, "free", damped=False)
    omega, w, _ = flexible_modes(M, K[2:, 2:], n_rigid=2)
    c = dyn.modes.root_slope - np.linalg.solve(M[:2, :2], M[:2, 2:])[1]
    return omega, (c @ w) ** 2


def test_every_boom_mode_of_the_default_model_is_converged():
    """Issue 12, item 2: every gimbal-free mode the default model exposes as a boom mode within 1e-4 of the
    FE referee in frequency and 1e-2 in gimbal-rate residue (the referee's residue: its mass-normalised
    shape's root rotation relative to the vehicle, squared).  The default (21 pin-free-tip-residual shapes):
    modes 1-20, measured 6.4e-8 and 1.1e-5; its 21st is the residual shape's own resonance (twice the
    referee's 21st mode, with a residue of about a hundred times its: the flexibility of every mode left
    out), labelled by ``reactionboom modes`` and not a boom mode.  16 pin-free-tip shapes: all 16 (2.6e-8,
    3.0e-5).  The default until 2026-12-18, 16 cantilever-tip shapes, put its top mode 74 % high with a
    residue 51 times too large."""
    omega_fe, shapes, (_, _, _, names) = fem.natural_modes(FREE_SPACE, "free", n_modes=rb.DEFAULT_N_MODES)
    residue_fe = (shapes[names.index("psi0")] - shapes[names.index("theta")]) ** 2
    omega, residue = gimbal_rate_residues(rb.BoomModel(FREE_SPACE).dynamics)
    assert rb.DEFAULT_BASIS == "pin-free-tip-residual" and len(omega) == rb.DEFAULT_N_MODES
    np.testing.assert_allclose(omega[:-1], omega_fe[:-1], rtol=1e-4)
    np.testing.assert_allclose(residue[:-1], residue_fe[:-1], rtol=1e-2)
    assert omega[-1] > omega_fe[-1] and residue[-1] > residue_fe[-1]  # the residual: above, and lumped
    omega, residue = gimbal_rate_residues(rb.BoomModel(FREE_SPACE, n_modes=16, basis="pin-free-tip").dynamics)
    np.testing.assert_allclose(omega, omega_fe[:16], rtol=1e-4)
    np.testing.assert_allclose(residue, residue_fe[:16], rtol=1e-2)
    omega, residue = gimbal_rate_residues(BoomDynamics(FREE_SPACE, n_modes=16, basis="cantilever-tip"))
    assert omega[-1] / omega_fe[15] - 1 > 0.7 and residue[-1] / residue_fe[15] > 40


def test_tip_mass_bases_beat_the_uniform_ones(referee):
    # The basis question answered with numbers: at 8 modes the cantilever-with-tip shapes give the
    # antiresonances, and the pinned-free-with-tip shapes the resonances, orders of magnitude closer
    # to the referee than the paper's uniform pin-free shapes.
    def errors(basis, gimbal, ref):
        dyn = BoomDynamics(FREE_SPACE, n_modes=8, basis=basis)
        return np.abs(modal_frequencies(dyn, gimbal).flexible[:4] / ref - 1)

    pin_free = errors("pin-free", "locked", referee.locked)
    assert np.all(errors("cantilever-tip", "locked", referee.locked) < 1e-3 * pin_free)
    assert np.all(errors("pin-free-tip", "free", referee.free) < 1e-3 * errors("pin-free", "free", referee.free))


def test_infinite_vehicle_gives_the_classical_fixed_pivot_boom():
    # The paper's check: vehicle mass and inertia made very large, the antiresonances approach the
    # clamped-free and the resonances the pinned-free boom-with-tip frequencies.
    c = FREE_SPACE
    classical = {
        bc: beam.natural_frequencies(bc, 4, length=c.boom.length, mass_per_length=c.boom.mass_per_length,
                                     EI=c.boom.EI, tip_mass=c.tip.mass)
        for bc in ("pinned-free", "clamped-free")
    }
    gaps = []
    for factor in (1e3, 1e6, 1e9):
        big = scaled(c, vehicle=factor)
        anti = modal_frequencies(BoomDynamics(big, n_modes=12, basis="cantilever-tip"), "locked").flexible[:4]
        res = modal_frequencies(BoomDynamics(big, n_modes=12, basis="pin-free-tip"), "free").flexible[:4]
        gaps.append((anti / classical["clamped-free"] - 1, res / classical["pinned-free"] - 1))
    # the finite-inertia gap is positive (the antiresonances sit above the cantilever's) and closes
    # in proportion to 1 / factor
    for (a1, r1), (a2, r2) in itertools.pairwise(gaps):
        assert np.all(a1 > 0) and np.all(a2 < 2e-3 * a1 + 1e-11)
        assert np.all(r2 < 2e-3 * np.abs(r1) + 1e-11)
    assert np.all(np.abs(gaps[-1][0]) < 1e-8) and np.all(np.abs(gaps[-1][1]) < 1e-8)


def test_locked_libration_matches_the_rigid_body_formula():
    # Stiff boom: the locked satellite librates as one rigid body, omega^2 = 3 w0^2 (I_x - I_z)/I_y,
    # with the inertias about the composite mass centre in the equilibrium attitude (the principal
    # axis along the local vertical), computed here from the point masses.
    config = scaled(NOMINAL, modulus=1e8)
    dyn = BoomDynamics(config, n_modes=4, basis="cantilever-tip")
    c, v = config, config.vehicle
    L, m, MT, MF = c.boom.length, c.boom.mass_per_length, c.tip.mass, v.mass
    g = np.array(v.gimbal_offset)
    # boom as a rod from g along +z, tip at g + L z; vehicle second moments (roll = yaw: isotropic)
    M_s = MF + m * L + MT
    rod_first = m * L * (g + np.array([0, L / 2]))
    cm = (rod_first + MT * (g + np.array([0, L]))) / M_s
    S = np.diag([v.pitch_inertia / 2, v.pitch_inertia / 2]) + MF * np.outer(cm, cm)
    rod = m * L * (np.outer(g - cm, g - cm)) + m * L**2 / 2 * (np.outer(g - cm, [0, 1]) + np.outer([0, 1], g - cm))
    rod += m * L**3 / 3 * np.outer([0, 1], [0, 1])
    r_tip = g + np.array([0.0, L]) - cm
    tip = MT * np.outer(r_tip, r_tip)
    S += rod + tip
    principal = np.linalg.eigvalsh(S)  # in-plane principal second moments
    omega = math.sqrt(3 * (principal[1] - principal[0]) / principal.sum()) * c.orbit.rate
    lib = modal_frequencies(dyn, "locked").librations
    assert lib[0] == pytest.approx(omega, rel=1e-9)


# --- collocation ---------------------------------------------------------------------------------
@pytest.mark.parametrize("basis", list(BASES))
def test_gimbal_rate_and_torque_are_collocated(basis):
    # Structurally: the generalised force of a unit T_B is the gradient of eps, which is also the
    # velocity map of eps_dot; in state space B[:, T_B] = [0; M^-1 b] and C[eps_dot] = [0, b^T, 0].
    model = rb.BoomModel(NOMINAL, n_modes=6, basis=basis)
    dyn = model.dynamics
    nq = dyn.n_q
    b = dyn.linear_mechanics.B[:, 0]
    C = dyn.output_matrix
    np.testing.assert_allclose(b[:nq], C[2, :nq], rtol=1e-14, atol=0)  # d eps / d q (b by complex step)
    assert b[nq] == 0.0
    np.testing.assert_array_equal(C[3, nq : 2 * nq], C[2, :nq])
    assert not np.any(C[3, :nq]) and not np.any(C[2, nq:])
    sys = model.linearize()
    # two solves of the same system agree norm-wise to the solve's bound, eps cond(M) (times 4); an
    # element much smaller than the largest (pin-free-tip-residual: 7.6e-4 against 4.9e2) only to that
    M = dyn.linear_mechanics.M
    x = np.linalg.solve(M, b)
    bound = 4 * np.finfo(float).eps * np.linalg.cond(M) * np.abs(x).max()
    assert np.abs(sys.B[nq:, 0] - x).max() <= bound


@pytest.mark.parametrize(("basis", "orbit"), [(b, o) for b in BASES for o in (0.0, None)])
def test_resonances_and_antiresonances_interlace(basis, orbit):
    config = NOMINAL if orbit is None else FREE_SPACE
    model = rb.BoomModel(config, n_modes=6, basis=basis)
    res, anti = model.resonances(), model.antiresonances()
    poles = np.concatenate([res.librations, res.flexible])
    zeros = np.concatenate([anti.librations, anti.flexible])
    if orbit is None:  # librations: p, z, p, then z1 < p1 < z2 < ...
        merged = [poles[0], zeros[0], poles[1]]
        poles, zeros = poles[2:], zeros[1:]
    else:
        merged = []
    for z, p in zip(zeros, poles, strict=True):
        merged += [z, p]
    assert np.all(np.diff(merged) > 0)


# --- linear model, poles and zeros in state space ----------------------------------------------
def test_control_linearize_of_the_nonlinear_model_agrees():
    model = rb.BoomModel(NOMINAL, n_modes=4, basis="pin-free")
    x0, u0 = model.equilibrium()
    sys = model.linearize()
    # the equilibrium is one: the nonlinear state derivative vanishes there
    assert np.abs(model.nonlinear().dynamics(0, x0, u0)).max() < 1e-15
    import control

    lin = control.linearize(model.nonlinear(), x0, u0)
    assert np.abs(lin.A - sys.A).max() <= 1e-6 * np.abs(sys.A).max()
    assert np.abs(lin.B - sys.B).max() <= 1e-6 * np.abs(sys.B).max()
    np.testing.assert_allclose(lin.C, sys.C, rtol=1e-10, atol=1e-10)  # finite differences of a linear map


def test_labelled_poles_are_the_eigenvalues_of_a():
    import control

    for config in (NOMINAL, FREE_SPACE):
        model = rb.BoomModel(config, n_modes=6, basis="cantilever-tip")
        ours = np.array([p.value for p in model.poles()])
        theirs = control.poles(model.linearize())
        assert len(ours) == len(theirs)
        for s in ours:
            assert np.min(np.abs(theirs - s)) <= 1e-9 * max(abs(s), 1e-6)
        labels = [p.label for p in model.poles()]
        assert labels.count("wheel") == 1
        assert labels.count("rigid") == (4 if config is FREE_SPACE else 0)
        assert sum(label.startswith("flexible") for label in labels) == 12


def test_open_loop_flexible_poles_have_the_configured_damping():
    model = rb.BoomModel(scaled(FREE_SPACE, damping=0.007), n_modes=8, basis="pin-free")
    zetas = [p.damping_ratio for p in model.poles() if p.label.startswith("flexible")]
    np.testing.assert_allclose(zetas, 0.007, rtol=1e-10)


def test_antiresonances_are_the_transmission_zeros_of_the_state_space_model():
    # Rosenbrock pencil of (T_B -> eps_dot): its finite generalised eigenvalues are the zeros.
    import scipy.linalg

    model = rb.BoomModel(scaled(NOMINAL, damping=0.0), n_modes=5, basis="cantilever")
    sys = model.linearize()
    A, B, C = sys.A, sys.B[:, [0]], sys.C[[3], :]
    n = A.shape[0]
    P = np.block([[A, B], [C, np.zeros((1, 1))]])
    E = np.zeros_like(P)
    E[:n, :n] = np.eye(n)
    z = scipy.linalg.eigvals(P, E)
    z = np.sort(np.abs(z[np.isfinite(z)]))
    anti = model.antiresonances()
    expected = np.sort(np.concatenate([anti.librations, anti.flexible]))
    nonzero = z[z > 1e-9]  # the rate output and the free wheel give exact zeros at the origin
    np.testing.assert_allclose(nonzero[::2], expected, rtol=1e-7)


# --- bad input -----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_modes": 4, "basis": "pinned"}, "basis must be one of"),
        ({"n_modes": 0, "basis": "pin-free"}, "n_modes must be a positive integer"),
        ({"n_modes": 2.5, "basis": "pin-free"}, "n_modes must be a positive integer"),
        ({"n_modes": True, "basis": "pin-free"}, "n_modes must be a positive integer"),
        ({"n_modes": 4, "basis": "pin-free", "beta0": float("nan")}, "beta0 must be finite"),
    ],
)
def test_bad_model_options_are_named(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        rb.BoomModel(NOMINAL, **kwargs)


def test_config_must_be_a_config():
    with pytest.raises(ParameterError, match="config must be a reactionboom Config"):
        rb.BoomModel({"boom": 1})


@pytest.mark.parametrize("rate", [NOMINAL.orbit.rate, 1e-2])
def test_orbit_frequencies_match_the_hill_frame_referee(rate):
    # The FE referee in the Hill frame (Coriolis, tidal stiffness, geometric stiffness of the
    # tension: fem.orbit_frequencies, independent of this model) for the boom exactly radial
    # (g1 = 0).  At 1e-2 rad/s the orbit more than doubles the first resonance: a hard test of the
    # gravity-gradient, centrifugal and foreshortening terms.  Tolerances are the bases' measured
    # convergence (the tension at the root makes the clamped shapes converge as N^-5).
    v = NOMINAL.vehicle
    config = dataclasses.replace(
        NOMINAL, orbit=Orbit(rate), vehicle=dataclasses.replace(v, gimbal_offset=(0.0, v.gimbal_offset[1]))
    )
    ref = fem.orbit_frequencies(config, n_modes=4)
    free = modal_frequencies(BoomDynamics(config, n_modes=16, basis="pin-free-tip"), "free")
    locked = modal_frequencies(BoomDynamics(config, n_modes=48, basis="cantilever-tip"), "locked")
    np.testing.assert_allclose(free.librations, ref.librations_free, rtol=1e-12)
    np.testing.assert_allclose(free.flexible[:4], ref.free, rtol=1e-9)
    np.testing.assert_allclose(locked.librations, ref.librations_locked, rtol=1e-8)
    np.testing.assert_allclose(locked.flexible[:4], ref.locked, rtol=3e-8)
