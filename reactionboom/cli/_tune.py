"""``reactionboom tune`` (gains to requirements) and ``reactionboom step`` (time responses)."""

from __future__ import annotations

import math
import sys
from pathlib import Path

from ..errors import ReactionBoomError
from ..units import DIMENSIONLESS, FORCE, RATE, TIME, TORQUE
from ._bode import frequency_hz
from ._common import (
    OptionError,
    add_force_option,
    add_quiet_option,
    announce,
    check_outputs,
    option_quantity,
    output_file,
    print_json,
    progress_bar,
    write_figure,
    write_text,
)
from ._design import (
    add_delay_option,
    add_gains_option,
    add_model_options,
    build_model,
    check_model_args,
    design,
    design_file,
    loops_from_args,
    model_config,
)
from ._pointing import add_limit_options, limit_options_given, limits_from_args

_TWO_PI = 2.0 * math.pi
TuneOptionError = OptionError  # the name the messages of this module were raised under


def _quantity(option: str, text, dimension, *, positive=False, nonnegative=False) -> float:
    return option_quantity(option, text, dimension, positive=positive, nonnegative=nonnegative)


# --- tune -------------------------------------------------------------------------------------------
def register(sub) -> None:
    p = sub.add_parser(
        "tune",
        help="tune the gimbal and/or wheel loop gains to requirements",
        description="Tune the loop gains to requirements (reactionboom.tuning): rigid-body synthesis, then a "
        "refinement on the full flexible model. Prints every requirement with its achieved value and OK/FAIL; "
        "exit status 0 when all are met, 1 when they cannot all be met (the reason is printed), 2 on bad input. "
        "With --loop gimbal or wheel, the other loop comes from the --config file's [gimbal_loop]/[wheel_loop] "
        "tables (the defaults when absent). --write-config writes the satellite and the tuned loops as a "
        "configuration file every other command reads with --config.",
    )
    p.add_argument("--loop", choices=("gimbal", "wheel", "both"), default="both",
                   help="the loop(s) to tune (default both)")
    g = p.add_argument_group("gimbal-loop requirements")
    g.add_argument("--bandwidth-hz", metavar="HZ", default=None,
                   help="attitude bandwidth, -3 dB of theta/theta_c (Hz; default 2e-4)")
    g.add_argument("--settling-time", metavar="S", default=None,
                   help="instead of a bandwidth: the 2%% ENVELOPE settling time ln(50)/sigma of the attitude poles "
                   "(s, or '2 h'), an estimate from the slowest attitude pole's decay rate sigma, not the simulated "
                   "step (the report gives that too; check it with 'reactionboom step')")
    g.add_argument("--rigid-damping", metavar="Z", type=float, default=None,
                   help="least damping ratio of the attitude poles (default 0.7)")
    g.add_argument("--delay", metavar="S", default=None, help="rate pick-off delay (s or '100 ms'; default 0.1 s)")
    g.add_argument("--gimbal-rolloff", choices=("place", "keep", "none"), default="place",
                   help="rate-path low-pass: place its corner (default), keep the --config file's, or none")
    w = p.add_argument_group("wheel-loop requirements")
    w.add_argument("--libration-damping", metavar="Z", type=float, default=None,
                   help="least damping ratio of the wheel-loop poles, the boom libration (default 0.5)")
    w.add_argument("--rolloff-factor", metavar="F", default=None,
                   help="wheel-loop low-pass corner over the orbital rate (default 20; 'none' for no filter)")
    w.add_argument("--wheel-speed-limit", metavar="RAD_S", default=None,
                   help="largest wheel speed after the disturbance (rad/s, or e.g. '500 rev/min'; default 50)")
    w.add_argument("--disturbance", choices=("torque", "thrust"), default="torque",
                   help="the disturbance of the wheel-speed limit: a constant torque on the boom or a thrust firing")
    w.add_argument("--disturbance-level", metavar="X", default=None,
                   help="its size: N*m for a torque (default 1e-4), N for a thrust (default 1e-3)")
    w.add_argument("--firing", metavar="S", default=None,
                   help="length of a thrust firing (s; default 600), with --disturbance thrust")
    b = p.add_argument_group("both loops")
    b.add_argument("--min-gain-margin", metavar="G", type=float, default=None,
                   help="least gain margin at every flexible resonance, a factor (default 2)")
    b.add_argument("--min-flexible-damping", metavar="Z", type=float, default=None,
                   help="least damping ratio of every flexible mode (default 0.0025)")
    b.add_argument("--lowpass-order", type=int, choices=(1, 2), default=2, help="order of the low-pass filters")
    r = p.add_argument_group("robust tuning")
    r.add_argument("--uncertainty", metavar="FILE", default=None,
                   help="tune both loops so that the requirements hold on a design set of satellites of this "
                   "uncertainty file's box (reactionboom.robust.robust_tuning): the nominal targets are raised "
                   "until every member passes; prints the price against the nominal tuning")
    r.add_argument("--design-samples", metavar="N", type=int, default=None,
                   help="members of the design set with --uncertainty: the box's corners, then a Latin hypercube "
                   "(default 8)")
    r.add_argument("--seed", metavar="S", type=int, default=None, help="seed of the design set (default 0)")
    add_model_options(p)
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    p.add_argument("--write-config", metavar="FILE", default=None,
                   help="write the design (the tuned loops, [model] and the satellite) as a TOML file; not when the "
                   "requirements are not all met, nor over a different file, unless --force; with --loop gimbal or "
                   "wheel, the file's other loop must be the one tuned against (give --config FILE)")
    add_force_option(p)
    p.add_argument("--no-diagnose", action="store_true",
                   help="when infeasible, skip the search for the limiting bandwidth or damping")
    add_quiet_option(p)
    p.set_defaults(func=run_tune)
    p = sub.add_parser(
        "step",
        help="closed-loop time response: attitude step, thrust firing or disturbance torque, linear or nonlinear",
        description="Closed-loop response (reactionboom.response) with the loops of --config (or the defaults, "
        "--gains, --delay): linear (Pade delay, exact propagation) or, with --nonlinear, the full equations of "
        "motion with the exact rate pick-off delay and the rate quantum. Prints peaks and final values; -o draws "
        "the plot (.png/.svg/.pdf), --csv writes the signals with their units in the header.",
    )
    p.add_argument("--kind", choices=("attitude", "thrust", "disturbance"), default="attitude",
                   help="attitude-command step (rad), thrust firing (N) or boom disturbance torque (N*m)")
    p.add_argument("--amplitude", metavar="X", default=None,
                   help="the step's size: rad or '30 deg'; N; N*m (defaults 1e-3 rad, 1e-3 N, 1e-4 N*m)")
    p.add_argument("--duration", metavar="S", default=None, help="length of the response (s, or '6 h')")
    p.add_argument("--on-time", metavar="S", default=None,
                   help="make the input a pulse of this length (s; default: a step, or 600 s for a thrust)")
    p.add_argument("--points", metavar="N", type=int, default=2001, help="number of samples (default 2001)")
    p.add_argument("--nonlinear", action="store_true",
                   help="the nonlinear closed loop (exact delay, quantum); its cost grows with the modes' "
                   "frequencies (--modes 4 runs hours of flight in seconds)")
    p.add_argument("--quantum", metavar="Q", default=None,
                   help="rate quantum of the pick-off (rad/s), --nonlinear (default: the --config file's [sensors] "
                   "rate_quantum, else none)")
    p.add_argument("--step", metavar="H", default=None,
                   help="integrator step (s), --nonlinear; shortened to divide the pick-off delay (said on stderr)")
    add_limit_options(p)
    add_gains_option(p)
    add_delay_option(p)
    add_model_options(p)
    p.add_argument("-o", "--output", metavar="FILE", default=None, help="write the plot (.png, .svg or .pdf)")
    p.add_argument("--csv", metavar="FILE", default=None, help="write the signals as CSV")
    add_force_option(p)
    p.add_argument("--json", action="store_true",
                   help="print peaks and final values as JSON")
    add_quiet_option(p)
    p.set_defaults(func=run_step)


def _damping(option, value):
    if value is None:
        return None
    if not (math.isfinite(value) and 0 < value < 1):
        raise TuneOptionError(f"{option} must be a damping ratio between 0 and 1, got {value!r}")
    return value


def _requirements(args, config_loops) -> tuple[dict, dict, dict]:
    """Keyword arguments of the gimbal tuner, the wheel tuner and the shared ones."""
    from ..tuning import DISTURBANCES

    gimbal, shared, wheel = {}, {}, {}
    if args.bandwidth_hz is not None and args.settling_time is not None:
        raise TuneOptionError("give --bandwidth-hz or --settling-time, not both")
    if args.bandwidth_hz is not None:
        gimbal["bandwidth_hz"] = frequency_hz("--bandwidth-hz", args.bandwidth_hz, None)
    if args.settling_time is not None:
        gimbal["settling_time"] = _quantity("--settling-time", args.settling_time, TIME, positive=True)
    if args.rigid_damping is not None:
        gimbal["rigid_damping"] = _damping("--rigid-damping", args.rigid_damping)
    if args.delay is not None:
        gimbal["delay"] = _quantity("--delay", args.delay, TIME, nonnegative=True)
    if args.gimbal_rolloff == "none":
        gimbal["roll_off"] = None
    elif args.gimbal_rolloff == "keep":
        gimbal["roll_off"] = config_loops[0].roll_off
        if gimbal["roll_off"] is None:
            raise TuneOptionError("--gimbal-rolloff keep: the configured gimbal loop has no roll-off")
    if args.libration_damping is not None:
        wheel["libration_damping"] = _damping("--libration-damping", args.libration_damping)
    if args.rolloff_factor is not None:
        wheel["rolloff_factor"] = None if str(args.rolloff_factor).lower() == "none" else \
            _quantity("--rolloff-factor", args.rolloff_factor, DIMENSIONLESS, positive=True)
    if args.wheel_speed_limit is not None:
        wheel["wheel_speed_limit"] = _quantity("--wheel-speed-limit", args.wheel_speed_limit, RATE, positive=True)
    if args.disturbance not in DISTURBANCES:  # pragma: no cover - argparse checks
        raise TuneOptionError(f"--disturbance must be one of {', '.join(DISTURBANCES)}")
    wheel["disturbance"] = args.disturbance
    if args.disturbance_level is not None:
        dim = TORQUE if args.disturbance == "torque" else FORCE
        wheel["disturbance_level"] = _quantity("--disturbance-level", args.disturbance_level, dim)
    if args.firing is not None:
        if args.disturbance != "thrust":
            raise TuneOptionError("--firing is the length of a thrust firing: give --disturbance thrust with it")
        wheel["firing"] = _quantity("--firing", args.firing, TIME, positive=True)
    if args.min_gain_margin is not None:
        if not (math.isfinite(args.min_gain_margin) and args.min_gain_margin > 1):
            raise TuneOptionError(f"--min-gain-margin must exceed 1 (a factor), got {args.min_gain_margin!r}")
        shared["min_gain_margin"] = args.min_gain_margin
    if args.min_flexible_damping is not None:
        shared["min_flexible_damping"] = _damping("--min-flexible-damping", args.min_flexible_damping)
    shared["lowpass_order"] = args.lowpass_order
    shared["diagnose"] = not args.no_diagnose
    return gimbal, wheel, shared


def _check_unused(args, wheel, gimbal):
    """Refuse requirement options of the loop that is not tuned."""
    if args.loop == "gimbal":
        given = [k for k in ("libration_damping", "rolloff_factor", "wheel_speed_limit", "disturbance_level", "firing")
                 if k in wheel]
        if given:
            option = given[0].replace("_", "-")
            raise TuneOptionError(f"--{option} is a wheel-loop requirement; use --loop wheel or both")
    if args.loop == "wheel":
        given = [k for k in gimbal if k != "roll_off"] + (["gimbal_rolloff"] if args.gimbal_rolloff != "place" else [])
        if given:
            raise TuneOptionError(f"--{given[0].replace('_', '-')} is a gimbal-loop requirement; use --loop gimbal or "
                                  "both")


def run_tune(args) -> int:
    if args.write_config is not None and Path(args.write_config).suffix.lower() != ".toml":
        raise TuneOptionError(f"--write-config must name a .toml file, got {args.write_config!r}")
    check_outputs(("--write-config", args.write_config, "file"))
    check_model_args(args)  # before the imports (the design's loops import python-control)
    from ..tuning import tune_gimbal_loop, tune_loops, tune_wheel_loop

    config_loops = design(args).loops
    gimbal, wheel, shared = _requirements(args, config_loops)
    _check_unused(args, wheel, gimbal)
    _check_kept_loop(args, config_loops)
    if args.uncertainty is not None or args.design_samples is not None or args.seed is not None:
        return _run_robust(args, {**gimbal, **wheel, **shared})
    model = build_model(args)
    with progress_bar(args) as progress:
        if args.loop == "gimbal":
            shared.pop("lowpass_order")
            result = tune_gimbal_loop(model, wheel=config_loops[1], lowpass_order=args.lowpass_order, progress=progress,
                                      **gimbal, **shared)
        elif args.loop == "wheel":
            result = tune_wheel_loop(model, gimbal=config_loops[0], progress=progress, **wheel, **shared)
        else:
            result = tune_loops(model, progress=progress, **gimbal, **wheel, **shared)
    written = _write_config(args, model, result)
    if args.json:
        out = result.as_dict()
        out.update(basis=model.basis, n_modes=model.n_modes, written=args.write_config if written else None)
        print_json(out)
    else:
        print(result.report())
    if written:
        print(f"wrote {args.write_config} (read it with --config)", file=sys.stderr if args.json else sys.stdout)
    return 0 if result.feasible else 1


#: Design-set members of ``tune --uncertainty`` by default: the corners of a box of three parameters.
DEFAULT_DESIGN_SAMPLES = 8


def _run_robust(args, requirements: dict) -> int:
    """``tune --uncertainty FILE``: read the file against the design, then :func:`robust_tune_command`."""
    if args.uncertainty is None:
        given = "--design-samples" if args.design_samples is not None else "--seed"
        raise TuneOptionError(f"{given} belongs to the design set of --uncertainty: give --uncertainty FILE with it")
    if args.loop != "both":
        raise TuneOptionError("--uncertainty tunes both loops together: give --loop both (the default)")
    samples = DEFAULT_DESIGN_SAMPLES if args.design_samples is None else args.design_samples
    if samples < 1:
        raise TuneOptionError(f"--design-samples must be at least 1, got {samples}")
    import dataclasses

    from ..robust.uncertainty import load_uncertainty
    from ._design import model_options

    nominal = dataclasses.replace(design(args), config=model_config(args))
    uncertainty = load_uncertainty(args.uncertainty, design=nominal)
    n_modes, basis = model_options(args)
    return robust_tune_command(args, nominal, uncertainty, samples=samples, requirements=requirements,
                               n_modes=n_modes, basis=basis)


def robust_tune_command(args, nominal, uncertainty, *, samples: int, requirements: dict, n_modes: int,
                        basis: str) -> int:
    """Tune ``nominal`` (a Design) robustly over ``samples`` members of ``uncertainty`` (an UncertaintySet),
    print the report (or ``--json``), write ``--write-config`` when robust (or ``--force``); exit 0 when
    robust, 1 when not."""
    from ..robust.robust_tuning import robust_tune

    requirements = {k: v for k, v in requirements.items() if k != "diagnose"}
    seed = 0 if args.seed is None else args.seed
    result = robust_tune(nominal, uncertainty, samples=samples, seed=seed, requirements=requirements,
                         n_modes=n_modes, basis=basis)
    written = False
    if args.write_config is not None:
        if result.feasible or args.force:
            from ..config.design import design_toml

            header = (f"reactionboom tune --uncertainty {args.uncertainty}: {n_modes} {basis} modes\n"
                      f"{result.config_comment()}")
            write_text(args.write_config, design_toml(nominal.config, result.gimbal, result.wheel, n_modes=n_modes,
                                                      basis=basis, comment=header, source=nominal.file),
                       option="--write-config", force=args.force)
            written = True
        else:
            print(f"reactionboom: {args.write_config} not written: the design is not robust "
                  "(give --force to write it anyway)", file=sys.stderr)
    if args.json:
        print_json({**result.as_dict(), "basis": basis, "n_modes": n_modes,
                    "written": args.write_config if written else None})
    else:
        print(result.report())
    if written:
        print(f"wrote {args.write_config} (read it with --config)", file=sys.stderr if args.json else sys.stdout)
    return 0 if result.feasible else 1


def _check_kept_loop(args, config_loops) -> None:
    """With ``--loop gimbal`` or ``wheel`` and ``--write-config`` over an existing design file: the loop not
    tuned must be the one the tune used, or the file would pair the new loop with one it was not tuned
    against (refused without ``--force``).  Checked before tuning."""
    path = args.write_config
    if path is None or args.loop == "both" or args.force or not Path(path).exists():
        return
    from ..config.design import load_design

    try:
        there = load_design(path)
    except ReactionBoomError:  # not a design file: the overwrite check decides
        return
    other = "wheel" if args.loop == "gimbal" else "gimbal"
    used = config_loops[1] if args.loop == "gimbal" else config_loops[0]
    if getattr(there, other) != used:
        source = args.config or "the defaults"
        raise TuneOptionError(
            f"--write-config {path}: its [{other}_loop] differs from the {other} loop this tune works with "
            f"({source}); tune against it with --config {path}, or give --force to replace the file")


def _write_config(args, model, result) -> bool:
    """Write the design; ``False`` (said on stderr) when it is infeasible and ``--force`` is not given."""
    if args.write_config is None:
        return False
    if not result.feasible and not args.force:
        print(f"reactionboom: {args.write_config} not written: the requirements are not all met "
              "(give --force to write this design anyway)", file=sys.stderr)
        return False
    from ..config.design import design_toml

    header = f"reactionboom tune --loop {args.loop}: {model.n_modes} {model.basis} modes\n{result.config_comment()}"
    text = design_toml(model_config(args), result.gimbal, result.wheel, n_modes=model.n_modes, basis=model.basis,
                       comment=header, source=design_file(args))
    write_text(args.write_config, text, option="--write-config", force=args.force)
    return True


# --- step -------------------------------------------------------------------------------------------
_AMPLITUDE_DIMENSIONS = {"attitude": DIMENSIONLESS, "thrust": FORCE, "disturbance": TORQUE}


def run_step(args) -> int:
    check_outputs(("-o", args.output, "figure"), ("--csv", args.csv, "file"))
    if args.points < 2:
        raise TuneOptionError(f"--points must be at least 2, got {args.points}")
    amplitude = None if args.amplitude is None else _quantity("--amplitude", args.amplitude,
                                                              _AMPLITUDE_DIMENSIONS[args.kind])
    if amplitude == 0.0:
        raise TuneOptionError("--amplitude must be non-zero")
    duration = None if args.duration is None else _quantity("--duration", args.duration, TIME, positive=True)
    on_time = None if args.on_time is None else _quantity("--on-time", args.on_time, TIME, positive=True)
    quantum = None if args.quantum is None else _quantity("--quantum", args.quantum, RATE, nonnegative=True)
    step = None if args.step is None else _quantity("--step", args.step, TIME, positive=True)
    if not args.nonlinear and ((quantum or 0) > 0 or step is not None):
        raise TuneOptionError("--quantum and --step need --nonlinear")
    if not args.nonlinear and limit_options_given(args):
        raise TuneOptionError(f"{limit_options_given(args)[0]} needs --nonlinear")
    limits, quantum = limits_from_args(args, quantum) if args.nonlinear else (None, 0.0)
    check_model_args(args)  # before the imports
    from ..response import AMPLITUDE_UNITS, linear_response, nonlinear_response

    gimbal, wheel = loops_from_args(args)
    if step is not None:
        _say_effective_step(step, gimbal.delay)
    model = build_model(args)
    options = dict(kind=args.kind, amplitude=amplitude, duration=duration, points=args.points, on_time=on_time)
    if args.nonlinear:
        with progress_bar(args) as progress:
            resp = nonlinear_response(model, gimbal, wheel, quantum=quantum, step=step, limits=limits,
                                      progress=progress, **options)
    else:
        resp = linear_response(model, gimbal, wheel, **options)
    if args.csv is not None:
        with output_file(args.csv, option="--csv", force=args.force) as tmp:
            resp.to_csv(tmp)
    if args.output is not None:
        from ..plots.response import response_plot

        size = f"{resp.amplitude:g} {AMPLITUDE_UNITS[resp.kind]}"
        title = f"{resp.kind} response ({'nonlinear' if resp.nonlinear else 'linear'}), amplitude {size}"
        write_figure(response_plot(resp, title=title), args.output, force=args.force)
    summary = resp.summary()
    if args.json:
        print_json({**summary, "basis": model.basis, "n_modes": model.n_modes})
    else:
        print(resp.report(model))
    for path in (args.csv, args.output):
        if path is not None:
            announce(path, to_stderr=args.json)
    return 0


def _say_effective_step(step: float, delay: float) -> None:
    """The nonlinear integrator steps at ``delay / m`` (an integer ``m >= 1``, nearest ``delay / step``): say so
    on stderr when that is not the ``--step`` asked for."""
    if delay <= 0:
        return
    m = max(1, round(delay / step))
    h = delay / m
    if abs(h - step) > 1e-9 * step:
        print(f"reactionboom: note: --step {step:g} s runs at {h:g} s, the pick-off delay {delay:g} s divided by {m} "
              "(the integrator's step divides the delay)", file=sys.stderr)
