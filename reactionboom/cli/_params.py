"""``reactionboom params``: the resolved configuration with derived quantities."""

from __future__ import annotations

from ..units import to_unit
from ._common import print_json
from ._design import add_config_option, design_file


def register(sub) -> None:
    p = sub.add_parser(
        "params",
        help="print the resolved configuration and derived quantities (SI and the paper's units)",
        description="Print the resolved configuration with derived quantities, in SI and in the "
        "paper's English units.",
    )
    add_config_option(p)
    p.add_argument("--json", action="store_true", help="print one JSON object (SI values)")
    p.set_defaults(func=run)


def rows(config):
    """(key, SI value, SI unit, English value, English unit) for every field and derived quantity."""
    boom, sec, veh = config.boom, config.boom.section, config.vehicle
    out = [("boom_length", boom.length, "m", "ft")]
    if hasattr(sec, "diameter"):
        out += [
            ("boom_diameter", sec.diameter, "m", "in"),
            ("boom_thickness", sec.thickness, "m", "in"),
            ("boom_density", sec.density, "kg/m^3", "slug/in^3"),
            ("boom_modulus", sec.modulus, "Pa", "psi"),
        ]
    out += [
        ("boom_mass_per_length", boom.mass_per_length, "kg/m", "slug/ft"),
        ("boom_EI", boom.EI, "N*m^2", "lbf*ft^2"),
        ("boom_mass", boom.mass, "kg", "slug"),
        ("boom_pivot_inertia", boom.pivot_inertia, "kg*m^2", "slug*ft^2"),
        ("tip_mass", config.tip.mass, "kg", "slug"),
        ("tip_mass_ratio", config.tip_mass_ratio, "", ""),
        ("vehicle_mass", veh.mass, "kg", "slug"),
        ("vehicle_pitch_inertia", veh.pitch_inertia, "kg*m^2", "slug*ft^2"),
        ("vehicle_roll_inertia", veh.roll_inertia, "kg*m^2", "slug*ft^2"),
        ("vehicle_yaw_inertia", veh.roll_inertia if veh.yaw_inertia is None else veh.yaw_inertia,
         "kg*m^2", "slug*ft^2"),
        ("gimbal_offset_g1", veh.gimbal_offset[0], "m", "ft"),
        ("gimbal_offset_g2", veh.gimbal_offset[1], "m", "ft"),
        ("wheel_inertia", config.wheel.inertia, "kg*m^2", "slug*ft^2"),
        ("orbit_rate", config.orbit.rate, "rad/s", "deg/h"),
        ("damping_ratio", config.damping.ratio, "", ""),
        ("total_mass", config.total_mass, "kg", "slug"),
    ]
    return [(k, v, u, to_unit(v, e) if e else v, e) for k, v, u, e in out]


def run(args) -> int:
    config = design_file(args).config  # the whole file is validated (loop tables and [model] too)
    table = rows(config)
    if args.json:
        print_json({key: value for key, value, *_ in table})
        return 0
    print(f"{'quantity':<24}{'SI':>16} {'unit':<10}{'paper units':>16} {'unit'}")
    for key, si, unit, eng, eunit in table:
        print(f"{key:<24}{si:>16.6g} {unit:<10}{eng:>16.6g} {eunit}")
    return 0
