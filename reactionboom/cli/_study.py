"""``reactionboom convergence``: the pin-free against cantilever study."""

from __future__ import annotations

import math

from ..config.document import BASIS_NAMES
from ._common import add_force_option, add_quiet_option, announce, check_outputs, print_json, progress_bar, write_figure
from ._design import add_config_option, check_basis_option, model_config


def register(sub) -> None:
    p = sub.add_parser(
        "convergence",
        help="convergence of each modal basis to the finite-element referee",
        description="Relative error of the first K resonances and antiresonances of eps_dot/T_B against "
        "the finite-element referee, per basis and number of modes (orbit off: the referee's setting).",
    )
    add_config_option(p)
    p.add_argument("--basis", nargs="+", metavar="B", default=list(BASIS_NAMES),
                   help=f"bases to compare (default the built-in ones: {' '.join(BASIS_NAMES)}; any registered "
                   "basis is accepted)")
    p.add_argument("--max-modes", type=int, default=16, metavar="N", help="largest mode count (default 16)")
    p.add_argument("--k", type=int, default=4, metavar="K", help="resonances and antiresonances compared (4)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("-o", "--output", metavar="FILE", help="write the convergence plot (.png, .svg, .pdf)")
    add_force_option(p)
    add_quiet_option(p)
    p.set_defaults(func=run, orbit_rate=None, damping=None)


def mode_counts(max_modes: int) -> tuple[int, ...]:
    """1, 2, 4, 8, 12, 16, 24, 32, ... up to ``max_modes`` (which is always included)."""
    from ..errors import ParameterError

    if max_modes < 1:
        raise ParameterError(f"--max-modes must be a positive integer, got {max_modes}")
    counts = [n for n in (1, 2, 4, 8, 12, 16, 24, 32, 48, 64, 96, 128) if n < max_modes]
    return (*counts, max_modes)


def run(args) -> int:
    check_outputs(("-o", args.output, "figure"))
    for basis in args.basis:
        check_basis_option("--basis", basis)
    config, counts = model_config(args), mode_counts(args.max_modes)  # checked before the imports
    from ..convergence import convergence_table

    with progress_bar(args) as progress:
        table = convergence_table(config, bases=args.basis, mode_counts=counts, k=args.k, progress=progress)
    if args.output is not None:
        from ..plots.convergence import convergence_plot

        write_figure(convergence_plot(table), args.output, force=args.force)
    if args.json:
        print_json(table.to_dict())
        if args.output is not None:
            announce(args.output, to_stderr=True)
        return 0
    print(f"relative error against the FE referee (orbit off); first {table.k} resonances | antiresonances")
    print("reference (Hz): resonances " + ", ".join(f"{x:.7g}" for x in table.reference_resonances_hz)
          + "; antiresonances " + ", ".join(f"{x:.7g}" for x in table.reference_antiresonances_hz))
    for basis in table.resonance_error:
        print(f"\n{basis}")
        for i, n in enumerate(table.mode_counts):
            res = " ".join(_fmt(x) for x in table.resonance_error[basis][i])
            anti = " ".join(_fmt(x) for x in table.antiresonance_error[basis][i])
            print(f"  N={n:<3d} {res} | {anti}")
    if args.output is not None:
        announce(args.output)
    return 0


def _fmt(x: float) -> str:
    return f"{'-':>9}" if not math.isfinite(x) else f"{x:>9.2e}"

