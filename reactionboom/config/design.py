"""A design: the satellite, both loops, the model options and (optionally) a pole spec, read once.

:func:`load_design` is what every command of the command line calls, once: it reads and validates the
whole file (:func:`reactionboom.config.document.read_design_file`), then builds the loops (this module
sits at the loops layer).  :func:`design_toml` writes a complete design file (what ``tune
--write-config`` writes): a comment, the loop tables, ``[model]``, the satellite, then the tables of the
file it was made from that a tune does not produce (:data:`CARRIED_TABLES`), as they were.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP, GimbalLoop, WheelLoop
from ..model import DEFAULT_BASIS, DEFAULT_N_MODES, check_basis
from ..params import Config
from .document import DesignFile, ModelOptions, model_toml, read_design_file
from .flight import FLIGHT_TABLES
from .loops import loops_from_values, loops_toml
from .reading import tables_toml
from .satellite import UNCERTAINTY_TABLE, config_toml
from .spec import Spec, load_spec


@dataclass(frozen=True)
class Design:
    """What a command works on, read from one file (frozen).

    Attributes
    ----------
    source : str or None
        The configuration file (``None``: nominal satellite, default loops).
    config : Config
        The satellite.
    gimbal, wheel : GimbalLoop, WheelLoop
        The loops (the defaults where the file has no loop table).
    model : ModelOptions
        The file's ``[model]`` table (``None`` entries: not given).
    spec : Spec or None
        The pole spec, when one was read.
    file : DesignFile
        The validated file (its tables as given).
    """

    source: str | None
    config: Config
    gimbal: GimbalLoop
    wheel: WheelLoop
    model: ModelOptions
    spec: Spec | None
    file: DesignFile

    @property
    def loops(self) -> tuple[GimbalLoop, WheelLoop]:
        return self.gimbal, self.wheel

    def boom_model(self, *, n_modes: int | None = None, basis: str | None = None):
        """The :class:`~reactionboom.statespace.BoomModel` the design was made on: ``n_modes`` and ``basis``
        as given here, else the file's ``[model]``, else the defaults."""
        from ..statespace import BoomModel

        n_modes = n_modes if n_modes is not None else self.model.n_modes or DEFAULT_N_MODES
        basis = basis if basis is not None else self.model.basis or DEFAULT_BASIS
        return BoomModel(self.config, n_modes=n_modes, basis=basis)


def design_from_file(file: DesignFile, *, spec: Spec | None = None) -> Design:
    """The :class:`Design` of an already validated file."""
    gimbal, wheel = loops_from_values(file.loop_values, source=file.source or "<config>",
                                      gimbal=DEFAULT_GIMBAL_LOOP, wheel=DEFAULT_WHEEL_LOOP, raw=file.raw)
    return Design(source=file.source, config=file.config, gimbal=gimbal, wheel=wheel, model=file.model,
                  spec=spec, file=file)


def load_design(path=None, *, spec=None) -> Design:
    """Read a design file once and validate it whole; ``spec`` names a pole-spec file to read too.

    Parameters
    ----------
    path : str or Path, optional
        The configuration file; ``None`` gives the nominal satellite and the default loops.
    spec : str or Path, optional
        A pole-spec file (:mod:`reactionboom.config.spec`).

    Raises
    ------
    ConfigError
        One line naming the file, the table, the key, the value and what is accepted.
    """
    return design_from_file(read_design_file(path), spec=None if spec is None else load_spec(spec))


#: Tables of a design file that tuning does not produce (the uncertainty, the flight hardware): a design
#: written from a file keeps them as they were.
CARRIED_TABLES = (UNCERTAINTY_TABLE, *FLIGHT_TABLES)


def design_toml(config: Config, gimbal: GimbalLoop | None, wheel: WheelLoop | None, *, n_modes: int, basis: str,
                comment: str = "", source: DesignFile | None = None) -> str:
    """A complete design file: ``comment`` (``#`` lines), the loop tables, ``[model]``, the satellite and,
    from ``source`` (the design file it was made from), its :data:`CARRIED_TABLES` as they were;
    :func:`load_design` reads it back to the same design exactly."""
    carried = "" if source is None else tables_toml(source.raw, CARRIED_TABLES)
    return (loops_toml(gimbal, wheel, comment=comment) + "\n" + model_toml(n_modes, check_basis(basis)) + "\n"
            + config_toml(config) + ("\n" + carried if carried else ""))
