"""Progress of the long computations (issue 13): the ``progress(done, total, what)`` callback of the
analysis functions, and the CLI's terminal bar (stderr only, only on a terminal, not with --quiet)."""

from __future__ import annotations

import io
import itertools
import json
import math
import sys

import numpy as np
import pytest

import reactionboom as rb
from reactionboom.cli import main
from reactionboom.convergence import convergence_table
from reactionboom.locus import root_locus
from reactionboom.loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP
from reactionboom.progress import ProgressBar, format_duration, notify, terminal_progress
from reactionboom.response import nonlinear_response
from reactionboom.tuning import tune_gimbal_loop, tune_loops, tune_wheel_loop


class Recorder:
    def __init__(self):
        self.calls = []

    def __call__(self, done, total, what):
        self.calls.append((done, total, what))

    def check(self, what):
        """Every call names ``what``, one total, ``done`` rising monotonically from 0 to the total."""
        assert self.calls, "never called"
        assert {c[2] for c in self.calls} == {what}
        totals = {c[1] for c in self.calls}
        assert len(totals) == 1
        (total,) = totals
        done = [c[0] for c in self.calls]
        assert done[0] == 0 and done[-1] == total
        assert all(b >= a for a, b in itertools.pairwise(done)), done
        return done, total


def same_arrays(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.tobytes() == b.tobytes()  # bit for bit


# --- the protocol on each long function ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def model2():
    return rb.BoomModel(rb.nominal(), n_modes=2)


@pytest.fixture(scope="module")
def model4():
    return rb.BoomModel(rb.nominal(), n_modes=4)


def test_tune_gimbal_loop_reports_its_stages_and_gives_the_same_result(model2):
    rec = Recorder()
    a = tune_gimbal_loop(model2, progress=rec)
    b = tune_gimbal_loop(model2)
    done, total = rec.check("tune gimbal loop")
    assert total == 3 and done == [0, 1, 2, 3]
    assert a.gimbal == b.gimbal and a.wheel == b.wheel
    assert same_arrays([p.value for p in a.poles()], [p.value for p in b.poles()])


def test_tune_wheel_loop_reports_its_stages_and_gives_the_same_result(model4):
    rec = Recorder()
    a = tune_wheel_loop(model4, progress=rec)
    b = tune_wheel_loop(model4)
    assert rec.check("tune wheel loop") == ([0, 1, 2, 3], 3)
    assert a.wheel == b.wheel and a.requirements == b.requirements


def test_tune_loops_reports_sweeps_and_gives_the_same_result():
    model = rb.BoomModel(rb.nominal(), n_modes=1)
    rec = Recorder()
    a = tune_loops(model, progress=rec)
    b = tune_loops(model)
    done, total = rec.check("tune both loops")
    assert total == 2 * rb.tuning.defaults.MAX_SWEEPS + 1 and len(done) >= 4  # 0, two sweeps at least, the end
    assert a.gimbal == b.gimbal and a.wheel == b.wheel and a.method == b.method


def test_nonlinear_response_reports_steps_and_gives_the_same_result(model2):
    rec = Recorder()
    options = dict(amplitude=math.radians(1), duration=200.0, points=41, step=0.1, window=64)
    a = nonlinear_response(model2, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP, progress=rec, **options)
    b = nonlinear_response(model2, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP, **options)
    done, total = rec.check("nonlinear response")
    assert total == 2000 and len(done) > 3  # 2000 steps of 0.1 s in windows of at most 64 (and more)
    assert same_arrays(a.time, b.time)
    for name in a.signals:
        assert same_arrays(a.signals[name], b.signals[name]), name


def test_convergence_table_reports_each_model_and_gives_the_same_result():
    rec = Recorder()
    options = dict(bases=("pin-free", "cantilever"), mode_counts=(1, 2), k=1, n_elements=8)
    a = convergence_table(rb.nominal(), progress=rec, **options)
    b = convergence_table(rb.nominal(), **options)
    assert rec.check("convergence") == ([0, 1, 2, 3, 4, 5], 5)  # the referee, then 2 x 2 models
    for basis in a.resonance_error:
        assert same_arrays(a.resonance_error[basis], b.resonance_error[basis])
        assert same_arrays(a.antiresonance_error[basis], b.antiresonance_error[basis])


def test_root_locus_reports_the_values_passed_and_gives_the_same_result(model4):
    rec = Recorder()
    values = np.linspace(0.0, 20.0, 6)
    a = root_locus(model4, "D_B", values, progress=rec)
    b = root_locus(model4, "D_B", values)
    done, total = rec.check("root locus")
    assert total == 6 and len(set(done)) > 2  # reported along the way, not only at the end
    assert len(a.values) > len(values)  # the refinement ran, and reported through it
    assert same_arrays(a.values, b.values) and same_arrays(a.loci, b.loci)


def test_root_locus_progress_on_a_decreasing_grid(model4):
    rec = Recorder()
    root_locus(model4, "D_B", [3.7, 1.0, 0.0], progress=rec)
    assert rec.check("root locus")[1] == 3


# --- the bar ------------------------------------------------------------------------------------------------
class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_bar_draws_elapsed_and_estimate_and_ends_its_line():
    out, clock = io.StringIO(), Clock()
    bar = ProgressBar(out, width=10, interval=0.0, clock=clock)
    bar(0, 4, "work")
    clock.t = 10.0
    bar(1, 4, "work")  # a quarter in 10 s: 30 s left
    text = out.getvalue()
    assert "\rwork [..........]   0%  0:00 elapsed, estimating" in text
    assert "work [##........]  25%  0:10 elapsed, ~0:30 left" in text
    assert "\n" not in text
    clock.t = 40.0
    bar(4, 4, "work")
    assert out.getvalue().endswith("work [##########] 100%  0:40 elapsed, done\n")
    bar.close()  # nothing left open
    assert out.getvalue().count("\n") == 1


def test_bar_throttles_redraws_but_draws_the_end():
    out, clock = io.StringIO(), Clock()
    bar = ProgressBar(out, interval=1.0, clock=clock)
    for k in range(101):
        clock.t = 0.001 * k
        bar(k, 100, "fast")
    assert out.getvalue().count("\r") == 2  # the first and the last
    assert out.getvalue().endswith("done\n")


def test_a_new_task_starts_a_new_line_and_close_ends_an_open_one():
    out, clock = io.StringIO(), Clock()
    bar = ProgressBar(out, interval=0.0, clock=clock)
    bar(1, 3, "one")
    bar(1, 3, "two")
    assert out.getvalue().count("\n") == 1
    bar.close()
    assert out.getvalue().endswith("\n") and out.getvalue().count("\n") == 2


def test_format_duration_and_notify():
    assert [format_duration(s) for s in (0, 59.4, 61, 3600, 3725.6)] == ["0:00", "0:59", "1:01", "1:00:00", "1:02:06"]
    rec = Recorder()
    notify(None, 1, 2, "x")  # silent
    notify(rec, 1, 2, "x")
    assert rec.calls == [(1, 2, "x")]


def test_terminal_progress_only_on_a_terminal_and_not_quiet(monkeypatch):
    fake = io.StringIO()
    monkeypatch.setattr(sys, "stderr", fake)
    assert terminal_progress() is None  # a StringIO is not a terminal
    monkeypatch.setattr(fake, "isatty", lambda: True, raising=False)
    assert isinstance(terminal_progress(), ProgressBar)
    assert terminal_progress(quiet=True) is None


# --- through the CLI ----------------------------------------------------------------------------------------
CONVERGENCE = ["convergence", "--basis", "pin-free", "cantilever", "--max-modes", "2", "--k", "1", "--json"]


def test_cli_bar_is_silent_when_stderr_is_not_a_terminal(capsys):
    assert main(CONVERGENCE) == 0
    out, err = capsys.readouterr()
    assert err == ""
    json.loads(out)


def test_cli_bar_draws_on_a_terminal_and_quiet_silences_it(capsys, monkeypatch):
    assert main(CONVERGENCE) == 0
    plain = capsys.readouterr().out
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    assert main(CONVERGENCE) == 0
    out, err = capsys.readouterr()
    assert out == plain  # stdout is untouched: the bar is on stderr
    assert "convergence [" in err and "elapsed" in err and err.endswith("done\n")
    assert main([*CONVERGENCE, "--quiet"]) == 0
    out, err = capsys.readouterr()
    assert out == plain and err == ""


@pytest.mark.parametrize("argv", [["tune", "--quiet", "--help"], ["step", "--quiet", "--help"]])
def test_quiet_is_an_option_of_the_long_commands(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 0 and "--quiet" in capsys.readouterr().out


def test_cli_step_nonlinear_draws_on_a_terminal(capsys, monkeypatch):
    argv = ["step", "--nonlinear", "--modes", "2", "--duration", "100", "--points", "11", "--json"]
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    assert main(argv) == 0
    out, err = capsys.readouterr()
    assert "nonlinear response [" in err and err.endswith("done\n")
    json.loads(out)
