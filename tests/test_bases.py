"""The registries of boundary conditions and of modal bases (:mod:`reactionboom.beam`; ``BASES`` is
re-exported by :mod:`reactionboom.model`): a new entry is usable everywhere without editing another
module, and an unknown name is refused once, at the public boundary, with the accepted values named."""

import dataclasses
import json

import numpy as np
import pytest

import reactionboom as rb
from reactionboom import beam, convergence, model
from reactionboom.beam import ModalBasis, register_basis
from reactionboom.cli import main
from reactionboom.errors import ParameterError
from reactionboom.model import BASES

NOMINAL = rb.nominal()


@pytest.fixture
def registries():
    """Restore both registries after the test (entries are global)."""
    bcs, bases = dict(beam.BOUNDARY_CONDITIONS), dict(BASES)
    yield
    for registry, saved in ((beam.BOUNDARY_CONDITIONS, bcs), (BASES, bases)):
        registry.clear()
        registry.update(saved)


FIVE = ["pin-free", "cantilever", "pin-free-tip", "cantilever-tip", "pin-free-tip-residual"]


def test_the_five_bases_in_order():
    # the CLI's --basis choices and the convergence table's rows follow this order
    assert list(BASES) == FIVE
    assert [(b.boundary_condition, b.tip_mass, b.residual) for b in BASES.values()] == [
        ("pinned-free", False, False), ("clamped-free", False, False), ("pinned-free", True, False),
        ("clamped-free", True, False), ("pinned-free", True, True)
    ]
    assert list(beam.BOUNDARY_CONDITIONS) == ["pinned-free", "clamped-free"]


def test_a_registered_basis_is_usable_by_boom_model(registries, capsys):
    # a toy entry built from an existing boundary condition: the same shapes as cantilever-tip under
    # another name, so the model must be the same one, bit for bit
    register_basis(ModalBasis("toy-cantilever-tip", "clamped-free", tip_mass=True))
    toy = rb.BoomModel(NOMINAL, n_modes=4, basis="toy-cantilever-tip")
    ref = rb.BoomModel(NOMINAL, n_modes=4, basis="cantilever-tip")
    assert toy.basis == "toy-cantilever-tip"
    a, b = toy.linearize(), ref.linearize()
    for name in "ABCD":
        assert np.array_equal(getattr(a, name), getattr(b, name))
    assert np.array_equal(toy.resonances().flexible, ref.resonances().flexible)
    # the CLI offers it too (its --basis choices are read from the registry when the parser is built)
    assert main(["modes", "--modes", "4", "--basis", "toy-cantilever-tip", "--orbit-rate", "0", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["basis"] == "toy-cantilever-tip"


def test_a_registered_boundary_condition_is_usable_by_a_basis(registries):
    # a new boundary condition is one entry too: here the pinned-free functions under another name
    toy = beam.register_boundary_condition(dataclasses.replace(beam.PINNED_FREE, name="toy-pinned-free"))
    assert beam.boundary_condition("toy-pinned-free") is toy
    np.testing.assert_array_equal(beam.frequency_parameters("toy-pinned-free", 6, 0.7),
                                  beam.frequency_parameters("pinned-free", 6, 0.7))
    register_basis(ModalBasis("toy-pin-free-tip", "toy-pinned-free", tip_mass=True))
    a = model.BoomDynamics(NOMINAL, n_modes=3, basis="toy-pin-free-tip").modes
    b = model.BoomDynamics(NOMINAL, n_modes=3, basis="pin-free-tip").modes
    for field in dataclasses.fields(a):
        assert np.array_equal(getattr(a, field.name), getattr(b, field.name)), field.name


def test_an_unknown_basis_names_the_accepted_values(registries):
    register_basis(ModalBasis("toy", "clamped-free", tip_mass=False))
    accepted = "'pin-free', 'cantilever', 'pin-free-tip', 'cantilever-tip', 'pin-free-tip-residual', 'toy'"
    for call in (
        lambda: rb.BoomModel(NOMINAL, n_modes=4, basis="pinned"),
        lambda: model.BoomDynamics(NOMINAL, n_modes=4, basis="pinned"),
        lambda: model.modal_data(NOMINAL, "pinned", 4),
        # before the finite-element referee is built (which would take seconds at this mesh)
        lambda: convergence.convergence_table(NOMINAL, bases=["pin-free", "pinned"], mode_counts=(1,)),
    ):
        with pytest.raises(ParameterError) as info:
            call()
        assert str(info.value) == f"basis must be one of {accepted}, got 'pinned'"


def test_bad_entries_are_refused(registries):
    with pytest.raises(ParameterError, match="modal basis 'pin-free' is already registered"):
        register_basis(ModalBasis("pin-free", "pinned-free", tip_mass=False))
    with pytest.raises(ParameterError, match="a modal basis must be a ModalBasis"):
        register_basis(("toy", "pinned-free", False))
    with pytest.raises(ParameterError, match="bc must be one of 'pinned-free', 'clamped-free', got 'pinned'"):
        ModalBasis("toy", "pinned", tip_mass=False)
    with pytest.raises(ParameterError, match="tip_mass must be True or False"):
        ModalBasis("toy", "pinned-free", tip_mass=1)
    with pytest.raises(ParameterError, match="residual must be True or False"):
        ModalBasis("toy", "pinned-free", tip_mass=True, residual="yes")
    with pytest.raises(ParameterError, match="a residual shape is defined for the pinned-free root only, got "
                                             "boundary_condition='clamped-free'"):
        ModalBasis("toy", "clamped-free", tip_mass=True, residual=True)
    with pytest.raises(ParameterError, match="boundary condition 'clamped-free' is already registered"):
        beam.register_boundary_condition(beam.CLAMPED_FREE)
    with pytest.raises(ParameterError, match="a boundary condition must be a BoundaryCondition"):
        beam.register_boundary_condition("clamped-free")
    assert list(BASES) == FIVE


def test_the_default_of_the_convergence_study_is_the_registry_at_call_time(registries):
    # a basis registered after import is in the study by default: no default frozen at import
    register_basis(ModalBasis("toy", "clamped-free", tip_mass=True))
    table = convergence.convergence_table(NOMINAL, mode_counts=(1, 2), k=1, n_elements=8)
    assert list(table.resonance_error) == [*list(BASES)[:-1], "toy"]
    assert np.array_equal(table.resonance_error["toy"], table.resonance_error["cantilever-tip"])
    assert np.array_equal(table.antiresonance_error["toy"], table.antiresonance_error["cantilever-tip"])
