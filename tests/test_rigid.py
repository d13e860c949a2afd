"""The rigid-body synthesis (reactionboom.rigid): the pair's r, J_rel and w_l, and the gains that place it."""

from __future__ import annotations

import math

import numpy as np
import pytest

import reactionboom as rb
from reactionboom import loops
from reactionboom.errors import ParameterError
from reactionboom.model import reduced_mechanics
from reactionboom.rigid import RigidBodySynthesis, rigid_body, rigid_body_gimbal_gains, rigid_body_wheel_gains


@pytest.fixture(scope="module")
def model():
    return rb.BoomModel(rb.nominal(), n_modes=2)


def test_the_pair_is_read_off_the_rigid_blocks(model):
    rigid = rigid_body(model)
    M, _, K, _ = reduced_mechanics(model.dynamics, "free", damped=False)
    assert rigid.r == M[0, 1] / M[0, 0]
    assert rigid.J_rel == M[1, 1] - M[0, 1] ** 2 / M[0, 0]
    assert rigid.w_l2 == K[0, 1] / M[0, 1]
    # the nominal craft (loops' docstring): J_rel 2100 kg m^2, r 0.828; the classical pitch libration
    assert rigid.J_rel == pytest.approx(2100, rel=5e-3) and rigid.r == pytest.approx(0.828, abs=5e-4)
    w0 = model.config.orbit.rate
    assert rigid.w_l == pytest.approx(math.sqrt(3.0) * w0, rel=0.02)


def test_the_gains_place_the_rigid_pair(model):
    rigid = rigid_body(model)
    K_B, D_B = rigid.gimbal_gains(2e-4, 0.7)
    w = 2 * math.pi * 2e-4
    assert rigid.gimbal_frequency(K_B) == pytest.approx(w, rel=1e-14)
    assert D_B / rigid.J_rel == pytest.approx(2 * 0.7 * w, rel=1e-14)
    # J_rel s^2 + D_B s + r K_B: the roots are w at zeta 0.7
    s = np.roots([rigid.J_rel, D_B, rigid.r * K_B])
    assert np.abs(s) == pytest.approx([w, w], rel=1e-12) and -s[0].real / abs(s[0]) == pytest.approx(0.7, rel=1e-12)
    assert (K_B, D_B) == rigid_body_gimbal_gains(model, 2e-4, 0.7) == loops.rigid_body_gimbal_gains(model, 2e-4, 0.7)
    assert rigid.wheel_gains() == rigid_body_wheel_gains(model) == loops.rigid_body_wheel_gains(model)


def test_the_wheel_design_is_the_matched_cubic(model):
    rigid = rigid_body(model)
    w, zeta = 3.0 * model.config.orbit.rate, 0.7
    K_W, D_W = rigid.wheel_gains(None, zeta)
    c, tau = rigid.wheel_inertia / D_W, rigid.wheel_inertia / (K_W * D_W)
    # M_tb (s^2 + w_l^2)(1 + tau s) + c s has a root pair at w with damping zeta
    cubic = rigid.M_tb * np.polymul([1.0, 0.0, rigid.w_l2], [tau, 1.0]) + np.array([0.0, 0.0, c, 0.0])
    pair = [z for z in np.roots(cubic) if z.imag > 0]
    assert abs(pair[0]) == pytest.approx(w, rel=1e-9) and -pair[0].real / abs(pair[0]) == pytest.approx(zeta, rel=1e-9)


def test_checks(model):
    with pytest.raises(ParameterError, match="BoomModel"):
        rigid_body("not a model")
    with pytest.raises(ParameterError, match="bandwidth_hz"):
        rigid_body(model).gimbal_gains(-1.0)
    off = RigidBodySynthesis(1.0, 0.5, 1.0, 0.0, 0.1, 0.0)
    with pytest.raises(ParameterError, match="orbit is off"):
        off.wheel_gains()
    with pytest.raises(ParameterError, match="must exceed the libration"):
        rigid_body(model).wheel_gains(1e-7)
