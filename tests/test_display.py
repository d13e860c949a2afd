"""Jupyter display (issue 13): short reprs and HTML tables for margins, poles, tuning results, Nyquist
data and root loci (parsed back with html.parser)."""

from __future__ import annotations

import json
from html.parser import HTMLParser

import numpy as np
import pytest

import reactionboom as rb
from reactionboom.display import cell, html_table
from reactionboom.locus import closed_loop_poles, root_locus
from reactionboom.loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP
from reactionboom.margins import margins
from reactionboom.nyquist import nyquist
from reactionboom.poles import Pole, PoleLabel, PoleTable, poles_html, poles_table
from reactionboom.tuning import tune_gimbal_loop

#: The default laws, passed explicitly (a loop not given is open).
NOMINAL = {"gimbal": DEFAULT_GIMBAL_LOOP, "wheel": DEFAULT_WHEEL_LOOP}


class Tables(HTMLParser):
    """The tables of an HTML text: each a dict with its caption, header cells and rows of cells."""

    def __init__(self, text):
        super().__init__()
        self.tables, self._cell, self._row, self._where = [], None, None, None
        self.stack = []
        self.feed(text)
        self.close()
        assert not self.stack, f"unclosed tags {self.stack}"

    def handle_starttag(self, tag, attrs):
        self.stack.append(tag)
        if tag == "table":
            self.tables.append({"caption": "", "header": [], "rows": []})
        elif tag == "tr":
            self._row = []
        elif tag in ("td", "th", "caption"):
            self._cell = ""

    def handle_endtag(self, tag):
        assert self.stack and self.stack.pop() == tag, f"misnested </{tag}>"
        t = self.tables[-1] if self.tables else None
        if tag == "caption":
            t["caption"] = self._cell
        elif tag in ("td", "th"):
            self._row.append((tag, self._cell))
        elif tag == "tr":
            if all(kind == "th" for kind, _ in self._row):
                t["header"] = [c for _, c in self._row]
            else:
                t["rows"].append([c for _, c in self._row])

    def handle_data(self, data):
        if self._cell is not None:
            self._cell += data


@pytest.fixture(scope="module")
def model():
    return rb.BoomModel(rb.nominal(), n_modes=2)


def test_html_table_escapes_and_parses():
    text = html_table(["a<b", "c"], [["<script>", 1.5], ["x & y", float("nan")]], caption="\"q\" <caption>")
    assert "<script>" not in text and "&lt;script&gt;" in text
    (t,) = Tables(text).tables
    assert t["caption"] == "\"q\" <caption>" and t["header"] == ["a<b", "c"]
    assert t["rows"] == [["<script>", "1.5"], ["x & y", "-"]]
    assert [cell(x) for x in (float("inf"), -float("inf"), None, True, 3, 0.000123456)] == \
        ["inf", "-inf", "-", "yes", "3", "0.0001235"]


def test_model_poles_render_as_a_table_and_stay_a_list(model):
    poles = model.poles()
    assert isinstance(poles, list) and isinstance(poles, PoleTable)
    assert poles == list(model.poles()) and json.dumps([p.label for p in poles])
    (t,) = Tables(poles._repr_html_()).tables
    assert t["header"] == ["mode", "real (1/s)", "imag (1/s)", "f_n (Hz)", "zeta"]
    assert len(t["rows"]) == len(poles) and [r[0] for r in t["rows"]] == [p.label for p in poles]
    assert t["rows"][0][4] == "-"  # the wheel at the origin: no damping ratio
    assert poles.table() == poles_table(poles)


def test_closed_loop_poles_render_as_a_table(model):
    poles = closed_loop_poles(model, rb.loops.DEFAULT_GIMBAL_LOOP, rb.loops.DEFAULT_WHEEL_LOOP)
    (t,) = Tables(poles._repr_html_()).tables
    assert len(t["rows"]) == len(poles)
    assert float(t["rows"][-1][3]) == pytest.approx(poles[-1].natural_frequency / (2 * np.pi), rel=1e-3)  # 4 digits


def test_poles_html_escapes_labels():
    (t,) = Tables(poles_html([Pole(-1 + 2j, PoleLabel.parse("flexible 1"))], caption="a <b>")).tables
    assert t["caption"] == "a <b>" and t["rows"] == [["flexible 1", "-1", "2", "0.3559", "0.4472"]]


def test_margins_repr_is_short_and_html_has_the_margins_and_modes(model):
    m = margins(model, "gimbal", **NOMINAL)
    assert len(repr(m)) < 300
    summary, modes = Tables(m._repr_html_()).tables
    names = [r[0] for r in summary["rows"]]
    assert names[:5] == ["closed loop", "gain margin (upward)", "gain margin (downward)", "phase margin",
                         "delay margin"]
    assert summary["rows"][0][1] == ("stable" if m.stable else "UNSTABLE")
    assert float(summary["rows"][3][1]) == pytest.approx(m.phase_margin, rel=1e-3)
    assert [r[0] for r in modes["rows"]] == [mm.label for mm in m.modes] and len(m.modes) == 2


def test_tuning_result_repr_and_html(model):
    result = tune_gimbal_loop(model)
    assert len(repr(result)) < 300
    gains, reqs = Tables(result._repr_html_()).tables
    assert [r[0] for r in gains["rows"]] == ["K_B", "D_B", "delay"]
    assert float(gains["rows"][0][1]) == pytest.approx(result.gimbal.K_B, rel=1e-3)
    assert "all requirements met" in gains["caption"]
    assert [r[1] for r in reqs["rows"]] == [r.description for r in result.requirements]
    assert [r[0] for r in reqs["rows"]] == ["OK" if r.met else "FAIL" for r in result.requirements]


def test_nyquist_repr_and_html(model):
    data = nyquist(model, "gimbal", points=400, **NOMINAL)
    assert len(repr(data)) < 300
    (t,) = Tables(data._repr_html_()).tables
    rows = {r[0]: r[2] for r in t["rows"]}
    assert rows["encirclements of -1 (clockwise positive)"] == str(data.encirclements)
    assert rows["Nyquist criterion Z = N + P"] == ("holds" if data.criterion_holds else "FAILS")
    assert "gimbal loop" in t["caption"]


def test_root_locus_repr_and_html(model):
    rl = root_locus(model, "D_B", [0.0, 1.0, 3.7])
    assert len(repr(rl)) < 300
    t, *crossings = Tables(rl._repr_html_()).tables
    rows = dict(t["rows"])
    assert rows["parameter"] == f"D_B ({rl.unit})" and rows["values"] == str(len(rl.values))
    assert rows["loci"] == str(rl.loci.shape[1]) and rows["crossings"] == str(len(rl.crossings))
    assert len(crossings) == (1 if rl.crossings else 0)
    if rl.crossings:
        assert [r[0] for r in crossings[0]["rows"]] == [c.label for c in rl.crossings]


def test_root_locus_html_lists_the_crossings(model):
    rl = root_locus(model, "K_B", [-1e-2, 1e-2])  # a negative K_B puts a real pole in the right half-plane
    assert rl.crossings
    _, crossings = Tables(rl._repr_html_()).tables
    assert crossings["header"][1] == "K_B (N*m/rad)"
    assert [r[0] for r in crossings["rows"]] == [c.label for c in rl.crossings]
