"""A whole configuration (design) file read and validated at the bottom layer: the satellite, the loop
tables as plain values, and the ``[model]`` table.

``[model]`` records the model a design was made on, so a design file is complete::

    [model]
    n_modes = 21                 # boom shapes (positive integer)
    basis = "pin-free-tip-residual"  # modal basis (reactionboom.model.BASES)

Every table of the file is checked here (an unknown table or key, a wrong unit, a bad value is one
:class:`~reactionboom.errors.ConfigError`), so every command that reads a file refuses what any other
command would refuse, including the ones that never build a loop (``params``).  The basis is checked
against the bases by name here; :func:`reactionboom.config.design.load_design` checks it again against
the model's registry.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field

from ..errors import ConfigError
from ..params import Config, nominal
from .flight import flight_tables
from .loop_tables import loop_tables
from .reading import check_keys, read_toml
from .satellite import MODEL_TABLE, UNCERTAINTY_TABLE, config_from_dict
from .uncertainty import check_design_uncertainty, uncertainty_entries

#: Keys of ``[model]``.
MODEL_KEYS = ("n_modes", "basis")
#: The built-in modal bases by name (as :data:`reactionboom.beam.BASES` at import; tests/test_config.py
#: checks they agree), for help texts and defaults.
BASIS_NAMES = ("pin-free", "cantilever", "pin-free-tip", "cantilever-tip", "pin-free-tip-residual")


def known_bases() -> tuple[str, ...]:
    """The modal bases a name may refer to: the registry of :mod:`reactionboom.beam` when it is loaded
    (a basis can only have been registered through it), else the built-in ones.  This layer sits below
    ``beam`` and must not import it, and ``--help`` must not pay for scipy.optimize."""
    beam = sys.modules.get("reactionboom.beam")
    return tuple(beam.BASES) if beam is not None else BASIS_NAMES


@dataclass(frozen=True)
class ModelOptions:
    """The ``[model]`` table: ``n_modes`` and ``basis``, ``None`` where the file does not say."""

    n_modes: int | None = None
    basis: str | None = None


@dataclass(frozen=True)
class DesignFile:
    """A configuration file, read once and validated whole.

    Attributes
    ----------
    source : str or None
        The file (``None``: no file, every value nominal or default).
    config : Config
        The satellite.
    loop_values : dict
        ``{"gimbal_loop": {...}, "wheel_loop": {...}}``: the loop tables given, as validated SI values.
    model : ModelOptions
        The ``[model]`` table.
    raw : dict
        The parsed TOML (for messages that quote a value as written).
    uncertainty : tuple of ParameterRange
        The ``[uncertainty]`` table (:mod:`reactionboom.config.uncertainty`), empty when not given.
    flight : dict
        ``{"actuators": {...}, "sensors": {...}, "noise": {...}}``: the flight-hardware tables given, as
        validated SI values (:mod:`reactionboom.config.flight`).
    """

    source: str | None = None
    config: Config = field(default_factory=nominal)
    loop_values: dict = field(default_factory=dict)
    model: ModelOptions = field(default_factory=ModelOptions)
    raw: dict = field(default_factory=dict, repr=False)
    uncertainty: tuple = ()
    flight: dict = field(default_factory=dict)


def model_options(source: str, entries) -> ModelOptions:
    """The validated ``[model]`` table."""
    entries = check_keys(source, MODEL_TABLE, entries, MODEL_KEYS)
    n_modes, basis = entries.get("n_modes"), entries.get("basis")
    if n_modes is not None and (isinstance(n_modes, bool) or not isinstance(n_modes, int) or n_modes < 1):
        raise ConfigError(f"{source}: [model] n_modes = {n_modes!r}: expected a positive integer (flexible modes)")
    if basis is not None and basis not in known_bases():
        raise ConfigError(f"{source}: [model] basis = {basis!r}: expected one of {', '.join(known_bases())}")
    return ModelOptions(n_modes=n_modes, basis=basis)


def design_file_from_dict(data, *, source: str = "<config>") -> DesignFile:
    """Validate a parsed document whole into a :class:`DesignFile`."""
    config = config_from_dict(data, source=source)  # refuses unknown tables and non-table entries
    loop_values = loop_tables(source, data)
    uncertainty = ()
    if UNCERTAINTY_TABLE in data:
        uncertainty = uncertainty_entries(source, data[UNCERTAINTY_TABLE])
        check_design_uncertainty(source, uncertainty, config, loop_values)
    return DesignFile(source=source, config=config, loop_values=loop_values,
                      model=model_options(source, data.get(MODEL_TABLE, {})), raw=data, uncertainty=uncertainty,
                      flight=flight_tables(source, data))


def read_design_file(path=None) -> DesignFile:
    """Read and validate a whole configuration file once; ``None`` gives the nominal satellite and no tables."""
    if path is None:
        return DesignFile()
    return design_file_from_dict(read_toml(path), source=str(path))


def model_toml(n_modes: int, basis: str) -> str:
    """The ``[model]`` table (the inverse of :func:`model_options`)."""
    return f'[model]\nn_modes = {int(n_modes)}\nbasis = "{basis}"\n'
