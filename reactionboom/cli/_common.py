"""Options and helpers shared by the sub-commands."""

from __future__ import annotations

import json
import math
import sys

from ..config import load_config


def add_config_option(parser) -> None:
    parser.add_argument(
        "--config", metavar="FILE", default=None,
        help="TOML configuration file (missing values come from the paper's nominal satellite)",
    )


def resolved_config(args):
    """The configuration named by ``--config`` (nominal when absent)."""
    return load_config(args.config)


def print_json(obj) -> None:
    """Print one JSON object; NaN and infinity are refused (they are not JSON)."""
    json.dump(obj, sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")


def finite_or_none(x: float):
    return x if math.isfinite(x) else None


def add_model_options(parser, *, modes_default=None) -> None:
    """``--config --modes --basis --orbit-rate --damping`` (the plant)."""
    from ..model import BASES, DEFAULT_BASIS, DEFAULT_N_MODES

    add_config_option(parser)
    parser.add_argument(
        "--modes", type=int, metavar="N", default=DEFAULT_N_MODES if modes_default is None else modes_default,
        help=f"number of flexible boom modes (default {DEFAULT_N_MODES})",
    )
    parser.add_argument(
        "--basis", choices=list(BASES), default=DEFAULT_BASIS,
        help=f"modal basis of the boom (default {DEFAULT_BASIS}; the paper's is pin-free)",
    )
    parser.add_argument(
        "--orbit-rate", metavar="R", default=None,
        help="orbital rate in rad/s or as a quantity ('1 rev/day'); 0 turns orbital and "
        "gravity-gradient terms off (default: the configuration's, geosynchronous)",
    )
    parser.add_argument(
        "--damping", metavar="Z", type=float, default=None,
        help="modal structural damping ratio of the boom (default: the configuration's, 0.005)",
    )


def model_config(args):
    """The configuration of ``--config`` with ``--orbit-rate`` and ``--damping`` applied."""
    import dataclasses

    from ..params import Damping, Orbit
    from ..units import RATE, parse_quantity

    config = resolved_config(args)
    if args.orbit_rate is not None:
        text = args.orbit_rate
        try:
            value = float(text)
        except ValueError:
            value = parse_quantity(text, RATE)
        config = dataclasses.replace(config, orbit=Orbit(value))
    if args.damping is not None:
        config = dataclasses.replace(config, damping=Damping(args.damping))
    return config


def build_model(args):
    """The :class:`~reactionboom.statespace.BoomModel` of the model options."""
    from ..statespace import BoomModel

    return BoomModel(model_config(args), n_modes=args.modes, basis=args.basis)
