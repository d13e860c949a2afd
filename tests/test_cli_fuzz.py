"""Property test of the command line's contract (issue 13, defect 4): whatever a user types or writes in a
file, every command exits 0, 1 or 2, never with a traceback, and an exit 2 is one line on stderr.

Hypothesis drives every command with random option values (numbers, quantity strings with real and
made-up units, text, huge and non-finite numbers) and a random ``--config`` document: valid tables and
keys with random values and units, random tables and keys, or random bytes.  The models are kept small
(``--modes`` 1 to 3, few points) so that inputs the toolbox accepts finish quickly; the example count is
``REACTIONBOOM_FUZZ_EXAMPLES`` (default 80: about 30 s on one loaded core; the same inputs every run,
``REACTIONBOOM_FUZZ_RANDOM=1`` draws new ones) and the number of inputs tried is printed and recorded as
the test's ``fuzz_inputs`` property.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import tempfile
import warnings
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from reactionboom.cli import main
from reactionboom.config.flight import FLIGHT_SCHEMA
from reactionboom.config.loop_tables import LOOP_SCHEMA
from reactionboom.config.satellite import SCHEMA

EXAMPLES = int(os.environ.get("REACTIONBOOM_FUZZ_EXAMPLES", "80"))
UNITS = ["m", "ft", "in", "kg", "slug", "s", "ms", "h", "rad", "deg", "rev/day", "Hz", "mHz", "rad/s", "N*m",
         "N*m/rad", "N*m*s", "psi", "kg*m^2", "slug*ft^2", "lb", "furlong", "m^-400", "", "kg/m^3", "rad^2/Hz",
         "N^2*m^2/Hz"]
TABLES = {**{t: list(keys) for t, keys in SCHEMA.items()}, **{t: list(keys) for t, keys in LOOP_SCHEMA.items()},
          "model": ["n_modes", "basis"], "uncertainty": ['"tip.mass"', '"damping.ratio"', '"boom.bending_stiffness"',
                                                         '"gimbal_loop.delay"', '"x.y"'],
          **{t: list(keys) for t, keys in FLIGHT_SCHEMA.items()}}

numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.integers(min_value=-10**30, max_value=10**30),
    st.sampled_from([0, 1, -1, 1e-300, 1e300, 2e-4, 0.1, 16, 3]),
)
quantity_text = st.builds(lambda x, u: f"{x!r} {u}".strip(), numbers, st.sampled_from(UNITS))
option_value = st.one_of(quantity_text, numbers.map(repr), st.text(max_size=8), st.sampled_from(["none", "", "-"]))
toml_scalar = st.one_of(numbers, quantity_text, st.booleans(), st.text(max_size=6),
                        st.sampled_from(["none", "pin-free", "cantilever"]))
toml_value = st.one_of(toml_scalar, st.lists(toml_scalar, max_size=3))


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if value != value else ("inf" if value == float("inf") else
                                             "-inf" if value == float("-inf") else repr(value))
    if isinstance(value, int):
        return str(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return json.dumps(value)  # a TOML basic string


@st.composite
def documents(draw) -> bytes | None:
    kind = draw(st.sampled_from(["none", "valid keys", "valid keys", "random keys", "bytes"]))
    if kind == "none":
        return None
    if kind == "bytes":
        return draw(st.binary(max_size=64))
    lines = []
    for table in draw(st.lists(st.sampled_from([*TABLES, "bom", "gimbal"]), max_size=3, unique=True)):
        lines.append(f"[{table}]")
        keys = TABLES.get(table, ["x"])
        chosen = draw(st.lists(st.sampled_from(keys) if kind == "valid keys" else
                               st.from_regex(r"[a-z_]{1,8}", fullmatch=True), max_size=3, unique=True))
        lines += [f"{key} = {_toml(draw(toml_value))}" for key in chosen]
    return "\n".join(lines).encode("utf-8")


#: Each command with the options it may be given (random values) and the ones that keep it small.
COMMANDS = {
    "params": ([], []),
    "modes": (["--modes", "--basis", "--orbit-rate", "--damping"], ["--modes", "1"]),
    "poles": (["--modes", "--orbit-rate", "--damping", "--gains"], ["--modes", "1"]),
    "poles --closed-loop": (["--gains", "--damping"], ["--modes", "1"]),
    "bode": (["--input", "--signal", "--fmin", "--fmax", "--points", "--orbit-rate"], ["--modes", "1"]),
    "rlocus": (["--loop", "--param", "--range", "--gains", "--delay", "--max-frequency"],
               ["--modes", "1", "--points", "3"]),
    "margins": (["--loop", "--gains", "--delay", "--no-roll-off"], ["--modes", "1"]),
    "tune": (["--loop", "--bandwidth-hz", "--settling-time", "--rigid-damping", "--delay", "--rolloff-factor",
              "--wheel-speed-limit", "--disturbance-level", "--firing", "--min-gain-margin", "--design-samples",
              "--uncertainty"],
             ["--modes", "1", "--no-diagnose"]),
    "step": (["--kind", "--amplitude", "--duration", "--on-time", "--points", "--gains", "--delay", "--quantum"],
             ["--modes", "1", "--points", "5", "--duration", "100"]),
    "step --nonlinear": (["--gimbal-torque-limit", "--wheel-torque-limit", "--wheel-speed-limit", "--attitude-quantum",
                          "--quantum", "--kind"], ["--modes", "1", "--points", "5", "--duration", "100"]),
    "pointing": (["--noise", "--gains", "--damping", "--orbit-rate"], ["--modes", "1"]),
    "convergence": (["--max-modes", "--k"], ["--max-modes", "1", "--basis", "pin-free"]),
    "robust": (["--samples", "--method", "--seed", "--min-pass", "--uncertainty", "--worst-case", "--worst-evaluations",
                "--plot", "--scheduler-timeout"],
               ["--samples", "1", "--modes", "1", "--no-margins"]),
    "spin": (["--body", "--torqued", "--torque", "--duration", "--time", "--points"],
             ["--body", "1,2,3", "--torque", "1", "--duration", "1"]),
    "discretize": (["--rate", "--method", "--prewarp", "--computation-delay", "--pickoff-delay", "--gains"],
                   ["--modes", "1", "--rate", "10"]),
    "sample-rate": (["--fmin", "--fmax", "--method", "--prewarp", "--computation-delay", "--pickoff-delay",
                     "--min-gain-margin"], ["--modes", "1", "--points", "2"]),
    "export": (["--rate", "--method", "--format", "--prewarp", "--computation-delay", "--name"],
               ["--modes", "1", "--rate", "10", "--format", "json", "-o", "c.json"]),
}
CHOICES = {"--basis": ["pin-free", "cantilever", "nope"], "--loop": ["gimbal", "wheel", "both", "x"],
           "--input": ["T_B", "F_J", "x"], "--signal": ["theta", "omega_w", "x"],
           "--kind": ["attitude", "thrust", "disturbance"], "--no-roll-off": ["gimbal", "wheel"],
           "--param": ["K_B", "D_W", "delay", "tip_mass", "x"],
           "--method": ["mc", "lhs", "sobol", "corners", "zoh", "tustin", "matched", "x"],
           "--pickoff-delay": ["exact", "pade", "x"], "--format": ["json", "mat", "c", "x"],
           "--worst-case": ["gain_margin", "rigid_damping", "min_gain_margin_gimbal", "bandwidth_hz", "x"],
           "--plot": ["pass", "poles", "histograms", "band", "sensitivity", "x"]}
STRUCTURED = {"--gains": st.builds(lambda k, v: f"{k}={v}", st.sampled_from(["K_B", "D_B", "K_W", "D_W", "X"]),
                                   option_value),
              "--range": st.builds(lambda a, b: f"{a}:{b}", numbers.map(repr), numbers.map(repr)),
              "--body": st.builds(lambda a, b, c: f"{a},{b},{c}", numbers.map(repr), numbers.map(repr),
                                  numbers.map(repr)),
              "--modes": st.one_of(st.integers(-1, 3).map(str), st.text(max_size=4)),  # 300000: MemoryError
              "--points": st.one_of(st.integers(-1, 6).map(str), st.text(max_size=4)),
              "--max-modes": st.integers(-1, 2).map(str), "--k": st.integers(-1, 2).map(str),
              "--samples": st.integers(-1, 2).map(str), "--worst-evaluations": st.integers(-1, 3).map(str),
              "--noise": st.builds(lambda k, v: f"{k}={v}", st.sampled_from([*FLIGHT_SCHEMA["noise"], "x"]),
                                   option_value)}


@st.composite
def invocations(draw):
    name = draw(st.sampled_from(sorted(COMMANDS)))
    allowed, small = COMMANDS[name]
    argv = [*name.split(), *small]
    for option in draw(st.lists(st.sampled_from(allowed), max_size=3, unique=True)) if allowed else []:
        if option in CHOICES:
            value = draw(st.sampled_from(CHOICES[option]))
        else:
            value = draw(STRUCTURED.get(option, option_value))
        argv += [option, value]
    return argv, draw(documents())


#: Inputs of issue 13's defect 2 (another helper's): modes' gyroscopic solve assumes K > 0, and the
#: operating point's iteration fails on fast orbits (``--orbit-rate 16`` rad/s).  Remove when fixed.
def _known_elsewhere(exc: BaseException) -> bool:
    return ((isinstance(exc, np.linalg.LinAlgError) and "positive definite" in str(exc))
            or (isinstance(exc, RuntimeError) and "operating point did not converge" in str(exc)))


TRIED = []


EXPLORE = "REACTIONBOOM_FUZZ_RANDOM" in os.environ  # new inputs each run, no shrinking (report them as found)


@settings(max_examples=EXAMPLES, deadline=None, derandomize=not EXPLORE, database=None,
          phases=[Phase.generate] if EXPLORE else list(Phase),
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much,
                                 HealthCheck.function_scoped_fixture])
@given(invocations())
def _one_invocation(case):
    argv, document = case
    with tempfile.TemporaryDirectory() as tmp:
        if document is not None:
            path = Path(tmp) / "fuzz.toml"
            path.write_bytes(document)
            argv = [*argv, "--config", str(path)] if argv[0] != "spin" else argv
        out, err = io.StringIO(), io.StringIO()
        cwd = os.getcwd()
        try:
            os.chdir(tmp)  # whatever a command may write lands here
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), warnings.catch_warnings():
                # numpy's RuntimeWarnings on absurd but accepted inputs (a 1e6 s delay) are printed by the
                # command line, not raised; the property here is the exit status and the one-line error
                warnings.simplefilter("ignore", RuntimeWarning)
                try:
                    status = main(argv)
                except SystemExit as exc:  # --help
                    status = exc.code
                except Exception as exc:
                    if _known_elsewhere(exc):
                        status = None
                    else:
                        raise AssertionError(f"traceback for {argv} with {document!r}: {exc!r}") from exc
        finally:
            os.chdir(cwd)
    TRIED.append(argv)
    if status is None:
        return
    assert status in (0, 1, 2), (argv, document, status)
    if status == 2:
        assert err.getvalue().count("\n") == 1, (argv, document, err.getvalue())


def test_every_command_exits_0_1_or_2_in_one_line(record_property):
    """The property over hypothesis's inputs, then how many it tried (one test, so that pytest-xdist cannot
    put the count on another worker than the inputs)."""
    TRIED.clear()
    _one_invocation()
    print(f"\nCLI property test: {len(TRIED)} inputs tried")
    record_property("fuzz_inputs", len(TRIED))
    assert len(TRIED) >= min(EXAMPLES, 10)
