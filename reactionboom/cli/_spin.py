"""``reactionboom spin``: spin-axis path of a coaxial cluster under a body-fixed torque."""

from __future__ import annotations

import argparse
import csv
import math
import sys

from ..errors import ParameterError
from ._common import add_force_option, announce, check_outputs, finite_or_none, output_file, print_json, write_figure


def _body(text: str) -> tuple[float, float, float]:
    """``C,A,SPIN`` -> three floats (argparse type; the physics is checked by SpinningBody)."""
    parts = text.split(",")
    try:
        if len(parts) != 3:
            raise ValueError
        return tuple(float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected C,A,SPIN (axial inertia kg m^2, transverse inertia kg m^2, spin rad/s), "
            f"got {text!r}"
        ) from None


def register(sub) -> None:
    p = sub.add_parser(
        "spin",
        help="spin-axis path of coaxial spinning bodies under a body-fixed torque (linear)",
        description="Precession and nutation of a cluster of coaxial, differentially spinning "
        "bodies (second paper): a torque about the x axis of one body for a duration. Prints the "
        "derived quantities (SI; angles and circle radii in rad unless named _deg).",
    )
    p.add_argument("--body", metavar="C,A,SPIN", type=_body, action="append", required=True,
                   help="a body: axial inertia C (kg m^2), transverse inertia A about the "
                   "cluster's mass centre (kg m^2), spin rate (rad/s); repeat for each body")
    p.add_argument("--torqued", metavar="K", type=int, default=0,
                   help="index of the torqued body, counting the --body options from 0 (default 0)")
    p.add_argument("--torque", metavar="T", type=float, required=True,
                   help="torque about the torqued body's x axis (N m)")
    p.add_argument("--duration", metavar="DT", type=float, required=True,
                   help="duration of the torque from t = 0 (s)")
    p.add_argument("--time", metavar="T_END", type=float, default=None,
                   help="final time (s); default: DT plus two inertial nutation periods")
    p.add_argument("--points", metavar="N", type=int, default=None,
                   help="number of time samples (default: 40 per period of the fastest motion)")
    p.add_argument("-o", "--output", metavar="FILE", default=None,
                   help="write the path with the graphical construction (.png, .svg or .pdf)")
    p.add_argument("--csv", metavar="FILE", default=None,
                   help="write the time history (header row, SI units)")
    add_force_option(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def _cluster(args):
    from ..coaxial import CoaxialCluster, SpinningBody

    bodies = []
    for k, (c, a, s) in enumerate(args.body):
        try:
            bodies.append(SpinningBody(c, a, s))
        except ParameterError as exc:
            raise ParameterError(f"--body number {k} ({c:g},{a:g},{s:g}): {exc}") from None
    try:
        return CoaxialCluster(bodies, torqued=args.torqued)
    except ParameterError as exc:
        raise ParameterError(f"--torqued: {exc}") from None


def summary(cluster, response, construction, path) -> dict:
    """The JSON object: derived quantities (SI, rad) of the cluster and its response."""
    import numpy as np

    _centre, radius = response.nutation_circle
    t_xr, t_yr = response.reaction_torque(path.time)
    g = construction
    return {
        "bodies": len(cluster.bodies),
        "torqued": cluster.torqued,
        "transverse_inertia": cluster.transverse_inertia,
        "spin_momentum": cluster.spin_momentum,
        "rest_transverse_inertia": cluster.rest_transverse_inertia,
        "rest_spin_momentum": cluster.rest_spin_momentum,
        "nutation_rate_inertial": cluster.nutation_rate_inertial,
        "nutation_rate_body": cluster.nutation_rate_body,
        "equivalent_axial_inertia": finite_or_none(cluster.equivalent_axial_inertia),
        "curve": None if g is None else g.kind,
        "fixed_circle_radius": None if g is None else g.fixed_circle_radius,
        "rolling_circle_radius": None if g is None else g.rolling_circle_radius,
        "point_distance": None if g is None else g.point_distance,
        "nutation_circle_radius": finite_or_none(radius),
        "max_deviation_deg": finite_or_none(math.degrees(response.max_deviation)),
        "max_reaction_torque": float(np.max(np.hypot(t_xr, t_yr))),
        "time_end": float(path.time[-1]),
    }


def _write_csv(filename, response, path) -> None:
    wx, wy = response.rates_body(path.time)
    tx, _ = response.torque_body(path.time)
    t_xr, t_yr = response.reaction_torque(path.time)
    header = ["time_s", "dtheta_rad", "dmu_rad", "w_x_rad_s", "w_y_rad_s", "T_x_Nm", "T_xR_Nm",
              "T_yR_Nm"]
    with open(filename, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        for row in zip(path.time, path.dtheta, path.dmu, wx, wy, tx, t_xr, t_yr, strict=True):
            writer.writerow([f"{v + 0.0:.12g}" for v in row])


def _write_figure(filename: str, response, construction, path, force: bool) -> None:
    from ..coaxial import construction_data
    from ..plots.coaxial import spin_axis_path_plot

    snap = None if construction is None else construction_data(response)
    write_figure(spin_axis_path_plot(path, construction=snap), filename, force=force)


def run(args) -> int:
    check_outputs(("-o", args.output, "figure"), ("--csv", args.csv, "file"))
    if args.points is not None and args.points < 2:  # before the imports
        raise ParameterError(f"--points must be at least 2, got {args.points}")
    from ..coaxial import default_t_end, graphical_construction, linear_response, spin_axis_path

    cluster = _cluster(args)
    response = linear_response(cluster, args.torque, args.duration)
    t_end = default_t_end(cluster, response.duration) if args.time is None else args.time
    path = spin_axis_path(response, t_end, points=args.points)
    try:
        construction = graphical_construction(response)
    except ParameterError:
        construction = None  # spin 0, H = 0, resonance or T = 0: no finite circles
    if args.csv:
        with output_file(args.csv, option="--csv", force=args.force) as tmp:
            _write_csv(tmp, response, path)
    if args.output:
        _write_figure(args.output, response, construction, path, args.force)
    data = summary(cluster, response, construction, path)
    warning = response.validity_warning()
    if warning is not None:  # the key only then: the output of a valid run stays as it was
        data["linear_valid"] = False
        print(f"reactionboom: warning: {warning}", file=sys.stderr)
    written = [p for p in (args.csv, args.output) if p]
    if args.json:
        print_json(data)
        for p in written:
            announce(p, to_stderr=True)
        return 0
    print(f"{'quantity':<26}{'value':>16}  unit")
    units = {"transverse_inertia": "kg*m^2", "spin_momentum": "N*m*s",
             "rest_transverse_inertia": "kg*m^2", "rest_spin_momentum": "N*m*s",
             "nutation_rate_inertial": "rad/s", "nutation_rate_body": "rad/s",
             "equivalent_axial_inertia": "kg*m^2", "fixed_circle_radius": "rad",
             "rolling_circle_radius": "rad", "point_distance": "rad",
             "nutation_circle_radius": "rad", "max_deviation_deg": "deg",
             "max_reaction_torque": "N*m", "time_end": "s"}
    for key, value in data.items():
        shown = "-" if value is None else (f"{value:.6g}" if isinstance(value, float) else value)
        shown = "False" if value is False else shown
        print(f"{key:<26}{shown!s:>16}  {units.get(key, '')}")
    for p in written:
        announce(p)
    return 0
