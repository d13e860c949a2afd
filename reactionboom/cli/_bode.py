"""``reactionboom bode``: the frequency response of one channel (the paper's Fig. 3 by default)."""

from __future__ import annotations

import csv
import math

from ..errors import ParameterError, ReactionBoomError
from ..model import INPUTS, OUTPUTS
from ._common import add_model_options, build_model

#: Default plotting range (Hz): the rigid-body region up to the first six boom modes.
DEFAULT_FMIN_HZ, DEFAULT_FMAX_HZ = 1e-4, 1.0


def register(sub) -> None:
    p = sub.add_parser(
        "bode",
        help="Bode plot of a channel (default gimbal rate over gimbal torque, the paper's Fig. 3)",
        description="Frequency response of one channel of the linear model, on a grid refined around every "
        "lightly damped pole and zero; magnitude in dB, phase in degrees, frequency in Hz.",
    )
    p.add_argument("--input", default="T_B", help=f"input signal: {', '.join(INPUTS)} (default T_B)")
    p.add_argument("--output", default="eps_dot", help=f"output signal: {', '.join(OUTPUTS)} (default eps_dot)")
    add_model_options(p)
    p.add_argument("--fmin", type=float, default=DEFAULT_FMIN_HZ, metavar="HZ",
                   help=f"lowest frequency, Hz (default {DEFAULT_FMIN_HZ:g})")
    p.add_argument("--fmax", type=float, default=DEFAULT_FMAX_HZ, metavar="HZ",
                   help=f"highest frequency, Hz (default {DEFAULT_FMAX_HZ:g})")
    p.add_argument("--points", type=int, default=500, metavar="K",
                   help="log-spaced base points before refinement (default 500)")
    p.add_argument("--classical", action="store_true",
                   help="draw the classical pinned-free and clamped-free boom-with-tip frequencies")
    p.add_argument("-o", "--output-file", dest="figure", metavar="FILE", help="write the plot (.png, .svg or .pdf)")
    p.add_argument("--csv", metavar="FILE", help="write frequency_hz,magnitude_db,phase_deg, one row per grid point")
    p.set_defaults(func=run)


def _check_signal(name: str, valid, kind: str) -> str:
    if name not in valid:
        raise ParameterError(f"unknown {kind} signal {name!r}; valid {kind}s: {', '.join(valid)}")
    return name


def run(args) -> int:
    from ..frequency import bode_data, frequency_grid

    _check_signal(args.input, INPUTS, "input")
    _check_signal(args.output, OUTPUTS, "output")
    for name in ("fmin", "fmax"):
        value = getattr(args, name)
        if not (math.isfinite(value) and value > 0):
            raise ParameterError(f"--{name} must be a positive frequency in Hz, got {value!r}")
    if not args.fmin < args.fmax:
        raise ParameterError(f"--fmin must be below --fmax, got {args.fmin!r} and {args.fmax!r} Hz")
    if args.figure is not None:
        from ..plots._common import check_figure_path

        check_figure_path(args.figure)
    model = build_model(args)
    sys = model.linearize()
    two_pi = 2 * math.pi
    omega = frequency_grid(sys, wmin=args.fmin * two_pi, wmax=args.fmax * two_pi, points=args.points,
                           input=args.input, output=args.output)
    data = bode_data(sys, omega, input=args.input, output=args.output)
    if args.csv is not None:
        _write_csv(args.csv, data)
    if args.figure is not None:
        from ..plots._common import save_figure
        from ..plots.bode import bode_plot

        classical = None
        if args.classical:
            classical = {k: v / two_pi for k, v in model.classical_frequencies().items()}
        title = f"{args.output} / {args.input}: {model.n_modes} {model.basis} modes"
        save_figure(bode_plot(data, classical=classical, title=title), args.figure)
    print(f"{args.output}/{args.input}: {len(data.omega)} frequencies, {args.fmin:g} to {args.fmax:g} Hz; "
          f"{model.n_modes} {model.basis} modes")
    print("resonances (Hz):     " + ", ".join(f"{x:.6g}" for x in data.resonance_hz))
    print("antiresonances (Hz): " + ", ".join(f"{x:.6g}" for x in data.antiresonance_hz))
    for name, path in (("plot", args.figure), ("table", args.csv)):
        if path is not None:
            print(f"wrote {name} {path}")
    return 0


def _write_csv(path, data) -> None:
    try:
        with open(path, "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(["frequency_hz", "magnitude_db", "phase_deg"])
            for row in zip(data.frequency_hz, data.magnitude_db, data.phase_deg, strict=True):
                writer.writerow([f"{v:.12g}" for v in row])
    except OSError as exc:
        raise ReactionBoomError(f"cannot write --csv {str(path)!r}: {exc.strerror}") from None
