"""Helpers shared by the sub-commands: quantities on the command line, output files, JSON, the poles table.

Output files (every ``-o/--output`` figure, ``--csv`` table and ``--write-config`` design):

* checked before any computation: the directory must exist, the path must not be a directory, a figure's
  suffix must be ``.png``, ``.svg`` or ``.pdf``, and no two outputs of one command may be the same file;
* written atomically: to a temporary file beside the target, then renamed over it (``os.replace``), so
  an interrupted command leaves the old file intact;
* never overwritten when they differ from what is there unless ``--force`` is given (the command is
  refused, exit status 2, the old file kept; an identical file is left alone);
* announced on one line, ``wrote FILE`` (on stderr with ``--json``, so stdout stays one JSON object).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import sys
from pathlib import Path

from ..errors import ReactionBoomError
from ..units import HZ, quantity

#: File suffixes a figure can be written to.
FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


class OptionError(ReactionBoomError, ValueError):
    """A malformed or contradictory command-line option."""


def option_quantity(option: str, text, dimension, *, positive: bool = False, nonnegative: bool = False) -> float:
    """The SI value of a command-line quantity (a number in SI or a quantity string such as ``"2 h"``),
    read by the same parser as configuration files (:func:`reactionboom.units.quantity`)."""
    try:
        return quantity(text, dimension, positive=positive, nonnegative=nonnegative)
    except ReactionBoomError as exc:
        message = str(exc)
        raise OptionError(f"{option} {message}" if message.startswith("must") else f"{option}: {message}") from None


def print_json(obj) -> None:
    """Print one JSON object; NaN and infinity are refused (they are not JSON)."""
    json.dump(obj, sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")


def finite_or_none(x: float):
    return x if math.isfinite(x) else None


# --- progress -------------------------------------------------------------------------------------
def add_quiet_option(parser) -> None:
    parser.add_argument("--quiet", action="store_true",
                        help="no progress bar (it is drawn on stderr only when stderr is a terminal)")


@contextlib.contextmanager
def progress_bar(args):
    """Yield the progress callback of a long command (:func:`reactionboom.progress.terminal_progress`:
    a bar on stderr when it is a terminal and ``--quiet`` is not given, else ``None``); its line is
    ended on the way out, whatever happens."""
    from ..progress import terminal_progress

    bar = terminal_progress(quiet=getattr(args, "quiet", False))
    try:
        yield bar
    finally:
        if bar is not None:
            bar.close()


# --- output files -----------------------------------------------------------------------------------
def add_force_option(parser) -> None:
    parser.add_argument("--force", action="store_true",
                        help="overwrite output files that exist and differ (and, for tune, write an infeasible "
                        "design); without it such a command is refused and the old file kept")


def check_outputs(*outputs) -> None:
    """Check every ``(option, path, kind)`` before computing; ``kind`` is ``"figure"`` or ``"file"``; ``path``
    ``None`` is skipped.  Refuses a missing directory, a directory as the file, a figure without a figure
    suffix, and two outputs naming the same file."""
    seen = {}
    for option, path, kind in outputs:
        if path is None:
            continue
        p = Path(path)
        if kind == "figure" and p.suffix.lower() not in FIGURE_SUFFIXES:
            raise OptionError(f"{option} {path}: a figure file must end in .png, .svg or .pdf")
        if p.is_dir():
            raise OptionError(f"{option} {path}: is a directory; give a file name")
        parent = p.parent if str(p.parent) else Path(".")
        if not parent.is_dir():
            raise OptionError(f"{option} {path}: no such directory {str(parent)!r}")
        if not os.access(parent, os.W_OK):
            raise OptionError(f"{option} {path}: the directory {str(parent)!r} is not writable")
        key = os.path.realpath(p)
        if key in seen:
            raise OptionError(f"{seen[key]} and {option} name the same file {path!r}; give two different files")
        seen[key] = option


def announce(path, *, to_stderr: bool = False, what: str = "") -> None:
    """``wrote FILE`` on one line."""
    print(f"wrote {what}{path}", file=sys.stderr if to_stderr else sys.stdout)


@contextlib.contextmanager
def output_file(path, *, option: str, force: bool = False):
    """Yield a temporary path beside ``path`` to write to; on success it replaces ``path`` atomically, unless
    ``path`` exists and differs and ``force`` is false (then it is refused, ``path`` untouched)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.partial{path.suffix}")
    try:
        yield tmp
        publish(tmp, path, option=option, force=force)
    except OSError as exc:
        raise ReactionBoomError(f"cannot write {option} {str(path)!r}: {exc.strerror or exc}") from None
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()


def publish(tmp: Path, path: Path, *, option: str, force: bool) -> None:
    """Move ``tmp`` over ``path`` (atomic), refusing to replace a different file without ``force``."""
    if path.exists() and not force:
        if path.is_file() and _same_bytes(tmp, path):
            return  # identical: nothing to do
        raise OptionError(f"{option} {str(path)!r} exists and differs from what this command would write; "
                          "give --force to overwrite it (nothing was written)")
    os.replace(tmp, path)


def _same_bytes(a: Path, b: Path) -> bool:
    if a.stat().st_size != b.stat().st_size:
        return False
    return a.read_bytes() == b.read_bytes()


def write_text(path, text: str, *, option: str, force: bool = False) -> None:
    """Write ``text`` to ``path`` (:func:`output_file`)."""
    with output_file(path, option=option, force=force) as tmp:
        tmp.write_text(text, encoding="utf-8")


def write_figure(fig, path, *, option: str = "-o", force: bool = False) -> None:
    """Write a matplotlib figure to ``path`` (PNG, SVG or PDF by suffix; :func:`output_file`)."""
    from ..plots import save_figure

    with output_file(path, option=option, force=force) as tmp:
        save_figure(fig, tmp)


# --- the poles as JSON rows (the text table is reactionboom.poles.poles_table) ----------------------------
def poles_rows(poles) -> list[dict]:
    """JSON rows of labelled poles: real, imaginary (1/s), natural frequency (Hz), damping ratio."""
    rows = []
    for p in poles:
        zeta = p.damping_ratio
        rows.append({
            "label": p.label,
            "real": p.value.real,
            "imag": p.value.imag,
            "natural_frequency_hz": p.natural_frequency * (1 / HZ),
            "damping_ratio": None if not math.isfinite(zeta) else zeta,
        })
    return rows
