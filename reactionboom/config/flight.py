"""The flight-hardware tables of a configuration file: ``[actuators]``, ``[sensors]`` and ``[noise]``, as plain SI
values (bottom layer: no python-control).

Example (every key optional)::

    [actuators]
    gimbal_torque_limit = "0.005 N*m"    # the gimbal torquer saturates (N m)
    wheel_torque_limit = "0.02 N*m"      # the wheel motor saturates (N m)
    wheel_speed_limit = "50 rad/s"       # the wheel drive's speed limiter (also the momentum capacity)

    [sensors]
    attitude_quantum = "0.005 deg"       # the attitude sensor's quantum
    rate_quantum = "1e-7 rad/s"          # the rate pick-off's quantum

    [noise]
    attitude_rms = "0.01 deg"            # attitude-sensor noise: rms in a (noise-equivalent) bandwidth ...
    attitude_bandwidth = "1 Hz"
    rate_psd = "1e-14 rad^2/s^2/Hz"      # ... or white with a one-sided density
    torque_psd = "1e-12 N^2*m^2/Hz"      # white part of the disturbance torque on the boom
    solar_torque = "1e-5 N*m"            # the solar torque's constant part (any sign)
    solar_torque_orbital = "5e-6 N*m"    # its components at the orbital rate and at twice it (amplitudes)
    solar_torque_twice_orbital = "2e-6 N*m"

Densities are one-sided and read like every quantity (``Hz = 2 pi rad/s``), so their SI value is per rad/s;
a bare number is that SI value.  Limits, quanta, densities, RMS values and bandwidths must be positive (leave a
key out for none); each noise source is a density or an RMS with a bandwidth.  Errors are one line naming the
file, the table, the key and the value (:mod:`reactionboom.config.reading`).
"""

from __future__ import annotations

from .. import units
from ..errors import ConfigError
from .reading import check_keys, table_quantity

_RATE_PSD = (0, 0, -1)  # (rad/s)^2 per rad/s
_TORQUE_PSD = (2, 4, -3)  # (N m)^2 per rad/s
#: Keys of each table, their dimension, and whether the value must be positive (else any finite value).
FLIGHT_SCHEMA: dict[str, dict[str, tuple[tuple[int, int, int], bool]]] = {
    "actuators": {"gimbal_torque_limit": (units.TORQUE, True), "wheel_torque_limit": (units.TORQUE, True),
                  "wheel_speed_limit": (units.RATE, True)},
    "sensors": {"attitude_quantum": (units.DIMENSIONLESS, True), "rate_quantum": (units.RATE, True)},
    "noise": {"attitude_psd": (units.TIME, True), "attitude_rms": (units.DIMENSIONLESS, True),
              "attitude_bandwidth": (units.RATE, True), "rate_psd": (_RATE_PSD, True),
              "rate_rms": (units.RATE, True), "rate_bandwidth": (units.RATE, True),
              "torque_psd": (_TORQUE_PSD, True), "torque_rms": (units.TORQUE, True),
              "torque_bandwidth": (units.RATE, True), "solar_torque": (units.TORQUE, False),
              "solar_torque_orbital": (units.TORQUE, True), "solar_torque_twice_orbital": (units.TORQUE, True)},
}
FLIGHT_TABLES = tuple(FLIGHT_SCHEMA)
_NAMES = {_RATE_PSD: "rate density ((rad/s)^2/Hz)", _TORQUE_PSD: "torque density (N^2*m^2/Hz)",
          units.TIME: "angle density (rad^2/Hz)"}
#: The random noise sources of ``[noise]``.
NOISE_SOURCES = ("attitude", "rate", "torque")


def flight_values(source: str, table: str, entries) -> dict:
    """One table's validated SI values (keys as in the file)."""
    schema = FLIGHT_SCHEMA[table]
    entries = check_keys(source, table, entries, tuple(schema))
    out = {}
    for key, value in entries.items():
        dimension, positive = schema[key]
        where = f"{source}: [{table}] {key} = {value!r}"
        name = _NAMES.get(dimension) if table == "noise" and key.endswith("_psd") else None
        si = table_quantity(where, value, dimension, name=name)
        if positive and not si > 0:
            raise ConfigError(f"{where}: must be positive (leave the key out for none)")
        out[key] = si
    if table == "noise":
        for s in NOISE_SOURCES:
            given = {k for k in (f"{s}_psd", f"{s}_rms", f"{s}_bandwidth") if k in out}
            if given and given not in ({f"{s}_psd"}, {f"{s}_rms", f"{s}_bandwidth"}):
                raise ConfigError(f"{source}: [noise] {s} noise: give {s}_psd, or {s}_rms with {s}_bandwidth "
                                  f"(got {', '.join(sorted(given))})")
    return out


def flight_tables(source: str, data) -> dict:
    """``{"actuators": {...}, "sensors": {...}, "noise": {...}}``: the tables given, validated."""
    return {t: flight_values(source, t, data[t]) for t in FLIGHT_TABLES if t in data}


__all__ = ["FLIGHT_SCHEMA", "FLIGHT_TABLES", "NOISE_SOURCES", "flight_tables", "flight_values"]
