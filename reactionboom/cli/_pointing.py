"""``reactionboom pointing``: the pointing budget (sensor noise, disturbance spectra) of a design; and the actuator
and sensor limits of ``step --nonlinear`` (from ``[actuators]``, ``[sensors]`` and options)."""

from __future__ import annotations

from ..units import DIMENSIONLESS, RATE, TORQUE
from ._common import OptionError, option_quantity, print_json
from ._design import (
    add_gains_option,
    add_model_options,
    build_model,
    check_model_args,
    design_file,
    loops_from_args,
)

#: ``step --nonlinear`` limit options: option -> (Limits field, config table, config key, dimension).
LIMIT_OPTIONS = {
    "--gimbal-torque-limit": ("gimbal_torque", "actuators", "gimbal_torque_limit", TORQUE),
    "--wheel-torque-limit": ("wheel_torque", "actuators", "wheel_torque_limit", TORQUE),
    "--wheel-speed-limit": ("wheel_speed", "actuators", "wheel_speed_limit", RATE),
    "--attitude-quantum": ("attitude_quantum", "sensors", "attitude_quantum", DIMENSIONLESS),
}


def add_limit_options(parser) -> None:
    g = parser.add_argument_group("actuator and sensor limits (--nonlinear; default: the --config file's "
                                  "[actuators] and [sensors])")
    g.add_argument("--gimbal-torque-limit", metavar="T", default=None, help="gimbal torquer saturation (N*m)")
    g.add_argument("--wheel-torque-limit", metavar="T", default=None, help="wheel motor saturation (N*m)")
    g.add_argument("--wheel-speed-limit", metavar="W", default=None,
                   help="wheel speed limit (rad/s, or '500 rev/min' style quantities): the drive's speed limiter")
    g.add_argument("--attitude-quantum", metavar="Q", default=None, help="attitude sensor quantum (rad, or '0.01 deg')")


def limit_options_given(args) -> list[str]:
    return [o for o in LIMIT_OPTIONS if getattr(args, o[2:].replace("-", "_")) is not None]


def limits_from_args(args, rate_quantum: float | None):
    """``(limits, rate_quantum)`` of ``step --nonlinear``: the :class:`~reactionboom.limits.Limits` of the options
    over the file's ``[actuators]`` and ``[sensors]`` (``None`` when only the rate is quantised, so such a
    response is reported as before), and the rate quantum (``--quantum``, else the file's, else 0)."""
    from ..limits import Limits

    flight = design_file(args).flight
    values = {}
    for option, (name, table, key, dim) in LIMIT_OPTIONS.items():
        text = getattr(args, option[2:].replace("-", "_"))
        if text is not None:
            values[name] = option_quantity(option, text, dim, positive=True)
        elif key in flight.get(table, {}):
            values[name] = flight[table][key]
    if rate_quantum is None:
        rate_quantum = flight.get("sensors", {}).get("rate_quantum", 0.0)
    return (Limits(**values) if values else None), rate_quantum


# --- pointing ----------------------------------------------------------------------------------------------
def register(sub) -> None:
    from ..config.flight import FLIGHT_SCHEMA

    keys = ", ".join(FLIGHT_SCHEMA["noise"])
    p = sub.add_parser(
        "pointing",
        help="pointing budget: steady-state RMS of attitude, angles, deflection, wheel speed and torques under "
        "sensor noise and disturbances, with the largest contributors",
        description="The closed loop's steady-state response to attitude-sensor and rate pick-off noise and to the "
        "disturbance torque on the boom (white, or an RMS in a bandwidth; the solar torque's constant part and its "
        "orbital and twice-orbital components), by Lyapunov solves and the frequency response "
        "(reactionboom.pointing, docs/pointing.md). Levels come from the --config file's [noise] table and --noise "
        "KEY=VALUE options (the same keys; options win). Prints, per output, the mean (constant torque), the RMS of "
        "the fluctuation and the total, with the largest contributors, and the closed-loop modes' shares of the "
        "attitude error.",
    )
    p.add_argument("--noise", metavar="KEY=VALUE", action="append", default=[],
                   help=f"a noise or disturbance level, as in [noise] ({keys}); may be repeated")
    add_gains_option(p)
    add_model_options(p)
    p.add_argument("--json", action="store_true", help="print the budget as one JSON object")
    p.set_defaults(func=run)


def _noise_values(args) -> dict:
    from ..config.flight import flight_values
    from ..errors import ConfigError

    values = dict(design_file(args).flight.get("noise", {}))
    given = {}
    for item in args.noise:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise OptionError(f"--noise: expected KEY=VALUE, got {item!r}")
        given[key.strip()] = value.strip()
    try:
        values.update(flight_values("--noise", "noise", given))
    except ConfigError as exc:
        raise OptionError(str(exc).replace("--noise: [noise] ", "--noise ")) from None
    for s in ("attitude", "rate", "torque"):  # an option's form replaces the file's
        if f"{s}_psd" in given:
            values.pop(f"{s}_rms", None)
            values.pop(f"{s}_bandwidth", None)
        elif f"{s}_rms" in given or f"{s}_bandwidth" in given:
            values.pop(f"{s}_psd", None)
    return values


def noise_spec(values: dict):
    """The :class:`~reactionboom.pointing.NoiseSpec` of ``[noise]`` values."""
    from ..pointing import NoiseSpec, Random

    sources = {}
    for s in ("attitude", "rate", "torque"):
        if f"{s}_psd" in values:
            sources[s] = Random(psd=values[f"{s}_psd"])
        elif f"{s}_rms" in values or f"{s}_bandwidth" in values:
            if not (f"{s}_rms" in values and f"{s}_bandwidth" in values):
                raise OptionError(f"--noise: {s} noise needs both {s}_rms and {s}_bandwidth (or {s}_psd)")
            sources[s] = Random(rms=values[f"{s}_rms"], bandwidth=values[f"{s}_bandwidth"])
    return NoiseSpec(**sources, constant=values.get("solar_torque", 0.0),
                     orbital=values.get("solar_torque_orbital", 0.0),
                     twice_orbital=values.get("solar_torque_twice_orbital", 0.0))


def run(args) -> int:
    check_model_args(args)  # before the imports (the noise's checks need the pointing module)
    from ..pointing import pointing_budget

    spec = noise_spec(_noise_values(args))
    if not spec.sources():
        raise OptionError("no noise or disturbance given: add a [noise] table to --config or --noise KEY=VALUE")
    gimbal, wheel = loops_from_args(args)
    model = build_model(args)
    limit = design_file(args).flight.get("actuators", {}).get("wheel_speed_limit")
    budget = pointing_budget(model, gimbal, wheel, noise=spec, wheel_speed_limit=limit)
    if args.json:
        print_json({"basis": model.basis, "n_modes": model.n_modes, **budget.as_dict()})
    else:
        print(f"pointing budget, {model.n_modes} {model.basis} modes; sources: {', '.join(spec.sources())}")
        print(budget.report())
    return 0
