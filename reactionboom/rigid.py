"""The rigid-body synthesis of the two loops: the vehicle-boom pair without its flexible modes.

:func:`rigid_body` reads the rigid ``(theta, beta)`` blocks of the linearised mass and stiffness (free
wheel Routh-reduced, gimbal free) once and returns a :class:`RigidBodySynthesis`: the pair's momentum
ratio ``r``, relative inertia ``J_rel`` and gravity-gradient libration ``w_l``, and the gains that
place the rigid closed loop at a (frequency, damping) target for each loop.  The nominal loops
(:data:`reactionboom.loops.DEFAULT_GIMBAL_LOOP`, ``DEFAULT_WHEEL_LOOP``) are these designs, rounded;
the tuner starts from them.

Examples
--------
>>> import reactionboom as rb
>>> rigid = rigid_body(rb.BoomModel(rb.nominal(), n_modes=2))
>>> round(rigid.r, 3), round(rigid.J_rel)
(0.828, 2100)
>>> K_B, D_B = rigid.gimbal_gains(2e-4, 0.7)      # the nominal gimbal loop, before rounding
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import units
from .errors import ParameterError, check_finite
from .model import reduced_mechanics
from .statespace import BoomModel

__all__ = ["RigidBodySynthesis", "rigid_body", "rigid_body_gimbal_gains", "rigid_body_wheel_gains"]


@dataclass(frozen=True)
class RigidBodySynthesis:
    """The rigid vehicle-boom pair of one model and the loop gains that place it.

    Parameters
    ----------
    M_tt, M_tb, M_bb : float
        The rigid mass matrix ``[[M_tt, M_tb], [M_tb, M_bb]]`` of ``(theta, beta)`` (kg m^2), the
        free wheel removed by its constant momentum.
    K_tb : float
        The ``(theta, beta)`` gravity-gradient stiffness (N m/rad); zero with the orbit off.
    wheel_inertia : float
        The wheel's spin inertia ``I_w`` (kg m^2).
    orbit_rate : float
        The orbital rate ``w0`` (rad/s).
    """

    M_tt: float
    M_tb: float
    M_bb: float
    K_tb: float
    wheel_inertia: float
    orbit_rate: float

    @property
    def r(self) -> float:
        """``M_tb / M_tt``: at zero momentum the vehicle turns ``theta = -r beta`` (1)."""
        return self.M_tb / self.M_tt

    @property
    def J_rel(self) -> float:
        """``M_bb - M_tb^2 / M_tt``: the inertia of the relative motion (kg m^2)."""
        return self.M_bb - self.M_tb**2 / self.M_tt

    @property
    def w_l2(self) -> float:
        """``K_tb / M_tb``: the square of the boom's libration frequency with the vehicle held (rad^2/s^2);
        negative when that libration is unstable."""
        return self.K_tb / self.M_tb

    @property
    def w_l(self) -> float:
        """The boom's gravity-gradient libration frequency with the vehicle held, ``sqrt(K_tb / M_tb)``
        (rad/s; ``3^(1/2) w0`` for the classical pitch libration; 0 if unstable or the orbit is off)."""
        return math.sqrt(max(self.w_l2, 0.0))

    def gimbal_frequency(self, K_B: float) -> float:
        """Natural frequency (rad/s) of the rigid pair under the attitude gain ``K_B`` (N m/rad):
        ``sqrt(r K_B / J_rel)`` (floored at 1e-15 rad/s)."""
        return math.sqrt(max(self.r * K_B / self.J_rel, 1e-30))

    def gimbal_gains(self, bandwidth_hz: float = 2e-4, damping: float = 0.7) -> tuple[float, float]:
        """``(K_B, D_B)`` placing the rigid vehicle-boom attitude pair at ``bandwidth_hz`` and ``damping``.

        Both bodies float freely and the gimbal torque is internal, so it exchanges momentum between
        them: with the rigid mass matrix (gravity gradient neglected: it is ``~(w0 / w)^2`` smaller at
        the loop's frequency), zero momentum gives ``theta = -r beta`` with ``r = M_tb / M_tt``, and the
        relative motion has the reduced inertia ``J_rel = M_bb - M_tb^2 / M_tt``::

            J_rel beta_dd = T_B = K_B theta - D_B beta_dot = -r K_B beta - D_B beta_dot

        so ``w^2 = r K_B / J_rel`` and ``2 zeta w = D_B / J_rel``: ``K_B = J_rel w^2 / r``,
        ``D_B = 2 zeta w J_rel``.  (For the nominal craft ``J_rel = 2100 kg m^2`` and ``r = 0.828``: the
        boom's inertia about the composite centre, 1.45e4 kg m^2, is 5.6 times the vehicle's, so the
        vehicle does most of the turning.  With the pivot at the vehicle's mass centre the formulas
        reduce to the two-body ``J_rel = I_F I_b / (I_F + I_b)`` and ``K_B = I_F w^2``: tested.)

        Parameters
        ----------
        bandwidth_hz : float
            Natural frequency of the rigid closed-loop pair (Hz); keep it well below the first
            antiresonance (about 2e-3 Hz for the nominal craft).
        damping : float
            Damping ratio of that pair.

        Returns
        -------
        (float, float)
            ``K_B`` (N m/rad) and ``D_B`` (N m s).
        """
        w = units.HZ * check_finite("bandwidth_hz", bandwidth_hz, positive=True)
        zeta = check_finite("damping", damping, positive=True)
        J_rel = self.J_rel
        return J_rel * w**2 / self.r, 2.0 * zeta * w * J_rel

    def wheel_gains(self, bandwidth_hz: float | None = None, damping: float = 0.7) -> tuple[float, float]:
        """``(K_W, D_W)`` damping the boom's gravity-gradient libration, vehicle held by the gimbal loop.

        With the vehicle held to the local vertical (the gimbal loop is much faster), the total angular
        momentum equation of vehicle plus boom (its ``theta`` row, where the internal gimbal torque does
        not appear) reads ``M_tb beta_dd + K_tb beta = -T_W``: the wheel's reaction is the only torque,
        the boom's angle ``beta = theta + eps`` (rigid) librates at ``w_l^2 = K_tb / M_tb`` (``3 w0^2``:
        the classical pitch libration).  The wheel law gives ``T_W = c s beta / (1 + tau s)`` with
        ``c = I_w / D_W`` and ``tau = I_w / (K_W D_W)``, so the closed loop is the cubic
        ``M_tb (s^2 + w_l^2)(1 + tau s) + c s = 0``.  Matching it to ``(s + a)(s^2 + 2 zeta w s + w^2)``
        (with ``a`` free) gives ``tau = (1 - w_l^2 / w^2) / (2 zeta w)``, ``a = w_l^2 / (w^2 tau)`` and
        ``c = M_tb tau (w^2 + 2 zeta w a - w_l^2)``; then ``D_W = I_w / c`` and ``K_W = c / tau``.

        Parameters
        ----------
        bandwidth_hz : float, optional
            Natural frequency ``w`` of the damped libration (Hz); default three times the orbital rate.
            Must exceed the libration frequency.
        damping : float
            Its damping ratio.

        Returns
        -------
        (float, float)
            ``K_W`` (N m/rad) and ``D_W`` (s).
        """
        if bandwidth_hz is None:
            if self.orbit_rate == 0.0:
                raise ParameterError("rigid_body_wheel_gains: give bandwidth_hz when the orbit is off")
            w = 3.0 * self.orbit_rate
        else:
            w = units.HZ * check_finite("bandwidth_hz", bandwidth_hz, positive=True)
        zeta = check_finite("damping", damping, positive=True)
        inertia, w_l2 = self.M_tb, self.w_l2
        if w_l2 < 0.0:
            raise ParameterError(f"the boom's libration is unstable (w_l^2 = {w_l2:.3g} rad^2/s^2); no damping design")
        if not w * w > w_l2:
            raise ParameterError(f"bandwidth {w / units.HZ:.4g} Hz must exceed the libration frequency "
                                 f"{math.sqrt(w_l2) / units.HZ:.4g} Hz")
        tau = (1.0 - w_l2 / w**2) / (2.0 * zeta * w)
        a = w_l2 / (w**2 * tau)
        c = inertia * tau * (w**2 + 2.0 * zeta * w * a - w_l2)
        return c / tau, self.wheel_inertia / c


def rigid_body(model: BoomModel) -> RigidBodySynthesis:
    """The rigid-body synthesis of ``model``: its rigid ``(theta, beta)`` blocks of mass and stiffness
    (the free wheel Routh-reduced, the gimbal free, damping left out)."""
    if not isinstance(model, BoomModel):
        raise ParameterError(f"model must be a reactionboom BoomModel, got {type(model).__name__}")
    M, _, K, _ = reduced_mechanics(model.dynamics, "free", damped=False)
    return RigidBodySynthesis(float(M[0, 0]), float(M[0, 1]), float(M[1, 1]), float(K[0, 1]),
                              float(model.config.wheel.inertia), float(model.config.orbit.rate))


def rigid_body_gimbal_gains(model: BoomModel, bandwidth_hz: float = 2e-4, damping: float = 0.7) -> tuple[float, float]:
    """``(K_B, D_B)`` of :meth:`RigidBodySynthesis.gimbal_gains` for ``model`` (N m/rad, N m s)."""
    return rigid_body(model).gimbal_gains(bandwidth_hz, damping)


def rigid_body_wheel_gains(model: BoomModel, bandwidth_hz: float | None = None,
                           damping: float = 0.7) -> tuple[float, float]:
    """``(K_W, D_W)`` of :meth:`RigidBodySynthesis.wheel_gains` for ``model`` (N m/rad, s)."""
    return rigid_body(model).wheel_gains(bandwidth_hz, damping)
