"""Physical parameters of the reaction-boom satellite: frozen, validated, SI.

The classes mirror the members of the paper's Table 1 (*Analysis of a Wheel-Damped Reaction Boom Control System*;
docs/model.md, 'Geometry and parameters'): a uniform
boom (a STEM tube, or a section given by its mass per length and bending stiffness), a point tip
mass, the rigid main vehicle with the gimbal offset, the reaction wheel, the orbit and the boom's
structural damping.  :func:`nominal` is Table 1's satellite.

Conventions (docs/model.md, 'Sign conventions' and 'Geometry and parameters'):

* The gimbal joint sits at ``gimbal_offset = (g1, g2)`` from the vehicle's mass centre: ``g1`` across
  the boom, ``g2`` along the boom's nominal direction, positive toward the boom.
* ``Vehicle.pitch_inertia`` is the vehicle's inertia about its own mass centre for the orbit-plane
  (pitch) motion, *without* the reaction wheel rotor's spin inertia ``Wheel.inertia``; the wheel's
  mass is counted in ``Vehicle.mass``.
* The vehicle's own gravity-gradient pitch stiffness is proportional to roll minus yaw inertia.
  Table 1 gives no yaw inertia; ``yaw_inertia`` defaults to the roll inertia (no vehicle
  gravity-gradient torque of its own), a documented choice.

Choices the paper does not make, and their defaults: wheel inertia 0.05 kg m^2 (a small inertia
wheel), boom structural damping ratio 0.005 (lightly damped booms are 0.1-1 %:
docs/model.md, 'Choices not in the paper, and why'), geosynchronous
orbit (the nominal craft resembles ATS-F/G), rate ``2 pi / sidereal day``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

from .errors import ParameterError, check_finite
from .units import SIDEREAL_DAY, dimension_of, parse_quantity

#: Orbital rate of a geosynchronous orbit (rad/s): one revolution per sidereal day.
GEOSYNCHRONOUS_RATE = 2.0 * math.pi / SIDEREAL_DAY

#: Defaults for what Table 1 does not give (documented in the module docstring and README).
DEFAULT_WHEEL_INERTIA = 0.05  # kg m^2
DEFAULT_DAMPING_RATIO = 0.005


def _store(obj, name: str, value: float) -> None:
    """Keep the validated value (a Python float) in a frozen dataclass: an int or a numpy float32
    given by the caller would otherwise stay as given and lower the precision of derived values."""
    object.__setattr__(obj, name, value)


@dataclass(frozen=True)
class StemTube:
    """Closed thin-walled circular tube (STEM boom with interlocked seam).

    Parameters
    ----------
    diameter : float
        Tube diameter d (m).
    thickness : float
        Wall thickness t (m), thin: ``t < d / 2``.
    density : float
        Material density rho (kg/m^3).
    modulus : float
        Young's modulus E (Pa).
    """

    diameter: float
    thickness: float
    density: float
    modulus: float

    def __post_init__(self):
        for f in fields(self):
            _store(self, f.name, check_finite(f"boom.{f.name}", getattr(self, f.name), positive=True))
        if not self.thickness < self.diameter / 2:
            raise ParameterError(
                f"boom.thickness must be less than half the diameter ({self.diameter / 2!r} m), "
                f"got {self.thickness!r} m"
            )

    @property
    def area(self) -> float:
        """Cross-section area ``pi d t`` (m^2)."""
        return math.pi * self.diameter * self.thickness

    @property
    def second_moment(self) -> float:
        """Second moment of area ``pi d^3 t / 8`` (m^4)."""
        return math.pi * self.diameter**3 * self.thickness / 8.0

    @property
    def mass_per_length(self) -> float:
        """Mass per unit length ``rho pi d t`` (kg/m)."""
        return self.density * self.area

    @property
    def EI(self) -> float:
        """Bending stiffness ``E pi d^3 t / 8`` (N m^2)."""
        return self.modulus * self.second_moment


@dataclass(frozen=True)
class Section:
    """Boom cross-section given directly by its mass per length (kg/m) and bending stiffness EI (N m^2)."""

    mass_per_length: float
    EI: float

    def __post_init__(self):
        _store(self, "mass_per_length", check_finite("boom.mass_per_length", self.mass_per_length, positive=True))
        _store(self, "EI", check_finite("boom.bending_stiffness", self.EI, positive=True))


@dataclass(frozen=True)
class Boom:
    """Uniform Euler-Bernoulli boom.

    Parameters
    ----------
    length : float
        Boom length L from the gimbal joint to the tip (m).
    section : StemTube or Section
        The cross-section.
    """

    length: float
    section: StemTube | Section

    def __post_init__(self):
        _store(self, "length", check_finite("boom.length", self.length, positive=True))
        if not isinstance(self.section, StemTube | Section):
            raise ParameterError(
                f"boom.section must be a StemTube or a Section, got {type(self.section).__name__}"
            )

    @property
    def mass_per_length(self) -> float:
        """Boom mass per unit length (kg/m)."""
        return self.section.mass_per_length

    @property
    def EI(self) -> float:
        """Bending stiffness EI (N m^2)."""
        return self.section.EI

    @property
    def mass(self) -> float:
        """Boom mass M_u (kg), tip mass excluded."""
        return self.mass_per_length * self.length

    @property
    def pivot_inertia(self) -> float:
        """Inertia of the rigid uniform boom about the pivot, ``M_u L^2 / 3`` (kg m^2)."""
        return self.mass * self.length**2 / 3.0


@dataclass(frozen=True)
class TipMass:
    """Point tip mass M_T (kg), no rotary inertia."""

    mass: float

    def __post_init__(self):
        _store(self, "mass", check_finite("tip.mass", self.mass, nonnegative=True))


@dataclass(frozen=True)
class Vehicle:
    """Rigid main vehicle.

    Parameters
    ----------
    mass : float
        Vehicle mass M_F (kg), wheel included.
    pitch_inertia : float
        Principal inertia about the pitch axis, about the vehicle's mass centre (kg m^2), without the
        wheel rotor's spin inertia.
    roll_inertia : float
        Principal roll inertia (kg m^2), for the other plane.
    gimbal_offset : tuple of float
        ``(g1, g2)`` (m): gimbal joint from the vehicle's mass centre, across and along the boom.
    yaw_inertia : float, optional
        Principal yaw inertia (kg m^2); ``None`` means equal to ``roll_inertia`` (see the module
        docstring).
    """

    mass: float
    pitch_inertia: float
    roll_inertia: float
    gimbal_offset: tuple[float, float]
    yaw_inertia: float | None = field(default=None)

    def __post_init__(self):
        for name in ("mass", "pitch_inertia", "roll_inertia"):
            _store(self, name, check_finite(f"vehicle.{name}", getattr(self, name), positive=True))
        if self.yaw_inertia is not None:
            _store(self, "yaw_inertia", check_finite("vehicle.yaw_inertia", self.yaw_inertia, positive=True))
        g = self.gimbal_offset
        if not isinstance(g, tuple | list) or len(g) != 2:
            raise ParameterError(
                f"vehicle.gimbal_offset must be a pair (g1, g2) in m, got {g!r}"
            )
        object.__setattr__(
            self,
            "gimbal_offset",
            (check_finite("vehicle.gimbal_offset[0]", g[0]), check_finite("vehicle.gimbal_offset[1]", g[1])),
        )

    @property
    def roll_minus_yaw(self) -> float:
        """Roll minus yaw inertia (kg m^2): the vehicle's own gravity-gradient pitch stiffness is
        ``3 omega_0^2`` times this.  Zero when ``yaw_inertia`` is not given."""
        return 0.0 if self.yaw_inertia is None else self.roll_inertia - self.yaw_inertia


@dataclass(frozen=True)
class Wheel:
    """Reaction wheel rotor, spin inertia I_w (kg m^2) about the pitch axis."""

    inertia: float = DEFAULT_WHEEL_INERTIA

    def __post_init__(self):
        _store(self, "inertia", check_finite("wheel.inertia", self.inertia, positive=True))


@dataclass(frozen=True)
class Orbit:
    """Circular orbit of rate omega_0 (rad/s); 0 turns orbital and gravity-gradient terms off."""

    rate: float = GEOSYNCHRONOUS_RATE

    def __post_init__(self):
        _store(self, "rate", check_finite("orbit.rate", self.rate, nonnegative=True))


@dataclass(frozen=True)
class Damping:
    """Modal structural damping ratio of the boom's flexible modes (0 <= ratio < 1)."""

    ratio: float = DEFAULT_DAMPING_RATIO

    def __post_init__(self):
        _store(self, "ratio", check_finite("damping.ratio", self.ratio, nonnegative=True))
        if not self.ratio < 1:
            raise ParameterError(f"damping.ratio must be below 1, got {self.ratio!r}")


@dataclass(frozen=True)
class Config:
    """The whole satellite: every physical parameter the model needs, in SI."""

    boom: Boom
    tip: TipMass
    vehicle: Vehicle
    wheel: Wheel = field(default_factory=Wheel)
    orbit: Orbit = field(default_factory=Orbit)
    damping: Damping = field(default_factory=Damping)

    def __post_init__(self):
        for name, kind in (
            ("boom", Boom),
            ("tip", TipMass),
            ("vehicle", Vehicle),
            ("wheel", Wheel),
            ("orbit", Orbit),
            ("damping", Damping),
        ):
            if not isinstance(getattr(self, name), kind):
                raise ParameterError(
                    f"config.{name} must be a {kind.__name__}, got {type(getattr(self, name)).__name__}"
                )

    @property
    def tip_mass_ratio(self) -> float:
        """Tip-mass ratio mu = M_T / M_u (tip mass over boom mass)."""
        return self.tip.mass / self.boom.mass

    @property
    def total_mass(self) -> float:
        """Composite mass M_s = vehicle + boom + tip (kg)."""
        return self.vehicle.mass + self.boom.mass + self.tip.mass


#: Table 1 of the paper, in its own (English) units.  :func:`nominal` converts it.
TABLE_1 = {
    "boom.density": (0.9225e-2, "slug/in^3"),
    "boom.modulus": (1.9e7, "psi"),
    "boom.diameter": (0.5, "in"),
    "boom.thickness": (0.002, "in"),
    "boom.length": (150.0, "ft"),
    "tip.mass": (0.465, "slug"),
    "vehicle.mass": (42.88, "slug"),
    "vehicle.g1": (3.0, "ft"),
    "vehicle.g2": (5.0, "ft"),
    "vehicle.roll_inertia": (2820.0, "slug*ft^2"),
    "vehicle.pitch_inertia": (1930.0, "slug*ft^2"),
}


def nominal() -> Config:
    """The paper's nominal satellite (Table 1), in SI, with the documented defaults for the rest."""
    si = {key: parse_quantity(f"{value!r} {unit}", dimension_of(unit)) for key, (value, unit) in TABLE_1.items()}
    return Config(
        boom=Boom(
            length=si["boom.length"],
            section=StemTube(
                diameter=si["boom.diameter"],
                thickness=si["boom.thickness"],
                density=si["boom.density"],
                modulus=si["boom.modulus"],
            ),
        ),
        tip=TipMass(mass=si["tip.mass"]),
        vehicle=Vehicle(
            mass=si["vehicle.mass"],
            pitch_inertia=si["vehicle.pitch_inertia"],
            roll_inertia=si["vehicle.roll_inertia"],
            gimbal_offset=(si["vehicle.g1"], si["vehicle.g2"]),
        ),
        wheel=Wheel(),
        orbit=Orbit(),
        damping=Damping(),
    )
