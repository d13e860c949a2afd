"""Issue 13: commands whose work is numpy-only (``modes``, ``params``) do not import python-control."""

import json
import subprocess
import sys

import pytest


@pytest.mark.parametrize("argv", [["modes", "--json"], ["modes"], ["params", "--json"]])
def test_numpy_only_commands_do_not_import_control(argv):
    code = ("import contextlib, io, json, sys\nfrom reactionboom.cli import main\n"
            f"with contextlib.redirect_stdout(io.StringIO()) as out:\n    status = main({argv!r})\n"
            "print(json.dumps([status, len(out.getvalue()),"
            " sorted({m.split('.')[0] for m in sys.modules} & {'control', 'matplotlib'})]))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    status, n_chars, heavy = json.loads(result.stdout.strip().splitlines()[-1])
    assert status == 0 and n_chars > 100, result.stderr  # the command did its work
    assert heavy == []


def test_statespace_still_builds_control_systems():
    import control

    import reactionboom as rb
    from reactionboom.statespace import BoomModel

    model = BoomModel(rb.nominal(), n_modes=2)
    assert isinstance(model.linearize(), control.StateSpace)
    assert isinstance(model.nonlinear(), control.NonlinearIOSystem)


#: Bad input a command refuses before importing python-control or scipy.optimize (the model options at the
#: bottom layer, cli/_design.check_model_args; each command's own option checks first).
BAD_INPUT = [
    ["modes", "--modes", "0"], ["modes", "--basis", "nope"], ["modes", "--orbit-rate", "x"],
    ["modes", "--damping", "-1"], ["poles", "--modes", "0"], ["poles", "--closed-loop", "--modes", "0"],
    ["bode", "--modes", "0"], ["bode", "--fmin", "2", "--fmax", "1"], ["rlocus", "--modes", "0"],
    ["rlocus", "--range", "2:1"], ["rlocus", "--param", "nope"],
    ["rlocus", "--loop", "wheel", "--param", "K_B"], ["margins", "--modes", "0"], ["margins", "--fmin", "1"],
    ["nyquist", "--modes", "0"],
    ["tune", "--modes", "0"], ["tune", "--write-config", "x.txt"], ["step", "--modes", "0"], ["step", "--points", "1"],
    ["robust", "--samples", "0"], ["robust", "--samples", "1", "--basis", "x"], ["convergence", "--max-modes", "0"],
    ["convergence", "--basis", "nope"], ["sample-rate", "--modes", "0"], ["sample-rate", "--points", "1"],
    ["pointing", "--modes", "0"], ["discretize", "--rate", "1", "--modes", "0"], ["discretize", "--rate", "x"],
    ["export", "--rate", "1", "--format", "json", "-o", "x.txt"],
    ["export", "--rate", "1", "--format", "json", "-o", "x.json", "--modes", "0"],
    ["spin", "--body", "1,2,3", "--torque", "1", "--duration", "1", "--points", "1"],
]
HEAVY = ("control", "scipy.optimize")


def test_the_command_lines_parameter_names_are_the_root_locus_own():
    # cli/_loops names them so that a wrong --param is refused before the imports; they must not drift
    from reactionboom.cli._loops import LOOP_PARAMETERS, PARAMETERS, PLANT_PARAMETERS
    from reactionboom.law import LOOP_GAINS
    from reactionboom.locus import PARAMETERS as LOCUS_PARAMETERS
    from reactionboom.locus import PLANT_PARAMETERS as LOCUS_PLANT

    assert PARAMETERS == tuple(LOCUS_PARAMETERS) and PLANT_PARAMETERS == tuple(LOCUS_PLANT)
    loop_of = {name: loop for loop, names in LOOP_PARAMETERS.items() for name in names}
    assert loop_of == {**LOOP_GAINS, "delay": "gimbal"}


def _run_in_fresh_interpreter(argv, tmp_path):
    code = ("import contextlib, io, json, sys\nfrom reactionboom.cli import main\n"
            f"with contextlib.redirect_stderr(io.StringIO()) as err:\n    status = main({argv!r})\n"
            f"print(json.dumps([status, err.getvalue(), sorted(m for m in {HEAVY!r} if m in sys.modules)]))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("argv", BAD_INPUT, ids=" ".join)
def test_bad_input_is_refused_before_the_heavy_imports(argv, tmp_path):
    status, err, heavy = _run_in_fresh_interpreter(argv, tmp_path)
    assert status == 2 and err.count("\n") == 1 and err.startswith("reactionboom: error:"), err
    assert heavy == []


def test_the_probe_sees_the_heavy_imports(tmp_path):
    # not vacuous: a command that works (the closed-loop poles) imports both
    status, _, heavy = _run_in_fresh_interpreter(["poles", "--closed-loop", "--modes", "1", "--json"], tmp_path)
    assert status == 0 and heavy == sorted(HEAVY)
