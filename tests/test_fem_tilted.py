"""The Hill-frame referee about the tilted, pre-deflected orbit equilibrium (reactionboom.fem.tilted)
and the assumed-modes model against it with the gimbal offset across the boom (g1 != 0).

Issue 16: with g1 = 3 ft the orbit-induced shifts of the model depended on the modal basis.  The
referee is an exact elastica (section angle field, no foreshortening or tension term modelled:
both follow from the exact kinematics), independent of the model and of the radial referee.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import linalg

import reactionboom
from reactionboom import fem
from reactionboom.errors import ParameterError
from reactionboom.fem import tilted
from reactionboom.model import BoomDynamics, modal_frequencies
from reactionboom.params import Orbit

NOMINAL = reactionboom.nominal()
FT = 0.3048
#: The referee's mesh for the model comparisons.  Its error cancels in the orbit-induced part
#: (same mesh orbit on and off); measured against 160 elements (test_mesh_error_of_the_orbit_shift):
#: <= 3e-11 on the first three flexible frequencies' orbit-on/orbit-off ratio, librations ~1e-15.
N_REF = 80
#: Converged mode counts (orbit-off truncation error of the first three resonances and
#: antiresonances, measured against the FE referee at 80 elements, in brackets).
COUNTS = {"pin-free": 60, "pin-free-tip": 60, "cantilever": 40, "cantilever-tip": 16}


def with_g1(config, g1, rate=None):
    v = config.vehicle
    config = dataclasses.replace(config, vehicle=dataclasses.replace(v, gimbal_offset=(g1, v.gimbal_offset[1])))
    return config if rate is None else dataclasses.replace(config, orbit=Orbit(rate))


# --- the referee itself -------------------------------------------------------------------------
def test_reduces_to_the_radial_referee_at_g1_zero():
    """g1 = 0: the tilted referee is the radial one (fem.orbit) on the same mesh; both exact to
    round-off there, so the bound is the radial solver's Rayleigh-refined round-off (~1e-12
    relative on every frequency; measured <= 1.7e-12)."""
    config = with_g1(NOMINAL, 0.0)
    ours = tilted.tilted_frequencies(config, n_elements=40, n_modes=6)
    ref = fem.orbit_frequencies(config, n_elements=40, n_modes=6)
    assert ours.equilibrium.tilt == pytest.approx(0.0, abs=1e-14)
    assert abs(ours.equilibrium.tip_deflection) < 1e-15
    np.testing.assert_allclose(ours.librations_free, ref.librations_free, rtol=1e-11)
    np.testing.assert_allclose(ours.librations_locked, ref.librations_locked, rtol=1e-11)
    np.testing.assert_allclose(ours.free, ref.free, rtol=1e-11)
    np.testing.assert_allclose(ours.locked, ref.locked, rtol=1e-11)


@pytest.mark.parametrize("gimbal", ["free", "locked"])
def test_reduces_to_the_free_space_referee_with_the_orbit_off(gimbal):
    """w0 = 0: the same Hermite-equivalent space as fem.system_frequencies, so the same
    frequencies; the bound is the stiffness-form eigh used here, eps (omega_max / omega)^2 ~1e-9
    at 40 elements (measured <= 1.9e-9)."""
    config = with_g1(NOMINAL, NOMINAL.vehicle.gimbal_offset[0], 0.0)
    mats = tilted.tilted_matrices(config, n_elements=40, gimbal=gimbal)
    omega = np.sqrt(np.abs(linalg.eigh(mats.stiffness, mats.mass, eigvals_only=True)))
    n_rigid = 2 if gimbal == "free" else 1
    ref = getattr(fem.system_frequencies(config, n_elements=40, n_modes=4), gimbal)
    np.testing.assert_allclose(omega[n_rigid : n_rigid + 4], ref, rtol=5e-9)
    assert np.all(omega[:n_rigid] < 1e-6 * ref[0])


def test_nominal_equilibrium():
    """The values quoted in issue 16 (tilt -1.1296959 deg, holding torque -4.72788e-6 N m, tip
    6.11e-4 m), and every modal basis's operating point holds the same gimbal angle (eps = 0)
    with the same tilt and torque, to the basis's static truncation: clamped-free 4e-10 (tilt)
    and 1.4e-11 (torque) at the counts used; pinned-free, whose shapes must build the clamped
    root from the held eps, 1/N: tilt 1.3e-5, 6.6e-6, 3.3e-6 and torque 4.4e-7, 2.2e-7, 1.1e-7
    at 30, 60, 120 modes (measured)."""
    eq = tilted.tilted_equilibrium(NOMINAL, n_elements=N_REF)
    assert math.degrees(eq.tilt) == pytest.approx(-1.1296959, abs=5e-8)
    assert eq.holding_torque == pytest.approx(-4.72788e-6, rel=1e-5)
    assert eq.tip_deflection == pytest.approx(6.11e-4, rel=1e-3)
    for basis, n in COUNTS.items():
        dyn = BoomDynamics(NOMINAL, n_modes=n, basis=basis)
        op = dyn.operating_point
        pinned = basis.startswith("pin-free")
        assert op.q[1] + op.q[2:] @ dyn.modes.root_slope == pytest.approx(0.0, abs=1e-15)
        assert op.q[0] == pytest.approx(eq.tilt, rel=1e-5 if pinned else 1e-9), basis
        assert op.T_B == pytest.approx(eq.holding_torque, rel=3e-7 if pinned else 1e-10), basis


def test_equilibrium_is_odd_in_g1():
    """Mirror symmetry: -g1 mirrors the equilibrium (tilt, torque and deflection change sign)."""
    a = tilted.tilted_equilibrium(with_g1(NOMINAL, 3 * FT), n_elements=20)
    b = tilted.tilted_equilibrium(with_g1(NOMINAL, -3 * FT), n_elements=20)
    assert b.tilt == pytest.approx(-a.tilt, rel=1e-12)
    assert b.holding_torque == pytest.approx(-a.holding_torque, rel=1e-10)
    assert b.tip_deflection == pytest.approx(-a.tip_deflection, rel=1e-10)


@pytest.mark.slow
def test_mesh_error_of_the_orbit_shift():
    """The bound behind N_REF: the orbit-on/orbit-off ratio of the first three flexible frequencies
    at 80 elements against 160 (h^4: the absolute frequencies differ by up to 1.3e-7 at mode 3)."""
    ratios = {}
    for n in (N_REF, 2 * N_REF):
        on = tilted.tilted_frequencies(NOMINAL, n_elements=n, n_modes=3)
        off = fem.system_frequencies(with_g1(NOMINAL, NOMINAL.vehicle.gimbal_offset[0], 0.0), n_elements=n,
                                     n_modes=3)
        ratios[n] = np.r_[on.free / off.free, on.locked / off.locked, on.librations_free, on.librations_locked]
    np.testing.assert_allclose(ratios[N_REF], ratios[2 * N_REF], rtol=1e-10)


# --- the model against it ----------------------------------------------------------------------
def _referee(config):
    off = with_g1(config, config.vehicle.gimbal_offset[0], 0.0)
    return (tilted.tilted_frequencies(config, n_elements=N_REF, n_modes=6),
            fem.system_frequencies(off, n_elements=N_REF, n_modes=6))


@pytest.fixture(scope="module", params=[0.0, 1 * FT, 3 * FT], ids=["g1=0", "g1=1ft", "g1=3ft"])
def case(request):
    config = with_g1(NOMINAL, request.param)
    return config, _referee(config)


def _model(config, basis, gimbal):
    n = COUNTS[basis]
    on = modal_frequencies(BoomDynamics(config, n_modes=n, basis=basis), gimbal)
    off = modal_frequencies(BoomDynamics(with_g1(config, config.vehicle.gimbal_offset[0], 0.0), n_modes=n,
                                         basis=basis), gimbal)
    return on, off


@pytest.mark.parametrize("gimbal", ["free", "locked"])
@pytest.mark.parametrize("basis", list(COUNTS))
def test_every_basis_agrees_with_the_referee_orbit_on(case, basis, gimbal):
    """Issue 16's criterion, orbit on (geosynchronous), g1 = 0, 1 and 3 ft:

    * librations to 3e-7 relative (bound: the bases' truncation, measured <= 1.1e-7 for the
      pin-free bases at 60 modes, ~1e-11 for the clamped-free ones; the referee's mesh error is
      ~1e-15 on them);
    * the first three resonances and antiresonances: the orbit adds at most 3e-7 to the basis's
      own error measured orbit off (its truncation), |on / ref_on - off / ref_off| <= 3e-7 (the
      referee's mesh error cancels in that difference to 3e-11).  Before the fix this was 1.8e-6
      (locked mode 1) and 5.7e-7 (free mode 3) with the clamped-free bases at g1 = 3 ft.
      Exception: the pin-free bases' antiresonances, whose truncation error orbit off is ~1e-2 at
      60 modes and whose orbit-induced part converges as 1/N (5.2e-7 at 60 modes, 3.1e-7 at 100):
      checked by the shift test below instead.
    """
    config, (ref_on, ref_off) = case
    on, off = _model(config, basis, gimbal)
    ref_lib = ref_on.librations_free if gimbal == "free" else ref_on.librations_locked
    np.testing.assert_allclose(on.librations, ref_lib, rtol=3e-7)
    if gimbal == "locked" and basis.startswith("pin-free"):
        return
    ref_flex_on, ref_flex_off = getattr(ref_on, gimbal)[:3], getattr(ref_off, gimbal)[:3]
    orbit_part = on.flexible[:3] / ref_flex_on - off.flexible[:3] / ref_flex_off
    assert np.max(np.abs(orbit_part)) <= 3e-7, orbit_part


@pytest.mark.parametrize("gimbal", ["free", "locked"])
@pytest.mark.parametrize("basis", list(COUNTS))
def test_orbit_induced_shifts_agree_to_one_percent(case, basis, gimbal):
    """The orbit-induced shift (on / off - 1) of the first six resonances and antiresonances,
    within 1 % of the referee's (2.9 to 104 ppm).  Bound: the referee's mesh error of the shift
    (3e-11 absolute, i.e. < 0.01 % of the smallest shift) and the basis's truncation of the shift
    (measured: <= 0.01 % for the clamped-free bases, 0.7 % for the pin-free bases' antiresonances
    at 60 modes).  Before the fix: free mode 6 at g1 = 3 ft 2.41 against 2.88 ppm (-16 %)."""
    config, (ref_on, ref_off) = case
    on, off = _model(config, basis, gimbal)
    ref_shift = getattr(ref_on, gimbal) / getattr(ref_off, gimbal) - 1
    shift = on.flexible[:6] / off.flexible[:6] - 1
    np.testing.assert_allclose(shift, ref_shift, rtol=0.01)


def test_negative_offset_gives_the_same_frequencies():
    """Mirror symmetry: -g1 gives the same frequencies, to the round-off of the Newton solve and
    the gyroscopic eigensolver (eps times a condition number ~1e4: measured 2.5e-12)."""
    a = modal_frequencies(BoomDynamics(with_g1(NOMINAL, 3 * FT), n_modes=16, basis="cantilever-tip"), "free")
    b = modal_frequencies(BoomDynamics(with_g1(NOMINAL, -3 * FT), n_modes=16, basis="cantilever-tip"), "free")
    np.testing.assert_allclose(a.librations, b.librations, rtol=1e-10)
    np.testing.assert_allclose(a.flexible[:6], b.flexible[:6], rtol=1e-11)


def test_refuses_the_orbit_off_and_bad_input():
    with pytest.raises(ParameterError, match="orbit on"):
        tilted.tilted_frequencies(with_g1(NOMINAL, 0.3, 0.0), n_elements=10)
    with pytest.raises(ParameterError, match="config must be"):
        tilted.tilted_equilibrium({"boom": 1}, n_elements=10)
    with pytest.raises(ParameterError, match="n_elements"):
        tilted.tilted_matrices(NOMINAL, n_elements=0, gimbal="free")
    with pytest.raises(ParameterError, match="gimbal"):
        tilted.tilted_matrices(NOMINAL, n_elements=10, gimbal="pinned")


# --- closed loop with the orbit on --------------------------------------------------------------
def _referee_closed_loop_poles(config, gimbal, wheel, n_elements=40):
    """Poles (1/s) of the referee (gimbal free, tilted equilibrium) with the reaction wheel and both
    laws closed, no delay, no filters (:func:`reactionboom.fem.tilted.second_order_closed_loop_poles`)."""
    mats = tilted.tilted_matrices(config, n_elements=n_elements, gimbal="free")
    e_theta = np.eye(mats.mass.shape[0])[0]
    return tilted.second_order_closed_loop_poles(mats.mass, mats.gyroscopic, mats.stiffness, e_theta,
                                                 mats.gimbal_torque, config.wheel.inertia, gimbal, wheel)


def _loops(which):
    from reactionboom.config import load_loops
    from reactionboom.loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP, GimbalLoop, WheelLoop

    if which == "default":
        g, w = DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP
    else:
        import pathlib

        g, w = load_loops(pathlib.Path(__file__).resolve().parents[1] / "examples" / "design.toml")
    return GimbalLoop(g.K_B, g.D_B, delay=0.0, roll_off=None), WheelLoop(w.K_W, w.D_W, roll_off=None)


@pytest.mark.parametrize("which", ["default", "design"])
@pytest.mark.parametrize("g1", [0.0, 3 * FT], ids=["g1=0", "g1=3ft"])
def test_closed_loop_librations_agree_with_the_referee(which, g1):
    """Both loops closed, orbit on (geosynchronous), no delay, no filters, no structural damping
    (the referee has none): every closed-loop pole below 0.05 rad/s (the librations the wheel
    loop damps, the wheel, the attitude pair) and the first flexible pair of the default model
    (16 cantilever-tip modes) against the referee, |s - s_ref| / |s_ref| <= 3e-7 (bound: as the
    open loop above -- the basis truncation, ~1e-10 on these for this basis, and the referee's
    mesh error, ~1e-9 on flexible 1 at 40 elements and ~1e-15 on the librations; eigenvalue
    conditioning of the well-damped slow poles ~1).  Measured: <= 3.2e-8 on the slow poles (the
    real wheel-loop pole the largest), 4.3e-8 on flexible 1."""
    from reactionboom.loops import closed_loop
    from reactionboom.statespace import BoomModel

    config = dataclasses.replace(with_g1(NOMINAL, g1), damping=dataclasses.replace(NOMINAL.damping, ratio=0.0))
    gimbal, wheel = _loops(which)
    ours = np.linalg.eigvals(closed_loop(BoomModel(config, n_modes=16, basis="cantilever-tip"), gimbal, wheel).A)
    ref = _referee_closed_loop_poles(config, gimbal, wheel)
    slow = np.sort_complex(ours[np.abs(ours) < 0.05])
    assert len(slow) >= 4  # wheel, two librations (a pair or two real poles), the attitude poles
    ref_slow = ref[np.abs(ref) < 0.05]
    assert len(ref_slow) == len(slow)
    for s in np.r_[slow, ours[np.argsort(np.abs(ours - 0.0856j))[:1]]]:
        nearest = ref[np.argmin(np.abs(ref - s))]
        assert abs(s - nearest) <= 3e-7 * abs(nearest), (s, nearest)


#: Closed-loop poles (1/s) the loops act on: below 3.3 Hz (the 16th gimbal-free mode is 3.45 Hz).
_BAND = 2 * np.pi * 3.3
#: Requirement on every closed-loop pole in that band (relative): the basis truncation is
#: deterministic (no rounding in it), measured 1.9e-4 (default loops) and 4.5e-4 (design) at the top
#: of the band; the referee's mesh error at 80 elements is below 8e-5 there (against 160 elements).
_CLOSED_LOOP_BAND_TOLERANCE = 1e-3


@pytest.mark.parametrize("which", ["default", "design"])
def test_the_default_basis_gives_every_closed_loop_pole_of_the_band(which):
    """Why the default is 16 clamped-free-with-tip shapes and not the artefact-free 16
    pinned-free-with-tip ones (docs/model.md, "Poles against zeros"): with the loops closed the gimbal
    is nearly locked at the boom's frequencies, so the closed-loop flexible poles sit near the
    antiresonances, which only the default basis converges.  Orbit on, g1 = 3 ft, no damping, both
    loops, no delay or filters; against the tilted referee at 80 elements.

    * default: every closed-loop pole below 3.3 Hz within 1e-3 of the referee, and the one pole of
      the model with no referee pole near it is real and above 30 Hz (the top shape's residual
      flexibility: the overdamped branch of the 6 Hz artefact; measured -663 and -341 1/s);
    * pinned-free-with-tip: every closed-loop flexible pole of the band more than 1e-3 off (measured
      2.6e-3 to 6e-2; the zeros' truncation, docs/model.md), so it is not the default."""
    from reactionboom.loops import closed_loop
    from reactionboom.statespace import BoomModel

    config = dataclasses.replace(with_g1(NOMINAL, 3 * FT), damping=dataclasses.replace(NOMINAL.damping, ratio=0.0))
    gimbal, wheel = _loops(which)
    ref = _referee_closed_loop_poles(config, gimbal, wheel, n_elements=80)
    band = ref[(ref.imag >= 0) & (np.abs(ref) < _BAND)]
    assert len(band) >= 19  # the slow poles and 16 flexible pairs

    def errors(basis):
        ours = np.linalg.eigvals(closed_loop(BoomModel(config, n_modes=16, basis=basis), gimbal, wheel).A)
        return ours, np.array([np.min(np.abs(ours - r)) / abs(r) for r in band])

    ours, default_errors = errors("cantilever-tip")
    assert np.all(default_errors <= _CLOSED_LOOP_BAND_TOLERANCE), default_errors
    unmatched = [s for s in ours[ours.imag >= 0] if np.min(np.abs(ref - s)) > _CLOSED_LOOP_BAND_TOLERANCE * abs(s)]
    assert len(unmatched) == 1 and unmatched[0].imag == 0.0 and -unmatched[0].real > 2 * np.pi * 30, unmatched

    _, pinned_errors = errors("pin-free-tip")
    flexible = np.abs(band) >= 0.05
    assert np.all(pinned_errors[flexible] > _CLOSED_LOOP_BAND_TOLERANCE), pinned_errors

    # 20 pinned-free-with-tip modes and the residual shape (issue 12, item 2): exact resonances and, with
    # the residual carrying the root moment's deflection, every closed-loop pole of the band within the
    # same tolerance (measured 1e-4 at the top of the band, both gain sets, as the referee reduced to its
    # own first 22 gimbal-free modes and the residual vector: the residual's truncation, not the model's);
    # the model's poles with no referee pole near them all lie above the band (the residual's real
    # branch near -2100 1/s and three flexible pairs at 4.5 to 5.6 Hz, default gains).
    ours = np.linalg.eigvals(closed_loop(BoomModel(config, n_modes=21, basis="pin-free-tip-residual"), gimbal,
                                         wheel).A)
    residual_errors = np.array([np.min(np.abs(ours - r)) / abs(r) for r in band])
    assert np.all(residual_errors <= _CLOSED_LOOP_BAND_TOLERANCE), residual_errors
    unmatched = [s for s in ours[ours.imag >= 0] if np.min(np.abs(ref - s)) > _CLOSED_LOOP_BAND_TOLERANCE * abs(s)]
    assert unmatched and all(abs(s) > _BAND for s in unmatched), unmatched
