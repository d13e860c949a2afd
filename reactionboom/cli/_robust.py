"""``reactionboom robust``: a design's requirements over many satellites of an uncertainty set."""

from __future__ import annotations

import sys

from ._common import OptionError, add_force_option, add_quiet_option, announce, check_outputs, print_json, progress_bar
from ._design import add_config_option, design, model_options

#: Sampling methods of the command line (a user's list is the Python API's ``points=``).
CLI_METHODS = ("mc", "lhs", "sobol", "corners")


def register(sub) -> None:
    p = sub.add_parser(
        "robust",
        help="Monte Carlo (or LHS, Sobol, corners) study of a design over uncertain satellites",
        description="Measure the design's loops on many satellites drawn from an uncertainty set (the "
        "[uncertainty] table of --config or of --uncertainty FILE; docs/robust.md) against every requirement "
        "of the tuners, and report per requirement the pass fraction with its Clopper-Pearson interval, the "
        "worst sample and the parameter that drives it. Exit status 0 when every requirement holds for at "
        "least --min-pass of the samples, 1 when not, 2 on bad input.",
    )
    add_config_option(p)
    p.add_argument("--uncertainty", metavar="FILE", default=None,
                   help="TOML file with an [uncertainty] table (default: the --config file's)")
    p.add_argument("--samples", type=int, metavar="N", default=None,
                   help="number of satellites (required, except with --method corners: all 2^p corners)")
    p.add_argument("--method", choices=CLI_METHODS, default="mc",
                   help="mc (Monte Carlo, default), lhs (Latin hypercube), sobol (scrambled Sobol), corners")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the sampling (default 0)")
    p.add_argument("--workers", type=int, default=1, metavar="N", help="local processes (default 1)")
    p.add_argument("--scheduler", metavar="ADDR", default=None,
                   help="address of a Dask scheduler (tcp://host:8786; needs the 'cluster' extra); refused "
                   "after 10 s when unreachable")
    p.add_argument("--min-pass", type=float, default=0.99, metavar="F",
                   help="required pass fraction of every requirement (default 0.99)")
    p.add_argument("--modes", type=int, metavar="N", default=None,
                   help="flexible boom modes (default: the --config file's [model], else 16)")
    p.add_argument("--basis", metavar="B", default=None, help="modal basis (default: the file's, else cantilever-tip)")
    p.add_argument("--no-margins", action="store_true",
                   help="skip the phase, delay and disk margins (about half the cost of a sample)")
    p.add_argument("--csv", metavar="FILE", default=None,
                   help="results file, one row per sample: written as samples finish, and resumed when it exists "
                   "(its rows checked against this study); --force starts it afresh")
    p.add_argument("-o", "--output", metavar="FIG", default=None,
                   help="write a bar chart of the pass fractions (.png, .svg, .pdf)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_force_option(p)
    add_quiet_option(p)
    p.set_defaults(func=run)


def _check_args(args) -> None:
    if args.samples is None and args.method != "corners":
        raise OptionError("--samples N is required (except with --method corners)")
    if args.samples is not None and args.samples < 1:
        raise OptionError(f"--samples must be a positive integer, got {args.samples}")
    if args.seed < 0:
        raise OptionError(f"--seed must be a non-negative integer, got {args.seed}")
    if args.workers < 1:
        raise OptionError(f"--workers must be a positive integer, got {args.workers}")
    if not 0.0 < args.min_pass <= 1.0:
        raise OptionError(f"--min-pass must be a fraction in (0, 1], got {args.min_pass:g}")
    if args.modes is not None and args.modes < 1:
        raise OptionError(f"--modes must be a positive integer, got {args.modes}")
    if args.scheduler is not None and args.workers != 1:
        raise OptionError("--workers and --scheduler exclude each other (the scheduler's workers do the work)")
    check_outputs(("-o", args.output, "figure"), ("--csv", args.csv, "file"))


def run(args) -> int:
    from ..robust import load_uncertainty, run_study
    from ..robust.executors import connect

    _check_args(args)
    d = design(args)
    uncertainty = load_uncertainty(args.uncertainty if args.uncertainty is not None else d, design=d)
    n_modes, basis = model_options(args)
    client = None if args.scheduler is None else connect(args.scheduler)  # before any computation
    try:
        with progress_bar(args) as progress:
            study = run_study(d, uncertainty, samples=args.samples, method=args.method, seed=args.seed,
                              margins=not args.no_margins, n_modes=n_modes, basis=basis, workers=args.workers,
                              client=client, csv=args.csv, resume=not args.force, min_pass=args.min_pass,
                              progress=progress)
    except KeyboardInterrupt:
        where = f"; the finished samples are in {args.csv}: run the same command again to resume" if args.csv \
            else " (give --csv FILE to keep finished samples)"
        print(f"reactionboom: interrupted{where}", file=sys.stderr)
        return 130
    finally:
        if client is not None:
            client.close()
    if args.output is not None:
        from ..plots.pass_fractions import pass_fraction_plot
        from ._common import write_figure

        write_figure(pass_fraction_plot(study), args.output, force=args.force)
    # hook: the worst-case search (--worst-case) of the robust tuning work plugs in here, on ``study``
    if args.json:
        out = study.as_dict()
        out.update(n_modes=n_modes, basis=basis, csv=args.csv)
        print_json(out)
    else:
        print(study.report())
    for path, what in ((args.csv, "results "), (args.output, "")):
        if path is not None:
            announce(path, to_stderr=args.json, what=what)
    return 0 if study.ok else 1
