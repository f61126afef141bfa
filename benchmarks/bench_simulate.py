"""Issue 6's speed target for the relative-motion simulator: simulated orbits per second of wall time.

Case: seed 000's Table 2, row 1 (h = 340 km, S_s = 42.6 m^2, control (7) with Omega0 = 0.009138 1/s,
compensation on), started at twice the steady amplitude, default output sampling (400 per orbit) and
post-processing (forces, impulses, amplitudes).  A tight-tolerance run (rtol 1e-12) measured in the same
run is the reference; for each tolerance we report the largest |z - z_ref| over the run and the wall time,
and the figure of merit is the throughput at the loosest tolerance whose z error is <= 1e-6 m
(target: >= 50 orbits/s).
"""

from __future__ import annotations

import math
import time

import numpy as np

from ionshepherd.orbit import compiled as _compiled
from ionshepherd.orbit.atmosphere import ExponentialAtmosphere
from ionshepherd.orbit.control import BinomialOutOfPlane
from ionshepherd.orbit.kepler import ReferenceOrbit
from ionshepherd.orbit.pair import Controller, PairModel
from ionshepherd.orbit.relative import BallisticBody
from ionshepherd.orbit.simulate import SimulationSettings, simulate

Z_ACCURACY_M = 1e-6
TARGET_ORBITS_PER_S = 50.0


def _case():
    orbit = ReferenceOrbit.circular(340e3, 6371e3)
    model = PairModel(orbit, BallisticBody(500.0, 42.6, 2.3), BallisticBody(1575.0, 7.34, 2.3),
                      ExponentialAtmosphere(), earth_radius_m=6371e3)
    ctl = Controller(out_of_plane=BinomialOutOfPlane(10 / (0.2 * orbit.period_s)), name="binomial")
    return model, ctl, orbit.period_s


def run(quick: bool = False) -> dict:
    model, ctl, P = _case()
    orbits = 10 if quick else 50
    z0 = 2 * 0.0472

    def go(rtol, atol, compiled=None):
        return simulate(model, ctl, SimulationSettings(duration_s=orbits * P, initial_offset_m=(0, 0, z0),
                                                       rtol=rtol, atol=atol), compiled=compiled)

    out_compiled = compiled_against_python(go, orbits)

    ref = go(1e-12, 1e-14)
    rows = []
    for rtol in (1e-5, 1e-6, 1e-7, 1e-8, 1e-9):
        atol = rtol * 1e-3
        best, res = math.inf, None
        for _ in range(1 if quick else 3):
            t0 = time.perf_counter()
            res = go(rtol, atol)
            best = min(best, time.perf_counter() - t0)
        err = float(np.max(np.abs(res.states[:, 2] - ref.states[:, 2])))
        rows.append({"rtol": rtol, "atol": atol, "z_error_m": err, "wall_s": best, "orbits_per_s": orbits / best,
                     "nfev_per_orbit": res.nfev / orbits,
                     "impulse_per_orbit_error": float(abs(res.last_orbit_impulse_Ns[2] / ref.last_orbit_impulse_Ns[2] - 1))})
    ok = [r for r in rows if r["z_error_m"] <= Z_ACCURACY_M]
    chosen = ok[0] if ok else rows[-1]
    for r in rows:
        print(f"  rtol {r['rtol']:.0e}: z error {r['z_error_m']:.2e} m, {r['orbits_per_s']:.0f} orbits/s "
              f"({r['nfev_per_orbit']:.0f} evaluations/orbit), I_P error {r['impulse_per_orbit_error']:.1e}")
    print(f"  at z error <= {Z_ACCURACY_M:g} m: rtol {chosen['rtol']:.0e}, {chosen['orbits_per_s']:.0f} orbits/s "
          f"(target >= {TARGET_ORBITS_PER_S:g})")
    return {"orbits": orbits, "tolerances": rows, "chosen_rtol": chosen["rtol"], **out_compiled,
            "orbits_per_s_at_1um": chosen["orbits_per_s"], "z_error_m": chosen["z_error_m"],
            "target_orbits_per_s": TARGET_ORBITS_PER_S, "meets_target": chosen["orbits_per_s"] >= TARGET_ORBITS_PER_S
            and chosen["z_error_m"] <= Z_ACCURACY_M}


def compiled_against_python(go, orbits: int) -> dict:
    """The default tolerance (rtol 1e-9), solve_ivp on the Python right-hand side against the compiled
    path (numba: the same kernels, SciPy's DOP853), in this process: times, ratio, steps, agreement."""
    if not _compiled.HAVE_NUMBA:
        print("  compiled path: numba is not installed")
        return {"compiled": None}
    go(1e-9, 1e-10, True)  # compile, or load the cache
    best = {}
    for name, flag, repeats in (("python", False, 3), ("compiled", True, 15)):  # best of: 30 ms runs are cheap
        t = math.inf
        for _ in range(repeats):
            t0 = time.perf_counter()
            res = go(1e-9, 1e-10, flag)
            t = min(t, time.perf_counter() - t0)
        best[name] = (t, res)
    (tp, rp), (tc, rc) = best["python"], best["compiled"]
    diff = float(np.max(np.abs(rc.states[:, :3] - rp.states[:, :3])))
    print(f"  rtol 1e-9, {orbits} orbits: solve_ivp + Python {tp * 1e3:.0f} ms, compiled {tc * 1e3:.1f} ms "
          f"({tp / tc:.0f}x), evaluations {rp.nfev} / {rc.nfev}, largest position difference {diff:.1e} m")
    return {"python_ms": tp * 1e3, "compiled_ms": tc * 1e3, "compiled_speedup": tp / tc, "nfev_python": rp.nfev,
            "nfev_compiled": rc.nfev, "compiled_position_difference_m": diff}


if __name__ == "__main__":  # pragma: no cover
    run()
