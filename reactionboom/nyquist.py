"""Nyquist analysis of the gimbal and wheel loops, broken at the plant input.

The loop transfer ``L`` is :func:`reactionboom.loops.loop_transfer`'s (torque injected at ``T_B`` or
``T_W`` to minus the torque the controller returns, the other loop closed), so the closed loop is
``control.feedback(L, 1)`` and its characteristic function is ``1 + L``: the critical point is ``-1``.

Method
------
* **Encirclements** are python-control's (:func:`control.nyquist_response`): the net number of
  *clockwise* encirclements of ``-1`` by ``L`` along the Nyquist D-contour (python-control's sign
  convention: clockwise positive, so the criterion reads ``Z = N + P``).  python-control's own
  frequency grid and indentation radius (``1e-4`` rad/s) do not suit this plant: its logarithmic grid
  steps over the lightly damped boom resonances (the count of a loop destabilised at the first boom
  mode comes out wrong) and ``1e-4`` rad/s is the size of the orbital librations themselves.  So the
  contour is given to it here: the frequency grid of :func:`reactionboom.frequency.frequency_grid` for
  ``L`` (refined around every lightly damped pole and zero), ``[0, w_min]`` filled in, and points
  inserted across every pole on the imaginary axis (the origin included); the indentation radius ``r``
  is :data:`INDENT_FRACTION` of the smallest of ``w_min`` and the real parts of the poles of ``L`` off the
  imaginary axis, so python-control indents (to the right, its default) around the poles on the axis
  only: the free wheel's pole at the origin, the rigid modes with the orbit off.  (With its defaults,
  python-control miscounts the gimbal loop destabilised at the first boom mode, and the wheel loop
  destabilised by a gain decrease.)
  python-control takes the side of an indentation from the sign of ``Re p``, which for a pole on the
  axis is round-off (the rigid-body Jordan block at the origin with the orbit off splits into
  ``+-3e-10``); the poles on the axis (``|Re s| <= STABILITY_TOLERANCE |s|``, or ``|s| <= sqrt(eps)
  ||A||_1`` of the balanced ``A``: at the origin) are therefore put on it exactly before the count, so
  every one is passed on its right and counts as stable.
* **P** is the number of eigenvalues of ``L``'s state matrix off the axis with ``Re s > 0``; **Z** the
  number of eigenvalues of the closed loop ``feedback(L, 1)`` with ``Re s > STABILITY_TOLERANCE |s|``,
  leaving out those at the origin (``|s| <= sqrt(eps) ||A||_1``), which no internal torque moves (a
  conserved angular momentum with the orbit off): :attr:`NyquistData.neutral`.  The Nyquist criterion
  ``Z = N + P`` is then a check of python-control's count against the eigenvalues
  (:attr:`NyquistData.criterion_holds`).
* **Distance to the critical point**: ``min |1 + L(j w)|`` over the grid, refined by a bounded scalar
  minimisation between the grid neighbours of the smallest value; it is ``1 / ||S||_inf`` with the
  sensitivity ``S = 1 / (1 + L)``.  ``L`` is evaluated by :func:`reactionboom.frequency.freqresp` (state
  space, balanced Schur form, no polynomials), not by python-control's dense solve.  The disk margin of
  :func:`reactionboom.margins.margins` (``alpha = 2 / ||S - T||_inf``) is bracketed by it:
  ``2 d / (2 + d) <= alpha <= 2 d / (2 - d)`` with ``d = min |1 + L|`` (from ``S - T = 2 S - 1``).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg
from scipy.optimize import minimize_scalar

from .errors import ParameterError
from .frequency import ORIGIN_RADIUS, freqresp, frequency_grid
from .locus import STABILITY_TOLERANCE
from .loops import GimbalLoop, WheelLoop, loop_transfer, state_matrix_poles
from .margins import DEFAULT_POINTS, check_broken_loop
from .statespace import BoomModel
from .units import HZ

__all__ = ["INDENT_FRACTION", "INDENT_POINTS", "NyquistData", "nyquist"]

#: Indentation radius as a fraction of the lowest grid frequency and of the smallest real part of the
#: poles of ``L`` off the imaginary axis.
INDENT_FRACTION = 0.1
#: Points on ``[0, w_min]`` and across each undamped pole of ``L`` (python-control's ``indent_points``).
INDENT_POINTS = 200


@dataclass(frozen=True, repr=False)
class NyquistData:
    """The Nyquist curve of one loop with its encirclement count and the distance to ``-1``.

    Attributes
    ----------
    loop : str
        ``"gimbal"`` or ``"wheel"``.
    omega : ndarray
        Frequencies (rad/s) of the positive imaginary axis, ascending.
    response : ndarray of complex
        ``L(j omega)`` (dimensionless; ``inf`` exactly at an undamped pole).
    encirclements : int
        Net clockwise encirclements ``N`` of ``-1`` by ``L`` over the D-contour (python-control's count and
        sign: counter-clockwise encirclements are negative).
    open_loop_unstable : int
        ``P``: poles of ``L`` in the open right half-plane (eigenvalues; those on the axis excluded).
    closed_loop_unstable : int
        ``Z``: closed-loop poles in the right half-plane (eigenvalues of ``feedback(L, 1)``).
    neutral : int
        Closed-loop poles at the origin (``|s| <= sqrt(eps) ||A||_1``, balanced), not counted in ``Z``.
    min_distance : float
        ``min |1 + L(j w)| = 1 / ||S||_inf``.
    min_distance_frequency : float
        Where it occurs (rad/s).
    closest_point : complex
        ``L`` there.
    indent_radius : float
        Radius (rad/s) of the contour's indentations around the poles of ``L`` on the imaginary axis.
    contour : ndarray of complex
        python-control's indented contour in the s-plane (its positive half, 1/s).
    description : str
        The model (``"16 cantilever-tip modes"``).
    notes : tuple of str
        python-control's warnings about the count (a non-integer winding), if any.
    """

    loop: str
    omega: np.ndarray
    response: np.ndarray
    encirclements: int
    open_loop_unstable: int
    closed_loop_unstable: int
    neutral: int
    min_distance: float
    min_distance_frequency: float
    closest_point: complex
    indent_radius: float
    contour: np.ndarray
    description: str = ""
    notes: tuple[str, ...] = ()

    @property
    def criterion_holds(self) -> bool:
        """The Nyquist criterion ``Z = N + P`` (``N`` clockwise) holds for the count and the eigenvalues."""
        return self.closed_loop_unstable == self.encirclements + self.open_loop_unstable

    @property
    def stable(self) -> bool:
        """No closed-loop pole in the right half-plane (from the eigenvalues; neutral ones allowed)."""
        return self.closed_loop_unstable == 0

    @property
    def sensitivity_peak(self) -> float:
        """``||S||_inf = 1 / min |1 + L|`` (``inf`` when the curve passes through ``-1``)."""
        return 1.0 / self.min_distance if self.min_distance > 0 else math.inf

    @property
    def frequency_hz(self) -> np.ndarray:
        return self.omega * (1 / HZ)

    @property
    def min_distance_frequency_hz(self) -> float:
        return self.min_distance_frequency * (1 / HZ)

    def __repr__(self) -> str:
        return (f"NyquistData(loop={self.loop!r}, N={self.encirclements}, P={self.open_loop_unstable}, "
                f"Z={self.closed_loop_unstable}, min|1+L|={self.min_distance:.4g} at "
                f"{self.min_distance_frequency_hz:.4g} Hz, {len(self.omega)} frequencies)")

    def _repr_html_(self) -> str:
        """Jupyter: the encirclement count, the criterion and the distance to -1."""
        from .display import html_table

        rows = [("encirclements of -1 (clockwise positive)", "N", self.encirclements),
                ("open-loop poles in the right half-plane", "P", self.open_loop_unstable),
                ("closed-loop poles in the right half-plane", "Z", self.closed_loop_unstable),
                ("Nyquist criterion Z = N + P", "", "holds" if self.criterion_holds else "FAILS"),
                ("min |1 + L|", "", self.min_distance),
                ("at (Hz)", "", self.min_distance_frequency_hz),
                ("sensitivity peak ||S||inf", "", self.sensitivity_peak)]
        where = f" ({self.description})" if self.description else ""
        return html_table(["", "", "value"], rows, caption=f"Nyquist: {self.loop} loop{where}")

    def report(self) -> str:
        """The text of ``reactionboom nyquist``."""
        n, p, z = self.encirclements, self.open_loop_unstable, self.closed_loop_unstable
        sense = "clockwise positive" + (f": {-n} counter-clockwise" if n < 0 else "")
        where = f"{self.description}, " if self.description else ""
        verdict = "holds" if self.criterion_holds else "FAILS: the count disagrees with the eigenvalues"
        state = "stable" if self.stable else f"UNSTABLE ({z} pole{'s' * (z != 1)} in the right half-plane)"
        if self.neutral:
            state += f"; {self.neutral} pole(s) at the origin that the loop cannot move"
        ms = self.sensitivity_peak
        lines = [
            f"{self.loop} loop broken at the plant input ({where}{len(self.omega)} frequencies "
            f"{self.frequency_hz[0]:.3g} to {self.frequency_hz[-1]:.3g} Hz)",
            f"encirclements of -1 (python-control nyquist_response): N = {n} ({sense})",
            f"open-loop poles in the right half-plane:   P = {p}",
            f"closed-loop poles in the right half-plane: Z = {z} (eigenvalues of feedback(L, 1))",
            f"Nyquist criterion Z = N + P: {z} = {n} + {p} {verdict}; closed loop {state}",
            f"distance to -1: min |1 + L| = {self.min_distance:.4g} at {self.min_distance_frequency_hz:.4g} Hz "
            f"(sensitivity peak ||S||inf = {ms:.4g}, {20 * math.log10(ms):.2f} dB)",
        ]
        lines += [f"note: {note}" for note in self.notes]
        return "\n".join(lines)

    def as_dict(self, *, curve: bool = False) -> dict:
        """JSON-ready (frequencies in Hz); ``curve=True`` adds ``frequency_hz``, ``real``, ``imag`` of ``L``."""
        ms = self.sensitivity_peak
        out = {
            "loop": self.loop,
            "encirclements": self.encirclements,
            "encirclement_sign": "clockwise positive (python-control); Z = N + P",
            "open_loop_unstable_poles": self.open_loop_unstable,
            "closed_loop_unstable_poles": self.closed_loop_unstable,
            "neutral_poles": self.neutral,
            "criterion_holds": self.criterion_holds,
            "stable": self.stable,
            "min_distance": self.min_distance,
            "min_distance_frequency_hz": self.min_distance_frequency_hz,
            "sensitivity_peak": ms if math.isfinite(ms) else None,
            "indent_radius": self.indent_radius,
            "points": len(self.omega),
            "notes": list(self.notes),
        }
        if curve:
            finite = np.isfinite(self.response)
            out["frequency_hz"] = self.frequency_hz[finite].tolist()
            out["real"] = self.response[finite].real.tolist()
            out["imag"] = self.response[finite].imag.tolist()
        return out

    def plot(self, **kwargs):
        """:func:`reactionboom.plots.nyquist.nyquist_plot` of this data (imports matplotlib)."""
        from .plots.nyquist import nyquist_plot

        return nyquist_plot(self, **kwargs)


# --- the computation ------------------------------------------------------------------------------------
def _origin_radius(A: np.ndarray) -> float:
    balanced, _ = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    return ORIGIN_RADIUS * float(np.linalg.norm(balanced, 1))


def _on_axis(poles: np.ndarray, radius: float) -> np.ndarray:
    """Poles at the origin or undamped (``|Re s| <= STABILITY_TOLERANCE |s|``)."""
    return (np.abs(poles) <= radius) | (np.abs(poles.real) <= STABILITY_TOLERANCE * np.abs(poles))


def _contour_frequencies(omega: np.ndarray, axis_poles: np.ndarray, r: float) -> np.ndarray:
    """``[0, w_min]``, the grid and ``INDENT_POINTS`` across ``[w - r, w + r]`` of each pole ``j w`` on the
    axis (``[0, r]`` for one at the origin), which python-control moves onto the indentation."""
    parts = [np.linspace(0.0, omega[0], INDENT_POINTS), omega]
    for w in np.unique(axis_poles.imag[axis_poles.imag >= 0.0]):
        parts.append(np.linspace(max(w - r, 0.0), w + r, INDENT_POINTS))
    return np.unique(np.concatenate(parts))


class _AxisExact(control.StateSpace):
    """``L`` whose :meth:`poles` puts the poles on the imaginary axis exactly on it (``Re s = 0``; the ones
    at the origin at ``0``), so that python-control indents to the right of every one of them: its
    indentation side follows the sign of ``Re s``, which is round-off for these (a rigid-body Jordan
    block at the origin splits into ``+-3e-10``)."""

    def __init__(self, sys: control.StateSpace, poles: np.ndarray):
        super().__init__(sys)
        self._exact_poles = poles

    def poles(self):
        return self._exact_poles.copy()


def _closest_approach(L: control.StateSpace, omega: np.ndarray, G: np.ndarray) -> tuple[float, float, complex]:
    """``(min |1 + L|, frequency, L there)`` on the grid, refined between the neighbours of the grid's
    minimum."""
    with np.errstate(invalid="ignore"):
        distance = np.where(np.isfinite(G), np.abs(1.0 + G), np.inf)
    k = int(np.argmin(distance))
    best, where = float(distance[k]), float(omega[k])
    if 0 < k < len(omega) - 1:
        def f(u):
            return abs(1.0 + complex(freqresp(L, [math.exp(u)], input=0, output=0)[0]))

        res = minimize_scalar(f, bounds=(math.log(omega[k - 1]), math.log(omega[k + 1])), method="bounded",
                              options={"xatol": 1e-12})
        if res.fun < best:
            best, where = float(res.fun), float(math.exp(res.x))
    return best, where, complex(freqresp(L, [where], input=0, output=0)[0])


def nyquist(model: BoomModel, loop: str = "gimbal", *, gimbal: GimbalLoop | None = None,
            wheel: WheelLoop | None = None, omega=None, points: int = DEFAULT_POINTS) -> NyquistData:
    """Nyquist curve of one loop broken at the plant input, python-control's encirclement count, the
    right-half-plane poles and the distance to ``-1`` (module docstring, "Method").

    Parameters
    ----------
    model : BoomModel
    loop : {"gimbal", "wheel"}
        Where ``L`` is broken: at the plant input ``T_B`` or ``T_W``.
    gimbal, wheel : GimbalLoop, WheelLoop or None
        The controller, as in :func:`reactionboom.margins.margins`: a loop not given is open, so the loop
        broken must be given (e.g. :data:`~reactionboom.loops.DEFAULT_GIMBAL_LOOP`).
    omega : array_like, optional
        Frequencies (rad/s), positive, of the positive imaginary axis; default
        :func:`~reactionboom.frequency.frequency_grid` of ``L`` over its default range (a decade below the
        lowest pole or zero away from the origin, two decades above the highest pole).  Give a range that
        covers every pole, or the count misses encirclements (the criterion check then fails).
    points : int
        Log-spaced base points of the default grid, before its refinement.

    Returns
    -------
    NyquistData

    Raises
    ------
    ParameterError
        Unknown ``loop``, a broken loop without gain, bad loops, model or ``omega``.

    Examples
    --------
    >>> import reactionboom as rb
    >>> data = nyquist(rb.BoomModel(rb.nominal(), n_modes=4), "gimbal", gimbal=rb.DEFAULT_GIMBAL_LOOP,
    ...                wheel=rb.DEFAULT_WHEEL_LOOP)
    >>> data.encirclements, data.open_loop_unstable, data.closed_loop_unstable, data.criterion_holds
    (-2, 2, 0, True)
    """
    gimbal, wheel = check_broken_loop(loop, gimbal, wheel)  # the model is checked by loop_transfer
    L = loop_transfer(model, loop, gimbal, wheel)
    poles = state_matrix_poles(model, L.A)
    if omega is None:  # up to two decades above every pole, as margins (the wheel channel's own default
        # range stops below the boom modes, which it sees as cancelled pole-zero pairs)
        w = frequency_grid(L, wmax=100.0 * float(np.abs(poles).max()), points=points, input=0, output=0)
    else:
        w = np.unique(np.asarray(omega, dtype=float))
        if w.ndim != 1 or len(w) < 2 or not np.all(np.isfinite(w)) or w[0] <= 0:
            raise ParameterError("omega must hold at least two positive finite frequencies (rad/s)")
    G = freqresp(L, w, input=0, output=0)
    axis = _on_axis(poles, _origin_radius(L.A))
    poles[axis] = 1j * np.where(np.abs(poles[axis]) <= _origin_radius(L.A), 0.0, poles[axis].imag)
    off = np.abs(poles[~axis].real)
    r = INDENT_FRACTION * float(min(w[0], off.min() if len(off) else w[0]))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        response = control.nyquist_response(_AxisExact(L, poles), omega=_contour_frequencies(w, poles[axis], r),
                                            indent_radius=r, indent_direction="right", indent_points=INDENT_POINTS)
    notes = tuple(sorted({str(c.message) for c in caught if "non-integer" in str(c.message)}))

    A_cl = control.feedback(L, 1).A
    closed = state_matrix_poles(model, A_cl)
    at_origin = np.abs(closed) <= _origin_radius(A_cl)
    unstable = ~at_origin & (closed.real > STABILITY_TOLERANCE * np.abs(closed))
    distance, where, point = _closest_approach(L, w, G)
    return NyquistData(
        loop, w, G, int(response.count), int(np.sum(~axis & (poles.real > 0))), int(np.sum(unstable)),
        int(np.sum(at_origin)), distance, where, point, r, np.asarray(response.contour),
        f"{model.n_modes} {model.basis} modes", notes,
    )
