"""Defaults and fixed constants of the tuners (see :mod:`reactionboom.tuning`)."""

from __future__ import annotations

from ..poles import GROUPS as GROUPS
from ..poles import STABILITY_TOLERANCE as STABILITY_TOLERANCE

# --- defaults -------------------------------------------------------------------------------------
#: Default attitude bandwidth (Hz): a decade below the nominal craft's first antiresonance.
DEFAULT_BANDWIDTH_HZ = 2e-4
#: Default least damping ratio of the attitude poles.
DEFAULT_RIGID_DAMPING = 0.7
#: Default rate pick-off delay (s).
DEFAULT_DELAY = 0.1
#: Default least gain margin at every flexible resonance (6 dB).
DEFAULT_MIN_GAIN_MARGIN = 2.0
#: Default least damping ratio of every flexible mode (half the nominal structural damping).
DEFAULT_MIN_FLEXIBLE_DAMPING = 0.0025
#: Default least damping ratio of the wheel-loop group (the boom libration).
DEFAULT_LIBRATION_DAMPING = 0.5
#: Default wheel-loop roll-off corner, as a multiple of the orbital rate.
DEFAULT_ROLLOFF_FACTOR = 20.0
#: Default wheel-speed limit (rad/s) and the disturbance it is checked against.
DEFAULT_WHEEL_SPEED_LIMIT = 50.0
DISTURBANCES = ("torque", "thrust")
DEFAULT_DISTURBANCE = "torque"
#: Default disturbance levels: a 1e-4 N m solar-pressure torque on the boom; a 1 mN thrust.
DEFAULT_DISTURBANCE_LEVEL = {"torque": 1e-4, "thrust": 1e-3}
#: Length of a station-keeping firing (s).
DEFAULT_FIRING = 600.0
#: Gain margins are searched up to this factor (and down to its inverse).
MAX_GAIN_FACTOR = 1e3
#: Relative tolerance of an equality requirement (bandwidth, settling time, roll-off corner).
EQUALITY_RTOL = 1e-2
#: A placed roll-off corner lies at least this many times above the attitude bandwidth (the classical
#: separation: a second-order Butterworth's phase lag at the bandwidth stays below 16 deg).
CORNER_SEPARATION = 5.0
#: The damping requirements are aimed at this much above (relative), so that the other loop's last
#: adjustment in :func:`tune_loops` cannot push them below.
DESIGN_MARGIN = 2e-3
#: Sweeps of the two-loop coordinate descent.
MAX_SWEEPS = 4

__all__ = [
    "CORNER_SEPARATION", "DEFAULT_BANDWIDTH_HZ", "DEFAULT_DELAY", "DEFAULT_DISTURBANCE",
    "DEFAULT_DISTURBANCE_LEVEL", "DEFAULT_FIRING", "DEFAULT_LIBRATION_DAMPING", "DEFAULT_MIN_FLEXIBLE_DAMPING",
    "DEFAULT_MIN_GAIN_MARGIN", "DEFAULT_RIGID_DAMPING", "DEFAULT_ROLLOFF_FACTOR", "DEFAULT_WHEEL_SPEED_LIMIT",
    "DESIGN_MARGIN", "DISTURBANCES", "EQUALITY_RTOL", "GROUPS", "MAX_GAIN_FACTOR", "MAX_SWEEPS",
    "STABILITY_TOLERANCE"
]
