"""Stability margins of the gimbal and wheel loops, broken at the plant input, and the closed-loop ``damp`` table.

Everything comes from the state-space frequency response of the loop transfer ``L`` of
:func:`reactionboom.loops.loop_transfer` (torque injected at ``T_B`` or ``T_W`` to minus the torque the
controller returns, the other loop closed; the closed loop is ``control.feedback(L, 1)``, ``1 + L``),
evaluated by :func:`reactionboom.frequency.freqresp`'s evaluator (balanced real Schur form, one step of
refinement) on :func:`reactionboom.frequency.frequency_grid` of ``L``'s one channel, refined around its
lightly damped poles and zeros.  No transfer-function polynomial is formed (docs/numerical-methods.md).
The closed-loop poles are eigenvalues of the closed-loop state matrix.

Definitions (MATLAB's ``allmargin`` is the model for the whole-loop quantities)
------------------------------------------------------------------------------
* **Phase crossing**: a frequency ``w > 0`` with ``arg L(jw) = -180 deg (mod 360)``, i.e. ``Im L = 0`` and
  ``Re L < 0``.  Its **gain margin** is ``g = 1 / |L(jw)|``: the static gain ``k = g`` in the loop
  (``1 + k L``) puts a closed-loop pole at ``s = jw`` exactly.  ``g > 1`` is an *upward* margin (the loop
  tolerates a gain increase up to it), ``g < 1`` a *downward* one (it tolerates a decrease down to it; a
  conditionally stable loop, or ``L`` with unstable poles, has them).  A static gain changes closed-loop
  stability only where ``-1 / k`` meets the Nyquist curve, so for a stable nominal loop every ``k`` strictly
  between the largest downward and the smallest upward margin is stable: that range is
  (:attr:`Margins.lower_gain_margin`, :attr:`Margins.gain_margin`).  ``L(0)`` real and negative (no pole
  at the origin) counts as a crossing at ``w = 0``.
* **Gain crossing**: ``|L(jw)| = 1``.  **Phase margin** ``PM = 180 deg + arg L(jw)``, wrapped to
  ``(-180, 180]``; **delay margin** ``DM = (PM mod 360 deg) / w`` (s): the smallest extra delay
  ``e^{-s DM}`` at the plant input that rotates ``L(jw)`` onto ``-1``, i.e. puts a closed-loop pole at
  ``jw``.  The loop's delay margin (:attr:`Margins.delay_margin`) is the least over the gain crossings: a
  pole can only reach the imaginary axis as the delay grows at a frequency where ``|L| = 1``.
* **Disk margin** (symmetric, skew ``sigma = 0``; Blight, Daniel and Bates 1994; Seiler, Packard and
  Gahinet, "An introduction to disk margins", IEEE Control Systems 2020): the largest ``alpha`` such that
  the loop stays stable for every complex gain ``f`` in the disk ``{(1 + delta alpha / 2) / (1 - delta alpha
  / 2): |delta| < 1}`` (simultaneous gain and phase variation) is ``alpha_max = 1 / ||S - I/2||_inf =
  2 / ||S - T||_inf`` with ``S = 1 / (1 + L)``, ``T = L / (1 + L)`` (``S - T = (1 - L) / (1 + L)``).  It
  guarantees the gain range ``[(1 - alpha/2) / (1 + alpha/2), (1 + alpha/2) / (1 - alpha/2)]`` and the
  phase range ``+-2 atan(alpha / 2)`` (each alone, or together within the disk).  Valid for a stable
  nominal closed loop, whether or not ``L`` itself is stable.
* **Gain margin at a flexible resonance**: each open-loop flexible mode ``k`` of the plant
  (:meth:`BoomModel.poles` labels ``"flexible k"``, natural frequency ``w_k``) owns the frequency band
  between the geometric means with its neighbours, ``[sqrt(w_{k-1} w_k), sqrt(w_k w_{k+1}))`` (the first
  and last bands extended by the same ratio below and above).  The mode's gain margin is that of the phase
  crossing in its band with the largest ``|L|`` -- for a lightly damped mode the crossing of its Nyquist
  circle nearest the resonance, the first one a growing gain reaches -- or ``inf`` when ``L`` does not cross
  -180 deg in the band (a phase-stabilised mode).  The crossings near the antiresonances, where ``|L|``
  dips and the phase swings, belong to the same band but carry much larger margins.

Every crossing is located by :func:`scipy.optimize.brentq` on the grid interval where ``Im L / |L|`` (phase)
or ``log |L|`` (gain) changes sign, each evaluation a state-space solve, to 1e-15 relative in frequency.
Tangential crossings between two grid points (a phase that touches -180 deg without crossing) are not seen.

Margins measure a distance to instability only when the nominal closed loop is stable:
:attr:`Margins.stable` says so (every closed-loop eigenvalue with ``Re s < -STABILITY_TOLERANCE |s|``, except
those at the origin that conservation of angular momentum puts there: :attr:`Margins.neutral`),
:attr:`Margins.note` spells it out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg
from scipy.optimize import brentq, minimize_scalar

from . import units
from .errors import ParameterError
from .frequency import ORIGIN_RADIUS, BodeData, Resolvent, bode_data, frequency_grid
from .locus import closed_loop_poles
from .loops import (
    GimbalLoop,
    WheelLoop,
    check_loops,
    check_model,
    closed_loop,
    loop_transfer,
    state_matrix_poles,
)
from .poles import STABILITY_TOLERANCE, poles_table
from .statespace import BoomModel, Pole

__all__ = [
    "DiskMargin", "GainCrossing", "Margins", "ModeMargin", "PhaseCrossing", "damp_table", "margins",
]

#: The loops that can be broken.
LOOPS = ("gimbal", "wheel")
#: Default number of log-spaced base points of the grid (before the refinement around poles and zeros).
DEFAULT_POINTS = 1000
_XTOL = 1e-15  # relative frequency tolerance of the root-finder
#: A bracketed sign change of sin(arg L) is a phase crossing when |sin(arg L)| at the root is below this:
#: the evaluation's error bound, 10 eps kappa, with kappa up to 5e8 beside the lightly damped orbit-on
#: librations (measured: sin(arg L) scattered by 1.2e-7 there, which a former bound of 1e-8 took for
#: "no crossing" and dropped a phase crossing of the wheel loop at 1.2744e-4 rad/s).  A sign change
#: through a pole on the axis leaves |sin| of order one at the bracket's root, so it is still refused.
_SINE_TOL = 1e-6


def _db(gain: float) -> float:
    return 20.0 * math.log10(gain) if gain > 0 else -math.inf


def _hz(w: float) -> float:
    """``w`` (rad/s) in Hz, as ``w * (1 / 2 pi)`` (the product, not the quotient: the printed digits)."""
    return w * (1.0 / units.HZ)


def _json(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


# --- results ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PhaseCrossing:
    """A phase crossing, ``arg L(j w) = -180 deg (mod 360)``.

    Attributes
    ----------
    frequency : float
        ``w`` (rad/s).
    gain_margin : float
        ``1 / |L(j w)|``: the static loop gain that puts a closed-loop pole at ``j w``.
    """

    frequency: float
    gain_margin: float

    @property
    def frequency_hz(self) -> float:
        return _hz(self.frequency)

    @property
    def gain_margin_db(self) -> float:
        return _db(self.gain_margin)

    @property
    def direction(self) -> str:
        """``"increase"`` for an upward margin (``> 1``), ``"decrease"`` for a downward one."""
        return "increase" if self.gain_margin > 1.0 else "decrease"


@dataclass(frozen=True)
class GainCrossing:
    """A gain crossing, ``|L(j w)| = 1``.

    Attributes
    ----------
    frequency : float
        ``w`` (rad/s).
    phase_margin : float
        ``180 + arg L(j w)`` (deg), in ``(-180, 180]``.
    delay_margin : float
        ``(phase_margin mod 360) / w`` (s): the extra delay at the plant input that puts a pole at ``j w``.
    """

    frequency: float
    phase_margin: float
    delay_margin: float

    @property
    def frequency_hz(self) -> float:
        return _hz(self.frequency)


@dataclass(frozen=True)
class ModeMargin:
    """Gain margin of one flexible mode for one loop: the package's one definition.

    The factor by which the loop's gains (all of them: ``K_B`` and ``D_B``, or ``K_W`` and ``K_W D_W``) can
    be scaled before the mode's closed-loop pole reaches the imaginary axis.  At the crossing
    ``s = j w_c``, ``k L(j w_c) = -1``, so the factor is ``1 / |L(j w_c)|`` at a phase crossing of the loop
    transfer near the mode.  Two computations of it (they agree to 1e-4: ``tests/test_tuning.py``),
    told apart by :attr:`method`:

    * ``"frequency"`` (:func:`margins`): the phase crossing of largest ``|L|`` in the band the mode owns
      (module docstring, "Gain margin at a flexible resonance"); ``inf`` when ``L`` does not cross
      -180 deg there (a phase-stabilised mode).  :attr:`band` is set; :attr:`damping`,
      :attr:`increase`, :attr:`reduction` are NaN.
    * ``"eigenvalue"`` (:func:`reactionboom.tuning.flexible_margins`, the tuner's): the mode's pole followed
      by continuity as the gains are scaled up and down (to
      :data:`reactionboom.tuning.MAX_GAIN_FACTOR` and its inverse), the crossings bisected:
      :attr:`increase` and :attr:`reduction` both, :attr:`gain_margin` the smaller; below 1 for an
      unstable mode (its inverse is the factor that would stabilise it).

    Attributes
    ----------
    label : str
        ``"flexible k"``.
    natural_frequency_hz : float
        Natural frequency (Hz) of the mode's pole: the open-loop one (``"frequency"``), the closed-loop
        one (``"eigenvalue"``).
    gain_margin : float
        The margin (1); ``inf``: none found.
    crossing_hz : float
        Frequency of the crossing it belongs to (Hz); NaN when there is none.
    loop : str
        ``"gimbal"`` or ``"wheel"``: whose gains are scaled.
    band : (float, float) or None
        The band of frequencies (rad/s) the mode owns (``"frequency"``).
    damping : float
        Damping ratio of the mode's closed-loop pole (``"eigenvalue"``; NaN otherwise).
    increase, reduction : float
        Factors up and down to the crossings (``"eigenvalue"``; ``inf``: none within the search; NaN
        otherwise).
    method : str
        ``"frequency"`` or ``"eigenvalue"``.
    """

    label: str
    natural_frequency_hz: float
    gain_margin: float
    crossing_hz: float
    loop: str = ""
    band: tuple[float, float] | None = None
    damping: float = math.nan
    increase: float = math.nan
    reduction: float = math.nan
    method: str = "frequency"

    @property
    def natural_frequency(self) -> float:
        """:attr:`natural_frequency_hz` in rad/s."""
        return self.natural_frequency_hz * units.HZ

    @property
    def frequency(self) -> float:
        """The crossing's frequency (rad/s); NaN when there is none."""
        return self.crossing_hz * units.HZ

    @property
    def frequency_hz(self) -> float:
        """The crossing's frequency (Hz): :attr:`crossing_hz`."""
        return self.crossing_hz

    @property
    def margin(self) -> float:
        """:attr:`gain_margin` (the tuner's name)."""
        return self.gain_margin

    @property
    def gain_margin_db(self) -> float:
        return _db(self.gain_margin)

    def as_dict(self) -> dict:
        """JSON-ready, the tuner's keys (``frequency_hz`` there is :attr:`natural_frequency_hz`; ``None``
        for infinities and NaN)."""
        return {"label": self.label, "loop": self.loop, "frequency_hz": self.natural_frequency_hz,
                "damping": self.damping, "increase": _json(self.increase), "reduction": _json(self.reduction),
                "margin": _json(self.gain_margin), "crossing_hz": _json(self.crossing_hz)}


@dataclass(frozen=True)
class DiskMargin:
    """Symmetric disk margin (``sigma = 0``).

    Attributes
    ----------
    alpha : float
        ``alpha_max = 2 / ||S - T||_inf`` (0 when ``1 + L`` vanishes on the axis).
    frequency : float
        Where ``|S - T|`` peaks (rad/s).
    peak : float
        ``||S - T||_inf = max |(1 - L) / (1 + L)|`` on the imaginary axis.
    gain_margin : (float, float)
        Guaranteed gain range ``((1 - alpha/2) / (1 + alpha/2), (1 + alpha/2) / (1 - alpha/2))``.
    phase_margin : float
        Guaranteed phase range ``+-2 atan(alpha / 2)`` (deg).
    """

    alpha: float
    frequency: float
    peak: float
    gain_margin: tuple[float, float]
    phase_margin: float

    @classmethod
    def of(cls, peak: float, frequency: float) -> DiskMargin:
        alpha = 2.0 / peak if math.isfinite(peak) else 0.0
        a = 0.5 * alpha
        gm = ((1.0 - a) / (1.0 + a), (1.0 + a) / (1.0 - a)) if a < 1.0 else (0.0, math.inf)
        return cls(alpha, frequency, peak, gm, math.degrees(2.0 * math.atan(a)))

    @property
    def frequency_hz(self) -> float:
        return _hz(self.frequency)

    @property
    def gain_margin_db(self) -> tuple[float, float]:
        return _db(self.gain_margin[0]), _db(self.gain_margin[1])


@dataclass(frozen=True, eq=False)
class Margins:
    """Margins of one loop broken at the plant input (module docstring for the definitions).

    Attributes
    ----------
    loop : str
        ``"gimbal"`` (broken at ``T_B``) or ``"wheel"`` (at ``T_W``).
    stable : bool
        Whether the nominal closed loop (both loops closed) is asymptotically stable, apart from the
        ``neutral`` poles at the origin.
    open_loop_unstable : int
        Number of poles of ``L`` in the right half-plane (Nyquist: that many counter-clockwise
        encirclements of -1 are needed).
    phase_crossings : tuple of PhaseCrossing
        Every phase crossing, by frequency.
    gain_crossings : tuple of GainCrossing
        Every gain crossing, by frequency.
    modes : tuple of ModeMargin
        Per flexible mode of the plant, by frequency.
    disk : DiskMargin
    poles : tuple of Pole
        Closed-loop poles, labelled with the open-loop mode each continues from (``damp``-like table:
        :func:`damp_table`).
    bode : BodeData
        ``L`` on the grid (``bode.omega``, ``bode.response``, magnitude and unwrapped phase).
    note : str
        What the numbers mean for this loop (stable or not, unstable poles of ``L``).
    neutral : int
        Closed-loop poles at the origin (within ``sqrt(eps) ||A||_1``), left out of :attr:`stable`: with the
        orbit off the total angular momentum is conserved, and a wheel loop left open conserves the
        wheel's; no internal torque moves those poles.
    """

    loop: str
    stable: bool
    open_loop_unstable: int
    phase_crossings: tuple[PhaseCrossing, ...]
    gain_crossings: tuple[GainCrossing, ...]
    modes: tuple[ModeMargin, ...]
    disk: DiskMargin
    poles: tuple[Pole, ...]
    bode: BodeData
    note: str
    neutral: int = 0

    @property
    def gain_margin(self) -> float:
        """Smallest upward gain margin (``inf`` when there is none)."""
        return min((c.gain_margin for c in self.phase_crossings if c.gain_margin > 1.0), default=math.inf)

    @property
    def lower_gain_margin(self) -> float:
        """Largest downward gain margin (``0`` when there is none)."""
        return max((c.gain_margin for c in self.phase_crossings if c.gain_margin <= 1.0), default=0.0)

    @property
    def phase_margin(self) -> float:
        """The phase margin (deg) of smallest magnitude over the gain crossings (NaN when there is none)."""
        return min((c.phase_margin for c in self.gain_crossings), key=abs, default=math.nan)

    @property
    def delay_margin(self) -> float:
        """Least delay margin (s) over the gain crossings (``inf`` when ``|L|`` never crosses 1)."""
        return min((c.delay_margin for c in self.gain_crossings), default=math.inf)

    @property
    def delay_margin_frequency(self) -> float:
        """The gain crossing (rad/s) the delay margin belongs to (NaN when there is none)."""
        best = min(self.gain_crossings, key=lambda c: c.delay_margin, default=None)
        return math.nan if best is None else best.frequency

    def __repr__(self) -> str:
        best = min(self.gain_crossings, key=lambda c: abs(c.phase_margin), default=None)
        pm = "no gain crossing" if best is None else f"PM {best.phase_margin:.3g} deg at {best.frequency_hz:.3g} Hz"
        worst = min(self.modes, key=lambda m: m.gain_margin, default=None)
        gm = f"GM {self.gain_margin:.3g}" if worst is None else f"GM({worst.label}) {worst.gain_margin:.3g}"
        state = "stable" if self.stable else "UNSTABLE"
        return f"<Margins {self.loop} loop: {pm}, {gm}, disk {self.disk.alpha:.3g}, {state}>"

    def _repr_html_(self) -> str:
        """Jupyter: the margins, then the gain margin at each flexible resonance (frequencies in Hz)."""
        from .display import html_table

        d = self.disk
        summary = [
            ("closed loop", "stable" if self.stable else "UNSTABLE", ""),
            ("gain margin (upward)", self.gain_margin, ""),
            ("gain margin (downward)", self.lower_gain_margin, ""),
            ("phase margin", self.phase_margin, "deg"),
            ("delay margin", self.delay_margin, "s"),
            ("delay margin frequency", _hz(self.delay_margin_frequency), "Hz"),
            ("disk margin alpha", d.alpha, ""),
            ("disk gain range", f"{d.gain_margin[0]:.4g} to {d.gain_margin[1]:.4g}", ""),
            ("disk phase range", f"+-{d.phase_margin:.2f}", "deg"),
        ]
        modes = [(m.label, m.natural_frequency_hz, m.crossing_hz, m.gain_margin, m.gain_margin_db) for m in self.modes]
        return (html_table(["margin", "value", "unit"], summary, caption=f"{self.loop} loop margins")
                + html_table(["mode", "f_n (Hz)", "crossing (Hz)", "gain margin", "dB"], modes,
                             caption="gain margin at each flexible resonance"))

    def report(self, rate_gain_limit=None) -> str:
        """The text report of ``reactionboom margins``: crossings, per-mode margins, the stable gain range,
        delay and disk margins and the closed-loop poles (frequencies in Hz).

        Parameters
        ----------
        rate_gain_limit : reactionboom.locus.RateGainLimit, optional
            The delay study of the gimbal loop (:func:`reactionboom.locus.max_rate_gain`), reported when
            given.
        """
        port = "T_B" if self.loop == "gimbal" else "T_W"
        lines = [f"{self.loop} loop broken at {port} (L = -torque returned / torque injected, closed loop 1 + L); "
                 "frequencies in Hz", self.note,
                 f"phase crossings (arg L = -180 deg): {len(self.phase_crossings)}",
                 f"{'frequency':>14} {'gain margin':>13} {'dB':>9}  direction"]
        lines += [f"{c.frequency_hz:>14.6g} {_gain_text(c.gain_margin)}  {c.direction}" for c in self.phase_crossings]
        lines += [f"gain crossings (|L| = 1): {len(self.gain_crossings)}",
                  f"{'frequency':>14} {'phase margin (deg)':>19} {'delay margin (s)':>17}"]
        lines += [f"{c.frequency_hz:>14.6g} {c.phase_margin:>19.4f} {c.delay_margin:>17.6g}"
                  for c in self.gain_crossings]
        lines += ["gain margin at each flexible resonance (phase crossing of largest |L| in the mode's band)",
                  f"{'mode':<13}{'f_n':>12} {'crossing':>12} {'gain margin':>13} {'dB':>9}"]
        for m in self.modes:
            crossing = f"{m.frequency_hz:>12.6g}" if math.isfinite(m.frequency) else f"{'none':>12}"
            lines.append(f"{m.label:<13}{m.natural_frequency_hz:>12.6g} {crossing} {_gain_text(m.gain_margin)}")
        lines.append(f"static gain k in the loop stable for {self.lower_gain_margin:.6g} < k < {self.gain_margin:.6g}")
        if math.isfinite(self.delay_margin):
            lines.append(f"delay margin {self.delay_margin:.6g} s at {_hz(self.delay_margin_frequency):.6g} Hz; "
                         f"phase margin {self.phase_margin:.4f} deg")
        else:
            lines.append("delay margin: none (|L| never crosses 1)")
        d = self.disk
        lines.append(f"disk margin (symmetric): alpha = {d.alpha:.6g} (max |S - T| = {d.peak:.6g} at "
                     f"{d.frequency_hz:.6g} Hz); gain {d.gain_margin[0]:.4g} to {d.gain_margin[1]:.4g} "
                     f"({d.gain_margin_db[0]:+.2f} / {d.gain_margin_db[1]:+.2f} dB), phase +-{d.phase_margin:.2f} deg")
        if rate_gain_limit is not None:
            lines.append(rate_gain_limit.report())
        lines.append("closed-loop poles (damp)")
        lines.append(poles_table(self.poles))
        return "\n".join(lines)

    def as_dict(self) -> dict:
        """JSON-ready (frequencies in Hz, no infinities or NaN: ``None`` instead)."""

        def num(x):
            return float(x) if math.isfinite(x) else None

        return {
            "loop": self.loop,
            "stable": self.stable,
            "open_loop_unstable_poles": self.open_loop_unstable,
            "neutral_poles": self.neutral,
            "note": self.note,
            "phase_crossings": [
                {"frequency_hz": num(c.frequency_hz), "gain_margin": num(c.gain_margin),
                 "gain_margin_db": num(c.gain_margin_db), "direction": c.direction}
                for c in self.phase_crossings
            ],
            "gain_crossings": [
                {"frequency_hz": num(c.frequency_hz), "phase_margin_deg": num(c.phase_margin),
                 "delay_margin_s": num(c.delay_margin)}
                for c in self.gain_crossings
            ],
            "gain_margin": num(self.gain_margin),
            "lower_gain_margin": num(self.lower_gain_margin),
            "phase_margin_deg": num(self.phase_margin),
            "delay_margin_s": num(self.delay_margin),
            "delay_margin_frequency_hz": num(_hz(self.delay_margin_frequency)),
            "modes": [
                {"label": m.label, "natural_frequency_hz": num(m.natural_frequency_hz),
                 "crossing_frequency_hz": num(m.frequency_hz), "gain_margin": num(m.gain_margin),
                 "gain_margin_db": num(m.gain_margin_db)}
                for m in self.modes
            ],
            "disk_margin": {
                "alpha": num(self.disk.alpha), "frequency_hz": num(self.disk.frequency_hz),
                "peak_S_minus_T": num(self.disk.peak), "gain_margin": [num(g) for g in self.disk.gain_margin],
                "gain_margin_db": [num(g) for g in self.disk.gain_margin_db],
                "phase_margin_deg": num(self.disk.phase_margin),
            },
            "closed_loop_poles": damp_table(self.poles),
        }

    def plot(self, **kwargs):
        """Draw the loop transfer with its crossings marked; returns the :class:`control.ControlPlot`.

        Keywords go to :func:`reactionboom.plots.margins.margins_plot`."""
        from .plots.margins import margins_plot

        return margins_plot(self, **kwargs)


def damp_table(poles) -> list[dict]:
    """``damp``-like rows of labelled poles: ``{label, real, imag (1/s), natural_frequency_hz,
    damping_ratio}`` (``damping_ratio`` ``None`` at the origin, where it is undefined)."""
    rows = []
    for p in poles:
        zeta = p.damping_ratio
        rows.append({"label": p.label, "real": float(p.value.real), "imag": float(p.value.imag),
                     "natural_frequency_hz": _hz(p.natural_frequency),
                     "damping_ratio": float(zeta) if math.isfinite(zeta) else None})
    return rows


def _gain_text(g: float) -> str:
    """A gain margin and its dB (``-`` when 0 or infinite), 23 characters."""
    db = f"{20 * math.log10(g):+9.2f}" if 0 < g < math.inf else f"{'-':>9}"
    return f"{g:>13.6g} {db}"


# --- the computation ------------------------------------------------------------------------------------
def check_broken_loop(loop, gimbal, wheel) -> tuple[GimbalLoop, WheelLoop]:
    """The loops, checked, for breaking ``loop``: it must be one of :data:`LOOPS`, given (a loop not
    given is open) and have a non-zero gain."""
    if loop not in LOOPS:
        raise ParameterError(f"loop must be 'gimbal' or 'wheel', got {loop!r}")
    if (gimbal if loop == "gimbal" else wheel) is None:
        raise ParameterError(f"the {loop} loop is not given (a loop not given is open): there is no loop to break; "
                             f"pass {loop}=, e.g. reactionboom.loops.DEFAULT_{loop.upper()}_LOOP")
    gimbal, wheel = check_loops(gimbal, wheel)
    gains = (gimbal.K_B, gimbal.D_B) if loop == "gimbal" else (wheel.K_W, wheel.D_W)
    if not any(gains):
        names = "K_B, D_B" if loop == "gimbal" else "K_W, D_W"
        raise ParameterError(f"the {loop} loop is open ({names} all zero): there is no loop to break")
    return gimbal, wheel


def _default_range(L: control.StateSpace, res: Resolvent) -> tuple[float, float]:
    """Two decades beyond every pole and finite zero of ``L`` away from the origin (rad/s)."""
    roots = np.abs(np.concatenate([np.linalg.eigvals(L.A), res.transmission_zeros()]))
    roots = roots[np.isfinite(roots) & (roots > res.origin_radius)]
    if not len(roots):
        raise ParameterError("the loop has no pole or zero away from the origin: give wmin and wmax (rad/s)")
    return 0.01 * float(roots.min()), 100.0 * float(roots.max())


def _root(f, a: float, b: float) -> float:
    return brentq(f, a, b, xtol=_XTOL * a, rtol=4 * np.finfo(float).eps, maxiter=200)


def _brackets(values: np.ndarray) -> np.ndarray:
    """Indices ``i`` where ``values`` changes sign between ``i`` and ``i + 1`` (both finite)."""
    finite = np.isfinite(values[:-1]) & np.isfinite(values[1:])
    return np.flatnonzero(finite & (np.sign(values[:-1]) * np.sign(values[1:]) < 0))


def _sine(g: complex) -> float:
    """``sin(arg g)``: zero at 0 and -180 deg, smooth across both."""
    return g.imag / abs(g)


def _phase_crossings(evaluate, omega: np.ndarray, G: np.ndarray, dc) -> list[PhaseCrossing]:
    with np.errstate(invalid="ignore", divide="ignore"):
        sine = G.imag / np.abs(G)  # sin(arg L): zero at 0 and -180 deg
    out = []
    if dc is not None and dc.real < 0 and abs(dc.imag) <= 1e-12 * abs(dc):
        out.append(PhaseCrossing(0.0, 1.0 / abs(dc)))
    for i in np.flatnonzero(sine == 0.0):
        if G[i].real < 0:
            out.append(PhaseCrossing(float(omega[i]), 1.0 / abs(G[i])))
    for i in _brackets(sine):
        if G[i].real > 0 and G[i + 1].real > 0:
            continue  # a 0-deg crossing
        w = _root(lambda x: _sine(evaluate(x)), omega[i], omega[i + 1])
        g = evaluate(w)
        if g.real < 0 and np.isfinite(g) and abs(g.imag) <= _SINE_TOL * abs(g):
            out.append(PhaseCrossing(w, 1.0 / abs(g)))
    return sorted(out, key=lambda c: c.frequency)


def _gain_crossings(evaluate, omega: np.ndarray, G: np.ndarray) -> list[GainCrossing]:
    with np.errstate(divide="ignore"):
        log_gain = np.log(np.abs(G))
    out = []
    for i in _brackets(log_gain):
        w = _root(lambda x: math.log(abs(evaluate(x))), omega[i], omega[i + 1])
        pm = 180.0 + math.degrees(np.angle(evaluate(w)))
        pm = pm - 360.0 if pm > 180.0 else pm
        out.append(GainCrossing(w, pm, math.radians(pm % 360.0) / w))
    return out


def _disk_margin(evaluate, omega: np.ndarray, G: np.ndarray) -> DiskMargin:
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.abs((1.0 - G) / (1.0 + G))
    ratio = np.where(np.isnan(ratio), -np.inf, ratio)
    k = int(np.argmax(ratio))
    peak, where = float(ratio[k]), float(omega[k])
    if math.isfinite(peak) and 0 < k < len(omega) - 1:
        def minus(u):
            g = evaluate(math.exp(u))
            return -abs((1.0 - g) / (1.0 + g))

        best = minimize_scalar(minus, bounds=(math.log(omega[k - 1]), math.log(omega[k + 1])), method="bounded",
                               options={"xatol": 1e-12})
        if -best.fun > peak:
            peak, where = float(-best.fun), float(math.exp(best.x))
    return DiskMargin.of(peak, where)


def _mode_margins(model: BoomModel, loop: str, crossings: list[PhaseCrossing]) -> list[ModeMargin]:
    flexible = [(p.label, abs(p.value)) for p in model.poles() if p.label.startswith("flexible") and p.value.imag > 0]
    return _banded_margins(flexible, loop, crossings)


def response_margins(evaluate, omega: np.ndarray, response: np.ndarray, *, loop: str, flexible, dc=None):
    """``(phase crossings, gain crossings, per-mode margins, disk margin)`` of a loop transfer known by its
    values ``response`` on the grid ``omega`` (rad/s, ascending) and an evaluator ``evaluate(w) -> complex``:
    the computation of :func:`margins` for any frequency response (the sampled loop's ``L(e^{j w T})``,
    :mod:`reactionboom.sampled_margins`).  ``flexible``: ``[(label, w), ...]``, the frequencies (rad/s) the
    flexible modes' bands are centred on; ``dc``: ``L`` at ``w = 0`` when finite."""
    phase = _phase_crossings(evaluate, omega, response, dc)
    return (phase, _gain_crossings(evaluate, omega, response), _banded_margins(flexible, loop, phase),
            _disk_margin(evaluate, omega, response))


def _banded_margins(flexible, loop: str, crossings: list[PhaseCrossing]) -> list[ModeMargin]:
    flexible = sorted(flexible, key=lambda m: m[1])
    if not flexible:
        return []
    w = np.array([f for _, f in flexible])
    if len(w) == 1:
        edges = np.array([w[0] / 2.0, 2.0 * w[0]])
    else:
        inner = np.sqrt(w[:-1] * w[1:])
        edges = np.concatenate([[w[0] ** 2 / inner[0]], inner, [w[-1] ** 2 / inner[-1]]])
    out = []
    for k, (label, wn) in enumerate(flexible):
        lo, hi = float(edges[k]), float(edges[k + 1])
        inside = [c for c in crossings if lo <= c.frequency < hi]
        best = min(inside, key=lambda c: c.gain_margin, default=None)
        out.append(ModeMargin(label, _hz(float(wn)), math.inf if best is None else best.gain_margin,
                              math.nan if best is None else _hz(best.frequency), loop, (lo, hi)))
    return out


def margin_note(loop: str, stable: bool, unstable_poles, neutral: int, open_loop_unstable: int) -> str:
    """What the margins mean (:attr:`Margins.note`): stable or not, the unstable poles' labels, poles at the
    origin, unstable poles of ``L``."""
    if stable:
        text = f"closed loop stable: the margins are distances to instability of the {loop} loop"
        if neutral:
            text += (f" (apart from {neutral} pole(s) at the origin: a conserved angular momentum or a free angle, "
                     "which the internal torques T_B, T_W cannot move)")
    elif unstable_poles:
        labels = ", ".join(sorted({p.label for p in unstable_poles}))
        text = (f"closed loop UNSTABLE ({len(unstable_poles)} poles in the right half-plane: {labels}): the "
                "crossings are where a gain or a delay puts a pole on the imaginary axis, not margins")
    else:
        text = ("closed loop marginal (poles on the imaginary axis): the crossings are where a gain or a delay "
                "puts a pole on the imaginary axis, not margins")
    if open_loop_unstable:
        text += (f"; L has {open_loop_unstable} unstable poles, so stability needs encirclements of -1 and a "
                 "gain decrease can destabilise (downward margins)")
    return text


def margins(model: BoomModel, loop: str = "gimbal", *, gimbal: GimbalLoop | None = None,
            wheel: WheelLoop | None = None, points: int = DEFAULT_POINTS,
            wmin: float | None = None, wmax: float | None = None) -> Margins:
    """Margins of one loop broken at the plant input, from the state-space frequency response of ``L``.

    Parameters
    ----------
    model : BoomModel
        The plant.
    loop : str
        ``"gimbal"`` (``L`` broken at ``T_B``) or ``"wheel"`` (at ``T_W``).
    gimbal, wheel : GimbalLoop, WheelLoop or None
        The loops; a loop not given is open (the toolbox's one rule, :mod:`reactionboom.loops`), so the
        loop broken must be given (e.g. :data:`~reactionboom.loops.DEFAULT_GIMBAL_LOOP`).  The rate
        pick-off delay is the loop's Pade approximation, as in every linear system of the toolbox.
    points : int
        Log-spaced base points of the grid (refined around every lightly damped pole and zero of ``L``).
    wmin, wmax : float, optional
        Grid range (rad/s); default two decades beyond the lowest and the highest pole or finite zero of
        ``L`` away from the origin.

    Returns
    -------
    Margins
        Phase and gain crossings, per-mode gain margins, delay and disk margins, the closed-loop poles.

    Raises
    ------
    ParameterError
        Unknown ``loop``, a broken loop without gain, bad loops or model.

    Examples
    --------
    >>> import reactionboom as rb
    >>> from reactionboom.loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP
    >>> m = margins(rb.BoomModel(rb.nominal(), n_modes=4), "gimbal", gimbal=DEFAULT_GIMBAL_LOOP,
    ...             wheel=DEFAULT_WHEEL_LOOP)
    >>> m.stable, m.modes[0].label
    (True, 'flexible 1')
    >>> bool(1 < m.modes[0].gain_margin < 10 and 0 < m.disk.alpha < 2)
    True
    """
    check_model(model)
    gimbal, wheel = check_broken_loop(loop, gimbal, wheel)
    L = loop_transfer(model, loop, gimbal, wheel)
    res = Resolvent.of(L)
    if wmin is None or wmax is None:
        low, high = _default_range(L, res)
        wmin, wmax = (low if wmin is None else wmin), (high if wmax is None else wmax)
    omega = frequency_grid(L, wmin=wmin, wmax=wmax, points=points, input=0, output=0)
    bode = bode_data(L, omega, input=0, output=0)

    def evaluate(w: float) -> complex:
        return complex(res(np.array([w]))[0, 0, 0])

    lam = state_matrix_poles(model, L.A)
    at_origin = np.abs(lam) <= res.origin_radius
    dc = None if np.any(at_origin) else complex(res(np.array([0.0]))[0, 0, 0])
    phase, gain, _, disk = response_margins(evaluate, bode.omega, bode.response, loop=loop, flexible=(), dc=dc)
    n_rhp = int(np.sum(~at_origin & (lam.real > STABILITY_TOLERANCE * np.abs(lam))))
    poles = closed_loop_poles(model, gimbal, wheel)
    stable, unstable, neutral = _stability(poles, _origin_radius(closed_loop(model, gimbal, wheel).A))
    return Margins(
        loop, stable, n_rhp, tuple(phase), tuple(gain), tuple(_mode_margins(model, loop, phase)), disk,
        tuple(poles), bode, margin_note(loop, stable, unstable, neutral, n_rhp), neutral,
    )


def _origin_radius(A: np.ndarray) -> float:
    """Eigenvalues within this (1/s) are at the origin: ``sqrt(eps) ||A||_1`` of the balanced ``A``
    (:data:`reactionboom.frequency.ORIGIN_RADIUS`, the round-off radius of a rigid-body Jordan block)."""
    balanced, _ = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    return ORIGIN_RADIUS * float(np.linalg.norm(balanced, 1))


def _stability(poles, radius: float) -> tuple[bool, list[Pole], int]:
    """``(stable, unstable poles, poles at the origin)``: stable when every pole away from the origin has
    ``Re s < -STABILITY_TOLERANCE |s|``."""
    away = [p for p in poles if abs(p.value) > radius]
    unstable = [p for p in away if p.value.real > STABILITY_TOLERANCE * abs(p.value)]
    stable = all(p.value.real < -STABILITY_TOLERANCE * abs(p.value) for p in away)
    return stable, unstable, len(poles) - len(away)
