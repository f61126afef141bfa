"""Evaluating a batch of cases: each case's scenario through the registry, one row per case.

A case's result is ``run_scenario(scenario, command).as_dict()`` of :mod:`ionshepherd.registry`
(what ``ionshepherd COMMAND FILE --json`` prints), with NaN and infinity as null; its outputs are
the dotted paths of the sweep into it.  A case that raises (a bad parameter combination, an
integration failure) is recorded with ``status = "error"`` and its message; the others go on.

A ``force`` sweep that varies only ``pose.position_m`` and ``pose.krylov_deg`` with the ``contour``
method goes through :func:`ionshepherd.beam.force.beam_force_batch` in chunks of :data:`POSE_CHUNK`
poses (with numba, one compiled loop over each chunk: projection, hull and the exact edge
integrals), and its columns are built straight from the arrays (the same column names and values as
the force command's result: ``force_N``, ``torque_Nm``, ``intercepted_fraction``,
``momentum_transfer_efficiency``, ``position_m``...).

The sweep never names a command module: tables come from ``COMMANDS[command].tables``, the base
force scenario of the fast path from ``COMMANDS["force"].read``.
"""

from __future__ import annotations

import copy
import difflib
import json
from typing import Any, Sequence

import numpy as np

from ..errors import IonShepherdError
from .cases import camera_noise_seed, case_parameters, case_rng, case_scenario, draw, grid_index
from .keys import finite_json, format_path, get_path, is_number, parse_key, to_python
from .spec import COMMANDS, Sweep
from .store import output_column, output_type, param_column

__all__ = ["check_base", "output_error", "evaluate_scenario", "evaluate_batch", "evaluate_batch_table", "rows_to_table", "STATUS_OK", "STATUS_ERROR"]

STATUS_OK, STATUS_ERROR = "ok", "error"


# --------------------------------------------------------------------------------------------------
# One scenario
# --------------------------------------------------------------------------------------------------
def evaluate_scenario(command: str, data: dict, source: str | None = None, **options) -> dict[str, Any]:
    """Run ``command`` on a parsed scenario and return its JSON-like result (what ``--json`` prints).

    Parameters
    ----------
    command : {"force", "budget", "simulate", "camera", "campaign"}
    data : dict
        Parsed scenario (TOML tables).
    source : str, optional
        The scenario's file name, for relative paths (mesh files) and error messages.
    **options
        Passed to :func:`ionshepherd.registry.run_scenario` (``noise_seed`` for ``camera``...).

    Raises
    ------
    IonShepherdError
        For an unknown command, and for a campaign that stops before its end altitude.
    """
    from ..registry import run_scenario

    if command not in COMMANDS:
        raise IonShepherdError(f"unknown command {command!r}; one of {', '.join(COMMANDS)}")
    res = run_scenario(data, command, source=source, **options)
    d = res.as_dict()
    if command == "campaign" and not getattr(res, "complete", d.get("complete", True)):
        raise IonShepherdError(f"campaign: stopped before the end altitude ({d.get('status')})")
    return finite_json(d)


# --------------------------------------------------------------------------------------------------
# The pose-only force path
# --------------------------------------------------------------------------------------------------
_BASE_CACHE: dict[str, Any] = {}

#: Poses per call of ``beam_force_batch`` in a pose-only force sweep (the attitude map's whole task:
#: 4.4 us a pose on the exact cylinder against 5.8 us in chunks of 1024, the per-call work amortised);
#: ``beam_force_batch`` bounds its own work arrays.  A chunk with a pose that fails (behind the apex,
#: in the near field) is split in halves until the failing poses stand alone.
POSE_CHUNK = 4096


def _pose_only(sweep: Sweep) -> bool:
    """A force sweep whose parameters are all pose.position_m / pose.krylov_deg (whole or one component)."""
    if sweep.command != "force" or not sweep.parameters:
        return False
    pose = sweep.base.get("pose", {})
    if not isinstance(pose, dict) or "rotation_matrix" in pose:
        return False
    for k in ("position_m", "krylov_deg"):
        if k in pose and np.ndim(pose[k]) != 1:
            return False
    force = sweep.base.get("force", {}) or {}
    if force.get("method", "contour") != "contour":
        return False
    for p in sweep.parameters:
        if p.path[0] != "pose" or len(p.path) < 2 or p.path[1] not in ("position_m", "krylov_deg"):
            return False
        if len(p.path) > 3:
            return False
    return True


def check_base(sweep: Sweep) -> None:
    """What stops a whole sweep, checked before its store is made: the base scenario of a pose-only
    force sweep (one read for every case; elsewhere a bad value is a failed case, recorded)."""
    if _pose_only(sweep):
        _base_force(sweep)


def output_error(n: int, n_failed: int, first_error: str | None) -> IonShepherdError | None:
    """The error to stop on when every case of a batch failed on the sweep's ``outputs`` (a name the
    command's result does not have: it would fail every case of the sweep)."""
    if n and n_failed == n and first_error and "OutputError: " in first_error:
        return IonShepherdError("[sweep] outputs: " + first_error.split("OutputError: ", 1)[1]
                                + " (fix: paths into the command's --json result)")
    return None


def _base_force(sweep: Sweep):
    """The base scenario read by the force command's reader (its ``.plume, .target, .positions_m, .settings``...).

    Cached on the base scenario and its file (what the reader sees), not on the whole sweep's fingerprint:
    every Dask task gets its own copy of the sweep, and the fingerprint's JSON of every parameter value cost
    a task more than the key.
    """
    key = json.dumps([sweep.base, sweep.base_source], sort_keys=True, default=str)
    fs = _BASE_CACHE.get(key)
    if fs is None:
        from ..io.scenario import Scenario
        from ..registry import COMMANDS as REGISTRY

        fs = REGISTRY["force"].read(Scenario(copy.deepcopy(sweep.base), sweep.base_source))
        _BASE_CACHE.clear()
        _BASE_CACHE[key] = fs
    return fs


def _pose_arrays(sweep: Sweep, ids: np.ndarray, fs) -> tuple[np.ndarray, np.ndarray, dict, list]:
    """Positions and Krylov angles (n, 3) of a pose-only batch, the parameter columns and per-case errors."""
    n = len(ids)
    pose = sweep.base.get("pose", {})
    pos = np.broadcast_to(fs.positions_m[0], (n, 3)).copy()
    kry = np.broadcast_to(np.asarray(pose.get("krylov_deg", [0.0, 0.0, 0.0]), float), (n, 3)).copy()
    errors: list[str | None] = [None] * n
    pcols: dict[str, Any] = {}
    gidx = grid_index(sweep, ids) if sweep.grid else ()
    draws: dict[str, list] = {}
    if sweep.random:
        for row, cid in enumerate(ids):
            rng = case_rng(sweep, int(cid))
            for p in sweep.random:
                draws.setdefault(p.key, []).append(draw(p, rng))
    gi = 0
    for p in sweep.parameters:
        if p.is_random:
            vals: Any = draws[p.key]
        else:
            vals = [p.values[int(i)] for i in gidx[gi]] if not all(is_number(v) for v in p.values) else \
                np.asarray(p.values, dtype=float)[gidx[gi]]
            gi += 1
        pcols[p.key] = vals
        arr = pos if p.path[1] == "position_m" else kry
        comp = p.path[2] if len(p.path) == 3 else None
        try:
            x = np.asarray(vals, dtype=float)
            want = (n,) if comp is not None else (n, 3)
            if x.shape != want or (comp is not None and comp > 2):
                raise ValueError
        except (TypeError, ValueError):
            for i, v in enumerate(vals):  # ragged or wrong-sized values: case by case
                try:
                    xi = np.asarray(v, dtype=float)
                    target = arr[i] if comp is None else arr[i, comp]
                    if p.mode != "set":
                        xi = target + xi if p.mode == "add" else target * xi
                    if comp is None and xi.shape != (3,):
                        raise IonShepherdError(f"{p.key}: got shape {xi.shape} (fix: three numbers)")
                    if comp is not None and (comp > 2 or xi.shape != ()):
                        raise IonShepherdError(f"{p.key}: not one number for one component of a 3-vector")
                    if comp is None:
                        arr[i] = xi
                    else:
                        arr[i, comp] = xi
                except (TypeError, ValueError, IonShepherdError) as exc:
                    errors[i] = errors[i] or error_text(exc)
            continue
        if comp is None:
            arr[:] = x if p.mode == "set" else (arr + x if p.mode == "add" else arr * x)
        else:
            arr[:, comp] = x if p.mode == "set" else (arr[:, comp] + x if p.mode == "add" else arr[:, comp] * x)
    bad = ~(np.all(np.isfinite(pos), axis=1) & np.all(np.isfinite(kry), axis=1))
    for i in np.flatnonzero(bad):
        errors[i] = errors[i] or "InputError: pose contains NaN or infinity (fix: finite positions and angles)"
    return pos, kry, pcols, errors


def _force_pose_table(sweep: Sweep, ids: list[int]):
    """Pose-only force sweep: every pose of the batch through beam_force_batch at once, columns out."""
    import pyarrow as pa

    from ..beam.force import beam_force_batch
    from ..frames import krylov_matrices

    fs = _base_force(sweep)
    st = fs.settings
    conv = sweep.base.get("pose", {}).get("rotation_convention", "seed-example")
    ida = np.asarray(ids, dtype=np.int64)
    n = len(ida)
    pos, kry, pcols, errors = _pose_arrays(sweep, ida, fs)
    F = np.full((n, 3), np.nan)
    ok = np.array([e is None for e in errors], dtype=bool)

    def run(idx: np.ndarray) -> None:
        R = krylov_matrices(np.radians(kry[idx]), conv)
        b = beam_force_batch(fs.target, pos[idx], R, fs.plume, contour=st.contour,
                             truncate_at_divergence=st.truncate_at_divergence, concave_ratio=st.concave_ratio)
        F[idx] = b.force_N

    def run_or_split(idx: np.ndarray) -> None:
        try:
            run(idx)
        except Exception as exc:  # noqa: BLE001 - one bad pose fails its chunk's call: halve it until it stands alone
            if len(idx) == 1:
                errors[idx[0]] = error_text(exc)
                ok[idx[0]] = False
                return
            run_or_split(idx[:len(idx) // 2])
            run_or_split(idx[len(idx) // 2:])

    good = np.flatnonzero(ok)
    for s in range(0, len(good), POSE_CHUNK):
        run_or_split(good[s:s + POSE_CHUNK])
    flux = fs.plume.momentum_flux_N
    T = np.cross(F, pos)  # beam_force_batch's torque, F x B, row by row
    arrays: dict[str, Any] = {
        "force_N": F, "torque_Nm": T, "intercepted_fraction": F[:, 2] / flux,
        "momentum_transfer_efficiency": F[:, 2] / flux, "position_m": pos, "krylov_deg": kry,
        "beam_momentum_flux_N": np.full(n, flux), "method": "contour", "contour": st.contour,
        "target": fs.target.name, "plume_model": fs.plume.model,
    }
    out_cols: dict[str, Any] = {}
    for o in sweep.outputs:
        parts = parse_key(o)
        try:
            if parts[0] not in arrays:
                close = difflib.get_close_matches(parts[0], list(arrays), n=1)
                raise KeyError(f"{o}: no {parts[0]!r} in the result (" +
                               (f"did you mean {close[0]!r}?)" if close else "keys there: " + ", ".join(sorted(arrays)) + ")"))
            v = arrays[parts[0]]
            for k in parts[1:]:
                if not (isinstance(k, int) and isinstance(v, np.ndarray) and v.ndim == 2 and k < v.shape[1]):
                    raise KeyError(f"{o}: {format_path(parts[:1])} is a list of 3" if isinstance(v, np.ndarray)
                                   and v.ndim == 2 else f"{o}: {format_path(parts[:1])} is not a list")
                v = v[:, k]
            out_cols[o] = v
        except KeyError as exc:
            for i in np.flatnonzero(ok):
                errors[i] = f"OutputError: {exc.args[0]}"
            ok[:] = False
    cols: dict[str, Any] = {"case_id": pa.array(ida, pa.int64())}
    for p in sweep.parameters:
        vals = pcols[p.key]
        if isinstance(vals, np.ndarray):
            cols[p.key] = pa.array(vals, pa.float64())
        else:
            cols[p.key] = param_column(list(vals), p)
        if p.labels:
            lab = dict(zip([json.dumps(v, sort_keys=True) for v in p.values], p.labels))
            cols[p.key + ":label"] = pa.array([lab.get(json.dumps(to_python(v), sort_keys=True)) for v in vals],
                                              pa.string())
    mask = pa.array(~ok)
    for o in sweep.outputs:
        v = out_cols.get(o)
        if v is None:
            cols[o] = pa.nulls(n, type=output_type(sweep.command, o))
        elif isinstance(v, str):
            cols[o] = pa.array([v if k else None for k in ok], pa.string())
        elif v.ndim == 2:
            offsets = pa.array(np.arange(0, 3 * n + 1, 3, dtype=np.int32))
            cols[o] = pa.ListArray.from_arrays(offsets, pa.array(np.ascontiguousarray(v).ravel(), pa.float64()),
                                               mask=mask)
        else:
            cols[o] = pa.array(np.asarray(v, dtype=float), pa.float64(), mask=~ok)
    if ok.all():  # the usual batch: no Python object per case
        cols["status"] = pa.array(np.full(n, STATUS_OK), pa.string())
        cols["error"] = pa.nulls(n, pa.string())
    else:
        cols["status"] = pa.array([STATUS_OK if k else STATUS_ERROR for k in ok], pa.string())
        cols["error"] = pa.array([None if k else errors[i] for i, k in enumerate(ok)], pa.string())
    return pa.table(cols)


# --------------------------------------------------------------------------------------------------
# Batches
# --------------------------------------------------------------------------------------------------
def error_text(exc: BaseException) -> str:
    """``"TypeName: message"``, the text of a failed case's ``error`` column."""
    return f"{type(exc).__name__}: {exc}"


def _case_error(sweep: Sweep, cid: int, values: dict, exc: BaseException) -> str:
    """A failed case's message, led by the case id and the sweep parameter(s) that set the key it names.

    The scenario reader names the base scenario file, though the value was the sweep's:
    ``case 7 (pose.krylov_deg[1] = 20.11 from the sweep): examples/x.toml: [target] segments: ...``.
    """
    text = error_text(exc)
    set_by = []
    for p in sweep.parameters:
        path = [x for x in p.path if isinstance(x, str)]
        names = {p.key}
        if path:
            names.add(f"[{'.'.join(path[:-1])}] {path[-1]}" if len(path) > 1 else f"[{path[0]}]")
            names.add(".".join(path))
        if any(nm in text for nm in names):
            v = values.get(p.key)
            shown = json.dumps(to_python(v), default=str)
            if len(shown) > 60:
                shown = shown[:57] + "..."
            set_by.append(f"{p.key} = {shown}" if p.mode == "set" else f"{p.key} {p.mode} {shown}")
    lead = f"case {int(cid)}" + (f" ({', '.join(set_by)} from the sweep)" if set_by else "")
    return f"{lead}: {text}"


def _row(cid: int, values: dict, result: dict | None, outputs: Sequence[str], error: str | None) -> dict:
    """One case's row: ``case_id``, ``param:<key>``, ``out:<path>`` (a successful case), ``status``, ``error``."""
    row: dict[str, Any] = {"case_id": int(cid)}
    row.update({f"param:{k}": v for k, v in values.items()})
    if result is not None and error is None:
        try:
            outs = {o: to_python(get_path(result, o)) for o in outputs}
        except KeyError as exc:
            error = f"OutputError: {exc.args[0]}"
        else:
            row.update({f"out:{k}": v for k, v in outs.items()})
    row["status"] = STATUS_OK if error is None else STATUS_ERROR
    row["error"] = error
    return row


def evaluate_batch(sweep: Sweep, case_ids: Sequence[int]) -> list[dict[str, Any]]:
    """Evaluate the cases ``case_ids`` and return one row (a dict) per case.

    The row has ``case_id``, ``param:<key>`` for every parameter, ``out:<path>`` for every output
    of a successful case, ``status`` (``"ok"`` or ``"error"``) and ``error`` (the message, or None).
    This is the function a Dask task runs; it never raises for a bad case.
    """
    ids = [int(c) for c in case_ids]
    values = case_parameters(sweep, ids)
    if _pose_only(sweep):
        return _table_rows(sweep, _force_pose_table(sweep, ids), values)
    rows = []
    for cid, vals in zip(ids, values):
        try:
            data = case_scenario(sweep, vals)
            opts: dict[str, Any] = {}
            if sweep.command == "camera" and not any(p.path[:2] == ("render", "seed") for p in sweep.parameters):
                opts["noise_seed"] = camera_noise_seed(sweep, cid)  # each Monte Carlo case its own photo noise
            res = evaluate_scenario(sweep.command, data, sweep.base_source, **opts)
        except MemoryError:
            raise
        except Exception as exc:  # noqa: BLE001 - a failed case is data, not a stop
            rows.append(_row(cid, vals, None, sweep.outputs, _case_error(sweep, cid, vals, exc)))
            continue
        rows.append(_row(cid, vals, res, sweep.outputs, None))
    return rows


def evaluate_batch_table(sweep: Sweep, case_ids: Sequence[int]):
    """:func:`evaluate_batch` as a pyarrow Table with the store's columns (what a Dask task returns).

    The pose-only force path builds its columns straight from the arrays of
    :func:`ionshepherd.beam.force.beam_force_batch`, without a Python object per case.
    """
    ids = [int(c) for c in case_ids]
    if _pose_only(sweep):
        return _force_pose_table(sweep, ids)
    return rows_to_table(sweep, evaluate_batch(sweep, ids))


def _table_rows(sweep: Sweep, table, values: list[dict]) -> list[dict]:
    """Rows (as :func:`evaluate_batch` gives them) from a table of :func:`evaluate_batch_table`."""
    d = table.to_pydict()
    rows = []
    for i, cid in enumerate(d["case_id"]):
        row: dict[str, Any] = {"case_id": cid}
        row.update({f"param:{k}": v for k, v in values[i].items()})
        if d["status"][i] == STATUS_OK:
            row.update({f"out:{o}": d[o][i] for o in sweep.outputs})
        row["status"], row["error"] = d["status"][i], d["error"][i]
        rows.append(row)
    return rows


def rows_to_table(sweep: Sweep, rows: list[dict]):
    """Rows of :func:`evaluate_batch` as a pyarrow Table with the store's columns."""
    import pyarrow as pa

    cols: dict[str, Any] = {"case_id": pa.array([r["case_id"] for r in rows], pa.int64())}
    for p in sweep.parameters:
        vals = [r[f"param:{p.key}"] for r in rows]
        cols[p.key] = param_column(vals, p)
        if p.labels:
            lab = dict(zip([json.dumps(v, sort_keys=True) for v in p.values], p.labels))
            cols[p.key + ":label"] = pa.array([lab.get(json.dumps(v, sort_keys=True)) for v in vals], pa.string())
    for o in sweep.outputs:
        vals = [r.get(f"out:{o}") for r in rows]
        cols[o] = output_column(vals, sweep.command, o)
    cols["status"] = pa.array([r["status"] for r in rows], pa.string())
    cols["error"] = pa.array([r["error"] for r in rows], pa.string())
    return pa.table(cols)


