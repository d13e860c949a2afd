"""The control law's parameters, declared once (reactionboom.loops.LAW_PARAMETERS): every declaration
names a real field, and the closed loop is affine in exactly the parameters declared affine."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import reactionboom as rb
from reactionboom import loops
from reactionboom.errors import ParameterError
from reactionboom.loops import LAW_PARAMETERS, GimbalLoop, Notch, RollOff, WheelLoop, closed_loop


@pytest.fixture(scope="module")
def model():
    return rb.BoomModel(rb.nominal(), n_modes=2)


# Both loops with a low-pass and a notch, so every filter parameter is present.
_FILTER = RollOff(lowpass_frequency=2e-2, lowpass_order=2, notches=(Notch(5e-2, 0.05, 0.4),))
GIMBAL = GimbalLoop(K_B=4e-3, D_B=3.7, delay=0.1, pade_order=2, roll_off=_FILTER)
WHEEL = WheelLoop(K_W=1.2e-3, D_W=1.9e-2, roll_off=dataclasses.replace(_FILTER, lowpass_frequency=1.5e-3))


def _with(p, value):
    """``(gimbal, wheel)`` with parameter ``p`` set to ``value``."""
    loop = GIMBAL if p.loop == "gimbal" else WHEEL
    if p.name.startswith("notch_"):
        field = p.name.removeprefix("notch_")
        notches = tuple(dataclasses.replace(n, **{field: value}) for n in loop.roll_off.notches)
        loop = dataclasses.replace(loop, roll_off=dataclasses.replace(loop.roll_off, notches=notches))
    elif p.name.startswith("lowpass_"):
        loop = dataclasses.replace(loop, roll_off=dataclasses.replace(loop.roll_off, **{p.name: value}))
    else:
        loop = dataclasses.replace(loop, **{p.name: value})
    return (loop, WHEEL) if p.loop == "gimbal" else (GIMBAL, loop)


def _value(p):
    loop = GIMBAL if p.loop == "gimbal" else WHEEL
    if p.name.startswith("notch_"):
        return getattr(loop.roll_off.notches[0], p.name.removeprefix("notch_"))
    if p.name.startswith("lowpass_"):
        return getattr(loop.roll_off, p.name)
    return getattr(loop, p.name)


def test_every_declared_parameter_is_a_field_with_its_unit():
    fields = {"gimbal": {f.name for f in dataclasses.fields(GimbalLoop)},
              "wheel": {f.name for f in dataclasses.fields(WheelLoop)}}
    roll_off = {f.name for f in dataclasses.fields(RollOff)}
    notch = {f"notch_{f.name}" for f in dataclasses.fields(Notch)}
    for p in LAW_PARAMETERS:
        assert p.name in fields[p.loop] | roll_off | notch, p
        assert (p.dimension is None) == (p.kind == "order")
    # each loop's gains and delay are its dataclass's number fields (nothing declared twice or missed)
    for loop, cls in (("gimbal", GimbalLoop), ("wheel", WheelLoop)):
        declared = [p.name for p in loops.law_parameters(loop) if p.name not in roll_off | notch]
        assert declared == [f.name for f in dataclasses.fields(cls) if f.name != "roll_off"]
    assert loops.GAIN_UNITS == {"K_B": "N*m/rad", "D_B": "N*m*s", "K_W": "N*m/rad", "D_W": "s", "delay": "s"}
    assert loops.LOOP_GAINS == {"K_B": "gimbal", "D_B": "gimbal", "K_W": "wheel", "D_W": "wheel"}


@pytest.mark.parametrize("p", [p for p in LAW_PARAMETERS if p.kind != "order"], ids=lambda p: f"{p.loop}-{p.name}")
def test_the_closed_loop_is_affine_in_exactly_the_parameters_declared_affine(model, p):
    v = _value(p)
    mats = [closed_loop(model, *_with(p, x)) for x in (v, 1.5 * v, 2.0 * v)]
    m0, m1, m2 = ([np.asarray(getattr(s, k)) for k in "ABCD"] for s in mats)
    # affine: the midpoint's matrices are the mean of the ends' (to round-off of entries ~ the largest)
    gaps = [np.max(np.abs(b - (a + c) / 2), initial=0.0) / max(1.0, np.max(np.abs(b), initial=0.0))
            for a, b, c in zip(m0, m1, m2, strict=True)]
    assert (max(gaps) < 1e-12) == p.affine, (p, gaps)


def test_lookup_names_the_accepted_parameters():
    assert loops.law_parameter("D_W").unit == "s"
    assert loops.law_parameter("lowpass_frequency", "wheel").table == "wheel_loop"
    with pytest.raises(ParameterError, match="both loops"):
        loops.law_parameter("lowpass_frequency")
    with pytest.raises(ParameterError, match="accepted: K_B, D_B, delay"):
        loops.law_parameter("K_X", "gimbal")
