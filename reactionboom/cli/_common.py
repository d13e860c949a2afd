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
