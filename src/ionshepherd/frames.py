"""Reference frames and rotations.

Seed 001 uses three right-handed frames (text before eq. 8):

* the thruster frame ``O_T x_T y_T z_T``: origin at the apex of the beam's imaginary cone, ``z_T``
  along the beam axis towards the target;
* the projection-plane frame ``O_p x_p y_p z_p``: origin where the beam axis pierces the projection
  plane at distance ``f`` from the apex, axes parallel to the thruster frame's;
* the target (body) frame ``O_M x_M y_M z_M``: origin at the target's centre of mass, axes along its
  principal central axes of inertia, oriented with respect to the thruster frame by the Krylov angles
  ``phi, theta, psi``.

A body point maps to the thruster frame as ``P_T = T P_M + B`` with ``B`` the centre of mass in the
thruster frame.  The seed prints ``T_MT = T_psi T_phi T_theta`` with

    T_psi   = [[ cos psi, sin psi, 0], [-sin psi, cos psi, 0], [0, 0, 1]]
    T_phi   = [[1, 0, 0], [0,  cos phi, sin phi], [0, -sin phi, cos phi]]
    T_theta = [[cos theta, 0, -sin theta], [0, 1, 0], [sin theta, 0, cos theta]]

Our reading (docs/validation.md): with that product no body axis of the example cylinder gives the
published ``|F_x| != |F_y|``; the same matrices multiplied in the opposite order,
``T_theta T_phi T_psi``, with the cylinder's axis along body ``x``, reproduce the published force.
That product is therefore the default convention (``"seed-example"``); the literal one is
``"printed"``.  Any other attitude can be given as an explicit body-to-thruster matrix.
"""

from __future__ import annotations

import numpy as np

from .errors import InputError

__all__ = [
    "KRYLOV_CONVENTIONS",
    "t_psi",
    "t_phi",
    "t_theta",
    "krylov_matrix",
    "krylov_matrices",
    "check_rotation_matrix",
    "basis_from_direction",
]

#: Names of the supported Krylov-angle conventions.
KRYLOV_CONVENTIONS = ("seed-example", "printed")


def t_psi(psi_rad: float) -> np.ndarray:
    """Seed 001's ``T_psi`` (rotation matrix as printed, about ``z``)."""
    c, s = np.cos(psi_rad), np.sin(psi_rad)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def t_phi(phi_rad: float) -> np.ndarray:
    """Seed 001's ``T_phi`` (rotation matrix as printed, about ``x``)."""
    c, s = np.cos(phi_rad), np.sin(phi_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


def t_theta(theta_rad: float) -> np.ndarray:
    """Seed 001's ``T_theta`` (rotation matrix as printed, about ``y``)."""
    c, s = np.cos(theta_rad), np.sin(theta_rad)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def krylov_matrix(
    phi_rad: float, theta_rad: float, psi_rad: float, convention: str = "seed-example"
) -> np.ndarray:
    """Body-to-thruster rotation matrix from the Krylov angles (seed 001, text before eq. 8).

    Parameters
    ----------
    phi_rad, theta_rad, psi_rad : float
        Krylov angles, rad.
    convention : {"seed-example", "printed"}
        ``"seed-example"`` (default): ``T = T_theta T_phi T_psi``, the product that reproduces the
        seed's numerical example; ``"printed"``: ``T = T_psi T_phi T_theta`` as printed.

    Returns
    -------
    numpy.ndarray, shape (3, 3)
        ``T`` such that ``P_T = T @ P_M + B``.
    """
    for name, v in (("phi", phi_rad), ("theta", theta_rad), ("psi", psi_rad)):
        if not np.isfinite(v):
            raise InputError(f"krylov {name}", f"got {v!r}", "a finite angle")
    if convention == "seed-example":
        return t_theta(theta_rad) @ t_phi(phi_rad) @ t_psi(psi_rad)
    if convention == "printed":
        return t_psi(psi_rad) @ t_phi(phi_rad) @ t_theta(theta_rad)
    raise InputError("rotation_convention", f"unknown convention {convention!r}", "'seed-example' or 'printed'")


def krylov_matrices(angles_rad: np.ndarray, convention: str = "seed-example") -> np.ndarray:
    """Vectorised :func:`krylov_matrix` for an array of shape (N, 3) of ``[phi, theta, psi]``; returns (N, 3, 3)."""
    a = np.asarray(angles_rad, dtype=float).reshape(-1, 3)
    if not np.all(np.isfinite(a)):
        raise InputError("krylov angles", "contain NaN or infinity", "finite angles")
    n = len(a)
    cph, sph = np.cos(a[:, 0]), np.sin(a[:, 0])
    cth, sth = np.cos(a[:, 1]), np.sin(a[:, 1])
    cps, sps = np.cos(a[:, 2]), np.sin(a[:, 2])
    z, o = np.zeros(n), np.ones(n)
    tps = np.stack([np.stack([cps, sps, z], -1), np.stack([-sps, cps, z], -1), np.stack([z, z, o], -1)], -2)
    tph = np.stack([np.stack([o, z, z], -1), np.stack([z, cph, sph], -1), np.stack([z, -sph, cph], -1)], -2)
    tth = np.stack([np.stack([cth, z, -sth], -1), np.stack([z, o, z], -1), np.stack([sth, z, cth], -1)], -2)
    if convention == "seed-example":
        return tth @ tph @ tps
    if convention == "printed":
        return tps @ tph @ tth
    raise InputError("rotation_convention", f"unknown convention {convention!r}", "'seed-example' or 'printed'")


def check_rotation_matrix(matrix, field: str = "rotation_matrix", tol: float = 1e-6) -> np.ndarray:
    """Validate a proper rotation matrix (orthonormal, determinant +1) and return it as an array.

    ``tol`` bounds ``|R^T R - I|`` and ``|det R - 1|``; 1e-6 admits matrices typed with six or seven
    significant digits while refusing a reflection, a scaling or a transposed-by-mistake shear.
    """
    try:
        r = np.asarray(matrix, dtype=float)
    except (TypeError, ValueError):
        raise InputError(field, "is not a 3x3 array of numbers", "a 3x3 body-to-thruster rotation matrix") from None
    if r.shape != (3, 3):
        raise InputError(field, f"has shape {r.shape}", "a 3x3 body-to-thruster rotation matrix")
    if not np.all(np.isfinite(r)):
        raise InputError(field, "contains NaN or infinity", "finite entries")
    if np.max(np.abs(r.T @ r - np.eye(3))) > tol or abs(np.linalg.det(r) - 1.0) > tol:
        raise InputError(field, "is not a rotation (needs R^T R = I and det R = +1)",
                         "an orthonormal right-handed matrix; re-orthonormalise it or use krylov_deg")
    return r


def basis_from_direction(direction) -> np.ndarray:
    """Rows of a right-handed orthonormal frame whose third axis is the unit vector of ``direction``.

    The first axis is the component of the coordinate axis x, or of y when ``direction`` is within
    25.8 deg of x (``|u_x| >= 0.9``), orthogonal to ``u``; the second completes the triad.  Returns
    ``R`` with ``R @ u = [0, 0, 1]``: vectors map as ``v_new = R v`` and ``v = R^T v_new``.

    This is the thruster frame of the relative-motion simulator and of the campaign, built from the
    debris' nominal position ``L_n`` in the orbital frame (z_T = L_n / |L_n|): for the seed's debris
    behind the shepherd (``L_n`` along -y) ``x_T = x`` (radial), ``y_T = z`` (orbit normal), ``z_T = -y``.

    Parameters
    ----------
    direction : array (3,) or (N, 3)
        Non-zero vector(s), any length.

    Returns
    -------
    ndarray (3, 3) or (N, 3, 3)
    """
    u = np.asarray(direction, dtype=float)
    single = u.ndim == 1
    u = np.atleast_2d(u)
    n = np.linalg.norm(u, axis=1, keepdims=True) if u.shape[-1] == 3 else None
    if u.ndim != 2 or u.shape[1] != 3 or not np.all(np.isfinite(u)) or not np.all(n > 0):
        raise InputError("direction", f"got {direction!r}", "non-zero finite vectors [x, y, z]")
    u = u / n
    ref = np.where(np.abs(u[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    x = ref - np.sum(ref * u, axis=1, keepdims=True) * u
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    R = np.stack([x, np.cross(u, x), u], axis=1)
    return R[0] if single else R
