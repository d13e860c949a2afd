"""Assumed-modes equations of motion of the reaction-boom satellite (the paper's Eq. 8).

Pure numpy.  :class:`BoomDynamics` assembles, for any number of modes in any of four modal bases,
the nonlinear Lagrangian equations and their exact linearisation at an operating point.

Coordinates and speeds (docs/model.md, 'Coordinates and signals' and 'Sign conventions')
------------------------------------------------------------------------------------------
``q = (theta, beta, W_1 .. W_N)`` and the wheel speed ``omega_w``; the kinetic energy is a quadratic
form in the *inertial* speeds ``nu = (theta_dot + omega_0, beta_dot, W_dot, omega_w)``.  The boom
point at distance ``l`` from the gimbal joint is, in vehicle axes ``(x across, z along the boom)``::

    p(l) = g + l e_l(beta) + w(l) e_w(beta),   w = sum W_i f_i(l),
    e_l = (sin beta, cos beta),   e_w = (cos beta, -sin beta)

(positive angles turn +z toward +x; positive deflection is toward increasing angle, so the gimbal
angle is ``eps = beta + w'(0)``).  The tip mass is the point ``p(L)``.  With the velocity of every
mass element relative to the composite mass centre written ``v = sum_k nu_k a_k(l)``, the mass
matrix is ``M_jk = int a_j . a_k dm - A_j . A_k / M_s`` with ``A_k = int a_k dm`` over boom and tip,
plus the vehicle's ``I_F`` and the wheel's ``I_w (omega_w + theta_dot + omega_0)^2 / 2``.  With the
composite-measure modal integrals (boom plus tip mass)

``P_i = int f_i dm``, ``R_i = int l f_i dm``, ``M_ij = int f_i f_j dm``, ``S_1 = int l dm``,
``S_2 = int l^2 dm``, ``m_B = M_u + M_T``, ``kappa = M_F / M_s``, ``h_w = g . J e_w``,
``h_l = g . J e_l`` (``J`` turns a vector by +90 deg), ``p_W = P . W``,
``E = W^T (M - P P^T / M_s) W`` and ``D = kappa (S_1 h_w - p_W h_l)``, it is::

    M_OO = I_F + I_w + kappa m_B |g|^2 + S_2 - S_1^2 / M_s + E + 2 D
    M_Ob = S_2 - S_1^2 / M_s + E + D          M_bb = S_2 - S_1^2 / M_s + E
    M_OW = R - P S_1 / M_s + kappa h_w P      M_bW = R - P S_1 / M_s
    M_WW = M - P P^T / M_s                     M_Ow = M_ww = I_w

This is the paper's Eq. (2) with Eqs. (3)-(4) substituted, without dropping ``int f_i dx`` from the
composite mass centre (the paper's ``M_3 delta`` keeps only the tip mass's share).  The kinematic
vector ``N = dM/dt nu - dT/dq`` follows in closed form (:meth:`BoomDynamics.kinematic_forces`); it
contains the paper's ``(theta_dot + omega_0)^2`` modal terms (its vector N, Eq. A5) to all orders.

Potential: strain ``EI/2 int w''^2 = W^T K W / 2`` and the gravity-gradient potential of every
member to second order, ``omega_0^2 / 2 (tr S - 3 e^T S e)`` with ``S`` the in-plane second moment
about the composite mass centre and ``e`` the local vertical (the paper drops it; the orbit rate 0
turns it off with the orbital terms).  The bent boom's axial foreshortening is kept (the paper drops
it): through the gravity-gradient potential and as the motion-induced (centrifugal) stiffness of
:meth:`BoomDynamics.foreshortening_forces`, it gives the geometric stiffening by the boom's tension,
which shifts the first resonance of the nominal geosynchronous craft by about +1e-4 relative; a
model without it softens instead (the classic error of premature linearisation).

Generalised forces: gimbal torque ``T_B`` (virtual work ``T_B d eps``: ``Q_beta = T_B``,
``Q_Wi = T_B f_i'(0)``); wheel torque ``T_W`` on the wheel only; station-keeping thrust ``F_J``
normal to the local vertical (orbit-frame +x), from a jet fixed in the vehicle at the composite
mass centre of the operating point (boom at ``beta0`` and relaxed), Eqs. (6)-(7) with the orbit
effect of the net force left out (the composite centre follows its circular orbit); disturbance
torque ``T_D``: solar pressure on the boom, a uniform load normal to the undeformed boom whose
moment about the gimbal joint is ``T_D``.

Structural damping: modal, ratio ``zeta`` on every flexible mode of the open-loop structure (gimbal
free, wheel free, no orbit) at the operating point: ``C = M Phi diag(2 zeta omega) Phi^T M``.
Only the ``W`` block is non-zero, so rigid motions are not damped.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.linalg

from . import beam
from .beam import BASES as BASES  # the registry of modal bases, re-exported (beam.ModalBasis)
from .beam import modal_basis
from .errors import ParameterError, check_finite
from .gyroscopic import flexible_modes, gyroscopic_modes, undamped_gyroscopic_frequencies
from .params import Config

#: Default modal basis and mode count (docs/model.md, "Modal bases"): 21 shapes, the first 20
#: pinned-free-with-tip modes (every one a gimbal-free mode of the satellite, within 1e-8 of the
#: finite-element referee in frequency) and the residual flexibility of the modes left out
#: (:func:`reactionboom.beam.residual_mode_set`), which carries the gimbal torque's static deflection
#: and so the zeros: every closed-loop pole below 3.3 Hz within 1e-4 of the referee.  The 21st
#: resonance is the residual shape's own (12.7 Hz), not a boom mode; ``reactionboom modes`` says so.
#: Until 2026-12-18 the default was 16 clamped-free-with-tip shapes (``basis="cantilever-tip"``), whose
#: top resonance is an artefact (6.0 Hz for 3.45 Hz).  The paper's model is ``n_modes=4, basis="pin-free"``.
DEFAULT_BASIS = "pin-free-tip-residual"
DEFAULT_N_MODES = 21

#: Inputs, in order, with units.
INPUTS = ("T_B", "T_W", "F_J", "T_D")
INPUT_UNITS = {"T_B": "N*m", "T_W": "N*m", "F_J": "N", "T_D": "N*m"}
#: Outputs, in order, with units.
OUTPUTS = ("theta", "beta", "eps", "eps_dot", "delta", "omega_w")
OUTPUT_UNITS = {"theta": "rad", "beta": "rad", "eps": "rad", "eps_dot": "rad/s", "delta": "m", "omega_w": "rad/s"}


def check_basis(basis) -> str:
    """``basis`` if it names a registered basis (:data:`BASES`), else :class:`ParameterError`."""
    return modal_basis(basis).name


def check_n_modes(n_modes) -> int:
    """``n_modes`` as an int, or :class:`ParameterError` unless it is a positive integer."""
    if isinstance(n_modes, bool) or not isinstance(n_modes, int | np.integer) or n_modes < 1:
        raise ParameterError(f"n_modes must be a positive integer (number of flexible modes), got {n_modes!r}")
    return int(n_modes)


@dataclass(frozen=True, eq=False)
class ModalData:
    """Dimensional modal integrals of the boom in one basis (composite measure: boom plus tip mass).

    Attributes
    ----------
    root_slope : ndarray (N,)
        ``f_i'(0)`` (1/m).
    P : ndarray (N,)
        ``int f_i dm`` (kg).
    R : ndarray (N,)
        ``int l f_i dm`` (kg m).
    mass : ndarray (N, N)
        ``int f_i f_j dm`` (kg).
    stiffness : ndarray (N, N)
        ``EI int f_i'' f_j'' dl`` (N/m).
    boom_integral : ndarray (N,)
        ``int_0^L f_i dl`` (m), boom only (for the distributed disturbance load).
    G1, G2 : ndarray (N, N)
        Axial foreshortening: the boom bent by ``W`` shortens, lowering ``S1`` by ``W^T G1 W / 2``
        and ``S2`` by ``W^T G2 W``; ``G1 = int f_i' f_j' m_out(s) ds`` (kg/m) and
        ``G2 = int f_i' f_j' (int_s^L l dm) ds`` (kg), ``m_out(s)`` the mass outboard of ``s``.
    S1, S2 : float
        ``int l dm`` (kg m) and ``int l^2 dm`` (kg m^2), boom straight.
    m_B : float
        Boom plus tip mass (kg).
    """

    root_slope: np.ndarray
    P: np.ndarray
    R: np.ndarray
    mass: np.ndarray
    stiffness: np.ndarray
    boom_integral: np.ndarray
    G1: np.ndarray
    G2: np.ndarray
    S1: float
    S2: float
    m_B: float


def modal_data(config: Config, basis: str, n_modes: int) -> ModalData:
    """Modal integrals of ``n_modes`` shapes of ``basis`` for the boom of ``config``."""
    return _modal_data(config, modal_basis(basis), check_n_modes(n_modes))


def _modal_data(config: Config, basis: beam.ModalBasis, n_modes: int) -> ModalData:
    L, m, MT = config.boom.length, config.boom.mass_per_length, config.tip.mass
    modes = basis.mode_set(n_modes, config.tip_mass_ratio)
    sp0, sp1, sp2 = modes.slope_product
    return ModalData(
        root_slope=modes.root_slope / L,
        P=m * L * modes.integral + MT,
        R=m * L**2 * modes.moment + MT * L,
        mass=m * L * modes.mass + MT,
        stiffness=config.boom.EI / L**3 * modes.stiffness,
        boom_integral=L * modes.integral,
        G1=m * (sp0 - sp1) + MT / L * sp0,
        G2=m * L / 2 * (sp0 - sp2) + MT * sp0,
        S1=m * L**2 / 2 + MT * L,
        S2=m * L**3 / 3 + MT * L**2,
        m_B=m * L + MT,
    )


def _sym(a, b):
    """``a b^T + b a^T`` for batches of 2-vectors (..., 2) -> (..., 2, 2)."""
    return a[..., :, None] * b[..., None, :] + b[..., :, None] * a[..., None, :]


def _outer(a, b):
    return a[..., :, None] * b[..., None, :]


class _Geometry(NamedTuple):
    """Configuration-dependent quantities of the mass matrix (batched)."""

    e_l: np.ndarray
    e_w: np.ndarray
    h_w: np.ndarray
    h_l: np.ndarray
    pW: np.ndarray
    MtW: np.ndarray


class _Moments(NamedTuple):
    """First and second moments of boom and tip about the joint (foreshortened), batched."""

    r_m: np.ndarray
    S1: np.ndarray
    S2: np.ndarray
    rW: np.ndarray
    w2: np.ndarray
    G1W: np.ndarray
    G2W: np.ndarray
    geo: _Geometry


def _real_matmul(x, a):
    """``x @ a`` for a real matrix ``a``; a complex ``x`` as two real products (half the work of one
    complex product, and the same for the complex step)."""
    if np.iscomplexobj(x):
        return x.real @ a + 1j * (x.imag @ a)
    return x @ a


def _pair_products(x, pairs):
    """``x_a x_b`` on the packed pairs ``a <= b`` (``pairs``), shape (..., n (n + 1) / 2); ``np.take`` gathers
    them several times faster than fancy indexing."""
    return np.take(x, pairs[0], axis=-1) * np.take(x, pairs[1], axis=-1)


def _unpacked(y, unpack):
    """The symmetric (..., n, n) whose packed pairs are ``y`` (..., n (n + 1) / 2): ``y[..., unpack]``."""
    return np.take(y, unpack.ravel(), axis=-1).reshape(*y.shape[:-1], *unpack.shape)


class _ForeshorteningMoments(NamedTuple):
    """Moments of ``F(l) = int_0^l f' f'^T`` over boom and tip, and the rule's own ``m_B, S_1, P``.

    ``C0 = int F dm``, ``C1 = int l F dm``; ``T[b, j n + a] = int f_j F_ab dm``; ``Q`` on the packed
    pairs ``a <= b`` (rows) and ``j <= k`` (columns) of ``pairs``: ``sum_ab W_a W_b int F_ja F_kb dm`` is
    ``((W_a W_b)[pairs] @ Q)[unpack]``; ``R = (R_u, R_v)`` on the same pairs: ``int (V^T F V) F_jk dm`` is
    ``((V_a V_b)[pairs] @ R_u @ R_v)[unpack]`` (a factorisation to round-off: ``_foreshortening_moments``).
    """

    C0: np.ndarray
    C1: np.ndarray
    T: np.ndarray
    Q: np.ndarray
    R: tuple[np.ndarray, np.ndarray]
    pairs: tuple[np.ndarray, np.ndarray]
    unpack: np.ndarray
    m_B: float
    S1: float
    P: np.ndarray


@dataclass(frozen=True, eq=False)
class OperatingPoint:
    """Equilibrium about which the model is linearised (absolute values).

    Attributes
    ----------
    q : ndarray
        ``(theta0, beta0, W0)``: attitude (rad), gimbal's boom angle (rad), static modal deflection (m).
    omega_w : float
        Wheel speed relative to the vehicle (rad/s).
    T_B : float
        Gimbal torque holding ``beta0`` against the orbital loads (N m); zero with the orbit off.
    """

    q: np.ndarray
    omega_w: float
    T_B: float

    @property
    def u(self) -> np.ndarray:
        """Inputs ``(T_B, T_W, F_J, T_D)`` at the operating point."""
        return np.array([self.T_B, 0.0, 0.0, 0.0])


@dataclass(frozen=True, eq=False)
class LinearMechanics:
    """Second-order linearisation ``M q_dd + G q_d + K q = B u`` at the operating point.

    ``q`` here is the deviation of ``(theta, beta, W, psi_w)`` (``psi_w`` the cyclic wheel angle,
    whose rate is ``omega_w``); ``G`` holds damping and gyroscopic (Coriolis) terms.  The wheel's
    row of ``K`` and column of ``K`` are zero (the wheel angle appears nowhere).
    """

    M: np.ndarray
    G: np.ndarray
    K: np.ndarray
    B: np.ndarray


class BoomDynamics:
    """The planar reaction-boom satellite in ``n_modes`` assumed modes of ``basis``.

    Parameters
    ----------
    config : Config
        The satellite (:func:`reactionboom.nominal`, :func:`reactionboom.load_config`).
    n_modes : int
        Number of flexible boom modes N.
    basis : str
        A key of :data:`BASES`: ``"pin-free"`` (uniform-boom pinned-free modes, the paper's),
        ``"cantilever"`` (clamped-free), ``"pin-free-tip"`` or ``"cantilever-tip"`` (the same with
        the tip mass), or a basis added with :func:`reactionboom.beam.register_basis`.
    beta0 : float
        Boom angle relative to the vehicle at the operating point (rad).
    omega_w0 : float
        Wheel speed at the operating point (rad/s).
    foreshortening : bool
        Keep the geometric stiffening of the boom by its centrifugal and gravity-gradient tension
        (default); ``False`` drops it, as the paper does.
    """

    def __init__(self, config: Config, *, n_modes: int, basis: str, beta0: float = 0.0, omega_w0: float = 0.0,
                 foreshortening: bool = True):
        if not isinstance(config, Config):
            raise ParameterError(f"config must be a reactionboom Config, got {type(config).__name__}")
        self.config = config
        self.n_modes = check_n_modes(n_modes)  # the one check of n_modes and basis (BoomModel passes them on)
        modal = modal_basis(basis)
        self.basis = modal.name
        self.beta0 = check_finite("beta0", beta0)
        self.omega_w0 = check_finite("omega_w0", omega_w0)
        self.modes = _modal_data(config, modal, self.n_modes)
        if not isinstance(foreshortening, bool):
            raise ParameterError(f"foreshortening must be True or False, got {foreshortening!r}")
        self.foreshortening = foreshortening
        zero = np.zeros((self.n_modes, self.n_modes))
        self.G1 = self.modes.G1 if foreshortening else zero
        self.G2 = self.modes.G2 if foreshortening else zero
        v = config.vehicle
        self.g = np.array(v.gimbal_offset, dtype=float)
        self.M_s = config.total_mass
        self.kappa = v.mass / self.M_s
        self.omega0 = config.orbit.rate
        md = self.modes
        self.M_tilde = md.mass - np.outer(md.P, md.P) / self.M_s
        self.J0 = md.S2 - md.S1**2 / self.M_s
        self.I_F, self.I_w = v.pitch_inertia, config.wheel.inertia
        self.S_F = np.diag([(v.pitch_inertia - v.roll_minus_yaw) / 2, (v.pitch_inertia + v.roll_minus_yaw) / 2])
        e_l0 = np.array([math.sin(self.beta0), math.cos(self.beta0)])
        self.jet = (md.m_B * self.g + md.S1 * e_l0) / self.M_s

    # --- sizes and names -------------------------------------------------------------------------
    @property
    def n_q(self) -> int:
        """Number of position coordinates ``(theta, beta, W)``."""
        return self.n_modes + 2

    @property
    def coordinate_names(self) -> list[str]:
        return ["theta", "beta", *[f"W{i + 1}" for i in range(self.n_modes)]]

    @property
    def state_names(self) -> list[str]:
        """``theta, beta, W1..WN, theta_dot, beta_dot, W1_dot..WN_dot, omega_w``."""
        names = self.coordinate_names
        return [*names, *[f"{n}_dot" for n in names], "omega_w"]

    @property
    def n_states(self) -> int:
        return 2 * self.n_q + 1

    # --- kinematics ------------------------------------------------------------------------------
    def _geometry(self, q) -> _Geometry:
        md = self.modes
        beta, W = q[..., 1], q[..., 2:]
        sb, cb = np.sin(beta), np.cos(beta)
        g1, g2 = self.g
        return _Geometry(
            e_l=np.stack([sb, cb], axis=-1), e_w=np.stack([cb, -sb], axis=-1),
            h_w=g2 * cb + g1 * sb, h_l=g2 * sb - g1 * cb, pW=W @ md.P, MtW=W @ self.M_tilde,
        )

    def mass_matrix(self, q) -> np.ndarray:
        """Generalised mass matrix ``[m](q)`` on the speeds ``(theta_dot + omega_0, beta_dot, W_dot, omega_w)``.

        The Gram matrix of the members' velocities (exact for the small-deflection kinematics), so
        it is symmetric positive definite in every configuration.  ``q`` may carry leading batch
        dimensions; the result has shape ``(..., N + 3, N + 3)``.
        """
        q = np.asarray(q)
        md, n = self.modes, self.n_modes
        geo = self._geometry(q)
        phi1 = self.J0 + np.sum(q[..., 2:] * geo.MtW, axis=-1)
        phi2 = self.kappa * (md.S1 * geo.h_w - geo.pW * geo.h_l)
        M = np.zeros((*q.shape[:-1], n + 3, n + 3), dtype=np.result_type(q, float))
        M[..., 0, 0] = self.I_F + self.I_w + self.kappa * md.m_B * (self.g @ self.g) + phi1 + 2 * phi2
        M[..., 0, 1] = M[..., 1, 0] = phi1 + phi2
        M[..., 1, 1] = phi1
        base = md.R - md.P * md.S1 / self.M_s
        M[..., 0, 2 : n + 2] = M[..., 2 : n + 2, 0] = base + self.kappa * geo.h_w[..., None] * md.P
        M[..., 1, 2 : n + 2] = M[..., 2 : n + 2, 1] = base
        M[..., 2 : n + 2, 2 : n + 2] = self.M_tilde
        M[..., 0, n + 2] = M[..., n + 2, 0] = M[..., n + 2, n + 2] = self.I_w
        return M

    def kinematic_forces(self, q, nu) -> np.ndarray:
        """The paper's vector N: ``dM/dt nu - dT/dq`` (Coriolis and centripetal terms), shape (..., N + 3).

        ``nu = (theta_dot + omega_0, beta_dot, W_dot, omega_w)``.  The configuration-dependent part
        of the kinetic energy is ``sum_a phi_a(q) psi_a(nu)`` with
        ``phi_1 psi_1 = W^T M~ W Omega_b^2 / 2`` (``M~ = M - P P^T / M_s``),
        ``phi_2 psi_2 = kappa (S_1 h_w - p_W h_l) Omega Omega_b`` and
        ``phi_3 psi_3 = kappa h_w Omega (P . W_dot)``, ``Omega_b = Omega + beta_dot``, so
        ``N = sum_a (phi_a_dot grad_nu psi_a - psi_a grad_q phi_a)``.
        """
        md, k, n = self.modes, self.kappa, self.n_modes
        geo = self._geometry(q)
        Om, bd, Wd = nu[..., 0], nu[..., 1], nu[..., 2 : n + 2]
        Ob = Om + bd
        PWd = Wd @ md.P
        phi1_dot = 2 * np.sum(geo.MtW * Wd, axis=-1)
        phi2_beta = -k * (md.S1 * geo.h_l + geo.pW * geo.h_w)
        phi2_dot = phi2_beta * bd - k * geo.h_l * PWd
        phi3_dot = -k * geo.h_l * bd
        N_theta = phi1_dot * Ob + phi2_dot * (Ob + Om) + phi3_dot * PWd
        N_beta = phi1_dot * Ob + phi2_dot * Om - Om * Ob * phi2_beta + k * geo.h_l * Om * PWd
        N_W = (k * geo.h_l * Om**2)[..., None] * md.P - geo.MtW * (Ob**2)[..., None]
        return np.concatenate([N_theta[..., None], N_beta[..., None], N_W, np.zeros_like(Om)[..., None]], axis=-1)

    def foreshortening_forces(self, q, nu) -> np.ndarray:
        """Forces of the boom's foreshortening in the kinetic energy, shape (..., N + 3).

        The bent boom shortens by ``u(l) = int_0^l w'^2 / 2``, lowering the first and second moments
        of its mass about the joint by ``W^T G1 W / 2`` and ``W^T G2 W``; in the kinetic energy that
        is ``T_fs = Omega_b^2 / 2 (-W^T G2 W + S_1 W^T G1 W / M_s) - Omega Omega_b kappa h_w W^T G1
        W / 2`` (the motion-induced stiffness of Kane, Ryan and Banerjee, J. Guid. Control 10
        (1987) 139), and the axial velocity ``-u_dot e_l`` against the joint's ``Omega h_l`` adds
        ``T_a = -kappa Omega h_l W_dot^T G1 W``.  Returned: ``dT/dq - d/dt dT/dnu`` of both with the
        ``nu_dot`` terms left out -- ``T_a``'s is in :meth:`inertia_matrix`, ``T_fs``'s are
        ``O(W^2) nu_dot`` (in :meth:`inertia_matrix` too, through :meth:`foreshortening_inertia`).  All
        of it vanishes about a straight boom; about the pre-deflected orbit equilibrium of an
        offset gimbal (``g1 != 0``) the ``beta``-gradient, the velocity terms and ``T_a`` are what
        keep the linearisation conservative and independent of the basis.  The velocity forces of
        the rest of :meth:`foreshortening_inertia` (its ``O(W^2)`` ``beta``-``W`` and ``W``-``W``
        entries, the ``O(W^4)`` part of ``beta``-``beta``) are added by
        :meth:`_foreshortening_velocity_forces`, so the equations are Lagrange's for the kinetic energy
        ``nu^T inertia_matrix nu / 2``: they conserve the Jacobi integral (tests/test_model.py).
        """
        md, n, k = self.modes, self.n_modes, self.kappa
        W = q[..., 2:]
        geo = self._geometry(q)
        Om, bd, Wd = nu[..., 0], nu[..., 1], nu[..., 2 : n + 2]
        Ob = Om + bd
        G1W, G2W = W @ self.G1, W @ self.G2
        A_W = 2 * (md.S1 / self.M_s * G1W - G2W)  # dA/dW, A = -W^T G2 W + S_1 W^T G1 W / M_s
        U1 = 0.5 * np.sum(W * G1W, axis=-1)  # int u dm
        G1W_Wd = np.sum(G1W * Wd, axis=-1)
        A_dot = np.sum(A_W * Wd, axis=-1)
        B_dot = k * (geo.h_l * bd * U1 - geo.h_w * G1W_Wd)  # B = -kappa h_w U1, dh_w/dbeta = -h_l
        out = np.zeros((*np.broadcast_shapes(q.shape[:-1], nu.shape[:-1]), n + 3), dtype=np.result_type(q, nu, float))
        # T_fs = Omega_b^2 A / 2 + Omega Omega_b B: dT/dq - d/dt dT/dnu (the nu_dot terms, O(W^2),
        # dropped); T_a = -kappa Omega h_l W_dot^T G1 W (its nu_dot term: inertia_matrix)
        Wd_G1_Wd = np.sum(Wd * (Wd @ self.G1), axis=-1)
        out[..., 0] = -(Ob * A_dot + (Ob + Om) * B_dot) + k * (geo.h_w * bd * G1W_Wd + geo.h_l * Wd_G1_Wd)
        out[..., 1] = Om * Ob * k * geo.h_l * U1 - (Ob * A_dot + Om * B_dot) - k * geo.h_w * Om * G1W_Wd
        out[..., 2 : n + 2] = (
            (Ob**2)[..., None] * 0.5 * A_W - (Om * Ob * k * geo.h_w)[..., None] * G1W
            + (k * Om * geo.h_w * bd)[..., None] * G1W
        )
        return out + self._foreshortening_velocity_forces(W, Wd, Ob) if self.foreshortening else out

    def _foreshortening_velocity_forces(self, W, Wd, Ob) -> np.ndarray:
        """The velocity forces of the rest of :meth:`foreshortening_inertia`, shape (..., N + 3).

        That rest is ``T_r = Omega_b b(W) . W_dot + W_dot^T C(W) W_dot / 2 + Omega_b^2 (U_2 - U_0^2 / M_s) / 2``:
        its ``beta``-``W`` entries ``b = int w F W dm - int u f dm + (U_0 P - (P . W) F_0 W) / M_s`` (also in
        the ``theta`` row), its ``W``-``W`` entries ``C = int (F W)(F W)^T dm - F_0 W (F_0 W)^T / M_s`` and the
        fourth-order part of its ``beta``-``beta`` entry (``U_0 = int u dm``, ``U_2 = int u^2 dm``,
        ``F_0 = int F dm``; :meth:`foreshortening_inertia`).  None depends on ``theta`` or ``beta``, so the
        forces are ``dT_r/dq - d/dt dT_r/dnu`` without the ``nu_dot`` terms (those are in
        :meth:`inertia_matrix`):

        * ``theta``, ``beta``: ``-W_dot^T (db/dW) W_dot - Omega_b d(U_2 - U_0^2/M_s)/dW . W_dot``, where
          ``W_dot^T (db/dW) W_dot = int w (W_dot^T F W_dot) dm - (P . W)(W_dot^T F_0 W_dot) / M_s``;
        * ``W``: ``Omega_b (db/dW^T - db/dW) W_dot - int (W_dot^T F W_dot) F W dm
          + (W_dot^T F_0 W_dot) F_0 W / M_s + Omega_b^2 / 2 d(U_2 - U_0^2/M_s)/dW``.

        They are of second order in ``W`` (times the rates squared) and vanish about a straight boom; left
        out, the equations of motion were not those of a Lagrangian and the cantilever bases, which carry a
        slew's root whip as large ``W``, gave a large motion a basis-dependent answer (docs/model.md, "Large
        motions in the cantilever bases").  ``W``, ``W_dot``, ``Omega_b`` may be complex (complex step).
        """
        fm, n, Ms = self._foreshortening_moments, self.n_modes, self.M_s
        Fw, TW, _, FFW = self._foreshortening_products(W)
        C0Wd = _real_matmul(Wd, fm.C0)
        TWd = _real_matmul(Wd, fm.T).reshape(*Wd.shape[:-1], n, n)
        VF = _unpacked(_real_matmul(_real_matmul(_pair_products(Wd, fm.pairs), fm.R[0]), fm.R[1]), fm.unpack)
        # ... int (W_dot^T F W_dot) F dm
        WdC0Wd = np.sum(Wd * C0Wd, axis=-1)
        U0 = 0.5 * np.sum(W * Fw, axis=-1)
        grad4 = FFW - (2 * U0 / Ms)[..., None] * Fw  # d(U_2 - U_0^2 / M_s) / dW
        sF = np.sum(W * (TWd @ Wd[..., :, None])[..., 0], axis=-1)  # int w (W_dot^T F W_dot) dm
        skew = 2 * ((TW @ Wd[..., :, None])[..., 0] - (Wd[..., None, :] @ TW)[..., 0, :]) + (2 / Ms) * (
            Fw * (Wd @ fm.P)[..., None] - fm.P * np.sum(Fw * Wd, axis=-1)[..., None])
        rigid = sF - (W @ fm.P) * WdC0Wd / Ms + Ob * np.sum(grad4 * Wd, axis=-1)
        flexible = (Ob[..., None] * skew - (VF @ W[..., :, None])[..., 0] + (WdC0Wd / Ms)[..., None] * Fw
                    + (0.5 * Ob**2)[..., None] * grad4)
        out = np.zeros((*flexible.shape[:-1], n + 3), dtype=flexible.dtype)
        out[..., 0] = out[..., 1] = -rigid
        out[..., 2 : n + 2] = flexible
        return out

    def _second_moment(self, q):
        """In-plane second moment S about the composite mass centre, first moment r_m and the
        pieces of S, with the foreshortened ``S_1(W) = S_1 - W^T G1 W / 2``, ``S_2(W) = S_2 - W^T G2 W``."""
        md, g = self.modes, self.g
        W = q[..., 2:]
        geo = self._geometry(q)
        e_l, e_w = geo.e_l, geo.e_w
        G1W, G2W = W @ self.G1, W @ self.G2
        S1 = md.S1 - 0.5 * np.sum(W * G1W, axis=-1)
        S2 = md.S2 - np.sum(W * G2W, axis=-1)
        rW = W @ md.R
        w2 = np.sum(W * (W @ md.mass), axis=-1)
        gb = np.broadcast_to(g, e_l.shape)
        r_m = md.m_B * g + S1[..., None] * e_l + geo.pW[..., None] * e_w
        S = (
            self.S_F + md.m_B * np.outer(g, g) + S1[..., None, None] * _sym(gb, e_l)
            + geo.pW[..., None, None] * _sym(gb, e_w) + S2[..., None, None] * _outer(e_l, e_l)
            + rW[..., None, None] * _sym(e_l, e_w) + w2[..., None, None] * _outer(e_w, e_w)
            - _outer(r_m, r_m) / self.M_s
        )
        return S, _Moments(r_m=r_m, S1=S1, S2=S2, rW=rW, w2=w2, G1W=G1W, G2W=G2W, geo=geo)

    def potential_gradient(self, q) -> np.ndarray:
        """``dV/dq`` of strain and gravity-gradient potential, shape (..., N + 3) (wheel entry 0).

        The gravity-gradient potential ``omega_0^2 / 2 (tr S - 3 e^T S e)`` is taken with the
        foreshortened boom, so its ``W``-Hessian carries the geometric stiffness of the
        gravity-gradient tension.
        """
        q = np.asarray(q)
        md, n = self.modes, self.n_modes
        theta, W = q[..., 0], q[..., 2:]
        grad = np.zeros((*q.shape[:-1], n + 3), dtype=np.result_type(q, float))
        grad[..., 2 : n + 2] = W @ md.stiffness
        w0sq = self.omega0**2
        if w0sq == 0.0:
            return grad
        S, mo = self._second_moment(q)
        e_l, e_w, pW, r_m = mo.geo.e_l, mo.geo.e_w, mo.geo.pW, mo.r_m
        vert = np.stack([-np.sin(theta), np.cos(theta)], axis=-1)
        dvert = np.stack([-np.cos(theta), -np.sin(theta)], axis=-1)
        g = np.broadcast_to(self.g, e_l.shape)

        def gg(dS, e):  # dV = w0^2/2 (tr dS - 3 e^T dS e)
            return 0.5 * w0sq * (np.trace(dS, axis1=-2, axis2=-1) - 3 * np.einsum("...i,...ij,...j->...", e, dS, e))

        grad[..., 0] = -3 * w0sq * np.einsum("...i,...ij,...j->...", vert, S, dvert)
        dr_beta = mo.S1[..., None] * e_w - pW[..., None] * e_l
        dS_beta = (
            mo.S1[..., None, None] * _sym(g, e_w) - pW[..., None, None] * _sym(g, e_l)
            + mo.S2[..., None, None] * _sym(e_l, e_w)
            + 2 * mo.rW[..., None, None] * (_outer(e_w, e_w) - _outer(e_l, e_l))
            - mo.w2[..., None, None] * _sym(e_l, e_w) - _sym(dr_beta, r_m) / self.M_s
        )
        grad[..., 1] = gg(dS_beta, vert)
        MW = W @ md.mass
        # d S / d W_k = P_k gw_r - G1W_k gl_r - 2 G2W_k e_l e_l^T + R_k sym(e_l, e_w) + 2 MW_k e_w e_w^T (S_1 and
        # S_2 depend on W through the foreshortening); gg is linear, so it is taken of the five 2 x 2 matrices
        gw_r = gg(_sym(g, e_w) - _sym(e_w, r_m) / self.M_s, vert)[..., None]
        gl_r = gg(_sym(g, e_l) - _sym(e_l, r_m) / self.M_s, vert)[..., None]
        ll, lw, ww = (gg(S_k, vert)[..., None] for S_k in (_outer(e_l, e_l), _sym(e_l, e_w), _outer(e_w, e_w)))
        grad[..., 2 : n + 2] += (md.P * gw_r - mo.G1W * gl_r - 2 * mo.G2W * ll + md.R * lw + 2 * MW * ww)
        return grad

    def generalized_forces(self, q, u) -> np.ndarray:
        """Generalised forces of ``u = (T_B, T_W, F_J, T_D)`` at ``q``, shape (..., N + 3)."""
        q, u = np.asarray(q), np.asarray(u)
        md, n, L = self.modes, self.n_modes, self.config.boom.length
        theta = q[..., 0]
        geo = self._geometry(q)
        e_l, e_w, pW = geo.e_l, geo.e_w, geo.pW
        T_B, T_W, F_J, T_D = (u[..., i] for i in range(4))
        Q = np.zeros((*np.broadcast_shapes(q.shape[:-1], u.shape[:-1]), n + 3), dtype=np.result_type(q, u, float))
        # gimbal torque: virtual work T_B d(eps), eps = beta + f'(0) . W
        Q[..., 1] += T_B
        Q[..., 2 : n + 2] += T_B[..., None] * md.root_slope
        Q[..., n + 2] += T_W
        # thrust along the orbit-frame x axis, applied at the jet (Eqs. 6-7)
        along = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
        R = (md.m_B * self.g + md.S1 * e_l + pW[..., None] * e_w) / self.M_s
        arm = self.jet - R
        Q[..., 0] += F_J * np.sum(along * np.stack([arm[..., 1], -arm[..., 0]], axis=-1), axis=-1)
        Q[..., 1] -= F_J * np.sum(along * (md.S1 * e_w - pW[..., None] * e_l), axis=-1) / self.M_s
        Q[..., 2 : n + 2] -= (F_J * np.sum(along * e_w, axis=-1) / self.M_s)[..., None] * md.P
        # solar-pressure load 2 T_D / L^2 per length, normal to the undeformed boom
        load = 2 * T_D / L**2
        Q[..., 0] += load * (L * self.kappa * geo.h_w + L**2 / 2 - L * md.S1 / self.M_s)
        Q[..., 1] += load * (L**2 / 2 - L * md.S1 / self.M_s)
        Q[..., 2 : n + 2] += load[..., None] * (md.boom_integral - L * md.P / self.M_s)
        return Q

    def forces(self, q, nu, u) -> np.ndarray:
        """Right-hand side ``F = Q - N - dV/dq - C q_dot`` of ``[m](q) nu_dot = F``."""
        n = self.n_modes
        damping = np.zeros_like(nu)
        damping[..., 2 : n + 2] = nu[..., 2 : n + 2] @ self.damping_matrix
        return (
            self.generalized_forces(q, u) - self.kinematic_forces(q, nu) - self.potential_gradient(q)
            + self.foreshortening_forces(q, nu) - damping
        )

    def rhs(self, x, u) -> np.ndarray:
        """State derivative of ``x = (q, q_dot, omega_w)`` (absolute values) under inputs ``u``."""
        x, u = np.asarray(x, dtype=float), np.asarray(u, dtype=float)
        nq = self.n_q
        q, qd = x[:nq], x[nq : 2 * nq]
        nu = np.concatenate([qd, x[2 * nq :]])
        nu[0] += self.omega0
        nu_dot = np.linalg.solve(self.inertia_matrix(q), self.forces(q, nu, u))
        return np.concatenate([qd, nu_dot])

    def outputs(self, x) -> np.ndarray:
        """``(theta, beta, eps, eps_dot, delta, omega_w)`` of the state ``x`` (absolute)."""
        x = np.asarray(x)
        nq, n, fp = self.n_q, self.n_modes, self.modes.root_slope
        q, qd = x[..., :nq], x[..., nq : 2 * nq]
        return np.stack(
            [
                q[..., 0], q[..., 1], q[..., 1] + q[..., 2:] @ fp, qd[..., 1] + qd[..., 2:] @ fp,
                np.sum(q[..., 2 : n + 2], axis=-1), x[..., 2 * nq],
            ],
            axis=-1,
        )

    @functools.cached_property
    def output_matrix(self) -> np.ndarray:
        """``C`` with ``y = C x`` (the outputs are linear in the state)."""
        return self.outputs(np.eye(self.n_states)).T

    # --- damping -------------------------------------------------------------------------------
    @functools.cached_property
    def structural_modes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Flexible modes of the open-loop structure: gimbal free, wheel free, no orbit, at ``beta0``.

        Returns ``(omega, w, M_eff)``: natural frequencies (rad/s), their ``W`` parts (columns,
        ``w^T M_eff w = I``) and the momentum-free mass of ``W`` (see :func:`flexible_modes`).
        """
        q0 = np.zeros(self.n_q)
        q0[1] = self.beta0
        M = self.mass_matrix(q0)[: self.n_q, : self.n_q].copy()
        M[0, 0] -= self.I_w
        return flexible_modes(M, self.modes.stiffness, n_rigid=2)

    @functools.cached_property
    def damping_matrix(self) -> np.ndarray:
        """Structural damping on ``W_dot`` (N x N, kg/s): ratio ``zeta`` on each structural mode,
        ``C = M_eff w diag(2 zeta omega) w^T M_eff`` (rigid motions undamped)."""
        zeta = self.config.damping.ratio
        omega, w, M_eff = self.structural_modes
        Mw = M_eff @ w
        C = (Mw * (2 * zeta * omega)) @ Mw.T
        return 0.5 * (C + C.T)

    # --- operating point and linearisation --------------------------------------------------------
    @functools.cached_property
    def _equilibrium(self) -> tuple[OperatingPoint, np.ndarray]:
        """Operating point and the Jacobian of :meth:`forces` there (complex step).

        The gimbal angle is held at ``eps = beta0``; attitude, boom angle, deflection ``W0`` and holding
        torque ``T_B0`` solve ``F(q0, nu0, u0) = 0`` by Newton's method, each iterate's Jacobian
        coming from the same batched complex-step evaluation that gives the residual (its real
        part).  With the orbit off every attitude is an equilibrium and ``theta0 = 0``.
        """
        nq, n = self.n_q, self.n_modes
        x = np.zeros(2 * nq + 1 + len(INPUTS))  # (q, nu, u)
        x[1], x[nq], x[2 * nq] = self.beta0, self.omega0, self.omega_w0
        unknowns = np.r_[0, 1 : nq, 2 * nq + 1]  # theta, beta, W, T_B

        def F(z):
            return self.forces(z[..., :nq], z[..., nq : 2 * nq + 1], z[..., 2 * nq + 1 :])

        # the gimbal holds its angle eps = beta + f'(0) . W at beta0 (a physical, basis-free
        # constraint; with the pinned-free shapes beta alone is the basis's chord, not the joint)
        hold = np.zeros(len(unknowns))
        hold[1 : n + 2] = np.r_[1.0, self.modes.root_slope]
        for _ in range(30):
            residual, jac = _complex_step(F, x)
            if self.omega0 == 0.0:
                break
            eps = x[1] + x[2 : nq] @ self.modes.root_slope
            system = np.vstack([jac[: n + 2, unknowns], hold])
            step = np.linalg.solve(system, -np.r_[residual[: n + 2], eps - self.beta0])
            x[unknowns] += step
            if np.max(np.abs(step) / (1.0 + np.abs(x[unknowns]))) < 1e-13:
                break
        else:
            raise ParameterError(
                f"no orbit equilibrium found for this satellite at orbit.rate = {self.omega0:.6g} rad/s "
                f"(Newton's method did not converge; largest modal deflection {np.max(np.abs(x[2:nq])):.3g} m): "
                "the static deflection under the tidal load is beyond the small-deflection model")
        op = OperatingPoint(q=x[:nq].copy(), omega_w=self.omega_w0, T_B=float(x[2 * nq + 1]))
        return op, jac

    @property
    def operating_point(self) -> OperatingPoint:
        """Equilibrium about which the model is linearised (see :attr:`_equilibrium`)."""
        return self._equilibrium[0]

    @functools.cached_property
    def linear_mechanics(self) -> LinearMechanics:
        """Exact linearisation at the operating point (complex-step derivatives of :meth:`forces`).

        The mass matrix is the Gram matrix of the boom's actual (foreshortened) velocity field at
        the operating point: :meth:`mass_matrix` plus :meth:`foreshortening_inertia`.
        """
        op, jac = self._equilibrium
        nq = self.n_q
        K = np.zeros((nq + 1, nq + 1))
        K[:, :nq] = -jac[:, :nq]
        M = self.inertia_matrix(op.q)
        return LinearMechanics(M=M, G=-jac[:, nq : 2 * nq + 1], K=K, B=jac[:, 2 * nq + 1 :])

    def foreshortening_inertia(self, q) -> np.ndarray:
        """Second-order inertia of the foreshortening that :meth:`mass_matrix` leaves out, (..., N+3, N+3).

        The bent boom's point ``l`` sits at ``g + (l - u) e_l + w e_w`` with ``u = int_0^l w'^2 / 2``,
        so its velocity fields are ``a_Omega = J p``, ``a_beta = (l - u) e_w - w e_l`` and
        ``a_Wj = f_j e_w - (int_0^l f_j' w') e_l``.  Their Gram matrix about the composite mass
        centre, less the same with ``u = 0`` (which is :meth:`mass_matrix`), is returned: the
        first-order ``theta``-``W`` coupling ``-kappa h_l G1 W`` (the kinetic term ``-kappa Omega h_l
        W_dot^T G1 W``) and ``O(W^2)`` entries (about 1e-10 of ``M`` at the nominal orbit
        equilibrium).  The latter matter because the clamped-free bases make ``beta`` and ``W``
        nearly redundant in inertia (``M``'s smallest eigenvalue ~1e-9 of its largest): leaving them
        out moves the orbit-on frequencies with the gimbal free by up to 6e-7, a basis-dependent
        error.  Zero for a straight boom and with ``foreshortening=False``.

        With ``F(l) = int_0^l f' f'^T`` (so ``u = W^T F W / 2``, ``int_0^l f' w' = F W``) the
        difference is a polynomial in ``W`` (degree 4) whose coefficients are moments of ``F`` over
        boom and tip (:attr:`_foreshortening_moments`, by Gauss quadrature of the mode shapes), and
        ``beta`` enters only through ``h_w``, ``h_l``; so ``q`` may carry leading batch dimensions
        and be complex (complex-step derivatives), at the cost of a few small matrix products per
        configuration.
        """
        q = np.asarray(q)
        n = self.n_modes
        out = np.zeros((*q.shape[:-1], n + 3, n + 3), dtype=np.result_type(q, float))
        return self._add_foreshortening_inertia(q, out) if self.foreshortening else out

    def _add_foreshortening_inertia(self, q, out) -> np.ndarray:
        """``out += foreshortening_inertia(q)``, in place (each entry's sum rounded as in ``out + F``), and
        ``out``: :meth:`inertia_matrix` adds it to the mass matrix without forming it on its own (one
        ``(..., N + 3, N + 3)`` array less a call)."""
        n, fm, Ms = self.n_modes, self._foreshortening_moments, self.M_s
        W = q[..., 2:]
        geo = self._geometry(q)
        Fw, TW, FF, FFW = self._foreshortening_products(W)
        U0 = 0.5 * np.sum(Fw * W, axis=-1)  # int u dm
        U1 = 0.5 * np.sum(_real_matmul(W, fm.C1) * W, axis=-1)  # int l u dm
        Uf = (TW @ W[..., :, None])[..., 0]  # 2 int u f_j dm
        Wfw = (W[..., None, :] @ TW)[..., 0, :]  # int w (F W)_j dm
        U2 = 0.25 * np.sum(FFW * W, axis=-1)  # int u^2 dm
        free = 1.0 - fm.m_B / Ms  # kappa, by the same rule
        bb = U2 - 2 * U1 + (2 * fm.S1 * U0 - U0**2) / Ms
        cw = free * geo.h_w * U0
        out[..., 0, 0] += bb - 2 * cw
        bc = bb - cw
        out[..., 0, 1] += bc
        out[..., 1, 0] += bc
        out[..., 1, 1] += bb
        bW = Wfw - 0.5 * Uf + (U0[..., None] * fm.P - (W @ fm.P)[..., None] * Fw) / Ms
        out[..., 1, 2 : n + 2] += bW
        out[..., 2 : n + 2, 1] += bW
        bW -= (free * geo.h_l)[..., None] * Fw
        out[..., 0, 2 : n + 2] += bW
        out[..., 2 : n + 2, 0] += bW
        WW = np.multiply(Fw[..., :, None], Fw[..., None, :])  # FF - Fw Fw^T / M_s, without temporaries
        WW /= Ms
        np.subtract(FF, WW, out=WW)
        out[..., 2 : n + 2, 2 : n + 2] += WW
        return out

    def _foreshortening_products(self, W):
        """``(F_0 W, TW, FF, FF W)`` of :meth:`foreshortening_inertia` and :meth:`_foreshortening_velocity_forces`:
        ``int_0^l f' w' dm``, ``int f_j (F W)_a dm`` at ``[j, a]``, ``int (F W)(F W)^T dm`` and that times ``W``,
        batched.  The equations of motion ask for both at the same configurations (the mass matrix, then the
        forces), so the last ones are kept: the same products, computed once (the default model's nonlinear
        response at one step a delay: 1.43 s to 1.27 s per 2000 s)."""
        key = (W.shape, W.dtype.str, W.tobytes())
        memo = self.__dict__.get("_products_memo")
        if memo is not None and memo[0] == key:
            return memo[1]
        fm, n = self._foreshortening_moments, self.n_modes
        FF = _unpacked(_real_matmul(_pair_products(W, fm.pairs), fm.Q), fm.unpack)
        out = (_real_matmul(W, fm.C0), _real_matmul(W, fm.T).reshape(*W.shape[:-1], n, n), FF,
               (FF @ W[..., :, None])[..., 0])
        self.__dict__["_products_memo"] = (key, out)
        return out

    @functools.cached_property
    def _foreshortening_moments(self) -> _ForeshorteningMoments:
        """Configuration-independent moments of ``F(l) = int_0^l f' f'^T`` over boom and tip
        (:meth:`foreshortening_inertia`), by the nested Gauss rule of :attr:`_quadrature`."""
        points, weights, f, partial = self._quadrature
        n = self.n_modes
        sw, ss = partial["slope_whole"], partial["slope_sub"]
        F_cum = np.cumsum(np.einsum("eka,ekb,k->eab", sw, sw, partial["whole_w"]), axis=0)
        F_cum = np.concatenate([np.zeros((1, n, n)), F_cum])
        F = F_cum[partial["element"]] + np.einsum("pka,pkb,pk->pab", ss, ss, partial["sub_w"])
        # the tip mass as one more point: l = L, f = 1, F = F(L)
        m, MT, L = self.config.boom.mass_per_length, self.config.tip.mass, self.config.boom.length
        dm, ls = np.r_[m * weights, MT], np.r_[points, L]
        f, F = np.vstack([f, np.ones(n)]), np.concatenate([F, F_cum[-1:]])
        V = F.reshape(len(dm), n * n)
        Q4 = ((V * dm[:, None]).T @ V).reshape(n, n, n, n)  # int F_ja F_kb dm at [j, a, k, b]
        # W W^T and F F^T are symmetric: on packed pairs a <= b (weight 2 off the diagonal), j <= k
        pairs = np.triu_indices(n)
        j, k = pairs
        a, b = j[:, None], k[:, None]
        Q = (Q4[j, a, k, b] + Q4[j, b, k, a]) * np.where(a == b, 0.5, 1.0)  # [(a, b), (j, k)]
        # R = diag(w) S, S[(a, b), (j, k)] = int F_ab F_jk dm: a Gram matrix of the smooth F(l), numerically of low
        # rank (32 of 136 for 16 cantilever-tip modes); kept as its eigenvalues above eps of the largest, whose
        # discarded rest moves x @ R by less than its own rounding (136 eps ||x|| ||R||): half the products
        lam, U = np.linalg.eigh(Q4[a, b, j, k])
        keep = lam > np.finfo(float).eps * lam[-1]
        R = (np.where(j == k, 1.0, 2.0)[:, None] * U[:, keep] * lam[keep], U[:, keep].T)
        unpack = np.zeros((n, n), dtype=int)
        unpack[pairs] = unpack[pairs[::-1]] = np.arange(len(j))
        return _ForeshorteningMoments(
            C0=np.einsum("p,pab->ab", dm, F), C1=np.einsum("p,p,pab->ab", dm, ls, F),
            T=np.einsum("p,pj,pab->bja", dm, f, F).reshape(n, n * n),
            Q=Q, R=R, pairs=pairs, unpack=unpack, m_B=dm.sum(), S1=dm @ ls, P=dm @ f,
        )

    def inertia_matrix(self, q) -> np.ndarray:
        """The mass matrix of the equations of motion, ``mass_matrix(q) + foreshortening_inertia(q)``:
        the Gram matrix of the foreshortened boom's velocity fields (positive definite), shape
        ``(..., N + 3, N + 3)`` for configurations ``q`` of shape ``(..., N + 2)`` (real or complex)."""
        M = self.mass_matrix(q)
        return self._add_foreshortening_inertia(np.asarray(q), M) if self.foreshortening else M

    @functools.cached_property
    def _quadrature(self):
        """Gauss points on the boom, mode shapes and slopes there, and the pieces of the nested
        rule for ``int_0^l f_j' f_k'`` (:attr:`_foreshortening_moments`)."""
        modes = modal_basis(self.basis).mode_set(self.n_modes, self.config.tip_mass_ratio)
        L = self.config.boom.length
        n_el, k = 2 * self.n_modes + 16, 10
        x, w = np.polynomial.legendre.leggauss(k)
        x, w = (x + 1) / 2, w / 2
        h = L / n_el
        starts = np.arange(n_el) * h
        points = (starts[:, None] + x[None, :] * h).ravel()
        weights = np.tile(w * h, n_el)
        f = modes.shapes(points / L).T
        slope_whole = (modes.shapes(points / L, 1).T / L).reshape(n_el, k, -1)
        element = np.repeat(np.arange(n_el), k)
        sub_points = starts[element][:, None] + (points - starts[element])[:, None] * x[None, :]
        sub_w = (points - starts[element])[:, None] * w[None, :]
        slope_sub = (modes.shapes(sub_points.ravel() / L, 1).T / L).reshape(len(points), k, -1)
        partial = {"slope_whole": slope_whole, "whole_w": w * h, "element": element,
                   "slope_sub": slope_sub, "sub_w": sub_w}
        return points, weights, f, partial

    @functools.cached_property
    def state_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """``(A, B)`` of the first-order linear model on ``x = (q, q_dot, omega_w)`` deviations."""
        lm, nq = self.linear_mechanics, self.n_q
        lu = scipy.linalg.lu_factor(lm.M)
        A = np.zeros((self.n_states, self.n_states))
        A[:nq, nq : 2 * nq] = np.eye(nq)
        A[nq:, :nq] = -scipy.linalg.lu_solve(lu, lm.K[:, :nq])
        A[nq:, nq:] = -scipy.linalg.lu_solve(lu, lm.G)
        B = np.zeros((self.n_states, len(INPUTS)))
        B[nq:] = scipy.linalg.lu_solve(lu, lm.B)
        return A, B


def _complex_step(fun, x0, h: float = 1e-30) -> tuple[np.ndarray, np.ndarray]:
    """Value and Jacobian of ``fun`` at ``x0`` by the complex step (exact to round-off for analytic
    ``fun``): one batched evaluation at ``x0 + i h e_j``; the value is the real part of any row."""
    n = len(x0)
    X = np.tile(np.asarray(x0, dtype=complex), (n, 1)) + 1j * h * np.eye(n)
    Y = fun(X)
    return Y[0].real, Y.imag.T / h


GIMBAL_CONDITIONS = ("free", "locked")


@dataclass(frozen=True, eq=False)
class ModalFrequencies:
    """Natural frequencies of the open-loop satellite, rigid and flexible modes apart.

    Attributes
    ----------
    flexible : ndarray
        Flexible natural frequencies (rad/s), ascending.
    librations : ndarray
        Frequencies (rad/s) of the modes that are rigid without the orbit (gravity-gradient
        librations); empty with the orbit off, where they are exact zero-frequency modes.
    n_rigid : int
        Number of modes that are rigid without the orbit (2 with the gimbal free, 1 locked).
    """

    flexible: np.ndarray
    librations: np.ndarray
    n_rigid: int
    #: Growth rate (1/s, >= 0) of each libration: 0 for a stable one; positive for a statically
    #: unstable (real pair) or flutter-unstable one.  Default: all stable.
    libration_growth_rates: np.ndarray | None = None
    #: Per libration, ``"stable"``, ``"neutral"`` (zero stiffness: a double zero eigenvalue) or
    #: ``"unstable"``.  Default: all stable.
    libration_status: tuple[str, ...] | None = None

    @property
    def stable(self) -> bool:
        """True when every libration is stable (oscillates without growth)."""
        return self.libration_status is None or all(s == "stable" for s in self.libration_status)


def check_gimbal(gimbal) -> str:
    if gimbal not in GIMBAL_CONDITIONS:
        raise ParameterError(f"gimbal must be 'free' or 'locked', got {gimbal!r}")
    return gimbal


def reduced_mechanics(dyn: BoomDynamics, gimbal: str, *, damped: bool = True):
    """``(M, G, K, T)`` of the linearised satellite with the wheel free and the gimbal free or locked.

    The free wheel's momentum is constant, so its inertia drops out of the vehicle's (Routh
    reduction).  Locked, the coordinates are ``(theta, W)`` with ``beta = -f'(0) . W`` (eps fixed);
    ``T`` maps them to ``(theta, beta, W)``.  ``damped=False`` keeps only the gyroscopic part of
    ``G``.
    """
    check_gimbal(gimbal)
    lm, nq = dyn.linear_mechanics, dyn.n_q
    M = lm.M[:nq, :nq].copy()
    M[0, 0] -= dyn.I_w
    G = lm.G[:nq, :nq].copy()
    if not damped:
        G[2:, 2:] -= dyn.damping_matrix
    K = lm.K[:nq, :nq]
    if gimbal == "free":
        T = np.eye(nq)
    else:
        T = np.zeros((nq, nq - 1))
        T[0, 0] = 1.0
        T[1, 1:] = -dyn.modes.root_slope
        T[2:, 1:] = np.eye(dyn.n_modes)
    return T.T @ M @ T, T.T @ G @ T, T.T @ K @ T, T


def modal_frequencies(dyn: BoomDynamics, gimbal: str) -> ModalFrequencies:
    """Undamped natural frequencies with the gimbal free (resonances of ``eps_dot / T_B``) or locked
    (its antiresonances), the wheel free.

    Rigid modes are handled structurally: without the orbit, the stiffness acts on ``W`` alone and
    the rigid coordinates (``theta, beta`` free; ``theta`` locked) are removed exactly by their zero
    momentum (:func:`flexible_modes`); with the orbit, those modes become gravity-gradient
    librations, the same number of lowest modes of the gyroscopic problem
    (:func:`undamped_gyroscopic_frequencies`), reported apart.
    """
    M, G, K, _ = reduced_mechanics(dyn, gimbal, damped=False)
    n_rigid = 2 if gimbal == "free" else 1
    if dyn.omega0 == 0.0:
        omega, _, _ = flexible_modes(M, K[n_rigid:, n_rigid:], n_rigid=n_rigid)
        return ModalFrequencies(flexible=omega, librations=np.zeros(0), n_rigid=n_rigid)
    try:
        freq = undamped_gyroscopic_frequencies(M, G, K)
    except np.linalg.LinAlgError:  # K not positive definite: a statically unstable or neutral vehicle
        freq, growth, status = gyroscopic_modes(M, G, K)
        order = np.r_[np.arange(n_rigid), n_rigid + np.argsort(freq[n_rigid:], kind="stable")]
        return ModalFrequencies(flexible=freq[order][n_rigid:], librations=freq[:n_rigid], n_rigid=n_rigid,
                                libration_growth_rates=growth[:n_rigid], libration_status=status[:n_rigid])
    return ModalFrequencies(flexible=freq[n_rigid:], librations=freq[:n_rigid], n_rigid=n_rigid)
