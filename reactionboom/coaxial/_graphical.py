"""The graphical method: the torqued spin-axis path as a point of a circle rolling on a circle.

While the torque acts, the linear path is (:mod:`reactionboom.coaxial._linear`)::

    D(t) = c + a exp(i spin_k t) + b exp(i lambda t),     c = -T / (H spin_k)

Any sum ``c + P exp(i w1 t) + Q exp(i w2 t)`` is traced by a point at distance ``d = |Q|`` from the
centre of a circle of radius ``r`` rolling without slipping on a fixed circle of radius ``R``
centred at ``c``: the rolling circle's centre is at ``c + P exp(i w1 t)`` (the *carrier*) and the
disc turns at ``w2``.  No slip at the contact point requires

* same senses, ``0 < w1 / w2 < 1``: rolling *outside*, ``R + r = |P|``, ``r = |P| w1 / w2``
  (epicycloid; the disc turns ``(R + r) / r`` times as fast as the carrier);
* opposite senses, ``w1 / w2 < 0``: rolling *inside*, ``R - r = |P|``, ``r = -|P| w1 / w2``
  (hypocycloid; the disc turns ``-(R - r) / r`` times the carrier rate).

so in both cases ``R = |P| (1 - w1 / w2)`` and ``r = |P| |w1 / w2|``.  The carrier is the slower
of the two motions (the forced one at ``spin_k`` or the nutation at ``lambda = H / A``; the forced
one on a tie).  With the amplitudes ``a`` and ``b`` this gives, whichever is the carrier::

    R = |T| / (|H| |spin_k|) = |c|,
    r = d = |T| / (A |spin_k - lambda| max(|spin_k|, |lambda|))

``R = |c|``: the start point (the origin) lies on the fixed circle, which is the path of the
angular momentum's direction under the rotating torque.  ``d = r``: the generating point is on the
rim, because the axis starts from rest (zero velocity at ``t = 0``, a cusp): the path is a true
epicycloid (``spin_k H > 0``: the torqued body spins with the cluster's momentum; always so for one
body) or hypocycloid (``spin_k H < 0``: it spins against it), with cusps.  ``R / r =
|lambda_b| / min(|spin_k|, |lambda|)``; for one body ``|C - A| / min(A, C)``.

The method needs both motions to be circles of finite radius and distinct rates: it is undefined
(:class:`~reactionboom.errors.ParameterError`) if ``spin_k = 0`` or ``H = 0`` (a circle rolling on a
straight line, a cycloid: ``R`` infinite) or ``spin_k = lambda`` (resonance: a growing spiral).
After the torque the path is the nutation circle, :attr:`SpinAxisResponse.nutation_circle`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ._linear import SpinAxisResponse, time_array


@dataclass(frozen=True)
class GraphicalConstruction:
    """Fixed circle, rolling circle and generating point reproducing the torqued path.

    Attributes
    ----------
    fixed_circle_radius : float
        ``R`` (rad).
    rolling_circle_radius : float
        ``r`` (rad).
    point_distance : float
        ``d``, distance of the generating point from the rolling circle's centre (rad); equals
        ``r`` (a point on the rim) for a start from rest.
    centre : complex
        Centre of the fixed circle, ``dtheta + i dmu`` (rad).
    kind : str
        ``"epicycloid"`` (rolling outside) or ``"hypocycloid"`` (rolling inside).
    carrier : str
        ``"forced"`` or ``"nutation"``: which motion carries the rolling circle's centre.
    carrier_rate : float
        Angular rate of the rolling circle's centre about the fixed centre (rad/s).
    carrier_phase, disc_phase : float
        Angles (rad) at ``t = 0`` of the rolling centre about the fixed centre and of the
        generating point about the rolling centre.
    duration : float
        The torque's duration dt (s): the construction holds for ``0 <= t <= dt``.
    """

    fixed_circle_radius: float
    rolling_circle_radius: float
    point_distance: float
    centre: complex
    kind: str
    carrier: str
    carrier_rate: float
    carrier_phase: float
    disc_phase: float
    duration: float

    @property
    def _sense(self) -> float:
        return 1.0 if self.kind == "epicycloid" else -1.0

    def carrier_angle(self, t) -> np.ndarray:
        """Angle of the rolling circle's centre about the fixed centre (rad)."""
        return self.carrier_phase + self.carrier_rate * time_array(t)

    def contact_point(self, t) -> np.ndarray:
        """Point of contact of the two circles, ``dtheta + i dmu`` (rad)."""
        return self.centre + self.fixed_circle_radius * np.exp(1j * self.carrier_angle(t))

    def rolling_centre(self, t) -> np.ndarray:
        """Centre of the rolling circle, ``dtheta + i dmu`` (rad)."""
        big, small = self.fixed_circle_radius, self.rolling_circle_radius
        return self.centre + (big + self._sense * small) * np.exp(1j * self.carrier_angle(t))

    def disc_angle(self, t) -> np.ndarray:
        """Angle of the generating point about the rolling centre (rad), from rolling without slip.

        The arc rolled on the fixed circle equals the arc on the rolling circle, so the disc turns
        by ``+-(R +- r) / r`` times the carrier's angle (``+`` outside, ``-`` inside).
        """
        big, small, e = self.fixed_circle_radius, self.rolling_circle_radius, self._sense
        return self.disc_phase + e * (big + e * small) / small * (self.carrier_angle(t) -
                                                                  self.carrier_phase)

    def generating_point(self, t) -> np.ndarray:
        """The point that traces the path, ``dtheta + i dmu`` (rad)."""
        return self.rolling_centre(t) + self.point_distance * np.exp(1j * self.disc_angle(t))


def graphical_construction(response: SpinAxisResponse) -> GraphicalConstruction:
    """Circles and generating point that reproduce ``response``'s path while the torque acts.

    Raises
    ------
    ParameterError
        If ``spin_k = 0``, ``H = 0`` or ``spin_k = lambda`` (no finite circles; module docstring),
        or ``T = 0`` (no path).

    Examples
    --------
    >>> from reactionboom.coaxial import CoaxialCluster, SpinningBody, linear_response
    >>> oblate = CoaxialCluster([SpinningBody(2.0, 1.5, 10.0)])
    >>> g = graphical_construction(linear_response(oblate, 0.1, 1.0))
    >>> g.kind, round(g.fixed_circle_radius / g.rolling_circle_radius, 12)
    ('epicycloid', 0.333333333333)
    """
    if not isinstance(response, SpinAxisResponse):
        raise ParameterError(f"response must be a SpinAxisResponse, got {type(response).__name__}")
    c = response.cluster
    s, lam, a, h, torque = (response.forced_rate, response.nutation_rate, c.transverse_inertia,
                            c.spin_momentum, response.torque)
    if s == 0.0 or h == 0.0 or s == lam or torque == 0.0:
        raise ParameterError(
            "the graphical method needs torque T != 0, spin_torqued != 0, H != 0 and "
            f"spin_torqued != H / A, got T = {torque:g} N m, spin_torqued = {s:g} rad/s, "
            f"H = {h:g} N m s, H / A = {lam:g} rad/s"
        )
    forced = -torque / a / s / (s - lam)
    nutation = torque / a / lam / (s - lam)
    centre = -torque / h / s
    if not all(math.isfinite(v) for v in (forced, nutation, centre)):
        raise ParameterError(
            "the graphical method's circles are too large to represent (rates near zero), got "
            f"spin_torqued = {s:g} rad/s, H / A = {lam:g} rad/s"
        )
    if abs(s) <= abs(lam):
        carrier, (p, w1), (q, w2) = "forced", (forced, s), (nutation, lam)
    else:
        carrier, (p, w1), (q, w2) = "nutation", (nutation, lam), (forced, s)
    ratio = w1 / w2
    return GraphicalConstruction(
        fixed_circle_radius=abs(p) * (1.0 - ratio),
        rolling_circle_radius=abs(p) * abs(ratio),
        point_distance=abs(q),
        centre=complex(centre),
        kind="epicycloid" if ratio > 0 else "hypocycloid",
        carrier=carrier,
        carrier_rate=w1,
        carrier_phase=float(np.angle(p)),
        disc_phase=float(np.angle(q)),
        duration=response.duration,
    )
