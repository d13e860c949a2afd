"""Poles with mode labels: the label type, damping, stability, labelling, grouping and tracking.

The one home of what every analysis does with poles (pure numpy/scipy; the model-dependent callers are
:func:`reactionboom.locus.closed_loop_poles`, :func:`reactionboom.tuning.pole_groups` and
:mod:`reactionboom.testing`):

* :class:`PoleLabel` -- a typed label ``(kind, index)`` whose ``str()`` is the label text printed and
  written to JSON (``"wheel"``, ``"rigid"``, ``"libration 2"``, ``"flexible 3"``, ``"delay"``,
  ``"filter"``; ``"pole k"`` and ``"controller k"`` for poles read from a bare system);
* :class:`Pole` -- a pole (1/s) with its label; :func:`damping_ratio` the one damping-ratio definition
  ``-Re(s) / |s|`` (NaN at the origin, where it is undefined);
* :data:`STABILITY_TOLERANCE` and :func:`is_unstable` -- a pole is unstable when
  ``Re s > STABILITY_TOLERANCE |s|`` (round-off is ~1e-14 relative; the zeros of cyclic states and
  conserved momenta are exact, :mod:`reactionboom.spectrum`);
* :func:`track` -- eigenvalues of ``A(p)`` followed by continuity along a parameter (every pole, or with
  ``subset=True`` a few of them), each solve by :func:`reactionboom.spectrum.structured_eigvals`;
* :func:`label_by_continuation` -- the closed-loop poles, each labelled with the open-loop pole it
  continues from as every gain is scaled from 0 to 1 (the one labelling rule of closed-loop poles);
  :func:`label_by_nearest` and :func:`label_by_frequency` for poles of a bare state matrix;
* :func:`pole_group` -- the group of a closed-loop pole (:data:`GROUPS`, the grouping rule of the tuners,
  see :mod:`reactionboom.tuning`), and :class:`LabelledPole`, a pole with its group;
* :func:`poles_table` -- the ``damp``-like text table the command line prints.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from .errors import ParameterError
from .spectrum import structured_eigvals
from .units import HZ

#: Relative real part above which a pole is unstable (round-off is ~1e-14 relative).
STABILITY_TOLERANCE = 1e-10

# --- labels ---------------------------------------------------------------------------------------------
#: Kinds of label: the plant's modes, then the controller's states.
WHEEL, RIGID, LIBRATION, FLEXIBLE, DELAY, FILTER = "wheel", "rigid", "libration", "flexible", "delay", "filter"
#: Kinds of the poles of a bare system: by ascending natural frequency, and controller states left over.
POLE, CONTROLLER = "pole", "controller"
#: Kinds of the modes that are rigid without the orbit.
RIGID_KINDS = (RIGID, WHEEL, LIBRATION)
#: The kinds the package's labellings produce (the first word of every label).
LABEL_KINDS = (RIGID, WHEEL, LIBRATION, FLEXIBLE, FILTER, DELAY)
#: Groups of closed-loop poles (:func:`pole_group`).
GROUPS = ("attitude", "wheel-loop", "flexible", "delay")


@dataclass(frozen=True)
class PoleLabel:
    """The mode (or controller state) a pole belongs to.

    Attributes
    ----------
    kind : str
        ``"wheel"``, ``"rigid"``, ``"libration"``, ``"flexible"``, ``"delay"``, ``"filter"`` (or ``"pole"``,
        ``"controller"``, or any text given by a user).
    index : int or None
        The mode number (from 1) for ``libration``, ``flexible``, ``pole`` and ``controller``.

    ``str(label)`` is the label text: the kind, then the index after one space (``"flexible 3"``);
    :meth:`parse` reads it back (``PoleLabel.parse(str(label)) == label``).
    """

    kind: str
    index: int | None = None

    def __str__(self) -> str:
        return self.kind if self.index is None else f"{self.kind} {self.index}"

    def __format__(self, spec: str) -> str:
        return format(str(self), spec)

    @classmethod
    def parse(cls, text: str) -> PoleLabel:
        """The label of a text: ``"flexible 3"`` -> ``PoleLabel("flexible", 3)``; a text whose last word is
        not a plain decimal number (no sign, no leading zero) is all kind."""
        if isinstance(text, PoleLabel):
            return text
        if not isinstance(text, str):
            raise ParameterError(f"a pole label must be a string or a PoleLabel, got {text!r}")
        kind, sep, number = text.rpartition(" ")
        if sep and kind and number.isdigit() and number.isascii() and str(int(number)) == number:
            return cls(kind, int(number))
        return cls(text)

    @property
    def rigid(self) -> bool:
        """Whether the mode is rigid without the orbit (rigid, wheel, libration)."""
        return self.kind in RIGID_KINDS


# --- one pole -------------------------------------------------------------------------------------------
def damping_ratio(s: complex) -> float:
    """``-Re(s) / |s|``; NaN for a pole at the origin (undefined)."""
    w = abs(s)
    return -s.real / w if w > 0 else math.nan


def is_unstable(s: complex, tol: float = STABILITY_TOLERANCE) -> bool:
    """Whether ``Re s > tol |s|`` (module docstring)."""
    return s.real > tol * max(abs(s), 1e-300)


@dataclass(frozen=True, init=False)
class Pole:
    """One pole with the mode it belongs to.

    ``Pole(value, label)``; ``label`` a :class:`PoleLabel` or its text (read with :meth:`PoleLabel.parse`).

    Attributes
    ----------
    value : complex
        The pole (1/s).
    mode : PoleLabel
        The typed label; :attr:`label` is its text (``"rigid"``, ``"wheel"``, ``"libration k"``,
        ``"flexible k"``, ``"delay"``, ``"filter"``).
    """

    value: complex
    mode: PoleLabel

    def __init__(self, value: complex, label: PoleLabel | str | None = None, *, mode: PoleLabel | None = None):
        if (label is None) == (mode is None):
            raise ParameterError("give a Pole its label (or mode), once")
        object.__setattr__(self, "value", value)
        object.__setattr__(self, "mode", PoleLabel.parse(label if mode is None else mode))

    def __repr__(self) -> str:
        return f"Pole(value={self.value!r}, label={self.label!r})"

    @property
    def label(self) -> str:
        """The label text (``str(self.mode)``)."""
        return str(self.mode)

    @property
    def natural_frequency(self) -> float:
        """``|s|`` (rad/s)."""
        return abs(self.value)

    @property
    def damping_ratio(self) -> float:
        """:func:`damping_ratio` of the pole; NaN at the origin."""
        return damping_ratio(self.value)


@dataclass(frozen=True)
class LabelledPole:
    """A pole with its label and (when known) its group (:data:`GROUPS`)."""

    pole: Pole
    group: str | None = None

    @property
    def label(self) -> str:
        return self.pole.label

    @property
    def mode(self) -> PoleLabel:
        return self.pole.mode

    @property
    def value(self) -> complex:
        return self.pole.value

    @property
    def damping(self) -> float:
        """Damping ratio; 0 for a pole at the origin (neutral: what a lower bound on damping sees)."""
        z = self.pole.damping_ratio
        return 0.0 if math.isnan(z) else z


def by_frequency(values, labels) -> list[Pole]:
    """``Pole(values[k], labels[k])`` ordered by ascending natural frequency (stable for ties)."""
    values = np.asarray(values)
    order = np.argsort(np.abs(values), kind="stable")
    return [Pole(complex(values[k]), labels[k]) for k in order]


# --- labelling ------------------------------------------------------------------------------------------
#: Continuation grid of :func:`label_by_continuation`: the gain scale from 0 to 1.
CONTINUATION_SCALE = np.concatenate([[0.0], np.geomspace(1e-6, 1.0, 31)])


def label_by_continuation(A0: np.ndarray, dA: np.ndarray, start: Sequence[Pole], *, conserved=None,
                          conserved_names=None) -> tuple[np.ndarray, list[PoleLabel]]:
    """Eigenvalues of ``A0 + dA``, each labelled with the eigenvalue of ``A0`` it continues from.

    ``A0`` is the closed loop with every gain zero (its eigenvalues the labelled open-loop poles
    ``start``), ``dA`` what the gains add; the poles are followed (:func:`track`) along ``A0 + a dA``
    for ``a`` from 0 to 1 on :data:`CONTINUATION_SCALE`.  Returns ``(values, labels)`` in the order of
    ``start``.  Poles that start together at one point share a label set there, and which of them gets
    which label is arbitrary.

    Every eigenvalue problem removes the zero columns and the rows ``conserved`` (conserved along the
    whole path, e.g. :func:`reactionboom.spectrum.momentum_rows` of ``A0 + dA``) exactly, and the values
    returned are those of :func:`reactionboom.spectrum.structured_eigvals` of ``A0 + dA`` (the poles
    next to the origin refined), matched to the end of the loci.
    """
    solve = functools.partial(structured_eigvals, conserved=conserved, conserved_names=conserved_names, refine=False)
    _, loci = track(lambda a: A0 + a * dA, CONTINUATION_SCALE, [p.value for p in start], eigvals=solve)
    final = structured_eigvals(A0 + dA, conserved=conserved, conserved_names=conserved_names)
    return _assign(loci[-1], final), [p.mode for p in start]


def label_by_frequency(values, kind: str = POLE) -> list[Pole]:
    """Eigenvalues labelled ``kind k`` by ascending natural frequency, a conjugate pair sharing ``k``."""
    values = sorted((complex(v) for v in values), key=lambda s: (abs(s), s.imag))
    out, k, prev = [], 0, None
    for s in values:
        if prev is None or not (abs(s - prev.conjugate()) <= 1e-12 * max(abs(s), 1e-300) and s.imag != 0):
            k += 1
            prev = s
        else:
            prev = None
        out.append(Pole(s, PoleLabel(kind, k)))
    return out


def label_by_nearest(values, reference: Sequence[Pole]) -> list[Pole]:
    """Eigenvalues labelled by the reference pole each is nearest to, relative to their size (one-to-one,
    minimum total distance: :func:`scipy.optimize.linear_sum_assignment`), in the order of ``values``;
    the values left over (more values than references) follow as ``controller k``
    (:func:`label_by_frequency`)."""
    values = np.asarray(list(values), dtype=complex)
    ref_v = np.array([p.value for p in reference])
    scale = np.maximum(np.abs(ref_v)[:, None], np.abs(values)[None, :])
    cost = np.abs(ref_v[:, None] - values[None, :]) / np.maximum(scale, 1e-300)
    rows, cols = linear_sum_assignment(cost)
    labels = {int(c): reference[int(r)].mode for r, c in zip(rows, cols, strict=True)}
    rest = [values[k] for k in range(len(values)) if k not in labels]
    out = [Pole(complex(values[k]), labels[k]) for k in sorted(labels)]
    return out + label_by_frequency(rest, CONTROLLER)


# --- grouping -------------------------------------------------------------------------------------------
def pole_group(mode: PoleLabel, *, theta: complex, phi: complex, filter_loop: str | None = None) -> str:
    """The group of a closed-loop pole (:data:`GROUPS`; see :mod:`reactionboom.tuning`, 'Pole groups').

    ``flexible`` and ``delay`` by label; a ``filter`` pole by the loop whose filter it continues from
    (``filter_loop``: the gimbal's rate filter is ``attitude``, the wheel's angle filter ``wheel-loop``);
    the wheel is ``wheel-loop``; every other pole by its mode shape: ``wheel-loop`` if it turns the boom's
    root away from the local vertical (``phi``, the component of the right eigenvector) more than it turns
    the vehicle (``theta``), otherwise ``attitude``.
    """
    if mode.kind == FLEXIBLE:
        return "flexible"
    if mode.kind == DELAY:
        return "delay"
    if mode.kind == FILTER:
        return "attitude" if filter_loop == "gimbal" else "wheel-loop"
    if mode.kind == WHEEL:
        return "wheel-loop"
    return "wheel-loop" if abs(phi) > abs(theta) else "attitude"


# --- tracking -------------------------------------------------------------------------------------------
#: Two assignments whose total distances differ by less than this (relative) are a tie.
_TIE_RTOL = 1e-9


def _assign(reference: np.ndarray, candidates: np.ndarray, previous: np.ndarray | None = None) -> np.ndarray:
    """``candidates`` reordered to follow ``reference`` (minimum total distance).

    Where a conjugate pair meets the real axis the distance cannot choose: a pair ``z, conj(z)`` is
    exactly as far from two real poles one way round as the other (and two real poles from a pair), so
    which locus goes which way would be decided by rounding, differently on another machine.  Such ties
    (swapping the two changes the total distance by less than :data:`_TIE_RTOL`) are broken by one rule:
    of the two loci, the one that came from further up or, level, further right takes the larger of two
    real candidates, or the upper of a pair (``previous``: the loci's last values when ``reference`` is a
    prediction from them; where they came from is then ``2 previous - reference``)."""
    cost = np.abs(reference[:, None] - candidates[None, :])
    rows, cols = linear_sum_assignment(cost)
    out = np.empty_like(candidates)
    out[rows] = candidates[cols]
    if len(reference) > 1:
        _break_conjugate_ties(reference, out, reference if previous is None else previous)
    return out


def _break_conjugate_ties(reference: np.ndarray, out: np.ndarray, previous: np.ndarray) -> None:
    """The tie rule of :func:`_assign`, in place on ``out`` (the candidates in reference order)."""
    def order(i, j, i_first: bool) -> None:  # i_first: locus i should take the larger / upper candidate
        before = abs(reference[i] - out[i]) + abs(reference[j] - out[j])
        after = abs(reference[i] - out[j]) + abs(reference[j] - out[i])
        if abs(after - before) > _TIE_RTOL * max(abs(reference[i]) + abs(reference[j]), 1e-300):
            return
        i_has = out[i].real > out[j].real if out[i].imag == 0 else out[i].imag > 0
        if i_has != i_first:
            out[i], out[j] = out[j], out[i]

    def ahead(i, j) -> bool:  # whether locus i came from further up, or level and further right, than j
        a, b = origin[i], origin[j]
        if abs(a.imag - b.imag) > _TIE_RTOL * (abs(a) + abs(b)):
            return a.imag > b.imag
        return a.real > b.real

    # where each locus came from: its last value extrapolated back from the prediction (a double root at
    # the last value, as at a break point on the grid, keeps the pair it was)
    origin = reference if previous is reference else 2.0 * previous - reference

    real = out.imag == 0
    split = np.flatnonzero(real & (reference.imag > 0))  # a reference pair given two real candidates
    others = np.flatnonzero(real & (reference.imag < 0))
    for i in split:
        if len(others):
            j = others[np.argmin(np.abs(reference[others] - reference[i].conjugate()))]
            order(i, j, ahead(i, j))
    for i in np.flatnonzero((out.imag > 0) & (reference.imag == 0)):  # two real references given a conjugate pair
        j = np.flatnonzero(out == out[i].conjugate())
        if len(j) == 1 and reference[j[0]].imag == 0:
            order(i, j[0], ahead(i, j[0]))


def _midpoint(a: float, b: float) -> float:
    return math.sqrt(a * b) if a > 0 and b > 0 else 0.5 * (a + b)


def _smooth(prev: np.ndarray, new: np.ndarray, pred: np.ndarray | None, rtol: float, floor: float) -> bool:
    """Whether a step of every pole is resolved: every pole moved less than ``rtol`` of its size, or (with
    a history) landed within ``rtol / 10`` of its size from the linear prediction -- fast, straight motion
    needs no refinement -- and, either way, within a third of the distance to its nearest neighbour
    from where it was expected.  A pole leaving the origin has no size to compare with and poles in a
    cluster narrower than ``floor`` (they start together) cannot be resolved: both are exempt from
    the size test and the cluster from the neighbour test."""
    move = np.abs(new - prev)
    size = np.maximum(np.maximum(np.abs(prev), np.abs(new)), floor)
    ok = (move <= rtol * size) | (np.abs(prev) < floor)
    err = move
    if pred is not None:
        err = np.abs(new - pred)
        ok |= err <= 0.1 * rtol * size
    d = np.abs(prev[:, None] - prev[None, :])
    np.fill_diagonal(d, np.inf)
    gap = d.min(axis=1) if len(prev) > 1 else np.full(len(prev), np.inf)
    ok &= (err <= gap / 3.0) | (gap < floor)
    return bool(np.all(ok))


def _subset_step(prev, pred, ev, rtol, floor):
    """One step of a subset: the followed poles matched to eigenvalues ``ev`` (rectangular assignment from
    the prediction), and whether the step is resolved (as :func:`_smooth`, the neighbour test against
    the eigenvalues not matched)."""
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
    return new, bool(np.all(ok))


#: The eigenvalue solver of :func:`track` by default: zero columns exact, no refinement (a step only
#: needs continuity; the values reported are refined where they are reported).
_TRACKING_EIGVALS = functools.partial(structured_eigvals, refine=False)


def track(matrix: Callable[[float], np.ndarray], values, start, *, subset: bool = False, refine: bool = True,
          rtol: float = 0.05, max_points: int = 2000, max_depth: int = 14,
          eigvals: Callable[[np.ndarray], np.ndarray] | None = None,
          poles: Callable[[float], np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues of ``matrix(p)`` along ``values``, each column one locus continued from ``start``.

    Between successive values the eigenvalues are matched to the loci by minimum total distance
    (:func:`scipy.optimize.linear_sum_assignment`) from a linear prediction, and a step is refined
    (geometric midpoints when both ends are positive) until every followed pole moves less than
    ``rtol`` of its size -- or lands within ``rtol / 10`` of its size from the prediction -- and is three
    times closer to where it was expected than to its nearest neighbour.

    Parameters
    ----------
    matrix : callable
        ``p -> A(p)`` (square array).
    values : array_like
        Parameter values, monotonic.
    start : array_like of complex
        The poles the loci start from (at, or next to, ``values[0]``), in the order wanted: every
        eigenvalue, or with ``subset`` a few of them.
    subset : bool
        Follow only the poles ``start`` (matched to the eigenvalues one-to-one; the neighbour test is
        against the eigenvalues not followed; no cap on the number of values).  The few lightly damped
        flexible poles the tuners' gain margins follow cost a few eigenvalue problems this way, where
        following every pole (the slow ones fly as the gains grow) costs hundreds.  Without ``subset``
        ``start`` must hold every eigenvalue and is first matched to those at ``values[0]``.
    refine : bool
        Refine steps at all.
    rtol : float
        Largest step of a pole relative to its size.
    max_points, max_depth : int
        Caps on the number of values (not with ``subset``) and on the halvings of one interval.
    eigvals : callable or None
        ``A -> eigenvalues``; default :func:`reactionboom.spectrum.structured_eigvals` without
        refinement (zero columns removed exactly: a cyclic state's pole is exactly 0).
    poles : callable or None
        ``p -> eigenvalues of matrix(p)`` computed otherwise (e.g. by the secular equation of a rank-one
        family, :class:`reactionboom.secular.LocusPoles`); replaces ``eigvals(matrix(p))``.

    Returns
    -------
    values : ndarray (K,)
    loci : ndarray (K, n) complex
        ``loci[k, j]``: pole ``j`` at ``values[k]``.

    Examples
    --------
    >>> import numpy as np
    >>> A = lambda k: np.array([[0.0, 1.0], [-1.0, -k]])          # s^2 + k s + 1
    >>> v, loci = track(A, [0.0, 1.0, 3.0], [1j, -1j])
    >>> bool(np.allclose(loci[-1], [(-3 + 5**0.5) / 2, (-3 - 5**0.5) / 2]))
    True
    """
    values = [float(v) for v in values]
    start = np.asarray(start, dtype=complex)
    eigvals = _TRACKING_EIGVALS if eigvals is None else eigvals
    solve = (lambda p: eigvals(matrix(p))) if poles is None else poles
    floor = None
    if subset:
        out_v, out_l = [values[0]], [start]
    else:
        first = solve(values[0])
        if len(first) != len(start):
            raise ParameterError(f"start has {len(start)} poles, the system {len(first)}")
        floor = 1e-9 * max(float(np.max(np.abs(first))), 1e-300)
        out_v, out_l = [values[0]], [_assign(start, first)]
    pending = [(v, 0) for v in reversed(values[1:])]
    while pending:
        v, depth = pending[-1]
        new = solve(v)
        if floor is None:  # poles within round-off of the origin cannot be resolved (and need not be)
            floor = 1e-9 * max(float(np.max(np.abs(new))), 1e-300)
        prev = out_l[-1]
        pred = None
        if len(out_l) > 1 and out_v[-1] != out_v[-2]:
            pred = prev + (prev - out_l[-2]) * ((v - out_v[-1]) / (out_v[-1] - out_v[-2]))
        if subset:
            matched, smooth = _subset_step(prev, prev if pred is None else pred, new, rtol, floor)
            room = True
        else:
            matched = _assign(prev if pred is None else pred, new, prev)
            smooth = None
            room = len(out_v) + len(pending) < max_points
        if refine and depth < max_depth and room and not (
                smooth if smooth is not None else _smooth(prev, matched, pred, rtol, floor)):
            pending[-1] = (v, depth + 1)
            pending.append((_midpoint(out_v[-1], v), depth + 1))
            continue
        pending.pop()
        out_v.append(v)
        out_l.append(matched)
    return np.array(out_v), np.array(out_l)


def track_subset(matrix, values, start, *, rtol: float = 0.05, max_depth: int = 20, poles=None):
    """:func:`track` with ``subset=True`` (and up to ``max_depth`` halvings of an interval)."""
    return track(matrix, values, start, subset=True, rtol=rtol, max_depth=max_depth, poles=poles)


# --- text -----------------------------------------------------------------------------------------------


def poles_table(poles) -> str:
    """The ``damp``-like table of labelled poles: mode, real and imaginary parts (1/s), natural frequency
    (Hz) and damping ratio (``-`` at the origin), one line each, under a header."""
    lines = [f"{'mode':<14}{'real (1/s)':>14}{'imag (1/s)':>14}{'f_n (Hz)':>13}{'zeta':>11}"]
    for p in poles:
        zeta = p.damping_ratio
        z = "-" if not np.isfinite(zeta) else f"{zeta:.4g}"
        lines.append(f"{p.label:<14}{p.value.real:>14.6g}{p.value.imag:>14.6g}{p.natural_frequency * (1 / HZ):>13.6g}"
                     f"{z:>11}")
    return "\n".join(lines)


def poles_html(poles, *, caption: str | None = None) -> str:
    """The table of :func:`poles_table` as HTML (for Jupyter): mode, real and imaginary parts (1/s),
    natural frequency (Hz), damping ratio."""
    from .display import html_table

    rows = [(p.label, p.value.real, p.value.imag, p.natural_frequency * (1 / HZ), p.damping_ratio) for p in poles]
    return html_table(["mode", "real (1/s)", "imag (1/s)", "f_n (Hz)", "zeta"], rows, caption=caption)


class PoleTable(list):
    """A list of :class:`Pole` that Jupyter shows as a table (:func:`poles_html`); otherwise a plain list
    (what :meth:`reactionboom.BoomModel.poles` and :func:`reactionboom.locus.closed_loop_poles` return)."""

    __slots__ = ()

    def _repr_html_(self) -> str:
        return poles_html(self, caption=f"{len(self)} poles")

    def table(self) -> str:
        """The text table (:func:`poles_table`)."""
        return poles_table(self)


__all__ = [
    "GROUPS", "STABILITY_TOLERANCE", "LabelledPole", "Pole", "PoleLabel", "PoleTable", "by_frequency",
    "damping_ratio", "is_unstable", "label_by_continuation", "label_by_frequency", "label_by_nearest", "pole_group",
    "poles_html", "poles_table", "track", "track_subset",
]
