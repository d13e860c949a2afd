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

1. *Rigid-body synthesis*: :meth:`reactionboom.rigid.RigidBodySynthesis.gimbal_gains` maps a design frequency
   and damping ``(f_d, zeta_d)`` to ``(K_B, D_B)``.
2. *Refinement on the full flexible model* (Pade delay, filters, the other loop): for a roll-off
   corner ``w_c``, ``f_d`` is solved (secant in ``log f_d``) for the requested bandwidth, and
   ``zeta_d`` for the least value that gives the requested rigid damping (aimed :data:`DESIGN_MARGIN`
   above) -- the least rate gain that does, which leaves the flexible modes the most margin.  The
   rigid damping is not monotonic in ``zeta_d`` (the rigid pair and the filter's pair trade places),
   so ``zeta_d`` runs up a logarithmic grid to the first design that meets it (the best one refined by
   bounded Brent when none does) and is bisected (:func:`scipy.optimize.brentq`) below it, to the
   feasible side of the crossing, and a jump (a pole changing group) is not taken for one
   (:func:`reactionboom.tuning.design.least_meeting`).  The poles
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
the rigid-body synthesis :meth:`reactionboom.rigid.RigidBodySynthesis.wheel_gains` maps ``(f_d, zeta_d)`` to
``(K_W, D_W)``; ``zeta_d`` is solved (bracket, then Brent) for the least value giving the requested
libration damping on the full model, at ``f_d`` three times the orbital rate (the rigid-body
default).  If the peak wheel speed exceeds the limit there, ``f_d`` is chosen (grid, then bounded
Brent) for the least peak wheel speed; if that still exceeds it, the largest libration damping the
limit allows is found by bisection and reported.

Both loops (:func:`tune_loops`): block coordinate descent -- the gimbal loop tuned with the wheel
loop closed (first its rigid-body design), then the wheel loop with that gimbal loop, repeated (the
gimbal roll-off corner placed in the first sweep and kept after) until no gain changes by more than
1e-4 relative (at most :data:`MAX_SWEEPS` sweeps).

A given pair of loops (nothing tuned, any model -- e.g. a perturbed satellite): :func:`evaluate_loops`, the
same measurement as the joint tuner's last step.
"""

from ..poles import track_subset
from . import defaults
from .defaults import *  # noqa: F403  (the defaults and fixed constants: defaults.__all__)
from .design import pole_groups
from .family import PARAMETERS, ClosedLoopFamily, attitude_bandwidth, flexible_margins, step_output
from .gimbal import tune_gimbal_loop
from .joint import evaluate_loops, tune_loops
from .result import Requirement, TuningError, TuningResult
from .wheel import tune_wheel_loop

__all__ = [
    *defaults.__all__,
    "PARAMETERS", "ClosedLoopFamily", "Requirement", "TuningError", "TuningResult",
    "attitude_bandwidth", "evaluate_loops", "flexible_margins", "pole_groups", "step_output", "track_subset",
    "tune_gimbal_loop", "tune_loops", "tune_wheel_loop"
]
