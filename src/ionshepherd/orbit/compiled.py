"""The relative-motion simulation in compiled code: the same kernels and SciPy's DOP853, through numba.

numba is optional (the ``fast`` extra).  With it, :func:`ionshepherd.orbit.simulate.simulate`
integrates each segment here: the right-hand side is :class:`~ionshepherd.orbit.dynamics.PairDynamics`'s,
built from the *same* kernel functions of :mod:`ionshepherd.orbit.relative`, :mod:`ionshepherd.orbit.control`
and :mod:`ionshepherd.orbit.kepler` (compiled as they are: :func:`_jit` re-binds their globals to the
compiled versions, nothing is rewritten), and the integrator is SciPy's ``DOP853`` written out once
more: its tableau (``scipy.integrate._ivp.dop853_coefficients``), its initial step
(``select_initial_step``), its error norm and step-size control (``RungeKutta._step_impl``), its
dense output for ``t_eval``.  It therefore makes the same steps as ``solve_ivp`` (the same number of
evaluations; the states agree to rounding, about 1e-13 relative).  Without numba, or for a case the
compiled path does not cover (a beam force that follows the position, an atmosphere that is neither
the exponential table nor constant, events), ``solve_ivp`` runs the Python right-hand side, with the
same numbers, slower.  ``IONSHEPHERD_COMPILED=0`` in the environment turns the compiled path off.

Compiled functions are cached on disk (``cache=True``): the first run compiles (a few seconds), the
next ones load.
"""

from __future__ import annotations

import math
import os

import numpy as np

try:  # pragma: no cover - depends on the install
    import numba

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - depends on the install
    numba = None
    HAVE_NUMBA = False

from .._jit import njit_cached
from . import control, dynamics, kepler, relative
from .atmosphere import ConstantAtmosphere, ExponentialAtmosphere

__all__ = ["HAVE_NUMBA", "enabled", "eligible", "CompiledPair", "integrate_segment", "evaluate_samples", "make_dop853"]


def enabled() -> bool:
    """numba is installed and ``IONSHEPHERD_COMPILED`` is not ``0``."""
    return HAVE_NUMBA and os.environ.get("IONSHEPHERD_COMPILED", "1") != "0"


def _jit(fn, qualname: str | None = None, *, inline: bool = False, **compiled):
    """``fn`` compiled by numba, its calls to other kernels re-bound to their compiled versions.

    ``qualname`` names a second compilation of the same function with other kernels (its own cache);
    the cache key follows every kernel below (:func:`ionshepherd._jit.njit_cached`).
    """
    return njit_cached(fn, qualname, inline=inline, **compiled)


if HAVE_NUMBA:  # the kernels, compiled as they are
    _air = _jit(relative.air_velocity)
    _drag = _jit(relative.drag_force)
    _relacc = _jit(relative.relative_acceleration)
    _rates = _jit(kepler.reference_rates)
    _law7 = _jit(control.binomial_acceleration_z)
    _binxy = _jit(control.binomial_acceleration_xy)
    _lqrxy = _jit(control.lqr_acceleration_xy)
    _comp = _jit(dynamics.compensation_y, compensation_force=_jit(control.compensation_force),
                 usage_rule=_jit(control.usage_rule))

    from scipy.integrate._ivp import dop853_coefficients as _dop

    _NS = _dop.N_STAGES
    _A = np.ascontiguousarray(_dop.A[:_NS, :_NS])
    _B = np.ascontiguousarray(_dop.B)
    _C = np.ascontiguousarray(_dop.C[:_NS])
    _E3 = np.ascontiguousarray(_dop.E3)
    _E5 = np.ascontiguousarray(_dop.E5)
    _D = np.ascontiguousarray(_dop.D)
    _AX = np.ascontiguousarray(_dop.A[_NS + 1:])
    _CX = np.ascontiguousarray(_dop.C[_NS + 1:])
    _NEXT = _dop.N_STAGES_EXTENDED
    _POW = _dop.INTERPOLATOR_POWER

# the parameter vector of the compiled right-hand side (indices)
(_E, _P, _NP, _SQ, _MU, _ARGP, _CI, _SI, _WE, _RE, _MS, _MD, _BS, _BD, _BAC, _FBX, _FBY, _FBZ, _FMX, _FMY,
 _FMZ, _XN, _YN, _ZN, _COMP, _CMAX, _OOP, _W0, _INPLANE, _WIN, _K00, _K01, _K02, _K03, _K10, _K11, _K12, _K13,
 _LX, _LY, _LZ, _HELD, _HX, _HY, _HZ, _NPAR) = range(46)


def eligible(model, controller, settings) -> bool:
    """Whether the compiled path covers this case (see the module docstring)."""
    fld = model.beam_force_field
    if fld is not None and fld.follows_position:
        return False
    if not isinstance(model.atmosphere, (ExponentialAtmosphere, ConstantAtmosphere)):
        return False
    if settings.method != "DOP853" or settings.box_half_size_m is not None or settings.beam_half_angle_rad is not None:
        return False
    return controller.in_plane is None or isinstance(controller.in_plane, (control.BinomialInPlane, control.LqrInPlane))


class CompiledPair:
    """The compiled right-hand side's parameters for one :class:`~ionshepherd.orbit.dynamics.PairDynamics`."""

    def __init__(self, core: "dynamics.PairDynamics"):
        m, ctl = core.model, core.controller
        p = np.zeros(_NPAR)
        p[_E], p[_P], p[_NP], p[_SQ], p[_MU], p[_ARGP] = core.e, core.p, core.n_p, core.sq, core.mu, core.argp
        p[_CI], p[_SI], p[_WE], p[_RE] = core.ci, core.si, core.we, core.Re
        p[_MS], p[_MD], p[_BS], p[_BD], p[_BAC] = core.ms, core.md, core.bs, core.bd, core.bac
        p[_FBX:_FBZ + 1] = core.Fb
        p[_FMX:_FMZ + 1] = core.Fm
        p[_XN:_ZN + 1] = core.Ln
        p[_COMP] = 1.0 if m.compensation else 0.0
        p[_CMAX] = m.compensation_max_thrust_N
        if ctl.out_of_plane is not None:
            p[_OOP], p[_W0] = 1.0, ctl.out_of_plane.omega0_rad_s
        if isinstance(ctl.in_plane, control.BinomialInPlane):
            p[_INPLANE], p[_WIN] = 1.0, ctl.in_plane.omega0_rad_s
        elif isinstance(ctl.in_plane, control.LqrInPlane):
            p[_INPLANE] = 2.0
            p[_K00:_K13 + 1] = np.asarray(ctl.in_plane.gain, dtype=float).ravel()
        p[_LX:_LZ + 1] = ctl.max_force_N
        self.params = p
        atm = m.atmosphere
        if isinstance(atm, ExponentialAtmosphere):
            t = np.asarray(atm.table, dtype=float)
            self.h0, self.rho0, self.H = t[:, 0] * 1e3, t[:, 1].copy(), t[:, 2] * 1e3
        else:  # constant: one layer of infinite scale height
            self.h0, self.rho0, self.H = np.zeros(1), np.array([float(atm.density)]), np.array([math.inf])

    def with_held(self, held) -> np.ndarray:
        p = self.params.copy()
        if held is not None:
            p[_HELD] = 1.0
            p[_HX], p[_HY], p[_HZ] = held
        return p


def _sat(v, lim):
    return -lim if v < -lim else (lim if v > lim else v)


def _density(h, h0, rho0, H):
    """The exponential table (:func:`ionshepherd.orbit.atmosphere.density_function`'s formula); NaN below 0 m."""
    if not h >= 0.0:
        return math.nan
    lo, hi = 0, h0.size  # np.searchsorted(h0, h, side="right") - 1, as a bisection without its overhead
    while lo < hi:
        mid = (lo + hi) // 2
        if h0[mid] <= h:
            lo = mid + 1
        else:
            hi = mid
    i = lo - 1
    return rho0[i] * math.exp(-(h - h0[i]) / H[i])


def _evaluate(x, y, z, vx, vy, vz, nu, p, h0, rho0, H, held, hx, hy, hz):
    """:meth:`PairDynamics.evaluate <ionshepherd.orbit.dynamics.PairDynamics.evaluate>` on floats, from the
    compiled kernels: (a_x, a_y, a_z, omega, F_x, F_y, F_z, F_c,y, a_D,x, a_D,y, a_D,z); the control force
    is (hx, hy, hz) when ``held`` (zero-order hold), the feedback law otherwise."""
    r, rd, w, wd, k = _rates(p[_P], p[_E], p[_NP], p[_SQ], p[_MU], math.cos(nu), math.sin(nu))
    th = p[_ARGP] + nu
    cth, sth = math.cos(th), math.sin(th)
    ci, si, we, Re = p[_CI], p[_SI], p[_WE], p[_RE]
    vsx, vsy, vsz = _air(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, r, rd, w, cth, sth, ci, si, we)
    rho_s = _density(r - Re, h0, rho0, H)
    Dsx, Dsy, Dsz = _drag(rho_s, p[_BS], vsx, vsy, vsz)
    vdx, vdy, vdz = _air(x, y, z, vx, vy, vz, r, rd, w, cth, sth, ci, si, we)
    rx = r + x
    Ddx, Ddy, Ddz = _drag(_density((rx * rx + y * y + z * z) ** 0.5 - Re, h0, rho0, H), p[_BD], vdx, vdy, vdz)
    md, ms = p[_MD], p[_MS]
    Fcy = 0.0
    if p[_COMP] > 0:
        xn, yn, zn = p[_XN], p[_YN], p[_ZN]
        vnx, vny, vnz = _air(xn, yn, zn, 0.0, 0.0, 0.0, r, rd, w, cth, sth, ci, si, we)
        rn = r + xn
        Dnx, Dny, Dnz = _drag(_density((rn * rn + yn * yn + zn * zn) ** 0.5 - Re, h0, rho0, H), p[_BD], vnx, vny, vnz)
        Dpx, Dpy, Dpz = _drag(rho_s, p[_BAC], vsx, vsy, vsz)
        Fcy = _comp(p[_FMY], p[_FBY], Dsy, Dpy, Dny, ms, md, p[_CMAX])
    if held:
        Fx, Fy, Fz = hx, hy, hz
    else:
        ux = uy = uz = 0.0
        dx, dy = x - p[_XN], y - p[_YN]
        if p[_INPLANE] == 1.0:
            ux, uy = _binxy(x, y, vx, vy, dx, dy, w, wd, k, p[_WIN])
        elif p[_INPLANE] == 2.0:
            K = p[_K00:_K13 + 1].reshape(2, 4)
            ux, uy = _lqrxy(dx, dy, vx, vy, K)
        if p[_OOP] > 0:
            uz = _law7(z - p[_ZN], vz, k, p[_W0])
        Fx, Fy, Fz = -ms * ux, -ms * uy, -ms * uz
        if p[_LX] != math.inf:
            Fx = _sat(Fx, p[_LX])
        if p[_LY] != math.inf:
            Fy = _sat(Fy, p[_LY])
        if p[_LZ] != math.inf:
            Fz = _sat(Fz, p[_LZ])
    ax, ay, az = _relacc(x, y, z, vx, vy, vz, w, wd, k,
                         (p[_FBX] + Ddx) / md - (p[_FMX] + Dsx + Fx) / ms,
                         (p[_FBY] + Ddy) / md - (p[_FMY] + Dsy + Fcy + Fy) / ms,
                         (p[_FBZ] + Ddz) / md - (p[_FMZ] + Dsz + Fz) / ms)
    return ax, ay, az, w, Fx, Fy, Fz, Fcy, Ddx / md - Dsx / ms, Ddy / md - Dsy / ms, Ddz / md - Dsz / ms


def _rhs(t, s, p, h0, rho0, H, out):
    """The right-hand side [v, a, omega] of one state ``s`` into ``out`` (:func:`_evaluate`)."""
    vx, vy, vz = s[3], s[4], s[5]
    ax, ay, az, w, _, _, _, _, _, _, _ = _evaluate(s[0], s[1], s[2], vx, vy, vz, s[6], p, h0, rho0, H,
                                                   p[_HELD] > 0, p[_HX], p[_HY], p[_HZ])
    out[0], out[1], out[2], out[3], out[4], out[5], out[6] = vx, vy, vz, ax, ay, az, w


def _samples(Y, p, h0, rho0, H, held, out):
    """:func:`_evaluate` at every state of ``Y`` (N, 7) into ``out`` (N, 7): F_x, F_y, F_z, F_c,y and a_D;
    ``held`` (N, 3) is the held control force of each sample, or (0, 3) for the feedback law."""
    use_held = held.shape[0] > 0
    for m in range(Y.shape[0]):
        hx = hy = hz = 0.0
        if use_held:
            hx, hy, hz = held[m, 0], held[m, 1], held[m, 2]
        r = _evaluate(Y[m, 0], Y[m, 1], Y[m, 2], Y[m, 3], Y[m, 4], Y[m, 5], Y[m, 6], p, h0, rho0, H,
                      use_held, hx, hy, hz)
        out[m, 0], out[m, 1], out[m, 2], out[m, 3] = r[4], r[5], r[6], r[7]
        out[m, 4], out[m, 5], out[m, 6] = r[8], r[9], r[10]




def _rms(x):
    return math.sqrt(np.sum(x * x)) / math.sqrt(x.size)


def _dense(F, y_old, x, out):
    """SciPy's ``Dop853DenseOutput`` at the step fraction ``x``: the interpolant of the step into ``out``."""
    for i in range(y_old.size):  # element by element, in SciPy's order (no temporary array per call)
        yy = 0.0
        for q in range(_POW):
            yy += F[_POW - 1 - q, i]
            if q % 2 == 0:
                yy *= x
            else:
                yy *= 1 - x
        out[i] = yy + y_old[i]


def _brentq(j, xa, xb, args, F, y_old, t_old, h, ytmp, gtmp):
    """SciPy's ``brentq`` (scipy/optimize/Zeros/brentq.c, xtol = rtol = 4 eps, 100 iterations) on event ``j``
    along the dense output, as ``solve_ivp``'s ``solve_event_equation``."""
    xtol = 4.0 * 2.220446049250313e-16
    rtol = xtol
    xpre, xcur = xa, xb
    xblk = fblk = spre = scur = 0.0
    _dense(F, y_old, (xpre - t_old) / h, ytmp)
    _events(xpre, ytmp, args, gtmp)
    fpre = gtmp[j]
    _dense(F, y_old, (xcur - t_old) / h, ytmp)
    _events(xcur, ytmp, args, gtmp)
    fcur = gtmp[j]
    if fpre == 0:
        return xpre
    if fcur == 0:
        return xcur
    for _ in range(100):
        if fpre != 0 and fcur != 0 and (fpre < 0) != (fcur < 0):
            xblk = xpre
            fblk = fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre = xcur
            xcur = xblk
            xblk = xpre
            fpre = fcur
            fcur = fblk
            fblk = fpre
        delta = (xtol + rtol * abs(xcur)) / 2
        sbis = (xblk - xcur) / 2
        if fcur == 0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - delta):
                spre = scur
                scur = stry
            else:
                spre = sbis
                scur = sbis
        else:
            spre = sbis
            scur = sbis
        xpre = xcur
        fpre = fcur
        if abs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0 else -delta
        _dense(F, y_old, (xcur - t_old) / h, ytmp)
        _events(xcur, ytmp, args, gtmp)
        fcur = gtmp[j]
    return xcur


def _dop853(args, t0, y0, t1, rtol, atol, t_eval, ev_dir, ev_use):
    """SciPy's DOP853 (``solve_ivp(method="DOP853", t_eval=..., events=...)``) on ``_rhs``, from t0 to t1.

    ``_rhs(t, y, args, out)`` and ``_events(t, y, args, g)`` are the names :func:`make_dop853` binds;
    ``atol`` per component; events ``j`` with ``ev_use[j]`` are terminal with direction ``ev_dir[j]``
    (found as ``solve_ivp`` finds them: a sign change over a step, then SciPy's Brent root on the
    dense output).  Returns (states at t_eval (len(t_eval), n), number of them filled, nfev, status,
    t_end, y_end, event): status 0 finished, 1 an event (index ``event``) stopped it at t_end, -1 the
    step became too small, -2 a non-finite state.
    """
    n = y0.size
    nev = ev_use.size
    K = np.empty((_NEXT, n))
    f = np.empty(n)
    fy = np.empty(n)
    ys = np.empty((t_eval.size, n))
    y = y0.copy()
    y_new = np.empty(n)
    y_old = np.empty(n)
    ytmp = np.empty(n)
    F = np.empty((_POW, n))
    g = np.empty(max(nev, 1))
    g_new = np.empty(max(nev, 1))
    gtmp = np.empty(max(nev, 1))
    any_event = False
    for j in range(nev):
        any_event = any_event or ev_use[j]
    t = t0
    _rhs(t, y, args, f)
    nfev = 1
    if any_event:
        _events(t, y, args, g)
    # select_initial_step (scipy.integrate._ivp.common)
    interval = abs(t1 - t0)
    scale = atol + np.abs(y) * rtol
    d0 = _rms(y / scale)
    d1 = _rms(f / scale)
    hh = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    hh = min(hh, interval)
    y1 = y + hh * f
    _rhs(t + hh, y1, args, fy)
    nfev += 1
    d2 = _rms((fy - f) / scale) / hh
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, hh * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    h_abs = min(100 * hh, h1, interval)
    i_eval = 0
    exponent = -1.0 / 8.0
    while True:
        min_step = 10 * abs(np.nextafter(t, math.inf) - t)
        if h_abs < min_step:
            h_abs = min_step
        accepted = False
        rejected = False
        while not accepted:
            if h_abs < min_step:
                return ys, i_eval, nfev, -1, t, y, -1
            h = h_abs
            t_new = t + h
            if t_new - t1 > 0:
                t_new = t1
            h = t_new - t
            h_abs = abs(h)
            # rk_step
            K[0] = f
            for s in range(1, _NS):  # y + h K[:s]^T A[s, :s], as SciPy's rk_step, without temporaries
                for i in range(n):
                    acc = 0.0
                    for q in range(s):
                        acc += K[q, i] * _A[s, q]
                    ytmp[i] = y[i] + acc * h
                _rhs(t + _C[s] * h, ytmp, args, K[s])
            for i in range(n):
                acc = 0.0
                for q in range(_NS):
                    acc += K[q, i] * _B[q]
                y_new[i] = y[i] + h * acc
            _rhs(t + h, y_new, args, K[_NS])
            nfev += _NS
            e5 = 0.0  # np.linalg.norm(err5)**2 and err3's, as SciPy computes them
            e3 = 0.0
            for i in range(n):
                sc = atol[i] + max(abs(y[i]), abs(y_new[i])) * rtol
                a5 = 0.0
                a3 = 0.0
                for q in range(_NS + 1):
                    a5 += K[q, i] * _E5[q]
                    a3 += K[q, i] * _E3[q]
                a5 /= sc
                a3 /= sc
                e5 += a5 * a5
                e3 += a3 * a3
            if e5 == 0 and e3 == 0:
                err = 0.0
            else:
                err = abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * n)
            if err < 1:
                factor = 10.0 if err == 0 else min(10.0, 0.9 * err ** exponent)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                accepted = True
            else:
                h_abs *= max(0.2, 0.9 * err ** exponent)
                rejected = True
        for i in range(n):
            if not math.isfinite(y_new[i]):
                return ys, i_eval, nfev, -2, t, y, -1
        t_old = t
        t = t_new
        y_old[:] = y
        y[:] = y_new
        f[:] = K[_NS]
        dense = False
        hit = -1
        if any_event:  # find_active_events, then handle_events with all events terminal
            _events(t, y, args, g_new)
            t_hit = t
            for j in range(nev):
                if not ev_use[j]:
                    continue
                up = g[j] <= 0 and g_new[j] >= 0
                down = g[j] >= 0 and g_new[j] <= 0
                if (up and ev_dir[j] > 0) or (down and ev_dir[j] < 0) or ((up or down) and ev_dir[j] == 0):
                    if not dense:
                        _stages(t_old, h, y_old, y, f, K, F, args, ytmp)
                        nfev += _NEXT - _NS - 1
                        dense = True
                    root = _brentq(j, t_old, t, args, F, y_old, t_old, h, ytmp, gtmp)
                    if hit < 0 or root < t_hit:
                        hit, t_hit = j, root
            for j in range(nev):
                g[j] = g_new[j]
            if hit >= 0:
                t = t_hit
                _dense(F, y_old, (t - t_old) / h, y)
        # t_eval points in (t_old, t]: the dense output (three more stages)
        j = i_eval
        while j < t_eval.size and t_eval[j] <= t:
            j += 1
        if j > i_eval:
            if not dense:
                _stages(t_old, h, y_old, y, f, K, F, args, ytmp)
                nfev += _NEXT - _NS - 1
                dense = True
            for m in range(i_eval, j):
                _dense(F, y_old, (t_eval[m] - t_old) / h, ys[m])
            i_eval = j
        if hit >= 0:
            return ys, i_eval, nfev, 1, t, y, hit
        if t - t1 >= 0:
            return ys, i_eval, nfev, 0, t, y, -1


def _stages(t_old, h, y_old, y, f, K, F, args, ytmp):
    """The dense output's three extra stages and its coefficients F (SciPy's ``DOP853._dense_output_impl``)."""
    n = y.size
    for s in range(_NS + 1, _NEXT):
        for i in range(n):
            acc = 0.0
            for q in range(s):
                acc += K[q, i] * _AX[s - _NS - 1, q]
            ytmp[i] = y_old[i] + acc * h
        _rhs(t_old + _CX[s - _NS - 1] * h, ytmp, args, K[s])
    delta = y - y_old
    F[0] = delta
    F[1] = h * K[0] - delta
    F[2] = 2 * delta - h * (f + K[0])
    F[3:] = h * np.dot(_D, K)  # BLAS, as SciPy: loops would be 2 ms faster in 50 orbits but not bit-equal


def _pair_rhs(t, s, args, out):
    _rhs(t, s, args[0], args[1], args[2], args[3], out)


def _no_events(t, y, args, g):
    pass


_events = _no_events  # the event values of _dop853 and _brentq (the name make_dop853 re-binds)


def make_dop853(rhs, events, name: str):
    """SciPy's DOP853 compiled on the right-hand side ``rhs(t, y, args, out)`` and the event values
    ``events(t, y, args, g)`` (compiled functions): the one integrator of the project, re-bound (as
    :func:`_jit` re-binds kernels) for each right-hand side, cached under ``name``."""
    stages = _jit(_stages, _rhs=rhs, qualname=f"_stages_{name}")
    brent = _jit(_brentq, _events=events, _dense=_dense, qualname=f"_brentq_{name}")
    return _jit(_dop853, _rhs=rhs, _events=events, _rms=_rms, _dense=_dense, _stages=stages, _brentq=brent,
                qualname=f"_dop853_{name}")


if HAVE_NUMBA:
    _sat = _jit(_sat)
    _density = _jit(_density)
    _rms = _jit(_rms)
    _dense = _jit(_dense)
    _evaluate = _jit(_evaluate, inline=True, _rates=_rates, _air=_air, _drag=_drag, _relacc=_relacc, _law7=_law7,
                     _binxy=_binxy, _lqrxy=_lqrxy, _comp=_comp, _density=_density, _sat=_sat)
    _rhs = _jit(_rhs, _evaluate=_evaluate)
    _samples = _jit(_samples, _evaluate=_evaluate)
    _pair_rhs = _jit(_pair_rhs, _rhs=_rhs)
    _no_events = _jit(_no_events)
    _pair_dop853 = make_dop853(_pair_rhs, _no_events, "pair")


def _peak_distance2(ys):
    """The largest x^2 + y^2 + z^2 over the rows of ``ys`` (0 for none)."""
    peak = 0.0
    for m in range(ys.shape[0]):
        d2 = ys[m, 0] * ys[m, 0] + ys[m, 1] * ys[m, 1] + ys[m, 2] * ys[m, 2]
        if d2 > peak:
            peak = d2
    return peak


if HAVE_NUMBA:
    _peak_distance2 = _jit(_peak_distance2)


class _Solution:
    """The part of ``solve_ivp``'s result the simulator reads, and the largest |L|^2 over its samples."""

    def __init__(self, t, y, nfev, status, peak_distance2_m2=0.0):
        self.t, self.y, self.nfev, self.status = t, y, nfev, status
        self.peak_distance2_m2 = peak_distance2_m2
        self.message = {0: "The solver successfully reached the end of the integration interval.",
                        -1: "Required step size is less than spacing between numbers.",
                        -2: "The state became non-finite."}[status]
        self.t_events, self.y_events = [], []


def integrate_segment(pair: CompiledPair, held, a: float, b: float, state: np.ndarray, t_eval: np.ndarray,
                      rtol: float, atol: float) -> _Solution:
    """One segment from ``a`` to ``b`` (``solve_ivp``'s result, compiled; ``t_eval`` as solve_ivp's)."""
    t_eval = np.ascontiguousarray(t_eval, dtype=float)
    y0 = np.ascontiguousarray(state, dtype=float)
    try:
        ys, _, nfev, status, _, _, _ = _pair_dop853((pair.with_held(held), pair.h0, pair.rho0, pair.H), float(a), y0,
                                                    float(b), float(rtol), np.full(y0.size, float(atol)), t_eval,
                                                    np.zeros(0), np.zeros(0, dtype=np.bool_))
    except ZeroDivisionError:  # the state overflowed (compiled code raises where numpy gives inf)
        return _Solution(t_eval[:0], np.empty((len(state), 0)), 0, -2)
    if status != 0:
        return _Solution(t_eval[:0], np.empty((len(state), 0)), int(nfev), int(status))
    return _Solution(t_eval, ys.T, int(nfev), int(status), float(_peak_distance2(ys)))


def evaluate_samples(pair: CompiledPair, states: np.ndarray, held: np.ndarray | None = None):
    """The control force (N, 3), compensation force F_c,y (N,) and disturbance a_D (N, 3) at the states
    (N, 7) of a run: :meth:`PairDynamics.evaluate <ionshepherd.orbit.dynamics.PairDynamics.evaluate>`
    on arrays, compiled (the same kernels; it agrees with the numpy path to rounding).  ``held`` (N, 3)
    is the held control force of each sample under zero-order hold."""
    Y = np.ascontiguousarray(states, dtype=float)
    h = np.zeros((0, 3)) if held is None else np.ascontiguousarray(held, dtype=float)
    out = np.empty((Y.shape[0], 7))
    _samples(Y, pair.params, pair.h0, pair.rho0, pair.H, h, out)
    return out[:, 0:3], out[:, 3], out[:, 4:7]
