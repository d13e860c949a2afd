"""Issue 13, defect 2: ``modes`` on satellites whose orbit equilibrium is statically unstable or
neutral (no positive-definite stiffness), and on orbits too fast for the small-deflection model."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import reactionboom
from reactionboom.cli import main
from reactionboom.model import BoomDynamics, modal_frequencies
from reactionboom.params import Damping

FT = 0.3048


def _config(g1, g2):
    c = reactionboom.nominal()
    v = dataclasses.replace(c.vehicle, gimbal_offset=(g1, g2))
    return dataclasses.replace(c, vehicle=v, damping=Damping(0.0))


def _write(tmp_path, g1_ft, g2_ft):
    path = tmp_path / "sat.toml"
    path.write_text(f'[vehicle]\ngimbal_offset = ["{g1_ft} ft", "{g2_ft} ft"]\n', encoding="utf-8")
    return str(path)


@pytest.mark.parametrize(("g1", "g2", "status"), [
    (0, 0, ["neutral", "stable"]),     # joint at the vehicle's centre: no restoring torque on it
    (3, 0, ["neutral", "stable"]),
    (0, -5, ["unstable", "stable"]),   # joint behind the centre: the tension tips the vehicle over
])
def test_modes_reports_neutral_and_unstable_librations(tmp_path, capsys, g1, g2, status):
    assert main(["modes", "--config", _write(tmp_path, g1, g2), "--json"]) == 0
    table = json.loads(capsys.readouterr().out)
    assert table["librations_free_status"] == status
    assert table["librations_locked_status"] == ["stable"]
    assert all(np.isfinite(table["resonances_hz"])) and all(np.isfinite(table["antiresonances_hz"]))
    assert main(["modes", "--config", _write(tmp_path, g1, g2)]) == 0
    text = capsys.readouterr().out
    assert ("unstable: grows at" in text) == ("unstable" in status)
    assert ("neutral" in text) == ("neutral" in status)


@pytest.mark.parametrize(("g1", "g2"), [(0.0, 0.0), (0.0, -5 * FT), (3 * FT, -1 * FT)])
def test_frequencies_are_the_eigenvalues_of_the_state_space_model(g1, g2):
    """Physics check: with no structural damping the modes are the eigenvalues of the linearised
    first-order model A (gimbal and wheel free: its extra eigenvalue is the wheel's 0).  Bound:
    eig's eps |A| / |s| ~ 1e-16 * 1.4e3 / 2e-5 ~ 1e-8 relative on the slowest; 1e-7 allowed (the
    neutral pair's sqrt(eps |A|) spread excepted: it is checked to lie below that bound)."""
    dyn = BoomDynamics(_config(g1, g2), n_modes=8, basis="cantilever-tip")
    res = modal_frequencies(dyn, "free")
    A = dyn.state_matrices[0]
    s = np.linalg.eigvals(A)
    spread = 10 * np.sqrt(np.finfo(float).eps * np.linalg.norm(A, 2))
    oscillating = np.sort(s.imag[s.imag > spread])
    expected = np.r_[res.librations[res.librations > 0], res.flexible]
    np.testing.assert_allclose(oscillating, np.sort(expected), rtol=1e-7)
    for status, rate in zip(res.libration_status or (), res.libration_growth_rates, strict=True):
        if status == "unstable":
            assert np.min(np.abs(s - rate)) <= 1e-7 * rate  # the real positive eigenvalue
        elif status == "neutral":
            assert np.sum(np.abs(s) <= spread) >= 3  # the neutral pair and the wheel


@pytest.mark.parametrize("args", [["--orbit-rate", "1000 rev/day"], ["--orbit-rate", "1 rev/s"]])
def test_fast_orbits_are_one_line_errors(capsys, args):
    # Newton's method fails there in the cantilever-tip basis (beta and W nearly redundant in inertia);
    # the default pin-free-tip basis finds the tilted equilibrium (tip 9 mm and 7.5 mm, theta -0.26 and
    # -0.30 rad), so the failure path is exercised with the cantilever basis
    assert main(["modes", "--basis", "cantilever-tip", "--modes", "16", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no orbit equilibrium" in err[0]


def test_a_convergence_change_the_larger_model_cannot_give_is_flagged_not_hidden(capsys, monkeypatch):
    """Where the larger comparison model gives a zero frequency (a fast orbit can leave its equilibrium
    unstable: 29 cantilever-tip shapes at 1000 rev/day report zeros), the change is unknown: printed
    "n/a" (null in the JSON) and flagged, never a number, an inf, or taken for a residual shape's row.
    The larger model's frequencies are replaced by zeros here, so the path does not hang on where a
    Newton iteration lands."""
    from reactionboom import convergence

    real = convergence.modal_frequencies

    def zero_for_the_larger(dyn, gimbal):
        f = real(dyn, gimbal)
        return dataclasses.replace(f, flexible=0 * f.flexible) if dyn.n_modes > 6 else f

    monkeypatch.setattr(convergence, "modal_frequencies", zero_for_the_larger)
    for basis in ("cantilever-tip", "pin-free-tip-residual"):
        args = ["modes", "--basis", basis, "--modes", "6", "--orbit-rate", "0"]
        assert main(args) == 0
        out = capsys.readouterr().out
        rows = [line.split() for line in out.splitlines() if line.strip()[:1].isdigit()]
        residual = basis.endswith("residual")
        assert len(rows) == 6 and all(row[-3] == "n/a!" for row in rows)  # the antiresonance column
        assert all(row[2] == "n/a!" for row in (rows[:-1] if residual else rows))
        assert (rows[-1][2] == "residual") is residual and "inf" not in out
        flagged = "resonances 1, 2, 3, 4, 5" + ("" if residual else ", 6") + "; antiresonances 1, 2, 3, 4, 5, 6"
        assert f"not converged to 0.0001: {flagged}" in out
        assert main([*args, "--json"]) == 0
        conv = json.loads(capsys.readouterr().out)["convergence"]
        assert conv["residual"] is residual and set(conv["resonance_change"]) == {None}
        assert set(conv["antiresonance_change"]) == {None} and not any(conv["antiresonance_converged"])
