"""``reactionboom export``: the design's controllers sampled and written as JSON, MATLAB .mat or a C header."""

from __future__ import annotations

from pathlib import Path

from ._common import OptionError, add_force_option, announce, check_outputs, output_file
from ._design import add_gains_option, add_model_options
from ._discretize import add_sampling_options, sampled_setup

#: Export formats (reactionboom.export.FORMATS) and the file suffix each expects.
SUFFIXES = {"json": ".json", "mat": ".mat", "c": ".h"}


def register(sub) -> None:
    p = sub.add_parser(
        "export",
        help="the controllers sampled at a rate, written as JSON, MATLAB .mat or a C header with a test vector",
        description="Discretise the design's controllers (as discretize) and write them for flight software: "
        "json (continuous and discrete state spaces, second-order sections, gains, signals and units, "
        "provenance, a test vector), mat (the same plus the plant, scipy.io.savemat) or c (a C99 header: "
        "second-order sections in direct-form II transposed, a step function and, under "
        "RB_CONTROLLER_TEST_VECTOR, the test vector). The file is refused when it exists and differs, "
        "unless --force.",
    )
    add_sampling_options(p)
    add_gains_option(p)
    add_model_options(p)
    p.add_argument("--format", choices=list(SUFFIXES), required=True, help="json, mat or c")
    p.add_argument("-o", "--output", metavar="FILE", required=True,
                   help="the file to write (.json, .mat or .h, by --format)")
    p.add_argument("--name", metavar="ID", default="rb_controller",
                   help="C identifier prefix of the header's functions and constants (default rb_controller)")
    add_force_option(p)
    p.set_defaults(func=run)


def _requirements(source) -> list[str]:
    """The design file's requirement lines (``# OK ...`` / ``# FAIL ...``, as tune --write-config writes)."""
    if source is None:
        return []
    try:
        lines = Path(source).read_text(encoding="utf-8").splitlines()
    except OSError:
        return []
    return [line[2:].strip() for line in lines if line.startswith(("# OK", "# FAIL"))]


def run(args) -> int:
    check_outputs(("-o", args.output, "file"))
    suffix = SUFFIXES[args.format]
    if Path(args.output).suffix.lower() != suffix:
        raise OptionError(f"-o {args.output}: a --format {args.format} file must end in {suffix}")
    if not args.name.isidentifier() or not args.name.isascii():
        raise OptionError(f"--name {args.name!r}: expected a C identifier")
    rate, options, gimbal, wheel, model, _ = sampled_setup(args)  # its options checked before its imports
    from ..export import c_header, controller_document, to_json, write_mat
    from ..sampled import discretize, sampled_plant

    controller = discretize(gimbal, wheel, 1.0 / rate, model=model, **options)
    document = controller_document(controller, model=model, source=args.config, requirements=_requirements(args.config))
    with output_file(args.output, option="-o", force=args.force) as tmp:
        if args.format == "json":
            tmp.write_text(to_json(document), encoding="utf-8")
        elif args.format == "c":
            tmp.write_text(c_header(document, name=args.name), encoding="utf-8")
        else:
            write_mat(tmp, document, model=model,
                      sampled_plant=sampled_plant(model, gimbal, 1.0 / rate,
                                                  computation_delay=controller.computation_delay,
                                                  delay=args.pickoff_delay))
    announce(args.output)
    return 0
