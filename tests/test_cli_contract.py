"""The user's contract of the command line (issue 13): nothing a user wrote is lost, every bad input is
one line with exit status 2 and is refused before any computation, options mean one thing everywhere.

Each test below failed before the change it pins (the defect number of issue 13 is in its name).
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import pytest

import reactionboom as rb
from reactionboom.cli import main
from reactionboom.cli._common import output_file
from reactionboom.config import design_toml, load_design
from reactionboom.loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP


def run(capsys, *argv):
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


def assert_one_line_error(err: str) -> None:
    assert err.count("\n") == 1 and err.startswith("reactionboom: error:"), err


@pytest.fixture
def no_computation(monkeypatch):
    """Fail the test if a command assembles a model or runs the convergence study."""
    import reactionboom.convergence
    import reactionboom.statespace

    def refuse(*args, **kwargs):
        raise AssertionError("the command computed before checking its inputs")

    monkeypatch.setattr(reactionboom.statespace.BoomModel, "__init__", refuse)
    monkeypatch.setattr(reactionboom.convergence, "convergence_table", refuse)


# --- defect 1: nothing a user made is lost -------------------------------------------------------------
def test_defect1_a_different_file_is_not_overwritten_without_force(tmp_path, capsys):
    table = tmp_path / "bode.csv"
    table.write_text("my notes\n")
    argv = ["bode", "--modes", "1", "--points", "20", "--csv", table]
    status, out, err = run(capsys, *argv)
    assert status == 2 and out == "" and "--force" in err
    assert_one_line_error(err)
    assert table.read_text() == "my notes\n"  # kept
    status, out, _ = run(capsys, *argv, "--force")
    assert status == 0 and table.read_text().startswith("frequency_hz,") and f"wrote table {table}" in out
    status, out, _ = run(capsys, *argv)  # the same content again: nothing differs, nothing refused
    assert status == 0 and f"wrote table {table}" in out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bode.csv"]  # no temporary file left


def test_defect1_an_interrupted_write_leaves_the_old_file(tmp_path):
    target = tmp_path / "design.toml"
    target.write_text("old\n")
    with pytest.raises(KeyboardInterrupt), output_file(target, option="--write-config", force=True) as tmp:
        tmp.write_text("half a fi")
        raise KeyboardInterrupt
    assert target.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["design.toml"]


@pytest.mark.parametrize("argv", [
    ["step", "-o", "{d}/same.png", "--csv", "{d}/same.png"],
    ["bode", "-o", "{d}/same.png", "--csv", "{d}/./same.png"],
    ["spin", "--body", "1,2,3", "--torque", "1", "--duration", "1", "-o", "{d}/x.svg", "--csv", "{d}/x.svg"],
])
def test_defect1_two_outputs_naming_one_file_are_refused(tmp_path, capsys, no_computation, argv):
    status, _, err = run(capsys, *[a.format(d=tmp_path) for a in argv])
    assert status == 2 and "name the same file" in err
    assert_one_line_error(err)
    assert list(tmp_path.iterdir()) == []


@pytest.fixture(scope="module")
def wheel_result():
    """A real wheel-loop tune on a small model (the tuner is replaced by it below, to keep these fast)."""
    from reactionboom.tuning import tune_wheel_loop

    return tune_wheel_loop(rb.BoomModel(rb.nominal(), n_modes=2))


def test_defect1_an_infeasible_design_is_not_written_without_force(tmp_path, capsys, monkeypatch, wheel_result):
    import reactionboom.tuning

    failing = dataclasses.replace(
        wheel_result, requirements=tuple(dataclasses.replace(r, met=False) for r in wheel_result.requirements))
    monkeypatch.setattr(reactionboom.tuning, "tune_wheel_loop", lambda model, gimbal, **kw: failing)
    target = tmp_path / "design.toml"
    good = design_toml(rb.nominal(), DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP, n_modes=2, basis="cantilever-tip")
    target.write_text(good)
    argv = ["tune", "--loop", "wheel", "--modes", "2", "--config", target, "--write-config", target]
    status, _, err = run(capsys, *argv)
    assert status == 1 and "not written" in err and "--force" in err
    assert target.read_text() == good
    status, _, _ = run(capsys, *argv, "--force")
    assert status == 1 and "FAIL" in target.read_text()  # written on request, its report saying what fails


def test_defect1_a_single_loop_tune_keeps_the_other_loop_of_the_file(tmp_path, capsys, monkeypatch, wheel_result):
    import reactionboom.tuning

    monkeypatch.setattr(reactionboom.tuning, "tune_wheel_loop",
                        lambda model, gimbal, **kw: dataclasses.replace(wheel_result, gimbal=gimbal))
    tuned_gimbal = dataclasses.replace(DEFAULT_GIMBAL_LOOP, K_B=1.234e-3, D_B=2.5)
    target = tmp_path / "design.toml"
    original = design_toml(rb.nominal(), tuned_gimbal, DEFAULT_WHEEL_LOOP, n_modes=2, basis="cantilever-tip")
    target.write_text(original)
    # without --config the wheel would be tuned against the default gimbal loop: refused, file kept
    status, _, err = run(capsys, "tune", "--loop", "wheel", "--modes", "2", "--write-config", target)
    assert status == 2 and "[gimbal_loop] differs" in err and f"--config {target}" in err
    assert_one_line_error(err)
    assert target.read_text() == original
    # against the file's gimbal loop: written, that loop kept exactly, [model] recorded
    status, out, _ = run(capsys, "tune", "--loop", "wheel", "--config", target, "--write-config", target, "--force")
    assert status == 0 and f"wrote {target}" in out
    design = load_design(target)
    assert design.gimbal == tuned_gimbal and design.wheel == wheel_result.wheel
    assert (design.model.n_modes, design.model.basis) == (2, "cantilever-tip")


# --- defect 3: output paths are checked before computing ------------------------------------------------
COMMANDS_WITH_OUTPUTS = [
    ["bode", "-o", "{path}"],
    ["bode", "--csv", "{path}.csv"],
    ["convergence", "-o", "{path}"],
    ["rlocus", "-o", "{path}"],
    ["margins", "-o", "{path}"],
    ["step", "-o", "{path}"],
    ["step", "--csv", "{path}.csv"],
    ["tune", "--write-config", "{path}.toml"],
    ["spin", "--body", "1,2,3", "--torque", "1", "--duration", "1", "-o", "{path}"],
    ["robust", "--samples", "1", "-o", "{path}"],
    ["robust", "--samples", "1", "--csv", "{path}.csv"],
]


@pytest.mark.parametrize("argv", COMMANDS_WITH_OUTPUTS, ids=lambda a: " ".join(a[:1] + a[-2:-1]))
@pytest.mark.parametrize("where", ["missing directory", "a directory"])
def test_defect3_bad_output_paths_fail_first_in_one_line(tmp_path, capsys, no_computation, argv, where):
    if where == "a directory":
        target = str(tmp_path / "adir.png")
        for suffix in ("", ".csv", ".toml"):
            Path(target + suffix).mkdir()
    else:
        target = str(tmp_path / "nowhere" / "plot.png")
    status, out, err = run(capsys, *[a.format(path=target) for a in argv])
    assert status == 2 and out == ""
    assert_one_line_error(err)
    assert ("is a directory" in err) if where == "a directory" else ("no such directory" in err)


# --- defect 4: no traceback on strange files ---------------------------------------------------------------
@pytest.mark.parametrize("argv", [
    ["params", "--config", "{f}"],
    ["modes", "--modes", "1", "--config", "{f}"],
    ["poles", "--closed-loop", "--modes", "1", "--check", "{f}"],
])
def test_defect4_a_non_utf8_file_is_one_line(tmp_path, capsys, argv):
    f = tmp_path / "latin1.toml"
    f.write_bytes('[tip]\nmass = "1 kg" # caf\xe9\n'.encode("latin-1"))
    status, _, err = run(capsys, *[a.format(f=f) for a in argv])
    assert status == 2 and "not a UTF-8 text file" in err and str(f) in err
    assert_one_line_error(err)


@pytest.mark.parametrize("command", [["params"], ["modes", "--modes", "1"], ["poles", "--modes", "1"]])
def test_defect4_an_absurd_length_is_one_line(tmp_path, capsys, command):
    f = tmp_path / "big.toml"
    f.write_text('[boom]\nlength = "1e300 m"\n')
    status, _, err = run(capsys, *command, "--config", f)
    assert status == 2
    assert_one_line_error(err)


# --- defect 5: nothing is silently ignored ----------------------------------------------------------------
def test_defect5_firing_without_a_thrust_disturbance_is_refused(capsys, no_computation):
    status, _, err = run(capsys, "tune", "--loop", "wheel", "--firing", "100")
    assert status == 2 and "--disturbance thrust" in err
    assert_one_line_error(err)


def test_defect5_a_nonlinear_step_longer_than_the_delay_is_said(capsys):
    status, out, err = run(capsys, "step", "--nonlinear", "--step", "1000", "--modes", "1", "--duration", "2",
                           "--points", "3", "--json")
    assert status == 0 and json.loads(out)["nonlinear"] is True
    assert "--step 1000 s runs at 0.1 s" in err


@pytest.mark.parametrize("command", [["params"], ["modes", "--modes", "1"], ["poles", "--modes", "1"]])
def test_defect5_every_command_validates_the_whole_file(tmp_path, capsys, command):
    f = tmp_path / "typo.toml"
    f.write_text("[gimbal_loop]\nK_X = 1\n")
    status, _, err = run(capsys, *command, "--config", f)
    assert status == 2 and "unknown key 'K_X' in [gimbal_loop]" in err
    assert_one_line_error(err)


# --- the [model] table and precedence ------------------------------------------------------------------------
def test_options_override_the_file_which_overrides_the_defaults(tmp_path, capsys):
    f = tmp_path / "design.toml"
    f.write_text('[model]\nn_modes = 2\nbasis = "pin-free"\n')
    status, out, _ = run(capsys, "modes", "--config", f, "--json")
    assert status == 0 and (json.loads(out)["n_modes"], json.loads(out)["basis"]) == (2, "pin-free")
    status, out, _ = run(capsys, "modes", "--config", f, "--modes", "3", "--json")
    assert status == 0 and (json.loads(out)["n_modes"], json.loads(out)["basis"]) == (3, "pin-free")
    status, out, _ = run(capsys, "modes", "--modes", "1", "--json")
    assert status == 0 and json.loads(out)["basis"] == rb.DEFAULT_BASIS == "pin-free-tip-residual"  # the default


@pytest.mark.parametrize("table, message", [
    ("[model]\nn_modes = 0\n", "n_modes = 0: expected a positive integer"),
    ("[model]\nbasis = 'free'\n", "basis = 'free': expected one of"),
    ("[model]\nmodes = 4\n", "unknown key 'modes' in [model]"),
])
def test_a_bad_model_table_is_one_line(tmp_path, capsys, table, message):
    f = tmp_path / "design.toml"
    f.write_text(table)
    status, _, err = run(capsys, "params", "--config", f)
    assert status == 2 and message in err
    assert_one_line_error(err)


# --- one naming of options --------------------------------------------------------------------------------
def test_frequencies_take_quantities_and_bode_output_is_the_figure(tmp_path, capsys):
    status, out, _ = run(capsys, "bode", "--modes", "1", "--points", "20", "--fmin", "1 mHz", "--fmax", "0.5 Hz",
                         "--signal", "theta")
    assert status == 0 and "theta/T_B" in out and "0.001 to 0.5 Hz" in out
    figure = tmp_path / "b.png"
    status, out, _ = run(capsys, "bode", "--modes", "1", "--points", "20", "--output", figure)
    assert status == 0 and figure.read_bytes()[:4] == b"\x89PNG" and f"wrote plot {figure}" in out


def test_settling_time_option_names_the_estimate(capsys):
    with pytest.raises(SystemExit):
        main(["tune", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "ENVELOPE settling time ln(50)/sigma" in out and "not the simulated step" in out


# --- fast help and errors: no python-control or matplotlib ----------------------------------------------------
@pytest.mark.parametrize("argv", [["--help"], ["tune", "--bogus"], ["params"], ["bode", "--signal", "nope"]])
def test_help_errors_and_params_do_not_import_control(argv):
    code = ("import sys\nfrom reactionboom.cli import main\n"
            f"try:\n    main({argv!r})\nexcept SystemExit:\n    pass\n"
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'control', 'matplotlib'}))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.stdout.strip().splitlines()[-1] == "[]", result.stdout + result.stderr


def test_defect4_out_of_memory_is_one_line(capsys, monkeypatch):
    import reactionboom.statespace

    def huge(*args, **kwargs):
        raise MemoryError((304773, 4787440), "float64")

    monkeypatch.setattr(reactionboom.statespace.BoomModel, "__init__", huge)
    status, _, err = run(capsys, "modes", "--modes", "304773")
    assert status == 2 and "out of memory" in err
    assert_one_line_error(err)


# --- robust --csv: an existing results file is judged before the nominal satellite is measured ------------------
@pytest.fixture
def no_measurement(monkeypatch, no_computation):
    """Fail the test if ``robust`` measures a satellite (the nominal one comes first in run_study)."""
    import reactionboom.robust.study

    def refuse(*args, **kwargs):
        raise AssertionError("the command computed before checking its results file")

    monkeypatch.setattr(reactionboom.robust.study, "evaluate_sample", refuse)


def _results_file(path, tip_mass: float) -> None:
    """A results file of the one-parameter study below (one requirement column), sample 0 at ``tip_mass``."""
    from reactionboom.robust.results_file import columns

    header = columns(["tip.mass"], ["rigid_damping"])
    row = ["0", repr(tip_mass), "0.75", "1", "1"] + [""] * (len(header) - 5)
    path.write_text(",".join(header) + "\n" + ",".join(row) + "\n", encoding="utf-8")


@pytest.mark.parametrize("content, words", [
    ("my notes\n", "not the results file of this study"),
    (b"\xff\xfe\x00binary", "not a UTF-8 text file"),
    ("another seed", "other parameter values than this study draws"),
    ("locked", "cannot be read and appended to"),
])
def test_robust_csv_to_resume_is_refused_before_measuring(tmp_path, capsys, monkeypatch, no_measurement, content,
                                                          words):
    import os

    u = tmp_path / "u.toml"
    u.write_text('[uncertainty]\n"tip.mass" = "+-5 %"\n', encoding="utf-8")
    table = tmp_path / "results.csv"
    if content == "another seed":
        _results_file(table, 1.0)  # 1 kg: not the tip mass seed 0 draws for sample 0
    elif content == "locked":
        _results_file(table, 1.0)
        real_access = os.access
        monkeypatch.setattr(os, "access", lambda p, mode, **kw: False if os.fspath(p) == str(table) and mode & os.W_OK
                            else real_access(p, mode, **kw))
    elif isinstance(content, bytes):
        table.write_bytes(content)
    else:
        table.write_text(content, encoding="utf-8")
    before = table.read_bytes()
    status, out, err = run(capsys, "robust", "--uncertainty", u, "--samples", "1", "--modes", "1", "--csv", table)
    assert status == 2 and out == "" and words in err and str(table) in err
    assert_one_line_error(err)
    assert table.read_bytes() == before  # kept


def test_robust_csv_of_this_study_passes_the_check_and_reaches_the_measurement(tmp_path, capsys, no_measurement):
    # the probe of the test above is not vacuous: a file this study can resume gets past the check, and the
    # first thing after it is the nominal measurement
    from reactionboom.config import load_design
    from reactionboom.robust import load_uncertainty, sample_values

    u = tmp_path / "u.toml"
    u.write_text('[uncertainty]\n"tip.mass" = "+-5 %"\n', encoding="utf-8")
    drawn = sample_values(load_uncertainty(u, design=load_design()), "mc", 1, seed=0)[0, 0]
    table = tmp_path / "results.csv"
    _results_file(table, float(drawn))
    with pytest.raises(AssertionError, match="computed before checking its results file"):
        main(["robust", "--uncertainty", str(u), "--samples", "1", "--modes", "1", "--csv", str(table)])
