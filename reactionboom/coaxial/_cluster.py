"""The n-body coaxial cluster: validated bodies, derived inertias, momenta and nutation rates.

Conventions (second paper's nomenclature; docs/model.md, 'Coaxial spinning bodies')
----------------------------------------------------------------------------------
* The bodies share one axis ``z``; bearings let each spin freely about it; transversely they move as
  one rigid body.  Each body is axially symmetric, so its inertia about the cluster's mass centre is
  ``diag(A_k, A_k, C_k)`` in any frame whose third axis is the common axis.
* ``A_k`` is body k's transverse inertia *about the cluster's mass centre* (its own transverse
  inertia plus ``m_k d_k^2``, ``d_k`` the distance of its centre from the cluster's).
* ``spin_k`` is body k's *absolute* axial rate: the axial component of its inertial angular
  velocity.  The bearings are frictionless and the applied torque is transverse, so every
  ``spin_k`` is constant (a symmetric body's axial Euler equation is ``C_k dspin_k/dt = 0``).
* Cluster: transverse inertia ``A = sum A_k``; spin angular momentum ``H = sum C_k spin_k``.
* The torque is applied to the *torqued* body (index ``torqued``, counted from 0), whose axes are
  the paper's ``x, y, z``; its spin rate is ``spin_torqued`` and its momentum ``H_k = C_k spin_k``.
  The rest of the system has transverse inertia ``A_c = A - A_k`` and spin momentum
  ``H_a = H - H_k``.

Nutation rates (torque-free motion, derived in :mod:`reactionboom.coaxial._linear`)
    inertial: ``lambda = H / A``;  in the torqued body's axes: ``lambda_b = H / A - spin_torqued``.
    For one body ``lambda_b = (C - A) spin / A`` and ``lambda = C spin / A``, the classical
    torque-free rates of an axisymmetric body (Kaplan, *Modern Spacecraft Dynamics and Control*,
    1976, torque-free motion of a symmetric body; Wie, *Space Vehicle Dynamics and Control*, 2nd
    ed. 2008, rigid-body dynamics).  Positive rates are right-handed about ``+z``.

Equivalent single body
    A single symmetric body with the same ``A`` and ``H`` spinning at ``spin_torqued`` has the same
    linear response to the same body-fixed torque (the linear equations contain only ``A``, ``H``
    and ``spin_torqued``); its axial inertia is ``C_eq = H / spin_torqued``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from ..errors import ParameterError, check_finite

# A symmetric rigid body has A >= C / 2 about any point of its axis (A = C/2 + integral z^2 dm);
# equality (a flat disc about its own centre) is accepted, with room for round-off.
_HALF_AXIAL_TOLERANCE = 1e-12


@dataclass(frozen=True)
class SpinningBody:
    """One axially symmetric member of a coaxial cluster.

    Parameters
    ----------
    axial_inertia : float
        Axial (spin-axis) moment of inertia ``C_k`` (kg m^2), positive.
    transverse_inertia : float
        Transverse moment of inertia ``A_k`` about the *cluster's* mass centre (kg m^2); at least
        ``C_k / 2``, as for every rigid body.
    spin_rate : float
        Absolute axial rate ``spin_k`` (rad/s), any sign (zero for a non-spinning member).

    Examples
    --------
    >>> SpinningBody(2.0, 1.5, 10.0).angular_momentum
    20.0
    """

    axial_inertia: float
    transverse_inertia: float
    spin_rate: float

    def __post_init__(self):
        c = check_finite("axial_inertia C (kg m^2)", self.axial_inertia, positive=True)
        a = check_finite("transverse_inertia A (kg m^2)", self.transverse_inertia, positive=True)
        s = check_finite("spin_rate (rad/s)", self.spin_rate)
        if a < 0.5 * c * (1.0 - _HALF_AXIAL_TOLERANCE):
            raise ParameterError(
                f"transverse_inertia A must be at least half the axial inertia C (C/2 = {c / 2:g} "
                f"kg m^2; no rigid body has less), got A = {a:g} kg m^2 for C = {c:g} kg m^2"
            )
        object.__setattr__(self, "axial_inertia", c)
        object.__setattr__(self, "transverse_inertia", a)
        object.__setattr__(self, "spin_rate", s)

    @property
    def angular_momentum(self) -> float:
        """Spin angular momentum ``C_k spin_k`` (N m s)."""
        return self.axial_inertia * self.spin_rate


@dataclass(frozen=True, init=False)
class CoaxialCluster:
    """n coaxial symmetric bodies spinning at their own rates, moving together transversely.

    Parameters
    ----------
    bodies : sequence of SpinningBody
        The members (at least one); stored as a tuple.
    torqued : int, keyword-only
        Index (from 0) of the body about whose ``x`` axis the torque is applied.

    Examples
    --------
    >>> c = CoaxialCluster([SpinningBody(2.0, 1.5, 10.0)])
    >>> round(c.nutation_rate_body, 12), round(c.nutation_rate_inertial, 12)
    (3.333333333333, 13.333333333333)
    """

    bodies: tuple[SpinningBody, ...]
    torqued: int = 0

    def __init__(self, bodies: Sequence[SpinningBody], *, torqued: int = 0):
        if isinstance(bodies, SpinningBody):
            bodies = (bodies,)
        try:
            bodies = tuple(bodies)
        except TypeError:
            raise ParameterError(
                f"bodies must be a sequence of SpinningBody, got {bodies!r}"
            ) from None
        if not bodies:
            raise ParameterError("bodies must hold at least one SpinningBody, got none")
        for k, body in enumerate(bodies):
            if not isinstance(body, SpinningBody):
                raise ParameterError(
                    f"bodies[{k}] must be a SpinningBody, got {body!r} ({type(body).__name__})"
                )
        if isinstance(torqued, bool) or not isinstance(torqued, int):
            raise ParameterError(
                f"torqued must be an integer body index 0..{len(bodies) - 1}, got {torqued!r}"
            )
        if not 0 <= torqued < len(bodies):
            raise ParameterError(
                f"torqued must be a body index 0..{len(bodies) - 1} (counted from 0), "
                f"got {torqued}"
            )
        object.__setattr__(self, "bodies", bodies)
        object.__setattr__(self, "torqued", int(torqued))

    # --- the torqued body and the rest ------------------------------------------------------------
    @property
    def torqued_body(self) -> SpinningBody:
        """The body to which the torque is applied (the paper's ``x, y, z`` body)."""
        return self.bodies[self.torqued]

    @property
    def torqued_spin_rate(self) -> float:
        """Spin rate of the torqued body ``spin_k`` (rad/s)."""
        return self.torqued_body.spin_rate

    @property
    def torqued_momentum(self) -> float:
        """Spin angular momentum of the torqued body ``H_k = C_k spin_k`` (N m s)."""
        return self.torqued_body.angular_momentum

    @property
    def rest_transverse_inertia(self) -> float:
        """Transverse inertia of the rest of the system ``A_c = A - A_k`` (kg m^2)."""
        others = (b for j, b in enumerate(self.bodies) if j != self.torqued)
        return math.fsum(b.transverse_inertia for b in others)

    @property
    def rest_spin_momentum(self) -> float:
        """Spin angular momentum of the rest of the system ``H_a = H - H_k`` (N m s)."""
        return math.fsum(b.angular_momentum for j, b in enumerate(self.bodies) if j != self.torqued)

    # --- cluster totals and rates -----------------------------------------------------------------
    @property
    def transverse_inertia(self) -> float:
        """Cluster transverse inertia ``A = sum A_k`` about its mass centre (kg m^2)."""
        return math.fsum(b.transverse_inertia for b in self.bodies)

    @property
    def spin_momentum(self) -> float:
        """Total spin angular momentum ``H = sum C_k spin_k`` (N m s)."""
        return math.fsum(b.angular_momentum for b in self.bodies)

    @property
    def nutation_rate_inertial(self) -> float:
        """Nutation rate in inertial space ``lambda = H / A`` (rad/s), signed about ``+z``."""
        return self.spin_momentum / self.transverse_inertia

    @property
    def nutation_rate_body(self) -> float:
        """Nutation rate in the torqued body's axes ``lambda_b = H / A - spin_k`` (rad/s).

        For one body this is ``(C - A) spin / A``: positive (prograde) for an oblate body
        ``C > A``, negative (retrograde) for a prolate one.
        """
        a = self.transverse_inertia
        return (self.spin_momentum - a * self.torqued_spin_rate) / a

    # --- equivalent single body -------------------------------------------------------------------
    @property
    def equivalent_axial_inertia(self) -> float:
        """Axial inertia of the equivalent single body ``C_eq = H / spin_k`` (kg m^2).

        ``math.inf`` when the torqued body does not spin (no finite body then has momentum ``H``
        at zero spin); negative when ``H`` and ``spin_k`` have opposite senses (a mathematical
        equivalent, not a rigid body).
        """
        s = self.torqued_spin_rate
        if s == 0.0:
            return math.inf
        return self.spin_momentum / s

    def equivalent_body(self) -> CoaxialCluster:
        """The equivalent single body, as a one-body cluster: same ``A`` and ``H``, spin ``spin_k``.

        Raises
        ------
        ParameterError
            If ``C_eq = H / spin_k`` is not the axial inertia of a rigid body (``spin_k = 0``,
            ``C_eq <= 0`` or ``A < C_eq / 2``); :attr:`equivalent_axial_inertia` still gives it.
        """
        c_eq = self.equivalent_axial_inertia
        if not (math.isfinite(c_eq) and c_eq > 0.0):
            raise ParameterError(
                f"the equivalent body needs H / spin_torqued > 0 (a positive axial inertia), got "
                f"H = {self.spin_momentum:g} N m s, spin_torqued = {self.torqued_spin_rate:g} rad/s"
            )
        body = SpinningBody(c_eq, self.transverse_inertia, self.torqued_spin_rate)
        return CoaxialCluster((body,))


def example_clusters() -> dict[str, CoaxialCluster]:
    """Canonical clusters reused by the tests, the notebook and the plots.

    Returns
    -------
    dict of str to CoaxialCluster
        ``"oblate body"`` (C = 2, A = 1.5 kg m^2, 10 rad/s): epicycloid, forced motion the carrier;
        ``"prolate body"`` (C = 1, A = 3 kg m^2, 10 rad/s): epicycloid, nutation the carrier;
        ``"dual spin"``: a slowly spinning platform (torqued) and a fast rotor, same sense;
        ``"counter-rotating rotor"``: the platform spins against the cluster's momentum, a
        hypocycloid; ``"three bodies"``: three members spinning at different rates, the middle one
        torqued.
    """
    b = SpinningBody
    return {
        "oblate body": CoaxialCluster((b(2.0, 1.5, 10.0),)),
        "prolate body": CoaxialCluster((b(1.0, 3.0, 10.0),)),
        "dual spin": CoaxialCluster((b(4.0, 6.0, 1.0), b(0.5, 0.5, 60.0))),
        "counter-rotating rotor": CoaxialCluster((b(4.0, 6.0, 2.0), b(1.0, 1.0, -40.0))),
        "three bodies": CoaxialCluster(
            (b(1.0, 2.0, 20.0), b(2.0, 3.0, 5.0), b(0.5, 1.0, -10.0)), torqued=1
        ),
    }
