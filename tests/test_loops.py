"""The control loops: sign conventions, the rigid-body syntheses, the closed and broken loops, the Pade
delay and the exact-delay simulation, and the [gimbal_loop] / [wheel_loop] configuration tables."""

from __future__ import annotations

import dataclasses
import math
import warnings

import control
import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

import reactionboom as rb
from reactionboom import loops, response
from reactionboom.config import load_config, load_loops, loops_from_dict, loops_toml
from reactionboom.errors import ConfigError, ParameterError
from reactionboom.locus import closed_loop_poles, is_rigid
from reactionboom.loops import (
    CLOSED_LOOP_INPUTS,
    CLOSED_LOOP_OUTPUTS,
    DEFAULT_GIMBAL_LOOP,
    DEFAULT_WHEEL_LOOP,
    INTERNAL_SIGNALS,
    GimbalLoop,
    Notch,
    RollOff,
    WheelLoop,
    closed_loop,
    loop_transfer,
    pade_delay,
    rigid_body_gimbal_gains,
    rigid_body_wheel_gains,
)
from reactionboom.params import Damping, Orbit, TipMass

HZ = 2 * math.pi


def model_of(n_modes=4, *, orbit=None, basis="cantilever-tip", **changes):
    config = rb.nominal()
    if orbit is not None:
        config = dataclasses.replace(config, orbit=Orbit(orbit))
    return rb.BoomModel(dataclasses.replace(config, **changes), n_modes=n_modes, basis=basis)


@pytest.fixture(scope="module")
def nominal4():
    return model_of(4)


@pytest.fixture(scope="module")
def free4():
    """Orbit off: rigid modes at the origin."""
    return model_of(4, orbit=0.0)


def evaluate(sys, s, i=0, j=0):
    """``G_ij(s)`` of a StateSpace (small systems; dense solve)."""
    n = sys.nstates
    x = np.linalg.solve(s * np.eye(n) - sys.A, sys.B[:, j])
    return sys.C[i] @ x + sys.D[i, j]


def slow_poles(poles, limit):
    return [p for p in poles if abs(p.value) < limit]


# --- sign conventions ------------------------------------------------------------------------------
def test_rigid_gimbal_loop_is_stable_for_positive_gains_only(free4):
    """Orbit off, wheel free: T_B = +K_B theta - D_B eps_dot places the rigid pair in the left half-plane;
    reversing K_B gives a real unstable pole, reversing D_B an unstable pair."""
    K_B, D_B = rigid_body_gimbal_gains(free4)
    assert K_B > 0 and D_B > 0

    def max_real(k, d):
        A = closed_loop(free4, GimbalLoop(K_B=k, D_B=d)).A
        return np.linalg.eigvals(A).real.max()

    assert max_real(K_B, D_B) < 1e-12  # three exact zeros remain: wheel, momentum, boom angle
    assert max_real(-K_B, D_B) > 1e-4
    assert max_real(K_B, -D_B) > 1e-4


def test_rigid_body_gimbal_design_places_the_attitude_pair(free4):
    """The rigid pair of the flexible closed loop sits at the design frequency and damping (the
    flexible modes shift it by a fraction of a per cent: the bandwidth is a decade below the first
    antiresonance)."""
    f, zeta = 2e-4, 0.7
    K_B, D_B = rigid_body_gimbal_gains(free4, f, zeta)
    poles = np.linalg.eigvals(closed_loop(free4, GimbalLoop(K_B=K_B, D_B=D_B)).A)
    pair = poles[(np.abs(poles) > 1e-4) & (np.abs(poles) < 1e-2) & (poles.imag > 0)]
    assert len(pair) == 1
    assert abs(pair[0]) / (HZ * f) == pytest.approx(1.0, abs=0.02)
    assert -pair[0].real / abs(pair[0]) == pytest.approx(zeta, abs=0.01)


def test_gimbal_design_inertias_are_the_two_body_values():
    """Pivot at the vehicle's mass centre (g = 0): the rigid pair is two bodies on one axis, the vehicle
    (I_F) and the boom with its tip about the pivot, less the composite-centre translation
    (I_b = S_2 - S_1^2 / M_s).  The relative motion's inertia is I_F I_b / (I_F + I_b) and
    theta = -r beta with r = I_b / (I_F + I_b), so at w = 1 rad/s and zeta = 0.5 the synthesis gives
    D_B = J_rel and K_B = J_rel / r = I_F (the attitude loop then sees the vehicle alone)."""
    c = rb.nominal()
    model = rb.BoomModel(dataclasses.replace(c, vehicle=dataclasses.replace(c.vehicle, gimbal_offset=(0.0, 0.0))),
                         n_modes=3)
    K_B, D_B = rigid_body_gimbal_gains(model, 1.0 / HZ, 0.5)
    m_u, m_T, L = c.boom.mass, c.tip.mass, c.boom.length
    S1, S2 = m_u * L / 2 + m_T * L, m_u * L**2 / 3 + m_T * L**2
    I_b = S2 - S1**2 / c.total_mass
    I_F = c.vehicle.pitch_inertia
    assert D_B == pytest.approx(I_F * I_b / (I_F + I_b), rel=1e-12)
    assert K_B == pytest.approx(I_F, rel=1e-12)


def test_wheel_loop_damps_the_librations_for_positive_gains_only(nominal4):
    """Gimbal loop closed (it cannot damp the whole craft's libration: an internal torque), the wheel
    loop with positive K_W, D_W damps it; either sign reversed makes it unstable."""
    gimbal = dataclasses.replace(DEFAULT_GIMBAL_LOOP, delay=0.0, roll_off=None)
    K_W, D_W = rigid_body_wheel_gains(nominal4)
    assert K_W > 0 and D_W > 0
    without = closed_loop_poles(nominal4, gimbal, None)
    librations = [p for p in without if p.label.startswith("libration") and abs(p.value) < 5e-4]
    assert librations and max(abs(p.damping_ratio) for p in librations) < 0.01

    def worst(wheel):
        return max(p.value.real for p in closed_loop_poles(nominal4, gimbal, wheel) if is_rigid(p.label))

    assert worst(WheelLoop(K_W, D_W)) < -5e-5
    assert worst(WheelLoop(-K_W, D_W)) > 1e-5
    assert worst(WheelLoop(K_W, -D_W)) > 1e-5


def test_rigid_body_wheel_design_places_the_libration(nominal4):
    """Without roll-off, the damped libration lands near the design (three orbital rates, 0.7): within
    15 % in frequency and 0.05 in damping (the gimbal loop is not infinitely stiff)."""
    w0 = nominal4.config.orbit.rate
    K_W, D_W = rigid_body_wheel_gains(nominal4, 3 * w0 / HZ, 0.7)
    gimbal = dataclasses.replace(DEFAULT_GIMBAL_LOOP, delay=0.0, roll_off=None)
    poles = closed_loop_poles(nominal4, gimbal, WheelLoop(K_W, D_W))
    pair = [p for p in poles if abs(p.value) < 6 * w0 and p.value.imag > 0]
    assert len(pair) == 1
    assert pair[0].natural_frequency / (3 * w0) == pytest.approx(1.0, abs=0.15)
    assert pair[0].damping_ratio == pytest.approx(0.7, abs=0.05)


def test_rigid_body_wheel_design_refuses_bad_bandwidths(nominal4, free4):
    with pytest.raises(ParameterError, match="libration frequency"):
        rigid_body_wheel_gains(nominal4, 1e-6)
    with pytest.raises(ParameterError, match="orbit is off"):
        rigid_body_wheel_gains(free4)


def test_default_gains_are_the_rounded_rigid_body_designs():
    model = rb.BoomModel(rb.nominal())
    K_B, D_B = rigid_body_gimbal_gains(model)
    K_W, D_W = rigid_body_wheel_gains(model)
    assert DEFAULT_GIMBAL_LOOP.K_B == pytest.approx(K_B, rel=0.01)
    assert DEFAULT_GIMBAL_LOOP.D_B == pytest.approx(D_B, rel=0.01)
    assert DEFAULT_WHEEL_LOOP.K_W == pytest.approx(K_W, rel=0.02)
    assert DEFAULT_WHEEL_LOOP.D_W == pytest.approx(D_W, rel=0.03)


def test_default_loops_are_stable_with_every_flexible_mode_damped():
    poles = closed_loop_poles(rb.BoomModel(rb.nominal()), DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP)
    assert max(p.value.real for p in poles) < 0
    flexible = [p for p in poles if p.label.startswith("flexible")]
    assert min(p.damping_ratio for p in flexible) > 0.003


# --- the closed loop and the broken loop ----------------------------------------------------------------
def test_closed_loop_signals_and_states(nominal4):
    sys = closed_loop(nominal4, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP)
    assert sys.input_labels == ["theta_c", "F_J", "T_D"]
    assert sys.output_labels == ["theta", "beta", "eps", "eps_dot", "delta", "omega_w", "T_B", "T_W"]
    n_plant = nominal4.linearize().nstates
    assert sys.nstates == n_plant + DEFAULT_GIMBAL_LOOP.pade_order + 2 + 2
    assert sys.state_labels[n_plant].startswith("rate_delay")
    assert sys.state_labels[-1].startswith("angle_filter")
    with pytest.raises(ParameterError, match="unknown closed-loop output 'thta'"):
        closed_loop(nominal4, outputs=["thta"])
    with pytest.raises(ParameterError, match="unknown closed-loop input"):
        closed_loop(nominal4, inputs=["T_B"], outputs=["theta"])


def test_closed_loop_is_the_plant_with_the_control_law(nominal4):
    """Static loops: A_cl = A + B F C with T_B = K_B theta - D_B eps_dot, T_W = K_W (theta + eps - D_W w)."""
    g, w = GimbalLoop(K_B=2e-3, D_B=1.5), WheelLoop(K_W=1e-3, D_W=0.02)
    P = nominal4.linearize()
    F = np.zeros((4, 6))
    F[0, 0], F[0, 3] = g.K_B, -g.D_B
    F[1, 0], F[1, 2], F[1, 5] = w.K_W, w.K_W, -w.K_W * w.D_W
    sys = closed_loop(nominal4, g, w)
    np.testing.assert_allclose(sys.A, P.A + P.B @ F @ P.C, rtol=1e-13, atol=0)
    # theta_c enters as -K_B on T_B
    np.testing.assert_allclose(sys.B[:, 0], -g.K_B * P.B[:, 0], rtol=1e-13, atol=0)
    np.testing.assert_allclose(sys.D[6], [-g.K_B, 0, 0])


def _interconnected(blocks, inputs, outputs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # unused signals (the plant's other inputs) are intended
        return control.interconnect(blocks, inplist=list(inputs), outlist=list(outputs), inputs=list(inputs),
                                    outputs=list(outputs), check_unused=False)


@pytest.mark.parametrize("break_at", [None, "gimbal", "wheel"])
@pytest.mark.parametrize("exact_delay", [False, True])
def test_connect_is_control_interconnect(nominal4, break_at, exact_delay):
    """``loops.connect`` (closed form) against :func:`control.interconnect` (the joined system linearised
    numerically) on the default loops' blocks: the same signals, the same state names, the same zero
    pattern, and every entry within ``16 eps`` of the sum of the magnitudes of the products it is made of
    (``|A| + |B| |M| |L| |C|``, ``|L| = (I - |D| |M|)^-1``, the chains being at most sensor, delay, filter,
    gain and plant long: each product and sum rounds once, python-control's finite difference twice more
    per entry)."""
    g, w = DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP
    blocks = loops._blocks(nominal4, g, w, break_at=break_at, exact_delay=exact_delay)
    if break_at:
        inputs, outputs = (["T_B"], ["L_gimbal"]) if break_at == "gimbal" else (["T_W"], ["L_wheel"])
    else:
        inputs = [*CLOSED_LOOP_INPUTS, *(["eps_dot_delayed"] if exact_delay else [])]
        outputs = [*CLOSED_LOOP_OUTPUTS, *(s for s in INTERNAL_SIGNALS if not (exact_delay and s == "eps_dot_delayed"))]
    ours, theirs = loops.connect(blocks, inputs, outputs, "joined"), _interconnected(blocks, inputs, outputs)
    assert ours.state_labels == theirs.state_labels
    assert (ours.input_labels, ours.output_labels) == (theirs.input_labels, theirs.output_labels)
    absolute = [scipy.linalg.block_diag(*[np.abs(getattr(b, m)) for b in blocks]) for m in "ABCD"]
    produced = [s for b in blocks for s in b.output_labels]
    consumed = [s for b in blocks for s in b.input_labels]
    M = np.array([[float(s == t) for t in produced] for s in consumed])
    N = np.array([[float(s == r) for r in inputs] for s in consumed])
    A, B, C, D = absolute
    L = np.linalg.inv(np.eye(len(produced)) - D @ M)  # nilpotent D M (no algebraic loop): entries >= 0
    pick = [produced.index(s) for s in outputs]
    scales = {"A": A + B @ M @ L @ C, "B": B @ (M @ L @ D @ N + N), "C": (L @ C)[pick], "D": (L @ D @ N)[pick]}
    for m, scale in scales.items():
        a, b = getattr(ours, m), getattr(theirs, m)
        assert np.array_equal(a == 0, b == 0), m
        assert np.all(np.abs(a - b) <= 16 * np.finfo(float).eps * scale), m


def test_all_gains_zero_gives_the_open_loop_poles(nominal4):
    """Zero gains: the plant's poles and the controller blocks' own (Pade, filters), nothing else."""
    g, w = loops.zero_gains(DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP)
    closed = closed_loop_poles(nominal4, g, w)
    expected = nominal4.poles() + loops.controller_poles(g, w)
    assert sorted(p.label for p in closed) == sorted(p.label for p in expected)
    for label in {p.label for p in expected}:
        a = np.sort_complex(np.array([p.value for p in closed if p.label == label]))
        b = np.sort_complex(np.array([p.value for p in expected if p.label == label]))
        np.testing.assert_allclose(a, b, rtol=1e-8, atol=1e-12)


def test_loop_transfer_closes_into_the_closed_loop(nominal4):
    """feedback(L, 1) (negative feedback) has the closed loop's poles, for either loop broken."""
    g, w = DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP
    reference = np.sort_complex(np.linalg.eigvals(closed_loop(nominal4, g, w).A))
    for loop in ("gimbal", "wheel"):
        L = loop_transfer(nominal4, loop, g, w)
        assert L.ninputs == 1 and L.noutputs == 1
        assert L.output_labels == [f"L_{loop}"]
        poles = np.sort_complex(control.poles(control.feedback(L, 1)))
        scale = np.maximum(np.abs(reference), 1e-3)
        assert np.max(np.abs(poles - reference) / scale) < 1e-7


def test_gimbal_loop_transfer_is_positive_real_at_low_frequency(free4):
    """The rate loop alone: L = D_B eps_dot / T_B, positive real below the first antiresonance (collocated),
    so negative feedback of L damps."""
    L = loop_transfer(free4, "gimbal", GimbalLoop(K_B=0.0, D_B=2.0))
    for w in (1e-5, 1e-4, 1e-3):
        assert evaluate(L, 1j * w).real > 0


# --- the Pade delay ------------------------------------------------------------------------------------
@pytest.mark.parametrize("order", range(1, 11))
@pytest.mark.parametrize("delay", [0.1, 1.0, 7.0])
def test_pade_delay_is_all_pass_and_within_its_band(order, delay):
    """|P(jw)| = 1, and |P(jw) - exp(-jw tau)| stays below the classical remainder
    (n!)^2 / ((2n)! (2n+1)!) (w tau)^(2n+1) for w tau up to 2n (where it exceeds round-off)."""
    A, B, C, D = pade_delay(delay, order)
    sys = control.ss(A, B, C, D)
    x = np.linspace(0.01, 2 * order, 300)
    P = np.array([evaluate(sys, 1j * xk / delay) for xk in x])
    np.testing.assert_allclose(np.abs(P), 1.0, atol=1e-12)
    err = np.abs(P - np.exp(-1j * x))
    n = order
    bound = math.factorial(n) ** 2 / (math.factorial(2 * n) * math.factorial(2 * n + 1)) * x ** (2 * n + 1)
    assert np.all(err <= bound * (1 + 1e-6) + 1e-12)
    # and it is a delay: the phase slope at low frequency is -tau
    w = 1e-3 / delay
    assert np.angle(evaluate(sys, 1j * w)) / w == pytest.approx(-delay, rel=1e-6)


def test_pade_delay_in_the_closed_loop(free4):
    """eps_dot_delayed / eps_dot inside the closed loop is the Pade block (and the order is honoured)."""
    g = GimbalLoop(K_B=0.0, D_B=0.0, delay=0.5, pade_order=6)
    sys = closed_loop(free4, g, None, inputs=["T_D"], outputs=["eps_dot", "eps_dot_delayed"])
    block = control.ss(*pade_delay(0.5, 6))
    for w in (0.05, 0.5, 5.0):
        ratio = evaluate(sys, 1j * w, 1, 0) / evaluate(sys, 1j * w, 0, 0)
        assert ratio == pytest.approx(evaluate(block, 1j * w), rel=1e-9)


def test_pade_order_and_delay_are_checked():
    with pytest.raises(ParameterError, match="pade_order"):
        GimbalLoop(K_B=0, D_B=0, pade_order=11)
    with pytest.raises(ParameterError, match="delay must be zero or positive"):
        GimbalLoop(K_B=0, D_B=0, delay=-0.1)
    with pytest.raises(ParameterError, match="lowpass_order"):
        RollOff(lowpass_frequency=1.0, lowpass_order=3)


def test_roll_off_filters():
    """Low-pass: unit DC gain, -3 dB and -90 deg (order 2) at the corner; notch: zero depth ratio
    zeta_z / zeta_p at its frequency, unity far away."""
    wc, wn = 2.0, 5.0
    lp = RollOff(lowpass_frequency=wc, lowpass_order=2)
    F = lp.frequency_response([1e-6, wc, 1e3 * wc])
    assert abs(F[0]) == pytest.approx(1.0, abs=1e-9)
    assert abs(F[1]) == pytest.approx(1 / math.sqrt(2), rel=1e-12)
    assert np.angle(F[1]) == pytest.approx(-math.pi / 2, rel=1e-12)
    assert abs(F[2]) == pytest.approx(1e-6, rel=1e-3)
    lp1 = RollOff(lowpass_frequency=wc, lowpass_order=1).frequency_response([wc])
    assert np.angle(lp1[0]) == pytest.approx(-math.pi / 4, rel=1e-12)
    notch = RollOff(notches=(Notch(wn, 0.01, 0.5),)).frequency_response([wn, 1e-4, 1e4])
    assert abs(notch[0]) == pytest.approx(0.02, rel=1e-9)
    np.testing.assert_allclose(np.abs(notch[1:]), 1.0, atol=1e-4)


# --- simulation with the exact delay ---------------------------------------------------------------------
def test_simulation_without_delay_matches_forced_response(nominal4):
    g = dataclasses.replace(DEFAULT_GIMBAL_LOOP, delay=0.0)
    t = np.linspace(0.0, 3000.0, 301)
    ours = response.simulate(nominal4, t, g, DEFAULT_WHEEL_LOOP, inputs={"theta_c": 1e-3})
    theirs = control.forced_response(closed_loop(nominal4, g, DEFAULT_WHEEL_LOOP), t, [1e-3 * np.ones_like(t),
                                     0 * t, 0 * t])
    scale = np.max(np.abs(theirs.outputs), axis=1, keepdims=True)
    assert np.max(np.abs(ours.outputs - theirs.outputs) / scale) < 1e-8
    assert ours.outputs[0, -1] == pytest.approx(1e-3, rel=0.05)  # the attitude follows the command


def test_simulation_delays_the_rate_exactly(free4):
    """Rate loop alone, no filter: T_B(t) = -D_B eps_dot(t - tau) at every sample."""
    g = GimbalLoop(K_B=0.0, D_B=0.5, delay=2.0)
    t = np.arange(0.0, 200.0, 0.5)
    r = response.simulate(free4, t, g, None, inputs={"T_D": np.where(t < 20, 1e-3, 0.0)},
                       outputs=["eps_dot", "T_B"])
    m = 4  # 2 s / 0.5 s
    np.testing.assert_allclose(r.outputs[1, m:], -0.5 * r.outputs[0, :-m], rtol=0, atol=1e-14)
    np.testing.assert_allclose(r.outputs[1, :m], 0.0, atol=0)


def test_simulation_with_delay_matches_the_pade_loop(nominal4):
    """Default loops (0.1 s delay): the delay is short against every mode that the filtered loop
    excites, so exact and Pade responses agree closely."""
    t = np.linspace(0.0, 2000.0, 2001)
    g, w = DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP
    exact = response.simulate(nominal4, t, g, w, inputs={"theta_c": 1e-3}, outputs=["theta", "eps"])
    pade = control.forced_response(closed_loop(nominal4, g, w, outputs=["theta", "eps"]), t,
                                   [1e-3 * np.ones_like(t), 0 * t, 0 * t])
    assert np.max(np.abs(exact.outputs - pade.outputs)) < 2e-4 * np.max(np.abs(pade.outputs))


def _method_of_steps(model, g, w, amplitude, T):
    """The delay-differential loop solved independently: DOP853 one delay interval at a time, the delayed
    rate read from the previous interval's dense output (the method of steps); returns t -> outputs."""
    from scipy.integrate import solve_ivp

    sys = closed_loop(model, g, w, inputs=[*CLOSED_LOOP_INPUTS, "eps_dot_delayed"], outputs=list(CLOSED_LOOP_OUTPUTS),
                      delay_input=True)
    A, B, C, D = sys.A, sys.B, sys.C, sys.D
    row = C[list(CLOSED_LOOP_OUTPUTS).index("eps_dot")]
    tau, z, pieces = g.delay, np.zeros(A.shape[0]), []
    for i in range(round(T / tau)):
        past = pieces[-1] if pieces else None

        def rhs(t, x, past=past):
            v = row @ past(t - tau) if past is not None else 0.0
            return A @ x + B[:, 0] * amplitude + B[:, 3] * v

        sol = solve_ivp(rhs, (i * tau, (i + 1) * tau), z, method="DOP853", rtol=1e-12, atol=1e-20, dense_output=True)
        pieces.append(sol.sol)
        z = sol.y[:, -1]
    return lambda t: C @ pieces[min(int(t / tau), len(pieces) - 1)](t) + D[:, 0] * amplitude


def test_simulation_with_delay_against_the_method_of_steps():
    """The delayed rate as the loop's own state one delay back is exact at any step: one step per delay
    (h = 0.1 s) against an independent DDE solution (DOP853 per delay interval, rtol 1e-12), the default
    16-mode model, where holding the delayed rate between samples instead is 2e-3 off at this step.
    Bound: the scheme's one hold is the rate two delays back into the rate filter (O(h^2); 2.5e-9 of the
    response over 2000 s at this step, docs/performance.md); 1e-7 leaves 40x for it and the reference."""
    model = rb.BoomModel(rb.nominal(), n_modes=16, basis="cantilever-tip")
    g, w, T = DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP, 20.0
    t = np.linspace(0.0, T, 41)
    ours = response.simulate(model, t, g, w, inputs={"theta_c": 1e-3}, steps_per_delay=1).outputs
    exact = _method_of_steps(model, g, w, 1e-3, T)
    ref = np.array([exact(ti) for ti in t]).T
    scale = np.max(np.abs(ref), axis=1, keepdims=True)
    assert np.max(np.abs(ours - ref) / scale) < 1e-7


def test_simulation_checks_its_inputs(nominal4):
    g = dataclasses.replace(DEFAULT_GIMBAL_LOOP, delay=0.3)
    with pytest.raises(ParameterError, match="commensurate"):
        response.simulate(nominal4, np.linspace(0, 10, 11) * math.pi, g)
    with pytest.raises(ParameterError, match="uniformly"):
        response.simulate(nominal4, [0.0, 1.0, 3.0], g)
    with pytest.raises(ParameterError, match="unknown input 'T_B'"):
        response.simulate(nominal4, np.linspace(0, 3, 11), g, inputs={"T_B": 1.0})


# --- collocated rate feedback: a property -------------------------------------------------------------
@settings(max_examples=60, deadline=None)
@given(
    D_B=st.floats(1e-3, 1e2),
    tip=st.floats(0.5, 20.0),
    length=st.floats(20.0, 80.0),
    inertia=st.floats(500.0, 2e4),
    zeta=st.floats(0.0, 0.02),
    n_modes=st.integers(2, 6),
    basis=st.sampled_from(["pin-free", "cantilever", "pin-free-tip", "cantilever-tip"]),
)
def test_collocated_rate_feedback_keeps_every_mode_stable(D_B, tip, length, inertia, zeta, n_modes, basis):
    """Rate feedback alone (no delay, no filter, wheel free, orbit off) on any valid plant.

    "Stable" here: every pole continued from a flexible mode lies in the open left half-plane (with
    zero structural damping too: the feedback alone damps them); of the five poles at the origin
    (wheel, two rigid pairs), four stay there exactly -- the free wheel's speed, the conserved angular
    momentum and the boom angle, which nothing feeds back -- and are neutral, not unstable, and the
    fifth (the vehicle-boom relative rate) moves into the left half-plane (a real pole, until it meets
    an overdamped flexible branch).
    """
    c = rb.nominal()
    config = dataclasses.replace(
        c, tip=TipMass(tip), boom=dataclasses.replace(c.boom, length=length), orbit=Orbit(0.0),
        vehicle=dataclasses.replace(c.vehicle, pitch_inertia=inertia), damping=Damping(zeta),
    )
    model = rb.BoomModel(config, n_modes=n_modes, basis=basis)
    poles = closed_loop_poles(model, GimbalLoop(K_B=0.0, D_B=D_B), None)
    flexible = [p for p in poles if p.label.startswith("flexible")]
    assert len(flexible) == 2 * n_modes
    assert all(p.value.real < -1e-9 * abs(p.value) for p in flexible)
    rigid = [p for p in poles if p.label in ("rigid", "wheel")]
    scale = max(abs(p.value) for p in poles)
    at_origin = [p for p in rigid if abs(p.value) <= 1e-10 * scale]
    moved = [p for p in rigid if abs(p.value) > 1e-10 * scale]
    assert len(at_origin) == 4 and len(moved) == 1
    assert moved[0].value.real < 0


# --- configuration ---------------------------------------------------------------------------------------
CONFIG = """
[tip]
mass = "0.5 slug"

[gimbal_loop]
K_B = "5e-3 N*m/rad"
D_B = "4 N*m*s"
delay = "200 ms"
pade_order = 6
lowpass_frequency = "2e-3 Hz"
lowpass_order = 1
notch_frequency = ["0.0136 Hz", "0.054 Hz"]
notch_zero_damping = 0.05
notch_pole_damping = [0.5, 0.4]

[wheel_loop]
K_W = 1e-3
D_W = "0.02 s"
"""


def write(tmp_path, text, name="loops.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_loop_tables_load(tmp_path):
    path = write(tmp_path, CONFIG.replace('"200 ms"', '"0.2 s"'))
    gimbal, wheel = load_loops(path)
    assert gimbal.K_B == 5e-3 and gimbal.D_B == 4.0 and gimbal.delay == pytest.approx(0.2)
    assert gimbal.pade_order == 6
    assert gimbal.roll_off.lowpass_frequency == pytest.approx(HZ * 2e-3)
    assert gimbal.roll_off.lowpass_order == 1
    assert [n.frequency for n in gimbal.roll_off.notches] == pytest.approx([HZ * 0.0136, HZ * 0.054])
    assert [n.zero_damping for n in gimbal.roll_off.notches] == [0.05, 0.05]
    assert [n.pole_damping for n in gimbal.roll_off.notches] == [0.5, 0.4]
    assert wheel.K_W == 1e-3 and wheel.D_W == 0.02
    assert wheel.roll_off == DEFAULT_WHEEL_LOOP.roll_off  # not given: the default's
    assert load_config(path).tip.mass == pytest.approx(0.5 * 14.593902937206364)  # the plant loader agrees


def test_missing_tables_give_the_defaults(tmp_path):
    assert load_loops(write(tmp_path, "[tip]\nmass = 6.0\n")) == (DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP)
    assert load_loops(None) == (DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP)


@pytest.mark.parametrize(
    ("table", "line", "message"),
    [
        ("gimbal_loop", 'K_B = "5 N*m*s"', r"K_B = '5 N\*m\*s'.*expected a torque"),
        ("gimbal_loop", 'D_B = "4 N*m"', r"D_B = '4 N\*m'.*expected .*torque times time"),
        ("gimbal_loop", 'delay = "-1 s"', r"\[gimbal_loop\] delay = '-1 s': gimbal_loop.delay must be zero or"),
        ("gimbal_loop", "pade_order = 2.5", r"pade_order = 2.5: expected an integer"),
        ("gimbal_loop", "pade_order = 12", r"pade_order must be an integer from 1 to 10"),
        ("gimbal_loop", "gain = 1", r"unknown key 'gain' in \[gimbal_loop\]; accepted keys: K_B, D_B"),
        ("gimbal_loop", 'lowpass_frequency = "1 s"', r"lowpass_frequency = '1 s'.*angular rate"),
        ("gimbal_loop", "notch_zero_damping = 0.1", r"notch damping without notch_frequency"),
        ("gimbal_loop", 'notch_frequency = ["1 Hz", "2 Hz"]\nnotch_pole_damping = [0.1, 0.2, 0.3]',
         r"gives 3 values for 2 notch frequencies"),
        ("wheel_loop", 'D_W = "1 N"', r"\[wheel_loop\] D_W = '1 N'.*expected a time"),
        ("wheel_loop", "K_B = 1", r"unknown key 'K_B' in \[wheel_loop\]"),
        ("wheel_loop", "K_W = true", r"K_W = True: expected a torque"),
    ],
)
def test_bad_loop_tables_name_file_key_and_value(tmp_path, table, line, message):
    path = write(tmp_path, f"[{table}]\n{line}\n")
    with pytest.raises(ConfigError, match=message) as info:
        load_loops(path)
    assert str(path) in str(info.value)


def test_loop_table_must_be_a_table(tmp_path):
    with pytest.raises(ConfigError, match=r"\[gimbal_loop\] must be a table"):
        loops_from_dict({"gimbal_loop": 3}, source="x.toml")


@pytest.mark.parametrize("roll_off", [
    None,
    RollOff(),
    RollOff(lowpass_frequency=2 * math.pi * 1e-3, lowpass_order=1),
    RollOff(lowpass_frequency=2 * math.pi * 1e-3, notches=(Notch(0.0856, 0.01, 0.5), Notch(0.34, 0.02, 0.3))),
    RollOff(notches=(Notch(0.0856),)),
])
def test_loops_written_as_tables_read_back_the_same(tmp_path, roll_off):
    """loops_toml is the inverse of load_loops for every filter the format can hold (no low-pass, notches);
    a loop without a filter reads back without one, not with the default loop's low-pass."""
    gimbal = GimbalLoop(K_B=2.1852414786521e-3, D_B=1.9169497448390933, delay=0.25, pade_order=3, roll_off=roll_off)
    wheel = WheelLoop(K_W=1.1437466560780957e-3, D_W=0.019484198664363697, roll_off=roll_off)
    path = tmp_path / "loops.toml"
    path.write_text(loops_toml(gimbal, wheel))

    def essence(loop):
        f = loop.roll_off if loop.roll_off is not None and loop.roll_off.n_states else None
        filt = None if f is None else (f.lowpass_frequency, f.lowpass_order if f.lowpass_frequency else None,
                                       tuple(dataclasses.astuple(n) for n in f.notches))
        return dataclasses.replace(loop, roll_off=None), filt

    assert [essence(x) for x in load_loops(path)] == [essence(gimbal), essence(wheel)]
