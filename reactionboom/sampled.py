"""Sampled controllers: the gimbal and wheel controllers discretised, and the sampled-data closed loop.

What is sampled (see docs/flight.md)
------------------------------------
The flight computer reads the sensors every ``T`` seconds, computes the torques and holds them
(zero-order hold) until the next update.  Three parts:

* **The controller** (:func:`discretize`): the roll-off filters of the rate path (gimbal loop) and of the
  angle path (wheel loop), section by section (the low-pass and each notch, each of order 1 or 2:
  the second-order sections of the export), and the static gains, which are unchanged.  Methods:

  - ``"zoh"``: each section's input held over the sample (the step-invariant equivalent,
    ``A_d = e^{A T}``, ``B_d = int_0^T e^{A s} ds B``);
  - ``"tustin"``: the bilinear map ``s = c (z - 1) / (z + 1)`` with ``c = w_p / tan(w_p T / 2)``, which
    keeps the response exactly at the pre-warping frequency ``w_p`` (default: the first flexible
    resonance, :meth:`BoomModel.resonances`); ``c = 2 / T`` without pre-warping (``prewarp=0``);
  - ``"matched"``: matched pole-zero, poles ``z = e^{p T}``, finite zeros ``z = e^{q T}``, every zero at
    infinity to ``z = -1`` (Franklin, Powell and Workman, *Digital Control of Dynamic Systems*, 6.3.2),
    the gain matched at ``z = 1`` (``s = 0``; every section here has DC gain 1).

* **The plant** (:func:`sampled_plant`): discretised exactly for a piecewise-constant input, by one
  matrix exponential of the augmented matrix ``[[A, B], [0, 0]]`` per sub-interval.  The exogenous inputs
  ``theta_c``, ``F_J``, ``T_D`` are held over the sample as well.

* **Two delays**, both on the plant's side (they are not part of the software):

  - the **computation delay** ``c T`` (``c >= 0`` samples, fractional allowed): the torques computed
    from the samples at ``t_k`` reach the actuators at ``t_k + c T``.  With ``c = m + f`` (``m`` whole,
    ``0 <= f < 1``) the torque applied over ``[t_k, t_k + f T)`` is ``u_{k-m-1}``, then ``u_{k-m}``: the
    modified-z (augmented ZOH) model, exact; ``m`` shift states per torque plus, when ``f > 0``, one
    state per torque holding the previous value.
  - the **rate pick-off delay** ``tau`` of the gimbal loop (a Pade approximation in the continuous
    design).  ``delay="exact"`` (default): the sample the controller reads at ``t_k`` is
    ``eps_dot(t_k - tau)`` exactly: with ``tau = (m + f) T``, ``eps_dot`` at the instant
    ``(1 - f) T`` into the sample interval (a state of the exact inter-sample solution), then ``m``
    further shift states.  ``delay="pade"``: the continuous design's Pade model of the pick-off is put in
    series with the plant and discretised with it (ZOH, exact for the model); this loop converges to the
    continuous design's closed loop as ``T -> 0``, which the exact one does only up to the Pade error.

The sampled closed loop is a named discrete-time ``control.StateSpace`` (``dt = T``) with the continuous
loop's signal names (:data:`reactionboom.loops.CLOSED_LOOP_INPUTS`, ``CLOSED_LOOP_OUTPUTS``).  Its poles are
mapped to the s-plane by ``s = ln(z) / T`` on the branch nearest the continuous pole each is matched to
(so a mode above the Nyquist frequency keeps its true frequency; :attr:`SampledPole.alias_hz` is where it
folds); the margins come from the discrete loop transfer at ``z = e^{j w T}``, ``0 < w < pi / T``
(:mod:`reactionboom.sampled_margins`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg
import scipy.signal

from .errors import ParameterError, check_finite
from .loops import (
    CLOSED_LOOP_INPUTS,
    CLOSED_LOOP_OUTPUTS,
    GimbalLoop,
    WheelLoop,
    check_loops,
    check_model,
    connect,
    pade_delay,
)
from .model import INPUTS, OUTPUTS
from .statespace import BoomModel

#: Discretisation methods of the controller.
METHODS = ("zoh", "tustin", "matched")
#: Treatments of the rate pick-off delay in the sampled loop.
DELAY_TREATMENTS = ("exact", "pade")
#: Outputs of the controller (its inputs: :attr:`DiscreteController.inputs`).
CONTROLLER_OUTPUTS = ("T_B", "T_W")
#: Delays within this fraction of a sample count as whole samples (round-off of ``tau / T``).
_WHOLE = 1e-9
#: Discrete poles within this of z = 0 are at z = 0 (64 eps: round-off of a zero eigenvalue of a closed
#: loop whose state matrix has entries of order one); their s = ln z / T would be noise.
_ZERO_Z = 64 * np.finfo(float).eps
#: Most samples a delay (computation or pick-off) may span: each is a state of the sampled plant.
MAX_DELAY_SAMPLES = 1000
#: Accepted sample periods (s): 1 ns to 1e6 s (about 12 days); beyond them ``e^{A T}`` under- or overflows
#: for this plant's frequencies (1e-5 to 1e2 rad/s).
PERIOD_RANGE = (1e-9, 1e6)


# --- sections ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Section:
    """One filter section (order 1 or 2) of a controller path, continuous and discrete.

    Attributes
    ----------
    name : str
        ``"rate_lowpass"``, ``"rate_notch1"``, ``"angle_lowpass"``, ...
    path : str
        ``"rate"`` (gimbal loop, on the pick-off signal) or ``"angle"`` (wheel loop, on ``theta + eps``).
    continuous : tuple of ndarray
        ``(A, B, C, D)`` of the continuous section (``A`` in 1/s).
    discrete : tuple of ndarray
        ``(A_d, B_d, C_d, D_d)`` of the discrete section.
    b, a : ndarray
        Discrete transfer-function coefficients in powers of ``z^-1`` (length 3, ``a[0] = 1``; zeros padded
        for a first-order section): ``H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)``.
    num, den : ndarray
        Continuous transfer-function coefficients in descending powers of ``s``.
    delta : ndarray
        ``A_d - I`` computed without cancellation (its eigenvalues are ``z - 1``; for the poles near
        ``z = 1`` at fast rates).
    """

    name: str
    path: str
    continuous: tuple
    discrete: tuple
    b: np.ndarray
    a: np.ndarray
    num: np.ndarray
    den: np.ndarray
    delta: np.ndarray

    @property
    def order(self) -> int:
        return self.continuous[0].shape[0]


def _tf(abcd) -> tuple[np.ndarray, np.ndarray]:
    num, den = scipy.signal.ss2tf(*abcd)
    return np.asarray(num[0], float), np.asarray(den, float)


def _flow(A: np.ndarray, B: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """``(e^{A t} - I, int_0^t e^{A s} ds B)`` by one exponential of the augmented matrix
    ``[[A, B, I], [0, 0, 0]] t`` (``e^{A t} - I = A int_0^t e^{A s} ds``, no cancellation)."""
    n, m = B.shape
    if t == 0.0:
        return np.zeros((n, n)), np.zeros((n, m))
    M = np.zeros((2 * n + m, 2 * n + m))
    M[:n, :n], M[:n, n:n + m], M[:n, n + m:] = A * t, B * t, np.eye(n) * t
    E = scipy.linalg.expm(M)
    return A @ E[:n, n + m:], E[:n, n:n + m]


def _zoh(abcd, T: float):
    A, B, C, D = abcd
    E, G = _flow(A, B, T)
    return (np.eye(A.shape[0]) + E, G, C.copy(), D.copy()), E


def _tustin(abcd, T: float, prewarp: float):
    """``s = c (z - 1) / (z + 1)``: scipy's bilinear map with the period ``2 / c``; ``A_d - I =
    (I - A/c)^-1 2 A / c``."""
    A = abcd[0]
    c = 2.0 / T if prewarp == 0.0 else prewarp / math.tan(0.5 * prewarp * T)
    _, Bd, Cd, Dd, _ = scipy.signal.cont2discrete(abcd, 2.0 / c, method="bilinear")
    n = A.shape[0]
    E = np.linalg.solve(np.eye(n) - A / c, 2.0 * A / c)
    return (np.eye(n) + E, Bd, Cd, Dd), E


def _zeros(abcd) -> np.ndarray:
    """Finite zeros of a SISO section of order <= 2 from its matrices (``eig(A - B C / D)`` when ``D != 0``;
    ``-C adj-part B / (C B)`` for relative degree 1), not from polynomial roots, whose round-off leading
    coefficients would invent zeros at infinity's doorstep."""
    A, B, C, D = abcd
    d, cb = float(D[0, 0]), float((C @ B)[0, 0])
    if d != 0.0:
        return np.linalg.eigvals(A - B @ C / d)
    if A.shape[0] == 2 and abs(cb) > 1e-12 * np.linalg.norm(C) * np.linalg.norm(B):
        K = np.array([[-A[1, 1], A[0, 1]], [A[1, 0], -A[0, 0]]])
        return np.array([-float((C @ K @ B)[0, 0]) / cb])
    return np.zeros(0)


def _matched(abcd, T: float):
    """Matched pole-zero, realised on ``A_d = e^{A T}`` and ``B_d`` of the ZOH (whose poles are the matched
    ones), with ``C_d, D_d`` solved to put the zeros at ``e^{q T}`` and ``-1``; polynomials in ``w = z - 1``
    (``expm1``), so nothing cancels near ``z = 1``."""
    A, B = abcd[0], abcd[1]
    n = A.shape[0]
    E, G = _flow(A, B, T)
    zeros = _zeros(abcd)
    wz = np.concatenate([np.expm1(zeros * T), -2.0 * np.ones(n - len(zeros))])
    wp = np.linalg.eigvals(E)
    num, den = _tf(abcd)
    dc = num[-1] / den[-1]
    gain = dc * np.real(np.prod(-wp)) / np.real(np.prod(-wz))
    target = gain * np.real(np.poly(wz))  # N(w), descending, length n + 1
    Dd = np.array([[target[0]]])
    if n == 1:
        Cd = np.array([[(target[1] + target[0] * E[0, 0]) / G[0, 0]]])
    else:
        K = np.array([[-E[1, 1], E[0, 1]], [E[1, 0], -E[0, 0]]])
        rhs = np.array([target[1] + target[0] * np.trace(E), target[2] - target[0] * np.linalg.det(E)])
        Cd = np.linalg.solve(np.column_stack([G[:, 0], (K @ G)[:, 0]]).T, rhs)[None, :]
    return (np.eye(n) + E, G, Cd, Dd), E


def _coefficients(discrete, delta) -> tuple[np.ndarray, np.ndarray]:
    """``(b, a)`` in powers of ``z^-1``, length 3 (a first-order section padded), from the polynomials in
    ``w = z - 1`` of the delta realisation ``E = A_d - I`` (``det(w I - E)`` and ``C adj(w I - E) B + D det``):
    no cancellation, where forming ``det(z I - A_d)`` near ``z = 1`` would lose digits to round-off."""
    _, B, C, D = (np.asarray(x, float) for x in discrete)
    E = np.asarray(delta, float)
    d = float(D[0, 0])
    if E.shape[0] == 1:
        e = float(E[0, 0])
        n1, n0 = d, float((C @ B)[0, 0]) - d * e
        return np.array([n1, n0 - n1, 0.0]), np.array([1.0, -e - 1.0, 0.0])
    K = np.array([[-E[1, 1], E[0, 1]], [E[1, 0], -E[0, 0]]])  # adj(w I - E) = w I + K
    tr, det = float(np.trace(E)), float(E[0, 0] * E[1, 1] - E[0, 1] * E[1, 0])
    n2, n1, n0 = d, float((C @ B)[0, 0]) - d * tr, float((C @ K @ B)[0, 0]) + d * det
    d1, d0 = -tr, det
    return np.array([n2, n1 - 2.0 * n2, n2 - n1 + n0]), np.array([1.0, d1 - 2.0, 1.0 - d1 + d0])


def _section(name: str, path: str, abcd, T: float, method: str, prewarp: float) -> Section:
    abcd = tuple(np.asarray(x, float) for x in abcd)
    if method == "zoh":
        discrete, delta = _zoh(abcd, T)
    elif method == "tustin":
        discrete, delta = _tustin(abcd, T, prewarp)
    else:
        discrete, delta = _matched(abcd, T)
    discrete = tuple(np.atleast_2d(np.asarray(x, float)) for x in discrete)
    b, a = _coefficients(discrete, delta)
    num, den = _tf(abcd)
    return Section(name, path, abcd, discrete, b, a, num, den, np.asarray(delta, float))


# --- the discrete controller ------------------------------------------------------------------------------
@dataclass(frozen=True)
class DiscreteController:
    """The gimbal and wheel controllers discretised at period :attr:`period` (see the module docstring).

    ``T_B = K_B (theta - theta_c) - D_B F_B(z) r``, ``T_W = K_W (F_W(z) (theta + eps) - D_W omega_w)``
    with ``r`` the rate sample (``eps_dot_delayed`` when the pick-off has a delay, else ``eps_dot``),
    ``F_B``, ``F_W`` the products of :attr:`sections` of each path.

    Attributes
    ----------
    gimbal, wheel : GimbalLoop, WheelLoop
        The continuous design.
    period : float
        Sample period ``T`` (s).
    method : str
        ``"zoh"``, ``"tustin"`` or ``"matched"``.
    prewarp : float
        Tustin pre-warping frequency (rad/s; 0: none; NaN for the other methods).
    computation_delay : float
        Samples between reading the sensors and applying the torques (>= 0).
    sections : tuple of Section
        The rate path's sections, then the angle path's.
    """

    gimbal: GimbalLoop
    wheel: WheelLoop
    period: float
    method: str
    prewarp: float
    computation_delay: float
    sections: tuple

    @property
    def rate_hz(self) -> float:
        return 1.0 / self.period

    @property
    def rate_input(self) -> str:
        """The name of the rate sample the controller reads."""
        return "eps_dot_delayed" if self.gimbal.delay > 0.0 else "eps_dot"

    @property
    def inputs(self) -> tuple[str, ...]:
        return ("theta_c", "theta", "eps", self.rate_input, "omega_w")

    def path(self, name: str) -> tuple[Section, ...]:
        return tuple(s for s in self.sections if s.path == name)

    def _build(self, dt, which: str, outputs=CONTROLLER_OUTPUTS, name: str = "controller") -> control.StateSpace:
        g, w = self.gimbal, self.wheel
        blocks, rate, angle = [], self.rate_input, "root_angle"
        blocks.append(_static([[1.0, 1.0]], ["theta", "eps"], "root_angle", "root_angle_sensor", dt))
        for path, signal in (("rate", rate), ("angle", angle)):
            for k, s in enumerate(self.path(path)):
                out = f"{path}_section{k + 1}"
                A, B, C, D = s.continuous if which == "continuous" else s.discrete
                if which == "delta":
                    A = s.delta
                blocks.append(control.ss(A, B, C, D, dt, inputs=[signal], outputs=[out],
                                         states=[f"{s.name}_{j + 1}" for j in range(A.shape[0])], name=s.name))
                signal = out
            if path == "rate":
                rate = signal
            else:
                angle = signal
        blocks.append(_static([[g.K_B, -g.K_B, -g.D_B]], ["theta", "theta_c", rate], outputs[0], "gimbal_gains", dt))
        blocks.append(_static([[w.K_W, -w.K_W * w.D_W]], [angle, "omega_w"], outputs[1], "wheel_gains", dt))
        return connect(blocks, self.inputs, outputs, name)

    def state_space(self, *, outputs=CONTROLLER_OUTPUTS, delta: bool = False) -> control.StateSpace:
        """The discrete controller, named (inputs :attr:`inputs`, outputs ``T_B, T_W``; ``dt = T``);
        ``delta=True``: ``A_d - I`` in place of ``A_d`` (:attr:`Section.delta`)."""
        return self._build(self.period, "delta" if delta else "discrete", outputs)

    def continuous(self) -> control.StateSpace:
        """The continuous controller it was made from (same signals; the pick-off delay is the plant's)."""
        return self._build(0, "continuous", name="controller_continuous")

    def simulate(self, u: np.ndarray) -> np.ndarray:
        """Outputs ``(2, N)`` of the discrete controller from rest for the input samples ``u`` ``(5, N)``
        (python-control's :func:`control.forced_response`)."""
        sys = self.state_space()
        u = np.asarray(u, float)
        t = np.arange(u.shape[1]) * self.period
        return np.asarray(control.forced_response(sys, T=t, U=u).outputs)


def _static(D, inputs, output: str, name: str, dt) -> control.StateSpace:
    return control.ss(np.zeros((0, 0)), np.zeros((0, len(inputs))), np.zeros((1, 0)), np.atleast_2d(D), dt,
                      inputs=list(inputs), outputs=[output], name=name)


def check_period(period) -> float:
    T = check_finite("sample period", period, positive=True)
    if not PERIOD_RANGE[0] <= T <= PERIOD_RANGE[1]:
        raise ParameterError(f"sample period {T:.6g} s is outside {PERIOD_RANGE[0]:g} to {PERIOD_RANGE[1]:g} s "
                             f"(a rate of {1 / PERIOD_RANGE[1]:g} to {1 / PERIOD_RANGE[0]:g} Hz)")
    return T


def check_method(method) -> str:
    if method not in METHODS:
        raise ParameterError(f"unknown discretisation method {method!r}; accepted: {', '.join(METHODS)}")
    return method


def check_computation_delay(value) -> float:
    return check_finite("computation delay (samples)", value, nonnegative=True)


def default_prewarp(model: BoomModel) -> float:
    """The default Tustin pre-warping frequency (rad/s): the first flexible resonance of ``model``."""
    flexible = model.resonances().flexible
    return float(flexible[0]) if len(flexible) else 0.0


def discretize(gimbal: GimbalLoop, wheel: WheelLoop, period: float, *, method: str = "tustin",
               prewarp: float | None = None, model: BoomModel | None = None,
               computation_delay: float = 0.0) -> DiscreteController:
    """The controllers of ``gimbal`` and ``wheel`` discretised at ``period``.

    Parameters
    ----------
    gimbal, wheel : GimbalLoop, WheelLoop
        The continuous design (their roll-off filters are discretised section by section).
    period : float
        Sample period ``T`` (s), > 0.
    method : str
        ``"zoh"``, ``"tustin"`` (default) or ``"matched"`` (module docstring).
    prewarp : float, optional
        Tustin pre-warping frequency (rad/s); 0 for none; default the first flexible resonance of
        ``model`` (required then).  Must lie below the Nyquist frequency ``pi / T``.
    model : BoomModel, optional
        The plant, for the default pre-warping frequency.
    computation_delay : float
        Samples (>= 0, fractional allowed) from the sensor reading to the torque (the sampled plant's).

    Returns
    -------
    DiscreteController
    """
    gimbal, wheel = check_loops(gimbal, wheel)
    T = check_period(period)
    check_method(method)
    computation_delay = check_computation_delay(computation_delay)
    if method == "tustin":
        if prewarp is None:
            if model is None:
                raise ParameterError("Tustin needs a pre-warping frequency: give prewarp= (rad/s, 0: none) or model=")
            prewarp = default_prewarp(check_model(model))
        prewarp = check_finite("prewarp frequency", prewarp, nonnegative=True)
        if prewarp * T >= math.pi:
            raise ParameterError(f"the pre-warping frequency {prewarp / (2 * math.pi):.6g} Hz is not below the "
                                 f"Nyquist frequency {0.5 / T:.6g} Hz (give another, 0 for none, or another method)")
    else:
        prewarp = math.nan
    sections = []
    for path, roll_off in (("rate", gimbal.roll_off), ("angle", wheel.roll_off)):
        if roll_off is None:
            continue
        for name, abcd in roll_off.blocks():
            sections.append(_section(f"{path}_{name}", path, abcd, T, method, prewarp))
    return DiscreteController(gimbal, wheel, T, method, float(prewarp), computation_delay, tuple(sections))


# --- the sampled plant ------------------------------------------------------------------------------------
def _split(x: float) -> tuple[int, float]:
    """``x = m + f`` with ``m`` whole and ``0 <= f < 1`` (``f`` within :data:`_WHOLE` of 0 or 1 rounds)."""
    m = math.floor(x + _WHOLE)
    f = x - m
    return m, (0.0 if abs(f) < _WHOLE else f)


class _Affine:
    """Linear maps of ``(state, input)`` of the sampled plant being assembled: ``M_z z + M_u u``."""

    def __init__(self, Mz, Mu):
        self.Mz, self.Mu = Mz, Mu

    def left(self, M) -> _Affine:
        return _Affine(M @ self.Mz, M @ self.Mu)

    def __add__(self, other) -> _Affine:
        return _Affine(self.Mz + other.Mz, self.Mu + other.Mu)


def sampled_plant(model: BoomModel, gimbal: GimbalLoop, period: float, *, computation_delay: float = 0.0,
                  delay: str = "exact", delta: bool = False) -> control.StateSpace:
    """The plant sampled with a zero-order hold at ``period``, with the computation delay and the rate
    pick-off's delay (module docstring), as a named discrete-time system.

    Inputs ``T_B, T_W, F_J, T_D`` (the torques as computed at ``t_k``); outputs the plant's
    (:data:`reactionboom.model.OUTPUTS`) and, when the pick-off has a delay, ``eps_dot_delayed``.
    States: the plant's, then ``hold_T_B, hold_T_W`` (previous torques, ``f > 0``), ``shift_T_B_j``,
    ``shift_T_W_j`` (whole samples of computation delay), then the pick-off's (``pickoff_j``, exact; the
    Pade states ``rate_delay_j``, ``"pade"``).  ``delta=True``: the same system with ``A_d - I`` in
    place of ``A_d``, computed without cancellation (for the eigenvalues near ``z = 1``; not a system to
    simulate).
    """
    check_model(model)
    if delay not in DELAY_TREATMENTS:
        raise ParameterError(f"unknown delay treatment {delay!r}; accepted: {', '.join(DELAY_TREATMENTS)}")
    T = check_period(period)
    computation_delay = check_computation_delay(computation_delay)
    for what, samples in (("computation delay", computation_delay),
                          ("rate pick-off delay", gimbal.delay / T if delay == "exact" else 0.0)):
        if samples > MAX_DELAY_SAMPLES:
            raise ParameterError(f"the {what} spans {samples:.6g} samples of {T:.6g} s, more than {MAX_DELAY_SAMPLES} "
                                 "(each is a state of the sampled plant): choose a slower rate"
                                 + (" or --pickoff-delay pade" if what.startswith("rate") else ""))
    plant = model.linearize()
    A, B, C, D = (np.asarray(x, float) for x in (plant.A, plant.B, plant.C, plant.D))
    if np.any(D):
        raise ParameterError("the sampled plant needs a strictly proper plant (D = 0)")
    state_names = list(plant.state_labels)
    tau = gimbal.delay
    r = OUTPUTS.index("eps_dot")
    if tau > 0.0 and delay == "pade":  # the Pade pick-off in series with the plant: part of the continuous plant
        Ap, Bp, Cp, Dp = pade_delay(tau, gimbal.pade_order)
        n, k = A.shape[0], Ap.shape[0]
        A = np.block([[A, np.zeros((n, k))], [Bp @ C[[r]], Ap]])
        B = np.vstack([B, Bp @ D[[r]]])
        C = np.vstack([np.hstack([C, np.zeros((C.shape[0], k))]), np.hstack([Dp @ C[[r]], Cp])])
        D = np.vstack([D, Dp @ D[[r]]])
        state_names += [f"rate_delay_{j + 1}" for j in range(k)]
    n = A.shape[0]
    iu = [INPUTS.index("T_B"), INPUTS.index("T_W")]
    idist = [INPUTS.index("F_J"), INPUTS.index("T_D")]
    Bu, Bd = B[:, iu], B[:, idist]
    m_c, f_c = _split(computation_delay)
    # state layout: x (n), hold (2 if f_c), shift (2 m_c), pick-off chain
    n_hold, n_shift = (2 if f_c else 0), 2 * m_c
    exact_pickoff = tau > 0.0 and delay == "exact"
    m_p, f_p = _split(tau / T) if exact_pickoff else (0, 0.0)
    n_pick = (m_p + 1 if f_p else m_p) if exact_pickoff else 0
    N = n + n_hold + n_shift + n_pick
    nin = len(INPUTS)

    def zero(rows):
        return _Affine(np.zeros((rows, N)), np.zeros((rows, nin)))

    x = zero(n)
    x.Mz[:, :n] = np.eye(n)
    d = zero(2)
    d.Mu[:, idist] = np.eye(2)
    u_now = zero(2)  # the torque computed at t_k
    u_now.Mu[:, iu] = np.eye(2)
    # u' = the torque whose application starts within this interval (m_c samples old)
    u_new = u_now if m_c == 0 else zero(2)
    if m_c:
        u_new.Mz[:, n + n_hold + n_shift - 2:n + n_hold + n_shift] = np.eye(2)
    hold = zero(2)
    if f_c:
        hold.Mz[:, n:n + 2] = np.eye(2)

    def state_at(s: float) -> tuple[_Affine, np.ndarray]:
        """``x(t_k + s)``, ``0 <= s <= T``, as a map of ``(z_k, u_k)``, and its ``x_k`` coefficient minus ``I``."""
        _, Gd = _flow(A, Bd, s)
        if not f_c:
            E, Gu = _flow(A, Bu, s)
            return x.left(np.eye(n) + E) + u_new.left(Gu) + d.left(Gd), E
        s1 = min(s, f_c * T)
        E1, G1 = _flow(A, Bu, s1)
        E2, G2 = _flow(A, Bu, s - s1)
        E = E2 @ E1 + E1 + E2
        return x.left(np.eye(n) + E) + hold.left(G1 + E2 @ G1) + u_new.left(G2) + d.left(Gd), E

    Ad, Bd_ = np.zeros((N, N)), np.zeros((N, nin))

    def put(rows: slice, aff: _Affine):
        Ad[rows], Bd_[rows] = aff.Mz, aff.Mu

    step, E_x = state_at(T)
    put(slice(0, n), step)
    if f_c:
        put(slice(n, n + 2), u_new)
    for j in range(m_c):  # shift_1 <- u_now, shift_{j+1} <- shift_j
        src = u_now if j == 0 else _Affine(np.eye(N)[n + n_hold + 2 * (j - 1):n + n_hold + 2 * j], np.zeros((2, nin)))
        put(slice(n + n_hold + 2 * j, n + n_hold + 2 * j + 2), src)
    names = state_names + (["hold_T_B", "hold_T_W"] if f_c else [])
    names += [f"shift_{s}_{j + 1}" for j in range(m_c) for s in ("T_B", "T_W")]
    p0 = n + n_hold + n_shift
    Cd = np.hstack([C, np.zeros((C.shape[0], N - n))])
    Dd = np.zeros((C.shape[0], nin))
    outputs = list(OUTPUTS)
    if exact_pickoff:
        first = state_at((1.0 - f_p) * T)[0].left(C[[r]]) if f_p else x.left(C[[r]])
        put(slice(p0, p0 + 1), first)
        for j in range(1, n_pick):
            Ad[p0 + j, p0 + j - 1] = 1.0
        names += [f"pickoff_{j + 1}" for j in range(n_pick)]
        row = np.zeros((1, N))
        row[0, p0 + n_pick - 1] = 1.0  # tau > 0: at least one state
        Cd = np.vstack([Cd, row])
        Dd = np.vstack([Dd, np.zeros((1, nin))])
        outputs.append("eps_dot_delayed")
    elif tau > 0.0:  # Pade: the last output row is the delayed rate
        outputs.append("eps_dot_delayed")
    if delta:  # A_d - I: exact outside the plant block (entries 0 and 1), E_x there
        Ad = Ad - np.eye(N)
        Ad[:n, :n] = E_x
    return control.ss(Ad, Bd_, Cd, Dd, T, inputs=list(INPUTS), outputs=outputs, states=names, name="sampled_plant")


def n_delay_states(plant: control.StateSpace) -> int:
    """States of a :func:`sampled_plant` that stand for delays (holds, shifts, exact pick-off)."""
    return sum(1 for s in plant.state_labels if s.startswith(("hold_", "shift_", "pickoff_")))


# --- the sampled closed loop -----------------------------------------------------------------------------
def sampled_closed_loop(model: BoomModel, controller: DiscreteController, *, delay: str = "exact",
                        inputs=CLOSED_LOOP_INPUTS, outputs=CLOSED_LOOP_OUTPUTS,
                        name: str = "sampled_closed_loop", delta: bool = False) -> control.StateSpace:
    """The sampled-data closed loop: :func:`sampled_plant` and the discrete controller joined on signal
    names (:func:`reactionboom.loops.connect`); a discrete-time system with the continuous loop's signals.

    Returns
    -------
    control.StateSpace
        ``dt = T``; states: the sampled plant's, then the controller's sections.  ``delta=True``: ``A - I``
        in place of ``A`` (the interconnection is affine in the blocks' state matrices, so joining the
        blocks' ``A_d - I`` gives the loop's ``A - I`` without cancellation; its eigenvalues are ``z - 1``).
    """
    plant = sampled_plant(model, controller.gimbal, controller.period,
                          computation_delay=controller.computation_delay, delay=delay, delta=delta)
    return connect([plant, controller.state_space(delta=delta)], inputs, outputs, name)


def sampled_loop_transfer(model: BoomModel, controller: DiscreteController, loop: str = "gimbal", *,
                          delay: str = "exact", delta: bool = False) -> control.StateSpace:
    """The discrete loop transfer broken at the plant input of one loop (the torque computed at ``t_k``),
    the other loop closed: ``L = -(torque returned) / (torque injected)``, output ``L_gimbal`` or
    ``L_wheel`` (the continuous :func:`reactionboom.loops.loop_transfer`'s convention, ``1 + L``);
    ``delta=True``: ``A - I`` in place of ``A`` (as :func:`sampled_closed_loop`)."""
    if loop not in ("gimbal", "wheel"):
        raise ParameterError(f"loop must be 'gimbal' or 'wheel', got {loop!r}")
    plant = sampled_plant(model, controller.gimbal, controller.period,
                          computation_delay=controller.computation_delay, delay=delay, delta=delta)
    port = "T_B" if loop == "gimbal" else "T_W"
    names = ("returned", "T_W") if loop == "gimbal" else ("T_B", "returned")
    ctrl = controller.state_space(outputs=names, delta=delta)
    flip = _static([[-1.0]], ["returned"], f"L_{loop}", "sign", controller.period)
    return connect([plant, ctrl, flip], [port], [f"L_{loop}"], f"sampled_loop_{loop}")


@dataclass(frozen=True)
class SampledPole:
    """A pole of the sampled loop: ``z`` and its s-plane equivalent.

    Attributes
    ----------
    z : complex
        The discrete pole.
    value : complex
        ``s = (ln z + 2 pi j n) / T`` (1/s), the branch ``n`` nearest the continuous pole it is matched to.
    label, group : str
        The continuous pole's label and group (``"delay k"``, group ``"delay"``, for the delay states).
    period : float
        ``T`` (s).
    """

    z: complex
    value: complex
    label: str
    group: str
    period: float

    @property
    def natural_frequency(self) -> float:
        return abs(self.value)

    @property
    def damping_ratio(self) -> float:
        w = abs(self.value)
        return -self.value.real / w if w > 0 else math.nan

    @property
    def alias_hz(self) -> float:
        """Where the pole appears in the sampled signal: ``|arg z| / (2 pi T)`` (Hz, 0 to Nyquist)."""
        return abs(np.angle(self.z)) / (2.0 * math.pi * self.period)

    @property
    def aliased(self) -> bool:
        """Whether the pole's damped frequency lies above the Nyquist frequency (it folds)."""
        return abs(self.value.imag) * self.period > math.pi


def map_poles(w: np.ndarray, period: float, reference, n_delay: int = 0) -> list[SampledPole]:
    """Discrete poles, given as ``w = z - 1`` (the eigenvalues of the ``delta`` closed loop), mapped to
    the s-plane (``s = log1p(w) / T`` on the branch nearest the matched reference) and labelled by the
    reference (continuous) poles ``[(Pole, group), ...]``.

    Matching is done in the z-plane (the reference mapped by ``z = e^{p T}``, so folded modes meet their
    images), one-to-one with least total relative distance ``|z - z_ref| / max(|z - 1|, |z_ref - 1|)``
    (:func:`scipy.optimize.linear_sum_assignment`).  The ``n_delay`` poles of least ``|z|`` (the delay
    states) are labelled ``"delay k"`` first; poles left without a reference are ``"controller k"``.
    """
    from scipy.optimize import linear_sum_assignment

    T = period
    w = np.asarray(w, complex)
    z = 1.0 + w
    order = np.argsort(np.abs(z), kind="stable")
    delay_idx, rest = list(order[:n_delay]), list(order[n_delay:])
    ref = list(reference)
    ref_s = np.array([p.value for p, _ in ref], complex)
    ref_w = np.expm1(ref_s * T)
    wr = w[rest]
    scale = np.maximum(np.abs(ref_w)[:, None], np.abs(wr)[None, :])
    cost = np.abs(ref_w[:, None] - wr[None, :]) / np.maximum(scale, 1e-300)
    rows, cols = linear_sum_assignment(cost) if len(ref) and len(rest) else ([], [])

    def s_of(i):
        if abs(z[i]) <= _ZERO_Z:  # a structural pole at z = 0 (a delay state nothing feeds back): s = -inf
            return complex(-math.inf, 0.0)
        return complex(np.log1p(w[i]) / T)

    out = [SampledPole(complex(z[i]) if abs(z[i]) > _ZERO_Z else 0j, s_of(i), f"delay {k + 1}", "delay", T)
           for k, i in enumerate(delay_idx)]
    matched = set()
    for r, c in zip(rows, cols, strict=True):
        i = rest[int(c)]
        s = s_of(i)
        branch = round((ref_s[r].imag - s.imag) * T / (2.0 * math.pi))
        pole, group = ref[int(r)]
        out.append(SampledPole(complex(z[i]), s + 2j * math.pi * branch / T, pole.label, group, T))
        matched.add(int(c))
    extra = sorted((rest[c] for c in range(len(rest)) if c not in matched), key=lambda i: abs(z[i]))
    out += [SampledPole(complex(z[i]), s_of(i), f"controller {k + 1}", "", T) for k, i in enumerate(extra)]
    return sorted(out, key=lambda p: (p.natural_frequency, p.value.imag))
