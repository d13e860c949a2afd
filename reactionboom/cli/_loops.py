"""``reactionboom rlocus`` and ``reactionboom margins``: root locus and margins of the gimbal or wheel loop;
shared loop options."""

from __future__ import annotations

import dataclasses
import math

from ..units import HZ
from ._bode import frequency_hz
from ._common import (
    OptionError,
    add_force_option,
    add_quiet_option,
    announce,
    check_outputs,
    finite_or_none,
    print_json,
    progress_bar,
    write_figure,
)
from ._design import (
    add_delay_option,
    add_gains_option,
    add_model_options,
    build_model,
    check_model_args,
    loops_from_args,
)

#: Parameters each ``--loop`` may run over (besides the plant's).
LOOP_PARAMETERS = {"gimbal": ("K_B", "D_B", "delay"), "wheel": ("K_W", "D_W")}
#: The root locus's parameters (:data:`reactionboom.locus.PARAMETERS`, :data:`~reactionboom.locus.PLANT_PARAMETERS`),
#: named here so that a wrong ``--param`` is refused before python-control is imported
#: (tests/test_lazy_control.py checks they agree).
PLANT_PARAMETERS = ("tip_mass", "boom_length", "vehicle_inertia")
PARAMETERS = ("K_B", "D_B", "K_W", "D_W", "delay", *PLANT_PARAMETERS)
DEFAULT_PARAMETER = {"gimbal": "D_B", "wheel": "K_W"}
#: ``margins --check`` floors: gain margin (factor, 6 dB), phase margin (deg), disk margin alpha.
DEFAULT_FLOORS = {"gain": 2.0, "phase": 30.0, "disk": 0.5}


def parse_range(text: str) -> tuple[float, float]:
    """``"LO:HI"`` -> ``(lo, hi)`` with ``lo < hi``."""
    lo, sep, hi = text.partition(":")
    try:
        if not sep:
            raise ValueError
        span = float(lo), float(hi)
    except ValueError:
        raise OptionError(f"--range: expected LO:HI (two numbers, SI), got {text!r}") from None
    if not (span[0] < span[1] and all(map(math.isfinite, span))):
        raise OptionError(f"--range: LO must be below HI (both finite), got {text!r}")
    return span


def register(sub) -> None:
    p = sub.add_parser(
        "rlocus",
        help="root locus of the gimbal or wheel loop against a gain, the delay or a plant parameter",
        description="Closed-loop poles (eigenvalues of the closed-loop state matrix, both loops closed) "
        "against one parameter, followed by continuity and labelled with the open-loop mode each locus "
        "starts from. Writes a plot (-o, .png/.svg/.pdf) and/or prints the loci (--json).",
    )
    p.add_argument("--loop", choices=list(LOOP_PARAMETERS), default="gimbal",
                   help="the loop studied (default gimbal; its parameter defaults to D_B, the wheel's to K_W)")
    p.add_argument("--param", metavar="NAME", default=None,
                   help="K_B, D_B, delay (gimbal); K_W, D_W (wheel); tip_mass, boom_length, vehicle_inertia")
    p.add_argument("--range", metavar="LO:HI", default=None,
                   help="parameter range in SI (default: gains 0 to 10x, delay 0.01:2 s, plant 0.5x to 2x)")
    p.add_argument("--points", metavar="N", type=int, default=101,
                   help="initial number of parameter values (refined where poles move fast; default 101)")
    add_gains_option(p)
    add_delay_option(p)
    add_model_options(p)
    p.add_argument("--max-frequency", metavar="F", default=None,
                   help="frame the plot on poles up to this natural frequency (Hz, or a quantity: '2 mHz')")
    p.add_argument("-o", "--output", metavar="FILE", default=None, help="write the plot (.png, .svg or .pdf)")
    add_force_option(p)
    add_quiet_option(p)
    p.add_argument("--json", action="store_true", help="print the parameter values and the loci as JSON")
    p.set_defaults(func=run)
    register_margins(sub)


def register_margins(sub) -> None:
    p = sub.add_parser(
        "margins",
        help="gain, phase, delay and disk margins of the gimbal or wheel loop, per flexible mode too",
        description="Margins of one loop broken at the plant input (T_B or T_W), the other loop closed, from "
        "state-space frequency responses of L on a grid refined around its lightly damped poles and zeros: "
        "every phase crossing (gain margins, upward and downward), every gain crossing (phase and delay "
        "margins), the gain margin at each flexible resonance, the symmetric disk margin and the closed-loop "
        "poles with mode labels (damp table). For the gimbal loop also the delay study's rate-gain limit "
        "(D_B alone, K_B held) with its truncation flag. Frequencies in Hz.",
    )
    p.add_argument("--loop", choices=list(LOOP_PARAMETERS), default="gimbal",
                   help="the loop broken at the plant input (default gimbal)")
    add_gains_option(p)
    add_delay_option(p)
    p.add_argument("--no-roll-off", metavar="LOOP", action="append", choices=list(LOOP_PARAMETERS), default=[],
                   help="drop that loop's roll-off filter (gimbal: the rate path's, wheel: the angle signal's); "
                   "may be repeated")
    add_model_options(p)
    p.add_argument("-o", "--output", metavar="FILE", default=None,
                   help="write the Bode plot of L with its crossings marked (.png, .svg or .pdf)")
    p.add_argument("--fmin", metavar="F", default=None,
                   help="lowest frequency of the plot (Hz, or a quantity: '0.01 mHz'; default a decade below the "
                   "lowest crossing with a gain margin within 40 dB of 1, and every gain crossing)")
    p.add_argument("--fmax", metavar="F", default=None,
                   help="highest frequency of the plot (Hz, or a quantity: '500 mHz'; default a decade above the "
                   "highest such crossing or flexible resonance)")
    add_force_option(p)
    p.add_argument("--check", action="store_true", dest="check_margins",
                   help="check the margins against floors, one OK/FAIL line each: exit 1 when the closed loop is "
                   "unstable or a margin is below its floor (2 on bad input)")
    p.add_argument("--min-gain-margin", metavar="G", default=None,
                   help=f"with --check: floor of the gain margins, a factor > 1 (default {DEFAULT_FLOORS['gain']:g}, "
                   "6 dB): every upward margin (rigid and per flexible mode) >= G, every downward one <= 1/G")
    p.add_argument("--min-phase-margin", metavar="DEG", default=None,
                   help=f"with --check: floor of the phase margin in deg (default {DEFAULT_FLOORS['phase']:g})")
    p.add_argument("--min-disk-margin", metavar="A", default=None,
                   help=f"with --check: floor of the symmetric disk margin alpha, 0 < A < 2 (default "
                   f"{DEFAULT_FLOORS['disk']:g})")
    p.add_argument("--json", action="store_true", help="print one JSON object (with --check: a 'check' member)")
    p.set_defaults(func=run_margins)


def _rate_limit(model, gimbal, wheel):
    """The delay study for the given gimbal loop: the largest D_B with K_B, delay, roll-off, wheel held."""
    from ..locus import max_rate_gain

    return max_rate_gain(model, gimbal.delay, roll_off=gimbal.roll_off, K_B=gimbal.K_B,
                         pade_order=gimbal.pade_order, wheel=wheel)


def _rate_limit_dict(limit) -> dict:
    return {"D_B_max": finite_or_none(limit.value), "delay_s": limit.fixed, "mode": limit.mode,
            "frequency_hz": finite_or_none(limit.frequency / HZ),
            "truncation_limited": limit.truncation_limited, "note": limit.note}


def _floor(option: str, text, default: float, lo: float, hi: float) -> float:
    if text is None:
        return default
    try:
        value = float(text)
    except ValueError:
        raise OptionError(f"{option}: expected a number, got {text!r}") from None
    if not lo < value < hi:
        raise OptionError(f"{option} must lie between {lo:g} and {hi:g} (exclusive), got {text!r}")
    return value


def _floors(args) -> dict | None:
    given = [name for name, value in (("--min-gain-margin", args.min_gain_margin),
                                      ("--min-phase-margin", args.min_phase_margin),
                                      ("--min-disk-margin", args.min_disk_margin)) if value is not None]
    if not args.check_margins:
        if given:
            raise OptionError(f"{given[0]} is a floor of --check; add --check")
        return None
    return {"gain": _floor("--min-gain-margin", args.min_gain_margin, DEFAULT_FLOORS["gain"], 1.0, math.inf),
            "phase": _floor("--min-phase-margin", args.min_phase_margin, DEFAULT_FLOORS["phase"], 0.0, 180.0),
            "disk": _floor("--min-disk-margin", args.min_disk_margin, DEFAULT_FLOORS["disk"], 0.0, 2.0)}


def _band(args) -> tuple[float | None, float | None]:
    fmin = frequency_hz("--fmin", args.fmin, None)
    fmax = frequency_hz("--fmax", args.fmax, None)
    if (fmin is not None or fmax is not None) and not args.output:
        raise OptionError("--fmin/--fmax frame the plot; add -o FILE")
    if fmin is not None and fmax is not None and not fmin < fmax:
        raise OptionError(f"--fmin must be below --fmax, got {args.fmin!r} and {args.fmax!r}")
    return fmin, fmax


def margin_checks(result, floors: dict) -> list[dict]:
    """The ``margins --check`` verdicts: ``{name, floor, achieved, ok, text}`` per check (closed-loop
    stability, upward and downward gain margins, the worst flexible mode's, phase and disk margins)."""
    g, out = floors["gain"], []

    def add(name, floor, achieved, ok, text):
        out.append({"name": name, "floor": floor, "achieved": finite_or_none(achieved), "ok": bool(ok),
                    "text": f"{'OK  ' if ok else 'FAIL'}  {text}"})

    add("stable", None, math.nan, result.stable,
        "closed loop stable" if result.stable else result.note)
    up = min((c for c in result.phase_crossings if c.gain_margin > 1.0), key=lambda c: c.gain_margin, default=None)
    add("gain_margin", g, result.gain_margin, result.gain_margin >= g,
        f"gain margin (upward) >= {g:g}: {result.gain_margin:.6g}"
        + ("" if up is None else f" at {up.frequency_hz:.6g} Hz"))
    down = max((c for c in result.phase_crossings if c.gain_margin <= 1.0), key=lambda c: c.gain_margin, default=None)
    add("lower_gain_margin", 1.0 / g, result.lower_gain_margin, result.lower_gain_margin <= 1.0 / g,
        f"gain margin (downward) <= {1.0 / g:.6g}: "
        + ("none" if down is None else f"{down.gain_margin:.6g} at {down.frequency_hz:.6g} Hz"))
    worst = min(result.modes, key=lambda m: m.gain_margin, default=None)
    if worst is not None:
        where = (f"{worst.label} at {worst.natural_frequency_hz:.6g} Hz" if math.isfinite(worst.gain_margin)
                 else "no flexible mode's phase crosses -180 deg")
        add("flexible_gain_margin", g, worst.gain_margin, worst.gain_margin >= g,
            f"flexible-mode gain margin >= {g:g}: {worst.gain_margin:.6g} ({where})")
    pm = result.phase_margin
    add("phase_margin", floors["phase"], pm, math.isnan(pm) or pm >= floors["phase"],
        f"phase margin >= {floors['phase']:g} deg: "
        + ("none (|L| never crosses 1)" if math.isnan(pm) else f"{pm:.4f} deg"))
    alpha = result.disk.alpha
    add("disk_margin", floors["disk"], alpha, alpha >= floors["disk"],
        f"disk margin alpha >= {floors['disk']:g}: {alpha:.6g} at {result.disk.frequency_hz:.6g} Hz")
    return out


def run_margins(args) -> int:
    check_outputs(("-o", args.output, "figure"))
    floors = _floors(args)
    fmin, fmax = _band(args)
    check_model_args(args)  # before the imports
    from ..margins import margins

    gimbal, wheel = loops_from_args(args)
    if "gimbal" in args.no_roll_off:
        gimbal = dataclasses.replace(gimbal, roll_off=None)
    if "wheel" in args.no_roll_off:
        wheel = dataclasses.replace(wheel, roll_off=None)
    model = build_model(args)
    result = margins(model, args.loop, gimbal=gimbal, wheel=wheel)
    limit = _rate_limit(model, gimbal, wheel) if args.loop == "gimbal" else None
    if args.output:
        from ..plots.margins import margins_plot

        write_figure(margins_plot(result, fmin=fmin, fmax=fmax), args.output, force=args.force)
    checks = None if floors is None else margin_checks(result, floors)
    if args.json:
        out = {"basis": model.basis, "n_modes": model.n_modes, **result.as_dict()}
        if limit is not None:
            out["rate_gain_limit"] = _rate_limit_dict(limit)
        if checks is not None:
            out["check"] = {"ok": all(c["ok"] for c in checks), "floors": floors,
                            "checks": [{k: v for k, v in c.items() if k != "text"} for c in checks]}
        print_json(out)
    else:
        print(result.report(limit))
        if checks is not None:
            print("\n".join(c["text"] for c in checks))
            bad = [c["name"] for c in checks if not c["ok"]]
            print(f"{args.loop} loop: all {len(checks)} checks hold" if not bad else
                  f"{args.loop} loop: {len(bad)} of {len(checks)} checks FAIL ({', '.join(bad)})")
    if args.output:
        announce(args.output, to_stderr=args.json)
    return 0 if checks is None or all(c["ok"] for c in checks) else 1


def _parameter(args) -> str:
    name = args.param or DEFAULT_PARAMETER[args.loop]
    if name not in PARAMETERS:
        raise OptionError(f"--param: unknown parameter {name!r}; accepted: {', '.join(PARAMETERS)}")
    if name not in PLANT_PARAMETERS and name not in LOOP_PARAMETERS[args.loop]:
        other = next(loop for loop, names in LOOP_PARAMETERS.items() if name in names)
        raise OptionError(f"--param {name} belongs to the {other} loop; use --loop {other}")
    return name


def run(args) -> int:
    check_outputs(("-o", args.output, "figure"))
    max_hz = None if args.max_frequency is None else frequency_hz("--max-frequency", args.max_frequency, None)
    span = parse_range(args.range) if args.range else None
    check_model_args(args)  # before the imports
    name = _parameter(args)
    from ..locus import root_locus

    gimbal, wheel = loops_from_args(args)
    model = build_model(args)
    with progress_bar(args) as progress:
        locus = root_locus(model, name, gimbal=gimbal, wheel=wheel, span=span, points=args.points, progress=progress)
    if args.output:
        from ..plots.locus import root_locus_plot

        fmax = None if max_hz is None else HZ * max_hz
        write_figure(root_locus_plot(locus, max_frequency=fmax), args.output, force=args.force)
    if args.json:
        print_json({"loop": args.loop, "basis": model.basis, "n_modes": model.n_modes, **locus.as_dict()})
        if args.output:
            announce(args.output, to_stderr=True)
        return 0
    print(locus.report(args.loop))
    if args.output:
        announce(args.output)
    return 0
