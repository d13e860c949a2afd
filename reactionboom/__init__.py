"""reactionboom: control-design toolbox for the wheel-damped reaction boom satellite.

Public API (imported lazily, so that ``import reactionboom.beam`` does not load python-control or
matplotlib; DESIGN.md section 3):

Parameters
    :func:`nominal`, :class:`Config`, :func:`load_config`
Model
    :class:`BoomModel` (``linearize()``, ``nonlinear()``, ``resonances()``, ``antiresonances()``,
    ``poles()``), :data:`DEFAULT_BASIS`, :data:`DEFAULT_N_MODES`
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_EXPORTS = {
    "nominal": "reactionboom.params",
    "Config": "reactionboom.params",
    "load_config": "reactionboom.config",
    "BoomModel": "reactionboom.statespace",
    "DEFAULT_BASIS": "reactionboom.statespace",
    "DEFAULT_N_MODES": "reactionboom.statespace",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'reactionboom' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
