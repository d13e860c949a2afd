"""The ``reactionboom`` command line.

Each sub-command lives in its own module of this package with a ``register(subparsers)`` function;
:func:`main` assembles them.  Bad input prints one line on stderr and exits with status 2.
"""

from __future__ import annotations

import argparse
import os
import sys

from .. import __version__
from ..errors import ReactionBoomError
from . import (
    _bode,
    _discretize,
    _export,
    _loops,
    _modes,
    _nyquist,
    _params,
    _pointing,
    _robust,
    _sample_rate,
    _spin,
    _study,
    _tune,
)

#: Sub-command modules, in the order ``--help`` lists them.
COMMANDS = (_params, _modes, _bode, _loops, _tune, _robust, _study, _spin, _nyquist, _discretize, _sample_rate, _export,
            _pointing)


class UsageError(ReactionBoomError):
    """Bad command-line usage (unknown option, missing value)."""


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are exceptions (printed as one line by :func:`main`)."""

    def error(self, message):
        raise UsageError(f"{self.prog}: {message}")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="reactionboom",
        description="Control-design toolbox for the wheel-damped reaction boom satellite.",
    )
    parser.add_argument("--version", action="version", version=f"reactionboom {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for module in COMMANDS:
        module.register(sub)
    return parser


def main(argv=None) -> int:
    """Run the command line with ``argv`` (``sys.argv[1:]`` by default); return the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return 2
        return int(args.func(args) or 0)
    except ReactionBoomError as exc:
        print(f"reactionboom: error: {exc}".replace("\n", " "), file=sys.stderr)
        return 2
    except ArithmeticError as exc:  # e.g. length = "1e300 m" (finite, its powers not), a bandwidth of 1e-300 Hz
        reason = exc.args[-1] if exc.args else type(exc).__name__
        print(f"reactionboom: error: a computation failed ({reason}): an input is outside any physical range",
              file=sys.stderr)
        return 2
    except MemoryError:  # e.g. --modes 300000
        print("reactionboom: error: out of memory: the problem asked for is too large (--modes, --points?)",
              file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into `head` and the like
        sys.stdout = open(os.devnull, "w")  # silence the flush at exit
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
