"""reactionboom.poles: the label type, damping, stability, labelling, grouping, tracking and the table.

Invariants asserted on cases with known answers: labels round-trip through their text; the damping
ratio of ``w (-zeta +- j sqrt(1 - zeta^2))`` is ``zeta``; the tracker follows the roots of
``s^2 + k s + 1`` through the double root at ``k = 2``; continuation labels follow a pole where its
natural frequency order changes; the grouping rule on a known closed loop.
"""

from __future__ import annotations

import dataclasses
import math
import pickle

import numpy as np
import pytest

import reactionboom as rb
from reactionboom import locus, poles, testing, tuning
from reactionboom.cli import main
from reactionboom.config import load_loops
from reactionboom.errors import ParameterError
from reactionboom.loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP
from reactionboom.poles import (
    GROUPS,
    STABILITY_TOLERANCE,
    LabelledPole,
    Pole,
    PoleLabel,
    damping_ratio,
    is_unstable,
    label_by_continuation,
    label_by_frequency,
    label_by_nearest,
    pole_group,
    poles_table,
    track,
    track_subset,
)


def oscillator(k):
    """Companion matrix of ``s^2 + k s + 1``."""
    return np.array([[0.0, 1.0], [-1.0, -k]])


def roots(k):
    d = np.sqrt(complex(k * k - 4.0))
    return np.array([(-k + d) / 2, (-k - d) / 2])


# --- labels -------------------------------------------------------------------------------------------
@pytest.mark.parametrize("text", ["wheel", "rigid", "libration 1", "libration 2", "flexible 1", "flexible 12",
                                  "delay", "filter", "pole 3", "controller 1", "a", "my mode", "flexible 01",
                                  "flexible -1", "flexible", "x 2 3"])
def test_label_text_round_trips(text):
    label = PoleLabel.parse(text)
    assert str(label) == text
    assert PoleLabel.parse(str(label)) == label
    assert f"{label:<14}" == f"{text:<14}"  # tables format labels like their text


def test_label_fields():
    assert PoleLabel.parse("flexible 3") == PoleLabel("flexible", 3)
    assert PoleLabel.parse("wheel") == PoleLabel("wheel")
    assert PoleLabel.parse("flexible 01") == PoleLabel("flexible 01")  # not a plain number: all kind
    assert [PoleLabel(k).rigid for k in ("rigid", "wheel", "libration", "flexible", "delay", "filter")] == [
        True, True, True, False, False, False]
    assert locus.is_rigid("libration 2") and not locus.is_rigid("flexible 2")
    with pytest.raises(ParameterError, match="label"):
        PoleLabel.parse(3)


def test_pole_keeps_its_text_label():
    typed = Pole(-1 + 2j, PoleLabel("flexible", 2))
    text = Pole(-1 + 2j, "flexible 2")
    assert typed == text and hash(typed) == hash(text)
    assert text.label == "flexible 2" and text.mode == PoleLabel("flexible", 2)
    assert repr(text) == "Pole(value=(-1+2j), label='flexible 2')"
    assert Pole(1j, mode=PoleLabel("wheel")).label == "wheel"
    moved = dataclasses.replace(text, value=3j)
    assert moved.mode == text.mode and moved.value == 3j
    assert pickle.loads(pickle.dumps(text)) == text
    with pytest.raises(ParameterError):
        Pole(1j)
    # what the rest of the package still imports from statespace
    from reactionboom.statespace import Pole as StatespacePole

    assert StatespacePole is Pole
    assert testing.LabelledPole is LabelledPole


# --- damping and stability -------------------------------------------------------------------------------
@pytest.mark.parametrize("zeta", [0.0, 0.005, 0.3, 0.7071067811865476, 1.0])
@pytest.mark.parametrize("wn", [1e-3, 1.0, 250.0])
def test_damping_ratio_of_known_poles(zeta, wn):
    s = wn * complex(-zeta, math.sqrt(1.0 - zeta * zeta))
    # |s| = wn to round-off, so -Re(s)/|s| = zeta to a few ulps
    assert damping_ratio(s) == pytest.approx(zeta, abs=4e-16)
    assert damping_ratio(s.conjugate()) == damping_ratio(s)
    assert Pole(s, "flexible 1").damping_ratio == damping_ratio(s)
    assert Pole(s, "flexible 1").natural_frequency == pytest.approx(wn, rel=1e-15)


def test_damping_at_the_origin_and_on_the_right():
    assert math.isnan(damping_ratio(0j))
    assert LabelledPole(Pole(0j, "wheel")).damping == 0.0  # a bound on damping sees a neutral pole as 0
    assert damping_ratio(complex(1.0, 0.0)) == -1.0


def test_one_stability_tolerance():
    assert locus.STABILITY_TOLERANCE is STABILITY_TOLERANCE
    assert tuning.STABILITY_TOLERANCE is STABILITY_TOLERANCE
    assert not is_unstable(complex(0.5 * STABILITY_TOLERANCE, 1.0))
    assert is_unstable(complex(2.0 * STABILITY_TOLERANCE, 1.0))
    assert not is_unstable(0j)  # exactly neutral


# --- tracking --------------------------------------------------------------------------------------------
def test_tracker_follows_an_analytic_family_through_the_double_root():
    """``s^2 + k s + 1``: a complex pair for k < 2 meeting at -1 (k = 2) and splitting on the real axis."""
    k = np.linspace(0.0, 4.0, 9)  # 2.0 is on the grid: a defective double eigenvalue
    values, loci = track(oscillator, k, [1j, -1j])
    assert set(k) <= set(values) and np.all(np.diff(values) > 0)
    for v, pair in zip(values, loci, strict=True):
        # the eigenvalues of a double root are sqrt(eps)-sensitive: 1e-7 is that, with margin
        exact = roots(v)
        assert min(np.abs(pair - exact).max(), np.abs(pair - exact[::-1]).max()) < 1e-7
    below = values < 2.0
    assert np.all(loci[below, 0].imag > 0) and np.all(loci[below, 1].imag < 0)  # no swap of the conjugates
    above = values > 2.0 + 1e-9
    # past the branch point one locus runs to 0, the other to -inf; each stays on its side of -1
    assert np.all(loci[above, 0].real > -1.0) != np.all(loci[above, 1].real > -1.0)
    assert np.all(np.abs(loci[above, 0] + 1.0) > 0) and loci[-1].real.max() == pytest.approx(-2 + math.sqrt(3))
    # away from the branch point every step is resolved (the rule of track, rtol = 0.05): it moves the pole
    # less than rtol of its size, or lands within rtol / 10 of its size from the linear prediction
    for i in range(1, len(values)):
        if abs(values[i] - 2.0) < 0.1 or abs(values[i - 1] - 2.0) < 0.1:
            continue
        size = np.maximum(np.abs(loci[i]), np.abs(loci[i - 1]))
        ok = np.abs(loci[i] - loci[i - 1]) <= 0.05 * size
        if i > 1:
            slope = (loci[i - 1] - loci[i - 2]) / (values[i - 1] - values[i - 2])
            pred = loci[i - 1] + slope * (values[i] - values[i - 1])
            ok |= np.abs(loci[i] - pred) <= 0.005 * size
        assert np.all(ok), (values[i], loci[i])


@pytest.mark.parametrize("seed", range(4))
def test_a_pair_meeting_the_real_axis_goes_the_same_way_on_any_machine(seed):
    """At a break point the distance cannot choose (a pair ``z, conj(z)`` is as far from two real poles one
    way round as the other), so without a rule the branch each locus takes is decided by rounding: the
    tie rule of ``poles._assign`` sends the upper half-plane to the right.  ``s^2 + k s + 1`` scaled by
    ``1 + d`` with ``d`` a few eps (another machine's rounding), tracked both ways through ``k = 2`` and
    with the pair given in either order: the locus from ``+j`` ends at the larger real root, and coming
    back, the larger real root goes to the upper half-plane."""
    d = np.random.default_rng(seed).uniform(-4, 4) * np.finfo(float).eps
    family = lambda k: (1 + d) * oscillator(k)  # noqa: E731
    k = np.linspace(0.0, 3.0, 7)
    for start in ([1j, -1j], [-1j, 1j]):
        _, loci = track(family, k, start)
        upper = int(np.argmax(np.imag(start)))
        assert loci[-1, upper].real == max(loci[-1].real) and loci[-1, upper].real > -1.0
    r = np.sort(roots(3.0).real)
    for start in ([r[1], r[0]], [r[0], r[1]]):
        _, loci = track(family, k[::-1], start)
        larger = int(np.argmax(start))
        assert loci[-1, larger].imag > 0 and loci[-1, 1 - larger].imag < 0


def test_subset_tracking_follows_one_branch():
    k = np.linspace(0.0, 1.5, 7)
    values, sub = track(oscillator, k, [1j], subset=True)
    assert sub.shape == (len(values), 1)
    assert np.allclose(sub[:, 0], [roots(v)[0] for v in values], rtol=0, atol=1e-12)
    v2, sub2 = track_subset(oscillator, k, [1j])
    np.testing.assert_array_equal(v2, values)
    np.testing.assert_array_equal(sub2, sub)


def test_full_tracking_needs_every_pole():
    with pytest.raises(ParameterError, match="start has 1 poles"):
        track(oscillator, [0.0, 1.0], [1j])


# --- labelling -------------------------------------------------------------------------------------------
def test_continuation_labels_follow_a_pole_past_another():
    """Two oscillators (1 and 3 rad/s) labelled flexible 1 and 2; damping the fast one heavily (s^2 + 20 s + 9)
    sends one of its poles to -0.46, below the slow pair's |s| = 1: it keeps the label flexible 2."""
    A0 = np.zeros((4, 4))
    A0[0, 1], A0[1, 0] = 1.0, -1.0
    A0[2, 3], A0[3, 2] = 1.0, -9.0
    dA = np.zeros((4, 4))
    dA[1, 1], dA[3, 3] = -0.2, -20.0
    start = [Pole(1j, "flexible 1"), Pole(-1j, "flexible 1"), Pole(3j, "flexible 2"), Pole(-3j, "flexible 2")]
    values, labels = label_by_continuation(A0, dA, start)
    assert [str(x) for x in labels] == ["flexible 1", "flexible 1", "flexible 2", "flexible 2"]
    slow = -10 + math.sqrt(91)
    assert np.allclose(np.abs(values[:2]), 1.0, rtol=1e-12)
    assert sorted(values[2:].real) == pytest.approx([-10 - math.sqrt(91), slow], rel=1e-10)
    ordered = poles.by_frequency(values, labels)
    assert ordered[0].label == "flexible 2" and ordered[0].value.real == pytest.approx(slow, rel=1e-10)


def test_frequency_and_nearest_labels():
    got = label_by_frequency([-1 - 2j, -3.0, -1 + 2j, -0.5])
    assert [(p.label, p.value) for p in got] == [("pole 1", -0.5), ("pole 2", -1 - 2j), ("pole 2", -1 + 2j),
                                                 ("pole 3", -3.0)]
    ref = [Pole(-0.01 + 1j, "flexible 1"), Pole(-0.01 - 1j, "flexible 1"), Pole(-1e-3, "rigid")]
    near = label_by_nearest([-0.02 - 1.01j, -5.0, -1.1e-3, -0.02 + 1.01j], ref)
    assert [(p.label, p.value) for p in near] == [("flexible 1", -0.02 - 1.01j), ("rigid", -1.1e-3),
                                                  ("flexible 1", -0.02 + 1.01j), ("controller 1", -5.0)]


# --- grouping --------------------------------------------------------------------------------------------
def test_the_grouping_rule():
    assert pole_group(PoleLabel("flexible", 2), theta=1, phi=0) == "flexible"
    assert pole_group(PoleLabel("delay"), theta=1, phi=0) == "delay"
    assert pole_group(PoleLabel("filter"), theta=0, phi=1, filter_loop="gimbal") == "attitude"
    assert pole_group(PoleLabel("filter"), theta=1, phi=0, filter_loop="wheel") == "wheel-loop"
    assert pole_group(PoleLabel("wheel"), theta=1, phi=0) == "wheel-loop"
    assert pole_group(PoleLabel("libration", 1), theta=1.0, phi=0.5j) == "attitude"
    assert pole_group(PoleLabel("libration", 1), theta=0.5, phi=-1.0) == "wheel-loop"


def test_groups_of_a_known_closed_loop():
    """The nominal craft, 4 modes, default loops: every flexible pole in the flexible group, the Pade
    poles in the delay group, the vehicle-boom pair (libration 1) attitude and the boom libration
    (libration 2, vehicle held) wheel-loop; the labels are those of closed_loop_poles."""
    model = rb.BoomModel(rb.nominal(), n_modes=4)
    grouped = tuning.pole_groups(model, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP)
    labelled = locus.closed_loop_poles(model, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP)
    assert [p for p, _ in grouped] == labelled
    assert {g for _, g in grouped} == set(GROUPS)
    by_kind = {}
    for p, g in grouped:
        by_kind.setdefault(p.mode.kind, set()).add(g)
    assert by_kind["flexible"] == {"flexible"} and by_kind["delay"] == {"delay"}
    assert sum(p.mode.kind == "flexible" for p, _ in grouped) == 2 * model.n_modes
    assert sum(p.mode.kind == "delay" for p, _ in grouped) == DEFAULT_GIMBAL_LOOP.pade_order
    groups = {p.label: g for p, g in grouped}
    assert groups["libration 1"] == "attitude" and groups["libration 2"] == "wheel-loop"
    assert groups["wheel"] == "wheel-loop"


# --- text ------------------------------------------------------------------------------------------------
def test_poles_table_is_what_the_command_line_prints(capsys):
    assert main(["poles", "--modes", "4"]) == 0
    printed = capsys.readouterr().out
    assert printed == poles_table(rb.BoomModel(rb.nominal(), n_modes=4).poles()) + "\n"
    assert printed.splitlines()[1].split()[:2] == ["wheel", "0"]


def test_root_locus_report_is_what_the_command_line_prints(capsys):
    assert main(["rlocus", "--modes", "4", "--points", "7"]) == 0
    printed = capsys.readouterr().out
    gimbal, wheel = load_loops(None)
    rl = locus.root_locus(rb.BoomModel(rb.nominal(), n_modes=4), "D_B", gimbal=gimbal, wheel=wheel, points=7)
    assert printed == rl.report("gimbal") + "\n"
    assert rl.report() == rl.report("gimbal")  # D_B is the gimbal loop's
    assert repr(rl).startswith("<RootLocus in D_B (N*m*s) from 0 to ") and f"{rl.loci.shape[1]} loci" in repr(rl)
