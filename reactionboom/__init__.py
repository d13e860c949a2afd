"""reactionboom: control-design toolbox for the wheel-damped reaction boom satellite.

The names a designer uses in a notebook are here, as python-control's are at ``control.*``::

    import reactionboom as rb
    model = rb.BoomModel(rb.nominal())
    result = rb.margins(model, "gimbal", gimbal=rb.DEFAULT_GIMBAL_LOOP, wheel=rb.DEFAULT_WHEEL_LOOP)
    result.plot()                          # or rb.margins_plot(result, ax=axes)

One rule for the loops: wherever a function takes ``gimbal=`` and ``wheel=`` control laws (the closed loop,
its poles, responses, root loci, margins, Nyquist), a law not given is open (``None``); nothing closes a
default loop behind your back.  The tuners are the one exception by purpose: the loop held fixed while the
other is tuned defaults to its default law (pass ``None`` to tune against it open).

Everything is imported on first use, so ``import reactionboom`` (and ``import reactionboom.beam``)
loads neither python-control nor matplotlib (see docs/architecture.md).  Each name lives in the module
named in brackets, which stays importable directly.

Parameters and configuration files (``params``, ``config``, ``units``)
    :func:`nominal`, :class:`Config`, :class:`Boom`, :class:`TipMass`, :class:`Vehicle`,
    :class:`Wheel`, :class:`Orbit`, :class:`Damping`, :func:`load_config`, :func:`config_toml`,
    :func:`load_design` -> :class:`Design` (satellite, loops, model options, spec: a design file read
    once), :func:`load_loops`, :func:`loops_toml`, :func:`parse_quantity`
Model (``statespace``)
    :class:`BoomModel` (``linearize()``, ``nonlinear()``, ``resonances()``, ``antiresonances()``,
    ``poles()``), :class:`Pole`, :data:`DEFAULT_BASIS`, :data:`DEFAULT_N_MODES`
Frequency response (``frequency``)
    :func:`freqresp`, :func:`frequency_grid`, :func:`bode_data` -> :class:`BodeData`
Control laws and the closed loop (``loops``)
    :class:`GimbalLoop`, :class:`WheelLoop`, :class:`RollOff`, :class:`Notch`,
    :data:`DEFAULT_GIMBAL_LOOP`, :data:`DEFAULT_WHEEL_LOOP`, :func:`closed_loop`,
    :func:`loop_transfer`, :func:`rigid_body_gimbal_gains`, :func:`rigid_body_wheel_gains`;
    :func:`rigid_body` -> :class:`RigidBodySynthesis` (``rigid``); :data:`LAW_PARAMETERS` (``law``)
Poles and root loci (``locus``)
    :func:`closed_loop_poles`, :func:`root_locus` -> :class:`RootLocus`, :func:`max_rate_gain`,
    :func:`max_delay`
Margins and Nyquist (``margins``, ``nyquist``)
    :func:`margins` -> :class:`Margins`, :func:`damp_table`; :func:`nyquist` -> :class:`NyquistData`
Tuning (``tuning``)
    :func:`tune_gimbal_loop`, :func:`tune_wheel_loop`, :func:`tune_loops` -> :class:`TuningResult`,
    :func:`pole_groups`
Time responses (``response``)
    :func:`linear_response`, :func:`nonlinear_response` -> :class:`Response`,
    :func:`matching_linear`, :func:`compare`
Checks for a design's tests (``testing``)
    :func:`assert_poles_within`, :func:`assert_poles_near`, :class:`PoleCheckError`,
    :func:`load_spec`, :func:`check_spec`, :func:`assert_robust`
Robust studies (``robust``; the whole package is ``rb.robust``)
    :func:`load_uncertainty` -> :class:`UncertaintySet`, :func:`run_study` -> :class:`RobustStudy`
Modal-basis studies (``convergence``)
    :func:`convergence_table` -> :class:`ConvergenceTable`, :func:`inertia_sweep` ->
    :class:`InertiaSweep`
Plots (``plots``; each takes the data and ``ax=``, returns a :class:`control.ControlPlot`)
    :func:`bode_plot`, :func:`margins_plot`, :func:`nyquist_plot`, :func:`root_locus_plot`, :func:`response_plot`,
    :func:`convergence_plot`, :func:`inertia_sweep_plot`, :func:`save_figure`; coaxial:
    :func:`spin_axis_path_plot`, :func:`graphical_method_plot`, :func:`spin_axis_cases_plot`,
    :func:`linear_nonlinear_plot`, :func:`linearisation_error_plot`, :func:`reaction_torque_plot`
Coaxial spinning bodies (``coaxial``; the whole package is :mod:`coaxial`, whose
``linear_response`` is the closed-form spin-axis response)
    :class:`SpinningBody`, :class:`CoaxialCluster`, :func:`example_clusters`,
    :func:`spin_axis_path`, :func:`spin_axis_cases_data`, :func:`construction_data`,
    :func:`graphical_construction`, :func:`reaction_torque_data`, :func:`simulate_nonlinear`,
    :func:`linearisation_error`, :func:`default_t_end`
Errors (``errors``)
    :class:`ReactionBoomError`, :class:`ParameterError`, :class:`ConfigError`, :class:`UnitError`

``rb.margins`` is both the module :mod:`reactionboom.margins` and, called, its function
:func:`~reactionboom.margins.margins` (likewise ``rb.nyquist``): the module is made callable, so that
``rb.margins(model, ...)`` works whether or not something imported the module first.
"""

from __future__ import annotations

import importlib
import sys
import types

__version__ = "0.1.0"

_MODULES = {
    "reactionboom.params": ["nominal", "Config", "Boom", "TipMass", "Vehicle", "Wheel", "Orbit", "Damping"],
    "reactionboom.config": ["load_config", "config_toml", "load_design", "Design", "load_loops", "loops_toml"],
    "reactionboom.units": ["parse_quantity"],
    "reactionboom.errors": ["ReactionBoomError", "ParameterError", "ConfigError", "UnitError"],
    "reactionboom.statespace": ["BoomModel", "Pole", "DEFAULT_BASIS", "DEFAULT_N_MODES"],
    "reactionboom.frequency": ["freqresp", "frequency_grid", "bode_data", "BodeData"],
    "reactionboom.loops": ["GimbalLoop", "WheelLoop", "RollOff", "Notch", "DEFAULT_GIMBAL_LOOP", "DEFAULT_WHEEL_LOOP",
                           "closed_loop", "loop_transfer", "rigid_body_gimbal_gains", "rigid_body_wheel_gains"],
    "reactionboom.rigid": ["rigid_body", "RigidBodySynthesis"],
    "reactionboom.law": ["LAW_PARAMETERS"],
    "reactionboom.nyquist": ["NyquistData"],
    "reactionboom.locus": ["closed_loop_poles", "root_locus", "RootLocus", "max_rate_gain", "max_delay"],
    "reactionboom.margins": ["Margins", "damp_table"],
    "reactionboom.tuning": ["tune_gimbal_loop", "tune_wheel_loop", "tune_loops", "TuningResult", "pole_groups"],
    "reactionboom.response": ["linear_response", "nonlinear_response", "Response", "matching_linear", "compare"],
    "reactionboom.testing": ["assert_poles_within", "assert_poles_near", "PoleCheckError", "load_spec", "check_spec",
                             "assert_robust"],
    "reactionboom.robust": ["load_uncertainty", "UncertaintySet", "run_study", "RobustStudy"],
    "reactionboom.convergence": ["convergence_table", "ConvergenceTable", "inertia_sweep", "InertiaSweep"],
    "reactionboom.plots.figures": ["save_figure"],
    "reactionboom.plots.bode": ["bode_plot"],
    "reactionboom.plots.margins": ["margins_plot"],
    "reactionboom.plots.nyquist": ["nyquist_plot"],
    "reactionboom.plots.locus": ["root_locus_plot"],
    "reactionboom.plots.response": ["response_plot"],
    "reactionboom.plots.convergence": ["convergence_plot", "inertia_sweep_plot"],
    "reactionboom.plots.coaxial": ["spin_axis_path_plot", "graphical_method_plot", "spin_axis_cases_plot",
                                   "linear_nonlinear_plot", "linearisation_error_plot", "reaction_torque_plot"],
    "reactionboom.coaxial": ["SpinningBody", "CoaxialCluster", "example_clusters", "spin_axis_path",
                             "spin_axis_cases_data", "construction_data", "graphical_construction",
                             "reaction_torque_data", "simulate_nonlinear", "linearisation_error", "default_t_end"],
}

#: Public name -> the module that defines it (imported on first use).
_EXPORTS = {name: module for module, names in _MODULES.items() for name in names}

#: Subpackages reached as attributes (``rb.coaxial``, ``rb.plots``) and the callable module ``rb.margins``.
_SUBMODULES = ("coaxial", "plots", "margins", "nyquist", "robust")

#: Submodules named after their main function: called, they call it.
_CALLABLE_MODULES = ("margins", "nyquist")

__all__ = sorted([*_EXPORTS, *_SUBMODULES])


class _CallableModule(types.ModuleType):
    """A submodule named after its main function (``reactionboom.margins``): calling it calls the function."""

    def __call__(self, *args, **kwargs):
        return getattr(self, self.__name__.rpartition(".")[2])(*args, **kwargs)

    @property
    def __signature__(self):
        import inspect

        return inspect.signature(getattr(self, self.__name__.rpartition(".")[2]))


class _Package(types.ModuleType):
    """The ``reactionboom`` module: the import system's ``setattr(package, "margins", module)`` makes the
    module callable, so ``rb.margins`` is the same object however it was reached."""

    def __setattr__(self, name, value):
        if name in _CALLABLE_MODULES and type(value) is types.ModuleType:
            value.__class__ = _CallableModule
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


def __getattr__(name):
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'reactionboom' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
