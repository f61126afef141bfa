"""The beam force over attitude: a table of the force per unit thrust against the beam direction in the body frame.

In the conical plume every elementary force passes through the cone apex (seed 001, text before
eq. 8), and rotating the target about the beam axis rotates the force with it (the plume is axially
symmetric).  So, with the beam aimed at the target's centre of mass from a distance ``d``, the force
*in the body frame* depends only on the beam direction in the body frame ``u_b`` and on ``d``:

    F_b = T * G(u_b, d),

``T`` the beam's momentum flux (its thrust), ``G`` dimensionless.  The torque about the centre of
mass follows from the identity tau = F x B (:mod:`ionshepherd.beam.force`), B = d u_b, so in the body
frame tau_b = T * G(u_b, d) x (d u_b).  :func:`build_force_table` tabulates G on a regular grid of the
polar angle and azimuth of u_b and a few distances, with :func:`ionshepherd.beam.force.beam_force_batch`
(the exact contour method), and :class:`ForceTable` interpolates it by a tensor cubic spline (a
periodic bicubic B-spline on the sphere doubled to a torus, a cubic spline in d: C2 and O(h^4), see
:func:`spline_coefficients`; until issue 16 bilinear, whose slope jumps at every node made a tumbling
campaign's integrator crawl).  The attitude dynamics of a campaign then cost a table look-up per
evaluation instead of a contour.  :class:`ForceTableSpec` is a table checked but not yet built (what a scenario reader makes).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ...errors import InputError
from ...frames import basis_from_direction

__all__ = ["ForceTable", "ForceTableSpec", "build_force_table", "constant_force_table", "spline_coefficients"]


@dataclass(frozen=True, eq=False)
class ForceTable:
    """Beam force per unit beam thrust, in the body frame, against the beam direction in the body frame.

    Attributes
    ----------
    polar_rad : ndarray (n_t,)
        Polar angles of u_b from body +z, 0 ... pi (both included), evenly spaced.
    azimuth_rad : ndarray (n_p,)
        Azimuths of u_b about body +z from +x, 0 ... 2 pi (2 pi excluded), evenly spaced.
    distances_m : ndarray (n_d,)
        Distances from the cone apex to the centre of mass, m, increasing.
    force_per_thrust : ndarray (n_d, n_t, n_p, 3)
        G(u_b, d): body-frame force over the beam's momentum flux (dimensionless).
    name : str
        Label (the target's name).
    """

    polar_rad: np.ndarray
    azimuth_rad: np.ndarray
    distances_m: np.ndarray
    force_per_thrust: np.ndarray
    name: str = "target"

    def __post_init__(self):
        G = np.asarray(self.force_per_thrust, dtype=float)
        nd, nt, npz = len(self.distances_m), len(self.polar_rad), len(self.azimuth_rad)
        if G.shape != (nd, nt, npz, 3):
            raise InputError("force_per_thrust", f"has shape {G.shape}", f"({nd}, {nt}, {npz}, 3)")
        object.__setattr__(self, "_d", [float(d) for d in self.distances_m])
        object.__setattr__(self, "_dt", float(math.pi / (nt - 1)))
        object.__setattr__(self, "_dp", float(2 * math.pi / npz))

    @cached_property
    def _coef(self) -> np.ndarray:
        """The spline's coefficients (:func:`spline_coefficients`; computed on first use)."""
        return spline_coefficients(self.force_per_thrust, self.distances_m)

    @cached_property
    def _rows(self) -> list:
        """:attr:`_coef` as nested lists (the Python path's float arithmetic; computed on first use)."""
        return self._coef.tolist()

    # --- vectorised -----------------------------------------------------------------------
    def lookup(self, u_body, distance_m) -> np.ndarray:
        """G at unit vectors ``u_body`` (N, 3) and distances (N,) or a scalar; returns (N, 3).

        The tensor cubic spline of :func:`lookup1_kernel`, vectorised (agrees with :meth:`lookup1` to rounding).
        """
        u = np.atleast_2d(np.asarray(u_body, dtype=float))
        u = u / np.linalg.norm(u, axis=1, keepdims=True)
        d = np.broadcast_to(np.asarray(distance_m, dtype=float), (len(u),))
        coef = self._coef
        _, nq, nth, npz, _ = coef.shape
        th = np.arccos(np.clip(u[:, 2], -1.0, 1.0)) / self._dt
        ph = np.mod(np.arctan2(u[:, 1], u[:, 0]), 2 * math.pi) / self._dp
        tf, pf = np.floor(th), np.floor(ph)
        wt, wp = _bspline_weights(th - tf), _bspline_weights(ph - pf)  # (N, 4) each
        ii = (tf.astype(int)[:, None] - 1 + np.arange(4)) % nth
        jj = (pf.astype(int)[:, None] - 1 + np.arange(4)) % npz
        D = np.asarray(self.distances_m, dtype=float)
        if len(D) > 1:
            m = np.clip(np.searchsorted(D, d, side="right") - 1, 0, len(D) - 2)
            x = np.clip(d, D[0], D[-1]) - D[m]
        else:
            m, x = np.zeros(len(u), dtype=int), np.zeros(len(u))
        out = np.zeros((len(u), 3))
        for q in range(nq):
            c = coef[m[:, None, None], q, ii[:, :, None], jj[:, None, :]]  # (N, 4, 4, 3)
            out += x[:, None] ** q * np.einsum("na,nb,nabc->nc", wt, wp, c)
        return out

    # --- scalar fast path (the resolved model's right-hand side) ---------------------------
    @cached_property
    def _coef_c(self) -> np.ndarray:
        """:attr:`_coef` as a C-contiguous float64 array (the compiled kernel's argument)."""
        return np.ascontiguousarray(self._coef, dtype=np.float64)

    @cached_property
    def _d_array(self) -> np.ndarray:
        return np.asarray(self._d, dtype=np.float64)

    def lookup1(self, ux: float, uy: float, uz: float, d: float) -> tuple[float, float, float]:
        """G at one unit vector (ux, uy, uz) and distance d; pure-float arithmetic, same formula as :meth:`lookup`.

        :func:`lookup1_kernel`, compiled by numba when it is installed (the same function, bit for bit, about
        16 times faster from Python: the detumbling and attitude loops call it at every evaluation), else
        in Python (``IONSHEPHERD_COMPILED=0`` too).
        """
        fn = self.__dict__.get("_lookup1")
        if fn is None:
            fn = self._bind_lookup1()
        return fn(ux, uy, uz, d)

    def _bind_lookup1(self):
        """:meth:`lookup1`'s kernel with this table's arrays bound (once: the loops call it millions of times)."""
        kernel = _compiled_lookup1()
        if kernel is not None:
            c, da, dt, dp = self._coef_c, self._d_array, self._dt, self._dp

            def fn(ux, uy, uz, d):
                return kernel(float(ux), float(uy), float(uz), float(d), c, da, dt, dp)
        else:
            rows, dd, dt, dp = self._rows, self._d, self._dt, self._dp

            def fn(ux, uy, uz, d):
                return lookup1_kernel(ux, uy, uz, d, rows, dd, dt, dp)
        self.__dict__["_lookup1"] = fn
        return fn

    def __getstate__(self):  # the bound kernel is a closure: rebuilt after unpickling
        state = dict(self.__dict__)
        state.pop("_lookup1", None)
        return state

    def sphere_average_along_beam(self, distance_m: float) -> float:
        """Mean of G . u_b over all beam directions (uniform on the sphere): an isotropic tumbler's efficiency."""
        t = np.linspace(0, math.pi, 181)
        p = np.linspace(0, 2 * math.pi, 360, endpoint=False)
        T, P = np.meshgrid(t, p, indexing="ij")
        u = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1).reshape(-1, 3)
        g = np.sum(self.lookup(u, distance_m) * u, axis=1).reshape(T.shape)
        w = np.sin(t)[:, None] * np.ones_like(P)
        return float(np.sum(g * w) / np.sum(w))


def _check_table_grid(target, distances_m, step_deg: float) -> np.ndarray:
    """Validate a table's step and distances (cheap: nothing is computed); returns the sorted distances."""
    if not (0 < step_deg <= 30) or abs(180.0 / step_deg - round(180.0 / step_deg)) > 1e-9:
        raise InputError("force_table_step_deg", f"got {step_deg!r}", "a step in (0, 30] deg that divides 180")
    D = np.sort(np.atleast_1d(np.asarray(distances_m, dtype=float)))
    if not np.all(np.isfinite(D)) or np.any(D <= 0):
        raise InputError("force_table_distances_m", f"got {D.tolist()}", "positive distances in m")
    reach = target.extent_m if hasattr(target, "extent_m") else 0.0
    if D[0] <= reach:
        raise InputError("force_table_distances_m", f"{D[0]:g} m is inside the target's extent ({reach:g} m)",
                         "distances larger than the target's largest half-size")
    return D


@dataclass(frozen=True, eq=False)
class ForceTableSpec:
    """What :func:`build_force_table` needs, checked but not yet computed (a scenario reader makes these).

    The table itself (thousands of contour integrals: 18 s for a compound bus) is built by
    :meth:`build` the first time a campaign needs it, once per spec.
    """

    target: object
    plume: object
    distances_m: tuple
    step_deg: float = 5.0
    contour: str = "convex"

    def __post_init__(self):
        D = _check_table_grid(self.target, self.distances_m, self.step_deg)
        object.__setattr__(self, "distances_m", tuple(float(d) for d in D))

    @property
    def name(self) -> str:
        return getattr(self.target, "name", "target")

    def build(self) -> ForceTable:
        """The table (computed on the first call, then cached)."""
        t = self.__dict__.get("_table")
        if t is None:
            t = build_force_table(self.target, self.plume, self.distances_m, step_deg=self.step_deg,
                                  contour=self.contour)
            object.__setattr__(self, "_table", t)
        return t


def build_force_table(target, plume, distances_m, *, step_deg: float = 5.0, contour: str = "convex") -> ForceTable:
    """Tabulate G(u_b, d) = F_b / T for a target in a conical plume (see the module docstring).

    Parameters
    ----------
    target : ionshepherd.beam.targets.Target
    plume : ionshepherd.beam.plume.Plume
        Conical plume; only its shape matters (the force is divided by ``plume.momentum_flux_N``).
    distances_m : sequence of float
        Distances from the apex to the centre of mass, m (the target must lie in front of the apex).
    step_deg : float
        Grid step of the polar angle and azimuth, deg (default 5; 180/step must be an integer).
    contour : {"convex", "concave", "silhouette"}
        Contour kind passed to :func:`ionshepherd.beam.force.beam_force_batch` ("convex" is exact for
        convex targets and vectorised).
    """
    from . import beam_force_batch

    D = _check_table_grid(target, distances_m, step_deg)
    nt = int(round(180.0 / step_deg)) + 1
    npz = int(round(360.0 / step_deg))
    t = np.linspace(0.0, math.pi, nt)
    p = np.arange(npz) * (2 * math.pi / npz)
    T, P = np.meshgrid(t, p, indexing="ij")
    u = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1).reshape(-1, 3)
    R = basis_from_direction(u)  # body -> thruster (rows: thruster axes in body coordinates)
    G = np.empty((len(D), nt, npz, 3))
    for k, d in enumerate(D):
        B = np.tile([0.0, 0.0, float(d)], (len(u), 1))
        res = beam_force_batch(target, B, R, plume, contour=contour)
        Fb = np.einsum("pji,pj->pi", R, res.force_N) / plume.momentum_flux_N
        G[k] = Fb.reshape(nt, npz, 3)
    return ForceTable(t, p, D, G, getattr(target, "name", "target"))


def constant_force_table(efficiency: float) -> ForceTable:
    """A table with G = efficiency * u_b everywhere (a target that takes the same share in any attitude)."""
    t = np.linspace(0.0, math.pi, 37)
    p = np.arange(72) * (2 * math.pi / 72)
    T, P = np.meshgrid(t, p, indexing="ij")
    u = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1)
    return ForceTable(t, p, np.array([1.0]), efficiency * u[None], "constant")


_COMPILED_LOOKUP1: list = []


def _compiled_lookup1():
    """:func:`lookup1_kernel` compiled by numba (``cache=True``; on first use), or None without numba or
    with ``IONSHEPHERD_COMPILED=0`` (read at the first call of the process).  The campaign's compiled
    right-hand side compiles the same function."""
    if _COMPILED_LOOKUP1:  # decided once a process (the two give the same bits)
        return _COMPILED_LOOKUP1[0]
    if os.environ.get("IONSHEPHERD_COMPILED", "1") == "0":
        _COMPILED_LOOKUP1.append(None)
    else:
        try:
            import numba  # noqa: F401
        except ImportError:  # pragma: no cover - depends on the install
            _COMPILED_LOOKUP1.append(None)
        else:
            from ..._jit import njit_cached

            _COMPILED_LOOKUP1.append(njit_cached(lookup1_kernel, _bisect_right=njit_cached(_bisect_right)))
    return _COMPILED_LOOKUP1[0]


def _bisect_right(a, x) -> int:
    """``bisect.bisect_right(a, x)`` written out (the compiled path has no bisect module)."""
    lo, hi = 0, len(a)
    while lo < hi:
        mid = (lo + hi) // 2
        if x < a[mid]:
            hi = mid
        else:
            lo = mid + 1
    return lo


def _periodic_bspline_coefficients(f: np.ndarray, axis: int) -> np.ndarray:
    """Coefficients c of the periodic cubic B-spline through the samples ``f`` along ``axis``.

    The spline s(x) = sum_i c_i B(x - i) (B the centred cubic B-spline on a unit grid) takes the
    node values (c_{i-1} + 4 c_i + c_{i+1}) / 6 = f_i: a circulant system, solved exactly by the
    discrete Fourier transform (its eigenvalues (4 + 2 cos(2 pi m / N)) / 6 >= 1/3, well conditioned).
    """
    n = f.shape[axis]
    lam = (4.0 + 2.0 * np.cos(2.0 * np.pi * np.arange(n) / n)) / 6.0
    shape = [1] * f.ndim
    shape[axis] = n
    return np.real(np.fft.ifft(np.fft.fft(f, axis=axis) / lam.reshape(shape), axis=axis))


def _distance_polynomials(D: np.ndarray) -> np.ndarray:
    """Cardinal functions of the cubic spline through the distance nodes, as polynomials on each interval.

    Returns W (n_int, 4, n_d): on interval m (D[m] <= d <= D[m+1]; one interval for a single node),
    the weight of node k is sum_q W[m, q, k] (d - D[m])^q.  Not-a-knot cubic spline (SciPy's
    ``CubicSpline``): the straight line through 2 nodes, the parabola through 3, C2 beyond.
    """
    nd = len(D)
    if nd == 1:
        W = np.zeros((1, 4, 1))
        W[0, 0, 0] = 1.0
        return W
    from scipy.interpolate import CubicSpline

    c = CubicSpline(D, np.eye(nd), bc_type="not-a-knot").c  # (4, nd-1, nd), highest power first
    return np.ascontiguousarray(np.transpose(c[::-1], (1, 0, 2)))


def spline_coefficients(force_per_thrust: np.ndarray, distances_m) -> np.ndarray:
    """The interpolation coefficients of a table: (n_int, n_q, 2 (n_t - 1), n_p, 3), see :func:`lookup1_kernel`.

    The table G(theta_i, phi_j, d_k) is first extended to the torus theta in [0, 2 pi) by the sphere's
    own symmetry (the double Fourier sphere: the direction at polar angle 2 pi - theta, azimuth
    phi + pi, is the one at (theta, phi)), so that theta is periodic like phi and a path through a
    pole is a straight line through it; each distance's plane is then the periodic bicubic B-spline
    of that torus (C2, interpolating, error O(h^4): de Boor, *A Practical Guide to Splines*, ch. V,
    5/384 h^4 max |f^(4)| in one variable).  Along d the cardinal cubic spline polynomials of
    :func:`_distance_polynomials` combine the planes into n_q = min(4, n_d) coefficients per interval.
    """
    G = np.asarray(force_per_thrust, dtype=float)
    nd, nt, npz, _ = G.shape
    half = npz // 2
    lower = G[:, nt - 2:0:-1][:, :, (np.arange(npz) + half) % npz]  # theta = (nt .. 2 nt - 3) dt
    torus = np.concatenate([G, lower], axis=1)
    B = _periodic_bspline_coefficients(_periodic_bspline_coefficients(torus, 1), 2)
    W = _distance_polynomials(np.asarray(distances_m, dtype=float))
    nq = min(4, nd)
    return np.ascontiguousarray(np.einsum("mqk,ktpc->mqtpc", W[:, :nq], B))


def _bspline_weights(t: np.ndarray) -> np.ndarray:
    """The four uniform cubic B-spline weights at the fractions ``t`` in [0, 1) of a grid step, (N, 4) (rows sum to 1)."""
    s = 1.0 - t
    return np.stack([s * s * s / 6.0, (3.0 * t * t * t - 6.0 * t * t + 4.0) / 6.0,
                     (-3.0 * t * t * t + 3.0 * t * t + 3.0 * t + 1.0) / 6.0, t * t * t / 6.0], axis=-1)


def lookup1_kernel(ux, uy, uz, d, rows, D, dt, dp):
    """The table's interpolation at one beam direction and distance (the kernel of :meth:`ForceTable.lookup1`).

    ``rows[m][q][i][j][c]`` (nested lists, or the array of :func:`spline_coefficients` in compiled code)
    holds, on distance interval m (nodes ``D``, m; d clamped to [D[0], D[-1]]), the coefficient of
    (d - D[m])^q of the periodic bicubic B-spline in (polar, azimuth) on the grid steps ``dt``, ``dp``
    (rad), the polar angle extended to 2 pi by the sphere's symmetry.  The result is the tensor cubic
    spline of the table: it takes the node values, is twice continuously differentiable in both angles
    and in d, and is O(h^4) accurate; the formula of :meth:`ForceTable.lookup` on floats.  Returns
    (G_x, G_y, G_z).
    """
    n = math.sqrt(ux * ux + uy * uy + uz * uz)
    ux, uy, uz = ux / n, uy / n, uz / n
    nq = len(rows[0])
    nth = len(rows[0][0])
    npz = len(rows[0][0][0])
    th = math.acos(max(-1.0, min(1.0, uz))) / dt
    ph = math.atan2(uy, ux) % (2 * math.pi) / dp
    tf = math.floor(th)
    pf = math.floor(ph)
    # the uniform cubic B-spline weights of the four nearest coefficients (they sum to 1)
    t = th - tf
    s = 1.0 - t
    wt = (s * s * s / 6.0, (3.0 * t * t * t - 6.0 * t * t + 4.0) / 6.0,
          (-3.0 * t * t * t + 3.0 * t * t + 3.0 * t + 1.0) / 6.0, t * t * t / 6.0)
    t = ph - pf
    s = 1.0 - t
    wp = (s * s * s / 6.0, (3.0 * t * t * t - 6.0 * t * t + 4.0) / 6.0,
          (-3.0 * t * t * t + 3.0 * t * t + 3.0 * t + 1.0) / 6.0, t * t * t / 6.0)
    i0 = int(tf) - 1 + nth
    j0 = int(pf) - 1 + npz
    m = 0
    x = 0.0
    if len(D) > 1:
        m = min(max(_bisect_right(D, d) - 1, 0), len(D) - 2)
        x = min(max(d, D[0]), D[len(D) - 1]) - D[m]
    plane = rows[m]
    g0 = 0.0
    g1 = 0.0
    g2 = 0.0
    xq = 1.0
    for q in range(nq):
        cq = plane[q]
        h0 = 0.0
        h1 = 0.0
        h2 = 0.0
        for a in range(4):
            row = cq[(i0 + a) % nth]
            e0 = 0.0
            e1 = 0.0
            e2 = 0.0
            for b in range(4):
                c = row[(j0 + b) % npz]
                w = wp[b]
                e0 += w * c[0]
                e1 += w * c[1]
                e2 += w * c[2]
            h0 += wt[a] * e0
            h1 += wt[a] * e1
            h2 += wt[a] * e2
        g0 += xq * h0
        g1 += xq * h1
        g2 += xq * h2
        xq *= x
    return g0, g1, g2
