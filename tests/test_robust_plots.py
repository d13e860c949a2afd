"""The pictures of a robust study (RobustStudy.plot and its arrays; ``robust -o FIG --plot KIND``).

One small study for the module: the nominal design (default loops), tip mass +-10 % and boom EI +-20 %
uniform, 6 Monte Carlo samples of the 4-mode model without margins (a few seconds of CPU).  Each test
asserts the data drawn against the study's own samples (or a model built by hand), not only that a
figure was made.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

from reactionboom.config.design import load_design
from reactionboom.errors import ParameterError
from reactionboom.frequency import freqresp
from reactionboom.loops import loop_transfer
from reactionboom.params import Boom, Config, Section, TipMass, nominal
from reactionboom.robust import load_uncertainty, run_study
from reactionboom.statespace import BoomModel

N_MODES = 4
BOX = {"tip.mass": "+-10 %", "boom.bending_stiffness": "+-20 %"}


@pytest.fixture(scope="module")
def design():
    return load_design()


@pytest.fixture(scope="module")
def study(design):
    return run_study(design, load_uncertainty(BOX, design=design), samples=6, seed=3, n_modes=N_MODES, margins=False)


def _all_met(sample, study):
    return not sample.error and all(sample.requirements[s.name][1] for s in study.summaries)


def test_pole_cloud_draws_every_sample_s_poles_by_verdict(study):
    cplt = study.plot("poles")
    assert cplt.axes.shape == (1, 2)
    met_line, failed_line = cplt.lines[0, 0]
    flags = [_all_met(s, study) for s in study.samples]
    assert study.sample_met().tolist() == flags
    for line, want in ((met_line, True), (failed_line, False)):
        pts = [p.value for s, f in zip(study.samples, flags, strict=True) if f == want
               for p, g in zip(s.poles, s.groups, strict=True) if g != "delay"]
        assert np.array_equal(line.get_xdata(), np.real(pts)) and np.array_equal(line.get_ydata(), np.imag(pts))
    # the zoom: the flexible group only (4 modes, a conjugate pair each, per sample)
    zoom = np.concatenate([line.get_xdata() for line in cplt.lines[0, 1]])
    flexible = [p.value.real for s in study.samples for p, g in zip(s.poles, s.groups, strict=True) if g == "flexible"]
    assert sorted(zoom) == sorted(flexible) and len(flexible) == 6 * 2 * N_MODES
    # the Pade poles of the delay are left out, unless asked for
    poles, _, _ = study.pole_arrays(delay=True)
    assert sum(len(p) for p in poles) == sum(len(s.poles) for s in study.samples) > len(met_line.get_xdata()) + \
        len(failed_line.get_xdata())


def test_histograms_count_every_finite_value_with_the_requirement_line(study):
    cplt = study.plot("histograms")
    values, required, names, relations, _ = study.requirement_arrays()
    assert "stability" not in names and names == [s.name for s in study.summaries if s.name != "stability"]
    flat = [a for a in cplt.axes.flat if a.get_visible()]
    assert len(flat) == len(names)
    for j in range(len(flat)):
        drawn = cplt.lines[np.unravel_index(j, cplt.axes.shape)]
        bars, line = drawn[:-1], drawn[-1]
        column = values[:, j]
        assert column.tolist() == study.achieved(names[j]).tolist()
        assert sum(b.get_height() for b in bars) == np.sum(np.isfinite(column))
        assert list(line.get_xdata()) == [required[j], required[j]]
        assert relations[j] == study.summary(names[j]).relation


def test_bode_band_brackets_every_sample_built_by_hand(study, design):
    f = np.logspace(-4, -1, 80)
    freq, responses, home = study.loop_band(f)
    assert np.array_equal(freq, f) and responses.shape == (6, 80)
    # sample 0's loop transfer, its satellite built by hand from the nominal parameters
    tip, ei = study.samples[0].values
    c = nominal()
    config = Config(boom=Boom(length=c.boom.length, section=Section(mass_per_length=c.boom.mass_per_length, EI=ei)),
                    tip=TipMass(mass=tip), vehicle=c.vehicle, wheel=c.wheel, orbit=c.orbit, damping=c.damping)
    L0 = freqresp(loop_transfer(BoomModel(config, n_modes=N_MODES), "gimbal", design.gimbal, design.wheel),
                  2 * np.pi * f, input=0, output=0)
    np.testing.assert_allclose(responses[0], L0, rtol=1e-9)
    Lh = freqresp(loop_transfer(BoomModel(c, n_modes=N_MODES), "gimbal", design.gimbal, design.wheel), 2 * np.pi * f,
                  input=0, output=0)
    np.testing.assert_allclose(home, Lh, rtol=1e-9)
    cplt = study.plot("band", frequency_hz=f)
    upper, lower, nominal_line = cplt.lines[0, 0]
    mag = 20 * np.log10(np.abs(responses))
    np.testing.assert_allclose(upper.get_ydata(), mag.max(axis=0))
    np.testing.assert_allclose(lower.get_ydata(), mag.min(axis=0))
    np.testing.assert_allclose(nominal_line.get_ydata(), 20 * np.log10(np.abs(Lh)))
    # the default frequencies: 600 points spanning the nominal loop's poles and zeros
    freq, responses, _ = study.loop_band()
    assert freq.size == 600 and freq[0] < 2e-4 < 0.0136 < freq[-1] and responses.shape == (6, 600)


def test_sensitivity_bars_are_the_study_s_rank_correlations(study):
    cplt = study.plot("sensitivity")
    S, names = study.sensitivity_matrix()
    bars = cplt.lines[0, 0]
    assert len(bars) == len(names) * len(study.names)
    want = [study.summary(n).sensitivities[p] for n in names for p in study.names]
    assert [b.get_width() for b in bars] == [0.0 if np.isnan(w) else w for w in want]
    # EI drives the gimbal margin (a softer boom, a lower first resonance, less margin): rho > 0
    j = names.index("min_gain_margin_gimbal")
    assert S[j, study.names.index("boom.bending_stiffness")] > 0


def test_pass_plot_and_unknown_kind(study):
    bars = study.plot().lines[0, 0]
    assert [b.get_width() for b in bars] == [s.fraction for s in study.summaries]
    with pytest.raises(ParameterError, match="unknown plot"):
        study.plot("nonsense")


@pytest.mark.parametrize("kind", ["poles", "histograms", "sensitivity"])
def test_cli_writes_the_picture_asked(tmp_path, capsys, kind):
    from reactionboom.cli import main

    u = tmp_path / "u.toml"
    u.write_text('[uncertainty]\n"tip.mass" = "+-10 %"\n', encoding="utf-8")
    fig = tmp_path / f"{kind}.png"
    status = main(["robust", "--uncertainty", str(u), "--samples", "3", "--modes", "2", "--no-margins", "-o",
                   str(fig), "--plot", kind, "--quiet"])
    assert status in (0, 1) and fig.stat().st_size > 10_000
    assert f"wrote {fig}" in capsys.readouterr().out
