"""The cases of a sweep: their parameter values, random streams, scenarios and batches.

Case ``i`` is grid point ``i // samples``, replicate ``i % samples``; its random numbers come from
its own stream, ``numpy.random.default_rng([seed, i])``, so a case gives the same numbers bit for
bit whether it runs alone, in any batch, on any worker, or after a resume.
"""

from __future__ import annotations

import copy
import math
from typing import Any, Iterable, Sequence

import numpy as np

from .keys import set_path
from .spec import Parameter, Sweep

__all__ = ["draw", "case_rng", "case_parameters", "case_scenario", "camera_noise_seed", "grid_index", "plan_batches"]


def draw(p: Parameter, rng: np.random.Generator) -> Any:
    """One draw of the random parameter ``p`` from ``rng``: a float, or a list for a vector parameter.

    normal: ``mean + std z``; uniform: ``low + (high - low) u``; lognormal: ``median exp(sigma z)``,
    with ``z`` standard normal and ``u`` uniform on [0, 1) (one number per component).
    """
    n = p.size()
    if p.distribution == "normal":
        z = rng.standard_normal(n)
        v = np.asarray(p.args["mean"]) + np.asarray(p.args["std"]) * z
    elif p.distribution == "uniform":
        u = rng.random(n)
        lo, hi = np.asarray(p.args["low"]), np.asarray(p.args["high"])
        v = lo + (hi - lo) * u
    else:
        z = rng.standard_normal(n)
        v = np.asarray(p.args["median"]) * np.exp(np.asarray(p.args["sigma"]) * z)
    v = np.broadcast_to(v, (n,))
    return float(v[0]) if n == 1 and not any(isinstance(a, list) for a in p.args.values()) else [float(x) for x in v]


def case_rng(sweep: Sweep, case_id: int) -> np.random.Generator:
    """The case's own random stream: ``default_rng([seed, case_id])``."""
    return np.random.default_rng([int(sweep.seed), int(case_id)])


def case_parameters(sweep: Sweep, case_ids: Iterable[int]) -> list[dict[str, Any]]:
    """The value of every parameter for each case (random draws included), in declaration order.

    For ``mode = "add"``/``"scale"`` the value is the draw (the offset or factor), not the result.
    """
    ids = np.asarray(list(case_ids), dtype=np.int64)
    if ids.size and (ids.min() < 0 or ids.max() >= sweep.n_cases):
        raise IndexError(f"case ids must be in [0, {sweep.n_cases})")
    g = ids // sweep.samples
    grid = sweep.grid
    if grid:
        idx = (np.unravel_index(g, sweep.grid_shape) if sweep.combine == "product"
               else tuple(g for _ in grid))
    out: list[dict[str, Any]] = []
    for row, cid in enumerate(ids):
        d: dict[str, Any] = {}
        rng = None
        gi = 0
        for p in sweep.parameters:
            if p.is_random:
                if rng is None:
                    rng = case_rng(sweep, cid)
                d[p.key] = draw(p, rng)
            else:
                d[p.key] = p.values[int(idx[gi][row])]
                gi += 1
        out.append(d)
    return out


def case_scenario(sweep: Sweep, values: dict[str, Any]) -> dict:
    """The base scenario with one case's parameter values applied (a new dict)."""
    d = copy.deepcopy(sweep.base)
    for p in sweep.parameters:
        set_path(d, p.path, copy.deepcopy(values[p.key]), p.mode, p.key)
    return d


def camera_noise_seed(sweep: Sweep, case_id: int) -> int:
    """Seed of a ``camera`` case's photo noise (its ``[render] seed``, unless the sweep varies that key).

    Drawn from the case's own stream ``default_rng([seed, case_id, 1])``.
    """
    return int(np.random.default_rng([int(sweep.seed), int(case_id), 1]).integers(2**31))


def grid_index(sweep: Sweep, ids: np.ndarray) -> tuple[np.ndarray, ...]:
    """Index of each case into each grid parameter's values (one array per grid parameter)."""
    g = ids // sweep.samples
    if sweep.combine == "product":
        return np.unravel_index(g, sweep.grid_shape)
    return tuple(g for _ in sweep.grid)


def plan_batches(ids: Sequence[int], batch_size: int, n_workers: int = 1) -> list[list[int]]:
    """Split case ids into batches of at most ``batch_size``, and at least ``4 n_workers`` batches
    when there are enough cases (so that the workers share the load)."""
    ids = list(ids)
    if not ids:
        return []
    size = max(1, min(int(batch_size), math.ceil(len(ids) / max(1, 4 * n_workers))))
    return [ids[i:i + size] for i in range(0, len(ids), size)]

