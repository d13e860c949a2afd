"""``reactionboom sample-rate``: margins and damping of the sampled loop against the sample rate."""

from __future__ import annotations

from ._bode import frequency_hz
from ._common import (
    OptionError,
    add_force_option,
    add_quiet_option,
    announce,
    check_outputs,
    print_json,
    progress_bar,
    write_figure,
)
from ._design import add_gains_option, add_model_options, build_model, check_model_args, loops_from_args
from ._discretize import add_sampling_options, sampling_from_args


def register(sub) -> None:
    p = sub.add_parser(
        "sample-rate",
        help="the sampled loop's damping and margins against the sample rate; the slowest rate that keeps every "
        "requirement; where the modes above Nyquist fold",
        description="Sample the design at log-spaced rates (default from half the first flexible resonance to ten "
        "times the highest) and report per rate the least damping of the flexible, attitude and wheel-loop poles, "
        "the least flexible-mode gain margin of each loop and whether the tuner's requirements hold (attitude "
        "damping >= 0.7, wheel-loop >= 0.5, flexible >= 0.0025, flexible gain margin >= 2, by default); the "
        "slowest acceptable rate is bisected to 0.1 %. The plot (-o) also shows where each flexible mode appears "
        "in the samples (folding above Nyquist).",
    )
    p.add_argument("--fmin", metavar="F", default=None, help="lowest rate (Hz or a quantity)")
    p.add_argument("--fmax", metavar="F", default=None, help="highest rate (Hz or a quantity)")
    p.add_argument("--points", metavar="N", type=int, default=17, help="log-spaced rates (default 17, >= 2)")
    add_sampling_options(p, rate=False)
    p.add_argument("--min-gain-margin", metavar="G", type=float, default=None,
                   help="requirement on the flexible-mode gain margins (default the tuner's, 2)")
    p.add_argument("--min-flexible-damping", metavar="Z", type=float, default=None,
                   help="requirement on the flexible damping (default the tuner's, 0.0025)")
    add_gains_option(p)
    add_model_options(p)
    p.add_argument("-o", "--output", metavar="FILE", default=None, help="write the plot (.png, .svg or .pdf)")
    add_force_option(p)
    add_quiet_option(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args) -> int:
    import math

    check_outputs(("-o", args.output, "figure"))
    fmin = frequency_hz("--fmin", args.fmin, None) if args.fmin is not None else None
    fmax = frequency_hz("--fmax", args.fmax, None) if args.fmax is not None else None
    if fmin is not None and fmax is not None and not fmin < fmax:
        raise OptionError(f"--fmin must be below --fmax, got {args.fmin!r} and {args.fmax!r}")
    if args.points < 2:
        raise OptionError(f"--points must be at least 2, got {args.points}")
    gm, fd = args.min_gain_margin, args.min_flexible_damping  # the defaults (None) are the tuner's, valid
    if gm is not None and not (math.isfinite(gm) and gm >= 1.0):
        raise OptionError(f"--min-gain-margin must be a factor >= 1, got {args.min_gain_margin!r}")
    if fd is not None and not (math.isfinite(fd) and 0.0 <= fd < 1.0):
        raise OptionError(f"--min-flexible-damping must lie in [0, 1), got {args.min_flexible_damping!r}")
    options = sampling_from_args(args, None)
    check_model_args(args)  # before the imports
    from ..rate_study import rate_study
    from ..tuning.defaults import DEFAULT_MIN_FLEXIBLE_DAMPING, DEFAULT_MIN_GAIN_MARGIN

    gm = DEFAULT_MIN_GAIN_MARGIN if gm is None else gm
    fd = DEFAULT_MIN_FLEXIBLE_DAMPING if fd is None else fd
    gimbal, wheel = loops_from_args(args)
    model = build_model(args)
    with progress_bar(args) as progress:
        study = rate_study(model, gimbal, wheel, fmin=fmin, fmax=fmax, points=args.points, delay=args.pickoff_delay,
                           min_gain_margin=gm, min_flexible_damping=fd, progress=progress, **options)
    if args.output:
        write_figure(study.plot().figure, args.output, force=args.force)
    if args.json:
        print_json(study.as_dict())
    else:
        print(study.report())
    if args.output:
        announce(args.output, to_stderr=args.json)
    return 0

