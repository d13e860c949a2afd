"""The top-level API: ``import reactionboom as rb`` gives the designer's names, lazily."""

from __future__ import annotations

import importlib
import inspect
import json
import os
import subprocess
import sys
import types

import pytest

import reactionboom as rb

#: A few names a notebook uses, with the module each comes from (its public path).
SOME = {
    "nominal": "reactionboom.params", "BoomModel": "reactionboom.statespace", "freqresp": "reactionboom.frequency",
    "GimbalLoop": "reactionboom.loops", "closed_loop_poles": "reactionboom.locus", "tune_loops": "reactionboom.tuning",
    "linear_response": "reactionboom.response", "assert_poles_within": "reactionboom.testing",
    "bode_plot": "reactionboom.plots.bode", "SpinningBody": "reactionboom.coaxial",
}


def probe(code: str) -> dict:
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout.strip().splitlines()[-1])


def test_import_reactionboom_loads_neither_control_nor_matplotlib():
    heavy = probe("import json, sys, reactionboom\n"
                  "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in ('control', 'matplotlib'))))")
    assert heavy == []
    # ... and the probe sees them once a name that needs them is used
    heavy = probe("import json, sys, reactionboom as rb\nrb.bode_plot\n"
                  "print(json.dumps(sorted({m.split('.')[0] for m in sys.modules} & {'control', 'matplotlib'})))")
    assert heavy == ["control", "matplotlib"]


@pytest.mark.parametrize("name", rb.__all__)
def test_every_name_resolves_to_its_module(name):
    obj = getattr(rb, name)
    if name in rb._SUBMODULES:
        assert isinstance(obj, types.ModuleType) and obj.__name__ == f"reactionboom.{name}"
    else:
        assert obj is getattr(importlib.import_module(rb._EXPORTS[name]), name)
    assert name in dir(rb)


def test_names_map_to_their_public_modules():
    for name, module in SOME.items():
        assert rb._EXPORTS[name] == module
        assert getattr(rb, name) is getattr(importlib.import_module(module), name)
    assert set(SOME) <= set(rb.__all__) and len(rb.__all__) == len(set(rb.__all__))


def test_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        rb.not_a_name  # noqa: B018


def test_rb_margins_is_the_module_and_calls_its_function(monkeypatch):
    import reactionboom.margins as module  # the submodule, however it is reached

    assert rb.margins is module and callable(rb.margins)
    from reactionboom import margins

    assert margins is module and module.damp_table is rb.damp_table
    assert inspect.signature(rb.margins) == inspect.signature(module.margins)
    seen = []
    monkeypatch.setattr(module, "margins", lambda *a, **k: seen.append((a, k)) or "result")
    assert rb.margins("model", "wheel", points=3) == "result"
    assert seen == [(("model", "wheel"), {"points": 3})]


def test_rb_margins_is_callable_when_another_module_imported_it_first():
    # the command line imports reactionboom.margins itself before the user touches rb.margins
    out = probe("import json, reactionboom.margins, reactionboom as rb\n"
                "print(json.dumps([callable(rb.margins), rb.margins.margins.__name__]))")
    assert out == [True, "margins"]


def test_module_docstring_lists_every_name():
    for name in rb.__all__:
        assert f"`{name}`" in rb.__doc__, name
