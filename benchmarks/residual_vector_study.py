"""Study: which model gets the closed loop right -- 16 cantilever-tip modes (the default until
2026-12-18), the artefact-free 16 pin-free-tip ones, or exact modes plus a residual-flexibility vector
(the ``pin-free-tip-residual`` basis, the default since then with 21 shapes).

Issue 12, item 2 asks for a default model with no artefact mode (every gimbal-free mode within 1e-4
of the finite-element referee).  16 pinned-free-with-tip shapes meet that, but the loops nearly lock
the gimbal at the boom's frequencies, so the closed-loop flexible poles sit near the antiresonances,
which that basis gets 2-6 % high (docs/model.md, "Poles against zeros").  This script measures, against
the tilted Hill-frame referee (``reactionboom.fem.tilted``, 80 elements: its mesh error is below 8e-5
on these poles), orbit on, ``g1 = 3 ft``, no structural damping, both loops closed (no delay or filters):

* the package's two 16-mode models (``cantilever-tip``, the default until 2026-12-18; ``pin-free-tip``);
* Ritz reductions of the referee itself: its first 18 gimbal-free modes (2 librations, 16 flexible; the
  exact counterpart of the artefact-free basis), and its first 18, 22 and 26 plus one residual-flexibility
  vector (the static response to the gimbal torque less its part in those modes: "modal truncation
  augmentation").  These show what a residual vector would buy before it is built into the model;
* the package's own model in the ``pin-free-tip-residual`` basis (``reactionboom.beam.residual_mode_set``):
  the first ``k`` pinned-free-with-tip shapes and one residual shape, the closed-form static deflection
  under a root moment less its part in the kept modes (docs/model.md, "The residual shape"; this study
  first computed it in 48 clamped-free-with-tip shapes, which agree to 1e-5).  For it also the
  unfiltered delay limit (``max_rate_gain``, nominal satellite) at 0.1 s and 0.5 s, against 30
  pin-free-tip modes, and the default integrator step.

Printed per model: the worst relative error of the closed-loop slow poles (below 0.05 1/s) and of the
closed-loop flexible poles below 3.3 Hz, the poles of the model with no referee pole within 1e-3, and
for the Ritz reductions the open-loop resonances and antiresonances against the referee.

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/residual_vector_study.py`` (about 40 s).
"""

import dataclasses
import math

import numpy as np
from scipy import linalg

import reactionboom as rb
from reactionboom.fem import tilted
from reactionboom.fem.tilted import second_order_closed_loop_poles
from reactionboom.locus import max_rate_gain
from reactionboom.loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP, GimbalLoop, WheelLoop, closed_loop
from reactionboom.response import default_step

FT = 0.3048
ELEMENTS = 80
BAND = 2 * math.pi * 3.3  # rad/s
SLOW = 0.05  # 1/s
MATCH = 1e-3
EXACT = (18, 22, 26)  # gimbal-free modes kept exactly (2 librations and 16, 20, 24 flexible) beside a residual


MIXED = (16, 17, 21, 25)  # shapes of the residual basis: 15, 16, 20, 24 pinned-free-with-tip and the residual
RESIDUAL = "pin-free-tip-residual"


def satellite():
    c = rb.nominal()
    vehicle = dataclasses.replace(c.vehicle, gimbal_offset=(3 * FT, c.vehicle.gimbal_offset[1]))
    return dataclasses.replace(c, vehicle=vehicle, damping=dataclasses.replace(c.damping, ratio=0.0))


def loops(which):
    if which == "default":
        g, w = DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP
    else:
        g, w = rb.load_loops("examples/design.toml")
    return GimbalLoop(g.K_B, g.D_B, delay=0.0, roll_off=None), WheelLoop(w.K_W, w.D_W, roll_off=None)


def free_and_locked(M, K, e_eps):
    """Undamped frequencies (rad/s), gimbal free and locked (``e_eps^T u = 0``), Coriolis left out."""
    free = np.sqrt(np.abs(linalg.eigh(K, M, eigvals_only=True)))
    N = linalg.null_space(e_eps[None, :])
    locked = np.sqrt(np.abs(linalg.eigh(N.T @ K @ N, N.T @ M @ N, eigvals_only=True)))
    return free, locked


def report(name, poles, ref, band):
    errors = np.array([np.min(np.abs(poles - r)) / abs(r) for r in band])
    slow = np.abs(band) < SLOW
    unmatched = [s for s in poles[poles.imag >= 0] if np.min(np.abs(ref - s)) > MATCH * abs(s)]
    listed = ", ".join(f"{s:.3g}" for s in unmatched[:4]) + (f" and {len(unmatched) - 4} more" if len(unmatched) > 4
                                                             else "")
    print(f"  {name:34s} slow {errors[slow].max():.1e}, flexible {errors[~slow].min():.0e} to "
          f"{errors[~slow].max():.0e}; {len(unmatched)} unmatched: {listed}")


def main():
    config = satellite()
    mats = tilted.tilted_matrices(config, n_elements=ELEMENTS, gimbal="free")
    M, G, K, e_eps = (np.asarray(x, dtype=float)
                      for x in (mats.mass, mats.gyroscopic, mats.stiffness, mats.gimbal_torque))
    e_theta = np.eye(M.shape[0])[0]
    I_w = config.wheel.inertia
    _, Phi = linalg.eigh(K, M)  # M-orthonormal gimbal-free modes (Coriolis left out)
    ritz = {"referee: 18 free modes": Phi[:, :18]}  # 2 librations + 16 flexible
    for k in EXACT:  # k gimbal-free modes and the residual-flexibility vector of the rest
        modes = Phi[:, :k]
        residual = linalg.solve(K, e_eps)
        residual -= modes @ (modes.T @ (M @ residual))
        ritz[f"referee: {k} free modes + residual"] = np.c_[modes, residual]

    free0, locked0 = free_and_locked(M, K, e_eps)
    print(f"open loop, orbit on, g1 = 3 ft; referee {ELEMENTS} elements")
    for name, V in ritz.items():
        V = linalg.qr(V, mode="economic")[0]
        free, locked = free_and_locked(V.T @ M @ V, V.T @ K @ V, V.T @ e_eps)
        f_err = np.abs(free[2:18] - free0[2:18]) / free0[2:18]
        l_err = np.abs(locked[1:17] - locked0[1:17]) / locked0[1:17]
        print(f"  {name:34s} resonances 1-16 within {f_err.max():.0e}; antiresonances 1-16 {l_err.min():.0e} to "
              f"{l_err.max():.0e}; top resonance {free[-1] / (2 * math.pi):.2f} Hz (the referee's next "
              f"{free0[len(free) - 1] / (2 * math.pi):.2f})")
    for which in ("default", "design"):
        gimbal, wheel = loops(which)
        ref = second_order_closed_loop_poles(M, G, K, e_theta, e_eps, I_w, gimbal, wheel)
        band = ref[(ref.imag >= 0) & (np.abs(ref) < BAND)]
        print(f"closed loop, {which} gains (K_B {gimbal.K_B:.4g}, D_B {gimbal.D_B:.4g}); {len(band)} referee poles "
              f"below 3.3 Hz")
        for basis, n in (("cantilever-tip", 16), ("pin-free-tip", 16), *((RESIDUAL, n) for n in MIXED)):
            sys = closed_loop(rb.BoomModel(config, n_modes=n, basis=basis), gimbal, wheel)
            report(f"model: {n} {basis}", np.linalg.eigvals(sys.A), ref, band)
        for name, V in ritz.items():
            V = linalg.qr(V, mode="economic")[0]
            poles = second_order_closed_loop_poles(V.T @ M @ V, V.T @ G @ V, V.T @ K @ V, V.T @ e_theta,
                                                   V.T @ e_eps, I_w, gimbal, wheel)
            report(name, poles, ref, band)
    nominal = rb.nominal()
    print("unfiltered delay limit (max_rate_gain, N m s), nominal satellite; default integrator step")
    bases = (("cantilever-tip", 16), ("pin-free-tip", 16), ("pin-free-tip", 30), *((RESIDUAL, n) for n in MIXED))
    for basis, n in bases:
        model = rb.BoomModel(nominal, n_modes=n, basis=basis)
        limits = []
        for tau in (0.1, 0.5):
            lim = max_rate_gain(model, tau)
            limits.append(f"{tau:g} s: {lim.value:.4g} ({lim.mode}{', truncated' if lim.truncation_limited else ''})")
        step = default_step(model, DEFAULT_GIMBAL_LOOP)
        print(f"  {n:2d} {basis:28s} {', '.join(limits)}; step {step * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
