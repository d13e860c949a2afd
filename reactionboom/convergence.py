"""The pin-free against cantilever study: convergence of each modal basis to the FE referee, and the
per-mode convergence estimate of one model against a larger basis (:func:`mode_convergence`).

For each basis and mode count, the relative error of the first ``k`` resonances (gimbal free) and
antiresonances (gimbal locked) of ``eps_dot / T_B`` against :mod:`reactionboom.fem`, in free space
(orbit off: the referee's setting; the orbit shifts the flexible frequencies by ~1e-4 and is
checked separately).  Rayleigh-Ritz with nested shape sets converges from above, so the errors are
positive and fall monotonically with the mode count.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from . import beam, fem
from .model import BASES, BoomDynamics, check_n_modes, modal_frequencies
from .params import Config, Orbit
from .progress import Progress, notify
from .units import HZ

DEFAULT_MODE_COUNTS = (1, 2, 4, 8, 12, 16)
#: A mode whose frequency moves by more than this (relative) when the basis is enlarged is flagged
#: not converged (issue 12's bound on every exposed mode against the FE referee).
CONVERGED_TOLERANCE = 1e-4


def reference_mode_count(n_modes: int) -> int:
    """Size of the larger basis :func:`mode_convergence` compares with: ``n + 8``.

    Eight more shapes move every unconverged mode of the registered bases by well over the 1e-4
    flag (the pin-free-tip antiresonances by 6e-3 to 3e-2 at n = 16, the cantilever-tip top
    resonance by 0.7), and keep the cost of the larger model (its foreshortening moments grow as
    ``n^4``) near that of the model itself."""
    return check_n_modes(n_modes) + 8


@dataclass(frozen=True, eq=False)
class ModeConvergence:
    """Convergence estimate of each resonance and antiresonance of a model against a larger basis.

    Rayleigh-Ritz with nested shape sets converges from above, so ``change = model / larger - 1``
    is non-negative up to round-off and a *lower bound* of the model's own error: a mode with
    ``change > tolerance`` is certainly not converged to ``tolerance``; one below it is converged
    to about ``tolerance`` when the errors fall fast with the mode count (docs/model.md, "Modal
    bases").

    Attributes
    ----------
    basis : str
    n_modes, reference_modes : int
        The model's mode count and the larger basis's (:func:`reference_mode_count`).
    resonance_change, antiresonance_change : ndarray (n_modes,)
        ``f / f_larger - 1`` per flexible mode, gimbal free and locked; NaN for the residual shape's
        resonance (``residual``), which has no counterpart in the larger basis, and where the larger
        model's frequency is zero or not finite (an unknown change, flagged).
    tolerance : float
        The flagging bound (:data:`CONVERGED_TOLERANCE`).
    residual : bool
        Whether the basis ends in a residual shape (:func:`reactionboom.beam.residual_mode_set`): the
        top resonance is then that shape's own, not a boom mode's.
    """

    basis: str
    n_modes: int
    reference_modes: int
    resonance_change: np.ndarray
    antiresonance_change: np.ndarray
    tolerance: float
    residual: bool = False

    @property
    def resonance_converged(self) -> np.ndarray:
        """``|change| <= tolerance`` per resonance (bool array; False for the residual shape's)."""
        return np.abs(self.resonance_change) <= self.tolerance

    @property
    def antiresonance_converged(self) -> np.ndarray:
        """``|change| <= tolerance`` per antiresonance (bool array)."""
        return np.abs(self.antiresonance_change) <= self.tolerance

    def to_dict(self) -> dict:
        """JSON-ready (lists of floats and bools)."""
        return {
            "reference_modes": self.reference_modes,
            "tolerance": self.tolerance,
            "residual": self.residual,
            "resonance_change": [float(x) if np.isfinite(x) else None for x in self.resonance_change],
            "antiresonance_change": [float(x) if np.isfinite(x) else None for x in self.antiresonance_change],
            "resonance_converged": [bool(x) for x in self.resonance_converged],
            "antiresonance_converged": [bool(x) for x in self.antiresonance_converged],
        }


def mode_convergence(dyn: BoomDynamics, *, reference_modes: int | None = None,
                     tolerance: float = CONVERGED_TOLERANCE) -> ModeConvergence:
    """Per-mode convergence of ``dyn``'s resonances and antiresonances against the same satellite,
    basis and operating point with ``reference_modes`` shapes (default :func:`reference_mode_count`).

    Cheap: one more modal analysis (no FE); with the orbit on, the larger model's equilibrium too.
    """
    if not isinstance(dyn, BoomDynamics):
        raise TypeError(f"dyn must be a BoomDynamics, got {type(dyn).__name__}")
    n = dyn.n_modes
    m = reference_mode_count(n) if reference_modes is None else check_n_modes(reference_modes)
    if m <= n:
        raise ValueError(f"reference_modes must exceed the model's n_modes = {n}, got {m}")
    big = BoomDynamics(dyn.config, n_modes=m, basis=dyn.basis, beta0=dyn.beta0, omega_w0=dyn.omega_w0,
                       foreshortening=dyn.foreshortening)
    change = {}
    for gimbal in ("free", "locked"):
        ours = modal_frequencies(dyn, gimbal).flexible
        theirs = modal_frequencies(big, gimbal).flexible[: len(ours)]
        with np.errstate(divide="ignore", invalid="ignore"):
            c = ours / theirs - 1
        change[gimbal] = np.where(np.isfinite(c), c, np.nan)
    residual = beam.modal_basis(dyn.basis).residual
    if residual:  # the top resonance is the residual shape's: the larger basis has an exact mode there
        change["free"][-1] = np.nan
    return ModeConvergence(dyn.basis, n, m, change["free"], change["locked"], float(tolerance), residual)


@dataclass(frozen=True, eq=False)
class ConvergenceTable:
    """Relative errors ``model / FE - 1`` per basis and mode count.

    Attributes
    ----------
    mode_counts : tuple of int
    k : int
        Number of resonances and antiresonances compared.
    resonance_error, antiresonance_error : dict
        ``basis -> ndarray (len(mode_counts), k)``; NaN where the model has fewer than k modes.
    reference_resonances_hz, reference_antiresonances_hz : ndarray (k,)
        The FE referee's frequencies (Hz).
    """

    mode_counts: tuple[int, ...]
    k: int
    resonance_error: dict[str, np.ndarray]
    antiresonance_error: dict[str, np.ndarray]
    reference_resonances_hz: np.ndarray
    reference_antiresonances_hz: np.ndarray

    def to_dict(self) -> dict:
        """JSON-ready: ``{basis: {n: {"resonances": [...], "antiresonances": [...]}}}`` plus the
        reference frequencies (NaN as None)."""
        def clean(a):
            return [None if not np.isfinite(x) else float(x) for x in a]

        return {
            "k": self.k,
            "reference_resonances_hz": clean(self.reference_resonances_hz),
            "reference_antiresonances_hz": clean(self.reference_antiresonances_hz),
            "relative_errors": {
                basis: {
                    str(n): {
                        "resonances": clean(self.resonance_error[basis][i]),
                        "antiresonances": clean(self.antiresonance_error[basis][i]),
                    }
                    for i, n in enumerate(self.mode_counts)
                }
                for basis in self.resonance_error
            },
        }

    def plot(self, **kwargs):
        """Draw the worst errors against the number of modes; returns the :class:`control.ControlPlot`.

        Keywords go to :func:`reactionboom.plots.convergence.convergence_plot`.  The plot module is imported
        here, by name, so that this module stays below the plots (and matplotlib) in the layers."""
        import importlib

        return importlib.import_module("reactionboom.plots.convergence").convergence_plot(self, **kwargs)


def _padded(values: np.ndarray, k: int) -> np.ndarray:
    out = np.full(k, np.nan)
    out[: min(k, len(values))] = values[:k]
    return out


def convergence_table(config: Config, *, bases=None, mode_counts=DEFAULT_MODE_COUNTS, k: int = 4,
                      n_elements: int = fem.DEFAULT_ELEMENTS, progress: Progress | None = None) -> ConvergenceTable:
    """Convergence of every basis to the FE referee (orbit off).

    Parameters
    ----------
    config : Config
        The satellite; its orbit rate is set to 0 for the comparison.
    bases : sequence of str, optional
        Names of registered bases (default: every basis of :data:`reactionboom.model.BASES`).
    mode_counts : sequence of int
    k : int
        Number of resonances and antiresonances compared.
    n_elements : int
        FE mesh of the referee.
    progress : callable, optional
        ``progress(done, total, what)`` after the referee and after each (basis, mode count) model
        (:mod:`reactionboom.progress`); ``None`` is silent.
    """
    if not isinstance(config, Config):
        raise TypeError(f"config must be a reactionboom Config, got {type(config).__name__}")
    k = check_n_modes(k)
    free_space = dataclasses.replace(config, orbit=Orbit(0.0))
    # the models first: BoomDynamics validates each basis and mode count before the costly referee
    mode_counts = tuple(mode_counts)
    models = {
        basis: [BoomDynamics(free_space, n_modes=n, basis=basis) for n in mode_counts]
        for basis in (tuple(BASES) if bases is None else tuple(bases))
    }
    if models:
        mode_counts = tuple(dyn.n_modes for dyn in next(iter(models.values())))
    steps, done = 1 + sum(len(d) for d in models.values()), 0
    notify(progress, done, steps, "convergence")
    ref = fem.system_frequencies(free_space, n_elements=n_elements, n_modes=k)
    done += 1
    notify(progress, done, steps, "convergence")
    res, anti = {}, {}
    for basis, dynamics in models.items():
        rows_r, rows_a = [], []
        for dyn in dynamics:
            rows_r.append(_padded(modal_frequencies(dyn, "free").flexible, k) / ref.free - 1)
            rows_a.append(_padded(modal_frequencies(dyn, "locked").flexible, k) / ref.locked - 1)
            done += 1
            notify(progress, done, steps, "convergence")
        res[basis], anti[basis] = np.array(rows_r), np.array(rows_a)
    hz = 1 / HZ
    return ConvergenceTable(mode_counts, k, res, anti, ref.free * hz, ref.locked * hz)


@dataclass(frozen=True, eq=False)
class InertiaSweep:
    """Resonances and antiresonances as the vehicle's mass and inertia are scaled.

    Attributes
    ----------
    factors : ndarray
        Multipliers of the vehicle's mass and pitch inertia.
    resonances_hz, antiresonances_hz : ndarray (len(factors), k)
        Flexible natural frequencies (Hz), gimbal free and locked.
    pin_free_hz, cantilever_hz : ndarray (k,)
        The classical fixed-pivot limits (infinite vehicle), Hz.
    """

    factors: np.ndarray
    resonances_hz: np.ndarray
    antiresonances_hz: np.ndarray
    pin_free_hz: np.ndarray
    cantilever_hz: np.ndarray

    @property
    def antiresonance_gap(self) -> np.ndarray:
        """``antiresonance / cantilever - 1`` (the upward shift of the paper)."""
        return self.antiresonances_hz / self.cantilever_hz - 1

    @property
    def resonance_gap(self) -> np.ndarray:
        """``resonance / pinned-free - 1``."""
        return self.resonances_hz / self.pin_free_hz - 1

    def plot(self, **kwargs):
        """Draw the gaps against the vehicle's inertia factor; returns the :class:`control.ControlPlot`.

        Keywords go to :func:`reactionboom.plots.convergence.inertia_sweep_plot`.  The plot module is imported
        here, by name, so that this module stays below the plots (and matplotlib) in the layers."""
        import importlib

        return importlib.import_module("reactionboom.plots.convergence").inertia_sweep_plot(self, **kwargs)


def inertia_sweep(config: Config, factors, *, n_modes: int, basis: str, k: int = 4) -> InertiaSweep:
    """The paper's check: scale the vehicle's mass and pitch inertia by ``factors`` (orbit off).

    As the vehicle becomes immovable the antiresonances fall onto the clamped-free and the
    resonances onto the pinned-free boom-with-tip frequencies; the gap closes as ``1 / factor``.
    """
    factors = np.asarray(factors, dtype=float)
    if factors.ndim != 1 or factors.size == 0 or np.any(~np.isfinite(factors)) or np.any(factors <= 0):
        raise ValueError(f"factors must be a non-empty list of positive numbers, got {factors!r}")
    free_space = dataclasses.replace(config, orbit=Orbit(0.0))
    v = free_space.vehicle
    res, anti = [], []
    for f in factors:
        scaled = dataclasses.replace(
            free_space, vehicle=dataclasses.replace(v, mass=v.mass * f, pitch_inertia=v.pitch_inertia * f)
        )
        dyn = BoomDynamics(scaled, n_modes=n_modes, basis=basis)
        res.append(_padded(modal_frequencies(dyn, "free").flexible, k))
        anti.append(_padded(modal_frequencies(dyn, "locked").flexible, k))
    b = free_space.boom
    classical = {
        bc: beam.natural_frequencies(bc, k, length=b.length, mass_per_length=b.mass_per_length, EI=b.EI,
                                     tip_mass=free_space.tip.mass)
        for bc in ("pinned-free", "clamped-free")
    }
    hz = 1 / HZ
    return InertiaSweep(factors, np.array(res) * hz, np.array(anti) * hz, classical["pinned-free"] * hz,
                        classical["clamped-free"] * hz)
