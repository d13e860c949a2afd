"""Root loci in state space, and the delay study of the gimbal rate loop.

Every pole here is an eigenvalue of the closed-loop state matrix of
:func:`reactionboom.loops.closed_loop` (``numpy.linalg.eigvals``, backward stable; for a gain acting
through one input, a root of the secular equation of that rank-one update in the open loop's
eigenbasis, certified, the dense eigenvalues where it cannot be: :mod:`reactionboom.secular`); no
polynomial in ``s`` is formed.  python-control's :func:`control.root_locus_map` finds the roots of ``den + k num``; for
the collocated rate loop of this plant that is still accurate to 1e-7 up to some 28 modes (all its
roots in the left half-plane keep the coefficients free of cancellation), then it collapses: 4e-6 at
32 modes, 3e-3 at 36 and, at 40 modes and ``D_B = 100 N m s``, 4 % errors with poles in the right
half-plane where there are none (``tests/test_locus.py``).

* :func:`root_locus` -- closed-loop poles against one parameter: a loop gain (``K_B, D_B, K_W,
  D_W``), the rate pick-off's ``delay``, or the plant's ``tip_mass``, ``boom_length``,
  ``vehicle_inertia``.  A gain enters the closed-loop matrix affinely, ``A(k) = A_0 + k dA`` (and
  ``A(delay) = A_a + A_b / delay`` for the Pade delay), so those loci cost one eigenvalue problem per
  point; plant parameters rebuild the model.  Loci are ordered by continuity
  (:func:`scipy.optimize.linear_sum_assignment` between successive sets, with a linear predictor)
  and the grid is refined where a pole moves fast relative to its size or to its neighbours.
  Each locus is labelled with the open-loop mode it starts from.
* :func:`pole_grid` -- closed-loop poles over a grid of two gains (the secular equation when both act
  through one input, batched eigenvalues otherwise).
* :func:`max_rate_gain`, :func:`max_delay` -- the paper's delay study: the largest ``D_B`` keeping
  every flexible mode stable for a given delay, and the other way round.

Labels (:class:`reactionboom.poles.PoleLabel`).  Open-loop poles carry :meth:`BoomModel.poles` labels
(``"wheel"``, ``"rigid"``, ``"libration k"``, ``"flexible k"``), controller states ``"delay"`` (Pade) and
``"filter"``.  The closed loop at a parameter value is reached from the open loop by scaling every gain
from 0 to 1 (an affine path) and following the poles (:func:`reactionboom.poles.label_by_continuation`).
Poles that start together at one point (the rigid modes at the origin with the orbit off) share a label
set there, and which of them gets which label is arbitrary.

Stability.  A pole counts as unstable when ``Re s > STABILITY_TOLERANCE |s|``
(:data:`reactionboom.poles.STABILITY_TOLERANCE`: round-off of the exact zero eigenvalues is ~1e-14
relative); the delay study watches every pole except those labelled
``rigid``, ``wheel`` and ``libration``: the rigid modes are the attitude loop's business, and with
``K_B = 0`` they are neutral (zero eigenvalues: conserved momentum and a free boom angle).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg

from . import beam
from .errors import ParameterError, check_finite
from .loops import (
    DEFAULT_GIMBAL_LOOP,
    DEFAULT_PADE_ORDER,
    DEFAULT_WHEEL_LOOP,
    GAIN_UNITS,
    LOOP_GAINS,
    GimbalLoop,
    RollOff,
    WheelLoop,
    check_loops,
    check_model,
    closed_loop,
    law_parameter,
    open_loop_poles,
    zero_gains,
)
from .params import TipMass
from .poles import (
    RIGID_KINDS,
    STABILITY_TOLERANCE,
    Pole,
    PoleLabel,
    PoleTable,
    by_frequency,
    label_by_continuation,
    track,
    track_subset,
)
from .progress import Progress, notify
from .secular import LocusPoles, RankOneFamily, grid_poles
from .spectrum import momentum_rows, structured_eigvals
from .statespace import BoomModel
from .units import HZ

#: Loop gains: parameter -> loop (the control law's declaration, :data:`reactionboom.law.LOOP_GAINS`).
GAINS = LOOP_GAINS
#: Plant parameters: parameter -> unit.
PLANT_PARAMETERS = {"tip_mass": "kg", "boom_length": "m", "vehicle_inertia": "kg*m^2"}
#: Every parameter a locus can run over, with its unit: the gains and the delay (as declared in
#: :data:`reactionboom.law.LAW_PARAMETERS`), then the plant's.
PARAMETERS = {**GAIN_UNITS, **PLANT_PARAMETERS}
#: Kinds of the modes that are rigid without the orbit (not watched by the delay study).
RIGID_LABELS = RIGID_KINDS


def check_parameter(name) -> str:
    if name not in PARAMETERS:
        raise ParameterError(f"unknown locus parameter {name!r}; accepted: {', '.join(PARAMETERS)}")
    return name


def is_rigid(label: PoleLabel | str) -> bool:
    """Whether ``label`` names a mode that is rigid without the orbit (rigid, wheel, libration)."""
    return PoleLabel.parse(label).rigid


# --- the closed loop as a function of one parameter ------------------------------------------------
def _plant(model: BoomModel, name: str, value: float) -> BoomModel:
    c = model.config
    if name == "tip_mass":
        config = dataclasses.replace(c, tip=TipMass(value))
    elif name == "boom_length":
        config = dataclasses.replace(c, boom=dataclasses.replace(c.boom, length=value))
    else:
        config = dataclasses.replace(c, vehicle=dataclasses.replace(c.vehicle, pitch_inertia=value))
    return BoomModel(config, n_modes=model.n_modes, basis=model.basis, beta0=model.dynamics.beta0)


class _Family:
    """The closed-loop state matrix ``A(p)`` against one parameter ``p`` (and the setup at ``p``)."""

    def __init__(self, model: BoomModel, name: str, gimbal: GimbalLoop, wheel: WheelLoop):
        self.model, self.name, self.gimbal, self.wheel = model, check_parameter(name), gimbal, wheel
        self._affine = None
        if name in GAIN_UNITS and law_parameter(name).affine:  # the gains
            A0 = closed_loop(model, *self._loops(0.0)).A
            self._affine = (A0, closed_loop(model, *self._loops(1.0)).A - A0, False)
        elif name == "delay":  # the Pade block is (A/tau, B/tau, C, D): A = A_a + A_b / tau
            A1, A2 = (closed_loop(model, *self._loops(t)).A for t in (1.0, 0.5))
            self._affine = (2.0 * A1 - A2, A2 - A1, True)

    def secular(self) -> LocusPoles | None:
        """The poles by the secular equation (:class:`reactionboom.secular.LocusPoles`) when the parameter is
        a gain acting through one input (``dA`` of rank one), else ``None``; made once."""
        if not hasattr(self, "_secular"):
            self._secular = None
            if self._affine is not None and not self._affine[2]:
                A0, dA, _ = self._affine
                self._secular = LocusPoles.of(A0, dA, conserved=_conserved_rows(self.model, (A0, A0 + dA)))
        return self._secular

    def _loops(self, value: float) -> tuple[GimbalLoop, WheelLoop]:
        if self.name not in GAIN_UNITS:  # a plant parameter
            return self.gimbal, self.wheel
        if law_parameter(self.name).loop == "gimbal":
            return dataclasses.replace(self.gimbal, **{self.name: value}), self.wheel
        return self.gimbal, dataclasses.replace(self.wheel, **{self.name: value})

    def check(self, value: float) -> float:
        value = check_finite(f"{self.name} value", value)
        if self.name == "delay" and not value > 0.0:
            raise ParameterError(
                f"a delay locus needs positive delays (at zero delay the Pade states leave the model), got {value!r}"
            )
        if self.name in PLANT_PARAMETERS and not value > 0.0:
            raise ParameterError(f"{self.name} must be positive along a locus, got {value!r}")
        return value

    def setup(self, value: float) -> tuple[BoomModel, GimbalLoop, WheelLoop]:
        model = _plant(self.model, self.name, value) if self.name in PLANT_PARAMETERS else self.model
        return (model, *self._loops(value))

    def matrix(self, value: float) -> np.ndarray:
        if self._affine is not None:
            A0, dA, inverse = self._affine
            return A0 + (1.0 / value if inverse else value) * dA
        return closed_loop(*self.setup(value)).A


def _midpoint(a: float, b: float) -> float:
    return math.sqrt(a * b) if a > 0 and b > 0 else 0.5 * (a + b)


def _continued(model: BoomModel, gimbal=None, wheel=None) -> tuple[np.ndarray, list[PoleLabel]]:
    """Closed-loop poles and the open-loop mode each continues from, in the open loop's order
    (:func:`reactionboom.poles.label_by_continuation`)."""
    check_model(model)
    gimbal, wheel = check_loops(gimbal, wheel)
    A0 = closed_loop(model, *zero_gains(gimbal, wheel)).A
    A1 = closed_loop(model, gimbal, wheel).A
    rows, names = momentum_rows(model.dynamics, A1)  # conserved by A1 and by A0 (no gain): on the whole path
    return label_by_continuation(A0, A1 - A0, open_loop_poles(model, gimbal, wheel), conserved=rows,
                                 conserved_names=names)


def closed_loop_poles(model: BoomModel, gimbal: GimbalLoop | None = None, wheel: WheelLoop | None = None) -> list[Pole]:
    """Closed-loop poles, each labelled with the open-loop mode it continues from, by natural frequency.

    The gains are scaled from zero to their values (the closed-loop matrix is affine in that scale)
    and the poles followed by continuity (:func:`reactionboom.poles.label_by_continuation`); labels are
    those of :meth:`BoomModel.poles` and ``"delay"``, ``"filter"`` for controller states.
    """
    return PoleTable(by_frequency(*_continued(model, gimbal, wheel)))


# --- root locus -----------------------------------------------------------------------------------
#: Relative width (of the parameter value) to which a crossing of the imaginary axis is bisected.
CROSSING_RTOL = 1e-9


@dataclass(frozen=True)
class Crossing:
    """Where a locus crosses the stability boundary ``Re s = STABILITY_TOLERANCE |s|``.

    Attributes
    ----------
    label : str
        The locus (the open-loop mode it starts from); one of each conjugate pair (``Im s >= 0``).
    value : float
        The parameter value of the crossing (SI): bisected on the closed-loop eigenvalues until the
        bracket is narrower than :data:`CROSSING_RTOL` times its end (or than ``1e-300``), then
        interpolated linearly in ``Re s`` inside that bracket.
    bracket : (float, float)
        The values on either side (the pole stable at the first, unstable at the second for a crossing
        into the right half-plane).
    frequency : float
        ``|Im s|`` at the crossing (rad/s).
    into_rhp : bool
        ``True`` into the right half-plane as the parameter moves along :attr:`RootLocus.values`,
        ``False`` back out.
    """

    label: str
    value: float
    bracket: tuple[float, float]
    frequency: float
    into_rhp: bool

    def as_dict(self) -> dict:
        """JSON-ready: ``{label, value, frequency_rad_s, frequency_hz, into_rhp}``."""
        return {"label": self.label, "value": self.value, "frequency_rad_s": self.frequency,
                "frequency_hz": self.frequency / (2.0 * math.pi), "into_rhp": self.into_rhp}


@dataclass(frozen=True, eq=False)
class RootLocus:
    """Closed-loop poles against one parameter.

    Attributes
    ----------
    parameter : str
        Its name (``"D_B"``, ``"tip_mass"``, ...).
    unit : str
        Its unit.
    values : ndarray (K,)
        Parameter values (SI), refined.
    loci : ndarray (K, n) complex
        ``loci[k, j]``: pole ``j`` at ``values[k]`` (1/s); column ``j`` is one continuous locus.
    modes : tuple of PoleLabel (n,)
        The open-loop mode each locus starts from (:attr:`labels`: their text).
    zeros : ndarray complex
        For a gain: the finite zeros of the loop it closes (where the loci end as the gain grows);
        empty otherwise.
    crossings : tuple of Crossing
        Every crossing of the stability boundary by a locus, in and out, ordered along :attr:`values`
        (computed by :func:`root_locus`; empty when constructed without them).
    fallbacks : int
        For a gain acting through one input (the poles by the secular equation,
        :class:`reactionboom.secular.LocusPoles`): the values whose poles it could not certify, computed
        by dense eigenvalues instead (also logged at INFO in the ``reactionboom.secular`` log); 0 otherwise.
    """

    parameter: str
    unit: str
    values: np.ndarray
    loci: np.ndarray
    modes: tuple[PoleLabel, ...]
    zeros: np.ndarray
    crossings: tuple[Crossing, ...] = ()
    fallbacks: int = 0

    @property
    def labels(self) -> tuple[str, ...]:
        """The label text of each locus (``str`` of :attr:`modes`)."""
        return tuple(str(m) for m in self.modes)

    def __repr__(self) -> str:
        v = self.values
        return (f"<RootLocus in {self.parameter} ({self.unit}) from {v[0]:.4g} to {v[-1]:.4g}: {len(v)} values, "
                f"{self.loci.shape[1]} loci, {len(self.zeros)} zeros, {len(self.crossings)} crossings>")

    def _repr_html_(self) -> str:
        """Jupyter: a short summary (the parameter's range, the loci, the zeros), then the crossings of the
        imaginary axis, if any."""
        from .display import html_table

        v = self.values
        rows = [("parameter", f"{self.parameter} ({self.unit})"), ("from", float(v[0])), ("to", float(v[-1])),
                ("values", len(v)), ("loci", self.loci.shape[1]), ("zeros", len(self.zeros)),
                ("crossings", len(self.crossings))]
        text = html_table(["", ""], rows, caption="root locus")
        if self.crossings:
            text += html_table(["locus", f"{self.parameter} ({self.unit})", "frequency (rad/s)", "direction"],
                               [(c.label, c.value, c.frequency, "into RHP" if c.into_rhp else "out of RHP")
                                for c in self.crossings], caption="crossings of the imaginary axis")
        return text

    def report(self, loop: str | None = None) -> str:
        """The text table ``reactionboom rlocus`` prints: per locus (one of each conjugate pair) its start,
        end and largest real part (1/s), then each crossing of the imaginary axis (:attr:`crossings`: the
        parameter value and the frequency) or a line saying there is none.

        Parameters
        ----------
        loop : {"gimbal", "wheel"}, optional
            The loop named in the heading; default: the loop of a gain (the gimbal loop for ``delay``;
            a plant parameter's heading names no loop).
        """
        loop = loop if loop is not None else GAINS.get(self.parameter, "gimbal" if self.parameter == "delay" else None)
        v = self.values
        where = f"the {loop} loop" if loop is not None else "the closed loop"
        lines = [f"root locus of {where} in {self.parameter} ({self.unit}) from {v[0]:.6g} to {v[-1]:.6g}, "
                 f"{len(v)} values; poles in 1/s",
                 f"{'locus':<14}{'start':>28}{'end':>28}{'max real part':>16}"]
        for j, label in enumerate(self.labels):
            z = self.loci[:, j]
            if z[0].imag < 0:
                continue  # the conjugate of a locus already shown
            lines.append(f"{label:<14}{z[0].real:>14.5g}{z[0].imag:>+13.5g}j{z[-1].real:>14.5g}"
                         f"{z[-1].imag:>+13.5g}j{z.real.max():>16.5g}")
        if not self.crossings:
            lines.append("no locus crosses the imaginary axis over this range")
        for c in self.crossings:
            way = "into the right half-plane" if c.into_rhp else "back into the left half-plane"
            lines.append(f"crossing: {c.label} {way} at {self.parameter} = {c.value:.7g} {self.unit}, "
                         f"{c.frequency:.6g} rad/s ({c.frequency / (2.0 * math.pi):.6g} Hz)")
        return "\n".join(lines)

    def pole_zero_data(self) -> control.PoleZeroData:
        """As python-control's data object (draw with :func:`control.root_locus_plot` or
        :func:`control.pole_zero_plot`); ``gains`` are the parameter values."""
        return control.PoleZeroData(self.loci[0], self.zeros, gains=self.values, loci=self.loci,
                                    sort_loci=False, sysname=f"root locus in {self.parameter}")

    def max_real_part(self, *, exclude_rigid: bool = False) -> np.ndarray:
        """Largest real part (1/s) at each value, over all loci or over the non-rigid ones."""
        keep = [not (exclude_rigid and mode.rigid) for mode in self.modes]
        return self.loci[:, keep].real.max(axis=1)

    def as_dict(self) -> dict:
        """JSON-ready: ``{parameter, unit, values, loci: [{label, real, imag}], zeros: {real, imag},
        crossings: [Crossing.as_dict()]}``."""
        return {
            "parameter": self.parameter,
            "unit": self.unit,
            "values": [float(v) for v in self.values],
            "loci": [
                {"label": label, "real": [float(x) for x in self.loci[:, j].real],
                 "imag": [float(x) for x in self.loci[:, j].imag]}
                for j, label in enumerate(self.labels)
            ],
            "zeros": {"real": [float(z.real) for z in self.zeros], "imag": [float(z.imag) for z in self.zeros]},
            "crossings": [c.as_dict() for c in self.crossings],
        }

    def plot(self, **kwargs):
        """Draw the loci; returns the :class:`control.ControlPlot`.

        Keywords go to :func:`reactionboom.plots.locus.root_locus_plot`."""
        from .plots.locus import root_locus_plot

        return root_locus_plot(self, **kwargs)


def default_span(name: str, model: BoomModel, gimbal: GimbalLoop, wheel: WheelLoop) -> tuple[float, float]:
    """Default range of a parameter: gains from 0 to ten times their value (or the default loop's),
    the delay from 0.01 s to 2 s, plant parameters from half to twice their value."""
    check_parameter(name)
    if name in GAINS:
        loop, default = (gimbal, DEFAULT_GIMBAL_LOOP) if GAINS[name] == "gimbal" else (wheel, DEFAULT_WHEEL_LOOP)
        value = getattr(loop, name) or getattr(default, name)
        return (0.0, 10.0 * value) if value > 0 else (10.0 * value, 0.0)
    if name == "delay":
        return 0.01, 2.0
    value = {"tip_mass": model.config.tip.mass, "boom_length": model.config.boom.length,
             "vehicle_inertia": model.config.vehicle.pitch_inertia}[name]
    return 0.5 * value, 2.0 * value


def parameter_grid(span, points: int = 101) -> np.ndarray:
    """``points`` values over ``span = (lo, hi)``: logarithmic when ``0 < lo`` and ``hi / lo > 10``, a
    zero then logarithmic over four decades when ``lo == 0 < hi``, linear otherwise."""
    lo, hi = (check_finite("range start", span[0]), check_finite("range end", span[1]))
    if not hi > lo:
        raise ParameterError(f"range must have LO < HI, got {lo!r}:{hi!r}")
    if isinstance(points, bool) or not isinstance(points, int) or points < 2:
        raise ParameterError(f"points must be an integer >= 2, got {points!r}")
    if lo > 0 and hi / lo > 10:
        return np.geomspace(lo, hi, points)
    if lo == 0:
        return np.concatenate([[0.0], np.geomspace(hi * 1e-4, hi, points - 1)])
    return np.linspace(lo, hi, points)


def _loop_zeros(family: _Family) -> np.ndarray:
    """Finite zeros of ``c^T (sI - A_0)^-1 b`` when the gain's ``dA = b c^T`` has rank one."""
    if family.name not in GAINS:
        return np.zeros(0, dtype=complex)
    A0, dA, _ = family._affine
    U, s, Vt = np.linalg.svd(dA)
    if s[0] == 0.0 or (len(s) > 1 and s[1] > 1e-10 * s[0]):
        return np.zeros(0, dtype=complex)
    b, c = U[:, 0] * s[0], Vt[0]
    n = A0.shape[0]
    P = np.block([[A0, b[:, None]], [c[None, :], np.zeros((1, 1))]])
    Q = np.zeros((n + 1, n + 1))
    Q[:n, :n] = np.eye(n)
    alpha, beta = scipy.linalg.eigvals(P, Q, homogeneous_eigvals=True)
    norm = np.hypot(np.abs(alpha), np.abs(beta))
    alpha, beta = alpha / norm, beta / norm
    # The pencil's infinite eigenvalues (the zeros "at infinity", one per unit of relative degree) form
    # Jordan chains; rounding of order eps ||P|| splits a chain of length 2 into a pair with
    # |beta| ~ sqrt(eps ||P||) (seen: 2.4e-6 at ||P|| = 4.2e3, i.e. spurious zeros at +-4.2e5 rad/s whose
    # presence depended on the last bits of A).  Ten times that bound marks an eigenvalue as infinite;
    # the finite zeros here have |beta| >= 1e-2.
    finite = np.abs(beta) > 10.0 * np.sqrt(np.finfo(float).eps * np.linalg.norm(P, 2))
    return alpha[finite] / beta[finite]


def _unstable(z: complex) -> bool:
    return z.real > STABILITY_TOLERANCE * abs(z)


def _crossing(family: _Family, label: str, lo: float, hi: float, z_lo: complex, z_hi: complex) -> Crossing:
    """Bisect one locus's crossing between ``lo`` (pole ``z_lo``) and ``hi`` (pole ``z_hi``)."""
    into = not _unstable(z_lo)
    while abs(hi - lo) > max(CROSSING_RTOL * max(abs(lo), abs(hi)), 1e-300):
        mid = _midpoint(lo, hi)
        if mid in (lo, hi):
            break
        _, path = track_subset(family.matrix, [lo, mid], [z_lo], poles=family.secular())
        z_mid = complex(path[-1, 0])
        if _unstable(z_mid) != into:
            lo, z_lo = mid, z_mid
        else:
            hi, z_hi = mid, z_mid
    r_lo, r_hi = z_lo.real - STABILITY_TOLERANCE * abs(z_lo), z_hi.real - STABILITY_TOLERANCE * abs(z_hi)
    t = r_lo / (r_lo - r_hi) if r_lo != r_hi else 0.5
    value = lo + t * (hi - lo)
    frequency = abs(z_lo.imag + t * (z_hi.imag - z_lo.imag))
    return Crossing(label, float(value), (float(lo), float(hi)), float(frequency), into)


def find_crossings(family: _Family, values: np.ndarray, loci: np.ndarray, labels) -> tuple[Crossing, ...]:
    """Every crossing of the stability boundary along the loci (one of each conjugate pair), bisected."""
    found = []
    for j, label in enumerate(labels):
        z = loci[:, j]
        flags = np.array([_unstable(complex(x)) for x in z])
        for k in np.flatnonzero(flags[1:] != flags[:-1]):
            if z[k].imag < 0 or (z[k].imag == 0 and z[k + 1].imag < 0):
                continue  # the conjugate of a crossing kept
            found.append(_crossing(family, str(label), float(values[k]), float(values[k + 1]), complex(z[k]),
                                   complex(z[k + 1])))
    order = 1.0 if values[-1] >= values[0] else -1.0
    return tuple(sorted(found, key=lambda c: order * c.value))


def root_locus(model: BoomModel, parameter: str = "D_B", values=None, *, gimbal: GimbalLoop | None = None,
               wheel: WheelLoop | None = None, span=None, points: int = 101, refine: bool = True,
               rtol: float = 0.05, max_points: int = 2000, progress: Progress | None = None) -> RootLocus:
    """Closed-loop poles against one parameter, as continuous labelled loci.

    Parameters
    ----------
    model : BoomModel
    parameter : str
        One of :data:`PARAMETERS`: ``K_B`` (N m/rad), ``D_B`` (N m s), ``K_W`` (N m/rad), ``D_W`` (s),
        ``delay`` (s), ``tip_mass`` (kg), ``boom_length`` (m), ``vehicle_inertia`` (kg m^2).
    values : array_like, optional
        The values (SI), monotonic; more are inserted where the poles move fast (``refine``).
    gimbal, wheel : GimbalLoop, WheelLoop or None
        The loops (``None``: open); the parameter replaces its own field.
    span : (float, float), optional
        Range for :func:`parameter_grid` when ``values`` is not given (default :func:`default_span`).
    points : int
        Number of values of that grid.
    refine, rtol, max_points
        See :func:`track`.
    progress : callable, optional
        ``progress(done, total, what)`` as the tracking (with its refinement) passes the given values:
        ``done`` of ``total = len(values)`` (:mod:`reactionboom.progress`); ``None`` is silent.

    Returns
    -------
    RootLocus
        With its :attr:`RootLocus.crossings` of the imaginary axis (:class:`Crossing`), each bisected on
        the eigenvalues to :data:`CROSSING_RTOL`.

    Examples
    --------
    >>> import reactionboom as rb
    >>> model = rb.BoomModel(rb.nominal(), n_modes=4)
    >>> rl = root_locus(model, "D_B", [0.0, 1.0, 3.7])
    >>> rl.labels[0], rl.loci.shape[1]
    ('wheel', 13)
    """
    check_model(model)
    check_parameter(parameter)
    gimbal, wheel = check_loops(gimbal, wheel)
    if values is None:
        values = parameter_grid(default_span(parameter, model, gimbal, wheel) if span is None else span, points)
    values = np.atleast_1d(np.asarray(values, dtype=float))
    if values.ndim != 1 or len(values) < 1:
        raise ParameterError("values must be a 1-D sequence of parameter values")
    diffs = np.diff(values)
    if not (np.all(diffs > 0) or np.all(diffs < 0)):
        raise ParameterError("values must be strictly monotonic")
    family = _Family(model, parameter, gimbal, wheel)
    for v in values:
        family.check(v)
    start, labels = _continued(*family.setup(values[0]))
    poles = family.secular()
    solve = (lambda p: structured_eigvals(family.matrix(p), refine=False)) if poles is None else poles
    solve = solve if progress is None else _reporting(solve, values, progress)
    v, loci = track(family.matrix, values, start, refine=refine, rtol=rtol, max_points=max_points, poles=solve)
    crossings = find_crossings(family, v, loci, labels)
    fallbacks = 0
    if poles is not None:
        poles.log(f"values of the root locus in {parameter}")
        fallbacks = poles.fallbacks
    notify(progress, len(values), len(values), "root locus")
    return RootLocus(parameter, PARAMETERS[parameter], v, loci, tuple(labels), _loop_zeros(family), crossings,
                     fallbacks)


def _reporting(solve, values: np.ndarray, progress: Progress):
    """``solve`` (``p -> poles``) that also reports how many of ``values`` the tracking has reached (the
    refinement evaluates midpoints in order between the values, so the count only rises; it stays below
    the total until :func:`root_locus` has the loci)."""
    sign = 1.0 if len(values) < 2 or values[-1] > values[0] else -1.0
    ordered = sign * values
    total = len(values)
    state = {"done": 0}
    progress(0, total, "root locus")

    def reporting(p):
        done = min(int(np.searchsorted(ordered, sign * p, side="right")), total - 1)
        if done > state["done"]:
            state["done"] = done
            progress(done, total, "root locus")
        return solve(p)

    return reporting


def _conserved_rows(model: BoomModel, matrices) -> np.ndarray | None:
    """The momentum rows (:func:`reactionboom.spectrum.momentum_rows`) conserved by every one of
    ``matrices`` (then by every affine combination of them: the whole gain family), or ``None``."""
    found = [dict(zip(names, rows, strict=True)) for rows, names in
             (momentum_rows(model.dynamics, A) for A in matrices)]
    common = [name for name in found[0] if all(name in f for f in found[1:])]
    return np.array([found[0][name] for name in common]) if common else None


def pole_grid(model: BoomModel, first: str, first_values, second: str, second_values, *,
              gimbal: GimbalLoop | None = None, wheel: WheelLoop | None = None, chunk: int = 256) -> np.ndarray:
    """Closed-loop poles over a grid of two gains, ``poles[i, j]`` at ``(first_values[i], second_values[j])``.

    The closed-loop matrix is affine in each gain and at most bilinear in two (``K_W D_W``), so it is
    assembled from four matrices.  When both gains act through one input (``K_B, D_B``: a rank-one
    update ``A_0 + b (x u + y v)^T`` of the loop with both at zero) the poles are the roots of the
    secular equation, tracked from grid point to grid point (:func:`reactionboom.secular.grid_poles`:
    an order of magnitude faster than dense eigenvalues and more accurate near the origin; a point it
    cannot certify falls back to dense eigenvalues, counted in the ``reactionboom.secular`` log at
    level INFO).  Otherwise the eigenvalues are computed in batches.  Unordered per point.
    """
    check_model(model)
    gimbal, wheel = check_loops(gimbal, wheel)
    for name in (first, second):
        if name not in GAINS:
            raise ParameterError(f"pole_grid runs over loop gains ({', '.join(GAINS)}), got {name!r}")
    if first == second:
        raise ParameterError(f"pole_grid needs two different gains, got {first!r} twice")
    x = np.asarray(first_values, dtype=float).ravel()
    y = np.asarray(second_values, dtype=float).ravel()

    def matrix(a, b):
        g, w = gimbal, wheel
        for name, value in ((first, a), (second, b)):
            if GAINS[name] == "gimbal":
                g = dataclasses.replace(g, **{name: value})
            else:
                w = dataclasses.replace(w, **{name: value})
        return closed_loop(model, g, w).A

    A00, A10, A01, A11 = matrix(0, 0), matrix(1, 0), matrix(0, 1), matrix(1, 1)
    dx, dy, dxy = A10 - A00, A01 - A00, A11 - A10 - A01 + A00
    n = A00.shape[0]
    scale = max(np.linalg.norm(A, 1) for A in (A00, A10, A01, A11))
    bilinear = np.linalg.norm(dxy, 1) > 8 * n * np.finfo(float).eps * scale  # round-off of the four matrices
    family = None
    if not bilinear and len(x) and len(y):
        conserved = _conserved_rows(model, (A00, A10, A01, A11))
        family = RankOneFamily.of(A00, dx, dy, conserved=conserved)
    if family is not None:
        return grid_poles(family, x, y).poles
    X, Y = np.meshgrid(x, y, indexing="ij")
    X, Y = X.ravel(), Y.ravel()
    out = np.empty((len(X), n), dtype=complex)
    for k in range(0, len(X), chunk):
        a, b = X[k : k + chunk, None, None], Y[k : k + chunk, None, None]
        out[k : k + chunk] = np.linalg.eigvals(A00 + a * dx + b * dy + (a * b) * dxy)
    return out.reshape(len(x), len(y), n)


# --- grid lines of the s-plane ---------------------------------------------------------------------
DEFAULT_DAMPING_LINES = (0.005, 0.02, 0.05, 0.1, 0.2, 0.4, 0.7)


def s_plane_grid(xlim, ylim, *, damping=DEFAULT_DAMPING_LINES, frequencies=None, n: int = 181) -> list[dict]:
    """Constant-damping rays and constant-natural-frequency arcs in the left half of a window.

    Parameters
    ----------
    xlim, ylim : (float, float)
        The window (1/s).
    damping : sequence of float
        Damping ratios of the rays ``s = w (-zeta +- j sqrt(1 - zeta^2))``.
    frequencies : sequence of float, optional
        Natural frequencies (rad/s) of the arcs; default: 1-2-5 steps inside the window.

    Returns
    -------
    list of dict
        ``{"kind": "damping" | "frequency", "value": float, "real": ndarray, "imag": ndarray}``.
    """
    (x0, x1), (y0, y1) = xlim, ylim
    radius = math.hypot(max(abs(x0), abs(x1)), max(abs(y0), abs(y1)))
    if not radius > 0:
        raise ParameterError("the window has no extent")
    lines = []
    for zeta in damping:
        if not 0 <= zeta <= 1:
            raise ParameterError(f"damping ratios must lie in [0, 1], got {zeta!r}")
        r = np.linspace(0.0, radius, n)
        for sign in (1.0, -1.0):
            lines.append({"kind": "damping", "value": float(zeta), "real": -zeta * r,
                          "imag": sign * math.sqrt(1 - zeta**2) * r})
    if frequencies is None:
        top = 10 ** math.floor(math.log10(radius))
        frequencies = [m * top * 10**e for e in (-2, -1, 0) for m in (1, 2, 5) if m * top * 10**e <= radius]
    for w in frequencies:
        phi = np.linspace(0.5 * math.pi, 1.5 * math.pi, n)
        lines.append({"kind": "frequency", "value": float(w), "real": w * np.cos(phi), "imag": w * np.sin(phi)})
    return lines


# --- the delay study -------------------------------------------------------------------------------
@dataclass(frozen=True)
class StabilityLimit:
    """A stability limit of the gimbal rate loop.

    Attributes
    ----------
    parameter : str
        ``"D_B"`` (for a given delay) or ``"delay"`` (for a given ``D_B``).
    value : float
        The limit: every watched pole is stable below it (``math.inf`` if none was found up to the search
        bound, 0 if unstable at once).
    bracket : (float, float)
        Stable at the first value, unstable at the second (to the bisection tolerance).
    mode : str or None
        Label of the locus that crosses the imaginary axis first.
    frequency : float
        Its frequency at the crossing ``|Im s|`` (rad/s); NaN when none.
    fixed : float
        The other quantity (the delay in s, or ``D_B`` in N m s).
    truncation_limited : bool
        Whether the limiting mode is one of the model's two highest flexible modes: then the limit belongs
        to the truncated modal basis, not to the boom (the Ritz estimates of the top modes are the worst,
        and a cantilever basis puts a spurious stiff mode there with an inflated gimbal-rate residue).
    note : str
        The verdict in words (what sets the limit, and what to do when it is the truncation).
    """

    parameter: str
    value: float
    bracket: tuple[float, float]
    mode: str | None
    frequency: float
    fixed: float
    truncation_limited: bool = False
    note: str = ""

    def __repr__(self) -> str:
        return f"<StabilityLimit {self._limit_text()} ({self.mode or 'no crossing'})>"

    def _limit_text(self) -> str:
        if not math.isfinite(self.value):
            return "none up to the search bound"
        if self.parameter == "D_B":
            return f"D_B < {self.value:.6g} N m s"
        return f"delay < {self.value:.6g} s"

    def report(self) -> str:
        """The line ``reactionboom margins --loop gimbal`` prints for the delay study (the limit, what sets
        it, and a flag when it belongs to the truncated modal basis)."""
        flag = "  [truncation-limited]" if self.truncation_limited else ""
        held = (f"rate gain alone, K_B held, delay {self.fixed:g} s" if self.parameter == "D_B" else
                f"delay alone, D_B {self.fixed:g} N m s")
        return f"delay study ({held}): {self._limit_text()}; {self.note}{flag}"


def _watched_max(poles: np.ndarray, labels) -> tuple[float, int]:
    """Largest relative real part over the non-rigid poles, and the index of that pole."""
    rel = poles.real / np.maximum(np.abs(poles), 1e-300)
    rel = np.where([not label.rigid for label in labels], rel, -np.inf)
    k = int(np.argmax(rel))
    return float(rel[k]), k


def _verdict(model: BoomModel, mode: str | None, frequency: float) -> tuple[bool, str]:
    """``(truncation_limited, note)`` of a limit set by the locus labelled ``mode``."""
    if mode is None:
        return False, "no limit up to the search bound"
    n = model.n_modes
    top = (f"flexible {n - 1}", f"flexible {n}") if n > 1 else ("flexible 1",)
    where = f"{mode} at {frequency / HZ:.4g} Hz"
    if mode == f"flexible {n}" and beam.modal_basis(model.basis).residual:
        return True, (f"set by the residual shape's own resonance ({where}; not a boom mode, the flexibility of "
                      f"the modes above n_modes = {n} in one shape): roll off, or add modes")
    if mode in top:
        return True, (f"set by the highest modelled modes ({where}): not converged in n_modes = {n}; add modes or "
                      "use basis pin-free-tip, or roll off")
    return False, f"set by {where}, below the two highest modelled modes"


def _result(family: _Family, value: float, bracket, label: PoleLabel | None, frequency: float,
            fixed: float) -> StabilityLimit:
    mode = None if label is None else str(label)
    truncated, note = _verdict(family.model, mode, frequency)
    return StabilityLimit(family.name, value, bracket, mode, frequency, fixed, truncated, note)


def _limit(family: _Family, grid: np.ndarray, *, rtol: float, fixed: float) -> StabilityLimit:
    start, labels = _continued(*family.setup(grid[0]))
    values, loci = track(family.matrix, grid, start)
    unstable = [_watched_max(p, labels)[0] > STABILITY_TOLERANCE for p in loci]
    if unstable[0]:
        k = _watched_max(loci[0], labels)[1]
        return _result(family, 0.0, (0.0, float(values[0])), labels[k], float(abs(loci[0][k].imag)), fixed)
    if not any(unstable):
        return _result(family, math.inf, (float(values[-1]), math.inf), None, math.nan, fixed)
    i = unstable.index(True)
    lo, hi, poles_lo, poles_hi = values[i - 1], values[i], loci[i - 1], loci[i]
    while hi - lo > rtol * hi:
        mid = _midpoint(lo, hi)
        _, segment = track(family.matrix, [lo, mid], poles_lo)
        if _watched_max(segment[-1], labels)[0] > STABILITY_TOLERANCE:
            hi, poles_hi = mid, segment[-1]
        else:
            lo, poles_lo = mid, segment[-1]
    k = _watched_max(poles_hi, labels)[1]
    return _result(family, float(lo), (float(lo), float(hi)), labels[k], float(abs(poles_hi[k].imag)), fixed)


def _study_loops(delay, D_B, K_B, pade_order, roll_off, wheel):
    if roll_off is not None and not isinstance(roll_off, RollOff):
        raise ParameterError(f"roll_off must be a RollOff or None, got {type(roll_off).__name__}")
    gimbal = GimbalLoop(K_B=K_B, D_B=D_B, delay=delay, pade_order=pade_order, roll_off=roll_off)
    return check_loops(gimbal, wheel)


def max_rate_gain(model: BoomModel, delay: float, *, roll_off: RollOff | None = None, K_B: float = 0.0,
                  pade_order: int = DEFAULT_PADE_ORDER, wheel: WheelLoop | None = None, upper: float = 1e4,
                  rtol: float = 1e-6) -> StabilityLimit:
    """Largest gimbal-rate gain ``D_B`` keeping every flexible mode stable, for a rate pick-off delay.

    The watched poles (all but rigid, wheel and libration: :func:`is_rigid`) are followed from
    ``D_B = 0`` over a logarithmic grid up to ``upper``; the first grid interval where one crosses
    into the right half-plane is bisected (geometrically) until its width is below ``rtol`` times
    its end.  Without delay and filter the collocated loop never crosses (``value`` is infinite).

    Unfiltered, every mode tolerates about the same rate gain (the collocated residues grow like the
    frequencies), so the *least* converged mode tends to set the limit: for the default model (16
    cantilever-with-tip modes) its top mode sits at 6.0 Hz instead of 3.45 Hz with a fifty times too large
    gimbal-rate residue, and gives 0.0028 N m s at 0.1 s against 0.068 N m s for 30 pin-free-tip modes.
    :attr:`StabilityLimit.truncation_limited` flags a limit set by one of the two highest modelled modes.

    Parameters
    ----------
    model : BoomModel
    delay : float
        Rate pick-off delay (s), Pade of order ``pade_order``.
    roll_off : RollOff, optional
        Roll-off of the rate path.
    K_B : float
        Attitude gain held during the study (N m/rad; default 0: the rate loop alone).
    wheel : WheelLoop, optional
        The wheel loop (default open).
    upper : float
        Largest ``D_B`` searched (N m s).
    rtol : float
        Relative width of the final bracket.
    """
    check_model(model)
    delay = check_finite("delay", delay, nonnegative=True)
    upper = check_finite("upper", upper, positive=True)
    gimbal, wheel = _study_loops(delay, 0.0, K_B, pade_order, roll_off, wheel)
    family = _Family(model, "D_B", gimbal, wheel)
    grid = np.concatenate([[0.0], np.geomspace(upper * 1e-8, upper, 49)])
    return _limit(family, grid, rtol=rtol, fixed=delay)


def max_delay(model: BoomModel, D_B: float, *, roll_off: RollOff | None = None, K_B: float = 0.0,
              pade_order: int = DEFAULT_PADE_ORDER, wheel: WheelLoop | None = None, upper: float = 10.0,
              rtol: float = 1e-6) -> StabilityLimit:
    """Largest rate pick-off delay (s) keeping every flexible mode stable with rate gain ``D_B``.

    As :func:`max_rate_gain`, over a logarithmic grid of delays from ``upper * 1e-5`` to ``upper``
    (s); at the first delay the loop is assumed to be what the collocated loop is without delay.
    """
    check_model(model)
    D_B = check_finite("D_B", D_B)
    upper = check_finite("upper", upper, positive=True)
    gimbal, wheel = _study_loops(upper, D_B, K_B, pade_order, roll_off, wheel)
    family = _Family(model, "delay", gimbal, wheel)
    grid = np.geomspace(upper * 1e-5, upper, 51)
    return _limit(family, grid, rtol=rtol, fixed=D_B)
