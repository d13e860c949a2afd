"""Sensor noise, disturbance spectra and the pointing budget of the closed loop (docs/pointing.md).

Sources (:class:`NoiseSpec`; every level optional, SI)
------------------------------------------------------
* attitude-sensor noise (the ``theta_noise`` input of :func:`reactionboom.loops.closed_loop`, read by both
  loops) and rate pick-off noise (``eps_dot_noise``, before the pick-off's delay and roll-off), and a white
  part of the disturbance torque on the boom (``T_D``).  Each is either white with a one-sided power
  spectral density ``S`` (per unit *angular* frequency, SI: rad^2/(rad/s) = rad^2 s for the attitude,
  (rad/s)^2 s for the rate, (N m)^2 s for the torque; ``"1e-8 rad^2/Hz"`` is ``1e-8 / (2 pi)`` of it, as
  every quantity string is read, ``Hz = 2 pi rad/s``), or band-limited with an RMS ``sigma`` and a
  noise-equivalent bandwidth ``B`` (rad/s): a first-order Gauss-Markov process ``a / (s + a)`` of white
  noise, ``a = 2 B / pi``, low-frequency density ``sigma^2 / B``, variance ``sigma^2``.  White noise of
  one-sided density ``S`` (per rad/s) has the autocorrelation ``pi S delta(tau)``.
* the solar torque's constant part ``T_D0`` and its components at the orbital rate and at twice it (amplitudes,
  N m): deterministic, by the closed loop's static gain and frequency response.

The random part: with the shaping filters appended, ``x_dot = A x + B w``, ``w`` white of intensity
``W = pi diag(S)``, the steady-state covariance solves ``A P + P A^T + B W B^T = 0``
(:func:`scipy.linalg.solve_continuous_lyapunov`); an output's variance is ``C P C^T`` (infinite when
white noise passes straight through, ``D != 0``: a torque read from an unfiltered white sensor).  Sources are
independent, so variances add and each source's share is its own Lyapunov solve.  Each closed-loop mode's share
of an output's variance: with ``A = V diag(lambda) V^-1`` and ``c = C V``, ``P_m = V^-1 P V^-H``, mode ``i`` carries
``Re(c_i sum_j P_m,ij conj(c_j))`` (the shares sum to the variance; cross terms are split evenly, so a share can
be negative).  A sampled loop (python-control system with ``dt > 0``): :func:`discrete_covariance` solves
``P = A P A^T + B Sigma B^T`` (:func:`scipy.linalg.solve_discrete_lyapunov`) for the input covariance ``Sigma``
of the white sequence; :func:`sampled_noise` gives the exactly sampled process noise of a continuous system
(Van Loan) so both paths can be compared (tests/test_pointing.py).

Totals per output: ``mean`` (the constant part's steady state), ``rms`` of the fluctuation (random plus the
sinusoids' ``|G(j w)| a / sqrt 2``), and ``total = sqrt(mean^2 + rms^2)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np
import scipy.linalg

from .errors import ParameterError
from .loops import GimbalLoop, WheelLoop, check_loops, check_model, closed_loop
from .poles import label_by_nearest
from .response import SIGNAL_UNITS, SIGNALS
from .statespace import BoomModel

#: The random sources, the closed-loop input each drives and its unit.
SOURCES = {"attitude": "theta_noise", "rate": "eps_dot_noise", "torque": "T_D"}
SOURCE_UNITS = {"attitude": "rad", "rate": "rad/s", "torque": "N*m"}
SOURCE_NAMES = {"attitude": "attitude-sensor noise", "rate": "rate pick-off noise",
                "torque": "white disturbance torque",
                "constant": "constant solar torque", "orbital": "solar torque at the orbital rate",
                "twice_orbital": "solar torque at twice the orbital rate"}
#: The outputs of the budget.
OUTPUTS = SIGNALS


@dataclass(frozen=True)
class Random:
    """One random source: white of one-sided density ``psd`` (per rad/s), or ``rms`` in a noise-equivalent
    ``bandwidth`` (rad/s) (first-order Gauss-Markov); see the module docstring."""

    psd: float | None = None
    rms: float | None = None
    bandwidth: float | None = None

    def __post_init__(self):
        for name in ("psd", "rms", "bandwidth"):
            v = getattr(self, name)
            if v is not None and (isinstance(v, bool) or not math.isfinite(float(v)) or float(v) <= 0):
                raise ParameterError(f"noise {name} must be positive and finite, got {v!r}")
            if v is not None:
                object.__setattr__(self, name, float(v))
        if (self.psd is None) == (self.rms is None) or (self.rms is None) != (self.bandwidth is None):
            raise ParameterError("a noise source is a psd, or an rms with a bandwidth")

    @property
    def density(self) -> float:
        """The low-frequency one-sided density (per rad/s)."""
        return self.psd if self.psd is not None else self.rms**2 / self.bandwidth

    @property
    def corner(self) -> float | None:
        """The Gauss-Markov corner ``a = 2 B / pi`` (rad/s); ``None`` for white noise."""
        return None if self.bandwidth is None else 2 * self.bandwidth / math.pi

    def as_dict(self) -> dict:
        return {"psd": self.psd, "rms": self.rms, "bandwidth": self.bandwidth}


@dataclass(frozen=True)
class NoiseSpec:
    """The sources of the budget (``None``: absent).

    Attributes
    ----------
    attitude, rate, torque : Random or None
        Attitude-sensor noise (rad), rate pick-off noise (rad/s), the disturbance torque's white part (N m).
    constant : float
        The solar torque's constant part (N m).
    orbital, twice_orbital : float
        Amplitudes of its components at the orbital rate and at twice it (N m).
    """

    attitude: Random | None = None
    rate: Random | None = None
    torque: Random | None = None
    constant: float = 0.0
    orbital: float = 0.0
    twice_orbital: float = 0.0

    def __post_init__(self):
        for name in SOURCES:
            v = getattr(self, name)
            if v is not None and not isinstance(v, Random):
                raise ParameterError(f"noise {name} must be a reactionboom.pointing.Random, got {type(v).__name__}")
        for name in ("constant", "orbital", "twice_orbital"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise ParameterError(f"noise {name} must be a finite torque (N m), got {v!r}")

    def sources(self) -> list[str]:
        out = [s for s in SOURCES if getattr(self, s) is not None]
        return out + [s for s in ("constant", "orbital", "twice_orbital") if getattr(self, s) != 0.0]


# --- the generic solves -----------------------------------------------------------------------------------
def continuous_covariance(sys, intensity) -> tuple[np.ndarray, np.ndarray]:
    """``(P, Y)``: state and output covariance of a stable continuous system driven by white noise of
    intensity ``W`` (``E w(t) w(s)^T = W delta(t - s)``); ``Y`` is infinite where ``D W D^T`` is not zero."""
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    W = np.atleast_2d(np.asarray(intensity, dtype=float))
    _check_stable(np.linalg.eigvals(A), 0.0)
    P = scipy.linalg.solve_continuous_lyapunov(A, -B @ W @ B.T)
    P = 0.5 * (P + P.T)
    Y = C @ P @ C.T
    through = np.diag(D @ W @ D.T) > 0
    Y[through, :] = Y[:, through] = np.inf
    return P, Y


def discrete_covariance(sys, covariance) -> tuple[np.ndarray, np.ndarray]:
    """``(P, Y)``: state and output covariance of a stable discrete-time python-control system (``dt > 0``)
    driven by a white sequence of covariance ``Sigma``: ``P = A P A^T + B Sigma B^T``,
    ``Y = C P C^T + D Sigma D^T``."""
    if not (sys.dt is not None and sys.dt is not True and sys.dt > 0):
        raise ParameterError(f"a discrete-time system (dt > 0) is needed, got dt = {sys.dt!r}")
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    S = np.atleast_2d(np.asarray(covariance, dtype=float))
    eig = np.linalg.eigvals(A)
    if np.any(np.abs(eig) >= 1.0):
        raise ParameterError("the discrete closed loop is unstable (a pole on or outside the unit circle): "
                             "no steady-state covariance")
    P = scipy.linalg.solve_discrete_lyapunov(A, B @ S @ B.T)
    P = 0.5 * (P + P.T)
    return P, C @ P @ C.T + D @ S @ D.T


def sampled_noise(A, B, intensity, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """``(Phi, Q)``: the exact sampling at ``dt`` of ``x_dot = A x + B w`` (``w`` white of intensity ``W``):
    ``x_{k+1} = Phi x_k + v_k``, ``v_k`` white of covariance ``Q = int_0^dt e^{A t} B W B^T e^{A^T t} dt``.

    Van Loan's block exponential on a sub-step ``h = dt / 2^k`` short enough (``h |lambda|_max <= 1``) that its
    ``e^{-A h}`` block cannot overflow, then doubled ``k`` times (``Q(2h) = Q(h) + Phi(h) Q(h) Phi(h)^T``).
    """
    A = np.asarray(A, dtype=float)
    n = A.shape[0]
    Bm = np.asarray(B, dtype=float)
    G = Bm @ np.atleast_2d(intensity) @ Bm.T
    radius = float(np.max(np.abs(np.linalg.eigvals(A)))) if n else 0.0
    k = max(0, math.ceil(math.log2(max(radius * dt, 1.0))))
    h = dt / 2**k
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n], M[:n, n:], M[n:, n:] = -A, G, A.T
    E = scipy.linalg.expm(M * h)
    Phi = E[n:, n:].T
    Q = Phi @ E[:n, n:]
    for _ in range(k):
        Q = Q + Phi @ Q @ Phi.T
        Phi = Phi @ Phi
    return Phi, 0.5 * (Q + Q.T)


def _check_stable(eig, tol):
    if np.any(eig.real >= -tol):
        raise ParameterError("the closed loop is not asymptotically stable: no steady-state noise response")


# --- the budget ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class OutputBudget:
    """One output's budget.

    Attributes
    ----------
    name, unit : str
    mean : float
        Steady state under the constant solar torque.
    rms : float
        RMS of the fluctuation (random and sinusoidal parts); infinite when white noise passes straight through.
    total : float
        ``sqrt(mean^2 + rms^2)``.
    contributions : dict of str -> float
        Each source's share of the mean square (the constant part: ``mean^2``); they sum to ``total^2``.
    modes : dict of str -> float
        Each closed-loop mode's share of the random part's variance (sums to it; see the module docstring).
    """

    name: str
    unit: str
    mean: float
    rms: float
    total: float
    contributions: dict
    modes: dict = field(default_factory=dict)

    def largest(self, k: int = 3) -> list[tuple[str, float]]:
        """The ``k`` largest contributors ``(source, share of total^2)``."""
        tot = self.total**2
        items = sorted(self.contributions.items(), key=lambda kv: -kv[1])[:k]
        return [(s, v / tot if tot > 0 and math.isfinite(tot) else math.nan) for s, v in items if v > 0]


@dataclass(frozen=True)
class PointingBudget:
    """The pointing budget of a design (:func:`pointing_budget`).

    Attributes
    ----------
    noise : NoiseSpec
    outputs : dict of str -> OutputBudget
    orbit_momentum : float
        The momentum the constant solar torque delivers per orbit, ``T_D0 2 pi / omega_0`` (N m s): the stable
        loop holds it against the gravity gradient (the craft tilts by ``theta``'s mean), the wheel keeps a
        steady speed (``omega_w``'s mean) instead of drifting.
    wheel_momentum : float
        The wheel's steady momentum ``I_w |omega_w|`` under the constant torque plus the peak of the orbital
        components (N m s).
    wheel_swing : float
        The peak-to-peak wheel momentum the orbital components make it absorb and return every orbit
        (N m s; ``2 I_w`` times the sum of their wheel-speed amplitudes).
    capacity : float or None
        The wheel's momentum capacity ``I_w omega_max`` when a speed limit is known (N m s).
    """

    noise: NoiseSpec
    outputs: dict
    orbit_momentum: float
    wheel_momentum: float
    wheel_swing: float
    capacity: float | None = None

    def __getitem__(self, name: str) -> OutputBudget:
        return self.outputs[name]

    def report(self) -> str:
        lines = [f"{'output':<9}{'unit':>7}{'mean':>13}{'rms':>13}{'total':>13}  largest contributors (share of "
                 "mean square)"]
        for b in self.outputs.values():
            big = ", ".join(f"{s} {100 * v:.3g} %" for s, v in b.largest())
            lines.append(f"{b.name:<9}{b.unit:>7}{b.mean + 0.0:>13.4g}{b.rms:>13.4g}{b.total:>13.4g}  {big}")
        theta = self.outputs.get("theta")
        if theta is not None and theta.modes:
            var = sum(theta.modes.values())
            top = sorted(theta.modes.items(), key=lambda kv: -abs(kv[1]))[:4]
            lines.append("pointing error (theta), random part by closed-loop mode (cross terms split evenly, so "
                         "shares can be negative): " + ", ".join(f"{m} {100 * v / var:+.3g} %" for m, v in top
                                                                 if var > 0))
        capacity = "" if not self.capacity else f" of a capacity of {self.capacity:.4g} N*m*s" + (
            " (EXCEEDED: the wheel saturates)" if self.wheel_momentum > self.capacity else "")
        lines.append(f"constant solar torque: {self.orbit_momentum:.4g} N*m*s per orbit; steady wheel momentum "
                     f"{self.wheel_momentum:.4g} N*m*s{capacity}; orbital swing {self.wheel_swing:.4g} N*m*s peak "
                     "to peak")
        if any(not math.isfinite(b.rms) for b in self.outputs.values()):
            lines.append("inf: white sensor noise reaches that output without filtering; give the sensor an rms "
                         "and a bandwidth")
        return "\n".join(lines)

    def as_dict(self) -> dict:
        def num(x):
            return x if math.isfinite(x) else None

        return {"noise": {s: (getattr(self.noise, s).as_dict() if getattr(self.noise, s) is not None else None)
                          for s in SOURCES}
                | {s: getattr(self.noise, s) for s in ("constant", "orbital", "twice_orbital")},
                "outputs": {n: {"unit": b.unit, "mean": b.mean, "rms": num(b.rms), "total": num(b.total),
                                "contributions": {s: num(v) for s, v in b.contributions.items()},
                                "modes": b.modes}
                            for n, b in self.outputs.items()},
                "orbit_momentum": num(self.orbit_momentum), "wheel_momentum": self.wheel_momentum,
                "wheel_swing": self.wheel_swing, "capacity": self.capacity}


def _shaped(sys: control.StateSpace, source: Random, k: int):
    """``(A, B, C, D, intensity)`` of ``sys`` with input ``k`` driven by the source (white, or through its
    Gauss-Markov filter), one white input."""
    A, B, C, D = sys.A, sys.B[:, [k]], sys.C, sys.D[:, [k]]
    W = np.array([[math.pi * source.density]])
    a = source.corner
    if a is None:
        return A, B, C, D, W
    n = A.shape[0]
    Aa = np.block([[A, B * a], [np.zeros((1, n)), -a * np.ones((1, 1))]])
    Ba = np.vstack([np.zeros((n, 1)), [[1.0]]])
    Ca = np.hstack([C, D * a])
    return Aa, Ba, Ca, np.zeros_like(D), W


def _modes(A, B, c, W, ref, corner) -> dict:
    """Each closed-loop mode's share of ``c x``'s variance (module docstring), summed by label (those of the
    closed-loop poles ``ref``, and ``"noise filter"`` for a Gauss-Markov filter's pole at ``-corner``)."""
    lam, V = np.linalg.eig(A)
    idx, labels = list(range(len(lam))), {}
    if corner is not None:
        j = int(np.argmin(np.abs(lam + corner)))
        labels[j] = "noise filter"
        idx.remove(j)
    labels.update({i: p.label for i, p in zip(idx, label_by_nearest(lam[idx], ref), strict=True)})
    Vi = np.linalg.inv(V)
    G = Vi @ B
    # P_m solves lam_i P_ij + P_ij conj(lam_j) + (G W G^H)_ij = 0
    Pm = -(G @ W @ G.conj().T) / (lam[:, None] + lam.conj()[None, :])
    cv = c @ V
    share = np.real(cv * (Pm @ cv.conj()))
    out: dict = {}
    for i, v in enumerate(share):
        name = labels[i]
        out[name] = out.get(name, 0.0) + float(v)
    return out


def pointing_budget(model: BoomModel, gimbal: GimbalLoop | None = None, wheel: WheelLoop | None = None, *,
                    noise: NoiseSpec, wheel_speed_limit: float | None = None) -> PointingBudget:
    """The steady-state pointing budget of the continuous closed loop under ``noise`` (module docstring).

    Parameters
    ----------
    model : BoomModel
    gimbal, wheel : GimbalLoop, WheelLoop
    noise : NoiseSpec
    wheel_speed_limit : float, optional
        The wheel's speed limit (rad/s), for its momentum capacity.

    Returns
    -------
    PointingBudget
    """
    check_model(model)
    gimbal, wheel = check_loops(gimbal, wheel)
    if not isinstance(noise, NoiseSpec):
        raise ParameterError(f"noise must be a reactionboom.pointing.NoiseSpec, got {type(noise).__name__}")
    sys = closed_loop(model, gimbal, wheel, inputs=list(SOURCES.values()), outputs=list(OUTPUTS), name="budget")
    _check_stable(np.linalg.eigvals(sys.A), 0.0)
    from .locus import closed_loop_poles

    ref = closed_loop_poles(model, gimbal, wheel)
    n = sys.nstates
    variance = {o: {} for o in OUTPUTS}
    modes = {o: {} for o in OUTPUTS}
    for k, source in enumerate(SOURCES):
        spec = getattr(noise, source)
        if spec is None:
            continue
        A, B, C, D, W = _shaped(sys, spec, k)
        _, Y = continuous_covariance(control.ss(A, B, C, D), W)
        for i, o in enumerate(OUTPUTS):
            variance[o][source] = float(Y[i, i])
            if math.isfinite(Y[i, i]):
                for m, v in _modes(A, B, C[i], W, ref, spec.corner).items():
                    modes[o][m] = modes[o].get(m, 0.0) + v
    # deterministic parts: the constant torque (static gain) and the orbital components (frequency response)
    iT = 2
    w0 = model.config.orbit.rate
    dc = (sys.D - sys.C @ np.linalg.solve(sys.A, sys.B))[:, iT]
    for name, omega in (("orbital", w0), ("twice_orbital", 2 * w0)):
        amp = getattr(noise, name)
        if amp and omega > 0:
            g = sys.C @ np.linalg.solve(1j * omega * np.eye(n) - sys.A, sys.B[:, iT]) + sys.D[:, iT]
            for i, o in enumerate(OUTPUTS):
                variance[o][name] = float(abs(g[i]) ** 2 * amp**2 / 2)
        elif amp:  # no orbit: the component is constant
            for i, o in enumerate(OUTPUTS):
                variance[o][name] = float((dc[i] * amp) ** 2 / 2)
    outputs = {}
    for i, o in enumerate(OUTPUTS):
        mean = float(dc[i] * noise.constant)
        var = sum(variance[o].values())
        contributions = dict(variance[o])
        if noise.constant:
            contributions["constant"] = mean**2
        rms = math.sqrt(var) if math.isfinite(var) else math.inf
        outputs[o] = OutputBudget(o, SIGNAL_UNITS[o], mean, rms, math.sqrt(mean**2 + var), contributions,
                                  {m: v for m, v in modes[o].items()})
    I_w = model.config.wheel.inertia
    iw = OUTPUTS.index("omega_w")
    sinus = sum(math.sqrt(2 * variance["omega_w"].get(s, 0.0)) for s in ("orbital", "twice_orbital"))
    return PointingBudget(
        noise=noise, outputs=outputs,
        orbit_momentum=abs(noise.constant) * 2 * math.pi / w0 if w0 > 0 else math.inf,
        wheel_momentum=I_w * (abs(dc[iw] * noise.constant) + sinus), wheel_swing=2 * I_w * sinus,
        capacity=None if wheel_speed_limit is None else I_w * wheel_speed_limit)


__all__ = ["OUTPUTS", "SOURCES", "SOURCE_NAMES", "SOURCE_UNITS", "NoiseSpec", "OutputBudget", "PointingBudget",
           "Random", "continuous_covariance", "discrete_covariance", "pointing_budget", "sampled_noise"]
