"""Hill-frame referee about a tilted, pre-deflected equilibrium (any gimbal offset, any beta0).

The radial referee (:mod:`reactionboom.fem.orbit`) is exact only when the boom's tension passes
through the vehicle's mass centre (``g1 = 0``, ``beta0 = 0``).  With a gimbal offset across the
boom the tension has a moment about the vehicle's centre, the satellite tilts in its orbit and the
boom, held at its gimbal angle by a constant torque, is bent by the transverse component of the
tidal load.  This module linearises about that state.  It shares no formula with the
assumed-modes model and none with the radial referee: only the element mesh idea.

Model
-----
* Geometrically exact, inextensible elastica in the orbit plane.  The section angle relative to
  the vehicle is ``psi(s)`` (rad), ``s`` the arc length from the joint; the absolute angle from the
  local vertical is ``phi = theta + psi``.  Positions in the Hill frame (``x`` along-track, ``z``
  radial, up), relative to the vehicle's mass centre::

      rho_J = R(theta) g,   rho(s) = rho_J + int_0^s (sin phi, cos phi) dt,
      R(theta) (a, b) = a (cos theta, -sin theta) + b (sin theta, cos theta).

  The gimbal angle is ``eps = psi(0)``; the tip mass sits at ``rho(L)``.  Bending energy
  ``EI/2 int psi'^2``: the exact curvature of an inextensible elastica, so no foreshortening or
  tension term is modelled -- both follow from the exact kinematics.
* Discretisation: ``psi`` piecewise quadratic and continuous (``2n + 1`` nodes, ``n`` elements),
  which is the slope field of the Hermite cubic displacement of the other referees (the same
  space, so frequencies converge as ``h^4``).  Coordinates ``u = (theta, psi_0, d_1 .. d_2n)``
  with ``d_k = psi_k - psi_{k-1}``: the bending energy acts on the ``d`` of each element alone
  (a 2x2 block), so the two rigid rotations carry exactly zero bending stiffness and their
  gravity-gradient stiffness (``~w0^2``) is never the difference of large numbers.
* Energies about the composite mass centre (its own Hill motion separates exactly in the
  quadratic tidal field and is left out): kinetic ``1/2 [sum m |rho'|^2 - M_s |rho_c'|^2] +
  1/2 I_F theta'^2``, Coriolis ``w0 sum m (x' z - z' x)``, tidal potential
  ``-3/2 w0^2 [sum m z^2 + S_zz(theta)]`` (``z`` radial from the composite mass centre,
  ``S_zz`` the vehicle's own radial second moment), holding torque ``T_B`` doing work on ``eps``.
  Sums over the boom by Gauss quadrature: ``_OUTER`` points per element, and positions at those
  points by a second Gauss rule on ``[s_e, s]``; the integrands are smooth (``psi`` varies by
  ~1e-4 rad), so quadrature adds round-off only.
* Equilibrium: ``eps = beta0`` held, ``theta`` and ``d`` by Newton's method on the exact gradient
  (the Hessian below is its Jacobian).  Linearisation: ``M`` the Gram matrix of the Jacobian
  ``d rho / d u``, ``G = 2 w0 sum m (J_x^T J_z - J_z^T J_x)``, ``K`` the bending block plus the
  exact Hessian of the tidal potential: ``-3 w0^2 [sum m J_z^T J_z + sum m z d^2 z]``, whose second
  part is the tension stiffness ``int P(t) phi_a phi_b dt`` with ``P(t) = 3 w0^2 cos phi(t)
  Z(t)``, ``Z(t)`` the outboard first moment of ``z``, plus the joint's and the vehicle's terms.
* Gimbal free: ``psi_0`` is a coordinate and the holding torque stays constant (an input, no
  stiffness).  Locked: ``psi_0 = beta0``.  Frequencies from ``M u'' + G u' + K u = 0`` in
  flexibility form: with ``K = L_K L_K^T``, ``M = L_M L_M^T`` the real skew matrix
  ``[[-L_K^-1 G L_K^-T, -L_K^-1 L_M], [L_M^T L_K^-T, 0]]`` has eigenvalues ``+-i / omega``, so each
  frequency carries ``eps omega / omega_min`` relative error (librations ~eps).  Requires ``K``
  positive definite (a statically stable equilibrium); otherwise :class:`ParameterError`.

Limits: planar, circular orbit, Hill's tidal field, inextensible Euler-Bernoulli boom, point tip
mass, wheel not modelled (it spins freely at zero relative speed; see :func:`tilted_matrices`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import linalg

from ..errors import ParameterError
from ..params import Config
from .elements import check_beta0, check_choice, check_count

_OUTER = 6  # Gauss points per element for the sums over the boom
_INNER = 6  # Gauss points on [s_e, s] for the positions and Jacobians at those points
_NEWTON_TOLERANCE = 1e-14  # relative step of the equilibrium iteration
#: Default mesh: first three librations/flexible frequencies converged to ~1e-10 (h^4, as the
#: other referees; measured in tests/test_fem_tilted.py).
DEFAULT_TILTED_ELEMENTS = 160


@dataclass(frozen=True)
class TiltedEquilibrium:
    """The orbit equilibrium with the gimbal held at ``beta0``.

    Attributes
    ----------
    tilt : float
        Vehicle attitude from the local vertical, ``theta0`` (rad).
    holding_torque : float
        Gimbal torque that holds ``eps = beta0`` (N m).
    tip_deflection : float
        Tip displacement normal to the boom's root tangent (m).
    psi : numpy.ndarray
        Section angles relative to the vehicle at the ``2n + 1`` nodes (rad).
    """

    tilt: float
    holding_torque: float
    tip_deflection: float
    psi: np.ndarray


@dataclass(frozen=True)
class TiltedMatrices:
    """``M u'' + G u' + K u = B T`` linearised about :class:`TiltedEquilibrium`.

    Attributes
    ----------
    mass, gyroscopic, stiffness : numpy.ndarray
        M (symmetric positive definite), G (skew) and K (symmetric).
    gimbal_torque : numpy.ndarray
        Generalised force of a unit gimbal torque (its virtual work ``T_B d eps``); zero locked.
    names : tuple of str
        ``("theta", "psi0", "d1", ...)`` (free) or ``("theta", "d1", ...)`` (locked).
    equilibrium : TiltedEquilibrium
        The state linearised about.
    """

    mass: np.ndarray
    gyroscopic: np.ndarray
    stiffness: np.ndarray
    gimbal_torque: np.ndarray
    names: tuple[str, ...]
    equilibrium: TiltedEquilibrium


@dataclass(frozen=True)
class TiltedFrequencies:
    """Librations and flexible frequencies (rad/s) about the tilted equilibrium, both gimbals.

    Attributes
    ----------
    free, locked : numpy.ndarray
        Flexible frequencies, ascending.
    librations_free : numpy.ndarray
        The two librations, gimbal free.
    librations_locked : numpy.ndarray
        The one libration, gimbal locked.
    equilibrium : TiltedEquilibrium
    n_elements : int
    """

    free: np.ndarray
    locked: np.ndarray
    librations_free: np.ndarray
    librations_locked: np.ndarray
    equilibrium: TiltedEquilibrium
    n_elements: int


def _gauss(k: int):
    x, w = np.polynomial.legendre.leggauss(k)
    return (x + 1) / 2, w / 2


def _lagrange(xi):
    """Quadratic Lagrange shapes on ``[0, 1]`` (nodes 0, 1/2, 1) and their ``xi``-derivatives."""
    shapes = np.stack([(1 - xi) * (1 - 2 * xi), 4 * xi * (1 - xi), xi * (2 * xi - 1)])
    slopes = np.stack([4 * xi - 3, 4 - 8 * xi, 4 * xi - 1])
    return shapes, slopes


class _Elastica:
    """Positions, Jacobians and energies of the discretised satellite at one configuration.

    Coordinates ``u = (theta, psi_0, d_1, ..., d_2n)`` (all of them; the gimbal condition selects
    columns later).  ``phi_a(t) = d phi / d u_a``: 1 for ``theta`` and ``psi_0``; for ``d_j`` the
    step ``sum_{k >= j} N_k(t)`` (1 past node ``j``, ``L1 + L2`` or ``L2`` inside its element).
    """

    def __init__(self, config: Config, n: int, u: np.ndarray):
        boom, vehicle = config.boom, config.vehicle
        self.n, self.h, self.length = n, boom.length / n, boom.length
        self.m, self.tip, self.EI = boom.mass_per_length, config.tip.mass, boom.EI
        self.total = config.total_mass
        self.g1, self.g2 = vehicle.gimbal_offset
        self.inertia = vehicle.pitch_inertia
        self.s_xx_minus_s_zz = -vehicle.roll_minus_yaw  # vehicle's in-plane second moments
        self.u = np.asarray(u, dtype=float)
        self.size = 2 * n + 2
        theta = self.u[0]
        psi_nodes = self.u[1] + np.concatenate([[0.0], np.cumsum(self.u[2:])])
        self.psi_nodes = psi_nodes
        c, s = math.cos(theta), math.sin(theta)
        self.joint = np.array([self.g1 * c + self.g2 * s, -self.g1 * s + self.g2 * c])
        self.theta = theta
        xo, wo = _gauss(_OUTER)
        xi_, wi = _gauss(_INNER)
        h = self.h
        # outer points and, for each, the inner rule on [0, xo] (element coordinates)
        self.outer_xi, self.outer_w = xo, wo * h
        inner_xi = xo[:, None] * xi_[None, :]  # (outer, inner)
        inner_w = xo[:, None] * wi[None, :] * h
        full_xi, full_w = xi_, wi * h  # whole element
        starts = np.arange(n) * h
        local = np.stack([psi_nodes[0:-1:2], psi_nodes[1::2], psi_nodes[2::2]], axis=1)  # (n, 3)

        def angles(xi):
            shapes, _ = _lagrange(xi)
            return theta + np.tensordot(local, shapes, axes=(1, 0))  # (n, *xi.shape)

        def steps(xi):  # phi_a of the element's own d's: d_{2e+1} -> L1 + L2, d_{2e+2} -> L2
            shapes, _ = _lagrange(xi)
            return np.stack([shapes[1] + shapes[2], shapes[2]])

        # --- positions: element integrals, then partial integrals to the outer points ---------
        phi_full = angles(full_xi)  # (n, inner)
        tangent_full = np.stack([np.sin(phi_full), np.cos(phi_full)])  # (2, n, inner)
        element_chord = tangent_full @ full_w  # (2, n)
        node_pos = self.joint[:, None] + np.concatenate(
            [np.zeros((2, 1)), np.cumsum(element_chord, axis=1)], axis=1)  # (2, n + 1)
        phi_in = angles(inner_xi)  # (n, outer, inner)
        tangent_in = np.stack([np.sin(phi_in), np.cos(phi_in)])
        self.points = node_pos[:, :-1, None] + np.einsum("cnoi,oi->cno", tangent_in, inner_w)
        self.tip_pos = node_pos[:, -1]
        self.s = starts[:, None] + xo[None, :] * h  # (n, outer)
        # --- Jacobians d rho / d u at the outer points and the tip ---------------------------
        normal_full = np.stack([np.cos(phi_full), -np.sin(phi_full)])  # d tangent / d phi
        normal_in = np.stack([np.cos(phi_in), -np.sin(phi_in)])
        size = self.size
        elem = np.zeros((2, n, size))  # int over element e of normal * phi_a
        whole = normal_full @ full_w  # (2, n): phi_a = 1 on the element
        own = np.einsum("cni,ki,i->ckn", normal_full, steps(full_xi), full_w)  # (2, 2, n)
        partial_whole = np.einsum("cnoi,oi->cno", normal_in, inner_w)
        partial_own = np.einsum("cnoi,koi,oi->ckno", normal_in, steps(inner_xi), inner_w)
        e_idx = np.arange(n)
        # d_j with j <= 2e is 1 on element e; theta and psi_0 likewise
        mask = np.zeros((n, size))
        mask[:, 0] = mask[:, 1] = 1.0
        for e in range(n):
            mask[e, 2 : 2 + 2 * e] = 1.0
        elem += whole[:, :, None] * mask[None]
        elem[:, e_idx, 2 + 2 * e_idx] += own[:, 0]
        elem[:, e_idx, 3 + 2 * e_idx] += own[:, 1]
        # first element on which phi_a = 1: 0 for theta and psi_0, ceil(j / 2) for d_j
        self.first = np.concatenate([[0, 0], (np.arange(1, 2 * n + 1) + 1) // 2])
        cumulative = np.concatenate([np.zeros((2, 1, size)), np.cumsum(elem, axis=1)], axis=1)
        joint_rate = np.array([self.joint[1], -self.joint[0]])  # d rho_J / d theta
        base = cumulative.copy()
        base[:, :, 0] += joint_rate[:, None]
        jac = np.repeat(base[:, :-1, None, :], _OUTER, axis=2)  # (2, n, outer, size)
        jac += partial_whole[..., None] * mask[None, :, None, :]
        for e in range(n):
            jac[:, e, :, 2 + 2 * e] += partial_own[:, 0, e]
            jac[:, e, :, 3 + 2 * e] += partial_own[:, 1, e]
        self.jac = jac
        self.tip_jac = base[:, -1]
        self.weights = self.m * np.broadcast_to(self.outer_w, (n, _OUTER))
        mass_moment = np.einsum("no,cno->c", self.weights, self.points) + self.tip * self.tip_pos
        self.centre = mass_moment / self.total  # composite mass centre from the vehicle's
        self.centre_jac = (np.einsum("no,cnoa->ca", self.weights, jac) + self.tip * self.tip_jac) / self.total
        # --- for the tension stiffness: Z(t) at the full-element inner points -----------------
        self.phi_full, self.full_w, self.full_xi = phi_full, full_w, full_xi
        self.node_pos, self.tangent_in, self.inner_w, self.mask = node_pos, tangent_in, inner_w, mask
        self.steps_full = steps(full_xi)
        self.starts = starts
        _, slopes = _lagrange(full_xi)
        self.bend = np.stack([slopes[1] + slopes[2], slopes[2]]) / self.h  # d psi' / d d_local

    # --- energies and derivatives ---------------------------------------------------------------
    def radial(self):
        """Radial positions from the composite mass centre: outer points (n, outer), tip."""
        return self.points[1] - self.centre[1], self.tip_pos[1] - self.centre[1]

    def gram(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """``sum m A^T B - M_s A_c^T B_c`` for components ``a``, ``b`` (0 = x, 1 = z)."""
        ja, jb = self.jac[a], self.jac[b]
        out = np.einsum("no,noi,noj->ij", self.weights, ja, jb)
        out += self.tip * np.outer(self.tip_jac[a], self.tip_jac[b])
        return out - self.total * np.outer(self.centre_jac[a], self.centre_jac[b])

    def mass(self) -> np.ndarray:
        m = self.gram(0, 0) + self.gram(1, 1)
        m[0, 0] += self.inertia
        return 0.5 * (m + m.T)

    def gyroscopic(self, rate: float) -> np.ndarray:
        a = self.gram(0, 1)
        return 2.0 * rate * (a - a.T)

    def bending(self) -> tuple[float, np.ndarray, np.ndarray]:
        """Bending energy, gradient and Hessian (block-diagonal on the ``d`` of each element)."""
        d = self.u[2:].reshape(self.n, 2)
        curvature = np.einsum("ki,nk->ni", self.bend, d)  # (n, inner)
        energy = 0.5 * self.EI * np.sum(curvature**2 * self.full_w)
        grad = np.zeros(self.size)
        grad[2:] = self.EI * np.einsum("ni,ki,i->nk", curvature, self.bend, self.full_w).ravel()
        block = self.EI * np.einsum("ki,li,i->kl", self.bend, self.bend, self.full_w)
        hess = np.zeros((self.size, self.size))
        for e in range(self.n):
            hess[2 + 2 * e : 4 + 2 * e, 2 + 2 * e : 4 + 2 * e] = block
        return energy, grad, hess

    def tidal_gradient(self, rate: float) -> np.ndarray:
        z, z_tip = self.radial()
        grad = np.einsum("no,no,noa->a", self.weights, z, self.jac[1]) + self.tip * z_tip * self.tip_jac[1]
        grad = -3.0 * rate**2 * grad
        grad[0] -= 1.5 * rate**2 * self.s_xx_minus_s_zz * math.sin(2 * self.theta)
        return grad

    def outboard_moment(self):
        """``Z(t) = int_t^L m z ds + M_T z(L)`` at the full-element inner points (n, inner).

        ``int_t^L z ds = (L - t) z(t) + int_t^L (L - s) cos phi(s) ds`` (by parts): only single
        integrals of the smooth ``cos phi``.
        """
        h, length = self.h, self.length
        t = self.starts[:, None] + self.full_xi[None, :] * h
        cos_full = np.cos(self.phi_full)
        element = np.sum(cos_full * (length - t) * self.full_w, axis=1)  # int over element
        after = np.concatenate([np.cumsum(element[::-1])[::-1][1:], [0.0]])  # elements > e
        # partial: int_t^{s_{e+1}} (L - s) cos phi ds, Gauss on [t, s_{e+1}]
        xi_, wi = _gauss(_INNER)
        lo = self.full_xi[:, None]
        sub_xi = lo + (1 - lo) * xi_[None, :]  # (inner_t, inner)
        sub_w = (1 - lo) * wi[None, :] * h
        shapes, _ = _lagrange(sub_xi)
        local = np.stack([self.psi_nodes[0:-1:2], self.psi_nodes[1::2], self.psi_nodes[2::2]], axis=1)
        phi_sub = self.theta + np.tensordot(local, shapes, axes=(1, 0))  # (n, inner_t, inner)
        s_sub = self.starts[:, None, None] + sub_xi[None] * h
        partial = np.sum(np.cos(phi_sub) * (length - s_sub) * sub_w[None], axis=2)
        # z(t) at the inner points: node position + int_{s_e}^t cos phi
        sub_xi0 = lo * xi_[None, :]
        sub_w0 = lo * wi[None, :] * h
        shapes0, _ = _lagrange(sub_xi0)
        phi0 = self.theta + np.tensordot(local, shapes0, axes=(1, 0))
        z_t = self.node_pos[1, :-1, None] + np.sum(np.cos(phi0) * sub_w0[None], axis=2) - self.centre[1]
        _, z_tip = self.radial()
        return self.m * ((length - t) * z_t + partial + after[:, None]) + self.tip * z_tip

    def tidal_hessian(self, rate: float) -> np.ndarray:
        z, z_tip = self.radial()
        hess = self.gram(1, 1)
        # sum m z d^2 z: joint (-z_J on theta theta) and the elastica (-int cos phi Z phi_a phi_b)
        boom_moment = float(np.sum(self.weights * z) + self.tip * z_tip)
        second = np.zeros((self.size, self.size))
        second[0, 0] -= self.joint[1] * boom_moment
        weight = np.cos(self.phi_full) * self.outboard_moment() * self.full_w  # (n, inner)
        # int over element e of weight phi_a phi_b: phi_a = 1 for a in the element's prefix set
        # (theta, psi_0, d_j with j <= 2e), or the element's own steps (d_{2e+1}, d_{2e+2})
        whole = weight.sum(axis=1)  # (n,)
        cross = weight @ self.steps_full.T  # (n, 2)
        own = np.einsum("ni,ki,li->nkl", weight, self.steps_full, self.steps_full)  # (n, 2, 2)
        suffix = np.concatenate([np.cumsum(whole[::-1])[::-1], [0.0]])  # sum over elements >= e
        second -= suffix[np.maximum.outer(self.first, self.first)]
        for e in range(self.n):
            prefix = self.mask[e] * cross[e][:, None]  # (2, size)
            rows = slice(2 + 2 * e, 4 + 2 * e)
            second[rows] -= prefix
            second[:, rows] -= prefix.T
            second[rows, rows] -= own[e]
        hess = hess + second
        hess = -3.0 * rate**2 * hess
        hess[0, 0] -= 3.0 * rate**2 * self.s_xx_minus_s_zz * math.cos(2 * self.theta)
        return 0.5 * (hess + hess.T)

    def tip_deflection(self) -> float:
        """Tip displacement normal to the root tangent: ``int_0^L sin(psi - psi(0)) ds``."""
        root = self.theta + self.psi_nodes[0]
        chord = self.tip_pos - self.joint
        return float(chord[0] * math.cos(root) - chord[1] * math.sin(root))


def _check(config, n_elements, gimbal=None):
    if not isinstance(config, Config):
        raise ParameterError(f"config must be a reactionboom.params.Config, got {type(config).__name__}")
    n = check_count("n_elements", n_elements)
    if gimbal is not None:
        check_choice("gimbal", gimbal, ("free", "locked"))
    return n


def tilted_equilibrium(config, *, n_elements: int = DEFAULT_TILTED_ELEMENTS, beta0: float = 0.0,
                       rate: float | None = None) -> TiltedEquilibrium:
    """Equilibrium on the orbit with the gimbal angle held at ``beta0`` (Newton's method).

    Parameters
    ----------
    config : reactionboom.params.Config
    n_elements : int, optional
    beta0 : float, optional
        Gimbal angle held (rad): the boom's root tangent relative to the vehicle's ``+z``.
    rate : float, optional
        Orbital rate (rad/s); default ``config.orbit.rate``.
    """
    n = _check(config, n_elements)
    return _equilibrium(config, n, check_beta0(beta0), config.orbit.rate if rate is None else rate)[0]


def _equilibrium(config, n: int, beta0: float, rate: float):
    u = np.zeros(2 * n + 2)
    u[1] = beta0
    unknowns = np.r_[0, 2 : 2 * n + 2]
    for _ in range(50):
        state = _Elastica(config, n, u)
        _, bend_grad, bend_hess = state.bending()
        grad = bend_grad + state.tidal_gradient(rate)
        if rate == 0.0:
            break
        hess = bend_hess + state.tidal_hessian(rate)
        step = np.linalg.solve(hess[np.ix_(unknowns, unknowns)], -grad[unknowns])
        u[unknowns] += step
        if np.max(np.abs(step) / (1.0 + np.abs(u[unknowns]))) < _NEWTON_TOLERANCE:
            state = _Elastica(config, n, u)
            _, bend_grad, _ = state.bending()
            grad = bend_grad + state.tidal_gradient(rate)
            break
    else:  # pragma: no cover
        raise RuntimeError("the tilted equilibrium did not converge")
    eq = TiltedEquilibrium(tilt=float(u[0]), holding_torque=float(grad[1]),
                           tip_deflection=state.tip_deflection(), psi=state.psi_nodes.copy())
    return eq, state


def tilted_matrices(config, *, n_elements: int = DEFAULT_TILTED_ELEMENTS, gimbal: str,
                    beta0: float = 0.0, coriolis: bool = True) -> TiltedMatrices:
    """``M, G, K`` and the gimbal-torque vector linearised about the tilted equilibrium.

    Parameters
    ----------
    config : reactionboom.params.Config
        The satellite (``config.wheel`` and ``config.damping`` are not used).
    n_elements : int, optional
    gimbal : {"free", "locked"}
    beta0 : float, optional
        Gimbal angle held (rad).
    coriolis : bool, optional
        ``False`` drops the Coriolis matrix (a diagnostic: stiffness effects alone).
    """
    n = _check(config, n_elements, gimbal)
    rate = config.orbit.rate
    eq, state = _equilibrium(config, n, check_beta0(beta0), rate)
    keep = np.arange(state.size) if gimbal == "free" else np.r_[0, 2 : state.size]
    sel = np.ix_(keep, keep)
    stiffness = state.bending()[2] + (state.tidal_hessian(rate) if rate else 0.0)
    gyroscopic = state.gyroscopic(rate) if coriolis else np.zeros((state.size, state.size))
    torque = np.zeros(state.size)
    torque[1] = 1.0
    names = ("theta", "psi0", *(f"d{k}" for k in range(1, 2 * n + 1)))
    return TiltedMatrices(state.mass()[sel], gyroscopic[sel], stiffness[sel], torque[keep],
                          tuple(names[k] for k in keep), eq)


def gyroscopic_frequencies(mass, gyroscopic, stiffness) -> np.ndarray:
    """Frequencies (rad/s, ascending) of ``M u'' + G u' + K u = 0`` for ``M, K`` positive definite.

    Flexibility form (module docstring): ``1 / omega`` are the eigenvalues of a Hermitian matrix,
    so the low frequencies are accurate relative to themselves.
    """
    try:
        lk = linalg.cholesky(0.5 * (stiffness + stiffness.T), lower=True)
    except linalg.LinAlgError:
        raise ParameterError("the tilted equilibrium is not statically stable (stiffness not "
                             "positive definite)") from None
    lm = linalg.cholesky(0.5 * (mass + mass.T), lower=True)
    coupling = linalg.solve_triangular(lk, lm, lower=True)  # L_K^-1 L_M
    spin = linalg.solve_triangular(lk, linalg.solve_triangular(lk, gyroscopic, lower=True).T, lower=True).T
    size = mass.shape[0]
    inverse = np.block([[-0.5 * (spin - spin.T), -coupling], [coupling.T, np.zeros((size, size))]])
    mu = linalg.eigvalsh(1j * inverse)
    return np.sort(1.0 / mu[mu > 0])


def second_order_closed_loop_poles(mass, gyroscopic, stiffness, e_theta, e_eps, wheel_inertia: float, gimbal,
                                   wheel) -> np.ndarray:
    """Poles (1/s) of ``M u'' + G u' + K u = e_eps T_B`` with a reaction wheel and both loops closed.

    The wheel (inertia ``I_w``, spinning with the vehicle's ``theta = e_theta^T u``) is driven by
    ``T_W`` relative to it; the laws are those of reactionboom.loops without delay or filters:
    ``T_B = K_B theta - D_B eps_dot`` and ``T_W = K_W (theta + eps) - K_W D_W omega_w``, ``eps =
    e_eps^T u`` (``gimbal`` and ``wheel`` need only the attributes ``K_B, D_B`` and ``K_W, D_W``).  The
    eigenvalues ``1 / s`` of ``A^-1 E`` (``E x_dot = A x``) are computed, so the slow poles (librations,
    the wheel) come out to about eps relative to themselves beside the mesh's fast modes.  Used as the
    referee of the closed loop (tests/test_fem_tilted.py) and on Ritz reductions of it.
    """
    size = mass.shape[0]
    E = np.zeros((2 * size + 1, 2 * size + 1))
    E[:size, :size] = np.eye(size)
    E[size : 2 * size, size : 2 * size] = mass + wheel_inertia * np.outer(e_theta, e_theta)
    E[size : 2 * size, 2 * size] = E[2 * size, size : 2 * size] = wheel_inertia * e_theta
    E[2 * size, 2 * size] = wheel_inertia
    A = np.zeros_like(E)
    A[:size, size : 2 * size] = np.eye(size)
    A[size : 2 * size, :size] = -(stiffness - gimbal.K_B * np.outer(e_eps, e_theta))
    A[size : 2 * size, size : 2 * size] = -(gyroscopic + gimbal.D_B * np.outer(e_eps, e_eps))
    A[2 * size, :size] = wheel.K_W * (e_theta + e_eps)
    A[2 * size, 2 * size] = -wheel.K_W * wheel.D_W
    mu = linalg.eigvals(linalg.solve(A, E))
    return 1.0 / mu[np.abs(mu) > 0]


def tilted_frequencies(config, *, n_elements: int = DEFAULT_TILTED_ELEMENTS, n_modes: int | None = None,
                       beta0: float = 0.0, coriolis: bool = True) -> TiltedFrequencies:
    """Librations and flexible frequencies about the tilted equilibrium, gimbal free and locked.

    Parameters
    ----------
    config : reactionboom.params.Config
        The satellite, orbit on (``config.orbit.rate > 0``).
    n_elements : int, optional
    n_modes : int or None, optional
        Flexible frequencies kept per condition (default: all).
    beta0 : float, optional
        Gimbal angle held (rad).
    coriolis : bool, optional
        As :func:`tilted_matrices`.
    """
    n_modes = check_count("n_modes", n_modes, allow_none=True)
    if not config.orbit.rate > 0:
        raise ParameterError("tilted_frequencies needs the orbit on (config.orbit.rate > 0)")
    out = {}
    for gimbal, n_rot in (("free", 2), ("locked", 1)):
        mats = tilted_matrices(config, n_elements=n_elements, gimbal=gimbal, beta0=beta0,
                               coriolis=coriolis)
        omega = gyroscopic_frequencies(mats.mass, mats.gyroscopic, mats.stiffness)
        out[gimbal] = (omega[:n_rot], omega[n_rot:] if n_modes is None else omega[n_rot : n_rot + n_modes])
    return TiltedFrequencies(out["free"][1], out["locked"][1], out["free"][0], out["locked"][0],
                             mats.equilibrium, check_count("n_elements", n_elements))
