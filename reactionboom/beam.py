"""Boom mode library: uniform Euler-Bernoulli beam modes, with or without a tip mass.

Pure numpy/scipy.  Everything here is nondimensional: ``xi = x / L`` in ``[0, 1]``, frequency
parameter ``lambda = beta L`` with ``omega = lambda^2 sqrt(EI / (m L^4))``, tip-mass ratio
``mu = M_T / (m L)``.  Mode shapes are normalised to 1 at the tip (``F_i(1) = 1``), as in the paper,
so a modal amplitude is that mode's share of the tip deflection.

Boundary conditions (the root is at ``xi = 0``, the free end with the tip mass at ``xi = 1``)

``"pinned-free"``
    ``F(0) = F''(0) = 0``, ``F''(1) = 0``, ``F'''(1) = -mu lambda^4 F(1)``.  The rigid rotation about
    the pin (``lambda = 0``) is excluded from the flexible modes.  Scaled characteristic equation
    (the textbook one divided by ``cosh lambda``)::

        sin(l) - cos(l) tanh(l) + 2 mu l sin(l) tanh(l) = 0

``"clamped-free"``
    ``F(0) = F'(0) = 0``, same free end.  Characteristic equation divided by ``cosh lambda``::

        sech(l) + cos(l) + mu l (cos(l) tanh(l) - sin(l)) = 0

The tip condition is the point mass's equation of motion, ``EI w'''(L) = M_T w_tt(L)``; with
``mu = 1`` it reproduces the published clamped-free ``lambda^2 = 1.557298, 16.25009, 50.89584``.

Each boundary condition is one :class:`BoundaryCondition` entry of :data:`BOUNDARY_CONDITIONS`
(its frequency equation, its root brackets and its shapes); :func:`register_boundary_condition`
adds one, and :func:`mode_set` and everything above it use it without further edits.

Numerical traps avoided (docs/numerical-methods.md, "Stable beam shapes and roots"): shapes are
written in the bounded basis ``cos(l xi), sin(l xi), exp(-l xi), exp(-l (1 - xi))`` with
coefficients in closed form, so there is no ``cosh - cos`` cancellation and no overflow at mode
100 (``l ~ 315``); the characteristic equations are divided by ``cosh`` and solved by Brent's
method in brackets that interlacing makes exact: adding a tip mass lowers every eigenvalue toward
those of the problem with the tip pinned, so ``lambda_n(mu)`` lies in
``(lambda_n(inf), lambda_n(0)]`` (pinned-free) and ``(lambda_{n-1}(inf), lambda_n(0)]``
(clamped-free).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from .errors import ParameterError, check_finite

_GAUSS_POINTS = 20


def _check_n(n) -> int:
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise ParameterError(f"n (number of modes) must be a positive integer, got {n!r}")
    return int(n)


def _tanh_sech(lam: float) -> tuple[float, float]:
    e2 = math.exp(-2.0 * lam)
    return (1.0 - e2) / (1.0 + e2), 2.0 * math.exp(-lam) / (1.0 + e2)


# A frequency parameter is held as ``lambda = k pi + delta`` (k an integer, delta a float in
# (0, pi)): near a multiple of pi, sin(lambda) is then known to full relative precision, which the
# tip normalisation of heavy-tip modes needs (their tip value is ~ 1 / (mu lambda) of their scale).
def _sin_cos(k: int, delta: float) -> tuple[float, float]:
    sign = -1.0 if k % 2 else 1.0
    return sign * math.sin(delta), sign * math.cos(delta)


def _pinned_free_equation(delta: float, k: int, mu: float) -> float:
    lam = k * math.pi + delta
    th, _ = _tanh_sech(lam)
    s, c = _sin_cos(k, delta)
    return s - c * th + 2.0 * mu * lam * s * th


def _clamped_free_equation(delta: float, k: int, mu: float) -> float:
    lam = k * math.pi + delta
    th, sech = _tanh_sech(lam)
    s, c = _sin_cos(k, delta)
    return sech + c + mu * lam * (c * th - s)


def _root(fun, k: int, lo: float, hi: float, mu: float) -> float:
    """Root ``delta`` in ``[lo, hi]`` of ``fun(delta, k, mu)``."""
    flo, fhi = fun(lo, k, mu), fun(hi, k, mu)
    if flo == 0.0:
        return lo
    if fhi == 0.0:
        return hi
    if flo * fhi > 0:
        # The brackets are exact by interlacing; a tip-mass ratio so small that it moves the root by
        # less than round-off leaves the bracket end's value at round-off with either sign.
        end, value = (lo, flo) if abs(flo) < abs(fhi) else (hi, fhi)
        if abs(value) < 64 * np.finfo(float).eps:
            return end
        raise RuntimeError(f"no sign change of the frequency equation in [{lo}, {hi}] + {k} pi")  # pragma: no cover
    return brentq(fun, lo, hi, args=(k, mu), xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=200)


@functools.lru_cache(maxsize=64)
def _tip_pinned_roots(n: int) -> tuple[float, ...]:
    """``delta_k`` of the roots ``k pi + delta_k`` of ``tan l = tanh l`` (pinned-free with mu = 0,
    or clamped-pinned), k = 1..n, one in each ``(k pi, k pi + pi/2)``."""
    return tuple(_root(_pinned_free_equation, k, 0.0, math.pi / 2, 0.0) for k in range(1, n + 1))


@functools.lru_cache(maxsize=64)
def _clamped_free_uniform_roots(n: int) -> tuple[float, ...]:
    """``delta`` of the roots ``(k - 1) pi + delta`` of ``1 + cos l cosh l = 0``, k = 1..n, one in
    each ``((k - 1) pi, k pi)``."""
    return tuple(_root(_clamped_free_equation, k - 1, 0.0, math.pi, 0.0) for k in range(1, n + 1))


def _phase(shift: np.ndarray, delta: np.ndarray):
    """``lambda``, ``sin lambda``, ``cos lambda`` (to full relative precision) and ``exp(-lambda)``."""
    lam = shift * np.pi + delta
    sign = np.where(shift % 2, -1.0, 1.0)
    return lam, sign * np.sin(delta), sign * np.cos(delta), np.exp(-lam)


def _pinned_free_coefficients(shift: np.ndarray, delta: np.ndarray, mu: float):
    # sin(l xi) + sin(l) sinh(l xi) / sinh(l); tip value 2 sin(l)
    lam, s, _, e = _phase(shift, delta)
    k = s / (1.0 - e * e)
    return np.stack([np.zeros_like(lam), np.ones_like(lam), -k * e, k], axis=1), 2.0 * s


def _clamped_free_coefficients(shift: np.ndarray, delta: np.ndarray, mu: float):
    # cosh(l xi) - cos(l xi) + b (sinh(l xi) - sin(l xi)), b = -(cosh l + cos l)/(sinh l + sin l);
    # tip value 2 (cosh l sin l - cos l sinh l) / (sinh l + sin l), where on a root
    # sin l - cos l tanh l = (sech l + cos l) / (mu l)
    lam, s, c, e = _phase(shift, delta)
    den = 1.0 - e * e + 2.0 * s * e
    coef = np.stack(
        [-np.ones_like(lam), (1.0 + e * e + 2.0 * c * e) / den, (1.0 + (s + c) * e) / den, (s - c - e) / den],
        axis=1,
    )
    # the direct form cancels for heavy tips, the root relation is round-off over mu l for light ones
    sech = 2.0 * e / (1.0 + e * e)
    heavy = mu * lam > 1.0
    tip = np.where(
        heavy,
        2.0 * (1.0 + e * e) * (sech + c) / (np.where(heavy, mu * lam, 1.0) * den),
        2.0 * (s * (1.0 + e * e) - c * (1.0 - e * e)) / den,
    )
    return coef, tip


@dataclass(frozen=True)
class BoundaryCondition:
    """One root condition of the boom (the free end at ``xi = 1`` carries the tip mass): a registry entry.

    An entry holds what the mode library needs to know about the condition, as functions of a root
    held as ``lambda = k pi + delta`` (integer shift ``k``, offset ``delta``); :func:`mode_set` and
    everything above it work with any registered entry (:func:`register_boundary_condition`).

    Attributes
    ----------
    name : str
        Registry key, e.g. ``"pinned-free"``.
    equation : callable
        ``equation(delta, k, mu) -> float``: the frequency equation, divided by ``cosh lambda`` so
        that it stays bounded.
    uniform_roots : callable
        ``uniform_roots(n) -> (shift, delta)``: the first ``n`` flexible roots of the uniform boom
        (``mu = 0``), shift an integer array and delta a tuple.  They are the upper brackets of the
        roots with a tip mass.
    tip_pinned_roots : callable
        ``tip_pinned_roots(n) -> delta``: the lower brackets, in the same shifts, the roots of the
        problem with the tip pinned (``mu -> inf``).  Adding a tip mass lowers every root toward
        them (interlacing), so ``lambda_i(mu)`` lies in ``(lower_i, upper_i]``.
    coefficients : callable
        ``coefficients(shift, delta, mu) -> (coef, tip)``: coefficients ``(n, 4)`` of the bounded
        basis ``cos(l xi), sin(l xi), exp(-l xi), exp(-l (1 - xi))`` and the shapes' tip values
        ``(n,)``, by which they are divided.
    """

    name: str
    equation: Callable[[float, int, float], float] = field(repr=False)
    uniform_roots: Callable[[int], tuple[np.ndarray, tuple[float, ...]]] = field(repr=False)
    tip_pinned_roots: Callable[[int], tuple[float, ...]] = field(repr=False)
    coefficients: Callable[[np.ndarray, np.ndarray, float], tuple[np.ndarray, np.ndarray]] = field(repr=False)

    def roots(self, n: int, mu: float) -> tuple[np.ndarray, np.ndarray]:
        """Integer shifts k and offsets delta of the first n flexible roots ``k pi + delta``."""
        shift, upper = self.uniform_roots(n)
        if mu == 0.0:
            return shift, np.array(upper)
        lower = self.tip_pinned_roots(n)
        delta = [_root(self.equation, k, lo, hi, mu) for k, lo, hi in zip(shift, lower, upper, strict=True)]
        return shift, np.array(delta)


# pinned-free: the rigid rotation about the pin (lambda = 0) is not counted, so mode k sits in
# (k pi, k pi + pi/2]; the tip held gives pinned-pinned, k pi.
PINNED_FREE = BoundaryCondition(
    name="pinned-free",
    equation=_pinned_free_equation,
    uniform_roots=lambda n: (np.arange(1, n + 1), _tip_pinned_roots(n)),
    tip_pinned_roots=lambda n: (0.0,) * n,
    coefficients=_pinned_free_coefficients,
)

# clamped-free: mode k sits in ((k - 1) pi, k pi); the tip held gives clamped-pinned,
# whose roots are those of tan l = tanh l, one mode lower.
CLAMPED_FREE = BoundaryCondition(
    name="clamped-free",
    equation=_clamped_free_equation,
    uniform_roots=lambda n: (np.arange(0, n), _clamped_free_uniform_roots(n)),
    tip_pinned_roots=lambda n: (0.0, *_tip_pinned_roots(n - 1)) if n > 1 else (0.0,),
    coefficients=_clamped_free_coefficients,
)


class _Registry(dict):
    """Entries of one kind by name, in registration order (iterating gives the names); never replaced,
    since what is built from an entry is cached by its name."""

    def __init__(self, kind: type, noun: str, key: str):
        super().__init__()
        self.kind, self.noun, self.key = kind, noun, key

    def add(self, entry):
        if not isinstance(entry, self.kind):
            raise ParameterError(f"a {self.noun} must be a {self.kind.__name__}, got {type(entry).__name__}")
        if entry.name in self:
            raise ParameterError(f"{self.noun} {entry.name!r} is already registered")
        self[entry.name] = entry
        return entry

    def lookup(self, name):
        if name not in self:
            raise ParameterError(f"{self.key} must be one of {', '.join(repr(k) for k in self)}, got {name!r}")
        return self[name]


#: The registry of boundary conditions: ``name -> BoundaryCondition``, in registration order.
BOUNDARY_CONDITIONS = _Registry(BoundaryCondition, "boundary condition", "bc")


def register_boundary_condition(bc: BoundaryCondition) -> BoundaryCondition:
    """Add ``bc`` to :data:`BOUNDARY_CONDITIONS` under ``bc.name``; returns it.

    Raises
    ------
    ParameterError
        If ``bc`` is not a :class:`BoundaryCondition` or its name is taken (modes are cached by
        name, so an entry is never replaced).
    """
    return BOUNDARY_CONDITIONS.add(bc)


register_boundary_condition(PINNED_FREE)
register_boundary_condition(CLAMPED_FREE)


def boundary_condition(bc) -> BoundaryCondition:
    """The registered :class:`BoundaryCondition` named ``bc``.

    Raises
    ------
    ParameterError
        Naming the registered conditions, if ``bc`` is none of them.
    """
    return BOUNDARY_CONDITIONS.lookup(bc)


@dataclass(frozen=True)
class ModalBasis:
    """A named family of boom modes for an assumed-modes model: a registry entry (:data:`BASES`).

    The shapes are the modes of the uniform boom for a registered boundary condition, computed
    without the tip mass or with it.  Any such set is admissible for a Rayleigh-Ritz model; they
    differ in how fast they converge (docs/model.md, "Modal bases").  :func:`register_basis` adds
    one; :class:`reactionboom.model.BoomDynamics`, ``BoomModel``, the convergence study and the CLI
    then accept its name.

    Attributes
    ----------
    name : str
        Registry key (the ``basis`` of ``BoomModel`` and ``--basis`` of the CLI).
    boundary_condition : str
        A key of :data:`BOUNDARY_CONDITIONS`.
    tip_mass : bool
        Whether the shapes are those of the boom with its tip mass or of the uniform boom (the tip
        mass then enters through the model's mass matrix only).
    residual : bool
        Whether the last of the ``n`` shapes is the residual flexibility of the modes left out
        (:func:`residual_mode_set`; ``"pinned-free"`` only): ``n - 1`` exact modes and one static
        correction.
    """

    name: str
    boundary_condition: str
    tip_mass: bool
    residual: bool = False

    def __post_init__(self):
        boundary_condition(self.boundary_condition)
        for flag in ("tip_mass", "residual"):
            if not isinstance(getattr(self, flag), bool):
                raise ParameterError(f"{flag} must be True or False, got {getattr(self, flag)!r}")
        if self.residual and self.boundary_condition != "pinned-free":
            raise ParameterError(f"a residual shape is defined for the pinned-free root only, got "
                                 f"boundary_condition={self.boundary_condition!r}")

    def mode_set(self, n: int, tip_mass_ratio: float) -> ModeSet:
        """The first ``n`` modes of this basis for a boom of tip-mass ratio ``M_T / (m L)``."""
        mu = tip_mass_ratio if self.tip_mass else 0.0
        return residual_mode_set(n, mu) if self.residual else mode_set(self.boundary_condition, n, mu)


#: The registry of modal bases, ``name -> ModalBasis``, in registration order (iterating gives the
#: names: the CLI's ``--basis`` choices, the convergence study's rows).
BASES = _Registry(ModalBasis, "modal basis", "basis")


def register_basis(basis: ModalBasis) -> ModalBasis:
    """Add ``basis`` to :data:`BASES` under ``basis.name``; returns it.

    Raises
    ------
    ParameterError
        If ``basis`` is not a :class:`ModalBasis` or its name is taken.
    """
    return BASES.add(basis)


register_basis(ModalBasis("pin-free", "pinned-free", tip_mass=False))  # the paper's
register_basis(ModalBasis("cantilever", "clamped-free", tip_mass=False))
register_basis(ModalBasis("pin-free-tip", "pinned-free", tip_mass=True))
register_basis(ModalBasis("cantilever-tip", "clamped-free", tip_mass=True))
register_basis(ModalBasis("pin-free-tip-residual", "pinned-free", tip_mass=True, residual=True))


def modal_basis(basis) -> ModalBasis:
    """The registered :class:`ModalBasis` named ``basis``.

    Raises
    ------
    ParameterError
        Naming the accepted values, if ``basis`` is not registered.
    """
    return BASES.lookup(basis)


def frequency_parameters(bc: str, n: int, mass_ratio: float = 0.0) -> np.ndarray:
    """First ``n`` flexible frequency parameters ``lambda_i = beta_i L``, ascending.

    Parameters
    ----------
    bc : str
        Root condition, a key of :data:`BOUNDARY_CONDITIONS` (``"pinned-free"``,
        ``"clamped-free"``); the free end carries the tip mass.
    n : int
        Number of flexible modes (the pinned-free rigid rotation is not counted).
    mass_ratio : float
        Tip-mass ratio ``mu = M_T / (m L)`` (0: uniform boom).

    Returns
    -------
    numpy.ndarray
        ``lambda_1 < ... < lambda_n``; ``omega_i = lambda_i^2 sqrt(EI / (m L^4))``.
    """
    return mode_set(bc, n, mass_ratio).lambdas.copy()


def _basis(shift: np.ndarray, delta: np.ndarray, xi: np.ndarray, derivative: int) -> np.ndarray:
    """Scaled basis functions ``d^k/dxi^k / lambda^k``: array (n, 4, len(xi)).

    The phase ``lambda xi = k pi xi + delta xi`` is reduced exactly: with ``k xi = m + r`` (m an
    integer), ``cos(lambda xi) = (-1)^m cos(pi r + delta xi)``.
    """
    lam = shift * np.pi + delta
    kxi = shift[:, None] * xi[None, :]
    whole = np.floor(kxi)
    phase = np.pi * (kxi - whole) + delta[:, None] * xi[None, :] + derivative * math.pi / 2
    sign = np.where(whole % 2, -1.0, 1.0)
    dsign = -1.0 if derivative % 2 else 1.0
    return np.stack(
        [
            sign * np.cos(phase),
            sign * np.sin(phase),
            dsign * np.exp(-lam[:, None] * xi[None, :]),
            np.exp(-lam[:, None] * (1.0 - xi[None, :])),
        ],
        axis=1,
    )


@functools.lru_cache(maxsize=8)
def _gauss_legendre(panels: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(_GAUSS_POINTS)
    edges = np.linspace(0.0, 1.0, panels + 1)
    half = 0.5 * np.diff(edges)
    mid = 0.5 * (edges[1:] + edges[:-1])
    nodes = (mid[:, None] + half[:, None] * x[None, :]).ravel()
    weights = (half[:, None] * w[None, :]).ravel()
    return nodes, weights


def _points(xi, derivative) -> np.ndarray:
    if derivative not in (0, 1, 2, 3):
        raise ParameterError(f"derivative must be 0, 1, 2 or 3, got {derivative!r}")
    xi = np.atleast_1d(np.asarray(xi, dtype=float))
    if np.any(~np.isfinite(xi)) or np.any(xi < 0) or np.any(xi > 1):
        raise ParameterError("xi must lie in [0, 1] (x / L)")
    return xi


@dataclass(frozen=True, eq=False)
class ModeSet:
    """The first ``n`` flexible modes of a uniform boom with a tip-mass ratio, tip-normalised.

    Build with :func:`mode_set`.  Shapes and integrals are nondimensional (``xi = x / L``); in
    dimensional form ``f_i(x) = F_i(x / L)``, ``f_i'(x) = F_i'(xi) / L``, ``int_0^L f dx = L int F``.

    Attributes
    ----------
    bc : str
        Name of the boundary condition (a key of :data:`BOUNDARY_CONDITIONS`).
    mass_ratio : float
        Tip-mass ratio ``mu`` the modes were computed with.
    lambdas : numpy.ndarray
        Frequency parameters ``lambda_i = beta_i L``.
    """

    bc: str
    mass_ratio: float
    lambdas: np.ndarray
    _shift: np.ndarray
    _delta: np.ndarray
    _coef: np.ndarray

    @property
    def n(self) -> int:
        """Number of modes."""
        return len(self.lambdas)

    def shapes(self, xi, derivative: int = 0) -> np.ndarray:
        """``d^k F_i / dxi^k`` at the points ``xi`` (array of shape (n, len(xi))).

        Parameters
        ----------
        xi : array_like
            Points ``x / L`` in ``[0, 1]``.
        derivative : {0, 1, 2, 3}
            Order k: shape, slope, curvature, third derivative (with respect to ``xi``).
        """
        xi = _points(xi, derivative)
        basis = _basis(self._shift, self._delta, xi, derivative)
        return np.einsum("nk,nkq->nq", self._coef, basis) * (self.lambdas**derivative)[:, None]

    # --- quadrature -------------------------------------------------------------------------
    @functools.cached_property
    def _quadrature(self) -> tuple[np.ndarray, np.ndarray]:
        return _gauss_legendre(math.ceil(self.lambdas[-1] / 4.0) + 4)

    def _gram(self, derivative: int) -> np.ndarray:
        nodes, weights = self._quadrature
        f = self.shapes(nodes, derivative)
        gram = (f * weights) @ f.T
        return 0.5 * (gram + gram.T)

    @functools.cached_property
    def integral(self) -> np.ndarray:
        """``int_0^1 F_i dxi`` (n,)."""
        nodes, weights = self._quadrature
        return self.shapes(nodes) @ weights

    @functools.cached_property
    def moment(self) -> np.ndarray:
        """``int_0^1 xi F_i dxi`` (n,)."""
        nodes, weights = self._quadrature
        return self.shapes(nodes) @ (weights * nodes)

    @functools.cached_property
    def mass(self) -> np.ndarray:
        """``int_0^1 F_i F_j dxi`` (n, n), boom only (add ``mu`` for the tip mass)."""
        return self._gram(0)

    @functools.cached_property
    def stiffness(self) -> np.ndarray:
        """``int_0^1 F_i'' F_j'' dxi`` (n, n)."""
        return self._gram(2)

    @functools.cached_property
    def slope_product(self) -> np.ndarray:
        """``int_0^1 xi^p F_i' F_j' dxi`` for p = 0, 1, 2: array (3, n, n).

        The weights of the axial foreshortening of the bent boom (geometric stiffness)."""
        nodes, weights = self._quadrature
        f = self.shapes(nodes, 1)
        out = np.stack([(f * (weights * nodes**p)) @ f.T for p in range(3)])
        return 0.5 * (out + out.transpose(0, 2, 1))

    @functools.cached_property
    def root_slope(self) -> np.ndarray:
        """``F_i'(0)`` (n,): zero for clamped-free modes."""
        return self.shapes([0.0], 1)[:, 0]


@functools.lru_cache(maxsize=64)
def _mode_set(bc: str, n: int, mu: float) -> ModeSet:
    condition = BOUNDARY_CONDITIONS[bc]
    shift, delta = condition.roots(n, mu)
    lam = shift * np.pi + delta
    coef, tip = condition.coefficients(shift, delta, mu)
    coef = coef / tip[:, None]
    for a in (shift, delta, lam, coef):
        a.setflags(write=False)
    return ModeSet(bc=bc, mass_ratio=mu, lambdas=lam, _shift=shift, _delta=delta, _coef=coef)


def mode_set(bc: str, n: int, mass_ratio: float = 0.0) -> ModeSet:
    """The first ``n`` flexible modes for ``bc`` and tip-mass ratio ``mass_ratio`` (cached).

    Examples
    --------
    >>> modes = mode_set("clamped-free", 3)
    >>> [round(float(x), 6) for x in modes.lambdas]
    [1.875104, 4.694091, 7.854757]
    """
    return _mode_set(boundary_condition(bc).name, _check_n(n), check_finite("mass_ratio", mass_ratio, nonnegative=True))


@dataclass(frozen=True, eq=False)
class ResidualModeSet(ModeSet):
    """``n - 1`` pinned-free modes and one residual shape, tip-normalised: build with
    :func:`residual_mode_set`.

    The same interface as :class:`ModeSet`.  ``lambdas[:-1]`` are the exact modes' frequency
    parameters; ``lambdas[-1]`` is the residual shape's Rayleigh quotient,
    ``(int R''^2 / (int R^2 + mu R(1)^2))^(1/4)``: the frequency parameter of its own resonance in the
    boom alone (pinned, without the vehicle), above the first pinned-free mode left out.
    """

    exact: ModeSet | None  # the n - 1 pinned-free modes (None for n = 1); the base's _shift, _delta, _coef are empty
    _polynomial: np.ndarray  # the residual's closed-form part, tip-scaled (root_moment_deflection / C(1))
    _projection: np.ndarray  # what is subtracted: the rigid rotation's and the exact modes' coefficients

    def shapes(self, xi, derivative: int = 0) -> np.ndarray:
        xi = _points(xi, derivative)
        exact = self.exact.shapes(xi, derivative) if self.exact is not None else np.empty((0, len(xi)))
        rigid = (xi, np.ones_like(xi), np.zeros_like(xi), np.zeros_like(xi))[derivative]
        static = np.polyval(np.polyder(self._polynomial, derivative) if derivative else self._polynomial, xi)
        return np.vstack([exact, static - self._projection[0] * rigid - self._projection[1:] @ exact])


def root_moment_deflection(mu: float) -> np.ndarray:
    """The pinned-free boom's elastic deflection under a root moment, with inertia relief.

    Coefficients of ``xi^5, ..., xi^0`` (for :func:`numpy.polyval`) of ``G(xi)``, nondimensional
    (``EI = m = L = 1``), for the rigid angular acceleration ``alpha = 1`` that the root moment
    ``1/3 + mu`` gives the boom about its pin.  The inertia loads, ``-alpha xi`` per length and
    ``-mu alpha`` at the tip, give the bending moment (the moment of the loads outboard of ``xi``)
    ``G''(xi) = -alpha (1/3 - xi/2 + xi^3/6 + mu (1 - xi))``: ``G''(1) = 0``, ``-G''(0)`` is the applied
    moment, and ``G'''(1) = mu alpha`` is the tip mass's inertia force.  Integrated with
    ``G(0) = G'(0) = 0``.  Its part orthogonal to the rigid rotation is the sum over every flexible
    mode of its static response to the moment, which the pinned-free modes approach only like
    ``N^-5/2`` in the mass norm, and its root curvature not at all (each has ``F''(0) = 0``).
    """
    return -np.array([1.0 / 120.0, 0.0, -1.0 / 12.0 - mu / 6.0, 1.0 / 6.0 + mu / 2.0, 0.0, 0.0])


@functools.lru_cache(maxsize=64)
def _residual_mode_set(n: int, mu: float) -> ResidualModeSet:
    exact = _mode_set("pinned-free", n - 1, mu) if n > 1 else None
    top = exact.lambdas[-1] if exact is not None else 1.0
    nodes, weights = _gauss_legendre(math.ceil(top / 4.0) + 4)  # as ModeSet's rule: exact for the polynomial
    points = np.r_[nodes, 1.0]
    exact_shapes = exact.shapes(points) if exact is not None else np.empty((0, len(points)))
    basis = np.vstack([points, exact_shapes])  # the rigid rotation xi, then the exact modes
    static = root_moment_deflection(mu)
    g = np.polyval(static, points)
    w = np.r_[weights, mu]  # the mass inner product: int f g dxi + mu f(1) g(1)
    # The residual R: G less its mass projection on the rigid rotation and the exact modes.  Those
    # are mass- and stiffness-orthogonal to each other, so R is orthogonal to them in both, and its
    # Rayleigh quotient is its own resonance in the boom alone.
    p = np.linalg.solve((basis * w) @ basis.T, (basis * w) @ g)
    r = g[:-1] - p @ basis[:, :-1]
    curvature = np.polyval(np.polyder(static, 2), nodes) - (p[1:] @ exact.shapes(nodes, 2) if exact is not None else 0)
    lam_r = ((curvature**2 @ weights) / (r**2 @ weights + mu * (g[-1] - p @ basis[:, -1]) ** 2)) ** 0.25
    # R is nearly zero at the tip (the modes kept carry the tip's static deflection), so the stored
    # shape is R with the rigid rotation that makes its root slope zero added (G'(0) = 0): C = G -
    # sum p_i F_i - q xi, q = -sum p_i F_i'(0), which is still orthogonal to the exact modes, and its
    # tip value is of the order of its largest term, so normalising it to C(1) = 1 costs no digits.
    q = -(p[1:] @ exact.shapes([0.0], 1)[:, 0]) if exact is not None else 0.0
    projection = np.r_[q, p[1:]]
    tip = g[-1] - projection @ basis[:, -1]
    lambdas = np.r_[exact.lambdas if exact is not None else [], lam_r]
    modes = ResidualModeSet(bc="pinned-free", mass_ratio=mu, lambdas=lambdas, _shift=np.zeros(0),
                            _delta=np.zeros(0), _coef=np.zeros((0, 4)), exact=exact,
                            _polynomial=static / tip, _projection=projection / tip)
    for a in (modes.lambdas, modes._polynomial, modes._projection):
        a.setflags(write=False)
    return modes


def residual_mode_set(n: int, mass_ratio: float = 0.0) -> ResidualModeSet:
    """The first ``n - 1`` pinned-free modes and the residual flexibility of the rest (cached).

    The last shape is the static response of the pinned-free boom to a root moment (the gimbal
    torque) with inertia relief (:func:`root_moment_deflection`), less its mass projection on the
    rigid rotation and on the ``n - 1`` modes kept: the deflection of every mode left out, in one
    shape (modal truncation augmentation).  With it the kept modes stay exact and so does the root
    moment's static deflection, which the pinned-free modes alone reach only slowly.  The
    residual shape's own resonance (``lambdas[-1]``) is not a boom mode.

    Examples
    --------
    >>> modes, kept = residual_mode_set(3), mode_set("pinned-free", 3)
    >>> bool(np.all(modes.lambdas[:2] == kept.lambdas[:2])), bool(modes.lambdas[2] > kept.lambdas[2])
    (True, True)
    """
    return _residual_mode_set(_check_n(n), check_finite("mass_ratio", mass_ratio, nonnegative=True))


def natural_frequencies(bc: str, n: int, *, length: float, mass_per_length: float, EI: float,
                        tip_mass: float = 0.0) -> np.ndarray:
    """Fixed-base natural frequencies (rad/s) of a uniform boom with a point tip mass.

    The classical comparison of the paper: ``"pinned-free"`` (fixed pivot) and ``"clamped-free"``
    (cantilever).  ``omega_i = lambda_i^2 sqrt(EI / (m L^4))`` with ``mu = tip_mass / (m L)``.

    Parameters
    ----------
    bc : str
        A key of :data:`BOUNDARY_CONDITIONS` (``"pinned-free"``, ``"clamped-free"``).
    n : int
        Number of flexible modes.
    length : float
        Boom length L (m).
    mass_per_length : float
        m (kg/m).
    EI : float
        Bending stiffness (N m^2).
    tip_mass : float
        Point tip mass (kg).
    """
    length = check_finite("length", length, positive=True)
    m = check_finite("mass_per_length", mass_per_length, positive=True)
    EI = check_finite("EI", EI, positive=True)
    mu = check_finite("tip_mass", tip_mass, nonnegative=True) / (m * length)
    lam = frequency_parameters(bc, n, mu)
    return lam**2 * math.sqrt(EI / (m * length**4))
