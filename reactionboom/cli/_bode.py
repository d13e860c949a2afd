"""``reactionboom bode``: the frequency response of one channel (the paper's Fig. 3 by default)."""

from __future__ import annotations

import csv
import math

from ..errors import ParameterError
from ..units import HZ, RATE
from ._common import add_force_option, announce, check_outputs, option_quantity, output_file, write_figure
from ._design import add_model_options, build_model, check_model_args

#: Default plotting range (Hz): the rigid-body region up to the first six boom modes.
DEFAULT_FMIN_HZ, DEFAULT_FMAX_HZ = 1e-4, 1.0
#: The model's signals (as reactionboom.model.INPUTS/OUTPUTS, which importing would cost every command's
#: start-up; tests/test_bode.py checks they agree).
INPUTS = ("T_B", "T_W", "F_J", "T_D")
OUTPUTS = ("theta", "beta", "eps", "eps_dot", "delta", "omega_w")


def register(sub) -> None:
    p = sub.add_parser(
        "bode",
        help="Bode plot of a channel (default gimbal rate over gimbal torque, the paper's Fig. 3)",
        description="Frequency response of one channel of the linear model, on a grid refined around every "
        "lightly damped pole and zero; magnitude in dB, phase in degrees, frequency in Hz.",
    )
    p.add_argument("--input", default="T_B", help=f"input signal: {', '.join(INPUTS)} (default T_B)")
    p.add_argument("--signal", "--output-signal", dest="signal", default="eps_dot", metavar="OUTPUT",
                   help=f"output signal: {', '.join(OUTPUTS)} (default eps_dot)")
    add_model_options(p)
    p.add_argument("--fmin", default=None, metavar="F",
                   help=f"lowest frequency: Hz, or a quantity such as '1 mHz' (default {DEFAULT_FMIN_HZ:g} Hz)")
    p.add_argument("--fmax", default=None, metavar="F",
                   help=f"highest frequency: Hz, or a quantity (default {DEFAULT_FMAX_HZ:g} Hz)")
    p.add_argument("--points", type=int, default=500, metavar="K",
                   help="log-spaced base points before refinement (default 500)")
    p.add_argument("--classical", action="store_true",
                   help="draw the classical pinned-free and clamped-free boom-with-tip frequencies")
    p.add_argument("-o", "--output", dest="figure", metavar="FILE", help="write the plot (.png, .svg or .pdf)")
    p.add_argument("--csv", metavar="FILE", help="write frequency_hz,magnitude_db,phase_deg, one row per grid point")
    add_force_option(p)
    p.set_defaults(func=run)


def frequency_hz(option: str, text, default: float) -> float:
    """A frequency option in Hz: a bare number is Hz; a quantity string (``"1 mHz"``, ``"0.1 rad/s"``) is
    converted."""
    if text is None:
        return default
    try:
        return _positive_hz(option, float(text))
    except ValueError:
        pass
    return _positive_hz(option, option_quantity(option, text, RATE) / HZ)


def _positive_hz(option: str, value: float) -> float:
    if not (math.isfinite(value) and value > 0):
        raise ParameterError(f"{option} must be a positive frequency in Hz, got {value!r}")
    return value


def _check_signal(name: str, valid, kind: str) -> str:
    if name not in valid:
        raise ParameterError(f"unknown {kind} signal {name!r}; valid {kind}s: {', '.join(valid)}")
    return name


def run(args) -> int:
    _check_signal(args.input, INPUTS, "input")
    _check_signal(args.signal, OUTPUTS, "output")
    fmin = frequency_hz("--fmin", args.fmin, DEFAULT_FMIN_HZ)
    fmax = frequency_hz("--fmax", args.fmax, DEFAULT_FMAX_HZ)
    if not fmin < fmax:
        raise ParameterError(f"--fmin must be below --fmax, got {fmin!r} and {fmax!r} Hz")
    check_outputs(("-o", args.figure, "figure"), ("--csv", args.csv, "file"))
    check_model_args(args)  # the whole --config file and the model options, before the imports
    from ..frequency import bode_data, frequency_grid

    model = build_model(args)
    sys = model.linearize()
    omega = frequency_grid(sys, wmin=fmin * HZ, wmax=fmax * HZ, points=args.points,
                           input=args.input, output=args.signal)
    data = bode_data(sys, omega, input=args.input, output=args.signal)
    if args.csv is not None:
        with output_file(args.csv, option="--csv", force=args.force) as tmp:
            _write_csv(tmp, data)
    if args.figure is not None:
        from ..plots.bode import bode_plot

        classical = None
        if args.classical:
            classical = {k: v / HZ for k, v in model.classical_frequencies().items()}
        title = f"{args.signal} / {args.input}: {model.n_modes} {model.basis} modes"
        write_figure(bode_plot(data, classical=classical, title=title), args.figure, force=args.force)
    print(f"{args.signal}/{args.input}: {len(data.omega)} frequencies, {fmin:g} to {fmax:g} Hz; "
          f"{model.n_modes} {model.basis} modes")
    print("resonances (Hz):     " + ", ".join(f"{x:.6g}" for x in data.resonance_hz))
    print("antiresonances (Hz): " + ", ".join(f"{x:.6g}" for x in data.antiresonance_hz))
    for what, path in (("plot ", args.figure), ("table ", args.csv)):
        if path is not None:
            announce(path, what=what)
    return 0


def _write_csv(path, data) -> None:
    with open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["frequency_hz", "magnitude_db", "phase_deg"])
        for row in zip(data.frequency_hz, data.magnitude_db, data.phase_deg, strict=True):
            writer.writerow([f"{v:.12g}" for v in row])
