"""``reactionboom robust``: a design's requirements over many satellites of an uncertainty set."""

from __future__ import annotations

import csv
import math
import os
import sys

from ..errors import ParameterError
from ._common import OptionError, add_force_option, add_quiet_option, announce, check_outputs, print_json, progress_bar
from ._design import DEFAULT_BASIS, DEFAULT_N_MODES, add_config_option, check_model_args, design, model_options

#: Sampling methods of the command line (a user's list is the Python API's ``points=``).
CLI_METHODS = ("mc", "lhs", "sobol", "corners")
#: ``--worst-case`` without a value: the requirement that fails most (:data:`reactionboom.robust.worst.AUTO`).
AUTO = "auto"
#: Named objectives of ``--worst-case`` (:data:`reactionboom.robust.worst.OBJECTIVES`).  Neither is imported
#: here, so the command line's parser stays light; tests/test_robust_worst.py checks they agree.
OBJECTIVES = ("gain_margin", "flexible_damping", "rigid_damping", "libration_damping", "stability", "real_part",
              "wheel_speed")
#: The pictures of ``--plot`` (:data:`reactionboom.robust.study.PLOTS`).
PLOT_KINDS = ("pass", "poles", "histograms", "band", "sensitivity")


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
                   "after --scheduler-timeout when unreachable")
    p.add_argument("--scheduler-timeout", metavar="S", type=float, default=None,
                   help="seconds to reach the --scheduler before a one-line error (default 10)")
    p.add_argument("--min-pass", type=float, default=0.99, metavar="F",
                   help="required pass fraction of every requirement (default 0.99)")
    p.add_argument("--modes", type=int, metavar="N", default=None,
                   help=f"boom shapes (default: the --config file's [model], else {DEFAULT_N_MODES})")
    p.add_argument("--basis", metavar="B", default=None,
                   help=f"modal basis (default: the file's, else {DEFAULT_BASIS})")
    p.add_argument("--no-margins", action="store_true",
                   help="skip the phase, delay and disk margins (about half the cost of a sample)")
    p.add_argument("--csv", metavar="FILE", default=None,
                   help="results file, one row per sample: written as samples finish, and resumed when it exists "
                   "(its rows checked against this study); --force starts it afresh")
    p.add_argument("--worst-case", metavar="OBJECTIVE", nargs="?", const=AUTO, default=None,
                   help="after the study, search the uncertainty box for the worst satellite "
                   "(reactionboom.robust.worst_of_study): started from the study's 5 worst samples of the "
                   "requirement, then a bounded Nelder-Mead, and checked on the satellite rebuilt from a design "
                   "file. Without OBJECTIVE: the requirement of least pass fraction (ties: of least relative slack "
                   "at its worst sample; the bandwidth, an equality of the tuner, is not searched); or a "
                   "requirement's name (rigid_damping, min_gain_margin_gimbal, ...) or an objective: "
                   + ", ".join(OBJECTIVES) + ". Printed after the table and in --json ('worst_case'); the exit "
                   "status stays the study's")
    p.add_argument("--worst-evaluations", metavar="N", type=int, default=None,
                   help="measurements of the --worst-case local search at most (default 40 per uncertain "
                   "parameter)")
    p.add_argument("-o", "--output", metavar="FIG", default=None,
                   help="write a figure (.png, .svg, .pdf): the --plot picture")
    p.add_argument("--plot", choices=PLOT_KINDS, default="pass",
                   help="the -o picture: pass (the pass fractions with their intervals, default), poles (every "
                   "sample's closed-loop poles, flexible modes zoomed, green where every requirement is met), "
                   "histograms (each requirement's values with its bound), band (the min/max Bode envelope of the "
                   "gimbal loop transfer over the samples, each model rebuilt), sensitivity (each parameter's rank "
                   "correlation with each requirement)")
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
    if args.worst_evaluations is not None and args.worst_evaluations < 0:
        raise OptionError(f"--worst-evaluations must be a non-negative integer, got {args.worst_evaluations}")
    if args.worst_evaluations is not None and args.worst_case is None:
        raise OptionError("--worst-evaluations belongs to --worst-case: give --worst-case with it")
    if args.plot != "pass" and args.output is None:
        raise OptionError(f"--plot {args.plot} draws the -o figure: give -o FIG with it")
    if args.scheduler_timeout is not None:
        if not (math.isfinite(args.scheduler_timeout) and args.scheduler_timeout > 0):
            raise OptionError("--scheduler-timeout must be a positive number of seconds, got "
                              f"{args.scheduler_timeout:g}")
        if args.scheduler is None:
            raise OptionError("--scheduler-timeout belongs to --scheduler: give --scheduler ADDR with it")
    if args.scheduler is not None and args.workers != 1:
        raise OptionError("--workers and --scheduler exclude each other (the scheduler's workers do the work)")
    check_outputs(("-o", args.output, "figure"), ("--csv", args.csv, "file"))


def _check_resume(args, uncertainty) -> None:
    """An existing ``--csv`` file to resume (no ``--force``), refused before any computation when it cannot be:
    not readable and writable, not UTF-8 text, other parameter columns or layout, or rows of other parameter
    values than this study draws (:func:`reactionboom.robust.results_file.read_results`).  Its requirement
    columns are compared with this study's by :func:`reactionboom.robust.run_study`, after the nominal
    measurement that names them."""
    path = args.csv
    if path is None or args.force or not os.path.exists(path):
        return
    from ..robust import sample_values
    from ..robust.results_file import read_results

    again = "give another file, or --force to start it afresh"
    if not os.access(path, os.R_OK | os.W_OK):
        raise OptionError(f"--csv {path}: the results file exists but cannot be read and appended to; {again}")
    names = list(uncertainty.names)
    try:
        with open(path, encoding="utf-8", newline="") as f:
            header = next(csv.reader(f), [])
        if header[:1 + len(names)] != ["index", *names] or "stable" not in header:
            raise OptionError(f"--csv {path}: not the results file of this study (its columns differ: other "
                              f"parameters); {again}")
        requirements = header[1 + len(names):header.index("stable"):2]  # NAME, NAME.met, ...
        values = sample_values(uncertainty, args.method, args.samples, seed=args.seed)
        read_results(path, names, requirements, values)
    except UnicodeDecodeError:
        raise OptionError(f"--csv {path}: not a UTF-8 text file, so not a results file; {again}") from None


def _worst_case(args, study, design, uncertainty):
    """``--worst-case``: :func:`reactionboom.robust.worst.worst_of_study`, its errors naming the option."""
    from ..robust.worst import worst_of_study

    try:
        return worst_of_study(study, design, uncertainty, objective=args.worst_case,
                              max_evaluations=args.worst_evaluations)
    except ParameterError as exc:
        raise OptionError(f"--worst-case: {exc}") from None


def _check_objective(args, design, uncertainty, n_modes, basis) -> None:
    """A requirement named by ``--worst-case``, refused before the study (which may take hours) when the nominal
    design's measurement has no such requirement; AUTO and the named objectives need no measurement."""
    name = args.worst_case
    if name is None or name == AUTO or name in OBJECTIVES:
        return
    from ..robust.evaluate import evaluate_sample
    from ..robust.worst import check_objective

    names = ()
    if name != "bandwidth_hz":
        nominal = evaluate_sample(design, uncertainty.nominal(design), uncertainty, margins=False, n_modes=n_modes,
                                  basis=basis)
        if nominal.error:
            return  # run_study refuses the nominal design, with its reason
        names = [r.name for r in nominal.details]
    try:
        check_objective(name, names)
    except ParameterError as exc:
        raise OptionError(f"--worst-case: {exc}") from None


def run(args) -> int:
    _check_args(args)
    check_model_args(args)  # before the imports
    from ..robust import load_uncertainty, run_study
    from ..robust.executors import CONNECT_TIMEOUT, connect

    d = design(args)
    uncertainty = load_uncertainty(args.uncertainty if args.uncertainty is not None else d, design=d)
    n_modes, basis = model_options(args)
    _check_resume(args, uncertainty)  # before computing: the nominal measurement comes first in run_study
    _check_objective(args, d, uncertainty, n_modes, basis)
    timeout = CONNECT_TIMEOUT if args.scheduler_timeout is None else args.scheduler_timeout
    client = None if args.scheduler is None else connect(args.scheduler, timeout=timeout)  # before computing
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
        from ._common import write_figure

        write_figure(study.plot(args.plot), args.output, force=args.force)
    found = None if args.worst_case is None else _worst_case(args, study, d, uncertainty)
    if args.json:
        out = study.as_dict()
        out.update(n_modes=n_modes, basis=basis, csv=args.csv)
        if found is not None:
            out["worst_case"] = found.as_dict()
        print_json(out)
    else:
        print(study.report())
        if found is not None:
            print(found.report())
    for path, what in ((args.csv, "results "), (args.output, "")):
        if path is not None:
            announce(path, to_stderr=args.json, what=what)
    return 0 if study.ok else 1
