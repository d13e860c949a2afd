"""Export of the sampled controllers (reactionboom.export, ``reactionboom export``).

Bounds:

* The second-order sections run in Python (:func:`run_sections`, direct-form II transposed) against
  python-control's simulation of the discrete state space (:meth:`DiscreteController.simulate`): two
  realisations of one transfer function, each rounding a few eps per operation per sample; over N samples
  of filters whose time constants (1e3 s and more) far exceed the N T = 25.6 s run, the errors add at
  most linearly: ``|dy| <= 16 N eps max|y|`` per output (16 operations per sample and channel),
  ``16 * 256 * 2.2e-16 = 9.1e-13`` (measured 1e-16 to 5e-14).
* The compiled C header against :func:`run_sections`: the same operations in the same order on IEEE
  doubles (compiled with ``-ffp-contract=off``: no fused multiply-adds), so equal; the test asks 1e-12
  relative (measured: bit-identical).
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from reactionboom import __version__
from reactionboom.cli import main
from reactionboom.config import load_design
from reactionboom.export import (
    TEST_SAMPLES,
    c_header,
    controller_document,
    excitation,
    run_sections,
    to_json,
    write_mat,
)
from reactionboom.loops import Notch, RollOff
from reactionboom.sampled import METHODS, discretize, sampled_plant

ROOT = Path(__file__).resolve().parent.parent
DESIGN = str(ROOT / "examples" / "design.toml")
EPS = np.finfo(float).eps


@pytest.fixture(scope="module")
def design():
    d = load_design(DESIGN)
    return d.boom_model(n_modes=2), d.gimbal, d.wheel


def _controllers(design):
    model, gimbal, wheel = design
    notched = gimbal.__class__(K_B=gimbal.K_B, D_B=gimbal.D_B, delay=gimbal.delay, pade_order=gimbal.pade_order,
                               roll_off=RollOff(lowpass_frequency=2e-3, lowpass_order=1, notches=(Notch(0.3),)))
    for method in METHODS:
        for g in (gimbal, notched):
            yield method, discretize(g, wheel, 0.1, method=method, model=model)


def test_sections_reproduce_python_control_to_round_off(design):
    bound = 16 * TEST_SAMPLES * EPS
    for method, c in _controllers(design):
        u = excitation(c)
        mine, ref = run_sections(c, u), c.simulate(u)
        err = np.max(np.abs(mine - ref), axis=1) / np.max(np.abs(ref), axis=1)
        assert np.all(err <= bound), (method, err)


def test_json_document(design):
    model, _, _ = design
    _, c = next(_controllers(design))
    doc = json.loads(to_json(controller_document(c, model=model, source=DESIGN, requirements=["OK  x"])))
    assert doc["provenance"]["version"] == __version__ and doc["provenance"]["n_modes"] == 2
    assert doc["provenance"]["requirements"] == ["OK  x"]
    assert doc["sample_period_s"] == 0.1 and doc["method"] == c.method
    assert [s["name"] for s in doc["inputs"]] == list(c.inputs)
    assert {s["name"]: s["unit"] for s in doc["outputs"]} == {"T_B": "N*m", "T_W": "N*m"}
    assert np.array_equal(np.array(doc["discrete"]["A"]), np.asarray(c.state_space().A))
    assert doc["discrete"]["dt"] == 0.1 and doc["continuous"]["dt"] == 0.0
    u = np.array(doc["test_vector"]["input"])
    assert u.shape == (5, TEST_SAMPLES)
    assert np.array_equal(np.array(doc["test_vector"]["output"]), run_sections(c, u))
    b, a = np.array(doc["paths"]["rate"]["b"]), np.array(doc["paths"]["rate"]["a"])
    assert a[0] == 1.0 and len(b) == len(a)


def test_mat_file_has_the_document_and_the_plant(design, tmp_path):
    import scipy.io

    model, gimbal, _ = design
    _, c = next(_controllers(design))
    path = tmp_path / "c.mat"
    write_mat(path, controller_document(c, model=model), model=model, sampled_plant=sampled_plant(model, gimbal, 0.1))
    m = scipy.io.loadmat(path, simplify_cells=True)
    assert m["sample_period_s"] == 0.1 and m["method"] == c.method
    assert np.allclose(m["plant"]["A"], model.linearize().A, rtol=0, atol=0)
    assert m["sampled_plant"]["dt"] == 0.1
    assert np.array_equal(np.atleast_2d(m["discrete"]["A"]), np.asarray(c.state_space().A))


def _compiler():
    return shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")


MAIN = """#define RB_CONTROLLER_TEST_VECTOR
#include <stdio.h>
#include "rb_controller.h"
int main(void)
{
    rb_controller_state st;
    double out[2];
    rb_controller_reset(&st);
    for (int k = 0; k < RB_CONTROLLER_TEST_SAMPLES; ++k) {
        rb_controller_step(&st, rb_controller_test_input[k], out);
        printf("%.17g %.17g\\n", out[0], out[1]);
    }
    return 0;
}
"""


@pytest.mark.skipif(_compiler() is None, reason="no C compiler (cc, gcc or clang) on PATH: the header is not compiled")
def test_c_header_compiles_and_reproduces_the_test_vector(design, tmp_path):
    for method, c in _controllers(design):
        doc = controller_document(c)
        (tmp_path / "rb_controller.h").write_text(c_header(doc), encoding="utf-8")
        (tmp_path / "main.c").write_text(MAIN, encoding="utf-8")
        exe = tmp_path / "check"
        subprocess.run([_compiler(), "-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Wextra", "-Werror",
                        "-o", str(exe), str(tmp_path / "main.c")], check=True, capture_output=True)
        out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
        y_c = np.loadtxt(out.splitlines()).T
        y_py = np.array(doc["test_vector"]["output"])
        err = np.max(np.abs(y_c - y_py), axis=1) / np.max(np.abs(y_py), axis=1)
        assert np.all(err <= 1e-12), (method, err)


def test_export_command_writes_each_format_and_refuses_to_overwrite(tmp_path, capsys):
    base = ["export", "--config", DESIGN, "--modes", "2", "--rate", "10Hz"]
    for fmt, name in (("json", "c.json"), ("mat", "c.mat"), ("c", "c.h")):
        path = tmp_path / name
        assert main([*base, "--format", fmt, "-o", str(path)]) == 0
        assert path.exists()
    doc = json.loads((tmp_path / "c.json").read_text())
    assert doc["provenance"]["requirements"] and doc["provenance"]["requirements"][0].startswith("OK")
    before = (tmp_path / "c.json").read_bytes()
    assert main([*base, "--method", "zoh", "--format", "json", "-o", str(tmp_path / "c.json")]) == 2
    assert (tmp_path / "c.json").read_bytes() == before
    assert main([*base, "--method", "zoh", "--format", "json", "-o", str(tmp_path / "c.json"), "--force"]) == 0
    assert json.loads((tmp_path / "c.json").read_text())["method"] == "zoh"
    capsys.readouterr()


@pytest.mark.parametrize("argv", [
    ["--rate", "10", "--format", "c", "-o", "x.json"], ["--rate", "0", "--format", "json", "-o", "x.json"],
    ["--rate", "1e-5", "--format", "json", "-o", "x.json"], ["--rate", "10", "--format", "pdf", "-o", "x.pdf"],
    ["--rate", "10", "--format", "json", "-o", "nodir/x.json"], ["--rate", "10", "--format", "c", "-o", "x.h",
                                                                 "--name", "1bad"],
    ["--rate", "10", "--format", "json", "-o", "x.json", "--computation-delay", "nan"],
])
def test_export_bad_input_exits_2_in_one_line(argv, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["export", "--config", DESIGN, "--modes", "2", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("reactionboom: error:")
    assert not list(tmp_path.iterdir())
