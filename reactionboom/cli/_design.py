"""The design a command works on: ``--config`` read once, then the model and loop options over it.

Precedence, for every command: an option given on the command line wins over the ``--config`` file,
and the file wins over the defaults (``rlocus --modes 4 --config design.toml`` uses 4 modes even when
the file's ``[model]`` says 16).  The file is read and validated whole once per command
(:func:`reactionboom.config.load_design`); ``params`` reads it at the bottom layer only
(:func:`design_file`), without python-control.
"""

from __future__ import annotations

import dataclasses

from ..config.document import BASIS_NAMES, known_bases
from ..errors import ReactionBoomError
from ..law import law_parameters
from ..units import DIMENSIONLESS, RATE, TIME, dimension_of, quantity
from ._common import OptionError, option_quantity

#: Defaults of the model options (as :data:`reactionboom.model.DEFAULT_N_MODES` and ``DEFAULT_BASIS``,
#: which importing would cost the start-up of every command; tests/test_cli_model.py checks they agree).
DEFAULT_N_MODES, DEFAULT_BASIS = 21, "pin-free-tip-residual"
#: ``--gains`` names, from the declaration of the control law's parameters.
GAINS = {p.name: p for p in law_parameters(kind="gain")}


def add_config_option(parser) -> None:
    parser.add_argument(
        "--config", metavar="FILE", default=None,
        help="TOML design file: satellite, loops, [model] (missing values come from the paper's nominal "
        "satellite and the default loops; options given here override the file)",
    )


def add_model_options(parser) -> None:
    """``--config --modes --basis --orbit-rate --damping`` (the plant)."""
    add_config_option(parser)
    parser.add_argument(
        "--modes", type=int, metavar="N", default=None,
        help=f"number of flexible boom modes (default: the --config file's [model], else {DEFAULT_N_MODES})",
    )
    parser.add_argument(
        "--basis", metavar="B", default=None,
        help=f"modal basis of the boom: {', '.join(BASIS_NAMES)} or any registered one (default: the "
        f"--config file's [model], else {DEFAULT_BASIS}; the paper's is pin-free)",
    )
    parser.add_argument(
        "--orbit-rate", metavar="R", default=None,
        help="orbital rate in rad/s or as a quantity ('1 rev/day'); 0 turns orbital and "
        "gravity-gradient terms off (default: the configuration's, geosynchronous)",
    )
    parser.add_argument(
        "--damping", metavar="Z", default=None,
        help="modal structural damping ratio of the boom (default: the configuration's, 0.005)",
    )


def add_gains_option(parser) -> None:
    names = ", ".join(f"{n} in {p.unit}" for n, p in GAINS.items())
    parser.add_argument(
        "--gains", metavar="K_B=..,D_B=..", default=None,
        help=f"loop gains overriding the configuration's [gimbal_loop]/[wheel_loop] (SI: {names}; quantity "
        "strings accepted)",
    )


def add_delay_option(parser) -> None:
    parser.add_argument("--delay", metavar="S", default=None, help="rate pick-off delay (s, or '100 ms')")


# --- reading the file once -------------------------------------------------------------------------------
def design_file(args):
    """The ``--config`` file read and validated whole at the bottom layer (cached on ``args``)."""
    cached = getattr(args, "_design_file", None)
    if cached is None:
        from ..config.document import read_design_file

        cached = read_design_file(getattr(args, "config", None))
        args._design_file = cached
    return cached


def design(args):
    """The :class:`~reactionboom.config.design.Design` of ``--config`` (and ``--check``), read once."""
    cached = getattr(args, "_design", None)
    if cached is None:
        from ..config.design import design_from_file
        from ..config.spec import load_spec

        check = getattr(args, "check", None)
        cached = design_from_file(design_file(args), spec=None if check is None else load_spec(check))
        args._design = cached
    return cached


def model_config(args):
    """The satellite of ``--config`` with ``--orbit-rate`` and ``--damping`` applied."""
    from ..params import Damping, Orbit

    config = design_file(args).config
    if getattr(args, "orbit_rate", None) is not None:
        config = dataclasses.replace(config, orbit=Orbit(option_quantity("--orbit-rate", args.orbit_rate, RATE)))
    if getattr(args, "damping", None) is not None:
        config = dataclasses.replace(config, damping=Damping(option_quantity("--damping", args.damping,
                                                                             DIMENSIONLESS)))
    return config


def model_options(args) -> tuple[int, str]:
    """``(n_modes, basis)``: the options, else the file's ``[model]``, else the defaults; both checked."""
    given = design_file(args).model
    n_modes = args.modes if args.modes is not None else given.n_modes or DEFAULT_N_MODES
    basis = args.basis if args.basis is not None else given.basis or DEFAULT_BASIS
    if args.modes is not None and args.modes < 1:  # as reactionboom.model.check_n_modes, without importing it
        raise OptionError(f"n_modes must be a positive integer (number of flexible modes), got {args.modes!r}")
    if args.basis is not None:
        check_basis_option("--basis", args.basis)
    return n_modes, basis


def check_model_args(args) -> None:
    """Refuse a bad ``--config`` file, ``--modes``, ``--basis``, ``--orbit-rate`` or ``--damping`` at the bottom
    layer, before a command imports python-control or scipy.optimize (a bad option costs no start-up)."""
    model_options(args)
    model_config(args)


def check_basis_option(option: str, basis: str) -> None:
    """Refuse a basis the registry does not know, naming the option (:func:`config.document.known_bases`)."""
    if basis not in known_bases():
        raise OptionError(f"{option} {basis!r}: expected one of {', '.join(known_bases())}")


def build_model(args):
    """The :class:`~reactionboom.statespace.BoomModel` of the model options."""
    n_modes, basis = model_options(args)
    config = model_config(args)  # the options checked before the model's imports
    from ..statespace import BoomModel

    return BoomModel(config, n_modes=n_modes, basis=basis)


# --- the loops --------------------------------------------------------------------------------------------
def parse_gains(text: str) -> dict[str, float]:
    """``"K_B=4e-3,D_B=3.7"`` -> ``{"K_B": 0.004, "D_B": 3.7}`` (SI numbers or quantity strings)."""
    out = {}
    for item in text.split(","):
        name, sep, value = item.partition("=")
        name, value = name.strip(), value.strip()
        if not sep or not name or not value:
            raise OptionError(f"--gains: expected NAME=VALUE[,NAME=VALUE...], got {text!r}")
        if name not in GAINS:
            raise OptionError(f"--gains: unknown gain {name!r}; accepted: {', '.join(GAINS)}")
        if name in out:
            raise OptionError(f"--gains: {name} given twice")
        try:
            out[name] = quantity(value, dimension_of(GAINS[name].unit))
        except ReactionBoomError as exc:
            raise OptionError(f"--gains: {name}={value}: {exc}") from None
    return out


def with_gains(gimbal, wheel, gains: dict):
    """The loops with ``gains`` (from :func:`parse_gains`) applied."""
    gimbal = dataclasses.replace(gimbal, **{k: v for k, v in gains.items() if GAINS[k].loop == "gimbal"})
    wheel = dataclasses.replace(wheel, **{k: v for k, v in gains.items() if GAINS[k].loop == "wheel"})
    return gimbal, wheel


def delay_option(args):
    """``--delay`` in s (``None`` when not given)."""
    delay = getattr(args, "delay", None)
    return None if delay is None else option_quantity("--delay", delay, TIME, nonnegative=True)


def loops_from_args(args):
    """``(GimbalLoop, WheelLoop)``: the ``--config`` file's loops (defaults when absent), the ``--check``
    spec's loop tables over them, then ``--gains`` and ``--delay``."""
    d = design(args)
    gimbal, wheel = d.loops
    if d.spec is not None and d.spec.loop_tables:
        from ..config.loops import loops_from_dict

        gimbal, wheel = loops_from_dict(d.spec.loop_tables, source=d.spec.source, gimbal=gimbal, wheel=wheel)
    gimbal, wheel = with_gains(gimbal, wheel, parse_gains(args.gains) if getattr(args, "gains", None) else {})
    delay = delay_option(args)
    if delay is not None:
        gimbal = dataclasses.replace(gimbal, delay=delay)
    return gimbal, wheel
