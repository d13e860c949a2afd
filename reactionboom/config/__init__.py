"""Configuration files: the one reader and writer of every TOML file reactionboom reads.

A design file holds the satellite (``[boom] [tip] [vehicle] [wheel] [orbit] [damping]``:
:mod:`reactionboom.config.satellite`), the control loops (``[gimbal_loop] [wheel_loop]``:
:mod:`reactionboom.config.loop_tables`) and the model it was made on (``[model]``: ``n_modes``,
``basis``; :mod:`reactionboom.config.document`).  A pole-spec file (``poles --check``) is read by
:mod:`reactionboom.config.spec`.  Every value is a number in SI or a quantity string (``"150 ft"``,
``"100 ms"``, ``"1 mHz"``); every error is one line naming the file, the table, the key, the value and
what is accepted (:mod:`reactionboom.config.reading`).

Layers.  The package spans two layers, by what its modules build.  ``reading``, ``satellite``,
``loop_tables``, ``spec`` and ``document`` sit at the bottom (params) layer: they parse and validate
whole files into :class:`~reactionboom.params.Config` and plain SI values, without python-control, so
``import reactionboom.config`` stays light and ``params`` validates a whole design file cheaply.
``loops`` and ``design`` sit at the loops layer: they build :class:`~reactionboom.loops.GimbalLoop` and
:class:`~reactionboom.loops.WheelLoop` from those values (and write them back); their names are
imported lazily from here.

Main entry points: :func:`load_design` (everything a command needs, read once), :func:`load_config`
(the satellite only), :func:`load_loops`, :func:`load_spec`, and the writers :func:`config_toml`,
:func:`loops_toml`, :func:`design_toml`.
"""

from __future__ import annotations

import importlib

from .document import DesignFile, ModelOptions, read_design_file
from .reading import read_toml
from .satellite import MODEL_TABLE, OTHER_TABLES, SCHEMA, config_from_dict, config_toml, load_config
from .spec import Spec, SpecBound, load_spec, spec_from_dict

#: Names of the loops layer, imported on first use (python-control).
_LAZY = {
    "load_loops": "reactionboom.config.loops",
    "loops_from_dict": "reactionboom.config.loops",
    "loops_toml": "reactionboom.config.loops",
    "loop_table": "reactionboom.config.loops",
    "Design": "reactionboom.config.design",
    "load_design": "reactionboom.config.design",
    "design_toml": "reactionboom.config.design",
}

__all__ = [  # noqa: RUF022 - eager names first, then the lazy ones
    "MODEL_TABLE", "OTHER_TABLES", "SCHEMA", "DesignFile", "ModelOptions", "Spec", "SpecBound", "config_from_dict",
    "config_toml", "load_config", "load_spec", "read_design_file", "read_toml", "spec_from_dict",
    "Design", "design_toml", "load_design", "load_loops", "loop_table", "loops_from_dict", "loops_toml",
]


def __getattr__(name):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'reactionboom.config' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
