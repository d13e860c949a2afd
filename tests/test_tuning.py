"""Gain tuning: tuned designs meet their requirements (checked independently, and with the
reactionboom.testing helpers on the returned closed loop), for the nominal craft and variations; the
eigenvalue gain margin equals the frequency-domain one; infeasible requests are reported with the
requirement that fails; the tuners are deterministic; the tuned gains round-trip through a
configuration file; the ``tune`` command's exit statuses."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

import reactionboom as rb
from reactionboom import tuning
from reactionboom.cli import main
from reactionboom.config import load_loops
from reactionboom.errors import ParameterError
from reactionboom.frequency import freqresp
from reactionboom.loops import (
    DEFAULT_GIMBAL_LOOP,
    DEFAULT_WHEEL_LOOP,
    GimbalLoop,
    RollOff,
    closed_loop,
    loop_transfer,
)
from reactionboom.margins import margins
from reactionboom.params import Orbit, TipMass
from reactionboom.response import linear_response
from reactionboom.testing import assert_poles_within
from reactionboom.tuning import tune_gimbal_loop, tune_loops, tune_wheel_loop

#: One pytest-xdist worker runs this file (pyproject's --dist loadgroup): its module fixtures (the tuned
#: 4-mode loops) are built once, not once per worker.
pytestmark = pytest.mark.xdist_group("test_tuning")

HZ = 2 * math.pi


def model_of(n_modes=4, **changes):
    return rb.BoomModel(dataclasses.replace(rb.nominal(), **changes), n_modes=n_modes)


@pytest.fixture(scope="module")
def nominal4():
    return model_of()


@pytest.fixture(scope="module")
def gimbal4(nominal4):
    return tune_gimbal_loop(nominal4)


@pytest.fixture(scope="module")
def wheel4(nominal4):
    return tune_wheel_loop(nominal4)


def attitude_bandwidth_hz(sys) -> float:
    """-3 dB bandwidth of theta/theta_c by the toolbox's frequency response (an independent path)."""
    w = np.geomspace(1e-6, 1e-1, 4000)
    g = np.abs(freqresp(sys, w, input="theta_c", output="theta"))
    level = g[0] / math.sqrt(2)
    k = int(np.nonzero(g < level)[0][0])
    # log-linear interpolation between the grid points around the crossing
    x = np.interp(level, [g[k], g[k - 1]], [math.log(w[k]), math.log(w[k - 1])])
    return math.exp(x) / HZ


def flexible_eigenvalues(model, gimbal, wheel):
    """Closed-loop poles near the flexible resonances (independent of the tuner's labels)."""
    poles = np.linalg.eigvals(closed_loop(model, gimbal, wheel).A)
    res = model.resonances().flexible
    return poles[(np.abs(poles) > 0.5 * res[0]) & (np.abs(poles) < 1.5 * res[-1])]


# --- the gimbal loop --------------------------------------------------------------------------------
def test_tuned_gimbal_loop_meets_its_requirements(nominal4, gimbal4):
    r = gimbal4
    assert r.feasible and r.reason == ""
    assert {q.name for q in r.requirements} >= {"bandwidth_hz", "rigid_damping", "min_gain_margin",
                                                "min_flexible_damping", "stability", "delay"}
    assert isinstance(r.loop, GimbalLoop) and r.loop.delay == tuning.DEFAULT_DELAY
    # the testing helpers on the returned result (its groups) and closed loop
    assert_poles_within(r, min_damping=tuning.DEFAULT_RIGID_DAMPING, only="attitude")
    assert_poles_within(r, min_damping=tuning.DEFAULT_MIN_FLEXIBLE_DAMPING, only="flexible")
    assert_poles_within(r.closed_loop, max_real_part=0.0)
    # the bandwidth by an independent frequency response of the returned closed loop
    assert attitude_bandwidth_hz(r.closed_loop) == pytest.approx(tuning.DEFAULT_BANDWIDTH_HZ, rel=2e-3)


def test_gain_margin_is_where_a_flexible_mode_crosses(nominal4, gimbal4):
    """Scaling the tuned gimbal gains by just under the reported margin keeps every flexible pole stable;
    just over it, one crosses (eigenvalues of the closed loop built with scaled gains)."""
    g, w = gimbal4.gimbal, gimbal4.wheel
    margin = gimbal4.requirement("min_gain_margin").achieved
    assert margin >= tuning.DEFAULT_MIN_GAIN_MARGIN

    def scaled(k):
        return dataclasses.replace(g, K_B=k * g.K_B, D_B=k * g.D_B)

    assert np.all(flexible_eigenvalues(nominal4, scaled(0.995 * margin), w).real < 0)
    assert np.any(flexible_eigenvalues(nominal4, scaled(1.005 * margin), w).real > 0)


def test_eigenvalue_margin_equals_the_frequency_domain_gain_margin(nominal4, gimbal4):
    """At the crossing s = j w_c of a flexible mode, k L(j w_c) = -1: the loop transfer there is real,
    negative, of magnitude 1 / margin (python-control's frequency response of the loop transfer)."""
    L = loop_transfer(nominal4, "gimbal", gimbal4.gimbal, gimbal4.wheel)
    checked = 0
    for m in gimbal4.margins:
        if not math.isfinite(m.crossing_hz) or m.margin > 100:
            continue
        w = np.linspace(0.998, 1.002, 4001) * HZ * m.crossing_hz
        Lw = freqresp(L, w)[0, 0]
        k = np.argmin(np.abs(Lw.imag) + 1e3 * (Lw.real > 0))
        assert Lw[k].real < 0
        assert 1 / abs(Lw[k]) == pytest.approx(m.margin, rel=2e-3)
        checked += 1
    assert checked >= 1


def test_gimbal_tuning_is_deterministic(nominal4, gimbal4):
    again = tune_gimbal_loop(nominal4)
    assert again.gimbal == gimbal4.gimbal


def test_kept_and_absent_roll_off(nominal4):
    kept = RollOff(lowpass_frequency=HZ * 1e-3, lowpass_order=2)
    r = tune_gimbal_loop(nominal4, roll_off=kept, diagnose=False)
    assert r.gimbal.roll_off == kept and r.feasible
    r = tune_gimbal_loop(nominal4, roll_off=None, diagnose=False)
    assert r.gimbal.roll_off is None
    assert r.requirement("bandwidth_hz").met


def test_settling_time_requirement(nominal4):
    r = tune_gimbal_loop(nominal4, settling_time=8000.0, diagnose=False)
    req = r.requirement("settling_time")
    assert r.feasible and req.achieved <= 8000.0 * 1.01 and req.achieved > 0.9 * 8000.0
    # the definition: ln(50) over the least decay rate of the attitude group
    sigma = min(-p.value.real for p in r.group("attitude") if abs(p.value) > 0)
    assert req.achieved == pytest.approx(math.log(50) / sigma, rel=1e-9)


def test_gimbal_loop_alone_and_with_the_orbit_off():
    r = tune_gimbal_loop(model_of(), wheel=None, diagnose=False)
    assert r.feasible and r.wheel is None
    assert_poles_within(r, max_real_part=0.0, ignore=("wheel-loop",))
    r = tune_gimbal_loop(model_of(orbit=Orbit(0.0)), wheel=None, diagnose=False)
    assert r.feasible


def test_infeasible_bandwidth_is_reported_with_the_requirement_that_fails():
    """A bandwidth at the first flexible resonance with a 1 s delay: not feasible, and the reason names
    the failed requirements and the highest bandwidth the delay allows.  Four cantilever-tip modes (the
    default basis before issue 12), whose first antiresonance is converged (0.002054 Hz; four
    pin-free-tip modes put it 7 % high)."""
    nominal4 = rb.BoomModel(rb.nominal(), n_modes=4, basis="cantilever-tip")
    r = tune_gimbal_loop(nominal4, bandwidth_hz=0.01, delay=1.0)
    assert not r.feasible
    failed = {q.name for q in r.failed}
    assert "min_gain_margin" in failed
    assert "bandwidth 0.01 Hz requested with a 1 s rate pick-off delay: not feasible" in r.reason
    assert "highest attitude bandwidth meeting the other requirements" in r.reason
    assert "flexible gain margin" in r.reason and "first flexible antiresonance 0.002054 Hz" in r.reason
    limit = float(r.reason.split(") is ")[1].split(" Hz")[0])
    assert 1e-4 < limit < 1e-3
    # ... and that limit is right (to the 3 % of its bisection): feasible below it, not 10 % above it
    assert tune_gimbal_loop(nominal4, bandwidth_hz=0.97 * limit, delay=1.0, diagnose=False).feasible
    assert not tune_gimbal_loop(nominal4, bandwidth_hz=1.1 * limit, delay=1.0, diagnose=False).feasible


# --- the wheel loop ---------------------------------------------------------------------------------
def test_tuned_wheel_loop_meets_its_requirements(nominal4, wheel4):
    r = wheel4
    assert r.feasible
    assert_poles_within(r, min_damping=tuning.DEFAULT_LIBRATION_DAMPING, only="wheel-loop")
    assert r.wheel.roll_off.lowpass_frequency == pytest.approx(20 * nominal4.config.orbit.rate, rel=1e-12)
    # the peak wheel speed, by an independent linear response to the disturbance torque
    resp = linear_response(nominal4, r.gimbal, r.wheel, kind="disturbance", amplitude=1e-4, duration=4e5,
                           points=8001)
    reported = r.requirement("wheel_speed_limit").achieved
    assert resp.peak("omega_w") == pytest.approx(reported, rel=2e-3)
    assert reported <= tuning.DEFAULT_WHEEL_SPEED_LIMIT


def test_wheel_speed_limit_that_cannot_be_met_is_reported(nominal4):
    r = tune_wheel_loop(nominal4, wheel_speed_limit=5.0)
    assert not r.feasible
    assert [q.name for q in r.failed] == ["wheel_speed_limit"]
    assert "exceeds the 5 rad/s limit" in r.reason and "can reach at most" in r.reason
    best = float(r.reason.split("at most ")[1].split(" ")[0])
    ok = tune_wheel_loop(nominal4, wheel_speed_limit=5.0, libration_damping=best, diagnose=False)
    assert ok.feasible


def test_wheel_tuning_against_a_thrust_firing(nominal4):
    r = tune_wheel_loop(nominal4, disturbance="thrust", disturbance_level=1e-3, firing=600.0)
    assert r.feasible
    assert "0.001 N thrust for 600 s" in r.requirement("wheel_speed_limit").description


# --- both loops and variations ----------------------------------------------------------------------
_C = rb.nominal()
VARIATIONS = {
    "nominal": ({}, {}),
    "shorter boom (100 ft)": ({"boom": dataclasses.replace(_C.boom, length=100 * 0.3048)}, {}),
    "heavier tip (2x)": ({"tip": TipMass(2 * _C.tip.mass)}, {}),
    # a 12 h orbit doubles the libration frequencies and the wheel loop's gains (4x): the attitude loop
    # needs a higher bandwidth to stay apart from it (at 2e-4 Hz it is not feasible: next test; at
    # 2.5e-4 Hz it was met only with the boom libration on the groups' boundary, |phi| = |theta| to 3
    # digits, where 1 % of a gain makes it an attitude pole of damping 0.5; at 3e-4 Hz the two are apart,
    # |phi| / |theta| 1.27 and 0.21)
    "12 h orbit": ({"orbit": Orbit(2 * _C.orbit.rate)}, {"bandwidth_hz": 3e-4}),
}


@pytest.mark.parametrize("name", list(VARIATIONS))
def test_both_loops_tuned_for_the_nominal_craft_and_variations(name):
    changes, requirements = VARIATIONS[name]
    model = model_of(**changes)
    r = tune_loops(model, **requirements)
    assert r.feasible, r.report()
    assert r.loop == (r.gimbal, r.wheel)
    assert_poles_within(r, min_damping=tuning.DEFAULT_RIGID_DAMPING, only="attitude")
    assert_poles_within(r, min_damping=tuning.DEFAULT_LIBRATION_DAMPING, only="wheel-loop")
    assert_poles_within(r, min_damping=tuning.DEFAULT_MIN_FLEXIBLE_DAMPING, only="flexible")
    assert_poles_within(r.closed_loop, max_real_part=0.0)
    assert r.requirement("min_gain_margin_gimbal").achieved >= tuning.DEFAULT_MIN_GAIN_MARGIN
    # ... and not by a pole sitting on the boundary between groups (its mode shape |phi| = |theta|), where
    # the requirement it must meet changes with the rounding: 0.1 % of any gain, either way, keeps every
    # pole in its group (the tuners' fits stop within 2e-5 of a crossing and refuse a group jump)
    groups = [g for _, g in tuning.pole_groups(model, r.gimbal, r.wheel)]
    for loop, gain in (("gimbal", "K_B"), ("gimbal", "D_B"), ("wheel", "K_W"), ("wheel", "D_W")):
        for factor in (1 - 1e-3, 1 + 1e-3):
            law = getattr(r, loop)
            law = dataclasses.replace(law, **{gain: factor * getattr(law, gain)})
            pair = (law, r.wheel) if loop == "gimbal" else (r.gimbal, law)
            assert [g for _, g in tuning.pole_groups(model, *pair)] == groups, (gain, factor)


@pytest.mark.parametrize("goal", [0.3, 0.5, 0.7000001])
def test_a_fit_stops_on_the_feasible_side_of_a_crossing_and_refuses_a_jump(goal):
    """``tuning.design.least_meeting``: on a smooth rise the least feasible point within ``2 xtol`` of the
    crossing, on its feasible side whichever side Brent's last iterate fell (that used to send the design
    to the far end of the bracket half the time: 13 % of K_W on a 2x heavier tip, from a 1e-11 change of
    the gimbal gains); a jump (a pole changing group) is no crossing: the bracket's end."""
    from reactionboom.tuning.design import least_meeting

    xtol = 1e-5
    x = least_meeting(lambda z: z**2, goal**2, 0.0, 1.0, xtol=xtol)
    assert goal <= x <= goal + 2 * xtol
    x = least_meeting(lambda z: z**2 - 1e-9 * (z < goal), goal**2, 0.0, 1.0, xtol=xtol)  # short just below
    assert goal <= x <= goal + 2 * xtol
    assert least_meeting(lambda z: float(z > goal), 0.5, 0.0, 1.0, xtol=xtol) == 1.0  # a jump
    assert least_meeting(lambda z: z, 2.0, 0.0, 1.0, xtol=xtol) == 1.0  # no sign change


def test_evaluating_a_tuned_pair_reproduces_the_tuners_measurement():
    """evaluate_loops on the pair tune_loops returns measures every requirement as the tuner reported it
    (the same Designer measurement: equal to round-off, 1e-9 relative covers eig's ~1e-13 on these poles
    and the bandwidth's Brent xtol 1e-10 relative); on a 2x heavier tip the same loops are measured, not
    retuned (the gains are kept, the achieved values move)."""
    model = model_of()
    tuned = tune_loops(model)
    again = tuning.evaluate_loops(model, tuned.gimbal, tuned.wheel, bandwidth_hz=tuning.DEFAULT_BANDWIDTH_HZ)
    assert again.tuned == "none" and again.feasible == tuned.feasible
    measured = {r.name: r for r in again.requirements}
    for r in tuned.requirements:
        if r.name == "rolloff_factor":
            continue  # a design choice of the tuner, checked only when asked for
        assert measured[r.name].met == r.met, r.name
        if math.isfinite(r.achieved):
            assert measured[r.name].achieved == pytest.approx(r.achieved, rel=1e-9), r.name
    heavy = tuning.evaluate_loops(model_of(tip=TipMass(2 * _C.tip.mass)), tuned.gimbal, tuned.wheel)
    assert (heavy.gimbal, heavy.wheel) == (tuned.gimbal, tuned.wheel)
    assert heavy.requirement("rigid_damping").achieved != pytest.approx(tuned.requirement("rigid_damping").achieved,
                                                                        rel=1e-3)
    with pytest.raises(ParameterError, match="both loops"):
        tuning.evaluate_loops(model, tuned.gimbal, None)
    with pytest.raises(ParameterError, match="unknown requirement"):
        tuning.evaluate_loops(model, tuned.gimbal, tuned.wheel, bandwith_hz=1e-4)


def test_overlapping_loops_are_reported_not_hidden():
    """A 12 h orbit with the geosynchronous bandwidth: the loops' bands overlap and the requirements cannot
    all be met; the result says so."""
    r = tune_loops(model_of(orbit=Orbit(2 * _C.orbit.rate)), diagnose=False)
    assert not r.feasible and r.reason


# --- results, groups, checks -----------------------------------------------------------------------
def test_result_is_frozen_and_serialisable(gimbal4):
    with pytest.raises(dataclasses.FrozenInstanceError):
        gimbal4.gimbal = None
    data = json.loads(json.dumps(gimbal4.as_dict(), allow_nan=False))
    assert data["feasible"] is True and data["gimbal_loop"]["K_B"] == gimbal4.gimbal.K_B
    assert {p["group"] for p in data["poles"]} == set(tuning.GROUPS)
    text = gimbal4.report()
    assert "OK" in text and "all requirements met" in text


def test_result_repr_is_short(gimbal4):
    text = repr(gimbal4)
    assert text == (f"<TuningResult gimbal feasible: K_B={gimbal4.gimbal.K_B:.4g} D_B={gimbal4.gimbal.D_B:.4g}>")
    assert "\n" not in text
    assert gimbal4.config_comment().splitlines()[1:] == [r.line() for r in gimbal4.requirements]


def test_groups_follow_mode_shapes_not_labels(nominal4):
    """With the wheel loop open the continuation labels of the two librations swap, the groups do not: the
    undamped libration (vehicle held, boom swinging) is in the wheel-loop group either way."""
    closed = dict((p.label, g) for p, g in tuning.pole_groups(nominal4, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP))
    assert closed["libration 2"] == "wheel-loop" and closed["libration 1"] == "attitude"
    open_wheel = tuning.pole_groups(nominal4, DEFAULT_GIMBAL_LOOP, None)
    undamped = [(p, g) for p, g in open_wheel if abs(p.value) > 1e-9 and abs(p.damping_ratio) < 1e-2
                and not p.label.startswith("flexible")]
    assert undamped and all(g == "wheel-loop" for _, g in undamped)
    assert abs(undamped[0][0].value) == pytest.approx(math.sqrt(3) * nominal4.config.orbit.rate, rel=0.05)


def test_track_subset_agrees_with_the_full_continuation(nominal4):
    from reactionboom.locus import track

    fam = tuning.ClosedLoopFamily(nominal4, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP)
    p = fam.params(DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP)
    A0 = fam.A(fam.without(p, (0, 1)))
    dA = fam.A(p) - A0
    grid = np.geomspace(1, 50, 12)
    _, full = track(lambda k: A0 + k * dA, grid, np.linalg.eigvals(fam.A(p)))
    flex = np.nonzero((np.abs(full[0]) > 0.05) & (np.abs(full[0]) < 3))[0]
    _, sub = tuning.track_subset(lambda k: A0 + k * dA, grid, full[0][flex])
    assert np.allclose(sub[-1], full[-1][flex], rtol=1e-9)


def test_family_is_the_closed_loop(nominal4):
    fam = tuning.ClosedLoopFamily(nominal4, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP)
    g = dataclasses.replace(DEFAULT_GIMBAL_LOOP, K_B=1e-3, D_B=2.0,
                            roll_off=RollOff(lowpass_frequency=HZ * 2e-3, lowpass_order=2))
    w = dataclasses.replace(DEFAULT_WHEEL_LOOP, K_W=3e-3, D_W=0.05)
    sys = closed_loop(nominal4, g, w, inputs=("theta_c", "F_J", "T_D"), outputs=("theta", "omega_w"))
    for got, want in zip(fam.matrices(fam.params(g, w)), (sys.A, sys.B, sys.C, sys.D), strict=True):
        assert np.allclose(got, want, rtol=1e-10, atol=1e-14 * np.abs(want).max())


def test_bad_requests_are_refused(nominal4):
    with pytest.raises(ParameterError, match="not both"):
        tune_gimbal_loop(nominal4, bandwidth_hz=2e-4, settling_time=5000)
    with pytest.raises(ParameterError, match="min_gain_margin must exceed 1"):
        tune_gimbal_loop(nominal4, min_gain_margin=0.5)
    with pytest.raises(ParameterError, match="rigid_damping"):
        tune_gimbal_loop(nominal4, rigid_damping=1.5)
    with pytest.raises(ParameterError, match="roll_off"):
        tune_gimbal_loop(nominal4, roll_off="auto")
    with pytest.raises(tuning.TuningError, match="orbit off"):
        tune_wheel_loop(model_of(orbit=Orbit(0.0)))
    with pytest.raises(ParameterError, match="rolloff_factor must exceed 2"):
        tune_wheel_loop(nominal4, rolloff_factor=1.5)
    with pytest.raises(ParameterError, match="disturbance must be"):
        tune_wheel_loop(nominal4, disturbance="wind")
    with pytest.raises(ParameterError, match="unknown requirement"):
        tune_loops(nominal4, bandwith_hz=2e-4)


# --- configuration round trip and the command line ------------------------------------------------------
def test_tuned_loops_round_trip_through_a_configuration_file(tmp_path, wheel4):
    path = tmp_path / "tuned.toml"
    path.write_text(wheel4.config_text())
    g, w = load_loops(path)
    for a, b in ((g, wheel4.gimbal), (w, wheel4.wheel)):
        for name in ("K_B", "D_B", "delay", "K_W", "D_W"):
            if hasattr(a, name):
                assert getattr(a, name) == pytest.approx(getattr(b, name), rel=1e-14)
        assert a.roll_off.lowpass_frequency == pytest.approx(b.roll_off.lowpass_frequency, rel=1e-12)


def test_cli_tune_writes_a_loop_without_a_low_pass(tmp_path, capsys):
    """``--rolloff-factor none --write-config``: the wheel loop without a filter is written as
    ``lowpass_frequency = "none"`` and read back without one (not merged with the default's low-pass)."""
    out = tmp_path / "open.toml"
    assert main(["tune", "--loop", "wheel", "--modes", "4", "--rolloff-factor", "none", "--write-config", str(out),
                 "--no-diagnose"]) in (0, 1)
    capsys.readouterr()
    assert 'lowpass_frequency = "none"' in out.read_text()
    _, wheel = load_loops(out)
    assert wheel.roll_off is None or wheel.roll_off.n_states == 0


def test_cli_tune_keeps_the_tables_it_does_not_produce(tmp_path, capsys):
    """Nothing a user wrote is lost: tuning a design file with [uncertainty], [actuators], [sensors] and
    [noise] tables and writing the result over it keeps those tables, value for value (tomllib of both),
    dotted keys and inline tables included; the tuned loops are the new ones."""
    import tomllib

    src = tmp_path / "design.toml"
    src.write_text('''[uncertainty]
boom.bending_stiffness = "+-10 %"
"tip.mass" = "+-5 %"
damping.ratio = { range = [0.001, 0.01], distribution = "log-uniform" }

[actuators]
gimbal_torque_limit = "0.005 N*m"
wheel_speed_limit = "50 rad/s"

[sensors]
attitude_quantum = "0.005 deg"

[noise]
torque_psd = "1e-12 N^2*m^2/Hz"
''', encoding="utf-8")
    before = tomllib.loads(src.read_text(encoding="utf-8"))
    status = main(["tune", "--loop", "wheel", "--modes", "4", "--no-diagnose", "--config", str(src),
                   "--write-config", str(src), "--force"])
    capsys.readouterr()
    assert status == 0
    after = tomllib.loads(src.read_text(encoding="utf-8"))
    for table in ("uncertainty", "actuators", "sensors", "noise"):
        assert after[table] == before[table], table
    assert "wheel_loop" in after and "model" in after


def test_cli_tune_writes_a_config_the_other_commands_read(tmp_path, capsys):
    out = tmp_path / "tuned.toml"
    status = main(["tune", "--loop", "wheel", "--modes", "4", "--write-config", str(out), "--json"])
    data = json.loads(capsys.readouterr().out)
    assert status == 0 and data["feasible"] and data["written"] == str(out)
    config = rb.load_config(out)
    assert config == rb.nominal() or config.boom.length == pytest.approx(rb.nominal().boom.length, rel=1e-15)
    assert main(["poles", "--closed-loop", "--modes", "4", "--config", str(out), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    tuned = tune_wheel_loop(model_of())
    want = sorted(abs(p.value) for p in tuned.poles())
    assert np.allclose(sorted(r["natural_frequency_hz"] * HZ for r in rows), want, rtol=1e-7)


def test_the_example_design_is_what_tune_writes(tmp_path, capsys):
    """examples/design.toml (the file README and examples/test_my_design.py use) is the output of
    ``reactionboom tune --loop both --write-config``: re-tuning the default model reproduces its loops."""
    example = Path(__file__).parents[1] / "examples" / "design.toml"
    out = tmp_path / "design.toml"
    assert main(["tune", "--loop", "both", "--write-config", str(out)]) == 0
    capsys.readouterr()
    assert rb.load_config(out) == rb.load_config(example)
    for a, b, gains in zip(load_loops(out), load_loops(example), (("K_B", "D_B"), ("K_W", "D_W")), strict=True):
        for name in gains:
            # 10 x the tuner's stopping tolerance (its Brent searches stop at xtol = 1e-5 of the
            # bracket): another CPU's rounding may end a search elsewhere inside that tolerance
            assert getattr(a, name) == pytest.approx(getattr(b, name), rel=1e-4)
        assert a == dataclasses.replace(b, **{name: getattr(a, name) for name in gains})  # filters, delay


def test_cli_tune_exit_status_1_when_infeasible(capsys):
    status = main(["tune", "--loop", "wheel", "--modes", "4", "--wheel-speed-limit", "5", "--no-diagnose"])
    out = capsys.readouterr().out
    assert status == 1
    assert "FAIL" in out and "NOT FEASIBLE" in out and "exceeds the 5 rad/s limit" in out


@pytest.mark.parametrize("argv, message", [
    (["tune", "--bandwidth-hz", "2e-4", "--settling-time", "5000"], "not both"),
    (["tune", "--loop", "gimbal", "--libration-damping", "0.5"], "wheel-loop requirement"),
    (["tune", "--loop", "wheel", "--bandwidth-hz", "2e-4"], "gimbal-loop requirement"),
    (["tune", "--min-gain-margin", "0.8"], "must exceed 1"),
    (["tune", "--delay", "-1"], "zero or positive"),
    (["tune", "--rigid-damping", "1.2"], "damping ratio between 0 and 1"),
    (["tune", "--write-config", "out.json"], ".toml"),
    (["tune", "--wheel-speed-limit", "5 m"], "--wheel-speed-limit"),
])
def test_cli_tune_bad_input_is_status_2(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_margins_agree_with_the_frequency_domain_margins_module(gimbal4):
    """reactionboom.margins (phase crossings of the loop transfer's frequency response, per flexible
    resonance) and the tuner's eigenvalue margins are two computations of one quantity."""
    m = margins(gimbal4.model, "gimbal", gimbal=gimbal4.gimbal, wheel=gimbal4.wheel)
    mine = {x.label: x for x in gimbal4.margins}
    compared = 0
    for mode in m.modes:
        if mode.gain_margin < 0.5 * tuning.MAX_GAIN_FACTOR:
            assert mine[mode.label].margin == pytest.approx(mode.gain_margin, rel=1e-4)
            compared += 1
        else:
            assert mine[mode.label].margin > 0.5 * tuning.MAX_GAIN_FACTOR  # beyond the eigenvalue search
    assert compared >= 2
