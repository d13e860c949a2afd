"""The satellite's tables of a configuration file: one table per part of the satellite, values with units.

Example (every key optional; what a file does not give comes from :func:`reactionboom.nominal`)::

    [boom]
    length = "150 ft"            # or a bare number in SI (m)
    diameter = "0.5 in"
    thickness = "0.002 in"
    density = "0.9225e-2 slug/in^3"
    modulus = "1.9e7 psi"
    # or, instead of the tube: mass_per_length = "0.0167 kg/m" and bending_stiffness = "5.35 N*m^2"

    [tip]
    mass = "0.465 slug"

    [vehicle]
    mass = "42.88 slug"
    pitch_inertia = "1930 slug*ft^2"
    roll_inertia = "2820 slug*ft^2"
    yaw_inertia = "2820 slug*ft^2"
    gimbal_offset = ["3 ft", "5 ft"]

    [wheel]
    inertia = "0.05 kg*m^2"

    [orbit]
    rate = "7.2921e-5 rad/s"     # 0 turns orbital and gravity-gradient terms off

    [damping]
    ratio = 0.005

Rules: a ``[boom]`` table gives either tube keys (merged with the nominal tube) or both
``mass_per_length`` and ``bending_stiffness`` (and then no tube key).  Unknown tables or keys, values
of the wrong dimension, non-positive or non-finite values raise :class:`ConfigError` naming the file,
the key, the value and what is accepted.
"""

from __future__ import annotations

import dataclasses

from .. import units
from ..errors import ConfigError, ParameterError
from ..params import Boom, Config, Section, StemTube, nominal
from .flight import FLIGHT_TABLES
from .reading import check_keys, check_tables, read_toml, remap_error, table_quantity

#: Accepted keys of each table and their physical dimension.
SCHEMA: dict[str, dict[str, tuple[int, int, int]]] = {
    "boom": {
        "length": units.LENGTH,
        "diameter": units.LENGTH,
        "thickness": units.LENGTH,
        "density": units.DENSITY,
        "modulus": units.PRESSURE,
        "mass_per_length": units.LINEAR_DENSITY,
        "bending_stiffness": units.BENDING_STIFFNESS,
    },
    "tip": {"mass": units.MASS},
    "vehicle": {
        "mass": units.MASS,
        "pitch_inertia": units.INERTIA,
        "roll_inertia": units.INERTIA,
        "yaw_inertia": units.INERTIA,
        "gimbal_offset": units.LENGTH,
    },
    "wheel": {"inertia": units.INERTIA},
    "orbit": {"rate": units.RATE},
    "damping": {"ratio": units.DIMENSIONLESS},
}

#: Tables of the control loops (:mod:`reactionboom.config.loop_tables`); :func:`config_from_dict` accepts
#: them and leaves them to their reader.
OTHER_TABLES: tuple[str, ...] = ("gimbal_loop", "wheel_loop")
#: The model table (:mod:`reactionboom.config.document`), likewise accepted and left to its reader.
MODEL_TABLE = "model"
#: The uncertain parameters (:mod:`reactionboom.config.uncertainty`), likewise accepted and left to their reader.
UNCERTAINTY_TABLE = "uncertainty"

_TUBE_KEYS = ("diameter", "thickness", "density", "modulus")
_DIRECT_KEYS = ("mass_per_length", "bending_stiffness")


def _quantity(source: str, table: str, key: str, value, dimension) -> float:
    return table_quantity(f"{source}: [{table}] {key} = {value!r}", value, dimension)


def _table_values(source: str, table: str, entries) -> dict:
    schema = SCHEMA[table]
    out = {}
    for key, value in check_keys(source, table, entries, schema).items():
        if key == "gimbal_offset":
            if not isinstance(value, list) or len(value) != 2:
                raise ConfigError(
                    f"{source}: [{table}] gimbal_offset = {value!r}: expected a list of two lengths "
                    f'[g1, g2], e.g. ["3 ft", "5 ft"]'
                )
            out[key] = tuple(
                _quantity(source, table, f"gimbal_offset[{i}]", v, schema[key]) for i, v in enumerate(value)
            )
        else:
            out[key] = _quantity(source, table, key, value, schema[key])
    return out


def _build(source: str, table: str, raw: dict, builder, *args, **kwargs):
    """Call a parameter constructor, its validation error remapped to the file's key (:func:`remap_error`)."""
    try:
        return builder(*args, **kwargs)
    except ParameterError as exc:
        raise remap_error(source, table, raw, exc) from None


def _boom(source: str, values: dict, base: Boom, raw: dict) -> Boom:
    length = values.get("length", base.length)
    direct = [k for k in _DIRECT_KEYS if k in values]
    tube = [k for k in _TUBE_KEYS if k in values]
    if direct:
        if tube:
            raise ConfigError(
                f"{source}: [boom] gives both tube keys ({', '.join(tube)}) and section keys "
                f"({', '.join(direct)}); give either the tube (diameter, thickness, density, modulus) "
                "or both mass_per_length and bending_stiffness"
            )
        if len(direct) != 2:
            raise ConfigError(
                f"{source}: [boom] gives {direct[0]} alone; give both mass_per_length and "
                "bending_stiffness (or the tube keys instead)"
            )
        section = _build(
            source, "boom", raw, Section,
            mass_per_length=values["mass_per_length"], EI=values["bending_stiffness"],
        )
    elif tube:
        if not isinstance(base.section, StemTube):
            raise ConfigError(
                f"{source}: [boom] gives tube keys ({', '.join(tube)}) but the base boom has no tube "
                "to merge them with; give all of diameter, thickness, density and modulus"
            )
        section = _build(
            source, "boom", raw, dataclasses.replace, base.section, **{k: values[k] for k in tube}
        )
    else:
        section = base.section
    return _build(source, "boom", raw, Boom, length=length, section=section)


def config_from_dict(data: dict, *, source: str = "<config>", base: Config | None = None) -> Config:
    """Build a :class:`Config` from parsed TOML, filling what is missing from ``base`` (nominal).

    Parameters
    ----------
    data : dict
        Parsed TOML (tables of key -> number or quantity string).
    source : str
        Name used in error messages (the file name).
    base : Config, optional
        Where missing values come from; :func:`reactionboom.nominal` by default.
    """
    base = nominal() if base is None else base
    check_tables(source, data, (*SCHEMA, *OTHER_TABLES, MODEL_TABLE, UNCERTAINTY_TABLE, *FLIGHT_TABLES))
    for table, entries in data.items():
        if table in SCHEMA and not isinstance(entries, dict):
            raise ConfigError(f"{source}: {table} must be a table [{table}], got {entries!r}")
    values = {table: _table_values(source, table, data.get(table, {})) for table in SCHEMA}

    def part(table, current):
        if not values[table]:
            return current
        return _build(source, table, data.get(table, {}), dataclasses.replace, current, **values[table])

    boom = _boom(source, values["boom"], base.boom, data.get("boom", {})) if values["boom"] else base.boom
    return Config(
        boom=boom,
        tip=part("tip", base.tip),
        vehicle=part("vehicle", base.vehicle),
        wheel=part("wheel", base.wheel),
        orbit=part("orbit", base.orbit),
        damping=part("damping", base.damping),
    )


def load_config(path=None) -> Config:
    """Read a configuration file; ``None`` gives the nominal satellite.

    Raises
    ------
    ConfigError
        Naming the file, the key, the value and what is accepted.
    """
    if path is None:
        return nominal()
    return config_from_dict(read_toml(path), source=str(path))


def config_toml(config) -> str:
    """The satellite of a :class:`~reactionboom.params.Config` as configuration tables (SI, exact): the
    inverse of :func:`config_from_dict`."""
    b, v = config.boom, config.vehicle
    lines = ["[boom]", f'length = "{b.length!r} m"']
    if isinstance(b.section, StemTube):
        s = b.section
        lines += [f'diameter = "{s.diameter!r} m"', f'thickness = "{s.thickness!r} m"',
                  f'density = "{s.density!r} kg/m^3"', f'modulus = "{s.modulus!r} Pa"']
    else:
        lines += [f'mass_per_length = "{b.mass_per_length!r} kg/m"', f'bending_stiffness = "{b.EI!r} N*m^2"']
    lines += ["", "[tip]", f'mass = "{config.tip.mass!r} kg"', "", "[vehicle]", f'mass = "{v.mass!r} kg"',
              f'pitch_inertia = "{v.pitch_inertia!r} kg*m^2"', f'roll_inertia = "{v.roll_inertia!r} kg*m^2"']
    if v.yaw_inertia is not None:
        lines.append(f'yaw_inertia = "{v.yaw_inertia!r} kg*m^2"')
    g1, g2 = v.gimbal_offset
    lines += [f'gimbal_offset = ["{g1!r} m", "{g2!r} m"]', "", "[wheel]",
              f'inertia = "{config.wheel.inertia!r} kg*m^2"', "", "[orbit]", f'rate = "{config.orbit.rate!r} rad/s"',
              "", "[damping]", f"ratio = {config.damping.ratio!r}", ""]
    return "\n".join(lines)
