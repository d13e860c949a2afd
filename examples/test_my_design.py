"""The CI check a design would commit: its closed-loop poles stay where the requirements put them.

Run with ``python -m pytest examples/test_my_design.py`` from the repository root.  ``design.toml`` is
the output of ``reactionboom tune --write-config examples/design.toml``: the tuned ``[gimbal_loop]`` /
``[wheel_loop]`` gains, the ``[model]`` they were tuned on and the satellite.
The first test checks the requirements' bounds on the poles
(any change of the gains, the filters or the satellite that breaks one fails with the offending poles
listed); the second pins the poles of the tuned design (any change that moves them fails).
"""

from pathlib import Path

from reactionboom.config import load_design
from reactionboom.testing import assert_poles_near, assert_poles_within
from reactionboom.tuning import pole_groups

DESIGN = Path(__file__).with_name("design.toml")


def design_poles():
    """The closed loop's poles, labelled, with their groups (attitude, wheel-loop, flexible, delay)."""
    design = load_design(DESIGN)  # satellite, loops and [model], read once
    return pole_groups(design.boom_model(), *design.loops)  # the model it was tuned on


def test_poles_within_the_requirements():
    poles = design_poles()
    assert_poles_within(poles, min_damping=0.7, only="attitude")  # rigid damping
    assert_poles_within(poles, min_damping=0.5, only="wheel-loop")  # libration damping
    assert_poles_within(poles, min_damping=0.0025, only="flexible")  # every boom mode
    assert_poles_within(poles, max_real_part=-1e-6)  # all stable, with a margin (1/s)


# pinned from the tuned design (reactionboom.tuning.pole_groups on design.toml), upper half-plane
EXPECTED = [
    ("wheel", -1.1239977836e-04 + 0.0000000000e00j),  # 1.789e-05 Hz, zeta 1
    ("libration 2", -1.3392583660e-04 + 2.3134880129e-04j),  # boom libration, 4.254e-05 Hz, zeta 0.501
    ("libration 1", -7.5972253596e-04 + 7.0899047175e-04j),  # attitude pair, 1.654e-04 Hz, zeta 0.7311
    ("filter", -9.2402451870e-04 + 1.1161537010e-03j),  # angle filter, 2.306e-04 Hz, zeta 0.6377
    ("filter", -3.9322855307e-03 + 3.7386515356e-03j),  # rate filter, 8.636e-04 Hz, zeta 0.7247
    ("flexible 1", -3.6050675080e-04 + 8.5630500748e-02j),  # 0.01363 Hz, zeta 0.0042
    ("flexible 2", -1.6808166439e-03 + 3.3960256115e-01j),  # 0.05405 Hz, zeta 0.0049
    ("flexible 3", -3.8068083992e-03 + 7.6288618852e-01j),  # 0.1214 Hz, zeta 0.0050
]


def test_poles_near_the_pinned_design():
    assert_poles_near(design_poles(), EXPECTED, rtol=1e-6)
