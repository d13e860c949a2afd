"""Every CLI command's ``--json`` output on the README's examples and on ``examples/design.toml`` is the
same as when it was captured (``tests/golden/*.json``, written by the code before the package was
restructured by concept).  This pins behaviour across refactoring.

Comparison rule (a bound, not an observation): strings, booleans, integers, ``null`` and the shape of
every object compare exactly; a float compares to ``|a - b| <= RTOL * max(|a|, |b|) + ATOL``.

* ``RTOL = 1e-4``: ten times the loosest tolerance of the iterative searches behind these outputs (the
  tuner's Brent root-finds stop at ``xtol = 1e-5`` of the bracket, its gain-margin crossings are
  bisected to 1e-5 relative).  Another CPU's BLAS rounds differently, which may send such a search
  down another path to a different point inside its tolerance; everything downstream of a tuned gain
  is a smooth function of it.  Untuned outputs are far more accurate than this.
* A complex number given as ``real`` and ``imag`` (a pole; the loci of a root locus) compares as one:
  ``|a - b| <= RTOL * max(|a|, |b|) + ATOL``.  A pole's error is bounded relative to its size, not its
  parts': next to a break point the imaginary part of a pair is 3e-3 of its size and sqrt-sensitive
  (a 2-eps change of the matrix moved one by 2.3e-4 of itself, 8e-7 of the pole).
* ``ATOL = 1e-10`` (SI units): values that are exactly zero in exact arithmetic (the rigid-body and
  wheel-angle poles, the final value of a signal with no steady state) come out of LAPACK at about
  ``eps * ||A|| <= 2.2e-16 * 1e4``; 1e-10 is fifty times that.

On this machine, before and after a pure restructuring, the outputs were byte-identical; this test is the
portable form of that check.

Regenerate (only when a change of behaviour is intended, and say so in the commit):
``REACTIONBOOM_WRITE_GOLDEN=1 python -m pytest tests/test_cli_golden.py``.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
from pathlib import Path

import pytest

from reactionboom.cli import main

ROOT = Path(__file__).resolve().parent.parent
GOLDEN = Path(__file__).resolve().parent / "golden"
DESIGN = str(ROOT / "examples" / "design.toml")
SPEC = str(ROOT / "examples" / "poles_spec.toml")
UNCERTAINTY = str(ROOT / "examples" / "uncertainty.toml")
RTOL = 1e-4
ATOL = 1e-10
#: Keys that measure the computer, not the design (compared for presence only).
WALL_CLOCK = {"elapsed_s"}

#: name -> argv (each with --json).  The README's examples, and each command on the example design.
COMMANDS = {
    "params": ["params", "--json"],
    "params_design": ["params", "--config", DESIGN, "--json"],
    "modes": ["modes", "--json"],
    "modes_8": ["modes", "--modes", "8", "--json"],
    "modes_pin_free_4": ["modes", "--modes", "4", "--basis", "pin-free", "--json"],
    "poles": ["poles", "--json"],
    "poles_orbit_off": ["poles", "--orbit-rate", "0", "--json"],
    "poles_closed": ["poles", "--closed-loop", "--json"],
    "poles_closed_design": ["poles", "--closed-loop", "--config", DESIGN, "--json"],
    "poles_check_design": ["poles", "--closed-loop", "--config", DESIGN, "--check", SPEC, "--json"],
    "margins_gimbal": ["margins", "--loop", "gimbal", "--json"],
    "margins_wheel": ["margins", "--loop", "wheel", "--json"],
    "margins_gimbal_design": ["margins", "--loop", "gimbal", "--config", DESIGN, "--json"],
    "margins_wheel_design": ["margins", "--loop", "wheel", "--config", DESIGN, "--json"],
    "rlocus_gimbal": ["rlocus", "--loop", "gimbal", "--modes", "4", "--json"],
    "rlocus_wheel_design": ["rlocus", "--loop", "wheel", "--modes", "4", "--config", DESIGN, "--json"],
    "rlocus_tip_mass": ["rlocus", "--loop", "gimbal", "--modes", "4", "--param", "tip_mass", "--json"],
    "tune_both": ["tune", "--loop", "both", "--json"],
    "tune_gimbal_4": ["tune", "--loop", "gimbal", "--modes", "4", "--json"],
    "tune_wheel_design": ["tune", "--loop", "wheel", "--config", DESIGN, "--json"],
    "step_attitude_design": ["step", "--kind", "attitude", "--config", DESIGN, "--json"],
    "step_thrust_design": ["step", "--kind", "thrust", "--config", DESIGN, "--json"],
    "step_disturbance": ["step", "--kind", "disturbance", "--json"],
    "step_nonlinear_limits": ["step", "--nonlinear", "--modes", "2", "--basis", "pin-free-tip", "--amplitude", "30 deg",
                              "--duration", "600", "--points", "61", "--gimbal-torque-limit", "1e-3",
                              "--wheel-speed-limit", "0.1", "--json"],
    "pointing_design": ["pointing", "--config", DESIGN, "--modes", "4", "--noise", "attitude_rms=0.01 deg",
                        "--noise", "attitude_bandwidth=1 Hz", "--noise", "rate_psd=1e-14 rad^2/s^2/Hz",
                        "--noise", "torque_psd=1e-12 N^2*m^2/Hz", "--noise", "solar_torque=1e-5 N*m",
                        "--noise", "solar_torque_orbital=5e-6 N*m", "--json"],
    "convergence": ["convergence", "--max-modes", "4", "--json"],
    "robust_design": ["robust", "--config", DESIGN, "--uncertainty", UNCERTAINTY, "--samples", "3", "--modes", "4",
                      "--seed", "1", "--json"],
    "robust_worst_case": ["robust", "--config", DESIGN, "--uncertainty", UNCERTAINTY, "--samples", "3", "--modes",
                          "4", "--seed", "1", "--no-margins", "--worst-case", "--worst-evaluations", "4", "--json"],
    "spin": ["spin", "--body", "2,1.5,10", "--body", "1,2,-5", "--torque", "0.5", "--duration", "3", "--json"],
    "discretize_design": ["discretize", "--config", DESIGN, "--modes", "4", "--rate", "10Hz", "--check", SPEC,
                          "--json"],
    "discretize_zoh_delay": ["discretize", "--config", DESIGN, "--modes", "4", "--rate", "2Hz", "--method", "zoh",
                             "--computation-delay", "0.5", "--json"],
    "sample_rate_design": ["sample-rate", "--config", DESIGN, "--modes", "2", "--points", "5", "--json"],
}


def run(argv) -> tuple[int, object]:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = main(list(argv))
    # file names are printed as given; the repository may be cloned anywhere
    return status, json.loads(out.getvalue().replace(json.dumps(str(ROOT))[1:-1], "<repo>"))


def _complex_arrays(x) -> bool:
    """Whether ``x`` gives complex numbers as ``real`` and ``imag`` (two numbers, or two lists of them)."""
    r, i = x.get("real"), x.get("imag")
    if isinstance(r, list) and isinstance(i, list):
        return len(r) == len(i) and all(isinstance(v, int | float) and not isinstance(v, bool) for v in r + i)
    return all(isinstance(v, int | float) and not isinstance(v, bool) for v in (r, i))


def _complex(x) -> list[complex]:
    r, i = x["real"], x["imag"]
    return [complex(a, b) for a, b in zip(r, i, strict=True)] if isinstance(r, list) else [complex(r, i)]


def compare(a, b, path="$"):
    """Raise AssertionError naming the first place where ``a`` and ``b`` differ beyond the rule above."""
    if isinstance(a, bool) or isinstance(b, bool) or a is None or b is None or isinstance(a, str):
        assert a == b, f"{path}: {a!r} != {b!r}"
    elif isinstance(a, int | float) and isinstance(b, int | float):
        if isinstance(a, int) and isinstance(b, int):
            assert a == b, f"{path}: {a} != {b}"
        else:
            assert math.isclose(a, b, rel_tol=RTOL, abs_tol=ATOL), f"{path}: {a!r} != {b!r}"
    elif isinstance(a, dict) and _complex_arrays(a) and _complex_arrays(b):
        assert list(a) == list(b), f"{path}: keys {list(a)} != {list(b)}"
        assert len(_complex(a)) == len(_complex(b)), f"{path}: lengths differ"
        for i, (x, y) in enumerate(zip(_complex(a), _complex(b), strict=True)):
            assert abs(x - y) <= RTOL * max(abs(x), abs(y)) + ATOL, f"{path}[{i}]: {x!r} != {y!r}"
        for k in a:
            if k not in ("real", "imag"):
                compare(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, dict):
        assert isinstance(b, dict), f"{path}: {b!r} is not an object"
        assert list(a) == list(b), f"{path}: keys {list(a)} != {list(b)}"
        for k in a:
            if k in WALL_CLOCK:
                continue
            compare(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), f"{path}: lengths differ"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            compare(x, y, f"{path}[{i}]")
    else:
        raise AssertionError(f"{path}: unexpected {type(a).__name__}")


@pytest.mark.parametrize("name", list(COMMANDS))
def test_json_output_is_unchanged(name):
    status, got = run(COMMANDS[name])
    record = {"status": status, "output": got}
    path = GOLDEN / f"{name}.json"
    if os.environ.get("REACTIONBOOM_WRITE_GOLDEN"):
        path.write_text(json.dumps(record, indent=1, sort_keys=False) + "\n")
    expected = json.loads(path.read_text())
    compare(record, expected)


def test_compare_detects_a_change():
    compare({"a": [1.0, "x"]}, {"a": [1.0 + 1e-6, "x"]})
    with pytest.raises(AssertionError):
        compare({"a": [1.0, "x"]}, {"a": [1.0 + 1e-3, "x"]})
    with pytest.raises(AssertionError):
        compare({"a": 1.0}, {"b": 1.0})
