"""Coaxial, differentially spinning bodies (reactionboom.coaxial): textbook anchors, invariants."""

from __future__ import annotations

import dataclasses
import math

import control
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from reactionboom.coaxial import (
    CoaxialCluster,
    SpinningBody,
    body_frame_model,
    construction_data,
    default_t_end,
    example_clusters,
    graphical_construction,
    inertial_model,
    linear_response,
    linearisation_error,
    reaction_torque_data,
    simulate_linear,
    simulate_nonlinear,
    spin_axis_cases_data,
    spin_axis_path,
)
from reactionboom.errors import ParameterError

EXAMPLES = example_clusters()


def _path_scale(response, t):
    return np.max(np.abs(response.complex_deviation(t)))


# --- single body: the classical torque-free rates ---------------------------------------------
@pytest.mark.parametrize("c, a, spin", [(2.0, 1.5, 10.0), (1.0, 3.0, 10.0), (0.4, 0.2, -7.0),
                                        (5.0, 5.0, 3.0)])
def test_single_body_nutation_rates_are_the_classical_ones(c, a, spin):
    # Kaplan, Modern Spacecraft Dynamics and Control (1976), torque-free symmetric body; Wie, Space
    # Vehicle Dynamics and Control (2008): body-frame rate (C - A) spin / A, inertial rate H / A.
    cluster = CoaxialCluster([SpinningBody(c, a, spin)])
    assert cluster.nutation_rate_body == pytest.approx((c - a) * spin / a, rel=1e-14, abs=1e-14)
    assert cluster.nutation_rate_inertial == pytest.approx(c * spin / a, rel=1e-14)
    assert cluster.spin_momentum == pytest.approx(c * spin, rel=1e-15)
    # The state-space models carry the same rates as eigenvalues.
    eig_b = np.sort(np.linalg.eigvals(body_frame_model(cluster).A).imag)
    lam_b = abs((c - a) * spin / a)
    assert eig_b == pytest.approx([-lam_b, lam_b], abs=1e-12)
    eig_i = np.sort(np.linalg.eigvals(inertial_model(cluster).A).imag)
    assert eig_i == pytest.approx(sorted([-abs(c * spin / a), 0, 0, abs(c * spin / a)]), abs=1e-12)


def test_nonlinear_free_motion_turns_at_the_classical_rates():
    # After the torque, a symmetric body's transverse rate turns at (C - A) spin / A in its axes
    # (exact, Euler's equations) and the axis cones about the angular momentum at |h| / A
    # (exact; Kaplan 1976, Wie 2008), at a constant cone angle.
    c, a, spin = 2.0, 1.5, 10.0
    cluster = CoaxialCluster([SpinningBody(c, a, spin)])
    dt = 0.3
    t = np.linspace(dt, dt + 3.0, 3001)
    nl = simulate_nonlinear(cluster, 2.0, dt, t)
    wx, wy = nl.rates_body
    phase = np.unwrap(np.angle(wx + 1j * wy))
    assert np.polyfit(t, phase, 1)[0] == pytest.approx((c - a) * spin / a, rel=1e-9)
    h = nl.momentum_inertial[0]
    hu = h / np.linalg.norm(h)
    z = nl.spin_axis
    cone = np.arccos(z @ hu)
    assert np.ptp(cone) < 1e-9 * cone[0]
    # Rotation of the axis about h: the angle of its component normal to h.
    e1 = np.cross(hu, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(hu, e1)
    angle = np.unwrap(np.arctan2(z @ e2, z @ e1))
    assert np.polyfit(t, angle, 1)[0] == pytest.approx(np.linalg.norm(h) / a, rel=1e-9)


# --- cluster bookkeeping ------------------------------------------------------------------------
def test_cluster_totals_and_rest_of_system():
    c = EXAMPLES["three bodies"]
    assert c.transverse_inertia == pytest.approx(2.0 + 3.0 + 1.0)
    assert c.spin_momentum == pytest.approx(20.0 + 10.0 - 5.0)
    assert c.torqued_spin_rate == 5.0
    assert c.rest_transverse_inertia == pytest.approx(3.0)
    assert c.rest_spin_momentum == pytest.approx(15.0)
    assert c.rest_spin_momentum + c.torqued_momentum == pytest.approx(c.spin_momentum)
    assert c.nutation_rate_body == pytest.approx(25.0 / 6.0 - 5.0)
    assert c.equivalent_axial_inertia == pytest.approx(5.0)


def test_equivalent_body_gives_the_same_linear_response():
    cluster = EXAMPLES["three bodies"]
    eq = cluster.equivalent_body()
    assert len(eq.bodies) == 1
    assert eq.transverse_inertia == cluster.transverse_inertia
    assert eq.spin_momentum == pytest.approx(cluster.spin_momentum, rel=1e-15)
    t = np.linspace(0.0, 8.0, 4001)
    r1, r2 = linear_response(cluster, 1.5, 2.0), linear_response(eq, 1.5, 2.0)
    scale = _path_scale(r1, t)
    diff = np.max(np.abs(r1.complex_deviation(t) - r2.complex_deviation(t)))
    assert diff < 1e-13 * scale
    w1, w2 = np.array(r1.rates_body(t)), np.array(r2.rates_body(t))
    assert np.max(np.abs(w1 - w2)) < 1e-13 * np.max(np.abs(w1))
    assert np.allclose(body_frame_model(cluster).A, body_frame_model(eq).A, rtol=1e-14, atol=0)
    assert np.allclose(inertial_model(cluster).A, inertial_model(eq).A, rtol=1e-14, atol=0)


def test_equivalent_body_that_is_no_rigid_body_is_refused():
    dual = EXAMPLES["dual spin"]  # C_eq = 34 kg m^2 > 2 A = 13 kg m^2
    assert dual.equivalent_axial_inertia == pytest.approx(34.0)
    with pytest.raises(ParameterError, match="transverse_inertia"):
        dual.equivalent_body()
    counter = EXAMPLES["counter-rotating rotor"]  # H < 0 with spin > 0: C_eq < 0
    assert counter.equivalent_axial_inertia < 0
    with pytest.raises(ParameterError, match="H / spin_torqued > 0"):
        counter.equivalent_body()
    still = CoaxialCluster([SpinningBody(1.0, 1.0, 0.0), SpinningBody(1.0, 1.0, 5.0)])
    assert still.equivalent_axial_inertia == math.inf


# --- closed form against python-control ----------------------------------------------------------
def test_body_frame_model_step_equals_closed_form_rates():
    cluster = EXAMPLES["dual spin"]
    dt, torque = 1.7, 0.8
    response = linear_response(cluster, torque, dt)
    t = np.linspace(0.0, dt, 1001)
    sim = control.forced_response(body_frame_model(cluster), timepts=t,
                                  inputs=np.vstack([np.full_like(t, torque), np.zeros_like(t)]))
    wx, wy = response.rates_body(t)
    assert sim.output_labels == ["w_x", "w_y"]
    assert np.max(np.abs(sim.outputs - np.vstack([wx, wy]))) < 1e-12 * np.max(np.abs(wx))


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_inertial_state_space_simulation_equals_closed_form(name):
    cluster = EXAMPLES[name]
    response = linear_response(cluster, 0.3, 1.1)
    t_end = default_t_end(cluster, 1.1)
    path = simulate_linear(cluster, 0.3, 1.1, t_end, points=20001)
    exact = response.complex_deviation(path.time)
    err = np.max(np.abs(path.dtheta + 1j * path.dmu - exact)) / np.max(np.abs(exact))
    # First-order-hold interpolation of the rotating input: error ~ (spin h)^2 / 12.
    assert err < 5e-7
    assert 1.1 in path.time


@pytest.mark.parametrize(
    "bodies",
    [
        [SpinningBody(1.0, 1.0, 4.0)],  # resonance: C = A, spin = H / A
        [SpinningBody(1.0, 2.0, 0.0), SpinningBody(1.0, 1.0, 6.0)],  # torqued body not spinning
        [SpinningBody(1.0, 2.0, 3.0), SpinningBody(1.0, 1.0, -3.0)],  # H = 0: no nutation
    ],
    ids=["resonance", "despun", "zero-momentum"],
)
def test_special_cases_match_the_state_space_model(bodies):
    cluster = CoaxialCluster(bodies)
    response = linear_response(cluster, 0.5, 1.0)
    path = simulate_linear(cluster, 0.5, 1.0, 3.0, points=20001)
    exact = response.complex_deviation(path.time)
    assert np.max(np.abs(path.dtheta + 1j * path.dmu - exact)) < 1e-6 * np.max(np.abs(exact))


def test_nutation_circle_after_the_torque_is_centred_on_the_momentum():
    response = linear_response(EXAMPLES["prolate body"], 0.4, 0.7)
    t = np.linspace(0.7, 5.0, 2001)
    centre, radius = response.nutation_circle
    d = response.complex_deviation(t)
    assert np.max(np.abs(np.abs(d - centre) - radius)) < 1e-14
    mx, my = response.momentum_direction(t)
    assert np.max(np.abs(mx + 1j * my - centre)) < 1e-15
    samples = np.max(np.abs(response.complex_deviation(np.linspace(0, 5.0, 20001))))
    assert samples <= response.max_deviation * (1 + 1e-12)
    assert samples > response.max_deviation * (1 - 1e-4)


# --- graphical method ------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_graphical_construction_equals_closed_form(name):
    response = linear_response(EXAMPLES[name], 0.25, 2.0)
    g = graphical_construction(response)
    t = np.linspace(0.0, 2.0, 5001)
    d = response.complex_deviation(t)
    assert np.max(np.abs(g.generating_point(t) - d)) < 1e-12 * np.max(np.abs(d))
    # The construction's own geometry: tangent circles, contact on both, a start from rest.
    gap = np.abs(g.rolling_centre(t) - g.centre)
    sense = 1.0 if g.kind == "epicycloid" else -1.0
    assert np.allclose(gap, g.fixed_circle_radius + sense * g.rolling_circle_radius, rtol=1e-13)
    assert np.allclose(np.abs(g.contact_point(t) - g.rolling_centre(t)), g.rolling_circle_radius)
    assert g.point_distance == pytest.approx(g.rolling_circle_radius, rel=1e-13)
    assert abs(g.centre) == pytest.approx(g.fixed_circle_radius, rel=1e-13)


def test_epicycloid_or_hypocycloid_by_sense_of_spin_and_momentum():
    kinds = {n: graphical_construction(linear_response(c, 0.1, 1.0)).kind
             for n, c in EXAMPLES.items()}
    assert kinds["counter-rotating rotor"] == "hypocycloid"  # spin > 0, H < 0
    assert all(k == "epicycloid" for n, k in kinds.items() if n != "counter-rotating rotor")
    oblate = graphical_construction(linear_response(EXAMPLES["oblate body"], 0.1, 1.0))
    prolate = graphical_construction(linear_response(EXAMPLES["prolate body"], 0.1, 1.0))
    # One body: R / r = |C - A| / min(A, C); the slower motion carries the rolling circle.
    assert oblate.carrier == "forced"
    assert oblate.fixed_circle_radius / oblate.rolling_circle_radius == pytest.approx(0.5 / 1.5)
    assert prolate.carrier == "nutation"
    assert prolate.fixed_circle_radius / prolate.rolling_circle_radius == pytest.approx(2.0 / 1.0)
    # R = |T| / (|H| spin) (the path of the momentum's direction).
    assert oblate.fixed_circle_radius == pytest.approx(0.1 / (20.0 * 10.0), rel=1e-14)


@st.composite
def clusters(draw):
    n = draw(st.integers(1, 4))
    bodies = []
    for _ in range(n):
        c = draw(st.floats(0.1, 10.0))
        a = c / 2 + draw(st.floats(0.0, 10.0))
        bodies.append(SpinningBody(c, a, draw(st.floats(-50.0, 50.0))))
    return CoaxialCluster(bodies, torqued=draw(st.integers(0, n - 1)))


@settings(max_examples=60, deadline=None)
@given(cluster=clusters(), torque=st.floats(-5.0, 5.0), dt=st.floats(0.1, 5.0))
def test_graphical_construction_equals_closed_form_for_any_cluster(cluster, torque, dt):
    s, lam = cluster.torqued_spin_rate, cluster.nutation_rate_inertial
    fast = max(abs(s), abs(lam))
    # Away from the undefined cases (zero rates, resonance), each motion turning visibly in dt.
    assume(abs(torque) > 1e-3 and min(abs(s), abs(lam), abs(s - lam)) > 1e-2 * fast)
    assume(min(abs(s), abs(lam)) * dt > 0.1)
    response = linear_response(cluster, torque, dt)
    g = graphical_construction(response)
    t = np.linspace(0.0, dt, 501)
    size = g.fixed_circle_radius + 2 * g.rolling_circle_radius + abs(g.centre)
    assert np.max(np.abs(g.generating_point(t) - response.complex_deviation(t))) < 1e-12 * size
    assert (g.kind == "epicycloid") == (s * cluster.spin_momentum > 0)


def test_graphical_method_undefined_cases_are_refused():
    for bodies, what in [
        ([SpinningBody(1.0, 2.0, 0.0), SpinningBody(1.0, 1.0, 6.0)], "spin_torqued = 0"),
        ([SpinningBody(1.0, 1.0, 4.0)], "H / A = 4"),
        ([SpinningBody(1.0, 2.0, 3.0), SpinningBody(1.0, 1.0, -3.0)], "H = 0"),
    ]:
        with pytest.raises(ParameterError, match=what):
            graphical_construction(linear_response(CoaxialCluster(bodies), 1.0, 1.0))


# --- reaction torques ------------------------------------------------------------------------
def test_reaction_torque_vanishes_for_one_body():
    r = linear_response(EXAMPLES["oblate body"], 1.0, 1.0)
    t = np.linspace(0.0, 3.0, 301)
    assert np.max(np.abs(np.array(r.reaction_torque(t)))) < 1e-15


def test_reaction_torque_is_the_static_share_for_a_fair_share_body():
    # H_k / A_k = H / A: no gyroscopic coupling between the torqued body and the rest.
    cluster = CoaxialCluster([SpinningBody(1.0, 2.0, 10.0), SpinningBody(2.0, 6.0, 15.0)])
    assert cluster.torqued_momentum / 2.0 == pytest.approx(cluster.spin_momentum / 8.0)
    r = linear_response(cluster, 2.0, 1.0)
    t = np.linspace(0.0, 0.99, 100)
    t_xr, t_yr = r.reaction_torque(t)
    assert np.allclose(t_xr, -(6.0 / 8.0) * 2.0, rtol=1e-12)
    assert np.max(np.abs(t_yr)) < 1e-13


def test_reaction_torque_satisfies_both_members_equations():
    # From the rates alone (finite differences): torqued body k and the rest obey Euler's law
    # in body k's axes with +T_R and -T_R.
    cluster = EXAMPLES["three bodies"]
    r = linear_response(cluster, 1.0, 3.0)
    k = cluster.torqued_body
    t, h = np.linspace(0.2, 2.8, 200), 1e-5
    wx, wy = r.rates_body(t)
    dwx = (r.rates_body(t + h)[0] - r.rates_body(t - h)[0]) / (2 * h)
    dwy = (r.rates_body(t + h)[1] - r.rates_body(t - h)[1]) / (2 * h)
    t_xr, t_yr = r.reaction_torque(t)
    s = cluster.torqued_spin_rate
    g_k = k.angular_momentum - k.transverse_inertia * s
    assert np.allclose(k.transverse_inertia * dwx + g_k * wy, 1.0 + t_xr, rtol=1e-7, atol=1e-8)
    assert np.allclose(k.transverse_inertia * dwy - g_k * wx, t_yr, rtol=1e-7, atol=1e-8)
    a_c = cluster.rest_transverse_inertia
    g_c = cluster.rest_spin_momentum - a_c * s
    assert np.allclose(a_c * dwx + g_c * wy, -t_xr, rtol=1e-7, atol=1e-8)
    assert np.allclose(a_c * dwy - g_c * wx, -t_yr, rtol=1e-7, atol=1e-8)
    assert np.max(np.abs(t_yr)) > 0.01  # the coupling is not trivially zero here


# --- nonlinear referee -------------------------------------------------------------------------
def test_linear_error_grows_as_the_square_of_the_deviation():
    table = linearisation_error(EXAMPLES["three bodies"], 1.0, deviations_deg=(1, 2, 5, 10, 20))
    assert 1.85 < table.exponent < 2.15
    assert np.all(np.diff(table.relative_error) > 0)
    assert table.relative_error[0] < 2e-3  # 1 deg
    assert 0.01 < table.at(10.0) < 0.2  # 10 deg: a few per cent to ~10 %, the paper's "or so"
    assert np.all(table.momentum_drift < 1e-9)
    # Torques scale linearly with the target deviation.
    assert table.torque / table.torque[0] == pytest.approx(table.deviation_deg, rel=1e-9)


def test_nonlinear_momentum_conserved_after_the_torque_and_axial_momentum_constant():
    cluster = EXAMPLES["counter-rotating rotor"]
    t = np.linspace(0.0, 6.0, 3001)
    nl = simulate_nonlinear(cluster, 3.0, 1.5, t)
    assert nl.momentum_drift < 1e-9
    assert np.max(np.abs(nl.momentum_body[:, 2] - cluster.spin_momentum)) < 1e-12
    assert np.max(np.abs(np.linalg.norm(nl.quaternion, axis=1) - 1.0)) < 1e-9
    # The torque did change the momentum (so conservation is not vacuous).
    h = nl.momentum_inertial
    assert np.linalg.norm(h[-1, :2]) > 1.0
    # The impulse of the rotating torque: h_N(dt) - h_N(0) ~ T (exp(i s dt) - 1) / (i s).
    s, dt = cluster.torqued_spin_rate, 1.5
    impulse = 3.0 * (np.exp(1j * s * dt) - 1) / (1j * s)
    i_dt = np.searchsorted(t, dt)
    assert h[i_dt, 0] + 1j * h[i_dt, 1] == pytest.approx(impulse, rel=0.05)


def test_nonlinear_matches_linear_at_small_deviation():
    cluster = EXAMPLES["dual spin"]
    r = linear_response(cluster, 1e-3, 1.0)
    t = np.linspace(0.0, 4.0, 801)
    nl = simulate_nonlinear(cluster, 1e-3, 1.0, t)
    lin = r.complex_deviation(t)
    assert np.max(np.abs(nl.dtheta + 1j * nl.dmu - lin)) < 1e-6 * np.max(np.abs(lin))
    wx, _wy = r.rates_body(t)
    nx, _ny = nl.rates_body
    assert np.max(np.abs(nx - wx)) < 1e-6 * np.max(np.abs(wx))


# --- plot data and plots -------------------------------------------------------------------------
def test_plot_data():
    response = linear_response(EXAMPLES["oblate body"], 0.1, 1.0)
    path = spin_axis_path(response)
    assert 1.0 in path.time and path.time[-1] == pytest.approx(default_t_end(response.cluster, 1.0))
    assert path.torque_on.sum() == np.count_nonzero(path.time < 1.0)
    snap = construction_data(response, snapshots=4)
    assert len(snap.times) == 4 and np.all((snap.times > 0) & (snap.times < 1.0))
    assert np.max(np.abs(snap.traced[-1] - (path.dtheta + 1j * path.dmu)[path.time == 1.0])) < 1e-15
    cases = spin_axis_cases_data({n: (c, 0.1, 1.0) for n, c in EXAMPLES.items()})
    assert [p.label for p in cases] == list(EXAMPLES)
    hist = reaction_torque_data(linear_response(EXAMPLES["three bodies"], 1.0, 1.0))
    assert hist.applied[0] == 1.0 and hist.applied[-1] == 0.0
    assert np.max(hist.magnitude) > 0
    with pytest.raises(ParameterError, match="cases"):
        spin_axis_cases_data({})


def test_plots_return_labelled_figures():
    from matplotlib.figure import Figure

    from reactionboom.plots import coaxial as plots

    response = linear_response(EXAMPLES["counter-rotating rotor"], 0.2, 2.0)
    path = spin_axis_path(response)
    fig = plots.graphical_method_plot(construction_data(response), path).figure
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    assert "deg" in ax.get_xlabel() and "deg" in ax.get_ylabel()
    assert "hypocycloid" in ax.get_title()
    fig = plots.spin_axis_cases_plot(spin_axis_cases_data(
        {n: (c, 0.1, 1.0) for n, c in EXAMPLES.items()})).figure
    assert len(fig.axes) == len(EXAMPLES)
    table = linearisation_error(EXAMPLES["oblate body"], 0.5, deviations_deg=(1, 4),
                                points=801)
    fig = plots.linearisation_error_plot(table).figure
    assert fig.axes[0].get_xscale() == "log" and "deg" in fig.axes[0].get_xlabel()
    nl = simulate_nonlinear(response.cluster, 0.2, 2.0, path.time)
    fig = plots.linear_nonlinear_plot(path, nl.path).figure
    assert len(fig.axes[0].lines) >= 4
    fig = plots.reaction_torque_plot(reaction_torque_data(response)).figure
    assert "N m" in fig.axes[0].get_ylabel() and "(s)" in fig.axes[0].get_xlabel()
    with pytest.raises(ParameterError, match=r"\.png"):
        plots.save_figure(fig, "figure.jpg")


# --- bad input -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "args, match",
    [
        ((-1.0, 1.0, 1.0), "axial_inertia C .* must be positive, got -1.0"),
        ((0.0, 1.0, 1.0), "axial_inertia C .* must be positive, got 0.0"),
        ((1.0, 0.0, 1.0), "transverse_inertia A .* must be positive"),
        ((1.0, -2.0, 1.0), "transverse_inertia A .* must be positive"),
        ((2.0, 0.9, 1.0), "at least half the axial inertia"),
        ((1.0, 1.0, float("nan")), "spin_rate .* must be finite"),
        (("1", 1.0, 1.0), "must be a real number"),
    ],
)
def test_bad_body_is_refused(args, match):
    with pytest.raises(ParameterError, match=match):
        SpinningBody(*args)


def test_flat_disc_limit_is_accepted():
    assert SpinningBody(2.0, 1.0, 3.0).transverse_inertia == 1.0


def test_bad_cluster_and_response_are_refused():
    b = SpinningBody(1.0, 1.0, 1.0)
    with pytest.raises(ParameterError, match="at least one"):
        CoaxialCluster([])
    with pytest.raises(ParameterError, match=r"bodies\[1\] must be a SpinningBody"):
        CoaxialCluster([b, (1.0, 1.0, 1.0)])
    with pytest.raises(ParameterError, match=r"0\.\.1 .*got 2"):
        CoaxialCluster([b, b], torqued=2)
    with pytest.raises(ParameterError, match="got -1"):
        CoaxialCluster([b, b], torqued=-1)
    with pytest.raises(ParameterError, match="integer"):
        CoaxialCluster([b], torqued=True)
    with pytest.raises(TypeError):
        CoaxialCluster([b], 0)  # torqued is keyword-only
    c = CoaxialCluster([b])
    with pytest.raises(ParameterError, match="duration"):
        linear_response(c, 1.0, 0.0)
    with pytest.raises(ParameterError, match="torque"):
        linear_response(c, float("inf"), 1.0)
    with pytest.raises(ParameterError, match="CoaxialCluster"):
        linear_response(b, 1.0, 1.0)
    with pytest.raises(ParameterError, match="timepts"):
        simulate_nonlinear(c, 1.0, 1.0, [0.0, 2.0, 1.0])
    with pytest.raises(ParameterError, match="deviations_deg"):
        linearisation_error(c, 1.0, deviations_deg=(5.0,))
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.torqued = 1  # frozen


def test_replace_sweeps_the_torqued_body():
    c = dataclasses.replace(EXAMPLES["three bodies"], torqued=0)
    assert c.torqued == 0 and c.torqued_spin_rate == 20.0


# --- validity of the linear model (issue 13, defect 6) ----------------------------------------------------
def test_linear_valid_flag_follows_the_stated_validity():
    from reactionboom.coaxial import LINEAR_VALIDITY_DEG

    cluster = CoaxialCluster([SpinningBody(2.0, 1.5, 10.0)])
    unit = math.degrees(linear_response(cluster, 1.0, 3.0).max_deviation)  # deg per N m (linear in T)
    below = linear_response(cluster, 0.99 * LINEAR_VALIDITY_DEG / unit, 3.0)
    above = linear_response(cluster, 1.01 * LINEAR_VALIDITY_DEG / unit, 3.0)
    assert below.linear_valid and below.validity_warning() is None
    assert not above.linear_valid
    assert not linear_response(cluster, -1.01 * LINEAR_VALIDITY_DEG / unit, 3.0).linear_valid  # either sign
    # the case: 1e6 N m for 3 s, a 2.3e6 deg "deviation"
    big = linear_response(cluster, 1e6, 3.0)
    assert not big.linear_valid
    text = big.validity_warning()
    assert "2.29e+06 deg" in text and "simulate_nonlinear" in text and "\n" not in text


def test_validity_limit_is_where_the_referee_disagrees_by_percent():
    # the stated bound beside LINEAR_VALIDITY_DEG: at 10 deg the linear error is a few per cent (< 20 %)
    from reactionboom.coaxial import LINEAR_VALIDITY_DEG

    table = linearisation_error(EXAMPLES["dual spin"], 1.0, deviations_deg=(1.0, LINEAR_VALIDITY_DEG))
    assert 0.005 < table.at(LINEAR_VALIDITY_DEG) < 0.2
