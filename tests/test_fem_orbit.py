"""Tests of the orbit-on finite-element referee, reactionboom.fem.orbit_frequencies.

References cited below:

* Hill, G. W., Researches in the lunar theory, Am. J. Math. 1 (1878) 5; Clohessy, W. H. &
  Wiltshire, R. S., Terminal guidance system for satellite rendezvous, J. Aerospace Sci. 27 (1960)
  653: the linearised motion of a point mass relative to a circular orbit (Hill frame),
  x'' + 2 w0 z' = 0, z'' - 2 w0 x' - 3 w0^2 z = 0 (z radial, x along-track), with in-plane
  eigenvalues 0, 0 (along-track drift) and +-i w0 (the epicycle).
* Kaplan, M. H., Modern Spacecraft Dynamics and Control (Wiley, 1976), ch. 5, and Hughes, P. C.,
  Spacecraft Attitude Dynamics (Wiley, 1986), ch. 8: the rigid body's pitch libration in a
  circular orbit, omega = w0 sqrt(3 (I_x - I_z) / I_y) (x roll / along-track, z yaw / radial).
* Przemieniecki, J. S., Theory of Matrix Structural Analysis (McGraw-Hill, 1968): the geometric
  (initial-stress) stiffness matrix of a beam element under a constant axial force.
* Rayleigh's monotonicity (Courant-Fischer): adding a positive semidefinite stiffness raises
  every eigenvalue of a symmetric definite pencil.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import integrate, linalg

import reactionboom
from reactionboom import fem
from reactionboom.errors import ParameterError
from reactionboom.params import Boom, Orbit, Section

NOMINAL = reactionboom.nominal()
GEO = NOMINAL.orbit.rate  # geosynchronous rate, 7.29e-5 rad/s
FAST = 1e-2  # rad/s: orbital effects on the flexible modes large and easy to see


def radial(config, rate=None):
    """The satellite with g1 = 0 (joint on the boom line through the vehicle's mass centre)."""
    vehicle = dataclasses.replace(config.vehicle, gimbal_offset=(0.0, config.vehicle.gimbal_offset[1]))
    config = dataclasses.replace(config, vehicle=vehicle)
    return config if rate is None else dataclasses.replace(config, orbit=Orbit(rate))


def rigid_boom(config, factor=1e10):
    boom = config.boom
    return dataclasses.replace(config, boom=Boom(boom.length, Section(boom.mass_per_length, boom.EI * factor)))


def with_yaw(config, yaw):
    return dataclasses.replace(config, vehicle=dataclasses.replace(config.vehicle, yaw_inertia=yaw))


def heavy_vehicle(config, factor):
    v = config.vehicle
    return dataclasses.replace(config, vehicle=dataclasses.replace(
        v, mass=v.mass * factor, pitch_inertia=v.pitch_inertia * factor))


RADIAL = radial(NOMINAL)


# --- orbit off ------------------------------------------------------------------------------------
def test_orbit_off_is_system_frequencies():
    """Rate 0: the free-space referee, librations empty (also with g1 != 0: no equilibrium issue)."""
    for config in (dataclasses.replace(NOMINAL, orbit=Orbit(0.0)), radial(NOMINAL, 0.0)):
        result = fem.orbit_frequencies(config, n_elements=40, n_modes=8)
        reference = fem.system_frequencies(config, n_elements=40, n_modes=8)
        np.testing.assert_allclose(result.free, reference.free, rtol=1e-12, atol=0)
        np.testing.assert_allclose(result.locked, reference.locked, rtol=1e-12, atol=0)
        assert result.librations_free.shape == result.librations_locked.shape == (0,)
        assert result.n_elements == 40


def test_small_rate_tends_to_free_space():
    """Through the orbit path itself (not the rate-0 shortcut): at w0 = 1e-9 rad/s the flexible
    frequencies are the free-space ones to ~1e-14 (the orbital change is ~(w0 / omega)^2; measured
    <= 3.4e-14), and the librations scale as w0 (rigid-body gravity gradient)."""
    off = fem.system_frequencies(RADIAL, n_elements=40, n_modes=6)
    tiny = fem.orbit_frequencies(radial(NOMINAL, 1e-9), n_elements=40, n_modes=6)
    small = fem.orbit_frequencies(radial(NOMINAL, 1e-7), n_elements=40, n_modes=6)
    np.testing.assert_allclose(tiny.free, off.free, rtol=1e-12)
    np.testing.assert_allclose(tiny.locked, off.locked, rtol=1e-12)
    np.testing.assert_allclose(tiny.librations_free / 1e-9, small.librations_free / 1e-7, rtol=1e-9)
    np.testing.assert_allclose(tiny.librations_locked / 1e-9, small.librations_locked / 1e-7, rtol=1e-9)


# --- element geometric stiffness and the tension ----------------------------------------------------
def test_geometric_stiffness_matches_przemieniecki_and_quadrature():
    p, h = 2.7, 0.8
    textbook = p / (30 * h) * np.array([[36, 3 * h, -36, 3 * h], [3 * h, 4 * h**2, -3 * h, -h**2],
                                        [-36, -3 * h, 36, -3 * h], [3 * h, -h**2, -3 * h, 4 * h**2]])
    np.testing.assert_allclose(fem.element_geometric_stiffness(p, h), textbook, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(fem.element_geometric_stiffness(lambda x: p + 0 * x, h), textbook,
                               rtol=1e-14, atol=1e-15)

    # Quadratic tension (the orbit's): against adaptive quadrature of P N_i' N_j'.
    def force(x):
        return 1.0 + 0.7 * x - 0.4 * x**2

    def slopes(x):  # dN/dx of the Hermite cubics, written out independently
        xi = x / h
        return np.array([(-6 * xi + 6 * xi**2) / h, 1 - 4 * xi + 3 * xi**2,
                         (6 * xi - 6 * xi**2) / h, -2 * xi + 3 * xi**2])

    def entry(i, j):
        return integrate.quad(lambda x: force(x) * slopes(x)[i] * slopes(x)[j], 0, h,
                              epsabs=0, epsrel=1e-13)[0]

    expected = np.array([[entry(i, j) for j in range(4)] for i in range(4)])
    np.testing.assert_allclose(fem.element_geometric_stiffness(force, h), expected, rtol=1e-13, atol=1e-15)
    # a rigid translation carries no geometric energy; a rigid rotation int P
    k = fem.element_geometric_stiffness(force, h)
    np.testing.assert_allclose(k @ [1, 0, 1, 0], 0, atol=1e-15)
    rotation = np.array([0, 1, h, 1])
    assert rotation @ k @ rotation == pytest.approx(integrate.quad(force, 0, h)[0], rel=1e-14)


@pytest.mark.parametrize("rate", [GEO, FAST])
def test_tension_is_the_outboard_tidal_pull(rate):
    c = radial(NOMINAL, rate)
    eq = fem.orbit_equilibrium(c)
    m, L, mt, mv, g2 = c.boom.mass_per_length, c.boom.length, c.tip.mass, c.vehicle.mass, c.vehicle.gimbal_offset[1]
    # the composite mass centre is the origin: the first moments cancel
    first_moment = mv * eq.vehicle_radius + m * L * (eq.joint_radius + L / 2) + mt * (eq.joint_radius + L)
    assert abs(first_moment) < 1e-13 * c.total_mass * L
    assert eq.joint_radius == pytest.approx(eq.vehicle_radius + g2, rel=1e-15)
    assert eq.vehicle_radius < 0 < eq.joint_radius  # nominal: the mass centre lies between them
    s = np.array([0.0, 3.1, 20.0, L])
    direct = [3 * rate**2 * (integrate.quad(lambda t: m * (eq.joint_radius + t), si, L)[0]
                             + mt * (eq.joint_radius + L)) for si in s]
    np.testing.assert_allclose(fem.boom_tension(c, s), direct, rtol=1e-13)
    assert fem.boom_tension(c, 0.0) == pytest.approx(-3 * rate**2 * mv * eq.vehicle_radius, rel=1e-13)
    assert eq.root_tension == pytest.approx(fem.boom_tension(c, 0.0), rel=1e-15)
    assert eq.pitch_stiffness == pytest.approx(eq.root_tension * g2, rel=1e-15)  # roll = yaw
    yawed = with_yaw(c, 3000.0)
    assert fem.orbit_equilibrium(yawed).pitch_stiffness == pytest.approx(
        eq.root_tension * g2 + 3 * rate**2 * (c.vehicle.roll_inertia - 3000.0), rel=1e-14)


def boom_field(config, q, names, n):
    """Transverse (along-track) displacement and slope of the boom at Gauss points, from the
    nodal DOFs by Hermite interpolation (root node: the joint, v_0 = ux + g2 theta; psi_0 = the
    free root rotation, or theta when locked).  Returns (s, weights, v, v')."""
    d = dict(zip(names, q, strict=True))
    g2 = config.vehicle.gimbal_offset[1]
    nodes = np.concatenate([[d["ux"] + g2 * d["theta"], d.get("psi0", d["theta"])], q[-2 * n:]])
    h = config.boom.length / n
    x, w = np.polynomial.legendre.leggauss(5)
    xi, w = (x + 1) / 2, w / 2 * h
    shape = np.array([1 - 3 * xi**2 + 2 * xi**3, h * (xi - 2 * xi**2 + xi**3), 3 * xi**2 - 2 * xi**3,
                      h * (xi**3 - xi**2)])
    slope = np.array([(-6 * xi + 6 * xi**2) / h, 1 - 4 * xi + 3 * xi**2, (6 * xi - 6 * xi**2) / h,
                      3 * xi**2 - 2 * xi])
    s, weights, v, dv = [], [], [], []
    for e in range(n):
        local = nodes[2 * e: 2 * e + 4]
        s.append((e + xi) * h)
        weights.append(w)
        v.append(local @ shape)
        dv.append(local @ slope)
    return (np.concatenate(s), np.concatenate(weights), np.concatenate(v), np.concatenate(dv),
            nodes[-2])


@pytest.mark.parametrize("gimbal", ["free", "locked"])
def test_orbital_stiffness_is_the_second_order_potential(gimbal):
    """For random configurations q, q^T (K_orbit - K_free space) q equals, by quadrature of the
    continuum expression, int P v'^2 ds + (P(0) g2 + 3 w0^2 (roll - yaw)) theta^2
    - 3 w0^2 M_s uz^2 (module docstring, section Orbit)."""
    c, n = with_yaw(radial(NOMINAL, FAST), 3000.0), 5
    _, _, stiffness, _, _, names = fem.assemble_orbit(c, n_elements=n, gimbal=gimbal)
    free_space = fem.assemble(c, n_elements=n, gimbal=gimbal).stiffness
    eq = fem.orbit_equilibrium(c)
    for q in np.random.default_rng(3).standard_normal((3, len(names))):
        d = dict(zip(names, q, strict=True))
        s, w, _, dv, _ = boom_field(c, q, names, n)
        expected = (w * fem.boom_tension(c, s)) @ dv**2 + eq.pitch_stiffness * d["theta"] ** 2 \
            - 3 * FAST**2 * c.total_mass * d["uz"] ** 2
        assert q @ (stiffness - free_space) @ q == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("gimbal", ["free", "locked"])
def test_coriolis_matrix_is_the_gyroscopic_lagrangian(gimbal):
    """p^T (G / 2) q = w0 sum dm (p_x q_z - p_z q_x) for random p, q (x along-track, z radial):
    the boom and tip move radially with uz and along-track with the transverse field, the
    vehicle's mass centre with (ux, uz); its rotation contributes nothing."""
    c, n = radial(NOMINAL, FAST), 5
    _, gyro, _, _, _, names = fem.assemble_orbit(c, n_elements=n, gimbal=gimbal)
    m, mt, mv = c.boom.mass_per_length, c.tip.mass, c.vehicle.mass
    p, q = np.random.default_rng(4).standard_normal((2, len(names)))

    def along_track_momentum(u):
        _, w, v, _, tip = boom_field(c, u, names, n)
        return m * (w @ v) + mt * tip + mv * u[names.index("ux")]

    uz = names.index("uz")
    expected = FAST * (along_track_momentum(p) * q[uz] - p[uz] * along_track_momentum(q))
    assert p @ gyro @ q / 2 == pytest.approx(expected, rel=1e-12)


# --- the mass centre, Coriolis and the eigenvalues ---------------------------------------------------
@pytest.mark.parametrize("gimbal", ["free", "locked"])
@pytest.mark.parametrize("rate", [GEO, FAST])
def test_mass_centre_obeys_hill_and_decouples(gimbal, rate):
    """On the translations the model is Clohessy-Wiltshire for the total mass; K N_t and G N_t
    lie in span(M N_t), so the motion of the composite mass centre separates exactly."""
    c = radial(NOMINAL, rate)
    mass, gyro, stiffness, nt, _, names = fem.assemble_orbit(c, n_elements=6, gimbal=gimbal)
    assert names[:3] == ("ux", "uz", "theta")
    np.testing.assert_array_equal(gyro, -gyro.T)
    np.testing.assert_array_equal(stiffness, stiffness.T)
    total = c.total_mass
    np.testing.assert_allclose(nt.T @ mass @ nt, total * np.eye(2), rtol=1e-13)
    np.testing.assert_allclose(nt.T @ gyro @ nt, 2 * rate * total * np.array([[0, 1], [-1, 0]]),
                               rtol=1e-13, atol=0)
    np.testing.assert_allclose(nt.T @ stiffness @ nt, np.diag([0, -3 * rate**2 * total]),
                               rtol=1e-13, atol=1e-9 * rate**2 * total)
    for matrix in (stiffness, gyro):
        image = matrix @ nt
        mn = mass @ nt
        off = image - mn @ np.linalg.lstsq(mn, image, rcond=None)[0]
        assert np.linalg.norm(off) < 1e-13 * np.linalg.norm(matrix) * np.linalg.norm(nt)
    # Hill's in-plane eigenvalues, s^2 (s^2 + w0^2) = 0: the epicycle at w0, and the drift's
    # Jordan pair at 0, split by sqrt(round-off of K_xx) (measured 5e-6 w0 at geo)
    hill = np.sort(np.abs(fem.gyroscopic_eigenvalues(nt.T @ mass @ nt, nt.T @ gyro @ nt,
                                                     nt.T @ stiffness @ nt)))
    assert np.all(hill[:2] < 1e-4 * rate)
    np.testing.assert_allclose(hill[2:], rate, rtol=1e-9)  # measured 1.6e-11


@pytest.mark.parametrize("gimbal", ["free", "locked"])
def test_no_coriolis_coupling_once_the_mass_centre_is_fixed(gimbal):
    """G != 0 on the whole model, but on the M-orthogonal complement of the translations
    (motionless mass centre, hence no radial motion anywhere) Z^T G Z vanishes."""
    c = radial(NOMINAL, FAST)
    mass, gyro, _, nt, _, names = fem.assemble_orbit(c, n_elements=6, gimbal=gimbal)
    z = linalg.null_space((mass @ nt).T)
    assert np.abs(gyro).max() > 1e-2 * FAST * c.tip.mass
    np.testing.assert_allclose(z[names.index("uz")], 0, atol=1e-14)
    assert np.abs(z.T @ gyro @ z).max() < 1e-14 * np.abs(gyro).max()


@pytest.mark.parametrize("gimbal", ["free", "locked"])
@pytest.mark.parametrize("rate", [GEO, FAST])
def test_gyroscopic_eigenvalues_are_imaginary_and_match_the_reduced_problem(gimbal, rate):
    """The whole undamped gyroscopic system (mass centre included), solved as a dense first-order
    problem: eigenvalues in conjugate pairs on the imaginary axis (real parts at round-off,
    measured <= 4.4e-13 absolute with |lambda| up to 16 rad/s), except the along-track drift, a
    Jordan pair at 0 that round-off splits by ~sqrt(eps) (measured 6e-9 to 2e-8 rad/s).  The rest are
    +-i w0 (the epicycle) and +-i times the librations and flexible frequencies of
    orbit_frequencies (the structurally reduced problem); measured agreement 2.1e-8 (geo, limited
    by the dense first-order solve's eps |A| on the 5.6e-5 rad/s libration) and 2.2e-12 (fast)."""
    n = 6
    c = radial(NOMINAL, rate)
    mass, gyro, stiffness, _, _, _ = fem.assemble_orbit(c, n_elements=n, gimbal=gimbal)
    lam = fem.gyroscopic_eigenvalues(mass, gyro, stiffness)
    assert lam.shape == (2 * mass.shape[0],)
    order = np.argsort(np.abs(lam))
    drift, rest = lam[order[:2]], lam[order[2:]]
    assert np.abs(drift).max() < 1e-3 * rate
    assert np.abs(rest.real).max() < 1e-11
    upper = np.sort(rest[rest.imag > 0].imag)
    lower = np.sort(-rest[rest.imag < 0].imag)
    np.testing.assert_array_equal(upper, lower)  # conjugate pairs
    result = fem.orbit_frequencies(c, n_elements=n)
    librations = result.librations_free if gimbal == "free" else result.librations_locked
    flexible = result.free if gimbal == "free" else result.locked
    expected = np.sort(np.concatenate([librations, flexible, [rate]]))
    np.testing.assert_allclose(upper, expected, rtol=1e-7)


def test_reduced_problem_agrees_with_textbook_stiffness_form():
    """Dense eigh(Z^T K Z, Z^T M Z) on the motionless-mass-centre subspace (coarse mesh, where the
    stiffness form's eps omega_max^2 / omega^2 round-off is still small at w0 = 1e-2)."""
    c = radial(NOMINAL, FAST)
    for gimbal in ("free", "locked"):
        mass, _, stiffness, nt, nr, _ = fem.assemble_orbit(c, n_elements=8, gimbal=gimbal)
        z = linalg.null_space((mass @ nt).T)
        omega = np.sqrt(linalg.eigh(z.T @ stiffness @ z, z.T @ mass @ z, eigvals_only=True))
        result = fem.orbit_frequencies(c, n_elements=8)
        lib = result.librations_free if gimbal == "free" else result.librations_locked
        flex = result.free if gimbal == "free" else result.locked
        assert lib.shape == (nr.shape[1],)
        np.testing.assert_allclose(omega, np.concatenate([lib, flex]), rtol=1e-8)


# --- rigid-body limits --------------------------------------------------------------------------
@pytest.mark.parametrize("rate", [GEO, FAST])
@pytest.mark.parametrize("yaw", [None, 3000.0])
def test_rigid_locked_libration_is_the_classical_pitch_libration(rate, yaw):
    """EI x 1e10, gimbal locked: one rigid body; w0 sqrt(3 (I_x - I_z) / I_y) (Kaplan; Hughes)
    with the composite's inertias about its mass centre.  The boom and tip lie on the yaw axis:
    I_x - I_z = (roll - yaw)_vehicle + sum dm r^2, I_y = I_vehicle + sum dm r^2 (r radial from
    the composite mass centre).  Measured <= 1e-15 (geo) and 1.3e-11 (fast: coupling to the stiff
    boom's first mode, ~(omega_lib / omega_flex)^2)."""
    c = rigid_boom(with_yaw(radial(NOMINAL, rate), yaw))
    eq = fem.orbit_equilibrium(c)
    m, L, mt, mv = c.boom.mass_per_length, c.boom.length, c.tip.mass, c.vehicle.mass
    r_j = eq.joint_radius
    second_moment = mv * eq.vehicle_radius**2 + m * ((r_j + L) ** 3 - r_j**3) / 3 + mt * (r_j + L) ** 2
    ix_minus_iz = c.vehicle.roll_minus_yaw + second_moment
    iy = c.vehicle.pitch_inertia + second_moment
    expected = rate * math.sqrt(3 * ix_minus_iz / iy)
    result = fem.orbit_frequencies(c, n_elements=8, n_modes=2)
    assert result.librations_locked.shape == (1,)
    assert result.librations_locked[0] == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("rate", [GEO, FAST])
@pytest.mark.parametrize("yaw", [None, 3000.0])
def test_rigid_free_librations_are_the_two_body_pendulum(rate, yaw):
    """EI x 1e10, gimbal free: vehicle (angle theta) and rigid boom (angle phi) pinned at the
    joint, mass centre fixed.  Derived here from the *exact* tidal potential, independently of
    the referee's linearisation (foreshortening, joint drop, tension):
    U = -3/2 w0^2 [sum dm (Z - Z_c)^2 + (roll - yaw) cos^2 theta] with Z = g2 cos theta + s cos phi
    along the boom (vehicle centre at 0); U is quadratic in (cos theta, cos phi), so its Hessian
    at 0 is diag(-dU/d cos theta, -dU/d cos phi), taken by an exact central difference.  Kinetic
    energy from the along-track positions x_v + g2 theta + s phi (x_v from the fixed mass centre).
    Measured agreement <= 4e-15."""
    c = rigid_boom(with_yaw(radial(NOMINAL, rate), yaw))
    m, L, mt, mv = c.boom.mass_per_length, c.boom.length, c.tip.mass, c.vehicle.mass
    g2, iv, rmy = c.vehicle.gimbal_offset[1], c.vehicle.pitch_inertia, c.vehicle.roll_minus_yaw
    x, w = np.polynomial.legendre.leggauss(12)
    s, w = (x + 1) / 2 * L, w / 2 * L
    masses = np.concatenate([[mv], m * w, [mt]])
    arm = np.concatenate([[0.0], s, [L]])  # arc length from the joint (vehicle: none)
    on_boom = np.concatenate([[0.0], np.ones(s.size + 1)])

    def potential(cos_theta, cos_phi):
        z = on_boom * (g2 * cos_theta + arm * cos_phi)
        zc = masses @ z / masses.sum()
        return -1.5 * rate**2 * (masses @ (z - zc) ** 2 + rmy * cos_theta**2)

    d = 0.5
    k_theta = -(potential(1 + d, 1) - potential(1 - d, 1)) / (2 * d)
    k_phi = -(potential(1, 1 + d) - potential(1, 1 - d)) / (2 * d)
    # along-track: x = x_v + on_boom (g2 theta + s phi); sum m x = 0 fixes x_v
    coefficients = np.column_stack([on_boom * g2, on_boom * arm])  # per mass, (theta, phi)
    coefficients -= masses @ coefficients / masses.sum()
    kinetic = (coefficients * masses[:, None]).T @ coefficients + np.diag([iv, 0.0])
    expected = np.sqrt(linalg.eigh(np.diag([k_theta, k_phi]), kinetic, eigvals_only=True))
    result = fem.orbit_frequencies(c, n_elements=6, n_modes=2)
    np.testing.assert_allclose(result.librations_free, expected, rtol=1e-12)


@pytest.mark.parametrize("rate", [GEO, FAST])
def test_boom_pendulum_about_the_joint_of_a_massive_vehicle(rate):
    """Gimbal free, rigid boom, vehicle mass and inertia x1e8: the vehicle hardly moves and the
    boom is a compound pendulum about the joint in the tidal field.  With d the joint's radial
    distance from the composite mass centre, a boom swing phi lowers each point at s by
    s phi^2 / 2 against the outward tidal pull 3 w0^2 (d + s) dm:
    omega^2 = 3 w0^2 [m (d L^2/2 + L^3/3) + M_T L (d + L)] / (m L^3/3 + M_T L^2)
    (a point mass on a string of length l: 3 w0^2 (1 + d / l)).  The vehicle's own libration
    falls as 1/sqrt(factor).  Measured 9.1e-11 at x1e8, 9.1e-7 at x1e4: the gap is the vehicle's
    reaction, ~ 1 / factor."""
    gaps = {}
    for factor in (1e4, 1e8):
        c = rigid_boom(heavy_vehicle(radial(NOMINAL, rate), factor))
        m, L, mt, g2 = c.boom.mass_per_length, c.boom.length, c.tip.mass, c.vehicle.gimbal_offset[1]
        d = g2 - (m * L * (g2 + L / 2) + mt * (g2 + L)) / c.total_mass
        expected = rate * math.sqrt(3 * (m * (d * L**2 / 2 + L**3 / 3) + mt * L * (d + L))
                                    / (m * L**3 / 3 + mt * L**2))
        lib = fem.orbit_frequencies(c, n_elements=4, n_modes=2).librations_free
        assert lib[0] < lib[1] / math.sqrt(factor)  # the massive vehicle's own pitch libration
        gaps[factor] = lib[1] / expected - 1
    assert abs(gaps[1e8]) < 1e-9
    assert 0.9e4 < gaps[1e4] / gaps[1e8] < 1.1e4


def test_unstable_radial_equilibrium_is_refused():
    """Yaw inertia 4500 > roll 3823 kg m^2: the vehicle's own pitch stiffness 3 w0^2 (roll - yaw)
    outweighs the root tension's P(0) g2 and the free vehicle is statically unstable (no Coriolis
    coupling is left to stabilise it)."""
    c = with_yaw(radial(NOMINAL, GEO), 4500.0)
    assert fem.orbit_equilibrium(c).pitch_stiffness < 0
    with pytest.raises(ParameterError, match="radial equilibrium is unstable"):
        fem.orbit_frequencies(c, n_elements=6)


# --- the nominal satellite -----------------------------------------------------------------------
@pytest.mark.parametrize("rate", [GEO, FAST])
def test_nominal_mesh_convergence(rate):
    """Successive differences of the first 4 free and locked flexible frequencies fall by 16 per
    halving (Hermite elements, h^4; observed 4.0).  A libration well below the flexible modes is a
    near-rigid motion, which Hermite elements represent exactly: mesh-independent to round-off
    (measured <= 2.5e-13 between 20 and 80 elements).  At 1e-2 rad/s the locked libration
    (0.0149 rad/s) sits next to the first locked flexible mode (0.0238 rad/s) and mixes with it, so
    it converges as h^4 like a flexible mode (change 7.7e-7 from 20 to 1280 elements)."""
    c = radial(NOMINAL, rate)
    runs = [fem.orbit_frequencies(c, n_elements=n, n_modes=4) for n in (20, 40, 80)]

    def order_of(values):
        return np.log2(np.abs(values[0] - values[1]) / np.abs(values[1] - values[2]))

    for field in ("free", "locked"):
        order = order_of(np.array([getattr(r, field) for r in runs]))
        assert np.all((order > 3.7) & (order < 4.3)), (field, order)
    rigid_like = ["librations_free"] + (["librations_locked"] if rate == GEO else [])
    for field in rigid_like:
        values = np.array([getattr(r, field) for r in runs])
        np.testing.assert_allclose(values, values[[-1]].repeat(3, 0), rtol=1e-12)
    if rate == FAST:
        order = order_of(np.array([r.librations_locked for r in runs]))
        assert 3.7 < order[0] < 4.3, order


@pytest.mark.parametrize("rate", [GEO, FAST])
def test_orbit_stiffens_the_flexible_modes(rate):
    """Direction of the orbit's effect: stiffening, every flexible frequency rises.  On the
    motionless-mass-centre subspace the only orbital terms left are the tension's geometric
    stiffness int P v'^2 >= 0 and the vehicle's pitch stiffness P(0) g2 >= 0: the along-track
    tidal stiffness is zero (gravity gradient and centrifugal cancel), the radial -3 w0^2 acts only
    on the mass centre (removed) and the Coriolis terms vanish, so by Rayleigh's monotonicity
    nothing can soften.  A beam under tension P has omega^2 = (EI k^4 + P k^2) / m, so the shift
    tends to a constant, delta omega -> P_mean / (2 sqrt(m EI)) (measured: free mode 12 within
    6e-5 at geo).  The STEM boom is so limp (EI = 5.35 N m^2) that even the geosynchronous
    tension (P(0) = 5.4e-6 N) raises the first resonance by 1.0e-4 and the first antiresonance by
    8.7e-5; at 1e-2 rad/s the tension is 1.9e4 times larger and the first resonance more than
    doubles (x2.21), the first antiresonance x1.84."""
    c = radial(NOMINAL, rate)
    n = 160
    on = fem.orbit_frequencies(c, n_elements=n, n_modes=12)
    off = fem.system_frequencies(c, n_elements=n, n_modes=12)
    assert np.all(on.free > off.free) and np.all(on.locked > off.locked)
    boom = c.boom
    mean_tension = integrate.quad(lambda s: fem.boom_tension(c, s), 0, boom.length)[0] / boom.length
    asymptote = mean_tension / (2 * math.sqrt(boom.mass_per_length * boom.EI))
    shift = on.free - off.free
    if rate == GEO:  # first-order perturbation regime
        np.testing.assert_allclose(shift[7:], asymptote, rtol=3e-4)
        assert np.all(np.diff(shift) < 0)  # approached from above
        assert 0.9e-4 < on.free[0] / off.free[0] - 1 < 1.2e-4
        assert 0.8e-4 < on.locked[0] / off.locked[0] - 1 < 1.0e-4
        # librations well below the first flexible frequencies
        assert on.librations_free[-1] < 1e-2 * on.locked[0]
    else:
        assert np.all(shift < asymptote)  # approaches it from below at this rate
        assert on.free[0] / off.free[0] > 2.0 and on.locked[0] / off.locked[0] > 1.5


def test_nominal_librations():
    """At geosynchronous rate, in units of w0 (measured): free 0.762129 (mostly the vehicle's pitch
    on the root tension, P(0) g2 / I) and 1.768097 (mostly the boom's swing), locked 1.602453,
    6.8e-6 below the rigid-body value w0 sqrt(3 (I_x - I_z) / I_y): the flexibility enters as
    ~(omega_libration / omega_first locked)^2 = 8e-5 times a modal factor."""
    c = radial(NOMINAL, GEO)
    result = fem.orbit_frequencies(c, n_elements=40, n_modes=2)
    np.testing.assert_allclose(result.librations_free / GEO, [0.762129, 1.768097], rtol=2e-6)
    np.testing.assert_allclose(result.librations_locked / GEO, [1.602453], rtol=2e-6)
    rigid = fem.orbit_frequencies(rigid_boom(c), n_elements=8, n_modes=2)
    np.testing.assert_allclose(result.librations_locked, rigid.librations_locked, rtol=1e-5)
    assert result.librations_locked[0] < rigid.librations_locked[0]  # flexibility softens it


def test_orbit_frequencies_result():
    c = radial(NOMINAL, FAST)
    result = fem.orbit_frequencies(c, n_elements=20)
    assert result.free.shape == result.locked.shape == (40,)  # 2 n flexible modes each
    assert result.librations_free.shape == (2,) and result.librations_locked.shape == (1,)
    assert result.n_elements == 20
    for values in (result.free, result.locked, result.librations_free):
        assert np.all(np.diff(values) > 0)
    assert result.librations_free[-1] < result.free[0]
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.n_elements = 3
    # few modes by Lanczos iteration, all by the dense SVD: the same frequencies
    few = fem.orbit_frequencies(c, n_elements=160, n_modes=8)
    every = fem.orbit_frequencies(c, n_elements=160)
    np.testing.assert_allclose(few.free, every.free[:8], rtol=1e-13)
    np.testing.assert_allclose(few.locked, every.locked[:8], rtol=1e-13)
    np.testing.assert_allclose(few.librations_free, every.librations_free, rtol=1e-13)
    np.testing.assert_allclose(few.librations_locked, every.librations_locked, rtol=1e-13)


def test_the_default_mesh_is_used():
    # its cost is measured in benchmarks/fem_mesh_convergence.py, not asserted here (no timed tests)
    result = fem.orbit_frequencies(radial(NOMINAL, GEO), n_modes=8)
    assert result.n_elements == fem.DEFAULT_ORBIT_ELEMENTS


# --- bad input ----------------------------------------------------------------------------------
def test_gimbal_offset_across_the_boom_is_refused_with_the_orbit_on():
    with pytest.raises(ParameterError, match=r"g1\) must be 0 .* not radial; a tilted equilibrium"):
        fem.orbit_frequencies(NOMINAL, n_elements=4)
    with pytest.raises(ParameterError, match=r"g1\) must be 0"):
        fem.assemble_orbit(NOMINAL, n_elements=4, gimbal="free")
    with pytest.raises(ParameterError, match=r"g1\) must be 0"):
        fem.orbit_equilibrium(NOMINAL)


def test_tilted_boom_is_refused_with_the_orbit_on():
    with pytest.raises(ParameterError, match=r"beta0 must be 0 with the orbit on .* not radial"):
        fem.orbit_frequencies(RADIAL, n_elements=4, beta0=0.1)
    off = dataclasses.replace(RADIAL, orbit=Orbit(0.0))  # allowed in free space
    assert fem.orbit_frequencies(off, n_elements=4, beta0=0.1).free.shape == (8,)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"n_elements": 0}, r"n_elements must be a positive integer"),
        ({"n_elements": 4, "n_modes": 9}, r"n_modes must be at most 8 .* got 9"),
        ({"n_elements": 4, "n_modes": 0}, r"n_modes must be None or a positive integer"),
        ({"n_elements": 4, "beta0": math.nan}, r"beta0 must be a finite real angle"),
    ],
)
def test_bad_counts(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        fem.orbit_frequencies(RADIAL, **kwargs)


def test_bad_config_and_gimbal():
    with pytest.raises(ParameterError, match=r"config must be a reactionboom\.params\.Config"):
        fem.orbit_frequencies({}, n_elements=4)
    with pytest.raises(ParameterError, match="gimbal must be 'free' or 'locked', got 'pinned'"):
        fem.assemble_orbit(RADIAL, n_elements=4, gimbal="pinned")
