"""The sweep's store: a folder of Parquet part files, one per batch, ``_sweep.json`` and, while a run
writes it, ``_sweep.lock``.

Each part file is written to a temporary file and moved into place with :func:`os.replace`; a
killed sweep keeps every batch that finished.  One run at a time writes a store: it holds the
store's lock (:class:`StoreLock`, the owner's pid and host), a second run is refused while the
owner lives, and the lock of a killed run is taken over.  The readers drop a case found twice.  The column types come from the sweep alone
(:func:`output_kind`, the parameters' kinds), so that every part file types every column alike.
pyarrow and pandas are imported inside the functions that need them.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import time
import uuid
from pathlib import Path
from typing import Callable, Sequence

from ..errors import IonShepherdError
from .keys import is_number, parse_key, to_python
from .lock import StoreLock
from .spec import Parameter, Sweep

__all__ = ["SweepStore", "StoreLock", "read_store", "output_kind", "param_kind", "param_column", "output_column", "output_type",
           "finish_table"]


class SweepStore:
    """A folder of Parquet part files, one per batch, ``_sweep.json`` and, while a run writes, ``_sweep.lock``.

    Columns: ``case_id`` (int64), one column per parameter (named by its key; numbers as float64,
    strings as strings, lists and tables as JSON text), one per output (named by its path;
    lists of numbers as list<double>), ``status``, ``error``, ``batch_wall_s`` (the batch's
    evaluation time, the same for every row of a batch) and ``worker``.

    A case is in the store once: one run at a time writes it (:meth:`open_for` takes the
    :class:`StoreLock`), and the readers (:meth:`read`, :meth:`done_ids`, :func:`read_store`) drop
    any second row of a case all the same (a store written by two runs at once before stores had a
    lock, or part files copied in by hand).
    """

    #: The sweep's description.  Its leading underscore makes pyarrow.dataset and pandas.read_parquet
    #: skip it when they read the folder (as they skip ``.``-files): only part files are data.
    MANIFEST = "_sweep.json"
    #: Where earlier stores kept it (still read, and renamed on --resume).
    LEGACY_MANIFEST = "sweep.json"
    #: The lock file (:class:`StoreLock`), skipped by pyarrow and pandas as ``_sweep.json`` is.
    LOCK = StoreLock.NAME

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)

    # -- manifest --------------------------------------------------------------------------------
    def manifest(self) -> dict | None:
        for name in (self.MANIFEST, self.LEGACY_MANIFEST):
            m = self.path / name
            if m.exists():
                try:
                    return json.loads(m.read_text(encoding="utf-8"))
                except (json.JSONDecodeError, UnicodeDecodeError) as exc:
                    raise IonShepherdError(f"{m}: damaged sweep manifest ({exc}) (fix: restore it from the run that "
                                           "wrote the store, or run the sweep again into a new --out)") from None
        return None

    def lock(self) -> StoreLock:
        """The store's lock (not taken: see :meth:`StoreLock.acquire`, or :meth:`open_for`)."""
        return StoreLock(self.path)

    def check_target(self, *, resume: bool, check_lock: bool = True) -> None:
        """The checks of :meth:`open_for` that need no sweep (it writes nothing): the folder, the lock
        (refused while a live run holds it; ``check_lock=False`` when the caller holds it), the manifest."""
        from ..io.atomic import OUTPUT_MARKER

        if self.path.exists() and not self.path.is_dir():
            raise IonShepherdError(f"{self.path}: exists and is not a folder; choose another --out")
        if check_lock and self.path.is_dir():
            self.lock().check()
        man = self.manifest()
        if man is None and resume:
            raise IonShepherdError(f"{self.path}: holds no sweep to resume (no {self.MANIFEST}); "
                                   "drop --resume to start the sweep, or pass the --out folder of the interrupted run")
        if man is None and self.path.exists() and any(p.name != OUTPUT_MARKER and not _is_lock_file(p.name)
                                                      for p in self.path.iterdir()):
            raise IonShepherdError(f"{self.path}: folder is not empty and holds no {self.MANIFEST}; "
                                   "choose a new --out folder")
        if man is not None and not resume:
            raise IonShepherdError(f"{self.path}: already holds a sweep ({len(self.done_ids())} cases done); "
                                   "pass --resume to run the missing cases, or choose a new --out")

    def open_for(self, sweep: Sweep, *, resume: bool, log: Callable[[str], None] | None = None) -> StoreLock:
        """Create the store for ``sweep``, or check that an existing one belongs to it (``resume``),
        and take its lock; the caller releases the lock it returns (:meth:`StoreLock.release`, or
        ``with``) when it has written its last part file.

        A stale lock (of a run that was killed) is taken over with one ``log`` line.  On a refusal
        nothing is left behind: a folder this call created is removed again.

        Raises
        ------
        IonShepherdError
            If another live run holds the lock, if the folder holds something else than this sweep's
            store, or holds it and ``resume`` is False.
        """
        from ..io.atomic import OUTPUT_MARKER, write_text_atomic

        self.check_target(resume=resume)
        created = _missing_ancestors(self.path)
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise IonShepherdError(f"{self.path}: cannot create the store ({exc.strerror or exc}); "
                                   "choose another --out") from None
        lock = self.lock()
        try:
            lock.acquire(log)
            # again under the lock: another run may have written the folder since the first look
            self.check_target(resume=resume, check_lock=False)
            self._remove_leftovers()
            man = self.manifest()
            if man is not None and man.get("fingerprint") != sweep.fingerprint():
                raise IonShepherdError(f"{self.path}: was written by a different sweep (the sweep file, its base "
                                       "scenario or its seed changed); choose a new --out to run the new one")
            (self.path / OUTPUT_MARKER).write_text("This folder is written by ionshepherd sweep.\n")
            info = sweep.as_dict()
            info["created"] = (man or {}).get("created", time.strftime("%Y-%m-%dT%H:%M:%S"))
            info["base_scenario"] = sweep.base
            write_text_atomic(self.path / self.MANIFEST, json.dumps(info, indent=2, default=str))
            if (self.path / self.LEGACY_MANIFEST).exists():
                (self.path / self.LEGACY_MANIFEST).unlink()
        except BaseException:
            lock.release()
            if created and self.manifest() is None:
                with contextlib.suppress(OSError):
                    (self.path / OUTPUT_MARKER).unlink()
                for d in created:  # deepest first; only folders left empty
                    with contextlib.suppress(OSError):
                        d.rmdir()
            raise
        return lock

    def discard(self) -> None:
        """Remove the store (its part files, ``_sweep.json``, the output marker, the lock, then the folder
        if nothing else is in it): for a run that made it and stopped before any usable result."""
        from ..io.atomic import OUTPUT_MARKER

        for p in [*self.parts(), self.path / self.MANIFEST, self.path / OUTPUT_MARKER, self.path / self.LOCK]:
            with contextlib.suppress(OSError):
                p.unlink()
        with contextlib.suppress(OSError):
            self.path.rmdir()

    def _remove_leftovers(self) -> None:
        """Remove the temporary files of a run that was killed while it wrote (a part file or the manifest
        cut short: ``.part-....parquet.XXXX.tmp``); safe only under the lock, when no other run writes."""
        for pattern in (".part-*.parquet.*.tmp", f".{self.MANIFEST}.*.tmp"):
            for p in self.path.glob(pattern):
                with contextlib.suppress(OSError):
                    p.unlink()

    # -- parts -----------------------------------------------------------------------------------
    def parts(self) -> list[Path]:
        return sorted(self.path.glob("part-*.parquet"))

    def case_ids(self) -> list[int]:
        """Every row's case id, part file by part file (a case written twice appears twice)."""
        ids: list[int] = []
        for p in self.parts():
            ids.extend(self._read_part(p, columns=["case_id"]).column("case_id").to_pylist())
        return ids

    def done_ids(self) -> set[int]:
        """Case ids already in the store (any status; a case written twice counts once)."""
        return set(self.case_ids())

    def n_duplicates(self) -> int:
        """Rows of a case already found in an earlier part file (0 for a store written by one run at a time)."""
        ids = self.case_ids()
        return len(ids) - len(set(ids))

    @staticmethod
    def _read_part(p: Path, columns: Sequence[str] | None = None):
        import pyarrow as pa
        import pyarrow.parquet as pq

        try:
            return pq.read_table(p, columns=columns)
        except (pa.ArrowException, OSError, ValueError) as exc:
            raise IonShepherdError(f"{p}: damaged part file ({type(exc).__name__}: {str(exc).splitlines()[0]}); "
                                   "delete it and run the sweep again with --resume (its cases are run again)") from None

    def write_batch(self, table) -> Path:
        """Write one batch (a table of :func:`evaluate_batch_table`) as a part file, atomically
        (temporary file + os.replace)."""
        import pyarrow.compute as pc
        import pyarrow.parquet as pq

        first = int(pc.min(table.column("case_id")).as_py())
        dest = self.path / f"part-{first:012d}-{uuid.uuid4().hex[:8]}.parquet"
        from ..io.atomic import atomic_path

        # atomic_path: a temporary file next to it (".part-....tmp"), given an ordinary file's mode, then os.replace
        with atomic_path(dest) as tmp:
            pq.write_table(table, tmp)
            with open(tmp, "rb") as fh:
                os.fsync(fh.fileno())
        return dest

    def read(self, *, columns: Sequence[str] | None = None):
        """All rows as a pandas DataFrame, sorted by case id, one row per case (a case written twice
        keeps the row of the first part file in name order; ``case_id`` is always read)."""
        import pandas as pd
        import pyarrow as pa

        tables = []
        for p in self.parts():
            t = self._read_part(p).replace_schema_metadata(None)
            if columns is not None:
                t = t.select(["case_id"] + [c for c in columns if c in t.column_names and c != "case_id"])
            tables.append(t)
        if not tables:
            return pd.DataFrame({"case_id": pd.Series([], dtype="int64")})
        t = pa.concat_tables(tables, promote_options="permissive")
        df = t.to_pandas()
        return df.drop_duplicates("case_id").sort_values("case_id", kind="stable").reset_index(drop=True)


def _is_lock_file(name: str) -> bool:
    """The lock and its transient files (a lock being created, a stale one being removed)."""
    lock = StoreLock.NAME
    return name == lock or name.startswith(f"{lock}.stale-") or (name.startswith(f".{lock}.") and name.endswith(".tmp"))


def _missing_ancestors(path: Path) -> list[Path]:
    """``path`` and its ancestors that do not exist yet, deepest first (what ``mkdir(parents=True)`` makes)."""
    out: list[Path] = []
    p = path.absolute()
    while not p.exists() and p != p.parent:
        out.append(p)
        p = p.parent
    return out


def read_store(path: str | os.PathLike):
    """``(manifest, rows)`` of a sweep store: its ``_sweep.json`` as a dict and :meth:`SweepStore.read`.

    Raises
    ------
    IonShepherdError
        If ``path`` holds no sweep (no ``_sweep.json``).
    """
    st = SweepStore(path)
    man = st.manifest()
    if man is None:
        raise IonShepherdError(f"{path}: not a sweep store (no _sweep.json); pass the --out folder of ionshepherd sweep")
    return man, st.read()


def param_kind(p: Parameter) -> str:
    """The store type of a parameter's column, from its spec alone (so every part file agrees):
    ``"float"`` (float64), ``"string"``, or ``"json"`` (JSON text)."""
    if p.values is None:  # random: a number, or a list of numbers (as JSON text)
        return "json" if p.size() > 1 or any(isinstance(a, list) for a in p.args.values()) else "float"
    if all(is_number(v) or (isinstance(v, float) and not math.isfinite(v)) for v in p.values):
        return "float"
    if all(isinstance(v, str) for v in p.values):
        return "string"
    return "json"


def param_column(sweep_values: list, p: Parameter):
    import pyarrow as pa

    kind = param_kind(p)
    if kind == "float":
        return pa.array([float(v) for v in sweep_values], pa.float64())
    if kind == "string":
        return pa.array(sweep_values, pa.string())
    return pa.array([json.dumps(to_python(v)) for v in sweep_values], pa.string())


#: Result keys of each command that are not plain numbers (the others are float64): text and
#: lists of numbers.  An output column's type comes from here, so that a batch whose cases all
#: failed (or all gave null) writes the same column type as the others.
_STRING_OUTPUTS: dict[str, frozenset] = {
    "force": frozenset({"method", "contour", "target", "plume_model"}),
    "camera": frozenset({"true_contour"}),
    "budget": frozenset({"settings.integration", "settings.air_velocity", "settings.atmosphere", "atmosphere",
                         "descent.rate"}),
    "simulate": frozenset({"event", "integrator.message", "case.controller", "case.beam_force_source"}),
    "campaign": frozenset({"mode", "status", "complete"}),
}
_LIST_OUTPUTS: dict[str, frozenset] = {
    "force": frozenset({"force_N", "torque_Nm", "position_m", "krylov_deg"}),
    "camera": frozenset({"force_N", "torque_Nm", "true_force_N", "true_torque_Nm", "force_error_N",
                         "torque_error_Nm", "center_of_mass_m"}),
    "simulate": frozenset({"steady_amplitude_m", "impulse_per_orbit_Ns", "control_impulse_Ns",
                           "case.beam_force_N", "case.main_thrust_force_N"}),
}


def output_kind(command: str, output: str) -> str:
    """The store type of an output column: ``"float"`` (float64), ``"list"`` (list<double>) or ``"string"``."""
    try:
        parts = parse_key(output)
    except Exception:  # noqa: BLE001 - a bad path fails every case; its column is a null float
        return "float"
    if isinstance(parts[-1], int):
        head = ".".join(str(x) for x in parts[:-1])
        return "float" if head in _LIST_OUTPUTS.get(command, ()) else "string"
    name = ".".join(str(x) for x in parts)
    if name in _STRING_OUTPUTS.get(command, ()):
        return "string"
    if name in _LIST_OUTPUTS.get(command, ()):
        return "list"
    return "float"


def output_type(command: str, output: str):
    import pyarrow as pa

    return {"float": pa.float64(), "list": pa.list_(pa.float64()), "string": pa.string()}[output_kind(command, output)]



def finish_table(sweep: Sweep, table, wall_s: float, worker: str):
    import pyarrow as pa

    n = table.num_rows
    table = table.append_column("batch_wall_s", pa.array([float(wall_s)] * n, pa.float64()))
    table = table.append_column("worker", pa.array([worker] * n, pa.string()))
    meta = {b"ionshepherd.sweep": json.dumps({"fingerprint": sweep.fingerprint(), "name": sweep.name}).encode()}
    return table.replace_schema_metadata(meta)


def output_column(vals: list, command: str = "", output: str = ""):
    """An output column of the type :func:`output_kind` gives (a value that does not fit it is
    written as JSON text, as is an output of a key it does not know that is not a number)."""
    import pyarrow as pa

    present = [v for v in vals if v is not None]
    kind = output_kind(command, output)
    if not present:  # every case of the batch failed, or gave null: a typed null column
        return pa.nulls(len(vals), type=output_type(command, output))
    if kind == "float" and all(_is_num_or_none(v) for v in present):
        return pa.array([None if v is None else float(v) for v in vals], pa.float64())
    if kind == "list" and all(isinstance(v, list) and all(_is_num_or_none(x) for x in v) for v in present):
        return pa.array([None if v is None else [None if x is None else float(x) for x in v] for v in vals],
                        pa.list_(pa.float64()))
    return pa.array([None if v is None else (v if isinstance(v, str) else json.dumps(v)) for v in vals],
                    pa.string())


def _is_num_or_none(v) -> bool:
    return v is None or (isinstance(v, (int, float)) and not isinstance(v, bool))

