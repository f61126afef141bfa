"""The compiled relative-motion path (numba: the same kernels, SciPy's DOP853 steps) against the Python one.

Both integrate the same equations with the same tableau and step control, so they must take the same
steps (the same number of right-hand-side evaluations) and give the same states to rounding.  The
tolerance 1e-10 of the position's scale: the two differ only in the rounding of libm's exp, sin and cos
and in summation order (about 1e-16 per evaluation); over 10-20 orbits of a lightly damped oscillator
that grows to about 1e-12 relative (measured: 2e-12 on the along-track coordinate of Table 2's case),
and 1e-10 leaves two orders of margin while any error in the equations (a wrong sign, a missing term,
a dropped compensation) moves the states by far more.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ionshepherd.errors import InputError
from ionshepherd.orbit import compiled as C
from ionshepherd.orbit.atmosphere import ConstantAtmosphere, ExponentialAtmosphere
from ionshepherd.orbit.control import BinomialInPlane, BinomialOutOfPlane, LqrInPlane
from ionshepherd.orbit.kepler import ReferenceOrbit
from ionshepherd.orbit.pair import Controller, PairModel
from ionshepherd.orbit.relative import BallisticBody
from ionshepherd.orbit.simulate import SimulationSettings, simulate

pytestmark = pytest.mark.skipif(not C.HAVE_NUMBA, reason="numba is not installed (the 'fast' extra)")

RE = 6371e3  # seed 000's Earth radius
REL = 1e-10  # see the module docstring


def _pair(altitude_m=340e3, e=0.0, area=42.6, atmosphere=None, **kw):
    orbit = ReferenceOrbit(RE + altitude_m, e, math.pi / 2, 0.3 if e else 0.0)
    return PairModel(orbit, BallisticBody(500.0, area, 2.3), BallisticBody(1575.0, 7.34, 2.3),
                     atmosphere or ExponentialAtmosphere(), earth_radius_m=RE, **kw)


CASES = {
    # seed 000 Table 2, row 1: law (7), compensation on, started at twice the steady amplitude
    "table2": (_pair(), Controller(out_of_plane=BinomialOutOfPlane(0.009138)), dict(initial_offset_m=(0, 0, 0.0944))),
    # the in-plane binomial law with thrust limits that bite, a limited compensation thruster and plates
    "xyz_saturated": (_pair(compensator_area_m2=20.0, compensation_max_thrust_N=0.02),
                      Controller(out_of_plane=BinomialOutOfPlane(0.009), in_plane=BinomialInPlane(0.004),
                                 max_force_N=(2e-3, 2e-3, 1e-3)),
                      dict(initial_offset_m=(0.5, -1.0, 0.3))),
    "lqr": (_pair(), Controller(out_of_plane=BinomialOutOfPlane(0.009), in_plane=LqrInPlane(1.15e-3)),
            dict(initial_offset_m=(0.2, 0.5, -0.1), initial_velocity_m_s=(1e-4, 0.0, 0.0))),
    "zero_order_hold": (_pair(), Controller(out_of_plane=BinomialOutOfPlane(0.009138), update_interval_s=30.0),
                        dict(initial_offset_m=(0, 0, 0.05))),
    "eccentric_vacuum": (_pair(600e3, e=0.02, atmosphere=ConstantAtmosphere(0.0)),
                         Controller(out_of_plane=BinomialOutOfPlane(0.01), in_plane=BinomialInPlane(0.003)),
                         dict(initial_offset_m=(1.0, 2.0, 0.5), initial_true_anomaly_rad=0.7)),
}


#: Cases whose right-hand side is smooth: the two paths take the same steps.  In the others (a control
#: law that saturates, an eccentric orbit whose step sizes sit near an accept/reject boundary), one
#: rounding difference in the error norm can flip one decision, after which each path takes its own
#: steps and they agree to the integrator's accuracy, not to rounding: both are checked against a
#: tight-tolerance run instead.
SMOOTH = ("table2", "lqr", "zero_order_hold")


@pytest.mark.parametrize("name", list(CASES))
def test_compiled_takes_the_same_steps_and_gives_the_same_states(name):
    model, ctl, kw = CASES[name]
    st = SimulationSettings(duration_s=(8 if name != "zero_order_hold" else 2) * model.orbit.period_s, **kw)
    assert C.eligible(model, ctl, st)
    py = simulate(model, ctl, st, compiled=False)
    cc = simulate(model, ctl, st, compiled=True)
    np.testing.assert_array_equal(cc.times_s, py.times_s)
    scale = np.max(np.abs(py.states[:, :3]))
    if name in SMOOTH:
        assert cc.nfev == py.nfev  # the same steps (and the same rejected ones)
        np.testing.assert_allclose(cc.states[:, :3], py.states[:, :3], rtol=0, atol=REL * scale)
        np.testing.assert_allclose(cc.control_impulse_Ns, py.control_impulse_Ns, rtol=REL, atol=1e-14)
        np.testing.assert_allclose(cc.compensation_impulse_Ns, py.compensation_impulse_Ns, rtol=REL)
        return
    tight = SimulationSettings(duration_s=st.duration_s, rtol=1e-12, atol=1e-13, **kw)
    ref = simulate(model, ctl, tight, compiled=False)
    err_py = np.max(np.abs(py.states[:, :3] - ref.states[:, :3]))
    err_cc = np.max(np.abs(cc.states[:, :3] - ref.states[:, :3]))
    # rtol 1e-9 over 8 orbits: a global error of a few 1e-7 of the motion (measured 1.9e-7 and 2.5e-7);
    # the compiled path must be as accurate as the Python one, within a factor 3
    assert err_py < 1e-6 * scale and err_cc < max(3 * err_py, 1e-6 * scale)


def test_the_default_and_the_switches(monkeypatch):
    model, ctl, kw = CASES["table2"]
    st = SimulationSettings(duration_s=2 * model.orbit.period_s, **kw)
    py = simulate(model, ctl, st, compiled=False)
    monkeypatch.setenv("IONSHEPHERD_COMPILED", "0")
    off = simulate(model, ctl, st)  # the environment turns the default off: the Python path, bit for bit
    np.testing.assert_array_equal(off.states, py.states)
    monkeypatch.setenv("IONSHEPHERD_COMPILED", "1")
    on = simulate(model, ctl, st)  # the default with numba: the compiled path
    np.testing.assert_array_equal(on.states, simulate(model, ctl, st, compiled=True).states)
    assert on.nfev == py.nfev
    monkeypatch.setattr(C, "HAVE_NUMBA", False)
    with pytest.raises(InputError, match="numba is not installed"):
        simulate(model, ctl, st, compiled=True)


def test_cases_it_does_not_cover_run_in_python():
    model, ctl, kw = CASES["table2"]
    boxed = SimulationSettings(duration_s=model.orbit.period_s, box_half_size_m=(10, 10, 10), **kw)
    assert not C.eligible(model, ctl, boxed)  # events: solve_ivp's event location
    np.testing.assert_array_equal(simulate(model, ctl, boxed, compiled=True).states,
                                  simulate(model, ctl, boxed, compiled=False).states)
    other_air = _pair(atmosphere=lambda h: 1e-11)
    assert not C.eligible(other_air, ctl, SimulationSettings(duration_s=100.0))


@pytest.mark.parametrize("name", list(CASES))
def test_the_compiled_samples_equal_the_numpy_evaluation(name):
    """The forces and disturbance that simulate() reports on its samples, compiled (evaluate_samples)
    against PairDynamics.evaluate on numpy arrays, at the same states.  Both evaluate the same kernels;
    they differ only in libm's rounding (numpy's vectorised exp/sin/cos against the scalar ones): 1e-13
    of each series' scale leaves a thousand times that and catches any term computed differently."""
    from ionshepherd.orbit.dynamics import PairDynamics

    model, ctl, kw = CASES[name]
    st = SimulationSettings(duration_s=2 * model.orbit.period_s, **kw)
    run = simulate(model, ctl, st, compiled=False)
    Y = np.column_stack([run.states, run.true_anomaly_rad])
    core = PairDynamics(model, ctl)
    held = run.control_force_N if ctl.update_interval_s > 0 else None
    F, Fc, dist = C.evaluate_samples(C.CompiledPair(core), Y, held)
    h = None if held is None else (held[:, 0], held[:, 1], held[:, 2])
    _, F_np, Fc_np, dist_np, _ = core.evaluate(*Y.T, held=h)
    for got, want in ((F, np.column_stack(np.broadcast_arrays(*F_np))), (Fc, np.broadcast_to(Fc_np, Fc.shape)),
                      (dist, np.column_stack(np.broadcast_arrays(*dist_np)))):
        want = np.broadcast_to(want, got.shape)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-13 * max(np.max(np.abs(want)), 1e-300))
    assert np.ptp(F[:, 2]) > 0  # the control varies along the run (not a constant compared with itself)
    if name != "eccentric_vacuum":
        assert np.ptp(dist[:, 2]) > 0
