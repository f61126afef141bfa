"""Exact shadowing (conical plume): each facet's image in the projection plane is clipped against the
images of the facets in front of it, and the lit polygon is integrated in closed form."""

from __future__ import annotations

import time

import numpy as np
import shapely

__all__ = ["exact_shadowing"]


def _clip_halfplane(coords: np.ndarray, c: np.ndarray) -> np.ndarray | None:
    """Part of the convex polygon ``coords`` (K, 2) where ``c0 x + c1 y + c2 > 0``."""
    s = coords @ c[:2] + c[2]
    out = []
    K = len(coords)
    for i in range(K):
        p, q = coords[i], coords[(i + 1) % K]
        sp, sq = s[i], s[(i + 1) % K]
        if sp > 0:
            out.append(p)
        if (sp > 0) != (sq > 0):
            t = sp / (sp - sq)
            out.append(p + t * (q - p))
    return np.array(out) if len(out) >= 3 else None


def _exact_shadowing(P, target, cand, integrand, f, facet_F, facet_T, facet_N, lit_frac, diag):
    t0 = time.perf_counter()
    idx = np.flatnonzero(cand)
    tri = P[target.faces[idx]]
    xy = f * tri[..., :2] / tri[..., 2:3]
    s2 = ((xy[:, 1, 0] - xy[:, 0, 0]) * (xy[:, 2, 1] - xy[:, 0, 1])
          - (xy[:, 2, 0] - xy[:, 0, 0]) * (xy[:, 1, 1] - xy[:, 0, 1]))
    scale = float(np.max(np.abs(xy))) if len(xy) else 1.0
    keep = np.abs(s2) > 1e-14 * scale * scale  # edge-on slivers catch nothing
    idx, tri, xy, s2 = idx[keep], tri[keep], xy[keep], s2[keep]
    n_c = len(idx)
    polys = shapely.polygons(np.concatenate([xy, xy[:, :1]], axis=1))
    # inverse depth 1/z = q0 x + q1 y + q2 on each facet's plane (n.p = d): linear in the plane position
    nrm = integrand.normals[idx]
    d = np.einsum("ij,ij->i", nrm, tri[:, 0])
    q = np.stack([nrm[:, 0] / (f * d), nrm[:, 1] / (f * d), nrm[:, 2] / d], axis=1)
    tree = shapely.STRtree(polys)
    ii, jj = tree.query(polys, predicate="intersects")
    m = ii != jj
    ii, jj = ii[m], jj[m]
    diag["candidate_pairs"] = int(len(ii))
    occ: dict[int, list] = {}
    if len(ii):
        inter = shapely.intersection(polys[ii], polys[jj])
        area = shapely.area(inter)
        big = area > 1e-13 * np.abs(s2[ii]) + 1e-28 * scale * scale
        ii, jj, inter = ii[big], jj[big], inter[big]
        diag["overlapping_pairs"] = int(len(ii))
        qmag = np.abs(q).max(axis=1)
        for a_, b_, g in zip(ii, jj, inter):
            # b occludes a where 1/z_b > 1/z_a, i.e. (q_b - q_a).(x, y, 1) > 0
            c = q[b_] - q[a_]
            coords = np.asarray(shapely.get_exterior_ring(g).coords)[:-1] if isinstance(g, shapely.Polygon) else None
            if coords is None:  # a degenerate intersection (collection): use its polygonal part
                parts = [p for p in shapely.get_parts(g) if isinstance(p, shapely.Polygon)]
                if not parts:
                    continue
                coords = np.asarray(max(parts, key=lambda p: p.area).exterior.coords)[:-1]
            tol = 1e-12 * max(qmag[a_], qmag[b_])
            s = coords @ c[:2] + c[2]
            if np.all(np.abs(s) <= tol):  # coplanar overlap: the lower index is taken as in front
                piece = g if b_ < a_ else None
            elif np.all(s >= -tol):
                piece = g
            elif np.all(s <= tol):
                piece = None
            else:
                cc = _clip_halfplane(coords, c)
                piece = shapely.Polygon(cc) if cc is not None else None
            if piece is not None and not piece.is_empty:
                occ.setdefault(int(a_), []).append(piece)
    diag["occluded_facets"] = len(occ)
    free = np.ones(n_c, dtype=bool)
    free[list(occ)] = False
    # unoccluded facets: whole-triangle integrals, vectorised
    Ff, Nf, Tf = integrand(tri[free], idx[free])
    facet_F[idx[free]] = Ff
    facet_N[idx[free]] = Nf
    facet_T[idx[free]] = Tf
    lit_frac[idx[free]] = 1.0
    face_area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    # occluded facets: lit polygon = image minus the union of what is in front, integrated edge by edge
    for a_, pieces in occ.items():
        lit = shapely.difference(polys[a_], shapely.union_all(pieces))
        face = int(idx[a_])
        if lit.is_empty or lit.area <= 0:
            continue
        Fi, Ni, Ti, A = _lit_polygon_force(lit, face, tri[a_], integrand, f)
        facet_F[face], facet_N[face], facet_T[face] = Fi, Ni, Ti
        lit_frac[face] = A / face_area[a_]  # share of the facet's own (not projected) area
    diag["time_shadowing_s"] = time.perf_counter() - t0


def _lit_polygon_force(lit, face, tri3, integrand, f):
    """Force of the lit polygon of one facet (exact projected integrals), via a triangulation lifted to the facet."""
    polys = [p for p in shapely.get_parts(lit) if isinstance(p, shapely.Polygon) and p.area > 0]
    if not polys:
        return np.zeros(3), 0.0, np.zeros(3), 0.0
    tris2 = []
    for p in polys:
        for t in shapely.get_parts(shapely.constrained_delaunay_triangles(p)):
            c = np.asarray(t.exterior.coords)[:3]
            tris2.append(c)
    if not tris2:
        return np.zeros(3), 0.0, np.zeros(3), 0.0
    xy = np.array(tris2)  # (M, 3, 2) in the plane
    nrm = integrand.normals[face]
    d = float(nrm @ tri3[0])
    rays = np.concatenate([xy, np.full(xy.shape[:2] + (1,), f)], axis=2)
    s = d / np.einsum("j,mkj->mk", nrm, rays)
    pts = s[..., None] * rays  # the sub-triangles lifted back onto the facet's plane
    Fm, Nm, Tm = integrand(pts, np.full(len(pts), face))
    area = 0.5 * np.linalg.norm(np.cross(pts[:, 1] - pts[:, 0], pts[:, 2] - pts[:, 0]), axis=1).sum()
    return Fm.sum(0), float(Nm.sum()), Tm.sum(0), float(area)


exact_shadowing = _exact_shadowing
