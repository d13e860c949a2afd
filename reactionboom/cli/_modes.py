"""``reactionboom modes`` and ``reactionboom poles``: open-loop modal analysis."""

from __future__ import annotations

from ..units import HZ
from ._common import OptionError, poles_rows, print_json
from ._design import (
    add_gains_option,
    add_model_options,
    build_model,
    check_model_args,
    design,
    loops_from_args,
    parse_gains,
)


def register(sub) -> None:
    p = sub.add_parser(
        "modes",
        help="resonances and antiresonances of gimbal rate over gimbal torque beside the classical boom",
        description="Per flexible mode: the resonance of eps_dot/T_B (gimbal free), the classical "
        "pinned-free boom-with-tip frequency and their relative gap; the antiresonance (gimbal "
        "locked), the classical clamped-free frequency and their gap. Undamped natural frequencies, Hz. "
        "Beside each frequency, its convergence estimate: the relative change against the same basis with "
        "more modes (n + 8); a '!' flags a mode that moves by more than 1e-4 (not converged).",
    )
    add_model_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run_modes)
    p = sub.add_parser(
        "poles",
        help="open-loop (or closed-loop) poles with mode labels",
        description="Open-loop poles of the linear model: real and imaginary parts (1/s), natural "
        "frequency (Hz) and damping ratio, labelled by mode (wheel, rigid, libration, flexible k). "
        "With --closed-loop, the poles with both loops closed (gains from the --config file's "
        "[gimbal_loop]/[wheel_loop] tables, the defaults, or --gains), each labelled with the open-loop "
        "mode it continues from (or delay, filter for controller states). With --check SPEC.toml, the poles "
        "are checked against the spec's bounds (reactionboom.testing: one table per mode group, e.g. [flexible] "
        "min_damping = 0.0025) and one OK/FAIL line is printed per bound: exit status 0 when all hold, 1 when "
        "any is broken, 2 on bad input. The spec's own [gimbal_loop]/[wheel_loop] tables, if any, override the "
        "--config file's.",
    )
    add_model_options(p)
    p.add_argument("--closed-loop", action="store_true", help="close the gimbal and wheel loops")
    add_gains_option(p)
    p.add_argument("--check", metavar="SPEC.toml", default=None,
                   help="check the poles against a spec file's bounds (exit 1 when one is broken)")
    p.add_argument("--json", action="store_true", help="print one JSON list (with --check: the report)")
    p.set_defaults(func=run_poles)


def modes_table(model) -> dict:
    """The ``modes`` report as a dict of lists (Hz), with the per-mode convergence estimate
    (:func:`reactionboom.convergence.mode_convergence`) under ``"convergence"``."""
    from ..convergence import mode_convergence

    res, anti = model.resonances(), model.antiresonances()
    classical = model.classical_frequencies()
    return {
        "basis": model.basis,
        "n_modes": model.n_modes,
        "orbit_rate": model.config.orbit.rate,
        "damping_ratio": model.config.damping.ratio,
        "resonances_hz": list(res.flexible * (1 / HZ)),
        "antiresonances_hz": list(anti.flexible * (1 / HZ)),
        "pin_free_hz": list(classical["pinned-free"] * (1 / HZ)),
        "cantilever_hz": list(classical["clamped-free"] * (1 / HZ)),
        "librations_free_hz": list(res.librations * (1 / HZ)),
        "librations_locked_hz": list(anti.librations * (1 / HZ)),
        "convergence": mode_convergence(model.dynamics).to_dict(),
    } | _libration_status(res, anti)


def _libration_status(res, anti) -> dict:
    """Status and growth rate (1/s) of the librations, only when one is not stable."""
    if res.stable and anti.stable:
        return {}
    out = {}
    for name, freqs in (("free", res), ("locked", anti)):
        status = freqs.libration_status or ("stable",) * len(freqs.librations)
        growth = freqs.libration_growth_rates if freqs.libration_growth_rates is not None else 0 * freqs.librations
        out[f"librations_{name}_status"] = list(status)
        out[f"librations_{name}_growth_rate"] = [float(g) for g in growth]
    return out


def _libration_text(table, name) -> str:
    status = table.get(f"librations_{name}_status")
    parts = []
    for k, x in enumerate(table[f"librations_{name}_hz"]):
        if status is None or status[k] == "stable":
            parts.append(f"{x:.4g}")
        elif status[k] == "neutral":
            parts.append("0 (neutral: no restoring stiffness)")
        else:
            rate = table[f"librations_{name}_growth_rate"][k]
            parts.append(f"{x:.4g} (unstable: grows at {rate:.4g} 1/s)")
    return ", ".join(parts)


def _change_text(change) -> str:
    """A convergence column entry: the relative change, or ``n/a`` where the larger model gave none."""
    return f"{'n/a':>9}" if change is None else f"{change:>9.1e}"


def _convergence_text(table) -> str:
    """The footnote on the convergence columns: what they compare and which modes are flagged."""
    conv = table["convergence"]
    residual = table["n_modes"] if conv["residual"] else None
    flagged = {name: [str(k) for k, ok in enumerate(conv[f"{name}_converged"], 1)
                      if not ok and not (name == "resonance" and k == residual)]
               for name in ("resonance", "antiresonance")}
    head = (f"conv.: change against {conv['reference_modes']} {table['basis']} modes (a lower bound of the "
            f"error); ! = not converged to {conv['tolerance']:g}")
    if conv["residual"]:
        head = (f"resonance {table['n_modes']} is the residual shape's (the static deflection of the modes left "
                f"out), not a boom mode; " + head)
    if not any(flagged.values()):
        return head + ": every mode converged"
    parts = [f"{name}s {', '.join(ks)}" for name, ks in flagged.items() if ks]
    return head + ": " + "; ".join(parts)


def run_modes(args) -> int:
    check_model_args(args)  # the whole file is validated, loop tables included, and the model options
    table = modes_table(build_model(args))
    if args.json:
        print_json(table)
        return 0
    print(
        f"basis {table['basis']}, {table['n_modes']} modes, orbit rate {table['orbit_rate']:.6g} rad/s, "
        f"damping ratio {table['damping_ratio']:g}; undamped natural frequencies in Hz"
    )
    conv = table["convergence"]
    print(f"{'mode':>4}  {'resonance':>12} {'conv.':>9}  {'pinned-free':>12} {'gap':>10}   "
          f"{'antiresonance':>13} {'conv.':>9}  {'clamped-free':>12} {'gap':>10}")
    rows = zip(table["resonances_hz"], conv["resonance_change"], conv["resonance_converged"], table["pin_free_hz"],
               table["antiresonances_hz"], conv["antiresonance_change"], conv["antiresonance_converged"],
               table["cantilever_hz"], strict=True)
    residual = table["n_modes"] if conv["residual"] else None
    for k, (r, rc, rok, pf, a, ac, aok, cf) in enumerate(rows, 1):
        if k == residual:  # the residual shape's own resonance: not a boom mode, no pinned-free counterpart
            left = f"{r:>12.6g} {'residual':>9}  {pf:>12.6g} {'':>10}"
        else:
            left = f"{r:>12.6g} {_change_text(rc)}{' ' if rok else '!'} {pf:>12.6g} {r / pf - 1:>+10.3e}"
        print(f"{k:>4}  {left}   {a:>13.6g} {_change_text(ac)}{' ' if aok else '!'} {cf:>12.6g} {a / cf - 1:>+10.3e}")
    print(_convergence_text(table))
    if table["librations_free_hz"]:
        print("gravity-gradient librations (Hz): gimbal free " + _libration_text(table, "free")
              + "; gimbal locked " + _libration_text(table, "locked"))
    return 0


def run_poles(args) -> int:
    if args.gains is not None and not args.closed_loop:
        raise OptionError("--gains needs --closed-loop")
    if args.gains is not None:
        parse_gains(args.gains)  # refused before the model is assembled
    check_model_args(args)  # the whole file, loop tables included, and the model options: before the imports
    if args.check is not None:
        return _check_poles(args)
    if args.closed_loop:
        from ..locus import closed_loop_poles

        gimbal, wheel = loops_from_args(args)
        poles = closed_loop_poles(build_model(args), gimbal, wheel)
    else:
        poles = build_model(args).poles()  # the whole file was validated above, loop tables included
    if args.json:
        print_json(poles_rows(poles))
    else:
        from ..poles import poles_table

        print(poles_table(poles))
    return 0


def _check_poles(args) -> int:
    """``poles --check SPEC``: the bounds of a spec file on the (closed-loop) poles and their groups."""
    from ..testing import check_spec

    spec = design(args).spec
    if not args.closed_loop and spec.loop_tables:
        raise OptionError(f"{spec.source} gives loop tables: check it with --closed-loop")
    model = build_model(args)
    if args.closed_loop:
        from ..tuning import pole_groups

        gimbal, wheel = loops_from_args(args)
        poles = pole_groups(model, gimbal, wheel)
        what = (f"closed loop: K_B {gimbal.K_B:.6g} N*m/rad, D_B {gimbal.D_B:.6g} N*m*s, delay {gimbal.delay:g} s; "
                f"K_W {wheel.K_W:.6g} N*m/rad, D_W {wheel.D_W:.6g} s")
    else:
        poles = model.poles()
        what = "open loop"
    if spec.robust is not None and not args.closed_loop:
        raise OptionError(f"{spec.source} gives a [robust] table: check it with --closed-loop")
    report = check_spec(spec, poles)
    study = _robust_check(args, spec, model, gimbal, wheel) if spec.robust is not None else None
    if args.json:
        out = {**report.as_dict(), "model": f"{model.n_modes} {model.basis} modes", "design": what}
        if study is not None:
            out["robust"] = study.as_dict()
        print_json(out)
    else:
        print(f"{spec.source}: {what}; {model.n_modes} {model.basis} modes")
        if spec.bounds:
            print(report.report())
        if study is not None:
            print(study.report())
    return 0 if report.ok and (study is None or study.ok) else 1


def _robust_check(args, spec, model, gimbal, wheel):
    """A spec's ``[robust]`` table: the study of the design (its loops as checked) over the spec's
    ``[uncertainty]``, else the design file's."""
    import dataclasses

    from ..robust.uncertainty import resolve_entries
    from ..testing import check_robust

    d = dataclasses.replace(design(args), config=model.config, gimbal=gimbal, wheel=wheel)
    entries = spec.uncertainty or d.file.uncertainty
    if not entries:
        raise OptionError(f"{spec.source} gives a [robust] table but neither it nor the design file has an "
                          "[uncertainty] table")
    r = spec.robust
    return check_robust(d, resolve_entries(entries, d, spec.source if spec.uncertainty else d.source),
                        samples=r.samples, seed=r.seed, min_pass=r.min_pass, method=r.method, n_modes=model.n_modes,
                        basis=model.basis)
