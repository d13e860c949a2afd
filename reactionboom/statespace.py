"""python-control systems of the reaction-boom satellite, with named signals, in SI.

:class:`BoomModel` wraps :class:`reactionboom.model.BoomDynamics` (pure numpy) and hands it to
python-control:

* :meth:`BoomModel.linearize` -- a ``control.StateSpace`` at the operating point, signals are
  deviations from it;
* :meth:`BoomModel.nonlinear` -- a ``control.NonlinearIOSystem`` of the full equations (absolute
  values); ``control.linearize`` of it at :meth:`BoomModel.equilibrium` gives the same A, B.

Signals (units): inputs ``T_B`` gimbal torque (N m), ``T_W`` wheel torque (N m), ``F_J``
station-keeping thrust (N), ``T_D`` boom disturbance torque (N m); outputs ``theta`` vehicle
attitude (rad), ``beta`` boom angle relative to the vehicle (rad), ``eps`` gimbal angle (rad),
``eps_dot`` gimbal rate (rad/s), ``delta`` tip deflection (m), ``omega_w`` wheel speed (rad/s);
states ``theta, beta, W1..WN`` (rad, rad, m), their rates, and ``omega_w``.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

import numpy as np

from . import beam
from .errors import ParameterError
from .model import (
    DEFAULT_BASIS,
    DEFAULT_N_MODES,
    INPUTS,
    OUTPUTS,
    BoomDynamics,
    ModalFrequencies,
    flexible_modes,
    modal_frequencies,
    reduced_mechanics,
)
from .params import Config
from .poles import FLEXIBLE, LIBRATION, RIGID, WHEEL, Pole, PoleLabel, PoleTable

if TYPE_CHECKING:  # python-control is imported where a system is built: modal analysis stays numpy-only
    import control


class BoomModel:
    """The reaction-boom satellite as python-control systems.

    Parameters
    ----------
    config : Config
        The satellite (:func:`reactionboom.nominal` or :func:`reactionboom.load_config`).
    n_modes : int
        Number of flexible boom modes (default :data:`DEFAULT_N_MODES`).
    basis : str
        ``"pin-free"``, ``"cantilever"``, ``"pin-free-tip"``, ``"cantilever-tip"`` or
        ``"pin-free-tip-residual"`` (the default :data:`DEFAULT_BASIS`: ``n_modes - 1`` exact
        gimbal-free modes and the residual flexibility of the rest, its top resonance the residual
        shape's own).  Any choice gives the plain Rayleigh-Ritz model of the first ``n_modes`` shapes
        of that basis; ``"pin-free-tip"`` has every pole and residue converged and its antiresonances
        a few per cent high, ``"cantilever-tip"`` converged antiresonances and its top resonance an
        artefact (about 70 % high).  :func:`reactionboom.convergence.mode_convergence` (and
        ``reactionboom modes``) says which modes are converged (docs/model.md, "Modal bases").
    beta0 : float
        Boom angle relative to the vehicle at the operating point (rad).

    Examples
    --------
    >>> import reactionboom as rb
    >>> model = rb.BoomModel(rb.nominal(), n_modes=4, basis="pin-free")   # the paper's model
    >>> sys = model.linearize()
    >>> sys.input_labels, sys.output_labels[3]
    (['T_B', 'T_W', 'F_J', 'T_D'], 'eps_dot')
    """

    def __init__(self, config: Config, *, n_modes: int = DEFAULT_N_MODES, basis: str = DEFAULT_BASIS,
                 beta0: float = 0.0):
        if not isinstance(config, Config):
            raise ParameterError(f"config must be a reactionboom Config, got {type(config).__name__}")
        self.dynamics = BoomDynamics(config, n_modes=n_modes, basis=basis, beta0=beta0)  # validates both

    def __repr__(self) -> str:
        d = self.dynamics
        return f"BoomModel(n_modes={d.n_modes}, basis={d.basis!r}, beta0={d.beta0!r}, orbit_rate={d.omega0!r})"

    @property
    def config(self) -> Config:
        return self.dynamics.config

    @property
    def n_modes(self) -> int:
        return self.dynamics.n_modes

    @property
    def basis(self) -> str:
        return self.dynamics.basis

    def equilibrium(self) -> tuple[np.ndarray, np.ndarray]:
        """``(x0, u0)``: the operating point as absolute state and input of :meth:`nonlinear`."""
        op = self.dynamics.operating_point
        x0 = np.concatenate([op.q, np.zeros(self.dynamics.n_q), [op.omega_w]])
        return x0, op.u

    def linearize(self) -> control.StateSpace:
        """Linear model at the operating point (signals are deviations from it)."""
        import control

        A, B = self.dynamics.state_matrices
        C = self.dynamics.output_matrix
        return control.ss(
            A, B, C, np.zeros((len(OUTPUTS), len(INPUTS))),
            inputs=list(INPUTS), outputs=list(OUTPUTS), states=self.dynamics.state_names, name="reaction_boom",
        )

    def nonlinear(self) -> control.NonlinearIOSystem:
        """The full nonlinear equations (absolute attitude and angles, modal terms to all orders,
        gravity gradient, orbital rate, the thrust's generalised forces)."""
        import control

        dyn = self.dynamics

        def updfcn(t, x, u, params):
            return dyn.rhs(x, u)

        def outfcn(t, x, u, params):
            return dyn.outputs(x)

        return control.nlsys(
            updfcn, outfcn, inputs=list(INPUTS), outputs=list(OUTPUTS), states=dyn.state_names,
            name="reaction_boom_nonlinear",
        )

    # --- modal analysis ----------------------------------------------------------------------
    def resonances(self) -> ModalFrequencies:
        """Undamped natural frequencies (rad/s) of the poles of ``eps_dot / T_B``: gimbal free."""
        return modal_frequencies(self.dynamics, "free")

    def antiresonances(self) -> ModalFrequencies:
        """Undamped natural frequencies (rad/s) of the zeros of ``eps_dot / T_B``: gimbal locked."""
        return modal_frequencies(self.dynamics, "locked")

    def classical_frequencies(self, n: int | None = None) -> dict[str, np.ndarray]:
        """Fixed-pivot boom-with-tip frequencies (rad/s): ``"pinned-free"`` and ``"clamped-free"``."""
        c = self.config
        n = self.n_modes if n is None else n
        return {
            bc: beam.natural_frequencies(
                bc, n, length=c.boom.length, mass_per_length=c.boom.mass_per_length, EI=c.boom.EI,
                tip_mass=c.tip.mass,
            )
            for bc in ("pinned-free", "clamped-free")
        }

    @functools.cached_property
    def _poles(self) -> tuple[Pole, ...]:
        return tuple(plant_poles(self.dynamics))

    def poles(self) -> list[Pole]:
        """Open-loop poles with mode labels, ascending natural frequency (see :func:`plant_poles`); a
        :class:`~reactionboom.poles.PoleTable` (a list that Jupyter shows as a table)."""
        return PoleTable(self._poles)


def _first_order(M, G, K):
    """Inverse of the first-order state matrix of ``M q_dd + G q_d + K q = 0``: its eigenvalues are
    ``1 / s``, so the slow poles come out to round-off relative to themselves."""
    n = M.shape[0]
    inv = np.zeros((2 * n, 2 * n))
    inv[:n, :n] = -np.linalg.solve(K, G)
    inv[:n, n:] = -np.linalg.solve(K, M)
    inv[n:, :n] = np.eye(n)
    return inv


def _pairs(lam: np.ndarray) -> list[list[complex]]:
    """Group eigenvalues into conjugate pairs (or real pairs) by ascending natural frequency."""
    lam = lam[np.argsort(np.abs(lam), kind="stable")]
    return [list(lam[i : i + 2]) for i in range(0, len(lam), 2)]


def plant_poles(dyn: BoomDynamics) -> list[Pole]:
    """All poles of the linear plant (the open loop without controller states), labelled by mode.

    (:func:`reactionboom.loops.open_loop_poles` adds the controller's states.)

    The free wheel gives one pole at the origin exactly (its speed appears in no equation).
    Without the orbit, the vehicle attitude and the boom angle are rigid: two double poles at the
    origin, exactly; the flexible poles come from the damped equations projected M-orthogonally off
    the rigid subspace (damping and stiffness do not touch it, so the projection is exact).  With
    the orbit on, those two modes become librations: the two lowest pairs.
    """
    M, G, K, _ = reduced_mechanics(dyn, "free", damped=True)
    poles = [Pole(0j, PoleLabel(WHEEL))]
    if dyn.omega0 == 0.0:
        # damping and stiffness act on W alone: with zero rigid momentum, M_eff w_dd + C w_d + K w = 0
        poles += [Pole(0j, PoleLabel(RIGID))] * 4
        _, _, M_eff = flexible_modes(M, K[2:, 2:], n_rigid=2)
        flexible = _pairs(1.0 / np.linalg.eigvals(_first_order(M_eff, G[2:, 2:], K[2:, 2:])))
    else:
        pairs = _pairs(1.0 / np.linalg.eigvals(_first_order(M, G, K)))
        for k, pair in enumerate(pairs[:2]):
            poles += [Pole(complex(p), PoleLabel(LIBRATION, k + 1)) for p in pair]
        flexible = pairs[2:]
    for k, pair in enumerate(flexible):
        poles += [Pole(complex(p), PoleLabel(FLEXIBLE, k + 1)) for p in sorted(pair, key=lambda p: p.imag)]
    return poles
