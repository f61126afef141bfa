"""The integrand of the surface method: force, number flux and torque of lit sub-triangles.

``quadrature="exact"`` (conical plume): the force on a sub-triangle is the force on its central
projection (seed 001, text before eq. 8), integrated in closed form with :mod:`..contour`'s edge
integrals.  ``"gauss"``: seed 001's eq. 1 at the 7 points of a degree-5 Dunavant rule, with the
plume's 3-D density and velocity (:meth:`Plume.fields_at_points`).  Both add the diffuse re-emission
of the accommodated ions (the package docstring).
"""

from __future__ import annotations

import math

import numpy as np

from ...plume import Plume
from .. import contour as _contour
from .geometry import streamline_coordinates

__all__ = ["Integrand"]

# Dunavant's degree-5 rule on a triangle (7 points): barycentric coordinates and weights (sum 1).
_A1, _B1 = 0.059715871789770, 0.470142064105115
_A2, _B2 = 0.797426985353087, 0.101286507323456
_GAUSS_BARY = np.array([
    [1 / 3, 1 / 3, 1 / 3],
    [_A1, _B1, _B1], [_B1, _A1, _B1], [_B1, _B1, _A1],
    [_A2, _B2, _B2], [_B2, _A2, _B2], [_B2, _B2, _A2],
])
_GAUSS_W = np.array([0.225] + [0.132394152788506] * 3 + [0.125939180544827] * 3)


class Integrand:
    """Force, number flux and torque of sub-triangles assumed fully lit."""

    def __init__(self, plume: Plume, f: float, B: np.ndarray, quadrature: str, rc_plane, truncate: bool,
                 alpha: float, eps: float, normals: np.ndarray):
        self.plume, self.f, self.B, self.quadrature = plume, f, B, quadrature
        self.truncate = truncate
        self.rc = rc_plane
        N, a = plume.plane_constants(f)
        self.k = plume.ion_mass_kg * plume.velocity_m_s**2 * N
        self.a = a
        self.re = alpha * (2.0 / 3.0) * math.sqrt(eps) if alpha > 0 else 0.0
        self.normals = normals  # (F, 3) thruster-frame unit outward normals

    def __call__(self, tri: np.ndarray, owner: np.ndarray):
        """Returns (force (N,3), number flux (N,), torque (N,3)) of each sub-triangle."""
        if len(tri) == 0:
            z = np.zeros((0, 3))
            return z, np.zeros(0), z
        if self.quadrature == "exact":
            return self._exact(tri, owner)
        return self._gauss(tri, owner)

    def _exact(self, tri, owner):
        f, plume = self.f, self.plume
        xy = f * tri[..., :2] / tri[..., 2:3]  # (N, 3, 2) central projection (eq. 8)
        P = xy.reshape(-1, 2)
        Q = xy[:, [1, 2, 0]].reshape(-1, 2)
        iz, ix, iy = _contour.edge_integrals(P, Q, self.a, self.rc)
        per = 3 if self.rc is None else 9
        iz, ix, iy = (v.reshape(-1, per).sum(axis=1) for v in (iz, ix, iy))
        s2 = ((xy[:, 1, 0] - xy[:, 0, 0]) * (xy[:, 2, 1] - xy[:, 0, 1])
              - (xy[:, 2, 0] - xy[:, 0, 0]) * (xy[:, 1, 1] - xy[:, 0, 1]))
        sgn = np.sign(s2)
        F = self.k * np.stack([ix / f, iy / f, iz], axis=1) * sgn[:, None]
        Ndot = F[:, 2] / (plume.ion_mass_kg * plume.velocity_m_s)  # u_z = u0 everywhere (eq. 5)
        T = np.cross(-self.B, F)  # p x dF = 0 along every ray through the apex
        if self.re:
            izs = np.where(F[:, 2] > 0, F[:, 2], 1.0)
            cx, cy = F[:, 0] / izs * f, F[:, 1] / izs * f  # flux centroid on the plane
            speed = plume.velocity_m_s * np.sqrt(1.0 + (cx * cx + cy * cy) / (f * f))
            nrm = self.normals[owner]
            ray = np.stack([cx, cy, np.full_like(cx, f)], axis=1)
            side = np.sign(np.einsum("ij,ij->i", nrm, ray))
            nu_l = -side[:, None] * nrm
            Fr = -self.re * plume.ion_mass_kg * (speed * Ndot)[:, None] * nu_l
            d = np.einsum("ij,ij->i", nrm, tri[:, 0])
            s = d / np.einsum("ij,ij->i", nrm, ray)
            pc = s[:, None] * ray  # where the flux centroid's ray meets the facet
            F = F + Fr
            T = T + np.cross(pc - self.B, Fr)
        return F, Ndot, T

    def _gauss(self, tri, owner):
        plume = self.plume
        pts = np.einsum("qk,nkj->nqj", _GAUSS_BARY, tri)  # (N, 7, 3)
        area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
        flat = pts.reshape(-1, 3)
        n, U = plume.fields_at_points(flat)
        nrm = np.repeat(self.normals[owner], 7, axis=0)
        nu_u = np.einsum("ij,ij->i", nrm, U)
        flux = n * np.abs(nu_u)  # ions per m^2 per s; the lit side is the one facing U
        if self.truncate:
            XY = streamline_coordinates(flat, plume)
            flux = flux * (np.hypot(XY[:, 0], XY[:, 1]) <= plume.radius_m)
        w = (_GAUSS_W[None, :] * area[:, None]).reshape(-1)
        dN = flux * w
        dF = plume.ion_mass_kg * dN[:, None] * U
        if self.re:
            nu_l = -np.sign(nu_u)[:, None] * nrm
            dF = dF - self.re * plume.ion_mass_kg * (dN * np.linalg.norm(U, axis=1))[:, None] * nu_l
        dT = np.cross(flat - self.B, dF)
        Nn = len(tri)
        return dF.reshape(Nn, 7, 3).sum(1), dN.reshape(Nn, 7).sum(1), dT.reshape(Nn, 7, 3).sum(1)


_Integrand = Integrand
