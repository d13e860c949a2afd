"""Time responses: the exact-propagation linear response, the nonlinear integrator (against
loops.simulate in its linear mode, against solve_ivp on the equations of motion, step halving), linear
against nonlinear for a small step and a large slew, the rate quantum, CSV, plots and ``reactionboom step``."""

from __future__ import annotations

import csv
import dataclasses
import json
import math

import matplotlib
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import reactionboom as rb
from reactionboom import loops, response
from reactionboom.cli import main
from reactionboom.errors import ParameterError
from reactionboom.limits import Limits
from reactionboom.loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP
from reactionboom.response import compare, linear_response, matching_linear, nonlinear_response

matplotlib.use("Agg")

G, W = DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP


@pytest.fixture(scope="module")
def model4():
    return rb.BoomModel(rb.nominal(), n_modes=4)


@pytest.fixture(scope="module")
def pinned4():
    """Pinned-free-with-tip modes: the relaxation converges in a few sweeps even for large slews."""
    return rb.BoomModel(rb.nominal(), n_modes=4, basis="pin-free-tip")


# --- linear ---------------------------------------------------------------------------------------------
def test_linear_step_settles_at_the_static_gain(model4):
    r = linear_response(model4, G, W, amplitude=1e-3, duration=3e5, points=3001)
    sys = loops.closed_loop(model4, G, W, inputs=["theta_c"], outputs=["theta"])
    dc = float((sys.C @ np.linalg.solve(-sys.A, sys.B) + sys.D)[0, 0])
    assert r.final("theta") == pytest.approx(1e-3 * dc, rel=1e-6)
    assert r["time"][0] == 0 and r["theta"][0] == 0
    assert r.operating_point["theta"] == pytest.approx(math.radians(-1.13), abs=2e-3)


def test_pulse_is_a_step_minus_a_delayed_step(model4):
    """Linearity, and the pulse's end handled exactly between samples."""
    on = 537.3
    pulse = linear_response(model4, G, W, kind="thrust", amplitude=1e-3, on_time=on, duration=6000, points=601)
    step = linear_response(model4, G, W, kind="thrust", amplitude=1e-3, on_time=1e9, duration=6000 + on,
                           points=60001)
    t = pulse.time
    for name in ("theta", "eps", "omega_w"):
        late = np.interp(t - on, step.time, step[name]) * (t >= on)
        want = np.interp(t, step.time, step[name]) - late
        assert np.allclose(pulse[name], want, atol=1e-6 * np.abs(want).max())


def test_exact_delay_and_pade_agree(model4):
    a = linear_response(model4, G, W, amplitude=1e-4, duration=300, points=301)
    b = linear_response(model4, G, W, amplitude=1e-4, duration=300, points=301, delay="exact")
    assert compare(a, b).relative_error["theta"] < 1e-4


@pytest.mark.parametrize("kind, on_time", [("disturbance", 1000.0), ("thrust", 600.0)])
def test_exact_delay_and_pade_agree_on_a_pulse(model4, kind, on_time):
    """A pulse ends abruptly on both paths (the exact one ramped it over an output step: 21 % off in delta,
    which the abrupt end excites).  Bound: the Pade [4/4] delay's error is 4e-8 (omega tau)^9, 1e-13 at the
    four-mode model's top mode, and the exact path's hold is O(1e-9) (docs/numerical-methods.md), so 1e-7."""
    kw = dict(kind=kind, duration=3000.0, points=301, on_time=on_time)
    a, b = linear_response(model4, G, W, **kw), linear_response(model4, G, W, delay="exact", **kw)
    for name in response.SIGNALS:
        assert np.max(np.abs(a[name] - b[name])) <= 1e-7 * np.max(np.abs(a[name])), name


def test_exact_delay_pulse_ends_at_the_nearest_internal_step(model4):
    """Off the internal steps (0.1 s, one a delay), a pulse ends at the step whose middle it passes, as the
    nonlinear response's: 604.97 s ends at 605.0 s, 604.93 s at 604.9 s -- the same arrays."""
    kw = dict(kind="thrust", duration=3000.0, points=301, delay="exact")
    for off, on in ((604.97, 605.0), (604.93, 604.9)):
        a, b = linear_response(model4, G, W, on_time=off, **kw), linear_response(model4, G, W, on_time=on, **kw)
        assert all(np.array_equal(a[n], b[n]) for n in response.SIGNALS)


# --- the nonlinear integrator -------------------------------------------------------------------------
def test_integrator_without_remainder_is_loops_simulate(model4):
    t = np.linspace(0, 200, 201)
    sim = response.simulate(model4, t, G, W, inputs={"theta_c": 1e-4}, outputs=list(response.SIGNALS),
                         steps_per_delay=1)
    loop = response._NonlinearLoop(model4, G, W, quantum=0.0, step=0.1)
    n = 2000
    w = response._excitation("attitude", 1e-4, None, loop.h, n)
    _, y, _, _ = loop.sweep(np.zeros(loop.n), w, np.zeros((n + 1, loop.nx)), 0, np.zeros(n + 1), 0.0)
    y = y[::10]
    assert np.max(np.abs(y - sim.outputs.T) / np.abs(sim.outputs).max(axis=1)) < 1e-10


def test_nonlinear_integrator_converges_at_second_order_up_to_one_step_a_delay():
    """With the delayed rate as the loop's own state (no hold of the delayed rate), the step's only error
    is the remainder's first-order hold: of order 2 at least from h = delay / 4 to h = delay (measured 2.8
    and 2.4), against the same integrator at delay / 16.  A 0.05 rad step, so that the errors (2.3e-7 to
    6.5e-9) stand well above the relaxation's floor (``rtol`` 1e-10 here; the default 1e-3 rad step's are
    6e-10, at that floor, since the foreshortening's velocity forces are complete).  Size, bound: the hold
    misses at most ``(omega h)^2 / 8`` of a component at ``omega <= omega_max`` (the fastest pole), of the
    remainder's whole effect on the motion (the nonlinear departure from the matching linear loop); a
    factor 4 for its components not sinusoidal.  Measured 2.3e-7 against the bound's 1.3e-6; holding the
    delayed rate instead gave 2.1e-5 for the 1e-3 rad step."""
    model = rb.BoomModel(rb.nominal(), n_modes=4, basis="cantilever-tip")
    kw = dict(duration=300.0, points=301, amplitude=0.05)
    kw["rtol"] = 1e-10  # tighter than the default, so that the errors below are the step's
    ref = nonlinear_response(model, G, W, step=G.delay / 16, **kw)

    def error(h):
        r = nonlinear_response(model, G, W, step=h, **kw)
        return max(float(np.max(np.abs(r[n] - ref[n])) / np.max(np.abs(ref[n]))) for n in response.SIGNALS)

    e1, e2, e4 = error(G.delay), error(G.delay / 2), error(G.delay / 4)
    assert e4 > 10 * 1e-10  # above the relaxation's floor: the orders below are the step's
    assert math.log2(e1 / e2) > 1.7 and math.log2(e2 / e4) > 1.7
    departure = max(compare(matching_linear(model, G, W, ref), ref).relative_error.values())
    w_max = max(p.natural_frequency for p in model.poles())
    assert e1 <= 4 * (w_max * G.delay) ** 2 / 8 * departure


def reference_slew(model, g, amp, T, times, *, gimbal_limit=math.inf, wheel_limit=math.inf):
    """The outputs (deviations) of an attitude step of ``amp`` by DOP853 on BoomDynamics.rhs plus the filters and
    control laws written out here (no delay: an ODE), the torques clipped to the limits (absolute)."""
    d = model.dynamics
    x0, u0 = model.equilibrium()
    nx = len(x0)
    Af, Bf, Cf, Df, _ = g.roll_off.state_space()
    Aw, Bw, Cw, Dw, _ = W.roll_off.state_space()
    y0 = d.outputs(x0)
    phi0 = y0[0] + y0[2]

    def rhs(t, s):
        x, xf, xw = s[:nx], s[nx : nx + 2], s[nx + 2 :]
        theta, _, eps, eps_dot, _, omega_w = d.outputs(x)
        rate = (Cf @ xf + Df[:, 0] * eps_dot)[0]
        phi = theta + eps - phi0
        angle = (Cw @ xw + Dw[:, 0] * phi)[0]
        T_B = np.clip(u0[0] + g.K_B * (theta - y0[0] - amp) - g.D_B * rate, -gimbal_limit, gimbal_limit)
        T_W = np.clip(u0[1] + W.K_W * (angle - W.D_W * (omega_w - y0[5])), -wheel_limit, wheel_limit)
        return np.concatenate([d.rhs(x, np.array([T_B, T_W, 0.0, 0.0])), Af @ xf + Bf[:, 0] * eps_dot,
                               Aw @ xw + Bw[:, 0] * phi])

    sol = solve_ivp(rhs, (0, T), np.concatenate([x0, np.zeros(4)]), method="DOP853", rtol=1e-11, atol=1e-14,
                    t_eval=times)
    return d.outputs(sol.y[:nx].T) - y0


def test_nonlinear_loop_against_solve_ivp_on_the_equations_of_motion():
    """No delay (an ODE): the exponential integrator against DOP853 on BoomDynamics.rhs plus the filters
    and control laws written out here, for a 10 deg slew."""
    model = rb.BoomModel(rb.nominal(), n_modes=2, basis="pin-free-tip")
    g = dataclasses.replace(G, delay=0.0)
    amp, T = math.radians(10), 300.0
    nl = nonlinear_response(model, g, W, amplitude=amp, duration=T, points=301, rtol=1e-12, step=0.05)
    Y = reference_slew(model, g, amp, T, nl.time)
    for i, name in enumerate(("theta", "beta", "eps", "eps_dot", "delta", "omega_w")):
        assert np.max(np.abs(Y[:, i] - nl[name])) <= 1e-7 * np.max(np.abs(Y[:, i])), name


def test_saturated_slew_against_solve_ivp():
    """The same with gimbal and wheel torque limits (reactionboom.limits), the saturation written out in the
    reference: to the same 1e-7 of the motion as unlimited (largest error seen 1.6e-8, on omega_w), far below
    the saturation's effect (more than the motion itself)."""
    model = rb.BoomModel(rb.nominal(), n_modes=2, basis="pin-free-tip")
    g = dataclasses.replace(G, delay=0.0)
    amp, T = math.radians(10), 300.0
    limits = Limits(gimbal_torque=2e-4, wheel_torque=2e-8)
    nl = nonlinear_response(model, g, W, amplitude=amp, duration=T, points=301, rtol=1e-12, step=0.05, limits=limits)
    free = nonlinear_response(model, g, W, amplitude=amp, duration=T, points=301, rtol=1e-12, step=0.05)
    assert nl.limits.hit("gimbal_torque").hit and nl.limits.hit("wheel_torque").hit
    Y = reference_slew(model, g, amp, T, nl.time, gimbal_limit=2e-4, wheel_limit=2e-8)
    for i, name in ((0, "theta"), (2, "eps"), (5, "omega_w")):
        size = np.max(np.abs(Y[:, i]))
        assert np.max(np.abs(free[name] - nl[name])) > 1e-2 * size, name
        assert np.max(np.abs(Y[:, i] - nl[name])) <= 1e-7 * size, name


def test_nonlinear_step_halving(pinned4):
    """The hold's error is second order in the step: halving it changes a slew by far less than the step."""
    a = nonlinear_response(pinned4, G, W, amplitude=math.radians(10), duration=600, points=61, step=0.1)
    b = nonlinear_response(pinned4, G, W, amplitude=math.radians(10), duration=600, points=61, step=0.05)
    assert compare(b, a).max_error["theta"] < 1e-6 * math.radians(10)


# --- linear against nonlinear ----------------------------------------------------------------------------
def test_small_step_nonlinear_agrees_with_linear(model4):
    """1e-4 rad step, quantum 0, exact delay both ways: the state's departure is far below the step."""
    nl = nonlinear_response(model4, G, W, amplitude=1e-4, duration=2000, points=201)
    lin = matching_linear(model4, G, W, nl)
    c = compare(lin, nl)
    assert c.attitude_error < 1e-3
    for name in ("theta", "eps", "omega_w", "T_B"):
        assert c.relative_error[name] < 1e-3, name
    # the Pade-delay linear response is the same to the delay approximation's accuracy
    assert compare(matching_linear(model4, G, W, nl, delay="pade"), lin).relative_error["theta"] < 1e-4


def test_large_slew_departs_through_the_gimbal_offset_geometry(pinned4):
    """30 deg: the nonlinear attitude departs from the linear one by ~0.5 % of the slew in transit; with
    the gimbal joint at the vehicle's mass centre the same slew stays linear to 1e-4 of it, so the
    departure is the offset's geometry (the vehicle-boom inertia coupling changes as the boom turns)."""
    amp = math.radians(30)
    nl = nonlinear_response(pinned4, G, W, amplitude=amp, duration=3000, points=301)
    c = compare(matching_linear(pinned4, G, W, nl), nl)
    assert 2e-3 < c.attitude_error < 2e-2
    cfg = rb.nominal()
    centred = rb.BoomModel(dataclasses.replace(cfg, vehicle=dataclasses.replace(cfg.vehicle, gimbal_offset=(0.0, 0.0))),
                           n_modes=4, basis="pin-free-tip")
    nl0 = nonlinear_response(centred, G, W, amplitude=amp, duration=3000, points=301)
    assert compare(matching_linear(centred, G, W, nl0), nl0).attitude_error < 1e-4


def _slew_departure(basis, n_modes):
    """A 30 deg slew's attitude departure from the same model's linear response over 100 s (of the slew)."""
    model = rb.BoomModel(rb.nominal(), n_modes=n_modes, basis=basis)
    nl = nonlinear_response(model, G, W, amplitude=math.radians(30), duration=100, points=201)
    return compare(matching_linear(model, G, W, nl), nl).attitude_error


def test_a_slews_departure_from_linear_is_converged_in_the_pin_free_tip_modes():
    """An answer that changes with the modal basis beyond its truncation error is a wrong term (docs/model.md,
    'Large motions in the cantilever bases'): in the pin-free-tip basis the slew's departure is the same with 4
    and 8 modes (measured 2.758e-6 of the slew with 4, 8 and 16 modes, within 0.05 %); 5 % allowed."""
    four, eight = _slew_departure("pin-free-tip", 4), _slew_departure("pin-free-tip", 8)
    assert 1e-6 < four < 1e-5  # the geometric departure exists: the comparison is not of two zeros
    assert abs(eight - four) <= 0.05 * four


def test_a_slews_departure_is_the_same_in_the_cantilever_tip_basis():
    # the same physics in another basis: measured with 2 and 4 cantilever-tip modes 1.8 % and 0.27 % off the
    # pin-free-tip departure; before the foreshortening's velocity forces were complete (they were left out at
    # second order in W, which these shapes make large in a slew) 9.3e-6 and 2.4e-5 against 2.7e-6, growing
    # with the modes.  5 % allowed.
    reference = _slew_departure("pin-free-tip", 4)
    for n in (2, 4):
        assert abs(_slew_departure("cantilever-tip", n) - reference) <= 0.05 * reference


def test_the_default_models_large_slew_runs_at_its_default_step():
    # The default model (16 cantilever-tip modes, mass matrix condition ~1e9): a 30 deg slew's sweeps contract
    # (by ~1e3 a sweep) to 1e-10..2e-9 of the outputs and stall there, above rtol (1e-10 then); they failed before
    # ROUND_OFF_LIMIT (at 12.5 ms, and at 6.25 ms once rounding changed).  Accepted at that floor, the departure
    # from the linear loop is the basis-independent one: within 5 % of 4 pin-free-tip modes' (measured 0.15 %),
    # as the other bases in the two tests above -- a wrong acceptance would show as a departure of its own.
    # (Whether a window stalls above rtol at all is rounding: the rule itself is tested below.)
    model = rb.BoomModel(rb.nominal())
    nl = nonlinear_response(model, G, W, amplitude=math.radians(30), duration=100, points=201)
    assert nl.step == response.default_step(model, G)
    reference = _slew_departure("pin-free-tip", 4)
    assert abs(compare(matching_linear(model, G, W, nl), nl).attitude_error - reference) <= 0.05 * reference


@pytest.mark.parametrize(("changes", "verdict"), [
    ([3e-2, 3e-6], "continue"),
    ([3e-2, 3e-6, 8e-11], "converged"),  # at most rtol
    # measured in the default model's 30 deg slew (windows of 160, 2 and 2 steps): contracted, then stalled
    ([7.3e-3, 3.5e-6, 1.8e-9, 1.1e-9], "floor"),
    ([7.5e-5, 1.7e-10, 1.6e-10], "floor"),
    ([3.9e-3, 1.6e-7, 4.0e-10, 1.1e-10, 1.5e-10], "floor"),
    ([3e-2, 3e-6, 1e-6], "continue"),  # shrinking by 3: still converging
    ([1e-4, 6e-5, 4e-5, 3e-5], "continue"),  # slow (0.6 a sweep), never contracted: not a floor
    ([1e-4, 6e-5, 4e-5, 5e-5], "diverging"),  # ... and growing
    ([3e-2, 3e-6, 2e-7, 1.9e-7], "continue"),  # a stall above 1e3 rtol is not taken for rounding
    ([3e-2, 3e-6, 2e-7, 2.1e-7], "diverging"),  # ... and growing
])
def test_the_relaxation_accepts_a_stall_only_after_a_contraction_and_below_its_limit(changes, verdict):
    assert response.relaxation_verdict(changes, 1e-10) == verdict


def test_a_relaxation_that_does_not_converge_is_refused():
    # a reversed attitude gain tumbles the craft; the sweeps stop converging (the windows halve down to 2 steps)
    # and the integrator says where, instead of returning a response
    model = rb.BoomModel(rb.nominal(), n_modes=2, basis="pin-free-tip")
    with pytest.raises(response.ConvergenceError, match=r"did not converge at t = [0-9.]+ s \(window 2 steps\)"):
        nonlinear_response(model, dataclasses.replace(G, K_B=-100 * G.K_B), W, amplitude=math.radians(30),
                           duration=2000, points=11)


def test_rate_quantum_removes_the_rate_damping_of_small_motions(pinned4):
    """A quantum larger than twice the gimbal rate reads zero: the attitude loop keeps K_B alone and
    rings (undamped by the rate term); a tiny quantum changes nothing."""
    lin_peak = linear_response(pinned4, G, W, amplitude=1e-4, duration=3000, points=301).peak("eps_dot")
    coarse = nonlinear_response(pinned4, G, W, amplitude=1e-4, duration=3000, points=301, quantum=4 * lin_peak)
    assert np.all(np.abs(coarse.absolute("eps_dot")) < 2 * lin_peak + 1)  # runs
    c = compare(matching_linear(pinned4, G, W, coarse), coarse)
    assert c.attitude_error > 0.3
    fine = nonlinear_response(pinned4, G, W, amplitude=1e-4, duration=3000, points=301, quantum=1e-6 * lin_peak)
    assert compare(matching_linear(pinned4, G, W, fine), fine).attitude_error < 1e-3


# --- results, CSV, plots -----------------------------------------------------------------------------
def test_response_csv_and_summary(tmp_path, model4):
    r = linear_response(model4, G, W, kind="disturbance", amplitude=1e-5, duration=1e4, points=11)
    path = r.to_csv(tmp_path / "r.csv")
    with path.open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["time_s", "theta_rad", "beta_rad", "eps_rad", "eps_dot_rad_s", "delta_m", "omega_w_rad_s",
                       "T_B_Nm", "T_W_Nm"]
    assert len(rows) == 12 and float(rows[-1][0]) == 1e4
    summary = json.loads(json.dumps(r.summary(), allow_nan=False))
    assert summary["omega_w_peak"] == pytest.approx(r.peak("omega_w"))


def test_response_arguments_are_checked(model4):
    with pytest.raises(ParameterError, match="kind"):
        linear_response(model4, G, W, kind="slew")
    with pytest.raises(ParameterError, match="points"):
        linear_response(model4, G, W, points=1)
    with pytest.raises(ParameterError, match="delay"):
        linear_response(model4, G, W, delay="none")
    with pytest.raises(ParameterError, match="quantum"):
        nonlinear_response(model4, G, W, quantum=-1.0, duration=10)


def test_response_plot_data_and_figure(model4):
    from reactionboom.plots.response import response_panels, response_plot

    lin = linear_response(model4, G, W, duration=2000, points=101)
    nl = nonlinear_response(model4, G, W, duration=2000, points=101)
    panels = response_panels([lin, nl])
    assert [p["signals"] for p in panels] == [("theta",), ("eps",), ("delta",), ("omega_w",), ("T_B", "T_W")]
    assert len(panels[-1]["lines"]) == 4 and panels[0]["time_unit"] == "min"
    fig = response_plot([lin, nl]).figure
    assert len(fig.axes) == 5
    assert fig.axes[-1].get_xlabel() == "time (min)"


# --- the command line --------------------------------------------------------------------------------
def test_cli_step_writes_csv_and_plot(tmp_path, capsys):
    out, table = tmp_path / "step.png", tmp_path / "step.csv"
    assert main(["step", "--duration", "2000", "--points", "101", "-o", str(out), "--csv", str(table)]) == 0
    text = capsys.readouterr().out
    assert "attitude step of 0.001" in text and "theta" in text
    assert out.stat().st_size > 1000
    assert table.read_text().splitlines()[0].startswith("time_s,theta_rad,")


def test_cli_step_nonlinear_json(capsys):
    argv = ["step", "--kind", "attitude", "--amplitude", "10 deg", "--duration", "300", "--points", "31",
            "--nonlinear", "--basis", "pin-free-tip", "--modes", "2", "--json"]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["nonlinear"] is True and data["amplitude"] == pytest.approx(math.radians(10))


@pytest.mark.parametrize("argv, message", [
    (["step", "--quantum", "1e-6"], "need --nonlinear"),
    (["step", "--kind", "thrust", "--amplitude", "1 N*m"], "--amplitude"),
    (["step", "--amplitude", "0"], "non-zero"),
    (["step", "-o", "plot.jpg"], ".png, .svg or .pdf"),
    (["step", "--duration", "-5"], "positive"),
])
def test_cli_step_bad_input_is_status_2(capsys, argv, message):
    assert main(argv) == 2
    assert message in capsys.readouterr().err


# --- reports --------------------------------------------------------------------------------------------
def test_report_is_the_step_command_text(capsys, model4):
    assert main(["step", "--modes", "4", "--duration", "2000", "--points", "101"]) == 0
    r = linear_response(model4, G, W, duration=2000, points=101)
    assert capsys.readouterr().out == r.report(model4) + "\n"
    lines = r.report().splitlines()
    assert len(lines) == 3 + len(response.SIGNALS) and "modes;" not in lines[0]
    assert lines[-1].startswith("attitude 2% settling time: ")
    d = linear_response(model4, G, W, kind="disturbance", duration=2000, points=11)
    assert len(d.report().splitlines()) == 2 + len(response.SIGNALS)  # no settling time but for an attitude step


def test_response_repr_is_one_short_line(model4):
    r = linear_response(model4, G, W, duration=2000, points=101)
    text = repr(r)
    assert "\n" not in text and len(text) < 140, text
    assert text.startswith("<Response attitude step of 0.001 rad, linear, 101 samples to 2000 s: theta peak ")
    assert f"{r.peak('theta'):.3g} rad" in text


def test_step_table_and_summary_report_the_signed_extreme(model4):
    """Issue 13, defect 7: the table's and the JSON's "peak" is the signed extreme, so that it reads
    with the signed "final" (an attitude step drives beta and omega_w negative)."""
    r = linear_response(model4, G, W, duration=2000, points=101)
    summary = r.summary()
    negative = []
    for n in response.SIGNALS:
        values = r[n]
        k = int(np.argmax(np.abs(values)))
        assert r.extreme(n) == values[k] and abs(r.extreme(n)) == r.peak(n)
        assert summary[f"{n}_peak"] == r.extreme(n)
        if values[k] < 0:
            negative.append(n)
    assert {"beta", "omega_w"} <= set(negative)
    rows = {line.split()[0]: line.split() for line in r.report().splitlines()[2:2 + len(response.SIGNALS)]}
    assert float(rows["beta"][2]) < 0  # printed to 6 significant digits:
    assert float(rows["beta"][2]) == pytest.approx(r.extreme("beta"), rel=1e-5)
