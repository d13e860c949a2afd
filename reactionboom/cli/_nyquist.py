"""``reactionboom nyquist``: the Nyquist curve of the gimbal or wheel loop, its encirclements of -1 and the
distance to -1 (:func:`reactionboom.nyquist.nyquist`)."""

from __future__ import annotations

from ._common import add_force_option, announce, check_outputs, print_json, write_figure
from ._design import add_gains_option, add_model_options, build_model, check_model_args, loops_from_args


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
    add_force_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    check_outputs(("-o", args.figure, "figure"))
    check_model_args(args)  # before the imports
    from ..nyquist import nyquist

    gimbal, wheel = loops_from_args(args)
    model = build_model(args)
    data = nyquist(model, args.loop, gimbal=gimbal, wheel=wheel)
    if args.figure is not None:
        from ..plots.nyquist import close

        plot = data.plot()
        try:
            write_figure(plot, args.figure, force=args.force)
        finally:
            close(plot)
    if args.json:
        out = data.as_dict()
        out["model"] = {"n_modes": model.n_modes, "basis": model.basis}
        print_json(out)
    else:
        print(data.report())
    if args.figure is not None:
        announce(args.figure, to_stderr=args.json)
    return 0
