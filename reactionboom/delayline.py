"""The linear closed loop with the rate pick-off's delay exact: a delay line instead of a Pade approximation.

:func:`simulate` steps the delay-free loop exactly on a step ``h = delay / m``.  Over a step the delayed
rate is ``eps_dot(t - delay) = c y(t)`` with ``y(t) = z(t - delay)`` the loop's own state one delay back,
which is stored (``z_{k-m}``).  So the step propagates the pair ``(z, y)`` exactly
(:func:`delayed_state_holds`): ``z_{k+1} = Phi z_k + Q z_{k-m} + ...``, the delayed state's free motion
(every flexible mode it carries, at any ``h``) exact, and only the inputs *of* ``y`` held: the
excitations one delay back (piecewise constant: exact) and the rate two delays back, which reaches
``y`` only through the rate filter (first-order hold, error ``O(h^2)`` there).  Holding the delayed
rate itself between samples instead, as a first-order (or any polynomial) hold, is accurate only to
``O(h^2)`` of the whole response: the rate's kink at a torque step (``eps_ddot`` jumps) enters the
filter's integral through the hold's end-point term (the trapezoidal rule's ``h^2/12`` jump in
``eps_ddot``), and it is that one-off error the slow modes carry (2.2e-5 of the response at ``m = 8``
on the default model, 2.5e-9 with the delayed state at ``m = 1``; docs/performance.md).
:mod:`reactionboom.response` steps the nonlinear loop with the same holds and re-exports :func:`simulate`.
"""

from __future__ import annotations

import control
import numpy as np
import scipy.linalg

from .errors import ParameterError
from .loops import CLOSED_LOOP_INPUTS, CLOSED_LOOP_OUTPUTS, GimbalLoop, WheelLoop, check_loops, check_model, closed_loop
from .statespace import BoomModel


def hold_matrices(A, B, h):
    """``(Phi, G1, G2)`` of ``expm([[A, B, 0], [0, 0, I/h], [0, 0, 0]] h)``: zero-order hold ``G1``,
    first-order hold ``(G1 - G2, G2)``."""
    n, m = A.shape[0], B.shape[1]
    big = np.zeros((n + 2 * m, n + 2 * m))
    big[:n, :n], big[:n, n : n + m], big[n : n + m, n + m :] = A * h, B * h, np.eye(m)
    E = scipy.linalg.expm(big)
    return E[:n, :n], E[:n, n : n + m], E[:n, n + m :]


def delayed_state_holds(A, B, b, c, h):
    """One step ``h`` of the delay-free loop ``z' = A z + B u + b v`` whose input ``v(t) = c z(t - tau)``
    is the loop's own output one delay back (``tau = m h``, ``m >= 1``).

    With ``y(t) = z(t - tau)``, ``y' = A y + B u(t - tau) + b v(t - tau)``, the pair steps exactly as
    ``z_{k+1} = Phi z_k + Q y_k + G (u_k, u_{k+1}) + D (u_{k-m}, u_{k+1-m}) + g (v_{k-m}, v_{k+1-m})``, the
    inputs by a first-order hold (constant inputs: give the same value twice, exact).  Returns
    ``(Phi, Q, (G0, G1), (D0, D1), (g0, g1))``, the holds' weights on the step's start and end values.
    """
    n, p = A.shape[0], B.shape[1]
    A2 = np.block([[A, np.outer(b, c)], [np.zeros((n, n)), A]])
    B2 = np.zeros((2 * n, 2 * p + 1))
    B2[:n, :p], B2[n:, p : 2 * p], B2[n:, 2 * p] = B, B, b
    P, G1, G2 = hold_matrices(A2, B2, h)
    F0, F1 = G1[:n] - G2[:n], G2[:n]
    return (P[:n, :n], P[:n, n:], (F0[:, :p], F1[:, :p]), (F0[:, p : 2 * p], F1[:, p : 2 * p]),
            (F0[:, 2 * p], F1[:, 2 * p]))


def simulate(model: BoomModel, timepts, gimbal: GimbalLoop | None = None, wheel: WheelLoop | None = None, *,
             inputs=None, initial_state=None, outputs=CLOSED_LOOP_OUTPUTS, steps_per_delay: int = 1):
    """Linear closed-loop response with the rate pick-off's delay exact (a delay line, not Pade).

    The loop without the delay is stepped exactly on a uniform step ``h = delay / m``, the delayed rate
    as the loop's own stored state one delay back (:func:`delayed_state_holds`, module docstring): the
    inputs linear between samples, and the rate two delays back held first-order where it enters the
    rate filter (the only approximation; 2.5e-9 of the default model's step response at ``m = 1``).

    Parameters
    ----------
    model : BoomModel
    timepts : array_like
        Uniformly spaced times (s), from 0.
    gimbal, wheel : GimbalLoop, WheelLoop or None
    inputs : dict, optional
        ``{"theta_c": values, "F_J": values, "T_D": values}``, each a scalar or an array over
        ``timepts`` (linear between them), or a function of time evaluated at the middle of each internal
        step and held over it (so a pulse ends within one internal step, ``delay / m``, of where the
        function says); missing inputs are zero.
    initial_state : array_like, optional
        Initial state of the loop without the delay (plant, rate filter, angle filter); the delay line
        starts from zero.
    outputs : sequence of str
    steps_per_delay : int
        ``m``, the internal steps per delay (at least).  The delayed state is exact at any ``m``; the one hold
        (the rate two delays back, into the rate filter) converges at order 2, and on the default model it is
        within 3e-9 of the converged response already at ``m = 1`` (3e-10 at 8, which costs 8 times more).

    Returns
    -------
    control.TimeResponseData
    """
    check_model(model)
    gimbal, wheel = check_loops(gimbal, wheel)
    t = np.asarray(timepts, dtype=float)
    if t.ndim != 1 or len(t) < 2 or not np.all(np.isfinite(t)):
        raise ParameterError("timepts must be a 1-D array of at least two finite times")
    dt = np.diff(t)
    if not np.allclose(dt, dt[0], rtol=1e-9, atol=0) or dt[0] <= 0:
        raise ParameterError("timepts must be uniformly spaced and increasing")
    if isinstance(steps_per_delay, bool) or not isinstance(steps_per_delay, int) or steps_per_delay < 1:
        raise ParameterError(f"steps_per_delay must be a positive integer, got {steps_per_delay!r}")
    tau = gimbal.delay
    ext = list(CLOSED_LOOP_INPUTS) + (["eps_dot_delayed"] if tau > 0 else [])
    outputs = list(outputs)
    names = outputs if "eps_dot" in outputs else [*outputs, "eps_dot"]
    sys = closed_loop(model, gimbal, wheel, inputs=ext, outputs=names, delay_input=True, name="closed_loop_delay_free")
    sub, m = _fine_steps(dt[0], tau, steps_per_delay)
    h = dt[0] / sub
    n_fine = (len(t) - 1) * sub + 1
    tf = t[0] + h * np.arange(n_fine)
    u = np.zeros((len(ext), n_fine))
    held = np.zeros((len(CLOSED_LOOP_INPUTS), n_fine))  # the functions' values, each held over its step
    inputs = {} if inputs is None else dict(inputs)
    for name, value in inputs.items():
        if name not in CLOSED_LOOP_INPUTS:
            raise ParameterError(f"unknown input {name!r}; accepted: {', '.join(CLOSED_LOOP_INPUTS)}")
        if callable(value):
            held[CLOSED_LOOP_INPUTS.index(name)] = np.broadcast_to(np.asarray(value(tf + 0.5 * h), float), tf.shape)
            continue
        value = np.broadcast_to(np.asarray(value, dtype=float), t.shape)
        u[CLOSED_LOOP_INPUTS.index(name)] = np.interp(tf, t, value)
    A, B, C, D = sys.A, sys.B, sys.C, sys.D
    n = A.shape[0]
    rate_row = C[names.index("eps_dot")]  # D is zero for the plant's outputs
    p = len(CLOSED_LOOP_INPUTS)
    if m:
        Phi, Q, (Gam0, Gam1), (Del0, Del1), (g0, g1) = delayed_state_holds(A, B[:, :p], B[:, p], rate_row, h)
    else:
        Phi, G1, G2 = hold_matrices(A, B, h)  # first-order hold
        Gam0, Gam1 = G1 - G2, G2
    x = np.zeros((n, n_fine))
    if initial_state is not None:
        x0 = np.asarray(initial_state, dtype=float)
        if x0.shape != (n,):
            raise ParameterError(f"initial_state must have {n} entries (the loop's states without the delay), "
                                 f"got shape {x0.shape}")
        x[:, 0] = x0
    y_rate = np.zeros(n_fine)
    y_rate[0] = rate_row @ x[:, 0]
    # the loop's own inputs, every step: linear between the samples, and the held ones
    forced = Gam0 @ u[:p, :-1] + Gam1 @ u[:p, 1:] + (Gam0 + Gam1) @ held[:, :-1]
    if m:  # one delay back, zero before the start (the operating point)
        forced[:, m:] += Del0 @ u[:p, : n_fine - 1 - m] + Del1 @ u[:p, 1 : n_fine - m] + \
            (Del0 + Del1) @ held[:, : n_fine - 1 - m]
    u[:p] += held  # as outputs' feedthrough and in the result: the value held from each sample on
    for k in range(n_fine - 1):
        x[:, k + 1] = Phi @ x[:, k] + forced[:, k]
        j = k - m
        if m and j >= 0:  # the delayed state y_k = z_{k-m}; its rate input v two delays back
            x[:, k + 1] += Q @ x[:, j] + g0 * (y_rate[j - m] if j >= m else 0.0) + g1 * (y_rate[j + 1 - m]
                                                                                        if j + 1 >= m else 0.0)
        y_rate[k + 1] = rate_row @ x[:, k + 1]
    if m:
        u[-1, m:] = y_rate[: n_fine - m]  # the delayed rate, as an input of the delay-free loop
    y = (C @ x + D @ u)[: len(outputs)]
    keep = slice(0, n_fine, sub)
    return control.TimeResponseData(
        t, y[:, keep], x[:, keep], u[: len(CLOSED_LOOP_INPUTS), keep], output_labels=list(outputs),
        state_labels=sys.state_labels, input_labels=list(CLOSED_LOOP_INPUTS), sysname="closed_loop_exact_delay",
    )


def _fine_steps(dt: float, tau: float, steps_per_delay: int) -> tuple[int, int]:
    """``(sub, m)``: internal steps per output step and per delay, ``h = dt / sub = tau / m``."""
    if tau == 0.0:
        return 1, 0
    for m in range(steps_per_delay, 100 * steps_per_delay + 1):
        q = dt * m / tau
        if q > 0.5 and abs(q - round(q)) < 1e-9 * max(q, 1.0):
            return round(q), m
    raise ParameterError(
        f"the output step {dt:g} s and the delay {tau:g} s must be commensurate: choose timepts whose "
        "step times a small integer is a multiple of the delay"
    )


__all__ = ["delayed_state_holds", "hold_matrices", "simulate"]
