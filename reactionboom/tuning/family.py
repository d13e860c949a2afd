"""The closed loop as an exact affine function of the loop parameters, and the measures of a design
(bandwidth, step outputs, subset pole tracking, eigenvalue gain margins at the flexible modes)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import scipy.optimize

from ..frequency import Resolvent
from ..loops import GimbalLoop, WheelLoop, closed_loop, law_parameter, open_loop_poles, state_matrix_poles
from ..margins import ModeMargin
from ..poles import FILTER, FLEXIBLE, PoleLabel, damping_ratio, is_unstable, label_by_continuation, track_subset
from ..response import propagate
from ..spectrum import momentum_rows
from ..statespace import BoomModel
from ..units import HZ
from .defaults import MAX_GAIN_FACTOR

# --- the closed loop as an affine function of the loop parameters -------------------------------------
#: The coordinates of :class:`ClosedLoopFamily` and the control law's parameter (the declaration,
#: :data:`reactionboom.law.LAW_PARAMETERS`) each one is: the gains and the low-pass corners (rad/s), in
#: all of which the closed loop is declared affine; ``C_W`` stands for ``K_W D_W`` (the wheel law is
#: affine in that product, not in ``K_W`` and ``D_W`` together).
COORDINATES = {
    "K_B": law_parameter("K_B"), "D_B": law_parameter("D_B"), "w_B": law_parameter("lowpass_frequency", "gimbal"),
    "K_W": law_parameter("K_W"), "C_W": law_parameter("D_W"), "w_W": law_parameter("lowpass_frequency", "wheel"),
}
if not all(p.affine for p in COORDINATES.values()):  # pragma: no cover - the declaration changed
    raise RuntimeError("the tuner's coordinates must be parameters the closed loop is affine in")
#: Parameters of :class:`ClosedLoopFamily`: gains, and the low-pass corners (rad/s).
PARAMETERS = tuple(COORDINATES)
GIMBAL_GAINS, WHEEL_GAINS = (0, 1), (3, 4)


class ClosedLoopFamily:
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
            if q.mode.kind == FILTER:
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

    def labelled(self, p) -> tuple[np.ndarray, list[PoleLabel]]:
        """Closed-loop poles at ``p``, labelled by continuity from the open loop (every gain from 0 to
        its value: :func:`reactionboom.poles.label_by_continuation`, as
        :func:`reactionboom.locus.closed_loop_poles` does)."""
        p = np.asarray(p, dtype=float)
        p0 = self.without(p, (*GIMBAL_GAINS, *WHEEL_GAINS))
        A0, A1 = self.A(p0), self.A(p)
        rows, names = momentum_rows(self.model.dynamics, A1)  # conserved along the whole path from A0
        return label_by_continuation(A0, A1 - A0, self.open_start, conserved=rows, conserved_names=names)

    def poles(self, p) -> np.ndarray:
        """Closed-loop poles at ``p`` (unordered), the conserved momentum removed exactly and the poles
        next to the origin refined (:func:`reactionboom.loops.state_matrix_poles`)."""
        return state_matrix_poles(self.model, self.A(p))


# --- measures of a design -----------------------------------------------------------------------------
def min_damping(poles, bands, band, *, skip_origin=True) -> tuple[float, int | None]:
    """Least damping ratio over one group (and the index of that pole); ``(inf, None)`` if empty.
    Poles at the origin (the free wheel's) have no damping ratio and are left out."""
    best, where = math.inf, None
    for k, (s, b) in enumerate(zip(poles, bands, strict=True)):
        if b != band or (skip_origin and abs(s) < 1e-12):
            continue
        z = damping_ratio(complex(s))
        if z < best:
            best, where = z, k
    return best, where




def attitude_bandwidth(A, b, c, d, *, w_ref: float, w_max: float, w_hint: float | None = None) -> float:
    """-3 dB bandwidth (rad/s) of the channel ``(A, b, c, d)``: the first frequency above ``w_ref`` where
    the magnitude falls below ``|G(j w_ref)| / sqrt(2)``; ``inf`` if it does not below ``w_max``.

    The magnitude is sampled at 4 points per decade up to ``w_hint / 8``, 12 per decade from there to
    ``8 w_hint`` and 4 per decade beyond (the hint is where the crossing is expected), and the first
    crossing is located by Brent's method.
    """
    # the package's resolvent in its dense mode: no set-up, a batched LU solve per call (for the hundred-odd
    # frequencies of each candidate loop, five times faster than the Schur form's set-up and solves)
    res = Resolvent.from_matrices(A, b[:, None], c[None, :], np.array([[d]]), method="dense")

    def response(omega):
        return res(omega)[0, 0]

    g_ref = abs(response(w_ref)[0])
    level = g_ref / math.sqrt(2.0)
    w_hint = math.sqrt(w_ref * w_max) if w_hint is None else min(max(w_hint, w_ref), w_max)
    a, z = max(w_ref, w_hint / 8.0), min(w_max, 8.0 * w_hint)

    def grid(lo, hi, per_decade):
        return np.geomspace(lo, hi, max(2, int(per_decade * math.log10(hi / lo)) + 1)) if hi > lo else np.zeros(0)

    w = np.unique(np.concatenate([[w_ref], grid(w_ref, a, 4), grid(a, z, 12), grid(z, w_max, 4)]))
    mag = np.abs(response(w))
    below = np.nonzero(mag < level)[0]
    if len(below) == 0:
        return math.inf
    k = int(below[0])
    if k == 0:
        return w_ref

    def f(logw):
        return abs(response(math.exp(logw))[0]) - level

    return math.exp(scipy.optimize.brentq(f, math.log(w[k - 1]), math.log(w[k]), xtol=1e-8))


def step_output(A, b, c, d, t_end: float, *, points: int = 3001, on_time: float | None = None):
    """``(t, y)`` of the channel after a unit step (or a pulse of length ``on_time``) at ``t = 0`` on a
    uniform grid, propagated exactly (:func:`reactionboom.response.propagate`)."""
    t = np.linspace(0.0, t_end, points)
    x, u = propagate(A, b, t, on_time=on_time if on_time is not None and on_time < t_end else None)
    return t, x @ c + d * u


def slowest_time(poles) -> float:
    """``1 / min |Re s|`` over the stable poles away from the origin (s)."""
    re = [-s.real for s in poles if s.real < 0 and abs(s) > 1e-12]
    return 1.0 / min(re) if re else math.inf


# --- gain margins ----------------------------------------------------------------------------------
def _pair_indices(labels, kind=FLEXIBLE) -> dict[str, list[int]]:
    out: dict[str, list[int]] = {}
    for k, label in enumerate(labels):
        if label.kind == kind:
            out.setdefault(str(label), []).append(k)
    return out


def _crossing(matrix, lo, hi, poles_lo, going_unstable: bool, rtol=1e-5):
    """Bisect (geometrically) the scale where the followed poles cross, from ``lo`` (state ``not
    going_unstable``) to ``hi``; returns ``(scale, crossing frequency)``."""
    def state(poles):
        return any(is_unstable(s) for s in poles)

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


def flexible_margins(family: ClosedLoopFamily, p, poles, labels, loop: str, *, points: int = 31,
                     rtol: float = 1e-5) -> list[ModeMargin]:
    """Gain margins of every flexible mode when the gains of ``loop`` are scaled (module docstring):
    ``points`` scale values per direction (logarithmic to :data:`MAX_GAIN_FACTOR` and its inverse), the
    flexible poles followed by :func:`reactionboom.poles.track_subset`, crossings bisected to ``rtol``."""
    gains = GIMBAL_GAINS if loop == "gimbal" else WHEEL_GAINS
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
        now_unstable = any(is_unstable(poles[i]) for i in idx)
        found = {}
        for name, values, loci in (("up", up_v, up), ("down", dn_v, dn)):
            states = [any(is_unstable(loci[j][c]) for c in cols) for j in range(len(values))]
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
        out.append(ModeMargin(label, abs(s) / HZ, min(increase, reduction),
                              nearest / HZ if math.isfinite(nearest) else math.nan, loop,
                              damping=damping_ratio(complex(s)), increase=increase, reduction=reduction,
                              method="eigenvalue"))
    return out



def dc_gain(A, b, c, d) -> float:
    try:
        return float(c @ np.linalg.solve(-A, b) + d)
    except np.linalg.LinAlgError:
        return math.nan

