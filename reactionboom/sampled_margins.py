"""The sampled loop analysed: poles, margins and the pole spec, against the continuous design.

:func:`sampled_design` discretises a design (:func:`reactionboom.sampled.discretize`), closes the sampled
loop (:func:`reactionboom.sampled.sampled_closed_loop`) and returns a :class:`SampledDesign`: the closed
loop's poles mapped to the s-plane and labelled by the continuous poles (:func:`reactionboom.sampled.map_poles`;
groups as :func:`reactionboom.tuning.pole_groups`, so a ``poles --check`` spec applies unchanged), the
margins of each loop from the discrete loop transfer and the continuous margins beside them.

Margins of a sampled loop (:func:`sampled_margins`)
---------------------------------------------------
The definitions of :mod:`reactionboom.margins`, with ``L(j w)`` replaced by the discrete loop transfer
``L(e^{j w T})`` on ``0 < w < pi / T`` (beyond it the response repeats): phase crossings and gain margins,
gain crossings with phase and delay margins (the delay margin ``PM / w`` is a continuous time; a whole
sample of extra computation delay costs ``T``), the symmetric disk margin, and per flexible mode the
gain margin of the phase crossing of largest ``|L|`` in the band the mode owns -- the bands centred on
the frequencies where the modes appear in the sampled loop, ``|arg e^{p T}| / T`` (a mode above the
Nyquist frequency folds: :attr:`reactionboom.sampled.SampledPole.alias_hz`).  ``L`` is evaluated as
``C ((e^{j w T} - 1) I - (A - I))^-1 B + D`` with ``A - I`` from the delta form and ``e^{j w T} - 1`` by
``expm1``: no cancellation at low frequencies, where ``w T`` is 1e-7.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from . import units
from .errors import ParameterError
from .frequency import ORIGIN_RADIUS, BodeData
from .loops import GimbalLoop, WheelLoop, check_loops, check_model
from .margins import LOOPS, Margins, margin_note, margins, response_margins
from .poles import STABILITY_TOLERANCE, Pole
from .sampled import (
    DiscreteController,
    SampledPole,
    discretize,
    map_poles,
    n_delay_states,
    sampled_closed_loop,
    sampled_loop_transfer,
    sampled_plant,
)
from .statespace import BoomModel

#: Log-spaced base points of the sampled margins' grid (refined around the lightly damped poles).
DEFAULT_POINTS = 1000
#: The grid ends this fraction below the Nyquist frequency.
_NYQUIST_GAP = 1e-9


def _json(x: float):
    return float(x) if math.isfinite(x) else None


class _Evaluator:
    """``L(e^{j w T})`` of a discrete SISO system given by its delta form ``(A - I, B, C, D)``."""

    def __init__(self, E, B, C, D, T):
        E, (scale, _) = scipy.linalg.matrix_balance(E, permute=False, separate=True)
        self.E, self.B, self.C, self.D, self.T = E, B / scale[:, None], C * scale, D, T
        self.eye = np.eye(E.shape[0])

    def __call__(self, omega: np.ndarray) -> np.ndarray:
        omega = np.atleast_1d(np.asarray(omega, float))
        w = np.expm1(1j * omega * self.T)
        M = w[:, None, None] * self.eye[None] - self.E[None]
        X = np.linalg.solve(M, np.broadcast_to(self.B[:, :1], (len(omega), *self.B[:, :1].shape)))
        return (self.C[:1] @ X)[:, 0, 0] + self.D[0, 0]

    def one(self, w: float) -> complex:
        return complex(self(np.array([w]))[0])


def _mapped(values: np.ndarray, T: float) -> np.ndarray:
    """``s = log1p(w) / T`` for ``w = z - 1`` (principal branch)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.log1p(np.asarray(values, complex)) / T


def _grid(s: np.ndarray, T: float, points: int, radius: float) -> np.ndarray:
    nyquist = math.pi / T * (1.0 - _NYQUIST_GAP)
    away = s[np.isfinite(s) & (np.abs(s) > radius)]
    low = 0.01 * float(np.abs(away).min()) if len(away) else 1e-3 * nyquist
    low = min(low, 1e-3 * nyquist)
    base = np.geomspace(low, nyquist, points)
    extra = []
    for p in away:
        wd, zeta = abs(p.imag), -p.real / abs(p)
        if wd > 0 and zeta < 0.3:
            extra.append(wd * (1.0 + max(zeta, 1e-7) * np.linspace(-10.0, 10.0, 41)))
    grid = np.concatenate([base, *extra]) if extra else base
    return np.unique(grid[(grid >= low) & (grid <= nyquist)])


def _bode(omega: np.ndarray, G: np.ndarray, loop: str) -> BodeData:
    mag = np.abs(G)
    with np.errstate(divide="ignore"):
        db = 20.0 * np.log10(mag)
    empty = np.zeros(0)
    port = "T_B" if loop == "gimbal" else "T_W"
    return BodeData(omega, omega / units.HZ, G, mag, db, np.degrees(np.unwrap(np.angle(G))), empty, empty, empty,
                    empty, port, f"L_{loop}")


def _stability(poles, radius_T: float, T: float):
    """``(stable, unstable poles, neutral count)`` of mapped poles (neutral: ``|z - 1| <= radius_T``)."""
    away = [p for p in poles if abs(np.expm1(p.value * T)) > radius_T]
    unstable = [p for p in away if p.value.real > STABILITY_TOLERANCE * abs(p.value)]
    stable = all(p.value.real < -STABILITY_TOLERANCE * abs(p.value) for p in away)
    return stable, unstable, len(poles) - len(away)


def _radius(E: np.ndarray) -> float:
    balanced, _ = scipy.linalg.matrix_balance(E, permute=False, separate=True)
    return ORIGIN_RADIUS * float(np.linalg.norm(balanced, 1))


def sampled_margins(model: BoomModel, controller: DiscreteController, loop: str = "gimbal", *, delay: str = "exact",
                    poles=None, points: int = DEFAULT_POINTS) -> Margins:
    """Margins of one loop of the sampled design, broken at the plant input (module docstring).

    Parameters
    ----------
    model : BoomModel
    controller : DiscreteController
    loop : str
        ``"gimbal"`` or ``"wheel"``.
    delay : str
        The pick-off delay's treatment (:data:`reactionboom.sampled.DELAY_TREATMENTS`).
    poles : sequence of SampledPole, optional
        The closed loop's mapped poles (computed when not given).
    points : int
        Log-spaced base points of the grid.

    Returns
    -------
    Margins
        As :func:`reactionboom.margins.margins`; frequencies up to the Nyquist frequency; each mode's
        :attr:`~reactionboom.margins.ModeMargin.natural_frequency_hz` the continuous one, its band (rad/s)
        about where it appears in the sampled loop.
    """
    if loop not in LOOPS:
        raise ParameterError(f"loop must be 'gimbal' or 'wheel', got {loop!r}")
    T = controller.period
    Ld = sampled_loop_transfer(model, controller, loop, delay=delay, delta=True)
    ev = _Evaluator(np.asarray(Ld.A), np.asarray(Ld.B), np.asarray(Ld.C), np.asarray(Ld.D), T)
    lam = np.linalg.eigvals(Ld.A) if Ld.nstates else np.zeros(0)
    radius = _radius(np.asarray(Ld.A)) if Ld.nstates else 0.0
    s = _mapped(lam, T)
    omega = _grid(s, T, points, radius / T)
    G = ev(omega)
    at_origin = np.abs(lam) <= radius
    dc = None if np.any(at_origin) else complex(ev(np.array([0.0]))[0])
    flexible, true_hz = [], {}
    for p in model.poles():
        if p.label.startswith("flexible") and p.value.imag > 0:
            flexible.append((p.label, abs(np.angle(np.exp(p.value * T))) / T))
            true_hz[p.label] = abs(p.value) / units.HZ
    phase, gain, modes, disk = response_margins(ev.one, omega, G, loop=loop, flexible=flexible, dc=dc)
    modes = [dataclasses.replace(m, natural_frequency_hz=true_hz[m.label]) for m in modes]
    n_rhp = int(np.sum(~at_origin & (s.real > STABILITY_TOLERANCE * np.abs(s))))
    if poles is None:
        poles = sampled_poles(model, controller, delay=delay)
    plain = [Pole(p.value, p.label) for p in poles]
    E = sampled_closed_loop(model, controller, delay=delay, delta=True).A
    stable, unstable, neutral = _stability(plain, _radius(np.asarray(E)), T)
    return Margins(loop, stable, n_rhp, tuple(phase), tuple(gain), tuple(modes), disk, tuple(plain),
                   _bode(omega, G, loop), margin_note(loop, stable, unstable, neutral, n_rhp), neutral)


def sampled_poles(model: BoomModel, controller: DiscreteController, *, delay: str = "exact",
                  reference=None) -> list[SampledPole]:
    """The sampled closed loop's poles, mapped and labelled (:func:`reactionboom.sampled.map_poles`) by the
    continuous closed loop's (``reference``, default :func:`reactionboom.tuning.pole_groups`; with
    ``delay="exact"`` the continuous Pade poles are left out of it: the exact delay has no such poles)."""
    if reference is None:
        from .tuning import pole_groups

        reference = pole_groups(model, controller.gimbal, controller.wheel)
    if delay == "exact":
        reference = [(p, g) for p, g in reference if g != "delay"]
    E = sampled_closed_loop(model, controller, delay=delay, delta=True).A
    plant = sampled_plant(model, controller.gimbal, controller.period,
                          computation_delay=controller.computation_delay, delay=delay)
    return map_poles(np.linalg.eigvals(E), controller.period, reference, n_delay_states(plant))


# --- the result -----------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class SampledDesign:
    """A design sampled: the controller, the closed loop, its poles and margins, the continuous ones beside.

    Attributes
    ----------
    model : BoomModel
    controller : DiscreteController
    delay : str
        The pick-off delay's treatment.
    system : control.StateSpace
        The sampled closed loop (:func:`reactionboom.sampled.sampled_closed_loop`).
    poles : tuple of SampledPole
        Its poles, mapped and labelled.
    continuous_poles : tuple
        ``(Pole, group)`` of the continuous closed loop.
    margins, continuous_margins : dict
        :class:`~reactionboom.margins.Margins` per loop (``"gimbal"``, ``"wheel"``; a loop without gain is
        left out).
    """

    model: BoomModel
    controller: DiscreteController
    delay: str
    system: object
    poles: tuple
    continuous_poles: tuple
    margins: dict
    continuous_margins: dict

    @property
    def period(self) -> float:
        return self.controller.period

    @property
    def stable(self) -> bool:
        return all(m.stable for m in self.margins.values()) if self.margins else _stability(
            [Pole(p.value, p.label) for p in self.poles], 0.0, self.period)[0]

    @property
    def nyquist_hz(self) -> float:
        return 0.5 / self.period

    def labelled(self) -> list[tuple[Pole, str]]:
        """``[(Pole, group), ...]``: what :func:`reactionboom.testing.check_spec` reads."""
        return [(Pole(p.value, p.label), p.group) for p in self.poles]

    def check(self, spec):
        """The ``poles --check`` spec on the sampled closed loop's mapped poles (a
        :class:`~reactionboom.testing.SpecReport`)."""
        from .testing import check_spec

        return check_spec(spec, self.labelled())

    def least_flexible_damping(self) -> tuple[float, str]:
        """``(damping ratio, label)`` of the least damped flexible pole (NaN when there is none)."""
        flex = [p for p in self.poles if p.group == "flexible"]
        worst = min(flex, key=lambda p: p.damping_ratio, default=None)
        return (math.nan, "") if worst is None else (worst.damping_ratio, worst.label)

    def aliases(self) -> list[dict]:
        """The flexible modes above the Nyquist frequency: ``{label, frequency_hz, alias_hz}`` (open loop:
        where ``e^{p T}`` puts each)."""
        out = []
        for p in self.model.poles():
            if p.label.startswith("flexible") and p.value.imag > 0 and p.value.imag * self.period > math.pi:
                out.append({"label": p.label, "frequency_hz": abs(p.value) / units.HZ,
                            "alias_hz": abs(np.angle(np.exp(p.value * self.period))) / (units.HZ * self.period)})
        return out

    def _pole_rows(self) -> list[dict]:
        cont = {}
        for p, _ in self.continuous_poles:
            cont.setdefault(p.label, []).append(p.value)
        rows = []
        for p in self.poles:
            ref = min(cont.get(p.label, []), key=lambda v: abs(v - p.value), default=None)
            rows.append({"label": p.label, "group": p.group, "z_real": p.z.real, "z_imag": p.z.imag,
                         "real": _json(p.value.real), "imag": _json(p.value.imag),
                         "natural_frequency_hz": _json(p.natural_frequency / units.HZ),
                         "damping_ratio": _json(p.damping_ratio), "alias_hz": _json(p.alias_hz),
                         "continuous_natural_frequency_hz": None if ref is None else abs(ref) / units.HZ,
                         "continuous_damping_ratio": None if ref is None or ref == 0 else -ref.real / abs(ref)})
        return rows

    def as_dict(self) -> dict:
        c = self.controller
        out = {"rate_hz": c.rate_hz, "period_s": c.period, "method": c.method,
               "prewarp_hz": None if not math.isfinite(c.prewarp) else c.prewarp / units.HZ,
               "computation_delay_samples": c.computation_delay, "pickoff_delay": self.delay,
               "nyquist_hz": self.nyquist_hz, "basis": self.model.basis, "n_modes": self.model.n_modes,
               "stable": self.stable, "aliased_modes": self.aliases(), "poles": self._pole_rows(), "margins": {}}
        for loop, m in self.margins.items():
            cm = self.continuous_margins.get(loop)
            out["margins"][loop] = {"sampled": _summary(m), "continuous": None if cm is None else _summary(cm)}
        return out

    def report(self) -> str:
        c = self.controller
        warp = f", pre-warped at {c.prewarp / units.HZ:.6g} Hz" if math.isfinite(c.prewarp) and c.prewarp else ""
        lines = [f"sampled at {c.rate_hz:.6g} Hz (T = {c.period:.6g} s, Nyquist {self.nyquist_hz:.6g} Hz), "
                 f"{c.method}{warp}; computation delay {c.computation_delay:g} samples; pick-off delay "
                 f"{c.gimbal.delay:g} s ({self.delay}); {self.model.n_modes} {self.model.basis} modes",
                 f"sampled closed loop {'stable' if self.stable else 'UNSTABLE'}"]
        for a in self.aliases():
            lines.append(f"{a['label']} at {a['frequency_hz']:.6g} Hz is above Nyquist: it folds to "
                         f"{a['alias_hz']:.6g} Hz")
        lines.append("closed-loop poles: sampled (s = ln z / T) against continuous")
        lines.append(f"{'mode':<14}{'f_n (Hz)':>13}{'zeta':>11}{'cont f_n':>13}{'cont zeta':>11}{'|z|':>11}")
        for r in self._pole_rows():
            if r["label"].startswith("delay ") or (r["imag"] is not None and r["imag"] < 0):
                continue  # the delay states' poles (counted below); one of each conjugate pair
            f = "-" if r["natural_frequency_hz"] is None else f"{r['natural_frequency_hz']:.6g}"
            z = "-" if r["damping_ratio"] is None else f"{r['damping_ratio']:.4g}"
            cf = "-" if r["continuous_natural_frequency_hz"] is None else f"{r['continuous_natural_frequency_hz']:.6g}"
            cz = "-" if r["continuous_damping_ratio"] is None else f"{r['continuous_damping_ratio']:.4g}"
            lines.append(f"{r['label']:<14}{f:>13}{z:>11}{cf:>13}{cz:>11}{math.hypot(r['z_real'], r['z_imag']):>11.6g}")
        n_delay = sum(1 for p in self.poles if p.label.startswith("delay "))
        if n_delay:
            lines.append(f"({n_delay} poles of the delay states left out, |z| <= "
                         f"{max(abs(p.z) for p in self.poles if p.label.startswith('delay ')):.3g})")
        lines.append("margins: sampled (continuous)")
        for loop, m in self.margins.items():
            cm = self.continuous_margins.get(loop)
            lines += _compare(loop, m, cm)
        return "\n".join(lines)

    def plot(self, **kwargs):
        """Poles and margins, sampled against continuous (:func:`reactionboom.plots.sampled.sampled_plot`)."""
        from .plots.sampled import sampled_plot

        return sampled_plot(self, **kwargs)


def _summary(m: Margins) -> dict:
    worst = min(m.modes, key=lambda x: x.gain_margin, default=None)
    return {"stable": m.stable, "gain_margin": _json(m.gain_margin), "lower_gain_margin": _json(m.lower_gain_margin),
            "phase_margin_deg": _json(m.phase_margin), "delay_margin_s": _json(m.delay_margin),
            "disk_alpha": _json(m.disk.alpha),
            "least_flexible_gain_margin": None if worst is None else _json(worst.gain_margin),
            "least_flexible_gain_margin_mode": None if worst is None else worst.label,
            "modes": [{"label": x.label, "natural_frequency_hz": x.natural_frequency_hz,
                       "gain_margin": _json(x.gain_margin), "crossing_hz": _json(x.crossing_hz)} for x in m.modes]}


def _compare(loop: str, m: Margins, cm: Margins | None) -> list[str]:
    def pair(a, b, fmt):
        text = fmt.format(a) if math.isfinite(a) else str(a)
        if cm is None:
            return text
        return f"{text} ({fmt.format(b) if math.isfinite(b) else b})"

    ref = cm if cm is not None else m
    state = "stable" if m.stable else "UNSTABLE"
    out = [f"{loop} loop: {state}; gain margin {pair(m.gain_margin, ref.gain_margin, '{:.6g}')}, phase margin "
           f"{pair(m.phase_margin, ref.phase_margin, '{:.4f}')} deg, delay margin "
           f"{pair(m.delay_margin, ref.delay_margin, '{:.6g}')} s, disk alpha "
           f"{pair(m.disk.alpha, ref.disk.alpha, '{:.6g}')}"]
    cmodes = {x.label: x for x in (cm.modes if cm is not None else ())}
    for x in m.modes:
        ref = cmodes.get(x.label)
        out.append(f"  {x.label:<13} f_n {x.natural_frequency_hz:>10.6g} Hz  gain margin "
                   f"{pair(x.gain_margin, ref.gain_margin if ref else math.nan, '{:.6g}')}")
    return out


def sampled_design(model: BoomModel, gimbal: GimbalLoop, wheel: WheelLoop, period: float, *, method: str = "tustin",
                   prewarp: float | None = None, computation_delay: float = 0.0, delay: str = "exact",
                   continuous: bool = True, points: int = DEFAULT_POINTS) -> SampledDesign:
    """Discretise ``gimbal`` and ``wheel`` at ``period`` and analyse the sampled loop (module docstring).

    Parameters
    ----------
    model : BoomModel
    gimbal, wheel : GimbalLoop, WheelLoop
    period : float
        Sample period (s).
    method, prewarp, computation_delay
        As :func:`reactionboom.sampled.discretize` (the pre-warping default: the first flexible resonance).
    delay : str
        ``"exact"`` or ``"pade"``: the pick-off delay's treatment.
    continuous : bool
        Compute the continuous margins too (for the comparison).
    points : int
        Base points of the margins' grids.

    Returns
    -------
    SampledDesign
    """
    check_model(model)
    gimbal, wheel = check_loops(gimbal, wheel)
    controller = discretize(gimbal, wheel, period, method=method, prewarp=prewarp, model=model,
                            computation_delay=computation_delay)
    from .tuning import pole_groups

    reference = pole_groups(model, gimbal, wheel)
    poles = sampled_poles(model, controller, delay=delay, reference=reference)
    gains = {"gimbal": (gimbal.K_B, gimbal.D_B), "wheel": (wheel.K_W, wheel.D_W)}
    loops = [lp for lp in LOOPS if any(gains[lp])]
    sampled = {lp: sampled_margins(model, controller, lp, delay=delay, poles=poles, points=points)
               for lp in loops}
    cont = {lp: margins(model, lp, gimbal=gimbal, wheel=wheel) for lp in loops} if continuous else {}
    return SampledDesign(model, controller, delay, sampled_closed_loop(model, controller, delay=delay), tuple(poles),
                         tuple(reference), sampled, cont)


def loop_bandwidth_hz(margins_by_loop: dict) -> float:
    """The highest gain crossing (Hz) of the loops' margins: the fastest a loop acts (0 without any)."""
    return max((c.frequency_hz for m in margins_by_loop.values() for c in m.gain_crossings), default=0.0)


__all__ = ["SampledDesign", "loop_bandwidth_hz", "sampled_design", "sampled_margins", "sampled_poles"]
