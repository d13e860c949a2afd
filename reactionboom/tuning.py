"""Gain tuning of the gimbal and wheel loops against requirements, with an honest report.

:func:`tune_gimbal_loop`, :func:`tune_wheel_loop` and :func:`tune_loops` (both together) take the
requirements as keyword arguments and return a frozen :class:`TuningResult`: the loops, the achieved
closed-loop poles with their mode labels and damping, the flexible gain margins, every requirement
with its achieved value and whether it is met, and -- when they cannot all be met -- the reason.  The
tuners never return a silent best effort: ``result.feasible`` is ``False`` and ``result.reason`` says
which requirement fails, by how much, and what limits it.  Everything is deterministic (no random
starts) and stays in state space (eigenvalues of the closed-loop matrix; no polynomials).

Definitions (the quantities the requirements bound)
---------------------------------------------------
* **Attitude bandwidth** -- the first frequency at which ``|theta / theta_c (j w)|`` falls 3 dB below
  its low-frequency value (taken at ``w_ref = min(bandwidth, omega_0) / 100``), MATLAB's
  ``bandwidth``.  For the rigid pair with damping 0.7 it equals the natural frequency to 1 %.
* **Settling time** -- the 2 % envelope settling time of the attitude group, ``ln(50) / sigma`` with
  ``sigma`` the least decay rate ``|Re s|`` of its poles (the classical dominant-pole estimate; the
  simulated ``theta`` step, whose slow tail belongs to the wheel loop, is reported beside it).
* **Pole groups.**  Every closed-loop pole is labelled as :func:`reactionboom.locus.closed_loop_poles`
  does (``flexible k``, ``delay``, ``filter``, ``libration k``, ``rigid``, ``wheel``, by continuity from
  the open loop) and put in one of four groups (:data:`GROUPS`): ``flexible`` and ``delay`` by label;
  a ``filter`` pole by the filter it continues from (the rate filter's: ``attitude``, the angle
  filter's: ``wheel-loop``); every other slow pole by its mode shape (right eigenvector of the
  closed-loop matrix): if it turns the boom's root away from the local vertical (``phi = theta +
  eps``) more than it turns the vehicle (``theta``), it is in the **wheel-loop** group (the boom's
  gravity-gradient libration with the vehicle held by the gimbal loop, which the wheel loop damps;
  the wheel), otherwise in the **attitude** group (the vehicle-boom pair the gimbal loop places,
  ``theta = -r beta`` with ``r ~ 0.8``).  Groups, not labels nor frequency bands: the open-loop mode
  labelled ``libration 1`` (the boom swinging against the vehicle) becomes the attitude pair, and the
  two loops' bands can be close (a 12 h orbit).
* **Rigid damping** -- the least damping ratio of the attitude group.
* **Libration damping** -- the least damping ratio of the wheel-loop group (the free wheel's pole
  at the origin, when the wheel loop is open, is left out).
* **Flexible damping** -- the least damping ratio of the poles labelled ``flexible k``.
* **Gain margin at every flexible resonance** -- through closed-loop eigenvalues: for each flexible
  mode, the factor by which one loop's gains (all of them: ``K_B`` and ``D_B``, or ``K_W`` and
  ``K_W D_W``) can be scaled, up or down, before that mode's pole crosses the imaginary axis (the
  mode followed by continuity in the scale; the crossing bracketed on a logarithmic grid to
  :data:`MAX_GAIN_FACTOR` and bisected).  At the crossing ``s = j w_c`` and ``k L(j w_c) = -1``, so the
  factor is ``1 / |L(j w_c)|`` at a phase crossover: the frequency-domain gain margin at the crossing
  nearest that mode (tested against the loop transfer's frequency response).  A margin below 1 is an
  unstable mode (its inverse is the factor that would stabilise it); "none" up to the search bound is
  reported as infinite.
* **Peak wheel speed** -- ``max |omega_w|`` of the linear closed loop after a constant disturbance
  torque on the boom (a step of ``T_D``) or a station-keeping thrust firing (a pulse of ``F_J``),
  including the final value.

Methods
-------
Gimbal loop (:func:`tune_gimbal_loop`), the delay and any kept filter given:

1. *Rigid-body synthesis*: :func:`reactionboom.loops.rigid_body_gimbal_gains` maps a design frequency
   and damping ``(f_d, zeta_d)`` to ``(K_B, D_B)``.
2. *Refinement on the full flexible model* (Pade delay, filters, the other loop): for a roll-off
   corner ``w_c``, ``f_d`` is solved (secant in ``log f_d``) for the requested bandwidth, and
   ``zeta_d`` for the least value that gives the requested rigid damping (aimed :data:`DESIGN_MARGIN`
   above) -- the least rate gain that does, which leaves the flexible modes the most margin.  The
   rigid damping is not monotonic in ``zeta_d`` (the rigid pair and the filter's pair trade places),
   so ``zeta_d`` runs up a logarithmic grid to the first design that meets it (the best one refined by
   bounded Brent when none does) and is bisected (:func:`scipy.optimize.brentq`) below it.  The poles
   are labelled by continuity from the open loop once per corner and followed from design to design.
3. *Placing the roll-off* (``roll_off="place"``): a second-order (or first-order) Butterworth low-pass
   on the rate path; its corner is chosen between :data:`CORNER_SEPARATION` times the bandwidth and the
   first flexible resonance to maximise the worst relative slack of the flexible requirements (gain
   margin and damping), on a logarithmic grid refined by :func:`scipy.optimize.minimize_scalar`
   (bounded Brent).  The slack grows as the corner falls, so unless the rigid damping cannot be met
   there the corner ends at the separation limit.  A settling-time requirement is met by a secant
   iteration (then bisection) on the bandwidth target, the corner at the separation limit.
4. If a requirement is not met, the reason is diagnosed: the best value found, the mode that limits
   it, and (bandwidth requests) the highest (or lowest) bandwidth for which the whole design succeeds,
   found by bisection to 3 %, with the requirement that fails beyond it.

Wheel loop (:func:`tune_wheel_loop`), the roll-off corner given as a multiple of the orbital rate:
the rigid-body synthesis :func:`reactionboom.loops.rigid_body_wheel_gains` maps ``(f_d, zeta_d)`` to
``(K_W, D_W)``; ``zeta_d`` is solved (bracket, then Brent) for the least value giving the requested
libration damping on the full model, at ``f_d`` three times the orbital rate (the rigid-body
default).  If the peak wheel speed exceeds the limit there, ``f_d`` is chosen (grid, then bounded
Brent) for the least peak wheel speed; if that still exceeds it, the largest libration damping the
limit allows is found by bisection and reported.

Both loops (:func:`tune_loops`): block coordinate descent -- the gimbal loop tuned with the wheel
loop closed (first its rigid-body design), then the wheel loop with that gimbal loop, repeated (the
gimbal roll-off corner placed in the first sweep and kept after) until no gain changes by more than
1e-4 relative (at most :data:`MAX_SWEEPS` sweeps).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import control
import numpy as np
import scipy.linalg
import scipy.optimize
from scipy.optimize import linear_sum_assignment

from .errors import ParameterError, check_finite
from .locus import track
from .loops import (
    DEFAULT_GIMBAL_LOOP,
    DEFAULT_PADE_ORDER,
    DEFAULT_WHEEL_LOOP,
    GimbalLoop,
    RollOff,
    WheelLoop,
    check_model,
    closed_loop,
    loop_table,
    loops_toml,
    open_loop_poles,
    rigid_body_gimbal_gains,
    rigid_body_wheel_gains,
)
from .response import propagate, settling_time
from .statespace import BoomModel, Pole

_HZ = 2.0 * math.pi

# --- defaults -------------------------------------------------------------------------------------
#: Default attitude bandwidth (Hz): a decade below the nominal craft's first antiresonance.
DEFAULT_BANDWIDTH_HZ = 2e-4
#: Default least damping ratio of the attitude poles.
DEFAULT_RIGID_DAMPING = 0.7
#: Default rate pick-off delay (s).
DEFAULT_DELAY = 0.1
#: Default least gain margin at every flexible resonance (6 dB).
DEFAULT_MIN_GAIN_MARGIN = 2.0
#: Default least damping ratio of every flexible mode (half the nominal structural damping).
DEFAULT_MIN_FLEXIBLE_DAMPING = 0.0025
#: Default least damping ratio of the wheel-loop group (the boom libration).
DEFAULT_LIBRATION_DAMPING = 0.5
#: Default wheel-loop roll-off corner, as a multiple of the orbital rate.
DEFAULT_ROLLOFF_FACTOR = 20.0
#: Default wheel-speed limit (rad/s) and the disturbance it is checked against.
DEFAULT_WHEEL_SPEED_LIMIT = 50.0
DISTURBANCES = ("torque", "thrust")
DEFAULT_DISTURBANCE = "torque"
#: Default disturbance levels: a 1e-4 N m solar-pressure torque on the boom; a 1 mN thrust.
DEFAULT_DISTURBANCE_LEVEL = {"torque": 1e-4, "thrust": 1e-3}
#: Length of a station-keeping firing (s).
DEFAULT_FIRING = 600.0
#: Gain margins are searched up to this factor (and down to its inverse).
MAX_GAIN_FACTOR = 1e3
#: Relative real part above which a pole is unstable (exact zeros come out at ~1e-14).
STABILITY_TOLERANCE = 1e-10
#: Relative tolerance of an equality requirement (bandwidth, settling time, roll-off corner).
EQUALITY_RTOL = 1e-2
#: A placed roll-off corner lies at least this many times above the attitude bandwidth (the classical
#: separation: a second-order Butterworth's phase lag at the bandwidth stays below 16 deg).
CORNER_SEPARATION = 5.0
#: The damping requirements are aimed at this much above (relative), so that the other loop's last
#: adjustment in :func:`tune_loops` cannot push them below.
DESIGN_MARGIN = 2e-3
#: Sweeps of the two-loop coordinate descent.
MAX_SWEEPS = 4

#: Groups of closed-loop poles (module docstring).
GROUPS = ("attitude", "wheel-loop", "flexible", "delay")


class TuningError(ParameterError):
    """A tuning request that cannot even be posed (e.g. a wheel design with the orbit off)."""


# --- results ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Requirement:
    """One requirement and how the design meets it.

    Attributes
    ----------
    name : str
        Keyword of the tuner (``"bandwidth_hz"``, ``"min_gain_margin"``, ...).
    description : str
        What is bounded.
    relation : str
        ``">="``, ``"<="`` or ``"=="`` (equality to :data:`EQUALITY_RTOL`).
    required, achieved : float
        In ``unit``.
    unit : str
    met : bool
    detail : str
        The mode or signal that sets the achieved value (``"flexible 1 at 0.01363 Hz"``).
    """

    name: str
    description: str
    relation: str
    required: float
    achieved: float
    unit: str
    met: bool
    detail: str = ""

    def line(self) -> str:
        """One line of the report: ``OK``/``FAIL``, the description, achieved against required."""
        unit = f" {self.unit}" if self.unit else ""
        detail = f"  ({self.detail})" if self.detail else ""
        return (f"{'OK  ' if self.met else 'FAIL'}  {self.description}: {_num(self.achieved)}{unit} "
                f"{self.relation} {_num(self.required)}{unit} required{detail}")

    def as_dict(self) -> dict:
        return {"name": self.name, "description": self.description, "relation": self.relation,
                "required": _json_float(self.required), "achieved": _json_float(self.achieved), "unit": self.unit,
                "met": self.met, "detail": self.detail}


@dataclass(frozen=True)
class FlexibleMargin:
    """Gain margin of one flexible mode for one loop (eigenvalue definition, module docstring).

    Attributes
    ----------
    label : str
        ``"flexible k"``.
    loop : str
        ``"gimbal"`` or ``"wheel"``: whose gains are scaled.
    frequency_hz : float
        Natural frequency of the mode's closed-loop pole (Hz).
    damping : float
        Its damping ratio.
    increase : float
        Factor on the gains at which it crosses going up (``inf``: none up to :data:`MAX_GAIN_FACTOR`).
    reduction : float
        Factor by which the gains can be divided before it crosses going down (``inf``: none).
    crossing_hz : float
        Frequency of the nearest crossing (Hz), NaN when none.
    """

    label: str
    loop: str
    frequency_hz: float
    damping: float
    increase: float
    reduction: float
    crossing_hz: float

    @property
    def margin(self) -> float:
        """``min(increase, reduction)`` for a stable mode; below 1 for an unstable one."""
        return min(self.increase, self.reduction)

    def as_dict(self) -> dict:
        return {"label": self.label, "loop": self.loop, "frequency_hz": self.frequency_hz, "damping": self.damping,
                "increase": _json_float(self.increase), "reduction": _json_float(self.reduction),
                "margin": _json_float(self.margin), "crossing_hz": _json_float(self.crossing_hz)}


@dataclass(frozen=True, eq=False)
class TuningResult:
    """What a tuner returns.

    Attributes
    ----------
    tuned : str
        ``"gimbal"``, ``"wheel"`` or ``"both"``.
    gimbal : GimbalLoop or None
    wheel : WheelLoop or None
        The loops of the closed loop (``None``: open).
    model : BoomModel
    requirements : tuple of Requirement
    closed_loop_poles : tuple of Pole
        Labelled as :func:`reactionboom.locus.closed_loop_poles` does, by natural frequency.
    groups : tuple of str
        The group of each pole (``"attitude"``, ``"wheel-loop"``, ``"flexible"``, ``"delay"``: module
        docstring), aligned with ``closed_loop_poles``.
    margins : tuple of FlexibleMargin
        Per flexible mode and tuned loop.
    reason : str
        Empty when every requirement is met; otherwise one sentence per failed requirement.
    method : str
        What was done.
    elapsed : float
        Wall time of the tuning (s).
    closed_loop : control.StateSpace
        :func:`reactionboom.loops.closed_loop` of the tuned loops.
    """

    tuned: str
    gimbal: GimbalLoop | None
    wheel: WheelLoop | None
    model: BoomModel
    requirements: tuple
    closed_loop_poles: tuple
    groups: tuple
    margins: tuple
    reason: str
    method: str
    elapsed: float
    closed_loop: control.StateSpace = field(repr=False)

    @property
    def feasible(self) -> bool:
        """Whether every requirement is met."""
        return all(r.met for r in self.requirements)

    @property
    def loop(self):
        """The tuned loop: a GimbalLoop, a WheelLoop, or ``(gimbal, wheel)`` for ``tuned == "both"``."""
        return {"gimbal": self.gimbal, "wheel": self.wheel}.get(self.tuned, (self.gimbal, self.wheel))

    def poles(self) -> list[Pole]:
        """The labelled closed-loop poles (what :mod:`reactionboom.testing` reads)."""
        return list(self.closed_loop_poles)

    def group(self, name: str) -> list[Pole]:
        """Poles of a group: ``"attitude"``, ``"wheel-loop"``, ``"flexible"``, ``"delay"``."""
        if name not in GROUPS:
            raise ParameterError(f"unknown group {name!r}; groups: {', '.join(GROUPS)}")
        return [p for p, g in zip(self.closed_loop_poles, self.groups, strict=True) if g == name]

    def requirement(self, name: str) -> Requirement:
        for r in self.requirements:
            if r.name == name:
                return r
        raise KeyError(f"no requirement {name!r}; requirements: {', '.join(r.name for r in self.requirements)}")

    @property
    def failed(self) -> list[Requirement]:
        return [r for r in self.requirements if not r.met]

    def report(self) -> str:
        """The human-readable report: loops, requirements (OK/FAIL), margins, poles of the slow band."""
        lines = [f"tuned {self.tuned} loop{'s' if self.tuned == 'both' else ''}: {self.method} "
                 f"({self.elapsed:.2f} s); {self.model.n_modes} {self.model.basis} modes"]
        if self.gimbal is not None and self.tuned in ("gimbal", "both"):
            lines.append("gimbal loop: " + _describe_gimbal(self.gimbal))
        if self.wheel is not None and self.tuned in ("wheel", "both"):
            lines.append("wheel loop:  " + _describe_wheel(self.wheel, self.model))
        lines.append("requirements:")
        lines += ["  " + r.line() for r in self.requirements]
        worst = sorted(self.margins, key=lambda m: m.margin)[:3]
        if worst:
            lines.append("smallest flexible gain margins: " + "; ".join(
                f"{m.label} ({m.loop}) {_num(m.margin)} at {m.frequency_hz:.4g} Hz" for m in worst))
        for name in ("wheel-loop", "attitude"):
            ps = [p for p in self.group(name) if p.value.imag >= 0]
            lines.append(f"{name} poles: " + "; ".join(
                f"{p.label} {p.natural_frequency / _HZ:.3g} Hz zeta {_num(p.damping_ratio)}" for p in ps))
        lines.append("all requirements met" if self.feasible else f"NOT FEASIBLE: {self.reason}")
        return "\n".join(lines)

    def as_dict(self) -> dict:
        """JSON-ready."""
        return {
            "tuned": self.tuned,
            "feasible": self.feasible,
            "reason": self.reason,
            "method": self.method,
            "elapsed_s": self.elapsed,
            "gimbal_loop": None if self.gimbal is None else loop_table(self.gimbal),
            "wheel_loop": None if self.wheel is None else loop_table(self.wheel),
            "requirements": [r.as_dict() for r in self.requirements],
            "margins": [m.as_dict() for m in self.margins],
            "poles": [
                {"label": p.label, "group": g, "real": p.value.real, "imag": p.value.imag,
                 "natural_frequency_hz": p.natural_frequency / _HZ, "damping_ratio": _json_float(p.damping_ratio)}
                for p, g in zip(self.closed_loop_poles, self.groups, strict=True)
            ],
        }

    def config_text(self) -> str:
        """The loops as ``[gimbal_loop]`` / ``[wheel_loop]`` TOML tables (what ``--config`` reads)."""
        return loops_toml(self.gimbal, self.wheel, comment=self._config_comment())

    def _config_comment(self) -> str:
        lines = [f"tuned by reactionboom ({self.tuned}): {'all requirements met' if self.feasible else 'NOT FEASIBLE'}"]
        lines += [r.line() for r in self.requirements]
        return "\n".join(lines)


def _num(x: float) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:.4g}"


def _json_float(x):
    return None if x is None or not math.isfinite(x) else float(x)


def _describe_gimbal(g: GimbalLoop) -> str:
    text = f"K_B = {g.K_B:.6g} N*m/rad, D_B = {g.D_B:.6g} N*m*s, delay {g.delay:g} s (Pade {g.pade_order})"
    return text + ", " + _describe_roll_off(g.roll_off)


def _describe_wheel(w: WheelLoop, model: BoomModel) -> str:
    text = f"K_W = {w.K_W:.6g} N*m/rad, D_W = {w.D_W:.6g} s"
    text += ", " + _describe_roll_off(w.roll_off)
    if w.roll_off is not None and w.roll_off.lowpass_frequency and model.config.orbit.rate > 0:
        text += f" ({w.roll_off.lowpass_frequency / model.config.orbit.rate:.4g} x orbital rate)"
    return text


def _describe_roll_off(f: RollOff | None) -> str:
    if f is None or not f.n_states:
        return "no roll-off"
    parts = []
    if f.lowpass_frequency is not None:
        parts.append(f"order-{f.lowpass_order} low-pass at {f.lowpass_frequency / _HZ:.6g} Hz")
    parts += [f"notch at {n.frequency / _HZ:.6g} Hz" for n in f.notches]
    return "roll-off " + " and ".join(parts)


def pole_groups(model: BoomModel, gimbal: GimbalLoop | None = None, wheel: WheelLoop | None = None):
    """``[(Pole, group), ...]`` of the closed loop, by natural frequency: the labels of
    :func:`reactionboom.locus.closed_loop_poles` and the groups of the module docstring."""
    check_model(model)
    g = GimbalLoop(K_B=0.0, D_B=0.0) if gimbal is None else gimbal
    w = WheelLoop(K_W=0.0, D_W=0.0) if wheel is None else wheel
    designer = _Designer(model, g, w, wheel_open=wheel is None, gimbal_open=gimbal is None)
    poles = designer.canonical(designer.family.params(g, w))
    order = np.argsort(np.abs(poles), kind="stable")
    return [(Pole(complex(poles[k]), designer.labels[k]), designer.bands[k]) for k in order]


# --- the closed loop as an affine function of the loop parameters -------------------------------------
#: Parameters of :class:`_Family`: gains, and the low-pass corners (rad/s).
PARAMETERS = ("K_B", "D_B", "w_B", "K_W", "C_W", "w_W")
_GIMBAL_GAINS, _WHEEL_GAINS = (0, 1), (3, 4)


class _Family:
    """The closed loop's ``(A, B, C, D)``, exactly affine in ``p = (K_B, D_B, w_B, K_W, C_W, w_W)``.

    ``C_W = K_W D_W`` (the wheel law ``T_W = K_W F_W (theta + eps) - C_W omega_w`` is affine in it), ``w_B``
    and ``w_W`` the low-pass corners (the filters' rows scale with them; notches are kept as given).
    The structure (delay and its Pade order, the filters' orders and notches) is fixed at
    construction; a loop without a low-pass has its corner fixed.  Built from
    :func:`reactionboom.loops.closed_loop` at a reference and one perturbation per parameter; the
    affinity is checked at a combined point.
    """

    def __init__(self, model: BoomModel, gimbal: GimbalLoop, wheel: WheelLoop, *, inputs=("theta_c", "F_J", "T_D"),
                 outputs=("theta", "omega_w")):
        self.model, self.gimbal, self.wheel = model, gimbal, wheel
        self.inputs, self.outputs = tuple(inputs), tuple(outputs)
        self.has_corner = (gimbal.roll_off is not None and gimbal.roll_off.lowpass_frequency is not None,
                           wheel.roll_off is not None and wheel.roll_off.lowpass_frequency is not None)
        p_ref = self.params(gimbal, wheel)
        base = np.where(p_ref != 0.0, p_ref, 1.0)
        mats0 = self._build(base)
        self.deltas = []
        for i in range(len(PARAMETERS)):
            if i in (2, 5) and not self.has_corner[i // 3]:
                self.deltas.append(tuple(np.zeros_like(m) for m in mats0))
                continue
            p = base.copy()
            p[i] += base[i]
            mats = self._build(p)
            self.deltas.append(tuple((m - m0) / base[i] for m, m0 in zip(mats, mats0, strict=True)))
        self.zero = tuple(m0 - sum(base[i] * d[j] for i, d in enumerate(self.deltas))
                          for j, m0 in enumerate(mats0))
        check = 2.0 * base
        for got, want in zip(self.matrices(check), self._build(check), strict=True):
            if not np.allclose(got, want, rtol=1e-9, atol=1e-12 * max(1.0, float(np.abs(want).max(initial=0.0)))):
                raise RuntimeError("the closed loop is not affine in the loop parameters")  # pragma: no cover
        self.open_start = open_loop_poles(model, gimbal, wheel)
        # which loop's filter each "filter" pole is (controller poles come rate path first)
        n_rate = gimbal.roll_off.n_states if gimbal.roll_off is not None else 0
        owner, seen = [], 0
        for q in self.open_start:
            if q.label == "filter":
                owner.append("gimbal" if seen < n_rate else "wheel")
                seen += 1
            else:
                owner.append(None)
        self.filter_owner = owner

    def params(self, gimbal: GimbalLoop, wheel: WheelLoop) -> np.ndarray:
        w_B = gimbal.roll_off.lowpass_frequency if self.has_corner[0] else 0.0
        w_W = wheel.roll_off.lowpass_frequency if self.has_corner[1] else 0.0
        return np.array([gimbal.K_B, gimbal.D_B, w_B, wheel.K_W, wheel.K_W * wheel.D_W, w_W])

    def loops(self, p) -> tuple[GimbalLoop, WheelLoop]:
        """The loops at ``p`` (``K_W = 0`` gives ``D_W = 0``)."""
        K_B, D_B, w_B, K_W, C_W, w_W = (float(v) for v in p)
        g, w = self.gimbal, self.wheel
        g_off = dataclasses.replace(g.roll_off, lowpass_frequency=w_B) if self.has_corner[0] else g.roll_off
        w_off = dataclasses.replace(w.roll_off, lowpass_frequency=w_W) if self.has_corner[1] else w.roll_off
        return (dataclasses.replace(g, K_B=K_B, D_B=D_B, roll_off=g_off),
                dataclasses.replace(w, K_W=K_W, D_W=C_W / K_W if K_W != 0.0 else 0.0, roll_off=w_off))

    def _build(self, p):
        K_B, D_B, w_B, K_W, C_W, w_W = (float(v) for v in p)
        g, w = self.gimbal, self.wheel
        g = dataclasses.replace(g, K_B=K_B, D_B=D_B,
                                roll_off=dataclasses.replace(g.roll_off, lowpass_frequency=w_B) if self.has_corner[0]
                                else g.roll_off)
        w = dataclasses.replace(w, K_W=K_W, D_W=C_W / K_W,
                                roll_off=dataclasses.replace(w.roll_off, lowpass_frequency=w_W) if self.has_corner[1]
                                else w.roll_off)
        sys = closed_loop(self.model, g, w, inputs=self.inputs, outputs=self.outputs)
        return sys.A, sys.B, sys.C, sys.D

    def matrices(self, p):
        p = np.asarray(p, dtype=float)
        return tuple(z + sum(p[i] * d[j] for i, d in enumerate(self.deltas) if p[i] != 0.0)
                     for j, z in enumerate(self.zero))

    def A(self, p) -> np.ndarray:
        p = np.asarray(p, dtype=float)
        return self.zero[0] + sum(p[i] * d[0] for i, d in enumerate(self.deltas) if p[i] != 0.0)

    def without(self, p, gains) -> np.ndarray:
        """``p`` with the given gains set to zero."""
        q = np.array(p, dtype=float)
        q[list(gains)] = 0.0
        return q

    def labelled(self, p) -> tuple[np.ndarray, list[str]]:
        """Closed-loop poles at ``p``, labelled by continuity from the open loop (every gain from 0 to
        its value: what :func:`reactionboom.locus.closed_loop_poles` does)."""
        p = np.asarray(p, dtype=float)
        p0 = self.without(p, (*_GIMBAL_GAINS, *_WHEEL_GAINS))
        A0, dA = self.A(p0), self.A(p) - self.A(p0)
        scale = np.concatenate([[0.0], np.geomspace(1e-6, 1.0, 31)])
        _, loci = track(lambda a: A0 + a * dA, scale, [q.value for q in self.open_start])
        return loci[-1], [q.label for q in self.open_start]


# --- measures of a design -----------------------------------------------------------------------------
def _min_damping(poles, bands, band, *, skip_origin=True) -> tuple[float, int | None]:
    """Least damping ratio over one group (and the index of that pole); ``(inf, None)`` if empty.
    Poles at the origin (the free wheel's) have no damping ratio and are left out."""
    best, where = math.inf, None
    for k, (s, b) in enumerate(zip(poles, bands, strict=True)):
        if b != band or (skip_origin and abs(s) < 1e-12):
            continue
        z = _damping(complex(s))
        if z < best:
            best, where = z, k
    return best, where


def _damping(s: complex) -> float:
    w = abs(s)
    return -s.real / w if w > 0 else math.nan


def _frequency_response(A, b, c, d, omega) -> np.ndarray:
    """``c (j w I - A)^-1 b + d`` at each ``omega`` (rad/s), batched dense solves."""
    n = A.shape[0]
    omega = np.atleast_1d(omega)
    M = 1j * omega[:, None, None] * np.eye(n)[None] - A[None]
    x = np.linalg.solve(M, np.broadcast_to(b, (len(omega), n))[..., None])[..., 0]
    return x @ c + d


def attitude_bandwidth(A, b, c, d, *, w_ref: float, w_max: float, w_hint: float | None = None) -> float:
    """-3 dB bandwidth (rad/s) of the channel ``(A, b, c, d)``: the first frequency above ``w_ref`` where
    the magnitude falls below ``|G(j w_ref)| / sqrt(2)``; ``inf`` if it does not below ``w_max``.

    The magnitude is sampled at 4 points per decade up to ``w_hint / 8``, 12 per decade from there to
    ``8 w_hint`` and 4 per decade beyond (the hint is where the crossing is expected), and the first
    crossing is located by Brent's method.
    """
    g_ref = abs(_frequency_response(A, b, c, d, w_ref)[0])
    level = g_ref / math.sqrt(2.0)
    w_hint = math.sqrt(w_ref * w_max) if w_hint is None else min(max(w_hint, w_ref), w_max)
    a, z = max(w_ref, w_hint / 8.0), min(w_max, 8.0 * w_hint)

    def grid(lo, hi, per_decade):
        return np.geomspace(lo, hi, max(2, int(per_decade * math.log10(hi / lo)) + 1)) if hi > lo else np.zeros(0)

    w = np.unique(np.concatenate([[w_ref], grid(w_ref, a, 4), grid(a, z, 12), grid(z, w_max, 4)]))
    mag = np.abs(_frequency_response(A, b, c, d, w))
    below = np.nonzero(mag < level)[0]
    if len(below) == 0:
        return math.inf
    k = int(below[0])
    if k == 0:
        return w_ref

    def f(logw):
        return abs(_frequency_response(A, b, c, d, math.exp(logw))[0]) - level

    return math.exp(scipy.optimize.brentq(f, math.log(w[k - 1]), math.log(w[k]), xtol=1e-8))


def step_output(A, b, c, d, t_end: float, *, points: int = 3001, on_time: float | None = None):
    """``(t, y)`` of the channel after a unit step (or a pulse of length ``on_time``) at ``t = 0`` on a
    uniform grid, propagated exactly (:func:`reactionboom.response.propagate`)."""
    t = np.linspace(0.0, t_end, points)
    x, u = propagate(A, b, t, on_time=on_time if on_time is not None and on_time < t_end else None)
    return t, x @ c + d * u


def _slowest_time(poles) -> float:
    """``1 / min |Re s|`` over the stable poles away from the origin (s)."""
    re = [-s.real for s in poles if s.real < 0 and abs(s) > 1e-12]
    return 1.0 / min(re) if re else math.inf


# --- following a subset of poles ----------------------------------------------------------------------
def track_subset(matrix, values, start, *, rtol: float = 0.05, max_depth: int = 20):
    """Follow the poles ``start`` (a subset of the eigenvalues of ``matrix(values[0])``) along ``values``.

    Like :func:`reactionboom.locus.track`, but only the given poles are followed (each matched to an
    eigenvalue by minimum total distance from its linear prediction) and a step is refined until every
    followed pole moves less than ``rtol`` of its size -- or lands within ``rtol / 10`` of its size
    from the prediction -- and is three times closer to its match than to any other eigenvalue.  The
    flexible poles the gain margins follow are few, lightly damped and well apart, so this costs a few
    eigenvalue problems where following every pole (the slow ones fly as the gains grow) costs
    hundreds.  Returns ``(values, loci)``, ``loci[k, j]`` pole ``j`` at ``values[k]``.
    """
    values = [float(v) for v in values]
    cur = np.asarray(start, dtype=complex)
    out_v, out = [values[0]], [cur]
    pending = [(v, 0) for v in reversed(values[1:])]
    floor = None

    while pending:
        v, depth = pending[-1]
        ev = np.linalg.eigvals(matrix(v))
        if floor is None:  # poles within round-off of the origin cannot be resolved (and need not be)
            floor = 1e-9 * max(float(np.max(np.abs(ev))), 1e-300)
        prev = out[-1]
        pred = prev
        if len(out) > 1 and out_v[-1] != out_v[-2]:
            pred = prev + (prev - out[-2]) * ((v - out_v[-1]) / (out_v[-1] - out_v[-2]))
        cost = np.abs(pred[:, None] - ev[None, :])
        rows, cols = linear_sum_assignment(cost)
        new = np.empty_like(prev)
        new[rows] = ev[cols]
        size = np.maximum(np.maximum(np.abs(prev), np.abs(new)), floor)
        move = np.abs(new - prev)
        err = np.abs(new - pred)
        ok = (move <= rtol * size) | (err <= 0.1 * rtol * size) | (np.abs(prev) < floor)
        others = cost.copy()
        others[rows, cols] = np.inf
        gap = others.min(axis=1) if ev.size > 1 else np.full(len(prev), np.inf)
        ok &= (err <= gap / 3.0) | (gap < floor)
        if depth < max_depth and not np.all(ok):
            pending[-1] = (v, depth + 1)
            a = out_v[-1]
            pending.append((math.sqrt(a * v) if a > 0 and v > 0 else 0.5 * (a + v), depth + 1))
            continue
        pending.pop()
        out_v.append(v)
        out.append(new)
    return np.array(out_v), np.array(out)


# --- gain margins ----------------------------------------------------------------------------------
def _unstable(s, tol=STABILITY_TOLERANCE) -> bool:
    return s.real > tol * max(abs(s), 1e-300)


def _pair_indices(labels, prefix="flexible") -> dict[str, list[int]]:
    out: dict[str, list[int]] = {}
    for k, label in enumerate(labels):
        if label.startswith(prefix):
            out.setdefault(label, []).append(k)
    return out


def _crossing(matrix, lo, hi, poles_lo, going_unstable: bool, rtol=1e-5):
    """Bisect (geometrically) the scale where the followed poles cross, from ``lo`` (state ``not
    going_unstable``) to ``hi``; returns ``(scale, crossing frequency)``."""
    def state(poles):
        return any(_unstable(s) for s in poles)

    p_lo, p_hi = poles_lo, None
    while abs(hi - lo) > rtol * max(abs(hi), abs(lo)):
        mid = math.sqrt(lo * hi)
        _, seg = track_subset(matrix, [lo, mid], p_lo)
        if state(seg[-1]) == going_unstable:
            hi, p_hi = mid, seg[-1]
        else:
            lo, p_lo = mid, seg[-1]
    if p_hi is None:
        _, seg = track_subset(matrix, [lo, hi], p_lo)
        p_hi = seg[-1]
    return math.sqrt(lo * hi), max(abs(s.imag) for s in p_hi)


def flexible_margins(family: _Family, p, poles, labels, loop: str, *, points: int = 31,
                     rtol: float = 1e-5) -> list[FlexibleMargin]:
    """Gain margins of every flexible mode when the gains of ``loop`` are scaled (module docstring):
    ``points`` scale values per direction (logarithmic to :data:`MAX_GAIN_FACTOR` and its inverse), the
    flexible poles followed by :func:`track_subset`, crossings bisected to ``rtol``."""
    gains = _GIMBAL_GAINS if loop == "gimbal" else _WHEEL_GAINS
    p = np.asarray(p, dtype=float)
    A0 = family.A(family.without(p, gains))
    dA = family.A(p) - A0

    def matrix(k):
        return A0 + k * dA

    pairs = _pair_indices(labels)
    if not pairs:
        return []
    flat = [i for idx in pairs.values() for i in idx]
    where = {i: j for j, i in enumerate(flat)}
    start = np.asarray(poles)[flat]
    up_v, up = track_subset(matrix, np.geomspace(1.0, MAX_GAIN_FACTOR, points), start)
    dn_v, dn = track_subset(matrix, np.geomspace(1.0, 1.0 / MAX_GAIN_FACTOR, points), start)
    out = []
    for label, idx in pairs.items():
        cols = [where[i] for i in idx]
        s = poles[idx[0]] if poles[idx[0]].imag >= 0 else poles[idx[-1]]
        now_unstable = any(_unstable(poles[i]) for i in idx)
        found = {}
        for name, values, loci in (("up", up_v, up), ("down", dn_v, dn)):
            states = [any(_unstable(loci[j][c]) for c in cols) for j in range(len(values))]
            change = next((j for j in range(1, len(values)) if states[j] != now_unstable), None)
            if change is None:
                continue
            found[name] = _crossing(matrix, values[change - 1], values[change], loci[change - 1][cols],
                                    going_unstable=not now_unstable, rtol=rtol)
        k_up, f_up = found.get("up", (math.inf, math.nan))
        k_dn, f_dn = found.get("down", (0.0, math.nan))
        increase = k_up
        reduction = 1.0 / k_dn if k_dn > 0 else math.inf
        if now_unstable:  # the factor that stabilises, as its inverse (below 1)
            increase, reduction = 1.0 / k_up if math.isfinite(k_up) else 0.0, k_dn
        nearest = f_up if increase <= reduction else f_dn
        out.append(FlexibleMargin(label, loop, abs(s) / _HZ, _damping(complex(s)), increase, reduction,
                                  nearest / _HZ if math.isfinite(nearest) else math.nan))
    return out


# --- evaluation of one design ----------------------------------------------------------------------
@dataclass
class _Evaluation:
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


class _Designer:
    """Shared machinery of the tuners: one family, labelled poles followed from design to design."""

    def __init__(self, model: BoomModel, gimbal: GimbalLoop, wheel: WheelLoop, *, wheel_open: bool,
                 gimbal_open: bool = False):
        self.model = model
        self.family = _Family(model, gimbal, wheel, inputs=("theta_c", "F_J", "T_D"), outputs=("theta", "omega_w"))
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

        The first call labels them by continuity from the open loop (:meth:`_Family.labelled`); later
        calls follow every pole by continuity from the last design along the straight path between the
        two parameter vectors (:func:`track_subset` with all poles), so the labels -- and which filter a
        ``filter`` pole belongs to -- carry over.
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
        out = lam[order]
        self.bands = self._groups(V[:, order])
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
        out = []
        for k, label in enumerate(self.labels):
            if label.startswith("flexible"):
                out.append("flexible")
            elif label == "delay":
                out.append("delay")
            elif label == "filter":
                out.append("attitude" if self.family.filter_owner[k] == "gimbal" else "wheel-loop")
            elif label == "wheel":
                out.append("wheel-loop")
            else:
                out.append("wheel-loop" if abs(phi[k]) > abs(theta[k]) else "attitude")
        return out

    def bandwidth(self, p, w_hint: float) -> float:
        A, B, C, D = self.family.matrices(p)
        i, j = self.family.inputs.index("theta_c"), self.family.outputs.index("theta")
        w_ref = min(w_hint, self.omega0 if self.omega0 > 0 else w_hint) / 100.0
        return attitude_bandwidth(A, B[:, i], C[j], D[j, i], w_ref=w_ref, w_max=max(10 * w_hint, self.w_flex),
                                  w_hint=w_hint)

    def measure(self, p, *, w_hint: float | None = None, canonical: bool = False, margins: tuple = (),
                settling: bool = False, disturbance=None, coarse: bool = False) -> _Evaluation:
        p = np.asarray(p, dtype=float)
        poles = self.canonical(p) if canonical else self.poles(p)
        labels, bands = self.labels, self.bands
        ev = _Evaluation(p=p.copy(), poles=poles, labels=list(labels), bands=list(bands))
        ev.rigid, ev.rigid_at = _min_damping(poles, bands, "attitude")
        ev.libration, ev.libration_at = _min_damping(poles, bands, "wheel-loop")
        ev.flexible, ev.flexible_at = _min_damping(poles, bands, "flexible", skip_origin=False)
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
            ev.settling = self.settling_time(p, poles)
            ev.settling_simulated = self.simulated_settling(p, poles)
        if disturbance is not None:
            ev.wheel_speed = self.peak_wheel_speed(p, poles, *disturbance)
        return ev

    def settling_time(self, p, poles) -> float:
        """2 % envelope settling time (s) of the attitude group (module docstring)."""
        sigma = [-s.real for s, b in zip(poles, self.bands, strict=True) if b == "attitude" and abs(s) > 1e-12]
        if not sigma or min(sigma) <= 0:
            return math.inf
        return math.log(50.0) / min(sigma)

    def simulated_settling(self, p, poles) -> float:
        """2 % settling time (s) of the simulated ``theta`` step (linear, Pade delay)."""
        A, B, C, D = self.family.matrices(p)
        i, j = self.family.inputs.index("theta_c"), self.family.outputs.index("theta")
        if any(_unstable(s) for s in poles):
            return math.inf
        slow = [s for s in poles if abs(s) > 1e-12 and s.real < 0 and abs(s) < self.w_flex / 3]
        t_end = 12.0 / min(-s.real for s in slow) if slow else 1e5
        t, y = step_output(A, B[:, i], C[j], D[j, i], t_end, points=4001)
        g_dc = _dc_gain(A, B[:, i], C[j], D[j, i])
        ts = settling_time(t, y, final=g_dc) if np.isfinite(g_dc) else math.nan
        return math.inf if math.isnan(ts) else ts

    def peak_wheel_speed(self, p, poles, kind: str, level: float, firing: float) -> float:
        A, B, C, D = self.family.matrices(p)
        i = self.family.inputs.index("T_D" if kind == "torque" else "F_J")
        j = self.family.outputs.index("omega_w")
        if any(_unstable(s) for s in poles if abs(s) > 1e-12):
            return math.inf
        t_end = min(20.0 * _slowest_time(poles), 2e7)
        on = None if kind == "torque" else firing
        _, y = step_output(A, B[:, i], C[j], D[j, i], max(t_end, 10 * (firing or 0)), points=4001, on_time=on)
        peak = float(np.max(np.abs(y)))
        if kind == "torque":
            peak = max(peak, abs(_dc_gain(A, B[:, i], C[j], D[j, i])))
        return abs(level) * peak


def _dc_gain(A, b, c, d) -> float:
    try:
        return float(c @ np.linalg.solve(-A, b) + d)
    except np.linalg.LinAlgError:
        return math.nan


# --- requirement checks ----------------------------------------------------------------------------
def _check_damping(name, value, *, upper=None):
    value = check_finite(name, value, positive=True)
    if upper is not None and value >= upper:
        raise ParameterError(f"{name} must be below {upper:g}, got {value!r}")
    return value


def _pole_text(poles, labels, k) -> str:
    if k is None:
        return ""
    s = complex(poles[k])
    return f"{labels[k]} at {abs(s) / _HZ:.4g} Hz"


def _slack(achieved, required):
    """Relative slack of an ``achieved >= required`` bound (negative when broken)."""
    if not np.isfinite(achieved):
        return 10.0 if achieved > 0 else -10.0
    return min((achieved - required) / abs(required), 10.0)


@dataclass
class _Fit:
    """An attitude fit at one roll-off corner."""

    ok: bool
    p: np.ndarray
    f_d: float
    z_d: float
    bandwidth: float
    rigid: float
    note: str = ""


class _GimbalDesign:
    """The gimbal tuner's steps (module docstring, 'Methods')."""

    def __init__(self, model, *, w_bw, rigid_damping, delay, pade_order, roll_off, lowpass_order, wheel,
                 min_gain_margin, min_flexible_damping):
        self.model = model
        self.w_bw = w_bw
        self.zeta = rigid_damping
        self.gm, self.zeta_f = min_gain_margin, min_flexible_damping
        self.place = roll_off == "place"
        self.w_flex = float(model.resonances().flexible[0])
        if self.place:
            roll = RollOff(lowpass_frequency=min(5.0 * w_bw, 0.5 * self.w_flex), lowpass_order=lowpass_order)
        else:
            roll = roll_off
        K_B, D_B = rigid_body_gimbal_gains(model, w_bw / _HZ, rigid_damping)
        self.gimbal0 = GimbalLoop(K_B=K_B, D_B=D_B, delay=delay, pade_order=pade_order, roll_off=roll)
        self.wheel_open = wheel is None
        self.wheel = WheelLoop(K_W=0.0, D_W=0.0) if wheel is None else wheel
        self.designer = _Designer(model, self.gimbal0, self.wheel, wheel_open=self.wheel_open)
        self.family = self.designer.family
        self.p0 = self.family.params(self.gimbal0, self.wheel)
        self.evaluations = 0

    def point(self, f_d, z_d, w_c=None) -> np.ndarray:
        K_B, D_B = rigid_body_gimbal_gains(self.model, f_d, z_d)
        p = self.p0.copy()
        p[0], p[1] = K_B, D_B
        if w_c is not None:
            p[2] = w_c
        return p

    def solve_frequency(self, z_d, w_c, f_guess, w_target):
        """``f_d`` giving the bandwidth ``w_target`` (secant in log-log); ``(f_d, bandwidth)``."""
        def bw(f):
            self.evaluations += 1
            return self.designer.bandwidth(self.point(f, z_d, w_c), w_target)

        f_lo, f_hi = w_target / _HZ / 20.0, 20.0 * w_target / _HZ  # the rigid-body map is off by far less

        def clip(f):
            return min(max(f, f_lo), f_hi)

        f0, b0 = f_guess, bw(f_guess)
        if not np.isfinite(b0):
            return f0, b0
        f1 = clip(f0 * w_target / b0)
        b1 = bw(f1)
        for _ in range(12):
            if not np.isfinite(b1):
                return f1, b1
            if abs(b1 / w_target - 1.0) < 1e-6:
                break
            slope = (math.log(b1) - math.log(b0)) / (math.log(f1) - math.log(f0)) if f1 != f0 else 1.0
            if not slope > 0.05:
                slope = 1.0
            f0, b0 = f1, b1
            f1 = clip(math.exp(math.log(f1) + (math.log(w_target) - math.log(b1)) / slope))
            if f1 == f0:
                break
            b1 = bw(f1)
        return f1, b1

    def fit(self, w_c, w_target) -> _Fit:
        """The least design damping ``zeta_d`` (and its ``f_d``) that meets the rigid damping at the
        bandwidth ``w_target`` with the corner ``w_c``."""
        cache = {}
        guess = [w_target / _HZ]
        self.designer.anchor = None  # label afresh from the open loop at each corner

        def rigid_at(z_d):
            if z_d in cache:
                return cache[z_d]
            f_d, b = self.solve_frequency(z_d, w_c, guess[0], w_target)
            if np.isfinite(b):
                guess[0] = f_d
            p = self.point(f_d, z_d, w_c)
            poles = self.designer.poles(p)
            r, _ = _min_damping(poles, self.designer.bands, "attitude")
            cache[z_d] = (r, f_d, b, p)
            return cache[z_d]

        goal = self.zeta * (1.0 + DESIGN_MARGIN)
        # the attitude damping is not monotonic in zeta_d (the filter's pair and the rigid pair trade
        # places; it may be met only in a narrow window): a grid, its maximum refined by bounded Brent,
        # then the least zeta_d meeting the requirement, bisected below the first grid point that does
        grid = self.zeta * np.geomspace(0.1, 3.0, 13)
        values = []
        for z in grid:  # up to the first grid point that meets it
            values.append(rigid_at(float(z))[0])
            if values[-1] >= goal:
                break
        k = int(np.argmax(values))
        a, b = float(grid[max(k - 1, 0)]), float(grid[min(k + 1, len(grid) - 1)])
        if values[k] < goal and b > a:
            scipy.optimize.minimize_scalar(lambda x: -rigid_at(math.exp(x))[0], bounds=(math.log(a), math.log(b)),
                                           method="bounded", options={"xatol": 1e-3, "maxiter": 16})
        meets = sorted(z for z in cache if cache[z][0] >= goal)
        if not meets:  # the rigid damping is out of reach at this corner: the best try
            z_best = max(cache, key=lambda z: cache[z][0])
            r, f_d, b, p = cache[z_best]
            return _Fit(False, p, f_d, z_best, b, r, "rigid damping out of reach")
        hi = meets[0]
        below = [z for z in cache if z < hi and cache[z][0] < goal]
        if below:
            lo = max(below)
            try:
                z_root = scipy.optimize.brentq(lambda x: rigid_at(x)[0] - goal, lo, hi, xtol=1e-5 * hi)
                hi = z_root if rigid_at(z_root)[0] >= goal else hi
            except ValueError:
                pass
        r, f_d, b, p = rigid_at(hi)
        return _Fit(bool(np.isfinite(b) and abs(b / w_target - 1) < EQUALITY_RTOL / 10), p, f_d, hi, b, r)

    def score(self, fit: _Fit) -> tuple[float, _Evaluation]:
        """Worst relative slack of the flexible requirements (and stability) of a fit."""
        ev = self.designer.measure(fit.p, margins=("gimbal",), coarse=True)
        gm = min((m.margin for m in ev.margins), default=math.inf)
        s = min(_slack(gm, self.gm), _slack(ev.flexible, self.zeta_f), _slack(-ev.stable, 1e-9))
        if not fit.ok:
            s = -20.0 + _slack(fit.rigid, self.zeta)
        return s, ev

    def place_corner(self, w_target, *, refine=True, points=7) -> tuple[_Fit, float]:
        lo, hi = math.log(CORNER_SEPARATION * w_target), math.log(max(self.w_flex, 1.5 * CORNER_SEPARATION * w_target))
        grid = np.linspace(lo, hi, points)
        results = {}

        def objective(x):
            if x not in results:
                fit = self.fit(math.exp(x), w_target)
                results[x] = (self.score(fit)[0], fit)
            return -results[x][0]

        for x in grid:
            objective(float(x))
        best = max(results, key=lambda k: results[k][0])
        if refine:
            k = int(np.argmin(np.abs(grid - best)))
            a, b = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
            if b > a:
                scipy.optimize.minimize_scalar(objective, bounds=(a, b), method="bounded",
                                               options={"xatol": 2e-3, "maxiter": 12})
            best = max(results, key=lambda k: results[k][0])
        return results[best][1], results[best][0]

    def design(self, w_target, *, refine=True, points=7) -> _Fit:
        if self.place:
            fit, _ = self.place_corner(w_target, refine=refine, points=points)
            return fit
        return self.fit(None if not self.family.has_corner[0] else self.p0[2], w_target)

    def feasible(self, w_target) -> bool:
        """Whether the design at this bandwidth meets the rigid and flexible requirements."""
        fit = self.design(w_target)
        return fit.ok and self.score(fit)[0] >= 0.0


def _check_roll_off(roll_off, name="roll_off"):
    if roll_off is None or roll_off == "none":
        return None
    if roll_off == "place" or isinstance(roll_off, RollOff):
        return roll_off
    raise ParameterError(f"{name} must be 'place', a RollOff or None, got {roll_off!r}")


def _check_order(order):
    if isinstance(order, bool) or order not in (1, 2):
        raise ParameterError(f"lowpass_order must be 1 or 2, got {order!r}")
    return order


def _check_other_loop(loop, cls, name):
    if loop is not None and not isinstance(loop, cls):
        raise ParameterError(f"{name} must be a {cls.__name__} or None, got {type(loop).__name__}")
    return loop


def _second_order_settling(zeta: float) -> float:
    """``omega_n t_s`` of the 2 % settling of a second-order step (envelope), and the ratio of its -3 dB
    bandwidth to ``omega_n``: used only for the first guess of a settling-time design."""
    z = min(zeta, 0.99)
    return -math.log(0.02 * math.sqrt(1 - z * z)) / z


def _bandwidth_ratio(zeta: float) -> float:
    z2 = min(zeta, 1.5) ** 2
    return math.sqrt(1 - 2 * z2 + math.sqrt(4 * z2 * z2 - 4 * z2 + 2))


def tune_gimbal_loop(model: BoomModel, *, bandwidth_hz: float | None = None, settling_time: float | None = None,
                     rigid_damping: float = DEFAULT_RIGID_DAMPING, delay: float = DEFAULT_DELAY,
                     min_gain_margin: float = DEFAULT_MIN_GAIN_MARGIN,
                     min_flexible_damping: float = DEFAULT_MIN_FLEXIBLE_DAMPING, roll_off="place",
                     lowpass_order: int = 2, pade_order: int = DEFAULT_PADE_ORDER,
                     wheel: WheelLoop | None = DEFAULT_WHEEL_LOOP, diagnose: bool = True) -> TuningResult:
    """Tune ``K_B``, ``D_B`` (and the rate roll-off's corner) of the gimbal loop to requirements.

    Parameters
    ----------
    model : BoomModel
    bandwidth_hz : float, optional
        Closed-loop attitude bandwidth (Hz; -3 dB of ``theta / theta_c``).  Default
        :data:`DEFAULT_BANDWIDTH_HZ` unless ``settling_time`` is given.
    settling_time : float, optional
        2 % settling time of the attitude after a command step (s), instead of a bandwidth.
    rigid_damping : float
        Least damping ratio of the attitude poles.
    delay : float
        Rate pick-off delay (s), in the loop as a Pade approximation of ``pade_order``.
    min_gain_margin : float
        Least gain margin at every flexible resonance (a factor, > 1).
    min_flexible_damping : float
        Least damping ratio of every flexible mode.
    roll_off : "place", RollOff or None
        ``"place"``: a Butterworth low-pass of ``lowpass_order`` on the rate path, its corner tuned; a
        :class:`~reactionboom.loops.RollOff`: kept as given; ``None``: no filter.
    wheel : WheelLoop or None
        The wheel loop, closed during the tuning (``None``: open).
    diagnose : bool
        When infeasible, also search the highest bandwidth that meets the other requirements.

    Returns
    -------
    TuningResult
        ``result.loop`` the GimbalLoop; ``result.feasible`` and ``result.reason``.

    Examples
    --------
    >>> import reactionboom as rb
    >>> result = tune_gimbal_loop(rb.BoomModel(rb.nominal(), n_modes=4))
    >>> result.feasible, round(result.requirement("bandwidth_hz").achieved, 6)
    (True, 0.0002)
    """
    t0 = time.perf_counter()
    check_model(model)
    if bandwidth_hz is not None and settling_time is not None:
        raise ParameterError("give bandwidth_hz or settling_time, not both")
    rigid_damping = _check_damping("rigid_damping", rigid_damping, upper=1.0)
    delay = check_finite("delay", delay, nonnegative=True)
    min_gain_margin = check_finite("min_gain_margin", min_gain_margin)
    if not min_gain_margin > 1.0:
        raise ParameterError(f"min_gain_margin must exceed 1 (a factor on the gains), got {min_gain_margin!r}")
    min_flexible_damping = _check_damping("min_flexible_damping", min_flexible_damping, upper=1.0)
    roll_off = _check_roll_off(roll_off)
    lowpass_order = _check_order(lowpass_order)
    wheel = _check_other_loop(wheel, WheelLoop, "wheel")
    if settling_time is not None:
        settling_time = check_finite("settling_time", settling_time, positive=True)
        zeta = rigid_damping
        w_bw = _second_order_settling(zeta) / settling_time * _bandwidth_ratio(zeta)
    else:
        f = DEFAULT_BANDWIDTH_HZ if bandwidth_hz is None else check_finite("bandwidth_hz", bandwidth_hz, positive=True)
        w_bw = _HZ * f
    design = _GimbalDesign(model, w_bw=w_bw, rigid_damping=rigid_damping, delay=delay, pade_order=pade_order,
                           roll_off=roll_off, lowpass_order=lowpass_order, wheel=wheel,
                           min_gain_margin=min_gain_margin, min_flexible_damping=min_flexible_damping)
    fit = design.design(w_bw)
    if settling_time is not None:
        fit, w_bw = _correct_settling(design, fit, w_bw, settling_time)
    ev = design.designer.measure(fit.p, w_hint=w_bw, canonical=True, margins=("gimbal",),
                                 settling=settling_time is not None)
    gimbal, wheel_out = design.family.loops(fit.p)
    reqs = _gimbal_requirements(ev, w_bw if settling_time is None else None, settling_time, rigid_damping, delay,
                                min_gain_margin, min_flexible_damping, gimbal)
    reason = ""
    if not all(r.met for r in reqs):
        reason = _gimbal_reason(design, ev, reqs, w_bw, delay, diagnose and settling_time is None, settling_time)
    method = ("rigid-body synthesis, then K_B, D_B refined on the full flexible model for the bandwidth and the "
              "rigid damping" + (", the roll-off corner placed for the largest flexible slack" if design.place else ""))
    return _result("gimbal", model, gimbal, None if wheel is None else wheel_out, ev, reqs, reason, method,
                   time.perf_counter() - t0)


def _correct_settling(design: _GimbalDesign, fit: _Fit, w_bw: float, target: float):
    """The bandwidth target whose full design (corner placed afresh) gives the attitude poles' settling
    time ``target``: secant iteration in log-log from the second-order estimate, bisection once a
    bracket is known; returns the design with the settling time nearest below ``target`` (or the
    nearest at all when none is below)."""
    def settle(w, f=None):
        if f is None:  # one fit per trial: the corner at the separation rule (or the kept corner)
            w_c = CORNER_SEPARATION * w if design.place else (design.p0[2] if design.family.has_corner[0] else None)
            f = design.fit(w_c, w)
        poles = design.designer.poles(f.p)
        t = design.designer.settling_time(f.p, poles) if f.ok else math.inf
        return t, f

    tries = {w_bw: settle(w_bw, fit)}
    w0, w1 = w_bw, None
    t0 = tries[w0][0]
    w1 = w0 * t0 / target if np.isfinite(t0) else w0 * 1.2
    for _ in range(8):
        if w1 not in tries:
            tries[w1] = settle(w1)
        t1 = tries[w1][0]
        if np.isfinite(t1) and abs(t1 / target - 1.0) < 0.01:
            break
        below = [w for w, (t, _) in tries.items() if t <= target]
        above = [w for w, (t, _) in tries.items() if t > target]
        if below and above and np.isfinite(t0) and np.isfinite(t1):
            lo, hi = max(below, key=lambda w: tries[w][0]), min(above, key=lambda w: tries[w][0])
            w_next = math.sqrt(lo * hi)
        elif np.isfinite(t0) and np.isfinite(t1) and w1 != w0 and t1 != t0:
            slope = (math.log(t1) - math.log(t0)) / (math.log(w1) - math.log(w0))
            w_next = math.exp(math.log(w1) + (math.log(target) - math.log(t1)) / (slope if slope < -0.05 else -1.0))
        else:
            w_next = w1 * (1.2 if not np.isfinite(t1) else t1 / target)
        w0, t0, w1 = w1, t1, w_next
    below = [w for w, (t, _) in tries.items() if t <= target]
    w_best = max(below, key=lambda w: tries[w][0]) if below else min(tries, key=lambda w: tries[w][0])
    full = design.design(w_best)  # the corner placed properly at the bandwidth found
    t_full = settle(w_best, full)[0]
    if t_full <= max(target, tries[w_best][0]):
        return full, w_best
    return tries[w_best][1], w_best


def _gimbal_requirements(ev: _Evaluation, w_bw, settling_time, rigid_damping, delay, gm, zeta_f, gimbal):
    reqs = []
    if w_bw is not None:
        ach = ev.bandwidth / _HZ
        reqs.append(Requirement("bandwidth_hz", "attitude bandwidth (-3 dB of theta/theta_c)", "==", w_bw / _HZ, ach,
                                "Hz", bool(np.isfinite(ach) and abs(ach / (w_bw / _HZ) - 1) <= EQUALITY_RTOL)))
    if settling_time is not None:
        reqs.append(Requirement("settling_time", "2 % envelope settling time of the attitude poles", "<=",
                                settling_time, ev.settling, "s",
                                bool(ev.settling <= settling_time * (1 + EQUALITY_RTOL)),
                                f"the simulated theta step is within 2 % after {_num(ev.settling_simulated)} s"))
    reqs.append(_at_least("rigid_damping", "least damping ratio of the attitude poles", rigid_damping, ev.rigid, "",
                          _pole_text(ev.poles, ev.labels, ev.rigid_at)))
    reqs.append(Requirement("delay", "rate pick-off delay designed for", "==", delay, gimbal.delay, "s",
                            gimbal.delay == delay))
    reqs += _margin_requirements(ev, gm, zeta_f, ("gimbal",))
    return reqs


def _at_least(name, description, required, achieved, unit, detail="") -> Requirement:
    return Requirement(name, description, ">=", required, achieved, unit, bool(achieved >= required), detail)


def _margin_requirements(ev: _Evaluation, gm, zeta_f, loops) -> list[Requirement]:
    out = []
    for loop in loops:
        ms = [m for m in ev.margins if m.loop == loop]
        worst = min(ms, key=lambda m: m.margin, default=None)
        value = worst.margin if worst is not None else math.inf
        detail = "" if worst is None else f"{worst.label} at {worst.frequency_hz:.4g} Hz"
        if worst is not None and math.isfinite(worst.crossing_hz):
            detail += f", crossing at {worst.crossing_hz:.4g} Hz"
        name = "min_gain_margin" if len(loops) == 1 else f"min_gain_margin_{loop}"
        out.append(_at_least(name, f"least gain margin of the {loop} loop at every flexible resonance", gm, value,
                             "", detail))
    out.append(_at_least("min_flexible_damping", "least damping ratio of the flexible modes", zeta_f, ev.flexible,
                         "", _pole_text(ev.poles, ev.labels, ev.flexible_at)))
    out.append(Requirement("stability", "largest Re(s)/|s| of the poles the loops govern", "<", 0.0, ev.stable, "",
                           bool(ev.stable < 0.0), _pole_text(ev.poles, ev.labels, ev.stable_at)))
    return out


def _gimbal_reason(design: _GimbalDesign, ev: _Evaluation, reqs, w_bw, delay, diagnose, settling_time=None) -> str:
    model = design.model
    f_anti = float(model.antiresonances().flexible[0]) / _HZ
    f_res = design.w_flex / _HZ
    failed = [r for r in reqs if not r.met]
    asked = (f"bandwidth {w_bw / _HZ:.4g} Hz" if settling_time is None else
             f"settling time {settling_time:.4g} s (bandwidth {w_bw / _HZ:.4g} Hz)")
    head = f"{asked} requested with a {delay:g} s rate pick-off delay: not feasible"
    if diagnose:
        limit = _feasible_bandwidths(design, w_bw)
        if limit is None:
            head += (f". No attitude bandwidth from {w_bw / _HZ / 256:.3g} to {256 * w_bw / _HZ:.3g} Hz meets the "
                     "other requirements")
        else:
            lo, hi = limit
            other = ", ".join(f"{r.description.replace('least ', '')} {r.relation} {_num(r.required)}"
                              for r in reqs if r.name in ("rigid_damping", "min_gain_margin", "min_flexible_damping"))
            down = hi < w_bw  # (lo, hi) brackets the edge: feasible below it (down) or above it (up)
            which = "highest" if down else "lowest"
            edge, beyond = (lo, hi) if down else (hi, lo)
            limit = _limiting(design, beyond)
            head += (f". The {which} attitude bandwidth meeting the other requirements ({other}) is "
                     f"{edge / _HZ:.4g} Hz" + (f", limited by {limit}" if limit else ""))
    head += (f" (first flexible antiresonance {f_anti:.4g} Hz, first flexible resonance {f_res:.4g} Hz)")
    parts = []
    for r in failed:
        if r.name == "bandwidth_hz":
            parts.append(f"bandwidth {_num(r.achieved)} Hz")
        elif r.name == "settling_time":
            parts.append(f"settling time {_num(r.achieved)} s")
        elif r.name == "rigid_damping":
            parts.append(f"rigid damping {_num(r.achieved)} < {r.required:g} ({r.detail})")
        elif r.name.startswith("min_gain_margin"):
            parts.append(f"flexible gain margin {_num(r.achieved)} < {r.required:g} ({r.detail})")
        elif r.name == "min_flexible_damping":
            parts.append(f"flexible damping {_num(r.achieved)} < {r.required:g} ({r.detail})")
        elif r.name == "stability":
            parts.append(f"unstable: {r.detail} has Re(s)/|s| = {r.achieved:.3g}")
    return head + ". The best design at the requested bandwidth gives: " + "; ".join(parts) + "."


def _limiting(design: _GimbalDesign, w: float) -> str:
    """Which requirement fails first just beyond the feasible edge, at bandwidth ``w``."""
    fit = design.design(w)
    if not fit.ok:
        return f"the rigid damping ({_num(fit.rigid)} at {w / _HZ:.4g} Hz)"
    ev = design.designer.measure(fit.p, margins=("gimbal",), coarse=True)
    worst = min(ev.margins, key=lambda m: m.margin, default=None)
    slacks = {"gm": _slack(worst.margin if worst else math.inf, design.gm),
              "zf": _slack(ev.flexible, design.zeta_f)}
    if slacks["gm"] <= slacks["zf"] and worst is not None:
        return (f"the gain margin at {worst.label} ({worst.frequency_hz:.4g} Hz): {_num(worst.margin)} at "
                f"{w / _HZ:.4g} Hz")
    return f"the flexible damping ({_pole_text(ev.poles, ev.labels, ev.flexible_at)}): {_num(ev.flexible)}"


def _feasible_bandwidths(design: _GimbalDesign, w_bw: float):
    """``(lo, hi)`` (rad/s) bracketing the edge of the feasible bandwidths nearest ``w_bw`` (infeasible),
    bisected geometrically to 3 %; ``None`` when no bandwidth within a factor 256 is feasible.  The scan
    goes toward the default bandwidth and tries it first when it lies on the way."""
    w_def = _HZ * DEFAULT_BANDWIDTH_HZ
    down = w_bw > w_def
    step = 0.5 if down else 2.0
    candidates = [w_bw * step**k for k in range(1, 9)]
    if (w_def < w_bw) if down else (w_def > w_bw):
        candidates.insert(0, w_def)
    good = next((w for w in candidates if design.feasible(w)), None)
    if good is None:
        return None
    bad = w_bw
    if down:  # the nearest infeasible bandwidth above the feasible one
        bad = min([w for w in candidates if w > good] + [w_bw])
    else:
        bad = max([w for w in candidates if w < good] + [w_bw])
    while max(good, bad) / min(good, bad) > 1.03:
        mid = math.sqrt(good * bad)
        if design.feasible(mid):
            good = mid
        else:
            bad = mid
    return (good, bad) if down else (bad, good)


def _result(tuned, model, gimbal, wheel, ev: _Evaluation, reqs, reason, method, elapsed) -> TuningResult:
    order = np.argsort(np.abs(ev.poles), kind="stable")
    poles = tuple(Pole(complex(ev.poles[k]), ev.labels[k]) for k in order)
    groups = tuple(ev.bands[k] for k in order)
    return TuningResult(tuned, gimbal, wheel, model, tuple(reqs), poles, groups, tuple(ev.margins), reason, method,
                        elapsed, closed_loop(model, gimbal, wheel))


# --- the wheel loop ------------------------------------------------------------------------------------
def _libration_frequency(model: BoomModel) -> float:
    """``w_l`` (rad/s) of the rigid-body wheel synthesis: the boom's gravity-gradient libration with the
    vehicle held (``K_tb / M_tb``, :func:`reactionboom.loops.rigid_body_wheel_gains`)."""
    from .loops import _rigid_blocks

    M, K = _rigid_blocks(model)
    return math.sqrt(max(K[0, 1] / M[0, 1], 0.0))


class _WheelDesign:
    """The wheel tuner's steps (module docstring, 'Methods')."""

    def __init__(self, model, *, gimbal, libration_damping, rolloff_factor, lowpass_order, disturbance,
                 min_gain_margin, min_flexible_damping, wheel_speed_limit=math.inf):
        self.model = model
        self.limit = wheel_speed_limit
        self.omega0 = model.config.orbit.rate
        self.zeta = libration_damping
        self.gm, self.zeta_f = min_gain_margin, min_flexible_damping
        self.w_l = _libration_frequency(model)
        self.disturbance = disturbance
        roll = None if rolloff_factor is None else RollOff(lowpass_frequency=rolloff_factor * self.omega0,
                                                           lowpass_order=lowpass_order)
        K_W, D_W = rigid_body_wheel_gains(model, 3.0 * self.omega0 / _HZ, 0.7)
        self.wheel0 = WheelLoop(K_W=K_W, D_W=D_W, roll_off=roll)
        self.gimbal = gimbal
        self.designer = _Designer(model, gimbal, self.wheel0, wheel_open=False)
        self.family = self.designer.family
        self.p0 = self.family.params(gimbal, self.wheel0)
        self.w_att = self.designer.bandwidth(self.p0, _attitude_hint(model, gimbal))

    def point(self, f_d, z_d) -> np.ndarray:
        K_W, D_W = rigid_body_wheel_gains(self.model, f_d, z_d)
        p = self.p0.copy()
        p[3], p[4] = K_W, K_W * D_W
        return p

    def libration(self, p) -> float:
        poles = self.designer.poles(p)
        return _min_damping(poles, self.designer.bands, "wheel-loop")[0]

    def fit(self, f_d, zeta_target) -> tuple[bool, float, np.ndarray, float]:
        """The least design damping at ``f_d`` that meets ``zeta_target``: ``(ok, z_d, p, achieved)``."""
        cache = {}
        self.designer.anchor = None  # label afresh from the open loop at each design frequency

        def lib(z):
            if z not in cache:
                p = self.point(f_d, z)
                cache[z] = (self.libration(p), p)
            return cache[z]

        goal = zeta_target * (1.0 + DESIGN_MARGIN)
        z = zeta_target
        if lib(z)[0] >= goal:
            lo, hi = None, z
            while z > 0.05:
                z /= 1.2
                if lib(z)[0] < goal:
                    lo = z
                    break
                hi = z
        else:
            lo, hi = z, None
            while z < 5.0:
                z *= 1.2
                if lib(z)[0] >= goal:
                    hi = z
                    break
                lo = z
        if hi is None:
            z_best = max(cache, key=lambda k: cache[k][0])
            return False, z_best, cache[z_best][1], cache[z_best][0]
        if lo is not None:
            try:
                root = scipy.optimize.brentq(lambda x: lib(x)[0] - goal, lo, hi, xtol=1e-5 * hi)
                hi = root if lib(root)[0] >= goal else hi
            except ValueError:
                pass
        return True, hi, lib(hi)[1], lib(hi)[0]

    def speed(self, p) -> float:
        poles = self.designer.poles(p)
        return self.designer.peak_wheel_speed(p, poles, *self.disturbance)

    def design(self, zeta_target, *, refine=True, points=9):
        """The fit at the rigid-body default frequency (three times the orbital rate) if it keeps within
        the wheel-speed limit; otherwise, over design frequencies, the fit with the least peak wheel speed.
        Returns ``(ok, p, speed)``."""
        f_default = 3.0 * self.omega0 / _HZ
        if f_default > 1.05 * self.w_l / _HZ:
            ok, _, p, _ = self.fit(f_default, zeta_target)
            if ok:
                v = self.speed(p)
                if v <= self.limit:
                    return ok, p, v
        lo = math.log(1.02 * self.w_l / _HZ)  # the least speed lies near w_l: a fast speed loop, all damping
        top = min(self.w_att / 2.0, 12.0 * self.w_l) if np.isfinite(self.w_att) else 12.0 * self.w_l
        hi = math.log(max(top, 1.3 * self.w_l) / _HZ)
        results = {}

        def objective(x):
            if x not in results:
                ok, _, p, achieved = self.fit(math.exp(x), zeta_target)
                v = self.speed(p) if ok else math.inf
                results[x] = (ok, p, v, achieved)
            ok, _, v, achieved = results[x]
            return v if ok else 1e30 * (1.0 + zeta_target - achieved)

        grid = np.linspace(lo, hi, points)
        for x in grid:
            objective(float(x))
        if refine:
            best = min(results, key=objective)
            k = int(np.argmin(np.abs(grid - best)))
            a, b = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
            if b > a and results[best][0]:
                scipy.optimize.minimize_scalar(objective, bounds=(a, b), method="bounded",
                                               options={"xatol": 2e-3, "maxiter": 12})
        best = min(results, key=objective)
        ok, p, v, _ = results[best]
        return ok, p, v


def _attitude_hint(model: BoomModel, gimbal: GimbalLoop) -> float:
    """Where to look for the attitude bandwidth of a gimbal loop: its rigid-body natural frequency."""
    from .loops import _rigid_blocks

    M, _ = _rigid_blocks(model)
    r = M[0, 1] / M[0, 0]
    J_rel = M[1, 1] - M[0, 1] ** 2 / M[0, 0]
    return math.sqrt(max(r * gimbal.K_B / J_rel, 1e-30))


def _check_disturbance(disturbance, level, firing):
    if disturbance not in DISTURBANCES:
        raise ParameterError(f"disturbance must be one of {', '.join(repr(d) for d in DISTURBANCES)}, "
                             f"got {disturbance!r}")
    level = DEFAULT_DISTURBANCE_LEVEL[disturbance] if level is None else check_finite("disturbance_level", level)
    if level == 0.0:
        raise ParameterError("disturbance_level must be non-zero (N m for a torque, N for a thrust)")
    firing = check_finite("firing", firing, positive=True)
    return disturbance, level, firing


def tune_wheel_loop(model: BoomModel, *, libration_damping: float = DEFAULT_LIBRATION_DAMPING,
                    rolloff_factor: float | None = DEFAULT_ROLLOFF_FACTOR, lowpass_order: int = 2,
                    wheel_speed_limit: float = DEFAULT_WHEEL_SPEED_LIMIT, disturbance: str = DEFAULT_DISTURBANCE,
                    disturbance_level: float | None = None, firing: float = DEFAULT_FIRING,
                    min_gain_margin: float = DEFAULT_MIN_GAIN_MARGIN,
                    min_flexible_damping: float = DEFAULT_MIN_FLEXIBLE_DAMPING,
                    gimbal: GimbalLoop = DEFAULT_GIMBAL_LOOP, diagnose: bool = True) -> TuningResult:
    """Tune ``K_W``, ``D_W`` of the wheel loop to requirements, the gimbal loop closed.

    Parameters
    ----------
    model : BoomModel
        With the orbit on (the wheel loop damps the gravity-gradient libration).
    libration_damping : float
        Least damping ratio of the wheel-loop group (the boom libration, the wheel, the angle filter).
    rolloff_factor : float or None
        Corner of the Butterworth low-pass on the root-angle signal, as a multiple of the orbital rate
        (above 2: "well above twice the orbital rate"); ``None`` for no filter.
    lowpass_order : int
        1 or 2.
    wheel_speed_limit : float
        Largest wheel speed (rad/s) allowed in the response to the disturbance.
    disturbance : {"torque", "thrust"}
        A constant torque on the boom (``T_D``, N m) or a station-keeping firing (``F_J``, N, for
        ``firing`` seconds).
    disturbance_level : float, optional
        Its size (default :data:`DEFAULT_DISTURBANCE_LEVEL`).
    firing : float
        Length of a thrust firing (s).
    min_gain_margin, min_flexible_damping : float
        As :func:`tune_gimbal_loop` (the margin is the wheel loop's).
    gimbal : GimbalLoop
        The gimbal loop, closed during the tuning.
    diagnose : bool
        When the wheel-speed limit is broken, also find the largest libration damping it allows.

    Returns
    -------
    TuningResult
    """
    t0 = time.perf_counter()
    check_model(model)
    if model.config.orbit.rate == 0.0:
        raise TuningError("the wheel loop damps the gravity-gradient libration; with the orbit off there is none "
                          "(give an orbit rate)")
    if not isinstance(gimbal, GimbalLoop):
        raise TuningError("the wheel loop damps the libration of vehicle and boom held together by the gimbal loop: "
                          f"give a GimbalLoop, got {type(gimbal).__name__}")
    libration_damping = _check_damping("libration_damping", libration_damping, upper=1.0)
    if rolloff_factor is not None:
        rolloff_factor = check_finite("rolloff_factor", rolloff_factor)
        if not rolloff_factor > 2.0:
            raise ParameterError(f"rolloff_factor must exceed 2 (the corner is rolled off well above twice the "
                                 f"orbital rate), got {rolloff_factor!r}")
    lowpass_order = _check_order(lowpass_order)
    wheel_speed_limit = check_finite("wheel_speed_limit", wheel_speed_limit, positive=True)
    dist = _check_disturbance(disturbance, disturbance_level, firing)
    min_gain_margin = check_finite("min_gain_margin", min_gain_margin)
    if not min_gain_margin > 1.0:
        raise ParameterError(f"min_gain_margin must exceed 1 (a factor on the gains), got {min_gain_margin!r}")
    min_flexible_damping = _check_damping("min_flexible_damping", min_flexible_damping, upper=1.0)
    design = _WheelDesign(model, gimbal=gimbal, libration_damping=libration_damping, rolloff_factor=rolloff_factor,
                          lowpass_order=lowpass_order, disturbance=dist, min_gain_margin=min_gain_margin,
                          min_flexible_damping=min_flexible_damping, wheel_speed_limit=wheel_speed_limit)
    _, p, _ = design.design(libration_damping)
    ev = design.designer.measure(p, canonical=True, margins=("wheel",), disturbance=dist)
    gimbal_out, wheel = design.family.loops(p)
    reqs = _wheel_requirements(ev, model.config.orbit.rate, libration_damping, rolloff_factor, wheel_speed_limit,
                               dist, min_gain_margin, min_flexible_damping, wheel)
    reason = ""
    if not all(r.met for r in reqs):
        reason = _wheel_reason(design, ev, reqs, wheel_speed_limit, dist, diagnose)
    method = ("rigid-body synthesis, then the design damping solved on the full flexible model for the libration "
              "damping at three times the orbital rate (or, if the wheel-speed limit is broken there, at the design "
              "frequency of least peak wheel speed)")
    return _result("wheel", model, gimbal_out, wheel, ev, reqs, reason, method, time.perf_counter() - t0)


def _disturbance_text(dist) -> str:
    kind, level, firing = dist
    return f"a {level:g} N*m torque on the boom" if kind == "torque" else f"a {level:g} N thrust for {firing:g} s"


def _wheel_requirements(ev, omega0, zeta_l, factor, limit, dist, gm, zeta_f, wheel) -> list:
    reqs = [_at_least("libration_damping", "least damping ratio of the wheel-loop poles (boom libration, wheel, "
                      "angle filter)", zeta_l, ev.libration, "", _pole_text(ev.poles, ev.labels, ev.libration_at))]
    if factor is not None:
        achieved = wheel.roll_off.lowpass_frequency / omega0
        reqs.append(Requirement("rolloff_factor", "wheel-loop roll-off corner / orbital rate", "==", factor, achieved,
                                "", abs(achieved / factor - 1) <= EQUALITY_RTOL))
    reqs.append(Requirement("wheel_speed_limit", f"peak wheel speed after {_disturbance_text(dist)}", "<=", limit,
                            ev.wheel_speed, "rad/s", bool(ev.wheel_speed <= limit)))
    reqs += _margin_requirements(ev, gm, zeta_f, ("wheel",))
    return reqs


def _wheel_reason(design: _WheelDesign, ev, reqs, limit, dist, diagnose) -> str:
    parts = []
    for r in reqs:
        if r.met:
            continue
        if r.name == "libration_damping":
            parts.append(f"the libration damping {r.required:g} is out of reach (best {_num(r.achieved)}, "
                         f"{r.detail})")
        elif r.name == "wheel_speed_limit":
            text = (f"the peak wheel speed {_num(r.achieved)} rad/s exceeds the {limit:g} rad/s limit after "
                    f"{_disturbance_text(dist)}")
            if diagnose:
                best = _largest_damping_within(design, limit)
                text += (f"; within the limit the libration damping can reach at most {best:.3g}" if best is not None
                         else "; no libration damping down to 0.05 keeps within the limit")
                if dist[0] == "torque":
                    text += (" (the torque tilts the craft against the weak gravity-gradient stiffness, and the "
                             "wheel loop holds the wheel at the root angle over D_W: more damping means a smaller "
                             "D_W, a faster wheel)")
            parts.append(text)
        elif r.name.startswith("min_gain_margin"):
            parts.append(f"the wheel loop's flexible gain margin {r.required:g} is not met: {_num(r.achieved)} "
                         f"({r.detail}); lower rolloff_factor")
        elif r.name == "min_flexible_damping":
            parts.append(f"the flexible damping {r.required:g} is not met: {_num(r.achieved)} ({r.detail})")
        elif r.name == "stability":
            parts.append(f"the closed loop is unstable ({r.detail})")
    return "; ".join(parts)


def _largest_damping_within(design: _WheelDesign, limit) -> float | None:
    def speed(z):
        ok, _, v = design.design(z, refine=False, points=5)
        return v if ok else math.inf

    lo, hi = None, design.zeta
    z = design.zeta
    for _ in range(8):
        z /= 1.5
        if z < 0.05:
            break
        if speed(z) <= limit:
            lo = z
            break
        hi = z
    if lo is None:
        return None
    while hi / lo > 1.02:
        mid = math.sqrt(lo * hi)
        if speed(mid) <= limit:
            lo = mid
        else:
            hi = mid
    return lo


# --- both loops ---------------------------------------------------------------------------------------
_GIMBAL_KEYS = ("bandwidth_hz", "settling_time", "rigid_damping", "delay", "roll_off", "pade_order")
_WHEEL_KEYS = ("libration_damping", "rolloff_factor", "wheel_speed_limit", "disturbance", "disturbance_level",
               "firing")
_SHARED_KEYS = ("min_gain_margin", "min_flexible_damping", "lowpass_order", "diagnose")


def tune_loops(model: BoomModel, **requirements) -> TuningResult:
    """Tune both loops together: block coordinate descent (module docstring).

    Takes every keyword of :func:`tune_gimbal_loop` and :func:`tune_wheel_loop` except the fixed other
    loop (``wheel``, ``gimbal``); ``min_gain_margin`` and ``min_flexible_damping`` apply to both.  The
    first gimbal design closes the wheel loop with its rigid-body design (three times the orbital
    rate, damping 0.7, the requested roll-off).
    """
    t0 = time.perf_counter()
    check_model(model)
    unknown = sorted(set(requirements) - set(_GIMBAL_KEYS + _WHEEL_KEYS + _SHARED_KEYS))
    if unknown:
        raise ParameterError(f"unknown requirement(s) {', '.join(unknown)}; accepted: "
                             f"{', '.join(_GIMBAL_KEYS + _WHEEL_KEYS + _SHARED_KEYS)}")
    if model.config.orbit.rate == 0.0:
        raise TuningError("tune_loops needs the orbit on (the wheel loop damps the libration); "
                          "tune the gimbal loop alone with the orbit off")
    g_req = {k: v for k, v in requirements.items() if k in _GIMBAL_KEYS + _SHARED_KEYS}
    w_req = {k: v for k, v in requirements.items() if k in _WHEEL_KEYS + _SHARED_KEYS}
    factor = w_req.get("rolloff_factor", DEFAULT_ROLLOFF_FACTOR)
    order = w_req.get("lowpass_order", 2)
    K_W, D_W = rigid_body_wheel_gains(model, 3.0 * model.config.orbit.rate / _HZ, 0.7)
    wheel = WheelLoop(K_W=K_W, D_W=D_W, roll_off=None if factor is None else
                      RollOff(lowpass_frequency=factor * model.config.orbit.rate, lowpass_order=order))
    g_res = w_res = None
    history = []
    for sweep in range(1, MAX_SWEEPS + 1):
        g_res = tune_gimbal_loop(model, wheel=wheel, **{**g_req, "diagnose": False})
        w_res = tune_wheel_loop(model, gimbal=g_res.gimbal, **{**w_req, "diagnose": False})
        new = (g_res.gimbal.K_B, g_res.gimbal.D_B, w_res.wheel.K_W, w_res.wheel.D_W)
        history.append(new)
        wheel = w_res.wheel
        if g_req.get("roll_off", "place") == "place":
            g_req["roll_off"] = g_res.gimbal.roll_off  # placed once, kept after
        if sweep > 1 and max(abs(a / b - 1) for a, b in zip(new, history[-2], strict=True)) < 1e-4:
            break
    gimbal = g_res.gimbal
    # the final pair, measured together
    designer = _Designer(model, gimbal, wheel, wheel_open=False)
    p = designer.family.params(gimbal, wheel)
    w_att = designer.bandwidth(p, _attitude_hint(model, gimbal))
    target = g_res.requirement("bandwidth_hz").required if any(r.name == "bandwidth_hz" for r in g_res.requirements) \
        else w_att / _HZ
    dist = _check_disturbance(w_req.get("disturbance", DEFAULT_DISTURBANCE), w_req.get("disturbance_level"),
                              w_req.get("firing", DEFAULT_FIRING))
    settle = "settling_time" in g_req and g_req["settling_time"] is not None
    ev = designer.measure(p, w_hint=_HZ * target, canonical=True, margins=("gimbal", "wheel"),
                          settling=settle, disturbance=dist)
    gm = requirements.get("min_gain_margin", DEFAULT_MIN_GAIN_MARGIN)
    zf = requirements.get("min_flexible_damping", DEFAULT_MIN_FLEXIBLE_DAMPING)
    reqs = _gimbal_requirements(ev, None if settle else _HZ * target, g_req.get("settling_time"),
                                g_req.get("rigid_damping", DEFAULT_RIGID_DAMPING), g_req.get("delay", DEFAULT_DELAY),
                                gm, zf, gimbal)
    reqs = [r for r in reqs if not r.name.startswith("min_gain_margin") and r.name not in
            ("min_flexible_damping", "stability")]
    reqs += [r for r in _wheel_requirements(ev, model.config.orbit.rate,
                                            w_req.get("libration_damping", DEFAULT_LIBRATION_DAMPING),
                                            factor, w_req.get("wheel_speed_limit", DEFAULT_WHEEL_SPEED_LIMIT), dist,
                                            gm, zf, wheel)
             if not r.name.startswith("min_gain_margin") and r.name not in ("min_flexible_damping", "stability")]
    reqs += _margin_requirements(ev, gm, zf, ("gimbal", "wheel"))
    reason = "; ".join(part for part in (g_res.reason, w_res.reason) if part)
    if not all(r.met for r in reqs) and not reason:
        reason = "; ".join(f"{r.description}: {_num(r.achieved)} against {r.relation} {_num(r.required)}"
                           for r in reqs if not r.met)
    method = (f"block coordinate descent, {len(history)} sweep(s): the gimbal loop tuned with the wheel loop closed, "
              "then the wheel loop with that gimbal loop")
    return _result("both", model, gimbal, wheel, ev, reqs, reason, method, time.perf_counter() - t0)


__all__ = [
    "DEFAULT_BANDWIDTH_HZ", "DEFAULT_DELAY", "DEFAULT_LIBRATION_DAMPING", "DEFAULT_MIN_FLEXIBLE_DAMPING",
    "DEFAULT_MIN_GAIN_MARGIN", "DEFAULT_RIGID_DAMPING", "DEFAULT_ROLLOFF_FACTOR", "DEFAULT_WHEEL_SPEED_LIMIT",
    "GROUPS", "FlexibleMargin", "Requirement", "TuningError", "TuningResult", "attitude_bandwidth", "flexible_margins",
    "pole_groups", "track_subset", "tune_gimbal_loop", "tune_loops", "tune_wheel_loop",
]
