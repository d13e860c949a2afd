"""Linear spin-axis dynamics of a coaxial cluster: state-space models and the closed-form response.

Derivation (the paper's equations are lost; this is the reference)
-----------------------------------------------------------------
Axes: inertial ``X, Y, Z`` with ``Z`` the spin axis at rest; at ``t = 0`` the torqued body's ``x``
axis lies along ``X``.  Every body has the same transverse angular velocity ``w`` and its own
constant axial rate ``spin_j``, so the cluster's angular momentum about its mass centre is, in any
frame whose third axis is the common axis, ``h = A w + H z`` exactly (``A = sum A_j``,
``H = sum C_j spin_j``).

*Torqued body's axes* ``x, y, z`` (rotating at ``w + spin_k z``).  Euler's law
``dh/dt + (w + spin_k z) x h = T`` gives, exactly (no linearisation is needed here)::

    A dw_x/dt + (H - A spin_k) w_y = T_x
    A dw_y/dt - (H - A spin_k) w_x = T_y

so torque-free ``w`` turns about ``+z`` at ``lambda_b = H / A - spin_k`` relative to the body.

*Inertial axes* (a non-spinning frame following the axis, linearised): with rates
``W_X, W_Y`` ::

    A dW_X/dt + H W_Y = T_X,     A dW_Y/dt - H W_X = T_Y

(right-hand rule: ``w x (H z) = H (w_y, -w_x, 0)``), so torque-free ``W`` turns at
``lambda = H / A``.  The spin-axis deviation angles are small rotations about ``X`` and ``Y``::

    d(dtheta)/dt = W_X,          d(dmu)/dt = W_Y

i.e. the axis points along ``(dmu, -dtheta, 1)`` to first order; exactly, along
``R_Y(dmu) R_X(dtheta) Z = (cos dtheta sin dmu, -sin dtheta, cos dtheta cos dmu)`` (the definition
the nonlinear referee uses).

*Body-fixed torque* ``T`` about ``x`` for ``0 <= t < dt``: in inertial axes
``T_X + i T_Y = T exp(i spin_k t)``.  With ``W = W_X + i W_Y`` and ``D = dtheta + i dmu`` the
equations read ``dW/dt = i lambda W + (T / A) exp(i spin_k t)``, ``dD/dt = W``.  Writing
``E(w, t) = (exp(i w t) - 1) / (i w)`` (``= t`` at ``w = 0``), from rest::

    W(t) = (T / A) exp(i lambda t) E(spin_k - lambda, t)
    D(t) = (T / A) [E(spin_k, t) - E(lambda, t)] / (i (spin_k - lambda))          (0 <= t <= dt)
         = c + a exp(i spin_k t) + b exp(i lambda t),
    c = -T / (H spin_k),   a = -T / (A spin_k (spin_k - lambda)),
    b = T / (A lambda (spin_k - lambda))

a sum of two circular motions (forced, at the torque's rate ``spin_k``; nutation, at ``lambda``):
an epicycloid (``spin_k`` and ``H`` of one sense) or a hypocycloid (opposite senses); see
:mod:`reactionboom.coaxial._graphical`.  At resonance ``spin_k = lambda`` the limit
``D = (T / A) (t exp(i lambda t) - E(lambda, t)) / (i lambda)`` is used (``T t^2 / 2A`` if also
``lambda = 0``).  Close to resonance the first form loses about ``log10(|spin_k| / |spin_k -
lambda|)`` digits.  After the torque (``t > dt``) ``W = W(dt) exp(i lambda (t - dt))`` and
``D = D(dt) + W(dt) E(lambda, t - dt)``: a circle (the nutation cone) about the angular momentum's
direction ``D + i A W / H``.

*Reaction torques* (the rest of the cluster on the torqued body, through the bearings, about the
cluster's mass centre, in the torqued body's axes) from body k's own equation
``A_k dw_x/dt + (H_k - A_k spin_k) w_y = T + T_xR``, ``A_k dw_y/dt - (H_k - A_k spin_k) w_x =
T_yR``, with the cluster's ``dw/dt`` substituted::

    T_xR = -(A_c / A) T + (H_k - A_k H / A) w_y,      T_yR = -(H_k - A_k H / A) w_x

For one body they vanish; for a body with its fair share of momentum (``H_k / A_k = H / A``) the
reaction is only the static share ``-(A_c / A) T``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
from scipy.optimize import minimize_scalar

from ..errors import ParameterError, check_finite
from ._cluster import CoaxialCluster

#: Largest spin-axis deviation (deg) up to which the linear model is taken as valid.  Its error against
#: the nonlinear referee grows as the square of the deviation (:func:`linearisation_error`; tested): about
#: 1e-3 relative at 1 deg and a few per cent (below 20 %) at 10 deg; beyond, the small-angle kinematics
#: and angle definitions no longer describe the motion and the nonlinear referee
#: (:func:`simulate_nonlinear`) must be used.
LINEAR_VALIDITY_DEG = 10.0

def _integral_exp(omega: float, t):
    """``E(omega, t) = int_0^t exp(i omega u) du`` without cancellation (``t`` at ``omega = 0``)."""
    return t * np.exp(0.5j * omega * t) * np.sinc(omega * t / (2.0 * np.pi))


def check_cluster(cluster) -> CoaxialCluster:
    """``cluster`` if it is a :class:`CoaxialCluster`, else a ParameterError naming what was given."""
    if not isinstance(cluster, CoaxialCluster):
        raise ParameterError(
            f"cluster must be a CoaxialCluster, got {cluster!r} ({type(cluster).__name__})"
        )
    return cluster


def time_array(t) -> np.ndarray:
    """Times ``t`` (s) as a float array, refusing NaN and infinity."""
    t = np.asarray(t, dtype=float)
    if not np.all(np.isfinite(t)):
        raise ParameterError("time t (s) must be finite, got a NaN or infinite value")
    return t


@dataclass(frozen=True)
class SpinAxisPath:
    """A spin-axis path sampled in time (closed form, state-space simulation or nonlinear).

    Attributes
    ----------
    time : ndarray
        Time t (s).
    dtheta, dmu : ndarray
        Deviation angles of the spin axis about inertial ``X`` and ``Y`` (rad).
    duration : float
        Duration of the torque dt (s), to tell the torqued arc from the free nutation.
    label : str
        A name for legends.
    """

    time: np.ndarray
    dtheta: np.ndarray
    dmu: np.ndarray
    duration: float
    label: str = ""

    @property
    def deviation(self) -> np.ndarray:
        """Total deviation ``sqrt(dtheta^2 + dmu^2)`` (rad)."""
        return np.hypot(self.dtheta, self.dmu)

    @property
    def torque_on(self) -> np.ndarray:
        """True where the torque acts (``0 <= t < dt``)."""
        return (self.time >= 0.0) & (self.time < self.duration)

    def plot(self, **kwargs):
        """Draw the spin-axis path; returns the :class:`control.ControlPlot`.

        Keywords go to :func:`reactionboom.plots.coaxial.spin_axis_path_plot`."""
        from ..plots.coaxial import spin_axis_path_plot

        return spin_axis_path_plot(self, **kwargs)


@dataclass(frozen=True)
class SpinAxisResponse:
    """Closed-form linear response of a cluster to a body-fixed torque ``T`` applied for ``dt``.

    Use :func:`linear_response` to build it.  Every method takes time ``t`` (s, array_like) and
    is valid for all ``t`` (the cluster is at rest, axis along ``Z``, for ``t <= 0``).

    Attributes
    ----------
    cluster : CoaxialCluster
    torque : float
        Torque ``T`` about the torqued body's ``x`` axis (N m), signed.
    duration : float
        Duration dt (s) of the torque, from ``t = 0``.
    """

    cluster: CoaxialCluster
    torque: float
    duration: float

    def __post_init__(self):
        check_cluster(self.cluster)
        object.__setattr__(self, "torque", check_finite("torque T (N m)", self.torque))
        object.__setattr__(
            self, "duration", check_finite("duration dt (s)", self.duration, positive=True)
        )

    # --- rates used by every formula -------------------------------------------------------------
    @property
    def forced_rate(self) -> float:
        """Rate of the forced motion ``spin_k`` (rad/s): the torque's rotation in inertial axes."""
        return self.cluster.torqued_spin_rate

    @property
    def nutation_rate(self) -> float:
        """Inertial nutation rate ``lambda = H / A`` (rad/s)."""
        return self.cluster.nutation_rate_inertial

    def _split(self, t):
        t = time_array(t)
        return t, np.clip(t, 0.0, self.duration), np.clip(t - self.duration, 0.0, None)

    def _rates_on(self, t_on):
        s, lam, a = self.forced_rate, self.nutation_rate, self.cluster.transverse_inertia
        return (self.torque / a) * np.exp(1j * lam * t_on) * _integral_exp(s - lam, t_on)

    def _deviation_on(self, t_on):
        s, lam, a = self.forced_rate, self.nutation_rate, self.cluster.transverse_inertia
        k = self.torque / a
        if s != lam:
            return k * (_integral_exp(s, t_on) - _integral_exp(lam, t_on)) / (1j * (s - lam))
        if lam != 0.0:
            return k * (t_on * np.exp(1j * lam * t_on) - _integral_exp(lam, t_on)) / (1j * lam)
        return k * t_on**2 / 2.0

    def complex_rates(self, t) -> np.ndarray:
        """``W_X + i W_Y``: transverse angular velocity in inertial axes (rad/s)."""
        _, t_on, t_off = self._split(t)
        return self._rates_on(t_on) * np.exp(1j * self.nutation_rate * t_off)

    def complex_deviation(self, t) -> np.ndarray:
        """``dtheta + i dmu`` (rad)."""
        _, t_on, t_off = self._split(t)
        lam = self.nutation_rate
        return self._deviation_on(t_on) + self._rates_on(t_on) * _integral_exp(lam, t_off)

    # --- public signals ---------------------------------------------------------------------------
    def deviation(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Spin-axis deviation angles ``(dtheta, dmu)`` about inertial ``X``, ``Y`` (rad)."""
        d = self.complex_deviation(t)
        return d.real, d.imag

    def rates_inertial(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Transverse angular velocity ``(W_X, W_Y)`` in inertial axes (rad/s)."""
        w = self.complex_rates(t)
        return w.real, w.imag

    def rates_body(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Transverse angular velocity ``(w_x, w_y)`` in the torqued body's axes (rad/s)."""
        t = time_array(t)
        w = self.complex_rates(t) * np.exp(-1j * self.forced_rate * t)
        return w.real, w.imag

    def torque_body(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Applied torque ``(T_x, T_y)`` in the torqued body's axes (N m): ``(T, 0)`` while on."""
        t = time_array(t)
        on = (t >= 0.0) & (t < self.duration)
        return np.where(on, self.torque, 0.0), np.zeros_like(t)

    def torque_inertial(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Applied torque ``(T_X, T_Y)`` in inertial axes (N m): ``T exp(i spin_k t)`` while on."""
        t = time_array(t)
        tx, _ = self.torque_body(t)
        rot = np.exp(1j * self.forced_rate * t)
        return tx * rot.real, tx * rot.imag

    def momentum_direction(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Direction of the angular momentum as deviation angles ``(dtheta, dmu)`` (rad).

        ``D + i A W / H``: the centre of the nutation circle.  Undefined when ``H = 0``.
        """
        h = self.cluster.spin_momentum
        if h == 0.0:
            raise ParameterError("the momentum direction needs spin_momentum H != 0, got H = 0")
        d = self.complex_deviation(t) + 1j * self.cluster.transverse_inertia * self.complex_rates(
            t
        ) / h
        return d.real, d.imag

    def reaction_torque(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Reaction torques ``(T_xR, T_yR)`` of the rest on the torqued body (N m), body axes.

        ``T_xR = -(A_c / A) T + (H_k - A_k H / A) w_y``, ``T_yR = -(H_k - A_k H / A) w_x``
        (module docstring).
        """
        c = self.cluster
        a, a_k = c.transverse_inertia, c.torqued_body.transverse_inertia
        kappa = c.torqued_momentum - a_k * c.spin_momentum / a
        wx, wy = self.rates_body(t)
        tx, _ = self.torque_body(t)
        return -(c.rest_transverse_inertia / a) * tx + kappa * wy, -kappa * wx

    # --- after the torque -------------------------------------------------------------------------
    @property
    def nutation_circle(self) -> tuple[complex, float]:
        """Centre (``dtheta + i dmu``, rad) and radius (rad) of the free nutation after ``dt``.

        The centre is the angular momentum's direction; radius ``|W(dt)| / |lambda|`` (inf if
        ``lambda = 0``: the axis then drifts).
        """
        lam = self.nutation_rate
        w1 = complex(self._rates_on(np.float64(self.duration)))
        d1 = complex(self._deviation_on(np.float64(self.duration)))
        if lam == 0.0:
            return (d1, math.inf) if w1 != 0 else (d1, 0.0)
        return d1 + 1j * w1 / lam, abs(w1) / abs(lam)

    @property
    def max_deviation(self) -> float:
        """Largest spin-axis deviation ``|dtheta + i dmu|`` over all time (rad).

        The larger of the maximum over the torqued arc (dense sampling refined by a bounded
        search) and ``|centre| + radius`` of the nutation circle, which is traced completely.
        """
        centre, radius = self.nutation_circle
        after = abs(centre) + radius
        fastest = max(abs(self.forced_rate), abs(self.nutation_rate), 1.0 / self.duration)
        n = int(min(200_000, max(400, 40.0 * fastest * self.duration / (2 * np.pi))))
        t = np.linspace(0.0, self.duration, n)
        mag = np.abs(self._deviation_on(t))
        i = int(np.argmax(mag))
        lo, hi = t[max(i - 1, 0)], t[min(i + 1, n - 1)]
        best = mag[i]
        if hi > lo:
            res = minimize_scalar(
                lambda u: -abs(self._deviation_on(np.float64(u))),
                bounds=(lo, hi), method="bounded", options={"xatol": 1e-12 * self.duration},
            )
            best = max(best, -res.fun)
        return float(max(best, after))

    @property
    def linear_valid(self) -> bool:
        """Whether the largest deviation is within the linear model's validity, :data:`LINEAR_VALIDITY_DEG`
        (beyond it, use the nonlinear referee :func:`~reactionboom.coaxial.simulate_nonlinear`)."""
        return math.degrees(self.max_deviation) <= LINEAR_VALIDITY_DEG

    def validity_warning(self) -> str | None:
        """One line saying the linear model is invalid for this response, or ``None`` when it is valid."""
        if self.linear_valid:
            return None
        return (f"the largest spin-axis deviation, {math.degrees(self.max_deviation):.3g} deg, is past the linear "
                f"model's validity (about {LINEAR_VALIDITY_DEG:g} deg; its error grows as the square of the "
                "deviation): these numbers are not the motion; use the nonlinear referee "
                "reactionboom.coaxial.simulate_nonlinear (and linearisation_error for the error)")


def linear_response(cluster: CoaxialCluster, torque: float, duration: float) -> SpinAxisResponse:
    """Closed-form linear response to torque ``T`` (N m) about the torqued body's ``x`` axis.

    Parameters
    ----------
    cluster : CoaxialCluster
    torque : float
        Torque T (N m), applied for ``0 <= t < duration``.
    duration : float
        Duration dt (s), positive.

    Examples
    --------
    >>> from reactionboom.coaxial import CoaxialCluster, SpinningBody
    >>> r = linear_response(CoaxialCluster([SpinningBody(2.0, 1.5, 10.0)]), 0.1, 1.0)
    >>> round(r.max_deviation, 9)  # R + 2 r + |c| = 0.0005 + 0.003 + 0.0005 rad
    0.004
    """
    return SpinAxisResponse(check_cluster(cluster), torque, duration)


# --- python-control models ---------------------------------------------------------------------
def body_frame_model(cluster: CoaxialCluster, *, name: str = "coaxial_body") -> control.StateSpace:
    """Linear model in the torqued body's axes (exact for the rates, module docstring).

    Inputs ``T_x``, ``T_y`` (N m, body axes); states and outputs ``w_x``, ``w_y`` (rad/s)::

        dw_x/dt = -lambda_b w_y + T_x / A,     dw_y/dt = lambda_b w_x + T_y / A
    """
    c = check_cluster(cluster)
    a, lb = c.transverse_inertia, c.nutation_rate_body
    return control.ss(
        [[0.0, -lb], [lb, 0.0]], np.eye(2) / a, np.eye(2), np.zeros((2, 2)),
        inputs=["T_x", "T_y"], outputs=["w_x", "w_y"], states=["w_x", "w_y"], name=name,
    )


def inertial_model(
    cluster: CoaxialCluster, *, name: str = "coaxial_inertial"
) -> control.StateSpace:
    """Linear model in inertial axes.

    Inputs ``T_X``, ``T_Y`` (N m, inertial axes); states ``W_X``, ``W_Y`` (rad/s), ``dtheta``,
    ``dmu`` (rad); outputs ``dtheta``, ``dmu`` (rad)::

        dW_X/dt = -lambda W_Y + T_X / A,   dW_Y/dt = lambda W_X + T_Y / A,
        d(dtheta)/dt = W_X,                d(dmu)/dt = W_Y
    """
    c = check_cluster(cluster)
    a, lam = c.transverse_inertia, c.nutation_rate_inertial
    amat = np.array(
        [[0.0, -lam, 0.0, 0.0], [lam, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]]
    )
    bmat = np.vstack([np.eye(2) / a, np.zeros((2, 2))])
    cmat = np.hstack([np.zeros((2, 2)), np.eye(2)])
    return control.ss(
        amat, bmat, cmat, np.zeros((2, 2)),
        inputs=["T_X", "T_Y"], outputs=["dtheta", "dmu"], states=["W_X", "W_Y", "dtheta", "dmu"],
        name=name,
    )


def default_t_end(cluster: CoaxialCluster, duration: float) -> float:
    """A final time showing the torqued arc and the free nutation: ``dt + 2 (2 pi / |lambda|)`` (s).

    ``2 dt`` when ``H = 0`` (no nutation).
    """
    duration = check_finite("duration dt (s)", duration, positive=True)
    lam = check_cluster(cluster).nutation_rate_inertial
    return duration + (4.0 * np.pi / abs(lam) if lam != 0.0 else duration)


def default_points(cluster: CoaxialCluster, t_end: float) -> int:
    """Samples over ``[0, t_end]`` resolving the fastest motion (40 per period), 2001 to 200001."""
    c = check_cluster(cluster)
    fastest = max(abs(c.torqued_spin_rate), abs(c.nutation_rate_inertial))
    return int(min(200_001, max(2001, 40.0 * fastest * t_end / (2 * np.pi))))


def simulate_linear(
    cluster: CoaxialCluster, torque: float, duration: float, t_end: float, *, points: int = 4001
) -> SpinAxisPath:
    """Simulate :func:`inertial_model` with python-control under the rotating body-fixed torque.

    Two evenly spaced segments, ``[0, dt]`` (input ``T exp(i spin_k t)``, interpolated linearly
    between samples by :func:`control.forced_response`, so the error is of order
    ``(spin_k h)^2`` for a step ``h``) and ``[dt, t_end]`` (free, matrix exponential: exact).

    Parameters
    ----------
    cluster : CoaxialCluster
    torque : float
        Torque T about the torqued body's ``x`` axis (N m).
    duration : float
        Duration dt (s).
    t_end : float
        Final time (s), positive.
    points : int, keyword-only
        Number of samples over ``[0, t_end]`` (about; each segment gets at least 2).
    """
    response = linear_response(cluster, torque, duration)
    t_end = check_finite("t_end (s)", t_end, positive=True)
    if isinstance(points, bool) or not isinstance(points, int) or points < 3:
        raise ParameterError(f"points must be an integer >= 3, got {points!r}")
    sys = inertial_model(response.cluster)
    dt = response.duration
    h = t_end / (points - 1)
    t_on = np.linspace(0.0, min(dt, t_end), max(2, math.ceil(min(dt, t_end) / h) + 1))
    tx, ty = response.torque_inertial(t_on)
    # The torque switches off at dt: its last sample is the limit from the left.
    rot = np.exp(1j * response.forced_rate * t_on[-1])
    tx[-1], ty[-1] = response.torque * rot.real, response.torque * rot.imag
    seg = control.forced_response(sys, timepts=t_on, inputs=np.vstack([tx, ty]), return_states=True)
    time, out = [t_on], [seg.outputs]
    if t_end > dt:
        t_off = np.linspace(dt, t_end, max(2, math.ceil((t_end - dt) / h) + 1))
        free = control.forced_response(
            sys, timepts=t_off - dt, inputs=0.0, initial_state=seg.states[:, -1]
        )
        time.append(t_off[1:])
        out.append(free.outputs[:, 1:])
    y = np.hstack(out)
    return SpinAxisPath(np.concatenate(time), y[0], y[1], dt, label="state space")
