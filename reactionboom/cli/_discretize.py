"""``reactionboom discretize``: the design's controllers sampled, the sampled loop's poles and margins against
the continuous ones; shared sampling options (also ``export``, ``sample-rate``)."""

from __future__ import annotations

import dataclasses
import math

from ..units import HZ, TIME
from ._bode import frequency_hz
from ._common import (
    OptionError,
    add_force_option,
    announce,
    check_outputs,
    option_quantity,
    print_json,
    write_figure,
)
from ._design import add_gains_option, add_model_options, build_model, check_model_args, loops_from_args

#: Discretisation methods (as reactionboom.sampled.METHODS, which importing would cost the start-up).
METHODS = ("zoh", "tustin", "matched")
#: Treatments of the pick-off delay (reactionboom.sampled.DELAY_TREATMENTS).
DELAY_TREATMENTS = ("exact", "pade")


def add_sampling_options(parser, *, rate: bool = True) -> None:
    """``--rate --method --prewarp --computation-delay --pickoff-delay``."""
    if rate:
        parser.add_argument("--rate", metavar="F", required=True,
                            help="sample rate (Hz, or a quantity: '10Hz', '0.5 kHz'); must exceed the loops' bandwidth")
    parser.add_argument("--method", choices=METHODS, default="tustin",
                        help="discretisation of the controllers' filters (default tustin, pre-warped)")
    parser.add_argument("--prewarp", metavar="F", default=None,
                        help="Tustin pre-warping frequency (Hz or a quantity; 0: none; default the first flexible "
                        "resonance)")
    parser.add_argument("--computation-delay", metavar="X", default="0",
                        help="from reading the sensors to applying the torques: samples (a number >= 0, fractions "
                        "allowed) or a time ('20 ms'); default 0")
    parser.add_argument("--pickoff-delay", choices=DELAY_TREATMENTS, default="exact",
                        help="the rate pick-off delay in the sampled loop: exact (whole and fractional samples; "
                        "default) or pade (the continuous design's Pade model, sampled with the plant)")


def sampling_from_args(args, period: float | None) -> dict:
    """``{method, prewarp (rad/s or None), computation_delay (samples)}`` of the options, checked."""
    if args.method != "tustin" and args.prewarp is not None:
        raise OptionError(f"--prewarp applies to --method tustin, not {args.method}")
    prewarp = None
    if args.prewarp is not None:
        text = str(args.prewarp).strip()
        prewarp = 0.0 if text in ("0", "0.0") else HZ * frequency_hz("--prewarp", text, None)
        if period is not None and prewarp * period >= math.pi:
            raise OptionError(f"--prewarp {args.prewarp}: must lie below the Nyquist frequency {0.5 / period:g} Hz")
    return {"method": args.method, "prewarp": prewarp,
            "computation_delay": computation_delay(args.computation_delay, period)}


def computation_delay(text, period: float | None) -> float:
    """``--computation-delay``: a number of samples, or a time divided by the period."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        value = None
    if value is not None:
        if not (math.isfinite(value) and value >= 0):
            raise OptionError(f"--computation-delay must be a number of samples >= 0 or a time, got {text!r}")
        return value
    seconds = option_quantity("--computation-delay", text, TIME, nonnegative=True)
    if period is None:
        raise OptionError("--computation-delay: give a number of samples (no single sample period here)")
    return seconds / period


def rate_option(args) -> float:
    """``--rate`` in Hz (positive)."""
    return frequency_hz("--rate", args.rate, None)


def check_bandwidth(rate_hz: float, margins_by_loop: dict) -> None:
    """Refuse a rate below the loops' bandwidth (their highest gain crossing)."""
    from ..sampled_margins import loop_bandwidth_hz

    bandwidth = loop_bandwidth_hz(margins_by_loop)
    if rate_hz <= bandwidth:
        raise OptionError(f"--rate {rate_hz:g} Hz is below the loops' bandwidth ({bandwidth:.6g} Hz, the highest "
                          "gain crossing): no sampled controller can keep the loop")


def sampled_setup(args):
    """``(rate Hz, sampling options, gimbal, wheel, model, continuous margins)`` of a sampling command, with
    the rate checked against the loops' bandwidth."""
    rate = rate_option(args)
    options = sampling_from_args(args, 1.0 / rate)
    check_model_args(args)  # before the imports
    from ..margins import margins

    gimbal, wheel = loops_from_args(args)
    model = build_model(args)
    gains = {"gimbal": (gimbal.K_B, gimbal.D_B), "wheel": (wheel.K_W, wheel.D_W)}
    cont = {lp: margins(model, lp, gimbal=gimbal, wheel=wheel) for lp in gains if any(gains[lp])}
    check_bandwidth(rate, cont)
    return rate, options, gimbal, wheel, model, cont


def register(sub) -> None:
    p = sub.add_parser(
        "discretize",
        help="the controllers sampled at a rate: the sampled loop's poles and margins against the continuous ones",
        description="Discretise the gimbal and wheel controllers (filters section by section: zoh, tustin with "
        "pre-warping, matched pole-zero), sample the plant exactly with a zero-order hold (computation delay and "
        "rate pick-off delay in whole and fractional samples), close the loop and compare its poles (s = ln z / T) "
        "and margins (from L(e^{jwT})) with the continuous design's. --check SPEC applies a poles --check spec "
        "to the sampled poles. Frequencies in Hz.",
    )
    add_sampling_options(p)
    add_gains_option(p)
    add_model_options(p)
    p.add_argument("--check", metavar="SPEC", default=None,
                   help="a pole spec (as poles --check) checked on the sampled closed loop: exit 1 when it fails")
    p.add_argument("-o", "--output", metavar="FILE", default=None,
                   help="write the poles and flexible margins, sampled against continuous (.png, .svg or .pdf)")
    add_force_option(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args) -> int:
    check_outputs(("-o", args.output, "figure"))
    rate, options, gimbal, wheel, model, cont = sampled_setup(args)
    from ..sampled_margins import sampled_design

    result = sampled_design(model, gimbal, wheel, 1.0 / rate, delay=args.pickoff_delay, continuous=False, **options)
    result = dataclasses.replace(result, continuous_margins=cont)
    from ._design import design

    spec = design(args).spec
    report = None if spec is None else result.check(spec)
    if args.output:
        write_figure(result.plot().figure, args.output, force=args.force)
    if args.json:
        out = result.as_dict()
        if report is not None:
            out["check"] = report.as_dict()
        print_json(out)
    else:
        print(result.report())
        if report is not None:
            print(f"{spec.source} on the sampled closed loop:")
            print(report.report())
    if args.output:
        announce(args.output, to_stderr=args.json)
    return 0 if report is None or report.ok else 1
