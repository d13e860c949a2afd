"""The tuned controllers exported for flight software: JSON, MATLAB ``.mat`` and a C header.

All three carry the same content (see docs/flight.md, 'Export formats'):

* the sample period, the discretisation method (and pre-warping frequency), the computation delay the
  design was analysed with;
* the signals with their units: inputs ``theta_c, theta, eps`` (rad), the rate sample (``eps_dot_delayed``
  or ``eps_dot``, rad/s), ``omega_w`` (rad/s); outputs ``T_B, T_W`` (N m);
* the gains (``K_B`` N m/rad, ``D_B`` N m s, ``K_W`` N m/rad, ``D_W`` s);
* the continuous and discrete controllers as state spaces (:meth:`DiscreteController.continuous`,
  :meth:`DiscreteController.state_space`) and as transfer-function coefficients: per filter section
  (continuous ``num, den`` in powers of ``s``; discrete second-order sections ``b, a`` in powers of
  ``z^-1``, ``a0 = 1``) and per path (the sections multiplied out);
* provenance: package version, model (modes, basis), the design file and its requirement lines when known.

The ``.mat`` file adds the plant (continuous ``A, B, C, D`` and the sampled plant).  The C header
implements the difference equations as second-order sections in direct-form II transposed (per section
``y = b0 x + s1; s1 = b1 x - a1 y + s2; s2 = b2 x - a2 y``), then the gains::

    T_B = K_B (theta - theta_c) - D_B F_B(rate),      T_W = K_W F_W(theta + eps) - K_W D_W omega_w

and a test vector (inputs and the outputs :func:`run_sections` computes from them, from rest) under
``#ifdef RB_CONTROLLER_TEST_VECTOR``.  :func:`run_sections` does the same arithmetic in the same order
as the header, so a compiled header reproduces it to the last bits (without fused multiply-adds).
"""

from __future__ import annotations

import json
import math

import numpy as np

from . import __version__
from .errors import ParameterError
from .sampled import DiscreteController

#: Export formats.
FORMATS = ("json", "mat", "c")
#: Units of the controller's signals.
SIGNAL_UNITS = {"theta_c": "rad", "theta": "rad", "eps": "rad", "eps_dot": "rad/s", "eps_dot_delayed": "rad/s",
                "omega_w": "rad/s", "T_B": "N*m", "T_W": "N*m"}
#: Length of the generated test vector (samples).
TEST_SAMPLES = 256


def _matrix(M) -> list:
    return np.asarray(M, float).tolist()


def _path_tf(sections) -> tuple[np.ndarray, np.ndarray]:
    """The sections of one path multiplied out: ``(b, a)`` in powers of ``z^-1``."""
    b, a = np.ones(1), np.ones(1)
    for s in sections:
        b, a = np.convolve(b, s.b), np.convolve(a, s.a)  # (polymul would drop a leading b0 = 0)
    return b, a


def run_sections(controller: DiscreteController, u: np.ndarray) -> np.ndarray:
    """The controller run from rest on input samples ``u`` (shape ``(5, N)``, rows as
    :attr:`DiscreteController.inputs`) by the second-order sections in direct-form II transposed, in the
    C header's order of operations; returns ``(2, N)``: ``T_B, T_W``."""
    u = np.asarray(u, float)
    if u.ndim != 2 or u.shape[0] != 5:
        raise ParameterError(f"u must have shape (5, N), got {u.shape}")
    g, w = controller.gimbal, controller.wheel
    rate, angle = controller.path("rate"), controller.path("angle")
    state = {s.name: [0.0, 0.0] for s in controller.sections}
    out = np.zeros((2, u.shape[1]))

    def section(s, x: float) -> float:
        st = state[s.name]
        b0, b1, b2 = (float(v) for v in s.b)
        a1, a2 = float(s.a[1]), float(s.a[2])
        y = b0 * x + st[0]
        st[0] = b1 * x - a1 * y + st[1]
        st[1] = b2 * x - a2 * y
        return y

    for k in range(u.shape[1]):
        theta_c, theta, eps, r, omega_w = (float(v) for v in u[:, k])
        for s in rate:
            r = section(s, r)
        phi = theta + eps
        for s in angle:
            phi = section(s, phi)
        out[0, k] = g.K_B * (theta - theta_c) - g.D_B * r
        out[1, k] = w.K_W * phi - (w.K_W * w.D_W) * omega_w
    return out


def excitation(controller: DiscreteController, n: int = TEST_SAMPLES) -> np.ndarray:
    """A deterministic input sequence ``(5, n)``: a step in each input at a different sample plus seeded
    Gaussian noise (``numpy.random.default_rng(2026)``), at attitude-control scales (1e-2 rad, 1e-3 rad/s,
    1 rad/s of wheel speed)."""
    rng = np.random.default_rng(2026)
    scale = np.array([1e-2, 1e-2, 1e-2, 1e-3, 1.0])[:, None]
    u = rng.standard_normal((5, n)) * 0.1
    for i in range(5):
        u[i, (i + 1) * n // 8:] += 1.0
    return u * scale


def _abcd(abcd) -> dict:
    return dict(zip("ABCD", (_matrix(x) for x in abcd), strict=True))


def _sections_dict(controller: DiscreteController) -> list[dict]:
    return [{"name": s.name, "path": s.path, "order": s.order,
             "continuous": {"num": _matrix(s.num), "den": _matrix(s.den), **_abcd(s.continuous)},
             "discrete": {"b": _matrix(s.b), "a": _matrix(s.a), **_abcd(s.discrete)}}
            for s in controller.sections]


def _ss(sys) -> dict:
    return {"A": _matrix(sys.A), "B": _matrix(sys.B), "C": _matrix(sys.C), "D": _matrix(sys.D),
            "inputs": list(sys.input_labels), "outputs": list(sys.output_labels), "states": list(sys.state_labels),
            "dt": 0.0 if not sys.isdtime() else float(sys.dt)}


def controller_document(controller: DiscreteController, *, model=None, source: str | None = None,
                        requirements=()) -> dict:
    """The export's content as a JSON-ready dict (module docstring).

    Parameters
    ----------
    controller : DiscreteController
    model : BoomModel, optional
        For the provenance (modes, basis).
    source : str, optional
        The design file.
    requirements : sequence of str
        The design's requirement lines (e.g. the ``OK``/``FAIL`` lines ``tune --write-config`` writes).
    """
    if not isinstance(controller, DiscreteController):
        raise ParameterError(f"controller must be a DiscreteController, got {type(controller).__name__}")
    c, g, w = controller, controller.gimbal, controller.wheel
    paths = {}
    for path in ("rate", "angle"):
        b, a = _path_tf(c.path(path))
        paths[path] = {"b": _matrix(b), "a": _matrix(a)}
    u = excitation(c)
    return {
        "format": "reactionboom controller export 1",
        "provenance": {"package": "reactionboom", "version": __version__, "source": source,
                       "n_modes": None if model is None else model.n_modes,
                       "basis": None if model is None else model.basis, "requirements": list(requirements)},
        "sample_period_s": c.period, "sample_rate_hz": c.rate_hz, "method": c.method,
        "prewarp_hz": c.prewarp / (2 * math.pi) if math.isfinite(c.prewarp) else None,
        "computation_delay_samples": c.computation_delay, "pickoff_delay_s": g.delay,
        "inputs": [{"name": n, "unit": SIGNAL_UNITS[n]} for n in c.inputs],
        "outputs": [{"name": n, "unit": SIGNAL_UNITS[n]} for n in ("T_B", "T_W")],
        "gains": {"K_B": {"value": g.K_B, "unit": "N*m/rad"}, "D_B": {"value": g.D_B, "unit": "N*m*s"},
                  "K_W": {"value": w.K_W, "unit": "N*m/rad"}, "D_W": {"value": w.D_W, "unit": "s"}},
        "law": "T_B = K_B (theta - theta_c) - D_B F_B(z) rate;  T_W = K_W F_W(z) (theta + eps) - K_W D_W omega_w",
        "sections": _sections_dict(c),
        "paths": paths,
        "continuous": _ss(c.continuous()),
        "discrete": _ss(c.state_space()),
        "test_vector": {"input": _matrix(u), "output": _matrix(run_sections(c, u))},
    }


def to_json(document: dict) -> str:
    return json.dumps(document, indent=2, allow_nan=False) + "\n"


def _mat_safe(obj):
    if obj is None:
        return np.zeros((0, 0))
    if isinstance(obj, dict):
        return {k: _mat_safe(v) for k, v in obj.items()}
    if isinstance(obj, list):
        if obj and all(isinstance(v, dict) for v in obj):
            return np.array([_mat_safe(v) for v in obj], dtype=object)
        if obj and all(isinstance(v, str) for v in obj):
            return np.array(obj, dtype=object)
        try:
            return np.asarray(obj, float)
        except (TypeError, ValueError):
            return np.array([_mat_safe(v) for v in obj], dtype=object)
    return obj


def write_mat(path, document: dict, *, model=None, sampled_plant=None) -> None:
    """Write ``document`` (and the plant) to a MATLAB ``.mat`` file (:func:`scipy.io.savemat`): one struct
    per top-level key; ``plant`` (continuous) and ``sampled_plant`` when given."""
    import scipy.io

    content = {k.replace(" ", "_"): _mat_safe(v) for k, v in document.items()}
    if model is not None:
        content["plant"] = _mat_safe(_ss(model.linearize()))
    if sampled_plant is not None:
        content["sampled_plant"] = _mat_safe(_ss(sampled_plant))
    scipy.io.savemat(str(path), content, long_field_names=True, do_compression=False, oned_as="column")


def _c_array(values) -> str:
    return ", ".join(f"{float(v):.17g}" for v in np.ravel(values))


def c_header(document: dict, *, name: str = "rb_controller") -> str:
    """The C header (C99) of an export ``document``: coefficients, ``NAME_state``, ``NAME_reset``,
    ``NAME_step`` and, under ``#ifdef RB_CONTROLLER_TEST_VECTOR``, the test vector."""
    up = name.upper()
    sections = document["sections"]
    g = document["gains"]
    ins = [s["name"] for s in document["inputs"]]
    lines = [
        f"/* {name}.h -- generated by reactionboom {document['provenance']['version']}; do not edit.",
        f" * Sampled controller: T = {document['sample_period_s']!r} s ({document['sample_rate_hz']:.6g} Hz), "
        f"method {document['method']}"
        + (f", pre-warped at {document['prewarp_hz']:.6g} Hz" if document["prewarp_hz"] else "") + ".",
        f" * Inputs (in[0..4]): {', '.join(f'{s} ({SIGNAL_UNITS[s]})' for s in ins)}.",
        " * Outputs (out[0..1]): T_B (N*m), T_W (N*m).",
        " * Law: T_B = K_B (theta - theta_c) - D_B F_B(rate);  T_W = K_W F_W(theta + eps) - K_W D_W omega_w,",
        " * F_B, F_W second-order sections in direct-form II transposed:",
        " *   y = b0 x + s1;  s1 = b1 x - a1 y + s2;  s2 = b2 x - a2 y.",
        " * Call NAME_step once per sample, after reading the sensors; apply out[] as soon as computed",
        f" * (the design was analysed with a computation delay of {document['computation_delay_samples']:g} samples).",
        " */",
        f"#ifndef {up}_H", f"#define {up}_H", "",
        f"#define {up}_SAMPLE_PERIOD {document['sample_period_s']!r}",
        f"#define {up}_N_SECTIONS {len(sections)}", "",
        f"static const double {name}_K_B = {g['K_B']['value']:.17g};  /* N*m/rad */",
        f"static const double {name}_D_B = {g['D_B']['value']:.17g};  /* N*m*s */",
        f"static const double {name}_K_W = {g['K_W']['value']:.17g};  /* N*m/rad */",
        f"static const double {name}_K_W_D_W = {g['K_W']['value'] * g['D_W']['value']:.17g};  /* N*m*s/rad */", "",
        "/* per section: b0, b1, b2, a1, a2 (a0 = 1); path 0: rate (gimbal loop), 1: angle (wheel loop) */",
    ]
    n = max(len(sections), 1)
    coeffs = [[*s["discrete"]["b"], *s["discrete"]["a"][1:]] for s in sections] or [[0.0] * 5]
    paths = [0 if s["path"] == "rate" else 1 for s in sections] or [0]
    lines.append(f"static const double {name}_sos[{n}][5] = {{")
    lines += [f"    {{{_c_array(c)}}},  /* {s['name']} */" for c, s in zip(coeffs, sections, strict=False)]
    if not sections:
        lines.append("    {0, 0, 0, 0, 0}")
    lines += ["};", f"static const int {name}_path[{n}] = {{{', '.join(map(str, paths))}}};", "",
              f"typedef struct {{ double s[{n}][2]; }} {name}_state;", "",
              f"static void {name}_reset({name}_state *st)", "{",
              f"    for (int i = 0; i < {n}; ++i) {{ st->s[i][0] = 0.0; st->s[i][1] = 0.0; }}", "}", "",
              f"static double {name}_section({name}_state *st, int i, double x)", "{",
              f"    const double *c = {name}_sos[i];",
              "    double y = c[0] * x + st->s[i][0];",
              "    st->s[i][0] = c[1] * x - c[3] * y + st->s[i][1];",
              "    st->s[i][1] = c[2] * x - c[4] * y;",
              "    return y;", "}", "",
              f"/* in: {', '.join(ins)};  out: T_B, T_W */",
              f"static void {name}_step({name}_state *st, const double in[5], double out[2])", "{",
              "    double r = in[3];",
              "    double phi = in[1] + in[2];",
              f"    for (int i = 0; i < {name.upper()}_N_SECTIONS; ++i) {{",
              f"        if ({name}_path[i] == 0) r = {name}_section(st, i, r);",
              f"        else phi = {name}_section(st, i, phi);",
              "    }",
              f"    out[0] = {name}_K_B * (in[1] - in[0]) - {name}_D_B * r;",
              f"    out[1] = {name}_K_W * phi - {name}_K_W_D_W * in[4];",
              "}", ""]
    tv = document["test_vector"]
    u, y = np.asarray(tv["input"]).T, np.asarray(tv["output"]).T
    lines += ["#ifdef RB_CONTROLLER_TEST_VECTOR",
              f"/* {len(u)} samples from rest: inputs and the outputs reactionboom.export.run_sections computed */",
              f"#define {up}_TEST_SAMPLES {len(u)}",
              f"static const double {name}_test_input[{len(u)}][5] = {{"]
    lines += [f"    {{{_c_array(row)}}}," for row in u]
    lines += ["};", f"static const double {name}_test_output[{len(u)}][2] = {{"]
    lines += [f"    {{{_c_array(row)}}}," for row in y]
    lines += ["};", "#endif", "", f"#endif /* {up}_H */", ""]
    return "\n".join(lines)
