"""The tuners' shared engine: one family, labelled poles and groups followed from design to design,
the evaluation of a design and the requirements every tuner reports."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize
from scipy.optimize import linear_sum_assignment

from ..errors import ParameterError, check_finite
from ..loops import GimbalLoop, WheelLoop, check_model, closed_loop
from ..poles import Pole, is_unstable, pole_group, track_subset
from ..response import settling_time
from ..statespace import BoomModel
from ..units import HZ
from .family import (
    ClosedLoopFamily,
    attitude_bandwidth,
    dc_gain,
    flexible_margins,
    min_damping,
    slowest_time,
    step_output,
)
from .result import Requirement, TuningResult


# --- evaluation of one design ----------------------------------------------------------------------
@dataclass
class Evaluation:
    p: np.ndarray
    poles: np.ndarray
    labels: list
    bands: list
    bandwidth: float = math.nan  # rad/s
    rigid: float = math.nan
    rigid_at: int | None = None
    libration: float = math.nan
    libration_at: int | None = None
    flexible: float = math.nan
    flexible_at: int | None = None
    stable: float = math.nan  # largest relative real part of the watched poles
    stable_at: int | None = None
    margins: list = field(default_factory=list)
    settling: float = math.nan
    settling_simulated: float = math.nan
    wheel_speed: float = math.nan


class Designer:
    """Shared machinery of the tuners: one family, labelled poles followed from design to design."""

    def __init__(self, model: BoomModel, gimbal: GimbalLoop, wheel: WheelLoop, *, wheel_open: bool,
                 gimbal_open: bool = False):
        self.model = model
        self.family = ClosedLoopFamily(model, gimbal, wheel, inputs=("theta_c", "F_J", "T_D"),
                                       outputs=("theta", "omega_w"))
        self.wheel_open, self.gimbal_open = wheel_open, gimbal_open
        self.anchor = None  # (p, poles) labelled
        self.labels = None
        self.bands = None
        n = self.family.zero[0].shape[0]
        C_p = model.dynamics.output_matrix  # theta, beta, eps, eps_dot, delta, omega_w on the plant's states
        self.c_theta = np.zeros(n)
        self.c_theta[: C_p.shape[1]] = C_p[0]
        self.c_phi = np.zeros(n)
        self.c_phi[: C_p.shape[1]] = C_p[0] + C_p[2]
        self.omega0 = model.config.orbit.rate
        self.w_flex = float(model.resonances().flexible[0])

    def poles(self, p) -> np.ndarray:
        """Poles at ``p`` in label order (their groups in :attr:`bands`).

        The first call labels them by continuity from the open loop (:meth:`ClosedLoopFamily.labelled`);
        later calls follow every pole by continuity from the last design along the straight path between
        the two parameter vectors (:func:`reactionboom.poles.track_subset` with all poles), so the labels
        -- and which filter a ``filter`` pole belongs to -- carry over.
        """
        p = np.asarray(p, dtype=float)
        if self.anchor is None:
            return self.canonical(p)
        p_a, poles_a = self.anchor
        A0, A1 = self.family.A(p_a), self.family.A(p)
        _, loci = track_subset(lambda a: A0 + a * (A1 - A0), [0.0, 1.0], poles_a)
        lam, V = np.linalg.eig(A1)
        rows, cols = linear_sum_assignment(np.abs(loci[-1][:, None] - lam[None, :]))
        order = cols[np.argsort(rows)]
        self.bands = self._groups(V[:, order])
        exact = self.family.poles(p)  # the values reported: the conserved momentum removed, slow poles refined
        rows, cols = linear_sum_assignment(np.abs(lam[order][:, None] - exact[None, :]))
        out = exact[cols[np.argsort(rows)]]
        self.anchor = (p.copy(), out)
        return out

    def canonical(self, p) -> np.ndarray:
        """Poles at ``p`` labelled afresh by continuity from the open loop."""
        p = np.asarray(p, dtype=float)
        poles, self.labels = self.family.labelled(p)
        lam, V = np.linalg.eig(self.family.A(p))
        rows, cols = linear_sum_assignment(np.abs(poles[:, None] - lam[None, :]))
        self.bands = self._groups(V[:, cols[np.argsort(rows)]])
        self.anchor = (p.copy(), poles)
        return poles

    def _groups(self, vectors) -> list[str]:
        """The group of each pole (module docstring): by label for flexible, delay and filter poles, by
        the mode shape (``|phi| > |theta|``: wheel-loop) for the other slow ones."""
        theta = self.c_theta @ vectors
        phi = self.c_phi @ vectors
        return [pole_group(label, theta=theta[k], phi=phi[k], filter_loop=self.family.filter_owner[k])
                for k, label in enumerate(self.labels)]

    def bandwidth(self, p, w_hint: float) -> float:
        A, B, C, D = self.family.matrices(p)
        i, j = self.family.inputs.index("theta_c"), self.family.outputs.index("theta")
        w_ref = min(w_hint, self.omega0 if self.omega0 > 0 else w_hint) / 100.0
        return attitude_bandwidth(A, B[:, i], C[j], D[j, i], w_ref=w_ref, w_max=max(10 * w_hint, self.w_flex),
                                  w_hint=w_hint)

    def measure(self, p, *, w_hint: float | None = None, canonical: bool = False, margins: tuple = (),
                settling: bool = False, disturbance=None, coarse: bool = False) -> Evaluation:
        p = np.asarray(p, dtype=float)
        poles = self.canonical(p) if canonical else self.poles(p)
        labels, bands = self.labels, self.bands
        ev = Evaluation(p=p.copy(), poles=poles, labels=list(labels), bands=list(bands))
        ev.rigid, ev.rigid_at = min_damping(poles, bands, "attitude")
        ev.libration, ev.libration_at = min_damping(poles, bands, "wheel-loop")
        ev.flexible, ev.flexible_at = min_damping(poles, bands, "flexible", skip_origin=False)
        worst, at = -math.inf, None
        for k, (s, band) in enumerate(zip(poles, bands, strict=True)):
            if abs(s) < 1e-12 and (self.wheel_open or self.gimbal_open):
                continue  # free wheel (or free boom) at the origin: no loop moves it
            if self.wheel_open and band == "wheel-loop":
                continue
            rel = s.real / max(abs(s), 1e-300)
            if rel > worst:
                worst, at = rel, k
        ev.stable, ev.stable_at = worst, at
        if w_hint is not None:
            ev.bandwidth = self.bandwidth(p, w_hint)
        for loop in margins:
            ev.margins += flexible_margins(self.family, p, poles, labels, loop, **(
                {"points": 13, "rtol": 1e-3} if coarse else {}))
        if settling:
            ev.settling = self.envelope_settling_time(p, poles)
            ev.settling_simulated = self.simulated_settling(p, poles)
        if disturbance is not None:
            ev.wheel_speed = self.peak_wheel_speed(p, poles, *disturbance)
        return ev

    def envelope_settling_time(self, p, poles) -> float:
        """2 % envelope settling time (s) of the attitude group (module docstring)."""
        sigma = [-s.real for s, b in zip(poles, self.bands, strict=True) if b == "attitude" and abs(s) > 1e-12]
        if not sigma or min(sigma) <= 0:
            return math.inf
        return math.log(50.0) / min(sigma)

    def simulated_settling(self, p, poles) -> float:
        """2 % settling time (s) of the simulated ``theta`` step (linear, Pade delay)."""
        A, B, C, D = self.family.matrices(p)
        i, j = self.family.inputs.index("theta_c"), self.family.outputs.index("theta")
        if any(is_unstable(s) for s in poles):
            return math.inf
        slow = [s for s in poles if abs(s) > 1e-12 and s.real < 0 and abs(s) < self.w_flex / 3]
        t_end = 12.0 / min(-s.real for s in slow) if slow else 1e5
        t, y = step_output(A, B[:, i], C[j], D[j, i], t_end, points=4001)
        g_dc = dc_gain(A, B[:, i], C[j], D[j, i])
        ts = settling_time(t, y, final=g_dc) if np.isfinite(g_dc) else math.nan
        return math.inf if math.isnan(ts) else ts

    def peak_wheel_speed(self, p, poles, kind: str, level: float, firing: float) -> float:
        A, B, C, D = self.family.matrices(p)
        i = self.family.inputs.index("T_D" if kind == "torque" else "F_J")
        j = self.family.outputs.index("omega_w")
        if any(is_unstable(s) for s in poles if abs(s) > 1e-12):
            return math.inf
        t_end = min(20.0 * slowest_time(poles), 2e7)
        on = None if kind == "torque" else firing
        _, y = step_output(A, B[:, i], C[j], D[j, i], max(t_end, 10 * (firing or 0)), points=4001, on_time=on)
        peak = float(np.max(np.abs(y)))
        if kind == "torque":
            peak = max(peak, abs(dc_gain(A, B[:, i], C[j], D[j, i])))
        return abs(level) * peak


# --- requirement checks ----------------------------------------------------------------------------
#: A crossing whose requirement changes across ``4 xtol`` by more than this many times its mean rate over
#: the bracket is a jump, not a smooth crossing (a pole changing group, not its damping reaching the goal).
JUMP_FACTOR = 100.0


def least_meeting(f, goal: float, lo: float, hi: float, *, xtol: float) -> float:
    """The least ``x`` in ``(lo, hi]`` at which ``f(x) >= goal`` (``f(lo) < goal <= f(hi)``), to ``xtol``.

    Brent's root of ``f - goal``; when rounding leaves ``f`` just short there, the point ``2 xtol`` above it
    (the crossing lies within ``xtol`` of the root, brentq's contract).  So the result is within ``2 xtol``
    of a smooth crossing whichever side the last iterate fell on (it used to fall back to ``hi``, up to
    20 % away, half the time).  A crossing that is a jump (:data:`JUMP_FACTOR`: a pole leaving the group
    the requirement is taken over) is not a design: ``hi``, as is a bracket with no sign change."""
    try:
        root = scipy.optimize.brentq(lambda x: f(x) - goal, lo, hi, xtol=xtol)
    except ValueError:
        return hi
    below, above = max(root - 2.0 * xtol, lo), min(root + 2.0 * xtol, hi)
    rate = abs(f(hi) - f(lo)) / (hi - lo)
    if abs(f(above) - f(below)) > JUMP_FACTOR * rate * (above - below):
        return hi
    for x in (root, above):
        if f(x) >= goal:
            return x
    return hi


def check_damping(name, value, *, upper=None):
    value = check_finite(name, value, positive=True)
    if upper is not None and value >= upper:
        raise ParameterError(f"{name} must be below {upper:g}, got {value!r}")
    return value


def pole_text(poles, labels, k) -> str:
    if k is None:
        return ""
    s = complex(poles[k])
    return f"{labels[k]} at {abs(s) / HZ:.4g} Hz"


def check_order(order):
    if isinstance(order, bool) or order not in (1, 2):
        raise ParameterError(f"lowpass_order must be 1 or 2, got {order!r}")
    return order



def at_least(name, description, required, achieved, unit, detail="") -> Requirement:
    return Requirement(name, description, ">=", required, achieved, unit, bool(achieved >= required), detail)


def margin_requirements(ev: Evaluation, gm, zeta_f, loops) -> list[Requirement]:
    out = []
    for loop in loops:
        ms = [m for m in ev.margins if m.loop == loop]
        worst = min(ms, key=lambda m: m.margin, default=None)
        value = worst.margin if worst is not None else math.inf
        detail = "" if worst is None else f"{worst.label} at {worst.natural_frequency_hz:.4g} Hz"
        if worst is not None and math.isfinite(worst.crossing_hz):
            detail += f", crossing at {worst.crossing_hz:.4g} Hz"
        name = "min_gain_margin" if len(loops) == 1 else f"min_gain_margin_{loop}"
        out.append(at_least(name, f"least gain margin of the {loop} loop at every flexible resonance", gm, value,
                             "", detail))
    out.append(at_least("min_flexible_damping", "least damping ratio of the flexible modes", zeta_f, ev.flexible,
                         "", pole_text(ev.poles, ev.labels, ev.flexible_at)))
    out.append(Requirement("stability", "largest Re(s)/|s| of the poles the loops govern", "<", 0.0, ev.stable, "",
                           bool(ev.stable < 0.0), pole_text(ev.poles, ev.labels, ev.stable_at)))
    return out



def make_result(tuned, model, gimbal, wheel, ev: Evaluation, reqs, reason, method, elapsed) -> TuningResult:
    order = np.argsort(np.abs(ev.poles), kind="stable")
    poles = tuple(Pole(complex(ev.poles[k]), ev.labels[k]) for k in order)
    groups = tuple(ev.bands[k] for k in order)
    return TuningResult(tuned, gimbal, wheel, model, tuple(reqs), poles, groups, tuple(ev.margins), reason, method,
                        elapsed, closed_loop(model, gimbal, wheel))



def pole_groups(model: BoomModel, gimbal: GimbalLoop | None = None, wheel: WheelLoop | None = None):
    """``[(Pole, group), ...]`` of the closed loop, by natural frequency: the labels of
    :func:`reactionboom.locus.closed_loop_poles` and the groups of the module docstring."""
    check_model(model)
    g = GimbalLoop(K_B=0.0, D_B=0.0) if gimbal is None else gimbal
    w = WheelLoop(K_W=0.0, D_W=0.0) if wheel is None else wheel
    designer = Designer(model, g, w, wheel_open=wheel is None, gimbal_open=gimbal is None)
    poles = designer.canonical(designer.family.params(g, w))
    order = np.argsort(np.abs(poles), kind="stable")
    return [(Pole(complex(poles[k]), designer.labels[k]), designer.bands[k]) for k in order]


