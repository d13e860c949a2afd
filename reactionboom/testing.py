"""Pole-location checks a design's CI can run: assertions for pytest and a TOML spec file.

Assertions (for a ``tests/test_my_design.py``)::

    assert_poles_within(sys, *, min_damping=None, max_real_part=None, max_frequency=None, ignore=(), only=None)
    assert_poles_near(sys, expected, *, rtol, atol=0.0)

Both raise :class:`PoleCheckError` (an ``AssertionError``, so pytest shows it as a failed test) whose
message lists every offending pole: its mode label, value (real, imaginary, 1/s), natural frequency
(Hz), damping ratio and the bound it breaks.

What ``sys`` may be
-------------------
* a :class:`reactionboom.tuning.TuningResult` (its labelled poles *and* their groups),
* anything with a ``poles()`` method returning :class:`~reactionboom.poles.Pole` objects
  (a :class:`~reactionboom.statespace.BoomModel`: the open-loop poles), or a list of ``Pole``,
* a ``control.StateSpace`` (or any object with an ``A`` matrix): its eigenvalues, labelled
  ``"pole k"`` by ascending natural frequency (a conjugate pair shares ``k``) -- or, with
  ``model=``, by matching to the model's open-loop modes (minimum total distance: reliable for
  the flexible modes, which the loops barely move; the states left over are ``"controller k"``).
  For labels by continuity from the open loop, pass the :func:`reactionboom.locus.closed_loop_poles`
  list or a tuning result instead.
* a list of complex numbers (labelled ``"pole k"``).

Selecting poles
---------------
``only`` and ``ignore`` take names; a name selects a pole when it equals the pole's label, is the
label's first word (``"flexible"`` selects ``"flexible 3"``), is the pole's group (``"attitude"``,
``"wheel-loop"``, ``"flexible"``, ``"delay"``: see :mod:`reactionboom.tuning`; known only for tuning
results and spec checks), ``"slow"`` (every pole not flexible nor delay) or ``"all"``.  With the
wheel loop open, ``ignore=("wheel",)`` leaves out the free wheel's pole at the origin.

Bounds: ``min_damping`` (damping ratio; a pole at the origin has none and counts as 0),
``max_real_part`` (1/s), ``max_frequency`` (natural frequency ``|s|``, rad/s).

Spec files (``reactionboom poles --closed-loop --check SPEC.toml``)
-------------------------------------------------------------------
One TOML table per selection, with any of the bound keys (numbers in SI, or quantity strings:
``"-1e-6 rad/s"`` for a real part, ``"0.5 Hz"`` for a frequency) and ``ignore``::

    [flexible]
    min_damping = 0.0025
    [attitude]
    min_damping = 0.7
    [wheel-loop]
    min_damping = 0.5
    [all]
    max_real_part = "-1e-7 rad/s"
    ["flexible 1"]
    max_frequency = "0.02 Hz"

and optionally the design's ``[gimbal_loop]`` / ``[wheel_loop]`` tables (as in a configuration file;
they override the ``--config`` file's).  The file is read by :mod:`reactionboom.config.spec`
(:func:`load_spec`, :func:`spec_from_dict`, :class:`Spec`, :class:`SpecBound` are re-exported here).
A ``[robust]`` table (``samples``, ``seed``, ``min_pass``, ``method``) adds a robust study: every
requirement of the tuners must hold for at least ``min_pass`` of ``samples`` satellites drawn from the
spec's own ``[uncertainty]`` table, else the design file's (:func:`assert_robust` is the pytest form;
docs/robust.md).  Unknown tables or keys, wrong units and bad values are
refused with the file, the key, the value and what is accepted (exit status 2).  The report prints
one line per bound, ``OK`` or ``FAIL`` with the numbers; a bound whose selection matches no pole is a
``FAIL`` (a spec for modes the design does not have is wrong).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from .config.spec import (
    BOUNDS,
    GROUP_NAMES,
    LABEL_WORDS,
    SPECIAL_SELECTIONS,
    Spec,
    SpecBound,
    load_spec,
    spec_from_dict,
)
from .errors import ParameterError, check_finite
from .poles import (
    DELAY,
    FLEXIBLE,
    POLE,
    LabelledPole,
    Pole,
    label_by_frequency,
    label_by_nearest,
)
from .spectrum import momentum_rows, structured_eigvals
from .units import HZ


class PoleCheckError(AssertionError):
    """A pole breaks a bound (or an expected pole is missing); the message lists each offender."""


# --- poles of whatever was given ------------------------------------------------------------------
def _by_frequency(values, prefix: str = POLE) -> list[LabelledPole]:
    """Eigenvalues labelled ``prefix k`` by ascending natural frequency, a conjugate pair sharing k."""
    return [LabelledPole(p) for p in label_by_frequency(values, prefix)]


def _matched(values, model) -> list[LabelledPole]:
    """Eigenvalues labelled by the open-loop pole of ``model`` each is nearest to (assignment)."""
    return [LabelledPole(p) for p in label_by_nearest(values, model.poles())]


def labelled_poles(sys, *, model=None) -> list[LabelledPole]:
    """The poles of ``sys`` with labels (and groups), whatever ``sys`` is (module docstring)."""
    if hasattr(sys, "closed_loop_poles") and hasattr(sys, "groups"):
        return [LabelledPole(p, g) for p, g in zip(sys.closed_loop_poles, sys.groups, strict=True)]
    if hasattr(sys, "poles") and callable(sys.poles) and not hasattr(sys, "A"):
        return [LabelledPole(p) for p in _check_poles(sys.poles())]
    if hasattr(sys, "A"):
        A = np.asarray(sys.A, dtype=float)
        if A.ndim != 2 or A.shape[0] != A.shape[1]:
            raise ParameterError(f"sys.A must be a square matrix, got shape {A.shape}")
        if not A.size:
            values = np.zeros(0)
        else:  # a model says which momenta the matrix may conserve (kept only when it does)
            dynamics = getattr(model, "dynamics", None)
            rows, names = momentum_rows(dynamics, A) if dynamics is not None else (None, None)
            values = structured_eigvals(A, conserved=rows, conserved_names=names)
        return _matched(values, model) if model is not None else _by_frequency(values)
    if isinstance(sys, Iterable) and not isinstance(sys, str | bytes | dict):
        items = list(sys)
        if all(isinstance(p, LabelledPole) for p in items):
            return items
        if all(isinstance(p, tuple) and len(p) == 2 and isinstance(p[0], Pole) for p in items):
            return [LabelledPole(p, g) for p, g in items]
        if all(isinstance(p, Pole) for p in items):
            return [LabelledPole(p) for p in items]
        try:
            return _by_frequency([complex(v) for v in items])
        except (TypeError, ValueError):
            pass
    raise ParameterError(
        f"cannot read poles from a {type(sys).__name__}; give a control.StateSpace, a tuning result, an object "
        "with poles(), or a list of Pole or complex"
    )


def _check_poles(poles) -> list[Pole]:
    poles = list(poles)
    if not all(isinstance(p, Pole) for p in poles):
        raise ParameterError("poles() must return reactionboom Pole objects (value, label)")
    return poles


def selects(name: str, pole: LabelledPole) -> bool:
    """Whether the selection ``name`` (module docstring) takes ``pole``."""
    if name == "all":
        return True
    if name == "slow":
        return pole.mode.kind not in (FLEXIBLE, DELAY)
    if name in GROUP_NAMES and pole.group is not None and pole.group == name:
        return True
    return pole.label == name or pole.mode.kind == name


def _check_names(kind: str, names) -> tuple[str, ...]:
    if names is None:
        return ()
    if isinstance(names, str):
        names = (names,)
    names = tuple(names)
    if not all(isinstance(n, str) and n for n in names):
        raise ParameterError(f"{kind} must be pole labels or selections (strings), got {names!r}")
    return names


def _select(poles, only, ignore) -> list[LabelledPole]:
    only, ignore = _check_names("only", only), _check_names("ignore", ignore)
    return [p for p in poles if (not only or any(selects(n, p) for n in only))
            and not any(selects(n, p) for n in ignore)]


# --- formatting ----------------------------------------------------------------------------------
def describe(pole: LabelledPole) -> str:
    """``label  real +imag j 1/s  f_n Hz  zeta`` on one line."""
    s = pole.value
    zeta = pole.pole.damping_ratio
    z = "-" if math.isnan(zeta) else f"{zeta:.4g}"
    group = f" [{pole.group}]" if pole.group else ""
    return (f"{pole.label}{group}: {s.real:.6g} {s.imag:+.6g}j 1/s, f_n {abs(s) / HZ:.6g} Hz, zeta {z}")


@dataclass(frozen=True)
class Violation:
    """One pole breaking one bound."""

    pole: LabelledPole
    bound: str
    limit: float
    actual: float

    def line(self) -> str:
        rel = ">" if self.bound.startswith("max") else "<"
        unit = {"min_damping": "", "max_real_part": " 1/s", "max_frequency": " rad/s"}[self.bound]
        what = {"min_damping": "damping", "max_real_part": "real part",
                "max_frequency": "natural frequency"}[self.bound]
        extra = f" ({self.limit / HZ:.6g} Hz)" if self.bound == "max_frequency" else ""
        return (f"  {describe(self.pole)} -- {what} {self.actual:.6g}{unit} {rel} {self.bound} "
                f"{self.limit:.6g}{unit}{extra}")


def violations(poles, *, min_damping=None, max_real_part=None, max_frequency=None) -> list[Violation]:
    """Every (pole, bound) pair that breaks a bound."""
    out = []
    for p in poles:
        s = p.value
        if min_damping is not None and not p.damping >= min_damping:
            out.append(Violation(p, "min_damping", min_damping, p.damping))
        if max_real_part is not None and not s.real <= max_real_part:
            out.append(Violation(p, "max_real_part", max_real_part, s.real))
        if max_frequency is not None and not abs(s) <= max_frequency:
            out.append(Violation(p, "max_frequency", max_frequency, abs(s)))
    return out


def _bound(name, value, *, positive=False):
    if value is None:
        return None
    return check_finite(name, value, nonnegative=positive)


# --- the assertions -------------------------------------------------------------------------------
def assert_poles_within(sys, *, min_damping: float | None = None, max_real_part: float | None = None,
                        max_frequency: float | None = None, ignore=(), only=None, model=None) -> None:
    """Assert every selected pole of ``sys`` lies within the bounds.

    Parameters
    ----------
    sys
        Poles, a system or a tuning result (module docstring).
    min_damping : float, optional
        Least damping ratio (a pole at the origin counts as 0).
    max_real_part : float, optional
        Largest real part (1/s); ``0`` asks for stability, a negative value for a stability margin.
    max_frequency : float, optional
        Largest natural frequency ``|s|`` (rad/s).
    ignore, only : str or sequence of str
        Selections to leave out / to keep (labels, label words, groups, ``"slow"``, ``"all"``).
    model : BoomModel, optional
        With a ``StateSpace``, label its poles by matching to this model's open-loop modes.

    Raises
    ------
    PoleCheckError
        Listing each offending pole with its label, value, natural frequency, damping and the bound.

    Examples
    --------
    >>> import reactionboom as rb
    >>> model = rb.BoomModel(rb.nominal(), n_modes=4)
    >>> assert_poles_within(model, min_damping=0.004, only="flexible")
    >>> assert_poles_within(model, max_real_part=-1e-6)
    Traceback (most recent call last):
    ...
    reactionboom.testing.PoleCheckError: 5 of 13 poles break their bounds:
      wheel: 0 +0j 1/s, f_n 0 Hz, zeta - -- real part 0 1/s > max_real_part -1e-06 1/s
    ...
    """
    bounds = {"min_damping": _bound("min_damping", min_damping),
              "max_real_part": _bound("max_real_part", max_real_part),
              "max_frequency": _bound("max_frequency", max_frequency, positive=True)}
    if all(v is None for v in bounds.values()):
        raise ParameterError("give at least one bound: min_damping, max_real_part or max_frequency")
    poles = labelled_poles(sys, model=model)
    chosen = _select(poles, only, ignore)
    if not chosen:
        raise PoleCheckError(f"no pole is selected (only={only!r}, ignore={ignore!r}); labels present: "
                             f"{', '.join(sorted({p.label for p in poles}))}")
    bad = violations(chosen, **bounds)
    if bad:
        n = len({id(v.pole) for v in bad})
        raise PoleCheckError(f"{n} of {len(chosen)} poles break their bounds:\n" + "\n".join(v.line() for v in bad))


def assert_poles_near(sys, expected, *, rtol: float, atol: float = 0.0, model=None) -> None:
    """Assert ``sys`` has a pole within ``rtol |e| + atol`` of every expected pole ``e``.

    The expected poles (complex numbers, :class:`~reactionboom.poles.Pole` objects, or
    ``(label, value)`` pairs) are matched to the poles of ``sys`` by minimum total distance
    (:func:`scipy.optimize.linear_sum_assignment`), so each actual pole answers for one expected
    pole; ``sys`` may have more poles than expected (pin the ones that matter).

    Raises
    ------
    PoleCheckError
        Listing each expected pole not matched within the tolerance: the expected value (and label),
        the pole it was matched to, and their relative distance.

    Examples
    --------
    >>> assert_poles_near([-1 + 2j, -1 - 2j, -5], [-1.001 + 2j, -5], rtol=1e-3)
    """
    rtol = check_finite("rtol", rtol, nonnegative=True)
    atol = check_finite("atol", atol, nonnegative=True)
    want = _expected(expected)
    if not want:
        raise ParameterError("expected is empty")
    have = labelled_poles(sys, model=model)
    if len(want) > len(have):
        raise PoleCheckError(f"{len(want)} poles expected, the system has {len(have)}")
    a = np.array([p.value for p in have])
    e = np.array([v for _, v in want])
    cost = np.abs(e[:, None] - a[None, :])
    rows, cols = linear_sum_assignment(cost)
    bad = []
    for r, c in zip(rows, cols, strict=True):
        tol = rtol * abs(e[r]) + atol
        if not cost[r, c] <= tol:
            label, value = want[r]
            name = f"{label}: " if label else ""
            rel = cost[r, c] / abs(e[r]) if abs(e[r]) > 0 else math.inf
            bad.append(f"  expected {name}{value.real:.6g} {value.imag:+.6g}j 1/s "
                       f"(f_n {abs(value) / HZ:.6g} Hz); nearest {describe(have[c])}; distance {cost[r, c]:.3g} 1/s "
                       f"= {rel:.3g} relative > rtol {rtol:g}" + (f" + atol {atol:g}" if atol else ""))
    if bad:
        raise PoleCheckError(f"{len(bad)} of {len(want)} expected poles not found:\n" + "\n".join(bad))


def _expected(expected) -> list[tuple[str, complex]]:
    out = []
    for item in expected:
        if isinstance(item, Pole):
            out.append((item.label, complex(item.value)))
        elif isinstance(item, LabelledPole):
            out.append((item.label, complex(item.value)))
        elif isinstance(item, tuple) and len(item) == 2 and isinstance(item[0], str):
            out.append((item[0], complex(item[1])))
        else:
            try:
                out.append(("", complex(item)))
            except (TypeError, ValueError):
                raise ParameterError(f"expected poles must be complex numbers, Pole objects or (label, value) "
                                     f"pairs, got {item!r}") from None
    return out


# --- spec files (read by reactionboom.config.spec) -------------------------------------------------
@dataclass(frozen=True)
class SpecLine:
    """The outcome of one bound."""

    bound: SpecBound
    ok: bool
    text: str


@dataclass(frozen=True)
class SpecReport:
    """Every bound's outcome; ``ok`` when all hold."""

    spec: Spec
    lines: tuple

    @property
    def ok(self) -> bool:
        return all(line.ok for line in self.lines)

    def __repr__(self) -> str:
        failed = sum(not line.ok for line in self.lines)
        return f"<SpecReport {self.spec.source}: {len(self.lines) - failed} of {len(self.lines)} bounds hold>"

    def report(self) -> str:
        """The text ``reactionboom poles --check`` prints after its heading (as :meth:`text`)."""
        return self.text()

    def text(self) -> str:
        out = [line.text for line in self.lines]
        failed = sum(not line.ok for line in self.lines)
        out.append(f"{self.spec.source}: all {len(self.lines)} bounds hold" if not failed else
                   f"{self.spec.source}: {failed} of {len(self.lines)} bounds broken")
        return "\n".join(out)

    def as_dict(self) -> dict:
        return {"spec": self.spec.source, "ok": self.ok,
                "bounds": [{"selection": line.bound.selection, "bound": line.bound.bound, "limit": line.bound.limit,
                            "ok": line.ok, "text": line.text} for line in self.lines]}


def check_spec(spec: Spec, sys, *, model=None) -> SpecReport:
    """Check every bound of ``spec`` on the poles of ``sys`` (as :func:`assert_poles_within` reads
    them); one line per bound."""
    poles = labelled_poles(sys, model=model)
    lines = []
    for b in spec.bounds:
        chosen = [p for p in poles if selects(b.selection, p) and not any(selects(n, p) for n in b.ignore)]
        head = b.describe()
        if not chosen:
            present = ", ".join(sorted({p.mode.kind for p in poles} | {p.group for p in poles if p.group}))
            lines.append(SpecLine(b, False, f"FAIL  {head}: no pole matches [{b.selection}] (present: {present})"))
            continue
        bad = violations(chosen, **{b.bound: b.limit})
        worst = _worst(chosen, b.bound)
        value = {"min_damping": worst.damping, "max_real_part": worst.value.real,
                 "max_frequency": abs(worst.value)}[b.bound]
        word = {"min_damping": "least damping", "max_real_part": "largest real part",
                "max_frequency": "highest natural frequency"}[b.bound]
        unit = {"min_damping": "", "max_real_part": " 1/s", "max_frequency": " rad/s"}[b.bound]
        text = (f"{'OK  ' if not bad else 'FAIL'}  {head}: {word} {value:.6g}{unit} ({worst.label} at "
                f"{abs(worst.value) / HZ:.4g} Hz), {len(chosen)} poles")
        if bad:
            text += f", {len(bad)} outside:\n" + "\n".join(v.line() for v in bad)
        lines.append(SpecLine(b, not bad, text))
    return SpecReport(spec, tuple(lines))


# --- robust studies (a spec's [robust] table) ----------------------------------------------------------
class RobustCheckError(AssertionError):
    """A design that does not meet its requirements on enough of the sampled satellites."""


def check_robust(design, uncertainty=None, *, samples: int, seed: int = 0, min_pass: float = 0.99,
                 method: str = "mc", n_modes: int | None = None, basis: str | None = None, requirements=None,
                 margins: bool = False, workers: int | None = None):
    """The :class:`~reactionboom.robust.RobustStudy` of ``design`` over ``uncertainty`` (an
    :class:`~reactionboom.robust.UncertaintySet`, a file or dict for :func:`~reactionboom.robust.load_uncertainty`;
    default the design file's ``[uncertainty]`` table); see :func:`reactionboom.robust.run_study`."""
    from .robust import UncertaintySet, load_uncertainty, run_study

    if not isinstance(uncertainty, UncertaintySet):
        uncertainty = load_uncertainty(design if uncertainty is None else uncertainty, design=design)
    return run_study(design, uncertainty, samples=None if method == "corners" else samples, method=method, seed=seed,
                     min_pass=min_pass, n_modes=n_modes, basis=basis, requirements=requirements, margins=margins,
                     workers=workers)


def assert_robust(design, uncertainty=None, *, samples: int, seed: int = 0, min_pass: float = 0.99,
                  method: str = "mc", n_modes: int | None = None, basis: str | None = None, requirements=None,
                  workers: int | None = None):
    """Assert every requirement of the tuners holds for at least ``min_pass`` of ``samples`` satellites.

    The pytest form of a spec's ``[robust]`` table (``poles --closed-loop --check``): the study of
    :func:`check_robust` (margins not measured: the requirements do not need them).  Raises
    :class:`RobustCheckError` (an ``AssertionError``) whose message is the study's report: every
    requirement with its pass fraction, interval and worst sample.  Returns the study.

    Examples
    --------
    >>> from reactionboom.config import load_design
    >>> study = assert_robust(load_design(), {"tip.mass": "+-1 %"}, samples=2, n_modes=2,
    ...                       requirements={"rigid_damping": 0.6, "libration_damping": 0.4})
    >>> study.summary("stability").passed
    2
    """
    study = check_robust(design, uncertainty, samples=samples, seed=seed, min_pass=min_pass, method=method,
                         n_modes=n_modes, basis=basis, requirements=requirements, workers=workers)
    if not study.ok:
        raise RobustCheckError(study.report())
    return study


def _worst(poles, bound) -> LabelledPole:
    if bound == "min_damping":
        return min(poles, key=lambda p: p.damping)
    if bound == "max_real_part":
        return max(poles, key=lambda p: p.value.real)
    return max(poles, key=lambda p: abs(p.value))


__all__ = [
    "BOUNDS",
    "GROUP_NAMES",
    "LABEL_WORDS",
    "SPECIAL_SELECTIONS",
    "LabelledPole",
    "PoleCheckError",
    "RobustCheckError",
    "Spec",
    "SpecBound",
    "SpecReport",
    "assert_poles_near",
    "assert_poles_within",
    "assert_robust",
    "check_robust",
    "check_spec",
    "labelled_poles",
    "load_spec",
    "selects",
    "spec_from_dict",
    "violations",
]
