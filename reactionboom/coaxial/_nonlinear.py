"""Nonlinear referee: the n-body cluster's rigid-body equations with exact quaternion kinematics.

Equations
---------
State: the torqued body's attitude quaternion ``q`` (scalar first, body to inertial: ``v_N = q v_B
q*``; ``q = 1`` at ``t = 0``, body ``x`` along ``X``, axis along ``Z``) and the cluster's angular
momentum about its mass centre in the torqued body's axes, ``h_B``.

* Every body has the torqued body's transverse angular velocity ``w = (w_x, w_y)`` and its own
  constant absolute axial rate ``spin_j``; a symmetric body's inertia about the cluster's centre is
  ``diag(A_j, A_j, C_j)`` in any axes sharing the axis, so
  ``h_B = sum_j (A_j w_x, A_j w_y, C_j spin_j) = (A w_x, A w_y, H)`` and ``w = h_B,xy / A``.
* The torqued body turns at ``omega_B = (w_x, w_y, spin_k)``; Euler's law in its axes:
  ``dh_B/dt = T_B - omega_B x h_B`` with ``T_B = (T, 0, 0)`` for ``0 <= t < dt``.
* Kinematics, exact: ``dq/dt = q (0, omega_B) / 2``.
* Spin axis ``z_N = R(q) Z``; deviation angles defined exactly by
  ``z_N = R_Y(dmu) R_X(dtheta) Z``: ``dtheta = -asin(z_N,Y)``, ``dmu = atan2(z_N,X, z_N,Z)``.

No small-angle step enters: the referee differs from the linear model only through the kinematics
and the angle definitions (the paper's "linearized coordinate transformation equations"), so the
linear path's relative error grows as the square of the deviation.  After the torque the inertial
angular momentum ``R(q) h_B`` is a constant of the motion: a check on the integration.
Integrated with :func:`scipy.integrate.solve_ivp` (DOP853) in two pieces split at ``dt``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import ParameterError, check_finite
from ._cluster import CoaxialCluster
from ._linear import SpinAxisPath, check_cluster, default_points, default_t_end, linear_response


def _quaternion_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices ``R(q)`` (body to inertial) of quaternions ``q`` (..., 4), normalised."""
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def _rhs(cluster: CoaxialCluster, torque: float):
    a, spin = cluster.transverse_inertia, cluster.torqued_spin_rate

    def rhs(t, y):
        q, h = y[:4], y[4:]
        omega = np.array([h[0] / a, h[1] / a, spin])
        dh = np.array([torque, 0.0, 0.0]) - np.cross(omega, h)
        w0, v = q[0], q[1:]
        dq = 0.5 * np.concatenate([[-v @ omega], w0 * omega + np.cross(v, omega)])
        return np.concatenate([dq, dh])

    return rhs


@dataclass(frozen=True)
class NonlinearResponse:
    """Result of :func:`simulate_nonlinear`.

    Attributes
    ----------
    time : ndarray, shape (n,)
        Time t (s).
    quaternion : ndarray, shape (n, 4)
        Torqued body's attitude, scalar first, body to inertial.
    momentum_body : ndarray, shape (n, 3)
        Cluster angular momentum in the torqued body's axes (N m s).
    cluster : CoaxialCluster
    torque, duration : float
        T (N m) and dt (s).
    """

    time: np.ndarray
    quaternion: np.ndarray
    momentum_body: np.ndarray
    cluster: CoaxialCluster
    torque: float
    duration: float

    @property
    def rates_body(self) -> tuple[np.ndarray, np.ndarray]:
        """Transverse rates ``(w_x, w_y)`` in the torqued body's axes (rad/s)."""
        a = self.cluster.transverse_inertia
        return self.momentum_body[:, 0] / a, self.momentum_body[:, 1] / a

    @property
    def spin_axis(self) -> np.ndarray:
        """Unit spin axis in inertial axes, shape (n, 3)."""
        return _quaternion_matrix(self.quaternion)[..., :, 2]

    @property
    def dtheta(self) -> np.ndarray:
        """Exact deviation about ``X``: ``-asin(z_N,Y)`` (rad)."""
        return -np.arcsin(np.clip(self.spin_axis[:, 1], -1.0, 1.0))

    @property
    def dmu(self) -> np.ndarray:
        """Exact deviation about ``Y``: ``atan2(z_N,X, z_N,Z)`` (rad)."""
        z = self.spin_axis
        return np.arctan2(z[:, 0], z[:, 2])

    @property
    def cone_angle(self) -> np.ndarray:
        """Angle between the spin axis and ``Z`` (rad)."""
        return np.arccos(np.clip(self.spin_axis[:, 2], -1.0, 1.0))

    @property
    def path(self) -> SpinAxisPath:
        """The path as a :class:`SpinAxisPath` (label ``"nonlinear"``)."""
        return SpinAxisPath(self.time, self.dtheta, self.dmu, self.duration, label="nonlinear")

    @property
    def momentum_inertial(self) -> np.ndarray:
        """Cluster angular momentum in inertial axes ``R(q) h_B``, shape (n, 3) (N m s)."""
        return np.einsum("nij,nj->ni", _quaternion_matrix(self.quaternion), self.momentum_body)

    @property
    def momentum_drift(self) -> float:
        """``max |h_N(t) - h_N(t0)| / |h_N(t0)|`` over the samples after the torque (``t >= dt``).

        ``t0`` is the first sample at or after ``dt``; 0 if there are fewer than two.
        """
        h = self.momentum_inertial[self.time >= self.duration]
        if len(h) < 2:
            return 0.0
        return float(np.max(np.linalg.norm(h - h[0], axis=1)) / np.linalg.norm(h[0]))


def simulate_nonlinear(
    cluster: CoaxialCluster,
    torque: float,
    duration: float,
    timepts,
    *,
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> NonlinearResponse:
    """Integrate the nonlinear cluster equations (module docstring) from rest.

    Parameters
    ----------
    cluster : CoaxialCluster
    torque : float
        Torque T about the torqued body's ``x`` axis (N m), for ``0 <= t < duration``.
    duration : float
        Duration dt (s), positive.
    timepts : array_like
        Increasing output times (s), ``>= 0``.
    rtol, atol : float, keyword-only
        Tolerances of :func:`scipy.integrate.solve_ivp`; ``atol`` is relative to the quaternion
        (1) and to the momentum scale ``max(|H|, |T| dt)``.
    """
    c = check_cluster(cluster)
    torque = check_finite("torque T (N m)", torque)
    duration = check_finite("duration dt (s)", duration, positive=True)
    rtol = check_finite("rtol", rtol, positive=True)
    atol = check_finite("atol", atol, positive=True)
    t = np.asarray(timepts, dtype=float)
    if (t.ndim != 1 or len(t) < 1 or not np.all(np.isfinite(t)) or t[0] < 0
            or np.any(np.diff(t) <= 0)):
        raise ParameterError("timepts (s) must be a 1-D increasing array of finite times >= 0")
    scale = max(abs(c.spin_momentum), abs(torque) * duration, 1e-300)
    tol = np.array([atol] * 4 + [atol * scale] * 3)
    y0 = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, c.spin_momentum])
    out_t, out_y = [np.array([0.0])], [y0[:, None]]
    segments = [(0.0, min(duration, t[-1]), torque), (duration, t[-1], 0.0)]
    for t0, t1, tq in segments:
        if t1 <= t0:
            continue
        inside = t[(t > t0) & (t <= t1)]
        sol = solve_ivp(_rhs(c, tq), (t0, t1), y0, method="DOP853",
                        t_eval=np.union1d(inside, [t1]), rtol=rtol, atol=tol)
        if not sol.success:  # pragma: no cover - DOP853 on a smooth problem
            raise RuntimeError(f"nonlinear integration failed: {sol.message}")
        keep = np.isin(sol.t, inside)
        out_t.append(sol.t[keep])
        out_y.append(sol.y[:, keep])
        y0 = sol.y[:, -1]
    if t[0] > 0.0:  # the initial state was only the starting point
        out_t, out_y = out_t[1:], out_y[1:]
    y = np.hstack(out_y)
    return NonlinearResponse(np.concatenate(out_t), y[:4].T, y[4:].T, c, torque, duration)


@dataclass(frozen=True)
class LinearisationError:
    """Relative error of the linear path against the nonlinear referee, by deviation angle.

    Attributes
    ----------
    deviation_deg : ndarray
        Largest deviation of the linear path (deg), set by scaling the torque.
    torque : ndarray
        The torques giving them (N m).
    relative_error : ndarray
        ``max_t |D_nl - D_lin| / max_t |D_lin|`` over the time grid.
    momentum_drift : ndarray
        :attr:`NonlinearResponse.momentum_drift` of each run.
    exponent : float
        Slope of ``log(relative_error)`` against ``log(deviation)`` (least squares): about 2.
    """

    deviation_deg: np.ndarray
    torque: np.ndarray
    relative_error: np.ndarray
    momentum_drift: np.ndarray
    exponent: float

    def at(self, deviation_deg: float) -> float:
        """Relative error at ``deviation_deg`` (deg), interpolated in log-log."""
        x = np.log(self.deviation_deg)
        return float(np.exp(np.interp(np.log(deviation_deg), x, np.log(self.relative_error))))

    def rows(self) -> list[tuple[float, float, float]]:
        """``(deviation deg, torque N m, relative error)`` rows for a table."""
        return [(float(d), float(t), float(e)) for d, t, e in
                zip(self.deviation_deg, self.torque, self.relative_error, strict=True)]

    def plot(self, **kwargs):
        """Draw the relative error against the deviation; returns the :class:`control.ControlPlot`.

        Keywords go to :func:`reactionboom.plots.coaxial.linearisation_error_plot`."""
        from ..plots.coaxial import linearisation_error_plot

        return linearisation_error_plot(self, **kwargs)


def linearisation_error(
    cluster: CoaxialCluster,
    duration: float,
    *,
    deviations_deg=(1.0, 2.0, 5.0, 10.0, 20.0),
    t_end: float | None = None,
    points: int | None = None,
    rtol: float = 1e-11,
) -> LinearisationError:
    """Quantify the small-angle claim: the linear path's error against the nonlinear referee.

    For each target deviation the torque is scaled (the linear response is proportional to it) so
    that the linear path's largest deviation equals the target; both paths are sampled on one grid
    over ``[0, t_end]`` and compared.

    Parameters
    ----------
    cluster : CoaxialCluster
    duration : float
        Torque duration dt (s).
    deviations_deg : sequence of float, keyword-only
        Target deviations (deg), positive.
    t_end : float, optional
        Final time (s); :func:`default_t_end` if None.
    points : int, optional
        Samples; :func:`default_points` if None.
    rtol : float
        Tolerance of the nonlinear integration.
    """
    c = check_cluster(cluster)
    dev = np.asarray(deviations_deg, dtype=float)
    if dev.ndim != 1 or len(dev) < 2 or not np.all(np.isfinite(dev)) or np.any(dev <= 0):
        raise ParameterError(
            f"deviations_deg must hold at least two positive angles (deg), got {deviations_deg!r}"
        )
    t_end = default_t_end(c, duration) if t_end is None else check_finite("t_end (s)", t_end,
                                                                          positive=True)
    points = default_points(c, t_end) if points is None else points
    t = np.linspace(0.0, t_end, points)
    unit = linear_response(c, 1.0, duration).max_deviation
    torques, errors, drifts = [], [], []
    for d in np.radians(dev):
        tq = d / unit
        lin = linear_response(c, tq, duration).complex_deviation(t)
        nl = simulate_nonlinear(c, tq, duration, t, rtol=rtol, atol=rtol * 1e-2)
        errors.append(np.max(np.abs(nl.dtheta + 1j * nl.dmu - lin)) / np.max(np.abs(lin)))
        torques.append(tq)
        drifts.append(nl.momentum_drift)
    errors = np.array(errors)
    exponent = float(np.polyfit(np.log(dev), np.log(errors), 1)[0])
    return LinearisationError(dev, np.array(torques), errors, np.array(drifts), exponent)
