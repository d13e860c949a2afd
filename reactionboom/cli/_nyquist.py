"""``reactionboom nyquist``: the Nyquist curve of the gimbal or wheel loop, its encirclements of -1 and the
distance to -1 (:func:`reactionboom.nyquist.nyquist`)."""

from __future__ import annotations

import contextlib
import os
import sys
from pathlib import Path

from ..errors import ParameterError, ReactionBoomError
from ._common import add_model_options, build_model, print_json
from ._loops import add_gains_option, loops_from_args


def register(sub) -> None:
    p = sub.add_parser(
        "nyquist",
        help="Nyquist curve of the gimbal or wheel loop: encirclements of -1, the Nyquist criterion, min |1 + L|",
        description="Nyquist curve of one loop broken at the plant input (T_B or T_W), the other loop closed. "
        "The encirclements of -1 are python-control's nyquist_response count (clockwise positive) on a contour "
        "refined around the lightly damped boom modes and indented to the right of the poles on the imaginary "
        "axis; they are checked against the eigenvalues by the Nyquist criterion Z = N + P (P, Z: open- and "
        "closed-loop poles in the right half-plane). The distance of the curve to -1, min |1 + L|, is 1 over "
        "the sensitivity peak. Frequencies in Hz.",
    )
    p.add_argument("--loop", choices=("gimbal", "wheel"), default="gimbal",
                   help="the loop broken at the plant input (default gimbal)")
    add_gains_option(p)
    add_model_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("-o", "--output", dest="figure", metavar="FILE", default=None,
                   help="write the Nyquist plot (.png, .svg or .pdf; radius compressed beyond |L| = 2)")
    p.add_argument("--force", action="store_true",
                   help="overwrite an existing figure file that differs from the new one")
    p.set_defaults(func=run)


def check_figure_output(path) -> Path:
    """Refuse, before any computing, a figure path with a wrong suffix, naming a directory, or in a
    directory that does not exist."""
    from ..plots._common import check_figure_path

    p = check_figure_path(path)
    if p.is_dir():
        raise ParameterError(f"-o {path}: is a directory; give a file name")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise ParameterError(f"-o {path}: no such directory {str(parent)!r}")
    return p


def write_figure(fig, path: Path, *, force: bool) -> None:
    """Write ``fig`` to a temporary file beside ``path`` and move it over ``path`` (atomic); an existing file
    that differs is kept unless ``force``."""
    from ..plots._common import save_figure

    tmp = path.with_name(f".{path.name}.{os.getpid()}.partial{path.suffix}")
    try:
        save_figure(fig, tmp)
        if path.exists() and not force:
            if path.is_file() and path.read_bytes() == tmp.read_bytes():
                return
            raise ParameterError(f"-o {str(path)!r} exists and differs from the new figure; give --force to "
                                 "overwrite it (nothing was written)")
        os.replace(tmp, path)
    except OSError as exc:
        raise ReactionBoomError(f"cannot write -o {str(path)!r}: {exc.strerror or exc}") from None
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()


def run(args) -> int:
    from ..nyquist import nyquist

    figure = None if args.figure is None else check_figure_output(args.figure)
    gimbal, wheel = loops_from_args(args)
    model = build_model(args)
    data = nyquist(model, args.loop, gimbal=gimbal, wheel=wheel)
    if figure is not None:
        from ..plots.nyquist import close

        plot = data.plot()
        try:
            write_figure(plot.figure, figure, force=args.force)
        finally:
            close(plot)
    if args.json:
        out = data.as_dict()
        out["model"] = {"n_modes": model.n_modes, "basis": model.basis}
        print_json(out)
    else:
        print(data.report())
    if figure is not None:
        print(f"wrote {args.figure}", file=sys.stderr if args.json else sys.stdout)
    return 0
