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
